//! The summary behind `bengal-hp rederive`: stored angles against the angles the paper's
//! Stage 1 pipeline ([`crate::pnp::derive_pose`]) re-derives from the stored landmarks.
//!
//! The caller (the CLI) reads the samples, runs the pipeline and hands one
//! [`RederiveRow`] per sample to [`summarize`] (or [`best_convention`] for
//! `--convention auto`). Errors are the wrapped angular distance
//! ([`crate::pose::angular_distance`]) per axis. `within_tolerance` is the fraction of the
//! compared samples (solved and carrying a stored pose) whose three axes are all within the
//! tolerance; failed samples and samples without a stored pose are counted but not compared.

mod options;
mod run;

pub use options::{parse_model, RederiveOptions};
pub use run::{
    is_annotation_failure, rederive_one, rederive_release, rederive_samples, rederive_schema,
};

use std::collections::BTreeMap;

use serde::Serialize;

use crate::pnp::{apply_fix, Derivation, DeriveStatus, Fix};
use crate::pose::{angular_distance, Axis, EulerAngles};
use crate::render::{fmt_f, fmt_pct, Report, TableData};
use crate::sample::Split;

/// One sample handed to [`summarize`].
#[derive(Debug, Clone, PartialEq)]
pub struct RederiveRow {
    /// The split the sample belongs to.
    pub split: Split,
    /// The image file name.
    pub image: String,
    /// The stored (released) pose, when the annotation has one.
    pub stored: Option<EulerAngles>,
    /// The pipeline's result, or why it failed (degenerate points, missing landmarks,
    /// unreadable image, ...).
    pub result: Result<Derivation, String>,
    /// The robust solver's result beside it, when `--solver robust` asked for one.
    pub robust: Option<Result<Derivation, String>>,
}

/// How a release may have turned the pipeline's raw angles into stored labels:
/// `fix` on the raw RQDecomp3x3 angles, then a sign per axis, then optionally pitch and
/// yaw swapped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Convention {
    /// Sign applied to (pitch, yaw, roll), each +1 or −1.
    pub signs: [i8; 3],
    /// Normalisation/mirror fix applied to the raw angles first.
    pub fix: Fix,
    /// Whether stored pitch is derived yaw and stored yaw is derived pitch.
    pub swap_pitch_yaw: bool,
}

impl Convention {
    /// The paper's convention: mirror fix, no sign change, no swap.
    pub fn paper() -> Self {
        Self::with_fix(Fix::Mirror)
    }

    /// No sign change, no swap, and `fix` (the paper's when `fix` is mirror).
    pub fn with_fix(fix: Fix) -> Self {
        Self {
            signs: [1, 1, 1],
            fix,
            swap_pitch_yaw: false,
        }
    }

    /// All 32 conventions `--convention auto` tries (signs × fix × swap), the paper's first.
    pub fn candidates() -> Vec<Self> {
        let mut out = vec![Self::paper()];
        for swap_pitch_yaw in [false, true] {
            for fix in [Fix::Mirror, Fix::None] {
                for bits in 0..8u8 {
                    let s = |b: u8| if bits & b != 0 { -1 } else { 1 };
                    let c = Self {
                        signs: [s(1), s(2), s(4)],
                        fix,
                        swap_pitch_yaw,
                    };
                    if c != Self::paper() {
                        out.push(c);
                    }
                }
            }
        }
        out
    }

    /// The stored-label form of raw RQDecomp3x3 angles under this convention.
    pub fn apply(&self, raw: EulerAngles) -> EulerAngles {
        let f = apply_fix(raw, self.fix);
        let sg = |v: f64, s: i8| if s < 0 { crate::pose::wrap180(-v) } else { v };
        let (p, y, r) = (
            sg(f.pitch, self.signs[0]),
            sg(f.yaw, self.signs[1]),
            sg(f.roll, self.signs[2]),
        );
        if self.swap_pitch_yaw {
            EulerAngles::new(y, p, r)
        } else {
            EulerAngles::new(p, y, r)
        }
    }
}

