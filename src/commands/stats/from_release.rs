//! Reading a [`Release`] into the records [`super::compute`] needs, and the
//! `stats` report of a whole release (the statistics plus what could not be read).
//!
//! Every head image gives one [`HeadRecord`]: its stored pose and face box from
//! the paired `.npz` (under the detected schema), its size from the image
//! header, and its source image through [`Linker`]. Every metadata row gives one
//! [`SourceRecord`]. A file that cannot be read does not stop the run: the head
//! keeps the fields that could be read, and the file is listed in
//! [`StatsInputs::unreadable`].

use rayon::prelude::*;
use serde::Serialize;

use super::{compute, HeadRecord, SourceRecord, StatsOptions, StatsReport};
use crate::error::hint::{Hint, Spell, Speller, Spelling, Text};
use crate::error::Result;
use crate::release::link::SourceIndex;
use crate::release::metadata;
use crate::release::schema::{KeyRole, Schema};
use crate::release::Release;
use crate::render::{Cell, Column, Report, Table};
use crate::sample::Split;

/// What kind of file could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FileKind {
    /// A head image's `.npz` annotation (missing or unreadable).
    Annotation,
    /// A head image whose header gives no size.
    Image,
    /// A split's metadata CSV.
    Metadata,
}

impl FileKind {
    /// `annotation`, `image` or `metadata`.
    pub fn name(self) -> &'static str {
        match self {
            FileKind::Annotation => "annotation",
            FileKind::Image => "image",
            FileKind::Metadata => "metadata",
        }
    }
}

/// One file that could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Unreadable {
    /// The split it belongs to.
    pub split: Split,
    /// What it is.
    pub kind: FileKind,
    /// The file, as [`Release::display`] names it.
    pub file: String,
    /// Why it could not be read (advice left out until [`Spell::spell`]).
    pub message: String,
    /// Why it could not be read, with the advice (see [`crate::error::hint`]).
    #[serde(skip)]
    pub text: Text,
}

impl Spell for Unreadable {
    fn spell(&mut self, speller: Speller) {
        self.message = self.text.spell(speller);
    }
}

/// The records of a release, ready for [`super::compute`].
#[derive(Debug, Clone, PartialEq)]
pub struct StatsInputs {
    /// One record per head image, train first, in file-name order.
    pub heads: Vec<HeadRecord>,
    /// One record per metadata row, train first, in file order.
    pub sources: Vec<SourceRecord>,
    /// The files that could not be read, in the order met: the first
    /// [`MAX_UNREADABLE_LISTED`] (the rest counted in `unreadable_counts`).
    pub unreadable: Vec<Unreadable>,
    /// How many files of each kind could not be read (annotations, images,
    /// metadata), listed or not.
    pub unreadable_counts: [usize; 3],
}

/// The most unreadable files a stats run keeps to list: beyond it they are counted
/// only, so that a release of 200,000 bad files is summarised in bounded memory.
pub const MAX_UNREADABLE_LISTED: usize = 10_000;

/// Head images read per parallel pass (what one pass holds before its problems are
/// counted and all but the first [`MAX_UNREADABLE_LISTED`] dropped).
const CHUNK: usize = 4096;

fn kind_index(k: FileKind) -> usize {
    match k {
        FileKind::Annotation => 0,
        FileKind::Image => 1,
        FileKind::Metadata => 2,
    }
}

/// The statistics' view of a metadata row.
fn source_record(r: &metadata::SourceRecord) -> SourceRecord {
    SourceRecord {
        split: r.split,
        file: r.file().to_string(),
        uploader: r.uploader().map(str::to_string),
        license: r.license().map(str::to_string),
        capture_year: r.capture_year(),
    }
}

/// Reads both metadata CSVs; an unreadable one gives no rows and an [`Unreadable`].
pub(crate) fn read_metadata(
    release: &Release,
) -> ([Vec<metadata::SourceRecord>; 2], Vec<Unreadable>) {
    let mut problems = Vec::new();
    let recs = Split::ALL.map(|split| match release.metadata(split) {
        Ok(m) => m.records,
        Err(e) => {
            problems.push(Unreadable {
                split,
                kind: FileKind::Metadata,
                file: release.display(crate::release::layout::csv_path(split)),
                message: e.to_string(),
                text: e.text(),
            });
            Vec::new()
        }
    });
    (recs, problems)
}

