//! `bengal-hp apply`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::commands::verify::plausible::{checked, OnMisread};
use bengal_hp::commands::verify::Profile;
use bengal_hp::review::apply::apply;
use bengal_hp::review::Corrections;
use clap::Args;

use super::ReleaseArgs;

/// Write a corrected copy of the release from a corrections file (of `review`).
///
/// NEW is a folder with the release's layout and files: a corrected head's
/// annotation file has its angle members replaced (same keys, dtype, shape and
/// member order; every other member byte-identical), an excluded head's image and
/// annotation file are left out, and every other file is copied byte for byte
/// (the metadata CSVs whole). NEW is written beside itself and renamed into place,
/// so it appears whole or not at all. A correction whose image is not in the
/// release, or whose angles are missing or outside ±180°, refuses the whole run.
///
/// `diff PATH NEW` then names exactly the corrected and excluded heads. NEW has
/// fewer heads than the paper counts when heads were excluded: --expect-out writes
/// the figures it should verify with (those of --expect, the paper's by default,
/// less the excluded heads), for `verify NEW --expect FILE`.
///
/// Examples:
///   bengal-hp apply Bengal-HP_RU fixes.csv --out Bengal-HP_RU-fixed --expect-out fixed.json
///   bengal-hp verify Bengal-HP_RU-fixed --expect fixed.json
#[derive(Debug, Args)]
#[command(verbatim_doc_comment)]
pub struct ApplyArgs {
    /// The release: its folder or the .zip.
    pub path: PathBuf,
    /// The corrections file (CSV, as `review` writes it).
    pub corrections: PathBuf,
    /// The folder to write the corrected copy into.
    #[arg(long, value_name = "NEW")]
    pub out: PathBuf,
    /// The figures the release itself verifies with (a verify profile; default the paper's).
    #[arg(long, value_name = "FILE")]
    pub expect: Option<PathBuf>,
    /// Write the figures the corrected copy should verify with to FILE (JSON, for
    /// `verify NEW --expect FILE`).
    #[arg(long, value_name = "FILE")]
    pub expect_out: Option<PathBuf>,
    /// Replace NEW (and --expect-out FILE) if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub release: ReleaseArgs,
}

pub fn run(a: ApplyArgs) -> Result<ExitCode> {
    super::refuse_stdout_folder(&a.out, "apply")?;
    let limit = a.release.limits().max_entry_bytes;
    let expected = match &a.expect {
        Some(p) => {
            let text = super::read_flag_text("--expect", p, limit)?;
            Profile::from_json(&p.display().to_string(), &text)?
        }
        None => Profile::paper(),
    };
    if let Some(p) = &a.expect_out {
        if !a.force && super::exists_as_file(p) {
            anyhow::bail!(
                "{}: already exists; not overwritten (pass --force to overwrite)",
                p.display()
            );
        }
    }
    let release = a.release.open(&a.path)?;
    super::refuse_outputs_in(
        &release,
        &a.path,
        &[
            Some(a.out.as_path()),
            a.expect_out.as_deref().filter(|p| !super::is_stdout(p)),
        ],
    )?;
    let schema = release.detect_schema()?;
    let checked = checked(&release, &schema, OnMisread::Refuse, || {
        let corrections =
            Corrections::read_bounded(&a.corrections, release.options().limits.max_csv_rows)?;
        let interrupt = super::interrupt::Interrupt::arm();
        let bar = super::progress_bar(a.quiet, "copying");
        apply(
            &release,
            &schema,
            &corrections,
            &a.out,
            &expected,
            a.force,
            &bar,
            &interrupt.cancel(),
        )
    });
    super::print_findings(&checked.findings, a.quiet);
    let Some(summary) = checked.ran else {
        anyhow::bail!(
            "the stored labels look misread (above); fix the reading flags before correcting them"
        );
    };
    let summary = summary?;
    if let Some(p) = &a.expect_out {
        let json = serde_json::to_vec_pretty(&summary.profile)?;
        super::write_output_or_stdout(p, &json, a.force)?;
    }
    if !a.quiet {
        eprintln!(
            "wrote {}: {} corrected, {} excluded, {} kept as stored; {} / {} heads (train / test)",
            summary.out,
            summary.corrected.len(),
            summary.excluded.len(),
            summary.kept,
            summary.heads.train,
            summary.heads.test
        );
        match &a.expect_out {
            Some(p) => eprintln!(
                "verify it with: bengal-hp verify {} --expect {}",
                summary.out,
                p.display()
            ),
            None if !summary.excluded.is_empty() => eprintln!(
                "{} heads were excluded, so NEW no longer has the counts of {}; \
                 pass --expect-out FILE for the figures to verify it with",
                summary.excluded.len(),
                expected.name
            ),
            None => {}
        }
    }
    Ok(ExitCode::SUCCESS)
}
