//! Figures of a [`StatsReport`] as PNG and SVG: a histogram per angle with
//! train and test overlaid, a yaw × pitch heatmap and the uploaders with most
//! images. Rendered headless with plotters; text uses the embedded DejaVu Sans
//! (`assets/DejaVuSans.ttf`), so no system font is needed.
//!
//! Files are written atomically (a temporary file in the same folder, then a
//! rename or hard link) and an existing file is never replaced unless `force`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::error::{Error, Result};
use crate::stats::{AngleStats, Bin, SplitStats, StatsReport};

/// DejaVu Sans 2.37 (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The font family name the embedded font is registered under.
pub(crate) const FONT: &str = "sans-serif";

/// Colour of the training split.
pub const TRAIN_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Colour of the test split.
pub const TEST_COLOR: RGBColor = RGBColor(230, 110, 10);

/// Registers the embedded font with plotters (once per process).
pub(crate) fn ensure_font() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(Error::Invalid(
            "the embedded plot font cannot be loaded".into(),
        ))
    }
}

/// One figure's pixel size.
const HIST_SIZE: (u32, u32) = (820, 500);
const HEAT_SIZE: (u32, u32) = (820, 760);
const UPLOADER_SIZE: (u32, u32) = (1160, 540);

type DrawResult = std::result::Result<(), String>;

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Writes the figures of `report` into `dir` (created if missing), each as
/// PNG and SVG: `hist_yaw`, `hist_pitch`, `hist_roll`, `yaw_pitch_heatmap`
/// and `uploaders`. Returns the paths written, in that order.
///
/// Fails with [`Error::Output`] before writing anything when a target file
/// exists and `force` is false.
pub fn write_plots(report: &StatsReport, dir: &Path, force: bool) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let sp = &report.splits;
    let mut figures: Vec<(String, Vec<u8>)> = Vec::new();
    let mut add = |stem: &str, size: (u32, u32), draw: &dyn Fn(Canvas) -> DrawResult| {
        let png = render_png(size, |root| draw(Canvas::Bitmap(root)))
            .map_err(|m| output(&dir.join(format!("{stem}.png")), m))?;
        let svg = render_svg(size, |root| draw(Canvas::Svg(root)))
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
        add(&format!("hist_{angle}"), HIST_SIZE, &|c| match c {
            Canvas::Bitmap(r) => draw_histogram(&r, title, &train, &test),
            Canvas::Svg(r) => draw_histogram(&r, title, &train, &test),
        })?;
    }
    add("yaw_pitch_heatmap", HEAT_SIZE, &|c| match c {
        Canvas::Bitmap(r) => draw_heatmap(&r, &sp.all),
        Canvas::Svg(r) => draw_heatmap(&r, &sp.all),
    })?;
    add("uploaders", UPLOADER_SIZE, &|c| match c {
        Canvas::Bitmap(r) => draw_uploaders(&r, report),
        Canvas::Svg(r) => draw_uploaders(&r, report),
    })?;

    write_figures(dir, &figures, force)
}

fn output(path: &Path, message: String) -> Error {
    Error::Output {
        path: path.display().to_string(),
        message,
    }
}

