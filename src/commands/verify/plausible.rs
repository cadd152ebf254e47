//! Are the annotations what the tool reads them as? Angles stored in radians,
//! landmarks stored as fractions of the image, boxes in the other layout and angles
//! in another axis order all read without error and give wrong figures; this module
//! finds the signs of each from a few facts per file ([`FileSigns`]) and says which
//! setting fixes it ([`findings`]: a [`Hint`], spelled by the program's speller).
//!
//! `verify` keeps the signs of every file (its `annotations.plausible` check);
//! `stats`, `rederive`, `eval` and `export` look at a bounded sample ([`release_findings`]);
//! `show`, `review` and `review apply` run behind it ([`checked`]).

use serde::Serialize;

use super::report::Status;
use crate::error::hint::{Hint, Spell, Speller, Text, Word};
use crate::pnp::Convention;
use crate::pnp::{derive_from_annotation, DeriveOptions, Fix, PointSet};
use crate::release::schema::{AngleSource, AngleUnit, BBoxFormat, LandmarkUnits, Schema};
use crate::release::Release;
use crate::sample::{Annotation, Split};
use crate::vocab::pose::{angular_distance, Axis, EulerAngles};

/// The most heads whose pose is re-derived for the axis-order comparison.
pub(crate) const ORDER_SAMPLE: usize = 500;
/// Images at most this many pixels wide or high say nothing about normalised landmarks.
pub(crate) const MIN_IMAGE_PX: u32 = 8;
/// Normalised points may lie this far outside [0, 1] (MediaPipe extrapolates past the
/// crop edge) and still count as inside.
pub(crate) const UNIT_MARGIN: f64 = 0.25;
/// Stored angles all within this of zero are "all zero", not radians.
pub(crate) const ZERO_ANGLE: f64 = 1e-3;
/// The fewest re-derived heads the axis-order comparison needs.
pub(crate) const MIN_ORDER_HEADS: usize = 10;
/// Another axis order "fits far better" when its mean error is at most this share of
/// the order read…
pub(crate) const ORDER_RATIO: f64 = 0.5;
/// …and at least this many degrees smaller.
pub(crate) const ORDER_MARGIN_DEG: f64 = 5.0;

/// Whether position `i` of `n` samples is one of the (at most [`ORDER_SAMPLE`])
/// evenly spaced ones whose pose is re-derived.
pub(crate) fn is_sampled(i: usize, n: usize) -> bool {
    let stride = n.div_ceil(ORDER_SAMPLE).max(1);
    i.is_multiple_of(stride)
}

/// What one annotation file shows, read under the schema (units applied).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FileSigns {
    /// The stored pose, when finite.
    pub pose: Option<EulerAngles>,
    /// The first finite landmark (x, y) and the image size, when every finite
    /// landmark and mesh point is inside [0, 1]² (give or take [`UNIT_MARGIN`]) on an
    /// image larger than [`MIN_IMAGE_PX`].
    pub unit_point: Option<([f64; 2], (u32, u32))>,
    /// Whether the points could be checked against [0, 1]² (image size known and
    /// larger than [`MIN_IMAGE_PX`], some finite point).
    pub unit_checked: bool,
    /// The box as stored, when it is empty or inverted under the schema's layout.
    pub bad_box: Option<[f64; 4]>,
    /// The raw (RQDecomp3x3, before any fix) angles re-derived from the landmarks,
    /// for sampled files only.
    pub derived_raw: Option<EulerAngles>,
}

