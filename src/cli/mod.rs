//! Argument parsing and printing, shared by every subcommand.

mod apply;
mod diff;
mod eval;
mod export;
pub mod hint;
mod inspect;
mod interrupt;
mod manifest;
mod rederive;
mod review;
mod show;
mod stats;
mod synth;
mod verify;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use bengal_hp::release::limits::Limits;
use bengal_hp::release::metadata::{ColumnOverrides, Field};
use bengal_hp::release::schema::{AngleUnit, BBoxFormat, LandmarkUnits, SchemaOverrides};
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::render::{render_with, Format, RenderOptions, Report};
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
    Review(review::ReviewArgs),
    Apply(apply::ApplyArgs),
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
    /// Output format: a table for people, json for scripts, csv (one table), or
    /// markdown to paste [default: from the extension of -o FILE (.json, .csv,
    /// .md, .txt), else table].
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Write the report to FILE instead of standard output (atomically); `-` is
    /// standard output. With --table all, the folder the tables are written into.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// One table of the report by name, for csv, markdown or table output (the
    /// names are listed below; csv writes the first by default); `all` writes
    /// every table, one file each, into the folder -o names.
    #[arg(long, value_name = "NAME")]
    pub table: Option<String>,
    /// Overwrite output files that already exist.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors (the exit code still tells the outcome).
    #[arg(short, long)]
    pub quiet: bool,
}

impl OutputArgs {
    /// The output file; `None` for standard output (no -o, or `-o -`).
    pub fn file(&self) -> Option<&std::path::Path> {
        self.output.as_deref().filter(|p| p.as_os_str() != "-")
    }

    /// True when every table is written into a folder (`--table all`).
    pub fn all_tables(&self) -> bool {
        self.table.as_deref() == Some("all")
    }

    /// The format: --format, else the extension of the output file, else a
    /// table (CSV for `--table all`).
    pub fn format(&self) -> FormatArg {
        if let Some(f) = self.format {
            return f;
        }
        if self.all_tables() {
            return FormatArg::Csv;
        }
        let ext = self
            .file()
            .and_then(|p| p.extension())
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("json") => FormatArg::Json,
            Some("csv") => FormatArg::Csv,
            Some("md" | "markdown") => FormatArg::Markdown,
            _ => FormatArg::Table,
        }
    }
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
    #[arg(long, value_name = "FORMAT", value_enum)]
    pub bbox_format: Option<BBoxFormat>,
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
    #[arg(long, value_name = "UNIT", value_enum)]
    pub angle_unit: Option<AngleUnit>,
    /// How landmark and mesh x, y are stored (default: pixels; normalized means fractions
    /// of the image width and height, as MediaPipe writes them).
    #[arg(long, value_name = "UNITS", value_enum)]
    pub landmark_units: Option<LandmarkUnits>,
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
    /// The most rows in one metadata, predictions or --labels CSV.
    #[arg(long, value_name = "N")]
    pub max_csv_rows: Option<usize>,
    /// The most bytes held at once, across all threads: files read and pixels
    /// being decoded, in one budget for the run (a larger one runs alone).
    #[arg(long, value_name = "BYTES")]
    pub max_decode_bytes: Option<u64>,
    /// The bytes all compressed entries and .npz members of one run may inflate
    /// to beyond 4 times their compressed size (PPMd models counted in full).
    #[arg(long, value_name = "BYTES")]
    pub max_inflate_bytes: Option<u64>,
}

fn parse_order(s: &str) -> Result<[Axis; 3]> {
    let parts = Axis::parse_list(s)
        .map_err(|e| anyhow::anyhow!("--angle-order: unknown axis {:?}", e.0))?;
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
            bbox_format: self.bbox_format,
            angles: self.angles_key.clone(),
            angle_order: self.angle_order.as_deref().map(parse_order).transpose()?,
            pitch: self.pitch_key.clone(),
            yaw: self.yaw_key.clone(),
            roll: self.roll_key.clone(),
            angle_unit: self.angle_unit,
            landmark_units: self.landmark_units,
        };
        let file = match &self.schema {
            Some(p) => {
                let text = read_flag_text("--schema", p, self.limits().max_entry_bytes)?;
                SchemaOverrides::from_json(&p.display().to_string(), &text)?
            }
            None => SchemaOverrides::default(),
        };
        Ok(flags.or(file))
    }

    /// The open options these flags describe.
    pub fn open_options(&self) -> Result<OpenOptions> {
        let limits = self.limits();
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
            stop: Default::default(),
        })
    }

    /// The resource bounds these flags describe.
    pub fn limits(&self) -> Limits {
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
        if let Some(v) = self.max_decode_bytes {
            limits.max_decode_bytes = v;
        }
        if let Some(v) = self.max_inflate_bytes {
            limits.max_inflate_bytes = v;
        }
        limits
    }

    /// Opens the release at `path`.
    pub fn open(&self, path: &std::path::Path) -> Result<Release> {
        Ok(Release::open_with(path, self.open_options()?)?)
    }
}

