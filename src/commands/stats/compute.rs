//! Turning records into a [`StatsReport`].

use std::collections::{BTreeMap, BTreeSet, HashMap};

use super::histogram::Bins;
use super::summary::{CountSummary, Summary};
use super::{
    AngleStats, Angles, BinEdges, Coverage, HeadRecord, JointTable, LicenseCount, Share,
    SourceRecord, SplitStats, SplitsStats, StatsOptions, StatsReport, UploaderCount, UploaderStats,
    YearCount, TOP_UPLOADERS,
};
use crate::error::Result;
use crate::sample::Split;
use crate::vocab::pose::EulerAngles;

/// Computes the statistics of a release from its records.
///
/// Sources are identified by `(split, file)`; a repeated row is counted once
/// (the first one's fields are used) and reported in
/// [`Coverage::duplicate_source_rows`]. Heads link to the source of the same
/// split named by [`HeadRecord::source`]. Poses with a non-finite angle are
/// left out of the angle statistics.
///
/// Fails only on bad options (a bin width that is not positive and finite,
/// or finer than 0.5°).
pub fn compute(
    heads: &[HeadRecord],
    sources: &[SourceRecord],
    opts: &StatsOptions,
) -> Result<StatsReport> {
    let bins = Bins::new(opts.bin_width)?;
    let one = |split: Option<Split>| {
        let keep = |s: Split| split.is_none_or(|x| x == s);
        let h: Vec<&HeadRecord> = heads.iter().filter(|r| keep(r.split)).collect();
        let s: Vec<&SourceRecord> = sources.iter().filter(|r| keep(r.split)).collect();
        split_stats(&h, &s, &bins)
    };
    Ok(StatsReport {
        splits: SplitsStats {
            train: one(Some(Split::Train)),
            test: one(Some(Split::Test)),
            all: one(None),
        },
    })
}