impl std::fmt::Display for Convention {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if *self == Self::paper() {
            return f.write_str("paper");
        }
        let s = |v: i8| if v < 0 { '-' } else { '+' };
        write!(
            f,
            "pitch{} yaw{} roll{} fix={}{}",
            s(self.signs[0]),
            s(self.signs[1]),
            s(self.signs[2]),
            match self.fix {
                Fix::Mirror => "mirror",
                Fix::None => "none",
            },
            if self.swap_pitch_yaw {
                " swap=pitch-yaw"
            } else {
                ""
            }
        )
    }
}

/// MAE, median, 95th percentile and maximum of one axis's errors, degrees
/// (`null` in JSON when nothing was compared).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisStats {
    /// Mean absolute error.
    pub mae: f64,
    /// Median absolute error.
    pub median: f64,
    /// 95th percentile (linear interpolation, as numpy's default).
    pub p95: f64,
    /// Largest absolute error.
    pub max: f64,
}

/// The three axes' statistics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxesStats {
    /// Pitch.
    pub pitch: AxisStats,
    /// Yaw.
    pub yaw: AxisStats,
    /// Roll.
    pub roll: AxisStats,
}

impl AxesStats {
    /// The statistics of one axis.
    pub fn get(&self, axis: Axis) -> &AxisStats {
        match axis {
            Axis::Pitch => &self.pitch,
            Axis::Yaw => &self.yaw,
            Axis::Roll => &self.roll,
        }
    }

    /// Mean of the three MAEs (what `--convention auto` minimises).
    pub fn mean_mae(&self) -> f64 {
        (self.pitch.mae + self.yaw.mae + self.roll.mae) / 3.0
    }
}

/// The figures for one split (or for all samples).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Samples.
    pub n: usize,
    /// Samples the pipeline solved (including behind-camera solutions).
    pub solved: usize,
    /// Samples it could not solve.
    pub failed: usize,
    /// Fraction of compared samples with all three axes within the tolerance.
    pub within_tolerance: f64,
    /// Per-axis error statistics over the compared samples.
    pub axes: AxesStats,
    /// Solved samples whose solution lies behind the camera.
    #[serde(skip)]
    pub behind_camera: usize,
    /// Samples compared (solved and with a stored pose).
    #[serde(skip)]
    pub compared: usize,
}

/// One of the worst-agreeing samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstEntry {
    /// Image file name.
    pub image: String,
    /// Stored angles.
    pub stored: EulerAngles,
    /// Derived angles under the report's convention.
    pub derived: EulerAngles,
    /// Split of the sample.
    #[serde(skip)]
    pub split: Split,
    /// Largest per-axis error, degrees.
    #[serde(skip)]
    pub error: f64,
}

/// The `rederive` report. Its JSON is
/// `{"n","solved","failed","tolerance_deg","within_tolerance","convention","axes","splits","worst"}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RederiveReport {
    /// Samples.
    pub n: usize,
    /// Samples solved.
    pub solved: usize,
    /// Samples failed.
    pub failed: usize,
    /// The tolerance, degrees.
    pub tolerance_deg: f64,
    /// Fraction of compared samples within the tolerance on all axes.
    pub within_tolerance: f64,
    /// The convention the derived angles were put in (`"paper"` for the paper's).
    pub convention: String,
    /// Per-axis statistics over all compared samples.
    pub axes: AxesStats,
    /// The same figures per split (`"train"`, `"test"`), for the splits present.
    pub splits: BTreeMap<String, Summary>,
    /// The worst-agreeing samples, worst first.
    pub worst: Vec<WorstEntry>,
    /// The robust solver's figures, with `--solver robust` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustSummary>,
    /// The figures over all samples, with the counts JSON leaves out.
    #[serde(skip)]
    pub overall: Summary,
    /// Signs that the annotations are misread, each with its fix (see
    /// [`crate::verify::plausible`]); left out of the JSON when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::verify::plausible::Finding>,
}

fn axis_stats(mut errs: Vec<f64>) -> AxisStats {
    use crate::numeric::{mean, percentile_sorted};
    errs.sort_by(f64::total_cmp);
    AxisStats {
        mae: mean(errs.iter().copied()).unwrap_or(f64::NAN),
        median: percentile_sorted(&errs, 50.0).unwrap_or(f64::NAN),
        p95: percentile_sorted(&errs, 95.0).unwrap_or(f64::NAN),
        max: errs.last().copied().unwrap_or(f64::NAN),
    }
}

