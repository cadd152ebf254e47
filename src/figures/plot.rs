//! Figures of a [`StatsReport`] as PNG and SVG: a histogram per angle with
//! train and test overlaid, a yaw × pitch heatmap and the uploaders with most
//! images. Rendered headless with plotters on a bitmap backend whose text path is
//! replaced (`Shaping`): every caption, label, legend and uploader name is shaped
//! and drawn by [`super::text`] with the embedded Noto Sans and Noto Sans Bengali,
//! so Bengali names render. No system font is needed. SVG files name the families
//! ([`super::text::FAMILIES`]) and leave shaping to the viewer.
//!
//! PNG figures are drawn at a resolution ([`FigureOptions::dpi`], 100 by default:
//! the pixel sizes below; 300 for a paper triples every length, text and line
//! included) and record it in a `pHYs` chunk. SVG is the same at any resolution.
//!
//! Files are written atomically (a temporary file in the same folder, then a
//! rename or hard link) and an existing file is never replaced unless `force`.
//!
//! (About 1,190 lines besides its tests: every stats and eval figure shares the
//! shaped-text backend, the palette and the axes code defined here; splitting the
//! figures apart would export those internals. A split is the next step if a
//! figure is added.)

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::commands::stats::{AngleStats, Bin, SplitStats, StatsReport};
use crate::error::hint::Hint;
use crate::error::{Error, Result};

use super::text::{self, Align, VAlign};

/// The font family the embedded Noto Sans is registered under with plotters; SVG
/// files name it as their `font-family`.
pub(crate) const FONT: &str = text::FAMILIES;

/// Colour of the training split.
pub(crate) const TRAIN_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Colour of the test split.
pub(crate) const TEST_COLOR: RGBColor = RGBColor(230, 110, 10);

/// Registers the embedded font with plotters (once per process).
pub(crate) fn ensure_font() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        register_font(FONT, FontStyle::Normal, text::LATIN_FONT).is_ok() && text::available()
    });
    if ok {
        Ok(())
    } else {
        Err(crate::error::InternalError::Font.into())
    }
}

/// One figure's pixel size at 100 dpi.
const HIST_SIZE: (u32, u32) = (820, 500);
const HEAT_SIZE: (u32, u32) = (820, 760);
const UPLOADER_SIZE: (u32, u32) = (1160, 540);

/// The resolution the pixel sizes of the figures are given at.
pub(crate) const BASE_DPI: u32 = 100;
/// The resolutions [`FigureOptions::dpi`] takes.
pub(crate) const DPI_RANGE: std::ops::RangeInclusive<u32> = 50..=600;

/// How PNG figures are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FigureOptions {
    /// Dots per inch: 100 gives the figures' nominal pixel size, 300 is print
    /// quality (three times as many pixels each way, text and lines scaled with
    /// them). Recorded in the PNG's `pHYs` chunk.
    pub dpi: u32,
}

impl Default for FigureOptions {
    fn default() -> Self {
        FigureOptions { dpi: BASE_DPI }
    }
}

impl FigureOptions {
    /// The options, or an [`Error::Refused`] ([`crate::error::Refusal::Dpi`]) when `dpi` is outside [`DPI_RANGE`].
    pub fn new(dpi: u32) -> Result<Self> {
        if DPI_RANGE.contains(&dpi) {
            Ok(FigureOptions { dpi })
        } else {
            Err(Error::Refused {
                kind: crate::error::Refusal::Dpi,
                message: String::new(),
            }
            .advised(
                Hint::Dpi,
                crate::error::hint::Text::new(format!(
                    "a figure resolution of {dpi} dpi is outside {}..={}",
                    DPI_RANGE.start(),
                    DPI_RANGE.end()
                ))
                .clause(" (", Hint::Dpi, ")"),
            ))
        }
    }

    fn scale(&self) -> f64 {
        f64::from(self.dpi.clamp(*DPI_RANGE.start(), *DPI_RANGE.end())) / f64::from(BASE_DPI)
    }
}

/// A drawing backend's error (plotters', the PNG encoder's), kept as its own type.
#[derive(Debug)]
pub(crate) struct DrawError(Box<dyn std::error::Error + Send + Sync>);

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for DrawError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(self.0.as_ref())
    }
}

type DrawResult = std::result::Result<(), DrawError>;

/// A backend's error as a [`DrawError`]: plotters' are generic over the backend (not
/// `'static`), so their message is what is kept.
pub(crate) fn s<E: std::fmt::Display>(e: E) -> DrawError {
    DrawError(e.to_string().into())
}

/// How one figure is being drawn: lengths in the code are pixels at 100 dpi,
/// multiplied by `k` (the PNG's dpi / 100; SVG is drawn at 1).
#[derive(Debug, Clone, Copy)]
struct Ctx {
    k: f64,
}

