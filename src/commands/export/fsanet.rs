//! `--to fsanet-npz`: FSA-Net's preprocessed form, one `DIR/<split>.npz` per
//! split with
//!
//! - `image`: N × size × size × 3 `uint8`, BGR by default (the order of
//!   FSA-Net's own files, read with `cv2.imread`; [`Channels`]): each head image cropped to its
//!   face box grown by `margin` (default 0.6) of the box's width on the left and
//!   right and of its height on the top and bottom, clamped to the image, and
//!   resized to size × size (bilinear, aspect not kept — as FSA-Net's
//!   preprocessing resizes its crops);
//! - `pose`: N × 3 `float64`, yaw, pitch, roll in degrees (after `--negate`);
//! - `img_size`: the size, as FSA-Net's own `.npz` files carry it;
//! - `channels`: the channel order, `b"BGR"` or `b"RGB"` (NumPy `|S3`).
//!
//! Rows are in the order of the split's images by name, the order of
//! `--to table`.

use std::path::Path;

use ndarray::{Array2, Array4};
use ndarray_npy::NpzWriter;
use rayon::prelude::*;

use super::place::ReleaseDir;
use super::{ExportOptions, Record};
use crate::error::{Error, Result};
use crate::release::limits::Permit;
use crate::release::Release;
use crate::sample::{BBox, Split};

/// The default crop side, FSA-Net's 64 pixels.
pub(crate) const DEFAULT_SIZE: u32 = 64;
/// The default margin around the face box, a fraction of its size per side:
/// FSA-Net's own, the `--ad` default (0.6) of its 300W-LP / AFLW2000
/// preprocessing script (`data/type1/TYY_create_db_type1.py`, which
/// `run_created_db_type1.sh` runs with `--ad 0.6` for every set) and the `ad`
/// of its demos. See docs/export.md for how the crop otherwise differs.
pub const DEFAULT_MARGIN: f64 = 0.6;
/// The channel order of the crops.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Channels {
    /// Blue, green, red: what FSA-Net's own `.npz` files hold (its database
    /// script reads with `cv2.imread`), so its released models and demos.
    #[default]
    Bgr,
    /// Red, green, blue.
    Rgb,
}

impl Channels {
    /// The name recorded in the file.
    pub fn name(self) -> &'static str {
        match self {
            Channels::Bgr => "BGR",
            Channels::Rgb => "RGB",
        }
    }
}

/// A NumPy fixed-width byte string of three bytes (`|S3`), for `channels`.
#[derive(Debug, Clone, Copy)]
struct Bytes3([u8; 3]);

/// Three plain bytes, written exactly as the `|S3` type descriptor says.
impl ndarray_npy::WritableElement for Bytes3 {
    fn type_descriptor() -> py_literal::Value {
        py_literal::Value::String("|S3".into())
    }
    fn write<W: std::io::Write>(
        &self,
        mut writer: W,
    ) -> std::result::Result<(), ndarray_npy::WriteDataError> {
        writer.write_all(&self.0)?;
        Ok(())
    }
    fn write_slice<W: std::io::Write>(
        slice: &[Self],
        mut writer: W,
    ) -> std::result::Result<(), ndarray_npy::WriteDataError> {
        for v in slice {
            writer.write_all(&v.0)?;
        }
        Ok(())
    }
}

/// The most bytes of crops held for one split.
pub(crate) const MAX_CROP_BYTES: u64 = 8 << 30;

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
/// three channels, e.g. greyscale) through the general decoder
/// ([`crate::release::image_io::decode`], the one [`Release::load_image`] uses). The
/// file is read once: every path decodes the bytes of that one read.
pub fn load_rgb(release: &Release, r: &Record) -> Result<image::RgbImage> {
    load_rgb_from(release, None, r, &|_, _| 0).map(|(img, _)| img)
}

/// The bytes a `w × h` image decoded to RGB holds at its peak, counted in the
/// run's budget while it is decoded and used: its 3 bytes a pixel and as much
/// again for the decoder's component planes.
pub const RGB_DECODE_BYTES_PER_PIXEL: u64 = 6;