/// Prints the plausibility findings (see `bengal_hp::commands::verify::plausible`) on stderr;
/// true when one of them is a failure (the figures read are wrong).
pub fn print_findings(
    found: &[bengal_hp::commands::verify::plausible::Finding],
    quiet: bool,
) -> bool {
    use bengal_hp::commands::verify::Status;
    for f in found {
        if !quiet || f.status == Status::Fail {
            let level = if f.status == Status::Fail {
                "error"
            } else {
                "warning"
            };
            eprintln!("{level}: {}", f.text.spell(hint::flag_text));
        }
    }
    found.iter().any(|f| f.status == Status::Fail)
}

/// What a command behind the plausibility check returned
/// (`bengal_hp::commands::verify::plausible::checked`); `None` (refused) is an error the
/// caller words itself, so it is never reached with `OnMisread::Run`. (Only `show`
/// runs behind the check, and only with its figures: feature `plot`.)
#[cfg(feature = "plot")]
pub fn ran<T>(ran: Option<bengal_hp::Result<T>>) -> Result<T> {
    match ran {
        Some(r) => Ok(r?),
        None => anyhow::bail!("the labels look misread (above)"),
    }
}

/// What a command that writes files (show, export, synth) says it wrote, unless
/// `quiet`: its `result` line (the one a script reads) on stdout, then the
/// report's notes on stderr, one a line.
pub fn print_summary<R: Report>(result: Option<&str>, report: &R, quiet: bool) {
    if quiet {
        return;
    }
    if let Some(line) = result {
        println!("{line}");
    }
    for note in report.notes() {
        eprintln!("{note}");
    }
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

/// The width tables are fitted to on a terminal: `COLUMNS` when set, else the
/// terminal's width, else (a terminal that reports 0) 100 columns.
pub fn terminal_width() -> u16 {
    if let Some(c) = std::env::var("COLUMNS")
        .ok()
        .and_then(|v| v.trim().parse::<u16>().ok())
        .filter(|&c| c > 0)
    {
        return c;
    }
    #[cfg(unix)]
    {
        // TIOCGWINSZ through rustix: fails for anything but a terminal.
        if let Ok(ws) = rustix::termios::tcgetwinsize(std::io::stdout()) {
            if ws.ws_col > 0 {
                return ws.ws_col;
            }
        }
    }
    100
}

/// True unless `NO_COLOR` is set to something.
pub fn color_allowed() -> bool {
    std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty())
}

/// Writes an output file atomically ([`bengal_hp::output::write_atomic`]); an
/// I/O error names the path the user gave, not the temporary file beside it.
pub fn write_output(path: &std::path::Path, bytes: &[u8], force: bool) -> Result<()> {
    bengal_hp::output::write_atomic(path, bytes, force).map_err(|e| match e {
        bengal_hp::Error::Io { path: p, source } if p != path.display().to_string() => {
            anyhow::Error::new(bengal_hp::Error::io(path.display(), source))
        }
        e => anyhow::Error::new(e),
    })
}

/// Whether an output path is `-`: standard output, for every command that writes one
/// file (`-o -`, `--out -`).
pub fn is_stdout(path: &std::path::Path) -> bool {
    path.as_os_str() == "-"
}

/// Refuses `-` where a command writes a folder of files (`what`): standard output
/// holds one file, and a folder named `-` is not what `-` means anywhere else.
pub fn refuse_stdout_folder(dir: &std::path::Path, what: &str) -> Result<()> {
    if is_stdout(dir) {
        return Err(bengal_hp::Error::Output {
            path: "-".into(),
            message: format!(
                "standard output holds one file, and the {what} output is a folder of files: \
                 name a folder"
            ),
        }
        .into());
    }
    Ok(())
}

/// Writes `bytes` to `path` as [`write_output`] does, or to standard output when the
/// path is `-`. Returns true when it went to standard output.
pub fn write_output_or_stdout(path: &std::path::Path, bytes: &[u8], force: bool) -> Result<bool> {
    if is_stdout(path) {
        let mut stdout = std::io::stdout().lock();
        stdout.write_all(bytes)?;
        stdout.flush()?;
        return Ok(true);
    }
    write_output(path, bytes, force)?;
    Ok(false)
}

