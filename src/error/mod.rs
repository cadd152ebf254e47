//! The library's one error type. Every variant names the file (or zip entry) and the problem.
//!
//! (About 1,390 lines besides its tests, on purpose: every kind of error is one
//! vocabulary, read together when a new one is added; `hint` is its own file.)

pub mod hint;

use crate::error::hint::{Hint, Limit, Speller, Text};

/// Errors returned by the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An operating-system error on a file.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The path does not hold a release.
    #[error("{}", self.framed())]
    NotARelease {
        /// What was opened.
        path: String,
        /// Why it is not a release.
        reason: String,
    },
    /// A zip archive that cannot be read.
    #[error("{}", self.framed())]
    Zip {
        /// The archive (and entry, when known).
        path: String,
        /// What went wrong.
        message: String,
        /// The zip crate's error, when it gave one (its words are in `message`).
        #[source]
        source: Option<zip::result::ZipError>,
    },
    /// An `.npz`/`.npy` file that cannot be read.
    #[error("{}", self.framed())]
    Npz {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The annotation schema could not be detected; `found` lists every key with dtype and shape.
    #[error("{}", self.framed())]
    Schema {
        /// The file.
        path: String,
        /// What is missing or ambiguous.
        message: String,
        /// One line per key: name, dtype, shape.
        found: String,
    },
    /// A CSV file that cannot be parsed.
    #[error("{}", self.framed())]
    Csv {
        /// The file.
        path: String,
        /// 1-based line, when known.
        line: Option<u64>,
        /// What went wrong.
        message: String,
    },
    /// A column the command needs is not in a CSV header.
    #[error("{}", self.framed())]
    MissingColumn {
        /// The file.
        path: String,
        /// Which column was wanted and how it was looked for.
        wanted: String,
        /// The header that was found.
        header: Vec<String>,
    },
    /// An image that cannot be read or decoded.
    #[error("{}", self.framed())]
    Image {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A bad value in a predictions file.
    #[error("{}", self.framed())]
    Predictions {
        /// The predictions file.
        path: String,
        /// 1-based line.
        line: u64,
        /// What is wrong, quoting the value.
        message: String,
    },
    /// Several bad lines in a predictions file, listed by kind.
    #[error("{}", self.framed())]
    PredictionProblems {
        /// The predictions file.
        path: String,
        /// How many problems in all.
        count: usize,
        /// One line per listed problem (`path:line: message`), and a count per kind past the limit.
        lines: Vec<String>,
    },
    /// An output file that cannot be written (or would be overwritten without `--force`).
    #[error("{}", self.framed())]
    Output {
        /// The output file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// An image whose header or pixels cannot be decoded, with the decoder's error.
    #[error("{path}: image: {source}")]
    Decode {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: DecodeError,
    },
    /// The PnP pipeline could not run on the points given.
    #[error(transparent)]
    Pnp(#[from] crate::vocab::PnpError),
    /// Bad options or arguments of a command.
    #[error(transparent)]
    Options(#[from] OptionError),
    /// A file the release's listing refused.
    #[error(transparent)]
    Listing(#[from] ListingError),
    /// Eval's inputs that cannot be scored.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// Review's corrections that cannot be taken.
    #[error(transparent)]
    Review(#[from] ReviewError),
    /// Export's inputs that cannot be exported.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// A settings file that cannot be read.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A checksum file or manifest that cannot be read.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    /// A synthetic release that cannot be laid out.
    #[error(transparent)]
    Synth(#[from] SynthError),
    /// An in-memory table that could not be written.
    #[error("{what}{source}")]
    Encode {
        /// What was written.
        what: Encoding,
        /// The writer's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A bound of [`crate::release::limits::Limits`] breached ([`LimitExceeded`]):
    /// which one, what went over it and where; its advice, to raise that bound,
    /// comes from the bound.
    #[error(transparent)]
    LimitExceeded(Box<LimitExceeded>),
    /// A run stopped on the caller's request (a set [`crate::vocab::progress::Cancel`]:
    /// Python's Ctrl-C) before it finished; nothing it read is returned.
    #[error("interrupted")]
    Interrupted,
    /// A bug.
    #[error(transparent)]
    Internal(#[from] InternalError),
    /// A refusal whose message is advice text (a bound to raise, a unit to pass):
    /// `kind` says what is refused, the message is the words of its [`Text`].
    #[error("{}", self.framed())]
    Refused {
        /// What is refused.
        kind: Refusal,
        /// The message (without the advice).
        message: String,
    },
    /// An error with advice: what the user can change to get past it. Displayed as
    /// the error itself, without the advice; [`Error::spelled`] words the advice
    /// in a program's terms (see [`crate::error::hint`]).
    #[error(transparent)]
    Hinted(Box<Hinted>),
}

/// Why an image could not be decoded (the file is named by [`Error::Decode`], or by
/// the caller).
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    /// The `image` crate's error (the format guessed, the header, the pixels).
    #[error("{0}")]
    Image(#[from] image::ImageError),
    /// The strict JPEG decoder's error (zune-jpeg's, as it words it).
    #[error("{0}")]
    Jpeg(String),
    /// A JPEG whose last scan has no end-of-image marker after it.
    #[error("truncated JPEG: no end-of-image marker after the last scan")]
    Truncated,
    /// The decoder's output is not what its header said.
    #[error("{0}")]
    Output(&'static str),
    /// Refused by a bound of [`crate::release::limits::Limits`]: the message without the
    /// file's name, and the bound's error (its hint).
    #[error("{message}")]
    Refused {
        /// The refusal, without the file's name.
        message: String,
        /// The error of the bound.
        #[source]
        error: Box<Error>,
    },
}

impl DecodeError {
    /// The message as a [`Text`], with the advice of a refusal by a bound.
    pub fn text(&self) -> Text {
        if let DecodeError::Refused { error, .. } = self {
            if let Error::LimitExceeded(l) = error.unhinted() {
                return l.unplaced_text();
            }
            if let Error::Hinted(h) = &**error {
                if let Some(t) = &h.text {
                    if matches!(h.error.unhinted(), Error::Image { .. }) {
                        return t.clone();
                    }
                }
            }
        }
        Text::new(self.to_string())
    }
}

/// What a refusal whose message is advice text ([`Error::Refused`]) refuses:
/// the words (and their hints) are the message's [`Text`]. (A bound of
/// [`crate::release::limits::Limits`] breached is [`Error::LimitExceeded`].)
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// A figure resolution outside the range figures take.
    Dpi,
    /// An upscaled side outside the range `show` takes.
    Upscale,
    /// A grid of no samples or of more than `show` draws.
    Grid,
    /// A head image name that matches heads in both splits.
    AmbiguousName,
    /// Labels that look misread (a plausibility failure).
    Misread,
    /// A split with no labels to read.
    NoLabels,
    /// Predictions whose angles look like radians read as degrees.
    RadiansAsDegrees,
    /// Rotation vectors longer than π read as radians.
    RotvecNorm,
    /// Predictions whose axes or signs disagree with the labels'.
    Convention,
    /// A mesh asked for that the annotation files name no key of.
    NoMesh,
}

/// Bad options or arguments of a command (the value given and what it takes).
#[derive(Debug, thiserror::Error)]
pub enum OptionError {
    /// A histogram bin width that is not a positive number.
    #[error("bin width must be a positive number of degrees, got {width}")]
    BinWidth {
        /// The width given.
        width: f64,
    },
    /// A histogram bin width that gives too many bins.
    #[error("bin width {width} gives more than {max} bins over [-90, 90]")]
    TooManyBins {
        /// The width given.
        width: f64,
        /// The most bins.
        max: usize,
    },
    /// An FSA-Net crop size outside 8 to 1024 pixels.
    #[error("crop size {size}: expected 8 to 1024 pixels")]
    CropSize {
        /// The size given.
        size: u32,
    },
    /// A head image name that no split asked of holds.
    #[error("{name:?}: no head image of that name in the release's {splits}")]
    NoSuchHead {
        /// The name given.
        name: String,
        /// The splits looked in (`train`, `test`, `train or test`).
        splits: String,
    },
    /// A crop margin outside 0 to 4.
    #[error("margin {margin}: expected 0 to 4 (a fraction of the box per side)")]
    Margin {
        /// The margin given.
        margin: f64,
    },
    /// An export of no split.
    #[error("no split to export")]
    NoSplit,
    /// An export angle bound that is not a number of degrees, 0 or more.
    #[error("angle bound {bound}: expected a number of degrees, 0 or more")]
    AngleBound {
        /// The bound given.
        bound: f64,
    },
    /// Links asked of an export that can only copy.
    #[error(
        "links to the release's images need an image format (imagefolder, 300w-lp) \
         and a release folder (a zip's images can only be copied)"
    )]
    LinkNeedsImages,
    /// An eval angle bound that is not a positive number.
    #[error("max_abs_angle must be a positive number of degrees, got {got}")]
    MaxAbsAngle {
        /// The bound given.
        got: f64,
    },
    /// More bootstrap resamples than eval draws.
    #[error("bootstrap: at most {max} resamples, got {got}")]
    Bootstrap {
        /// The most resamples.
        max: usize,
        /// The number given.
        got: usize,
    },
    /// An eval threshold that is not a finite number, 0 or more.
    #[error("thresholds must be finite numbers of degrees, at least 0; got {got}")]
    Threshold {
        /// The threshold given.
        got: f64,
    },
    /// An eval of no predictions.
    #[error("no predictions to evaluate")]
    NoPredictions,
    /// Two prediction files under one model name.
    #[error("two models are named {name:?} ({first} and {second}); give them distinct names")]
    DuplicateModel {
        /// The name.
        name: String,
        /// The first file.
        first: String,
        /// The second file.
        second: String,
    },
    /// A table name the report has no table of.
    #[error("no table named {name:?} in this report; its tables are: {}", tables.join(", "))]
    NoTable {
        /// The name asked for (escaped).
        name: String,
        /// The report's tables.
        tables: Vec<String>,
    },
    /// A table asked of JSON output.
    #[error(
        "JSON output holds every table; a table is chosen by name for table, CSV and Markdown output only"
    )]
    TableOfJson,
    /// A head image name that no image of the splits has.
    #[error("{location}: no head image named {name:?} in {}", folders.join(" or "))]
    NoImage {
        /// The release.
        location: String,
        /// The name asked for.
        name: String,
        /// The image folders looked in.
        folders: Vec<String>,
    },
    /// A review of no head.
    #[error("no head to review: the filter and split chose none")]
    NoHeadToReview,
    /// An annotator name too long or holding control characters.
    #[error("the annotator name {name:?} is over {max} characters or holds control characters")]
    AnnotatorName {
        /// The name given (escaped).
        name: String,
        /// The most characters.
        max: usize,
    },
    /// A synthetic release too small to split.
    #[error("synth scale {heads}: at least 10 head images are needed for a train/test split")]
    SynthScale {
        /// The head images asked for.
        heads: usize,
    },
    /// A bad argument, in the caller's words (the Python binding's).
    #[error("{0}")]
    Argument(String),
}

/// A release's listing refused a file.
#[derive(Debug, thiserror::Error)]
pub enum ListingError {
    /// A path that is not a regular file.
    #[error("{path}: {what} (not read)")]
    NotRegular {
        /// The file.
        path: String,
        /// What it is instead (a FIFO, a socket…).
        what: &'static str,
    },
    /// Two names that are one once Unicode-normalised.
    #[error("{root}: {message}")]
    NfcCollision {
        /// The release folder.
        root: String,
        /// The two names and why that is refused.
        message: String,
    },
    /// A file of a release folder that resolves outside it (a link, or a file or
    /// folder swapped for one while the command ran).
    #[error("{path}: resolves outside the release (to {target}); not read")]
    Outside {
        /// The file.
        path: String,
        /// Where it leads (escaped).
        target: String,
    },
    /// A file that changed between its open and the check of what was opened.
    #[error("{path}: changed while it was opened; not read")]
    Changed {
        /// The file.
        path: String,
    },
    /// A path the listing left out, asked for.
    #[error("{path}: {problem}")]
    LeftOut {
        /// The file.
        path: String,
        /// Why it was left out.
        problem: String,
    },
}

/// Eval's inputs that cannot be scored.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A split with no head images.
    #[error(
        "{location}: the {split} split has no labels: no head images in {images} (and so no annotations read from {annotations})"
    )]
    NoImages {
        /// The release.
        location: String,
        /// The split.
        split: String,
        /// Its image folder.
        images: String,
        /// Its annotation folder.
        annotations: String,
    },
    /// More clusters than a resample can index.
    #[error("too many clusters to resample: {clusters}")]
    TooManyClusters {
        /// The clusters.
        clusters: usize,
    },
    /// A given resample that draws no cluster.
    #[error("resample {resample} draws no cluster")]
    EmptyResample {
        /// The resample (0-based).
        resample: usize,
    },
    /// A given resample that draws a cluster past the last.
    #[error("resample {resample} draws cluster {cluster}, but there are only {clusters} clusters")]
    NoSuchCluster {
        /// The resample (0-based).
        resample: usize,
        /// The cluster drawn.
        cluster: u32,
        /// The clusters there are.
        clusters: usize,
    },
    /// A label that is not finite.
    #[error("the label of {image} ({split}) is not finite: {pose:?}")]
    LabelNotFinite {
        /// The head image.
        image: String,
        /// Its split.
        split: String,
        /// The label.
        pose: crate::vocab::pose::EulerAngles,
    },
    /// Scored images with no uploader, clustered by uploader.
    #[error(
        "cluster by uploader: {count} scored image(s) have no uploader, e.g. {}",
        examples.join(", ")
    )]
    NoUploader {
        /// How many.
        count: usize,
        /// The first few.
        examples: Vec<String>,
    },
}

