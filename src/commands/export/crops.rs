//! Head images as a training loop takes them: cut from the face box grown by a
//! margin (or whole), resized as `export --to fsanet-npz` resizes, mirrored, and
//! laid out as `H × W × 3` bytes or as normalised `3 × H × W` floats. The Python
//! binding's `HeadPoseDataset` reads every item through here, one at a time or a
//! batch at once; a batch is bounded by the run's decode budget before anything is
//! decoded.

use rayon::prelude::*;

use super::fsanet;
use super::Record;
use crate::error::hint::{Hint, Limit, Text};
use crate::error::{Error, LimitExceeded, OptionError, Result};
use crate::release::schema::KeyRole;
use crate::release::Release;
use crate::sample::{BBox, Split};
use crate::vocab::progress::Progress;

/// What to cut from each image, checked by [`CropSpec::checked`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CropSpec {
    /// The face box grown by this fraction of its size per side (0 to 4); `None`:
    /// the whole image.
    pub margin: Option<f64>,
    /// Resize to `size × size` (8 to 1024 pixels); `None`: keep the cut's size.
    pub size: Option<u32>,
}

impl CropSpec {
    /// The spec, or the option error of its margin or size.
    pub fn checked(self) -> Result<Self> {
        if let Some(margin) = self.margin {
            if !(0.0..=4.0).contains(&margin) {
                return Err(OptionError::Margin { margin }.into());
            }
        }
        if let Some(size) = self.size {
            if !(8..=1024).contains(&size) {
                return Err(OptionError::CropSize { size }.into());
            }
        }
        Ok(self)
    }
}

/// How the pixels come out.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PixelLayout {
    /// `H × W × 3` RGB bytes.
    #[default]
    Uint8,
    /// `3 × H × W` float32, channel `c` as `(v / 255 - mean[c]) / std[c]` in float32
    /// (torchvision's `ToTensor` then `Normalize`).
    Float32 {
        /// Per channel (R, G, B).
        mean: [f32; 3],
        /// Per channel (R, G, B), each above 0.
        std: [f32; 3],
    },
}

impl PixelLayout {
    /// The layout, or an option error naming a mean or std that is not a finite
    /// number (a std of 0 or less included).
    pub fn checked(self) -> Result<Self> {
        if let PixelLayout::Float32 { mean, std } = self {
            if let Some(m) = mean.iter().find(|m| !m.is_finite()) {
                return Err(OptionError::Argument(format!(
                    "mean {m}: expected three finite numbers"
                ))
                .into());
            }
            if let Some(s) = std.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
                return Err(OptionError::Argument(format!(
                    "std {s}: expected three finite numbers above 0"
                ))
                .into());
            }
        }
        Ok(self)
    }

    fn bytes_per_value(self) -> u64 {
        match self {
            PixelLayout::Uint8 => 1,
            PixelLayout::Float32 { .. } => 4,
        }
    }
}

/// One head image asked of [`crop_image`] or [`crop_batch`].
#[derive(Debug, Clone, PartialEq)]
pub struct CropItem {
    /// The image's file name in its split.
    pub image: String,
    /// Its face box (the caller holds the labels); needed when a margin is given.
    pub bbox: Option<BBox>,
    /// Mirror left to right.
    pub flip: bool,
}

/// The pixels of one item.
#[derive(Debug, Clone, PartialEq)]
pub enum CropPixels {
    /// `H × W × 3` RGB bytes.
    Uint8(Vec<u8>),
    /// `3 × H × W` normalised floats.
    Float32(Vec<f32>),
}

/// One item's pixels and their size.
#[derive(Debug, Clone, PartialEq)]
pub struct Crop {
    /// Rows.
    pub height: usize,
    /// Columns.
    pub width: usize,
    /// The pixels in the asked layout.
    pub pixels: CropPixels,
}

