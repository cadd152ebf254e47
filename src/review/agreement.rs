//! How far a second annotator's angles are from the stored labels: the
//! agreement report of `bengal-hp review --report`.
//!
//! For every head the annotator kept or corrected, the difference is the
//! annotator's angle minus the stored one, wrapped to [-180, 180), per axis.
//! The report gives per axis the mean absolute difference with a 95% bootstrap
//! interval over heads ([`crate::commands::eval::bootstrap`]: the heads resampled with
//! replacement, ChaCha8 draws from the seed), the share of heads within 5° and
//! 10°, the mean signed difference (the annotator's bias), and the heads that
//! differ most. Excluded heads are counted, not compared.

use serde::Serialize;

use super::corrections::{Corrections, Status};
use crate::commands::eval::bootstrap::{mae_intervals, resample_means, ClusterSums, Draws};
use crate::error::Result;
use crate::release::schema::Schema;
use crate::release::Release;
use crate::vocab::pose::wrap180;

/// Options of [`agreement`].
#[derive(Debug, Clone, PartialEq)]
pub struct AgreementOptions {
    /// Only the rows of this annotator (`None`: every row).
    pub annotator: Option<String>,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Seed of the resamples.
    pub seed: u64,
    /// How many of the heads that differ most to list.
    pub top: usize,
}

impl Default for AgreementOptions {
    fn default() -> Self {
        Self {
            annotator: None,
            resamples: 1000,
            seed: 0,
            top: 10,
        }
    }
}

/// One axis of the agreement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisAgreement {
    /// pitch, yaw or roll.
    pub axis: &'static str,
    /// Mean |annotator − stored|, degrees.
    pub mean_abs: f64,
    /// Its 95% bootstrap interval.
    pub mean_abs_ci: [f64; 2],
    /// Share of heads within 5°.
    pub within_5: f64,
    /// Share of heads within 10°.
    pub within_10: f64,
    /// Mean annotator − stored (the bias), degrees.
    pub mean_signed: f64,
}

/// One head compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeadDifference {
    /// Split.
    pub split: crate::sample::Split,
    /// Image.
    pub image: String,
    /// Annotator − stored, [pitch, yaw, roll], degrees.
    pub diff: [f64; 3],
    /// The largest |difference| of the three.
    pub max_abs: f64,
}

/// The agreement report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgreementReport {
    /// The annotator compared (`None`: every row).
    pub annotator: Option<String>,
    /// Heads compared.
    pub compared: usize,
    /// Heads the annotator excluded (not compared).
    pub excluded: usize,
    /// Rows without a readable stored pose (not compared).
    pub unreadable: usize,
    /// Per axis: pitch, yaw, roll.
    pub axes: Vec<AxisAgreement>,
    /// Share of heads with all three axes within 5°.
    pub all_within_5: f64,
    /// Share of heads with all three axes within 10°.
    pub all_within_10: f64,
    /// The heads that differ most, largest first.
    pub most_different: Vec<HeadDifference>,
    /// Bootstrap resamples and seed.
    pub resamples: usize,
    /// The seed.
    pub seed: u64,
}

/// Compares the rows of `corrections` with the stored labels of `release`.
pub fn agreement(
    release: &Release,
    schema: &Schema,
    corrections: &Corrections,
    opts: &AgreementOptions,
) -> Result<AgreementReport> {
    super::apply::check_corrections(release, corrections)?;
    let mut heads = Vec::new();
    let (mut excluded, mut unreadable) = (0, 0);
    for r in corrections.rows() {
        if opts.annotator.as_deref().is_some_and(|a| a != r.annotator) {
            continue;
        }
        if r.status == Status::Excluded {
            excluded += 1;
            continue;
        }
        let (Some(mine), Ok(Some(stored))) = (
            r.angles(),
            release
                .sample(r.split, &r.image, schema)
                .map(|s| s.annotation.pose),
        ) else {
            unreadable += 1;
            continue;
        };
        let diff = [
            wrap180(mine.pitch - stored.pitch),
            wrap180(mine.yaw - stored.yaw),
            wrap180(mine.roll - stored.roll),
        ];
        heads.push(HeadDifference {
            split: r.split,
            image: r.image.clone(),
            diff,
            max_abs: diff.iter().fold(0.0f64, |m, d| m.max(d.abs())),
        });
    }
    if heads.is_empty() {
        return Err(crate::error::ReviewError::NoHeadToCompare {
            annotator: opts.annotator.as_ref().map(|a| crate::render::escape(a)),
        }
        .into());
    }
    Ok(summarise(heads, excluded, unreadable, opts))
}

