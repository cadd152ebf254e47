//! `bengal_hp._native`: the PyO3 layer under the `bengal_hp` Python package.
//!
//! Thin by design (as pydantic-core and polars keep theirs): every function calls one
//! library function, hands reports over as the CLI's JSON text (the same
//! `bengal_hp::render` output `--format json` prints) and arrays as NumPy arrays that
//! own the Rust buffers (no copy). Errors become the exceptions of
//! `bengal_hp.errors`, carrying the library's typed hint; a panic is caught and raised
//! as `BengalHpError`, never unwound into Python. Work that reads or decodes runs with
//! the GIL released.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::str::FromStr;
use std::sync::OnceLock;

use bengal_hp::commands::eval::{self, EvalOptions, Label, Predictions, SplitSel};
use bengal_hp::commands::export::crops::{
    crop_batch, crop_image, Crop, CropItem, CropPixels, CropSpec, PixelLayout,
};
use bengal_hp::commands::export::Record;
use bengal_hp::error::hint::Hint;
use bengal_hp::release::limits::Limits;
use bengal_hp::release::metadata::{ColumnOverrides, Field};
use bengal_hp::release::schema::SchemaOverrides;
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::render::{render_with, Format, RenderOptions, Report};
use bengal_hp::vocab::progress::Cancel;
use bengal_hp::{Axis, Error, Split};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::{Map, Value};

mod spell;

/// A library error, or a problem found in the binding itself (a bad option).
enum Fail {
    Lib(Error),
    Py(PyErr),
}

impl From<Error> for Fail {
    fn from(e: Error) -> Self {
        Fail::Lib(e)
    }
}

impl From<PyErr> for Fail {
    fn from(e: PyErr) -> Self {
        Fail::Py(e)
    }
}

type Res<T> = std::result::Result<T, Fail>;

fn invalid(message: impl Into<String>) -> Fail {
    Fail::Lib(bengal_hp::error::OptionError::Argument(message.into()).into())
}

/// The `bengal_hp.errors` class an error is raised as: by its hint first (what the
/// user can change says most), else by its kind.
fn class_of(e: &Error) -> &'static str {
    match e.hint() {
        Some(Hint::RaiseLimit(_)) => return "LimitError",
        Some(
            Hint::AngleUnit(_)
            | Hint::LandmarkUnits(_)
            | Hint::BBoxFormat(_)
            | Hint::AngleOrder(_)
            | Hint::PredUnit(_),
        ) => return "UnitError",
        Some(Hint::NameKey(_) | Hint::SchemaFile | Hint::AngleKeys { .. }) => return "SchemaError",
        Some(Hint::NameColumn { .. }) => return "ColumnError",
        Some(
            Hint::AllowMissing
            | Hint::PredColumn(_)
            | Hint::PredInput(_)
            | Hint::Negate
            | Hint::PredFrame(_)
            | Hint::PredLayout(_)
            | Hint::PredQuatOrder(_)
            | Hint::ConventionFile
            | Hint::ConventionChecked,
        ) => return "PredictionsError",
        Some(Hint::Force) => return "OutputError",
        _ => {}
    }
    match e.unhinted() {
        Error::Io { .. } => "ReadError",
        Error::NotARelease { .. } => "NotAReleaseError",
        Error::Zip { .. } => "ZipError",
        Error::Npz { .. } => "AnnotationError",
        Error::Schema { .. } => "SchemaError",
        Error::Csv { .. } | Error::MissingColumn { .. } => "MetadataError",
        Error::Image { .. } | Error::Decode { .. } => "ImageError",
        Error::Predictions { .. } | Error::PredictionProblems { .. } => "PredictionsError",
        Error::Output { .. } => "OutputError",
        Error::Pnp(_) => "PnpError",
        _ => "InvalidError",
    }
}

/// The Python exception of a library error: `bengal_hp.errors.<class>(message,
/// hint=..., setting=...)`.
fn to_py(py: Python<'_>, e: Error) -> PyErr {
    if matches!(e.unhinted(), Error::Interrupted) {
        return pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted");
    }
    let class = class_of(&e);
    let (hint, setting) = match e.hint() {
        Some(h) => (Some(spell::key(h)), Some(spell::python(h))),
        None => (None, None),
    };
    let message = e.spelled(spell::python);
    let make = || -> PyResult<PyErr> {
        let module = py.import("bengal_hp.errors")?;
        let cls = module.getattr(class)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("hint", hint.clone())?;
        kwargs.set_item("setting", setting.clone())?;
        let exc = cls.call((message.clone(),), Some(&kwargs))?;
        Ok(PyErr::from_value(exc))
    };
    make().unwrap_or_else(|err| err)
}