fn record(release: &Release, split: Split, item: &CropItem) -> Record {
    Record {
        split,
        image: item.image.clone(),
        image_path: release.image_path(split, &item.image),
        yaw: 0.0,
        pitch: 0.0,
        roll: 0.0,
        bbox: item.bbox,
        landmarks: Vec::new(),
        source_file: None,
        uploader: None,
        license: None,
        attribution: None,
    }
}

fn no_box(release: &Release, r: &Record) -> Error {
    let hint = Hint::NameKey(KeyRole::BBox);
    Error::Npz {
        path: release.display(&r.image_path),
        message: String::new(),
    }
    .advised(
        hint.clone(),
        Text::new("no face box: a crop is cut from the box").clause(
            " (name its key with ",
            hint,
            ")",
        ),
    )
}

/// The rectangle `(x0, y0, width, height)` cut from a `w × h` image.
fn cut(
    r: &Record,
    release: &Release,
    margin: Option<f64>,
    w: u32,
    h: u32,
) -> Result<(u32, u32, u32, u32)> {
    let Some(m) = margin else {
        return Ok((0, 0, w, h));
    };
    let b = r.bbox.ok_or_else(|| no_box(release, r))?;
    let (x0, y0, x1, y1) = fsanet::crop_rect(&b, m, w, h).ok_or_else(|| Error::Image {
        path: release.display(&r.image_path),
        message: format!(
            "the face box [{}, {}, {}, {}] grown by {m} holds no pixel of the {w}×{h} image",
            b.x1, b.y1, b.x2, b.y2
        ),
    })?;
    Ok((x0, y0, x1 - x0, y1 - y0))
}

/// Head image `item` of `split` cut, resized and mirrored as `spec` says, laid out
/// as `layout` says. With a margin and a size these are the pixels `export --to
/// fsanet-npz` writes ([`fsanet::crop`]). The image must be one of the split's.
pub fn crop_image(
    release: &Release,
    split: Split,
    item: &CropItem,
    spec: &CropSpec,
    layout: &PixelLayout,
) -> Result<Crop> {
    let spec = spec.checked()?;
    let layout = layout.checked()?;
    release.find_head(&item.image, &[split])?;
    let r = record(release, split, item);
    let (h, w, mut px) = match (spec.margin, spec.size) {
        (Some(m), Some(s)) => {
            if r.bbox.is_none() {
                return Err(no_box(release, &r));
            }
            (s as usize, s as usize, fsanet::crop(release, &r, s, m)?)
        }
        (margin, size) => {
            let img = fsanet::load_rgb(release, &r)?;
            let (w, h) = img.dimensions();
            let rect = cut(&r, release, margin, w, h)?;
            match size {
                Some(s) => (
                    s as usize,
                    s as usize,
                    fsanet::resize_crop(img.as_raw(), w, h, rect, s).map_err(|message| {
                        Error::Image {
                            path: release.display(&r.image_path),
                            message: format!("resizing: {message}"),
                        }
                    })?,
                ),
                None if rect == (0, 0, w, h) => (h as usize, w as usize, img.into_raw()),
                None => {
                    let (x0, y0, cw, ch) = (
                        rect.0 as usize,
                        rect.1 as usize,
                        rect.2 as usize,
                        rect.3 as usize,
                    );
                    let raw = img.as_raw();
                    let stride = w as usize * 3;
                    let mut out = Vec::with_capacity(cw * ch * 3);
                    for y in y0..y0 + ch {
                        out.extend_from_slice(
                            &raw[y * stride + x0 * 3..y * stride + (x0 + cw) * 3],
                        );
                    }
                    (ch, cw, out)
                }
            }
        }
    };
    if item.flip {
        mirror(w, &mut px);
    }
    let pixels = match layout {
        PixelLayout::Uint8 => CropPixels::Uint8(px),
        PixelLayout::Float32 { mean, std } => CropPixels::Float32(planar(&px, h * w, mean, std)),
    };
    Ok(Crop {
        height: h,
        width: w,
        pixels,
    })
}

