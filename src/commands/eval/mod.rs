//! Scoring model predictions against the release's labels.
//!
//! The flow: [`read_predictions`] parses one predictions CSV (checking every value),
//! [`evaluate`] matches each file to the labels of the chosen split, computes the
//! metrics of [`metrics`] per model, the bootstrap intervals of [`bootstrap`], and
//! returns an [`EvalReport`] that the shared renderer prints. The metrics and their
//! conventions are defined in `docs/metrics.md`.
//!
//! ```
//! use bengal_hp::commands::eval::{self, EvalOptions, Label, SplitSel};
//! use bengal_hp::{EulerAngles, Split};
//!
//! let labels = vec![
//!     Label { image: "a_0.jpg".into(), split: Split::Test, pose: EulerAngles::new(1.0, 2.0, 3.0), uploader: None },
//!     Label { image: "b_0.jpg".into(), split: Split::Test, pose: EulerAngles::new(0.0, 40.0, 0.0), uploader: None },
//! ];
//! let csv = "image,yaw,pitch,roll\na_0.jpg,2,1,4\ntest/b_0,30,0,0\n";
//! let opts = EvalOptions { bootstrap: 200, ..Default::default() };
//! let preds = eval::parse_predictions(csv.as_bytes(), "model.csv", &opts).unwrap();
//! let report = eval::evaluate(&labels, SplitSel::Test, &[("model".into(), preds)], &opts).unwrap();
//! assert_eq!(report.models[0].n, 2);
//! assert!((report.models[0].mae.yaw - 5.0).abs() < 1e-12);
//! ```

pub(crate) mod bootstrap;
mod check;
pub mod convention;
mod from_release;
mod matching;
pub(crate) mod metrics;
pub(crate) mod options;
pub mod predictions;
pub(crate) mod report;
pub mod rotation;

use std::collections::HashMap;

use crate::error::{OptionError, Result};
use crate::sample::Split;
use crate::vocab::pose::EulerAngles;

pub use bootstrap::Draws;
pub use check::ConventionCheck;
pub use convention::Convention;
pub use from_release::{labels_from_release, labels_from_release_with};
pub use matching::{basename, stem};
pub use options::{
    pred_field, Cluster, EvalOptions, SplitSel, Triple, Vectors, Wrap, DEFAULT_THRESHOLDS,
    MAX_BOOTSTRAP, PRED_FIELDS,
};
pub use predictions::{
    default_model_names, parse_predictions, parse_predictions_bounded, read_predictions,
    read_predictions_bounded, read_predictions_from_reader, read_predictions_limited,
    PredictionRow, Predictions, IMAGE_ALIASES,
};
pub use report::{
    AbsSpread, EvalReport, Geodesic, Mae, MaeCi, Maev, ModelCurves, ModelInput, ModelReport,
    PairReport, PerAxis, Reach, Settings, Within, YawBin,
};
pub use rotation::{Frame, InputForm, MatrixLayout, QuatOrder, Reading};

use metrics::SampleErrors;

/// One labelled image, as the release gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The image file name, without directories (e.g. `Foo_0.jpg`).
    pub image: String,
    /// The split the image belongs to.
    pub split: Split,
    /// The label, degrees.
    pub pose: EulerAngles,
    /// The Wikimedia uploader, when the metadata names one (needed by [`Cluster::Uploader`]).
    pub uploader: Option<String>,
}

/// Scores every model on the labels of `split`, with bootstrap resamples drawn from
/// `opts.seed`. Models are `(name, predictions)`; names must be distinct.
pub fn evaluate(
    labels: &[Label],
    split: SplitSel,
    models: &[(String, Predictions)],
    opts: &EvalOptions,
) -> Result<EvalReport> {
    let draws = Draws::Random {
        resamples: opts.bootstrap,
        seed: opts.seed,
    };
    run(labels, split, models, opts, &draws)
}

/// Like [`evaluate`], but resample `b` draws the clusters `resamples[b]` (indices into the
/// clusters in the order `docs/metrics.md` defines), so that the bootstrap can be reproduced
/// outside this crate. `opts.bootstrap` and `opts.seed` are ignored.
pub fn evaluate_with_resamples(
    labels: &[Label],
    split: SplitSel,
    models: &[(String, Predictions)],
    opts: &EvalOptions,
    resamples: &[Vec<u32>],
) -> Result<EvalReport> {
    run(labels, split, models, opts, &Draws::Given(resamples))
}

/// One model after matching: the positions (into the selected labels) it is scored on.
struct Scored {
    items: Vec<usize>,
    errors: Vec<SampleErrors>,
    missing: usize,
    beyond_reach: Option<report::Reach>,
    unchecked: Option<String>,
    convention_check: Option<ConventionCheck>,
}

