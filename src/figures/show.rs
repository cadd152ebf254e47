//! The pictures behind `bengal-hp show`: one head image with its annotation
//! drawn on it (what the release's demo.py does), or a contact sheet of several
//! chosen by a filter, for a quick visual audit.
//!
//! This module reads the release and picks the samples; the drawing is
//! [`crate::figures::overlay`]'s.

use image::RgbImage;
use rayon::prelude::*;
use serde::Serialize;

use crate::commands::stats::select::{in_yaw_bin, largest, random_sample};
use crate::error::hint::{Hint, Text};
use crate::error::{Error, FilterError, Refusal, Result};
use crate::figures::overlay::{draw_annotation, Sheet, MAX_TILE_PX};
use crate::pnp::{derive_from_annotation, Derivation, DeriveOptions, PointSet};
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::{Annotation, Split};
use crate::vocab::names::basename;
use crate::vocab::pose::{angular_distance, EulerAngles};

/// Finds a head image by file name in either split (or in `split` only).
///
/// `name` may carry directories (they are ignored) and may leave out the
/// extension. A name found in both splits is an error listing both; pass
/// `split` to choose.
pub fn find_image(release: &Release, name: &str, split: Option<Split>) -> Result<(Split, String)> {
    let base = basename(name);
    let splits: Vec<Split> = match split {
        Some(s) => vec![s],
        None => Split::ALL.to_vec(),
    };
    let mut hits: Vec<(Split, String)> = release
        .heads_named(name, &splits)
        .into_iter()
        .map(|(s, i)| (s, i.to_string()))
        .collect();
    match hits.len() {
        1 => Ok(hits.remove(0)),
        0 => Err(crate::error::OptionError::NoImage {
            location: release.location().to_string(),
            name: base.to_string(),
            folders: splits
                .iter()
                .map(|s| crate::release::layout::images_dir(*s).to_string())
                .collect(),
        }
        .into()),
        _ => {
            let hint = Hint::Split(Split::ALL.to_vec());
            let text = Text::new(format!(
                "{}: the name {base:?} is ambiguous; it matches {}",
                release.location(),
                hits.iter()
                    .map(|(s, i)| release.image_path(*s, i))
                    .collect::<Vec<_>>()
                    .join(" and ")
            ))
            .clause(" (pass ", hint.clone(), ")");
            Err(refused(Refusal::AmbiguousName).advised(hint, text))
        }
    }
}

/// An [`Error::Refused`] of `kind`, its message to come from its text.
fn refused(kind: Refusal) -> Error {
    Error::Refused {
        kind,
        message: String::new(),
    }
}

/// Decodes a head image to RGB through [`Release::load_image`]: images over
/// the release's `max_image_pixels` limit are refused from their header before
/// decoding, and a truncated JPEG is an error rather than a grey-filled image.
pub(crate) fn decode_image(release: &Release, split: Split, image: &str) -> Result<RgbImage> {
    // into_rgb8: a JPEG decodes to RGB already, and is not copied again.
    Ok(release.load_image(split, image)?.into_rgb8())
}

/// The paper's Stage 1 pipeline on the stored landmarks of an image of `w` × `h`.
pub fn derive(
    ann: &Annotation,
    w: u32,
    h: u32,
) -> std::result::Result<Derivation, crate::vocab::PnpError> {
    derive_from_annotation(ann, PointSet::Landmarks, w, h, &DeriveOptions::default())
}

/// The largest wrapped difference over the three axes, degrees.
pub fn disagreement(stored: &EulerAngles, derived: &EulerAngles) -> f64 {
    angular_distance(stored.pitch, derived.pitch)
        .max(angular_distance(stored.yaw, derived.yaw))
        .max(angular_distance(stored.roll, derived.roll))
}

/// Scales a picture and its annotation up so that the longer side is `target`
/// pixels (pictures already that large are returned as they are), so that the
/// drawing is done at the size it is looked at. The pose does not change with the
/// scale (the camera's focal length scales with the image), so derive first.
pub fn upscale(img: &RgbImage, ann: &Annotation, target: u32) -> (RgbImage, Annotation) {
    let side = img.width().max(img.height());
    if side == 0 || side >= target {
        return (img.clone(), ann.clone());
    }
    fit(img, ann, target)
}