/// Runs `f`, turning its error into the Python exception and a panic into
/// `BengalHpError` (never unwound through Python).
fn guard<T>(py: Python<'_>, f: impl FnOnce() -> Res<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(Fail::Lib(e))) => Err(to_py(py, e)),
        Ok(Err(Fail::Py(e))) => Err(e),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(to_py(
                py,
                bengal_hp::error::InternalError::Panic(what).into(),
            ))
        }
    }
}

/// [`guard`] with the GIL released while `f` runs (`f` touches no Python object).
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Res<T> + Send) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    guard(py, || match out {
        Ok(r) => r,
        Err(panic) => std::panic::resume_unwind(panic),
    })
}

/// [`detached`] for long work, which Ctrl-C stops: `f` runs on a thread of its own
/// while this one, the GIL released, looks at Python's signals every
/// [`SIGNAL_POLL`]. A signal's exception (`KeyboardInterrupt` for Ctrl-C) sets the
/// token `f` is given; the library's readers stop between files once it is set
/// (their partial result is dropped here), and the exception is raised as it is.
/// Nothing is cached from a stopped run, so the next call works.
fn interruptible<T: Send>(py: Python<'_>, f: impl FnOnce(&Cancel) -> Res<T> + Send) -> PyResult<T> {
    use std::sync::mpsc::{channel, RecvTimeoutError};
    let stop = Cancel::new();
    let (out, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = channel();
            let token = &stop;
            s.spawn(move || {
                let _ = tx.send(catch_unwind(AssertUnwindSafe(|| f(token))));
            });
            let mut signal: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(SIGNAL_POLL) {
                    Ok(out) => return (Some(out), signal),
                    Err(RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                stop.cancel();
                                signal = Some(e);
                            }
                        }
                    }
                    // The worker catches its panics, so it always sends.
                    Err(RecvTimeoutError::Disconnected) => return (None, signal),
                }
            }
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    guard(py, || match out {
        Some(Ok(r)) => r,
        Some(Err(panic)) => std::panic::resume_unwind(panic),
        None => Err(Fail::Lib(
            bengal_hp::error::InternalError::Panic(
                "the worker thread ended without a result".into(),
            )
            .into(),
        )),
    })
}

/// How often [`interruptible`] looks at Python's signals.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(40);

/// A report as the CLI's `--format json` prints it, its advice spelled as keyword
/// arguments.
fn json_of<R: Report + bengal_hp::error::hint::Spell + Clone>(report: &R) -> Res<String> {
    let mut report = report.clone();
    report.spell(spell::python);
    Ok(render_with(
        &report,
        &RenderOptions {
            format: Format::Json,
            ..RenderOptions::default()
        },
    )?)
}

fn parse_enum<T: FromStr>(name: &str, v: &Value) -> Res<T> {
    let s = v
        .as_str()
        .ok_or_else(|| invalid(format!("{name}: expected a string, got {v}")))?;
    s.parse::<T>()
        .map_err(|_| invalid(format!("{name}: unknown value {s:?}")))
}

fn parse_serde<T: serde::de::DeserializeOwned>(name: &str, v: &Value) -> Res<T> {
    serde_json::from_value(v.clone()).map_err(|e| invalid(format!("{name}: {e} (got {v})")))
}

fn parse_str(name: &str, v: &Value) -> Res<String> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| invalid(format!("{name}: expected a string, got {v}")))
}

fn parse_u64(name: &str, v: &Value) -> Res<u64> {
    v.as_u64()
        .ok_or_else(|| invalid(format!("{name}: expected a whole number >= 0, got {v}")))
}

fn parse_f64(name: &str, v: &Value) -> Res<f64> {
    v.as_f64()
        .ok_or_else(|| invalid(format!("{name}: expected a number, got {v}")))
}

fn parse_axis(name: &str, s: &str) -> Res<Axis> {
    match s.trim().to_ascii_lowercase().as_str() {
        "pitch" => Ok(Axis::Pitch),
        "yaw" => Ok(Axis::Yaw),
        "roll" => Ok(Axis::Roll),
        o => Err(invalid(format!(
            "{name}: unknown axis {o:?} (expected pitch, yaw or roll)"
        ))),
    }
}

/// Axes given as `"yaw,roll"` or `["yaw", "roll"]`.
fn parse_axes(name: &str, v: &Value) -> Res<Vec<Axis>> {
    let parts: Vec<String> = match v {
        Value::String(s) => s.split(',').map(str::to_string).collect(),
        Value::Array(a) => a.iter().map(|x| parse_str(name, x)).collect::<Res<_>>()?,
        _ => return Err(invalid(format!("{name}: expected axis names, got {v}"))),
    };
    parts.iter().map(|p| parse_axis(name, p)).collect()
}

