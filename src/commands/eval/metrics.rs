//! The per-sample errors and their summaries, in degrees (definitions in `docs/metrics.md`).
//!
//! Per-axis arrays are in the crate's axis order `[pitch, yaw, roll]`.

use nalgebra::{Matrix3, Vector3};

use super::report::{AbsSpread, Mae, Maev, PerAxis, Within, YawBin};
use super::{Vectors, Wrap};
use crate::vocab::pose::EulerAngles;

/// Lower edges of the `|yaw|` bins (degrees); the last bin has no upper edge.
pub(crate) const YAW_BIN_EDGES: [f64; 4] = [0.0, 30.0, 60.0, 90.0];

/// The errors of one prediction against its label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SampleErrors {
    /// Plain `|pred − label|` per axis, `[pitch, yaw, roll]`.
    pub abs: [f64; 3],
    /// The wrapped difference per axis under the chosen [`Wrap`] (equal to `abs` for `Wrap::None`).
    pub wrapped: [f64; 3],
    /// The geodesic angle between the two rotation matrices.
    pub geodesic: f64,
    /// DAD-3DHeads' pose error `‖I − R_pred·R_labelᵀ‖_F`.
    pub frobenius: f64,
    /// The mean angle between corresponding columns (or rows) of the two matrices.
    pub vector: f64,
    /// The angle between each pair of corresponding columns (or rows): first, second, third.
    pub vectors: [f64; 3],
}

/// The per-axis error of a difference `d = pred − label` under `wrap`.
pub(crate) fn wrapped_error(d: f64, wrap: Wrap) -> f64 {
    match wrap {
        Wrap::None => d.abs(),
        Wrap::W360 => {
            let m = d.abs().rem_euclid(360.0);
            m.min(360.0 - m)
        }
        Wrap::SixDRepNet => d
            .abs()
            .min((d + 360.0).abs())
            .min((d - 360.0).abs())
            .min((d + 180.0).abs())
            .min((d - 180.0).abs()),
    }
}

/// The angle in degrees of the rotation `aᵀ·b`: `arccos((tr(aᵀb) − 1)/2)`, computed as
/// `atan2(‖v‖, tr − 1)` with `v` the skew part of `aᵀb`, which is the same angle but
/// accurate near 0° and 180°, where the arccos form loses digits.
pub(crate) fn geodesic_deg(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let r = a.transpose() * b;
    let tr = r.trace();
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    v.norm().atan2(tr - 1.0).to_degrees()
}

/// The angle in degrees between two vectors, `atan2(‖a×b‖, a·b)`.
pub(crate) fn vector_angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b)).to_degrees()
}

#[cfg(test)]
/// The mean angle between corresponding columns (or rows) of two rotation matrices.
pub(crate) fn vector_error_deg(a: &Matrix3<f64>, b: &Matrix3<f64>, vectors: Vectors) -> f64 {
    let v = vector_errors_deg(a, b, vectors);
    (v[0] + v[1] + v[2]) / 3.0
}

/// The angle between each pair of corresponding columns (or rows) of two rotation matrices.
pub(crate) fn vector_errors_deg(a: &Matrix3<f64>, b: &Matrix3<f64>, vectors: Vectors) -> [f64; 3] {
    [0, 1, 2].map(|k| match vectors {
        Vectors::Columns => vector_angle_deg(&a.column(k).into_owned(), &b.column(k).into_owned()),
        Vectors::Rows => vector_angle_deg(
            &a.row(k).transpose().into_owned(),
            &b.row(k).transpose().into_owned(),
        ),
    })
}

/// DAD-3DHeads' pose error (`benchmark.py`): the Frobenius norm `‖I − A·Bᵀ‖_F` of two
/// rotation matrices: `√(6 − 2·tr(A·Bᵀ)) = 2√2·sin(θ/2)` for their geodesic angle θ,
/// between 0 and 2√2.
pub(crate) fn frobenius(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (Matrix3::identity() - a * b.transpose()).norm()
}

