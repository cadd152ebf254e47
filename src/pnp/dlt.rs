//! The start of OpenCV 4.x `cvFindExtrinsicCameraParams2` without an extrinsic guess:
//! the planarity test on the centred model scatter, then the DLT estimate from
//! normalised image points.

use nalgebra::{Matrix3, Matrix4, SMatrix, SVector, SymmetricEigen, Vector2, Vector3, Vector4};

use super::error::PnpError;
use super::rodrigues::rodrigues_inverse;

/// Iteration cap for nalgebra's iterative decompositions (they converge in a few dozen).
pub(crate) const MAX_SWEEPS: usize = 1000;

/// True when the model is planar by OpenCV's test: the smallest singular value of the
/// centred scatter matrix is below 1e-3 of the middle one.
pub(crate) fn is_planar(model: &[Vector3<f64>]) -> bool {
    let n = model.len() as f64;
    let mc = model.iter().fold(Vector3::zeros(), |a, m| a + m) / n;
    let mut mm = Matrix3::zeros();
    for m in model {
        let d = m - mc;
        mm += d * d.transpose();
    }
    let mut w = mm.symmetric_eigenvalues().map(f64::abs);
    w.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    let ratio = w[2] / w[1];
    ratio.is_nan() || ratio < 1e-3
}

/// The blocks of `LᵀL` for OpenCV's DLT system. With `h = (X, Y, Z, 1)` per point and
/// `x, y` the negated normalised coordinates, `L` has rows `[hᵀ, 0, x·hᵀ]` and
/// `[0, hᵀ, y·hᵀ]`, so `LᵀL = [[G, 0, Bx], [0, G, By], [Bx, By, C]]` with
/// `G = Σ h hᵀ`, `Bx = Σ x h hᵀ`, `By = Σ y h hᵀ`, `C = Σ (x² + y²) h hᵀ`.
struct Blocks {
    g: Matrix4<f64>,
    bx: Matrix4<f64>,
    by: Matrix4<f64>,
    c: Matrix4<f64>,
}

fn blocks(model: &[Vector3<f64>], normalised: &[Vector2<f64>]) -> Blocks {
    let mut b = Blocks {
        g: Matrix4::zeros(),
        bx: Matrix4::zeros(),
        by: Matrix4::zeros(),
        c: Matrix4::zeros(),
    };
    for (m, p) in model.iter().zip(normalised) {
        let (x, y) = (-p.x, -p.y);
        let h = Vector4::new(m.x, m.y, m.z, 1.0);
        let hh = h * h.transpose();
        b.g += hh;
        b.bx += hh * x;
        b.by += hh * y;
        b.c += hh * (x * x + y * y);
    }
    b
}

fn full_matrix(b: &Blocks) -> SMatrix<f64, 12, 12> {
    let mut ll = SMatrix::<f64, 12, 12>::zeros();
    ll.fixed_view_mut::<4, 4>(0, 0).copy_from(&b.g);
    ll.fixed_view_mut::<4, 4>(4, 4).copy_from(&b.g);
    ll.fixed_view_mut::<4, 4>(8, 8).copy_from(&b.c);
    ll.fixed_view_mut::<4, 4>(0, 8).copy_from(&b.bx);
    ll.fixed_view_mut::<4, 4>(8, 0).copy_from(&b.bx);
    ll.fixed_view_mut::<4, 4>(4, 8).copy_from(&b.by);
    ll.fixed_view_mut::<4, 4>(8, 4).copy_from(&b.by);
    ll
}

fn smallest_eigvec4(m: Matrix4<f64>) -> Option<(f64, Vector4<f64>)> {
    let eig = SymmetricEigen::try_new(m, f64::EPSILON, MAX_SWEEPS)?;
    let k = eig.eigenvalues.imin();
    Some((eig.eigenvalues[k], eig.eigenvectors.column(k).into_owned()))
}

fn smallest_eigvec12(m: SMatrix<f64, 12, 12>) -> Option<SVector<f64, 12>> {
    let eig = SymmetricEigen::try_new(m, f64::EPSILON, MAX_SWEEPS)?;
    let k = eig.eigenvalues.imin();
    Some(eig.eigenvectors.column(k).into_owned())
}

