//! Numbers: one home for the statistics every report prints, so that `stats`,
//! `rederive`, `eval` and `diff` agree to the last bit on the same values.
//!
//! - [`percentile_sorted`]: numpy's default `linear` rule, `p` on the 0–100 scale.
//! - [`mean`] and [`median`] (the 50th percentile by the same rule).
//! - Angle wrapping: [`wrap180`] and [`angular_distance`].

pub use crate::vocab::pose::{angular_distance, wrap180};

/// The `p`-th percentile (0..=100) of an ascending slice, interpolating linearly
/// between the two nearest ranks as numpy's default `linear` method does: the
/// virtual index is `q·(n−1)` with `q = p/100`, and the interpolation is computed
/// from the nearer end as numpy's `_lerp` does (so `t = 1` gives exactly the upper
/// value). `None` when empty or `p` is outside `[0, 100]`.
pub(crate) fn percentile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() || !(0.0..=100.0).contains(&p) {
        return None;
    }
    let n = sorted.len();
    let h = (p / 100.0) * (n - 1) as f64;
    let lo = (h.floor() as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    let t = h - lo as f64;
    let (a, b) = (sorted[lo], sorted[hi]);
    let d = b - a;
    Some(if t >= 0.5 {
        b - d * (1.0 - t)
    } else {
        a + d * t
    })
}

/// The arithmetic mean; `None` when there are no values.
pub fn mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (s, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// The median: the 50th percentile by [`percentile_sorted`]'s rule (the mean of
/// the two middle values for an even count); `None` when empty.
pub fn median(mut values: Vec<f64>) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    percentile_sorted(&values, 50.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_as_numpy_gives_them() {
        // numpy.percentile([1, 2, 3, 4], [50, 25, 0, 100]) = 2.5, 1.75, 1, 4;
        // numpy.percentile([0, 0.5, 4], 95) = 3.65; [1, 2, 3, 4], 2.5 → 1.075.
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile_sorted(&v, 50.0), Some(2.5));
        assert_eq!(percentile_sorted(&v, 25.0), Some(1.75));
        assert_eq!(percentile_sorted(&v, 0.0), Some(1.0));
        assert_eq!(percentile_sorted(&v, 100.0), Some(4.0));
        assert!((percentile_sorted(&v, 2.5).unwrap() - 1.075).abs() < 1e-12);
        assert!((percentile_sorted(&v, 97.5).unwrap() - 3.925).abs() < 1e-12);
        assert!((percentile_sorted(&[0.0, 0.5, 4.0], 95.0).unwrap() - 3.65).abs() < 1e-12);
        assert_eq!(percentile_sorted(&[7.0], 95.0), Some(7.0));
        assert_eq!(percentile_sorted(&[], 50.0), None);
        assert_eq!(percentile_sorted(&v, 101.0), None);
    }

    #[test]
    fn means_and_medians() {
        assert_eq!(mean([1.0, 2.0, 6.0]), Some(3.0));
        assert_eq!(mean(Vec::new()), None);
        assert_eq!(median(vec![3.0, 1.0, 2.0, 10.0]), Some(2.5));
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(Vec::new()), None);
    }
}
