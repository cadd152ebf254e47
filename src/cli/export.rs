//! `bengal-hp export`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::commands::eval::SplitSel;
use bengal_hp::commands::export::fsanet::Channels;
use bengal_hp::commands::export::{self, ExportOptions, LinkMode, Negate, TableFormat};
use bengal_hp::vocab::ExportFormat;
use bengal_hp::Split;
use clap::Args;

use super::{progress_bar, ReleaseArgs};

/// Write the release into a layout head-pose training code reads.
///
/// Formats (--to):
///   table        DIR/labels.csv or DIR/labels.jsonl (--format): one row per head image:
///                split, image path, yaw, pitch, roll, bbox_x1..bbox_y2, x0,y0..x67,y67,
///                source_file, uploader, license, attribution
///   imagefolder  DIR/{train,test}/ with the images and a metadata.jsonl, and a dataset
///                card DIR/README.md: load_dataset("imagefolder", data_dir=DIR)
///   300w-lp      DIR/{train,test}/NAME.jpg + NAME.mat (Pose_Para 1×7: pitch, yaw, roll
///                in radians, zeros; pt2d 2×68) and DIR/train.txt, DIR/test.txt listing
///                NAME (Hopenet, 6DRepNet, WHENet, TokenHPE: --data_dir DIR/train
///                --filename_list DIR/train.txt; each split folder holds that split only).
///                Heads with any |angle| > 99° are left out (--max-abs-angle) and listed
///                in DIR/left_out.csv
///   fsanet-npz   DIR/train.npz, DIR/test.npz: image (N×size×size×3 uint8, BGR as
///                FSA-Net's own files, --channels; the face box grown by --margin per
///                side), pose (N×3 yaw, pitch, roll, degrees), channels ("BGR"/"RGB")
///
/// Images are copies (copy-on-write clones where the file system offers them),
/// never links unless --link asks: editing an exported image never touches the
/// release. The output is written into a temporary folder beside DIR and moved
/// into place at the end, never over a DIR that changed meanwhile. DIR inside
/// the release is refused (also with --force); an existing non-empty DIR needs
/// --force. Ctrl-C stops it and leaves nothing behind.
///
/// Exit code 0 when everything was written, 2 when the release cannot be read or
/// DIR cannot be written (nothing is left behind).
///
/// Examples:
///   bengal-hp export Bengal-HP_RU.zip --to table --format jsonl --out labels
///   bengal-hp export ~/data/Bengal-HP_RU --to imagefolder --out hf
///   bengal-hp export ~/data/Bengal-HP_RU --to 300w-lp --out w300lp
///   bengal-hp export Bengal-HP_RU.zip --to fsanet-npz --size 64 --out fsanet
#[derive(Debug, Args)]
#[command(verbatim_doc_comment)]
pub struct ExportArgs {
    /// The release: its root folder, the folder holding it, or the .zip.
    pub path: PathBuf,
    /// The layout to write.
    #[arg(long, value_enum)]
    pub to: ExportFormat,
    /// The output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The split(s) to export.
    #[arg(long, value_enum, default_value_t = SplitSel::All)]
    pub split: SplitSel,
    /// The table's file format (--to table only; default csv).
    #[arg(long, value_enum)]
    pub format: Option<TableFormat>,
    /// Negate these angles on the way out, e.g. pitch,roll (--to 300w-lp and
    /// fsanet-npz; see docs/conventions.md: none differ by default).
    #[arg(long, value_name = "AXES")]
    pub negate: Vec<Negate>,
    /// The side of the square crops in pixels (--to fsanet-npz only; default 64).
    #[arg(long, value_name = "PIXELS")]
    pub size: Option<u32>,
    /// How far the crop extends past the face box on each side, as a fraction of
    /// the box's width or height (--to fsanet-npz only; default 0.6, FSA-Net's `--ad`).
    #[arg(long, value_name = "FRACTION")]
    pub margin: Option<f64>,
    /// Link the images instead of copying them (--to imagefolder and 300w-lp,
    /// from a release folder). hard: no space used, but an in-place edit of an
    /// exported image (PIL's save, cv2.imwrite on its path) rewrites the
    /// release's image and puts its labels out of step. symlink: the same, and
    /// the export breaks when the release moves.
    #[arg(long, value_enum, value_name = "KIND")]
    pub link: Option<LinkMode>,
    /// Leave out heads with any |yaw|, |pitch| or |roll| above DEG degrees,
    /// listed in DIR/left_out.csv; "none" keeps every head. Default: 99 for
    /// --to 300w-lp (Hopenet bins over [-99, 99]; 6DRepNet and FSA-Net train
    /// on |angle| <= 99), none for the other formats.
    #[arg(long, value_name = "none|DEG")]
    pub max_abs_angle: Option<String>,
    /// The crops' channel order (--to fsanet-npz only; default bgr, what
    /// FSA-Net's own files, released models and demos use).
    #[arg(long, value_enum)]
    pub channels: Option<Channels>,
    /// Replace an existing non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub release: ReleaseArgs,
}

