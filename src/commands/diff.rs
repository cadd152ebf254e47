//! `diff OLD NEW`: what changed between two copies of the release.
//!
//! It compares what the tool *reads*, not bytes of `.npz` files: heads by image
//! stem (NFC), their split, the image bytes, and the annotation values under each
//! side's own detected schema (so OLD may name its keys differently from NEW);
//! source rows by file name, field by field.

use std::collections::{BTreeMap, BTreeSet};

use rayon::prelude::*;
use serde::Serialize;

use crate::error::Result;
use crate::release::metadata::SourceRecord;
use crate::release::schema::Schema;
use crate::release::Release;
use crate::render::{Cell, Column, Report, Table, View};
use crate::sample::{Annotation, Split};
use crate::vocab::names::stem;
use crate::vocab::numeric::percentile_sorted;
use crate::vocab::pose::{angular_distance, Axis};

/// How to diff.
#[derive(Debug, Clone, Copy, Default)]
pub struct DiffOptions {
    /// Differences up to this much (pixels or degrees) count as equal (default 0:
    /// any difference counts).
    pub tolerance: f64,
}

/// One head present in both copies that differs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeadChange {
    /// Split in NEW.
    pub split: Split,
    /// Image file name in NEW.
    pub image: String,
    /// Split in OLD, when it moved.
    pub moved_from: Option<Split>,
    /// Whether the image bytes are identical.
    pub image_identical: bool,
    /// The largest distance any of the 68 landmarks moved, in pixels (x, y).
    pub landmark_max_move_px: Option<f64>,
    /// The largest change of a box corner coordinate, in pixels.
    pub bbox_max_change_px: Option<f64>,
    /// NEW − OLD stored pitch, wrapped to [-180, 180).
    pub d_pitch: Option<f64>,
    /// NEW − OLD stored yaw.
    pub d_yaw: Option<f64>,
    /// NEW − OLD stored roll.
    pub d_roll: Option<f64>,
    /// Why the annotation could not be compared (unreadable on a side), if so.
    pub note: Option<String>,
}

impl HeadChange {
    fn annotation_changed(&self, tol: f64) -> bool {
        self.note.is_some()
            || [
                self.landmark_max_move_px,
                self.bbox_max_change_px,
                self.d_pitch,
                self.d_yaw,
                self.d_roll,
            ]
            .iter()
            .any(|d| d.is_some_and(|d| d.abs() > tol))
    }
}

/// One source-row field that differs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FieldChange {
    /// The source file.
    pub file: String,
    /// The field (`uploader`, `license`, …).
    pub field: String,
    /// In OLD.
    pub old: Option<String>,
    /// In NEW.
    pub new: Option<String>,
}

/// |Δ| of one axis over the heads whose stored angles differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisDelta {
    /// The axis.
    pub axis: Axis,
    /// Heads whose angle on this axis changed.
    pub changed: usize,
    /// Mean |Δ| over those heads (degrees).
    pub mean: Option<f64>,
    /// 95th percentile (numpy's linear rule).
    pub p95: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

/// Names added, removed or moved between the copies.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct Membership {
    /// In NEW only (`split/name`).
    pub added: Vec<String>,
    /// In OLD only.
    pub removed: Vec<String>,
    /// In both, in another split (`name: old → new`).
    pub moved: Vec<String>,
}

impl Membership {
    fn is_empty(&self) -> bool {
        self.added.is_empty() && self.removed.is_empty() && self.moved.is_empty()
    }
}

/// The whole comparison (the JSON of `diff --format json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiffReport {
    /// OLD as given.
    pub old: String,
    /// NEW as given.
    pub new: String,
    /// True when nothing differs.
    pub same: bool,
    /// What is compared.
    pub compared: &'static str,
    /// OLD's schema.
    pub old_schema: Schema,
    /// NEW's schema.
    pub new_schema: Schema,
    /// Head images: OLD count, NEW count, in both.
    pub heads_old: usize,
    /// Head images in NEW.
    pub heads_new: usize,
    /// Head images in both.
    pub heads_in_both: usize,
    /// Heads added, removed, moved.
    pub heads: Membership,
    /// Heads in both whose image, annotation or split differs.
    pub heads_changed: usize,
    /// Of those, the images that are not byte-identical.
    pub images_changed: usize,
    /// Of those, the annotations that differ.
    pub annotations_changed: usize,
    /// |Δ| per axis.
    pub angles: Vec<AxisDelta>,
    /// Source rows added, removed, moved.
    pub sources: Membership,
    /// Source fields that changed.
    pub source_fields: Vec<FieldChange>,
    /// Every changed head (what `--out` writes).
    pub changes: Vec<HeadChange>,
    /// How the titles spell their advice (see [`crate::error::hint::Spelling`]).
    #[serde(skip)]
    pub spelling: crate::error::hint::Spelling,
}