/// Which of a row's results a summary reads.
type Pick = fn(&RederiveRow) -> Option<&Result<Derivation, String>>;

fn faithful(row: &RederiveRow) -> Option<&Result<Derivation, String>> {
    Some(&row.result)
}

fn robust(row: &RederiveRow) -> Option<&Result<Derivation, String>> {
    row.robust.as_ref()
}

/// Per-axis errors of a compared sample, or `None` when it is not compared.
fn errors_of(
    row: &RederiveRow,
    convention: &Convention,
    pick: Pick,
) -> Option<(EulerAngles, EulerAngles, [f64; 3])> {
    let stored = row.stored?;
    let d = pick(row)?.as_ref().ok()?;
    let derived = convention.apply(d.raw);
    let e = Axis::ALL.map(|a| angular_distance(stored.get(a), derived.get(a)));
    Some((stored, derived, e))
}

fn errors(
    row: &RederiveRow,
    convention: &Convention,
) -> Option<(EulerAngles, EulerAngles, [f64; 3])> {
    errors_of(row, convention, faithful)
}

fn summary<'a>(
    rows: impl Iterator<Item = &'a RederiveRow>,
    tol: f64,
    convention: &Convention,
) -> Summary {
    summary_of(rows, tol, convention, faithful)
}

fn summary_of<'a>(
    rows: impl Iterator<Item = &'a RederiveRow>,
    tol: f64,
    convention: &Convention,
    pick: Pick,
) -> Summary {
    let (mut n, mut solved, mut behind, mut within) = (0, 0, 0, 0);
    let mut errs: [Vec<f64>; 3] = Default::default();
    for row in rows {
        let Some(result) = pick(row) else {
            continue;
        };
        n += 1;
        if let Ok(d) = result {
            solved += 1;
            if d.status == DeriveStatus::BehindCamera {
                behind += 1;
            }
        }
        if let Some((_, _, e)) = errors_of(row, convention, pick) {
            if e.iter().all(|v| *v <= tol) {
                within += 1;
            }
            for (k, v) in e.iter().enumerate() {
                errs[k].push(*v);
            }
        }
    }
    let compared = errs[0].len();
    let [p, y, r] = errs;
    Summary {
        n,
        solved,
        failed: n - solved,
        within_tolerance: if compared == 0 {
            f64::NAN
        } else {
            within as f64 / compared as f64
        },
        axes: AxesStats {
            pitch: axis_stats(p),
            yaw: axis_stats(y),
            roll: axis_stats(r),
        },
        behind_camera: behind,
        compared,
    }
}

/// `--solver robust`: the robust solver's figures against the stored angles, beside
/// the faithful ones (JSON key `"robust"`, present only then).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustSummary {
    /// Samples the robust solver solved.
    pub solved: usize,
    /// Samples it could not solve.
    pub failed: usize,
    /// Robust solutions still behind the camera (no in-front solution found).
    pub behind_camera: usize,
    /// Faithful solutions behind the camera.
    pub faithful_behind_camera: usize,
    /// Samples where the robust and the faithful angles differ by more than the
    /// tolerance on some axis (where the faithful solve fell into a different minimum).
    pub differs_from_faithful: usize,
    /// Fraction of compared samples with all three robust axes within the tolerance.
    pub within_tolerance: f64,
    /// Per-axis statistics of stored against robust angles.
    pub axes: AxesStats,
}

fn robust_summary(
    rows: &[RederiveRow],
    tol: f64,
    convention: &Convention,
) -> Option<RobustSummary> {
    if !rows.iter().any(|r| r.robust.is_some()) {
        return None;
    }
    let s = summary_of(rows.iter(), tol, convention, robust);
    let differs = rows
        .iter()
        .filter(|r| match (&r.result, &r.robust) {
            (Ok(f), Some(Ok(b))) => {
                let (f, b) = (convention.apply(f.raw), convention.apply(b.raw));
                Axis::ALL
                    .iter()
                    .any(|&a| angular_distance(f.get(a), b.get(a)) > tol)
            }
            _ => false,
        })
        .count();
    let faithful_behind = rows
        .iter()
        .filter(|r| {
            r.robust.is_some()
                && matches!(&r.result, Ok(d) if d.status == DeriveStatus::BehindCamera)
        })
        .count();
    Some(RobustSummary {
        solved: s.solved,
        failed: s.failed,
        behind_camera: s.behind_camera,
        faithful_behind_camera: faithful_behind,
        differs_from_faithful: differs,
        within_tolerance: s.within_tolerance,
        axes: s.axes,
    })
}

