//! Argument parsing and printing, shared by every subcommand.

mod diff;
mod eval;
mod export;
mod inspect;
mod manifest;
mod rederive;
mod show;
mod stats;
mod synth;
mod verify;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use bengal_hp::limits::Limits;
use bengal_hp::metadata::{ColumnOverrides, Field};
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::render::{render, Format, Report};
use bengal_hp::schema::{AngleUnit, BBoxFormat, LandmarkUnits, SchemaOverrides};
use bengal_hp::Axis;
use clap::{Args, Parser, Subcommand, ValueEnum};

/// Verify, re-derive, summarise and score against the Bengal-HP_RU head pose dataset.
///
/// PATH is always a copy of the release: its root folder (holding train.csv,
/// test.csv, train/ and test/), the folder you unzipped it into, or the .zip
/// itself (read in place, never extracted). The release is never written to.
///
/// Exit codes: 0 all good; 1 ran and found a problem; 2 could not run.
#[derive(Debug, Parser)]
#[command(name = "bengal-hp", version, about, long_about, max_term_width = 100)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Verify(verify::VerifyArgs),
    Rederive(rederive::RederiveArgs),
    Stats(stats::StatsArgs),
    Show(show::ShowArgs),
    Eval(eval::EvalArgs),
    Export(export::ExportArgs),
    Diff(diff::DiffArgs),
    Inspect(inspect::InspectArgs),
    Manifest(manifest::ManifestArgs),
    Synth(synth::SynthArgs),
}

/// `--dpi` of the commands that write PNG figures.
#[derive(Debug, Args, Clone, Copy)]
pub struct DpiArg {
    /// Resolution of the PNG figures in dots per inch: 100 is their screen size, 300 is
    /// paper-ready (3× the pixels, text and lines scaled with them); SVG is unaffected.
    #[arg(long, value_name = "DPI", default_value_t = 100, value_parser = clap::value_parser!(u32).range(50..=600))]
    pub dpi: u32,
}

/// Output options shared by every command that prints data.
#[derive(Debug, Args, Clone)]
pub struct OutputArgs {
    /// Output format: a table for people, json for scripts, csv, or markdown to paste.
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    pub format: FormatArg,
    /// Write the report to FILE instead of standard output (atomically).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Overwrite output files that already exist.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors (the exit code still tells the outcome).
    #[arg(short, long)]
    pub quiet: bool,
}

/// The output formats.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum FormatArg {
    /// Human-readable tables.
    Table,
    /// One JSON document.
    Json,
    /// CSV.
    Csv,
    /// Markdown tables.
    Markdown,
}

impl From<FormatArg> for Format {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Table => Format::Table,
            FormatArg::Json => Format::Json,
            FormatArg::Csv => Format::Csv,
            FormatArg::Markdown => Format::Markdown,
        }
    }
}

