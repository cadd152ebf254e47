//! Which heads a review goes through, and in what order.

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, FilterError, Result};
use crate::pnp::{derive_from_annotation, DeriveOptions, PointSet};
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::Split;
use crate::vocab::pose::{angular_distance, EulerAngles};

/// Which heads are reviewed.
#[derive(Debug, Clone, PartialEq)]
pub enum Filter {
    /// Every head.
    All,
    /// The heads whose stored and re-derived pose disagree (the largest wrapped
    /// difference over the three axes) by at least `min` degrees (any, when `None`),
    /// worst first unless another order is asked for.
    Disagreement {
        /// The least disagreement, degrees.
        min: Option<f64>,
    },
    /// The heads whose stored yaw is in `[lo, hi)` (an end may be open).
    Yaw {
        /// Lower end.
        lo: Option<f64>,
        /// Upper end.
        hi: Option<f64>,
    },
    /// The heads named (file names, the extension may be left out), in the
    /// order given.
    Images(Vec<String>),
}

impl std::str::FromStr for Filter {
    type Err = FilterError;
    /// `all`, `disagreement`, `disagreement:DEG`, `yaw:LO:HI` (as `show`'s) or
    /// `images:A,B,...`.
    fn from_str(s: &str) -> std::result::Result<Self, FilterError> {
        let t = s.trim();
        let lower = t.to_ascii_lowercase();
        if lower == "all" {
            return Ok(Filter::All);
        }
        if lower == "disagreement" {
            return Ok(Filter::Disagreement { min: None });
        }
        if let Some(v) = lower.strip_prefix("disagreement:") {
            return match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() && x >= 0.0 => Ok(Filter::Disagreement { min: Some(x) }),
                _ => Err(FilterError::NotDisagreement {
                    filter: s.to_string(),
                    value: v.to_string(),
                }),
            };
        }
        if let Some(list) = t
            .strip_prefix("images:")
            .or_else(|| t.strip_prefix("IMAGES:"))
        {
            let names: Vec<String> = list
                .split(',')
                .map(str::trim)
                .filter(|n| !n.is_empty())
                .map(str::to_string)
                .collect();
            if names.is_empty() {
                return Err(FilterError::NoImage {
                    filter: s.to_string(),
                });
            }
            return Ok(Filter::Images(names));
        }
        if let Some(_range) = lower.strip_prefix("yaw:") {
            #[cfg(feature = "plot")]
            {
                return match t.parse::<crate::figures::show::GridFilter>()? {
                    crate::figures::show::GridFilter::Yaw { lo, hi } => Ok(Filter::Yaw { lo, hi }),
                    _ => Err(FilterError::ExpectedYaw {
                        filter: s.to_string(),
                    }),
                };
            }
            #[cfg(not(feature = "plot"))]
            {
                return parse_yaw(s, _range);
            }
        }
        Err(FilterError::UnknownReview {
            filter: s.to_string(),
        })
    }
}

#[cfg(not(feature = "plot"))]
fn parse_yaw(s: &str, rest: &str) -> std::result::Result<Filter, FilterError> {
    let filter = || s.to_string();
    let (lo, hi) = rest
        .split_once(':')
        .ok_or_else(|| FilterError::ExpectedYaw { filter: filter() })?;
    let num = |v: &str| -> std::result::Result<Option<f64>, FilterError> {
        if v.trim().is_empty() {
            return Ok(None);
        }
        match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(FilterError::NotDegrees {
                filter: filter(),
                value: v.to_string(),
            }),
        }
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if let (Some(a), Some(b)) = (lo, hi) {
        if a >= b {
            return Err(FilterError::Order { filter: filter() });
        }
    }
    Ok(Filter::Yaw { lo, hi })
}

/// The order of the queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, strum::EnumString, Serialize)]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Order {
    /// Train then test, by file name (the release's order); for an image list, its order.
    #[default]
    File,
    /// The largest disagreement between stored and re-derived pose first.
    Worst,
    /// A seeded random order.
    Random,
}

/// What goes into a queue.
#[derive(Debug, Clone, PartialEq)]
pub struct QueueOptions {
    /// Which heads.
    pub filter: Filter,
    /// In what order (`None`: worst first for [`Filter::Disagreement`], else file order).
    pub order: Option<Order>,
    /// Seed of [`Order::Random`].
    pub seed: u64,
    /// Only this split.
    pub split: Option<Split>,
    /// At most this many heads (after ordering).
    pub limit: Option<usize>,
}

impl Default for QueueOptions {
    fn default() -> Self {
        Self {
            filter: Filter::All,
            order: None,
            seed: 0,
            split: None,
            limit: None,
        }
    }
}

/// One head of the queue.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QueueItem {
    /// Its split.
    pub split: Split,
    /// Its image file name.
    pub image: String,
    /// The stored pose, when readable.
    pub stored: Option<EulerAngles>,
    /// The largest wrapped stored − re-derived difference over the axes, degrees,
    /// when it was computed (for the disagreement filter or the worst order).
    pub disagreement: Option<f64>,
}

/// The paper's Stage 1 pipeline on a head's stored landmarks (as `show` and
/// `rederive` run it): the re-derived pose, or why it failed.
pub fn rederive_one(
    release: &Release,
    schema: &Schema,
    split: Split,
    image: &str,
) -> Result<EulerAngles> {
    let sample = release.sample(split, image, schema)?;
    let (w, h) = release.image_size(split, image)?;
    Ok(derive_from_annotation(
        &sample.annotation,
        PointSet::Landmarks,
        w,
        h,
        &DeriveOptions::default(),
    )
    .map(|d| d.angles)?)
}