/// Review's corrections that cannot be taken.
#[derive(Debug, thiserror::Error)]
pub enum ReviewError {
    /// Entries of the release the listing left out (names that are not UTF-8, links
    /// leaving the release, link loops, FIFOs, folders reached twice): a copy would
    /// silently lack them.
    #[error(
        "{location}: {count} entr{} of the release could not be listed and would be missing \
         from the copy: {}{} (rename a name that is not UTF-8, replace a link by the file it \
         names, or remove the entry; then apply again)",
        if *count == 1 { "y" } else { "ies" },
        entries.join("; "),
        if *count > entries.len() { format!("; and {} more", count - entries.len()) } else { String::new() }
    )]
    LeftOut {
        /// The release.
        location: String,
        /// How many entries.
        count: usize,
        /// The first of them, each `path: why` (escaped).
        entries: Vec<String>,
    },
    /// A head image name that no head has.
    #[error("{location}: no head image named {name:?}")]
    NoHead {
        /// The release.
        location: String,
        /// The name asked for.
        name: String,
    },
    /// A head image name that several heads have.
    #[error("{location}: the name {name:?} matches {} heads ({}); choose a split", heads.len(), heads.join(", "))]
    AmbiguousName {
        /// The release.
        location: String,
        /// The name asked for.
        name: String,
        /// The heads it matches (`split/image`).
        heads: Vec<String>,
    },
    /// Corrections that do not match the release.
    #[error("{count} correction(s) refused:\n  {}", problems.join("\n  "))]
    Refused {
        /// How many in all.
        count: usize,
        /// The first ones, one line each.
        problems: Vec<String>,
    },
    /// Annotation files with no angles to correct.
    #[error("{location}: the annotation files have no angles to correct")]
    NoAngles {
        /// The release.
        location: String,
    },
    /// A release file whose name cannot be copied safely.
    #[error("{location}: the release holds a file named {name:?}, which cannot be copied safely")]
    UnsafeName {
        /// The release.
        location: String,
        /// The name (escaped).
        name: String,
    },
    /// Corrections with no kept or corrected row to compare.
    #[error(
        "no head to compare: the corrections hold no kept or corrected row{}",
        annotator.as_ref().map(|a| format!(" by annotator {a:?}")).unwrap_or_default()
    )]
    NoHeadToCompare {
        /// The annotator asked for (escaped).
        annotator: Option<String>,
    },
    /// A correction row refused.
    #[error("{image} ({split}): {problem}")]
    BadRow {
        /// The head image.
        image: String,
        /// Its split.
        split: String,
        /// What is wrong.
        problem: CorrectionProblem,
    },
}