fn parse_bound(s: &str) -> Result<Option<f64>> {
    if s.trim().eq_ignore_ascii_case("none") {
        return Ok(None);
    }
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(Some(v)),
        _ => anyhow::bail!(
            "--max-abs-angle: {s:?} is neither \"none\" nor a number of degrees (0 or more)"
        ),
    }
}

pub fn run(a: ExportArgs) -> Result<ExitCode> {
    super::refuse_stdout_folder(&a.out, "export")?;
    let target = a.to.target(a.format.unwrap_or(TableFormat::Csv));
    if a.format.is_some() && a.to != ExportFormat::Table {
        anyhow::bail!("--format applies to --to table only");
    }
    if (a.size.is_some() || a.margin.is_some()) && a.to != ExportFormat::FsanetNpz {
        anyhow::bail!("--size and --margin apply to --to fsanet-npz only");
    }
    if a.channels.is_some() && a.to != ExportFormat::FsanetNpz {
        anyhow::bail!("--channels applies to --to fsanet-npz only");
    }
    if a.link.is_some() && !matches!(a.to, ExportFormat::W300lp | ExportFormat::Imagefolder) {
        anyhow::bail!("--link applies to --to imagefolder and 300w-lp only");
    }
    if !a.negate.is_empty() && !matches!(a.to, ExportFormat::W300lp | ExportFormat::FsanetNpz) {
        anyhow::bail!("--negate applies to --to 300w-lp and fsanet-npz only");
    }
    let defaults = ExportOptions::default();
    let options = ExportOptions {
        spelling: bengal_hp::error::hint::Spelling(Some(super::hint::flag_text)),
        target,
        splits: match a.split {
            SplitSel::Train => vec![Split::Train],
            SplitSel::Test => vec![Split::Test],
            SplitSel::All => Split::ALL.to_vec(),
        },
        force: a.force,
        negate: a
            .negate
            .iter()
            .fold(Negate::default(), |all, n| all.union(*n)),
        size: a.size.unwrap_or(defaults.size),
        margin: a.margin.unwrap_or(defaults.margin),
        link: a.link.unwrap_or_default(),
        max_abs_angle: match a.max_abs_angle.as_deref() {
            Some(s) => parse_bound(s)?,
            None => export::default_max_abs_angle(target),
        },
        channels: a.channels.unwrap_or_default(),
        // The token is the run's: set once Ctrl-C's hook is armed below.
        cancel: bengal_hp::output::Cancel::default(),
    };
    if options.link != LinkMode::Copy && !a.quiet {
        eprintln!(
            "note: --link: the exported images are the release's files; an in-place edit of \
             one rewrites the release"
        );
    }
    let release = a.release.open(&a.path)?;
    // Ctrl-C stops the export; the staged output is then removed.
    let interrupt = super::interrupt::Interrupt::arm();
    let options = ExportOptions {
        cancel: interrupt.cancel(),
        ..options
    };
    let bar = progress_bar(a.quiet, "exporting");
    let result = export::export(&release, &a.out, &options, &bar);
    drop(interrupt);
    bar.finish();
    let s = result?;
    super::print_summary(Some(&s.result_line()), &s, a.quiet);
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_bounds_parse() {
        assert_eq!(parse_bound("none").unwrap(), None);
        assert_eq!(parse_bound("99").unwrap(), Some(99.0));
        assert_eq!(parse_bound("90.5").unwrap(), Some(90.5));
        assert!(parse_bound("-1").is_err());
        assert!(parse_bound("nan").is_err());
    }
}
