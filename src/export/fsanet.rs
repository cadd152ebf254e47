//! `--to fsanet-npz`: FSA-Net's preprocessed form, one `DIR/<split>.npz` per
//! split with
//!
//! - `image`: N × size × size × 3 `uint8`, RGB: each head image cropped to its
//!   face box grown by `margin` (default 0.6) of the box's width on the left and
//!   right and of its height on the top and bottom, clamped to the image, and
//!   resized to size × size (bilinear, aspect not kept — as FSA-Net's
//!   preprocessing resizes its crops);
//! - `pose`: N × 3 `float64`, yaw, pitch, roll in degrees (after `--negate`);
//! - `img_size`: the size, as FSA-Net's own `.npz` files carry it.
//!
//! Rows are in the order of the split's images by name, the order of
//! `--to table`.

use std::path::Path;

use ndarray::{Array2, Array4};
use ndarray_npy::NpzWriter;
use rayon::prelude::*;

use super::{ExportOptions, Record};
use crate::error::{Error, Result};
use crate::release::Release;
use crate::sample::{BBox, Split};

/// The default crop side, FSA-Net's 64 pixels.
pub const DEFAULT_SIZE: u32 = 64;
/// The default margin around the face box, a fraction of its size per side:
/// FSA-Net's own, the `--ad` default (0.6) of its 300W-LP / AFLW2000
/// preprocessing script (`data/type1/TYY_create_db_type1.py`, which
/// `run_created_db_type1.sh` runs with `--ad 0.6` for every set) and the `ad`
/// of its demos. See docs/export.md for how the crop otherwise differs.
pub const DEFAULT_MARGIN: f64 = 0.6;
/// The most bytes of crops held for one split.
pub const MAX_CROP_BYTES: u64 = 8 << 30;

/// The pixel rectangle `[x0, x1) × [y0, y1)` cropped from a `w × h` image:
/// the box grown by `margin` per side, clamped to the image. `None` when
/// nothing of it lies inside.
pub fn crop_rect(b: &BBox, margin: f64, w: u32, h: u32) -> Option<(u32, u32, u32, u32)> {
    let (bw, bh) = (b.width(), b.height());
    if bw <= 0.0 || bh <= 0.0 {
        return None;
    }
    let clamp = |v: f64, max: u32| v.clamp(0.0, f64::from(max));
    let x0 = clamp((b.x1 - margin * bw).floor(), w) as u32;
    let x1 = clamp((b.x2 + margin * bw).ceil(), w) as u32;
    let y0 = clamp((b.y1 - margin * bh).floor(), h) as u32;
    let y1 = clamp((b.y2 + margin * bh).ceil(), h) as u32;
    (x1 > x0 && y1 > y0).then_some((x0, y0, x1, y1))
}

/// Decodes a record's image to RGB: a JPEG straight with zune-jpeg in strict
/// mode (truncated or corrupt data fails; the declared size is checked against
/// the pixel limit first), anything else (and a JPEG that does not decode to
/// three channels, e.g. greyscale) through [`Release::load_image`].
fn load_rgb(release: &Release, r: &Record) -> Result<image::RgbImage> {
    use zune_core::bytestream::ZCursor;
    use zune_core::colorspace::ColorSpace;
    use zune_core::options::DecoderOptions;
    let rel = release.image_path(r.split, &r.image);
    let bytes = release.read(&rel)?;
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        return Ok(release.load_image(r.split, &r.image)?.into_rgb8());
    }
    let path = release.display(&rel);
    let fail = |message: String| Error::Image {
        path: path.clone(),
        message,
    };
    let (w, h) = crate::image_io::dimensions(&bytes).map_err(fail)?;
    release.options().limits.check_image_pixels(&path, w, h)?;
    let opts = DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(w as usize)
        .set_max_height(h as usize)
        .jpeg_set_out_colorspace(ColorSpace::RGB);
    let mut dec = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(&bytes[..]), opts);
    let pixels = dec.decode().map_err(|e| fail(format!("{e:?}")))?;
    if pixels.len() != w as usize * h as usize * 3 {
        // Greyscale (or another layout zune-jpeg hands back as is): the general path.
        return Ok(release.load_image(r.split, &r.image)?.into_rgb8());
    }
    image::RgbImage::from_raw(w, h, pixels)
        .ok_or_else(|| fail("decoded size differs from the header's".into()))
}