impl Ctx {
    /// A length of `v` pixels at 100 dpi.
    fn u(&self, v: u32) -> u32 {
        ((f64::from(v) * self.k).round() as u32).max(1)
    }
    fn i(&self, v: i32) -> i32 {
        (f64::from(v) * self.k).round() as i32
    }
    fn f(&self, v: f64) -> f64 {
        v * self.k
    }
    fn size(&self, (w, h): (u32, u32)) -> (u32, u32) {
        (self.u(w), self.u(h))
    }
    /// A text label at `at` (pixels of the area it is drawn on), `px` pixels at 100 dpi.
    fn label(
        &self,
        text: impl Into<String>,
        at: (i32, i32),
        px: f64,
        color: RGBColor,
        (h, v): (Align, VAlign),
    ) -> Text<'static, (i32, i32), String> {
        let h = match h {
            Align::Left => HPos::Left,
            Align::Center => HPos::Center,
            Align::Right => HPos::Right,
        };
        let v = match v {
            VAlign::Top => VPos::Top,
            VAlign::Middle => VPos::Center,
            VAlign::Bottom => VPos::Bottom,
        };
        let style = (FONT, self.f(px))
            .into_font()
            .color(&color)
            .pos(Pos::new(h, v));
        Text::new(text.into(), at, style)
    }
}

/// A bitmap backend whose text is shaped and drawn by [`super::text`] (rustybuzz
/// and the glyph outlines of the embedded Noto fonts) instead of plotters' own
/// one-character-one-glyph path, so captions, labels, legends and uploader names
/// in Bengali script render. Everything else is passed through.
pub(crate) struct Shaping<B>(pub(crate) B);

mod shaping {
    use super::text::{self, Align, VAlign};
    use super::Shaping;
    use plotters::prelude::DrawingBackend;
    use plotters::style::text_anchor::{HPos, VPos};
    use plotters_backend::{
        BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
    };

    impl<B: DrawingBackend> DrawingBackend for Shaping<B> {
        type ErrorType = B::ErrorType;
        fn get_size(&self) -> (u32, u32) {
            self.0.get_size()
        }
        fn ensure_prepared(&mut self) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.ensure_prepared()
        }
        fn present(&mut self) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.present()
        }
        fn draw_pixel(
            &mut self,
            point: BackendCoord,
            color: BackendColor,
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.draw_pixel(point, color)
        }
        fn draw_line<S: BackendStyle>(
            &mut self,
            from: BackendCoord,
            to: BackendCoord,
            style: &S,
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.draw_line(from, to, style)
        }
        fn draw_rect<S: BackendStyle>(
            &mut self,
            upper_left: BackendCoord,
            bottom_right: BackendCoord,
            style: &S,
            fill: bool,
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.draw_rect(upper_left, bottom_right, style, fill)
        }
        fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            path: I,
            style: &S,
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.draw_path(path, style)
        }
        fn draw_circle<S: BackendStyle>(
            &mut self,
            center: BackendCoord,
            radius: u32,
            style: &S,
            fill: bool,
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.draw_circle(center, radius, style, fill)
        }
        fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            vert: I,
            style: &S,
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.fill_polygon(vert, style)
        }
        fn blit_bitmap(
            &mut self,
            pos: BackendCoord,
            size: (u32, u32),
            src: &[u8],
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            self.0.blit_bitmap(pos, size, src)
        }
        fn draw_text<S: BackendTextStyle>(
            &mut self,
            text: &str,
            style: &S,
            pos: BackendCoord,
        ) -> std::result::Result<(), DrawingErrorKind<B::ErrorType>> {
            let color = style.color();
            if color.alpha == 0.0 {
                return Ok(());
            }
            let shaped = text::shape(text, style.size() as f32);
            let h = match style.anchor().h_pos {
                HPos::Left => Align::Left,
                HPos::Center => Align::Center,
                HPos::Right => Align::Right,
            };
            let v = match style.anchor().v_pos {
                VPos::Top => VAlign::Top,
                VPos::Center => VAlign::Middle,
                VPos::Bottom => VAlign::Bottom,
            };
            // Laid out around (0, 0), then turned as the style asks and moved to `pos`.
            let o = text::origin(&shaped, (0.0, 0.0), h, v);
            let trans = style.transform();
            let (w, ht) = self.0.get_size();
            let mut result = Ok(());
            text::rasterise(&shaped, o, |x, y, c| {
                let (x, y) = trans.transform(x, y);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if result.is_ok() && x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < ht {
                    result = self.0.draw_pixel(
                        (x, y),
                        BackendColor {
                            alpha: color.alpha * f64::from(c),
                            rgb: color.rgb,
                        },
                    );
                }
            });
            result
        }
        fn estimate_text_size<S: BackendTextStyle>(
            &self,
            text: &str,
            style: &S,
        ) -> std::result::Result<(u32, u32), DrawingErrorKind<B::ErrorType>> {
            let shaped = text::shape(text, style.size() as f32);
            Ok((shaped.width.ceil() as u32, shaped.height().ceil() as u32))
        }
    }
}

/// Writes the figures of `report` into `dir` (created if missing), each as
/// PNG and SVG: `hist_yaw`, `hist_pitch`, `hist_roll`, `yaw_pitch_heatmap`
/// and `uploaders`. Returns the paths written, in that order.
///
/// Fails with [`Error::Output`] before writing anything when a target file
/// exists and `force` is false.
pub fn write_plots(report: &StatsReport, dir: &Path, force: bool) -> Result<Vec<PathBuf>> {
    write_plots_with(report, dir, force, &FigureOptions::default())
}