/// `{"field": "name"}` or `["field=name", ...]` as (field, name) pairs.
fn parse_pairs(name: &str, v: &Value) -> Res<Vec<(String, String)>> {
    match v {
        Value::Object(m) => m
            .iter()
            .map(|(k, x)| Ok((k.clone(), parse_str(name, x)?)))
            .collect(),
        Value::Array(a) => a
            .iter()
            .map(|x| {
                let s = parse_str(name, x)?;
                s.split_once('=')
                    .map(|(f, n)| (f.to_string(), n.to_string()))
                    .ok_or_else(|| invalid(format!("{name}: {s:?}: expected FIELD=NAME")))
            })
            .collect(),
        _ => Err(invalid(format!(
            "{name}: expected {{field: name}}, got {v}"
        ))),
    }
}

fn options_map(json: &str) -> Res<Map<String, Value>> {
    match serde_json::from_str::<Value>(json) {
        Ok(Value::Object(m)) => Ok(m),
        Ok(v) => Err(invalid(format!("options: expected a mapping, got {v}"))),
        Err(e) => Err(invalid(format!("options: {e}"))),
    }
}

/// The keyword arguments of `bengal_hp.open`: the CLI's "Reading the release" flags
/// in snake case.
pub const OPEN_KEYS: &[&str] = &[
    "schema",
    "landmarks_key",
    "mesh_key",
    "bbox_key",
    "bbox_format",
    "angles_key",
    "angle_order",
    "pitch_key",
    "yaw_key",
    "roll_key",
    "angle_unit",
    "landmark_units",
    "columns",
    "max_entry_bytes",
    "max_image_pixels",
    "max_csv_field",
    "max_entries",
    "max_inner_zip_bytes",
    "max_zip_ratio",
    "max_csv_rows",
    "max_decode_bytes",
    "max_inflate_bytes",
];

fn open_options(json: &str) -> Res<OpenOptions> {
    let m = options_map(json)?;
    let mut limits = Limits::default();
    let mut flags = SchemaOverrides::default();
    let mut schema_file = None;
    let mut columns = Vec::new();
    for (k, v) in &m {
        if v.is_null() {
            continue;
        }
        match k.as_str() {
            "schema" => schema_file = Some(parse_str(k, v)?),
            "landmarks_key" => flags.landmarks = Some(parse_str(k, v)?),
            "mesh_key" => flags.mesh = Some(parse_str(k, v)?),
            "bbox_key" => flags.bbox = Some(parse_str(k, v)?),
            "bbox_format" => flags.bbox_format = Some(parse_enum(k, v)?),
            "angles_key" => flags.angles = Some(parse_str(k, v)?),
            "angle_order" => {
                let axes = parse_axes(k, v)?;
                match axes.as_slice() {
                    [a, b, c] if a != b && b != c && a != c => {
                        flags.angle_order = Some([*a, *b, *c])
                    }
                    _ => return Err(invalid(
                        "angle_order needs pitch, yaw and roll once each, e.g. \"yaw,pitch,roll\"",
                    )),
                }
            }
            "pitch_key" => flags.pitch = Some(parse_str(k, v)?),
            "yaw_key" => flags.yaw = Some(parse_str(k, v)?),
            "roll_key" => flags.roll = Some(parse_str(k, v)?),
            "angle_unit" => flags.angle_unit = Some(parse_enum(k, v)?),
            "landmark_units" => flags.landmark_units = Some(parse_enum(k, v)?),
            "columns" => {
                for (f, n) in parse_pairs(k, v)? {
                    let field: Field =
                        f.parse()
                            .map_err(|e: bengal_hp::release::metadata::UnknownField| {
                                invalid(e.to_string())
                            })?;
                    columns.push((field, n));
                }
            }
            "max_entry_bytes" => limits.max_entry_bytes = parse_u64(k, v)?,
            "max_image_pixels" => limits.max_image_pixels = parse_u64(k, v)?,
            "max_csv_field" => limits.max_csv_field_bytes = parse_u64(k, v)? as usize,
            "max_entries" => limits.max_entries = parse_u64(k, v)? as usize,
            "max_inner_zip_bytes" => limits.max_inner_zip_bytes = parse_u64(k, v)?,
            "max_zip_ratio" => limits.max_zip_ratio = parse_u64(k, v)?,
            "max_csv_rows" => limits.max_csv_rows = parse_u64(k, v)? as usize,
            "max_decode_bytes" => limits.max_decode_bytes = parse_u64(k, v)?,
            "max_inflate_bytes" => limits.max_inflate_bytes = parse_u64(k, v)?,
            other => {
                return Err(invalid(format!(
                    "open(): unknown option {other:?}; the options are {}",
                    OPEN_KEYS.join(", ")
                )))
            }
        }
    }
    let file = match schema_file {
        Some(p) => {
            let text = read_text(Path::new(&p), limits.max_entry_bytes, "schema")?;
            SchemaOverrides::from_json(&p, &text)?
        }
        None => SchemaOverrides::default(),
    };
    Ok(OpenOptions {
        limits,
        schema: flags.or(file),
        columns: ColumnOverrides(columns),
        stop: Cancel::default(),
    })
}

