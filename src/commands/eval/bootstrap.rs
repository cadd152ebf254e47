//! Bootstrap resampling of per-axis MAEs, plain and paired, over images or clusters.
//!
//! The errors of the scored items are first summed per cluster (an image, or all images of
//! one uploader). Resample `b` draws as many clusters as there are, with replacement, and
//! its MAE per axis is the sum of the drawn clusters' error sums over the sum of their image
//! counts. Every model scored on the same items sees the same draws, which makes the
//! differences between models paired. Random draws come from a ChaCha8 generator seeded
//! with the seed and set to stream `b`, so a resample does not depend on thread scheduling.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::report::MaeCi;
use crate::error::{EvalError, Result};

/// Per-cluster sums of several models' `[pitch, yaw, roll]` errors over the same items.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ClusterSums {
    models: usize,
    /// `sums[g * models + m]`.
    sums: Vec<[f64; 3]>,
    counts: Vec<f64>,
}

impl ClusterSums {
    /// Sums `errors[m][i]` into cluster `cluster_of[i]`; clusters are numbered from 0 and
    /// every number below the largest must be used. Each `errors[m]` is as long as `cluster_of`.
    pub(crate) fn from_items(errors: &[&[[f64; 3]]], cluster_of: &[usize]) -> Self {
        let models = errors.len();
        let clusters = cluster_of.iter().max().map_or(0, |m| m + 1);
        let mut sums = vec![[0.0; 3]; clusters * models];
        let mut counts = vec![0.0; clusters];
        for (i, &g) in cluster_of.iter().enumerate() {
            counts[g] += 1.0;
            for (m, e) in errors.iter().enumerate() {
                if let Some(v) = e.get(i) {
                    let s = &mut sums[g * models + m];
                    for k in 0..3 {
                        s[k] += v[k];
                    }
                }
            }
        }
        Self {
            models,
            sums,
            counts,
        }
    }

    /// The number of clusters.
    pub fn clusters(&self) -> usize {
        self.counts.len()
    }

    /// The number of models.
    pub fn models(&self) -> usize {
        self.models
    }

    /// Per-model per-axis MAE of one resample that draws `picks` (cluster indices).
    fn resample(&self, picks: impl Iterator<Item = usize>, out: &mut [[f64; 3]]) {
        out.iter_mut().for_each(|o| *o = [0.0; 3]);
        let mut n = 0.0;
        for g in picks {
            n += self.counts[g];
            let row = &self.sums[g * self.models..(g + 1) * self.models];
            for (o, s) in out.iter_mut().zip(row) {
                o[0] += s[0];
                o[1] += s[1];
                o[2] += s[2];
            }
        }
        for o in out.iter_mut() {
            for v in o.iter_mut() {
                *v /= n;
            }
        }
    }
}

/// Where the resamples' cluster indices come from.
#[derive(Debug, Clone, Copy)]
pub enum Draws<'a> {
    /// `resamples` resamples of ChaCha8 draws from `seed` (resample `b` on stream `b`).
    Random {
        /// How many resamples.
        resamples: usize,
        /// The generator's seed.
        seed: u64,
    },
    /// Explicit resamples: row `b` lists the clusters resample `b` draws.
    Given(&'a [Vec<u32>]),
}

/// The cluster indices of random resample `b`: `clusters` uniform draws in `0..clusters`.
pub(crate) fn random_picks(seed: u64, b: usize, clusters: usize) -> impl Iterator<Item = usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(b as u64);
    let n = clusters as u32;
    (0..clusters).map(move |_| rng.random_range(0..n) as usize)
}

/// Per-model, per-resample `[pitch, yaw, roll]` MAEs: `out[m][b]`.
pub(crate) fn resample_means(sums: &ClusterSums, draws: &Draws) -> Result<Vec<Vec<[f64; 3]>>> {
    let g = sums.clusters();
    let models = sums.models();
    if g > u32::MAX as usize {
        return Err(EvalError::TooManyClusters { clusters: g }.into());
    }
    let per_b: Vec<Vec<[f64; 3]>> = match *draws {
        _ if g == 0 => Vec::new(),
        Draws::Random { resamples, seed } => (0..resamples)
            .into_par_iter()
            .map(|b| {
                let mut out = vec![[0.0; 3]; models];
                sums.resample(random_picks(seed, b, g), &mut out);
                out
            })
            .collect(),
        Draws::Given(rows) => {
            for (b, row) in rows.iter().enumerate() {
                if row.is_empty() {
                    return Err(EvalError::EmptyResample { resample: b }.into());
                }
                if let Some(bad) = row.iter().find(|&&i| i as usize >= g) {
                    return Err(EvalError::NoSuchCluster {
                        resample: b,
                        cluster: *bad,
                        clusters: g,
                    }
                    .into());
                }
            }
            rows.par_iter()
                .map(|row| {
                    let mut out = vec![[0.0; 3]; models];
                    sums.resample(row.iter().map(|&i| i as usize), &mut out);
                    out
                })
                .collect()
        }
    };
    let mut out = vec![Vec::with_capacity(per_b.len()); models];
    for row in per_b {
        for (o, v) in out.iter_mut().zip(row) {
            o.push(v);
        }
    }
    Ok(out)
}