fn validate(opts: &EvalOptions, models: &[(String, Predictions)]) -> Result<()> {
    if let Some(m) = opts.max_abs_angle {
        if !(m.is_finite() && m > 0.0) {
            return Err(OptionError::MaxAbsAngle { got: m }.into());
        }
    }
    if opts.bootstrap > MAX_BOOTSTRAP {
        return Err(OptionError::Bootstrap {
            max: MAX_BOOTSTRAP,
            got: opts.bootstrap,
        }
        .into());
    }
    if let Some(t) = opts
        .thresholds
        .iter()
        .find(|t| !(t.is_finite() && **t >= 0.0))
    {
        return Err(OptionError::Threshold { got: *t }.into());
    }
    if models.is_empty() {
        return Err(OptionError::NoPredictions.into());
    }
    let mut seen: HashMap<&str, &str> = HashMap::new();
    for (name, p) in models {
        if let Some(other) = seen.insert(name.as_str(), p.path.as_str()) {
            return Err(OptionError::DuplicateModel {
                name: name.clone(),
                first: other.to_string(),
                second: p.path.clone(),
            }
            .into());
        }
    }
    Ok(())
}

fn run(
    labels: &[Label],
    split: SplitSel,
    models: &[(String, Predictions)],
    opts: &EvalOptions,
    draws: &Draws,
) -> Result<EvalReport> {
    validate(opts, models)?;
    for l in labels {
        if !l.pose.is_finite() {
            return Err(crate::error::EvalError::LabelNotFinite {
                image: l.image.clone(),
                split: l.split.to_string(),
                pose: l.pose,
            }
            .into());
        }
    }
    // Positions into `labels` of the selected split, in input order.
    let selected: Vec<usize> = (0..labels.len())
        .filter(|&i| split.contains(labels[i].split))
        .collect();
    let kept: Vec<bool> = selected
        .iter()
        .map(|&i| match opts.max_abs_angle {
            Some(m) => labels[i].pose.to_array().iter().all(|a| a.abs() <= m),
            None => true,
        })
        .collect();
    let dropped = kept.iter().filter(|k| !**k).count();
    let index = matching::LabelIndex::new(labels, &selected);
    let all: Vec<usize> = (0..labels.len()).collect();
    let all_index = matching::LabelIndex::new(labels, &all);

    let mut scored = Vec::with_capacity(models.len());
    for (_, preds) in models {
        let slots =
            matching::match_predictions(preds, labels, &selected, &index, &all_index, split)?;
        let missing: Vec<usize> = (0..selected.len())
            .filter(|&k| kept[k] && slots[k].is_none())
            .collect();
        if !missing.is_empty() && !opts.allow_missing {
            return Err(matching::missing_error(
                preds, labels, &selected, &missing, split,
            ));
        }
        let items: Vec<usize> = (0..selected.len())
            .filter(|&k| kept[k] && slots[k].is_some())
            .collect();
        let pairs: Vec<(usize, &EulerAngles)> = items
            .iter()
            .filter_map(|&k| slots[k].map(|r| (r, &labels[selected[k]].pose)))
            .collect();
        let checked = check::check_reading(preds, &pairs, opts)?;
        let scored_pairs: Vec<(EulerAngles, SampleErrors)> = pairs
            .iter()
            .map(|&(r, label)| score_row(preds, r, label, opts, opts.triple))
            .collect();
        let errors: Vec<SampleErrors> = scored_pairs.iter().map(|p| p.1).collect();
        let beyond_reach = reach(preds, &pairs, &errors, opts);
        scored.push(Scored {
            items,
            errors,
            missing: missing.len(),
            beyond_reach,
            unchecked: checked.note,
            convention_check: checked.found,
        });
    }

    // Bootstrap: models scored on the same items share one set of resamples.
    let mut groups: Vec<(Vec<usize>, Vec<usize>)> = Vec::new(); // (items, models)
    for (m, s) in scored.iter().enumerate() {
        match groups.iter_mut().find(|g| g.0 == s.items) {
            Some(g) => g.1.push(m),
            None => groups.push((s.items.clone(), vec![m])),
        }
    }
    let mut resampled: Vec<Vec<[f64; 3]>> = vec![Vec::new(); models.len()];
    let mut group_of = vec![0usize; models.len()];
    for (gi, (items, members)) in groups.iter().enumerate() {
        let errs: Vec<Vec<[f64; 3]>> = members
            .iter()
            .map(|&m| abs_errors(&scored[m].errors))
            .collect();
        let refs: Vec<&[[f64; 3]]> = errs.iter().map(Vec::as_slice).collect();
        let sums = cluster_sums(labels, &selected, items, &refs, opts.cluster)?;
        let out = bootstrap::resample_means(&sums, draws)?;
        for (&m, r) in members.iter().zip(out) {
            resampled[m] = r;
            group_of[m] = gi;
        }
    }

    let mut model_reports = Vec::with_capacity(models.len());
    let mut curves = Vec::with_capacity(models.len());
    for (m, (name, _)) in models.iter().enumerate() {
        let s = &scored[m];
        let yaw_labels: Vec<f64> = s
            .items
            .iter()
            .map(|&k| labels[selected[k]].pose.yaw)
            .collect();
        curves.push(ModelCurves {
            abs_yaw: yaw_labels.iter().map(|y| y.abs()).collect(),
            mae: s
                .errors
                .iter()
                .map(|e| (e.abs[0] + e.abs[1] + e.abs[2]) / 3.0)
                .collect(),
            geodesic: s.errors.iter().map(|e| e.geodesic).collect(),
        });
        model_reports.push(ModelReport {
            rank: 0,
            name: name.clone(),
            n: s.items.len(),
            missing: s.missing,
            dropped,
            mae: metrics::mae(s.errors.iter().map(|e| e.abs)),
            mae_wrapped: match opts.wrap {
                Wrap::None => None,
                _ => Some(metrics::mae(s.errors.iter().map(|e| e.wrapped))),
            },
            wrap: opts.wrap,
            ci95: bootstrap::mae_intervals(&resampled[m]),
            geodesic: Geodesic {
                mean: metrics::mean(s.errors.iter().map(|e| e.geodesic)),
                median: metrics::median(s.errors.iter().map(|e| e.geodesic).collect()),
            },
            pose_error: metrics::mean(s.errors.iter().map(|e| e.frobenius)),
            abs_error: metrics::abs_error_spread(&s.errors),
            accuracy: metrics::accuracy(&s.errors, &opts.thresholds),
            maev: metrics::maev(&s.errors, opts.vectors),
            by_yaw_bin: metrics::yaw_bins(&yaw_labels, &s.errors),
            reading: models[m].1.reading.clone(),
            beyond_reach: s.beyond_reach,
            unchecked: s.unchecked.clone(),
            convention_check: s.convention_check.clone(),
        });
    }

    let mut pairs = Vec::new();
    for i in 0..models.len() {
        for j in i + 1..models.len() {
            let pair = if group_of[i] == group_of[j] {
                let point = model_reports[i].mae.mean - model_reports[j].mae.mean;
                bootstrap::paired(&resampled[i], &resampled[j], point)
            } else {
                pair_on_common(
                    labels,
                    &selected,
                    &scored[i],
                    &scored[j],
                    opts.cluster,
                    draws,
                )?
            };
            pairs.push(PairReport {
                a: models[i].0.clone(),
                b: models[j].0.clone(),
                diff_mean_mae: pair.0,
                ci95: pair.1,
                flip_share: pair.2,
            });
        }
    }

    // Models in the order of the tables, best first, with their rank.
    let order = report::rank_order(&model_reports);
    let mut sorted = Vec::with_capacity(order.len());
    let mut sorted_curves = Vec::with_capacity(order.len());
    for (rank, &m) in order.iter().enumerate() {
        let mut r = model_reports[m].clone();
        r.rank = rank + 1;
        sorted.push(r);
        sorted_curves.push(std::mem::take(&mut curves[m]));
    }

    Ok(EvalReport {
        spelling: crate::error::hint::Spelling::default(),
        split,
        n_labels: selected.len(),
        models: sorted,
        pairs,
        curves: sorted_curves,
        settings: Settings {
            labels: opts.labels_file.clone().unwrap_or_else(|| "release".into()),
            radians: opts.radians,
            negate: opts.negate.clone(),
            wrap: opts.wrap,
            vectors: opts.vectors,
            max_abs_angle: opts.max_abs_angle,
            bootstrap: match draws {
                Draws::Random { resamples, .. } => *resamples,
                Draws::Given(g) => g.len(),
            },
            seed: match draws {
                Draws::Random { seed, .. } => Some(*seed),
                Draws::Given(_) => None,
            },
            cluster: opts.cluster,
            thresholds: opts.thresholds.clone(),
            triple: opts.triple,
            inputs: models
                .iter()
                .map(|(name, p)| report::ModelInput {
                    model: name.clone(),
                    reading: p.reading.clone(),
                })
                .collect(),
        },
    })
}