/// A file named by an option, read with the release's bounds, as UTF-8.
fn read_text(path: &Path, limit: u64, option: &str) -> Res<String> {
    let bytes = bengal_hp::release::source::read_file_limited(path, limit)?;
    String::from_utf8(bytes).map_err(|_| {
        invalid(format!(
            "{}: not UTF-8 text (the file given as {option}=)",
            path.display()
        ))
    })
}

fn split_of(name: &str) -> Res<Split> {
    name.parse::<Split>()
        .map_err(|_| invalid(format!("split {name:?}: expected \"train\" or \"test\"")))
}

/// A release opened read-only, with its labels read once on first use.
#[pyclass(frozen, module = "bengal_hp._native", name = "Release")]
struct PyRelease {
    release: Release,
    /// Every head image's labels, both splits (export's records, checked as export
    /// checks them).
    records: OnceLock<Vec<Record>>,
}

impl PyRelease {
    /// Stopped by `stop` (a run stopped keeps nothing).
    fn records(&self, stop: &Cancel) -> Res<&[Record]> {
        if let Some(r) = self.records.get() {
            return Ok(r);
        }
        let splits = Split::ALL.to_vec();
        bengal_hp::commands::export::complete_or_fail(&self.release, &splits)?;
        let (schema, records) =
            bengal_hp::commands::export::read_records(&self.release, &splits, stop)?;
        // The plausibility failures export refuses on: misread labels are wrong
        // training labels.
        if let Some(f) =
            bengal_hp::commands::verify::plausible::release_findings(&self.release, &schema)
                .into_iter()
                .find(|f| f.status == bengal_hp::commands::verify::Status::Fail)
        {
            return Err(Error::Refused {
                kind: bengal_hp::error::Refusal::Misread,
                message: String::new(),
            }
            .advised(
                f.hint,
                bengal_hp::error::hint::Text::new(format!(
                    "{}: the labels look misread: ",
                    self.release.location()
                ))
                .append(f.text),
            )
            .into());
        }
        Ok(self.records.get_or_init(|| records))
    }

    fn split_records(&self, split: Split, stop: &Cancel) -> Res<Vec<&Record>> {
        Ok(self
            .records(stop)?
            .iter()
            .filter(|r| r.split == split)
            .collect())
    }
}

/// A crop as a NumPy array owning its buffer: `H × W × 3` uint8 or `3 × H × W`
/// float32.
fn crop_array(py: Python<'_>, c: Crop) -> PyResult<Py<PyAny>> {
    let shape_err =
        |e: numpy::ndarray::ShapeError| pyo3::exceptions::PyRuntimeError::new_err(e.to_string());
    Ok(match c.pixels {
        CropPixels::Uint8(px) => {
            let a = Array3::from_shape_vec((c.height, c.width, 3), px).map_err(shape_err)?;
            PyArray::from_owned_array(py, a).into_any().unbind()
        }
        CropPixels::Float32(px) => {
            let a = Array3::from_shape_vec((3, c.height, c.width), px).map_err(shape_err)?;
            PyArray::from_owned_array(py, a).into_any().unbind()
        }
    })
}

/// The pixel layout `mean` and `std` ask for: float32 CHW when both are given.
fn layout_of(mean: Option<[f32; 3]>, std: Option<[f32; 3]>) -> Res<PixelLayout> {
    match (mean, std) {
        (None, None) => Ok(PixelLayout::Uint8),
        (Some(mean), Some(std)) => Ok(PixelLayout::Float32 { mean, std }.checked()?),
        _ => Err(invalid(
            "mean and std: give both (float32 output) or neither (uint8)",
        )),
    }
}

fn item_of(name: &str, bbox: Option<[f64; 4]>, flip: bool) -> CropItem {
    CropItem {
        image: name.to_string(),
        bbox: bbox.map(|[x1, y1, x2, y2]| bengal_hp::BBox { x1, y1, x2, y2 }),
        flip,
    }
}

#[pymethods]
impl PyRelease {
    /// Where the release was opened from.
    #[getter]
    fn location(&self) -> String {
        self.release.location().to_string()
    }

    /// True when read from a zip archive.
    #[getter]
    fn is_zip(&self) -> bool {
        self.release.is_zip()
    }

    /// The head image names of a split, in name order (the rows of `labels`).
    fn images(&self, split: &str) -> PyResult<Vec<String>> {
        Python::attach(|py| {
            guard(py, || {
                Ok(self.release.files(split_of(split)?).images.to_vec())
            })
        })
    }

