//! The single pass over a release's files that every file-level check shares:
//! each image and each annotation is read once, in parallel, and reduced to a
//! few facts; nothing else is kept.

use rayon::prelude::*;

use super::plausible::{is_sampled, signs_of, FileSigns};
use crate::commands::manifest::DigestKind;
use crate::error::hint::{Hint, Limit, Text};
use crate::release::image_io;
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::{Annotation, Split};

/// Landmarks may fall this many pixels outside the image before they count as outside.
pub(crate) const LANDMARK_TOLERANCE_PX: f64 = 2.0;
/// A box may exceed the image by this many pixels.
pub(crate) const BBOX_TOLERANCE_PX: f64 = 2.0;

/// What went wrong with one image; boxed in [`ImageFacts`], since almost every
/// image has nothing here.
#[derive(Debug, Clone, Default)]
pub(crate) struct ImageProblems {
    /// Could not be read or its header not parsed (with its advice, see [`crate::error::hint`]).
    pub error: Option<Text>,
    /// The full decode failed (only with `deep`).
    pub decode_error: Option<Text>,
    /// The content's format differs from the extension (e.g. a PNG named .jpg).
    pub format_mismatch: Option<String>,
}

/// What the pass learns about one image. It is kept for every image until the
/// checks run, so it holds no names: [`ImageFacts::name`] looks the name up.
#[derive(Debug, Clone)]
pub(crate) struct ImageFacts {
    /// Split.
    pub split: Split,
    /// Position in the split's image list ([`Release::files`]).
    pub index: usize,
    /// Width and height from the header.
    pub size: Option<(u32, u32)>,
    /// A JPEG without its end-of-image marker.
    pub missing_eoi: bool,
    /// BLAKE3 of the bytes.
    pub hash: Option<[u8; 32]>,
    /// Perceptual (gradient) hash of the decoded pixels (only with `deep`).
    pub phash: Option<u64>,
    /// Hex digest of the bytes, of the kind a manifest asks for (only with one).
    pub digest: Option<Box<str>>,
    /// Problems, if any.
    pub problems: Option<Box<ImageProblems>>,
}

impl ImageFacts {
    /// The image's file name.
    pub fn name<'a>(&self, release: &'a Release) -> &'a str {
        &release.files(self.split).images[self.index]
    }
    /// Why it could not be read or its header not parsed.
    pub fn error(&self) -> Option<&Text> {
        self.problems.as_ref()?.error.as_ref()
    }
    /// Why the full decode failed (only with `deep`).
    pub fn decode_error(&self) -> Option<&Text> {
        self.problems.as_ref()?.decode_error.as_ref()
    }
    /// How the content's format differs from the extension.
    pub(crate) fn format_mismatch(&self) -> Option<&str> {
        self.problems.as_ref()?.format_mismatch.as_deref()
    }
    fn problems_mut(&mut self) -> &mut ImageProblems {
        self.problems.get_or_insert_with(Box::default)
    }
}

/// Fields an annotation may hold NaN or infinite values in, in report order.
pub(crate) const NONFINITE_FIELDS: [&str; 4] = ["landmarks", "mesh", "bbox", "angles"];

/// What the pass learns about one annotation file (no name: see [`NpzFacts::name`]).
#[derive(Debug, Clone)]
pub(crate) struct NpzFacts {
    /// Split.
    pub split: Split,
    /// Position in the split's annotation list ([`Release::files`]).
    pub index: usize,
    /// Why it could not be read under the schema.
    pub error: Option<Box<str>>,
    /// Bit `i` set: field [`NONFINITE_FIELDS`]`[i]` holds NaN or infinite values.
    pub nonfinite: u8,
    /// Some angle outside [-180, 180].
    pub angle_out_of_range: bool,
    /// Some angle beyond ±90 (but within ±180).
    pub angle_beyond_90: bool,
    /// An empty or inverted box.
    pub bbox_empty: bool,
    /// A box reaching outside the image.
    pub bbox_outside: bool,
    /// Whether a pose was stored.
    pub has_pose: bool,
    /// Landmarks outside the image (beyond the tolerance).
    pub landmarks_outside: u32,
    /// Landmarks checked against the image size.
    pub landmarks_checked: u32,
    /// Hex digest of the bytes, of the kind a manifest asks for (only with one).
    pub digest: Option<Box<str>>,
    /// What [`super::plausible`] reads from it (its pose re-derived when sampled).
    pub signs: FileSigns,
}