/// Scales a picture and its annotation, up or down, so that the longer side is
/// `target` pixels: what a contact sheet's tile is drawn at. Scaling down uses
/// a fast area average ([`image::imageops::thumbnail`]), scaling up Catmull-Rom.
pub fn fit(img: &RgbImage, ann: &Annotation, target: u32) -> (RgbImage, Annotation) {
    let (w, h) = img.dimensions();
    let side = w.max(h);
    if side == 0 || side == target || target == 0 {
        return (img.clone(), ann.clone());
    }
    let k = f64::from(target) / f64::from(side);
    let (nw, nh) = (
        ((f64::from(w) * k).round() as u32).clamp(1, target),
        ((f64::from(h) * k).round() as u32).clamp(1, target),
    );
    let big = if side > target {
        image::imageops::thumbnail(img, nw, nh)
    } else {
        image::imageops::resize(img, nw, nh, image::imageops::FilterType::CatmullRom)
    };
    let (kx, ky) = (f64::from(nw) / f64::from(w), f64::from(nh) / f64::from(h));
    let pt = |p: &[f64; 3]| [p[0] * kx, p[1] * ky, p[2] * kx];
    let mut a = ann.clone();
    a.landmarks = ann.landmarks.iter().map(pt).collect();
    a.mesh = ann.mesh.as_ref().map(|m| m.iter().map(pt).collect());
    a.bbox = ann.bbox.map(|b| crate::sample::BBox {
        x1: b.x1 * kx,
        y1: b.y1 * ky,
        x2: b.x2 * kx,
        y2: b.y2 * ky,
    });
    (big, a)
}

/// The largest side [`show_sample`] scales an image up to.
pub const MAX_UPSCALE: u32 = 4096;

/// The longer side [`show_sample`] scales a smaller image up to by default:
/// room for the values and the legend at a legible size (a crop of 81 × 100
/// would cut them off).
pub const DEFAULT_MIN_SIDE: u32 = 512;

/// One drawn sample.
#[derive(Debug, Clone)]
pub struct Shown {
    /// The split.
    pub split: Split,
    /// The image file name.
    pub image: String,
    /// The picture.
    pub picture: RgbImage,
    /// The stored pose, when the annotation has one.
    pub stored: Option<EulerAngles>,
    /// The re-derived pose (when asked for), or why it failed.
    pub derived: Option<std::result::Result<EulerAngles, crate::vocab::PnpError>>,
}

/// Draws one head image with its landmarks, box and stored pose axis; with
/// `derived`, the re-derived pose's axis too (dashed) and its values. An image
/// whose longer side is under `min_side` (default [`DEFAULT_MIN_SIDE`]) is
/// scaled up first (see [`upscale`]); `Some(1)` draws at the image's own size.
pub fn show_sample(
    release: &Release,
    schema: &Schema,
    split: Split,
    image: &str,
    derived: bool,
    min_side: Option<u32>,
) -> Result<Shown> {
    if let Some(t) = min_side.filter(|t| *t == 0 || *t > MAX_UPSCALE) {
        let text = Text::default()
            .named(Hint::Upscale, "the upscaled side")
            .plain(format!(" takes 1 to {MAX_UPSCALE} pixels, got {t}"));
        return Err(refused(Refusal::Upscale).advised(Hint::Upscale, text));
    }
    let sample = release.sample(split, image, schema)?;
    let img = decode_image(release, split, image)?;
    let (w, h) = img.dimensions();
    let ann = &sample.annotation;
    let d = derived.then(|| derive(ann, w, h).map(|d| d.angles));
    let (img, drawn) = upscale(&img, ann, min_side.unwrap_or(DEFAULT_MIN_SIDE));
    let picture = draw_annotation(&img, &drawn, ann.pose, d.clone().and_then(|r| r.ok()));
    Ok(Shown {
        split,
        image: image.to_string(),
        picture,
        stored: ann.pose,
        derived: d,
    })
}

/// How a contact sheet picks its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GridFilter {
    /// A seeded random choice among the samples whose stored yaw is in `[lo, hi)`.
    Yaw {
        /// Lower end, `None` for open.
        lo: Option<f64>,
        /// Upper end, `None` for open.
        hi: Option<f64>,
    },
    /// The largest disagreements between stored and re-derived pose.
    Disagreement,
    /// A seeded random choice among all samples.
    Random,
}