impl crate::error::hint::Spell for DiffReport {
    fn spell(&mut self, speller: crate::error::hint::Speller) {
        self.spelling = crate::error::hint::Spelling(Some(speller));
    }
}

/// The text of [`DiffReport::compared`].
pub(crate) const COMPARED: &str =
    "what the tool reads: heads by image stem and split, image bytes, \
annotation values under each side's own schema (not the bytes of .npz files), source rows by \
file name and field";

/// A head of one side: its split and image name, by NFC stem.
fn heads(r: &Release) -> BTreeMap<String, (Split, String)> {
    let mut m = BTreeMap::new();
    for split in Split::ALL {
        for img in &r.files(split).images {
            m.insert(stem(img).to_string(), (split, img.clone()));
        }
    }
    m
}

fn sources(r: &Release) -> Result<BTreeMap<String, SourceRecord>> {
    let mut m = BTreeMap::new();
    for split in Split::ALL {
        for rec in r.metadata(split)?.records {
            m.insert(rec.file().to_string(), rec);
        }
    }
    Ok(m)
}

fn max_abs<I: Iterator<Item = f64>>(it: I) -> Option<f64> {
    it.fold(None, |m, v| Some(m.map_or(v, |m: f64| m.max(v))))
}

/// Compares two annotations (landmark moves, box, angles).
fn compare_annotations(old: &Annotation, new: &Annotation, c: &mut HeadChange) {
    c.landmark_max_move_px = if old.landmarks.len() == new.landmarks.len() {
        max_abs(
            old.landmarks
                .iter()
                .zip(&new.landmarks)
                .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1])),
        )
    } else {
        c.note = Some(format!(
            "{} landmarks in OLD, {} in NEW",
            old.landmarks.len(),
            new.landmarks.len()
        ));
        None
    };
    c.bbox_max_change_px = match (old.bbox, new.bbox) {
        (Some(a), Some(b)) => max_abs(
            [a.x1 - b.x1, a.y1 - b.y1, a.x2 - b.x2, a.y2 - b.y2]
                .into_iter()
                .map(f64::abs),
        ),
        (None, None) => None,
        _ => {
            c.note = Some("a box on one side only".into());
            None
        }
    };
    match (old.pose, new.pose) {
        (Some(a), Some(b)) => {
            let d = |axis| {
                let s = crate::vocab::pose::wrap180(b.get(axis) - a.get(axis));
                // A stored NaN gives NaN (written empty, as every missing number).
                debug_assert!(
                    s.is_nan()
                        || (s.abs() - angular_distance(a.get(axis), b.get(axis))).abs() < 1e-9
                );
                s
            };
            c.d_pitch = Some(d(Axis::Pitch));
            c.d_yaw = Some(d(Axis::Yaw));
            c.d_roll = Some(d(Axis::Roll));
        }
        (None, None) => {}
        _ => c.note = Some("angles on one side only".into()),
    }
}