/// The bytes item `item` comes out as: from the spec alone when it resizes, else
/// from the image's header.
pub fn crop_output_bytes(
    release: &Release,
    split: Split,
    item: &CropItem,
    spec: &CropSpec,
    layout: &PixelLayout,
) -> Result<u64> {
    let pixels = match spec.size {
        Some(s) => u64::from(s) * u64::from(s),
        None => {
            release.find_head(&item.image, &[split])?;
            let (w, h) = release.image_size(split, &item.image)?;
            let (_, _, cw, ch) = cut(&record(release, split, item), release, spec.margin, w, h)?;
            u64::from(cw) * u64::from(ch)
        }
    };
    Ok(pixels * 3 * layout.bytes_per_value())
}

/// Several items of `split` at once, each as [`crop_image`], decoded in parallel.
/// The pixels the batch returns are counted first, from the spec or the images'
/// headers, against [`crate::release::limits::Limits::max_decode_bytes`] (the
/// run's decode budget): a batch beyond it is refused before anything is decoded.
/// Stops with [`Error::Interrupted`] once `stop` says so (between items).
pub fn crop_batch(
    release: &Release,
    split: Split,
    items: &[CropItem],
    spec: &CropSpec,
    layout: &PixelLayout,
    stop: &dyn Progress,
) -> Result<Vec<Crop>> {
    let spec = spec.checked()?;
    let layout = layout.checked()?;
    let max = release.options().limits.max_decode_bytes;
    let mut total = 0u64;
    for item in items {
        if stop.stopped() {
            return Err(Error::Interrupted);
        }
        total = total.saturating_add(crop_output_bytes(release, split, item, &spec, &layout)?);
    }
    if total > max {
        return Err(LimitExceeded::new(
            Limit::DecodeBytes,
            release.location(),
            format!(
                "a batch of {} images comes to {total} bytes of pixels",
                items.len()
            ),
            Some(total),
            max,
        )
        .detail(format!(
            " (the decode budget): ask for fewer items at once{}",
            if spec.size.is_none() {
                ", or resize them"
            } else {
                ""
            }
        ))
        .into());
    }
    stop.total(items.len() as u64);
    items
        .par_iter()
        .map(|item| {
            if stop.stopped() {
                return Err(Error::Interrupted);
            }
            let c = crop_image(release, split, item, &spec, &layout)?;
            stop.inc(1);
            Ok(c)
        })
        .collect()
}

/// Mirrors rows of `w` RGB pixels left to right, in place.
fn mirror(w: usize, px: &mut [u8]) {
    for row in px.chunks_exact_mut(w * 3) {
        let (mut a, mut b) = (0, w.saturating_sub(1));
        while a < b {
            for c in 0..3 {
                row.swap(a * 3 + c, b * 3 + c);
            }
            a += 1;
            b -= 1;
        }
    }
}