/// What is wrong with one correction row.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CorrectionProblem {
    /// An angle not finite or past ±`max` degrees.
    #[error("{angle} {value} is out of range (-{max} to {max} degrees)")]
    OutOfRange {
        /// The angle (`yaw`, `pitch`, `roll`).
        angle: &'static str,
        /// Its value.
        value: f64,
        /// The bound.
        max: f64,
    },
    /// An angle missing from a row that needs it.
    #[error("{angle} is missing (needed when {status})")]
    Missing {
        /// The angle (`yaw`, `pitch`, `roll`).
        angle: &'static str,
        /// The row's status.
        status: &'static str,
    },
    /// An image name that is not a file name.
    #[error("\"{image}\" is not a head image's file name")]
    ImageName {
        /// The name, escaped and cut (`crate::vocab::untrusted::escape`).
        image: String,
    },
    /// A note over the bound.
    #[error("the note is over {max} characters")]
    NoteTooLong {
        /// The most characters.
        max: usize,
    },
    /// An annotator name over the bound.
    #[error("the annotator name is over {max} characters")]
    AnnotatorTooLong {
        /// The most characters.
        max: usize,
    },
}

/// Why a corrected head's `.npz` could not be rewritten (`apply`).
#[derive(Debug, thiserror::Error)]
pub enum RewriteError {
    /// The archive could not be read or written.
    #[error("{0}")]
    Zip(#[from] zip::result::ZipError),
    /// A member could not be read or written.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// A member that does not start as a `.npy` does.
    #[error("not a .npy array")]
    NotNpy,
    /// A `.npy` format version not known.
    #[error("npy version {0} is not known")]
    Version(u8),
    /// A header longer than the member.
    #[error("the header runs past the end")]
    HeaderPastEnd,
    /// A header that is not text.
    #[error("a header not text")]
    HeaderNotText,
    /// A header without a dtype.
    #[error("no descr in the header")]
    NoDescr,
    /// A member holding another number of values than the angles written.
    #[error("holds {held} values where {written} angle(s) are written")]
    Count {
        /// The values the member holds.
        held: usize,
        /// The angles written.
        written: usize,
    },
    /// A byte order not known.
    #[error("dtype {0:?} is not known")]
    Dtype(String),
    /// Angles not stored as floating point.
    #[error(
        "the angles are stored as {0:?}; a correction is written only into floating-point \
         angles (f2, f4, f8)"
    )]
    NotFloat(String),
    /// Data shorter than the header says.
    #[error("the data is shorter than its header says")]
    DataShort,
    /// An angle member declaring more bytes than one head's angles take.
    #[error(
        "{member}: the angle member declares {declared} bytes inflated, more than the {max} \
         an angle array of one head may hold (not inflated)"
    )]
    Declares {
        /// The member.
        member: String,
        /// Its declared size.
        declared: u64,
        /// The bound.
        max: u64,
    },
    /// An angle member inflating past its bound (its declared size lied).
    #[error("{member}: the angle member inflates past the {max} bytes an angle array of one head may hold")]
    Inflates {
        /// The member.
        member: String,
        /// The bound.
        max: u64,
    },
    /// A problem of one member.
    #[error("{member}: {problem}")]
    Member {
        /// The member.
        member: String,
        /// What is wrong with it.
        problem: Box<RewriteError>,
    },
    /// Angle keys the file does not hold.
    #[error("{missing} of the angle keys ({keys}) are not in the file")]
    MissingKeys {
        /// How many.
        missing: usize,
        /// The keys looked for.
        keys: String,
    },
}