    /// `verify`'s report as JSON, and whether it passed.
    #[pyo3(signature = (deep=false, expect=None, manifest=None))]
    fn verify(
        &self,
        py: Python<'_>,
        deep: bool,
        expect: Option<String>,
        manifest: Option<String>,
    ) -> PyResult<(String, bool)> {
        interruptible(py, |stop| {
            let limit = self.release.options().limits.max_entry_bytes;
            let profile = match &expect {
                Some(p) => bengal_hp::commands::verify::Profile::from_json(
                    p,
                    &read_text(Path::new(p), limit, "expect")?,
                )?,
                None => bengal_hp::commands::verify::Profile::paper(),
            };
            let manifest = match &manifest {
                Some(p) => Some(bengal_hp::commands::manifest::parse_expected(
                    p,
                    &read_text(Path::new(p), limit, "manifest")?,
                )?),
                None => None,
            };
            let report = bengal_hp::commands::verify::verify(
                &self.release,
                &bengal_hp::commands::verify::VerifyOptions {
                    profile,
                    deep,
                    manifest,
                },
                stop,
            );
            Ok((json_of(&report)?, report.ok))
        })
    }

    /// `stats`' report as JSON, and whether everything was read (and looks read right).
    #[pyo3(signature = (bin_width=15.0))]
    fn stats(&self, py: Python<'_>, bin_width: f64) -> PyResult<(String, bool)> {
        interruptible(py, |stop| {
            let opts = bengal_hp::commands::stats::StatsOptions { bin_width };
            bengal_hp::commands::stats::Bins::new(opts.bin_width)?;
            let schema = self.release.detect_schema()?;
            let report =
                bengal_hp::commands::stats::release_stats(&self.release, &schema, &opts, stop)?;
            let misread = report
                .warnings
                .iter()
                .any(|f| f.status == bengal_hp::commands::verify::Status::Fail);
            let ok = report.missing_data.is_empty() && !misread;
            Ok((json_of(&report)?, ok))
        })
    }

    /// `rederive`'s report as JSON, and whether every sample was read (and looks read right).
    #[pyo3(signature = (options="{}"))]
    fn rederive(&self, py: Python<'_>, options: &str) -> PyResult<(String, bool)> {
        use bengal_hp::commands::rederive::{
            parse_model, rederive_report, schema_needs, CompareOptions, RederiveOptions, Rederived,
        };
        use bengal_hp::pnp::{canonical_model, DeriveOptions};
        interruptible(py, |stop| {
            let m = options_map(options)?;
            let mut opts = RederiveOptions {
                points: Default::default(),
                derive: DeriveOptions {
                    model: canonical_model(),
                    ..DeriveOptions::default()
                },
            };
            let (mut tolerance, mut worst, mut auto) = (1.0, 10usize, false);
            for (k, v) in &m {
                if v.is_null() {
                    continue;
                }
                match k.as_str() {
                    "points" => opts.points = parse_serde(k, v)?,
                    "fix" => opts.derive.fix = parse_enum(k, v)?,
                    "solver" => opts.derive.solver = parse_enum(k, v)?,
                    "model" => {
                        let p = parse_str(k, v)?;
                        let limit = self.release.options().limits.max_entry_bytes;
                        opts.derive.model =
                            parse_model(&p, &read_text(Path::new(&p), limit, "model")?)?;
                    }
                    "tolerance" => tolerance = parse_f64(k, v)?,
                    "worst" => worst = parse_u64(k, v)? as usize,
                    "convention" => match parse_str(k, v)?.as_str() {
                        "paper" => auto = false,
                        "auto" => auto = true,
                        o => {
                            return Err(invalid(format!(
                                "convention {o:?}: expected \"paper\" or \"auto\""
                            )))
                        }
                    },
                    other => {
                        return Err(invalid(format!(
                            "rederive(): unknown option {other:?}; the options are points, \
                             fix, solver, model, tolerance, worst, convention"
                        )))
                    }
                }
            }
            if !tolerance.is_finite() || tolerance < 0.0 {
                return Err(invalid("tolerance must be a finite number of degrees >= 0"));
            }
            let schema = self.release.detect_schema_for(schema_needs(opts.points))?;
            let compare = CompareOptions {
                tolerance_deg: tolerance,
                worst,
                auto_convention: auto,
            };
            let Rederived { rows, report, .. } =
                rederive_report(&self.release, &schema, &opts, &compare, stop);
            let misread = report
                .warnings
                .iter()
                .any(|f| f.status == bengal_hp::commands::verify::Status::Fail);
            let unread = rows
                .iter()
                .filter(|r| matches!(&r.result, Err(why) if why.is_annotation_failure()))
                .count();
            Ok((json_of(&report)?, unread == 0 && !misread))
        })
    }