/// `n` interleaved RGB pixels as three planes of `(v / 255 - mean) / std`, each
/// value computed in float32 in that order (what NumPy gives for
/// `(img.astype(np.float32) / 255 - mean) / std` with float32 `mean` and `std`).
fn planar(px: &[u8], n: usize, mean: [f32; 3], std: [f32; 3]) -> Vec<f32> {
    let lut: [[f32; 256]; 3] =
        std::array::from_fn(|c| std::array::from_fn(|v| (v as f32 / 255.0 - mean[c]) / std[c]));
    let mut out = vec![0f32; 3 * n];
    let (r, rest) = out.split_at_mut(n);
    let (g, b) = rest.split_at_mut(n);
    for (i, p) in px.chunks_exact(3).take(n).enumerate() {
        r[i] = lut[0][p[0] as usize];
        g[i] = lut[1][p[1] as usize];
        b[i] = lut[2][p[2] as usize];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_reverses_each_row_and_planar_normalises_per_channel() {
        let mut px = vec![1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12];
        mirror(2, &mut px);
        assert_eq!(px, vec![4, 5, 6, 1, 2, 3, 10, 11, 12, 7, 8, 9]);
        let out = planar(&[0, 255, 51], 1, [0.5, 0.5, 0.0], [0.5, 0.25, 2.0]);
        assert_eq!(out, vec![-1.0, 2.0, 0.1]);
    }

    fn mini() -> Release {
        Release::open(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini")).unwrap()
    }

    #[test]
    fn a_batch_is_refused_past_the_budget_and_stops_once_asked() {
        let release = mini();
        let names = release.files(Split::Train).images[..4].to_vec();
        let items: Vec<CropItem> = names
            .iter()
            .map(|n| CropItem {
                image: n.clone(),
                bbox: None,
                flip: false,
            })
            .collect();
        let whole = CropSpec::default();
        let bytes: u64 = items
            .iter()
            .map(|i| {
                let (w, h) = release.image_size(Split::Train, &i.image).unwrap();
                3 * u64::from(w) * u64::from(h)
            })
            .sum();
        let got = crop_batch(
            &release,
            Split::Train,
            &items,
            &whole,
            &PixelLayout::Uint8,
            &crate::vocab::progress::NoProgress,
        )
        .unwrap();
        assert_eq!(
            got.iter().map(|c| 3 * c.height * c.width).sum::<usize>() as u64,
            bytes
        );
        let tight = Release::open_with(
            concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini"),
            crate::release::OpenOptions {
                limits: crate::release::limits::Limits {
                    max_decode_bytes: bytes - 1,
                    ..Default::default()
                },
                ..Default::default()
            },
        )
        .unwrap();
        let e = crop_batch(
            &tight,
            Split::Train,
            &items,
            &whole,
            &PixelLayout::Uint8,
            &crate::vocab::progress::NoProgress,
        )
        .unwrap_err();
        assert_eq!(e.hint(), Some(&Hint::RaiseLimit(Limit::DecodeBytes)), "{e}");
        assert!(e.to_string().contains(&format!("{bytes} bytes")), "{e}");
        let stop = crate::vocab::progress::Cancel::new();
        stop.cancel();
        let e = crop_batch(
            &release,
            Split::Train,
            &items,
            &whole,
            &PixelLayout::Uint8,
            &stop,
        )
        .unwrap_err();
        assert!(matches!(e, Error::Interrupted), "{e:?}");
        // A stopped folder walk is the same error.
        let e = Release::open_with(
            concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini"),
            crate::release::OpenOptions {
                stop,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(e, Error::Interrupted), "{e:?}");
        let e = crop_image(
            &release,
            Split::Test,
            &items[0],
            &whole,
            &PixelLayout::Uint8,
        )
        .unwrap_err();
        assert!(
            matches!(e, Error::Options(OptionError::NoSuchHead { .. })),
            "{e:?}"
        );
    }

    #[test]
    fn bad_specs_and_layouts_are_the_option_errors() {
        let e = CropSpec {
            margin: Some(5.0),
            size: None,
        }
        .checked()
        .unwrap_err();
        assert!(
            matches!(e, Error::Options(OptionError::Margin { .. })),
            "{e:?}"
        );
        let e = CropSpec {
            margin: None,
            size: Some(4),
        }
        .checked()
        .unwrap_err();
        assert!(
            matches!(e, Error::Options(OptionError::CropSize { size: 4 })),
            "{e:?}"
        );
        let bad = PixelLayout::Float32 {
            mean: [0.0; 3],
            std: [1.0, 0.0, 1.0],
        };
        assert!(bad.checked().is_err());
        let bad = PixelLayout::Float32 {
            mean: [f32::NAN, 0.0, 0.0],
            std: [1.0; 3],
        };
        assert!(bad.checked().is_err());
    }
}
