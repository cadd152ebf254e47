//! `bengal-hp synth`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::synth::{self, CsvVariant, NpzVariant, Scale, SynthOptions};
use clap::Args;

use super::progress_bar;

/// Write a synthetic release in the published layout, for tests and benchmarks.
///
/// JPEG head images, one .npz each (68 projected landmarks with pixel
/// noise, a mesh, a bbox and the angles the paper's pipeline gives for them, a
/// documented share perturbed to mimic manual correction), and Wikimedia-like
/// train.csv / test.csv split by the paper's greedy uploader rule.
///
/// The release goes to OUT/Bengal-HP_RU (or OUT/Bengal-HP_RU.zip with --zip) and
/// the generator's record of what it perturbed to OUT/synth_manifest.json.
/// The same seed gives the same bytes.
///
/// Examples:
///   bengal-hp synth --out /tmp/mini --scale mini
///   bengal-hp synth --out /tmp/paper --scale paper --zip    # 12,894 heads, as in the paper
#[derive(Debug, Args)]
#[command(verbatim_doc_comment)]
pub struct SynthArgs {
    /// The folder to write into (created; must be empty unless --force).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// mini (the committed fixture), paper (the paper's counts), or a number of head images.
    #[arg(long, default_value = "mini")]
    pub scale: String,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write one zip archive instead of a folder.
    #[arg(long)]
    pub zip: bool,
    /// Leave the 478-point mesh out of the npz files.
    #[arg(long)]
    pub no_mesh: bool,
    /// Deflate the arrays inside each npz (numpy's savez_compressed).
    #[arg(long)]
    pub compressed: bool,
    /// npz key naming: default, compact or plain.
    #[arg(long, value_enum, default_value = "default")]
    pub npz_variant: NpzVariant,
    /// CSV column naming: default, commons or spreadsheet.
    #[arg(long, value_enum, default_value = "default")]
    pub csv_variant: CsvVariant,
    /// Write into a folder that is not empty (replacing a previous release there).
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: SynthArgs) -> Result<ExitCode> {
    super::refuse_stdout_folder(&a.out, "synth")?;
    let scale: Scale = a.scale.parse().map_err(anyhow::Error::msg)?;
    let mut opts = SynthOptions::new(&a.out, scale, a.seed);
    opts.zip = a.zip;
    opts.mesh = !a.no_mesh;
    opts.npz_compressed = a.compressed;
    opts.npz_variant = a.npz_variant;
    opts.csv_variant = a.csv_variant;
    opts.force = a.force;
    // Ctrl-C stops the writing between batches of heads; the temporary folder
    // is then removed and `--out` never appears.
    let interrupt = super::interrupt::Interrupt::arm();
    opts.cancel = interrupt.cancel();
    let bar = progress_bar(a.quiet, "writing");
    let summary = synth::generate_with_progress(&opts, &bar);
    drop(interrupt);
    bar.finish();
    let summary = summary?;
    // The summary line is the report's note (its counts are its table).
    super::print_summary(None, &summary, a.quiet);
    Ok(ExitCode::SUCCESS)
}