impl std::str::FromStr for GridFilter {
    type Err = FilterError;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        match t.as_str() {
            "disagreement" => return Ok(GridFilter::Disagreement),
            "random" => return Ok(GridFilter::Random),
            _ => {}
        }
        let bad = || FilterError::UnknownGrid {
            filter: s.to_string(),
        };
        let rest = t.strip_prefix("yaw:").ok_or_else(bad)?;
        let (lo, hi) = rest.split_once(':').ok_or_else(bad)?;
        let num = |v: &str| -> std::result::Result<Option<f64>, FilterError> {
            if v.trim().is_empty() {
                return Ok(None);
            }
            match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(Some(x)),
                _ => Err(FilterError::NotDegrees {
                    filter: s.to_string(),
                    value: v.to_string(),
                }),
            }
        };
        let (lo, hi) = (num(lo)?, num(hi)?);
        if let (Some(a), Some(b)) = (lo, hi) {
            if a >= b {
                return Err(FilterError::Order {
                    filter: s.to_string(),
                });
            }
        }
        Ok(GridFilter::Yaw { lo, hi })
    }
}

/// Options of [`show_grid`].
#[derive(Debug, Clone, PartialEq)]
pub struct GridOptions {
    /// How many samples (at most; fewer when fewer match).
    pub n: usize,
    /// How they are chosen.
    pub filter: GridFilter,
    /// Seed of the random choices.
    pub seed: u64,
    /// Only this split; `None` for both.
    pub split: Option<Split>,
    /// Draw the re-derived pose too (always on for [`GridFilter::Disagreement`]).
    pub derived: bool,
    /// Columns; `None` for a near-square grid.
    pub columns: Option<usize>,
    /// Tile side, pixels.
    pub tile_px: u32,
}

/// The most tiles one contact sheet takes.
pub(crate) const MAX_GRID: usize = 400;

/// One tile of a contact sheet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tile {
    /// The split.
    pub split: Split,
    /// The image file name.
    pub image: String,
    /// The stored pose.
    pub stored: Option<EulerAngles>,
    /// The disagreement (degrees) for [`GridFilter::Disagreement`].
    pub disagreement: Option<f64>,
}

/// A contact sheet and what is on it.
#[derive(Debug, Clone)]
pub struct Grid {
    /// The picture.
    pub picture: RgbImage,
    /// The tiles, in sheet order (left to right, top to bottom).
    pub tiles: Vec<Tile>,
    /// Samples that matched nothing because their annotation (or, for
    /// disagreement, the pipeline) failed.
    pub skipped: usize,
}

/// One candidate for a contact sheet: only what choosing needs (the pose, the
/// score), not the annotation, so that a release of 12,894 samples costs a few
/// hundred kilobytes here; the chosen ones are read again to be drawn.
struct Candidate {
    split: Split,
    image: String,
    pose: Option<EulerAngles>,
    score: Option<f64>,
}

/// Bytes a decoded tile image holds (RGB) from its decode until it is scaled
/// to its tile: charged to the run's budget ([`crate::release::limits::Budget`],
/// [`crate::release::limits::Limits::max_decode_bytes`]) beside the decode itself.
fn held_rgb_bytes(w: u32, h: u32) -> u64 {
    u64::from(w) * u64::from(h) * 3
}

