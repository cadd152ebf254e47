//! `bengal-hp inspect`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::commands::inspect::{inspect_npz_file, inspect_release};
use clap::Args;

use super::{emit, OutputArgs, ReleaseArgs};

/// Show what an annotation file or a release holds, and what the detector makes of it.
///
/// Lists every npz key with its dtype and shape and what the detector makes of each,
/// the key sets seen across the release with their counts, the schema detected and
/// the CSV column found for each field.
///
/// Use it first on a new copy of the release; if detection picks the wrong key,
/// name the right one with --landmarks-key, --bbox-key, --angles-key … or --schema.
///
/// Examples:
///   bengal-hp inspect Bengal-HP_RU.zip
///   bengal-hp inspect train/npz_train/some_head_0.npz --format json
#[derive(Debug, Args)]
#[command(verbatim_doc_comment, after_help = concat!("Tables (--table NAME; csv writes the first; --table all -o DIR writes each): ", "keys, schema, columns, unreadable"))]
pub struct InspectArgs {
    /// A release (folder or .zip) or one .npz file.
    pub path: PathBuf,
    #[command(flatten)]
    pub release: ReleaseArgs,
    #[command(flatten)]
    pub out: OutputArgs,
}

pub fn run(a: InspectArgs) -> Result<ExitCode> {
    let is_npz = a
        .path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
        && a.path.is_file();
    if is_npz {
        if let Some(out) = a.out.file() {
            bengal_hp::output::refuse_inside(&a.path, out)?;
        }
    }
    let report = if is_npz {
        let opts = a.release.open_options()?;
        inspect_npz_file(&a.path, &opts.schema, opts.limits.max_entry_bytes)?
    } else {
        let release = a.release.open(&a.path)?;
        super::refuse_outputs_in(&release, &a.path, &[a.out.file()])?;
        inspect_release(&release)?
    };
    let report = super::hint::spelled(report);
    emit(&report, &a.out)?;
    Ok(if report.is_clean() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