/// How to read a release whose key and column names differ from what the tool detects.
#[derive(Debug, Args, Clone, Default)]
#[command(next_help_heading = "Reading the release")]
pub struct ReleaseArgs {
    /// A JSON file naming npz keys: {"landmarks": "...", "bbox": "...", "bbox_format": "xywh",
    /// "angles": "...", "angle_order": ["yaw","pitch","roll"], "pitch": "...", ...,
    /// "angle_unit": "rad", "landmark_units": "normalized"}.
    #[arg(long, value_name = "FILE")]
    pub schema: Option<PathBuf>,
    /// The npz key holding the 68 landmarks.
    #[arg(long, value_name = "KEY")]
    pub landmarks_key: Option<String>,
    /// The npz key holding the 478/468-point mesh.
    #[arg(long, value_name = "KEY")]
    pub mesh_key: Option<String>,
    /// The npz key holding the face box.
    #[arg(long, value_name = "KEY")]
    pub bbox_key: Option<String>,
    /// How the box is stored.
    #[arg(long, value_name = "FORMAT", value_parser = ["xyxy", "xywh"])]
    pub bbox_format: Option<String>,
    /// The npz key holding the three angles as one vector.
    #[arg(long, value_name = "KEY")]
    pub angles_key: Option<String>,
    /// The axis order of that vector, e.g. yaw,pitch,roll (default pitch,yaw,roll).
    #[arg(long, value_name = "A,B,C")]
    pub angle_order: Option<String>,
    /// The npz key of the pitch scalar.
    #[arg(long, value_name = "KEY")]
    pub pitch_key: Option<String>,
    /// The npz key of the yaw scalar.
    #[arg(long, value_name = "KEY")]
    pub yaw_key: Option<String>,
    /// The npz key of the roll scalar.
    #[arg(long, value_name = "KEY")]
    pub roll_key: Option<String>,
    /// The unit the angles are stored in (default: degrees; rad multiplies by 180/π).
    #[arg(long, value_name = "UNIT", value_parser = ["deg", "rad"])]
    pub angle_unit: Option<String>,
    /// How landmark and mesh x, y are stored (default: pixels; normalized means fractions
    /// of the image width and height, as MediaPipe writes them).
    #[arg(long, value_name = "UNITS", value_parser = ["pixels", "normalized"])]
    pub landmark_units: Option<String>,
    /// Name a CSV column: FIELD=NAME, FIELD one of file, uploader, license, artist,
    /// upload_date, capture_date. Repeatable.
    #[arg(long = "column", value_name = "FIELD=NAME")]
    pub columns: Vec<String>,
    /// The largest file or zip entry read, in bytes.
    #[arg(long, value_name = "BYTES")]
    pub max_entry_bytes: Option<u64>,
    /// The most pixels decoded from one image.
    #[arg(long, value_name = "PIXELS")]
    pub max_image_pixels: Option<u64>,
    /// The largest CSV field, in bytes.
    #[arg(long, value_name = "BYTES")]
    pub max_csv_field: Option<usize>,
    /// The most entries in a zip archive (or files under a release folder).
    #[arg(long, value_name = "N")]
    pub max_entries: Option<usize>,
    /// The largest release zip inflated into memory when the given zip holds it
    /// compressed, in bytes (a stored inner zip is read in place).
    #[arg(long, value_name = "BYTES")]
    pub max_inner_zip_bytes: Option<u64>,
    /// How many times their compressed size a zip's entries may declare in all
    /// (plus 1 GiB) before the archive is refused as a zip bomb.
    #[arg(long, value_name = "N")]
    pub max_zip_ratio: Option<u64>,
    /// The most rows in one metadata CSV.
    #[arg(long, value_name = "N")]
    pub max_csv_rows: Option<usize>,
}

fn parse_order(s: &str) -> Result<[Axis; 3]> {
    let parts: Vec<Axis> = s
        .split(',')
        .map(|p| match p.trim().to_ascii_lowercase().as_str() {
            "pitch" => Ok(Axis::Pitch),
            "yaw" => Ok(Axis::Yaw),
            "roll" => Ok(Axis::Roll),
            o => Err(anyhow::anyhow!("--angle-order: unknown axis {o:?}")),
        })
        .collect::<Result<_>>()?;
    match parts.as_slice() {
        [a, b, c] if a != b && b != c && a != c => Ok([*a, *b, *c]),
        _ => {
            anyhow::bail!("--angle-order needs pitch, yaw and roll once each, e.g. yaw,pitch,roll")
        }
    }
}

impl ReleaseArgs {
    /// The schema overrides: flags first, then the schema file.
    pub fn schema_overrides(&self) -> Result<SchemaOverrides> {
        let flags = SchemaOverrides {
            landmarks: self.landmarks_key.clone(),
            mesh: self.mesh_key.clone(),
            bbox: self.bbox_key.clone(),
            bbox_format: self
                .bbox_format
                .as_deref()
                .map(|s| s.parse::<BBoxFormat>().map_err(anyhow::Error::msg))
                .transpose()?,
            angles: self.angles_key.clone(),
            angle_order: self.angle_order.as_deref().map(parse_order).transpose()?,
            pitch: self.pitch_key.clone(),
            yaw: self.yaw_key.clone(),
            roll: self.roll_key.clone(),
            angle_unit: self
                .angle_unit
                .as_deref()
                .map(|s| s.parse::<AngleUnit>().map_err(anyhow::Error::msg))
                .transpose()?,
            landmark_units: self
                .landmark_units
                .as_deref()
                .map(|s| s.parse::<LandmarkUnits>().map_err(anyhow::Error::msg))
                .transpose()?,
        };
        let file = match &self.schema {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("{}: cannot read schema file", p.display()))?;
                SchemaOverrides::from_json(&p.display().to_string(), &text)?
            }
            None => SchemaOverrides::default(),
        };
        Ok(flags.or(file))
    }

    /// The open options these flags describe.
    pub fn open_options(&self) -> Result<OpenOptions> {
        let mut limits = Limits::default();
        if let Some(v) = self.max_entry_bytes {
            limits.max_entry_bytes = v;
        }
        if let Some(v) = self.max_image_pixels {
            limits.max_image_pixels = v;
        }
        if let Some(v) = self.max_csv_field {
            limits.max_csv_field_bytes = v;
        }
        if let Some(v) = self.max_entries {
            limits.max_entries = v;
        }
        if let Some(v) = self.max_inner_zip_bytes {
            limits.max_inner_zip_bytes = v;
        }
        if let Some(v) = self.max_zip_ratio {
            limits.max_zip_ratio = v;
        }
        if let Some(v) = self.max_csv_rows {
            limits.max_csv_rows = v;
        }
        let mut cols = Vec::new();
        for c in &self.columns {
            let (f, n) = c
                .split_once('=')
                .ok_or_else(|| anyhow::anyhow!("--column {c:?}: expected FIELD=NAME"))?;
            let field: Field = f.parse().map_err(anyhow::Error::msg)?;
            cols.push((field, n.to_string()));
        }
        Ok(OpenOptions {
            limits,
            schema: self.schema_overrides()?,
            columns: ColumnOverrides(cols),
        })
    }

    /// Opens the release at `path`.
    pub fn open(&self, path: &std::path::Path) -> Result<Release> {
        Ok(Release::open_with(path, self.open_options()?)?)
    }
}

