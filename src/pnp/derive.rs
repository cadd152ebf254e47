//! The paper's Stage 1 in one call: six points → solvePnP → Rodrigues → RQDecomp3x3 →
//! normalised, mirror-fixed (pitch, yaw, roll).

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::error::PnpError;
use super::iterative::solve_pnp_iterative;
use super::model::{canonical_model, six_points, PointSet};
use super::robust::{is_behind_camera, reprojection_rmse, solve_pnp_robust};
use super::rodrigues::rodrigues;
use super::rq::rq_decomp3x3;
use crate::sample::Annotation;
use crate::vocab::camera::Camera;
use crate::vocab::pose::EulerAngles;

/// The correction applied to the raw RQDecomp3x3 angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Fix {
    /// The paper's: wrap to [−180, 180], then pitch > 90 → 180 − pitch,
    /// pitch < −90 → −180 − pitch, the same for roll.
    #[default]
    Mirror,
    /// Wrap to [−180, 180] only.
    None,
}

fn mirror(a: f64) -> f64 {
    if a > 90.0 {
        180.0 - a
    } else if a < -90.0 {
        -180.0 - a
    } else {
        a
    }
}

/// Applies `fix` to raw angles (degrees).
pub fn apply_fix(raw: EulerAngles, fix: Fix) -> EulerAngles {
    let w = raw.wrapped();
    match fix {
        Fix::None => w,
        Fix::Mirror => EulerAngles::new(mirror(w.pitch), w.yaw, mirror(w.roll)),
    }
}

/// Which solver [`derive_pose`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Solver {
    /// OpenCV 4.x `SOLVEPNP_ITERATIVE`, faithfully (the paper's labels).
    #[default]
    #[strum(serialize = "faithful", serialize = "opencv", serialize = "iterative")]
    #[cfg_attr(feature = "cli", value(alias = "opencv", alias = "iterative"))]
    Faithful,
    /// [`super::solve_pnp_robust`]: the best in-front solution over several starts.
    Robust,
}

/// Options of [`derive_pose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeriveOptions {
    /// The 3D model, same order as the six points (default: [`canonical_model`]).
    pub model: [Vector3<f64>; 6],
    /// The angle correction (default: mirror).
    pub fix: Fix,
    /// The solver (default: faithful).
    pub solver: Solver,
}

impl Default for DeriveOptions {
    fn default() -> Self {
        Self {
            model: canonical_model(),
            fix: Fix::Mirror,
            solver: Solver::Faithful,
        }
    }
}

/// Whether the solution is physically plausible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeriveStatus {
    /// All model points in front of the camera.
    Ok,
    /// Some model point at or behind the camera plane (the DLT trap).
    BehindCamera,
}

impl DeriveStatus {
    /// `"ok"` or `"behind_camera"`.
    pub fn name(self) -> &'static str {
        match self {
            DeriveStatus::Ok => "ok",
            DeriveStatus::BehindCamera => "behind_camera",
        }
    }
}

/// One sample's re-derived pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivation {
    /// Rotation vector from solvePnP.
    pub rvec: Vector3<f64>,
    /// Translation from solvePnP.
    pub tvec: Vector3<f64>,
    /// RQDecomp3x3's (x, y, z) as (pitch, yaw, roll), degrees, before any fix.
    pub raw: EulerAngles,
    /// `raw` after the selected [`Fix`].
    pub angles: EulerAngles,
    /// Reprojection RMS error of the six points, pixels.
    pub reproj_rmse_px: f64,
    /// Ok or behind the camera.
    pub status: DeriveStatus,
    /// Levenberg–Marquardt iterations (of the winning start for the robust solver).
    pub iterations: usize,
}

/// Rejects image points that cannot determine a pose: all coincident, or collinear.
fn check_spread(image: &[Vector2<f64>]) -> Result<(), PnpError> {
    let n = image.len() as f64;
    let c = image.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in image {
        let d = p - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    if tr.is_nan() || tr <= 1e-18 {
        return Err(PnpError::Degenerate("all image points coincide".into()));
    }
    // Smallest over largest eigenvalue of the 2×2 scatter.
    let disc = ((tr * tr / 4.0) - det).max(0.0).sqrt();
    let l1 = tr / 2.0 + disc;
    let l2 = (tr / 2.0 - disc).max(0.0);
    if l2 / l1 < 1e-12 {
        return Err(PnpError::Degenerate("image points are collinear".into()));
    }
    Ok(())
}

/// The full Stage 1 pipeline for six image points (pixels, in the order of
/// [`super::LANDMARK_POINTS_68`]) of an image of `width` × `height` pixels.
pub fn derive_pose(
    points: &[[f64; 2]; 6],
    width: u32,
    height: u32,
    opts: &DeriveOptions,
) -> Result<Derivation, PnpError> {
    if width == 0 || height == 0 {
        return Err(PnpError::BadImageSize { width, height });
    }
    let image: Vec<Vector2<f64>> = points.iter().map(|p| Vector2::new(p[0], p[1])).collect();
    if image.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(PnpError::NonFinite("image point".into()));
    }
    check_spread(&image)?;
    let cam = Camera::for_image(width, height);
    let sol = match opts.solver {
        Solver::Faithful => solve_pnp_iterative(&opts.model, &image, &cam)?,
        Solver::Robust => solve_pnp_robust(&opts.model, &image, &cam)?,
    };
    if !sol
        .rvec
        .iter()
        .chain(sol.tvec.iter())
        .all(|v| v.is_finite())
    {
        return Err(PnpError::NonFinite("solvePnP result".into()));
    }
    let raw = rq_decomp3x3(&rodrigues(&sol.rvec)).angles;
    let status = if is_behind_camera(&opts.model, &sol.rvec, &sol.tvec) {
        DeriveStatus::BehindCamera
    } else {
        DeriveStatus::Ok
    };
    Ok(Derivation {
        rvec: sol.rvec,
        tvec: sol.tvec,
        raw,
        angles: apply_fix(raw, opts.fix),
        reproj_rmse_px: reprojection_rmse(&opts.model, &image, &sol.rvec, &sol.tvec, &cam),
        status,
        iterations: sol.iterations,
    })
}