/// The two backends a figure is drawn on.
enum Canvas<'a, 'b> {
    Bitmap(DrawingArea<BitMapBackend<'a>, Shift>),
    Svg(DrawingArea<SVGBackend<'b>, Shift>),
}

/// Draws onto an RGB buffer and encodes it as PNG.
fn render_png(
    (w, h): (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
) -> std::result::Result<Vec<u8>, String> {
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let backend = BitMapBackend::with_buffer_and_format(&mut buf, (w, h)).map_err(s)?;
        let root = backend.into_drawing_area();
        draw(root)?;
    }
    encode_png_rgb(&buf, w, h)
}

/// Encodes an RGB8 buffer as PNG bytes.
pub(crate) fn encode_png_rgb(buf: &[u8], w: u32, h: u32) -> std::result::Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(buf, w, h, image::ExtendedColorType::Rgb8)
        .map_err(s)?;
    Ok(out)
}

fn render_svg(
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
) -> std::result::Result<String, String> {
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

fn draw_histogram<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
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
        .caption(caption, (FONT, 22))
        .margin(16)
        .x_label_area_size(46)
        .y_label_area_size(64)
        .build_cartesian_2d((-90.0 - w)..(90.0 + w), 0.0..ymax)
        .map_err(s)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(format!("{} (degrees)", title.to_lowercase()))
        .y_desc("share of the split's head images (%)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .x_labels(0)
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(244, 244, 244))
        .draw()
        .map_err(s)?;
    degree_ticks(root, &chart, true, 14)?;
    // Shade the under/overflow zones.
    let grey = RGBColor(235, 235, 235).filled();
    chart
        .draw_series([
            Rectangle::new([(-90.0 - w, 0.0), (-90.0, ymax)], grey),
            Rectangle::new([(90.0, 0.0), (90.0 + w, ymax)], grey),
        ])
        .map_err(s)?;
    let mut all_outlines = Vec::new();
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
                Rectangle::new([(lo, 0.0), (hi, *p)], color.stroke_width(1))
            })
            .collect();
        chart
            .draw_series(bars)
            .map_err(s)?
            .label(split)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 18, y + 6)], color.mix(0.6).filled())
            });
        all_outlines.extend(outlines);
    }
    chart.draw_series(all_outlines).map_err(s)?;
    let note = (FONT, 13).into_font().color(&RGBColor(90, 90, 90));
    for (x, text) in [(-90.0 - w / 2.0, "< -90"), (90.0 + w / 2.0, "> 90")] {
        chart
            .draw_series([Text::new(
                text,
                (x, ymax * 0.97),
                note.pos(Pos::new(HPos::Center, VPos::Top)),
            )])
            .map_err(s)?;
    }
    // The legend sits just inside +90, clear of the overflow zone's label.
    let (bx, by) = chart.plotting_area().get_base_pixel();
    let (lx, ly) = chart.backend_coord(&(90.0 - 2.4 * w.max(10.0), ymax));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::Coordinate(lx - bx, ly - by + 10))
        .margin(12)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 15))
        .draw()
        .map_err(s)?;
    root.present().map_err(s)
}

fn draw_heatmap<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, all: &SplitStats) -> DrawResult {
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
    let (main_area, bar_area) = root.split_horizontally(root.dim_in_pixel().0 - 110);
    let mut chart = ChartBuilder::on(&main_area)
        .caption(
            format!("Yaw × pitch, all head images (n = {total}), bin width {w}°"),
            (FONT, 22),
        )
        .margin(16)
        .x_label_area_size(46)
        .y_label_area_size(60)
        .build_cartesian_2d((-90.0 - w)..(90.0 + w), (-90.0 - w)..(90.0 + w))
        .map_err(s)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("yaw (degrees)")
        .y_desc("pitch (degrees)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .x_labels(0)
        .y_labels(0)
        .draw()
        .map_err(s)?;
    degree_ticks(&main_area, &chart, true, 14)?;
    degree_ticks(&main_area, &chart, false, 14)?;
    let level = |c: u64| -> f64 {
        if max == 0 {
            0.0
        } else {
            ((1 + c) as f64).ln() / ((1 + max) as f64).ln()
        }
    };
    let mut cells = Vec::new();
    let mut labels = Vec::new();
    // Cell size in pixels decides whether counts fit inside.
    let (x0, _) = chart.backend_coord(&(-90.0, 0.0));
    let (x1, _) = chart.backend_coord(&(-90.0 + w, 0.0));
    let font_px = ((x1 - x0) as f64 / 3.2).clamp(0.0, 15.0) as u32;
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
            if c > 0 && font_px >= 9 {
                let dark = level(c) < 0.6;
                let tc = if dark { WHITE } else { BLACK };
                labels.push(Text::new(
                    c.to_string(),
                    ((ylo + yhi) / 2.0, (plo + phi) / 2.0),
                    (FONT, font_px)
                        .into_font()
                        .color(&tc)
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                ));
            }
        }
    }
    chart.draw_series(cells).map_err(s)?;
    chart.draw_series(labels).map_err(s)?;
    // The ±90 limits: under/overflow lie outside them.
    let edge = RGBColor(120, 120, 120).stroke_width(1);
    let lim = 90.0 + w;
    for v in [-90.0, 90.0] {
        chart
            .draw_series([
                PathElement::new(vec![(v, -lim), (v, lim)], edge),
                PathElement::new(vec![(-lim, v), (lim, v)], edge),
            ])
            .map_err(s)?;
    }
    draw_colorbar(&bar_area, max).map_err(s)?;
    root.present().map_err(s)
}