/// All errors of `pred` against `label`; the geodesic error, the Frobenius pose error and
/// MAEV compare the predicted matrix `rotation` (and `vecs`) with the label's matrix
/// `label_rotation`, both built by one convention.
pub(crate) fn sample_errors_with(
    pred: &EulerAngles,
    label: &EulerAngles,
    rotation: &Matrix3<f64>,
    label_rotation: &Matrix3<f64>,
    vecs: &Matrix3<f64>,
    wrap: Wrap,
    vectors: Vectors,
) -> SampleErrors {
    let p = pred.to_array();
    let g = label.to_array();
    let mut abs = [0.0; 3];
    let mut wrapped = [0.0; 3];
    for k in 0..3 {
        let d = p[k] - g[k];
        abs[k] = d.abs();
        wrapped[k] = wrapped_error(d, wrap);
    }
    let each = vector_errors_deg(vecs, label_rotation, vectors);
    SampleErrors {
        abs,
        wrapped,
        geodesic: geodesic_deg(rotation, label_rotation),
        frobenius: frobenius(rotation, label_rotation),
        vector: (each[0] + each[1] + each[2]) / 3.0,
        vectors: each,
    }
}

/// [`crate::vocab::numeric::mean`] with the report's convention: NaN when there are no values.
pub fn mean(values: impl IntoIterator<Item = f64>) -> f64 {
    crate::vocab::numeric::mean(values).unwrap_or(f64::NAN)
}

/// [`crate::vocab::numeric::median`] with the report's convention: NaN when empty.
pub fn median(values: Vec<f64>) -> f64 {
    crate::vocab::numeric::median(values).unwrap_or(f64::NAN)
}

/// Per-axis means of `[pitch, yaw, roll]` errors and the mean of the three.
pub fn mae(errors: impl IntoIterator<Item = [f64; 3]>) -> Mae {
    let mut s = [0.0; 3];
    let mut n = 0usize;
    for e in errors {
        for k in 0..3 {
            s[k] += e[k];
        }
        n += 1;
    }
    Mae::from_axes(s.map(|v| if n == 0 { f64::NAN } else { v / n as f64 }))
}

/// The population standard deviation (numpy's `std`, `ddof = 0`), two-pass; NaN when empty.
pub(crate) fn std_dev(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let m = mean(values.iter().copied());
    let ss: f64 = values.iter().map(|v| (v - m) * (v - m)).sum();
    (ss / values.len() as f64).sqrt()
}

/// The share of `values` that are `<= threshold` (NaN when empty).
pub(crate) fn share_within(values: &[f64], threshold: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.iter().filter(|&&v| v <= threshold).count() as f64 / values.len() as f64
}

/// Per-axis median and standard deviation of the plain absolute errors.
pub(crate) fn abs_error_spread(errors: &[SampleErrors]) -> AbsSpread {
    let axis = |k: usize| -> Vec<f64> { errors.iter().map(|e| e.abs[k]).collect() };
    let (p, y, r) = (axis(0), axis(1), axis(2));
    AbsSpread {
        median: PerAxis {
            pitch: median(p.clone()),
            yaw: median(y.clone()),
            roll: median(r.clone()),
        },
        std: PerAxis {
            pitch: std_dev(&p),
            yaw: std_dev(&y),
            roll: std_dev(&r),
        },
    }
}

/// Accuracy within each threshold: the share of images whose largest plain axis error,
/// and whose geodesic error, is at most the threshold (degrees).
pub fn accuracy(errors: &[SampleErrors], thresholds: &[f64]) -> Vec<Within> {
    let max_axis: Vec<f64> = errors
        .iter()
        .map(|e| e.abs[0].max(e.abs[1]).max(e.abs[2]))
        .collect();
    let geo: Vec<f64> = errors.iter().map(|e| e.geodesic).collect();
    thresholds
        .iter()
        .map(|&t| Within {
            threshold: t,
            max_axis: share_within(&max_axis, t),
            geodesic: share_within(&geo, t),
        })
        .collect()
}