/// Summarises the rows under `convention`: overall and per split, and the `worst_n`
/// samples with the largest per-axis error.
pub fn summarize(
    rows: &[RederiveRow],
    tolerance_deg: f64,
    worst_n: usize,
    convention: &Convention,
) -> RederiveReport {
    let overall = summary(rows.iter(), tolerance_deg, convention);
    let mut splits = BTreeMap::new();
    for split in Split::ALL {
        if rows.iter().any(|r| r.split == split) {
            splits.insert(
                split.name().to_string(),
                summary(
                    rows.iter().filter(|r| r.split == split),
                    tolerance_deg,
                    convention,
                ),
            );
        }
    }
    let mut worst: Vec<WorstEntry> = rows
        .iter()
        .filter_map(|row| {
            let (stored, derived, e) = errors(row, convention)?;
            Some(WorstEntry {
                image: row.image.clone(),
                stored,
                derived,
                split: row.split,
                error: e.iter().copied().fold(0.0, f64::max),
            })
        })
        .collect();
    worst.sort_by(|a, b| {
        b.error
            .total_cmp(&a.error)
            .then_with(|| a.image.cmp(&b.image))
    });
    worst.truncate(worst_n);
    RederiveReport {
        n: overall.n,
        solved: overall.solved,
        failed: overall.failed,
        tolerance_deg,
        within_tolerance: overall.within_tolerance,
        convention: convention.to_string(),
        axes: overall.axes,
        splits,
        worst,
        robust: robust_summary(rows, tolerance_deg, convention),
        overall,
        warnings: Vec::new(),
    }
}

/// `--convention auto`: the candidate under which stored and derived agree best (lowest
/// mean of the three MAEs; ties keep the earlier candidate, so the paper's wins ties when
/// listed first), with its report. Without any compared sample the first candidate (or
/// the paper's, when `candidates` is empty) is reported.
pub fn best_convention(
    rows: &[RederiveRow],
    tolerance_deg: f64,
    worst_n: usize,
    candidates: &[Convention],
) -> (Convention, RederiveReport) {
    let mut best = candidates
        .first()
        .copied()
        .unwrap_or_else(Convention::paper);
    let mut best_score = f64::INFINITY;
    for c in candidates {
        let s = summary(rows.iter(), tolerance_deg, c).axes.mean_mae();
        if s < best_score {
            best_score = s;
            best = *c;
        }
    }
    (best, summarize(rows, tolerance_deg, worst_n, &best))
}

/// The header of `--out FILE.csv`.
pub const CSV_HEADER: [&str; 10] = [
    "split",
    "image",
    "stored_pitch",
    "stored_yaw",
    "stored_roll",
    "derived_pitch",
    "derived_yaw",
    "derived_roll",
    "reproj_rmse_px",
    "status",
];

/// The `--out` header as one comma-separated line (no newline).
pub fn csv_header() -> String {
    CSV_HEADER.join(",")
}

/// One `--out` record for a row: empty fields where there is no value; status `ok`,
/// `behind_camera` or `failed: REASON`.
pub fn csv_record(row: &RederiveRow, convention: &Convention) -> Vec<String> {
    let f = |v: f64| format!("{v:.6}");
    let mut rec = vec![row.split.name().to_string(), row.image.clone()];
    match row.stored {
        Some(s) => rec.extend([f(s.pitch), f(s.yaw), f(s.roll)]),
        None => rec.extend([String::new(), String::new(), String::new()]),
    }
    rec.extend(derivation_fields(&row.result, convention));
    rec
}

/// The extra `--out` columns with `--solver robust`, after [`CSV_HEADER`].
pub const CSV_ROBUST_HEADER: [&str; 5] = [
    "robust_pitch",
    "robust_yaw",
    "robust_roll",
    "robust_reproj_rmse_px",
    "robust_status",
];

