//! The Levenberg–Marquardt refinement of OpenCV 4.x `cvFindExtrinsicCameraParams2`
//! (the old `CvLevMarq` engine): 6 parameters `[rvec, tvec]`, pixel residuals, the
//! analytic Jacobian, at most 20 iterations, ε = `f32::EPSILON` on the relative
//! parameter change, λ = 10^k with k starting at −3, raised by one (up to 16) while a
//! step increases the error and lowered by one (down to −16) after each iteration.

use nalgebra::{SMatrix, SVector, Vector2, Vector3};

use super::project::{residuals, residuals_and_jacobian};
use crate::vocab::camera::Camera;

/// The most iterations OpenCV allows the refinement.
pub(crate) const MAX_ITER: usize = 20;

/// Termination threshold on `|Δparam| / |param|` (OpenCV passes `FLT_EPSILON`).
pub(crate) const EPS: f64 = f32::EPSILON as f64;

type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

/// Outcome of [`refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Refined {
    /// The final `[rvec, tvec]`.
    pub param: [f64; 6],
    /// Iterations counted as OpenCV counts them (accepted or exhausted λ steps).
    pub iterations: usize,
}

/// One damped step: `prev − (JᵀJ with its diagonal × (1 + λ))⁻¹ · Jᵀe`.
fn step(jtj: &M6, jte: &V6, prev: &[f64; 6], lambda_lg10: i32) -> [f64; 6] {
    let lambda = (f64::from(lambda_lg10) * std::f64::consts::LN_10).exp();
    let mut a = *jtj;
    for i in 0..6 {
        a[(i, i)] *= 1.0 + lambda;
    }
    let x = solve(a, jte);
    let mut out = *prev;
    for i in 0..6 {
        out[i] -= x[i];
    }
    out
}

/// Solves the (symmetric, normally positive definite) 6×6 system. OpenCV uses an SVD;
/// Cholesky gives the same solution to rounding when it succeeds, and the SVD
/// pseudo-inverse takes over when it does not.
fn solve(a: M6, b: &V6) -> V6 {
    if !(a.iter().chain(b.iter()).all(|v| v.is_finite())) {
        return V6::zeros();
    }
    if let Some(ch) = a.cholesky() {
        return ch.solve(b);
    }
    match a.try_svd(true, true, f64::EPSILON, super::dlt::MAX_SWEEPS) {
        Some(svd) => {
            let wmax = svd.singular_values.max();
            svd.solve(b, wmax * f64::EPSILON * 6.0)
                .unwrap_or_else(|_| V6::zeros())
        }
        None => V6::zeros(),
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Refines `param0` by OpenCV's Levenberg–Marquardt schedule.
pub(crate) fn refine(
    model: &[Vector3<f64>],
    image: &[Vector2<f64>],
    cam: &Camera,
    param0: [f64; 6],
) -> Refined {
    let n = model.len();
    let mut err = vec![0.0; 2 * n];
    let mut jac = vec![SMatrix::<f64, 2, 6>::zeros(); n];
    let mut param = param0;
    let mut lambda_lg10: i32 = -3;
    let mut iters = 0usize;
    let mut prev_err_norm = f64::MAX;

    residuals_and_jacobian(model, image, &param, cam, &mut err, &mut jac);
    loop {
        // CALC_J: normal equations at `param`.
        let mut jtj = M6::zeros();
        let mut jte = V6::zeros();
        for (i, j) in jac.iter().enumerate() {
            jtj += j.transpose() * j;
            let e = Vector2::new(err[2 * i], err[2 * i + 1]);
            jte += j.transpose() * e;
        }
        let prev = param;
        param = step(&jtj, &jte, &prev, lambda_lg10);
        if iters == 0 {
            prev_err_norm = norm(&err);
        }
        // CHECK_ERR: raise λ while the error grows.
        loop {
            residuals(model, image, &param, cam, &mut err);
            let err_norm = norm(&err);
            if err_norm > prev_err_norm {
                lambda_lg10 += 1;
                if lambda_lg10 <= 16 {
                    param = step(&jtj, &jte, &prev, lambda_lg10);
                    continue;
                }
            }
            lambda_lg10 = (lambda_lg10 - 1).max(-16);
            iters += 1;
            let diff: Vec<f64> = param.iter().zip(&prev).map(|(a, b)| a - b).collect();
            let rel = norm(&diff) / (norm(&prev) + f64::EPSILON);
            if iters >= MAX_ITER || rel < EPS {
                return Refined {
                    param,
                    iterations: iters,
                };
            }
            prev_err_norm = err_norm;
            break;
        }
        residuals_and_jacobian(model, image, &param, cam, &mut err, &mut jac);
    }
}