/// The file extension of a format (for `--table all`).
fn extension(f: Format) -> &'static str {
    match f {
        Format::Table => "txt",
        Format::Json => "json",
        Format::Csv => "csv",
        Format::Markdown => "md",
    }
}

/// Writes a set of files (`--plot DIR`'s figures, `--table all -o DIR`'s tables)
/// through `write` into a temporary folder beside `dir`, then moves them in: an
/// error, a full disk or an interruption leaves no partial set (and no temporary
/// folder). Without `force` a file already in `dir` is refused before any is
/// moved. Returns the files' paths in `dir`. `tag` names the writer in the
/// temporary folder's name.
pub fn write_staged(
    dir: &std::path::Path,
    force: bool,
    tag: &str,
    write: impl FnOnce(&std::path::Path) -> bengal_hp::Result<Vec<PathBuf>>,
) -> Result<Vec<PathBuf>> {
    refuse_stdout_folder(dir, tag)?;
    if std::fs::metadata(dir).is_ok_and(|m| !m.is_dir()) {
        return Err(bengal_hp::Error::Output {
            path: dir.display().to_string(),
            message: format!("exists and is not a folder; name a folder for the {tag} files"),
        }
        .into());
    }
    // Ctrl-C stops the run once the files are written; the staged
    // folder is then removed (dropped) and `dir` never appears. The hook
    // lasts while the files are written, no longer.
    let interrupt = interrupt::Interrupt::arm();
    let staged = bengal_hp::output::StagedDir::new(dir, tag)?;
    let written = write(staged.path());
    interrupt.cancel().check(dir)?;
    drop(interrupt);
    // A failed write names the figure under `dir`, not in the staging folder.
    let written = written.map_err(|e| bengal_hp::output::name_target(staged.path(), dir, e))?;
    let names: Vec<std::ffi::OsString> = written
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_os_string()))
        .collect();
    if !force {
        if let Some(n) = names.iter().find(|n| dir.join(n).exists()) {
            return Err(bengal_hp::Error::Output {
                path: dir.join(n).display().to_string(),
                message: "exists; not overwritten (use --force)".into(),
            }
            .into());
        }
    }
    staged.finish()?;
    Ok(names.iter().map(|n| dir.join(n)).collect())
}