/// One record's crop, `size × size × 3` bytes.
fn crop(release: &Release, r: &Record, size: u32, margin: f64) -> Result<Vec<u8>> {
    let shown = || release.display(&r.image_path);
    let hint = || crate::hint::Hint::NameKey(crate::schema::KeyRole::BBox);
    let b = r.bbox.ok_or_else(|| {
        Error::Npz {
            path: release
                .npz_for(r.split, &r.image)
                .map_or_else(shown, |n| release.display(&release.npz_path(r.split, n))),
            message: format!(
                "no face box: fsanet-npz crops from the box{}",
                hint().clause(" (name its key with ", ")")
            ),
        }
        .with_hint(hint())
    })?;
    let img = load_rgb(release, r)?;
    let (w, h) = img.dimensions();
    let (x0, y0, x1, y1) = crop_rect(&b, margin, w, h).ok_or_else(|| Error::Image {
        path: shown(),
        message: format!(
            "the face box [{}, {}, {}, {}] grown by {margin} holds no pixel of the {w}×{h} image",
            b.x1, b.y1, b.x2, b.y2
        ),
    })?;
    Ok(resize_triangle(
        img.as_raw(),
        w as usize,
        (
            x0 as usize,
            y0 as usize,
            (x1 - x0) as usize,
            (y1 - y0) as usize,
        ),
        size as usize,
    ))
}

/// The source span and normalised weights of each output pixel along one axis
/// of a triangle-filter resize from `src` to `dst` pixels, computed as the
/// `image` crate's `resize` computes them (the same `f32` operations in the
/// same order).
fn triangle_taps(src: usize, dst: usize) -> Vec<(usize, Vec<f32>)> {
    let ratio = src as f32 / dst as f32;
    let sratio = if ratio < 1.0 { 1.0 } else { ratio };
    let support = sratio;
    (0..dst)
        .map(|o| {
            let centre = (o as f32 + 0.5) * ratio;
            let left = ((centre - support).floor() as i64).clamp(0, src as i64 - 1);
            let right = ((centre + support).ceil() as i64).clamp(left + 1, src as i64);
            let centre = centre - 0.5;
            let mut ws: Vec<f32> = (left..right)
                .map(|i| {
                    let x = (i as f32 - centre) / sratio;
                    if x.abs() < 1.0 {
                        1.0 - x.abs()
                    } else {
                        0.0
                    }
                })
                .collect();
            let sum: f32 = ws.iter().fold(0.0, |a, w| a + w);
            for w in &mut ws {
                *w /= sum;
            }
            (left as usize, ws)
        })
        .collect()
}

/// `v` clamped to 0–255 and rounded half away from zero, as `f32::round`
/// (without a call into libm on CPUs without a rounding instruction).
fn round_byte(v: f32) -> u8 {
    let v = v.clamp(0.0, 255.0);
    let k = v as u32; // truncates; exact for 0 <= v <= 255
    (if v - k as f32 >= 0.5 { k + 1 } else { k }) as u8
}

/// The rectangle `(x0, y0, width, height)` of an RGB image `stride` pixels
/// wide resized to `size × size` with a triangle (bilinear) filter: the bytes
/// `image::imageops::resize(&crop, size, size, FilterType::Triangle)` returns
/// for that crop (rows first, then columns, `f32` sums in the same order,
/// rounded half away from zero), without copying the crop out first or going
/// through the generic pixel accessors.
pub fn resize_triangle(
    rgb: &[u8],
    stride: usize,
    rect: (usize, usize, usize, usize),
    size: usize,
) -> Vec<u8> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { resize_triangle_avx2(rgb, stride, rect, size) };
    }
    resize_triangle_body(rgb, stride, rect, size)
}

/// [`resize_triangle`] compiled for AVX2 (8 sums per instruction instead of
/// 4). The same additions and multiplications in the same order (no fused
/// multiply-add), so the same bytes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn resize_triangle_avx2(
    rgb: &[u8],
    stride: usize,
    rect: (usize, usize, usize, usize),
    size: usize,
) -> Vec<u8> {
    resize_triangle_body(rgb, stride, rect, size)
}