/// Tick marks and labels every 30° from −90 to 90 on the x (or y) axis of a
/// degree chart, drawn on `area` (the chart's own drawing area or its parent
/// at the same origin).
fn degree_ticks<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_axis: bool,
    font_px: u32,
) -> DrawResult {
    let (ox, oy) = area.get_base_pixel();
    let xr = chart.x_range();
    let yr = chart.y_range();
    let color = RGBColor(60, 60, 60);
    for k in 0..=6 {
        let v = -90.0 + 30.0 * f64::from(k);
        let (px, py) = if x_axis {
            chart.backend_coord(&(v, yr.start))
        } else {
            chart.backend_coord(&(xr.start, v))
        };
        let (px, py) = (px - ox, py - oy);
        let (tick, pos, at) = if x_axis {
            (
                vec![(px, py), (px, py + 5)],
                Pos::new(HPos::Center, VPos::Top),
                (px, py + 7),
            )
        } else {
            (
                vec![(px, py), (px - 5, py)],
                Pos::new(HPos::Right, VPos::Center),
                (px - 7, py),
            )
        };
        area.draw(&PathElement::new(tick, color)).map_err(s)?;
        let style = (FONT, font_px).into_font().color(&color).pos(pos);
        area.draw(&Text::new(format!("{v:.0}"), at, style))
            .map_err(s)?;
    }
    Ok(())
}