/// MAEV per vector and their mean.
pub fn maev(errors: &[SampleErrors], vectors: Vectors) -> Maev {
    let v = [0, 1, 2].map(|k| mean(errors.iter().map(|e| e.vectors[k])));
    Maev {
        vectors,
        v1: v[0],
        v2: v[1],
        v3: v[2],
        mean: mean(errors.iter().map(|e| e.vector)),
    }
}

/// The bin of `|yaw|` (an index into [`YAW_BIN_EDGES`]).
pub(crate) fn yaw_bin(yaw: f64) -> usize {
    let a = yaw.abs();
    YAW_BIN_EDGES.iter().rposition(|&lo| a >= lo).unwrap_or(0)
}

/// The plain MAE per `|label yaw|` bin; `label_yaw[i]` belongs to `errors[i]`.
pub fn yaw_bins(label_yaw: &[f64], errors: &[SampleErrors]) -> Vec<YawBin> {
    (0..YAW_BIN_EDGES.len())
        .map(|b| {
            let members: Vec<[f64; 3]> = label_yaw
                .iter()
                .zip(errors)
                .filter(|(y, _)| yaw_bin(**y) == b)
                .map(|(_, e)| e.abs)
                .collect();
            YawBin {
                lo: YAW_BIN_EDGES[b],
                hi: YAW_BIN_EDGES.get(b + 1).copied(),
                n: members.len(),
                mae: mae(members),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_by_hand() {
        // 179 vs -179: plain 358, circular 2.
        assert_eq!(wrapped_error(-358.0, Wrap::None), 358.0);
        assert!((wrapped_error(-358.0, Wrap::W360) - 2.0).abs() < 1e-12);
        assert!((wrapped_error(-358.0, Wrap::SixDRepNet) - 2.0).abs() < 1e-12);
        // A 180° flip costs nothing under 6DRepNet's rule, 180 under the circular one.
        assert_eq!(wrapped_error(180.0, Wrap::SixDRepNet), 0.0);
        assert_eq!(wrapped_error(180.0, Wrap::W360), 180.0);
        // 6DRepNet caps at 90.
        assert_eq!(wrapped_error(90.0, Wrap::SixDRepNet), 90.0);
        assert!((wrapped_error(100.0, Wrap::SixDRepNet) - 80.0).abs() < 1e-12);
        // Beyond a full turn the circular distance still lies in [0, 180].
        assert!((wrapped_error(390.0, Wrap::W360) - 30.0).abs() < 1e-12);
    }

    #[test]
    fn geodesic_of_pure_rotations() {
        let a = EulerAngles::new(0.0, 0.0, 0.0).to_matrix();
        let b = EulerAngles::new(0.0, 37.0, 0.0).to_matrix();
        assert!((geodesic_deg(&a, &b) - 37.0).abs() < 1e-12);
        let c = EulerAngles::new(0.0, 0.0, 180.0).to_matrix();
        assert!((geodesic_deg(&a, &c) - 180.0).abs() < 1e-9);
        assert_eq!(geodesic_deg(&b, &b), 0.0);
        // A pure yaw turns the x and z columns by the angle and leaves y: mean 2/3 of it.
        assert!((vector_error_deg(&a, &b, Vectors::Columns) - 37.0 * 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn bins_and_median() {
        assert_eq!(yaw_bin(0.0), 0);
        assert_eq!(yaw_bin(-29.99), 0);
        assert_eq!(yaw_bin(30.0), 1);
        assert_eq!(yaw_bin(-60.0), 2);
        assert_eq!(yaw_bin(90.0), 3);
        assert_eq!(yaw_bin(170.0), 3);
        assert_eq!(median(vec![3.0, 1.0, 2.0, 10.0]), 2.5);
        assert!(mean(Vec::new()).is_nan());
    }
}