/// Why an image could not be resized (`export --to fsanet-npz`'s crops, the dataset's).
#[derive(Debug, thiserror::Error)]
pub enum ResizeError {
    /// A rectangle that is not inside the image.
    #[error("the rectangle {width}×{height} at ({x}, {y}) is not inside the {image_width}×{image_height} image")]
    Outside {
        /// Its left column.
        x: usize,
        /// Its top row.
        y: usize,
        /// Its width.
        width: usize,
        /// Its height.
        height: usize,
        /// The image's width.
        image_width: u32,
        /// The image's height.
        image_height: u32,
    },
    /// The resizer's buffers did not fit the pixels.
    #[error("{0}")]
    Buffer(#[from] fast_image_resize::ImageBufferError),
    /// The resizer's own error.
    #[error("{0}")]
    Resizer(#[from] fast_image_resize::ResizeError),
}

/// Export's inputs that cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The run was cancelled.
    #[error("interrupted")]
    Interrupted,
    /// An entry the listing left out, in an exported folder.
    #[error(
        "{path}: {problem}; export would leave it out ({count} such entr{} in the exported folders): \
         replace a link by the file it names, or remove the entry (and its annotation)",
        if *count == 1 { "y" } else { "ies" }
    )]
    LeftOut {
        /// The entry.
        path: String,
        /// Why it was left out.
        problem: String,
        /// How many such entries.
        count: usize,
    },
    /// 2D points of the wrong length for a `.mat` file.
    #[error("pt2d holds {len} values, expected {expected} (2 × 68)")]
    Points {
        /// The values given.
        len: usize,
        /// The values expected.
        expected: usize,
    },
    /// Crops that would take more memory than allowed.
    #[error(
        "{crops} crops of {size}×{size} need {bytes} bytes, more than {max}: choose a smaller size"
    )]
    CropBytes {
        /// The crops.
        crops: usize,
        /// The side of one.
        size: u32,
        /// The bytes they need.
        bytes: u64,
        /// The most bytes.
        max: u64,
    },
}

/// A head filter (`show --grid`'s, `review`'s) that cannot be parsed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FilterError {
    /// None of `show`'s filters.
    #[error(
        "unknown filter {filter:?} (expected yaw:LO:HI, e.g. yaw:45:90 or yaw::-60, disagreement or random)"
    )]
    UnknownGrid {
        /// The filter given.
        filter: String,
    },
    /// None of `review`'s filters.
    #[error(
        "unknown filter {filter:?} (expected all, disagreement, disagreement:DEG, yaw:LO:HI \
         such as yaw:45:90 or yaw::-60, or images:A,B,...)"
    )]
    UnknownReview {
        /// The filter given.
        filter: String,
    },
    /// A bound that is not a number of degrees.
    #[error("filter {filter:?}: {value:?} is not a number of degrees")]
    NotDegrees {
        /// The filter given.
        filter: String,
        /// The bound.
        value: String,
    },
    /// A disagreement threshold that is not a number of degrees.
    #[error("filter {filter:?}: {value:?} is not a number of degrees (e.g. disagreement:5)")]
    NotDisagreement {
        /// The filter given.
        filter: String,
        /// The threshold.
        value: String,
    },
    /// A yaw range whose low bound is not below its high one.
    #[error("filter {filter:?}: LO must be below HI")]
    Order {
        /// The filter given.
        filter: String,
    },
    /// A yaw filter without its two bounds.
    #[error("filter {filter:?}: expected yaw:LO:HI")]
    ExpectedYaw {
        /// The filter given.
        filter: String,
    },
    /// An image list that names no image.
    #[error("filter {filter:?} names no image")]
    NoImage {
        /// The filter given.
        filter: String,
    },
}

