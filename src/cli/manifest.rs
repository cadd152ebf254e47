//! `bengal-hp manifest`.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, ValueEnum};

use super::{progress_bar, ReleaseArgs};

/// Pin a copy of the release: every file with its size and SHA-256.
///
/// Writes one JSON document: the tool's version, the schema detected, the counts
/// per split, and per file its path (relative to the release root), size and
/// SHA-256, sorted by path. The same content gives the same bytes whether PATH is
/// the root folder, the folder holding it, the zip or a zip holding the zip, so
/// two labs can compare copies with `cmp` or `bengal-hp verify --manifest`.
///
/// --format sha256sum writes the plain text `sha256sum` prints instead
/// (`<digest>  <path>`), which `sha256sum -c` reads from the release root.
///
/// Examples:
///   bengal-hp manifest Bengal-HP_RU.zip -o manifest.json
///   bengal-hp manifest Bengal-HP_RU --format sha256sum -o SHA256SUMS
///   bengal-hp verify other-copy.zip --manifest manifest.json
#[derive(Debug, Args)]
#[command(verbatim_doc_comment)]
pub struct ManifestArgs {
    /// The release: its root folder, the folder holding it, or the .zip.
    pub path: PathBuf,
    /// json (the manifest) or sha256sum (plain checksum lines).
    #[arg(long, value_enum, default_value_t = ManifestFormat::Json)]
    pub format: ManifestFormat,
    /// Write to FILE instead of standard output (atomically); `-` is standard output.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Overwrite an output file that already exists.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub release: ReleaseArgs,
}

/// What `manifest` writes.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ManifestFormat {
    /// The JSON manifest.
    Json,
    /// `sha256sum` lines.
    Sha256sum,
}

pub fn run(a: ManifestArgs) -> Result<ExitCode> {
    let release = a.release.open(&a.path)?;
    super::refuse_outputs_in(
        &release,
        &a.path,
        &[a.output.as_deref().filter(|p| !super::is_stdout(p))],
    )?;
    let bar = progress_bar(a.quiet, "digesting");
    let m = bengal_hp::commands::manifest::build(&release, &bar);
    bar.finish();
    let m = m?;
    let text = match a.format {
        ManifestFormat::Json => m.to_json(),
        ManifestFormat::Sha256sum => m.to_sha256sum(),
    };
    match a.output.as_deref().filter(|p| !super::is_stdout(p)) {
        Some(path) => {
            super::write_output(path, text.as_bytes(), a.force)?;
            if !a.quiet {
                eprintln!("wrote {} ({} files)", path.display(), m.total_files);
            }
        }
        None => {
            use std::io::IsTerminal;
            // Names from the release, escaped on a terminal (written to a
            // file or a pipe, the lines stay in sha256sum's own form).
            let text = if std::io::stdout().is_terminal() {
                bengal_hp::render::terminal_safe(&text)
            } else {
                text
            };
            let mut stdout = std::io::stdout().lock();
            stdout.write_all(text.as_bytes())?;
            stdout.flush()?;
        }
    }
    if !m.left_out.is_empty() {
        for l in m.left_out.iter().take(20) {
            eprintln!(
                "left out of the manifest: {}: {}",
                bengal_hp::render::escape(&l.path),
                l.problem
            );
        }
        if m.left_out.len() > 20 {
            eprintln!("… and {} more left out", m.left_out.len() - 20);
        }
        eprintln!(
            "the manifest leaves out {} entr{} of the copy (see above)",
            m.left_out.len(),
            if m.left_out.len() == 1 { "y" } else { "ies" }
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
