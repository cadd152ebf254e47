//! Resource bounds applied to every input, so that hostile files fail fast.
//!
//! | bound | default | flag | enforced in |
//! |---|---|---|---|
//! | [`Limits::max_entry_bytes`] | 256 MiB | `--max-entry-bytes` | `source` (every file / zip entry read, declared size checked first), `npz` (every array) |
//! | [`Limits::max_image_pixels`] | 64 Mi pixels | `--max-image-pixels` | [`decode_image`] (header checked before decoding) |
//! | [`Limits::max_csv_field_bytes`] | 1 MiB | `--max-csv-field` | `metadata::parse_metadata` |
//! | [`Limits::max_csv_rows`] | 10,000,000 | `--max-csv-rows` | `metadata::parse_metadata_bounded` (the header as a whole is bounded by `--max-csv-field`) |
//! | [`Limits::max_entries`] | 2,000,000 | `--max-entries` | `source` (zip central directory, directory walk) |
//! | [`Limits::max_zip_ratio`] | 200 | `--max-zip-ratio` | `source` (a zip's entries may declare at most this many times their compressed bytes, + 1 GiB, in all) |
//! | [`Limits::max_inner_zip_bytes`] | 2 GiB | `--max-inner-zip-bytes` | `source` (a compressed release zip inside the downloaded zip, inflated into memory; a stored one is read in place) |
//!
//! See `docs/robustness.md` for what each hostile input gets.

use serde::Serialize;

use crate::error::{Error, Result};

/// Explicit bounds on what the tool reads. Every bound is overridable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Limits {
    /// The largest single file or zip entry read into memory (an `.npz`, a CSV,
    /// an image, an array inside an `.npz`), in bytes.
    pub max_entry_bytes: u64,
    /// The most pixels decoded from one image (width × height).
    pub max_image_pixels: u64,
    /// The largest CSV field, in bytes.
    pub max_csv_field_bytes: usize,
    /// The most entries in a zip archive or files in a directory tree.
    pub max_entries: usize,
    /// The largest release zip inflated into memory when the downloaded zip holds
    /// it compressed (a zip inside a zip stored without compression is read in
    /// place and needs no memory), in bytes.
    pub max_inner_zip_bytes: u64,
    /// How many times its compressed bytes a zip's entries may declare in all
    /// (plus 1 GiB): a cumulative inflation budget for the whole archive.
    pub max_zip_ratio: u64,
    /// The most rows in one metadata CSV.
    pub max_csv_rows: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_entry_bytes: 256 * 1024 * 1024,
            max_image_pixels: 64 * 1024 * 1024,
            max_csv_field_bytes: 1024 * 1024,
            max_entries: 2_000_000,
            max_inner_zip_bytes: 2 * 1024 * 1024 * 1024,
            max_zip_ratio: 200,
            max_csv_rows: crate::metadata::DEFAULT_MAX_ROWS,
        }
    }
}

impl Limits {
    /// Checks a declared image size against [`Limits::max_image_pixels`] before
    /// anything is decoded. `path` names the file in the error.
    pub fn check_image_pixels(&self, path: &str, width: u32, height: u32) -> Result<()> {
        let pixels = u64::from(width) * u64::from(height);
        if pixels > self.max_image_pixels {
            return Err(Error::Image {
                path: path.to_string(),
                message: format!(
                    "declares {width}×{height} = {pixels} pixels, more than the limit of {} (raise it with --max-image-pixels)",
                    self.max_image_pixels
                ),
            });
        }
        Ok(())
    }
}

