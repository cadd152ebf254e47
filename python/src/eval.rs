//! `evaluate`: predictions scored as `bengal-hp eval` scores them.

use std::path::Path;

use bengal_hp::commands::eval::{self, EvalOptions, Label, Predictions, SplitSel};
use bengal_hp::release::limits::Limits;
use bengal_hp::{Error, Split};
use pyo3::prelude::*;

use crate::errors::*;
use crate::options::*;
use crate::release::*;

/// The rotation matrix of (pitch, yaw, roll) degrees, the library's
/// `EulerAngles::to_matrix` (R = Rz(roll) · Ry(yaw) · Rx(pitch)), row-major.
#[pyfunction]
pub(crate) fn euler_to_matrix(pitch: f64, yaw: f64, roll: f64) -> [[f64; 3]; 3] {
    let m = bengal_hp::EulerAngles::new(pitch, yaw, roll).to_matrix();
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// Predictions given to [`evaluate`]: read from `path`, or parsed from `data` (CSV
/// bytes the Python side wrote from a DataFrame or arrays) named `shown` in errors.
pub(crate) type ModelArg = (String, Option<String>, Option<Vec<u8>>, String);

pub(crate) fn predictions_of(
    (_, path, data, shown): &ModelArg,
    opts: &EvalOptions,
    limits: &Limits,
) -> Res<Predictions> {
    Ok(match (path, data) {
        (Some(p), _) => eval::read_predictions_bounded(Path::new(p), opts, limits)?,
        (None, Some(bytes)) => eval::parse_predictions_bounded(bytes, shown, opts, limits)?,
        (None, None) => return Err(invalid("a model without predictions")),
    })
}

/// `eval`'s report as JSON: the models' predictions scored on a release's labels or on
/// a labels table (`labels`: a model argument read as image, yaw, pitch, roll).
#[pyfunction]
#[pyo3(signature = (release, labels, models, options="{}"))]
pub(crate) fn evaluate(
    py: Python<'_>,
    release: Option<&PyRelease>,
    labels: Option<ModelArg>,
    models: Vec<ModelArg>,
    options: &str,
) -> PyResult<String> {
    detached(py, || {
        let (mut opts, split, bounds) = eval_options(options)?;
        if models.is_empty() {
            return Err(invalid("evaluate(): no predictions given"));
        }
        let (labels, limits) = match (release, &labels) {
            (Some(r), _) => (
                eval::labels_from_release(&r.release)?,
                bounds.over(&r.release.options().limits),
            ),
            (None, Some(file)) => {
                if opts.cluster == eval::Cluster::Uploader {
                    return Err(invalid(
                        "cluster=\"uploader\" needs a release's metadata; a labels table names \
                         no uploaders (use cluster=\"image\")",
                    ));
                }
                if split == SplitSel::Train {
                    return Err(invalid(
                        "split=\"train\": a labels table has no splits; its rows are scored as \
                         the test split (leave split out)",
                    ));
                }
                let limits = bounds.over(&Limits::default());
                let label_opts = EvalOptions {
                    radians: opts.radians,
                    degrees: opts.degrees,
                    ..Default::default()
                };
                let rows = predictions_of(file, &label_opts, &limits).map_err(|e| match e {
                    // The labels' error, its advice (a bound to raise) kept.
                    Fail::Lib(e) => {
                        let text = bengal_hp::error::hint::Text::new(
                            "the labels (read as image,yaw,pitch,roll): ",
                        )
                        .append(e.text());
                        let error: Error =
                            bengal_hp::error::OptionError::Argument(String::new()).into();
                        Fail::Lib(match e.hint() {
                            Some(h) => error.advised(h.clone(), text),
                            None => error.with_text(text),
                        })
                    }
                    e => e,
                })?;
                if rows.rows.is_empty() {
                    return Err(invalid(format!("{}: the labels have no rows", file.3)));
                }
                opts.labels_file = Some(file.3.clone());
                let labels: Vec<Label> = rows
                    .rows
                    .into_iter()
                    .map(|r| Label {
                        image: bengal_hp::vocab::names::basename(&r.image).to_string(),
                        split: Split::Test,
                        pose: r.pose,
                        uploader: None,
                    })
                    .collect();
                (labels, limits)
            }
            (None, None) => return Err(invalid("evaluate(): give a release or labels")),
        };
        let mut scored = Vec::with_capacity(models.len());
        for m in &models {
            scored.push((m.0.clone(), predictions_of(m, &opts, &limits)?));
        }
        let report = eval::evaluate(&labels, split, &scored, &opts)?;
        json_of(&report)
    })
}

/// The default model names of predictions files, as `eval` names them.
#[pyfunction]
pub(crate) fn default_model_names(paths: Vec<String>) -> Vec<String> {
    let p: Vec<&Path> = paths.iter().map(Path::new).collect();
    eval::default_model_names(&p)
}
