//! The published release layout.

use crate::sample::Split;

/// The metadata CSV of a split (`train.csv`, `test.csv`), relative to the root.
pub fn csv_path(split: Split) -> &'static str {
    match split {
        Split::Train => "train.csv",
        Split::Test => "test.csv",
    }
}

/// The head-image folder of a split, relative to the root.
pub(crate) fn images_dir(split: Split) -> &'static str {
    match split {
        Split::Train => "train/images_train",
        Split::Test => "test/images_test",
    }
}

/// The annotation folder of a split, relative to the root.
pub fn npz_dir(split: Split) -> &'static str {
    match split {
        Split::Train => "train/npz_train",
        Split::Test => "test/npz_test",
    }
}

/// The optional example script at the root.
pub(crate) const DEMO_SCRIPT: &str = "demo.py";

/// File extensions accepted as head images (lower case).
pub(crate) const IMAGE_EXTENSIONS: [&str; 4] = ["jpg", "jpeg", "png", "webp"];
