//! Pictures of single samples (`bengal-hp show`): the head image with its 68
//! landmarks, the face box, a 3D pose axis and the angles written on it, and
//! contact sheets of several such pictures with captions.
//!
//! The pose axis is the head frame rotated by `R = Rz(roll) · Ry(yaw) · Rx(pitch)`
//! and projected orthographically onto the image in the OpenCV camera frame
//! (x right, y down): red is the rotated x axis, green y and blue z. With all
//! angles zero, red points right, green points down and blue points into the
//! image (so it has no length).

use std::path::Path;

use image::RgbImage;
use plotters::prelude::*;

use super::plot::{encode_png_rgb, ensure_font, with_dpi};
use super::text::{self, Align, VAlign};
use crate::error::{Error, Result};
use crate::output::write_atomic;
use crate::sample::Annotation;
use crate::vocab::pose::EulerAngles;

/// Colour of the landmarks.
pub(crate) const LANDMARK_COLOR: RGBColor = RGBColor(0, 255, 255);
/// Colour of the face box.
pub(crate) const BBOX_COLOR: RGBColor = RGBColor(255, 215, 0);
/// Colours of the pose axes x, y, z.
pub(crate) const AXIS_COLORS: [RGBColor; 3] = [
    RGBColor(255, 0, 0),
    RGBColor(0, 200, 0),
    RGBColor(0, 0, 255),
];

/// The nose tip in the iBUG 68-point scheme.
const NOSE_TIP: usize = 30;
/// Largest tile side a contact sheet accepts, pixels.
pub const MAX_TILE_PX: u32 = 2048;
/// Most columns a contact sheet accepts.
pub(crate) const MAX_COLUMNS: usize = 64;

/// Where the pose axis starts: the nose tip (landmark 30) when present,
/// else the centre of the face box, else the centre of the image.
pub(crate) fn axis_origin(ann: &Annotation, width: u32, height: u32) -> (f64, f64) {
    if let Some(p) = ann.landmarks.get(NOSE_TIP) {
        if p[0].is_finite() && p[1].is_finite() {
            return (p[0], p[1]);
        }
    }
    if let Some(b) = ann.bbox.filter(|b| b.is_finite()) {
        return ((b.x1 + b.x2) / 2.0, (b.y1 + b.y2) / 2.0);
    }
    (f64::from(width) / 2.0, f64::from(height) / 2.0)
}

/// The length of the pose axis in pixels: half the smaller side of the face
/// box, or a quarter of the smaller side of the image.
pub(crate) fn axis_length(ann: &Annotation, width: u32, height: u32) -> f64 {
    match ann
        .bbox
        .filter(|b| b.is_finite() && b.width() > 0.0 && b.height() > 0.0)
    {
        Some(b) => 0.5 * b.width().min(b.height()),
        None => 0.25 * f64::from(width.min(height)),
    }
}

/// The image-plane end points of the x, y and z axes of `pose`, starting at
/// `origin` with `length` pixels.
pub(crate) fn axis_ends(pose: &EulerAngles, origin: (f64, f64), length: f64) -> [(f64, f64); 3] {
    let r = pose.to_matrix();
    [0, 1, 2].map(|k| (origin.0 + length * r[(0, k)], origin.1 + length * r[(1, k)]))
}

fn px(p: (f64, f64)) -> (i32, i32) {
    let c = |v: f64| v.round().clamp(-1.0e6, 1.0e6) as i32;
    (c(p.0), c(p.1))
}

/// Draws the annotation on a copy of `img`: the face box, the 68 landmarks,
/// the pose axis of the `stored` angles (thick), the `derived` axis (thin,
/// dashed) from the same origin, and the angle values in the top-left corner;
/// with both axes, a legend in the bottom-left corner tells them apart.
/// Points outside the image are clipped. The values are wrapped to the image's
/// width rather than cut; on an image too small to hold them legibly (a tile of
/// a few dozen pixels) they and the legend are left out (scale it up first, see
/// [`crate::figures::show::upscale`]). A drawing failure leaves the copy as far as it got
/// (it cannot fail with the embedded fonts).
pub fn draw_annotation(
    img: &RgbImage,
    ann: &Annotation,
    stored: Option<EulerAngles>,
    derived: Option<EulerAngles>,
) -> RgbImage {
    let (w, h) = img.dimensions();
    if w == 0 || h == 0 || ensure_font().is_err() {
        return img.clone();
    }
    let mut buf = img.as_raw().clone();
    let texts = draw_on(&mut buf, (w, h), ann, stored, derived).unwrap_or_default();
    let Some(mut out) = RgbImage::from_raw(w, h, buf) else {
        return img.clone();
    };
    for t in texts {
        text::draw_rgb(
            &mut out,
            &t.text,
            t.px,
            t.at,
            (Align::Left, VAlign::Top),
            [255, 255, 255],
        );
    }
    out
}