/// Compares OLD with NEW. Fails (an error) when either side's schema cannot be
/// detected or a metadata CSV cannot be read: a diff of half-read copies would
/// print figures that are not true.
pub fn diff(old: &Release, new: &Release, opts: &DiffOptions) -> Result<DiffReport> {
    let (old_schema, new_schema) = (old.detect_schema()?, new.detect_schema()?);
    let (ho, hn) = (heads(old), heads(new));
    let mut membership = Membership::default();
    let mut both = Vec::new();
    for (k, (split, img)) in &hn {
        match ho.get(k) {
            None => membership.added.push(format!("{split}/{img}")),
            Some((osplit, oimg)) => {
                if osplit != split {
                    membership.moved.push(format!("{img}: {osplit} → {split}"));
                }
                both.push(((*osplit, oimg.as_str()), (*split, img.as_str())));
            }
        }
    }
    membership.removed = ho
        .iter()
        .filter(|(k, _)| !hn.contains_key(*k))
        .map(|(_, (s, i))| format!("{s}/{i}"))
        .collect();
    let tol = opts.tolerance;
    let compared: Vec<Result<HeadChange>> = both
        .par_iter()
        .map(|&((os, oi), (ns, ni))| {
            let ob = old.read(&old.image_path(os, oi))?;
            let nb = new.read(&new.image_path(ns, ni))?;
            let mut c = HeadChange {
                split: ns,
                image: ni.to_string(),
                moved_from: (os != ns).then_some(os),
                image_identical: *ob == *nb,
                landmark_max_move_px: None,
                bbox_max_change_px: None,
                d_pitch: None,
                d_yaw: None,
                d_roll: None,
                note: None,
            };
            match (
                old.sample(os, oi, &old_schema),
                new.sample(ns, ni, &new_schema),
            ) {
                (Ok(a), Ok(b)) => compare_annotations(&a.annotation, &b.annotation, &mut c),
                (a, b) => {
                    let side = |r: &Result<_>| r.as_ref().err().map(|e| e.to_string());
                    c.note = Some(
                        [
                            side(&a).map(|e| format!("OLD: {e}")),
                            side(&b).map(|e| format!("NEW: {e}")),
                        ]
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>()
                        .join("; "),
                    );
                }
            }
            Ok(c)
        })
        .collect();
    let mut changes = Vec::new();
    for c in compared {
        let c = c?;
        if c.moved_from.is_some() || !c.image_identical || c.annotation_changed(tol) {
            changes.push(c);
        }
    }
    let angles = [Axis::Yaw, Axis::Pitch, Axis::Roll]
        .into_iter()
        .map(|axis| {
            let mut d: Vec<f64> = changes
                .iter()
                .filter_map(|c| match axis {
                    Axis::Pitch => c.d_pitch,
                    Axis::Yaw => c.d_yaw,
                    Axis::Roll => c.d_roll,
                })
                .map(f64::abs)
                .filter(|d| *d > tol)
                .collect();
            d.sort_by(f64::total_cmp);
            AxisDelta {
                axis,
                changed: d.len(),
                mean: crate::vocab::numeric::mean(d.iter().copied()),
                p95: percentile_sorted(&d, 95.0),
                max: d.last().copied(),
            }
        })
        .collect();
    let (so, sn) = (sources(old)?, sources(new)?);
    let mut smem = Membership::default();
    let mut fields = Vec::new();
    for (file, n) in &sn {
        let Some(o) = so.get(file) else {
            smem.added.push(format!("{}/{file}", n.split));
            continue;
        };
        if o.split != n.split {
            smem.moved
                .push(format!("{file}: {} → {}", o.split, n.split));
        }
        for (field, a, b) in [
            ("uploader", o.uploader(), n.uploader()),
            ("license", o.license(), n.license()),
            ("artist", o.artist(), n.artist()),
            ("upload_date", o.upload_date(), n.upload_date()),
            ("capture_date", o.capture_date(), n.capture_date()),
        ] {
            if a != b {
                fields.push(FieldChange {
                    file: file.clone(),
                    field: field.into(),
                    old: a.map(str::to_string),
                    new: b.map(str::to_string),
                });
            }
        }
    }
    smem.removed = so
        .iter()
        .filter(|(f, _)| !sn.contains_key(*f))
        .map(|(f, r)| format!("{}/{f}", r.split))
        .collect();
    let images_changed = changes.iter().filter(|c| !c.image_identical).count();
    let annotations_changed = changes.iter().filter(|c| c.annotation_changed(tol)).count();
    let same = membership.is_empty() && changes.is_empty() && smem.is_empty() && fields.is_empty();
    let in_both: BTreeSet<&String> = hn.keys().filter(|k| ho.contains_key(*k)).collect();
    Ok(DiffReport {
        spelling: crate::error::hint::Spelling::default(),
        old: old.location().to_string(),
        new: new.location().to_string(),
        same,
        compared: COMPARED,
        old_schema,
        new_schema,
        heads_old: ho.len(),
        heads_new: hn.len(),
        heads_in_both: in_both.len(),
        heads: membership,
        heads_changed: changes.len(),
        images_changed,
        annotations_changed,
        angles,
        sources: smem,
        source_fields: fields,
        changes,
    })
}

/// Most names listed per kind in the tables (the JSON has all).
const SHOWN: usize = 20;

impl DiffReport {
    /// The `changes` table: one row per changed head (the first 20 for people),
    /// built once for the report's tables and for `--out` ([`changes_csv`]).
    fn changes_table(&self) -> Table {
        let mut h = Table::new(
            "changes",
            Some(&format!(
                "Heads that changed (first 20{})",
                self.spelling
                    .text(&crate::error::hint::Text::default().clause(
                        "; ",
                        crate::error::hint::Hint::ChangesFile,
                        " writes all"
                    ))
            )),
            [
                Column::new("split"),
                Column::new("image"),
                Column::named("moved from", "moved_from"),
                Column::named("image", "image_identical"),
                Column::named("landmarks px", "landmark_max_move_px"),
                Column::named("box px", "bbox_max_change_px"),
                Column::named("Δyaw", "d_yaw"),
                Column::named("Δpitch", "d_pitch"),
                Column::named("Δroll", "d_roll"),
                Column::data_only("note"),
            ],
        )
        .data_title(Some("Heads that changed"))
        .person_when_rows();
        for (i, c) in self.changes.iter().enumerate() {
            h.push_if_person(
                i < SHOWN,
                [
                    Cell::text(c.split.name()),
                    Cell::release(&c.image),
                    c.moved_from.map_or(Cell::Missing, |s| Cell::text(s.name())),
                    if c.image_identical {
                        Cell::label("same", "true")
                    } else {
                        Cell::label("differs", "false")
                    },
                    Cell::num_opt(c.landmark_max_move_px, 4),
                    Cell::num_opt(c.bbox_max_change_px, 4),
                    Cell::num_opt(c.d_yaw, 4),
                    Cell::num_opt(c.d_pitch, 4),
                    Cell::num_opt(c.d_roll, 4),
                    Cell::text(c.note.clone().unwrap_or_default()),
                ],
            );
        }
        h
    }
}

