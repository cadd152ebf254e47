//! The keyword arguments of `bengal_hp.open`, `Release.rederive` and `evaluate`,
//! passed as JSON from the Python side and deserialised (serde) into typed
//! structs whose fields are the keywords: a keyword is named once, in its struct;
//! `OPEN_KEYS` and `EVAL_KEYS` are read off the structs, and an unknown one is
//! refused by serde, naming the keywords. Enum values are read through the library
//! types' own `FromStr`, as the CLI's flags are.

use std::path::Path;
use std::str::FromStr;

use bengal_hp::commands::eval::{self, Cluster, EvalOptions, SplitSel};
use bengal_hp::release::limits::Limits;
use bengal_hp::release::metadata::{ColumnOverrides, Field};
use bengal_hp::release::schema::{AngleUnit, BBoxFormat, LandmarkUnits, SchemaOverrides};
use bengal_hp::release::OpenOptions;
use bengal_hp::vocab::progress::Cancel;
use bengal_hp::{Axis, Split};
use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer};
use serde_json::Value;

use crate::errors::*;

/// `json` (a mapping of keywords) as `T`, every error naming the keyword:
/// `max_entries: invalid type: string "a", expected usize`.
pub(crate) fn from_json<T: DeserializeOwned>(what: &str, json: &str) -> Res<T> {
    let value: Value =
        serde_json::from_str(json).map_err(|e| invalid(format!("{what}: options: {e}")))?;
    if !value.is_object() {
        return Err(invalid(format!(
            "{what}: options: expected a mapping, got {value}"
        )));
    }
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if path == "." {
            invalid(format!("{what}: {inner}"))
        } else {
            invalid(format!("{what}: {path}: {inner}"))
        }
    })
}

/// The keywords a struct of options takes, in their order.
pub(crate) fn keys_of<'de, T: Deserialize<'de>>() -> Vec<&'static str> {
    serde_aux::serde_introspection::serde_introspect::<T>().to_vec()
}

/// A value read by its type's `FromStr` (the CLI's spelling); `None` or null: unset.
fn named<'de, D: Deserializer<'de>, T: FromStr>(d: D) -> Result<Option<T>, D::Error> {
    match Option::<Value>::deserialize(d)? {
        None | Some(Value::Null) => Ok(None),
        // `wrap=360` may come as a number.
        Some(Value::Number(n)) => n
            .to_string()
            .parse()
            .map(Some)
            .map_err(|_| D::Error::custom(format!("unknown value {n}"))),
        Some(Value::String(s)) => s
            .parse()
            .map(Some)
            .map_err(|_| D::Error::custom(format!("unknown value {s:?}"))),
        Some(v) => Err(D::Error::custom(format!("expected a string, got {v}"))),
    }
}