fn derivation_fields(result: &Result<Derivation, String>, convention: &Convention) -> [String; 5] {
    let f = |v: f64| format!("{v:.6}");
    match result {
        Ok(d) => {
            let a = convention.apply(d.raw);
            [
                f(a.pitch),
                f(a.yaw),
                f(a.roll),
                f(d.reproj_rmse_px),
                d.status.name().to_string(),
            ]
        }
        Err(e) => [
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            format!("failed: {e}"),
        ],
    }
}

/// The whole `--out` file: [`CSV_HEADER`] and one [`csv_record`] per row, quoted where
/// needed; when any row carries a robust result, the [`CSV_ROBUST_HEADER`] columns follow.
pub fn csv_document(rows: &[RederiveRow], convention: &Convention) -> crate::Result<Vec<u8>> {
    let with_robust = rows.iter().any(|r| r.robust.is_some());
    let mut w = csv::Writer::from_writer(Vec::new());
    let err = |e: csv::Error| crate::Error::Invalid(format!("writing the CSV: {e}"));
    let mut header: Vec<&str> = CSV_HEADER.to_vec();
    if with_robust {
        header.extend(CSV_ROBUST_HEADER);
    }
    w.write_record(&header).map_err(err)?;
    for row in rows {
        let mut rec = csv_record(row, convention);
        if with_robust {
            match &row.robust {
                Some(r) => rec.extend(derivation_fields(r, convention)),
                None => rec.extend(std::iter::repeat_n(String::new(), 5)),
            }
        }
        w.write_record(&rec).map_err(err)?;
    }
    w.into_inner()
        .map_err(|e| crate::Error::Invalid(format!("writing the CSV: {e}")))
}

impl Report for RederiveReport {
    fn tables(&self) -> Vec<TableData> {
        let mut counts = TableData::new(
            Some("Re-derived samples"),
            [
                "scope",
                "n",
                "solved",
                "failed",
                "behind camera",
                "compared",
                "within tolerance",
            ],
        );
        let mut axes = TableData::new(
            Some(&format!(
                "Stored vs derived, degrees (convention: {})",
                self.convention
            ) as &str),
            ["scope", "axis", "MAE", "median", "p95", "max"],
        );
        let mut scopes: Vec<(&str, &Summary)> = vec![("all", &self.overall)];
        scopes.extend(self.splits.iter().map(|(k, v)| (k.as_str(), v)));
        for (name, s) in scopes {
            counts.push([
                name.to_string(),
                s.n.to_string(),
                s.solved.to_string(),
                s.failed.to_string(),
                s.behind_camera.to_string(),
                s.compared.to_string(),
                fmt_pct(s.within_tolerance, 2),
            ]);
            for a in Axis::ALL {
                let st = s.axes.get(a);
                axes.push([
                    name.to_string(),
                    a.name().to_string(),
                    fmt_f(st.mae, 3),
                    fmt_f(st.median, 3),
                    fmt_f(st.p95, 3),
                    fmt_f(st.max, 3),
                ]);
            }
        }
        let mut worst = TableData::new(
            Some("Worst agreement"),
            [
                "image",
                "split",
                "stored p/y/r",
                "derived p/y/r",
                "max error",
            ],
        );
        let pyr = |e: &EulerAngles| format!("{:.1} / {:.1} / {:.1}", e.pitch, e.yaw, e.roll);
        for w in &self.worst {
            worst.push([
                w.image.clone(),
                w.split.name().to_string(),
                pyr(&w.stored),
                pyr(&w.derived),
                fmt_f(w.error, 2),
            ]);
        }
        let mut tables = vec![counts, axes, worst];
        if let Some(r) = &self.robust {
            let mut t = TableData::new(
                Some("Robust solver beside the faithful one"),
                ["figure", "value"],
            );
            t.push(["solved".to_string(), r.solved.to_string()]);
            t.push(["failed".to_string(), r.failed.to_string()]);
            t.push([
                "faithful behind camera".to_string(),
                r.faithful_behind_camera.to_string(),
            ]);
            t.push([
                "robust behind camera".to_string(),
                r.behind_camera.to_string(),
            ]);
            t.push([
                "robust differs from faithful".to_string(),
                r.differs_from_faithful.to_string(),
            ]);
            t.push([
                "within tolerance".to_string(),
                fmt_pct(r.within_tolerance, 2),
            ]);
            for a in Axis::ALL {
                let st = r.axes.get(a);
                t.push([
                    format!("{} MAE / p95 / max", a.name()),
                    format!(
                        "{} / {} / {}",
                        fmt_f(st.mae, 3),
                        fmt_f(st.p95, 3),
                        fmt_f(st.max, 3)
                    ),
                ]);
            }
            tables.push(t);
        }
        tables
    }

