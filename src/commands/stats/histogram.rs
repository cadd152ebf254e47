//! Angle bins over [−90°, 90°] of a fixed width, plus an underflow bin
//! (below −90°) and an overflow bin (above 90°).
//!
//! Regular bins are half-open `[lo, hi)` except the last one, which is closed
//! at 90° (numpy's `histogram` convention). When the width does not divide
//! 180°, the last regular bin is narrower and ends at 90°.

use serde::Serialize;

use crate::error::Result;

/// The lower end of the regular bins, degrees.
pub(crate) const RANGE_LO: f64 = -90.0;
/// The upper end of the regular bins, degrees.
pub(crate) const RANGE_HI: f64 = 90.0;
/// The largest number of regular bins accepted (a width of 0.5°).
pub(crate) const MAX_BINS: usize = 360;

/// One histogram bin with its count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bin {
    /// Lower edge, degrees; `None` (JSON `null`) for the underflow bin.
    pub lo: Option<f64>,
    /// Upper edge, degrees; `None` (JSON `null`) for the overflow bin.
    pub hi: Option<f64>,
    /// How many values fell in it.
    pub count: u64,
}

/// The edges of one binning: underflow, the regular bins, overflow.
#[derive(Debug, Clone, PartialEq)]
pub struct Bins {
    edges: Vec<f64>,
}

impl Bins {
    /// Bins of `width` degrees over [−90, 90]. Fails unless the width is finite,
    /// positive and gives at most [`MAX_BINS`] regular bins.
    pub fn new(width: f64) -> Result<Self> {
        if !width.is_finite() || width <= 0.0 {
            return Err(crate::error::OptionError::BinWidth { width }.into());
        }
        let span = RANGE_HI - RANGE_LO;
        // The tolerance keeps 180 / 15 = 12 from becoming 13 through rounding.
        let m = ((span / width) - 1e-9).ceil().max(1.0);
        if m > MAX_BINS as f64 {
            return Err(crate::error::OptionError::TooManyBins {
                width,
                max: MAX_BINS,
            }
            .into());
        }
        let m = m as usize;
        let mut edges: Vec<f64> = (0..m).map(|i| RANGE_LO + i as f64 * width).collect();
        edges.push(RANGE_HI);
        Ok(Self { edges })
    }

    /// Number of bins including underflow and overflow.
    pub fn len(&self) -> usize {
        self.edges.len() + 1
    }

    /// Always false: there are at least three bins.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The regular edges, from −90 to 90.
    pub fn edges(&self) -> &[f64] {
        &self.edges
    }

    /// `(lo, hi)` of bin `i` (0 is underflow, `len() - 1` is overflow).
    pub fn bounds(&self, i: usize) -> (Option<f64>, Option<f64>) {
        let lo = i.checked_sub(1).and_then(|k| self.edges.get(k).copied());
        let hi = self.edges.get(i).copied();
        (lo, hi)
    }

    /// The bin of `x`, or `None` for NaN.
    pub fn index(&self, x: f64) -> Option<usize> {
        if x.is_nan() {
            return None;
        }
        let m = self.edges.len() - 1; // regular bins
        if x < RANGE_LO {
            return Some(0);
        }
        if x > RANGE_HI {
            return Some(m + 1);
        }
        let w = self.edges.get(1).copied().unwrap_or(RANGE_HI) - RANGE_LO;
        let mut k = (((x - RANGE_LO) / w).floor().max(0.0) as usize).min(m - 1);
        // Settle rounding against the stored edges, so membership is decided
        // by the same numbers that are reported as lo and hi.
        while k > 0 && x < self.edges[k] {
            k -= 1;
        }
        while k + 1 < m && x >= self.edges[k + 1] {
            k += 1;
        }
        Some(k + 1)
    }

    /// Counts `values` (NaN skipped) into every bin.
    pub fn histogram(&self, values: impl IntoIterator<Item = f64>) -> Vec<Bin> {
        let mut counts = vec![0u64; self.len()];
        for i in values.into_iter().filter_map(|x| self.index(x)) {
            counts[i] += 1;
        }
        self.with_counts(&counts)
    }