/// The bytes a crop of a `w × h` image holds beside the decoded image (see
/// [`crop_rect`]): the rectangle copied out, the resizer's one-pass rows
/// (`size` columns of the rectangle's height) and the `size × size` output,
/// 3 bytes a pixel each.
pub fn crop_bytes(rect: Option<(u32, u32, u32, u32)>, size: u32) -> u64 {
    let size = u64::from(size);
    let (cw, ch) = rect.map_or((0, 0), |(x0, y0, x1, y1)| {
        (u64::from(x1 - x0), u64::from(y1 - y0))
    });
    3 * (cw * ch + size * ch + size * size)
}

/// Reads a record's image once: from a release folder, from the handle
/// [`ReleaseDir::open_file`] opened and checked to be a regular file inside
/// the release (the check export's image placement makes); from a zip, the
/// entry. Bounded by the entry limit and charged to the run's budget, as
/// [`Release::read`] does.
fn read_image(
    release: &Release,
    dir: Option<&ReleaseDir>,
    rel: &str,
) -> Result<crate::release::limits::Held> {
    let Some(dir) = dir else {
        return release.read(rel);
    };
    let on_disk = format!("{}{rel}", release.root_prefix());
    let (f, len) = dir.open_file(Path::new(&on_disk))?;
    let limit = release.options().limits.max_entry_bytes;
    let permit = release.budget().reserve(len.min(limit));
    let full = Path::new(release.location()).join(&on_disk);
    let bytes = crate::release::source::read_opened(f, len, &full, limit)?;
    Ok(crate::release::limits::Budget::hold(bytes, permit))
}

/// [`load_rgb`] reading through `dir` where the release is a folder. The
/// decoded pixels ([`RGB_DECODE_BYTES_PER_PIXEL`]) and what the caller makes
/// of them (`extra(width, height)` bytes) hold a share of the run's budget
/// from before the decode until the caller drops the permit returned; the
/// file's bytes hold theirs meanwhile ([`read_image`]), so threads cropping
/// large images wait for room instead of piling up.
fn load_rgb_from(
    release: &Release,
    dir: Option<&ReleaseDir>,
    r: &Record,
    extra: &dyn Fn(u32, u32) -> u64,
) -> Result<(image::RgbImage, Permit)> {
    use zune_core::bytestream::ZCursor;
    use zune_core::colorspace::ColorSpace;
    use zune_core::options::DecoderOptions;
    let rel = release.image_path(r.split, &r.image);
    let bytes = read_image(release, dir, &rel)?;
    let path = release.display(&rel);
    let limits = &release.options().limits;
    let hold = |w: u32, h: u32| {
        let pixels = u64::from(w) * u64::from(h);
        release.budget().reserve(
            pixels
                .saturating_mul(RGB_DECODE_BYTES_PER_PIXEL)
                .saturating_add(extra(w, h)),
        )
    };
    let general = |permit: Permit| -> Result<(image::RgbImage, Permit)> {
        let img =
            crate::release::image_io::decode(&path, &bytes, limits, release.budget())?.into_rgb8();
        Ok((img, permit))
    };
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        // Held only once the header is known to be within the pixel limit
        // (else the decoder refuses it, holding nothing).
        let permit = match crate::release::image_io::dimensions(&bytes) {
            Ok((w, h)) if limits.check_image_pixels(&path, w, h).is_ok() => hold(w, h),
            _ => release.budget().reserve(0),
        };
        return general(permit);
    }
    let fail = |message: String| Error::Image {
        path: path.clone(),
        message,
    };
    let (w, h) = crate::release::image_io::dimensions(&bytes).map_err(|source| Error::Decode {
        path: path.clone(),
        source,
    })?;
    limits.check_image_pixels(&path, w, h)?;
    let permit = hold(w, h);
    let opts = DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(w as usize)
        .set_max_height(h as usize)
        .jpeg_set_out_colorspace(ColorSpace::RGB);
    let mut dec = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(&bytes[..]), opts);
    let pixels = dec.decode().map_err(|e| fail(format!("{e:?}")))?;
    if pixels.len() != w as usize * h as usize * 3 {
        // Greyscale (or another layout zune-jpeg hands back as is): the general path.
        drop(pixels);
        return general(permit);
    }
    let img = image::RgbImage::from_raw(w, h, pixels)
        .ok_or_else(|| fail("decoded size differs from the header's".into()))?;
    Ok((img, permit))
}