/// Picks samples by `opts.filter` and lays them out as a contact sheet.
/// `progress` is told the number of samples and counts each examined (from any
/// thread).
///
/// Memory stays bounded by the sheet, not the release: choosing keeps each
/// sample's pose and score only, and each chosen image is decoded, scaled to
/// the tile, drawn, placed on the sheet and dropped before the next: each
/// image, from before its decode until its tile is made, holds its share of
/// the run's one budget (the release's [`crate::release::limits::Budget`]), so the
/// threads drawing tiles and everything else the run reads share one bound.
pub fn show_grid(
    release: &Release,
    schema: &Schema,
    opts: &GridOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<Grid> {
    if opts.n == 0 || opts.n > MAX_GRID {
        let text = Text::default()
            .named(Hint::Grid, "a grid")
            .plain(format!(" takes 1 to {MAX_GRID} samples, got {}", opts.n));
        return Err(refused(Refusal::Grid).advised(Hint::Grid, text));
    }
    let splits: Vec<Split> = match opts.split {
        Some(s) => vec![s],
        None => Split::ALL.to_vec(),
    };
    let work: Vec<(Split, &str)> = release.images_of(&splits).collect();
    progress.total(work.len() as u64);
    let want_score = opts.filter == GridFilter::Disagreement;
    let cands: Vec<Candidate> = work
        .par_iter()
        .map(|&(split, image)| {
            let ann = release
                .sample(split, image, schema)
                .ok()
                .map(|s| s.annotation);
            let score = match (&ann, want_score) {
                (Some(a), true) => a.pose.and_then(|stored| {
                    let (w, h) = release.image_size(split, image).ok()?;
                    let d = derive(a, w, h).ok()?;
                    Some(disagreement(&stored, &d.angles))
                }),
                _ => None,
            };
            progress.inc(1);
            Candidate {
                split,
                image: image.to_string(),
                pose: ann.and_then(|a| a.pose),
                score,
            }
        })
        .collect();
    let usable = |c: &Candidate| {
        if want_score {
            c.score.is_some()
        } else {
            c.pose.is_some()
        }
    };
    let skipped = cands.iter().filter(|c| !usable(c)).count();
    let chosen: Vec<usize> = match opts.filter {
        GridFilter::Disagreement => {
            let scores: Vec<Option<f64>> = cands.iter().map(|c| c.score).collect();
            largest(&scores, opts.n)
        }
        GridFilter::Random => {
            let all: Vec<usize> = (0..cands.len()).filter(|&i| usable(&cands[i])).collect();
            random_sample(&all, opts.n, opts.seed)
        }
        GridFilter::Yaw { lo, hi } => {
            let poses: Vec<Option<EulerAngles>> = cands.iter().map(|c| c.pose).collect();
            let mut picked = random_sample(&in_yaw_bin(&poses, lo, hi), opts.n, opts.seed);
            picked.sort_by(|&a, &b| {
                let y = |i: usize| poses[i].map(|p| p.yaw).unwrap_or(f64::NAN);
                y(a).total_cmp(&y(b)).then(a.cmp(&b))
            });
            picked
        }
    };
    let derived = opts.derived || want_score;
    let captions: Vec<String> = chosen
        .iter()
        .map(|&i| {
            let c = &cands[i];
            match (c.score, c.pose) {
                (Some(s), _) => format!("Δ{s:.1}° {}", c.image),
                (None, Some(p)) => format!("yaw {:.1} {}", p.yaw, c.image),
                (None, None) => c.image.clone(),
            }
        })
        .collect();
    let columns = opts
        .columns
        .unwrap_or_else(|| ((chosen.len().max(1) as f64).sqrt().ceil()) as usize);
    let tile = opts.tile_px.clamp(16, MAX_TILE_PX);
    let sheet = std::sync::Mutex::new(Sheet::new(&captions, columns, tile));
    chosen
        .par_iter()
        .enumerate()
        .try_for_each(|(k, &i)| -> Result<()> {
            let c = &cands[i];
            let (w, h) = release.image_size(c.split, &c.image)?;
            let permit = release.budget().reserve(held_rgb_bytes(w, h));
            let ann = release
                .sample(c.split, &c.image, schema)
                .map(|s| s.annotation)
                .unwrap_or_default();
            let img = decode_image(release, c.split, &c.image)?;
            let (w, h) = img.dimensions();
            let d = derived
                .then(|| derive(&ann, w, h).ok().map(|d| d.angles))
                .flatten();
            let (small, scaled) = fit(&img, &ann, tile);
            drop(img);
            drop(permit);
            let drawn = draw_annotation(&small, &scaled, ann.pose, d);
            sheet
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .place(k, &drawn);
            Ok(())
        })?;
    let picture = sheet
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .finish();
    let tiles = chosen
        .iter()
        .map(|&i| {
            let c = &cands[i];
            Tile {
                split: c.split,
                image: c.image.clone(),
                stored: c.pose,
                disagreement: c.score,
            }
        })
        .collect();
    Ok(Grid {
        picture,
        tiles,
        skipped,
    })
}

/// What `show` drew one sample into, as a report: its note is the line the
/// CLI prints on stderr (the stored pose, and the re-derived one when asked).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleSummary {
    /// Where the picture was written.
    pub out: String,
    /// The split.
    pub split: Split,
    /// The image file name.
    pub image: String,
    /// The stored pose, when the annotation has one.
    pub stored: Option<EulerAngles>,
    /// The re-derived pose, when asked for and the pipeline ran.
    pub derived: Option<EulerAngles>,
    /// Why the pipeline failed, when asked for and it did.
    pub derived_error: Option<String>,
}

