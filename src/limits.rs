//! Resource bounds applied to every input, so that hostile files fail fast.
//!
//! | bound | default | flag | enforced in |
//! |---|---|---|---|
//! | [`Limits::max_entry_bytes`] | 256 MiB | `--max-entry-bytes` | `source` (every file / zip entry read, declared size checked first), `npz` (every array) |
//! | [`Limits::max_image_pixels`] | 64 Mi pixels | `--max-image-pixels` | [`crate::image_io::decode`] (header checked before decoding) |
//! | [`Limits::max_csv_field_bytes`] | 1 MiB | `--max-csv-field` | `metadata::parse_metadata` |
//! | [`Limits::max_csv_rows`] | 10,000,000 | `--max-csv-rows` | `metadata::parse_metadata_bounded` (the header as a whole is bounded by `--max-csv-field`) |
//! | [`Limits::max_entries`] | 2,000,000 | `--max-entries` | `source` (zip central directory, directory walk) |
//! | [`Limits::max_zip_ratio`] | 200 | `--max-zip-ratio` | `source` (a zip's entries may declare at most this many times their compressed bytes, + 1 GiB, in all) |
//! | [`Limits::max_decode_bytes`] | 512 MiB | `--max-decode-bytes` | [`crate::image_io`] (bytes being decoded by all threads at once; an image estimated larger decodes alone) |
//! | [`Limits::max_inner_zip_bytes`] | 2 GiB | `--max-inner-zip-bytes` | `source` (a compressed release zip inside the downloaded zip, inflated into memory; a stored one is read in place) |
//!
//! See `docs/robustness.md` for what each hostile input gets.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::hint::{Hint, Limit};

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
    /// The most bytes of decoded pixels (and decoder buffers, estimated from
    /// each image's header) in memory at once across all threads; an image
    /// estimated larger than this decodes alone.
    pub max_decode_bytes: u64,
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
            max_decode_bytes: 512 * 1024 * 1024,
        }
    }
}

impl Limits {
    /// Checks a declared image size against [`Limits::max_image_pixels`] before
    /// anything is decoded. `path` names the file in the error.
    pub fn check_image_pixels(&self, path: &str, width: u32, height: u32) -> Result<()> {
        let pixels = u64::from(width) * u64::from(height);
        if pixels > self.max_image_pixels {
            let hint = Hint::RaiseLimit(Limit::ImagePixels);
            return Err(Error::Image {
                path: path.to_string(),
                message: format!(
                    "declares {width}×{height} = {pixels} pixels, more than the limit of {}{}",
                    self.max_image_pixels,
                    hint.clause(" (raise it with ", ")")
                ),
            }
            .with_hint(hint));
        }
        Ok(())
    }
}
