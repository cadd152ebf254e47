//! Exporting a release into the layouts public head-pose training code reads:
//! a [`table`] (CSV / JSONL), a Hugging Face [`imagefolder`], the 300W-LP layout
//! ([`w300lp`]: `.jpg` + MATLAB `.mat` per image) and FSA-Net's preprocessed
//! `.npz` ([`fsanet`]).
//!
//! Every format is written into a temporary folder beside the output and renamed
//! into place at the end ([`Staging`]), so an interrupted export leaves no
//! partial output. The release is never written to: an output inside it (or
//! holding it) is refused.
//!
//! (About 870 lines besides its tests: the plan, the checks every format shares
//! and the run; each format is its own module and [`exporter`] implementation.)

pub mod crops;
pub(crate) mod exporter;
pub mod fsanet;
pub(crate) mod imagefolder;
pub(crate) mod mat5;
pub(crate) mod place;
pub(crate) mod staging;
pub(crate) mod table;
pub mod w300lp;

pub use place::{LinkMode, Placed};
pub(crate) use staging::Staging;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, OptionError, Result};
use crate::release::link::SourceIndex;
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::{BBox, Split};

pub use crate::vocab::TableFormat;

pub use crate::vocab::Target;

impl Target {
    /// The name `--to` takes.
    pub fn name(self) -> &'static str {
        exporter::exporter(self).name()
    }
}

/// Which angles to negate on the way into a format whose sign convention differs.
pub use crate::vocab::pose::Negate;

impl Negate {
    fn apply(self, r: &Record) -> (f64, f64, f64) {
        let s = |neg: bool, v: f64| if neg { -v } else { v };
        (
            s(self.pitch, r.pitch),
            s(self.yaw, r.yaw),
            s(self.roll, r.roll),
        )
    }
}

/// How to export.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// The format.
    pub target: Target,
    /// The splits to export, in order.
    pub splits: Vec<Split>,
    /// Replace an existing non-empty output folder.
    pub force: bool,
    /// Angles to negate (300W-LP and FSA-Net only).
    pub negate: Negate,
    /// The side of FSA-Net's square crops, in pixels.
    pub size: u32,
    /// FSA-Net's crop margin: each side of the face box grows by this fraction
    /// of the box's width (left, right) or height (top, bottom).
    pub margin: f64,
    /// How images reach the output (image formats from a release folder).
    pub link: LinkMode,
    /// Leave out heads with any |angle| above this many degrees (listed in
    /// [`LEFT_OUT_FILE`]); `None` keeps every head. [`default_max_abs_angle`]
    /// gives each format's default.
    pub max_abs_angle: Option<f64>,
    /// The channel order of fsanet-npz's crops.
    pub channels: fsanet::Channels,
    /// How the dataset card (imagefolder's README) spells the command that made
    /// it (see [`crate::error::hint`]); none: the card leaves it out.
    pub spelling: crate::error::hint::Spelling,
    /// Checked between files: once set, the export stops and its staged
    /// output is removed ([`crate::output::interrupted_error`]).
    pub cancel: crate::output::Cancel,
}

/// The range Hopenet's 66 bins cover, and 6DRepNet's and FSA-Net's training
/// lists keep: |angle| <= 99°.
pub(crate) const HOPENET_RANGE: f64 = 99.0;

/// The file listing the heads an export left out (by [`ExportOptions::max_abs_angle`]).
pub(crate) const LEFT_OUT_FILE: &str = "left_out.csv";

/// Each format's default angle bound: ±99° for 300W-LP (its training code bins
/// over [−99°, 99°], and a head beyond falls outside every bin), none for the others.
pub fn default_max_abs_angle(target: Target) -> Option<f64> {
    exporter::exporter(target).default_max_abs_angle()
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            target: Target::Table(TableFormat::Csv),
            splits: Split::ALL.to_vec(),
            force: false,
            negate: Negate::default(),
            size: fsanet::DEFAULT_SIZE,
            margin: fsanet::DEFAULT_MARGIN,
            link: LinkMode::Copy,
            max_abs_angle: None,
            channels: fsanet::Channels::Bgr,
            spelling: crate::error::hint::Spelling::default(),
            cancel: crate::output::Cancel::default(),
        }
    }
}