/// [`crate::vocab::numeric::percentile_sorted`] (numpy's linear rule, `q` in 0–100) with
/// the report's convention: NaN when empty.
pub(crate) fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    crate::vocab::numeric::percentile_sorted(sorted, q).unwrap_or(f64::NAN)
}

/// The 95% percentile interval `[p2.5, p97.5]` of the values; NaN bounds when empty.
pub(crate) fn interval95(values: impl IntoIterator<Item = f64>) -> [f64; 2] {
    let mut v: Vec<f64> = values.into_iter().collect();
    v.sort_by(f64::total_cmp);
    [percentile_sorted(&v, 2.5), percentile_sorted(&v, 97.5)]
}

fn mean3(v: &[f64; 3]) -> f64 {
    (v[0] + v[1] + v[2]) / 3.0
}

/// The 95% intervals of each axis's MAE and of their mean, from one model's resamples.
pub(crate) fn mae_intervals(resamples: &[[f64; 3]]) -> MaeCi {
    let axis = |k: usize| interval95(resamples.iter().map(|r| r[k]));
    MaeCi {
        pitch: axis(0),
        yaw: axis(1),
        roll: axis(2),
        mean: interval95(resamples.iter().map(mean3)),
    }
}

/// The paired bootstrap of the difference in mean MAE, `a − b`: returns the point estimate
/// `point`, the 95% interval of the resampled differences, and the share of resamples whose
/// difference does not have the sign of `point` (zero counting as its own sign).
pub fn paired(a: &[[f64; 3]], b: &[[f64; 3]], point: f64) -> (f64, [f64; 2], f64) {
    let diffs: Vec<f64> = a.iter().zip(b).map(|(x, y)| mean3(x) - mean3(y)).collect();
    let sign = |v: f64| {
        if v > 0.0 {
            1
        } else if v < 0.0 {
            -1
        } else {
            0
        }
    };
    let flips = diffs.iter().filter(|&&d| sign(d) != sign(point)).count();
    let share = if diffs.is_empty() {
        f64::NAN
    } else {
        flips as f64 / diffs.len() as f64
    };
    (point, interval95(diffs), share)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_keeps_the_nan_convention() {
        assert_eq!(percentile_sorted(&[5.0], 50.0), 5.0);
        assert!(percentile_sorted(&[], 50.0).is_nan());
    }

    #[test]
    fn clusters_weigh_by_size() {
        // Cluster 0 holds two images (errors 1 and 3), cluster 1 one image (error 10).
        let e = [[1.0; 3], [3.0; 3], [10.0; 3]];
        let s = ClusterSums::from_items(&[&e], &[0, 0, 1]);
        let given = vec![vec![0, 0], vec![0, 1], vec![1, 1]];
        let r = resample_means(&s, &Draws::Given(&given)).unwrap();
        assert_eq!(r[0][0], [2.0; 3]);
        assert!((r[0][1][0] - 14.0 / 3.0).abs() < 1e-12);
        assert_eq!(r[0][2], [10.0; 3]);
        let bad = vec![vec![2]];
        assert!(resample_means(&s, &Draws::Given(&bad)).is_err());
    }

    #[test]
    fn random_draws_are_reproducible_and_uniform() {
        let a: Vec<usize> = random_picks(7, 3, 50).collect();
        let b: Vec<usize> = random_picks(7, 3, 50).collect();
        let c: Vec<usize> = random_picks(7, 4, 50).collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        // 100,000 draws over 10 clusters: each count within 5% of 10,000.
        let mut counts = [0usize; 10];
        for b in 0..10_000 {
            for g in random_picks(1, b, 10) {
                counts[g] += 1;
            }
        }
        assert!(
            counts.iter().all(|&c| (9500..=10500).contains(&c)),
            "{counts:?}"
        );
    }
}
