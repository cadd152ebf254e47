//! The start of OpenCV 4.x `cvFindExtrinsicCameraParams2` without an extrinsic guess:
//! the planarity test on the centred model scatter, then the DLT estimate from
//! normalised image points.

use nalgebra::{Matrix3, SMatrix, SymmetricEigen, Vector2, Vector3};

use super::error::PnpError;
use super::rodrigues::rodrigues_inverse;

/// Iteration cap for nalgebra's iterative decompositions (they converge in a few dozen).
pub(crate) const MAX_SWEEPS: usize = 1000;

/// True when the model is planar by OpenCV's test: the smallest singular value of the
/// centred scatter matrix is below 1e-3 of the middle one.
pub fn is_planar(model: &[Vector3<f64>]) -> bool {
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

/// The DLT pose from model points and normalised image points (`K⁻¹·pixel`):
/// the 12-vector minimising `|L·p|` (smallest eigenvector of `LᵀL`), its sign chosen so
/// the 3×3 part has a positive determinant, that part replaced by its nearest rotation,
/// and the translation rescaled by `|R|_F / |RR|_F`. Returns `(rvec, tvec)`.
pub fn dlt_start(
    model: &[Vector3<f64>],
    normalised: &[Vector2<f64>],
) -> Result<(Vector3<f64>, Vector3<f64>), PnpError> {
    let mut ll = SMatrix::<f64, 12, 12>::zeros();
    for (m, p) in model.iter().zip(normalised) {
        let (x, y) = (-p.x, -p.y);
        let r1: [f64; 12] = [
            m.x,
            m.y,
            m.z,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            x * m.x,
            x * m.y,
            x * m.z,
            x,
        ];
        let r2: [f64; 12] = [
            0.0,
            0.0,
            0.0,
            0.0,
            m.x,
            m.y,
            m.z,
            1.0,
            y * m.x,
            y * m.y,
            y * m.z,
            y,
        ];
        for row in [r1, r2] {
            for a in 0..12 {
                if row[a] == 0.0 {
                    continue;
                }
                for b in 0..12 {
                    ll[(a, b)] += row[a] * row[b];
                }
            }
        }
    }
    if ll.iter().any(|v| !v.is_finite()) {
        return Err(PnpError::NonFinite("DLT system".into()));
    }
    let eig = SymmetricEigen::try_new(ll, f64::EPSILON, MAX_SWEEPS)
        .ok_or_else(|| PnpError::Degenerate("DLT eigen-decomposition did not converge".into()))?;
    let k = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .unwrap_or(0);
    let v = eig.eigenvectors.column(k);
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
