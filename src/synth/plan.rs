//! How many uploaders, source images and head images each split gets, and which
//! uploader owns how many sources, so that the paper's greedy rule reproduces the split.

use rand::Rng;
use rand_distr::{Distribution, LogNormal};

use super::Scale;
use crate::error::{Error, Result, SynthError};
use crate::vocab::greedy::greedy_split;

/// The paper's train fraction for the greedy rule.
pub(crate) const TRAIN_FRACTION: f64 = 0.8;

/// The paper's Table 1: uploaders, source images, head images, `[train, test]`.
pub(crate) const PAPER: Targets = Targets {
    uploaders: [21, 275],
    sources: [2876, 715],
    heads: [10494, 2400],
};

/// The committed mini release.
pub(crate) const MINI: Targets = Targets {
    uploaders: [5, 6],
    sources: [28, 7],
    heads: [56, 16],
};

/// Counts per split, `[train, test]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Targets {
    /// Distinct uploaders.
    pub uploaders: [usize; 2],
    /// Source images (CSV rows).
    pub sources: [usize; 2],
    /// Head images (and npz files).
    pub heads: [usize; 2],
}

fn round_share(n: usize, num: usize, den: usize) -> usize {
    ((n as f64) * (num as f64) / (den as f64)).round() as usize
}

impl Targets {
    /// The counts for a scale; `Heads(n)` keeps the paper's proportions.
    pub(crate) fn for_scale(scale: Scale) -> Result<Targets> {
        match scale {
            Scale::Mini => Ok(MINI),
            Scale::Paper => Ok(PAPER),
            Scale::Heads(n) => {
                if n < 10 {
                    return Err(crate::error::OptionError::SynthScale { heads: n }.into());
                }
                let p = PAPER;
                let total_heads = p.heads[0] + p.heads[1];
                let total_sources = p.sources[0] + p.sources[1];
                let h_tr = round_share(n, p.heads[0], total_heads);
                let h_te = n - h_tr;
                let s = round_share(n, total_sources, total_heads).max(2);
                let mut s_te = round_share(s, p.sources[1], total_sources).clamp(1, h_te.max(1));
                let mut s_tr = (s - s_te.min(s - 1)).max(4 * s_te).min(h_tr);
                while s_tr < 4 * s_te && s_te > 1 {
                    s_te -= 1;
                    s_tr = (s - s_te).max(4 * s_te).min(h_tr);
                }
                let u_te = round_share(s_te, p.uploaders[1], p.sources[1]).clamp(1, s_te);
                let u_tr = round_share(s_tr, p.uploaders[0], p.sources[0]).clamp(1, s_tr);
                Ok(Targets {
                    uploaders: [u_tr, u_te],
                    sources: [s_tr, s_te],
                    heads: [h_tr, h_te],
                })
            }
        }
    }
}

/// Splits `total` into `n` parts within `min..=max`, large parts first-weighted
/// (weight `(i+1)^-alpha` times log-normal noise). `None` when infeasible.
pub(crate) fn compose<R: Rng>(
    rng: &mut R,
    n: usize,
    total: usize,
    min: usize,
    max: usize,
    alpha: f64,
    spread: f64,
) -> Option<Vec<usize>> {
    if n == 0 || n.checked_mul(min)? > total || n.checked_mul(max)? < total {
        return None;
    }
    let noise = LogNormal::new(0.0, spread).ok()?;
    let w: Vec<f64> = (0..n)
        .map(|i| ((i + 1) as f64).powf(-alpha) * noise.sample(rng))
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| w[b].total_cmp(&w[a]).then(a.cmp(&b)));
    let mut alloc = vec![min; n];
    let mut rem = total - n * min;
    while rem > 0 {
        let free: Vec<usize> = order.iter().copied().filter(|&i| alloc[i] < max).collect();
        let wsum: f64 = free.iter().map(|&i| w[i]).sum();
        let mut given = 0;
        for &i in &free {
            let add = ((rem as f64) * w[i] / wsum).floor() as usize;
            let add = add.min(max - alloc[i]).min(rem - given);
            alloc[i] += add;
            given += add;
        }
        if given == 0 {
            for &i in &free {
                if given == rem {
                    break;
                }
                alloc[i] += 1;
                given += 1;
            }
        }
        rem -= given;
    }
    Some(alloc)
}

