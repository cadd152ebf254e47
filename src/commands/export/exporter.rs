//! One export format as a type: what [`super::export`] asks of each. A new format is a
//! module with an implementation of [`Exporter`] and a variant of [`Target`] that
//! [`exporter`] maps to it; the export's own steps (checks, staging, labels, the angle
//! bound, the summary) are shared.

use std::path::Path;

use super::{fsanet, imagefolder, table, w300lp, ExportOptions, ImagePlan, Record, Target};
use crate::error::Result;
use crate::release::Release;
use crate::sample::Split;

/// What one format's files are written from.
pub(crate) struct Written<'a> {
    /// The release exported.
    pub release: &'a Release,
    /// The staging folder the files go into.
    pub dir: &'a Path,
    /// The heads exported (within the angle bound), splits in order.
    pub records: &'a [Record],
    /// How many heads the angle bound left out.
    pub left_out: usize,
    /// The export's options.
    pub options: &'a ExportOptions,
    /// Counts the images written, for the formats that write images of their own.
    pub progress: &'a dyn crate::vocab::progress::Progress,
}

/// An export format.
pub(crate) trait Exporter: Sync {
    /// The name `--to` takes.
    fn name(&self) -> &'static str;
    /// The angle bound when none is asked for (`None`: every head).
    fn default_max_abs_angle(&self) -> Option<f64> {
        None
    }
    /// Progress units per head: one for reading its labels, one more when the format
    /// writes or places an image per head.
    fn units_per_head(&self) -> u64 {
        2
    }
    /// True when the format places the release's image files themselves (copied,
    /// cloned or linked: `--link` applies).
    fn places_images(&self) -> bool {
        false
    }
    /// True when head image names are written into a list or table, so a name must
    /// be one line.
    fn writes_names(&self) -> bool {
        true
    }
    /// Where each image goes, for the formats that place images (made while the
    /// labels are read).
    fn plan(&self, release: &Release, dir: &Path, splits: &[Split]) -> Result<Option<ImagePlan>> {
        let _ = (release, dir, splits);
        Ok(None)
    }
    /// Writes the format's files into `w.dir`.
    fn write(&self, w: &Written<'_>) -> Result<()>;
}

/// `--to table`: one row per head, CSV or JSON Lines.
struct Table(crate::vocab::TableFormat);

impl Exporter for Table {
    fn name(&self) -> &'static str {
        "table"
    }
    fn units_per_head(&self) -> u64 {
        1
    }
    fn write(&self, w: &Written<'_>) -> Result<()> {
        table::write(w.dir, w.records, self.0)
    }
}

/// `--to imagefolder`: Hugging Face's layout.
struct ImageFolder;

impl Exporter for ImageFolder {
    fn name(&self) -> &'static str {
        "imagefolder"
    }
    fn places_images(&self) -> bool {
        true
    }
    fn plan(&self, release: &Release, dir: &Path, splits: &[Split]) -> Result<Option<ImagePlan>> {
        imagefolder::plan(release, dir, splits).map(Some)
    }
    fn write(&self, w: &Written<'_>) -> Result<()> {
        imagefolder::write(
            w.dir,
            w.records,
            w.options.max_abs_angle,
            w.left_out,
            w.options.spelling,
        )
    }
}

/// `--to 300w-lp`: `.jpg` + `.mat` per head and a list per split.
struct W300lp;

impl Exporter for W300lp {
    fn name(&self) -> &'static str {
        "300w-lp"
    }
    fn default_max_abs_angle(&self) -> Option<f64> {
        Some(super::HOPENET_RANGE)
    }
    fn places_images(&self) -> bool {
        true
    }
    fn plan(&self, release: &Release, dir: &Path, splits: &[Split]) -> Result<Option<ImagePlan>> {
        w300lp::plan(release, dir, splits).map(Some)
    }
    fn write(&self, w: &Written<'_>) -> Result<()> {
        w300lp::write(
            w.release,
            w.dir,
            w.records,
            &w.options.splits,
            w.options.negate,
            &w.options.cancel,
        )
    }
}

/// `--to fsanet-npz`: one `.npz` of crops per split.
struct FsaNet;

impl Exporter for FsaNet {
    fn name(&self) -> &'static str {
        "fsanet-npz"
    }
    fn writes_names(&self) -> bool {
        false
    }
    fn write(&self, w: &Written<'_>) -> Result<()> {
        fsanet::write(
            w.release,
            w.dir,
            w.records,
            &w.options.splits,
            w.options,
            w.progress,
        )
    }
}

/// The format `target` names.
pub(crate) fn exporter(target: Target) -> Box<dyn Exporter> {
    match target {
        Target::Table(format) => Box::new(Table(format)),
        Target::ImageFolder => Box::new(ImageFolder),
        Target::W300lp => Box::new(W300lp),
        Target::FsaNet => Box::new(FsaNet),
    }
}
