//! `solvePnP(..., SOLVEPNP_ITERATIVE)` without an extrinsic guess, as OpenCV 4.x runs it.

use nalgebra::{Vector2, Vector3};

use super::dlt::{dlt_start, is_planar};
use super::error::PnpError;
use super::levmarq::refine;
use crate::vocab::camera::Camera;

/// A pose: camera = R(rvec)·model + tvec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PnpSolution {
    /// Rotation vector (axis × angle, radians).
    pub rvec: Vector3<f64>,
    /// Translation, in model units.
    pub tvec: Vector3<f64>,
    /// Levenberg–Marquardt iterations used.
    pub iterations: usize,
}

/// Checks the inputs OpenCV would reject (or turn into garbage): counts, finiteness,
/// camera, and a planar model (whose homography start is not ported).
pub(crate) fn check_inputs(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    cam: &Camera,
) -> Result<(), PnpError> {
    if model.len() != image.len() {
        return Err(PnpError::LengthMismatch {
            model: model.len(),
            image: image.len(),
        });
    }
    if model.len() < 6 {
        return Err(PnpError::TooFewPoints(model.len()));
    }
    if model.iter().any(|m| !m.iter().all(|v| v.is_finite())) {
        return Err(PnpError::NonFinite("model point".into()));
    }
    if image.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(PnpError::NonFinite("image point".into()));
    }
    let c = [cam.fx, cam.fy, cam.cx, cam.cy];
    if c.iter().any(|v| !v.is_finite()) || cam.fx == 0.0 || cam.fy == 0.0 {
        return Err(PnpError::NonFinite("camera".into()));
    }
    if is_planar(model) {
        return Err(PnpError::PlanarModel);
    }
    Ok(())
}

/// Normalises pixel points by the camera: `((u − cx)/fx, (v − cy)/fy)`.
pub(crate) fn normalise(image: &[Vector2<f64>], cam: &Camera) -> Vec<Vector2<f64>> {
    let (ifx, ify) = (1.0 / cam.fx, 1.0 / cam.fy);
    image
        .iter()
        .map(|p| Vector2::new((p.x - cam.cx) * ifx, (p.y - cam.cy) * ify))
        .collect()
}

/// OpenCV 4.x `SOLVEPNP_ITERATIVE` with no initial guess: normalise, DLT start, then
/// OpenCV's Levenberg–Marquardt on pixel residuals. Reproduces OpenCV's behaviour,
/// including solutions behind the camera (check with [`super::is_behind_camera`]).
pub fn solve_pnp_iterative(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    cam: &Camera,
) -> Result<PnpSolution, PnpError> {
    check_inputs(model, image, cam)?;
    let mn = normalise(image, cam);
    let (r0, t0) = dlt_start(model, &mn)?;
    Ok(refine_from(model, image, cam, &r0, &t0))
}

/// OpenCV's refinement from a given start (`useExtrinsicGuess = true`).
pub fn solve_pnp_from_guess(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    cam: &Camera,
    rvec: &Vector3<f64>,
    tvec: &Vector3<f64>,
) -> Result<PnpSolution, PnpError> {
    check_inputs(model, image, cam)?;
    if !(rvec.iter().chain(tvec.iter()).all(|v| v.is_finite())) {
        return Err(PnpError::NonFinite("initial guess".into()));
    }
    Ok(refine_from(model, image, cam, rvec, tvec))
}

fn refine_from(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    cam: &Camera,
    r0: &Vector3<f64>,
    t0: &Vector3<f64>,
) -> PnpSolution {
    let p0 = [r0.x, r0.y, r0.z, t0.x, t0.y, t0.z];
    let out = refine(model, image, cam, p0);
    let p = out.param;
    PnpSolution {
        rvec: Vector3::new(p[0], p[1], p[2]),
        tvec: Vector3::new(p[3], p[4], p[5]),
        iterations: out.iterations,
    }
}
