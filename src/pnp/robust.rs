//! A start that respects cheirality: OpenCV's own refinement run from the DLT start and
//! from a small grid of frontal-ish poses placed in front of the camera; the in-front
//! solution with the lowest reprojection error wins.

use nalgebra::{Vector2, Vector3};

use super::error::PnpError;
use super::iterative::{
    check_inputs, normalise, solve_pnp_from_guess, solve_pnp_iterative, PnpSolution,
};
use super::project::project_points;
use super::rodrigues::{rodrigues, rodrigues_inverse};
use crate::vocab::camera::Camera;
use crate::vocab::pose::EulerAngles;

/// Seed orientations (pitch, yaw) in degrees around the frontal pose `R = Rx(180°)`.
const SEEDS: [(f64, f64); 9] = [
    (0.0, 0.0),
    (0.0, -45.0),
    (0.0, 45.0),
    (-25.0, 0.0),
    (25.0, 0.0),
    (-25.0, -45.0),
    (-25.0, 45.0),
    (25.0, -45.0),
    (25.0, 45.0),
];

/// True when any model point lies at or behind the camera plane (depth ≤ 0).
pub fn is_behind_camera(model: &[Vector3<f64>], rvec: &Vector3<f64>, tvec: &Vector3<f64>) -> bool {
    let r = rodrigues(rvec);
    tvec.z <= 0.0 || model.iter().any(|m| (r * m + tvec).z <= 0.0)
}

/// Root-mean-square reprojection error in pixels.
pub fn reprojection_rmse(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    rvec: &Vector3<f64>,
    tvec: &Vector3<f64>,
    cam: &Camera,
) -> f64 {
    let proj = project_points(model, rvec, tvec, cam);
    let ss: f64 = proj
        .iter()
        .zip(image)
        .map(|(p, o)| (p - o).norm_squared())
        .sum();
    (ss / image.len().max(1) as f64).sqrt()
}

/// A translation placing the model, turned by `rvec`, in front of the camera at the
/// depth its spread suggests, its centroid on the image points' centroid ray.
fn seed_translation(
    model: &[Vector3<f64>],
    normalised: &[Vector2<f64>],
    rvec: &Vector3<f64>,
) -> Vector3<f64> {
    let n = model.len() as f64;
    let r = rodrigues(rvec);
    let mc = model.iter().fold(Vector3::zeros(), |a, m| a + r * m) / n;
    let ic = normalised.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let sm = (model
        .iter()
        .map(|m| {
            let d = r * m - mc;
            d.x * d.x + d.y * d.y
        })
        .sum::<f64>()
        / n)
        .sqrt();
    let si = (normalised
        .iter()
        .map(|p| (p - ic).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    let z = if si > 0.0 { sm / si } else { sm * 10.0 };
    Vector3::new(ic.x * z, ic.y * z, z) - Vector3::new(mc.x, mc.y, 0.0)
}

/// The robust solve: the best in-front solution among OpenCV's iterative result and the
/// refinements from the seed grid. When no candidate is in front, the one with the
/// lowest reprojection error is returned (the caller flags it).
pub fn solve_pnp_robust(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    cam: &Camera,
) -> Result<PnpSolution, PnpError> {
    check_inputs(model, image, cam)?;
    let mn = normalise(image, cam);
    let mut best: Option<(bool, f64, PnpSolution)> = None;
    let mut consider = |s: PnpSolution| {
        if !s.rvec.iter().chain(s.tvec.iter()).all(|v| v.is_finite()) {
            return;
        }
        let front = !is_behind_camera(model, &s.rvec, &s.tvec);
        let e = reprojection_rmse(model, image, &s.rvec, &s.tvec, cam);
        let better = match &best {
            None => true,
            Some((bf, be, _)) => (front && !bf) || (front == *bf && e < *be),
        };
        if better {
            best = Some((front, e, s));
        }
    };
    if let Ok(s) = solve_pnp_iterative(model, image, cam) {
        consider(s);
    }
    for (pitch, yaw) in SEEDS {
        let r0 = rodrigues_inverse(&EulerAngles::new(180.0 + pitch, yaw, 0.0).to_matrix());
        let t0 = seed_translation(model, &mn, &r0);
        if let Ok(s) = solve_pnp_from_guess(model, image, cam, &r0, &t0) {
            consider(s);
        }
    }
    best.map(|b| b.2)
        .ok_or_else(|| PnpError::Degenerate("no finite solution from any start".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cheirality_by_hand() {
        let model = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.0, 0.0, -100.0)];
        // Identity rotation: the second point sits at z = 50 - 100 < 0.
        assert!(is_behind_camera(
            &model,
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, 50.0)
        ));
        assert!(!is_behind_camera(
            &model,
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, 150.0)
        ));
        // Turned by 180° about x, the point comes to z = 50 + 100.
        let flip = Vector3::new(std::f64::consts::PI, 0.0, 0.0);
        assert!(!is_behind_camera(
            &model,
            &flip,
            &Vector3::new(0.0, 0.0, 50.0)
        ));
    }
}