/// Source-image counts per uploader, `[train, test]`, such that the greedy rule
/// puts exactly the first list in train.
pub(crate) fn uploader_counts<R: Rng>(rng: &mut R, t: &Targets) -> Result<[Vec<usize>; 2]> {
    let [u_tr, u_te] = t.uploaders;
    let [s_tr, s_te] = t.sources;
    let total = s_tr + s_te;
    let target = TRAIN_FRACTION * total as f64;
    let bad = |why: &'static str| -> Error {
        SynthError::Layout {
            targets: format!("{t:?}"),
            why,
        }
        .into()
    };
    if (s_tr as f64) < target {
        return Err(bad("train holds less than the greedy target"));
    }
    // The smallest train uploader must tip train over the target.
    let floor_min = (s_tr as f64 - target).floor() as usize + 1;
    let avg = s_te.div_ceil(u_te.max(1));
    let t_min = |cap: usize| (cap + 1).max(floor_min);
    let cap = (avg..=(4 * avg + 4))
        .rev()
        .find(|&c| u_tr * t_min(c) <= s_tr)
        .ok_or_else(|| bad("train sources too few for its uploaders"))?;
    let test = compose(rng, u_te, s_te, 1, cap, 1.0, 0.4).ok_or_else(|| bad("test counts"))?;
    let train =
        compose(rng, u_tr, s_tr, t_min(cap), s_tr, 1.1, 0.5).ok_or_else(|| bad("train counts"))?;
    Ok([train, test])
}

/// Checks that the greedy rule reproduces the intended split of `names`.
pub(crate) fn check_greedy(names: &[Vec<String>; 2], counts: &[Vec<usize>; 2]) -> Result<()> {
    let pairs: Vec<(String, usize)> = (0..2)
        .flat_map(|s| names[s].iter().cloned().zip(counts[s].iter().copied()))
        .collect();
    let g = greedy_split(&pairs, TRAIN_FRACTION);
    let want: std::collections::BTreeSet<String> = names[0].iter().cloned().collect();
    if g.train != want {
        return Err(crate::error::InternalError::SynthSplit.into());
    }
    Ok(())
}

/// Head images per source: `sources` parts summing to `heads`, each at least 1.
pub(crate) fn heads_per_source<R: Rng>(
    rng: &mut R,
    sources: usize,
    heads: usize,
) -> Result<Vec<usize>> {
    let cap = heads.div_ceil(sources.max(1)).max(30.min(heads));
    compose(rng, sources, heads, 1, cap, 0.0, 0.8)
        .ok_or_else(|| SynthError::Spread { heads, sources }.into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn compose_respects_bounds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let v = compose(&mut rng, 10, 100, 2, 30, 1.0, 0.5).expect("feasible");
        assert_eq!(v.iter().sum::<usize>(), 100);
        assert!(v.iter().all(|&x| (2..=30).contains(&x)));
        assert!(compose(&mut rng, 10, 5, 1, 3, 1.0, 0.5).is_none());
        assert!(compose(&mut rng, 3, 10, 1, 3, 1.0, 0.5).is_none());
    }

    #[test]
    fn heads_scale_keeps_greedy_feasible() {
        for n in [10usize, 37, 100, 1000, 5000, 12894, 40000] {
            let t = Targets::for_scale(Scale::Heads(n)).expect("targets");
            assert_eq!(t.heads[0] + t.heads[1], n);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(n as u64);
            let c = uploader_counts(&mut rng, &t).expect("counts");
            let names: [Vec<String>; 2] = [
                (0..c[0].len()).map(|i| format!("tr{i}")).collect(),
                (0..c[1].len()).map(|i| format!("te{i}")).collect(),
            ];
            check_greedy(&names, &c).expect("greedy");
            assert!(
                t.sources[0] <= t.heads[0] && t.sources[1] <= t.heads[1],
                "{t:?}"
            );
        }
        assert_eq!(Targets::for_scale(Scale::Heads(12894)).expect("t"), PAPER);
    }
}