/// Decodes an image held in memory, bounded by `limits`: the width and height
/// are read from the header first and checked with
/// [`Limits::check_image_pixels`], and the decoder itself is capped at those
/// dimensions and at 8 bytes per allowed pixel, so a header that lies cannot
/// make it allocate more. The format is taken from the bytes, not the name.
pub fn decode_image(path: &str, bytes: &[u8], limits: &Limits) -> Result<image::DynamicImage> {
    let err = |e: &dyn std::fmt::Display| Error::Image {
        path: path.to_string(),
        message: e.to_string(),
    };
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| err(&e))
    };
    let (width, height) = reader()?.into_dimensions().map_err(|e| err(&e))?;
    limits.check_image_pixels(path, width, height)?;
    let mut bounds = image::Limits::default();
    bounds.max_image_width = Some(width);
    bounds.max_image_height = Some(height);
    bounds.max_alloc = Some(limits.max_image_pixels.saturating_mul(8).max(1 << 20));
    let mut r = reader()?;
    if r.format() == Some(image::ImageFormat::Jpeg) && jpeg_is_truncated(bytes) {
        return Err(err(
            &"truncated JPEG: no end-of-image marker after the last scan",
        ));
    }
    r.limits(bounds);
    r.decode().map_err(|e| err(&e))
}

/// True when a JPEG has a scan (SOS, `FF DA`) with no end-of-image marker
/// (`FF D9`) after it. The decoder fills a cut-off scan with grey and reports
/// success, so truncation is checked here. Inside entropy-coded data every
/// `FF` is followed by `00` or a restart marker, so neither marker can occur
/// there by chance.
fn jpeg_is_truncated(bytes: &[u8]) -> bool {
    match bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]) {
        Some(sos) => !bytes[sos..].windows(2).any(|w| w == [0xFF, 0xD9]),
        None => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::from_pixel(w, h, image::Rgb([10, 20, 30]));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    }

    #[test]
    fn pixel_bound_is_checked_before_decoding() {
        let bytes = png(40, 30);
        let tight = Limits {
            max_image_pixels: 40 * 30 - 1,
            ..Limits::default()
        };
        let e = decode_image("a.png", &bytes, &tight)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "a.png: image: declares 40×30 = 1200 pixels, more than the limit of 1199"
            ),
            "{e}"
        );
        let exact = Limits {
            max_image_pixels: 40 * 30,
            ..Limits::default()
        };
        let img = decode_image("a.png", &bytes, &exact).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (40, 30));
        assert_eq!(img.get_pixel(39, 29).0, [10, 20, 30]);
    }

    #[test]
    fn a_header_declaring_a_huge_image_fails_without_decoding() {
        // A PNG whose IHDR claims 100000 × 100000 (10^10 pixels) over a 1×1 body:
        // the declared size is refused, whatever the body holds.
        let mut bytes = png(1, 1);
        // IHDR data starts at byte 16: width (BE u32), height (BE u32); fix its CRC.
        bytes[16..20].copy_from_slice(&100_000u32.to_be_bytes());
        bytes[20..24].copy_from_slice(&100_000u32.to_be_bytes());
        let crc = crc32fast::hash(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        let e = decode_image("big.png", &bytes, &Limits::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("declares 100000×100000 = 10000000000 pixels"),
            "{e}"
        );
    }

    #[test]
    fn a_truncated_jpeg_is_an_error_not_a_grey_image() {
        let img =
            image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([x as u8 * 4, y as u8 * 5, 90]));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Jpeg).unwrap();
        let bytes = out.into_inner();
        assert_eq!(&bytes[bytes.len() - 2..], &[0xFF, 0xD9]);
        let whole = decode_image("a.jpg", &bytes, &Limits::default()).unwrap();
        assert_eq!((whole.width(), whole.height()), (64, 48));
        let sos = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]).unwrap();
        for cut in [bytes.len() - 2, (sos + bytes.len()) / 2] {
            let e = decode_image("a.jpg", &bytes[..cut], &Limits::default())
                .unwrap_err()
                .to_string();
            assert_eq!(
                e,
                "a.jpg: image: truncated JPEG: no end-of-image marker after the last scan"
            );
        }
        // Trailing bytes after the end-of-image marker are allowed.
        let mut padded = bytes.clone();
        padded.extend([0u8; 16]);
        assert!(decode_image("a.jpg", &padded, &Limits::default()).is_ok());
    }

    #[test]
    fn garbage_and_empty_bytes_are_errors_naming_the_file() {
        for bytes in [&b""[..], b"\xff\xd8\xff", b"not an image"] {
            let e = decode_image("x.jpg", bytes, &Limits::default())
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("x.jpg: image: "), "{e}");
        }
    }
}