/// Prints (or writes) a report as the output flags ask.
pub fn emit<R: Report>(report: &R, out: &OutputArgs) -> Result<()> {
    use std::io::IsTerminal;
    let format: Format = out.format().into();
    if out.all_tables() {
        return emit_all(report, out, format);
    }
    let terminal = out.file().is_none() && !out.quiet && std::io::stdout().is_terminal();
    let opts = RenderOptions {
        format,
        table: out.table.clone(),
        width: (terminal && format == Format::Table).then(terminal_width),
        color: terminal && format == Format::Table && color_allowed(),
    };
    let text = render_with(report, &opts).context("--table")?;
    // CSV cells are release text as it is; a terminal gets it escaped.
    let text = if terminal && format == Format::Csv {
        bengal_hp::render::terminal_safe(&text)
    } else {
        text
    };
    match out.file() {
        Some(path) => {
            write_output(path, text.as_bytes(), out.force)?;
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

/// `--table all`: every data table into its own file `NAME.EXT` in the folder
/// `-o` names (created if missing), each written atomically; nothing is
/// written when one of them exists and `--force` is not given.
fn emit_all<R: Report>(report: &R, out: &OutputArgs, format: Format) -> Result<()> {
    let Some(dir) = out.file() else {
        anyhow::bail!("--table all writes one file per table: name their folder with -o DIR");
    };
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!(
            "{}: is not a folder (--table all writes one file per table into the folder -o names)",
            dir.display()
        );
    }
    let opts = RenderOptions {
        format,
        ..RenderOptions::default()
    };
    let tables = report.data_tables();
    let files: Vec<(PathBuf, String)> = tables
        .iter()
        .map(|t| {
            (
                dir.join(format!("{}.{}", t.name, extension(format))),
                bengal_hp::render::render_table(t, &opts),
            )
        })
        .collect();
    if !out.force {
        if let Some((p, _)) = files.iter().find(|(p, _)| p.exists()) {
            anyhow::bail!(
                "{}: already exists; not overwritten (pass --force to overwrite)",
                p.display()
            );
        }
    }
    // Staged whole: a full disk or Ctrl-C leaves no partial set of tables.
    write_staged(dir, out.force, "tables", |staged| {
        let mut written = Vec::with_capacity(files.len());
        for (path, text) in &files {
            let name = path.file_name().unwrap_or_default();
            let p = staged.join(name);
            bengal_hp::output::write_atomic(&p, text.as_bytes(), false)?;
            written.push(p);
        }
        Ok(written)
    })?;
    if !out.quiet {
        eprintln!("wrote {} table(s) into {}", files.len(), dir.display());
    }
    Ok(())
}

/// The one progress bar of every command: on stderr, only when stderr is a
/// terminal and output is not quiet; drawn once the library announces a total
/// above 0 (no empty "0/0" bar); counts and rates as whole numbers with
/// thousands separators; `NO_COLOR` turns its colours off.
pub struct Bar(Option<indicatif::ProgressBar>);

impl bengal_hp::vocab::progress::Progress for Bar {
    fn total(&self, n: u64) {
        if let Some(b) = &self.0 {
            b.set_length(n);
            if n > 0 {
                b.reset_elapsed();
                b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
        }
    }
    fn inc(&self, n: u64) {
        if let Some(b) = &self.0 {
            b.inc(n);
        }
    }
}

impl Bar {
    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

/// `1234567` as `1,234,567`.
pub fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The template of [`progress_bar`].
fn bar_template(color: bool) -> &'static str {
    if color {
        "{msg} [{bar:40.cyan/blue}] {human_pos}/{human_len} {rate} ({eta})"
    } else {
        "{msg} [{bar:40}] {human_pos}/{human_len} {rate} ({eta})"
    }
}

/// A [`Bar`] labelled `message` (hidden until its total is known).
pub fn progress_bar(quiet: bool, message: &str) -> Bar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return Bar(None);
    }
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::hidden());
    if let Ok(style) = indicatif::ProgressStyle::with_template(bar_template(color_allowed())) {
        bar.set_style(
            style
                .with_key(
                    "rate",
                    |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let r = s.per_sec();
                        let r = if r.is_finite() { r.round() as u64 } else { 0 };
                        let _ = write!(w, "{}/s", thousands(r));
                    },
                )
                .progress_chars("=> "),
        );
    }
    bar.set_message(message.to_string());
    Bar(Some(bar))
}

/// An error and its causes on one line, `: ` between them, each said once: a
/// cause whose text the message already holds (an I/O error the library
/// message quotes after the path) is not repeated.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        // A library error is printed with its advice, in the CLI's flags.
        let t = match cause.downcast_ref::<bengal_hp::Error>() {
            Some(e) => e.spelled(hint::flag_text),
            None => cause.to_string(),
        };
        if t.is_empty() || out.contains(&t) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&t);
    }
    // Names from the release (or a corrections file) may hold control characters:
    // escaped on a terminal, a pipe or a file alike; line breaks kept.
    bengal_hp::render::terminal_safe(&out)
}

/// Reads a file named by a flag (`--expect`, `--schema`, `--model`,
/// `--manifest`) with the same bounds as a release's files: a regular file
/// (a FIFO or device such as `/dev/zero` is refused, without blocking), at
/// most `limit` bytes. The error names the path and the flag.
pub fn read_flag_file(flag: &str, path: &std::path::Path, limit: u64) -> Result<Vec<u8>> {
    bengal_hp::release::source::read_file_limited(path, limit)
        .map_err(|e| anyhow::anyhow!("{} (the file given to {flag})", e.spelled(hint::flag_text)))
}

/// [`read_flag_file`] as UTF-8 text.
pub fn read_flag_text(flag: &str, path: &std::path::Path, limit: u64) -> Result<String> {
    let bytes = read_flag_file(flag, path, limit)?;
    String::from_utf8(bytes).map_err(|_| {
        anyhow::anyhow!(
            "{}: not UTF-8 text (the file given to {flag})",
            path.display()
        )
    })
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
        Command::Review(a) => review::run(a),
        Command::Apply(a) => apply::run(a),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn counts_have_thousands_separators() {
        assert_eq!(super::thousands(0), "0");
        assert_eq!(super::thousands(999), "999");
        assert_eq!(super::thousands(1500), "1,500");
        assert_eq!(super::thousands(12894), "12,894");
        assert_eq!(super::thousands(1234567), "1,234,567");
    }

    #[test]
    fn arguments_are_well_formed() {
        super::Cli::command().debug_assert();
    }
}