#[inline(always)]
fn resize_triangle_body(
    rgb: &[u8],
    stride: usize,
    rect: (usize, usize, usize, usize),
    size: usize,
) -> Vec<u8> {
    let (x0, y0, cw, ch) = rect;
    if cw == 0 || ch == 0 {
        return vec![0; size * size * 3];
    }
    let row = |y: usize| &rgb[((y0 + y) * stride + x0) * 3..((y0 + y) * stride + x0 + cw) * 3];
    if cw == size && ch == size {
        return (0..ch).flat_map(|y| row(y).iter().copied()).collect();
    }
    // Rows: size × cw × 3 sums, each summed over its taps in order (as the
    // `image` crate does), `LANES` values at a time held in registers.
    const LANES: usize = 32;
    let n = cw * 3;
    let mut tmp = vec![0f32; size * n];
    for (out, (left, ws)) in tmp.chunks_exact_mut(n).zip(triangle_taps(ch, size)) {
        let rows: Vec<(&[u8], f32)> = ws
            .iter()
            .enumerate()
            .map(|(i, &w)| (row(left + i), w))
            .collect();
        let mut x = 0;
        while x + LANES <= n {
            let mut acc = [0f32; LANES];
            for &(r, w) in &rows {
                let src: &[u8; LANES] = r[x..x + LANES].try_into().expect("a full lane chunk");
                for (a, &v) in acc.iter_mut().zip(src) {
                    *a += f32::from(v) * w;
                }
            }
            out[x..x + LANES].copy_from_slice(&acc);
            x += LANES;
        }
        for &(r, w) in &rows {
            for (t, &v) in out[x..].iter_mut().zip(&r[x..]) {
                *t += f32::from(v) * w;
            }
        }
    }
    // Columns: the sums transposed (column-major, cw × size × 3) so that each
    // output column sums whole contiguous columns, in tap order.
    let m = size * 3;
    let mut cols_t = vec![0f32; cw * m];
    for (y, src) in tmp.chunks_exact(n).enumerate() {
        for (x, px) in src.chunks_exact(3).enumerate() {
            cols_t[x * m + y * 3..x * m + y * 3 + 3].copy_from_slice(px);
        }
    }
    let mut dst = vec![0u8; size * m];
    let mut acc = vec![0f32; m];
    for (outx, (left, ws)) in triangle_taps(cw, size).into_iter().enumerate() {
        acc.fill(0.0);
        for (i, &w) in ws.iter().enumerate() {
            let src = &cols_t[(left + i) * m..(left + i + 1) * m];
            for (a, &v) in acc.iter_mut().zip(src) {
                *a += v * w;
            }
        }
        for (y, px) in acc.chunks_exact(3).enumerate() {
            let at = (y * size + outx) * 3;
            for (d, &v) in dst[at..at + 3].iter_mut().zip(px) {
                *d = round_byte(v);
            }
        }
    }
    dst
}

