//! Why a PnP solve could not run.

/// A per-sample failure of the Stage 1 pipeline. These are values, not panics: a release
/// with a few bad samples still re-derives the rest.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PnpError {
    /// A coordinate (image point, model point or camera parameter) is NaN or infinite.
    #[error("non-finite input: {0}")]
    NonFinite(String),
    /// Model and image point counts differ.
    #[error("{model} model points but {image} image points")]
    LengthMismatch {
        /// Model points given.
        model: usize,
        /// Image points given.
        image: usize,
    },
    /// Fewer points than the DLT start needs (6).
    #[error("{0} points given, the DLT start needs at least 6")]
    TooFewPoints(usize),
    /// The 3D model is planar; OpenCV would take its homography path, which is not ported.
    #[error("the 3D model is planar (homography start not supported)")]
    PlanarModel,
    /// The image points do not determine a pose (coincident or collinear points, zero DLT scale).
    #[error("degenerate points: {0}")]
    Degenerate(String),
    /// A landmark index the point set needs is not stored.
    #[error("missing landmarks: need index {needed}, only {available} stored")]
    MissingLandmarks {
        /// The index that was wanted.
        needed: usize,
        /// How many landmarks the sample has.
        available: usize,
    },
    /// The image size cannot define the paper's camera (zero width or height).
    #[error("bad image size {width}x{height}")]
    BadImageSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
}
