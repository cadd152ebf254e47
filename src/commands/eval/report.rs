//! The evaluation report: one serialisable struct (the JSON output) and its tables.

use serde::Serialize;

use super::{Cluster, SplitSel, Vectors, Wrap};
use crate::render::{fmt_f, Cell, Column, Report, Table};

/// MAE per axis and the mean of the three, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mae {
    /// Yaw.
    pub yaw: f64,
    /// Pitch.
    pub pitch: f64,
    /// Roll.
    pub roll: f64,
    /// `(yaw + pitch + roll) / 3`.
    pub mean: f64,
}

impl Mae {
    /// From `[pitch, yaw, roll]`.
    pub(crate) fn from_axes(v: [f64; 3]) -> Self {
        Self {
            pitch: v[0],
            yaw: v[1],
            roll: v[2],
            mean: (v[0] + v[1] + v[2]) / 3.0,
        }
    }
}

/// 95% bootstrap intervals `[lo, hi]` of each MAE.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MaeCi {
    /// Yaw.
    pub yaw: [f64; 2],
    /// Pitch.
    pub pitch: [f64; 2],
    /// Roll.
    pub roll: [f64; 2],
    /// The mean of the three.
    pub mean: [f64; 2],
}

/// Geodesic error summary, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Geodesic {
    /// Mean over images.
    pub mean: f64,
    /// Median over images.
    pub median: f64,
}

/// One value per axis, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerAxis {
    /// Yaw.
    pub yaw: f64,
    /// Pitch.
    pub pitch: f64,
    /// Roll.
    pub roll: f64,
}

/// Per-axis median and standard deviation (numpy's `std`, `ddof = 0`) of `|pred − label|`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AbsSpread {
    /// Median per axis.
    pub median: PerAxis,
    /// Population standard deviation per axis.
    pub std: PerAxis,
}

/// The share of scored images within one threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Within {
    /// The threshold, degrees.
    pub threshold: f64,
    /// Share (0–1) of images whose largest plain axis error is at most the threshold.
    pub max_axis: f64,
    /// Share (0–1) of images whose geodesic error is at most the threshold.
    pub geodesic: f64,
}

/// MAEV per vector and their mean, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Maev {
    /// Which vectors of the rotation matrices were compared: `columns` or `rows`.
    pub vectors: Vectors,
    /// Mean angle between the first columns (rows).
    pub v1: f64,
    /// Mean angle between the second columns (rows).
    pub v2: f64,
    /// Mean angle between the third columns (rows).
    pub v3: f64,
    /// `(v1 + v2 + v3) / 3`.
    pub mean: f64,
}

/// The per-image errors of one model, for the figures (not serialised).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelCurves {
    /// `|label yaw|` of each scored image.
    pub abs_yaw: Vec<f64>,
    /// The mean of the three plain axis errors of each image.
    pub mae: Vec<f64>,
    /// The geodesic error of each image.
    pub geodesic: Vec<f64>,
}

/// The MAE of the images whose label `|yaw|` lies in `[lo, hi)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct YawBin {
    /// Lower edge, degrees.
    pub lo: f64,
    /// Upper edge, degrees; `None` (JSON `null`) for the last bin.
    pub hi: Option<f64>,
    /// Images in the bin.
    pub n: usize,
    /// Plain MAE of those images (NaN, JSON `null`, when empty).
    pub mae: Mae,
}

/// One model's scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelReport {
    /// 1 for the lowest mean MAE (the order of the tables and of `models`).
    pub rank: usize,
    /// The model's name.
    pub name: String,
    /// Images scored.
    pub n: usize,
    /// Labelled images (within the angle filter) without a prediction.
    pub missing: usize,
    /// Labelled images removed by the `max_abs_angle` filter.
    pub dropped: usize,
    /// Plain MAE.
    pub mae: Mae,
    /// Wrapped MAE under [`ModelReport::wrap`]; absent without a wrap.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mae_wrapped: Option<Mae>,
    /// The wrap used for `mae_wrapped`.
    pub wrap: Wrap,
    /// 95% bootstrap intervals of the plain MAEs.
    pub ci95: MaeCi,
    /// Geodesic error.
    pub geodesic: Geodesic,
    /// DAD-3DHeads' pose error: the mean of `‖I − R_pred·R_labelᵀ‖_F` over the images
    /// (`benchmark.py`), both matrices by the reading's convention.
    pub pose_error: f64,
    /// Per-axis median and standard deviation of the plain absolute error.
    pub abs_error: AbsSpread,
    /// Accuracy within each threshold (largest axis error and geodesic error).
    pub accuracy: Vec<Within>,
    /// Angle between corresponding matrix vectors (columns: TriNet's MAEV; rows: VMAE),
    /// per vector and their mean.
    pub maev: Maev,
    /// Plain MAE by label `|yaw|`: `[0, 30)`, `[30, 60)`, `[60, 90)`, `[90, ∞)`.
    pub by_yaw_bin: Vec<YawBin>,
    /// How the predictions were read (form, frame, layout, order, unit; in the JSON under
    /// `settings.inputs`).
    #[serde(skip)]
    pub reading: super::rotation::Reading,
    /// Labels the frame's conversion cannot reach (rotation inputs with labels beyond
    /// |yaw| 90°), and what other comparisons give on them; absent when there are none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beyond_reach: Option<Reach>,
    /// Why the default reading was not checked against the others (too few rows).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unchecked: Option<String>,
    /// A reading that fits the labels clearly better than the named convention
    /// (docs/metrics.md, "Which convention"): a warning, exit 1, unless accepted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convention_check: Option<super::ConventionCheck>,
}