/// One record's crop, `size × size × 3` bytes: the face box grown by `margin`
/// ([`crop_rect`]) and resized ([`resize_crop`]), the pixels `--to fsanet-npz`
/// writes (the Python binding's `HeadPoseDataset` reads them through this too).
pub fn crop(release: &Release, r: &Record, size: u32, margin: f64) -> Result<Vec<u8>> {
    crop_from(release, None, r, size, margin)
}

/// [`crop`] reading through `dir` where the release is a folder.
fn crop_from(
    release: &Release,
    dir: Option<&ReleaseDir>,
    r: &Record,
    size: u32,
    margin: f64,
) -> Result<Vec<u8>> {
    let shown = || release.display(&r.image_path);
    let hint = || crate::error::hint::Hint::NameKey(crate::release::schema::KeyRole::BBox);
    let b = r.bbox.ok_or_else(|| {
        Error::Npz {
            path: release
                .npz_for(r.split, &r.image)
                .map_or_else(shown, |n| release.display(&release.npz_path(r.split, n))),
            message: String::new(),
        }
        .advised(
            hint(),
            crate::error::hint::Text::new("no face box: fsanet-npz crops from the box").clause(
                " (name its key with ",
                hint(),
                ")",
            ),
        )
    })?;
    // The crop's buffers are counted with the decoded image's, from the header.
    let (img, _permit) = load_rgb_from(release, dir, r, &|w, h| {
        crop_bytes(crop_rect(&b, margin, w, h), size)
    })?;
    let (w, h) = img.dimensions();
    let (x0, y0, x1, y1) = crop_rect(&b, margin, w, h).ok_or_else(|| Error::Image {
        path: shown(),
        message: format!(
            "the face box [{}, {}, {}, {}] grown by {margin} holds no pixel of the {w}×{h} image",
            b.x1, b.y1, b.x2, b.y2
        ),
    })?;
    resize_crop(img.as_raw(), w, h, (x0, y0, x1 - x0, y1 - y0), size).map_err(|message| {
        Error::Image {
            path: shown(),
            message: format!("resizing the crop: {message}"),
        }
    })
}

/// The rectangle `(x0, y0, width, height)` of a `width × height` RGB image
/// resized to `size × size` as FSA-Net's preprocessing resizes its crops:
/// `cv2.resize(crop, (size, size))`, OpenCV's default INTER_LINEAR (bilinear
/// with a fixed two-tap kernel: no anti-aliasing when shrinking), here by
/// `fast_image_resize`'s `Interpolation(Bilinear)`. The rectangle is copied
/// out first, so that, as in OpenCV, the pixels at its edges are repeated
/// rather than those beyond it read. Within one level of OpenCV's bytes
/// (tested against values committed from OpenCV, fixtures/export/cv2_resize.py).
pub fn resize_crop(
    rgb: &[u8],
    width: u32,
    height: u32,
    rect: (u32, u32, u32, u32),
    size: u32,
) -> std::result::Result<Vec<u8>, crate::error::ResizeError> {
    use fast_image_resize as fr;
    let (x0, y0, cw, ch) = rect;
    let (x0, y0, cw, ch, w) = (
        x0 as usize,
        y0 as usize,
        cw as usize,
        ch as usize,
        width as usize,
    );
    if x0 + cw > w || (y0 + ch) * w * 3 > rgb.len() || rgb.len() != w * height as usize * 3 {
        return Err(crate::error::ResizeError::Outside {
            x: x0,
            y: y0,
            width: cw,
            height: ch,
            image_width: width,
            image_height: height,
        });
    }
    let mut dst = fr::images::Image::new(size, size, fr::PixelType::U8x3);
    let options =
        fr::ResizeOptions::new().resize_alg(fr::ResizeAlg::Interpolation(fr::FilterType::Bilinear));
    // The whole image is resized in place; a part of it is copied out first.
    let copied;
    let pixels = if (x0, y0, cw, ch) == (0, 0, w, height as usize) {
        rgb
    } else {
        let mut crop = Vec::with_capacity(cw * ch * 3);
        for y in y0..y0 + ch {
            crop.extend_from_slice(&rgb[(y * w + x0) * 3..(y * w + x0 + cw) * 3]);
        }
        copied = crop;
        &copied[..]
    };
    let src = fr::images::ImageRef::new(rect.2, rect.3, pixels, fr::PixelType::U8x3)?;
    fr::Resizer::new().resize(&src, &mut dst, &options)?;
    Ok(dst.into_vec())
}

