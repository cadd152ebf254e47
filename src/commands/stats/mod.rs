//! Dataset statistics: counts per split, the pose distribution (summaries,
//! histograms, a yaw × pitch table), image and face-box sizes, licences and
//! capture years — the numbers behind `bengal-hp stats`.
//!
//! The caller reads the release and hands over plain records
//! ([`HeadRecord`] per head image, [`SourceRecord`] per metadata row);
//! [`compute`] returns a [`StatsReport`], which serialises to JSON and renders
//! as tables through [`crate::render::render`].
//!
//! ```
//! use bengal_hp::commands::stats::{compute, HeadRecord, SourceRecord, StatsOptions};
//! use bengal_hp::{EulerAngles, Split};
//!
//! let heads = vec![HeadRecord {
//!     split: Split::Train,
//!     image: "a_0.jpg".into(),
//!     pose: Some(EulerAngles::new(5.0, -50.0, 2.0)),
//!     image_size: Some((200, 240)),
//!     bbox: None,
//!     source: Some("a.jpg".into()),
//! }];
//! let sources = vec![SourceRecord {
//!     split: Split::Train,
//!     file: "a.jpg".into(),
//!     uploader: Some("Someone".into()),
//!     license: Some("CC BY-SA 4.0".into()),
//!     capture_year: Some(2019),
//! }];
//! let report = compute(&heads, &sources, &StatsOptions::default()).unwrap();
//! assert_eq!(report.splits.train.head_images, 1);
//! assert_eq!(report.splits.all.yaw_abs_gt_45.count, 1);
//! ```

mod compute;
pub mod from_release;
pub(crate) mod histogram;
#[cfg(feature = "plot")]
pub(crate) mod select;
pub mod summary;
mod tables;

use serde::Serialize;

use crate::sample::{BBox, Split};
use crate::vocab::pose::EulerAngles;

pub use compute::compute;
pub use from_release::{release_stats, stats_inputs, MissingData, ReleaseStats, StatsInputs};
pub use histogram::{Bin, Bins};
pub use summary::{CountSummary, Summary};

/// What the statistics need to know about one head image.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadRecord {
    /// The split it belongs to.
    pub split: Split,
    /// The image file name.
    pub image: String,
    /// The stored pose, when the annotation has one.
    pub pose: Option<EulerAngles>,
    /// The image's `(width, height)` in pixels, when known.
    pub image_size: Option<(u32, u32)>,
    /// The face box, when the annotation has one.
    pub bbox: Option<BBox>,
    /// The source image file it was cropped from (matched against
    /// [`SourceRecord::file`] within the same split), when linked.
    pub source: Option<String>,
}

/// What the statistics need to know about one source image (a metadata row).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceRecord {
    /// The split whose CSV lists it.
    pub split: Split,
    /// The source file name, as the heads' [`HeadRecord::source`] name it.
    pub file: String,
    /// The Wikimedia uploader.
    pub uploader: Option<String>,
    /// The licence, as written in the CSV.
    pub license: Option<String>,
    /// The year of the original capture date.
    pub capture_year: Option<i32>,
}

/// Options of [`compute`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatsOptions {
    /// Histogram bin width in degrees (default 15).
    pub bin_width: f64,
}

impl Default for StatsOptions {
    fn default() -> Self {
        Self { bin_width: 15.0 }
    }
}

/// How many uploaders [`UploaderStats::top`] lists.
pub(crate) const TOP_UPLOADERS: usize = 10;

/// The whole `stats` report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatsReport {
    /// Train, test and both together.
    pub splits: SplitsStats,
}

/// The statistics of each split and of the whole release.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplitsStats {
    /// The training split.
    pub train: SplitStats,
    /// The test split.
    pub test: SplitStats,
    /// Both splits together.
    pub all: SplitStats,
}