/// A line of text to draw once the shapes are down.
struct PendingText {
    text: String,
    px: f32,
    at: (f32, f32),
}

/// The value lines of the overlay: stored, and re-derived when given.
pub(crate) fn value_lines(
    stored: Option<EulerAngles>,
    derived: Option<EulerAngles>,
) -> Vec<String> {
    let fmt = |p: &EulerAngles| format!("P {:.1}  Y {:.1}  R {:.1}", p.pitch, p.yaw, p.roll);
    let mut lines = Vec::new();
    match (stored, derived) {
        (Some(s), Some(d)) => {
            lines.push(format!("stored {}", fmt(&s)));
            lines.push(format!("re-derived {}", fmt(&d)));
        }
        (Some(s), None) => lines.push(fmt(&s)),
        (None, Some(d)) => lines.push(format!("re-derived {}", fmt(&d))),
        (None, None) => {}
    }
    lines
}

/// Smallest size the overlay's text is drawn at, pixels.
pub(crate) const MIN_TEXT_PX: f32 = 10.0;

/// The size of the overlay's values on an image `w` × `h` and the lines they
/// wrap to, or `None` when they would cover more than 40% of its height.
fn fit_lines(lines: &[String], w: u32, h: u32) -> Option<(f32, Vec<String>)> {
    if lines.is_empty() {
        return Some((MIN_TEXT_PX, Vec::new()));
    }
    let mut px = (h as f32 / 18.0).round().clamp(11.0, 28.0);
    let pad = |px: f32| (px / 4.0).max(2.0);
    let room = |px: f32| w as f32 - 2.0 * pad(px);
    // Shrink to fit one line per value line, down to the smallest size…
    while px > MIN_TEXT_PX && lines.iter().any(|l| text::shape(l, px).width > room(px)) {
        px -= 1.0;
    }
    // …then wrap what is still too wide.
    let wrapped: Vec<String> = lines
        .iter()
        .flat_map(|l| text::wrap(l, px, room(px).max(1.0)))
        .collect();
    let total = wrapped.len() as f32 * (text::shape("Py", px).height() + pad(px));
    (total <= 0.4 * h as f32).then_some((px, wrapped))
}