/// [`write_plots`] at the resolution of `fig`.
pub fn write_plots_with(
    report: &StatsReport,
    dir: &Path,
    force: bool,
    fig: &FigureOptions,
) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let sp = &report.splits;
    let bitmap = Ctx { k: fig.scale() };
    let vector = Ctx { k: 1.0 };
    let mut figures: Vec<(String, Vec<u8>)> = Vec::new();
    let mut add = |stem: &str, size: (u32, u32), draw: &dyn Fn(Canvas, Ctx) -> DrawResult| {
        let png = render_png(bitmap.size(size), fig.dpi, |root| {
            draw(Canvas::Bitmap(root), bitmap)
        })
        .map_err(|m| output(&dir.join(format!("{stem}.png")), m))?;
        let svg = render_svg(size, |root| draw(Canvas::Svg(root), vector))
            .map_err(|m| output(&dir.join(format!("{stem}.svg")), m))?;
        figures.push((format!("{stem}.png"), png));
        figures.push((format!("{stem}.svg"), svg.into_bytes()));
        Ok::<(), Error>(())
    };
    for (angle, title) in [("yaw", "Yaw"), ("pitch", "Pitch"), ("roll", "Roll")] {
        let pick = |s: &SplitStats| -> AngleStats {
            match angle {
                "yaw" => s.angles.yaw.clone(),
                "pitch" => s.angles.pitch.clone(),
                _ => s.angles.roll.clone(),
            }
        };
        let (train, test) = (pick(&sp.train), pick(&sp.test));
        add(&format!("hist_{angle}"), HIST_SIZE, &|c, x| match c {
            Canvas::Bitmap(r) => draw_histogram(&r, x, title, &train, &test),
            Canvas::Svg(r) => draw_histogram(&r, x, title, &train, &test),
        })?;
    }
    add(
        "yaw_pitch_heatmap",
        heat_size(sp.all.yaw_pitch.bins.len()),
        &|c, x| match c {
            Canvas::Bitmap(r) => draw_heatmap(&r, x, &sp.all),
            Canvas::Svg(r) => draw_heatmap(&r, x, &sp.all),
        },
    )?;
    add("uploaders", UPLOADER_SIZE, &|c, x| match c {
        Canvas::Bitmap(r) => draw_uploaders(&r, x, report),
        Canvas::Svg(r) => draw_uploaders(&r, x, report),
    })?;

    write_figures(dir, &figures, force)
}

fn output(path: &Path, problem: DrawError) -> Error {
    Error::Output {
        path: path.display().to_string(),
        message: problem.to_string(),
    }
}

/// The two backends a figure is drawn on.
enum Canvas<'a, 'b> {
    Bitmap(DrawingArea<Shaping<BitMapBackend<'a>>, Shift>),
    Svg(DrawingArea<SVGBackend<'b>, Shift>),
}

/// Draws onto an RGB buffer and encodes it as PNG recording `dpi`.
fn render_png(
    (w, h): (u32, u32),
    dpi: u32,
    draw: impl FnOnce(DrawingArea<Shaping<BitMapBackend<'_>>, Shift>) -> DrawResult,
) -> std::result::Result<Vec<u8>, DrawError> {
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let backend = BitMapBackend::with_buffer_and_format(&mut buf, (w, h)).map_err(s)?;
        let root = Shaping(backend).into_drawing_area();
        draw(root)?;
    }
    Ok(with_dpi(encode_png_rgb(&buf, w, h).map_err(s)?, dpi))
}

/// Encodes an RGB8 buffer as PNG bytes.
pub(crate) fn encode_png_rgb(
    buf: &[u8],
    w: u32,
    h: u32,
) -> std::result::Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(
        buf,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(out)
}

/// Inserts a `pHYs` chunk (pixels per metre, both axes) after the IHDR chunk of
/// a PNG, so that a viewer or a typesetter sizes it at `dpi`. Bytes that are not
/// a PNG with an IHDR first are returned as they are.
pub(crate) fn with_dpi(png: Vec<u8>, dpi: u32) -> Vec<u8> {
    const SIG: usize = 8;
    const IHDR_END: usize = SIG + 8 + 13 + 4;
    if png.len() < IHDR_END || &png[SIG + 4..SIG + 8] != b"IHDR" || dpi == 0 {
        return png;
    }
    let ppm = (f64::from(dpi) / 0.0254).round() as u32;
    let mut chunk = Vec::with_capacity(21);
    chunk.extend_from_slice(&9u32.to_be_bytes());
    chunk.extend_from_slice(b"pHYs");
    chunk.extend_from_slice(&ppm.to_be_bytes());
    chunk.extend_from_slice(&ppm.to_be_bytes());
    chunk.push(1); // unit: metre
    let crc = crc32fast::hash(&chunk[4..]);
    chunk.extend_from_slice(&crc.to_be_bytes());
    let mut out = Vec::with_capacity(png.len() + chunk.len());
    out.extend_from_slice(&png[..IHDR_END]);
    out.extend_from_slice(&chunk);
    out.extend_from_slice(&png[IHDR_END..]);
    out
}

fn render_svg(
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
) -> std::result::Result<String, DrawError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        draw(root)?;
    }
    Ok(out)
}

/// The width of the first regular bin (the nominal bin width).
fn bin_width(h: &[Bin]) -> f64 {
    h.get(1)
        .and_then(|b| Some(b.hi? - b.lo?))
        .filter(|w| *w > 0.0)
        .unwrap_or(15.0)
}

/// Where a bin is drawn on the degree axis: under/overflow become bins of
/// the nominal width just outside ±90.
fn bin_span(b: &Bin, w: f64) -> (f64, f64) {
    match (b.lo, b.hi) {
        (None, Some(hi)) => (hi - w, hi),
        (Some(lo), None) => (lo, lo + w),
        (Some(lo), Some(hi)) => (lo, hi),
        (None, None) => (-90.0, 90.0),
    }
}