impl NpzFacts {
    /// The annotation's file name.
    pub fn name<'a>(&self, release: &'a Release) -> &'a str {
        &release.files(self.split).npz[self.index]
    }
    /// The fields holding NaN or infinite values.
    pub(crate) fn nonfinite_fields(&self) -> Vec<&'static str> {
        NONFINITE_FIELDS
            .iter()
            .enumerate()
            .filter(|(i, _)| self.nonfinite & (1 << i) != 0)
            .map(|(_, f)| *f)
            .collect()
    }
    fn mark_nonfinite(&mut self, field: &str) {
        if let Some(i) = NONFINITE_FIELDS.iter().position(|f| *f == field) {
            self.nonfinite |= 1 << i;
        }
    }
}

/// The facts of a whole release: one entry per image (with its paired
/// annotation, if any) or per annotation without an image, in listing order.
#[derive(Debug, Clone, Default)]
pub(crate) struct ScanFacts {
    /// The facts, as the pass produced them (collected once, exactly sized).
    pub items: Vec<(Option<ImageFacts>, Option<NpzFacts>)>,
}

impl ScanFacts {
    /// One per image file.
    pub fn images(&self) -> impl Iterator<Item = &ImageFacts> + '_ {
        self.items.iter().filter_map(|(i, _)| i.as_ref())
    }
    /// One per annotation file.
    pub fn npz(&self) -> impl Iterator<Item = &NpzFacts> + '_ {
        self.items.iter().filter_map(|(_, n)| n.as_ref())
    }
}

enum Job {
    /// Split, image, paired annotation, whether its pose is re-derived.
    Pair(Split, usize, Option<usize>, bool),
    LoneNpz(Split, usize),
}

/// Cells of the hash's input image, and sample points per cell side.
const HASH_W: u32 = 9;
const HASH_H: u32 = 8;
const SAMPLES: u32 = 8;

/// A 64-bit gradient hash (image_hasher's `Gradient` on a 9×8 grey image). The
/// 9×8 input is made by averaging the luma of 8×8 evenly spaced pixels in each
/// cell, so hashing reads 4,608 pixels whatever the image size and costs little
/// next to decoding, while averaging keeps it stable under re-encoding.
fn phash(img: &image::GrayImage) -> u64 {
    let (w, h) = img.dimensions();
    if w == 0 || h == 0 {
        return 0;
    }
    // The sample points, once per image: the centres of an even grid of
    // (9·8) × (8·8) points.
    let at = |i: u32, n: u32, size: u32| -> usize {
        ((u64::from(i) * 2 + 1) * u64::from(size) / u64::from(2 * n)) as usize
    };
    let xs: Vec<usize> = (0..HASH_W * SAMPLES)
        .map(|i| at(i, HASH_W * SAMPLES, w))
        .collect();
    let ys: Vec<usize> = (0..HASH_H * SAMPLES)
        .map(|i| at(i, HASH_H * SAMPLES, h))
        .collect();
    let raw = img.as_raw();
    let width = w as usize;
    let mut sums = [0u32; (HASH_W * HASH_H) as usize];
    for (j, &y) in ys.iter().enumerate() {
        let row = &raw[y * width..(y + 1) * width];
        let cy = j / SAMPLES as usize;
        for (i, &x) in xs.iter().enumerate() {
            sums[cy * HASH_W as usize + i / SAMPLES as usize] += u32::from(row[x]);
        }
    }
    let small = image::GrayImage::from_fn(HASH_W, HASH_H, |cx, cy| {
        image::Luma([(sums[(cy * HASH_W + cx) as usize] / (SAMPLES * SAMPLES)) as u8])
    });
    let hasher = image_hasher::HasherConfig::new()
        .hash_size(8, 8)
        .hash_alg(image_hasher::HashAlg::Gradient)
        .resize_filter(image_hasher::FilterType::Nearest)
        .to_hasher();
    let h = hasher.hash_image(&small);
    h.as_bytes()
        .iter()
        .take(8)
        .fold(0u64, |acc, &b| (acc << 8) | u64::from(b))
}

