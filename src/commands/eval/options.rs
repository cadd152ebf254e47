//! The options of an evaluation and their command-line spellings.

use serde::{Deserialize, Serialize};

use crate::sample::Split;

/// How the per-axis difference is wrapped for `mae_wrapped`.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, strum::EnumString, strum::IntoStaticStr,
)]
#[serde(into = "&'static str")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Wrap {
    /// No wrapped MAE is reported.
    #[default]
    None,
    /// The circular distance `min(|d|, 360 − |d|)` (with `|d|` taken modulo 360).
    #[strum(serialize = "360")]
    #[cfg_attr(feature = "cli", value(name = "360"))]
    W360,
    /// 6DRepNet's test.py: `min(|d|, |d+360|, |d−360|, |d+180|, |d−180|)`, at most 90° for `|d| ≤ 450`.
    #[strum(serialize = "6drepnet")]
    #[cfg_attr(feature = "cli", value(name = "6drepnet"))]
    SixDRepNet,
}

impl Wrap {
    /// The name used in the JSON output and on the command line: `none`, `360`, `6drepnet`.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

/// Which vectors of the rotation matrices MAEV compares.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, strum::EnumString, strum::IntoStaticStr,
)]
#[serde(into = "&'static str")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Vectors {
    /// Columns, as TriNet defines MAEV.
    #[default]
    #[strum(to_string = "columns", serialize = "cols")]
    #[cfg_attr(feature = "cli", value(alias = "cols"))]
    Columns,
    /// Rows, as 6DRepNet's and TokenHPE's code print VMAE.
    Rows,
}

impl Vectors {
    /// `columns` or `rows`.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

/// Which Euler triple of a predicted rotation is compared with the label.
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
pub enum Triple {
    /// The triple the frame's conversion gives (what the family's own code compares).
    #[default]
    Converted,
    /// Of the rotation's two triples, the one nearer the label, each angle moved by whole
    /// turns to lie nearest it (docs/metrics.md): a perfect rotation scores 0 at any |yaw|.
    Nearest,
}

impl Triple {
    /// `converted` or `nearest`.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

/// What the bootstrap resamples.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, strum::EnumString, strum::IntoStaticStr,
)]
#[serde(into = "&'static str")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Cluster {
    /// Images, independently.
    #[default]
    #[strum(to_string = "image", serialize = "images", serialize = "none")]
    #[cfg_attr(feature = "cli", value(alias = "images", alias = "none"))]
    Image,
    /// Uploaders: each draw takes all images of one uploader.
    #[strum(to_string = "uploader", serialize = "uploaders")]
    #[cfg_attr(feature = "cli", value(alias = "uploaders"))]
    Uploader,
}

impl Cluster {
    /// `image` or `uploader`.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

/// Which labels are scored.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, strum::EnumString, strum::IntoStaticStr,
)]
#[serde(into = "&'static str")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum SplitSel {
    /// The training split.
    Train,
    /// The test split (eval's default).
    #[default]
    Test,
    /// Both splits.
    All,
}

impl SplitSel {
    /// `train`, `test` or `all`.
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// True when labels of `split` are scored.
    pub fn contains(self, split: Split) -> bool {
        match self {
            SplitSel::Train => split == Split::Train,
            SplitSel::Test => split == Split::Test,
            SplitSel::All => true,
        }
    }
}

/// The fields an explicit predictions column is given for
/// ([`EvalOptions::pred_columns`]: `--pred-column FIELD=NAME`, Python's `pred_columns`).
pub const PRED_FIELDS: [&str; 4] = ["image", "yaw", "pitch", "roll"];

/// `field` of an explicit predictions column as [`EvalOptions::pred_columns`] holds
/// it (trimmed, lower case), or `None` when it is not one of [`PRED_FIELDS`].
pub fn pred_field(field: &str) -> Option<String> {
    let f = field.trim().to_ascii_lowercase();
    PRED_FIELDS.contains(&f.as_str()).then_some(f)
}

/// Options of an evaluation; `Default` gives the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// Predictions are in radians (converted to degrees when read).
    pub radians: bool,
    /// Predictions are in degrees even though every value lies within ±π.
    pub degrees: bool,
    /// Axes whose predicted sign is flipped when read (a peer's convention, e.g.
    /// Hopenet's BIWI loader negates pitch).
    pub negate: Vec<crate::vocab::pose::Axis>,
    /// Explicit predictions columns: (`image`|`yaw`|`pitch`|`roll`, column name),
    /// each field as [`pred_field`] gives it.
    pub pred_columns: Vec<(String, String)>,
    /// The rotation form of the predictions (default: from the columns present).
    pub input: super::rotation::InputForm,
    /// Score the labelled images that have a prediction and report the rest as `missing`,
    /// instead of failing.
    pub allow_missing: bool,
    /// Which wrapped MAE to report besides the plain one.
    pub wrap: Wrap,
    /// Which vectors MAEV compares.
    pub vectors: Vectors,
    /// AFLW2000 protocol: drop samples whose label exceeds this on any axis (degrees).
    pub max_abs_angle: Option<f64>,
    /// Bootstrap resamples (0 disables the intervals; default 1000).
    pub bootstrap: usize,
    /// Seed of the bootstrap's ChaCha8 generator.
    pub seed: u64,
    /// What the bootstrap resamples.
    pub cluster: Cluster,
    /// Thresholds (degrees) of the accuracy shares; default 5, 10, 15, 20.
    pub thresholds: Vec<f64>,
    /// The labels file, when the labels are not a release's (said in the report's settings).
    pub labels_file: Option<String>,
    /// Whose conversion turns a predicted rotation into angles; `None`: the release's,
    /// checked against every other frame when labels allow (see `docs/metrics.md`).
    pub frame: Option<super::rotation::Frame>,
    /// The layout of a predicted matrix; `None`: rows, checked against columns.
    pub layout: Option<super::rotation::MatrixLayout>,
    /// The order of a predicted quaternion; `None`: `wxyz`, checked against `xyzw`.
    pub quaternion_order: Option<super::rotation::QuatOrder>,
    /// Which Euler triple of a predicted rotation is scored.
    pub triple: Triple,
    /// A repository's convention given in full (a `--convention` file); wins over `frame`.
    pub convention: Option<super::convention::Convention>,
    /// The named convention was checked by the user: a better-fitting reading is noted,
    /// not a warning (`--convention-checked`).
    pub convention_checked: bool,
}

/// The default accuracy thresholds, degrees.
pub const DEFAULT_THRESHOLDS: [f64; 4] = [5.0, 10.0, 15.0, 20.0];

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            radians: false,
            degrees: false,
            negate: Vec::new(),
            pred_columns: Vec::new(),
            input: super::rotation::InputForm::Auto,
            allow_missing: false,
            wrap: Wrap::None,
            vectors: Vectors::Columns,
            max_abs_angle: None,
            bootstrap: 1000,
            seed: 0,
            cluster: Cluster::Image,
            thresholds: DEFAULT_THRESHOLDS.to_vec(),
            labels_file: None,
            frame: None,
            layout: None,
            quaternion_order: None,
            triple: Triple::Converted,
            convention: None,
            convention_checked: false,
        }
    }
}

/// The most bootstrap resamples accepted.
pub const MAX_BOOTSTRAP: usize = 1_000_000;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pred_fields_are_trimmed_lower_case_and_only_the_four() {
        assert_eq!(pred_field(" Yaw ").as_deref(), Some("yaw"));
        assert_eq!(pred_field("IMAGE").as_deref(), Some("image"));
        assert_eq!(pred_field("yaw_pred"), None);
        assert_eq!(pred_field(""), None);
    }
}
