//! Choosing which samples a contact sheet shows (`show --grid N`): by yaw bin,
//! by largest disagreement, or at random with a seed. Pure functions over
//! slices that return indices into them.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::vocab::pose::EulerAngles;

/// Indices of the poses whose yaw lies in `[lo, hi)`; `None` leaves that end
/// open. Missing or non-finite yaws never match. Input order is kept.
pub(crate) fn in_yaw_bin(
    poses: &[Option<EulerAngles>],
    lo: Option<f64>,
    hi: Option<f64>,
) -> Vec<usize> {
    poses
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let y = p.as_ref()?.yaw;
            let ok = y.is_finite() && lo.is_none_or(|l| y >= l) && hi.is_none_or(|h| y < h);
            ok.then_some(i)
        })
        .collect()
}

/// Indices of the `n` largest scores, largest first; ties keep input order.
/// Missing and NaN scores are skipped.
pub fn largest(scores: &[Option<f64>], n: usize) -> Vec<usize> {
    let mut v: Vec<(usize, f64)> = scores
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.filter(|x| !x.is_nan()).map(|x| (i, x)))
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    v.truncate(n);
    v.into_iter().map(|(i, _)| i).collect()
}

/// `n` distinct items of `items` (all of them, shuffled, when `n >= len`),
/// chosen with a ChaCha8 generator seeded by `seed`. The same seed and input
/// always give the same choice, on every platform and version of this crate:
/// the shuffle uses only the generator's raw 64-bit output.
pub(crate) fn random_sample<T: Clone>(items: &[T], n: usize, seed: u64) -> Vec<T> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut idx: Vec<usize> = (0..items.len()).collect();
    let k = n.min(idx.len());
    // Partial Fisher–Yates: position i takes a uniform pick from i..len.
    for i in 0..k {
        let span = (idx.len() - i) as u64;
        let j = i + below(&mut rng, span) as usize;
        idx.swap(i, j);
    }
    idx.truncate(k);
    idx.into_iter().map(|i| items[i].clone()).collect()
}

/// A uniform integer in `0..span` (span > 0) by rejection sampling.
fn below(rng: &mut ChaCha8Rng, span: u64) -> u64 {
    // 2^64 mod span: dropping draws below it leaves a multiple of span values.
    let reject = span.wrapping_neg() % span;
    loop {
        let v = rng.next_u64();
        if v >= reject {
            return v % span;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(yaw: f64) -> Option<EulerAngles> {
        Some(EulerAngles::new(0.0, yaw, 0.0))
    }

    #[test]
    fn yaw_bin_is_half_open() {
        let p = [
            pose(-50.0),
            pose(45.0),
            None,
            pose(60.0),
            pose(f64::NAN),
            pose(59.9),
        ];
        assert_eq!(in_yaw_bin(&p, Some(45.0), Some(60.0)), vec![1, 5]);
        assert_eq!(in_yaw_bin(&p, None, Some(0.0)), vec![0]);
        assert_eq!(in_yaw_bin(&p, Some(60.0), None), vec![3]);
    }

    #[test]
    fn largest_first_ties_in_order() {
        let s = [
            Some(1.0),
            None,
            Some(5.0),
            Some(f64::NAN),
            Some(5.0),
            Some(3.0),
        ];
        assert_eq!(largest(&s, 3), vec![2, 4, 5]);
        assert_eq!(largest(&s, 10), vec![2, 4, 5, 0]);
    }

    #[test]
    fn random_is_seeded_distinct_and_complete() {
        let items: Vec<u32> = (0..100).collect();
        let a = random_sample(&items, 10, 7);
        assert_eq!(a, random_sample(&items, 10, 7));
        assert_ne!(a, random_sample(&items, 10, 8));
        let mut d = a.clone();
        d.sort_unstable();
        d.dedup();
        assert_eq!(d.len(), 10);
        let mut all = random_sample(&items, 1000, 1);
        all.sort_unstable();
        assert_eq!(all, items);
        assert!(random_sample::<u32>(&[], 3, 1).is_empty());
    }

    #[test]
    fn random_is_roughly_uniform() {
        // 20,000 single draws from 4 items: each near 5,000 (sd ~61).
        let items = [0usize, 1, 2, 3];
        let mut hits = [0u32; 4];
        for seed in 0..20_000 {
            hits[random_sample(&items, 1, seed)[0]] += 1;
        }
        for h in hits {
            assert!((4700..5300).contains(&h), "{hits:?}");
        }
    }
}