/// A plotters font of `px` pixels at 100 dpi.
fn font(x: Ctx, px: u32) -> (&'static str, u32) {
    (FONT, x.u(px))
}

fn draw_histogram<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: Ctx,
    title: &str,
    train: &AngleStats,
    test: &AngleStats,
) -> DrawResult {
    root.fill(&WHITE).map_err(s)?;
    let w = bin_width(&train.histogram);
    let share = |a: &AngleStats| -> Vec<f64> {
        let n = a.summary.n.max(1) as f64;
        a.histogram
            .iter()
            .map(|b| 100.0 * b.count as f64 / n)
            .collect()
    };
    let (ptrain, ptest) = (share(train), share(test));
    let ymax = ptrain
        .iter()
        .chain(&ptest)
        .fold(0.0f64, |m, v| m.max(*v))
        .max(1.0)
        * 1.15;
    let caption = format!(
        "{title}: train (n = {}) and test (n = {}), bin width {w}°",
        train.summary.n, test.summary.n
    );
    let mut chart = ChartBuilder::on(root)
        .caption(caption, font(x, 22))
        .margin(x.u(16))
        .x_label_area_size(x.u(46))
        .y_label_area_size(x.u(64))
        .build_cartesian_2d((-90.0 - w)..(90.0 + w), 0.0..ymax)
        .map_err(s)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(format!("{} (degrees)", title.to_lowercase()))
        .y_desc("share of the split's head images (%)")
        .label_style(font(x, 14))
        .axis_desc_style(font(x, 16))
        .x_labels(0)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .axis_style(BLACK.stroke_width(x.u(1)))
        .set_all_tick_mark_size(x.u(5))
        .bold_line_style(RGBColor(225, 225, 225).stroke_width(x.u(1)))
        .light_line_style(RGBColor(244, 244, 244).stroke_width(x.u(1)))
        .draw()
        .map_err(s)?;
    degree_ticks(root, x, &chart, true, 14)?;
    // Shade the under/overflow zones.
    let grey = RGBColor(235, 235, 235).filled();
    chart
        .draw_series([
            Rectangle::new([(-90.0 - w, 0.0), (-90.0, ymax)], grey),
            Rectangle::new([(90.0, 0.0), (90.0 + w, ymax)], grey),
        ])
        .map_err(s)?;
    let mut all_outlines = Vec::new();
    let sw = x.u(1);
    let (lw, lh) = (x.i(18), x.i(6));
    for (split, pct, color) in [
        ("train", &ptrain, TRAIN_COLOR),
        ("test", &ptest, TEST_COLOR),
    ] {
        let bars: Vec<Rectangle<(f64, f64)>> = train
            .histogram
            .iter()
            .zip(pct.iter())
            .map(|(b, p)| {
                let (lo, hi) = bin_span(b, w);
                Rectangle::new([(lo, 0.0), (hi, *p)], color.mix(0.45).filled())
            })
            .collect();
        let outlines: Vec<Rectangle<(f64, f64)>> = train
            .histogram
            .iter()
            .zip(pct.iter())
            .filter(|(_, p)| **p > 0.0)
            .map(|(b, p)| {
                let (lo, hi) = bin_span(b, w);
                Rectangle::new([(lo, 0.0), (hi, *p)], color.stroke_width(sw))
            })
            .collect();
        chart
            .draw_series(bars)
            .map_err(s)?
            .label(split)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - lh), (x + lw, y + lh)], color.mix(0.6).filled())
            });
        all_outlines.extend(outlines);
    }
    chart.draw_series(all_outlines).map_err(s)?;
    for (v, note) in [(-90.0 - w / 2.0, "< -90"), (90.0 + w / 2.0, "> 90")] {
        let at = chart.backend_coord(&(v, ymax * 0.97));
        root.draw(&x.label(
            note,
            at,
            13.0,
            RGBColor(90, 90, 90),
            (Align::Center, VAlign::Top),
        ))
        .map_err(s)?;
    }
    // The legend sits just inside +90, clear of the overflow zone's label.
    let (bx, by) = chart.plotting_area().get_base_pixel();
    let (lx, ly) = chart.backend_coord(&(90.0 - 2.4 * w.max(10.0), ymax));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::Coordinate(lx - bx, ly - by + x.i(10)))
        .margin(x.u(12))
        .legend_area_size(x.u(30))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160).stroke_width(x.u(1)))
        .label_font(font(x, 15))
        .draw()
        .map_err(s)?;
    root.present().map_err(s)
}

/// The side of a heatmap cell (pixels at 100 dpi) below which the counts no
/// longer fit inside the cells and the figure grows instead.
const MIN_HEAT_CELL: f64 = 30.0;

/// The heatmap's size at 100 dpi for `bins` bins per axis: large enough that a
/// cell holds its count at a readable size (the plot area grows with the bins).
fn heat_size(bins: usize) -> (u32, u32) {
    // Plot area of HEAT_SIZE is about 600 px square (margins, labels, colour bar).
    let area = MIN_HEAT_CELL * bins as f64;
    let grow = (area - 600.0).clamp(0.0, 2400.0) as u32;
    (HEAT_SIZE.0 + grow, HEAT_SIZE.1 + grow)
}

/// Smallest size a heatmap count is written at (pixels at 100 dpi); smaller cells
/// show colour only.
const MIN_COUNT_PX: f64 = 9.0;