/// Scored labels whose |yaw| exceeds 90°, which a ±90° decomposition never returns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reach {
    /// How many scored rows.
    pub n: usize,
    /// Their mean MAE as scored (the triple the frame's conversion gives, or the
    /// nearest one with `triple = nearest`).
    pub mae_scored: f64,
    /// Their mean MAE with the nearest of the rotation's two triples.
    pub mae_nearest: f64,
    /// Their mean geodesic error (no triple involved).
    pub geodesic_mean: f64,
}

impl ModelReport {
    /// Share of the labelled images (within the angle filter) that were scored.
    pub fn coverage(&self) -> f64 {
        let total = self.n + self.missing;
        if total == 0 {
            f64::NAN
        } else {
            self.n as f64 / total as f64
        }
    }
}

/// The paired bootstrap of two models.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairReport {
    /// First model.
    pub a: String,
    /// Second model.
    pub b: String,
    /// Mean MAE of `a` minus that of `b` (on the images both were scored on).
    pub diff_mean_mae: f64,
    /// 95% bootstrap interval of the difference.
    pub ci95: [f64; 2],
    /// Share of resamples in which the difference has not the sign of `diff_mean_mae`.
    pub flip_share: f64,
}

/// How the evaluation was run (the notes under the tables, and `settings` in the JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// Where the labels came from: `release`, or the labels file given.
    pub labels: String,
    /// Predictions were read as radians.
    pub radians: bool,
    /// Predicted axes whose sign was flipped when read.
    pub negate: Vec<crate::vocab::pose::Axis>,
    /// Wrap of `mae_wrapped`.
    pub wrap: Wrap,
    /// Vectors of MAEV.
    pub vectors: Vectors,
    /// The label filter, degrees.
    pub max_abs_angle: Option<f64>,
    /// Bootstrap resamples.
    pub bootstrap: usize,
    /// Bootstrap seed (`None` for given resamples).
    pub seed: Option<u64>,
    /// What the bootstrap resampled.
    pub cluster: Cluster,
    /// Thresholds of the accuracy columns, degrees.
    pub thresholds: Vec<f64>,
    /// Which Euler triple of a predicted rotation was scored (left out when `converted`).
    #[serde(skip_serializing_if = "is_converted")]
    pub triple: super::Triple,
    /// How each model's predictions were read, in input order (left out when every model
    /// holds Euler angles: `radians` then says all).
    #[serde(skip_serializing_if = "all_euler")]
    pub inputs: Vec<ModelInput>,
}

/// Every input is Euler angles read by the release's own convention (then the settings
/// leave the readings out, as before conventions were data).
fn all_euler(inputs: &[ModelInput]) -> bool {
    let release = super::convention::Convention::default();
    inputs.iter().all(|m| {
        m.reading.form == super::rotation::InputForm::Euler && m.reading.convention == release
    })
}

fn is_converted(t: &super::Triple) -> bool {
    *t == super::Triple::Converted
}

/// One model's reading, for `settings.inputs`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelInput {
    /// The model.
    pub model: String,
    /// Its reading.
    #[serde(flatten)]
    pub reading: super::rotation::Reading,
}