impl Report for DiffReport {
    fn tables(&self) -> Vec<Table> {
        let mut s = Table::new(
            "summary",
            Some(&format!("{} → {}", self.old, self.new)),
            [Column::new("what"), Column::new("count")],
        )
        .data_title(Some("Summary"));
        for (person, data, n) in [
            ("heads in OLD", "heads_old", self.heads_old),
            ("heads in NEW", "heads_new", self.heads_new),
            ("heads added", "heads_added", self.heads.added.len()),
            ("heads removed", "heads_removed", self.heads.removed.len()),
            (
                "heads moved between splits",
                "heads_moved",
                self.heads.moved.len(),
            ),
            (
                "heads in both that changed",
                "heads_changed",
                self.heads_changed,
            ),
            (
                "images not byte-identical",
                "images_changed",
                self.images_changed,
            ),
            (
                "annotations changed",
                "annotations_changed",
                self.annotations_changed,
            ),
            (
                "source rows added",
                "source_rows_added",
                self.sources.added.len(),
            ),
            (
                "source rows removed",
                "source_rows_removed",
                self.sources.removed.len(),
            ),
            (
                "source rows moved",
                "source_rows_moved",
                self.sources.moved.len(),
            ),
            (
                "source fields changed",
                "source_fields_changed",
                self.source_fields.len(),
            ),
        ] {
            s.push([Cell::label(person, data), Cell::count(n)]);
        }
        let mut a = Table::new(
            "angles",
            Some("Stored angles, |NEW − OLD| over the heads that changed (degrees)"),
            ["axis", "changed", "mean", "p95", "max"].map(Column::new),
        );
        for d in &self.angles {
            a.push([
                Cell::text(d.axis.name()),
                Cell::count(d.changed),
                Cell::num_opt(d.mean, 4),
                Cell::num_opt(d.p95, 4),
                Cell::num_opt(d.max, 4),
            ]);
        }
        // People see the first SHOWN of each list, machines all of them.
        let mut names = Table::new(
            "names",
            Some("Heads and sources"),
            [Column::new("change"), Column::new("name")],
        )
        .person_when_rows();
        for (person, data, list) in [
            ("head added", "head_added", &self.heads.added),
            ("head removed", "head_removed", &self.heads.removed),
            ("head moved", "head_moved", &self.heads.moved),
            ("source added", "source_added", &self.sources.added),
            ("source removed", "source_removed", &self.sources.removed),
            ("source moved", "source_moved", &self.sources.moved),
        ] {
            for (i, n) in list.iter().enumerate() {
                names.push_if_person(i < SHOWN, [Cell::label(person, data), Cell::release(n)]);
            }
            if list.len() > SHOWN {
                names.push_person([
                    Cell::label(person, data),
                    Cell::text(format!("… and {} more", list.len() - SHOWN)),
                ]);
            }
        }
        let mut f = Table::new(
            "source_fields",
            Some("Source fields changed"),
            ["file", "field", "old", "new"].map(Column::new),
        )
        .person_when_rows();
        for (i, c) in self.source_fields.iter().enumerate() {
            f.push_if_person(
                i < SHOWN,
                [
                    Cell::release(&c.file),
                    Cell::text(&c.field),
                    Cell::release_opt(c.old.as_deref()),
                    Cell::release_opt(c.new.as_deref()),
                ],
            );
        }
        vec![s, a, names, f, self.changes_table()]
    }

    fn notes(&self) -> Vec<String> {
        vec![
            format!("Compared {}.", self.compared),
            if self.same {
                "SAME: the two copies read the same.".to_string()
            } else {
                "DIFFERENT: see above.".to_string()
            },
        ]
    }
}

/// The rows `diff --out FILE` writes: the report's `changes` table as machines
/// see it (its data view, as in [`Report::data_tables`]: every changed head, full precision, a
/// missing or non-finite number empty), as CSV through the render layer.
pub fn changes_csv(report: &DiffReport) -> Vec<u8> {
    let opts = crate::render::RenderOptions {
        format: crate::render::Format::Csv,
        ..Default::default()
    };
    // The table is in both views (only its rows are cut for people).
    report
        .changes_table()
        .view(View::Data)
        .map(|t| crate::render::render_table(&t, &opts).into_bytes())
        .unwrap_or_default()
}