impl Shown {
    /// The summary of this picture, written to `out`.
    pub fn summary(&self, out: &str) -> SampleSummary {
        let (derived, derived_error) = match &self.derived {
            Some(Ok(p)) => (Some(*p), None),
            Some(Err(e)) => (None, Some(e.to_string())),
            None => (None, None),
        };
        SampleSummary {
            out: out.to_string(),
            split: self.split,
            image: self.image.clone(),
            stored: self.stored,
            derived,
            derived_error,
        }
    }
}

/// Pitch, yaw and roll to two decimals, as `show` writes them.
fn pose_text(p: &EulerAngles) -> String {
    format!("pitch {:.2}, yaw {:.2}, roll {:.2}", p.pitch, p.yaw, p.roll)
}

impl crate::render::Report for SampleSummary {
    fn tables(&self) -> Vec<crate::render::Table> {
        let mut t = crate::render::TableData::new(
            Some("Drawn"),
            ["split", "image", "pose", "pitch", "yaw", "roll"],
        )
        .named("poses");
        let mut row = |what: &str, p: Option<&EulerAngles>| {
            let v =
                |f: fn(&EulerAngles) -> f64| p.map_or(String::new(), |p| crate::render::num(f(p)));
            t.push([
                self.split.to_string(),
                self.image.clone(),
                what.to_string(),
                v(|p| p.pitch),
                v(|p| p.yaw),
                v(|p| p.roll),
            ]);
        };
        row("stored", self.stored.as_ref());
        if self.derived.is_some() || self.derived_error.is_some() {
            row("derived", self.derived.as_ref());
        }
        vec![t.into()]
    }

    fn notes(&self) -> Vec<String> {
        let stored = self
            .stored
            .as_ref()
            .map(pose_text)
            .unwrap_or_else(|| "no stored pose".into());
        let mut notes = vec![format!(
            "wrote {} ({}/{}; stored {stored})",
            self.out, self.split, self.image
        )];
        match (&self.derived, &self.derived_error) {
            (Some(p), _) => notes.push(format!("derived {}", pose_text(p))),
            (None, Some(e)) => notes.push(format!("derived: the pipeline failed: {e}")),
            (None, None) => {}
        }
        notes
    }
}

/// What `show --grid` drew, as a report: its notes are the lines the CLI prints
/// on stderr (the sheet, then one line per tile).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridSummary {
    /// Where the sheet was written.
    pub out: String,
    /// The sheet's width and height, pixels.
    pub size: (u32, u32),
    /// How many samples were asked for.
    pub asked: usize,
    /// The filter chose by disagreement.
    pub by_disagreement: bool,
    /// The tiles, in sheet order.
    pub tiles: Vec<Tile>,
    /// Samples that were not candidates (no usable annotation, or derivation).
    pub skipped: usize,
}

impl Grid {
    /// The summary of this sheet, written to `out`, `asked` samples chosen by `filter`.
    pub fn summary(&self, out: &str, asked: usize, filter: &GridFilter) -> GridSummary {
        GridSummary {
            out: out.to_string(),
            size: self.picture.dimensions(),
            asked,
            by_disagreement: *filter == GridFilter::Disagreement,
            tiles: self.tiles.clone(),
            skipped: self.skipped,
        }
    }
}

impl crate::render::Report for GridSummary {
    fn tables(&self) -> Vec<crate::render::Table> {
        let mut t =
            crate::render::TableData::new(Some("Tiles"), ["split", "image", "yaw", "disagreement"])
                .named("tiles");
        for tile in &self.tiles {
            t.push([
                tile.split.to_string(),
                tile.image.clone(),
                tile.stored
                    .map_or(String::new(), |p| crate::render::num(p.yaw)),
                tile.disagreement.map_or(String::new(), crate::render::num),
            ]);
        }
        vec![t.into()]
    }