fn draw_on(
    buf: &mut [u8],
    (w, h): (u32, u32),
    ann: &Annotation,
    stored: Option<EulerAngles>,
    derived: Option<EulerAngles>,
) -> std::result::Result<Vec<PendingText>, super::plot::DrawError> {
    let e = |e: DrawingAreaErrorKind<_>| super::plot::s(e);
    let backend = BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(buf, (w, h))
        .map_err(super::plot::s)?;
    let root = backend.into_drawing_area();
    let scale = (f64::from(w.max(h)) / 400.0).max(0.6);
    let thick = (2.0 * scale).round().max(2.0) as u32;
    let thin = scale.round().max(1.0) as u32;
    let (dash, gap) = (6.0 * scale, 4.0 * scale);

    if let Some(b) = ann.bbox.filter(|b| b.is_finite()) {
        root.draw(&Rectangle::new(
            [px((b.x1, b.y1)), px((b.x2, b.y2))],
            BBOX_COLOR.stroke_width(thin),
        ))
        .map_err(e)?;
    }
    let r = (1.5 * scale).round().max(1.0) as i32;
    for p in &ann.landmarks {
        if p[0].is_finite() && p[1].is_finite() {
            root.draw(&Circle::new(px((p[0], p[1])), r, LANDMARK_COLOR.filled()))
                .map_err(e)?;
        }
    }
    let origin = axis_origin(ann, w, h);
    let len = axis_length(ann, w, h);
    let stored_drawn = stored.filter(EulerAngles::is_finite);
    let derived_drawn = derived.filter(EulerAngles::is_finite);
    if let Some(p) = stored_drawn {
        for (end, color) in axis_ends(&p, origin, len).iter().zip(AXIS_COLORS) {
            root.draw(&PathElement::new(
                vec![px(origin), px(*end)],
                color.stroke_width(thick),
            ))
            .map_err(e)?;
        }
    }
    if let Some(p) = derived_drawn {
        for (end, color) in axis_ends(&p, origin, len).iter().zip(AXIS_COLORS) {
            for (a, b) in dashes(origin, *end, dash, gap) {
                root.draw(&PathElement::new(
                    vec![px(a), px(b)],
                    color.stroke_width(thin),
                ))
                .map_err(e)?;
            }
        }
    }

    // The values, top left, white on a dark box.
    let mut pending = Vec::new();
    let Some((font_px, lines)) = fit_lines(&value_lines(stored, derived), w, h) else {
        root.present().map_err(e)?;
        return Ok(pending);
    };
    let pad = (font_px / 4.0).max(2.0);
    let line_h = text::shape("Py", font_px).height() + pad;
    for (i, line) in lines.iter().enumerate() {
        let tw = text::shape(line, font_px).width;
        let y = pad + i as f32 * line_h;
        root.draw(&Rectangle::new(
            [
                (0, (y - pad / 2.0) as i32),
                (
                    (tw + 2.0 * pad).ceil() as i32,
                    (y + line_h - pad / 2.0).ceil() as i32,
                ),
            ],
            BLACK.mix(0.6).filled(),
        ))
        .map_err(e)?;
        pending.push(PendingText {
            text: line.clone(),
            px: font_px,
            at: (pad, y),
        });
    }

    // The legend, bottom left, when both axes are drawn: solid is stored, dashed re-derived.
    if stored_drawn.is_some() && derived_drawn.is_some() {
        let labels = ["stored", "re-derived"];
        let sample = (3.0 * font_px).round();
        let widest = labels
            .iter()
            .map(|l| text::shape(l, font_px).width)
            .fold(0.0f32, f32::max);
        let box_w = pad * 3.0 + sample + widest;
        let box_h = 2.0 * line_h + pad;
        let top = h as f32 - box_h;
        let text_bottom = pad + lines.len() as f32 * line_h;
        if box_w <= w as f32 && top > text_bottom {
            root.draw(&Rectangle::new(
                [(0, top as i32), (box_w.ceil() as i32, h as i32)],
                BLACK.mix(0.6).filled(),
            ))
            .map_err(e)?;
            for (i, label) in labels.iter().enumerate() {
                let y = top + pad / 2.0 + i as f32 * line_h;
                let mid = f64::from(y + line_h / 2.0 - pad / 4.0);
                let (x0, x1) = (f64::from(pad), f64::from(pad + sample));
                if i == 0 {
                    root.draw(&PathElement::new(
                        vec![px((x0, mid)), px((x1, mid))],
                        WHITE.stroke_width(thick),
                    ))
                    .map_err(e)?;
                } else {
                    for (a, b) in dashes((x0, mid), (x1, mid), dash.min(sample as f64 / 3.0), gap) {
                        root.draw(&PathElement::new(
                            vec![px(a), px(b)],
                            WHITE.stroke_width(thin),
                        ))
                        .map_err(e)?;
                    }
                }
                pending.push(PendingText {
                    text: (*label).to_string(),
                    px: font_px,
                    at: (2.0 * pad + sample, y),
                });
            }
        }
    }
    root.present().map_err(e)?;
    Ok(pending)
}

/// Splits the segment `a`–`b` into dashes of `dash` pixels with `gap` between.
fn dashes(a: (f64, f64), b: (f64, f64), dash: f64, gap: f64) -> Vec<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = dx.hypot(dy);
    if !len.is_finite() || len < 1e-9 || dash <= 0.0 {
        return Vec::new();
    }
    let (ux, uy) = (dx / len, dy / len);
    let mut out = Vec::new();
    let mut t = 0.0;
    while t < len {
        let t2 = (t + dash).min(len);
        out.push(((a.0 + ux * t, a.1 + uy * t), (a.0 + ux * t2, a.1 + uy * t2)));
        t = t2 + gap.max(1.0);
    }
    out
}