/// [`derive_pose`] on the six points of a stored annotation: the 68 landmarks or the
/// mesh, by `set`. A missing mesh or a short landmark list is [`PnpError::MissingLandmarks`].
pub fn derive_from_annotation(
    annotation: &Annotation,
    set: PointSet,
    width: u32,
    height: u32,
    opts: &DeriveOptions,
) -> Result<Derivation, PnpError> {
    let points: &[[f64; 3]] = match set {
        PointSet::Landmarks => &annotation.landmarks,
        PointSet::Mesh => annotation.mesh.as_deref().unwrap_or(&[]),
    };
    derive_pose(&six_points(points, set)?, width, height, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_fix_examples() {
        let f = apply_fix(EulerAngles::new(170.0, 20.0, -100.0), Fix::Mirror);
        assert_eq!(f, EulerAngles::new(10.0, 20.0, -80.0));
        let f = apply_fix(EulerAngles::new(-170.0, 95.0, 91.0), Fix::Mirror);
        assert_eq!(f, EulerAngles::new(-10.0, 95.0, 89.0));
        let n = apply_fix(EulerAngles::new(170.0, 0.0, 190.0), Fix::None);
        assert_eq!(n, EulerAngles::new(170.0, 0.0, -170.0));
    }

    #[test]
    fn hostile_inputs_return_without_panicking() {
        let base: [[f64; 2]; 6] = [
            [320.0, 240.0],
            [322.0, 330.0],
            [260.0, 200.0],
            [380.0, 200.0],
            [280.0, 290.0],
            [360.0, 290.0],
        ];
        for scale in [1e-300, 1e-12, 1.0, 1e12, 1e150, 1e300, f64::MAX] {
            let pts = base.map(|p| [p[0] * scale, p[1] * scale]);
            for (w, h) in [(640, 480), (1, 1), (u32::MAX, u32::MAX)] {
                for solver in [Solver::Faithful, Solver::Robust] {
                    let opts = DeriveOptions {
                        solver,
                        ..DeriveOptions::default()
                    };
                    if let Ok(d) = derive_pose(&pts, w, h, &opts) {
                        assert!(d.angles.is_finite() && d.rvec.iter().all(|v| v.is_finite()));
                    }
                }
            }
        }
        // These hand-placed points are no exact view of the model: the faithful solver
        // falls into the behind-camera trap (OpenCV 4.10 gives tz ≈ −2469 on them too),
        // the robust one does not.
        let d = derive_pose(&base, 640, 480, &DeriveOptions::default()).unwrap();
        assert_eq!(d.status, DeriveStatus::BehindCamera);
        let robust = DeriveOptions {
            solver: Solver::Robust,
            ..DeriveOptions::default()
        };
        let r = derive_pose(&base, 640, 480, &robust).unwrap();
        assert_eq!(r.status, DeriveStatus::Ok);
        assert!(r.tvec.z > 0.0);
    }

    #[test]
    fn from_annotation_picks_landmarks_or_mesh() {
        let mut ann = Annotation::default();
        let opts = DeriveOptions::default();
        assert_eq!(
            derive_from_annotation(&ann, PointSet::Mesh, 640, 480, &opts),
            Err(PnpError::MissingLandmarks {
                needed: 1,
                available: 0
            })
        );
        let face = [
            [320.0, 240.0],
            [322.0, 330.0],
            [260.0, 200.0],
            [380.0, 200.0],
            [280.0, 290.0],
            [360.0, 290.0],
        ];
        ann.landmarks = vec![[0.0; 3]; 68];
        for (k, &i) in super::super::LANDMARK_POINTS_68.iter().enumerate() {
            ann.landmarks[i] = [face[k][0], face[k][1], 0.0];
        }
        let a = derive_from_annotation(&ann, PointSet::Landmarks, 640, 480, &opts).unwrap();
        let b = derive_pose(&face, 640, 480, &opts).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn degenerate_points_are_errors() {
        let same = [[10.0, 10.0]; 6];
        let e = derive_pose(&same, 100, 100, &DeriveOptions::default());
        assert!(matches!(e, Err(PnpError::Degenerate(_))), "{e:?}");
        let line: [[f64; 2]; 6] = std::array::from_fn(|i| [i as f64, 2.0 * i as f64]);
        let e = derive_pose(&line, 100, 100, &DeriveOptions::default());
        assert!(matches!(e, Err(PnpError::Degenerate(_))), "{e:?}");
        let mut nan = line;
        nan[2][1] = f64::NAN;
        assert!(matches!(
            derive_pose(&nan, 100, 100, &DeriveOptions::default()),
            Err(PnpError::NonFinite(_))
        ));
        assert!(matches!(
            derive_pose(&line, 0, 100, &DeriveOptions::default()),
            Err(PnpError::BadImageSize { .. })
        ));
    }
}