/// One head image's labels, as every format writes them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// The split.
    pub split: Split,
    /// The image file name.
    pub image: String,
    /// The image's path relative to the release root.
    pub image_path: String,
    /// Yaw, degrees.
    pub yaw: f64,
    /// Pitch, degrees.
    pub pitch: f64,
    /// Roll, degrees.
    pub roll: f64,
    /// The face box (corners, pixels), when the release stores one.
    pub bbox: Option<BBox>,
    /// The 68 landmarks (x, y), pixels.
    pub landmarks: Vec<[f64; 2]>,
    /// The source image's file name (the metadata row the head links to).
    pub source_file: Option<String>,
    /// The source's uploader.
    pub uploader: Option<String>,
    /// The source's licence.
    pub license: Option<String>,
    /// The source's attribution.
    pub attribution: Option<String>,
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportSummary {
    /// The format.
    pub target: &'static str,
    /// The output folder.
    pub out: String,
    /// Head images exported per split, in the order exported.
    pub counts: Vec<(Split, usize)>,
    /// Images linked to the release's files (`LinkMode::Hard` / `Symlink`).
    pub linked: usize,
    /// Images copied (or extracted from a zip).
    pub copied: usize,
    /// Images written as copy-on-write clones of the release's files.
    pub cloned: usize,
    /// Heads left out by the angle bound, and the bound.
    pub left_out: usize,
    /// The bound applied, degrees.
    pub max_abs_angle: Option<f64>,
    /// Where the heads left out are listed (inside the output), when any were.
    pub left_out_list: Option<String>,
    /// Head images with no (or no unique) source row in the metadata: their
    /// source, uploader, licence and attribution fields are empty.
    pub unlinked: usize,
    /// How the notes spell their advice ([`ExportOptions::spelling`]).
    #[serde(skip)]
    pub spelling: crate::error::hint::Spelling,
}

impl ExportSummary {
    /// The one line that says what was exported (the CLI prints it on stdout):
    /// the counts per split, the folder and the format, and how the images were
    /// placed.
    pub fn result_line(&self) -> String {
        let counts: Vec<String> = self
            .counts
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        let total: usize = self.counts.iter().map(|(_, n)| n).sum();
        let mut line = format!(
            "exported {total} head images ({}) to {} as {}",
            counts.join(", "),
            self.out,
            self.target
        );
        if self.linked + self.copied + self.cloned > 0 {
            line.push_str(&format!(
                "; images: {} copied, {} cloned (copy-on-write), {} linked",
                self.copied, self.cloned, self.linked
            ));
        }
        line
    }
}

/// An export's summary is a report like every command's: its counts as a table,
/// its notes the heads left out by the angle bound and the heads without a
/// source row.
impl crate::render::Report for ExportSummary {
    fn tables(&self) -> Vec<crate::render::Table> {
        let mut t = crate::render::TableData::new(Some("Exported"), ["split", "head_images"])
            .named("counts");
        for (split, n) in &self.counts {
            t.push([split.to_string(), n.to_string()]);
        }
        vec![t.into()]
    }

    fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if let Some(b) = self.max_abs_angle {
            notes.push(match &self.left_out_list {
                Some(list) => self.spelling.text(
                    &crate::error::hint::Text::new(format!(
                        "note: left out {} head{} with an angle beyond ±{b}° (listed in {})",
                        self.left_out,
                        if self.left_out == 1 { "" } else { "s" },
                        Path::new(&self.out).join(list).display()
                    ))
                    .clause(
                        "; ",
                        crate::error::hint::Hint::KeepAllAngles,
                        " keeps them",
                    ),
                ),
                None => format!("note: no head has an angle beyond ±{b}°; none left out"),
            });
        }
        if self.unlinked > 0 {
            notes.push(format!(
                "note: {} head images link to no single source row; their source, uploader, \
                 licence and attribution fields are empty",
                self.unlinked
            ));
        }
        notes
    }
}

/// The progress units [`export`] reports in all: one per head image read, and
/// one more per image written for the formats that write images.
pub(crate) fn export_len(release: &Release, options: &ExportOptions) -> u64 {
    let n: usize = options
        .splits
        .iter()
        .map(|&s| release.files(s).images.len())
        .sum();
    n as u64 * exporter::exporter(options.target).units_per_head()
}

/// The error the loops return once the run is cancelled; [`export`] reports it as
/// [`crate::output::interrupted_error`].
fn interrupted() -> Error {
    crate::error::ExportError::Interrupted.into()
}