/// Reads every head image of `release` (in parallel) and every metadata row.
///
/// `progress` is told the number of head images and counts each read. Never
/// fails on a bad file: see [`StatsInputs::unreadable`].
pub fn stats_inputs(
    release: &Release,
    schema: &Schema,
    progress: &dyn crate::vocab::progress::Progress,
) -> StatsInputs {
    let (recs, mut unreadable) = read_metadata(release);
    let mut unreadable_counts = [0, 0, unreadable.len()];
    let index = SourceIndex::new(&recs);
    let work: Vec<(Split, &str)> = release.images().collect();
    progress.total(work.len() as u64);
    let mut heads = Vec::with_capacity(work.len());
    for chunk in work.chunks(CHUNK) {
        let per_image: Vec<(HeadRecord, Vec<Unreadable>)> = chunk
            .par_iter()
            .map(|&(split, image)| {
                // Stopped (progress.stopped()): the rest is skipped, the result incomplete.
                (!progress.stopped()).then(|| {
                    let r = head_record(release, schema, &index, split, image);
                    progress.inc(1);
                    r
                })
            })
            .while_some()
            .collect();
        let done = per_image.len();
        for (h, problems) in per_image {
            heads.push(h);
            for p in problems {
                unreadable_counts[kind_index(p.kind)] += 1;
                if unreadable.len() < MAX_UNREADABLE_LISTED {
                    unreadable.push(p);
                }
            }
        }
        if done < chunk.len() {
            break;
        }
    }
    let sources = recs.iter().flatten().map(source_record).collect();
    StatsInputs {
        heads,
        sources,
        unreadable,
        unreadable_counts,
    }
}

fn head_record(
    release: &Release,
    schema: &Schema,
    index: &SourceIndex,
    split: Split,
    image: &str,
) -> (HeadRecord, Vec<Unreadable>) {
    let mut problems = Vec::new();
    let (pose, bbox) = match release.sample(split, image, schema) {
        Ok(s) => (s.annotation.pose, s.annotation.bbox),
        Err(e) => {
            let file = match release.npz_for(split, image) {
                Some(npz) => release.display(&release.npz_path(split, npz)),
                None => release.display(&release.image_path(split, image)),
            };
            problems.push(Unreadable {
                split,
                kind: FileKind::Annotation,
                file,
                message: e.to_string(),
                text: e.text(),
            });
            (None, None)
        }
    };
    let image_size = match release.image_size(split, image) {
        Ok(s) => Some(s),
        Err(e) => {
            problems.push(Unreadable {
                split,
                kind: FileKind::Image,
                file: release.display(&release.image_path(split, image)),
                message: e.to_string(),
                text: e.text(),
            });
            None
        }
    };
    let head = HeadRecord {
        split,
        image: image.to_string(),
        pose,
        image_size,
        bbox,
        source: index.record_of(image).map(|r| r.file().to_string()),
    };
    (head, problems)
}