    /// Bins carrying the given counts (one per bin).
    pub(crate) fn with_counts(&self, counts: &[u64]) -> Vec<Bin> {
        (0..self.len())
            .map(|i| {
                let (lo, hi) = self.bounds(i);
                Bin {
                    lo,
                    hi,
                    count: counts.get(i).copied().unwrap_or(0),
                }
            })
            .collect()
    }

    /// The joint table of `(row, column)` pairs: `counts[row_bin][col_bin]`.
    /// Pairs with a NaN are skipped.
    pub fn joint(&self, pairs: impl IntoIterator<Item = (f64, f64)>) -> Vec<Vec<u64>> {
        let n = self.len();
        let mut t = vec![vec![0u64; n]; n];
        for (a, b) in pairs {
            if let (Some(i), Some(j)) = (self.index(a), self.index(b)) {
                t[i][j] += 1;
            }
        }
        t
    }
}

/// A bin's label: `[lo, hi)`, `< -90`, `> 90`, or `[lo, 90]` for the last regular bin.
pub fn label(lo: Option<f64>, hi: Option<f64>) -> String {
    match (lo, hi) {
        (None, Some(h)) => format!("<{h}"),
        (Some(l), None) => format!(">{l}"),
        (Some(l), Some(h)) if h == RANGE_HI => format!("[{l},{h}]"),
        (Some(l), Some(h)) => format!("[{l},{h})"),
        (None, None) => "all".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_counted_histogram() {
        // Width 30: [-90,-60) [-60,-30) [-30,0) [0,30) [30,60) [60,90], plus under/overflow.
        let b = Bins::new(30.0).unwrap();
        assert_eq!(b.len(), 8);
        let xs = [
            -120.0,
            -90.5, // underflow
            -90.0,
            -60.01, // [-90,-60)
            -60.0,  // [-60,-30)
            -0.001, // [-30,0)
            0.0,
            29.999, // [0,30)
            30.0,   // [30,60)
            60.0,
            89.0,
            90.0, // [60,90]
            90.0001,
            400.0, // overflow
            f64::NAN,
        ];
        let h = b.histogram(xs);
        let counts: Vec<u64> = h.iter().map(|x| x.count).collect();
        assert_eq!(counts, vec![2, 2, 1, 1, 2, 1, 3, 2]);
        assert_eq!((h[0].lo, h[0].hi), (None, Some(-90.0)));
        assert_eq!((h[7].lo, h[7].hi), (Some(90.0), None));
        assert_eq!((h[3].lo, h[3].hi), (Some(-30.0), Some(0.0)));
    }

    #[test]
    fn width_not_dividing_180() {
        let b = Bins::new(25.0).unwrap();
        assert_eq!(
            b.edges(),
            &[-90.0, -65.0, -40.0, -15.0, 10.0, 35.0, 60.0, 85.0, 90.0]
        );
        assert_eq!(b.index(87.0), Some(8));
        assert_eq!(b.index(90.0), Some(8));
        assert_eq!(b.index(84.9), Some(7));
        assert_eq!(b.index(91.0), Some(9));
        assert_eq!(Bins::new(15.0).unwrap().len(), 14);
        assert_eq!(Bins::new(180.0).unwrap().edges(), &[-90.0, 90.0]);
        assert_eq!(Bins::new(500.0).unwrap().edges(), &[-90.0, 90.0]);
    }

    #[test]
    fn bad_widths_are_errors() {
        for w in [0.0, -5.0, f64::NAN, f64::INFINITY, 0.1] {
            assert!(Bins::new(w).is_err(), "{w}");
        }
    }

    #[test]
    fn joint_by_hand() {
        let b = Bins::new(90.0).unwrap(); // under, [-90,0), [0,90], over
        let t = b.joint([(-10.0, 5.0), (-10.0, 6.0), (95.0, -100.0), (f64::NAN, 1.0)]);
        assert_eq!(t[1][2], 2);
        assert_eq!(t[3][0], 1);
        assert_eq!(t.iter().flatten().sum::<u64>(), 3);
    }
}
