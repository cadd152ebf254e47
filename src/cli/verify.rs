//! `bengal-hp verify`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::commands::verify::{self, Profile, VerifyOptions};
use clap::Args;

use super::{emit, progress_bar, FormatArg, OutputArgs, ReleaseArgs};

/// Check that a copy of the release is the one the paper describes.
///
/// Runs 17 checks, each ending pass, warn, fail or skip: layout, counts.head_images,
/// counts.source_images, counts.uploaders, pairing, uploaders.disjoint,
/// sources.disjoint, split.greedy (re-runs the paper's 80% greedy uploader split),
/// links.head_to_source, annotations.schema, annotations.finite, annotations.ranges,
/// annotations.plausible (angles in radians, landmarks normalised to [0, 1], boxes in
/// the other layout, angles in another axis order: each with the flag that fixes it),
/// images.decode, images.duplicates, metadata.licenses, files.manifest (with
/// --manifest FILE: every file's size and digest against a manifest written by
/// `bengal-hp manifest`, or a sha256sum / md5sum file; skipped without one).
///
/// Expected figures come from the built-in profile "paper" (10,494 / 2,400 heads,
/// 2,876 / 715 sources, 21 / 275 uploaders) or from --expect FILE:
///   {"name": "mine", "head_images": {"train": 10494, "test": 2400},
///    "source_images": {"train": 2876, "test": 715},
///    "uploaders": {"train": 21, "test": 275}, "train_fraction": 0.8}
///
/// Exit code 0 when no check fails, 1 when any fails, 2 when the release cannot be opened.
///
/// Examples:
///   bengal-hp verify Bengal-HP_RU.zip
///   bengal-hp verify ~/data/Bengal-HP_RU --deep --format json > verify.json
///   bengal-hp verify fixtures/mini --expect fixtures/mini/expected.json
///   bengal-hp verify Bengal-HP_RU.zip --manifest manifest.json
#[derive(Debug, Args)]
#[command(verbatim_doc_comment, after_help = concat!("Tables (--table NAME; csv writes the first; --table all -o DIR writes each): ", "checks, examples, warnings"))]
pub struct VerifyArgs {
    /// The release: its root folder, the folder holding it, or the .zip.
    pub path: PathBuf,
    /// Expected figures as a JSON profile (default: the paper's).
    #[arg(long, value_name = "FILE")]
    pub expect: Option<PathBuf>,
    /// Decode every image (strict: a JPEG's whole compressed stream is decoded,
    /// so truncated or corrupt ones fail; the luma plane is rebuilt for a
    /// perceptual hash) and look for near-duplicate images across splits.
    #[arg(long)]
    pub deep: bool,
    /// Compare every file with a manifest (`bengal-hp manifest`) or a sha256sum /
    /// md5sum file: missing, extra and changed files fail `files.manifest`.
    #[arg(long, value_name = "FILE")]
    pub manifest: Option<PathBuf>,
    #[command(flatten)]
    pub release: ReleaseArgs,
    #[command(flatten)]
    pub out: OutputArgs,
}

pub fn run(a: VerifyArgs) -> Result<ExitCode> {
    let profile = match &a.expect {
        Some(p) => {
            let text = super::read_flag_text("--expect", p, a.release.limits().max_entry_bytes)?;
            Profile::from_json(&p.display().to_string(), &text)?
        }
        None => Profile::paper(),
    };
    let manifest = match &a.manifest {
        Some(p) => {
            let text = super::read_flag_text("--manifest", p, a.release.limits().max_entry_bytes)?;
            Some(bengal_hp::commands::manifest::parse_expected(
                &p.display().to_string(),
                &text,
            )?)
        }
        None => None,
    };
    let release = a.release.open(&a.path)?;
    super::refuse_outputs_in(&release, &a.path, &[a.out.file()])?;
    let quiet = a.out.quiet || a.out.format() == FormatArg::Json;
    let bar = progress_bar(quiet, "verifying");
    let report = verify::verify(
        &release,
        &VerifyOptions {
            profile,
            deep: a.deep,
            manifest,
        },
        &bar,
    );
    bar.finish();
    let report = super::hint::spelled(report);
    emit(&report, &a.out)?;
    Ok(if report.ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