/// One matched row's scored angles and errors: the convention's triple (or the nearest
/// one); the geodesic error, the pose error and MAEV from the predicted matrix as read
/// and the label's matrix by the same convention.
fn score_row(
    preds: &Predictions,
    row: usize,
    label: &EulerAngles,
    opts: &EvalOptions,
    triple: Triple,
) -> (EulerAngles, SampleErrors) {
    let r = &preds.rows[row];
    let conv = &preds.reading.convention;
    let (rotation, vecs) = match preds.reading.convert(&r.values) {
        Ok(c) => (c.rotation, c.vectors),
        Err(_) => (conv.matrix(&r.pose), conv.matrix(&r.pose)),
    };
    let pose = match triple {
        Triple::Converted => r.pose,
        Triple::Nearest => conv.nearest_triple(&r.pose, label),
    };
    let label_rotation = conv.matrix(label);
    (
        pose,
        metrics::sample_errors_with(
            &pose,
            label,
            &rotation,
            &label_rotation,
            &vecs,
            opts.wrap,
            opts.vectors,
        ),
    )
}

/// For a rotation input: the scored labels beyond |yaw| 90° and what they score.
fn reach(
    preds: &Predictions,
    pairs: &[(usize, &EulerAngles)],
    errors: &[SampleErrors],
    opts: &EvalOptions,
) -> Option<report::Reach> {
    if matches!(preds.reading.form, InputForm::Euler | InputForm::Auto) {
        return None;
    }
    let mut n = 0usize;
    let (mut scored, mut nearest, mut geo) = (0.0, 0.0, 0.0);
    for (&(r, label), e) in pairs.iter().zip(errors) {
        if label.yaw.abs() <= 90.0 {
            continue;
        }
        n += 1;
        scored += (e.abs[0] + e.abs[1] + e.abs[2]) / 3.0;
        geo += e.geodesic;
        let near = score_row(preds, r, label, opts, Triple::Nearest).1;
        nearest += (near.abs[0] + near.abs[1] + near.abs[2]) / 3.0;
    }
    (n > 0).then(|| report::Reach {
        n,
        mae_scored: scored / n as f64,
        mae_nearest: nearest / n as f64,
        geodesic_mean: geo / n as f64,
    })
}

