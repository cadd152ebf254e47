//! Resource bounds applied to every input, so that hostile files fail fast.

use serde::Serialize;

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
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_entry_bytes: 256 * 1024 * 1024,
            max_image_pixels: 64 * 1024 * 1024,
            max_csv_field_bytes: 1024 * 1024,
            max_entries: 2_000_000,
        }
    }
}
