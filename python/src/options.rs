//! Options passed as JSON from the Python side (`bengal_hp.open`'s and
//! `evaluate`'s keywords), parsed against the library's types.

use std::path::Path;
use std::str::FromStr;

use bengal_hp::commands::eval::{self, EvalOptions, SplitSel};
use bengal_hp::release::limits::Limits;
use bengal_hp::release::metadata::{ColumnOverrides, Field};
use bengal_hp::release::schema::SchemaOverrides;
use bengal_hp::release::OpenOptions;
use bengal_hp::vocab::progress::Cancel;
use bengal_hp::{Axis, Split};
use serde_json::{Map, Value};

use crate::errors::*;

pub(crate) fn parse_enum<T: FromStr>(name: &str, v: &Value) -> Res<T> {
    let s = v
        .as_str()
        .ok_or_else(|| invalid(format!("{name}: expected a string, got {v}")))?;
    s.parse::<T>()
        .map_err(|_| invalid(format!("{name}: unknown value {s:?}")))
}

pub(crate) fn parse_serde<T: serde::de::DeserializeOwned>(name: &str, v: &Value) -> Res<T> {
    serde_json::from_value(v.clone()).map_err(|e| invalid(format!("{name}: {e} (got {v})")))
}

pub(crate) fn parse_str(name: &str, v: &Value) -> Res<String> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| invalid(format!("{name}: expected a string, got {v}")))
}

pub(crate) fn parse_u64(name: &str, v: &Value) -> Res<u64> {
    v.as_u64()
        .ok_or_else(|| invalid(format!("{name}: expected a whole number >= 0, got {v}")))
}

pub(crate) fn parse_f64(name: &str, v: &Value) -> Res<f64> {
    v.as_f64()
        .ok_or_else(|| invalid(format!("{name}: expected a number, got {v}")))
}

pub(crate) fn parse_axis(name: &str, s: &str) -> Res<Axis> {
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
pub(crate) fn parse_axes(name: &str, v: &Value) -> Res<Vec<Axis>> {
    let parts: Vec<String> = match v {
        Value::String(s) => s.split(',').map(str::to_string).collect(),
        Value::Array(a) => a.iter().map(|x| parse_str(name, x)).collect::<Res<_>>()?,
        _ => return Err(invalid(format!("{name}: expected axis names, got {v}"))),
    };
    parts.iter().map(|p| parse_axis(name, p)).collect()
}

/// `{"field": "name"}` or `["field=name", ...]` as (field, name) pairs.
pub(crate) fn parse_pairs(name: &str, v: &Value) -> Res<Vec<(String, String)>> {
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

pub(crate) fn options_map(json: &str) -> Res<Map<String, Value>> {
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

pub(crate) fn open_options(json: &str) -> Res<OpenOptions> {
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