/// The size of the counts in heatmap cells `cell` pixels wide (at 100 dpi) when
/// the largest count is `max`: the widest count fills at most 90% of the cell
/// (a digit is about 0.42 of the size wide in Noto Sans), at most half the cell
/// and 20 pixels.
fn count_font_px(cell: f64, max: u64) -> f64 {
    let digits = max.max(1).to_string().len() as f64;
    (cell * 0.9 / (0.45 * digits)).min(cell * 0.5).min(20.0)
}

fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: Ctx,
    all: &SplitStats,
) -> DrawResult {
    root.fill(&WHITE).map_err(s)?;
    let jt = &all.yaw_pitch;
    let hist: Vec<Bin> = jt
        .bins
        .iter()
        .map(|b| Bin {
            lo: b.lo,
            hi: b.hi,
            count: 0,
        })
        .collect();
    let w = bin_width(&hist);
    let max = jt.counts.iter().flatten().copied().max().unwrap_or(0);
    let total: u64 = jt.counts.iter().flatten().sum();
    let (main_area, bar_area) = root.split_horizontally(root.dim_in_pixel().0 - x.u(110));
    let mut chart = ChartBuilder::on(&main_area)
        .caption(
            format!("Yaw × pitch, all head images (n = {total}), bin width {w}°"),
            font(x, 22),
        )
        .margin(x.u(16))
        .x_label_area_size(x.u(46))
        .y_label_area_size(x.u(60))
        .build_cartesian_2d((-90.0 - w)..(90.0 + w), (-90.0 - w)..(90.0 + w))
        .map_err(s)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("yaw (degrees)")
        .y_desc("pitch (degrees)")
        .label_style(font(x, 14))
        .axis_desc_style(font(x, 16))
        .axis_style(BLACK.stroke_width(x.u(1)))
        .x_labels(0)
        .y_labels(0)
        .draw()
        .map_err(s)?;
    degree_ticks(&main_area, x, &chart, true, 14)?;
    degree_ticks(&main_area, x, &chart, false, 14)?;
    let level = |c: u64| -> f64 {
        if max == 0 {
            0.0
        } else {
            ((1 + c) as f64).ln() / ((1 + max) as f64).ln()
        }
    };
    let mut cells = Vec::new();
    let mut labels = Vec::new();
    // The count's size follows the cell (in pixels at this scale) and the number
    // of digits of the largest count, so the widest count fits its cell.
    let (x0, _) = chart.backend_coord(&(-90.0, 0.0));
    let (x1, _) = chart.backend_coord(&(-90.0 + w, 0.0));
    let count_px = count_font_px(f64::from(x1 - x0) / x.k, max);
    for (i, yb) in jt.bins.iter().enumerate() {
        let hy = Bin {
            lo: yb.lo,
            hi: yb.hi,
            count: 0,
        };
        let (ylo, yhi) = bin_span(&hy, w);
        for (j, pb) in jt.bins.iter().enumerate() {
            let hp = Bin {
                lo: pb.lo,
                hi: pb.hi,
                count: 0,
            };
            let (plo, phi) = bin_span(&hp, w);
            let c = jt
                .counts
                .get(i)
                .and_then(|r| r.get(j))
                .copied()
                .unwrap_or(0);
            let color = if c == 0 {
                RGBColor(246, 246, 246)
            } else {
                ViridisRGB::get_color(level(c))
            };
            cells.push(Rectangle::new([(ylo, plo), (yhi, phi)], color.filled()));
            if c > 0 && count_px >= MIN_COUNT_PX {
                let dark = level(c) < 0.6;
                let tc = if dark { WHITE } else { BLACK };
                let at = chart.backend_coord(&((ylo + yhi) / 2.0, (plo + phi) / 2.0));
                labels.push(x.label(
                    c.to_string(),
                    at,
                    count_px,
                    tc,
                    (Align::Center, VAlign::Middle),
                ));
            }
        }
    }
    chart.draw_series(cells).map_err(s)?;
    for l in &labels {
        main_area.draw(l).map_err(s)?;
    }
    // The ±90 limits: under/overflow lie outside them.
    let edge = RGBColor(120, 120, 120).stroke_width(x.u(1));
    let lim = 90.0 + w;
    for v in [-90.0, 90.0] {
        chart
            .draw_series([
                PathElement::new(vec![(v, -lim), (v, lim)], edge),
                PathElement::new(vec![(-lim, v), (lim, v)], edge),
            ])
            .map_err(s)?;
    }
    draw_colorbar(&bar_area, x, max).map_err(s)?;
    root.present().map_err(s)
}

/// Tick marks and labels every 30° from −90 to 90 on the x (or y) axis of a
/// degree chart, drawn on `area` (the chart's own drawing area or its parent
/// at the same origin).
fn degree_ticks<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x: Ctx,
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_axis: bool,
    font_px: u32,
) -> DrawResult {
    let (ox, oy) = area.get_base_pixel();
    let xr = chart.x_range();
    let yr = chart.y_range();
    let color = RGBColor(60, 60, 60);
    let (t5, t7) = (x.i(5), x.i(7));
    for k in 0..=6 {
        let v = -90.0 + 30.0 * f64::from(k);
        let (px, py) = if x_axis {
            chart.backend_coord(&(v, yr.start))
        } else {
            chart.backend_coord(&(xr.start, v))
        };
        let (px, py) = (px - ox, py - oy);
        let (tick, anchor, at) = if x_axis {
            (
                vec![(px, py), (px, py + t5)],
                (Align::Center, VAlign::Top),
                (px, py + t7),
            )
        } else {
            (
                vec![(px, py), (px - t5, py)],
                (Align::Right, VAlign::Middle),
                (px - t7, py),
            )
        };
        area.draw(&PathElement::new(tick, color.stroke_width(x.u(1))))
            .map_err(s)?;
        area.draw(&x.label(format!("{v:.0}"), at, f64::from(font_px), color, anchor))
            .map_err(s)?;
    }
    Ok(())
}