/// A settings file (model points, schema overrides, a profile) that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A model file that is not six 3D points.
    #[error("{path}: bad model file: {problem}")]
    Model {
        /// The file.
        path: String,
        /// What is wrong.
        problem: ModelProblem,
    },
    /// A schema file that is not the overrides' JSON.
    #[error("{path}: bad schema file: {source}")]
    Schema {
        /// The file.
        path: String,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A profile file that is not a profile's JSON.
    #[error("{path}: bad profile: {source}")]
    Profile {
        /// The file.
        path: String,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A convention file (`eval --convention`) that cannot be used.
    #[error("{path}: bad convention file: {problem} (docs/conventions.md says how to write one)")]
    Convention {
        /// The file.
        path: String,
        /// What is wrong.
        problem: ConventionProblem,
    },
    /// A profile's train fraction outside (0, 1).
    #[error("{path}: train_fraction must be between 0 and 1, got {got}")]
    TrainFraction {
        /// The file.
        path: String,
        /// The fraction given.
        got: f64,
    },
}

/// Why a convention file cannot be used ([`ConfigError::Convention`]; the type
/// is `bengal_hp::commands::eval::convention::Convention`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConventionProblem {
    /// The text is no TOML or JSON of a convention.
    #[error("{0}")]
    Syntax(String),
    /// `angles` names an axis twice.
    #[error("`angles` names {0} twice: each of pitch, yaw and roll once")]
    AxisTwice(&'static str),
    /// A sign other than 1 or −1.
    #[error("the sign of {axis} is {value}: 1 or -1")]
    Sign {
        /// The axis.
        axis: &'static str,
        /// The value given.
        value: f64,
    },
    /// An offset or threshold that is not finite.
    #[error("{0} is not a finite number")]
    NotFinite(&'static str),
}

/// What is wrong with a model file ([`ConfigError::Model`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelProblem {
    /// Not a list of points.
    #[error("expected six [x, y, z] points, e.g. [[0,0,0],[0,-330,-65],...]")]
    NotPoints,
    /// Not six points.
    #[error("{given} points given, expected 6")]
    Count {
        /// The points given.
        given: usize,
    },
    /// A point that is not three finite numbers.
    #[error("point {index} is {value:?}; expected three finite numbers")]
    Point {
        /// The point (0-based).
        index: usize,
        /// What it holds.
        value: Vec<f64>,
    },
}

/// A checksum file or manifest that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// A bad line.
    #[error("{}{message}", line_prefix(file, *line))]
    Line {
        /// The checksum file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A JSON file that is not a manifest.
    #[error("{file}: not a bengal-hp manifest: {message}")]
    NotAManifest {
        /// The file.
        file: String,
        /// The parser's message (escaped).
        message: String,
    },
    /// A digest that is not 64 hex digits.
    #[error("{file}: the sha256 of {path} is not 64 hex digits: {digest}")]
    DigestNotHex {
        /// The file.
        file: String,
        /// The path listed (escaped).
        path: String,
        /// The digest (escaped).
        digest: String,
    },
    /// A checksum file with no digest.
    #[error("{file}: no digests in it")]
    NoDigests {
        /// The file.
        file: String,
    },
    /// A path listed twice.
    #[error(
        "{file}: {path} is listed twice (which digest is meant is ambiguous; `sha256sum -c` checks both): remove one line"
    )]
    ListedTwice {
        /// The file.
        file: String,
        /// The path (escaped).
        path: String,
    },
}

/// A synthetic release that cannot be laid out.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// Targets that the layout cannot meet.
    #[error("synth: cannot lay out {targets}: {why}")]
    Layout {
        /// The targets (as Rust writes them).
        targets: String,
        /// Why.
        why: &'static str,
    },
    /// Heads that cannot be spread over the sources.
    #[error("synth: cannot spread {heads} heads over {sources} sources")]
    Spread {
        /// The heads.
        heads: usize,
        /// The sources.
        sources: usize,
    },
}

/// What an in-memory table was being written as ([`Error::Encode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Export's CSV tables.
    Csv,
    /// Review's corrections file.
    Corrections,
    /// Diff's changes CSV.
    Changes,
    /// A JSON Lines row.
    Json,
}

impl std::fmt::Display for Encoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Encoding::Csv => "writing CSV: ",
            Encoding::Corrections => "writing the corrections: ",
            Encoding::Changes => "writing the changes CSV: ",
            Encoding::Json => "",
        })
    }
}

/// A bug: what the code assumes did not hold.
#[derive(Debug, thiserror::Error)]
pub enum InternalError {
    /// The synthetic release ran out of source names.
    #[error("synth: ran out of source names (internal error)")]
    SynthNames,
    /// The synthetic release's plan does not split as planned.
    #[error("synth: the greedy rule does not reproduce the planned split (internal error)")]
    SynthSplit,
    /// The embedded plot font cannot be loaded.
    #[error("the embedded plot font cannot be loaded")]
    Font,
    /// A freshly made array is not contiguous.
    #[error("crop array is not contiguous")]
    NotContiguous,
    /// A panic, caught (the Python binding).
    #[error("internal error (a bug; please report it): {0}")]
    Panic(String),
}

