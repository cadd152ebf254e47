//! The words every layer shares: the small enums that name a setting's value (what a
//! [`crate::error::hint::Hint`] points at, what a flag parses into), the splits, and why a PnP
//! solve could not run (carried by [`crate::Error`] and [`crate::sample::SampleError`]).
//!
//! This is the bottom of the library (see docs/architecture.md, "Layers"): it uses no
//! other module, so the error and hint types can name these values without depending on
//! the modules that act on them. Each type is re-exported where it is used (for example
//! [`crate::release::schema::AngleUnit`], [`crate::render::Format`]); their behaviour (methods,
//! parsing) stays with those modules.

pub(crate) mod camera;
pub mod greedy;
pub mod names;
pub mod numeric;
pub mod pose;
pub mod progress;
pub(crate) mod untrusted;

use serde::{Deserialize, Serialize};

// The data model.

/// One of the two published subsets.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    strum::EnumString,
)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Split {
    /// `train/`, `train.csv`.
    Train,
    /// `test/`, `test.csv`.
    Test,
}

// What the annotation files hold (crate::release::schema).

/// What the detector makes of one key on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KeyRole {
    /// (68, 2) or (68, 3), or (2|3, 68), or (136,) or (204,).
    Landmarks,
    /// (478|468, 2|3), transposed or flat likewise.
    Mesh,
    /// Four numbers.
    #[serde(rename = "bbox")]
    BBox,
    /// A scalar named like pitch.
    Pitch,
    /// A scalar named like yaw.
    Yaw,
    /// A scalar named like roll.
    Roll,
    /// Three numbers.
    AngleVector,
    /// Nothing the tool uses.
    Unknown,
    /// Its values cannot be read.
    Unreadable,
}

impl KeyRole {
    /// The role in words: "landmarks", "angle vector"…
    pub(crate) fn noun(self) -> &'static str {
        match self {
            KeyRole::Landmarks => "landmarks",
            KeyRole::Mesh => "mesh",
            KeyRole::BBox => "bbox",
            KeyRole::Pitch => "pitch",
            KeyRole::Yaw => "yaw",
            KeyRole::Roll => "roll",
            KeyRole::AngleVector => "angle vector",
            KeyRole::Unknown => "unknown",
            KeyRole::Unreadable => "unreadable",
        }
    }
}

/// How the four bbox numbers are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum BBoxFormat {
    /// `[x1, y1, x2, y2]` (the default).
    #[default]
    Xyxy,
    /// `[x, y, width, height]`.
    Xywh,
}

/// The unit of the stored angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum AngleUnit {
    /// Degrees (the default).
    #[default]
    #[strum(serialize = "deg", serialize = "degrees")]
    #[cfg_attr(feature = "cli", value(alias = "degrees"))]
    Deg,
    /// Radians: multiplied by 180/π when read.
    #[strum(serialize = "rad", serialize = "radians")]
    #[cfg_attr(feature = "cli", value(alias = "radians"))]
    Rad,
}

/// How the landmark (and mesh) x, y are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum LandmarkUnits {
    /// Pixels of the head image (the default).
    #[default]
    #[strum(serialize = "pixels", serialize = "px")]
    #[cfg_attr(feature = "cli", value(alias = "px"))]
    Pixels,
    /// Fractions of the image width (x) and height (y), as MediaPipe writes them:
    /// multiplied by the image size when read.
    #[strum(serialize = "normalized", serialize = "normalised")]
    #[cfg_attr(feature = "cli", value(alias = "normalised"))]
    Normalized,
}

// The metadata CSVs (crate::release::metadata).

/// A column the tool knows how to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Field {
    /// The source image's file name (or a title / URL it can be derived from).
    File,
    /// The Wikimedia Commons uploader (account), never the artist.
    Uploader,
    /// The licence.
    License,
    /// The attribution (artist, author).
    Artist,
    /// When the file was uploaded.
    UploadDate,
    /// When the photo was taken.
    CaptureDate,
}

// The PnP pipeline (crate::pnp).

/// Which stored points the six 2D points come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum PointSet {
    /// The 68 iBUG landmarks ([`crate::pnp::LANDMARK_POINTS_68`]).
    #[default]
    Landmarks,
    /// The 478/468-point MediaPipe mesh ([`crate::pnp::MESH_POINTS`]).
    Mesh,
}

