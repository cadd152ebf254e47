//! `bengal-hp show`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::Split;
use clap::Args;

use super::ReleaseArgs;

/// Draw a head image with its annotation and pose axis, or a contact sheet of several.
///
/// Draws a head image as the release's demo.py does: the 68 landmarks (cyan), the
/// face box (yellow) and the 3D pose axis of the stored angles (x red, y green,
/// z blue), with pitch, yaw and roll written on the image. --derived re-derives
/// the pose from the landmarks with the paper's Stage 1 pipeline and draws its
/// axis beside the stored one (dashed), with its values.
///
/// IMAGE is a head image's file name (directories and the extension may be left
/// out), looked up in both splits; --split chooses when both have it.
///
/// --grid N draws a contact sheet of N samples instead, chosen by --filter:
///   yaw:LO:HI      stored yaw in [LO, HI) (an end may be empty: yaw:60: or yaw::-60),
///                  a random choice with --seed, sorted by yaw
///   disagreement   the largest differences between stored and re-derived pose
///                  (the wrapped difference, largest over the three axes)
///   random         a random choice with --seed
///
/// A crop smaller than 512 pixels is scaled up first so the values fit (--upscale PX
/// sets the size, --no-upscale keeps the image's own); --dpi 300 triples the default
/// sizes for a paper. Text is shaped, so Bengali file names render.
///
/// The PNG is written atomically and an existing file is kept unless --force;
/// the samples on the sheet are listed on stderr.
///
/// Examples:
///   bengal-hp show Bengal-HP_RU.zip Baul_singer_at_Kushtia_0.jpg --out baul.png
///   bengal-hp show Bengal-HP_RU Baul_singer_at_Kushtia_0 --derived --out baul.png
///   bengal-hp show Bengal-HP_RU --grid 36 --filter yaw:60: --seed 3 --out profiles.png
///   bengal-hp show Bengal-HP_RU --grid 24 --filter disagreement --out audit.png
#[derive(Debug, Args)]
#[command(verbatim_doc_comment)]
pub struct ShowArgs {
    /// The release: its folder or the .zip.
    pub path: PathBuf,
    /// The head image (not with --grid).
    #[arg(required_unless_present = "grid", conflicts_with = "grid")]
    pub image: Option<String>,
    /// The PNG file to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Also draw the pose re-derived from the landmarks.
    #[arg(long)]
    pub derived: bool,
    /// Only look in this split (train or test).
    #[arg(long, value_name = "SPLIT")]
    pub split: Option<Split>,
    /// Draw a contact sheet of N samples.
    #[arg(long, value_name = "N")]
    pub grid: Option<usize>,
    /// How --grid chooses: yaw:LO:HI, disagreement or random (the default).
    #[arg(long, value_name = "FILTER")]
    pub filter: Option<String>,
    /// Seed of the random choices.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Columns of the contact sheet (default: a near-square grid).
    #[arg(long = "columns", value_name = "N")]
    pub sheet_columns: Option<usize>,
    /// Tile side of the contact sheet, pixels (default 256 at 100 dpi).
    #[arg(long, value_name = "PX")]
    pub tile: Option<u32>,
    /// Scale a smaller image up so its longer side is PX before drawing (default 512 at
    /// 100 dpi, so that the values and the legend fit on a small crop; not with --grid,
    /// whose tiles are drawn at --tile size).
    #[arg(long, value_name = "PX", conflicts_with = "grid")]
    pub upscale: Option<u32>,
    /// Draw at the image's own size, however small (no default upscale).
    #[arg(long, conflicts_with_all = ["grid", "upscale"])]
    pub no_upscale: bool,
    #[command(flatten)]
    pub dpi: super::DpiArg,
    /// Overwrite FILE.png if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub release: ReleaseArgs,
}

#[cfg(not(feature = "plot"))]
pub fn run(_a: ShowArgs) -> Result<ExitCode> {
    anyhow::bail!(
        "show needs the `plot` feature; this bengal-hp was built without it \
         (rebuild with `cargo install bengal-hp --features plot`)"
    )
}