/// A contact sheet being filled one tile at a time, so that only the sheet and
/// the tile in hand are in memory ([`crate::figures::show::show_grid`] decodes, scales,
/// draws and drops each image in turn).
///
/// Layout: `columns` (clamped to 1..=64) cells of a `tile_px` square (clamped to
/// 16..=2048) on a dark background, 4 px apart, each with its caption below.
/// Captions are never cut: they wrap onto as many lines as the longest needs
/// (at spaces, else after `_`, `-` or `.`), and the caption strip under every
/// row is as tall as that, at least `tile/9` pixels (14 to 28).
#[derive(Debug, Clone)]
pub(crate) struct Sheet {
    img: RgbImage,
    columns: usize,
    tile: u32,
    pad: u32,
    caption_h: u32,
    font_px: f32,
    line_h: f32,
    captions: Vec<Vec<String>>,
}

impl Sheet {
    /// An empty sheet for tiles with these captions (one tile per caption; an
    /// empty list gives one empty tile).
    pub fn new(captions: &[String], columns: usize, tile_px: u32) -> Sheet {
        let columns = columns.clamp(1, MAX_COLUMNS);
        let tile = tile_px.clamp(16, MAX_TILE_PX);
        let min_caption_h = (tile / 9).clamp(14, 28);
        let font_px = (min_caption_h as f32 * 0.7).round().max(MIN_TEXT_PX);
        let line_h = (text::shape("Py", font_px).height() + 1.0).ceil();
        let wrapped: Vec<Vec<String>> = captions
            .iter()
            .map(|c| text::wrap(c, font_px, tile as f32))
            .collect();
        let most = wrapped.iter().map(Vec::len).max().unwrap_or(1).max(1) as u32;
        // One line fits the strip of old; more lines make it taller.
        let caption_h = if most == 1 {
            min_caption_h
        } else {
            min_caption_h.max(most * line_h as u32 + 4)
        };
        let pad = 4u32;
        let n = captions.len().max(1);
        let cols = columns.min(n) as u32;
        let rows = n.div_ceil(columns) as u32;
        let (sw, sh) = (
            cols * (tile + pad) + pad,
            rows * (tile + caption_h + pad) + pad,
        );
        Sheet {
            img: RgbImage::from_pixel(sw, sh, image::Rgb([32, 32, 32])),
            columns,
            tile,
            pad,
            caption_h,
            font_px,
            line_h,
            captions: wrapped,
        }
    }

    #[cfg(test)]
    /// The height of the caption strip under each row, pixels.
    pub(crate) fn caption_height(&self) -> u32 {
        self.caption_h
    }

    /// The top-left corner of cell `i`.
    fn origin(&self, i: usize) -> (u32, u32) {
        let (c, r) = ((i % self.columns) as u32, (i / self.columns) as u32);
        (
            self.pad + c * (self.tile + self.pad),
            self.pad + r * (self.tile + self.caption_h + self.pad),
        )
    }

    /// Scales `img` to fit the tile square and centres it in cell `i`. A cell
    /// past the captions given to [`Sheet::new`] is ignored.
    pub fn place(&mut self, i: usize, img: &RgbImage) {
        let (w, h) = img.dimensions();
        if w == 0 || h == 0 || i >= self.captions.len() {
            return;
        }
        let (x0, y0) = self.origin(i);
        let tile = self.tile;
        let k = f64::from(tile) / f64::from(w.max(h));
        let (tw, th) = (
            ((f64::from(w) * k).round() as u32).clamp(1, tile),
            ((f64::from(h) * k).round() as u32).clamp(1, tile),
        );
        let (ox, oy) = (x0 + (tile - tw) / 2, y0 + (tile - th) / 2);
        if (tw, th) == (w, h) {
            image::imageops::replace(&mut self.img, img, i64::from(ox), i64::from(oy));
        } else {
            let small = image::imageops::resize(img, tw, th, image::imageops::FilterType::Triangle);
            image::imageops::replace(&mut self.img, &small, i64::from(ox), i64::from(oy));
        }
    }