fn extension_format(name: &str) -> Option<image::ImageFormat> {
    image::ImageFormat::from_extension(name.rsplit_once('.')?.1)
}

fn scan_image(
    release: &Release,
    split: Split,
    index: usize,
    deep: bool,
    digest: Option<DigestKind>,
) -> ImageFacts {
    let mut f = ImageFacts {
        split,
        index,
        size: None,
        missing_eoi: false,
        hash: None,
        phash: None,
        digest: None,
        problems: None,
    };
    let name = f.name(release);
    let rel = release.image_path(split, name);
    let bytes = match release.read(&rel) {
        Ok(b) => b,
        Err(e) => {
            f.problems_mut().error = Some(e.text());
            return f;
        }
    };
    f.hash = Some(*blake3::hash(&bytes).as_bytes());
    f.digest = digest.map(|k| k.hex(&bytes).into());
    if bytes.is_empty() {
        f.problems_mut().error = Some(format!("{}: empty file", release.display(&rel)).into());
        return f;
    }
    let format = image::guess_format(&bytes).ok();
    if let (Some(actual), Some(claimed)) = (format, extension_format(name)) {
        if actual != claimed {
            f.problems_mut().format_mismatch = Some(format!(
                "{rel}: content is {actual:?}, name says {claimed:?}"
            ));
        }
    }
    match image_io::dimensions(&bytes) {
        Ok(d) => f.size = Some(d),
        Err(e) => {
            f.problems_mut().error = Some(format!("{}: {e}", release.display(&rel)).into());
            return f;
        }
    }
    let is_jpeg = format == Some(image::ImageFormat::Jpeg);
    f.missing_eoi = is_jpeg && image_io::jpeg_is_truncated(&bytes);
    if deep {
        let (w, h) = f.size.unwrap_or((0, 0));
        let pixels = u64::from(w) * u64::from(h);
        let limit = release.options().limits.max_image_pixels;
        if pixels > limit {
            f.problems_mut().decode_error = Some(
                Text::new(format!(
                    "{w}×{h} = {pixels} pixels, more than the decode limit of {limit}"
                ))
                .clause(
                    " (raise it with ",
                    Hint::RaiseLimit(Limit::ImagePixels),
                    ")",
                ),
            );
            return f;
        }
        let decoded = image_io::decode_luma_strict(
            &release.display(&rel),
            &bytes,
            &release.options().limits,
            release.budget(),
        );
        match decoded {
            Ok(img) => f.phash = Some(phash(&img)),
            Err(e) => f.problems_mut().decode_error = Some(e.text()),
        }
    }
    f
}

fn scan_npz(
    release: &Release,
    split: Split,
    index: usize,
    schema: Option<&Schema>,
    size: Option<(u32, u32)>,
    derive: bool,
    digest: Option<DigestKind>,
) -> NpzFacts {
    let mut f = NpzFacts {
        split,
        index,
        error: None,
        nonfinite: 0,
        angle_out_of_range: false,
        angle_beyond_90: false,
        bbox_empty: false,
        bbox_outside: false,
        has_pose: false,
        landmarks_outside: 0,
        landmarks_checked: 0,
        digest: None,
        signs: FileSigns::default(),
    };
    let rel = release.npz_path(split, f.name(release));
    let shown = release.display(&rel);
    let ann = release
        .read(&rel)
        .inspect(|b| f.digest = digest.map(|k| k.hex(b).into()))
        .and_then(|b| match schema {
            // The one annotation read (only the schema's keys decoded).
            Some(s) => release.annotation_of(split, f.name(release), &b, s, size),
            None => Err(crate::Error::Npz {
                path: shown.clone(),
                message: "no schema could be detected for this release".into(),
            }),
        });
    match ann {
        Ok(a) => {
            facts_of(&mut f, &a, size, schema.is_some_and(|s| s.bbox.is_some()));
            if let Some(s) = schema {
                f.signs = signs_of(&a, size, s, derive);
            }
        }
        Err(e) => f.error = Some(e.to_string().into()),
    }
    f
}

