//! Pinhole projection of the model through (rvec, tvec), with the analytic derivative
//! OpenCV's `cvProjectPoints2` gives for a camera without distortion.

use nalgebra::{Matrix3, SMatrix, Vector2, Vector3};

use super::rodrigues::{rodrigues, rodrigues_with_jacobian};
use crate::vocab::camera::Camera;

/// Projects model points through the rotation vector `rvec` and translation `tvec`
/// (camera = R·model + t) with the camera `cam`, ignoring cheirality. A point at depth
/// exactly 0 is divided by 1 instead, as OpenCV does.
pub fn project_points(
    model: &[Vector3<f64>],
    rvec: &Vector3<f64>,
    tvec: &Vector3<f64>,
    cam: &Camera,
) -> Vec<Vector2<f64>> {
    let r = rodrigues(rvec);
    model
        .iter()
        .map(|m| project_one(&r, tvec, m, cam))
        .collect()
}

fn project_one(r: &Matrix3<f64>, t: &Vector3<f64>, m: &Vector3<f64>, cam: &Camera) -> Vector2<f64> {
    let p = r * m + t;
    let iz = if p.z != 0.0 { 1.0 / p.z } else { 1.0 };
    Vector2::new(p.x * iz * cam.fx + cam.cx, p.y * iz * cam.fy + cam.cy)
}

/// Residuals `projected − observed` (x, y interleaved) for a 6-parameter pose
/// `[rvec, tvec]`.
pub(crate) fn residuals(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    param: &[f64; 6],
    cam: &Camera,
    err: &mut [f64],
) {
    let rv = Vector3::new(param[0], param[1], param[2]);
    let t = Vector3::new(param[3], param[4], param[5]);
    let r = rodrigues(&rv);
    for (i, (m, o)) in model.iter().zip(image).enumerate() {
        let p = project_one(&r, &t, m, cam);
        err[2 * i] = p.x - o.x;
        err[2 * i + 1] = p.y - o.y;
    }
}

/// Residuals and their 2×6 Jacobian blocks per point (`jac[i]` rows are d(u, v)/d param).
pub(crate) fn residuals_and_jacobian(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    param: &[f64; 6],
    cam: &Camera,
    err: &mut [f64],
    jac: &mut [SMatrix<f64, 2, 6>],
) {
    let rv = Vector3::new(param[0], param[1], param[2]);
    let t = Vector3::new(param[3], param[4], param[5]);
    let (r, drdr) = rodrigues_with_jacobian(&rv);
    for (i, (m, o)) in model.iter().zip(image).enumerate() {
        let p = r * m + t;
        let iz = if p.z != 0.0 { 1.0 / p.z } else { 1.0 };
        let x = p.x * iz;
        let y = p.y * iz;
        err[2 * i] = x * cam.fx + cam.cx - o.x;
        err[2 * i + 1] = y * cam.fy + cam.cy - o.y;
        let j = &mut jac[i];
        for (k, dk) in drdr.iter().enumerate() {
            let d = dk * m;
            let dx = iz * (d.x - x * d.z);
            let dy = iz * (d.y - y * d.z);
            j[(0, k)] = cam.fx * dx;
            j[(1, k)] = cam.fy * dy;
        }
        j[(0, 3)] = cam.fx * iz;
        j[(0, 4)] = 0.0;
        j[(0, 5)] = -cam.fx * x * iz;
        j[(1, 3)] = 0.0;
        j[(1, 4)] = cam.fy * iz;
        j[(1, 5)] = -cam.fy * y * iz;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobian_matches_finite_differences() {
        let model = super::super::model::canonical_model();
        let cam = Camera::for_image(640, 480);
        let param = [2.9, 0.2, -0.1, 30.0, -20.0, 2500.0];
        let image = vec![Vector2::zeros(); 6];
        let mut err = vec![0.0; 12];
        let mut jac = vec![SMatrix::<f64, 2, 6>::zeros(); 6];
        residuals_and_jacobian(&model, &image, &param, &cam, &mut err, &mut jac);
        for k in 0..6 {
            let h = if k < 3 { 1e-7 } else { 1e-4 };
            let (mut a, mut b) = (param, param);
            a[k] += h;
            b[k] -= h;
            let (mut ea, mut eb) = (vec![0.0; 12], vec![0.0; 12]);
            residuals(&model, &image, &a, &cam, &mut ea);
            residuals(&model, &image, &b, &cam, &mut eb);
            for i in 0..6 {
                for c in 0..2 {
                    let fd = (ea[2 * i + c] - eb[2 * i + c]) / (2.0 * h);
                    let an = jac[i][(c, k)];
                    assert!(
                        (fd - an).abs() < 1e-4 * (1.0 + an.abs()),
                        "{k} {i} {c}: {fd} {an}"
                    );
                }
            }
        }
    }
}