/// A bound of [`crate::release::limits::Limits`] breached, the one kind of every
/// such refusal: shown as `PATH: WHAT, more than the limit of MAX` and its detail;
/// spelled ([`Error::spelled`]), with the advice to raise the bound, which
/// [`Limit`] names.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {}", self.unplaced())]
pub struct LimitExceeded {
    /// The bound.
    pub limit: Limit,
    /// The file, zip entry or folder (and line) over it.
    pub path: String,
    /// What is over the bound, in words with its size: `5 entries`,
    /// `declares 40×30 = 1200 pixels`.
    pub what: String,
    /// The size found, in the bound's unit, when it is known (a read stopped at
    /// the bound knows only that it is more).
    pub got: Option<u64>,
    /// The bound's value.
    pub max: u64,
    /// Words after the bound (`: a zip bomb?`), or nothing.
    pub detail: String,
    /// `Hint::RaiseLimit(limit)`, kept for [`Error::hint`].
    hint: Hint,
}

impl LimitExceeded {
    /// `path`'s `what` (of size `got`, when known) over the bound `limit` of `max`.
    pub fn new(
        limit: Limit,
        path: impl std::fmt::Display,
        what: impl Into<String>,
        got: Option<u64>,
        max: u64,
    ) -> Self {
        LimitExceeded {
            limit,
            path: path.to_string(),
            what: what.into(),
            got,
            max,
            detail: String::new(),
            hint: Hint::RaiseLimit(limit),
        }
    }

    /// With words after the bound.
    pub fn detail(mut self, detail: impl Into<String>) -> Self {
        self.detail = detail.into();
        self
    }

    /// The message without the path: what is over the bound, the bound, the detail.
    pub fn unplaced(&self) -> String {
        format!(
            "{}, more than the limit of {}{}",
            self.what, self.max, self.detail
        )
    }

    /// The message with its advice: to raise the bound.
    pub fn text(&self) -> Text {
        self.advice(Text::new(self.to_string()))
    }

    /// [`LimitExceeded::unplaced`] with its advice (where the caller names the file).
    pub fn unplaced_text(&self) -> Text {
        self.advice(Text::new(self.unplaced()))
    }

    fn advice(&self, text: Text) -> Text {
        text.clause(" (raise it with ", self.hint.clone(), ")")
    }
}

impl From<LimitExceeded> for Error {
    fn from(e: LimitExceeded) -> Self {
        Error::LimitExceeded(Box::new(e))
    }
}

/// An [`Error`] and the [`Hint`] of its advice ([`Error::Hinted`]).
#[derive(Debug)]
pub struct Hinted {
    /// The error.
    pub error: Error,
    /// What the user can change (`None`: the advice names no fix, e.g. a refusal
    /// that no setting lifts).
    pub hint: Option<Hint>,
    /// The error's message with its advice (the message of `error` is this text
    /// as it is, advice left out); `None`: the message has no advice to spell.
    pub text: Option<Text>,
}

impl std::fmt::Display for Hinted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl std::error::Error for Hinted {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.error)
    }
}

/// A message-bearing error's message and the words around it ([`Error::frame`]).
struct Frame<'a> {
    /// The words before the message (the file, the line, the kind).
    before: String,
    /// The message, as it is (its advice, if any, left out).
    message: std::borrow::Cow<'a, str>,
    /// The words after it.
    after: String,
}

impl<'a> Frame<'a> {
    fn new(before: String, message: &'a str, after: String) -> Self {
        Frame {
            before,
            message: std::borrow::Cow::Borrowed(message),
            after,
        }
    }
}

