//! Draws a simple face-like head crop (background, skin, eyes, mouth, dark dots at
//! the landmarks) and encodes it as JPEG.

use image::codecs::jpeg::JpegEncoder;
use image::{Rgb, RgbImage};
use rand::Rng;

use crate::error::{Error, Result};

type Color = [u8; 3];

fn mix(a: Color, b: Color, t: f64) -> Color {
    let f = |x: u8, y: u8| {
        (f64::from(x) * (1.0 - t) + f64::from(y) * t)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2])]
}

fn random_color<R: Rng>(rng: &mut R, lo: u8, hi: u8) -> Color {
    [
        rng.random_range(lo..=hi),
        rng.random_range(lo..=hi),
        rng.random_range(lo..=hi),
    ]
}

/// Fills a polygon (even-odd rule) by scanlines.
fn fill_polygon(img: &mut RgbImage, pts: &[[f64; 2]], color: Color) {
    if pts.len() < 3 {
        return;
    }
    let (w, h) = (img.width() as i64, img.height() as i64);
    let ymin = pts
        .iter()
        .map(|p| p[1])
        .fold(f64::MAX, f64::min)
        .floor()
        .max(0.0) as i64;
    let ymax = pts
        .iter()
        .map(|p| p[1])
        .fold(f64::MIN, f64::max)
        .ceil()
        .min((h - 1) as f64) as i64;
    let mut xs: Vec<f64> = Vec::with_capacity(pts.len());
    for y in ymin..=ymax {
        let yc = y as f64 + 0.5;
        xs.clear();
        for i in 0..pts.len() {
            let a = pts[i];
            let b = pts[(i + 1) % pts.len()];
            if (a[1] <= yc && b[1] > yc) || (b[1] <= yc && a[1] > yc) {
                xs.push(a[0] + (yc - a[1]) / (b[1] - a[1]) * (b[0] - a[0]));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks(2) {
            if let [x0, x1] = pair {
                let start = (x0 - 0.5).ceil().max(0.0) as i64;
                let end = (x1 - 0.5).floor().min((w - 1) as f64) as i64;
                for x in start..=end {
                    img.put_pixel(x as u32, y as u32, Rgb(color));
                }
            }
        }
    }
}

/// The convex hull of a point set, counter-clockwise (Andrew's monotone chain).
fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(pts.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Fills an axis-aligned ellipse.
fn fill_ellipse(img: &mut RgbImage, c: [f64; 2], rx: f64, ry: f64, color: Color) {
    if rx <= 0.0 || ry <= 0.0 {
        return;
    }
    let (w, h) = (f64::from(img.width()), f64::from(img.height()));
    let y0 = (c[1] - ry).floor().max(0.0) as u32;
    let y1 = (c[1] + ry).ceil().min(h - 1.0).max(0.0) as u32;
    let x0 = (c[0] - rx).floor().max(0.0) as u32;
    let x1 = (c[0] + rx).ceil().min(w - 1.0).max(0.0) as u32;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let dx = (f64::from(x) + 0.5 - c[0]) / rx;
            let dy = (f64::from(y) + 0.5 - c[1]) / ry;
            if dx * dx + dy * dy <= 1.0 {
                img.put_pixel(x, y, Rgb(color));
            }
        }
    }
}

/// Draws a face for 68 landmarks on a `width` × `height` canvas.
pub fn draw<R: Rng>(rng: &mut R, width: u32, height: u32, lm: &[[f64; 2]]) -> RgbImage {
    let mut img = RgbImage::new(width, height);
    // Background: a vertical gradient between two colours, and a block of a third.
    let top = random_color(rng, 40, 230);
    let bottom = random_color(rng, 20, 200);
    for y in 0..height {
        let c = mix(top, bottom, f64::from(y) / f64::from(height.max(1)));
        for x in 0..width {
            img.put_pixel(x, y, Rgb(c));
        }
    }
    let block = random_color(rng, 30, 220);
    let bx = rng.random_range(0..width.max(1));
    let by = rng.random_range(0..height.max(1));
    for y in by..height {
        for x in bx..width.min(bx + width / 3 + 1) {
            img.put_pixel(x, y, Rgb(block));
        }
    }
    // Clutter: a few discs in other colours, so that no two backgrounds look alike.
    for _ in 0..rng.random_range(2..5u32) {
        let c = [
            rng.random_range(0.0..f64::from(width)),
            rng.random_range(0.0..f64::from(height)),
        ];
        let r = rng.random_range(0.05..0.25) * f64::from(width);
        let color = random_color(rng, 10, 245);
        fill_ellipse(&mut img, c, r, r * rng.random_range(0.5..1.5), color);
    }
    if lm.len() < 68 {
        return img;
    }
    let w = f64::from(width);
    // Skin tones from light to deep brown.
    let skin = mix([224, 182, 148], [112, 72, 48], rng.random::<f64>());
    let hair = mix([20, 16, 14], [70, 50, 36], rng.random::<f64>());
    let lips = mix(skin, [150, 60, 60], 0.55);

    // "Up" in the image: from the chin towards the nose bridge.
    let up = [lm[27][0] - lm[8][0], lm[27][1] - lm[8][1]];
    let up_len = (up[0] * up[0] + up[1] * up[1]).sqrt().max(1.0);
    let u = [up[0] / up_len, up[1] / up_len];

    // Hair: an ellipse behind the upper head.
    let cx = (lm[0][0] + lm[16][0]) / 2.0 + u[0] * up_len * 0.35;
    let cy = (lm[0][1] + lm[16][1]) / 2.0 + u[1] * up_len * 0.35;
    let half_w = ((lm[16][0] - lm[0][0]).abs() / 2.0).max(up_len * 0.4) * 1.1;
    fill_ellipse(&mut img, [cx, cy], half_w, up_len * 0.75, hair);

    // Face: the convex hull of the landmarks and of the brows raised into a forehead
    // (a hull stays one clean shape at large yaw, where the jaw line folds).
    let mut face: Vec<[f64; 2]> = lm.to_vec();
    for p in &lm[17..27] {
        face.push([p[0] + u[0] * up_len * 0.35, p[1] + u[1] * up_len * 0.35]);
    }
    fill_polygon(&mut img, &convex_hull(face), skin);

    // Eyes and mouth.
    let white = [235, 232, 225];
    fill_polygon(&mut img, &lm[36..42], white);
    fill_polygon(&mut img, &lm[42..48], white);
    fill_polygon(&mut img, &lm[48..60], lips);
    fill_polygon(&mut img, &lm[60..68], mix(lips, [40, 10, 10], 0.5));
    let eye_r = (w / 60.0).max(1.0);
    for (a, b) in [(37, 40), (43, 46)] {
        let c = [(lm[a][0] + lm[b][0]) / 2.0, (lm[a][1] + lm[b][1]) / 2.0];
        fill_ellipse(&mut img, c, eye_r, eye_r, [40, 28, 20]);
    }
    // Dark dots at every landmark, so overlays can be checked by eye.
    let r = (w / 110.0).max(1.0);
    let dot = [18, 18, 18];
    for p in lm {
        fill_ellipse(&mut img, *p, r, r, dot);
    }
    img
}

/// Encodes an image as baseline JPEG at `quality` (1–100).
pub(crate) fn encode_jpeg(img: &RgbImage, quality: u8, name: &str) -> Result<Vec<u8>> {
    let mut buf = Vec::with_capacity(img.len() / 8 + 1024);
    JpegEncoder::new_with_quality(&mut buf, quality)
        .encode_image(img)
        .map_err(|e| Error::Image {
            path: name.to_string(),
            message: format!("JPEG encoding failed: {e}"),
        })?;
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_an_inner_point() {
        let h = convex_hull(vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 1.0],
            [2.0, 2.0],
            [0.0, 2.0],
        ]);
        assert_eq!(h, vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]);
    }

    #[test]
    fn polygon_fill_covers_pixel_centres_inside() {
        let mut img = RgbImage::new(10, 10);
        fill_polygon(
            &mut img,
            &[[2.0, 2.0], [6.0, 2.0], [6.0, 5.0], [2.0, 5.0]],
            [255, 0, 0],
        );
        let red = img.pixels().filter(|p| p.0 == [255, 0, 0]).count();
        // pixel centres x in 2.5..5.5 (4), y in 2.5..4.5 (3)
        assert_eq!(red, 12);
        assert_eq!(img.get_pixel(2, 2).0, [255, 0, 0]);
        assert_eq!(img.get_pixel(6, 2).0, [0, 0, 0]);
    }
}