fn facts_of(f: &mut NpzFacts, a: &Annotation, size: Option<(u32, u32)>, want_bbox: bool) {
    if a.landmarks.iter().any(|p| p.iter().any(|v| !v.is_finite())) {
        f.mark_nonfinite("landmarks");
    }
    if a.mesh
        .as_ref()
        .is_some_and(|m| m.iter().any(|p| p.iter().any(|v| !v.is_finite())))
    {
        f.mark_nonfinite("mesh");
    }
    if a.bbox.is_some_and(|b| !b.is_finite()) {
        f.mark_nonfinite("bbox");
    }
    if let Some(p) = a.pose {
        f.has_pose = true;
        if !p.is_finite() {
            f.mark_nonfinite("angles");
        } else {
            let arr = p.to_array();
            f.angle_out_of_range = arr.iter().any(|v| v.abs() > 180.0);
            f.angle_beyond_90 = !f.angle_out_of_range && arr.iter().any(|v| v.abs() > 90.0);
        }
    }
    if let Some(b) = a.bbox.filter(|b| b.is_finite()) {
        f.bbox_empty = b.width() <= 0.0 || b.height() <= 0.0;
        if let Some((w, h)) = size {
            let t = BBOX_TOLERANCE_PX;
            f.bbox_outside =
                b.x1 < -t || b.y1 < -t || b.x2 > f64::from(w) + t || b.y2 > f64::from(h) + t;
        }
    } else if want_bbox && a.bbox.is_none() {
        f.bbox_empty = true;
    }
    if let Some((w, h)) = size {
        let t = LANDMARK_TOLERANCE_PX;
        for p in a
            .landmarks
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
        {
            f.landmarks_checked += 1;
            if p[0] < -t || p[1] < -t || p[0] > f64::from(w) + t || p[1] > f64::from(h) + t {
                f.landmarks_outside += 1;
            }
        }
    }
}

/// Reads every image and annotation once (in parallel), pairing them by stem so
/// that range checks know the image size; with `digest`, each file's digest is
/// taken from the same read. `progress` is told how many (the head images, and the annotation files that have no
/// image) and counts one per
/// head image (read with its annotation) and one per annotation without an image.
pub fn scan(
    release: &Release,
    schema: Option<&Schema>,
    deep: bool,
    digest: Option<DigestKind>,
    progress: &dyn crate::vocab::progress::Progress,
) -> ScanFacts {
    let mut jobs = Vec::new();
    let pairs: usize = Split::ALL
        .iter()
        .map(|&s| release.files(s).images.len())
        .sum();
    let mut k = 0;
    for split in Split::ALL {
        let files = release.files(split);
        let mut paired = vec![false; files.npz.len()];
        for (i, img) in files.images.iter().enumerate() {
            let npz = release.npz_index_for(split, img);
            if let Some(n) = npz {
                paired[n] = true;
            }
            jobs.push(Job::Pair(split, i, npz, is_sampled(k, pairs)));
            k += 1;
        }
        jobs.extend(
            paired
                .iter()
                .enumerate()
                .filter(|(_, &p)| !p)
                .map(|(n, _)| Job::LoneNpz(split, n)),
        );
    }
    let mut items = Vec::new();
    progress.total(jobs.len() as u64);
    // Stopped (progress.stopped()): the rest is skipped, the facts incomplete.
    items.par_extend(
        jobs.par_iter()
            .map(|job| {
                if progress.stopped() {
                    return None;
                }
                Some(match *job {
                    Job::Pair(split, img, npz, derive) => {
                        let i = scan_image(release, split, img, deep, digest);
                        let n = npz
                            .map(|n| scan_npz(release, split, n, schema, i.size, derive, digest));
                        progress.inc(1);
                        (Some(i), n)
                    }
                    Job::LoneNpz(split, n) => {
                        let r = scan_npz(release, split, n, schema, None, false, digest);
                        progress.inc(1);
                        (None, Some(r))
                    }
                })
            })
            .while_some(),
    );
    ScanFacts { items }
}
