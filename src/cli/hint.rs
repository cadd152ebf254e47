//! The flags of every [`Hint`]: the one place the library's advice meets flag names.
//! The CLI spells the library's advice with [`flag_text`] when it prints: an error
//! through `bengal_hp::Error::spelled` (see `super::error_text`), a report through
//! [`spelled`] before it is emitted (see `bengal_hp::error::hint`).

use bengal_hp::error::hint::{Hint, Limit};
use bengal_hp::release::metadata::Field;
use bengal_hp::release::schema::{AngleUnit, KeyRole};
use bengal_hp::render::Format;
use clap::ValueEnum;

/// `report` with its advice spelled in the CLI's flags (its messages, notes and
/// findings' `fix`), ready to print or serialise.
pub fn spelled<T: bengal_hp::error::hint::Spell>(mut report: T) -> T {
    report.spell(flag_text);
    report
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
        Hint::PredFrame(f) => format!("--frame {}", value(f)),
        Hint::PredLayout(l) => format!("--layout {}", value(l)),
        Hint::PredQuatOrder(o) => format!("--quat-order {}", value(o)),
        Hint::NearestTriple => "--triple nearest".into(),
        Hint::LabelsUnit(u) => format!("--labels-unit {}", value(u)),
        Hint::AllowMissing => "--allow-missing".into(),
        Hint::Negate => "--negate".into(),
        Hint::ConventionFile => "--convention FILE.toml".into(),
        Hint::ConventionChecked => "--convention-checked".into(),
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
        Hint::KeepAllAngles => "--max-abs-angle none".into(),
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
        Limit::InflateBytes => "--max-inflate-bytes",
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

#[cfg(test)]
mod tests {
    //! The CLI text of the library's advice: each library test that checks a hint has
    //! its flags checked here (or in tests/it, through the binary).

    use bengal_hp::commands::eval::predictions::{parse_predictions, read_predictions_limited};
    use bengal_hp::commands::eval::EvalOptions;
    use bengal_hp::error::hint::{Hint, Limit};
    use bengal_hp::release::limits::Limits;
    use bengal_hp::release::metadata::{parse_metadata, ColumnOverrides, Field};
    use bengal_hp::release::schema::{AngleUnit, BBoxFormat, KeyRole};
    use bengal_hp::vocab::pose::Axis;
    use bengal_hp::Split;

    use super::flag_text;

    fn names(c: &[&str]) -> Vec<String> {
        c.iter().map(|c| c.to_string()).collect()
    }

    #[test]
    fn hints_are_spelled_as_flags() {
        let cases = [
            (Hint::Force, "--force"),
            (Hint::RaiseLimit(Limit::EntryBytes), "--max-entry-bytes"),
            (Hint::RaiseLimit(Limit::CsvRows), "--max-csv-rows"),
            (Hint::NameKey(KeyRole::AngleVector), "--angles-key"),
            (Hint::NameKey(KeyRole::BBox), "--bbox-key"),
            (Hint::AngleUnit(AngleUnit::Rad), "--angle-unit rad"),
            (Hint::BBoxFormat(BBoxFormat::Xywh), "--bbox-format xywh"),
            (
                Hint::AngleOrder([Axis::Yaw, Axis::Pitch, Axis::Roll]),
                "--angle-order yaw,pitch,roll",
            ),
            (
                Hint::AngleKeys {
                    pitch: "yaw".into(),
                    yaw: "pitch".into(),
                    roll: "roll".into(),
                },
                "--pitch-key yaw --yaw-key pitch --roll-key roll",
            ),
            (
                Hint::NameColumn {
                    field: Field::File,
                    candidates: Vec::new(),
                },
                "--column file=NAME",
            ),
            (
                Hint::NameColumn {
                    field: Field::File,
                    candidates: names(&["file name", "file_name"]),
                },
                "--column 'file=file name' or --column file=file_name",
            ),
            (
                Hint::NameColumn {
                    field: Field::Uploader,
                    candidates: names(&["#2", "#3"]),
                },
                "--column uploader=#2 or --column uploader=#3",
            ),
            (Hint::PredColumn(None), "--pred-column image=NAME"),
            (Hint::PredColumn(Some(Axis::Yaw)), "--pred-column yaw=NAME"),
            (Hint::PredUnit(AngleUnit::Rad), "--radians"),
            (
                Hint::Split(Split::ALL.to_vec()),
                "--split train or --split test",
            ),
            (
                Hint::Format(bengal_hp::render::Format::Json),
                "--format json",
            ),
            (Hint::Manifest, "verify --manifest FILE"),
        ];
        for (hint, flags) in cases {
            assert_eq!(flag_text(&hint), flags, "{hint:?}");
        }
    }

    #[test]
    fn library_messages_name_the_flag_when_the_cli_spells_them() {
        // A bound (tests/it/hostile_sweep.rs checks the hint of the same error).
        let limits = Limits {
            max_image_pixels: 120 * 90 - 1,
            ..Limits::default()
        };
        let e = limits.check_image_pixels("a.jpg", 120, 90).unwrap_err();
        assert_eq!(
            e.spelled(flag_text),
            "a.jpg: declares 120×90 = 10800 pixels, more than the limit of 10799 \
             (raise it with --max-image-pixels)"
        );
        // Two columns for one field (metadata.rs checks the hints).
        let parse = |text: &str| {
            parse_metadata(
                "t.csv",
                text.as_bytes(),
                Split::Train,
                &ColumnOverrides::default(),
                1 << 20,
            )
            .unwrap_err()
            .spelled(flag_text)
        };
        assert_eq!(
            parse("filename,Uploader,x,uploader\na.jpg,u,1,v\n"),
            "t.csv:1: columns 2 \"Uploader\" and 4 \"uploader\" are the same name after normalisation, \
             so either could be the uploader field; name the one to use: --column uploader=Uploader \
             or --column uploader=uploader"
        );
        let e = parse("file name,user,file_name\na.jpg,u,b.jpg\n");
        assert!(
            e.ends_with("--column 'file=file name' or --column file=file_name"),
            "{e}"
        );
        assert!(
            parse("filename,user,user\na.jpg,u,v\n")
                .ends_with("--column uploader=#2 or --column uploader=#3"),
            "{e}"
        );
        // Predictions (eval/predictions.rs checks the hints).
        let e = parse_predictions(
            b"image,yaw_pred,pred_yaw,pitch,roll\na,1,1,20,30\n",
            "p.csv",
            &EvalOptions::default(),
        )
        .unwrap_err()
        .spelled(flag_text);
        assert!(e.ends_with("; name one with --pred-column yaw=NAME"), "{e}");
        let rad = b"image,yaw,pitch,roll\na,0.5,-1.2,3.1\nb,0.1,0.2,0.3\n";
        let e = parse_predictions(rad, "r.csv", &EvalOptions::default())
            .unwrap_err()
            .spelled(flag_text);
        assert!(
            e.ends_with("radians? pass --radians, or --degrees to confirm they are degrees"),
            "{e}"
        );
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("big.csv");
        std::fs::write(&p, "image,yaw,pitch,roll\na.jpg,1,2,3\n").unwrap();
        let e = read_predictions_limited(&p, &EvalOptions::default(), 10)
            .unwrap_err()
            .spelled(flag_text);
        assert!(
            e.ends_with("more than the limit of 10 (raise it with --max-entry-bytes)"),
            "{e}"
        );
        // A figure resolution (render/plot.rs checks the hint).
        #[cfg(feature = "plot")]
        {
            let e = bengal_hp::figures::plot::FigureOptions::new(20)
                .unwrap_err()
                .spelled(flag_text);
            assert!(e.ends_with("is outside 50..=600 (--dpi)"), "{e}");
        }
    }
}