    /// The sheet with its captions drawn.
    pub fn finish(mut self) -> RgbImage {
        if ensure_font().is_err() {
            return self.img;
        }
        let captions = std::mem::take(&mut self.captions);
        for (i, lines) in captions.iter().enumerate() {
            let (x0, y0) = self.origin(i);
            let block = lines.len() as f32 * self.line_h;
            let top = (y0 + self.tile) as f32 + (self.caption_h as f32 - block) / 2.0;
            for (j, line) in lines.iter().enumerate() {
                text::draw_rgb(
                    &mut self.img,
                    line,
                    self.font_px,
                    ((x0 + self.tile / 2) as f32, top + j as f32 * self.line_h),
                    (Align::Center, VAlign::Top),
                    [235, 235, 235],
                );
            }
        }
        self.img
    }
}

/// Lays `tiles` out as a [`Sheet`] in one go.
pub fn contact_sheet(tiles: &[(String, RgbImage)], columns: usize, tile_px: u32) -> RgbImage {
    let captions: Vec<String> = tiles.iter().map(|(c, _)| c.clone()).collect();
    let mut sheet = Sheet::new(&captions, columns, tile_px);
    for (i, (_, img)) in tiles.iter().enumerate() {
        sheet.place(i, img);
    }
    sheet.finish()
}

/// Encodes `img` as PNG and writes it atomically to `path`; without `force`
/// an existing file is left alone and [`Error::Output`] returned.
pub fn save_png(img: &RgbImage, path: &Path, force: bool) -> Result<()> {
    save_png_dpi(img, path, force, None)
}

/// [`save_png`] recording a resolution (a `pHYs` chunk) when `dpi` is given.
pub fn save_png_dpi(img: &RgbImage, path: &Path, force: bool, dpi: Option<u32>) -> Result<()> {
    let bytes = png_bytes_dpi(img, &path.display().to_string(), dpi)?;
    write_atomic(path, &bytes, force)
}