/// Writes `<split>.npz` for every split into `dir`.
pub fn write(
    release: &Release,
    dir: &Path,
    records: &[Record],
    splits: &[Split],
    options: &ExportOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<()> {
    let size = options.size;
    if !(8..=1024).contains(&size) {
        return Err(crate::error::OptionError::CropSize { size }.into());
    }
    if !(0.0..=4.0).contains(&options.margin) {
        return Err(crate::error::OptionError::Margin {
            margin: options.margin,
        }
        .into());
    }
    let side = size as usize;
    let per = side * side * 3;
    // A folder's images are read from handles checked to be inside it.
    let from = if release.is_zip() {
        None
    } else {
        Some(ReleaseDir::open(Path::new(release.location()))?)
    };
    for &split in splits {
        let part: Vec<&Record> = records.iter().filter(|r| r.split == split).collect();
        let bytes = (part.len() * per) as u64;
        if bytes > MAX_CROP_BYTES {
            return Err(crate::error::ExportError::CropBytes {
                crops: part.len(),
                size,
                bytes,
                max: MAX_CROP_BYTES,
            }
            .into());
        }
        let mut images = Array4::<u8>::zeros((part.len(), side, side, 3));
        let flat = images
            .as_slice_mut()
            .ok_or(crate::error::InternalError::NotContiguous)?;
        flat.par_chunks_mut(per.max(1))
            .zip(part.par_iter())
            .try_for_each(|(dst, r)| {
                if options.cancel.is_cancelled() {
                    return Err(super::interrupted());
                }
                dst.copy_from_slice(&crop_from(release, from.as_ref(), r, size, options.margin)?);
                if options.channels == Channels::Bgr {
                    for px in dst.chunks_exact_mut(3) {
                        px.swap(0, 2);
                    }
                }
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
        // Stored members with a fixed time and mode: reproducible bytes.
        let zip_options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(0o644);
        let mut npz = NpzWriter::new_with_options(std::io::BufWriter::new(file), zip_options);
        let order: [u8; 3] = options
            .channels
            .name()
            .as_bytes()
            .try_into()
            .map_err(|_| err("channel order".into()))?;
        let added = npz
            .add_array("image", &images)
            .and_then(|()| npz.add_array("pose", &pose))
            .and_then(|()| npz.add_array("img_size", &ndarray::arr0(i64::from(size))))
            .and_then(|()| npz.add_array("channels", &ndarray::arr0(Bytes3(order))));
        if let Err(e) = added {
            // The zip writer's drop would try to finish the archive on the same full
            // disk and print its own error before ours: it is let go unfinished (its
            // file is removed with the staging folder), so the one error is ours.
            std::mem::forget(npz);
            return Err(err(e.to_string()));
        }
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
    fn the_resize_is_opencvs_inter_linear_within_one_level() {
        // cv2.resize(crop, (size, size)) as FSA-Net's preprocessing calls it, on
        // crops of the same noise images (fixtures/export/cv2_resize.py).
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/export/cv2_resize.npz"
        );
        let mut npz = ndarray_npy::NpzReader::new(std::fs::File::open(path).unwrap()).unwrap();
        let mut k = 0;
        while let Ok(rect) =
            npz.by_name::<ndarray::OwnedRepr<i64>, ndarray::Ix1>(&format!("rect{k}"))
        {
            let [w, h, x0, y0, cw, ch, size] = <[i64; 7]>::try_from(rect.to_vec()).unwrap();
            let want: ndarray::Array3<u8> = npz.by_name(&format!("case{k}")).unwrap();
            let want = want
                .as_standard_layout()
                .to_owned()
                .into_raw_vec_and_offset()
                .0;
            let img = noise(w as u32, h as u32, k as u32);
            let got = resize_crop(
                img.as_raw(),
                w as u32,
                h as u32,
                (x0 as u32, y0 as u32, cw as u32, ch as u32),
                size as u32,
            )
            .unwrap();
            assert_eq!(got.len(), want.len(), "case {k}");
            let diffs: Vec<i32> = got
                .iter()
                .zip(&want)
                .map(|(&a, &b)| (i32::from(a) - i32::from(b)).abs())
                .collect();
            let worst = diffs.iter().max().copied().unwrap_or(0);
            let off = diffs.iter().filter(|&&d| d > 0).count();
            assert!(worst <= 1, "case {k}: a byte {worst} levels from OpenCV's");
            // OpenCV's 11-bit fixed-point weights round differently: 0–25% of the
            // bytes are one level off (the image crate's anti-aliasing triangle
            // filter, used before, was up to 143 levels off on these crops).
            assert!(
                off * 3 <= diffs.len(),
                "case {k}: {off} of {} bytes differ",
                diffs.len()
            );
            k += 1;
        }
        assert_eq!(k, 7, "the fixture's seven cases");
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

    #[cfg(unix)]
    #[test]
    fn a_folder_image_is_read_from_a_handle_checked_inside_the_release() {
        fn copy_dir(from: &Path, to: &Path) {
            std::fs::create_dir_all(to).unwrap();
            for e in std::fs::read_dir(from).unwrap() {
                let e = e.unwrap();
                if e.file_type().unwrap().is_dir() {
                    copy_dir(&e.path(), &to.join(e.file_name()));
                } else {
                    std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
                }
            }
        }
        let d = tempfile::tempdir().unwrap();
        let root = d.path().join("rel");
        copy_dir(
            Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini")),
            &root,
        );
        let release = Release::open(&root).unwrap();
        let (_, records) = crate::commands::export::read_records(
            &release,
            &[Split::Test],
            &crate::vocab::progress::NoProgress,
        )
        .unwrap();
        let r = &records[0];
        let dir = ReleaseDir::open(Path::new(release.location())).unwrap();
        // Read through the handle: the same pixels as the path-based read.
        let (by_handle, _) = load_rgb_from(&release, Some(&dir), r, &|_, _| 0).unwrap();
        assert_eq!(by_handle, load_rgb(&release, r).unwrap());
        // The image swapped for a link to a file outside the release after
        // the listing was made: refused, not read.
        let img = root.join(format!("{}{}", release.root_prefix(), r.image_path));
        let outside = d.path().join("outside.jpg");
        std::fs::rename(&img, &outside).unwrap();
        std::os::unix::fs::symlink(&outside, &img).unwrap();
        let e = load_rgb_from(&release, Some(&dir), r, &|_, _| 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("resolves outside the release"), "{e}");
    }

    #[test]
    fn a_crop_holds_its_pixels_in_the_run_budget() {
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini"));
        let release = Release::open(root).unwrap();
        let (_, records) = crate::commands::export::read_records(
            &release,
            &[Split::Test],
            &crate::vocab::progress::NoProgress,
        )
        .unwrap();
        let r = records[0].clone();
        let (w, h) = release.image_size(r.split, &r.image).unwrap();
        let file = release.entry(&r.image_path).unwrap().size;
        let rect = crop_rect(&r.bbox.unwrap(), DEFAULT_MARGIN, w, h);
        let pixels = u64::from(w) * u64::from(h) * RGB_DECODE_BYTES_PER_PIXEL;
        let need = pixels + crop_bytes(rect, DEFAULT_SIZE);
        // 140 × 153 pixels: the crop holds about 7 times the file's bytes.
        assert!(need > 4 * file, "{need} {file}");
        let expected = crop(&release, &r, DEFAULT_SIZE, DEFAULT_MARGIN).unwrap();
        assert_eq!(release.budget().held(), 0);
        // Another holder takes the whole pool but room for the file's bytes:
        // the crop reads its file, then waits for room for its pixels.
        let cap = release.options().limits.max_decode_bytes;
        let other = release.budget().reserve(cap - file);
        let done = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            let t = s.spawn(|| {
                let c = crop(&release, &r, DEFAULT_SIZE, DEFAULT_MARGIN);
                done.store(true, std::sync::atomic::Ordering::SeqCst);
                c
            });
            // Before issue 25's round 4 the decode and the crop held nothing
            // and it finished at once.
            std::thread::sleep(std::time::Duration::from_millis(300));
            assert!(!done.load(std::sync::atomic::Ordering::SeqCst));
            assert_eq!(release.budget().held(), cap);
            drop(other);
            assert_eq!(t.join().unwrap().unwrap(), expected);
        });
        assert_eq!(release.budget().held(), 0);
    }
}
