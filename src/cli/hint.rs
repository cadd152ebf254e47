//! The flags of every [`Hint`]: the one place the library's advice meets flag names.
//! [`install`] makes it the library's speller (see `bengal_hp::hint`), so every
//! message the library words with a hint names the flag that does it.

use bengal_hp::hint::{Hint, Limit};
use bengal_hp::metadata::Field;
use bengal_hp::render::Format;
use bengal_hp::schema::{AngleUnit, KeyRole};
use clap::ValueEnum;

/// Installs [`flag_text`] as the library's speller (once per process).
pub fn install() {
    bengal_hp::hint::set_speller(flag_text);
}

/// The flag (with its value) that does what `hint` says, e.g. `--max-entry-bytes`,
/// `--angle-unit rad`, `--column uploader=Uploader or --column uploader=uploader`.
pub fn flag_text(hint: &Hint) -> String {
    match hint {
        Hint::Force => "--force".into(),
        Hint::RaiseLimit(l) => limit_flag(*l).into(),
        Hint::NameKey(role) => key_flag(*role).into(),
        Hint::SchemaFile => "--schema".into(),
        Hint::AngleKeys { pitch, yaw, roll } => {
            format!("--pitch-key {pitch} --yaw-key {yaw} --roll-key {roll}")
        }
        Hint::AngleOrder(order) => format!(
            "--angle-order {}",
            order.iter().map(|a| a.name()).collect::<Vec<_>>().join(",")
        ),
        Hint::AngleUnit(u) => format!("--angle-unit {}", value(u)),
        Hint::LandmarkUnits(u) => format!("--landmark-units {}", value(u)),
        Hint::BBoxFormat(f) => format!("--bbox-format {}", value(f)),
        Hint::NameColumn { field, candidates } if candidates.is_empty() => {
            format!("--column {}=NAME", field.name())
        }
        Hint::NameColumn { field, candidates } => candidates
            .iter()
            .map(|c| column_flag(*field, c))
            .collect::<Vec<_>>()
            .join(" or "),
        Hint::PredColumn(axis) => {
            format!("--pred-column {}=NAME", axis.map_or("image", |a| a.name()))
        }
        Hint::PredInput(forms) if forms.is_empty() => "--input".into(),
        Hint::PredInput(forms) => forms
            .iter()
            .map(|f| format!("--input {}", value(f)))
            .collect::<Vec<_>>()
            .join(" or "),
        Hint::PredUnit(AngleUnit::Rad) => "--radians".into(),
        Hint::PredUnit(AngleUnit::Deg) => "--degrees".into(),
        Hint::AllowMissing => "--allow-missing".into(),
        Hint::Negate => "--negate".into(),
        Hint::Split(splits) if splits.is_empty() => "--split".into(),
        Hint::Split(splits) => splits
            .iter()
            .map(|s| format!("--split {}", value(s)))
            .collect::<Vec<_>>()
            .join(" or "),
        Hint::Points(p) => format!("--points {}", value(p)),
        Hint::Dpi => "--dpi".into(),
        Hint::Upscale => "--upscale".into(),
        Hint::Grid => "--grid".into(),
        Hint::Deep => "--deep".into(),
        Hint::Manifest => "verify --manifest FILE".into(),
        Hint::Format(f) => format!("--format {}", value(&super::FormatArg::from(*f))),
        Hint::ChangesFile => "--out FILE".into(),
        Hint::ExportTo(targets) => format!(
            "--to {}",
            targets
                .iter()
                .map(|t| t.name())
                .collect::<Vec<_>>()
                .join(" or ")
        ),
    }
}

/// The name clap gives a value of an enum flag.
fn value(v: &impl ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

fn limit_flag(l: Limit) -> &'static str {
    match l {
        Limit::EntryBytes => "--max-entry-bytes",
        Limit::Entries => "--max-entries",
        Limit::ZipRatio => "--max-zip-ratio",
        Limit::InnerZipBytes => "--max-inner-zip-bytes",
        Limit::ImagePixels => "--max-image-pixels",
        Limit::CsvField => "--max-csv-field",
        Limit::CsvRows => "--max-csv-rows",
        Limit::DecodeBytes => "--max-decode-bytes",
    }
}

fn key_flag(role: KeyRole) -> &'static str {
    match role {
        KeyRole::Landmarks => "--landmarks-key",
        KeyRole::Mesh => "--mesh-key",
        KeyRole::BBox => "--bbox-key",
        KeyRole::Pitch => "--pitch-key",
        KeyRole::Yaw => "--yaw-key",
        KeyRole::Roll => "--roll-key",
        KeyRole::AngleVector => "--angles-key",
        KeyRole::Unknown | KeyRole::Unreadable => "--schema",
    }
}

/// `--column FIELD=VALUE`, quoted for a shell when the value needs it.
fn column_flag(f: Field, value: &str) -> String {
    let arg = format!("{}={value}", f.name());
    if arg
        .chars()
        .all(|c| c.is_alphanumeric() || "_-.=#".contains(c))
    {
        format!("--column {arg}")
    } else {
        format!("--column '{}'", arg.replace('\'', r"'\''"))
    }
}

impl From<Format> for super::FormatArg {
    fn from(f: Format) -> Self {
        match f {
            Format::Table => super::FormatArg::Table,
            Format::Json => super::FormatArg::Json,
            Format::Csv => super::FormatArg::Csv,
            Format::Markdown => super::FormatArg::Markdown,
        }
    }
}