/// Axes given as `"yaw,roll"` or `["yaw", "roll"]`.
fn axes<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Axis>>, D::Error> {
    let parts: Vec<String> = match Option::<Value>::deserialize(d)? {
        None | Some(Value::Null) => return Ok(None),
        Some(Value::String(s)) => s.split(',').map(str::to_string).collect(),
        Some(Value::Array(a)) => a
            .into_iter()
            .map(|x| match x {
                Value::String(s) => Ok(s),
                v => Err(D::Error::custom(format!("expected axis names, got {v}"))),
            })
            .collect::<Result<_, _>>()?,
        Some(v) => return Err(D::Error::custom(format!("expected axis names, got {v}"))),
    };
    parts
        .iter()
        .map(|p| p.parse::<Axis>().map_err(D::Error::custom))
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

/// Pitch, yaw and roll, once each, in the order given.
fn axis_order<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[Axis; 3]>, D::Error> {
    match axes(d)? {
        None => Ok(None),
        Some(a) => match a.as_slice() {
            [x, y, z] if x != y && y != z && x != z => Ok(Some([*x, *y, *z])),
            _ => Err(D::Error::custom(
                "needs pitch, yaw and roll once each, e.g. \"yaw,pitch,roll\"",
            )),
        },
    }
}

/// `{"field": "name"}` or `["field=name", ...]` as (field, name) pairs.
fn pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<(String, String)>>, D::Error> {
    let text = |v: Value| match v {
        Value::String(s) => Ok(s),
        v => Err(D::Error::custom(format!("expected a string, got {v}"))),
    };
    match Option::<Value>::deserialize(d)? {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Object(m)) => m
            .into_iter()
            .map(|(k, v)| Ok((k, text(v)?)))
            .collect::<Result<_, _>>()
            .map(Some),
        Some(Value::Array(a)) => a
            .into_iter()
            .map(|x| {
                let s = text(x)?;
                s.split_once('=')
                    .map(|(f, n)| (f.to_string(), n.to_string()))
                    .ok_or_else(|| D::Error::custom(format!("{s:?}: expected FIELD=NAME")))
            })
            .collect::<Result<_, _>>()
            .map(Some),
        Some(v) => Err(D::Error::custom(format!(
            "expected {{field: name}}, got {v}"
        ))),
    }
}

/// Numbers given as a list, `"1,2.5"` or one number.
fn numbers<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
    let number = |v: &Value| {
        v.as_f64()
            .ok_or_else(|| D::Error::custom(format!("expected a number, got {v}")))
    };
    match Option::<Value>::deserialize(d)? {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Array(a)) => a.iter().map(number).collect::<Result<_, _>>().map(Some),
        Some(Value::String(s)) => s
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .map_err(|_| D::Error::custom(format!("{x:?} is not a number")))
            })
            .collect::<Result<_, _>>()
            .map(Some),
        Some(v) => Ok(Some(vec![number(&v)?])),
    }
}

/// The keyword arguments of `bengal_hp.open`: the CLI's "Reading the release" flags
/// in snake case.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct OpenArgs {
    schema: Option<String>,
    landmarks_key: Option<String>,
    mesh_key: Option<String>,
    bbox_key: Option<String>,
    #[serde(default, deserialize_with = "named")]
    bbox_format: Option<BBoxFormat>,
    angles_key: Option<String>,
    #[serde(default, deserialize_with = "axis_order")]
    angle_order: Option<[Axis; 3]>,
    pitch_key: Option<String>,
    yaw_key: Option<String>,
    roll_key: Option<String>,
    #[serde(default, deserialize_with = "named")]
    angle_unit: Option<AngleUnit>,
    #[serde(default, deserialize_with = "named")]
    landmark_units: Option<LandmarkUnits>,
    #[serde(default, deserialize_with = "pairs")]
    columns: Option<Vec<(String, String)>>,
    max_entry_bytes: Option<u64>,
    max_image_pixels: Option<u64>,
    max_csv_field: Option<usize>,
    max_entries: Option<usize>,
    max_inner_zip_bytes: Option<u64>,
    max_zip_ratio: Option<u64>,
    max_csv_rows: Option<usize>,
    max_decode_bytes: Option<u64>,
    max_inflate_bytes: Option<u64>,
}