/// A vertical colour bar for log(1 + count) scaling, labelled in counts.
fn draw_colorbar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, max: u64) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (70i32, h as i32 - 90);
    let (left, right) = (14i32, 40i32);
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
        BLACK.stroke_width(1),
    ))
    .map_err(s)?;
    let style = (FONT, 13)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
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
        if c != max && (y - y_max).abs() < 16 {
            continue;
        }
        area.draw(&PathElement::new(vec![(right, y), (right + 4, y)], BLACK))
            .map_err(s)?;
        area.draw(&Text::new(c.to_string(), (right + 7, y), style.clone()))
            .map_err(s)?;
    }
    area.draw(&Text::new(
        "head images",
        (left - 4, top - 22),
        (FONT, 13)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center)),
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
    report: &StatsReport,
) -> DrawResult {
    root.fill(&WHITE).map_err(s)?;
    let root = root
        .titled("Uploaders with most head images", (FONT, 22))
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
                (FONT, 17),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(170)
            .build_cartesian_2d(0.0..xmax, 0.0..n as f64)
            .map_err(s)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_labels(6)
            .x_desc("head images (source images in brackets)")
            .light_line_style(RGBColor(246, 246, 246))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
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
        let value_style = (FONT, 13)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        chart
            .draw_series(top.iter().enumerate().map(|(i, u)| {
                Text::new(
                    format!("{} ({})", u.head_images, u.source_images),
                    (u.head_images as f64 + xmax * 0.01, y_of(i) + 0.5),
                    value_style.clone(),
                )
            }))
            .map_err(s)?;
        let name_style = (FONT, 13)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Right, VPos::Center));
        for (i, u) in top.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(0.0, y_of(i) + 0.5));
            // backend_coord is in root pixels; the panel draws in its own.
            let (ox, oy) = area.get_base_pixel();
            area.draw(&Text::new(
                shorten(&u.uploader, 24),
                (px - ox - 6, py - oy),
                name_style.clone(),
            ))
            .map_err(s)?;
        }
        if top.is_empty() {
            let (w, h) = area.dim_in_pixel();
            area.draw(&Text::new(
                "no uploaders",
                (w as i32 / 2, h as i32 / 2),
                (FONT, 15)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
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
pub const EVAL_YAW_BIN: f64 = 10.0;

/// One line of a line chart: the model's name and its points.
type Line = (String, Vec<(f64, f64)>);

/// The cumulative distribution of `errors` as a step curve in percent: at each distinct
/// error, the share of images with an error at most that value (starts at `(0, share of zeros)`).
pub fn cumulative_curve(errors: &[f64]) -> Vec<(f64, f64)> {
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
pub fn binned_means(keys: &[f64], values: &[f64], width: f64) -> Vec<(f64, f64)> {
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

/// Writes the figures of an [`crate::eval::EvalReport`] into `dir` (created if missing),
/// each as PNG and SVG, one line per model named in the legend: `eval_ced_mae` and
/// `eval_ced_geodesic` (cumulative error distributions) and `eval_error_vs_yaw` (mean MAE
/// per 10° of label `|yaw|`). Returns the paths written. Like [`write_plots`], nothing is
/// written when a target exists and `force` is false.
pub fn write_eval_plots(
    report: &crate::eval::EvalReport,
    dir: &Path,
    force: bool,
) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let names: Vec<String> = report.models.iter().map(|m| m.name.clone()).collect();
    let lines = |f: &dyn Fn(&crate::eval::ModelCurves) -> Vec<(f64, f64)>| -> Vec<Line> {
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
    let mut figures: Vec<(String, Vec<u8>)> = Vec::new();
    for (stem, title, xd, yd, data) in &figures_spec {
        let cdf = stem.starts_with("eval_ced");
        let png = render_png(EVAL_SIZE, |r| draw_lines(&r, title, xd, yd, data, cdf))
            .map_err(|m| output(&dir.join(format!("{stem}.png")), m))?;
        let svg = render_svg(EVAL_SIZE, |r| draw_lines(&r, title, xd, yd, data, cdf))
            .map_err(|m| output(&dir.join(format!("{stem}.svg")), m))?;
        figures.push((format!("{stem}.png"), png));
        figures.push((format!("{stem}.svg"), svg.into_bytes()));
    }
    write_figures(dir, &figures, force)
}

/// A line per model on one chart; `percent` fixes the y range to 0–100.
fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
    percent: bool,
) -> DrawResult {
    root.fill(&WHITE).map_err(s)?;
    let pts = lines.iter().flat_map(|(_, p)| p.iter());
    let (mut xmax, mut ymax) = (0.0f64, 0.0f64);
    for &(x, y) in pts {
        xmax = xmax.max(x);
        ymax = ymax.max(y);
    }
    // CED: the x axis stops where every model has reached 100% (at most 60°, as papers show).
    let xmax = if percent {
        xmax.clamp(1.0, 60.0)
    } else {
        xmax.max(1.0)
    };
    let ymax = if percent { 100.0 } else { ymax.max(1.0) * 1.1 };
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 20))
        .margin(16)
        .x_label_area_size(46)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..xmax, 0.0..ymax)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(244, 244, 244))
        .draw()
        .map_err(s)?;
    for (i, (name, points)) in lines.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let clipped: Vec<(f64, f64)> = points.iter().copied().filter(|(x, _)| *x <= xmax).collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                clipped,
                color.stroke_width(2),
            )))
            .map_err(s)?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(if percent {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::UpperLeft
        })
        .margin(12)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FONT, 15))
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
                return Err(output(&p, "exists; not overwritten (use --force)".into()));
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