/// A vertical colour bar for log(1 + count) scaling, labelled in counts.
fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x: Ctx,
    max: u64,
) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (x.i(70), h as i32 - x.i(90));
    let (left, right) = (x.i(14), x.i(40));
    let steps = 100;
    for k in 0..steps {
        let t0 = k as f64 / steps as f64;
        let y1 = bottom - ((bottom - top) as f64 * t0) as i32;
        let y0 = bottom - ((bottom - top) as f64 * (k + 1) as f64 / steps as f64) as i32;
        area.draw(&Rectangle::new(
            [(left, y0), (right, y1)],
            ViridisRGB::get_color(t0).filled(),
        ))
        .map_err(s)?;
    }
    area.draw(&Rectangle::new(
        [(left, top), (right, bottom)],
        BLACK.stroke_width(x.u(1)),
    ))
    .map_err(s)?;
    let lmax = ((1 + max) as f64).ln().max(f64::MIN_POSITIVE);
    let mut ticks = vec![0u64, max];
    let mut p = 1u64;
    while p < max {
        ticks.push(p);
        p *= 10;
    }
    ticks.sort_unstable();
    ticks.dedup();
    let y_of = |c: u64| {
        let t = if max == 0 {
            0.0
        } else {
            ((1 + c) as f64).ln() / lmax
        };
        bottom - ((bottom - top) as f64 * t) as i32
    };
    let y_max = y_of(max);
    for c in ticks {
        let y = y_of(c);
        if c != max && (y - y_max).abs() < x.i(16) {
            continue;
        }
        area.draw(&PathElement::new(
            vec![(right, y), (right + x.i(4), y)],
            BLACK.stroke_width(x.u(1)),
        ))
        .map_err(s)?;
        area.draw(&x.label(
            c.to_string(),
            (right + x.i(7), y),
            13.0,
            BLACK,
            (Align::Left, VAlign::Middle),
        ))
        .map_err(s)?;
    }
    area.draw(&x.label(
        "head images",
        (left - x.i(4), top - x.i(22)),
        13.0,
        BLACK,
        (Align::Left, VAlign::Middle),
    ))
    .map_err(s)?;
    Ok(())
}

fn shorten(name: &str, max_chars: usize) -> String {
    if name.chars().count() <= max_chars {
        name.to_string()
    } else {
        let mut s: String = name.chars().take(max_chars.saturating_sub(1)).collect();
        s.push('…');
        s
    }
}

fn draw_uploaders<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: Ctx,
    report: &StatsReport,
) -> DrawResult {
    root.fill(&WHITE).map_err(s)?;
    let root = root
        .titled("Uploaders with most head images", font(x, 22))
        .map_err(s)?;
    let panels = root.split_evenly((1, 2));
    let splits = [
        ("train", &report.splits.train, TRAIN_COLOR),
        ("test", &report.splits.test, TEST_COLOR),
    ];
    for (area, (name, st, color)) in panels.iter().zip(splits) {
        let top = &st.images_per_uploader.top;
        let n = top.len().max(1);
        let xmax = top.iter().map(|u| u.head_images).max().unwrap_or(0).max(1) as f64 * 1.22;
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!(
                    "{name}: {} uploaders, {} head images",
                    st.uploaders, st.head_images
                ),
                font(x, 17),
            )
            .margin(x.u(12))
            .x_label_area_size(x.u(42))
            .y_label_area_size(x.u(170))
            .build_cartesian_2d(0.0..xmax, 0.0..n as f64)
            .map_err(s)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_labels(6)
            .x_desc("head images (source images in brackets)")
            .axis_style(BLACK.stroke_width(x.u(1)))
            .set_all_tick_mark_size(x.u(5))
            .bold_line_style(RGBColor(230, 230, 230).stroke_width(x.u(1)))
            .light_line_style(RGBColor(246, 246, 246).stroke_width(x.u(1)))
            .label_style(font(x, 13))
            .axis_desc_style(font(x, 14))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(s)?;
        // Largest at the top.
        let y_of = |i: usize| (n - 1 - i) as f64;
        chart
            .draw_series(top.iter().enumerate().map(|(i, u)| {
                Rectangle::new(
                    [
                        (0.0, y_of(i) + 0.15),
                        (u.head_images as f64, y_of(i) + 0.85),
                    ],
                    color.mix(0.8).filled(),
                )
            }))
            .map_err(s)?;
        // backend_coord is in root pixels; the panel draws in its own.
        let (ox, oy) = area.get_base_pixel();
        for (i, u) in top.iter().enumerate() {
            let (px, py) =
                chart.backend_coord(&(u.head_images as f64 + xmax * 0.01, y_of(i) + 0.5));
            area.draw(&x.label(
                format!("{} ({})", u.head_images, u.source_images),
                (px - ox, py - oy),
                13.0,
                BLACK,
                (Align::Left, VAlign::Middle),
            ))
            .map_err(s)?;
            // The uploader's name, shaped: names in Bengali script render.
            let (px, py) = chart.backend_coord(&(0.0, y_of(i) + 0.5));
            area.draw(&x.label(
                shorten(&u.uploader, 24),
                (px - ox - x.i(6), py - oy),
                13.0,
                BLACK,
                (Align::Right, VAlign::Middle),
            ))
            .map_err(s)?;
        }
        if top.is_empty() {
            let (w, h) = area.dim_in_pixel();
            area.draw(&x.label(
                "no uploaders",
                (w as i32 / 2, h as i32 / 2),
                15.0,
                BLACK,
                (Align::Center, VAlign::Middle),
            ))
            .map_err(s)?;
        }
    }
    root.present().map_err(s)
}