/// The largest wrapped difference over the three axes, degrees.
pub fn disagreement(a: &EulerAngles, b: &EulerAngles) -> f64 {
    angular_distance(a.pitch, b.pitch)
        .max(angular_distance(a.yaw, b.yaw))
        .max(angular_distance(a.roll, b.roll))
}

/// Finds a head by file name (or stem) in `splits`: exactly one match, else an error.
pub(crate) fn resolve_name(
    release: &Release,
    name: &str,
    splits: &[Split],
) -> Result<(Split, String)> {
    let mut hits = Vec::new();
    for &s in splits {
        let images = &release.files(s).images;
        if images.binary_search_by(|i| i.as_str().cmp(name)).is_ok() {
            hits.push((s, name.to_string()));
        } else {
            hits.extend(
                images
                    .iter()
                    .filter(|i| crate::vocab::names::stem(i) == name)
                    .map(|i| (s, i.clone())),
            );
        }
    }
    match hits.len() {
        1 => Ok(hits.remove(0)),
        0 => Err(crate::error::ReviewError::NoHead {
            location: release.location().to_string(),
            name: name.to_string(),
        }
        .into()),
        _ => Err(Error::from(crate::error::ReviewError::AmbiguousName {
            location: release.location().to_string(),
            name: name.to_string(),
            heads: hits.iter().map(|(s, i)| format!("{s}/{i}")).collect(),
        })
        .with_hint(crate::error::hint::Hint::Split(Split::ALL.to_vec()))),
    }
}

/// Builds the queue. `progress` counts the heads examined when the filter or the
/// order needs the re-derived pose of every head (the disagreement filter, the
/// worst order), or their stored pose (the yaw filter).
pub fn build_queue(
    release: &Release,
    schema: &Schema,
    opts: &QueueOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<Vec<QueueItem>> {
    let splits: Vec<Split> = match opts.split {
        Some(s) => vec![s],
        None => Split::ALL.to_vec(),
    };
    let order = opts.order.unwrap_or(match opts.filter {
        Filter::Disagreement { .. } => Order::Worst,
        _ => Order::File,
    });
    let heads: Vec<(Split, String)> = match &opts.filter {
        Filter::Images(names) => {
            let mut seen = std::collections::HashSet::new();
            let mut out = Vec::new();
            for n in names {
                let base = n.rsplit(['/', '\\']).next().unwrap_or(n);
                let hit = resolve_name(release, base, &splits)?;
                if seen.insert(hit.clone()) {
                    out.push(hit);
                }
            }
            out
        }
        _ => release
            .images_of(&splits)
            .map(|(s, i)| (s, i.to_string()))
            .collect(),
    };
    let need_score = matches!(opts.filter, Filter::Disagreement { .. }) || order == Order::Worst;
    progress.total(heads.len() as u64);
    let mut items: Vec<QueueItem> = heads
        .into_par_iter()
        .map(|(split, image)| {
            let stored = release
                .sample(split, &image, schema)
                .ok()
                .and_then(|s| s.annotation.pose);
            let disagreement = if need_score {
                stored.and_then(|p| {
                    rederive_one(release, schema, split, &image)
                        .ok()
                        .map(|d| disagreement(&p, &d))
                })
            } else {
                None
            };
            progress.inc(1);
            QueueItem {
                split,
                image,
                stored,
                disagreement,
            }
        })
        .collect();
    match &opts.filter {
        Filter::Disagreement { min } => items.retain(|i| {
            i.disagreement
                .is_some_and(|d| d >= min.unwrap_or(f64::NEG_INFINITY))
        }),
        Filter::Yaw { lo, hi } => items.retain(|i| {
            i.stored
                .is_some_and(|p| lo.is_none_or(|lo| p.yaw >= lo) && hi.is_none_or(|hi| p.yaw < hi))
        }),
        Filter::All | Filter::Images(_) => {}
    }
    match order {
        Order::File => {}
        Order::Worst => items.sort_by(|a, b| {
            let d = |i: &QueueItem| i.disagreement.unwrap_or(f64::NEG_INFINITY);
            d(b).total_cmp(&d(a))
        }),
        Order::Random => {
            use rand::seq::SliceRandom;
            use rand::SeedableRng;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
            items.shuffle(&mut rng);
        }
    }
    if let Some(n) = opts.limit {
        items.truncate(n);
    }
    Ok(items)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_parse() {
        assert_eq!("all".parse::<Filter>(), Ok(Filter::All));
        assert_eq!(
            "disagreement:5".parse::<Filter>(),
            Ok(Filter::Disagreement { min: Some(5.0) })
        );
        assert_eq!(
            "yaw:45:90".parse::<Filter>(),
            Ok(Filter::Yaw {
                lo: Some(45.0),
                hi: Some(90.0)
            })
        );
        assert_eq!(
            "images:a.jpg, b".parse::<Filter>(),
            Ok(Filter::Images(vec!["a.jpg".into(), "b".into()]))
        );
        for bad in ["", "yaw:9:3", "disagreement:-1", "images:", "pitch:1:2"] {
            assert!(bad.parse::<Filter>().is_err(), "{bad}");
        }
    }
}