/// The signs of one annotation; `derive` re-derives its pose (needs `size`).
pub(crate) fn signs_of(
    ann: &Annotation,
    size: Option<(u32, u32)>,
    schema: &Schema,
    derive: bool,
) -> FileSigns {
    let mut s = FileSigns {
        pose: ann.pose.filter(EulerAngles::is_finite),
        ..FileSigns::default()
    };
    if let Some((w, h)) = size.filter(|&(w, h)| w > MIN_IMAGE_PX && h > MIN_IMAGE_PX) {
        let mut pts = ann
            .landmarks
            .iter()
            .chain(ann.mesh.iter().flatten())
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .peekable();
        if let Some(first) = pts.peek().map(|p| [p[0], p[1]]) {
            s.unit_checked = true;
            let unit = -UNIT_MARGIN..=1.0 + UNIT_MARGIN;
            let inside = pts.all(|p| unit.contains(&p[0]) && unit.contains(&p[1]));
            if inside {
                s.unit_point = Some((first, (w, h)));
            }
        }
    }
    if let Some(b) = ann.bbox.filter(|b| b.is_finite()) {
        if b.width() <= 0.0 || b.height() <= 0.0 {
            s.bad_box = Some(match schema.bbox_format {
                BBoxFormat::Xyxy => [b.x1, b.y1, b.x2, b.y2],
                BBoxFormat::Xywh => [b.x1, b.y1, b.x2 - b.x1, b.y2 - b.y1],
            });
        }
    }
    if let (true, Some((w, h)), Some(_)) = (derive, size, s.pose) {
        let opts = DeriveOptions {
            fix: Fix::None,
            ..DeriveOptions::default()
        };
        s.derived_raw = derive_from_annotation(ann, PointSet::Landmarks, w, h, &opts)
            .ok()
            .map(|d| d.raw);
    }
    s
}

/// One way the annotations look misread, and the setting that fixes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// `angle_unit`, `landmark_units`, `bbox_format` or `angle_order`.
    pub id: &'static str,
    /// `fail` (the figures read are wrong) or `warn` (they probably are).
    pub status: Status,
    /// One line naming an example file and its values (and the fix, once
    /// spelled: [`Spell::spell`]).
    pub message: String,
    /// The setting that would read it right, in the program's words once spelled
    /// ([`Spell::spell`]: the CLI's flags); empty until then.
    pub fix: String,
    /// The setting that would read it right.
    #[serde(skip)]
    pub hint: Hint,
    /// The message with its advice (see [`crate::error::hint`]).
    #[serde(skip)]
    pub text: Text,
}

impl Finding {
    fn new(id: &'static str, status: Status, text: Text, hint: Hint) -> Self {
        Finding {
            id,
            status,
            message: text.to_string(),
            fix: String::new(),
            hint,
            text,
        }
    }
}

impl Spell for Finding {
    fn spell(&mut self, speller: Speller) {
        self.message = self.text.spell(speller);
        self.fix = speller(&self.hint);
    }
}

fn axis_list(order: &[Axis; 3]) -> String {
    order.iter().map(|a| a.name()).collect::<Vec<_>>().join(",")
}

const ORDERS: [[Axis; 3]; 6] = [
    [Axis::Pitch, Axis::Yaw, Axis::Roll],
    [Axis::Pitch, Axis::Roll, Axis::Yaw],
    [Axis::Yaw, Axis::Pitch, Axis::Roll],
    [Axis::Yaw, Axis::Roll, Axis::Pitch],
    [Axis::Roll, Axis::Pitch, Axis::Yaw],
    [Axis::Roll, Axis::Yaw, Axis::Pitch],
];

/// `stored` (read in `from` order) read again in `to` order.
fn reorder(stored: EulerAngles, from: &[Axis; 3], to: &[Axis; 3]) -> EulerAngles {
    let v = from.map(|a| stored.get(a));
    let mut out = [0.0; 3];
    for (axis, val) in to.iter().zip(v) {
        out[Axis::ALL.iter().position(|a| a == axis).unwrap_or(0)] = val;
    }
    EulerAngles::new(out[0], out[1], out[2])
}