/// The result of [`crate::commands::eval::evaluate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalReport {
    /// The scored split.
    pub split: SplitSel,
    /// Labelled images in the split (before the angle filter).
    pub n_labels: usize,
    /// One entry per model, best first (by mean MAE, as the tables; see [`ModelReport::rank`]).
    pub models: Vec<ModelReport>,
    /// One entry per pair of models `(i, j)`, `i < j` in input order.
    pub pairs: Vec<PairReport>,
    /// The options used.
    pub settings: Settings,
    /// Per-image errors of each model, in the order of `models` (for the figures).
    #[serde(skip)]
    pub curves: Vec<ModelCurves>,
    /// How the notes spell their advice (see [`crate::error::hint::Spelling`]).
    #[serde(skip)]
    pub spelling: crate::error::hint::Spelling,
}

impl crate::error::hint::Spell for EvalReport {
    fn spell(&mut self, speller: crate::error::hint::Speller) {
        self.spelling = crate::error::hint::Spelling(Some(speller));
    }
}

impl EvalReport {
    /// Whether a named convention fits the labels clearly worse than another reading
    /// and the user did not accept it (the CLI then exits 1).
    pub fn convention_warned(&self) -> bool {
        self.models
            .iter()
            .any(|m| m.convention_check.as_ref().is_some_and(|c| !c.accepted))
    }

    /// Model indices sorted by mean MAE, best first (ties and NaN keep input order, NaN last).
    /// [`crate::commands::eval::evaluate`] already stores the models in this order.
    pub(crate) fn ranking(&self) -> Vec<usize> {
        rank_order(&self.models)
    }
}

/// Indices of `models` sorted by mean MAE, best first (ties keep input order, NaN last).
pub(crate) fn rank_order(models: &[ModelReport]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..models.len()).collect();
    idx.sort_by(|&a, &b| {
        let (x, y) = (models[a].mae.mean, models[b].mae.mean);
        match (x.is_nan(), y.is_nan()) {
            (false, false) => x.total_cmp(&y),
            (a, b) => a.cmp(&b),
        }
    });
    idx
}