pub(crate) fn open_options(json: &str) -> Res<OpenOptions> {
    let a: OpenArgs = from_json("open()", json)?;
    let d = Limits::default();
    let limits = Limits {
        max_entry_bytes: a.max_entry_bytes.unwrap_or(d.max_entry_bytes),
        max_image_pixels: a.max_image_pixels.unwrap_or(d.max_image_pixels),
        max_csv_field_bytes: a.max_csv_field.unwrap_or(d.max_csv_field_bytes),
        max_entries: a.max_entries.unwrap_or(d.max_entries),
        max_inner_zip_bytes: a.max_inner_zip_bytes.unwrap_or(d.max_inner_zip_bytes),
        max_zip_ratio: a.max_zip_ratio.unwrap_or(d.max_zip_ratio),
        max_csv_rows: a.max_csv_rows.unwrap_or(d.max_csv_rows),
        max_decode_bytes: a.max_decode_bytes.unwrap_or(d.max_decode_bytes),
        max_inflate_bytes: a.max_inflate_bytes.unwrap_or(d.max_inflate_bytes),
    };
    let flags = SchemaOverrides {
        landmarks: a.landmarks_key,
        mesh: a.mesh_key,
        bbox: a.bbox_key,
        bbox_format: a.bbox_format,
        angles: a.angles_key,
        angle_order: a.angle_order,
        pitch: a.pitch_key,
        yaw: a.yaw_key,
        roll: a.roll_key,
        angle_unit: a.angle_unit,
        landmark_units: a.landmark_units,
    };
    let mut columns = Vec::new();
    for (f, n) in a.columns.unwrap_or_default() {
        let field: Field = f
            .parse()
            .map_err(|e: bengal_hp::release::metadata::UnknownField| invalid(e.to_string()))?;
        columns.push((field, n));
    }
    let file = match a.schema {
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
pub(crate) fn read_text(path: &Path, limit: u64, option: &str) -> Res<String> {
    let bytes = bengal_hp::release::source::read_file_limited(path, limit)?;
    String::from_utf8(bytes).map_err(|_| {
        invalid(format!(
            "{}: not UTF-8 text (the file given as {option}=)",
            path.display()
        ))
    })
}

pub(crate) fn split_of(name: &str) -> Res<Split> {
    name.parse::<Split>()
        .map_err(|_| invalid(format!("split {name:?}: expected \"train\" or \"test\"")))
}

/// The keyword arguments of `Release.rederive`: the CLI's rederive flags in snake case.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RederiveArgs {
    pub(crate) points: Option<bengal_hp::vocab::PointSet>,
    #[serde(default, deserialize_with = "named")]
    pub(crate) fix: Option<bengal_hp::pnp::Fix>,
    #[serde(default, deserialize_with = "named")]
    pub(crate) solver: Option<bengal_hp::pnp::Solver>,
    pub(crate) model: Option<String>,
    pub(crate) tolerance: Option<f64>,
    pub(crate) worst: Option<usize>,
    pub(crate) convention: Option<String>,
}

/// The keyword arguments of `bengal_hp.evaluate`: `EvalOptions`' fields (the CLI's
/// eval flags in snake case), `split`, and the bounds the files are read under.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct EvalArgs {
    #[serde(default, deserialize_with = "named")]
    split: Option<SplitSel>,
    radians: Option<bool>,
    degrees: Option<bool>,
    #[serde(default, deserialize_with = "axes")]
    negate: Option<Vec<Axis>>,
    #[serde(default, deserialize_with = "pairs")]
    pred_columns: Option<Vec<(String, String)>>,
    #[serde(default, deserialize_with = "named")]
    input: Option<eval::InputForm>,
    allow_missing: Option<bool>,
    #[serde(default, deserialize_with = "named")]
    wrap: Option<eval::Wrap>,
    #[serde(default, deserialize_with = "named")]
    vectors: Option<eval::Vectors>,
    max_abs_angle: Option<f64>,
    bootstrap: Option<usize>,
    seed: Option<u64>,
    #[serde(default, deserialize_with = "named")]
    cluster: Option<Cluster>,
    #[serde(default, deserialize_with = "numbers")]
    thresholds: Option<Vec<f64>>,
    #[serde(default, deserialize_with = "named")]
    frame: Option<eval::Frame>,
    /// A file path, or the convention's fields as the file would hold them.
    convention: Option<Value>,
    convention_checked: Option<bool>,
    #[serde(default, deserialize_with = "named")]
    layout: Option<eval::MatrixLayout>,
    #[serde(default, deserialize_with = "named")]
    quat_order: Option<eval::QuatOrder>,
    #[serde(default, deserialize_with = "named")]
    triple: Option<eval::Triple>,
    max_entry_bytes: Option<u64>,
    max_csv_field: Option<usize>,
    max_csv_rows: Option<usize>,
}