// ------------------------------------------------------------------ eval figures

/// Size of each `eval` figure.
const EVAL_SIZE: (u32, u32) = (900, 560);

/// Width of the `|yaw|` bins of `eval_error_vs_yaw`, degrees.
pub(crate) const EVAL_YAW_BIN: f64 = 10.0;

/// One line of a line chart: the model's name and its points.
type Line = (String, Vec<(f64, f64)>);

/// The cumulative distribution of `errors` as a step curve in percent: at each distinct
/// error, the share of images with an error at most that value (starts at `(0, share of zeros)`).
pub(crate) fn cumulative_curve(errors: &[f64]) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    let mut out = vec![(0.0, 0.0)];
    let mut i = 0;
    while i < v.len() {
        let x = v[i];
        while i < v.len() && v[i] == x {
            i += 1;
        }
        let (px, py) = *out.last().unwrap_or(&(0.0, 0.0));
        if x > px {
            out.push((x, py));
        }
        out.push((x, 100.0 * i as f64 / n));
    }
    out
}

/// The mean of `values` per bin of `keys` of width `width` starting at 0: `(bin centre, mean)`
/// for every bin that holds an image.
pub(crate) fn binned_means(keys: &[f64], values: &[f64], width: f64) -> Vec<(f64, f64)> {
    let mut sums: std::collections::BTreeMap<u64, (f64, usize)> = Default::default();
    for (k, v) in keys.iter().zip(values) {
        if k.is_finite() && v.is_finite() {
            let b = (k / width).floor().max(0.0) as u64;
            let e = sums.entry(b).or_insert((0.0, 0));
            e.0 += v;
            e.1 += 1;
        }
    }
    sums.into_iter()
        .map(|(b, (s, n))| ((b as f64 + 0.5) * width, s / n as f64))
        .collect()
}

/// Writes the eval figures into `dir` at the resolution of `fig`.
pub fn write_eval_plots_with(
    report: &crate::commands::eval::EvalReport,
    dir: &Path,
    force: bool,
    fig: &FigureOptions,
) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let names: Vec<String> = report.models.iter().map(|m| m.name.clone()).collect();
    let lines = |f: &dyn Fn(&crate::commands::eval::ModelCurves) -> Vec<(f64, f64)>| -> Vec<Line> {
        names
            .iter()
            .cloned()
            .zip(report.curves.iter().map(f))
            .collect()
    };
    let split = report.split.name();
    let figures_spec: Vec<(&str, String, &str, &str, Vec<Line>)> = vec![
        (
            "eval_ced_mae",
            format!("Cumulative error: mean of the three axis errors ({split})"),
            "mean absolute error of yaw, pitch, roll (degrees)",
            "share of images within (%)",
            lines(&|c| cumulative_curve(&c.mae)),
        ),
        (
            "eval_ced_geodesic",
            format!("Cumulative error: geodesic ({split})"),
            "geodesic error (degrees)",
            "share of images within (%)",
            lines(&|c| cumulative_curve(&c.geodesic)),
        ),
        (
            "eval_error_vs_yaw",
            format!("Mean MAE by label |yaw|, {EVAL_YAW_BIN}° bins ({split})"),
            "label |yaw| (degrees)",
            "mean MAE (degrees)",
            lines(&|c| binned_means(&c.abs_yaw, &c.mae, EVAL_YAW_BIN)),
        ),
    ];
    let bitmap = Ctx { k: fig.scale() };
    let vector = Ctx { k: 1.0 };
    let mut figures: Vec<(String, Vec<u8>)> = Vec::new();
    for (stem, title, xd, yd, data) in &figures_spec {
        let cdf = stem.starts_with("eval_ced");
        let png = render_png(bitmap.size(EVAL_SIZE), fig.dpi, |r| {
            draw_lines(&r, bitmap, title, xd, yd, data, cdf)
        })
        .map_err(|m| output(&dir.join(format!("{stem}.png")), m))?;
        let svg = render_svg(EVAL_SIZE, |r| {
            draw_lines(&r, vector, title, xd, yd, data, cdf)
        })
        .map_err(|m| output(&dir.join(format!("{stem}.svg")), m))?;
        figures.push((format!("{stem}.png"), png));
        figures.push((format!("{stem}.svg"), svg.into_bytes()));
    }
    write_figures(dir, &figures, force)
}