/// Prints the plausibility findings (see `bengal_hp::verify::plausible`) on stderr;
/// true when one of them is a failure (the figures read are wrong).
pub fn print_findings(found: &[bengal_hp::verify::plausible::Finding], quiet: bool) -> bool {
    use bengal_hp::verify::Status;
    for f in found {
        if !quiet || f.status == Status::Fail {
            let level = if f.status == Status::Fail {
                "error"
            } else {
                "warning"
            };
            eprintln!("{level}: {}", f.message);
        }
    }
    found.iter().any(|f| f.status == Status::Fail)
}

/// Refuses every output path in `outs` that lies inside the release opened
/// from `given` (its root folder, or the zip archive itself), through
/// [`bengal_hp::output::refuse_inside`]: with or without `--force`.
pub fn refuse_outputs_in(
    release: &Release,
    given: &std::path::Path,
    outs: &[Option<&std::path::Path>],
) -> Result<()> {
    let root = if release.is_zip() {
        given.to_path_buf()
    } else {
        std::path::Path::new(release.location()).join(release.root_prefix())
    };
    for out in outs.iter().flatten() {
        bengal_hp::output::refuse_inside(&root, out)?;
    }
    Ok(())
}

/// True when `path` is an existing regular file (or a link to one): a device
/// such as `/dev/stdout` is written through, so it does not count as existing.
pub fn exists_as_file(path: &std::path::Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.is_file())
}

/// Prints (or writes) a report as the output flags ask.
pub fn emit<R: Report>(report: &R, out: &OutputArgs) -> Result<()> {
    let text = render(report, out.format.into());
    match &out.output {
        Some(path) => {
            bengal_hp::output::write_atomic(path, text.as_bytes(), out.force)?;
            if !out.quiet {
                eprintln!("wrote {}", path.display());
            }
        }
        None if out.quiet => {}
        None => {
            let mut stdout = std::io::stdout().lock();
            stdout.write_all(text.as_bytes())?;
            stdout.flush()?;
        }
    }
    Ok(())
}

/// A progress bar on stderr, only when stderr is a terminal and output is not
/// quiet; `NO_COLOR` turns its colours off.
pub fn progress_bar(len: u64, quiet: bool, message: &str) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let color = std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    let template = if color {
        "{msg} [{bar:40.cyan/blue}] {pos}/{len} ({eta})"
    } else {
        "{msg} [{bar:40}] {pos}/{len} ({eta})"
    };
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    Some(bar)
}

/// True when an error is a closed pipe (`| head`), which exits quietly.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Runs the chosen subcommand and returns the exit code.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Inspect(a) => inspect::run(a),
        Command::Manifest(a) => manifest::run(a),
        Command::Rederive(a) => rederive::run(a),
        Command::Stats(a) => stats::run(a),
        Command::Show(a) => show::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Export(a) => export::run(a),
        Command::Diff(a) => diff::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Verify(a) => verify::run(a),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn arguments_are_well_formed() {
        super::Cli::command().debug_assert();
    }
}