/// The report of the differences `heads` (the pure part of [`agreement`]).
pub fn summarise(
    mut heads: Vec<HeadDifference>,
    excluded: usize,
    unreadable: usize,
    opts: &AgreementOptions,
) -> AgreementReport {
    let n = heads.len() as f64;
    let abs: Vec<[f64; 3]> = heads.iter().map(|h| h.diff.map(f64::abs)).collect();
    let cluster_of: Vec<usize> = (0..heads.len()).collect();
    let sums = ClusterSums::from_items(&[&abs], &cluster_of);
    let ci = resample_means(
        &sums,
        &Draws::Random {
            resamples: opts.resamples,
            seed: opts.seed,
        },
    )
    .ok()
    .and_then(|mut v| v.pop())
    .map(|r| mae_intervals(&r));
    let names = ["pitch", "yaw", "roll"];
    let axes = (0..3)
        .map(|k| {
            let share = |t: f64| abs.iter().filter(|a| a[k] <= t).count() as f64 / n;
            AxisAgreement {
                axis: names[k],
                mean_abs: abs.iter().map(|a| a[k]).sum::<f64>() / n,
                mean_abs_ci: ci
                    .as_ref()
                    .map(|c| [c.pitch, c.yaw, c.roll][k])
                    .unwrap_or([f64::NAN; 2]),
                within_5: share(5.0),
                within_10: share(10.0),
                mean_signed: heads.iter().map(|h| h.diff[k]).sum::<f64>() / n,
            }
        })
        .collect();
    let all = |t: f64| abs.iter().filter(|a| a.iter().all(|v| *v <= t)).count() as f64 / n;
    let (all_within_5, all_within_10) = (all(5.0), all(10.0));
    let compared = heads.len();
    heads.sort_by(|a, b| b.max_abs.total_cmp(&a.max_abs));
    heads.truncate(opts.top);
    AgreementReport {
        annotator: opts.annotator.clone(),
        compared,
        excluded,
        unreadable,
        axes,
        all_within_5,
        all_within_10,
        most_different: heads,
        resamples: opts.resamples,
        seed: opts.seed,
    }
}

impl crate::render::Report for AgreementReport {
    fn tables(&self) -> Vec<crate::render::Table> {
        use crate::render::{Cell, Column, Table};
        let mut t = Table::new(
            "agreement",
            Some("Agreement with the stored labels (annotator − stored, degrees)"),
            [
                Column::new("axis"),
                Column::named("mean |diff|", "mean_abs"),
                Column::named("95% CI low", "ci_low"),
                Column::named("95% CI high", "ci_high"),
                Column::named("within 5°", "within_5"),
                Column::named("within 10°", "within_10"),
                Column::named("mean signed", "mean_signed"),
            ],
        )
        .data_title(None);
        for a in &self.axes {
            t.push([
                Cell::text(a.axis.to_string()),
                Cell::num(a.mean_abs, 2),
                Cell::num(a.mean_abs_ci[0], 2),
                Cell::num(a.mean_abs_ci[1], 2),
                Cell::pct(a.within_5, 1),
                Cell::pct(a.within_10, 1),
                Cell::num(a.mean_signed, 2),
            ]);
        }
        let mut m = Table::new(
            "most_different",
            Some("The heads that differ most"),
            [
                Column::new("split"),
                Column::new("image"),
                Column::named("pitch", "d_pitch"),
                Column::named("yaw", "d_yaw"),
                Column::named("roll", "d_roll"),
                Column::named("max |diff|", "max_abs"),
            ],
        )
        .data_title(None);
        for h in &self.most_different {
            m.push([
                Cell::text(h.split.to_string()),
                Cell::release(&h.image),
                Cell::num(h.diff[0], 2),
                Cell::num(h.diff[1], 2),
                Cell::num(h.diff[2], 2),
                Cell::num(h.max_abs, 2),
            ]);
        }
        vec![t, m]
    }

    fn notes(&self) -> Vec<String> {
        vec![format!(
            "{} heads compared{}; {} excluded by the annotator{}; all three axes within 5°: {:.1}%, within 10°: {:.1}%; intervals: {} bootstrap resamples over heads, seed {}",
            self.compared,
            self.annotator
                .as_ref()
                .map(|a| format!(" (annotator {})", crate::render::escape(a)))
                .unwrap_or_default(),
            self.excluded,
            if self.unreadable > 0 {
                format!("; {} without a readable stored pose", self.unreadable)
            } else {
                String::new()
            },
            100.0 * self.all_within_5,
            100.0 * self.all_within_10,
            self.resamples,
            self.seed
        )]
    }
}