/// The unit eigenvector of `LᵀL` for its smallest eigenvalue, computed through the block
/// structure: for an eigenpair `(λ, [a; b; c])`, `a = −(G − λ)⁻¹·Bx·c`,
/// `b = −(G − λ)⁻¹·By·c` and `c` is an eigenvector of
/// `S(λ) = C − Bx·(G − λ)⁻¹·Bx − By·(G − λ)⁻¹·By` for the eigenvalue `λ`; `λ` is found by
/// fixed-point iteration from 0 (it is tiny next to G's eigenvalues). Falls back to the
/// full 12×12 decomposition when the iteration does not settle.
fn smallest_ll_eigvec(b: &Blocks) -> Option<SVector<f64, 12>> {
    let scale = b.g.amax().max(b.c.amax());
    let mut lambda = 0.0;
    for _ in 0..8 {
        let gl = b.g - Matrix4::identity() * lambda;
        let Some(ch) = gl.cholesky() else { break };
        let gx = ch.solve(&b.bx);
        let gy = ch.solve(&b.by);
        let mut s = b.c - b.bx * gx - b.by * gy;
        s = (s + s.transpose()) * 0.5;
        let Some((mu, c)) = smallest_eigvec4(s) else {
            break;
        };
        let settled = (mu - lambda).abs() <= 1e-15 * scale;
        lambda = mu;
        if settled {
            let a = -(gx * c);
            let bb = -(gy * c);
            let mut p = SVector::<f64, 12>::zeros();
            p.fixed_rows_mut::<4>(0).copy_from(&a);
            p.fixed_rows_mut::<4>(4).copy_from(&bb);
            p.fixed_rows_mut::<4>(8).copy_from(&c);
            let n = p.norm();
            if n.is_finite() && n > 0.0 {
                return Some(p / n);
            }
            break;
        }
    }
    smallest_eigvec12(full_matrix(b))
}

/// The DLT pose from model points and normalised image points (`K⁻¹·pixel`):
/// the 12-vector `[r₁ t₁ r₂ t₂ r₃ t₃]` minimising `|L·p|` (smallest eigenvector of
/// `LᵀL`, as OpenCV takes the last singular vector of `LᵀL`), its sign chosen so the 3×3
/// part has a positive determinant, that part replaced by its nearest rotation, and the
/// translation rescaled by `|R|_F / |RR|_F`. Returns `(rvec, tvec)`.
pub(crate) fn dlt_start(
    model: &[Vector3<f64>],
    normalised: &[Vector2<f64>],
) -> Result<(Vector3<f64>, Vector3<f64>), PnpError> {
    let b = blocks(model, normalised);
    let all = [b.g, b.bx, b.by, b.c];
    if all.iter().any(|m| m.iter().any(|v| !v.is_finite())) {
        return Err(PnpError::NonFinite("DLT system".into()));
    }
    let v = smallest_ll_eigvec(&b)
        .ok_or_else(|| PnpError::Degenerate("DLT eigen-decomposition did not converge".into()))?;
    let mut rr = Matrix3::new(v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]);
    let mut tt = Vector3::new(v[3], v[7], v[11]);
    if rr.determinant() < 0.0 {
        rr = -rr;
        tt = -tt;
    }
    let sc = rr.norm();
    if sc.is_nan() || sc <= f64::EPSILON {
        return Err(PnpError::Degenerate("DLT scale is zero".into()));
    }
    let svd = rr.try_svd(true, true, f64::EPSILON, MAX_SWEEPS);
    let Some((Some(u), Some(vt))) = svd.map(|s| (s.u, s.v_t)) else {
        return Err(PnpError::Degenerate("DLT rotation SVD failed".into()));
    };
    let r = u * vt;
    let t = tt * (r.norm() / sc);
    Ok((rodrigues_inverse(&r), t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_solver_matches_the_full_eigenproblem() {
        let model = super::super::model::canonical_model();
        // Noisy normalised points of a turned face.
        let pts = [
            (0.01, 0.02),
            (0.012, 0.16),
            (-0.09, -0.05),
            (0.11, -0.04),
            (-0.05, 0.1),
            (0.07, 0.095),
        ]
        .map(|(x, y)| Vector2::new(x, y));
        let b = blocks(&model, &pts);
        let fast = smallest_ll_eigvec(&b).unwrap();
        let full = smallest_eigvec12(full_matrix(&b)).unwrap();
        let d = (fast - full).norm().min((fast + full).norm());
        assert!(d < 1e-9, "{d}");
    }
}