    fn notes(&self) -> Vec<String> {
        let (w, h) = self.size;
        let skipped = if self.skipped > 0 {
            format!(
                "; {} without a usable annotation{} were not candidates",
                self.skipped,
                if self.by_disagreement {
                    " or derivation"
                } else {
                    ""
                }
            )
        } else {
            String::new()
        };
        let mut notes = vec![format!(
            "wrote {} ({w} × {h}): {} of {} samples{skipped}",
            self.out,
            self.tiles.len(),
            self.asked
        )];
        for t in &self.tiles {
            let value = match (t.disagreement, t.stored) {
                (Some(d), _) => format!("disagreement {d:.3}°"),
                (None, Some(p)) => format!("yaw {:.3}", p.yaw),
                (None, None) => String::new(),
            };
            notes.push(format!("  {}/{}  {value}", t.split, t.image));
        }
        notes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_parse() {
        assert_eq!(
            "yaw:45:90".parse::<GridFilter>(),
            Ok(GridFilter::Yaw {
                lo: Some(45.0),
                hi: Some(90.0)
            })
        );
        assert_eq!(
            "YAW::-60".parse::<GridFilter>(),
            Ok(GridFilter::Yaw {
                lo: None,
                hi: Some(-60.0)
            })
        );
        assert_eq!(
            "disagreement".parse::<GridFilter>(),
            Ok(GridFilter::Disagreement)
        );
        assert_eq!("random".parse::<GridFilter>(), Ok(GridFilter::Random));
        for bad in [
            "yaw",
            "yaw:1",
            "yaw:9:3",
            "yaw:a:3",
            "yaw:nan:1",
            "pitch:1:2",
            "",
        ] {
            assert!(bad.parse::<GridFilter>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_grids_tiles_are_held_in_the_runs_one_budget() {
        // One thread, so that the peak is one image's: its decoded RGB held
        // until the tile is made, beside the decode's own share and the
        // file's bytes. Before, the tiles had a pixel count of their own and
        // the run's budget saw only the decode (at most bytes + 4·w·h here).
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini");
        let release = Release::open(root).unwrap();
        let schema = release.detect_schema().unwrap();
        let opts = GridOptions {
            n: 6,
            filter: GridFilter::Random,
            seed: 3,
            split: None,
            derived: false,
            columns: None,
            tile_px: 64,
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let grid = pool
            .install(|| {
                show_grid(
                    &release,
                    &schema,
                    &opts,
                    &crate::vocab::progress::NoProgress,
                )
            })
            .unwrap();
        assert_eq!(grid.tiles.len(), 6);
        let peak = release.budget().peak();
        let largest = grid
            .tiles
            .iter()
            .map(|t| {
                let bytes = release
                    .read(&release.image_path(t.split, &t.image))
                    .unwrap();
                let (w, h) = release.image_size(t.split, &t.image).unwrap();
                let format = image::guess_format(&bytes).ok();
                held_rgb_bytes(w, h) + crate::release::image_io::decode_cost(format, w, h)
            })
            .max()
            .unwrap();
        assert!(peak >= largest, "peak {peak} < {largest}");
        assert!(peak <= release.options().limits.max_decode_bytes, "{peak}");
        assert_eq!(release.budget().held(), 0);
    }

    #[test]
    fn fit_scales_both_ways_with_the_annotation() {
        let img = RgbImage::new(400, 200);
        let ann = Annotation {
            landmarks: vec![[200.0, 100.0, 1.0]],
            ..Default::default()
        };
        let (small, a) = fit(&img, &ann, 100);
        assert_eq!(small.dimensions(), (100, 50));
        assert_eq!(a.landmarks[0], [50.0, 25.0, 0.25]);
        let (big, a) = fit(&img, &ann, 800);
        assert_eq!(big.dimensions(), (800, 400));
        assert_eq!(a.landmarks[0], [400.0, 200.0, 2.0]);
        // upscale leaves a large image alone.
        assert_eq!(upscale(&img, &ann, 100).0.dimensions(), (400, 200));
    }

    #[test]
    fn disagreement_wraps() {
        let a = EulerAngles::new(0.0, 179.0, 1.0);
        let b = EulerAngles::new(3.0, -179.0, 0.0);
        assert_eq!(disagreement(&a, &b), 3.0);
        let c = EulerAngles::new(0.0, 170.0, 0.0);
        assert!((disagreement(&c, &b) - 11.0).abs() < 1e-12);
    }
}
