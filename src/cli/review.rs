//! `bengal-hp review`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
#[cfg(feature = "review")]
use bengal_hp::review::Filter;
use bengal_hp::review::Order;
use bengal_hp::Split;
use clap::Args;

use super::{emit, OutputArgs, ReleaseArgs};

/// Review and correct the stored angles in the browser (the paper's Stage 2), or
/// measure a second annotator's agreement with them.
///
/// Starts a web server on 127.0.0.1 (never another address) and prints the page's
/// URL, which holds a random token every request must carry; open it in a browser
/// on this machine. The page shows each head with its landmarks, box and pose axis
/// drawn as `show` draws them, the stored and the re-derived (Stage 1) angles, and
/// a slider and a number field per axis; the keys are listed on the page. Every
/// decision (kept, corrected, excluded) is written to FILE.csv before the page is
/// told it is saved, so stopping the server (Ctrl-C, or a crash) loses nothing
/// saved; started again on the same file, the page resumes at the first head not
/// yet decided. FILE.csv may not be inside the release, and one server at a time
/// writes it.
///
/// --filter chooses the heads:
///   all              every head (the default)
///   disagreement     heads whose stored and re-derived pose differ, worst first
///   disagreement:DEG those differing by at least DEG degrees on some axis
///   yaw:LO:HI        stored yaw in [LO, HI), as show's
///   images:A,B,...   the heads named, in that order
///   @FILE            the heads named in FILE, one per line (rederive --worst's
///                    image column pasted, say), in that order
///
/// --report prints the agreement of FILE.csv's angles with the stored labels
/// instead (per-axis mean absolute difference with bootstrap intervals, the share
/// within 5° and 10°, the mean signed difference, the heads that differ most);
/// --annotator NAME then keeps that annotator's rows only.
///
/// Examples:
///   bengal-hp review Bengal-HP_RU --corrections fixes.csv --filter disagreement:5
///   bengal-hp review Bengal-HP_RU --corrections second.csv --order random --seed 1 --limit 200 --annotator B
///   bengal-hp review Bengal-HP_RU --corrections second.csv --report
#[derive(Debug, Args)]
#[command(
    verbatim_doc_comment,
    after_help = "Tables of --report (--table NAME): agreement, most_different"
)]
pub struct ReviewArgs {
    /// The release: its folder or the .zip.
    pub path: PathBuf,
    /// The corrections file (CSV) to write, or to read with --report.
    #[arg(long, value_name = "FILE.csv")]
    pub corrections: PathBuf,
    /// The port to listen on (127.0.0.1 only); default: a free port.
    #[arg(long, value_name = "PORT")]
    pub port: Option<u16>,
    /// Which heads to review (see above).
    #[arg(long, value_name = "FILTER")]
    pub filter: Option<String>,
    /// Only this split.
    #[arg(long, value_name = "SPLIT")]
    pub split: Option<Split>,
    /// Your name, written in every row you save (default: $USER); with --report,
    /// only this annotator's rows are compared.
    #[arg(long, value_name = "NAME")]
    pub annotator: Option<String>,
    /// The order of the queue [default: worst for a disagreement filter, else file].
    #[arg(long, value_enum)]
    pub order: Option<Order>,
    /// Seed of --order random (and of --report's bootstrap).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// At most N heads in the queue.
    #[arg(long, value_name = "N")]
    pub limit: Option<usize>,
    /// Print the agreement of the corrections with the stored labels instead of serving.
    #[arg(long)]
    pub report: bool,
    /// Bootstrap resamples of --report's intervals.
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub resamples: usize,
    /// How many of the heads that differ most --report lists.
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub top: usize,
    #[command(flatten)]
    pub release: ReleaseArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// The release's root (folder) or the zip, which an output may not be inside.
#[cfg(feature = "review")]
fn release_root(release: &bengal_hp::release::Release, given: &std::path::Path) -> PathBuf {
    if release.is_zip() {
        given.to_path_buf()
    } else {
        std::path::Path::new(release.location()).join(release.root_prefix())
    }
}

#[cfg(feature = "review")]
fn parse_filter(text: &str, limit: u64) -> Result<Filter> {
    if let Some(file) = text.strip_prefix('@') {
        let body = super::read_flag_text("--filter @FILE", std::path::Path::new(file), limit)?;
        let names: Vec<String> = body
            .lines()
            .map(|l| l.trim())
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(str::to_string)
            .collect();
        if names.is_empty() {
            anyhow::bail!("--filter @{file}: the file names no image");
        }
        return Ok(Filter::Images(names));
    }
    text.parse::<Filter>()
        .map_err(|e| anyhow::anyhow!("--filter: {e}"))
}

#[cfg(not(feature = "review"))]
pub fn run(a: ReviewArgs) -> Result<ExitCode> {
    if a.report {
        return report(a);
    }
    anyhow::bail!(
        "review's page needs the `review` feature; this bengal-hp was built without it \
         (rebuild with `cargo install bengal-hp --features review`)"
    )
}

#[cfg(feature = "review")]
pub fn run(a: ReviewArgs) -> Result<ExitCode> {
    use bengal_hp::commands::verify::plausible::{checked, OnMisread};
    use bengal_hp::review::server::Review;
    use bengal_hp::review::{build_queue, CorrectionsFile, QueueOptions};
    if a.report {
        return report(a);
    }
    let filter = parse_filter(
        a.filter.as_deref().unwrap_or("all"),
        a.release.limits().max_entry_bytes,
    )?;
    let release = a.release.open(&a.path)?;
    super::refuse_outputs_in(&release, &a.path, &[Some(a.corrections.as_path())])?;
    let root = release_root(&release, &a.path);
    let file = CorrectionsFile::open_bounded(
        &a.corrections,
        &root,
        release.options().limits.max_csv_rows,
    )?;
    let schema = release.detect_schema()?;
    let checked = checked(&release, &schema, OnMisread::Refuse, || {
        let bar = super::progress_bar(a.output.quiet, "queueing");
        build_queue(
            &release,
            &schema,
            &QueueOptions {
                filter,
                order: a.order,
                seed: a.seed,
                split: a.split,
                limit: a.limit,
            },
            &bar,
        )
    });
    super::print_findings(&checked.findings, a.output.quiet);
    let Some(queue) = checked.ran else {
        anyhow::bail!(
            "the labels look misread (above); fix the reading flags before reviewing them"
        );
    };
    let queue = queue?;
    let annotator = a
        .annotator
        .clone()
        .or_else(|| std::env::var("USER").ok())
        .unwrap_or_else(|| "annotator".into());
    let mut review = Review::new(release, schema, queue, file, annotator)?;
    let (server, url) = review.bind(a.port.unwrap_or(0))?;
    eprintln!(
        "reviewing {} heads ({} already decided in {}); stop with Ctrl-C",
        review.len(),
        review.done(),
        a.corrections.display()
    );
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{url}")?;
    out.flush()?;
    drop(out);
    review.serve(server)?;
    Ok(ExitCode::SUCCESS)
}

fn report(a: ReviewArgs) -> Result<ExitCode> {
    use bengal_hp::commands::verify::plausible::{checked, OnMisread};
    use bengal_hp::review::agreement::{agreement, AgreementOptions};
    use bengal_hp::review::Corrections;
    if a.port.is_some() || a.filter.is_some() || a.order.is_some() || a.limit.is_some() {
        anyhow::bail!("--report reads the corrections file; --port, --filter, --order and --limit go with the page");
    }
    let release = a.release.open(&a.path)?;
    super::refuse_outputs_in(&release, &a.path, &[a.output.file()])?;
    let schema = release.detect_schema()?;
    let checked = checked(&release, &schema, OnMisread::Refuse, || {
        let mut corrections =
            Corrections::read_bounded(&a.corrections, release.options().limits.max_csv_rows)?;
        if let Some(s) = a.split {
            let mut kept = Corrections::new();
            for r in corrections.rows().iter().filter(|r| r.split == s) {
                kept.set(r.clone());
            }
            corrections = kept;
        }
        agreement(
            &release,
            &schema,
            &corrections,
            &AgreementOptions {
                annotator: a.annotator.clone(),
                resamples: a.resamples,
                seed: a.seed,
                top: a.top,
            },
        )
    });
    super::print_findings(&checked.findings, a.output.quiet);
    let Some(report) = checked.ran else {
        anyhow::bail!("the stored labels look misread (above); fix the reading flags first");
    };
    let report = report?;
    emit(&report, &a.output)?;
    Ok(ExitCode::SUCCESS)
}
