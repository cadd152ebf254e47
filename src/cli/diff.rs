//! `bengal-hp diff`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use bengal_hp::commands::diff::{changes_csv, diff, DiffOptions};
use clap::Args;

use super::{emit, OutputArgs, ReleaseArgs};

/// What changed between two copies of the release.
///
/// Heads added, removed and moved between splits; source rows added, removed,
/// moved, and changed field by field (uploader, licence, artist, dates). For heads
/// in both: whether the image bytes are identical, and how the annotation moved:
/// the largest landmark move in pixels, the largest box-coordinate change, and the
/// change of each stored angle. It compares what the tool reads, not bytes of .npz
/// files, so OLD and NEW may differ in folder/zip form and in npz key names (each
/// side's schema is detected on its own; the reading flags apply to both).
///
/// Exit code 0 when the two read the same, 1 when they differ, 2 when a side
/// cannot be read.
///
/// Examples:
///   bengal-hp diff Bengal-HP_RU-v1.zip Bengal-HP_RU-v2.zip
///   bengal-hp diff old/ new.zip --out changes.csv --format json > diff.json
#[derive(Debug, Args)]
#[command(verbatim_doc_comment, after_help = concat!("Tables (--table NAME; csv writes the first; --table all -o DIR writes each): ", "summary, angles, names, source_fields, changes"))]
pub struct DiffArgs {
    /// The older copy: a root folder, the folder holding it, or a .zip.
    pub old: PathBuf,
    /// The newer copy.
    pub new: PathBuf,
    /// Write one CSV row per changed head to FILE (atomically); `-` is standard output
    /// (the report then goes only to a file -o names).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Count differences up to this much (pixels or degrees) as equal.
    #[arg(long, value_name = "X", default_value_t = 0.0)]
    pub tolerance: f64,
    #[command(flatten)]
    pub release: ReleaseArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

pub fn run(a: DiffArgs) -> Result<ExitCode> {
    if !(a.tolerance >= 0.0 && a.tolerance.is_finite()) {
        anyhow::bail!("--tolerance {}: expected a number ≥ 0", a.tolerance);
    }
    let old = a.release.open(&a.old).context("OLD")?;
    let new = a.release.open(&a.new).context("NEW")?;
    let outs = [
        a.out.as_deref().filter(|p| !super::is_stdout(p)),
        a.output.file(),
    ];
    super::refuse_outputs_in(&old, &a.old, &outs)?;
    super::refuse_outputs_in(&new, &a.new, &outs)?;
    let report = diff(
        &old,
        &new,
        &DiffOptions {
            tolerance: a.tolerance,
        },
    )?;
    let mut to_stdout = false;
    if let Some(path) = &a.out {
        to_stdout = super::write_output_or_stdout(path, &changes_csv(&report), a.output.force)?;
        if !a.output.quiet && !to_stdout {
            eprintln!(
                "wrote {} ({} changed heads)",
                path.display(),
                report.changes.len()
            );
        }
    }
    let report = super::hint::spelled(report);
    // `--out -` took standard output: the report goes only to a file -o names.
    if !to_stdout || a.output.file().is_some() {
        emit(&report, &a.output)?;
    }
    Ok(if report.same {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
