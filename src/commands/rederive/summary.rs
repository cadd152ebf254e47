//! Stored against re-derived: per-axis error statistics, per split and overall, the
//! worst samples, and the convention search.

use super::*;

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
    pub(crate) fn mean_mae(&self) -> f64 {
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
    /// [`crate::commands::verify::plausible`]); left out of the JSON when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::commands::verify::plausible::Finding>,
}

impl crate::error::hint::Spell for RederiveReport {
    fn spell(&mut self, speller: crate::error::hint::Speller) {
        self.warnings.spell(speller);
    }
}

pub(super) fn axis_stats(mut errs: Vec<f64>) -> AxisStats {
    use crate::vocab::numeric::{mean, percentile_sorted};
    errs.sort_by(f64::total_cmp);
    AxisStats {
        mae: mean(errs.iter().copied()).unwrap_or(f64::NAN),
        median: percentile_sorted(&errs, 50.0).unwrap_or(f64::NAN),
        p95: percentile_sorted(&errs, 95.0).unwrap_or(f64::NAN),
        max: errs.last().copied().unwrap_or(f64::NAN),
    }
}

/// Which of a row's results a summary reads.
pub(super) type Pick = fn(&RederiveRow) -> Option<&Result<Derivation, SampleError>>;

pub(super) fn faithful(row: &RederiveRow) -> Option<&Result<Derivation, SampleError>> {
    Some(&row.result)
}

pub(super) fn robust(row: &RederiveRow) -> Option<&Result<Derivation, SampleError>> {
    row.robust.as_ref()
}

/// Per-axis errors of a compared sample, or `None` when it is not compared.
pub(super) fn errors_of(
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

pub(super) fn errors(
    row: &RederiveRow,
    convention: &Convention,
) -> Option<(EulerAngles, EulerAngles, [f64; 3])> {
    errors_of(row, convention, faithful)
}

pub(super) fn summary<'a>(
    rows: impl Iterator<Item = &'a RederiveRow>,
    tol: f64,
    convention: &Convention,
) -> Summary {
    summary_of(rows, tol, convention, faithful)
}

pub(super) fn summary_of<'a>(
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

pub(super) fn robust_summary(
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
