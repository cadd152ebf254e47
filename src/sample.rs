//! The data model: splits, samples and their annotations.

use serde::{Deserialize, Serialize};

use crate::vocab::pose::EulerAngles;
pub use crate::vocab::Split;

impl Split {
    /// Both splits, train first.
    pub const ALL: [Split; 2] = [Split::Train, Split::Test];

    /// `"train"` or `"test"`.
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
        }
    }

    /// The other split.
    pub fn other(self) -> Split {
        match self {
            Split::Train => Split::Test,
            Split::Test => Split::Train,
        }
    }
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An axis-aligned box in pixels, always stored as corners.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BBox {
    /// Left edge.
    pub x1: f64,
    /// Top edge.
    pub y1: f64,
    /// Right edge.
    pub x2: f64,
    /// Bottom edge.
    pub y2: f64,
}

impl BBox {
    /// Width (may be negative for a malformed box).
    pub fn width(&self) -> f64 {
        self.x2 - self.x1
    }
    /// Height (may be negative for a malformed box).
    pub fn height(&self) -> f64 {
        self.y2 - self.y1
    }
    /// True when every coordinate is finite.
    pub fn is_finite(&self) -> bool {
        [self.x1, self.y1, self.x2, self.y2]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// The annotation read from one `.npz` file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Annotation {
    /// 68 landmarks in pixels, iBUG order (`x`, `y`); `z` when stored as (68, 3).
    pub landmarks: Vec<[f64; 3]>,
    /// Whether the landmarks carried a third (depth) column.
    pub landmarks_have_z: bool,
    /// The optional dense mesh (478 or 468 points, `x`, `y`, `z`).
    pub mesh: Option<Vec<[f64; 3]>>,
    /// The face box, as corners.
    pub bbox: Option<BBox>,
    /// The stored (manually corrected) pose, degrees.
    pub pose: Option<EulerAngles>,
}

/// One head image of the release and its annotation.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Which split it belongs to.
    pub split: Split,
    /// The image file name, without directories (e.g. `Foo_0.jpg`).
    pub image: String,
    /// The annotation file name, without directories (e.g. `Foo_0.npz`).
    pub npz: String,
    /// What the `.npz` holds.
    pub annotation: Annotation,
}

/// Why one sample could not be read or derived. It is that sample's value (a row of
/// `rederive`'s output), not an error of the whole run: a release with a few bad
/// samples still reports the rest. The `Display` text is the reason printed for the row.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SampleError {
    /// The image has no annotation file with its stem.
    #[error("missing annotation: no {stem}.npz")]
    MissingAnnotation {
        /// The image's file stem.
        stem: String,
    },
    /// The annotation file cannot be read or decoded.
    #[error("unreadable npz: {0}")]
    UnreadableNpz(#[source] std::sync::Arc<crate::Error>),
    /// The landmarks array is missing or misshapen.
    #[error("missing landmarks: {0}")]
    MissingLandmarks(String),
    /// The pipeline reads the mesh, and this file stores none.
    #[error("no mesh in this file")]
    NoMesh,
    /// The head image's size cannot be read from its header.
    #[error("unreadable image: {0}")]
    UnreadableImage(#[source] std::sync::Arc<crate::Error>),
    /// The PnP pipeline failed on what was read.
    #[error(transparent)]
    Pnp(#[from] crate::vocab::PnpError),
}

/// Two failures are equal when they are of the same kind and say the same.
impl PartialEq for SampleError {
    fn eq(&self, other: &Self) -> bool {
        std::mem::discriminant(self) == std::mem::discriminant(other)
            && self.to_string() == other.to_string()
    }
}

impl SampleError {
    /// Whether the sample's annotation is missing or unreadable (no `.npz`, an npz
    /// that cannot be read, landmarks missing or misshapen), as opposed to the
    /// pipeline failing on what was read, or the image.
    pub fn is_annotation_failure(&self) -> bool {
        matches!(
            self,
            SampleError::MissingAnnotation { .. }
                | SampleError::UnreadableNpz(_)
                | SampleError::MissingLandmarks(_)
                | SampleError::Pnp(crate::vocab::PnpError::MissingLandmarks { .. })
        )
    }

    /// [`SampleError::UnreadableNpz`] of an error.
    pub fn npz(e: crate::Error) -> Self {
        SampleError::UnreadableNpz(std::sync::Arc::new(e))
    }

    /// [`SampleError::UnreadableImage`] of an error.
    pub fn image(e: crate::Error) -> Self {
        SampleError::UnreadableImage(std::sync::Arc::new(e))
    }
}
