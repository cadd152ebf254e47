//! Descriptive statistics of a list of numbers: mean, population standard
//! deviation and percentiles by linear interpolation (numpy's default method).

pub(crate) use crate::vocab::numeric::percentile_sorted;
use serde::Serialize;

/// Mean, spread and percentiles of one quantity. Every statistic is `None`
/// (JSON `null`) when no finite value was given.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Summary {
    /// How many finite values were summarised.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: Option<f64>,
    /// Population standard deviation (divides by `n`, numpy's `ddof=0`).
    pub std: Option<f64>,
    /// Smallest value.
    pub min: Option<f64>,
    /// 5th percentile.
    pub p5: Option<f64>,
    /// 25th percentile.
    pub p25: Option<f64>,
    /// 50th percentile.
    pub median: Option<f64>,
    /// 75th percentile.
    pub p75: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

impl Summary {
    /// Summarises the finite values of `values`; NaN and infinities are skipped.
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return Self::default();
        }
        v.sort_by(f64::total_cmp);
        let mean = crate::vocab::numeric::mean(v.iter().copied()).unwrap_or_default();
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / v.len() as f64;
        Self {
            n: v.len(),
            mean: Some(mean),
            std: Some(var.sqrt()),
            min: v.first().copied(),
            p5: percentile_sorted(&v, 5.0),
            p25: percentile_sorted(&v, 25.0),
            median: percentile_sorted(&v, 50.0),
            p75: percentile_sorted(&v, 75.0),
            p95: percentile_sorted(&v, 95.0),
            max: v.last().copied(),
        }
    }

    /// The statistics in table order with their names:
    /// mean, std, min, p5, p25, median, p75, p95, max.
    pub fn named(&self) -> [(&'static str, Option<f64>); 9] {
        [
            ("mean", self.mean),
            ("std", self.std),
            ("min", self.min),
            ("p5", self.p5),
            ("p25", self.p25),
            ("median", self.median),
            ("p75", self.p75),
            ("p95", self.p95),
            ("max", self.max),
        ]
    }
}

/// Mean, minimum, median and maximum of a list of counts (e.g. head images
/// per source image). All `None` for an empty list.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct CountSummary {
    /// How many counts (e.g. how many source images).
    pub n: usize,
    /// Mean count.
    pub mean: Option<f64>,
    /// Smallest count.
    pub min: Option<u64>,
    /// Median count (may end in .5).
    pub median: Option<f64>,
    /// Largest count.
    pub max: Option<u64>,
}

impl CountSummary {
    /// Summarises `counts`.
    pub fn of(counts: &[u64]) -> Self {
        let mut v = counts.to_vec();
        v.sort_unstable();
        let f: Vec<f64> = v.iter().map(|&c| c as f64).collect();
        Self {
            n: v.len(),
            mean: crate::vocab::numeric::mean(f.iter().copied()),
            min: v.first().copied(),
            median: percentile_sorted(&f, 50.0),
            max: v.last().copied(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_by_hand() {
        // Values 2, 4, 4, 4, 5, 5, 7, 9: mean 5, population std 2.
        let s = Summary::of(&[9.0, 2.0, f64::NAN, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0]);
        assert_eq!(s.n, 8);
        assert_eq!(s.mean, Some(5.0));
        assert_eq!(s.std, Some(2.0));
        assert_eq!(s.min, Some(2.0));
        assert_eq!(s.max, Some(9.0));
        assert_eq!(s.median, Some(4.5));
        // p75: h = 0.75 * 7 = 5.25 -> 5 + 0.25 * (7 - 5) = 5.5
        assert_eq!(s.p75, Some(5.5));
        assert_eq!(Summary::of(&[]).mean, None);
    }

    #[test]
    fn counts_by_hand() {
        let c = CountSummary::of(&[3, 1, 2, 10]);
        assert_eq!(
            (c.min, c.max, c.median, c.mean),
            (Some(1), Some(10), Some(2.5), Some(4.0))
        );
    }
}