    fn notes(&self) -> Vec<String> {
        vec![format!(
            "tolerance {} deg; within tolerance = all three axes within it, over compared samples",
            self.tolerance_deg
        )]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_p95_agree_with_stats_to_the_bit() {
        // One percentile rule (crate::numeric) behind both reports.
        let v = vec![0.3, 5.0, 1.2, 7.7, 2.0, 9.9, 0.05];
        let r = axis_stats(v.clone());
        let s = crate::stats::Summary::of(&v);
        assert_eq!(r.median.to_bits(), s.median.unwrap().to_bits());
        assert_eq!(r.p95.to_bits(), s.p95.unwrap().to_bits());
        assert_eq!(r.max, s.max.unwrap());
        assert!((r.mae - s.mean.unwrap()).abs() < 1e-15);
    }
    use nalgebra::Vector3;

    fn derivation(raw: EulerAngles, status: DeriveStatus) -> Derivation {
        Derivation {
            rvec: Vector3::zeros(),
            tvec: Vector3::new(0.0, 0.0, 1.0),
            raw,
            angles: apply_fix(raw, Fix::Mirror),
            reproj_rmse_px: 0.5,
            status,
            iterations: 3,
        }
    }

    fn row(
        split: Split,
        image: &str,
        stored: Option<(f64, f64, f64)>,
        raw: Option<(f64, f64, f64)>,
    ) -> RederiveRow {
        RederiveRow {
            split,
            image: image.into(),
            stored: stored.map(|s| EulerAngles::new(s.0, s.1, s.2)),
            result: raw
                .map(|r| derivation(EulerAngles::new(r.0, r.1, r.2), DeriveStatus::Ok))
                .ok_or_else(|| "degenerate points".to_string()),
            robust: None,
        }
    }

    fn rows() -> Vec<RederiveRow> {
        vec![
            // raw pitch 170 -> mirror 10: errors (0, 0, 0).
            row(
                Split::Train,
                "a.jpg",
                Some((10.0, 20.0, 5.0)),
                Some((170.0, 20.0, 5.0)),
            ),
            // errors (2, 0.5, 0): pitch wraps across ±180 -> mirror gives -10 vs stored -8.
            row(
                Split::Train,
                "b.jpg",
                Some((-8.0, -30.5, 0.0)),
                Some((-170.0, -30.0, 0.0)),
            ),
            // errors (0, 4, 1).
            row(
                Split::Test,
                "c.jpg",
                Some((0.0, 179.0, 1.0)),
                Some((180.0, -177.0, 0.0)),
            ),
            row(Split::Test, "d.jpg", Some((0.0, 0.0, 0.0)), None),
            row(Split::Test, "e.jpg", None, Some((180.0, 0.0, 0.0))),
        ]
    }

    #[test]
    fn figures_by_hand() {
        let rep = summarize(&rows(), 1.0, 2, &Convention::paper());
        assert_eq!((rep.n, rep.solved, rep.failed), (5, 4, 1));
        assert_eq!(rep.overall.compared, 3);
        // pitch errors {0, 2, 0}; yaw {0, 0.5, 4}; roll {0, 0, 1}.
        assert!((rep.axes.pitch.mae - 2.0 / 3.0).abs() < 1e-12);
        assert!((rep.axes.yaw.mae - 1.5).abs() < 1e-12);
        assert!((rep.axes.yaw.median - 0.5).abs() < 1e-12);
        // numpy: percentile([0, 0.5, 4], 95) = 0.5 + 0.9 * 3.5 = 3.65.
        assert!((rep.axes.yaw.p95 - 3.65).abs() < 1e-12);
        assert!((rep.axes.roll.max - 1.0).abs() < 1e-12);
        // Only a.jpg has all three axes within 1 deg.
        assert!((rep.within_tolerance - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(rep.worst.len(), 2);
        assert_eq!(rep.worst[0].image, "c.jpg");
        assert_eq!(rep.worst[1].image, "b.jpg");
        let test = &rep.splits["test"];
        assert_eq!(
            (test.n, test.solved, test.failed, test.compared),
            (3, 2, 1, 1)
        );
        assert!((test.axes.yaw.mae - 4.0).abs() < 1e-12);
    }

    #[test]
    fn json_has_the_issue_keys() {
        let rep = summarize(&rows(), 1.0, 5, &Convention::paper());
        let v: serde_json::Value =
            serde_json::from_str(&crate::render::render(&rep, crate::render::Format::Json))
                .unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut want = vec![
            "n",
            "solved",
            "failed",
            "tolerance_deg",
            "within_tolerance",
            "convention",
            "axes",
            "splits",
            "worst",
        ];
        want.sort();
        let mut got = keys.clone();
        got.sort();
        assert_eq!(got, want);
        assert_eq!(v["convention"], "paper");
        assert!(v["axes"]["yaw"]["p95"].is_number());
        assert!(v["splits"]["train"]["axes"]["roll"]["mae"].is_number());
        let w = &v["worst"][0];
        assert_eq!(w["image"], "c.jpg");
        assert_eq!(w["derived"]["yaw"], -177.0);
        assert_eq!(w.as_object().unwrap().len(), 3);
    }

    #[test]
    fn auto_finds_a_sign_flip_and_a_swap() {
        // Stored labels are the paper's angles with yaw negated and pitch/yaw swapped.
        let raws = [
            (170.0, 20.0, 5.0),
            (-160.0, -40.0, 12.0),
            (150.0, 60.0, -20.0),
        ];
        let target = Convention {
            signs: [1, -1, 1],
            fix: Fix::Mirror,
            swap_pitch_yaw: true,
        };
        let rows: Vec<RederiveRow> = raws
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let raw = EulerAngles::new(r.0, r.1, r.2);
                let s = target.apply(raw);
                RederiveRow {
                    split: Split::Train,
                    image: format!("{i}.jpg"),
                    stored: Some(s),
                    result: Ok(derivation(raw, DeriveStatus::Ok)),
                    robust: None,
                }
            })
            .collect();
        // Hand check of one: raw (170, 20, 5) -> mirror (10, 20, 5) -> yaw negated (10, -20, 5)
        // -> swapped (-20, 10, 5).
        assert_eq!(rows[0].stored, Some(EulerAngles::new(-20.0, 10.0, 5.0)));
        let (best, rep) = best_convention(&rows, 1.0, 3, &Convention::candidates());
        assert_eq!(best, target);
        assert!(rep.axes.mean_mae() < 1e-12);
        assert_eq!(rep.within_tolerance, 1.0);
        assert_eq!(
            rep.convention,
            "pitch+ yaw- roll+ fix=mirror swap=pitch-yaw"
        );
        let paper = summarize(&rows, 1.0, 3, &Convention::paper());
        assert!(paper.axes.mean_mae() > 5.0);
    }

    #[test]
    fn candidates_are_distinct_and_paper_first() {
        let c = Convention::candidates();
        assert_eq!(c.len(), 32);
        assert_eq!(c[0], Convention::paper());
        for i in 0..c.len() {
            for j in 0..i {
                assert_ne!(c[i], c[j]);
            }
        }
    }

    #[test]
    fn csv_rows() {
        assert_eq!(
            csv_header(),
            "split,image,stored_pitch,stored_yaw,stored_roll,derived_pitch,derived_yaw,derived_roll,reproj_rmse_px,status"
        );
        let r = rows();
        let rec = csv_record(&r[0], &Convention::paper());
        assert_eq!(rec[0], "train");
        assert_eq!(rec[5], "10.000000");
        assert_eq!(rec[9], "ok");
        let rec = csv_record(&r[3], &Convention::paper());
        assert_eq!(rec[9], "failed: degenerate points");
        assert_eq!(rec[5], "");
        assert_eq!(rec.len(), 10);
        let table = crate::render::render(
            &summarize(&r, 1.0, 2, &Convention::paper()),
            crate::render::Format::Table,
        );
        assert!(table.contains("c.jpg"));
    }
}