    /// The labels of a split (or both: `None`) as columns: text columns as lists,
    /// numbers as NumPy arrays (`pose` N × 3 yaw, pitch, roll; `bbox` N × 4 x1, y1,
    /// x2, y2 with NaN where no box is stored; `landmarks` N × 68 × 2).
    #[pyo3(signature = (split=None))]
    fn labels(&self, py: Python<'_>, split: Option<&str>) -> PyResult<Py<PyDict>> {
        struct Columns {
            text: Vec<(&'static str, Vec<Option<String>>)>,
            pose: Array2<f64>,
            bbox: Array2<f64>,
            has_bbox: Array1<bool>,
            landmarks: Array3<f64>,
        }
        let cols = interruptible(py, |stop| {
            let records: Vec<&Record> = match split {
                Some(s) => self.split_records(split_of(s)?, stop)?,
                None => self.records(stop)?.iter().collect(),
            };
            let n = records.len();
            let text_of = |f: &dyn Fn(&Record) -> Option<String>| -> Vec<Option<String>> {
                records.iter().map(|r| f(r)).collect()
            };
            let text = vec![
                ("split", text_of(&|r| Some(r.split.name().to_string()))),
                ("image", text_of(&|r| Some(r.image_path.clone()))),
                ("name", text_of(&|r| Some(r.image.clone()))),
                ("source_file", text_of(&|r| r.source_file.clone())),
                ("uploader", text_of(&|r| r.uploader.clone())),
                ("license", text_of(&|r| r.license.clone())),
                ("attribution", text_of(&|r| r.attribution.clone())),
            ];
            let mut pose = Array2::<f64>::zeros((n, 3));
            let mut bbox = Array2::<f64>::from_elem((n, 4), f64::NAN);
            let mut has_bbox = Array1::<bool>::from_elem(n, false);
            let mut landmarks = Array3::<f64>::zeros((n, 68, 2));
            for (i, r) in records.iter().enumerate() {
                pose[[i, 0]] = r.yaw;
                pose[[i, 1]] = r.pitch;
                pose[[i, 2]] = r.roll;
                if let Some(b) = r.bbox {
                    for (j, v) in [b.x1, b.y1, b.x2, b.y2].into_iter().enumerate() {
                        bbox[[i, j]] = v;
                    }
                    has_bbox[i] = true;
                }
                for (j, p) in r.landmarks.iter().enumerate().take(68) {
                    landmarks[[i, j, 0]] = p[0];
                    landmarks[[i, j, 1]] = p[1];
                }
            }
            Ok(Columns {
                text,
                pose,
                bbox,
                has_bbox,
                landmarks,
            })
        })?;
        let d = PyDict::new(py);
        for (name, values) in cols.text {
            d.set_item(name, PyList::new(py, values)?)?;
        }
        d.set_item("pose", PyArray::from_owned_array(py, cols.pose))?;
        d.set_item("bbox", PyArray::from_owned_array(py, cols.bbox))?;
        d.set_item("has_bbox", PyArray::from_owned_array(py, cols.has_bbox))?;
        d.set_item("landmarks", PyArray::from_owned_array(py, cols.landmarks))?;
        Ok(d.unbind())
    }

    /// One head image decoded to RGB, `H × W × 3` uint8 (the export's decoder: a JPEG
    /// in strict mode, within the pixel limit).
    #[pyo3(signature = (name, split=None))]
    fn image(&self, py: Python<'_>, name: &str, split: Option<&str>) -> PyResult<Py<PyAny>> {
        let c = detached(py, || {
            let splits = match split {
                Some(s) => vec![split_of(s)?],
                None => Split::ALL.to_vec(),
            };
            let (s, image) = self.release.find_head(name, &splits)?;
            Ok(crop_image(
                &self.release,
                s,
                &item_of(image, None, false),
                &CropSpec::default(),
                &PixelLayout::Uint8,
            )?)
        })?;
        crop_array(py, c)
    }

    /// Head image `name` of `split`: the export's crop (the face box `bbox` = x1, y1,
    /// x2, y2 grown by `margin`, [`fsanet::crop`]) when `margin` is given, the whole
    /// image otherwise; resized to `size × size` as the export resizes when `size` is
    /// given; mirrored left to right when `flip`. `H × W × 3` uint8, decoded with the
    /// GIL released. The labels come from the caller (a Dataset holds them), so a
    /// worker process reads only the image.
    #[pyo3(signature = (split, name, bbox=None, margin=None, size=None, flip=false, mean=None, std=None))]
    #[allow(clippy::too_many_arguments)]
    fn crop(
        &self,
        py: Python<'_>,
        split: &str,
        name: &str,
        bbox: Option<[f64; 4]>,
        margin: Option<f64>,
        size: Option<u32>,
        flip: bool,
        mean: Option<[f32; 3]>,
        std: Option<[f32; 3]>,
    ) -> PyResult<Py<PyAny>> {
        let c = detached(py, || {
            Ok(crop_image(
                &self.release,
                split_of(split)?,
                &item_of(name, bbox, flip),
                &CropSpec { margin, size },
                &layout_of(mean, std)?,
            )?)
        })?;
        crop_array(py, c)
    }

    /// Several images at once ([`PyRelease::crop`] each), decoded in parallel on the
    /// library's thread pool with the GIL released, within the release's decode
    /// budget (`crop_batch`); Ctrl-C stops it. A list of arrays.
    #[pyo3(signature = (split, names, bboxes, margin=None, size=None, flips=None, mean=None, std=None))]
    #[allow(clippy::too_many_arguments)]
    fn crops(
        &self,
        py: Python<'_>,
        split: &str,
        names: Vec<String>,
        bboxes: Vec<Option<[f64; 4]>>,
        margin: Option<f64>,
        size: Option<u32>,
        flips: Option<Vec<bool>>,
        mean: Option<[f32; 3]>,
        std: Option<[f32; 3]>,
    ) -> PyResult<Vec<Py<PyAny>>> {
        let all = interruptible(py, |stop| {
            let split = split_of(split)?;
            if bboxes.len() != names.len() || flips.as_ref().is_some_and(|f| f.len() != names.len())
            {
                return Err(invalid("crops(): names, bboxes and flips differ in length"));
            }
            let items: Vec<CropItem> = names
                .iter()
                .enumerate()
                .map(|(i, n)| item_of(n, bboxes[i], flips.as_ref().is_some_and(|f| f[i])))
                .collect();
            Ok(crop_batch(
                &self.release,
                split,
                &items,
                &CropSpec { margin, size },
                &layout_of(mean, std)?,
                stop,
            )?)
        })?;
        all.into_iter().map(|c| crop_array(py, c)).collect()
    }

    /// The number of head images in `split`.
    fn count(&self, split: &str) -> PyResult<usize> {
        Python::attach(|py| guard(py, || Ok(self.release.files(split_of(split)?).images.len())))
    }
}

/// Opens a release (folder, parent folder or zip) with the options of
/// `bengal_hp.open` as JSON.
#[pyfunction]
#[pyo3(signature = (path, options="{}"))]
fn open(py: Python<'_>, path: &str, options: &str) -> PyResult<PyRelease> {
    interruptible(py, |stop| {
        let release = Release::open_with(
            path,
            OpenOptions {
                stop: stop.clone(),
                ..open_options(options)?
            },
        )?;
        Ok(PyRelease {
            release,
            records: OnceLock::new(),
        })
    })
}

/// The rotation matrix of (pitch, yaw, roll) degrees, the library's
/// `EulerAngles::to_matrix` (R = Rz(roll) · Ry(yaw) · Rx(pitch)), row-major.
#[pyfunction]
fn euler_to_matrix(pitch: f64, yaw: f64, roll: f64) -> [[f64; 3]; 3] {
    let m = bengal_hp::EulerAngles::new(pitch, yaw, roll).to_matrix();
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// The options of `bengal_hp.evaluate`, the names of `EvalOptions`' fields (the CLI's
/// eval flags in snake case), plus `split`.
pub const EVAL_KEYS: &[&str] = &[
    "split",
    "radians",
    "degrees",
    "negate",
    "pred_columns",
    "input",
    "allow_missing",
    "wrap",
    "vectors",
    "max_abs_angle",
    "bootstrap",
    "seed",
    "cluster",
    "thresholds",
    "frame",
    "convention",
    "convention_checked",
    "layout",
    "quat_order",
    "triple",
    "max_entry_bytes",
    "max_csv_field",
    "max_csv_rows",
];

/// The bounds the predictions and labels files are read under, given to
/// `evaluate`: each `None` keeps the release's (or, for a labels table, the
/// default).
#[derive(Default)]
struct ReadBounds {
    entry_bytes: Option<u64>,
    csv_field: Option<usize>,
    csv_rows: Option<usize>,
}

impl ReadBounds {
    fn over(&self, base: &Limits) -> Limits {
        Limits {
            max_entry_bytes: self.entry_bytes.unwrap_or(base.max_entry_bytes),
            max_csv_field_bytes: self.csv_field.unwrap_or(base.max_csv_field_bytes),
            max_csv_rows: self.csv_rows.unwrap_or(base.max_csv_rows),
            ..*base
        }
    }
}

fn eval_options(json: &str) -> Res<(EvalOptions, SplitSel, ReadBounds)> {
    let m = options_map(json)?;
    let mut o = EvalOptions::default();
    let mut split = SplitSel::Test;
    let mut bounds = ReadBounds::default();
    for (k, v) in &m {
        if v.is_null() {
            continue;
        }
        let bool_of = |v: &Value| {
            v.as_bool()
                .ok_or_else(|| invalid(format!("{k}: expected True or False, got {v}")))
        };
        match k.as_str() {
            "split" => split = parse_enum(k, v)?,
            "radians" => o.radians = bool_of(v)?,
            "degrees" => o.degrees = bool_of(v)?,
            "negate" => {
                let mut axes = Vec::new();
                for a in parse_axes(k, v)? {
                    if !axes.contains(&a) {
                        axes.push(a);
                    }
                }
                o.negate = axes;
            }
            "pred_columns" => {
                let mut cols = Vec::new();
                for (f, n) in parse_pairs(k, v)? {
                    let f = f.trim().to_ascii_lowercase();
                    if !["image", "yaw", "pitch", "roll"].contains(&f.as_str()) {
                        return Err(invalid(format!(
                            "pred_columns {f:?}: the field is one of image, yaw, pitch, roll"
                        )));
                    }
                    cols.push((f, n));
                }
                o.pred_columns = cols;
            }
            "input" => o.input = parse_enum(k, v)?,
            "allow_missing" => o.allow_missing = bool_of(v)?,
            "wrap" => {
                // 360 may come as a number.
                let s = match v {
                    Value::Number(n) => Value::String(n.to_string()),
                    v => v.clone(),
                };
                o.wrap = parse_enum(k, &s)?
            }
            "vectors" => o.vectors = parse_enum(k, v)?,
            "max_abs_angle" => o.max_abs_angle = Some(parse_f64(k, v)?),
            "bootstrap" => o.bootstrap = parse_u64(k, v)? as usize,
            "seed" => o.seed = parse_u64(k, v)?,
            "cluster" => o.cluster = parse_enum(k, v)?,
            "frame" => o.frame = Some(parse_enum(k, v)?),
            "convention" => {
                o.convention = Some(match v {
                    // A file, as `eval --convention FILE` reads it.
                    Value::String(path) => eval::Convention::read(Path::new(path))?,
                    // The convention's fields, as the file would hold them.
                    Value::Object(_) => {
                        let mut c: eval::Convention = serde_json::from_value(v.clone())
                            .map_err(|e| invalid(format!("convention: {e}")))?;
                        if c.name.is_empty() {
                            c.name = "convention".into();
                        }
                        c.checked()
                            .map_err(|e| invalid(format!("convention: {e}")))?
                    }
                    v => {
                        return Err(invalid(format!(
                            "convention: a file path or a dict of the convention's fields, got {v}"
                        )))
                    }
                })
            }
            "convention_checked" => o.convention_checked = bool_of(v)?,
            "layout" => o.layout = Some(parse_enum(k, v)?),
            "quat_order" => o.quaternion_order = Some(parse_enum(k, v)?),
            "triple" => o.triple = parse_enum(k, v)?,
            "thresholds" => {
                o.thresholds = match v {
                    Value::Array(a) => a.iter().map(|x| parse_f64(k, x)).collect::<Res<_>>()?,
                    Value::String(s) => s
                        .split(',')
                        .map(|x| {
                            x.trim()
                                .parse::<f64>()
                                .map_err(|_| invalid(format!("thresholds: {x:?} is not a number")))
                        })
                        .collect::<Res<_>>()?,
                    v => vec![parse_f64(k, v)?],
                }
            }
            "max_entry_bytes" => bounds.entry_bytes = Some(parse_u64(k, v)?),
            "max_csv_field" => bounds.csv_field = Some(parse_u64(k, v)? as usize),
            "max_csv_rows" => bounds.csv_rows = Some(parse_u64(k, v)? as usize),
            other => {
                return Err(invalid(format!(
                    "evaluate(): unknown option {other:?}; the options are {}",
                    EVAL_KEYS.join(", ")
                )))
            }
        }
    }
    Ok((o, split, bounds))
}

/// Predictions given to [`evaluate`]: read from `path`, or parsed from `data` (CSV
/// bytes the Python side wrote from a DataFrame or arrays) named `shown` in errors.
type ModelArg = (String, Option<String>, Option<Vec<u8>>, String);

fn predictions_of(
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
fn evaluate(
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
fn default_model_names(paths: Vec<String>) -> Vec<String> {
    let p: Vec<&Path> = paths.iter().map(Path::new).collect();
    eval::default_model_names(&p)
}

/// The Rust library of bengal-hp under the `bengal_hp` package: a release opened
/// read-only (`open`, `Release`), its labels and images as NumPy arrays, crops in
/// Rust with the GIL released, and `evaluate`. Not a public API: use the package's
/// names (`bengal_hp.open`, `HeadPoseDataset`, `evaluate`), which document it.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // NumPy's C API is looked up now, once: looked up on a first array, it could
    // meet a pending Ctrl-C and fail there.
    numpy::PyArray1::<u8>::zeros(m.py(), 0, false);
    m.add_class::<PyRelease>()?;
    m.add_function(wrap_pyfunction!(open, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(euler_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(default_model_names, m)?)?;
    m.add("OPEN_KEYS", OPEN_KEYS.to_vec())?;
    m.add("EVAL_KEYS", EVAL_KEYS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