impl Report for EvalReport {
    fn tables(&self) -> Vec<Table> {
        let wrap = self.settings.wrap;
        let (vec_person, vec_data) = match self.settings.vectors {
            Vectors::Columns => ("column", "maev"),
            Vectors::Rows => ("row", "vmae"),
        };
        let mut columns = vec![
            Column::named("#", "rank"),
            Column::new("model"),
            Column::new("n"),
            Column::new("missing"),
            Column::new("dropped"),
            Column::named("MAE yaw", "mae_yaw"),
            Column::named("MAE pitch", "mae_pitch"),
            Column::named("MAE roll", "mae_roll"),
            Column::named("MAE mean", "mae_mean"),
            Column::split("95% CI mean", &["ci95_lo", "ci95_hi"]),
        ];
        if wrap != Wrap::None {
            columns.push(Column::named(
                &format!("MAE mean (wrap {})", wrap.name()),
                "mae_mean_wrapped",
            ));
        }
        columns.extend([
            Column::named("geodesic mean", "geodesic_mean"),
            Column::named("geodesic median", "geodesic_median"),
            match self.settings.vectors {
                Vectors::Columns => Column::named("MAEV", vec_data),
                Vectors::Rows => Column::named("VMAE (rows)", vec_data),
            },
        ]);
        let title = if self.settings.labels == "release" {
            format!(
                "Leaderboard: {} split, {} labelled images (degrees)",
                self.split.name(),
                self.n_labels
            )
        } else {
            format!(
                "Leaderboard: {}, {} labelled images (degrees)",
                self.settings.labels, self.n_labels
            )
        };
        let mut board = Table::new("leaderboard", Some(&title), columns)
            .data_title(Some("Leaderboard (degrees)"));
        let mut spread = Table::new(
            "spread",
            Some(&format!(
                "Absolute error per axis: median and standard deviation; {} per {vec_person} (degrees)",
                match self.settings.vectors {
                    Vectors::Columns => "MAEV",
                    Vectors::Rows => "VMAE",
                }
            )),
            [
                Column::new("model"),
                Column::named("median yaw", "median_yaw"),
                Column::named("median pitch", "median_pitch"),
                Column::named("median roll", "median_roll"),
                Column::named("std yaw", "std_yaw"),
                Column::named("std pitch", "std_pitch"),
                Column::named("std roll", "std_roll"),
                Column::named(&format!("{vec_person} 1"), &format!("{vec_data}_1")),
                Column::named(&format!("{vec_person} 2"), &format!("{vec_data}_2")),
                Column::named(&format!("{vec_person} 3"), &format!("{vec_data}_3")),
            ],
        )
        .data_title(Some("Absolute error per axis (degrees)"));
        // Accuracy and the |yaw| bins: a column per threshold or bin for people,
        // a row each for machines.
        let thresholds = &self.settings.thresholds;
        let mut acc_columns = vec![Column::new("model")];
        for t in thresholds {
            acc_columns.push(Column::new(&format!("max axis ≤ {t}°")));
        }
        for t in thresholds {
            acc_columns.push(Column::new(&format!("geodesic ≤ {t}°")));
        }
        let acc_title = Some("Accuracy within thresholds (share of images)");
        let mut acc = Table::person(acc_title, acc_columns);
        let mut acc_rows = Table::data(
            "accuracy",
            acc_title,
            ["model", "threshold", "max_axis", "geodesic"].map(Column::new),
        );
        let mut bins_columns = vec![Column::new("model")];
        if let Some(first) = self.models.first() {
            for b in &first.by_yaw_bin {
                bins_columns.push(Column::new(&match b.hi {
                    Some(hi) => format!("|yaw| {}–{}", b.lo, hi),
                    None => format!("|yaw| ≥ {}", b.lo),
                }));
            }
        }
        let mut bins = Table::person(Some("Mean MAE by label |yaw| (n)"), bins_columns);
        let mut bin_rows = Table::data(
            "yaw_bins",
            Some("Mean MAE by label |yaw|"),
            [
                "model",
                "yaw_lo",
                "yaw_hi",
                "n",
                "mae_yaw",
                "mae_pitch",
                "mae_roll",
                "mae_mean",
            ]
            .map(Column::new),
        );
        for (rank, &m) in self.ranking().iter().enumerate() {
            let r = &self.models[m];
            let mut row = vec![
                Cell::count(rank + 1),
                Cell::text(&r.name),
                Cell::count(r.n),
                Cell::count(r.missing),
                Cell::count(r.dropped),
                Cell::num(r.mae.yaw, 2),
                Cell::num(r.mae.pitch, 2),
                Cell::num(r.mae.roll, 2),
                Cell::num(r.mae.mean, 2),
                Cell::interval(r.ci95.mean, 2),
            ];
            if wrap != Wrap::None {
                row.push(Cell::num_opt(r.mae_wrapped.map(|w| w.mean), 2));
            }
            row.extend([
                Cell::num(r.geodesic.mean, 2),
                Cell::num(r.geodesic.median, 2),
                Cell::num(r.maev.mean, 2),
            ]);
            board.push(row);
            let (md, sd) = (r.abs_error.median, r.abs_error.std);
            spread.push([
                Cell::text(&r.name),
                Cell::num(md.yaw, 2),
                Cell::num(md.pitch, 2),
                Cell::num(md.roll, 2),
                Cell::num(sd.yaw, 2),
                Cell::num(sd.pitch, 2),
                Cell::num(sd.roll, 2),
                Cell::num(r.maev.v1, 2),
                Cell::num(r.maev.v2, 2),
                Cell::num(r.maev.v3, 2),
            ]);
            let mut row = vec![Cell::text(&r.name)];
            row.extend(r.accuracy.iter().map(|w| Cell::pct(w.max_axis, 1)));
            row.extend(r.accuracy.iter().map(|w| Cell::pct(w.geodesic, 1)));
            acc.push(row);
            for w in &r.accuracy {
                acc_rows.push([
                    Cell::text(&r.name),
                    Cell::full(w.threshold),
                    Cell::full(w.max_axis),
                    Cell::full(w.geodesic),
                ]);
            }
            let mut row = vec![Cell::text(&r.name)];
            row.extend(
                r.by_yaw_bin
                    .iter()
                    .map(|b| Cell::text(format!("{} ({})", fmt_f(b.mae.mean, 2), b.n))),
            );
            bins.push(row);
            for b in &r.by_yaw_bin {
                bin_rows.push([
                    Cell::text(&r.name),
                    Cell::full(b.lo),
                    Cell::full_opt(b.hi),
                    Cell::count(b.n),
                    Cell::full(b.mae.yaw),
                    Cell::full(b.mae.pitch),
                    Cell::full(b.mae.roll),
                    Cell::full(b.mae.mean),
                ]);
            }
        }
        let mut pairs = Table::new(
            "pairs",
            Some("Paired bootstrap of mean MAE (a − b)"),
            [
                Column::new("a"),
                Column::new("b"),
                Column::named("diff", "diff_mean_mae"),
                Column::split("95% CI", &["ci95_lo", "ci95_hi"]),
                Column::named("flip share", "flip_share"),
            ],
        )
        .person_when_rows();
        for p in &self.pairs {
            pairs.push([
                Cell::text(&p.a),
                Cell::text(&p.b),
                Cell::num(p.diff_mean_mae, 3),
                Cell::interval(p.ci95, 2),
                Cell::num(p.flip_share, 3),
            ]);
        }
        let mut out = vec![board, spread];
        if !thresholds.is_empty() {
            out.push(acc);
        }
        out.extend([acc_rows, bins, bin_rows, pairs]);
        out
    }