#[cfg(feature = "plot")]
pub fn run(a: ShowArgs) -> Result<ExitCode> {
    use bengal_hp::commands::verify::plausible::{checked, OnMisread};
    use bengal_hp::figures::overlay::{png_bytes_dpi, save_png_dpi, MAX_TILE_PX};
    use bengal_hp::figures::show::{
        find_image, show_grid, show_sample, GridFilter, GridOptions, DEFAULT_MIN_SIDE, MAX_UPSCALE,
    };

    let to_stdout = super::is_stdout(&a.out);
    if to_stdout && std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        anyhow::bail!(
            "--out -: standard output is a terminal, and a PNG would print there as binary; \
             redirect it (--out - > sheet.png) or name a file"
        );
    }
    if !to_stdout
        && !a
            .out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        anyhow::bail!(
            "--out {}: the picture is a PNG; name it *.png",
            a.out.display()
        );
    }
    if !to_stdout && !a.force && super::exists_as_file(&a.out) {
        anyhow::bail!(
            "{}: already exists; not overwritten (pass --force to overwrite)",
            a.out.display()
        );
    }
    if a.grid.is_none() && (a.filter.is_some() || a.sheet_columns.is_some() || a.tile.is_some()) {
        anyhow::bail!("--filter, --columns and --tile go with --grid N");
    }
    let dpi = a.dpi.dpi;
    // A default length of `px` at 100 dpi, at the resolution asked for.
    let scaled = |px: u32| (u64::from(px) * u64::from(dpi) / 100) as u32;
    let filter_text = a.filter.as_deref().unwrap_or("random");
    let filter: GridFilter = filter_text.parse().map_err(anyhow::Error::msg)?;
    let release = a.release.open(&a.path)?;
    super::refuse_outputs_in(
        &release,
        &a.path,
        &[Some(a.out.as_path()).filter(|_| !to_stdout)],
    )?;
    // The picture to `--out` (a file, or standard output for `-`).
    let save = |picture: &image::RgbImage| -> Result<()> {
        if to_stdout {
            let bytes = png_bytes_dpi(picture, "standard output", Some(dpi))?;
            super::write_output_or_stdout(&a.out, &bytes, a.force)?;
        } else {
            save_png_dpi(picture, &a.out, a.force, Some(dpi))?;
        }
        Ok(())
    };
    let schema = release.detect_schema()?;
    // Drawn whatever the findings say (printed first, before any error).
    let misread = match (a.grid, &a.image) {
        (Some(n), _) => {
            let opts = GridOptions {
                n,
                filter,
                seed: a.seed,
                split: a.split,
                derived: a.derived,
                columns: a.sheet_columns,
                tile_px: a.tile.unwrap_or_else(|| scaled(256).min(MAX_TILE_PX)),
            };
            let checked = checked(&release, &schema, OnMisread::Run, || {
                let bar = super::progress_bar(a.quiet, "choosing");
                let grid = show_grid(&release, &schema, &opts, &bar);
                bar.finish();
                grid
            });
            let misread = super::print_findings(&checked.findings, a.quiet);
            let grid = super::ran(checked.ran)?;
            if grid.tiles.is_empty() {
                anyhow::bail!("no sample matches --filter {filter_text}");
            }
            save(&grid.picture)?;
            let summary = grid.summary(&a.out.display().to_string(), n, &filter);
            super::print_summary(None, &summary, a.quiet);
            misread
        }
        (None, Some(name)) => {
            let min_side = if a.no_upscale {
                1
            } else {
                a.upscale
                    .unwrap_or_else(|| scaled(DEFAULT_MIN_SIDE).min(MAX_UPSCALE))
            };
            let checked = checked(&release, &schema, OnMisread::Run, || {
                let (split, image) = find_image(&release, name, a.split)?;
                show_sample(&release, &schema, split, &image, a.derived, Some(min_side))
            });
            let misread = super::print_findings(&checked.findings, a.quiet);
            let shown = super::ran(checked.ran)?;
            save(&shown.picture)?;
            super::print_summary(None, &shown.summary(&a.out.display().to_string()), a.quiet);
            misread
        }
        (None, None) => {
            // The findings first, as for a picture.
            let checked = checked(&release, &schema, OnMisread::Run, || Ok(()));
            super::print_findings(&checked.findings, a.quiet);
            anyhow::bail!("give an IMAGE or --grid N")
        }
    };
    // Drawn, but from annotations that look misread: the pose axes are not to be trusted.
    Ok(if misread {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