/// A line per model on one chart; `percent` fixes the y range to 0–100.
fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: Ctx,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
    percent: bool,
) -> DrawResult {
    root.fill(&WHITE).map_err(s)?;
    let pts = lines.iter().flat_map(|(_, p)| p.iter());
    let (mut xmax, mut ymax) = (0.0f64, 0.0f64);
    for &(px, py) in pts {
        xmax = xmax.max(px);
        ymax = ymax.max(py);
    }
    // CED: the x axis stops where every model has reached 100% (at most 60°, as papers show).
    let xmax = if percent {
        xmax.clamp(1.0, 60.0)
    } else {
        xmax.max(1.0)
    };
    let ymax = if percent { 100.0 } else { ymax.max(1.0) * 1.1 };
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(x, 20))
        .margin(x.u(16))
        .x_label_area_size(x.u(46))
        .y_label_area_size(x.u(60))
        .build_cartesian_2d(0.0..xmax, 0.0..ymax)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(font(x, 14))
        .axis_desc_style(font(x, 15))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .axis_style(BLACK.stroke_width(x.u(1)))
        .set_all_tick_mark_size(x.u(5))
        .bold_line_style(RGBColor(225, 225, 225).stroke_width(x.u(1)))
        .light_line_style(RGBColor(244, 244, 244).stroke_width(x.u(1)))
        .draw()
        .map_err(s)?;
    let (lw, sw) = (x.i(20), x.u(2));
    for (i, (name, points)) in lines.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let clipped: Vec<(f64, f64)> = points.iter().copied().filter(|(v, _)| *v <= xmax).collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                clipped,
                color.stroke_width(sw),
            )))
            .map_err(s)?
            .label(name.clone())
            .legend(move |(px, py)| {
                PathElement::new(vec![(px, py), (px + lw, py)], color.stroke_width(sw))
            });
    }
    chart
        .configure_series_labels()
        .position(if percent {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::UpperLeft
        })
        .margin(x.u(12))
        .legend_area_size(x.u(30))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160).stroke_width(x.u(1)))
        .label_font(font(x, 15))
        .draw()
        .map_err(s)?;
    root.present().map_err(s)
}

/// Writes rendered figures into `dir` (created if needed), each atomically; without
/// `force` nothing is written when any of them exists already.
fn write_figures(dir: &Path, figures: &[(String, Vec<u8>)], force: bool) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), e))?;
    if !force {
        for (name, _) in figures {
            let p = dir.join(name);
            if p.exists() {
                let exists = Error::Output {
                    path: p.display().to_string(),
                    message: String::new(),
                };
                return Err(exists.advised(
                    Hint::Force,
                    crate::error::hint::Text::new("exists; not overwritten").clause(
                        " (use ",
                        Hint::Force,
                        ")",
                    ),
                ));
            }
        }
    }
    let mut written = Vec::new();
    for (name, bytes) in figures {
        let p = dir.join(name);
        crate::output::write_atomic(&p, bytes, force)?;
        written.push(p);
    }
    Ok(written)
}

#[cfg(test)]
mod eval_plot_tests {
    use super::*;

    #[test]
    fn heatmap_counts_fit_their_cells() {
        // The default 15° bins: 14 cells over about 620 px, 44 px each. Paper-scale
        // counts (4 digits) are written at 20 px and fit.
        let (w, _) = heat_size(14);
        assert_eq!(w, HEAT_SIZE.0);
        let px = count_font_px(44.0, 2400);
        assert!(px >= 20.0, "{px}");
        assert!(text::shape("2400", px as f32).width <= 44.0 * 0.9);
        // 5° bins (38 cells): the figure grows so cells stay about 30 px.
        let (w, h) = heat_size(38);
        assert!(w > HEAT_SIZE.0 + 500 && h > HEAT_SIZE.1 + 500, "{w}x{h}");
        assert!(count_font_px(MIN_HEAT_CELL, 999) >= MIN_COUNT_PX);
        // 0.5° bins: growth is capped, counts give way to colour.
        assert_eq!(heat_size(362).0, HEAT_SIZE.0 + 2400);
    }

    #[test]
    fn png_records_its_dpi() {
        let png = encode_png_rgb(&[0u8; 3 * 4], 2, 2).unwrap();
        let with = with_dpi(png.clone(), 300);
        assert_eq!(with.len(), png.len() + 21);
        let i = with.windows(4).position(|w| w == b"pHYs").unwrap();
        assert_eq!(&with[i + 4..i + 8], &11811u32.to_be_bytes());
        assert_eq!(with[i + 12], 1);
        // Still a PNG that decodes to the same pixels.
        let a = image::load_from_memory(&with).unwrap().to_rgb8();
        assert_eq!(a.dimensions(), (2, 2));
        assert_eq!(with_dpi(b"not a png".to_vec(), 300), b"not a png");
        assert!(FigureOptions::new(300).is_ok());
        // The advice is the hint (the CLI spells it: tests/it/figures.rs).
        let e = FigureOptions::new(20).unwrap_err();
        assert!(
            matches!(
                e.unhinted(),
                Error::Refused {
                    kind: crate::error::Refusal::Dpi,
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("20 dpi"), "{e}");
        assert_eq!(e.hint(), Some(&Hint::Dpi));
    }

    #[test]
    fn cumulative_and_binned() {
        let c = cumulative_curve(&[2.0, 1.0, 2.0, 4.0]);
        assert_eq!(
            c,
            vec![
                (0.0, 0.0),
                (1.0, 0.0),
                (1.0, 25.0),
                (2.0, 25.0),
                (2.0, 75.0),
                (4.0, 75.0),
                (4.0, 100.0)
            ]
        );
        let b = binned_means(&[1.0, 9.0, 15.0], &[2.0, 4.0, 10.0], 10.0);
        assert_eq!(b, vec![(5.0, 3.0), (15.0, 10.0)]);
    }
}