    fn notes(&self) -> Vec<String> {
        let s = &self.settings;
        let mut notes = vec![format!(
            "MAE: plain |pred − label| per axis{}; geodesic: angle of Rpᵀ·Rg (both by the reading's convention); {}.",
            match s.wrap {
                Wrap::None => String::new(),
                Wrap::W360 => ", wrapped column: min(|d|, 360 − |d|)".into(),
                Wrap::SixDRepNet =>
                    ", wrapped column: 6DRepNet's min(|d|, |d±360|, |d±180|)".into(),
            },
            match s.vectors {
                Vectors::Columns => "MAEV over the matrices' columns",
                Vectors::Rows => "MAEV over the matrices' rows",
            }
        )];
        notes.push(format!(
            "Bootstrap: {} resamples of {}{}, 95% percentile intervals.",
            s.bootstrap,
            match s.cluster {
                Cluster::Image => "images",
                Cluster::Uploader => "uploaders (all images of each drawn uploader)",
            },
            s.seed.map(|x| format!(", seed {x}")).unwrap_or_default()
        ));
        if let Some(m) = s.max_abs_angle {
            notes.push(format!(
                "Labels beyond ±{m}° on any axis were dropped (AFLW2000 protocol)."
            ));
        }
        for r in &self.models {
            if r.missing > 0 {
                notes.push(format!(
                    "{}: {} of {} images predicted (coverage {:.1}%).",
                    r.name,
                    r.n,
                    r.n + r.missing,
                    100.0 * r.coverage()
                ));
            }
        }
        if s.labels != "release" {
            notes.push(format!("Labels read from {} (not a release).", s.labels));
        }
        if s.radians {
            notes.push("Predictions were read in radians.".into());
        }
        if !all_euler(&s.inputs) {
            for m in &s.inputs {
                notes.push(format!("{}: read as {}.", m.model, m.reading.describe()));
            }
        }
        if s.triple == super::Triple::Nearest {
            notes.push(
                "Rotations scored with the nearer of their two Euler triples, each angle \
                 moved by whole turns to lie nearest its label."
                    .into(),
            );
        }
        for r in &self.models {
            if let Some(u) = &r.unchecked {
                notes.push(format!("{}: {u}", r.name));
            }
            if let Some(c) = &r.convention_check {
                let advice = crate::error::hint::Text::default().clause(
                    " (",
                    crate::error::hint::Hint::ConventionChecked,
                    " accepts it)",
                );
                notes.push(format!(
                    "{}{}: read as {} (MAE {}°), these predictions fit the labels far better                      read as {} (MAE {}°){}.",
                    if c.accepted { "" } else { "WARNING " },
                    r.name,
                    c.read_as,
                    fmt_f(c.mae, 2),
                    c.better,
                    fmt_f(c.better_mae, 2),
                    if c.accepted {
                        "; kept as named".to_string()
                    } else {
                        self.spelling.text(&advice)
                    }
                ));
            }
            if let Some(b) = &r.beyond_reach {
                notes.push(format!(
                    "{}: {} scored label(s) have |yaw| > 90°, which the {} frame's conversion \
                     never returns; on them MAE {} as scored, {} with the nearest triple{}, \
                     geodesic {}.",
                    r.name,
                    b.n,
                    r.reading.frame,
                    fmt_f(b.mae_scored, 2),
                    fmt_f(b.mae_nearest, 2),
                    self.spelling
                        .text(&crate::error::hint::Text::default().clause(
                            " (",
                            crate::error::hint::Hint::NearestTriple,
                            ")"
                        )),
                    fmt_f(b.geodesic_mean, 2)
                ));
            }
        }
        if !s.negate.is_empty() {
            notes.push(format!(
                "Predicted {} negated when read{}.",
                s.negate
                    .iter()
                    .map(|a| a.name())
                    .collect::<Vec<_>>()
                    .join(", "),
                self.spelling
                    .text(&crate::error::hint::Text::default().clause(
                        " (",
                        crate::error::hint::Hint::Negate,
                        ")"
                    ))
            ));
        }
        notes
    }
}
