//! `bengal-hp rederive`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use bengal_hp::commands::rederive::{
    csv_document, parse_model, rederive_report, schema_needs, CompareOptions, RederiveOptions,
    Rederived,
};
use bengal_hp::pnp::{canonical_model, DeriveOptions, Fix, PointSet, Solver};
use clap::{Args, ValueEnum};

use super::{emit, FormatArg, OutputArgs, ReleaseArgs};

/// Re-derive the Stage 1 angles from the stored landmarks and compare them with the labels.
///
/// For every head image: the six key points (nose tip, chin, eye corners, mouth
/// corners) from the 68 landmarks (or the mesh), the paper's camera (fx = fy =
/// image width, principal point at the centre; the size from the image header),
/// OpenCV 4.x solvePnP (SOLVEPNP_ITERATIVE, ported faithfully), Rodrigues,
/// RQDecomp3x3, then the mirror fix. A solution with the face behind the camera
/// (a known trap of OpenCV's start with this model) is kept and flagged
/// behind_camera; --solver robust also runs a start that respects cheirality and
/// reports it beside the faithful result.
///
/// Prints per-axis MAE, median, p95 and max of |stored - derived| (wrapped), the
/// share of samples within --tolerance on all three axes, per split and overall,
/// and the worst samples. --convention auto also tries other conventions (axis
/// signs, mirror fix or none, pitch and yaw swapped) and reports the best one.
///
/// Exit codes: 0 every sample was read (whatever the agreement; behind_camera is a
/// flag); 1 some sample's annotation is missing or unreadable, or the annotations
/// look misread (angles in radians, normalised landmarks: printed on stderr with
/// the flag that fixes it); 2 it could not run.
///
/// Examples:
///   bengal-hp rederive Bengal-HP_RU.zip
///   bengal-hp rederive Bengal-HP_RU --out rederived.csv --worst 20
///   bengal-hp rederive Bengal-HP_RU --convention auto --format json
///   bengal-hp rederive Bengal-HP_RU --solver robust --tolerance 2
#[derive(Debug, Args)]
#[command(verbatim_doc_comment, after_help = concat!("Tables (--table NAME; csv writes the first; --table all -o DIR writes each): ", "samples, axes, worst, robust"))]
pub struct RederiveArgs {
    /// The release (folder or .zip).
    pub path: PathBuf,
    /// Which stored points give the six 2D points: the 68 landmarks (iBUG 30, 8, 36,
    /// 45, 48, 54) or the 478/468-point mesh (MediaPipe 1, 152, 33, 263, 61, 291).
    #[arg(long, value_enum, default_value_t = PointSet::Landmarks)]
    pub points: PointSet,
    /// A JSON file with the 3D model: six [x, y, z] points in the order nose tip, chin,
    /// left eye corner, right eye corner, left mouth corner, right mouth corner
    /// (default: the paper's canonical model).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The correction of the raw RQDecomp3x3 angles: mirror (the paper's: pitch or roll
    /// beyond ±90 folded back) or none (wrapped to [-180, 180] only).
    #[arg(long, value_enum, default_value_t = Fix::Mirror)]
    pub fix: Fix,
    /// faithful: OpenCV 4.x exactly (what made the labels). robust: also a solve that
    /// keeps the face in front of the camera, reported beside the faithful one (extra
    /// CSV columns robust_*, JSON key "robust").
    #[arg(long, value_enum, default_value_t = Solver::Faithful)]
    pub solver: Solver,
    /// Degrees: a sample agrees when all three axes are within this of the stored angles.
    #[arg(long, default_value_t = 1.0, value_name = "DEG")]
    pub tolerance: f64,
    /// How many of the worst-agreeing samples to list.
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub worst: usize,
    /// paper: compare under the paper's convention. auto: also try every axis sign,
    /// fix and pitch/yaw swap, and report the convention that agrees best.
    #[arg(long, value_enum, default_value_t = ConventionArg::Paper)]
    pub convention: ConventionArg,
    /// Write one CSV row per sample to FILE (split, image, stored and derived angles,
    /// reprojection RMS error in pixels, status); refuses to overwrite without --force.
    /// `-` is standard output (the report then goes only to a file -o names).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub release: ReleaseArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `--convention`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ConventionArg {
    /// The paper's.
    Paper,
    /// The best-agreeing of the plausible ones.
    Auto,
}

fn options(a: &RederiveArgs) -> Result<RederiveOptions> {
    let model = match &a.model {
        Some(p) => {
            let text = super::read_flag_text("--model", p, a.release.limits().max_entry_bytes)?;
            parse_model(&p.display().to_string(), &text)?
        }
        None => canonical_model(),
    };
    Ok(RederiveOptions {
        points: a.points,
        derive: DeriveOptions {
            model,
            fix: a.fix,
            solver: a.solver,
        },
    })
}

pub fn run(a: RederiveArgs) -> Result<ExitCode> {
    if !a.tolerance.is_finite() || a.tolerance < 0.0 {
        bail!("--tolerance must be a finite number of degrees >= 0");
    }
    let opts = options(&a)?;
    let release = a.release.open(&a.path)?;
    let out_file = a.out.as_deref().filter(|p| !super::is_stdout(p));
    super::refuse_outputs_in(&release, &a.path, &[out_file, a.output.file()])?;
    if let Some(p) = out_file {
        if super::exists_as_file(p) && !a.output.force {
            bail!(
                "{}: already exists; not overwritten (pass --force to overwrite)",
                p.display()
            );
        }
    }
    let schema = release.detect_schema_for(schema_needs(opts.points))?;
    let bar = super::progress_bar(
        a.output.quiet || a.output.format() == FormatArg::Json,
        "rederiving",
    );
    let compare = CompareOptions {
        tolerance_deg: a.tolerance,
        worst: a.worst,
        auto_convention: a.convention == ConventionArg::Auto,
    };
    let Rederived {
        rows,
        convention,
        report,
    } = rederive_report(&release, &schema, &opts, &compare, &bar);
    bar.finish();
    let mut to_stdout = false;
    if let Some(p) = &a.out {
        to_stdout =
            super::write_output_or_stdout(p, &csv_document(&rows, &convention)?, a.output.force)?;
        if !a.output.quiet && !to_stdout {
            eprintln!("wrote {} ({} rows)", p.display(), rows.len());
        }
    }
    let report = super::hint::spelled(report);
    let misread = super::print_findings(&report.warnings, a.output.quiet);
    // `--out -` took standard output: the report goes only to a file -o names.
    if !to_stdout || a.output.file().is_some() {
        emit(&report, &a.output)?;
    }
    let failed: Vec<&bengal_hp::commands::rederive::RederiveRow> =
        rows.iter().filter(|r| r.result.is_err()).collect();
    if !failed.is_empty() && !a.output.quiet {
        eprintln!("{} sample(s) could not be derived:", failed.len());
        for r in failed.iter().take(10) {
            if let Err(why) = &r.result {
                eprintln!("  {}/{}: {why}", r.split, r.image);
            }
        }
        if failed.len() > 10 {
            eprintln!(
                "  … and {} more (all are in --out FILE.csv)",
                failed.len() - 10
            );
        }
    }
    let unread = failed
        .iter()
        .filter(|r| matches!(&r.result, Err(why) if why.is_annotation_failure()))
        .count();
    Ok(if unread > 0 || misread {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