/// A per-sample failure of the Stage 1 pipeline. These are values, not panics: a release
/// with a few bad samples still re-derives the rest.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PnpError {
    /// A coordinate (image point, model point or camera parameter) is NaN or infinite.
    #[error("non-finite input: {0}")]
    NonFinite(String),
    /// Model and image point counts differ.
    #[error("{model} model points but {image} image points")]
    LengthMismatch {
        /// Model points given.
        model: usize,
        /// Image points given.
        image: usize,
    },
    /// Fewer points than the DLT start needs (6).
    #[error("{0} points given, the DLT start needs at least 6")]
    TooFewPoints(usize),
    /// The 3D model is planar; OpenCV would take its homography path, which is not ported.
    #[error("the 3D model is planar (homography start not supported)")]
    PlanarModel,
    /// The image points do not determine a pose (coincident or collinear points, zero DLT scale).
    #[error("degenerate points: {0}")]
    Degenerate(String),
    /// A landmark index the point set needs is not stored.
    #[error("missing landmarks: need index {needed}, only {available} stored")]
    MissingLandmarks {
        /// The index that was wanted.
        needed: usize,
        /// How many landmarks the sample has.
        available: usize,
    },
    /// The image size cannot define the paper's camera (zero width or height).
    #[error("bad image size {width}x{height}")]
    BadImageSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
}

// Predictions (crate::commands::eval).

/// The form of the predicted rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, strum::EnumString)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "kebab-case", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum InputForm {
    /// Decided from the columns present.
    #[default]
    Auto,
    /// Yaw, pitch and roll columns.
    Euler,
    /// `r11` … `r33`.
    Matrix,
    /// `qw qx qy qz`.
    #[strum(serialize = "quaternion", serialize = "quat")]
    #[cfg_attr(feature = "cli", value(alias = "quat"))]
    Quaternion,
    /// `rx ry rz` (radians).
    #[strum(serialize = "rotvec", serialize = "rotation-vector")]
    #[cfg_attr(feature = "cli", value(alias = "rotation-vector"))]
    Rotvec,
    /// TriNet's raw network outputs: three vectors (`v1x v1y v1z v2x … v3z`), each
    /// normalised but not orthonormalised; angles from the SVD-nearest rotation,
    /// MAEV from the vectors themselves (TriNet's `W300_Get_MAE_NPY`).
    TrinetVectors,
}

/// A repository's convention by name (`--frame NAME`): each is a preset
/// [`crate::commands::eval::convention::Convention`], the exact reading of that
/// repository's evaluation code (docs/conventions.md names the repository, file and
/// function of each).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, strum::EnumString,
)]
#[serde(into = "&'static str", try_from = "String")]
#[strum(ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Frame {
    /// The release's own: the Z-Y-X decomposition of `Rz(roll)·Ry(yaw)·Rx(pitch)`, as
    /// OpenCV's `RQDecomp3x3` factors the paper's rotations (|yaw| ≤ 90°).
    #[default]
    #[strum(serialize = "release", serialize = "opencv")]
    #[cfg_attr(feature = "cli", value(name = "release", alias = "opencv"))]
    Release,
    /// 6DRepNet's `compute_euler_angles_from_rotation_matrices` (6DRepNet360 and TokenHPE
    /// share it): the same matrix as the release, its singular branch below `sy < 1e-6`.
    #[strum(
        serialize = "6drepnet",
        serialize = "tokenhpe",
        serialize = "6drepnet360"
    )]
    #[cfg_attr(
        feature = "cli",
        value(name = "6drepnet", alias = "tokenhpe", alias = "6drepnet360")
    )]
    SixDRepNet,
    /// img2pose's `convert_to_aflw`: SciPy's `as_euler('xyz')` of `Mᵀ`, then (a, −b, −c).
    #[strum(serialize = "img2pose")]
    #[cfg_attr(feature = "cli", value(name = "img2pose"))]
    Img2pose,
    /// TriNet's `W300_R2EulerAngles` of its `M = Rx(pitch)·Ry(−yaw)·Rz(roll)`.
    #[strum(serialize = "trinet")]
    #[cfg_attr(feature = "cli", value(name = "trinet"))]
    Trinet,
    /// SynergyNet's `P2sRt` then its `matrix2angle` (R₂₃, R₁₂: not 3DDFA's) of the camera matrix.
    #[strum(serialize = "synergynet")]
    #[cfg_attr(feature = "cli", value(name = "synergynet"))]
    Synergynet,
    /// 6DRepNet's conversion with `full_range=True` (the DirectMHP and HPE_5D forks):
    /// the yaw's cosine takes the sign of M₁₁, so yaw spans ±180°.
    #[strum(
        serialize = "6drepnet-full",
        serialize = "directmhp",
        serialize = "hpe_5d"
    )]
    #[cfg_attr(
        feature = "cli",
        value(name = "6drepnet-full", alias = "directmhp", alias = "hpe_5d")
    )]
    SixDRepNetFull,
    /// 3DDFA's `matrix2angle` (R₃₁, R₃₂, R₂₁) of `P2sRt`'s rotation, scored as DirectMHP's
    /// `compare_3ddfa.py` does (pitch and roll negated); its `parse_pose` triples in radians.
    #[strum(serialize = "3ddfa")]
    #[cfg_attr(feature = "cli", value(name = "3ddfa"))]
    ThreeDdfa,
    /// 3DDFA_V2's `matrix2angle`: 3DDFA's, its gimbal branch from |R₃₁| > 0.998.
    #[strum(serialize = "3ddfa-v2", serialize = "3ddfa_v2")]
    #[cfg_attr(feature = "cli", value(name = "3ddfa-v2", alias = "3ddfa_v2"))]
    ThreeDdfaV2,
    /// OPAL23's `test/evaluator.py`: `R = Rx·Ry·Rz`, SciPy's intrinsic `as_euler('XYZ')`.
    #[strum(serialize = "opal23", serialize = "opal")]
    #[cfg_attr(feature = "cli", value(name = "opal23", alias = "opal"))]
    Opal23,
    /// OpenFace 2.0's `pose_Rx, pose_Ry, pose_Rz`: radians, `R = Rx·Ry·Rz`.
    #[strum(serialize = "openface")]
    #[cfg_attr(feature = "cli", value(name = "openface"))]
    Openface,
    /// VGGHeads' `evaluate_pose.py`: a FLAME matrix, `Rᵀ = Rz·Ry·Rx(pitch + 180°)`.
    #[strum(serialize = "vggheads")]
    #[cfg_attr(feature = "cli", value(name = "vggheads"))]
    Vggheads,
    /// DAD-3DHeads' `benchmark.py`: the camera rotation `Rz·Ry·Rx(180° − pitch)`, a raw
    /// solvePnP rotation of this release's pipeline.
    #[strum(serialize = "dad3dheads", serialize = "dad-3dheads")]
    #[cfg_attr(feature = "cli", value(name = "dad3dheads", alias = "dad-3dheads"))]
    Dad3dheads,
}