/// `file:line: `, before the message of an error on one line of a file.
fn line_prefix(file: &str, line: impl std::fmt::Display) -> String {
    format!("{file}:{line}: ")
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl std::fmt::Display, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_string(),
            source,
        }
    }

    /// This error with the hint of its advice ([`Error::Hinted`]).
    pub fn with_hint(self, hint: Hint) -> Self {
        Error::Hinted(Box::new(Hinted {
            error: self,
            hint: Some(hint),
            text: None,
        }))
    }

    /// This error with the hint of its advice and its message as `text`: the
    /// message shows `text` as it is (advice left out), [`Error::spelled`] with
    /// the advice. (An error with no message of its own keeps it.)
    pub fn advised(self, hint: Hint, text: Text) -> Self {
        self.worded(Some(hint), text)
    }

    /// [`Error::advised`] with no hint to match on: advice that names a setting
    /// without being the fix (e.g. "not even with --force"), or the text of other
    /// errors quoted in this one. A text without advice is the plain message.
    pub fn with_text(self, text: Text) -> Self {
        self.worded(None, text)
    }

    fn worded(mut self, hint: Option<Hint>, text: Text) -> Self {
        self.set_message(text.to_string());
        if hint.is_none() && text.hints().is_empty() {
            // Nothing to spell: the error as it is.
            return self;
        }
        Error::Hinted(Box::new(Hinted {
            error: self,
            hint,
            text: Some(text),
        }))
    }

    /// The error as a program prints it: its message with the advice, every hint
    /// spelled by `speller` (the [`std::fmt::Display`] of the error leaves the
    /// advice out).
    pub fn spelled(&self, speller: Speller) -> String {
        self.text().spell(speller)
    }

    /// The error's whole message as a [`Text`]: shown as it is, the error's
    /// [`std::fmt::Display`]; spelled, with its advice. For a report that keeps
    /// the text of an error (a file that could not be read, and why).
    pub fn text(&self) -> Text {
        match self {
            Error::Hinted(h) => match (&h.text, h.error.frame()) {
                // The message with its advice, in the words around it.
                (Some(t), Some(frame)) => {
                    Text::new(frame.before).append(t.clone()).plain(frame.after)
                }
                _ => h.error.text(),
            },
            Error::LimitExceeded(l) => l.text(),
            e => Text::new(e.to_string()),
        }
    }

    /// The words around the message of a variant that holds one (its
    /// [`std::fmt::Display`] is made of them, written here once); `None` for a
    /// variant without one.
    fn frame(&self) -> Option<Frame<'_>> {
        let frame = Frame::new;
        Some(match self {
            Error::NotARelease { path, reason } => frame(
                format!("{path}: not a Bengal-HP_RU release: "),
                reason,
                String::new(),
            ),
            Error::Zip { path, message, .. } => {
                frame(format!("{path}: bad zip archive: "), message, String::new())
            }
            Error::Npz { path, message } => frame(
                format!("{path}: cannot read annotation: "),
                message,
                String::new(),
            ),
            Error::Schema {
                path,
                message,
                found,
            } => frame(
                format!("{path}: "),
                message,
                format!("\nkeys found:\n{found}"),
            ),
            Error::Csv {
                path,
                line,
                message,
            } => frame(
                format!(
                    "{path}{}: ",
                    line.map(|l| format!(":{l}")).unwrap_or_default()
                ),
                message,
                String::new(),
            ),
            Error::MissingColumn {
                path,
                wanted,
                header,
            } => frame(
                format!("{path}: no "),
                wanted,
                format!(" column found (header: {})", header.join(", ")),
            ),
            Error::Image { path, message } => {
                frame(format!("{path}: image: "), message, String::new())
            }
            Error::Predictions {
                path,
                line,
                message,
            } => frame(line_prefix(path, line), message, String::new()),
            Error::PredictionProblems { path, count, lines } => Frame {
                before: format!("{path}: {count} problems:\n"),
                message: std::borrow::Cow::Owned(lines.join("\n")),
                after: String::new(),
            },
            Error::Output { path, message } => frame(format!("{path}: "), message, String::new()),
            Error::Refused { message, .. } | Error::Options(OptionError::Argument(message)) => {
                frame(String::new(), message, String::new())
            }
            Error::Manifest(ManifestError::Line {
                file,
                line,
                message,
            }) => frame(line_prefix(file, *line), message, String::new()),
            Error::Hinted(h) => return h.error.frame(),
            _ => return None,
        })
    }

    /// The message of a variant that holds one, in its words ([`Error::frame`]).
    fn framed(&self) -> String {
        match self.frame() {
            Some(Frame {
                before,
                message,
                after,
            }) => format!("{before}{message}{after}"),
            None => String::new(),
        }
    }

    /// Puts `message` in the field that holds the variant's message (the lines of
    /// [`Error::PredictionProblems`], one per line); false for a variant without one.
    fn set_message(&mut self, message: String) -> bool {
        if let Error::PredictionProblems { lines, .. } = self {
            *lines = message.split('\n').map(str::to_string).collect();
            return true;
        }
        match self.message_mut() {
            Some(m) => {
                *m = message;
                true
            }
            None => false,
        }
    }

    /// The field that holds the variant's message (the reason, the wanted column).
    fn message_mut(&mut self) -> Option<&mut String> {
        match self {
            Error::NotARelease { reason, .. } => Some(reason),
            Error::Zip { message, .. }
            | Error::Npz { message, .. }
            | Error::Schema { message, .. }
            | Error::Csv { message, .. }
            | Error::Image { message, .. }
            | Error::Predictions { message, .. }
            | Error::Output { message, .. } => Some(message),
            Error::MissingColumn { wanted, .. } => Some(wanted),
            Error::Refused { message, .. }
            | Error::Options(OptionError::Argument(message))
            | Error::Manifest(ManifestError::Line { message, .. }) => Some(message),
            Error::Hinted(h) => h.error.message_mut(),
            Error::Io { .. }
            | Error::PredictionProblems { .. }
            | Error::Decode { .. }
            | Error::Pnp(_)
            | Error::Options(_)
            | Error::Listing(_)
            | Error::Eval(_)
            | Error::Review(_)
            | Error::Export(_)
            | Error::Config(_)
            | Error::Manifest(_)
            | Error::Synth(_)
            | Error::Encode { .. }
            | Error::LimitExceeded(_)
            | Error::Interrupted
            | Error::Internal(_) => None,
        }
    }

    /// The hint of this error's advice, if it has one.
    pub fn hint(&self) -> Option<&Hint> {
        match self {
            Error::Hinted(h) => h.hint.as_ref().or_else(|| h.error.hint()),
            Error::LimitExceeded(l) => Some(&l.hint),
            _ => None,
        }
    }

    /// The error under its hints: the variant to match on.
    pub fn unhinted(&self) -> &Error {
        match self {
            Error::Hinted(h) => h.error.unhinted(),
            e => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_argument_error_takes_the_text_it_is_given() {
        // The Python binding words the labels' errors this way: the message is
        // the text, and the advice stays a hint (found by its pytest).
        let e: Error = OptionError::Argument(String::new()).into();
        let e = e.with_text(hint::Text::new("the labels: too many rows"));
        assert_eq!(e.to_string(), "the labels: too many rows");
        // Given advice, its text keeps the advice's hint (to be spelled).
        let h = hint::Hint::RaiseLimit(hint::Limit::CsvRows);
        let e: Error = OptionError::Argument(String::new()).into();
        let e = e.advised(
            h.clone(),
            hint::Text::new("the labels: too many rows").clause(" (raise ", h.clone(), ")"),
        );
        assert_eq!(e.to_string(), "the labels: too many rows");
        assert_eq!(e.text().hints(), vec![&h]);
    }

    /// The kinds word their messages as the strings they replaced did (the
    /// `format!` each site held before the kinds were typed).
    #[test]
    fn kinds_word_their_messages_as_before() {
        let cases: Vec<(Error, &str)> = vec![
            (
                OptionError::TooManyBins { width: 0.25, max: 360 }.into(),
                "bin width 0.25 gives more than 360 bins over [-90, 90]",
            ),
            (
                OptionError::DuplicateModel {
                    name: "m".into(),
                    first: "a.csv".into(),
                    second: "b.csv".into(),
                }
                .into(),
                "two models are named \"m\" (a.csv and b.csv); give them distinct names",
            ),
            (
                OptionError::NoTable {
                    name: "nope".into(),
                    tables: vec!["xy".into(), "empty".into()],
                }
                .into(),
                "no table named \"nope\" in this report; its tables are: xy, empty",
            ),
            (
                OptionError::NoImage {
                    location: "r".into(),
                    name: "a".into(),
                    folders: vec!["train/img".into(), "test/img".into()],
                }
                .into(),
                "r: no head image named \"a\" in train/img or test/img",
            ),
            (
                ReviewError::AmbiguousName {
                    location: "r".into(),
                    name: "a".into(),
                    heads: vec!["train/a.jpg".into(), "test/a.jpg".into()],
                }
                .into(),
                "r: the name \"a\" matches 2 heads (train/a.jpg, test/a.jpg); choose a split",
            ),
            (
                ReviewError::Refused {
                    count: 3,
                    problems: vec!["x".into(), "y".into()],
                }
                .into(),
                "3 correction(s) refused:\n  x\n  y",
            ),
            (
                ReviewError::NoHeadToCompare { annotator: None }.into(),
                "no head to compare: the corrections hold no kept or corrected row",
            ),
            (
                ReviewError::NoHeadToCompare {
                    annotator: Some("ann".into()),
                }
                .into(),
                "no head to compare: the corrections hold no kept or corrected row by annotator \"ann\"",
            ),
            (
                ReviewError::BadRow {
                    image: "a.jpg".into(),
                    split: "train".into(),
                    problem: CorrectionProblem::OutOfRange {
                        angle: "yaw",
                        value: 200.5,
                        max: 180.0,
                    },
                }
                .into(),
                "a.jpg (train): yaw 200.5 is out of range (-180 to 180 degrees)",
            ),
            (
                ExportError::LeftOut {
                    path: "p".into(),
                    problem: "a link".into(),
                    count: 1,
                }
                .into(),
                "p: a link; export would leave it out (1 such entry in the exported folders): \
                 replace a link by the file it names, or remove the entry (and its annotation)",
            ),
            (
                ExportError::LeftOut {
                    path: "p".into(),
                    problem: "a link".into(),
                    count: 2,
                }
                .into(),
                "p: a link; export would leave it out (2 such entries in the exported folders): \
                 replace a link by the file it names, or remove the entry (and its annotation)",
            ),
            (
                ExportError::CropBytes {
                    crops: 2,
                    size: 8,
                    bytes: 384,
                    max: 100,
                }
                .into(),
                "2 crops of 8×8 need 384 bytes, more than 100: choose a smaller size",
            ),
            (
                EvalError::NoUploader {
                    count: 4,
                    examples: vec!["a".into(), "b".into()],
                }
                .into(),
                "cluster by uploader: 4 scored image(s) have no uploader, e.g. a, b",
            ),
            (
                ConfigError::Model {
                    path: "m.json".into(),
                    problem: ModelProblem::Point {
                        index: 2,
                        value: vec![0.0, 1.5],
                    },
                }
                .into(),
                "m.json: bad model file: point 2 is [0.0, 1.5]; expected three finite numbers",
            ),
            (
                ManifestError::Line {
                    file: "s.txt".into(),
                    line: 3,
                    message: "bad".into(),
                }
                .into(),
                "s.txt:3: bad",
            ),
            (
                Error::Encode {
                    what: Encoding::Json,
                    source: "x".into(),
                },
                "x",
            ),
            (
                Error::Encode {
                    what: Encoding::Changes,
                    source: "x".into(),
                },
                "writing the changes CSV: x",
            ),
            (
                SynthError::Layout {
                    targets: "T".into(),
                    why: "why",
                }
                .into(),
                "synth: cannot lay out T: why",
            ),
        ];
        for (e, words) in cases {
            assert_eq!(e.to_string(), words);
        }
        assert_eq!(
            FilterError::UnknownReview { filter: "x".into() }.to_string(),
            "unknown filter \"x\" (expected all, disagreement, disagreement:DEG, yaw:LO:HI \
             such as yaw:45:90 or yaw::-60, or images:A,B,...)"
        );
    }

    /// An advised refusal keeps its advice through [`Error::text`], and a zip
    /// error its zip crate source.
    #[test]
    fn refusals_keep_advice_and_zip_errors_their_source() {
        let text = Text::new("a figure resolution of 20 dpi is outside 50..=600").clause(
            " (",
            Hint::Dpi,
            ")",
        );
        let e = Error::Refused {
            kind: Refusal::Dpi,
            message: String::new(),
        }
        .advised(Hint::Dpi, text.clone());
        assert_eq!(
            e.to_string(),
            "a figure resolution of 20 dpi is outside 50..=600"
        );
        assert_eq!(e.hint(), Some(&Hint::Dpi));
        assert_eq!(e.text().to_string(), text.to_string());
        assert_eq!(e.text().hints().len(), 1);
        assert!(matches!(
            e.unhinted(),
            Error::Refused {
                kind: Refusal::Dpi,
                ..
            }
        ));
        let z = Error::Zip {
            path: "a.zip".into(),
            message: "entry #0: specified file not found in archive".into(),
            source: Some(zip::result::ZipError::FileNotFound),
        };
        assert!(std::error::Error::source(&z)
            .and_then(|s| s.downcast_ref::<zip::result::ZipError>())
            .is_some());
        assert_eq!(
            z.to_string(),
            "a.zip: bad zip archive: entry #0: specified file not found in archive"
        );
    }
}