/// The Unicode line boundaries Python's `str.splitlines` splits on (the
/// loaders read their file lists with it), beyond `\n` and `\r`.
pub(crate) const LINE_BOUNDARIES: [char; 10] = [
    '\n', '\r', '\u{0b}', '\u{0c}', '\u{1c}', '\u{1d}', '\u{1e}', '\u{85}', '\u{2028}', '\u{2029}',
];

/// The first line boundary in `name` ([`LINE_BOUNDARIES`]), if any.
pub(crate) fn line_boundary_in(name: &str) -> Option<char> {
    name.chars().find(|c| LINE_BOUNDARIES.contains(c))
}

/// Refuses an image whose name holds a line boundary, for the formats that
/// write names into a list (`table`, `imagefolder`, `300w-lp`): a loader
/// splitting its list by lines would read two names, neither a file.
fn names_one_line_or_fail(release: &Release, splits: &[Split]) -> Result<()> {
    for &split in splits {
        for image in &release.files(split).images {
            if let Some(c) = line_boundary_in(image) {
                return Err(Error::Image {
                    path: crate::render::escape(
                        &release.display(&release.image_path(split, image)),
                    ),
                    message: format!(
                        "the name holds the line boundary U+{:04X}; a training list read by lines \
                         (Python's splitlines) would split it in two: rename the image and its \
                         annotation",
                        c as u32
                    ),
                });
            }
        }
    }
    Ok(())
}

/// True when any of the record's angles is beyond `bound` in absolute value.
fn beyond(r: &Record, bound: f64) -> bool {
    [r.yaw, r.pitch, r.roll].iter().any(|a| a.abs() > bound)
}

/// The list of heads left out: `split,image,yaw,pitch,roll`.
fn left_out_csv(records: &[&Record]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let err = |e: csv::Error| Error::Encode {
        what: crate::error::Encoding::Csv,
        source: Box::new(e),
    };
    w.write_record(["split", "image", "yaw", "pitch", "roll"])
        .map_err(err)?;
    for r in records {
        w.write_record([
            r.split.name().to_string(),
            r.image_path.clone(),
            r.yaw.to_string(),
            r.pitch.to_string(),
            r.roll.to_string(),
        ])
        .map_err(err)?;
    }
    w.into_inner().map_err(|e| Error::Encode {
        what: crate::error::Encoding::Csv,
        source: Box::new(e),
    })
}