fn split_stats(heads: &[&HeadRecord], sources: &[&SourceRecord], bins: &Bins) -> SplitStats {
    let mut coverage = Coverage::default();

    // Distinct sources, first row wins.
    let mut by_key: BTreeMap<(Split, &str), &SourceRecord> = BTreeMap::new();
    for s in sources {
        match by_key.entry((s.split, s.file.as_str())) {
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(s);
            }
            std::collections::btree_map::Entry::Occupied(_) => {
                coverage.duplicate_source_rows += 1;
            }
        }
    }

    // Heads per source.
    let mut heads_per_source: HashMap<(Split, &str), u64> =
        by_key.keys().map(|k| (*k, 0u64)).collect();
    for h in heads {
        if let Some(src) = &h.source {
            if let Some(c) = heads_per_source.get_mut(&(h.split, src.as_str())) {
                *c += 1;
                coverage.heads_linked += 1;
            }
        }
    }

    // Uploaders.
    #[derive(Default)]
    struct Up {
        splits: BTreeSet<Split>,
        sources: u64,
        heads: u64,
    }
    let mut ups: BTreeMap<&str, Up> = BTreeMap::new();
    for (key, s) in &by_key {
        if let Some(u) = s.uploader.as_deref() {
            coverage.sources_with_uploader += 1;
            let e = ups.entry(u).or_default();
            e.splits.insert(s.split);
            e.sources += 1;
            e.heads += heads_per_source.get(key).copied().unwrap_or(0);
        }
    }
    let mut top: Vec<UploaderCount> = ups
        .iter()
        .map(|(name, u)| UploaderCount {
            uploader: (*name).to_string(),
            splits: u.splits.iter().copied().collect(),
            source_images: u.sources,
            head_images: u.heads,
        })
        .collect();
    top.sort_by(|a, b| {
        b.head_images
            .cmp(&a.head_images)
            .then(b.source_images.cmp(&a.source_images))
            .then(a.uploader.cmp(&b.uploader))
    });
    top.truncate(TOP_UPLOADERS);
    let images_per_uploader = UploaderStats {
        source_images: CountSummary::of(&ups.values().map(|u| u.sources).collect::<Vec<_>>()),
        head_images: CountSummary::of(&ups.values().map(|u| u.heads).collect::<Vec<_>>()),
        top,
    };
    let per_source: Vec<u64> = by_key
        .keys()
        .map(|k| heads_per_source.get(k).copied().unwrap_or(0))
        .collect();

    // Poses.
    let poses: Vec<EulerAngles> = heads
        .iter()
        .filter_map(|h| h.pose)
        .filter(|p| p.is_finite())
        .collect();
    coverage.heads_with_pose = poses.len();
    let angle = |f: fn(&EulerAngles) -> f64| {
        let v: Vec<f64> = poses.iter().map(f).collect();
        AngleStats {
            summary: Summary::of(&v),
            histogram: bins.histogram(v.iter().copied()),
        }
    };
    let angles = Angles {
        yaw: angle(|p| p.yaw),
        pitch: angle(|p| p.pitch),
        roll: angle(|p| p.roll),
    };
    let share = |limit: f64| {
        let count = poses.iter().filter(|p| p.yaw.abs() > limit).count();
        Share {
            count,
            share: (!poses.is_empty()).then(|| count as f64 / poses.len() as f64),
        }
    };
    let yaw_pitch = JointTable {
        bins: (0..bins.len())
            .map(|i| {
                let (lo, hi) = bins.bounds(i);
                BinEdges { lo, hi }
            })
            .collect(),
        counts: bins.joint(poses.iter().map(|p| (p.yaw, p.pitch))),
    };

    // Sizes.
    let sizes: Vec<(u32, u32)> = heads.iter().filter_map(|h| h.image_size).collect();
    coverage.heads_with_size = sizes.len();
    let mut rel_w = Vec::new();
    let mut rel_h = Vec::new();
    for h in heads {
        if let (Some((w, hh)), Some(b)) = (h.image_size, h.bbox) {
            if w > 0 && hh > 0 && b.is_finite() {
                coverage.heads_with_bbox += 1;
                rel_w.push(b.width() / f64::from(w));
                rel_h.push(b.height() / f64::from(hh));
            }
        }
    }

    // Licences and years, per distinct source.
    let mut lic: BTreeMap<Option<&str>, u64> = BTreeMap::new();
    let mut years: BTreeMap<Option<i32>, u64> = BTreeMap::new();
    for s in by_key.values() {
        *lic.entry(s.license.as_deref()).or_default() += 1;
        *years.entry(s.capture_year).or_default() += 1;
    }
    let mut licenses: Vec<LicenseCount> = lic
        .into_iter()
        .map(|(l, count)| LicenseCount {
            license: l.map(str::to_string),
            count,
        })
        .collect();
    // Most common first; ties by name; "not given" last among equals.
    licenses.sort_by(|a, b| {
        b.count
            .cmp(&a.count)
            .then(a.license.is_none().cmp(&b.license.is_none()))
            .then(a.license.cmp(&b.license))
    });
    let mut capture_years: Vec<YearCount> = years
        .into_iter()
        .map(|(year, count)| YearCount { year, count })
        .collect();
    capture_years.sort_by_key(|y| (y.year.is_none(), y.year));

    SplitStats {
        head_images: heads.len(),
        source_images: by_key.len(),
        uploaders: ups.len(),
        angles,
        yaw_abs_gt_45: share(45.0),
        yaw_abs_gt_60: share(60.0),
        yaw_pitch,
        images_per_uploader,
        head_images_per_source: CountSummary::of(&per_source),
        image_width: Summary::of(&sizes.iter().map(|s| f64::from(s.0)).collect::<Vec<_>>()),
        image_height: Summary::of(&sizes.iter().map(|s| f64::from(s.1)).collect::<Vec<_>>()),
        bbox_rel_width: Summary::of(&rel_w),
        bbox_rel_height: Summary::of(&rel_h),
        licenses,
        capture_years,
        coverage,
    }
}
