//! How the library's advice ([`Hint`]) reads in Python: the keyword argument that does
//! it (`angle_unit="rad"`, `max_entry_bytes=...`), as `src/cli/hint.rs` spells the same
//! hints as the CLI's flags. [`key`] is the name an exception's `hint` carries.

use bengal_hp::error::hint::{Hint, Limit};
use bengal_hp::release::schema::KeyRole;

/// The keyword argument of a resource bound.
pub fn limit_key(l: Limit) -> &'static str {
    match l {
        Limit::EntryBytes => "max_entry_bytes",
        Limit::Entries => "max_entries",
        Limit::ZipRatio => "max_zip_ratio",
        Limit::InnerZipBytes => "max_inner_zip_bytes",
        Limit::ImagePixels => "max_image_pixels",
        Limit::CsvField => "max_csv_field",
        Limit::CsvRows => "max_csv_rows",
        Limit::DecodeBytes => "max_decode_bytes",
        Limit::InflateBytes => "max_inflate_bytes",
    }
}

fn role_key(role: KeyRole) -> &'static str {
    match role {
        KeyRole::Landmarks => "landmarks_key",
        KeyRole::Mesh => "mesh_key",
        KeyRole::BBox => "bbox_key",
        KeyRole::Pitch => "pitch_key",
        KeyRole::Yaw => "yaw_key",
        KeyRole::Roll => "roll_key",
        KeyRole::AngleVector => "angles_key",
        KeyRole::Unknown | KeyRole::Unreadable => "schema",
    }
}

/// A value as the library serialises it (`"rad"`, `"xywh"`, `"mesh"`), else its
/// `Debug` form in lower case.
fn value<T: serde::Serialize + std::fmt::Debug>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => format!("{v:?}").to_ascii_lowercase(),
    }
}

/// `CamelCase` as `snake_case`.
fn snake(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

/// The name of the setting a hint names: the keyword argument of `bengal_hp.open`,
/// `evaluate` or a method (`"angle_unit"`, `"max_entry_bytes"`, `"landmarks_key"`);
/// for a hint with no Python setting, its variant's name in snake case.
pub fn key(h: &Hint) -> String {
    match h {
        Hint::RaiseLimit(l) => limit_key(*l).into(),
        Hint::NameKey(role) => role_key(*role).into(),
        Hint::SchemaFile => "schema".into(),
        Hint::AngleKeys { .. } => "pitch_key".into(),
        Hint::NameColumn { .. } => "columns".into(),
        Hint::PredColumn(_) => "pred_columns".into(),
        Hint::PredInput(_) => "input".into(),
        Hint::PredUnit(bengal_hp::release::schema::AngleUnit::Rad) => "radians".into(),
        Hint::PredUnit(bengal_hp::release::schema::AngleUnit::Deg) => "degrees".into(),
        Hint::ExportTo(_) => "to".into(),
        Hint::PredFrame(_) => "frame".into(),
        Hint::PredLayout(_) => "layout".into(),
        Hint::PredQuatOrder(_) => "quat_order".into(),
        Hint::NearestTriple => "triple".into(),
        Hint::ConventionFile => "convention".into(),
        other => {
            let debug = format!("{other:?}");
            let name = debug
                .split(|c: char| !c.is_ascii_alphanumeric())
                .next()
                .unwrap_or_default();
            snake(name)
        }
    }
}

/// The keyword argument (with its value) that does what `h` says, e.g.
/// `angle_unit="rad"`, `max_entry_bytes=...`, `columns={"uploader": "Uploader"}`.
pub fn python(h: &Hint) -> String {
    match h {
        Hint::RaiseLimit(l) => format!("{}=...", limit_key(*l)),
        Hint::NameKey(KeyRole::Unknown | KeyRole::Unreadable) | Hint::SchemaFile => {
            "schema=\"FILE.json\"".into()
        }
        Hint::NameKey(role) => format!("{}=\"KEY\"", role_key(*role)),
        Hint::AngleKeys { pitch, yaw, roll } => {
            format!("pitch_key={pitch:?}, yaw_key={yaw:?}, roll_key={roll:?}")
        }
        Hint::AngleOrder(order) => format!(
            "angle_order=\"{}\"",
            order.iter().map(|a| a.name()).collect::<Vec<_>>().join(",")
        ),
        Hint::AngleUnit(u) => format!("angle_unit=\"{}\"", value(u)),
        Hint::LandmarkUnits(u) => format!("landmark_units=\"{}\"", value(u)),
        Hint::BBoxFormat(f) => format!("bbox_format=\"{}\"", value(f)),
        Hint::NameColumn { field, candidates } if candidates.is_empty() => {
            format!("columns={{\"{}\": \"NAME\"}}", field.name())
        }
        Hint::NameColumn { field, candidates } => candidates
            .iter()
            .map(|c| format!("columns={{\"{}\": {c:?}}}", field.name()))
            .collect::<Vec<_>>()
            .join(" or "),
        Hint::PredColumn(axis) => format!(
            "pred_columns={{\"{}\": \"NAME\"}}",
            axis.map_or("image", |a| a.name())
        ),
        Hint::PredInput(forms) if forms.is_empty() => "input=...".into(),
        Hint::PredInput(forms) => forms
            .iter()
            .map(|f| format!("input=\"{}\"", f.name()))
            .collect::<Vec<_>>()
            .join(" or "),
        Hint::PredUnit(bengal_hp::release::schema::AngleUnit::Rad) => "radians=True".into(),
        Hint::PredUnit(bengal_hp::release::schema::AngleUnit::Deg) => "degrees=True".into(),
        Hint::AllowMissing => "allow_missing=True".into(),
        Hint::Negate => "negate=[...]".into(),
        Hint::Split(splits) if splits.is_empty() => "split=...".into(),
        Hint::Split(splits) => splits
            .iter()
            .map(|s| format!("split=\"{}\"", s.name()))
            .collect::<Vec<_>>()
            .join(" or "),
        Hint::Points(p) => format!("points=\"{}\"", value(p)),
        Hint::Deep => "deep=True".into(),
        Hint::Manifest => "verify(manifest=\"FILE\")".into(),
        Hint::PredFrame(f) => format!("frame=\"{}\"", value(f)),
        Hint::PredLayout(l) => format!("layout=\"{}\"", value(l)),
        Hint::PredQuatOrder(q) => format!("quat_order=\"{}\"", value(q)),
        Hint::NearestTriple => "triple=\"nearest\"".into(),
        Hint::ConventionFile => "convention=\"FILE.toml\"".into(),
        Hint::ConventionChecked => "convention_checked=True".into(),
        other => format!("{}=...", key(other)),
    }
}
