//! `bengal-hp stats`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::commands::stats::{release_stats, StatsOptions};
use clap::Args;

use super::{emit, progress_bar, FormatArg, OutputArgs, ReleaseArgs};

/// Dataset statistics: counts, pose distributions, sizes, licences and years, per split.
///
/// Per split and overall: the head images, source images and uploaders; images
/// per uploader (and the top 10); head images per source image; yaw, pitch and
/// roll (mean, population std, min, p5, p25, median, p75, p95, max, percentiles
/// as numpy's default) with histograms over [-90, 90] plus an underflow and an
/// overflow bin; the share of |yaw| > 45° and > 60°; a yaw × pitch table; image
/// sizes, the face box relative to the crop, licences and capture years.
///
/// Every format prints the same numbers: tables by default, --format json for
/// scripts, csv, or markdown to paste into a paper or a README. Files that cannot
/// be read are left out, listed, and make the exit code 1, and so do signs that
/// the annotations are misread (angles in radians, normalised landmarks, the other
/// box layout; printed on stderr with the flag that fixes them). A split without
/// labels is refused (exit 2).
///
/// Examples:
///   bengal-hp stats Bengal-HP_RU.zip
///   bengal-hp stats Bengal-HP_RU --format markdown -o stats.md
///   bengal-hp stats Bengal-HP_RU --bin-width 10 --plot figures/
#[derive(Debug, Args)]
#[command(verbatim_doc_comment, after_help = concat!("Tables (--table NAME; csv writes the first; --table all -o DIR writes each): ", "counts, distributions, histograms, yaw_pitch, uploaders, licenses, capture_years, unreadable"))]
pub struct StatsArgs {
    /// The release: its folder or the .zip.
    pub path: PathBuf,
    /// Histogram bin width in degrees (at least 0.5).
    #[arg(long, default_value_t = 15.0, value_name = "DEG")]
    pub bin_width: f64,
    /// Also write the figures (PNG and SVG) into DIR: hist_yaw, hist_pitch,
    /// hist_roll, yaw_pitch_heatmap, uploaders. Existing files are kept unless --force.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub dpi: super::DpiArg,
    #[command(flatten)]
    pub release: ReleaseArgs,
    #[command(flatten)]
    pub out: OutputArgs,
}

pub fn run(a: StatsArgs) -> Result<ExitCode> {
    #[cfg(not(feature = "plot"))]
    if a.plot.is_some() {
        anyhow::bail!(
            "--plot needs the `plot` feature; this bengal-hp was built without it \
             (rebuild with `cargo install bengal-hp --features plot`)"
        );
    }
    let opts = StatsOptions {
        bin_width: a.bin_width,
    };
    // Checked before the release is read.
    bengal_hp::commands::stats::Bins::new(opts.bin_width)?;
    let release = a.release.open(&a.path)?;
    super::refuse_outputs_in(&release, &a.path, &[a.plot.as_deref(), a.out.file()])?;
    let schema = release.detect_schema()?;
    let bar = progress_bar(a.out.quiet || a.out.format() == FormatArg::Json, "reading");
    let report = release_stats(&release, &schema, &opts, &bar);
    bar.finish();
    let report = report?;
    #[cfg(feature = "plot")]
    if let Some(dir) = &a.plot {
        let figures = bengal_hp::figures::plot::FigureOptions::new(a.dpi.dpi)?;
        let written = super::write_staged(dir, a.out.force, "plot", |d| {
            bengal_hp::figures::plot::write_plots_with(&report.report, d, true, &figures)
        })?;
        if !a.out.quiet {
            eprintln!("wrote {} figures into {}", written.len(), dir.display());
        }
    }
    let report = super::hint::spelled(report);
    let misread = super::print_findings(&report.warnings, a.out.quiet);
    emit(&report, &a.out)?;
    Ok(if report.missing_data.is_empty() && !misread {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