/// The PNG bytes [`save_png_dpi`] writes (for standard output, `--out -`); `shown`
/// names the output in an error.
pub fn png_bytes_dpi(img: &RgbImage, shown: &str, dpi: Option<u32>) -> Result<Vec<u8>> {
    let (w, h) = img.dimensions();
    let bytes = encode_png_rgb(img.as_raw(), w, h).map_err(|m| Error::Output {
        path: shown.to_string(),
        message: m.to_string(),
    })?;
    Ok(match dpi {
        Some(d) => with_dpi(bytes, d),
        None => bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::BBox;

    fn gray(w: u32, h: u32) -> RgbImage {
        RgbImage::from_pixel(w, h, image::Rgb([128, 128, 128]))
    }

    /// 68 landmarks on a row at y = 20 (x = 10, 12, ...), nose tip moved to (100, 100).
    fn ann() -> Annotation {
        let mut lm: Vec<[f64; 3]> = (0..68)
            .map(|i| [10.0 + 2.0 * i as f64, 20.0, 0.0])
            .collect();
        lm[NOSE_TIP] = [100.0, 100.0, 0.0];
        Annotation {
            landmarks: lm,
            bbox: Some(BBox {
                x1: 40.0,
                y1: 40.0,
                x2: 160.0,
                y2: 170.0,
            }),
            ..Default::default()
        }
    }

    fn is(p: &image::Rgb<u8>, c: RGBColor) -> bool {
        p.0.iter()
            .zip([c.0, c.1, c.2])
            .all(|(a, b)| (i32::from(*a) - i32::from(b)).abs() <= 40)
    }

    #[test]
    fn geometry_by_hand() {
        let a = ann();
        assert_eq!(axis_origin(&a, 200, 200), (100.0, 100.0));
        assert_eq!(axis_length(&a, 200, 200), 60.0);
        let no_lm = Annotation {
            landmarks: Vec::new(),
            ..ann()
        };
        assert_eq!(axis_origin(&no_lm, 200, 200), (100.0, 105.0));
        // Zero pose: x right, y down, z into the image.
        let e = axis_ends(&EulerAngles::default(), (0.0, 0.0), 10.0);
        assert_eq!(e, [(10.0, 0.0), (0.0, 10.0), (0.0, 0.0)]);
        // Roll 90 turns x onto image down.
        let e = axis_ends(&EulerAngles::new(0.0, 0.0, 90.0), (0.0, 0.0), 10.0);
        assert!((e[0].0).abs() < 1e-9 && (e[0].1 - 10.0).abs() < 1e-9);
    }

    #[test]
    fn landmarks_box_axes_and_text_are_drawn() {
        let img = gray(200, 200);
        let out = draw_annotation(&img, &ann(), Some(EulerAngles::default()), None);
        assert_eq!(out.dimensions(), (200, 200));
        // A landmark on the row y = 20 (x = 10 + 2*60 = 130).
        assert!(is(out.get_pixel(130, 20), LANDMARK_COLOR));
        // The box's bottom edge.
        assert!(is(out.get_pixel(120, 170), BBOX_COLOR));
        // Red axis to the right of the nose, green below it.
        assert!(is(out.get_pixel(130, 100), AXIS_COLORS[0]));
        assert!(is(out.get_pixel(100, 130), AXIS_COLORS[1]));
        // Nothing drawn far from every element.
        assert_eq!(out.get_pixel(180, 185).0, [128, 128, 128]);
        // The text box in the top-left corner darkens the grey.
        assert!(out.get_pixel(2, 4).0[0] < 100);
        // The input is untouched.
        assert_eq!(img.get_pixel(130, 100).0, [128, 128, 128]);
    }

    #[test]
    fn yaw_90_points_blue_right_and_roll_90_points_red_down() {
        let a = Annotation {
            landmarks: Vec::new(),
            bbox: None,
            ..ann()
        };
        // Origin at the image centre (100, 100), length 50.
        let out = draw_annotation(
            &gray(200, 200),
            &a,
            Some(EulerAngles::new(0.0, 90.0, 0.0)),
            None,
        );
        assert!(is(out.get_pixel(130, 100), AXIS_COLORS[2]));
        let out = draw_annotation(
            &gray(200, 200),
            &a,
            Some(EulerAngles::new(0.0, 0.0, 90.0)),
            None,
        );
        assert!(is(out.get_pixel(100, 130), AXIS_COLORS[0]));
    }

    #[test]
    fn derived_axis_is_dashed() {
        let a = Annotation {
            landmarks: Vec::new(),
            bbox: None,
            ..ann()
        };
        let out = draw_annotation(&gray(200, 200), &a, None, Some(EulerAngles::default()));
        let red: Vec<bool> = (104..150)
            .map(|x| is(out.get_pixel(x, 100), AXIS_COLORS[0]))
            .collect();
        assert!(red.iter().any(|r| *r) && red.iter().any(|r| !*r), "{red:?}");
    }

    #[test]
    fn bad_input_does_not_panic() {
        let a = Annotation {
            landmarks: vec![[f64::NAN, 1.0, 0.0], [1e12, -1e12, 0.0]],
            bbox: Some(BBox {
                x1: f64::INFINITY,
                y1: 0.0,
                x2: 1.0,
                y2: 1.0,
            }),
            ..Default::default()
        };
        let out = draw_annotation(
            &gray(5, 3),
            &a,
            Some(EulerAngles::new(f64::NAN, 0.0, 0.0)),
            None,
        );
        assert_eq!(out.dimensions(), (5, 3));
        assert_eq!(
            draw_annotation(&gray(0, 0), &a, None, None).dimensions(),
            (0, 0)
        );
    }

    #[test]
    fn values_fit_or_wrap_never_cut() {
        let (st, de) = (
            EulerAngles::new(-0.65, 50.53, -5.35),
            EulerAngles::new(-12.25, -150.5, 175.75),
        );
        let lines = value_lines(Some(st), Some(de));
        assert_eq!(
            lines,
            vec![
                "stored P -0.7  Y 50.5  R -5.3",
                "re-derived P -12.2  Y -150.5  R 175.8"
            ]
        );
        // 415 x 512 (an 81 x 100 crop scaled up to 512): one line each, at the full size.
        let (px, fitted) = fit_lines(&lines, 415, 512).unwrap();
        assert_eq!(fitted, lines);
        assert!(px >= 28.0 * 0.9, "{px}");
        // 120 wide: smaller and wrapped, every word kept, every line inside the image.
        let (px, fitted) = fit_lines(&lines, 120, 400).unwrap();
        assert!(px >= MIN_TEXT_PX);
        assert!(fitted.len() > 2, "{fitted:?}");
        let words = |v: &[String]| {
            v.join(" ")
                .split_whitespace()
                .map(String::from)
                .collect::<Vec<_>>()
        };
        assert_eq!(words(&fitted), words(&lines));
        for l in &fitted {
            assert!(
                text::shape(l, px).width <= 200.0 - 2.0 * (px / 4.0).max(2.0),
                "{l}"
            );
        }
        // The 81 x 100 crop itself: too small to hold them legibly; left out, not cut.
        assert!(fit_lines(&lines, 81, 100).is_none());
    }

    #[test]
    fn legend_tells_stored_from_derived() {
        let a = Annotation {
            landmarks: Vec::new(),
            bbox: None,
            ..ann()
        };
        let img = gray(300, 300);
        let both = draw_annotation(
            &img,
            &a,
            Some(EulerAngles::default()),
            Some(EulerAngles::new(5.0, 5.0, 5.0)),
        );
        let one = draw_annotation(&img, &a, Some(EulerAngles::default()), None);
        // Bottom-left corner: darkened with both axes, untouched with one.
        assert!(both.get_pixel(2, 297).0[0] < 100);
        assert_eq!(one.get_pixel(2, 297).0, [128, 128, 128]);
        // A white solid sample line and a white dashed one, in the legend box.
        let white_runs = |y: u32| {
            let mut runs = Vec::new();
            let mut len = 0;
            for x in 0..120 {
                if both.get_pixel(x, y).0.iter().all(|c| *c > 230) {
                    len += 1;
                } else if len > 0 {
                    runs.push(len);
                    len = 0;
                }
            }
            runs
        };
        let rows: Vec<Vec<u32>> = (230..300).map(white_runs).collect();
        assert!(rows.iter().any(|r| r.iter().any(|l| *l >= 25)), "solid");
        assert!(
            rows.iter()
                .any(|r| r.len() >= 3 && r.iter().all(|l| *l < 12)),
            "dashed"
        );
    }

    #[test]
    fn contact_sheet_layout() {
        let red = RgbImage::from_pixel(100, 50, image::Rgb([255, 0, 0]));
        let blue = RgbImage::from_pixel(30, 60, image::Rgb([0, 0, 255]));
        let tiles = vec![
            ("a very long caption that cannot fit".to_string(), red),
            ("b".to_string(), blue.clone()),
            ("c".to_string(), blue),
        ];
        let sheet = contact_sheet(&tiles, 2, 80);
        // 2 columns, 2 rows, pad 4; the long caption wraps, so the caption strip
        // holds more than one line (at least 2 × 10 px) instead of cutting it.
        let (w, h) = sheet.dimensions();
        assert_eq!(w, 2 * 84 + 4);
        assert_eq!((h - 4) % 2, 0);
        let cap = (h - 4) / 2 - 84;
        assert!(cap >= 2 * 10 + 4, "caption strip {cap}");
        assert_eq!(
            Sheet::new(&["a very long caption that cannot fit".into()], 2, 80).caption_height(),
            cap
        );
        let row2 = 4 + 80 + cap + 4;
        // Tile centres.
        assert_eq!(sheet.get_pixel(4 + 40, 4 + 40).0, [255, 0, 0]);
        assert_eq!(sheet.get_pixel(88 + 40, 4 + 40).0, [0, 0, 255]);
        assert_eq!(sheet.get_pixel(4 + 40, row2 + 40).0, [0, 0, 255]);
        // The red tile is letterboxed (100x50 -> 80x40), background above it.
        assert_eq!(sheet.get_pixel(4 + 40, 6).0, [32, 32, 32]);
        // Caption text under the first tile, in the upper and the lower half of its strip.
        let lit =
            |y0: u32, y1: u32| (4..84).any(|x| (y0..y1).any(|y| sheet.get_pixel(x, y).0[0] > 120));
        assert!(lit(84, 84 + cap / 2));
        assert!(lit(84 + cap / 2, 84 + cap));
        // Captions that fit keep the one-line strip of tile/9 (14 to 28) pixels.
        let short = contact_sheet(&tiles[1..], 2, 80);
        assert_eq!(short.dimensions(), (2 * 84 + 4, 80 + 14 + 4 + 4));
        assert_eq!(contact_sheet(&[], 0, 1).dimensions(), (16 + 8, 16 + 14 + 8));
    }
}