/// How many files of each kind could not be read, and which.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Default)]
pub struct MissingData {
    /// Head images whose annotation is missing or unreadable.
    pub annotations: usize,
    /// Head images whose size could not be read.
    pub images: usize,
    /// Metadata CSVs that could not be read.
    pub metadata: usize,
    /// Such files, with the reason, in the order met: all of them, or the first
    /// [`MAX_UNREADABLE_LISTED`].
    pub files: Vec<Unreadable>,
    /// How many more could not be read than `files` lists (0: all are listed).
    #[serde(skip_serializing_if = "is_zero")]
    pub not_listed: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl MissingData {
    /// Counts `files` by kind.
    pub fn of(files: Vec<Unreadable>) -> Self {
        let mut counts = [0; 3];
        for f in &files {
            counts[kind_index(f.kind)] += 1;
        }
        Self::listing(files, counts)
    }

    /// `counts` (annotations, images, metadata) of which `files` lists the first.
    pub fn listing(files: Vec<Unreadable>, counts: [usize; 3]) -> Self {
        let total: usize = counts.iter().sum();
        Self {
            annotations: counts[0],
            images: counts[1],
            metadata: counts[2],
            not_listed: total.saturating_sub(files.len()),
            files,
        }
    }

    /// True when every file could be read.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}

/// The `stats` report of a release: [`StatsReport`] (its JSON keys at the top
/// level) plus `missing_data`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReleaseStats {
    /// The statistics.
    #[serde(flatten)]
    pub report: StatsReport,
    /// What could not be read.
    pub missing_data: MissingData,
    /// Signs that the annotations are misread (radians, normalised landmarks, the
    /// other box layout, another axis order), each with its fix; see
    /// [`crate::commands::verify::plausible`].
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::commands::verify::plausible::Finding>,
    /// How the notes spell their advice (see [`crate::error::hint::Spelling`]).
    #[serde(skip)]
    pub spelling: Spelling,
}

impl Spell for ReleaseStats {
    fn spell(&mut self, speller: Speller) {
        self.missing_data.files.spell(speller);
        self.warnings.spell(speller);
        self.spelling = Spelling(Some(speller));
    }
}

/// The statistics of a whole release: [`stats_inputs`] then [`compute`], with
/// the plausibility findings of the release in `warnings`
/// ([`crate::commands::verify::plausible::release_findings`]). Fails only on bad options.
pub fn release_stats(
    release: &Release,
    schema: &Schema,
    opts: &StatsOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<ReleaseStats> {
    let inputs = stats_inputs(release, schema, progress);
    refuse_unlabelled(release, &inputs)?;
    let report = compute(&inputs.heads, &inputs.sources, opts)?;
    Ok(ReleaseStats {
        report,
        missing_data: MissingData::listing(inputs.unreadable, inputs.unreadable_counts),
        warnings: crate::commands::verify::plausible::release_findings(release, schema),
        spelling: Spelling::default(),
    })
}

/// A split none of whose head images has a stored pose has no labels to summarise:
/// an error naming the split and (up to five of) its files and why, never a table
/// of zeros.
pub(crate) fn refuse_unlabelled(release: &Release, inputs: &StatsInputs) -> Result<()> {
    for split in Split::ALL {
        let heads = inputs.heads.iter().filter(|h| h.split == split).count();
        if inputs
            .heads
            .iter()
            .any(|h| h.split == split && h.pose.is_some())
        {
            continue;
        }
        let dir = crate::release::layout::npz_dir(split);
        let why: Vec<Text> = inputs
            .unreadable
            .iter()
            .filter(|u| u.split == split && u.kind == FileKind::Annotation)
            .take(5)
            .map(|u| Text::new(format!("{}: ", u.file)).append(u.text.clone()))
            .collect();
        let no_angles = heads > 0 && why.is_empty();
        let detail = if heads == 0 {
            Text::new(format!(
                "it has no head images in {}",
                crate::release::layout::images_dir(split)
            ))
        } else if no_angles {
            Text::new(format!(
                "none of its {heads} annotation files in {dir} holds angles under the detected schema"
            ))
            .angle_keys(" (name them with ", ")")
        } else {
            let mut t = Text::new(format!(
                "none of its {heads} head images has a readable annotation in {dir}; e.g. "
            ));
            for (i, w) in why.into_iter().enumerate() {
                t = t.plain(if i > 0 { "; " } else { "" }).append(w);
            }
            t
        };
        let text = Text::new(format!(
            "{}: the {split} split has no labels: ",
            release.location()
        ))
        .append(detail);
        let e = crate::Error::Refused {
            kind: crate::error::Refusal::NoLabels,
            message: String::new(),
        };
        return Err(if no_angles {
            e.advised(Hint::NameKey(KeyRole::AngleVector), text)
        } else {
            e.with_text(text)
        });
    }
    Ok(())
}

/// The most unreadable files listed in table output (JSON lists all it keeps).
const LISTED: usize = 20;

impl Report for ReleaseStats {
    fn tables(&self) -> Vec<Table> {
        let mut t = self.report.tables();
        let m = &self.missing_data;
        // People see the first LISTED, machines all.
        let mut u = Table::new(
            "unreadable",
            Some("Files that could not be read (left out of the statistics)"),
            [
                Column::new("split"),
                Column::new("kind"),
                Column::new("file"),
                Column::new("reason").wrapping(),
            ],
        )
        .person_when_rows();
        for (i, f) in m.files.iter().enumerate() {
            u.push_if_person(
                i < LISTED,
                [
                    Cell::text(f.split.name()),
                    Cell::text(f.kind.name()),
                    Cell::text(&f.file),
                    Cell::text(&f.message),
                ],
            );
        }
        let total = m.files.len() + m.not_listed;
        if total > LISTED {
            u.push_person([
                Cell::text("…"),
                Cell::text(""),
                Cell::text(format!("{} more", total - LISTED)),
                Cell::text(""),
            ]);
        }
        t.push(u);
        t
    }

    fn notes(&self) -> Vec<String> {
        let mut n = self.report.notes();
        let m = &self.missing_data;
        if !m.is_empty() {
            n.push(format!(
                "missing data: {} annotation(s), {} image size(s), {} metadata file(s) could not be read{}",
                m.annotations,
                m.images,
                m.metadata,
                if m.not_listed > 0 {
                    self.spelling.text(&Text::default().clause(
                        &format!(" (the first {} are listed in ", m.files.len()),
                        Hint::Format(crate::render::Format::Json),
                        ")",
                    ))
                } else if m.files.len() > LISTED {
                    self.spelling.text(&Text::default().clause(
                        " (all are listed in ",
                        Hint::Format(crate::render::Format::Json),
                        ")",
                    ))
                } else {
                    String::new()
                }
            ));
        }
        n
    }
}