/// Exports `release` into `out`; `progress` is told the total ([`export_len`])
/// and each unit done. Once [`ExportOptions::cancel`] is set it stops and the
/// staged output is removed.
pub fn export(
    release: &Release,
    out: &Path,
    options: &ExportOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<ExportSummary> {
    let r = export_staged(release, out, options, progress);
    options.cancel.check(out)?;
    r
}

fn export_staged(
    release: &Release,
    out: &Path,
    options: &ExportOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<ExportSummary> {
    if options.splits.is_empty() {
        return Err(OptionError::NoSplit.into());
    }
    if let Some(b) = options.max_abs_angle {
        if !(b.is_finite() && b >= 0.0) {
            return Err(OptionError::AngleBound { bound: b }.into());
        }
    }
    let format = exporter::exporter(options.target);
    if options.link != LinkMode::Copy && (!format.places_images() || release.is_zip()) {
        return Err(OptionError::LinkNeedsImages.into());
    }
    complete_or_fail(release, &options.splits)?;
    if format.writes_names() {
        names_one_line_or_fail(release, &options.splits)?;
    }
    let staging = Staging::new(release, out, options.force)?;
    let tmp = staging.path().to_path_buf();
    fill(release, out, options, progress, staging)
        .map_err(|e| crate::output::name_target(&tmp, out, e))
}

/// [`export_staged`] once the staging folder is made: every file written
/// into it, then the folder moved into place. An error may name a file in the
/// staging folder; the caller names it under `out`.
fn fill(
    release: &Release,
    out: &Path,
    options: &ExportOptions,
    progress: &dyn crate::vocab::progress::Progress,
    staging: Staging,
) -> Result<ExportSummary> {
    progress.total(export_len(release, options));
    // The image formats place their images (found in the listing, not in the
    // labels) while the labels are read: the two passes share the threads.
    let format = exporter::exporter(options.target);
    let plan = format.plan(release, staging.path(), &options.splits)?;
    let ((_, all), placed) = match &plan {
        Some(plan) => {
            // The plausibility check (a sample of heads read again) runs
            // beside the placement too, rather than after it.
            let (records, placed) = rayon::join(
                || read_checked(release, &options.splits, progress, &options.cancel),
                || place_images(release, plan, options.link, progress, &options.cancel),
            );
            // A label error first: it names the annotation file.
            (records?, placed?)
        }
        None => (
            read_checked(release, &options.splits, progress, &options.cancel)?,
            Placed::default(),
        ),
    };
    // The angle bound: heads beyond it are left out (their placed images removed).
    let (records, left): (Vec<Record>, Vec<Record>) = match options.max_abs_angle {
        Some(b) => all.into_iter().partition(|r| !beyond(r, b)),
        None => (all, Vec::new()),
    };
    if let Some(plan) = &plan {
        let gone: std::collections::HashSet<(Split, &str)> =
            left.iter().map(|r| (r.split, r.image.as_str())).collect();
        for (split, image, dst) in &plan.images {
            if gone.contains(&(*split, image.as_str())) {
                std::fs::remove_file(dst).map_err(|e| Error::io(dst.display(), e))?;
            }
        }
    }
    let left_out_list = if left.is_empty() {
        None
    } else {
        let refs: Vec<&Record> = left.iter().collect();
        write_file(&staging.path().join(LEFT_OUT_FILE), &left_out_csv(&refs)?)?;
        Some(LEFT_OUT_FILE.to_string())
    };
    format.write(&exporter::Written {
        release,
        dir: staging.path(),
        records: &records,
        left_out: left.len(),
        options,
        progress,
    })?;
    options.cancel.check(out)?;
    let out_name = staging.finish()?;
    Ok(ExportSummary {
        target: options.target.name(),
        out: out_name,
        counts: options
            .splits
            .iter()
            .map(|&s| (s, records.iter().filter(|r| r.split == s).count()))
            .collect(),
        linked: placed.linked.load(Ordering::Relaxed),
        copied: placed.copied.load(Ordering::Relaxed),
        cloned: placed.cloned.load(Ordering::Relaxed),
        left_out: left.len(),
        max_abs_angle: options.max_abs_angle,
        left_out_list,
        unlinked: records.iter().filter(|r| r.source_file.is_none()).count(),
        spelling: options.spelling,
    })
}

fn finite_or_fail(path: &dyn Fn() -> String, what: &str, v: &[f64]) -> Result<()> {
    match v.iter().find(|x| !x.is_finite()) {
        None => Ok(()),
        Some(x) => Err(Error::Npz {
            path: path(),
            message: format!("{what} holds {x}; a training label must be a finite number"),
        }),
    }
}

/// Refuses annotations that look misread (angles in radians read as degrees,
/// normalised landmarks read as pixels, inverted boxes: the failures of
/// [`crate::commands::verify::plausible::release_findings`], the check stats, show,
/// rederive and eval make): exported, they would be wrong training labels.
/// Each sampled head is read by `sample_of` (the annotation files export has
/// read already), as [`crate::commands::verify::plausible::release_findings`] would.
fn plausible_or_fail(
    release: &Release,
    schema: &Schema,
    sample_of: &(dyn Fn(Split, &str) -> Option<crate::sample::Sample> + Sync),
) -> Result<()> {
    let failed =
        crate::commands::verify::plausible::release_findings_with(release, schema, sample_of)
            .into_iter()
            .find(|f| f.status == crate::commands::verify::Status::Fail);
    match failed {
        None => Ok(()),
        Some(f) => Err(Error::Refused {
            kind: crate::error::Refusal::Misread,
            message: String::new(),
        }
        .advised(
            f.hint,
            crate::error::hint::Text::new(format!(
                "{}: the labels look misread, so export would write wrong ones: ",
                release.location()
            ))
            .append(f.text),
        )),
    }
}

/// Refuses a release that would export fewer head images than it holds
/// without saying so: an entry the listing left out (a symbolic link leaving
/// the release, a link loop, a FIFO…) or an annotation file of an exported
/// split with no image beside it. (An image without an annotation fails when
/// its labels are read.)
pub fn complete_or_fail(release: &Release, splits: &[Split]) -> Result<()> {
    // Only entries in the exported splits' image and annotation folders matter.
    let folders: Vec<&str> = splits
        .iter()
        .flat_map(|&s| {
            [
                crate::release::layout::images_dir(s),
                crate::release::layout::npz_dir(s),
            ]
        })
        .collect();
    let issues: Vec<_> = release
        .listing_issues()
        .iter()
        .filter(|i| folders.iter().any(|f| i.path.contains(f)))
        .collect();
    if let Some(i) = issues.first() {
        return Err(crate::error::ExportError::LeftOut {
            path: i.path.clone(),
            problem: i.problem.clone(),
            count: issues.len(),
        }
        .into());
    }
    for &split in splits {
        let files = release.files(split);
        let mut paired = vec![false; files.npz.len()];
        for image in &files.images {
            if let Some(i) = release.npz_index_for(split, image) {
                paired[i] = true;
            }
        }
        let orphans: Vec<&String> = files
            .npz
            .iter()
            .zip(&paired)
            .filter(|(_, p)| !**p)
            .map(|(n, _)| n)
            .collect();
        if let Some(n) = orphans.first() {
            return Err(Error::Npz {
                path: release.display(&release.npz_path(split, n)),
                message: format!(
                    "no head image with its name in {} ({} annotation file{} without an \
                     image); export would leave its labels out: restore the image or remove \
                     the annotation",
                    crate::release::layout::images_dir(split),
                    orphans.len(),
                    if orphans.len() == 1 { "" } else { "s" }
                ),
            });
        }
    }
    Ok(())
}

/// Arrays of at most this many elements keep their values in the one pass of
/// [`read_records`]: 68 landmarks with x, y, z (204) and every smaller label.
const LABEL_VALUES_UP_TO: usize = 1024;

/// Detects the schema and reads every head image's labels ([`records`]) in one
/// pass over the annotation files: each is read once, its array headers
/// surveyed for [`Release::detect_schema_from`] and its small arrays' values
/// kept for the labels. The mesh is not read (no format exports it). A file
/// whose label arrays were not all decoded in that pass (an array over
/// [`LABEL_VALUES_UP_TO`] elements, or a file that could not be read) is read
/// again on its own, which also gives its error.
pub fn read_records(
    release: &Release,
    splits: &[Split],
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<(Schema, Vec<Record>)> {
    read_records_with(release, splits, progress, &crate::output::Cancel::default())
}

/// [`read_records`], stopping between files once `cancel` is set.
fn read_records_with(
    release: &Release,
    splits: &[Split],
    progress: &dyn crate::vocab::progress::Progress,
    cancel: &crate::output::Cancel,
) -> Result<(Schema, Vec<Record>)> {
    read_records_checked(release, splits, progress, cancel, false)
}

/// [`read_records_with`], then the plausibility check ([`plausible_or_fail`]),
/// which takes its sample of heads from the same one read of each file.
fn read_checked(
    release: &Release,
    splits: &[Split],
    progress: &dyn crate::vocab::progress::Progress,
    cancel: &crate::output::Cancel,
) -> Result<(Schema, Vec<Record>)> {
    read_records_checked(release, splits, progress, cancel, true)
}

fn read_records_checked(
    release: &Release,
    splits: &[Split],
    progress: &dyn crate::vocab::progress::Progress,
    cancel: &crate::output::Cancel,
    check: bool,
) -> Result<(Schema, Vec<Record>)> {
    // The plausibility check's sample is read whole (its mesh too, which the
    // check looks at), every other file only up to the labels' sizes.
    let sampled: std::collections::HashSet<(Split, usize)> = if check {
        crate::commands::verify::plausible::sampled_heads(release)
            .into_iter()
            .filter_map(|(split, image)| Some((split, release.npz_index_for(split, image)?)))
            .collect()
    } else {
        Default::default()
    };
    let read = crate::release::survey::read_all_npz_with(release, &|split, i| {
        if sampled.contains(&(split, i)) {
            usize::MAX
        } else {
            LABEL_VALUES_UP_TO
        }
    });
    let schema = release.detect_schema_from(release.survey_from(&read))?;
    let labels = Schema {
        mesh: None,
        ..schema.clone()
    };
    let test_at = read
        .iter()
        .position(|((s, _), _)| *s == Split::Test)
        .unwrap_or(read.len());
    let arrays_of = |split: Split, i: usize| -> Option<&[crate::release::npz::NpyArray]> {
        let at = match split {
            Split::Train => i,
            Split::Test => test_at + i,
        };
        match read.get(at) {
            Some(((s, j), Ok(a))) if *s == split && *j == i => Some(a.as_slice()),
            _ => None,
        }
    };
    // A head's sample under `schema` from the one read, where every array
    // the schema names was decoded in it; else read on its own.
    let sample = |split: Split, image: &str, schema: &Schema| -> Result<crate::sample::Sample> {
        let i = release.npz_index_for(split, image);
        if let Some((i, arrays)) = i.and_then(|i| Some((i, arrays_of(split, i)?))) {
            let keys = schema.keys();
            let decoded = keys.iter().all(|k| {
                arrays
                    .iter()
                    .filter(|a| a.name == *k)
                    .all(|a| a.values.is_some())
            });
            if decoded {
                let npz = &release.files(split).npz[i];
                return release.sample_from_arrays(split, image, npz, arrays, schema);
            }
        }
        release.sample(split, image, schema)
    };
    let records = records_with(release, splits, progress, cancel, &|split, image| {
        sample(split, image, &labels)
    })?;
    if check {
        plausible_or_fail(release, &schema, &|split, image| {
            sample(split, image, &schema).ok()
        })?;
    }
    Ok((schema, records))
}

/// Reads every head image's labels and links it to its source row, splits in
/// the order given and images in name order. A head image without a stored
/// pose, without 68 landmarks, or with a value that is not finite fails the
/// whole export (its file is named). Each annotation file is read on its own
/// under `schema`; [`read_records`] also detects the schema, in the same pass.
pub fn records(
    release: &Release,
    schema: &Schema,
    splits: &[Split],
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<Vec<Record>> {
    let never = crate::output::Cancel::default();
    records_with(release, splits, progress, &never, &|split, image| {
        release.sample(split, image, schema)
    })
}

fn records_with(
    release: &Release,
    splits: &[Split],
    progress: &dyn crate::vocab::progress::Progress,
    cancel: &crate::output::Cancel,
    sample: &(dyn Fn(Split, &str) -> Result<crate::sample::Sample> + Sync),
) -> Result<Vec<Record>> {
    let meta = [
        release.metadata(Split::Train)?.records,
        release.metadata(Split::Test)?.records,
    ];
    let index = SourceIndex::new(&meta);
    let mut out = Vec::new();
    for &split in splits {
        let images = &release.files(split).images;
        let part: Vec<Record> = images
            .par_iter()
            .map(|image| {
                if cancel.is_cancelled() || progress.stopped() {
                    return Err(interrupted());
                }
                let s = sample(split, image)?;
                let path = || release.display(&release.npz_path(split, &s.npz));
                let a = s.annotation;
                let pose = a.pose.ok_or_else(|| {
                    Error::Npz {
                        path: path(),
                        message: String::new(),
                    }
                    .advised(
                        crate::error::hint::Hint::NameKey(
                            crate::release::schema::KeyRole::AngleVector,
                        ),
                        crate::error::hint::Text::new(
                            "no stored pose (yaw, pitch, roll) to export",
                        )
                        .angle_keys("; name its keys with ", ""),
                    )
                })?;
                if a.landmarks.len() != 68 {
                    return Err(Error::Npz {
                        path: path(),
                        message: format!(
                            "{} landmarks; the export formats need the 68 iBUG points",
                            a.landmarks.len()
                        ),
                    });
                }
                finite_or_fail(&path, "the pose", &[pose.yaw, pose.pitch, pose.roll])?;
                let lm: Vec<[f64; 2]> = a.landmarks.iter().map(|p| [p[0], p[1]]).collect();
                finite_or_fail(&path, "a landmark", lm.as_flattened())?;
                if let Some(b) = a.bbox {
                    finite_or_fail(&path, "the face box", &[b.x1, b.y1, b.x2, b.y2])?;
                }
                let src = index.source_of(image);
                progress.inc(1);
                Ok(Record {
                    split,
                    image: image.clone(),
                    image_path: release.image_path(split, image),
                    yaw: pose.yaw,
                    pitch: pose.pitch,
                    roll: pose.roll,
                    bbox: a.bbox,
                    landmarks: lm,
                    source_file: src.map(|r| r.file.clone()),
                    uploader: src.and_then(|r| r.uploader.clone()),
                    license: src.and_then(|r| r.license.clone()),
                    attribution: src.and_then(|r| r.artist.clone()),
                })
            })
            .collect::<Result<_>>()?;
        out.extend(part);
    }
    Ok(out)
}

/// Puts one image of the release at `dst`: from a folder, a copy (or clone)
/// of the file opened once ([`place::place_file`]), or the link `mode` asks
/// for; from a zip, the entry's bytes.
fn place_image(
    release: &Release,
    root: Option<&place::ReleaseDir>,
    split: Split,
    image: &str,
    dst: &Path,
    mode: LinkMode,
    placed: &Placed,
) -> Result<()> {
    let rel = release.image_path(split, image);
    if let Some(dir) = root {
        let src = format!("{}{rel}", release.root_prefix());
        return place::place_file(dir, Path::new(&src), dst, mode, placed);
    }
    let bytes = release.read(&rel)?;
    let mut f = std::fs::File::create_new(dst).map_err(|e| Error::io(dst.display(), e))?;
    std::io::Write::write_all(&mut f, &bytes).map_err(|e| Error::io(dst.display(), e))?;
    placed.copied.fetch_add(1, Ordering::Relaxed);
    Ok(())
}

/// Where each exported head image goes: `(split, image name, destination)`,
/// splits in the order exported and images in name order.
#[derive(Debug, Default)]
pub struct ImagePlan {
    images: Vec<(Split, String, PathBuf)>,
}

impl ImagePlan {
    /// A plan placing every image of `splits` at `dst(split, image)`.
    fn new(
        release: &Release,
        splits: &[Split],
        dst: impl Fn(Split, &str) -> Result<PathBuf>,
    ) -> Result<Self> {
        let mut images = Vec::new();
        for &split in splits {
            for image in &release.files(split).images {
                images.push((split, image.clone(), dst(split, image)?));
            }
        }
        Ok(Self { images })
    }
}

/// The plan's images in the order they are best read: by entry position in a
/// zip (one pass through the archive), else as planned.
fn read_order(release: &Release, plan: &ImagePlan) -> Vec<usize> {
    let mut order: Vec<usize> = (0..plan.images.len()).collect();
    if release.is_zip() {
        order.sort_by_key(|&i| {
            let (split, image, _) = &plan.images[i];
            release
                .entry(&release.image_path(*split, image))
                .and_then(|e| e.index)
                .unwrap_or(usize::MAX)
        });
    }
    order
}

/// Places every planned image, in parallel.
fn place_images(
    release: &Release,
    plan: &ImagePlan,
    mode: LinkMode,
    progress: &dyn crate::vocab::progress::Progress,
    cancel: &crate::output::Cancel,
) -> Result<Placed> {
    let placed = Placed::default();
    let root = if release.is_zip() {
        None
    } else {
        Some(place::ReleaseDir::open(Path::new(release.location()))?)
    };
    read_order(release, plan).par_iter().try_for_each(|&i| {
        if cancel.is_cancelled() {
            return Err(interrupted());
        }
        let (split, image, dst) = &plan.images[i];
        place_image(release, root.as_ref(), *split, image, dst, mode, &placed)?;
        progress.inc(1);
        Ok::<(), Error>(())
    })?;
    Ok(placed)
}

/// Creates a folder, naming it in the error.
fn mkdir(p: &Path) -> Result<()> {
    std::fs::create_dir_all(p).map_err(|e| Error::io(p.display(), e))
}

/// Writes a file, naming it in the error.
fn write_file(p: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(p, bytes).map_err(|e| Error::io(p.display(), e))
}

/// The citation of the paper, for dataset cards.
pub(crate) const CITATION: &str = "Md. Ahanaf Arif Khan, Md. Tawhidur Rahman, Sangeeta Biswas, \
Md. Iqbal Aziz Khan, Subrata Pramanik, Sanjoy Kumar Chakravarty, Bimal Kumar Pramanik. \
Bengal-HP_RU: A Dataset of Bengal People For Head Pose Estimation. \
Data: Mendeley Data, https://doi.org/10.17632/xbw9kr37jb.2";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negate_flips_only_the_named_axes() {
        let r = Record {
            split: Split::Train,
            image: "a.jpg".into(),
            image_path: "train/images_train/a.jpg".into(),
            yaw: 10.0,
            pitch: -5.0,
            roll: 2.5,
            bbox: None,
            landmarks: vec![],
            source_file: None,
            uploader: None,
            license: None,
            attribution: None,
        };
        let n = Negate {
            pitch: true,
            yaw: false,
            roll: true,
        };
        assert_eq!(n.apply(&r), (5.0, 10.0, -2.5));
        assert_eq!(Negate::default().apply(&r), (-5.0, 10.0, 2.5));
    }
}