/// Writes `<split>.npz` for every split into `dir`.
pub fn write(
    release: &Release,
    dir: &Path,
    records: &[Record],
    splits: &[Split],
    options: &ExportOptions,
    progress: &dyn crate::progress::Progress,
) -> Result<()> {
    let size = options.size;
    if !(8..=1024).contains(&size) {
        return Err(Error::Invalid(format!(
            "crop size {size}: expected 8 to 1024 pixels"
        )));
    }
    if !(0.0..=4.0).contains(&options.margin) {
        return Err(Error::Invalid(format!(
            "margin {}: expected 0 to 4 (a fraction of the box per side)",
            options.margin
        )));
    }
    let side = size as usize;
    let per = side * side * 3;
    for &split in splits {
        let part: Vec<&Record> = records.iter().filter(|r| r.split == split).collect();
        let bytes = (part.len() * per) as u64;
        if bytes > MAX_CROP_BYTES {
            return Err(Error::Invalid(format!(
                "{} crops of {size}×{size} need {bytes} bytes, more than {MAX_CROP_BYTES}: choose a smaller size",
                part.len()
            )));
        }
        let mut images = Array4::<u8>::zeros((part.len(), side, side, 3));
        let flat = images
            .as_slice_mut()
            .ok_or_else(|| Error::Invalid("crop array is not contiguous".into()))?;
        flat.par_chunks_mut(per.max(1))
            .zip(part.par_iter())
            .try_for_each(|(dst, r)| {
                dst.copy_from_slice(&crop(release, r, size, options.margin)?);
                progress.inc(1);
                Ok::<(), Error>(())
            })?;
        let mut pose = Array2::<f64>::zeros((part.len(), 3));
        for (i, r) in part.iter().enumerate() {
            let (p, y, ro) = options.negate.apply(r);
            pose[[i, 0]] = y;
            pose[[i, 1]] = p;
            pose[[i, 2]] = ro;
        }
        let path = dir.join(format!("{}.npz", split.name()));
        let err = |e: String| Error::Output {
            path: path.display().to_string(),
            message: e,
        };
        let file = std::fs::File::create(&path).map_err(|e| Error::io(path.display(), e))?;
        let mut npz = NpzWriter::new(std::io::BufWriter::new(file));
        npz.add_array("image", &images)
            .map_err(|e| err(e.to_string()))?;
        npz.add_array("pose", &pose)
            .map_err(|e| err(e.to_string()))?;
        npz.add_array("img_size", &ndarray::arr0(i64::from(size)))
            .map_err(|e| err(e.to_string()))?;
        let w = npz.finish().map_err(|e| err(e.to_string()))?;
        w.into_inner()
            .map_err(|e| err(e.to_string()))?
            .sync_all()
            .map_err(|e| err(e.to_string()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic noise image, `w × h` RGB.
    fn noise(w: u32, h: u32, seed: u32) -> image::RgbImage {
        let mut x = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
        image::RgbImage::from_fn(w, h, |_, _| {
            let mut px = [0u8; 3];
            for c in &mut px {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                *c = (x >> 24) as u8;
            }
            image::Rgb(px)
        })
    }

    #[test]
    fn bytes_round_as_f32_round() {
        let mut v = -3.0f32;
        while v < 260.0 {
            assert_eq!(round_byte(v), v.clamp(0.0, 255.0).round() as u8, "{v}");
            v += 0.03125;
        }
        for v in [
            0.49999997f32,
            0.5,
            1.4999999,
            2.5,
            254.49998,
            254.5,
            255.0,
            f32::MAX,
        ] {
            assert_eq!(round_byte(v), v.clamp(0.0, 255.0).round() as u8, "{v}");
        }
    }

    #[test]
    fn the_resize_gives_the_image_crates_bytes() {
        // Down (integer and fractional ratios), up, equal, one-pixel crops.
        let cases = [
            (400, 300, (37, 11, 301, 257), 64),
            (200, 200, (0, 0, 200, 200), 64),
            (90, 70, (5, 3, 64, 64), 64),
            (90, 70, (10, 20, 17, 9), 32),
            (50, 50, (49, 0, 1, 50), 8),
            (640, 480, (100, 50, 129, 383), 100),
        ];
        for (k, (w, h, (x0, y0, cw, ch), size)) in cases.into_iter().enumerate() {
            let img = noise(w, h, k as u32);
            let part = image::imageops::crop_imm(&img, x0, y0, cw, ch).to_image();
            let want =
                image::imageops::resize(&part, size, size, image::imageops::FilterType::Triangle);
            let rect = (x0 as usize, y0 as usize, cw as usize, ch as usize);
            let want = want.into_raw();
            let got = resize_triangle(img.as_raw(), w as usize, rect, size as usize);
            assert_eq!(got, want, "case {k}");
            // The portable path too, whichever the CPU takes above.
            let got = resize_triangle_body(img.as_raw(), w as usize, rect, size as usize);
            assert_eq!(got, want, "case {k}, portable");
        }
    }

    #[test]
    fn the_crop_grows_by_the_margin_and_is_clamped() {
        let b = BBox {
            x1: 20.0,
            y1: 30.0,
            x2: 70.0,
            y2: 130.0,
        };
        // 50 wide, 100 high: 20 px and 40 px per side at 0.4.
        assert_eq!(crop_rect(&b, 0.4, 200, 300), Some((0, 0, 90, 170)));
        assert_eq!(crop_rect(&b, 0.0, 200, 300), Some((20, 30, 70, 130)));
        assert_eq!(crop_rect(&b, 0.4, 80, 150), Some((0, 0, 80, 150)));
        let outside = BBox {
            x1: 500.0,
            y1: 500.0,
            x2: 600.0,
            y2: 600.0,
        };
        assert_eq!(crop_rect(&outside, 0.1, 200, 300), None);
        let empty = BBox { x2: 20.0, ..b };
        assert_eq!(crop_rect(&empty, 0.4, 200, 300), None);
    }

    #[test]
    fn the_default_margin_is_fsanets() {
        assert_eq!(DEFAULT_MARGIN, 0.6);
        // A 50 × 100 box at (100, 50): 30 px left and right, 60 px above
        // (clamped at the top edge) and below.
        let b = BBox {
            x1: 100.0,
            y1: 50.0,
            x2: 150.0,
            y2: 150.0,
        };
        assert_eq!(
            crop_rect(&b, DEFAULT_MARGIN, 400, 300),
            Some((70, 0, 180, 210))
        );
        // Fractional corners round outwards.
        let f = BBox {
            x1: 100.5,
            y1: 50.25,
            x2: 149.5,
            y2: 150.75,
        };
        // 49 wide: 29.4 px; 100.5 high: 60.3 px.
        assert_eq!(
            crop_rect(&f, DEFAULT_MARGIN, 400, 300),
            Some((71, 0, 179, 212))
        );
    }
}