impl SplitsStats {
    /// `[("train", ..), ("test", ..), ("all", ..)]`.
    pub fn named(&self) -> [(&'static str, &SplitStats); 3] {
        [
            ("train", &self.train),
            ("test", &self.test),
            ("all", &self.all),
        ]
    }
}

/// The statistics of one split (or of both).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplitStats {
    /// Head images (records given).
    pub head_images: usize,
    /// Distinct source images listed in the metadata.
    pub source_images: usize,
    /// Distinct uploaders of those source images.
    pub uploaders: usize,
    /// Yaw, pitch and roll of the stored poses.
    pub angles: Angles,
    /// Head images with |yaw| > 45°.
    pub yaw_abs_gt_45: Share,
    /// Head images with |yaw| > 60°.
    pub yaw_abs_gt_60: Share,
    /// Yaw × pitch counts on the histogram bins.
    pub yaw_pitch: JointTable,
    /// Images per uploader.
    pub images_per_uploader: UploaderStats,
    /// Head images per source image (over the listed source images, zeros included).
    pub head_images_per_source: CountSummary,
    /// Head image width, pixels.
    pub image_width: Summary,
    /// Head image height, pixels.
    pub image_height: Summary,
    /// Face box width divided by the image width.
    pub bbox_rel_width: Summary,
    /// Face box height divided by the image height.
    pub bbox_rel_height: Summary,
    /// Source images per licence, most common first (`null` = not given).
    pub licenses: Vec<LicenseCount>,
    /// Source images per capture year, oldest first (`null` = not given, last).
    pub capture_years: Vec<YearCount>,
    /// How much of the input had each field.
    pub coverage: Coverage,
}

/// Yaw, pitch and roll statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Angles {
    /// Yaw.
    pub yaw: AngleStats,
    /// Pitch.
    pub pitch: AngleStats,
    /// Roll.
    pub roll: AngleStats,
}

impl Angles {
    /// `[("yaw", ..), ("pitch", ..), ("roll", ..)]`.
    pub fn named(&self) -> [(&'static str, &AngleStats); 3] {
        [
            ("yaw", &self.yaw),
            ("pitch", &self.pitch),
            ("roll", &self.roll),
        ]
    }
}

/// One angle's summary and histogram.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AngleStats {
    /// Mean, std and percentiles (flattened into this object in JSON).
    #[serde(flatten)]
    pub summary: Summary,
    /// Underflow bin, the regular bins, overflow bin.
    pub histogram: Vec<Bin>,
}

/// A count and its share of the head images that have a pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Share {
    /// How many.
    pub count: usize,
    /// `count / heads with a pose`; `None` when none has a pose.
    pub share: Option<f64>,
}

/// Bin edges without a count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BinEdges {
    /// Lower edge; `None` for underflow.
    pub lo: Option<f64>,
    /// Upper edge; `None` for overflow.
    pub hi: Option<f64>,
}

/// A joint table of yaw (rows) and pitch (columns) on the histogram bins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointTable {
    /// The bins, the same for rows and columns (underflow first, overflow last).
    pub bins: Vec<BinEdges>,
    /// `counts[yaw_bin][pitch_bin]`.
    pub counts: Vec<Vec<u64>>,
}

/// Images per uploader.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UploaderStats {
    /// Source images per uploader.
    pub source_images: CountSummary,
    /// Head images per uploader (through the heads' source links).
    pub head_images: CountSummary,
    /// The uploaders with most head images (then most source images, then by
    /// name), at most [`TOP_UPLOADERS`].
    pub top: Vec<UploaderCount>,
}

/// One uploader's images.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UploaderCount {
    /// The uploader.
    pub uploader: String,
    /// Splits the uploader's source images are in.
    pub splits: Vec<Split>,
    /// Source images.
    pub source_images: u64,
    /// Head images cropped from them.
    pub head_images: u64,
}

/// Source images with one licence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LicenseCount {
    /// The licence; `None` when the row has none.
    pub license: Option<String>,
    /// Source images.
    pub count: u64,
}

/// Source images captured in one year.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct YearCount {
    /// The year; `None` when the row has no capture date.
    pub year: Option<i32>,
    /// Source images.
    pub count: u64,
}

/// How much of the input carried each field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Coverage {
    /// Head images with a finite stored pose.
    pub heads_with_pose: usize,
    /// Head images with a known size.
    pub heads_with_size: usize,
    /// Head images with a usable face box and size (for the relative sizes).
    pub heads_with_bbox: usize,
    /// Head images whose source is a listed source image of the same split.
    pub heads_linked: usize,
    /// Source images with an uploader.
    pub sources_with_uploader: usize,
    /// Metadata rows repeating an earlier `(split, file)`, ignored.
    pub duplicate_source_rows: usize,
}