/// The bounds the predictions and labels files are read under, given to
/// `evaluate`: each `None` keeps the release's (or, for a labels table, the
/// default).
#[derive(Default)]
pub(crate) struct ReadBounds {
    entry_bytes: Option<u64>,
    csv_field: Option<usize>,
    csv_rows: Option<usize>,
}

impl ReadBounds {
    pub(crate) fn over(&self, base: &Limits) -> Limits {
        Limits {
            max_entry_bytes: self.entry_bytes.unwrap_or(base.max_entry_bytes),
            max_csv_field_bytes: self.csv_field.unwrap_or(base.max_csv_field_bytes),
            max_csv_rows: self.csv_rows.unwrap_or(base.max_csv_rows),
            ..*base
        }
    }
}

pub(crate) fn eval_options(json: &str) -> Res<(EvalOptions, SplitSel, ReadBounds)> {
    let a: EvalArgs = from_json("evaluate()", json)?;
    let d = EvalOptions::default();
    let mut negate = Vec::new();
    for axis in a.negate.unwrap_or_default() {
        if !negate.contains(&axis) {
            negate.push(axis);
        }
    }
    let mut pred_columns = Vec::new();
    for (f, n) in a.pred_columns.unwrap_or_default() {
        let Some(field) = eval::pred_field(&f) else {
            return Err(invalid(format!(
                "pred_columns {:?}: the field is one of {}",
                f.trim().to_ascii_lowercase(),
                eval::PRED_FIELDS.join(", ")
            )));
        };
        pred_columns.push((field, n));
    }
    let convention = match a.convention {
        None | Some(Value::Null) => None,
        // A file, as `eval --convention FILE` reads it.
        Some(Value::String(path)) => Some(eval::Convention::read(Path::new(&path))?),
        // The convention's fields, as the file would hold them.
        Some(v @ Value::Object(_)) => {
            let mut c: eval::Convention =
                serde_json::from_value(v).map_err(|e| invalid(format!("convention: {e}")))?;
            if c.name.is_empty() {
                c.name = "convention".into();
            }
            Some(
                c.checked()
                    .map_err(|e| invalid(format!("convention: {e}")))?,
            )
        }
        Some(v) => {
            return Err(invalid(format!(
                "convention: a file path or a dict of the convention's fields, got {v}"
            )))
        }
    };
    let o = EvalOptions {
        radians: a.radians.unwrap_or(d.radians),
        degrees: a.degrees.unwrap_or(d.degrees),
        negate,
        pred_columns,
        input: a.input.unwrap_or(d.input),
        allow_missing: a.allow_missing.unwrap_or(d.allow_missing),
        wrap: a.wrap.unwrap_or(d.wrap),
        vectors: a.vectors.unwrap_or(d.vectors),
        max_abs_angle: a.max_abs_angle.or(d.max_abs_angle),
        bootstrap: a.bootstrap.unwrap_or(d.bootstrap),
        seed: a.seed.unwrap_or(d.seed),
        cluster: a.cluster.unwrap_or(d.cluster),
        thresholds: a.thresholds.unwrap_or(d.thresholds),
        frame: a.frame.or(d.frame),
        layout: a.layout.or(d.layout),
        quaternion_order: a.quat_order.or(d.quaternion_order),
        triple: a.triple.unwrap_or(d.triple),
        convention: convention.or(d.convention),
        convention_checked: a.convention_checked.unwrap_or(d.convention_checked),
        ..d
    };
    let bounds = ReadBounds {
        entry_bytes: a.max_entry_bytes,
        csv_field: a.max_csv_field,
        csv_rows: a.max_csv_rows,
    };
    Ok((o, a.split.unwrap_or(SplitSel::Test), bounds))
}