fn abs_errors(errors: &[SampleErrors]) -> Vec<[f64; 3]> {
    errors.iter().map(|e| e.abs).collect()
}

/// Groups `items` (positions into `selected`) into clusters and sums each model's errors per cluster.
fn cluster_sums(
    labels: &[Label],
    selected: &[usize],
    items: &[usize],
    errors: &[&[[f64; 3]]],
    cluster: Cluster,
) -> Result<bootstrap::ClusterSums> {
    let cluster_of: Vec<usize> = match cluster {
        Cluster::Image => (0..items.len()).collect(),
        Cluster::Uploader => {
            let mut ids: HashMap<&str, usize> = HashMap::new();
            let mut out = Vec::with_capacity(items.len());
            let mut unnamed = Vec::new();
            for &k in items {
                let l = &labels[selected[k]];
                match &l.uploader {
                    Some(u) => {
                        let next = ids.len();
                        out.push(*ids.entry(u.as_str()).or_insert(next));
                    }
                    None => unnamed.push(l.image.as_str()),
                }
            }
            if !unnamed.is_empty() {
                return Err(crate::error::EvalError::NoUploader {
                    count: unnamed.len(),
                    examples: unnamed.iter().take(3).map(|s| s.to_string()).collect(),
                }
                .into());
            }
            out
        }
    };
    Ok(bootstrap::ClusterSums::from_items(errors, &cluster_of))
}

/// The paired bootstrap of two models scored on different items (allow_missing):
/// both are compared on the items they share.
fn pair_on_common(
    labels: &[Label],
    selected: &[usize],
    a: &Scored,
    b: &Scored,
    cluster: Cluster,
    draws: &Draws,
) -> Result<(f64, [f64; 2], f64)> {
    let pos_b: HashMap<usize, usize> = b.items.iter().enumerate().map(|(p, &k)| (k, p)).collect();
    let mut items = Vec::new();
    let mut ea = Vec::new();
    let mut eb = Vec::new();
    for (pa, &k) in a.items.iter().enumerate() {
        if let Some(&pb) = pos_b.get(&k) {
            items.push(k);
            ea.push(a.errors[pa].abs);
            eb.push(b.errors[pb].abs);
        }
    }
    let point = metrics::mae(ea.iter().copied()).mean - metrics::mae(eb.iter().copied()).mean;
    let sums = cluster_sums(labels, selected, &items, &[&ea, &eb], cluster)?;
    let mut out = bootstrap::resample_means(&sums, draws)?;
    let rb = out.pop().unwrap_or_default();
    let ra = out.pop().unwrap_or_default();
    Ok(bootstrap::paired(&ra, &rb, point))
}