/// How nine matrix values are laid out in a row of the file.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    strum::EnumString,
    strum::IntoStaticStr,
)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum MatrixLayout {
    /// `r11 r12 r13 r21 …`: row after row (C order, NumPy's `flatten()`).
    #[default]
    #[strum(serialize = "rows", serialize = "row-major", serialize = "c")]
    #[cfg_attr(feature = "cli", value(alias = "row-major"))]
    Rows,
    /// Column after column (Fortran order, `flatten('F')`): the values under `r11 r12 r13`
    /// are the first column.
    #[strum(serialize = "columns", serialize = "column-major", serialize = "f")]
    #[cfg_attr(feature = "cli", value(alias = "column-major"))]
    Columns,
}

/// The order of a quaternion's four values under `qw qx qy qz`.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    Serialize,
    Deserialize,
    strum::EnumString,
    strum::IntoStaticStr,
)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum QuatOrder {
    /// Scalar first, as the header says (Eigen's constructor, nalgebra, PyTorch3D).
    #[default]
    Wxyz,
    /// Scalar last (SciPy's `as_quat()`), written under a `qw qx qy qz` header.
    Xyzw,
}

// Exports (crate::commands::export).

/// The table formats of [`Target::Table`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum TableFormat {
    /// Comma-separated, one header line.
    Csv,
    /// One JSON object per line.
    Jsonl,
}

/// The layouts `export --to` names: a [`Target`] without its table format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ExportFormat {
    /// CSV or JSON Lines, one row per head image.
    Table,
    /// Hugging Face imagefolder.
    Imagefolder,
    /// 300W-LP / AFLW2000 layout (.jpg + .mat).
    #[cfg_attr(feature = "cli", value(name = "300w-lp"))]
    W300lp,
    /// FSA-Net's preprocessed .npz.
    #[cfg_attr(feature = "cli", value(name = "fsanet-npz"))]
    FsanetNpz,
}

impl ExportFormat {
    /// The target of this format (`table` in the table format given).
    pub fn target(self, table: TableFormat) -> Target {
        match self {
            ExportFormat::Table => Target::Table(table),
            ExportFormat::Imagefolder => Target::ImageFolder,
            ExportFormat::W300lp => Target::W300lp,
            ExportFormat::FsanetNpz => Target::FsaNet,
        }
    }
}

/// What to export into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// `labels.csv` or `labels.jsonl`: one row per head image.
    Table(TableFormat),
    /// `train/`, `test/` with the images and a `metadata.jsonl` each, and `README.md`.
    ImageFolder,
    /// `<split>/<stem>.jpg` + `<stem>.mat` (`Pose_Para`, `pt2d`) and `<split>.txt`.
    W300lp,
    /// `<split>.npz` with `image` (N × size × size × 3 uint8) and `pose` (N × 3).
    FsaNet,
}

// Reports (crate::render).

/// Output format shared by every subcommand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Format {
    /// Human-readable tables (comfy-table).
    #[default]
    Table,
    /// Exactly one JSON document: the report struct itself.
    Json,
    /// One table as CSV (the first data table, or the one named).
    Csv,
    /// The report's tables as Markdown (pastes into a paper or a README).
    Markdown,
}