/// The mean absolute error (degrees, per axis then averaged) of `stored` read in
/// `order` against the derived angles under the best sign/fix convention (no swap:
/// the order is what is compared).
fn order_error(pairs: &[(EulerAngles, EulerAngles)], from: &[Axis; 3], to: &[Axis; 3]) -> f64 {
    Convention::candidates()
        .iter()
        .filter(|c| !c.swap_pitch_yaw)
        .map(|c| {
            let total: f64 = pairs
                .iter()
                .map(|(stored, raw)| {
                    let s = reorder(*stored, from, to);
                    let d = c.apply(*raw);
                    Axis::ALL
                        .iter()
                        .map(|&a| angular_distance(s.get(a), d.get(a)))
                        .sum::<f64>()
                        / 3.0
                })
                .sum();
            total / pairs.len() as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn fmt_num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The findings from the signs of some files (`name(i)` names file `i`) under
/// `schema`, failures first. Radians are suspected when no angle unit was named and
/// every stored angle is within ±π but not all are zero; normalised landmarks when no
/// landmark units were named and every checked landmark and mesh point is inside
/// [0, 1]²; a box layout when a box is empty or inverted; an axis order (warn, only
/// when the angles look like degrees) when the stored angles agree with the re-derived
/// ones far better read in another order.
pub fn findings(
    signs: &[FileSigns],
    name: &dyn Fn(usize) -> String,
    schema: &Schema,
) -> Vec<Finding> {
    let mut out = Vec::new();
    let poses: Vec<(usize, EulerAngles)> = signs
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.pose.map(|p| (i, p)))
        .collect();
    let max_abs = poses
        .iter()
        .flat_map(|(_, p)| p.to_array())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let radians = schema.angle_unit.is_none()
        && !poses.is_empty()
        && max_abs <= std::f64::consts::PI + 1e-9
        && max_abs > ZERO_ANGLE;
    if radians {
        let (i, p) = poses
            .iter()
            .find(|(_, p)| p.to_array().iter().any(|v| v.abs() > ZERO_ANGLE))
            .copied()
            .unwrap_or(poses[0]);
        let hint = Hint::AngleUnit(AngleUnit::Rad);
        out.push(Finding::new(
            "angle_unit",
            Status::Fail,
            Text::new(format!(
                "every stored angle of {} file(s) is within ±π (largest |angle| {}): radians suspected, e.g. {}: pitch {}, yaw {}, roll {}",
                poses.len(),
                fmt_num(max_abs),
                name(i),
                fmt_num(p.pitch),
                fmt_num(p.yaw),
                fmt_num(p.roll)
            ))
            .advice([
                Word::from("; pass "),
                Word::Hint(hint.clone()),
                Word::from(" (or "),
                Word::Hint(Hint::AngleUnit(AngleUnit::Deg)),
                Word::from(" if they are degrees)"),
            ]),
            hint,
        ));
    }
    let checked = signs.iter().filter(|s| s.unit_checked).count();
    let inside: Vec<usize> = (0..signs.len())
        .filter(|&i| signs[i].unit_point.is_some())
        .collect();
    if schema.landmark_units.is_none() && checked > 0 && inside.len() == checked {
        let i = inside[0];
        let (p, (w, h)) = signs[i].unit_point.unwrap_or(([0.0, 0.0], (0, 0)));
        let hint = Hint::LandmarkUnits(LandmarkUnits::Normalized);
        out.push(Finding::new(
            "landmark_units",
            Status::Fail,
            Text::new(format!(
                "every landmark and mesh point of {checked} file(s) is inside [0, 1]² (give or take {UNIT_MARGIN}): normalised coordinates suspected, e.g. {}: landmark at ({}, {}) on a {w}×{h} image",
                name(i),
                fmt_num(p[0]),
                fmt_num(p[1])
            ))
            .advice([
                Word::from("; pass "),
                Word::Hint(hint.clone()),
                Word::from(" (or "),
                Word::Hint(Hint::LandmarkUnits(LandmarkUnits::Pixels)),
                Word::from(" if they are pixels)"),
            ]),
            hint,
        ));
    }
    let bad: Vec<usize> = (0..signs.len())
        .filter(|&i| signs[i].bad_box.is_some())
        .collect();
    if let Some(&i) = bad.first() {
        let b = signs[i].bad_box.unwrap_or_default();
        let (read, other) = match schema.bbox_format {
            BBoxFormat::Xyxy => ("xyxy", BBoxFormat::Xywh),
            BBoxFormat::Xywh => ("xywh", BBoxFormat::Xyxy),
        };
        let hint = Hint::BBoxFormat(other);
        out.push(Finding::new(
            "bbox_format",
            Status::Fail,
            Text::new(format!(
                "{} box(es) empty or inverted read as {read}, e.g. {}: [{}]",
                bad.len(),
                name(i),
                b.map(fmt_num).join(", ")
            ))
            .clause("; pass ", hint.clone(), ""),
            hint,
        ));
    }
    if !radians {
        if let Some(f) = order_finding(signs, schema) {
            out.push(f);
        }
    }
    out
}

fn order_finding(signs: &[FileSigns], schema: &Schema) -> Option<Finding> {
    let pairs: Vec<(EulerAngles, EulerAngles)> = signs
        .iter()
        .filter_map(|s| Some((s.pose?, s.derived_raw.filter(EulerAngles::is_finite)?)))
        .collect();
    if pairs.len() < MIN_ORDER_HEADS {
        return None;
    }
    let (from, keys): ([Axis; 3], Option<[&str; 3]>) = match schema.angles.as_ref()? {
        AngleSource::Vector { order, .. } => (*order, None),
        AngleSource::Named { pitch, yaw, roll } => (Axis::ALL, Some([pitch, yaw, roll])),
    };
    let as_read = order_error(&pairs, &from, &from);
    let (best, err) = ORDERS
        .iter()
        .filter(|o| **o != from)
        .map(|o| (*o, order_error(&pairs, &from, o)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    if !(err <= ORDER_RATIO * as_read && as_read - err >= ORDER_MARGIN_DEG) {
        return None;
    }
    let hint = match keys {
        None => Hint::AngleOrder(best),
        Some(keys) => {
            // Key i holds axis best[i].
            let key_of = |a: Axis| keys[best.iter().position(|b| *b == a).unwrap_or(0)].to_string();
            Hint::AngleKeys {
                pitch: key_of(Axis::Pitch),
                yaw: key_of(Axis::Yaw),
                roll: key_of(Axis::Roll),
            }
        }
    };
    let read_as = match keys {
        None => format!("the order {}", axis_list(&from)),
        Some(k) => format!("keys {} as {}", k.join(", "), axis_list(&from)),
    };
    Some(Finding::new(
        "angle_order",
        Status::Warn,
        Text::new(format!(
            "the stored angles agree with the ones re-derived from the landmarks far better in the axis order {}",
            axis_list(&best)
        ))
        .clause(" (", Hint::AngleOrder(best), ")")
        .plain(format!(
            ": mean error {}° against {}° reading {read_as}, over {} heads",
            fmt_num(err),
            fmt_num(as_read),
            pairs.len()
        ))
        .clause("; pass ", hint.clone(), ""),
        hint,
    ))
}

/// [`findings`] from a bounded sample of a release's heads (at most
/// [`ORDER_SAMPLE`], evenly spaced, train first): each read under `schema` (units
/// applied) with its image size from the header. Files that cannot be read are left
/// out (the commands report them).
pub fn release_findings(release: &Release, schema: &Schema) -> Vec<Finding> {
    release_findings_with(release, schema, &|split, image| {
        release.sample(split, image, schema).ok()
    })
}

/// The heads [`release_findings`] reads: at most [`ORDER_SAMPLE`], evenly
/// spaced over the release's images, train first.
pub fn sampled_heads(release: &Release) -> Vec<(Split, &str)> {
    let work: Vec<(Split, &str)> = release.images().collect();
    let n = work.len();
    work.into_iter()
        .enumerate()
        .filter(|(i, _)| is_sampled(*i, n))
        .map(|(_, w)| w)
        .collect()
}

/// [`release_findings`] with each sampled head ([`sampled_heads`]) read by
/// `sample_of` (as [`Release::sample`] reads it under `schema`; `None`: left
/// out), for a caller that has read the annotation files already.
pub fn release_findings_with(
    release: &Release,
    schema: &Schema,
    sample_of: &(dyn Fn(Split, &str) -> Option<crate::sample::Sample> + Sync),
) -> Vec<Finding> {
    use rayon::prelude::*;
    let picked = sampled_heads(release);
    let read: Vec<(String, FileSigns)> = picked
        .par_iter()
        .filter_map(|&(split, image)| {
            let sample = sample_of(split, image)?;
            let size = release.image_size(split, image).ok();
            let signs = signs_of(&sample.annotation, size, schema, true);
            Some((release.npz_path(split, &sample.npz), signs))
        })
        .collect();
    let (names, signs): (Vec<String>, Vec<FileSigns>) = read.into_iter().unzip();
    findings(&signs, &|i| names[i].clone(), schema)
}

/// What a command does when the labels look misread ([`checked`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnMisread {
    /// Run anyway: the findings go with the result (`show` draws, and exits 1).
    Run,
    /// Do not run: misread labels would be written or reviewed as they are
    /// (`review`'s page and report, `review apply`).
    Refuse,
}

/// A command's result together with the plausibility findings of the release
/// it read ([`checked`]).
#[derive(Debug)]
pub struct Checked<T> {
    /// The findings of [`release_findings`], in its order.
    pub findings: Vec<Finding>,
    /// What the command returned; `None` when it was refused
    /// ([`OnMisread::Refuse`] and a finding is a failure).
    pub ran: Option<crate::Result<T>>,
}

impl<T> Checked<T> {
    /// Whether a finding is a failure (the figures read are wrong).
    pub fn misread(&self) -> bool {
        self.findings.iter().any(|f| f.status == Status::Fail)
    }
}

/// Runs a command behind the plausibility check: [`release_findings`] first, then
/// `run` unless `on_misread` refuses misread labels. The findings come back even
/// when `run` fails, so a caller prints them before its error.
pub fn checked<T>(
    release: &Release,
    schema: &Schema,
    on_misread: OnMisread,
    run: impl FnOnce() -> crate::Result<T>,
) -> Checked<T> {
    let findings = release_findings(release, schema);
    let refused =
        on_misread == OnMisread::Refuse && findings.iter().any(|f| f.status == Status::Fail);
    Checked {
        findings,
        ran: (!refused).then(run),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::BBox;

    fn schema() -> Schema {
        Schema {
            landmarks: "lm".into(),
            mesh: None,
            bbox: Some("bbox".into()),
            bbox_format: BBoxFormat::Xyxy,
            angles: Some(AngleSource::Vector {
                key: "angles".into(),
                order: Axis::ALL,
            }),
            angle_unit: None,
            landmark_units: None,
            mesh_files: None,
            alternates: Vec::new(),
        }
    }

    fn ann(pose: [f64; 3], scale: f64) -> Annotation {
        Annotation {
            landmarks: (0..68)
                .map(|k| [scale * (0.2 + 0.01 * k as f64), scale * 0.5, 0.0])
                .collect(),
            landmarks_have_z: false,
            mesh: None,
            bbox: Some(BBox {
                x1: 1.0,
                y1: 1.0,
                x2: 5.0,
                y2: 5.0,
            }),
            pose: Some(EulerAngles::new(pose[0], pose[1], pose[2])),
        }
    }

    fn name(i: usize) -> String {
        format!("f{i}.npz")
    }

    #[test]
    fn sampling_is_bounded_and_even() {
        assert!((0..10).all(|i| is_sampled(i, 10)));
        let n = 12_894;
        let k = (0..n).filter(|&i| is_sampled(i, n)).count();
        assert!(k <= ORDER_SAMPLE && k > ORDER_SAMPLE / 2, "{k}");
    }

    #[test]
    fn radians_and_normalised_points_fail_with_the_flag() {
        let s = schema();
        let signs: Vec<FileSigns> = (0..3)
            .map(|i| {
                signs_of(
                    &ann([0.1 * i as f64, -1.2, 0.3], 1.0),
                    Some((100, 120)),
                    &s,
                    false,
                )
            })
            .collect();
        let f = findings(&signs, &name, &s);
        let ids: Vec<&str> = f.iter().map(|f| f.id).collect();
        assert_eq!(ids, ["angle_unit", "landmark_units"]);
        assert!(
            f[0].message.contains("f0.npz: pitch 0, yaw -1.2, roll 0.3"),
            "{}",
            f[0].message
        );
        // The fix is the hint (the CLI spells it: tests/it/quirks_plausible.rs).
        assert_eq!(f[0].hint, Hint::AngleUnit(AngleUnit::Rad));
        assert_eq!(f[1].hint, Hint::LandmarkUnits(LandmarkUnits::Normalized));
        assert!(
            f[1].message
                .contains("f0.npz: landmark at (0.2, 0.5) on a 100×120 image"),
            "{}",
            f[1].message
        );
        // Named units silence both; degrees and pixels give nothing.
        let named = Schema {
            angle_unit: Some(crate::release::schema::AngleUnit::Rad),
            landmark_units: Some(crate::release::schema::LandmarkUnits::Pixels),
            ..schema()
        };
        assert!(findings(&signs, &name, &named).is_empty());
        let deg: Vec<FileSigns> = (0..3)
            .map(|_| signs_of(&ann([10.0, -40.0, 3.0], 100.0), Some((100, 120)), &s, false))
            .collect();
        assert!(findings(&deg, &name, &s).is_empty());
        // MediaPipe's points a little past the crop edge still read as normalised.
        let mut edge = ann([10.0, -40.0, 3.0], 1.0);
        edge.landmarks[5] = [1.1, -0.05, 0.0];
        let f = findings(&[signs_of(&edge, Some((100, 120)), &s, false)], &name, &s);
        assert_eq!(f[0].id, "landmark_units");
        // All-zero angles are not radians; a 4-pixel image says nothing about units.
        let zero = [signs_of(
            &ann([0.0, 0.0, 0.0], 1.0),
            Some((4, 4)),
            &s,
            false,
        )];
        assert!(findings(&zero, &name, &s).is_empty());
    }

    #[test]
    fn inverted_box_names_the_other_layout() {
        let mut a = ann([10.0, 20.0, 30.0], 100.0);
        a.bbox = Some(BBox {
            x1: 50.0,
            y1: 40.0,
            x2: 30.0,
            y2: 90.0,
        });
        let s = schema();
        let f = findings(&[signs_of(&a, None, &s, false)], &name, &s);
        assert_eq!(f.len(), 1);
        assert_eq!(
            f[0].message,
            "1 box(es) empty or inverted read as xyxy, e.g. f0.npz: [50, 40, 30, 90]"
        );
        assert_eq!(f[0].hint, Hint::BBoxFormat(BBoxFormat::Xywh));
        let xywh = Schema {
            bbox_format: BBoxFormat::Xywh,
            ..schema()
        };
        a.bbox = Some(BBox {
            x1: 5.0,
            y1: 6.0,
            x2: 5.0,
            y2: 10.0,
        });
        let f = findings(&[signs_of(&a, None, &xywh, false)], &name, &xywh);
        assert_eq!(f[0].hint, Hint::BBoxFormat(BBoxFormat::Xyxy));
        assert!(f[0].message.contains("[5, 6, 0, 4]"), "{}", f[0].message);
    }

    #[test]
    fn reorder_moves_values_between_axes() {
        let e = EulerAngles::new(1.0, 2.0, 3.0);
        let r = reorder(e, &Axis::ALL, &[Axis::Yaw, Axis::Pitch, Axis::Roll]);
        assert_eq!(r, EulerAngles::new(2.0, 1.0, 3.0));
        let r = reorder(e, &Axis::ALL, &[Axis::Roll, Axis::Pitch, Axis::Yaw]);
        assert_eq!(r, EulerAngles::new(2.0, 3.0, 1.0));
        assert_eq!(reorder(e, &ORDERS[3], &ORDERS[3]), e);
    }
}
