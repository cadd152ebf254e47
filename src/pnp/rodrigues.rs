//! Rotation vector ↔ rotation matrix, as OpenCV 4.x `cvRodrigues2` computes it,
//! including the 3×9 derivative of the matrix with respect to the vector.

use nalgebra::{Matrix3, Vector3};

/// `d R / d r`: `jac[i]` is the derivative of R (3×3) with respect to `r[i]`.
pub type RodriguesJacobian = [Matrix3<f64>; 3];

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The rotation matrix of a rotation vector (axis × angle in radians).
pub fn rodrigues(rvec: &Vector3<f64>) -> Matrix3<f64> {
    rodrigues_with_jacobian(rvec).0
}

/// The rotation matrix and its derivative with respect to the three vector components.
///
/// With `θ = |r|`, `n = r/θ`: `R = cos θ·I + (1 − cos θ)·n nᵀ + sin θ·[n]ₓ`. Below
/// `f64::EPSILON` the matrix is I and the derivative that of `I + [r]ₓ`, as in OpenCV.
pub fn rodrigues_with_jacobian(rvec: &Vector3<f64>) -> (Matrix3<f64>, RodriguesJacobian) {
    let theta = rvec.norm();
    if theta < f64::EPSILON {
        let jac = [
            skew(&Vector3::x()),
            skew(&Vector3::y()),
            skew(&Vector3::z()),
        ];
        return (Matrix3::identity(), jac);
    }
    let (s, c) = theta.sin_cos();
    let c1 = 1.0 - c;
    let itheta = 1.0 / theta;
    let n = rvec * itheta;
    let nnt = n * n.transpose();
    let nx = skew(&n);
    let r = Matrix3::identity() * c + nnt * c1 + nx * s;
    let eye = Matrix3::identity();
    let mut jac = [Matrix3::zeros(); 3];
    for (i, ji) in jac.iter_mut().enumerate() {
        let ni = n[i];
        let ei = Vector3::ith(i, 1.0);
        // d(n nᵀ) and d[n]ₓ taken along e_i, scaled by 1/θ below (the radial part
        // of dn is folded into the n_i terms).
        let dnnt = ei * n.transpose() + n * ei.transpose();
        let dnx = skew(&ei);
        *ji = eye * (-s * ni)
            + nnt * ((s - 2.0 * c1 * itheta) * ni)
            + dnnt * (c1 * itheta)
            + nx * ((c - s * itheta) * ni)
            + dnx * (s * itheta);
    }
    (r, jac)
}

/// The rotation vector of a 3×3 matrix, as `cv::Rodrigues` computes it: the matrix is
/// first replaced by its nearest rotation (`U·Vᵀ` of its SVD); angles near 0 and π take
/// OpenCV's special branches. A matrix with an entry outside ±100 or non-finite gives 0,
/// like OpenCV.
pub fn rodrigues_inverse(m: &Matrix3<f64>) -> Vector3<f64> {
    if m.iter().any(|v| !v.is_finite() || v.abs() > 100.0) {
        return Vector3::zeros();
    }
    let svd = m.try_svd(true, true, f64::EPSILON, 1000);
    let Some((Some(u), Some(vt))) = svd.map(|s| (s.u, s.v_t)) else {
        return Vector3::zeros();
    };
    let r = u * vt;
    let mut v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let s = (v.norm_squared() * 0.25).sqrt();
    let c = ((r[(0, 0)] + r[(1, 1)] + r[(2, 2)] - 1.0) * 0.5).clamp(-1.0, 1.0);
    let theta = c.acos();
    if s < 1e-5 {
        if c > 0.0 {
            return Vector3::zeros();
        }
        // Rotation by about π: the axis from the diagonal, signs from the off-diagonals.
        let x = ((r[(0, 0)] + 1.0) * 0.5).max(0.0).sqrt();
        let mut y = ((r[(1, 1)] + 1.0) * 0.5).max(0.0).sqrt();
        let mut z = ((r[(2, 2)] + 1.0) * 0.5).max(0.0).sqrt();
        if r[(0, 1)] < 0.0 {
            y = -y;
        }
        if r[(0, 2)] < 0.0 {
            z = -z;
        }
        if x.abs() < y.abs() && x.abs() < z.abs() && (r[(1, 2)] > 0.0) != (y * z > 0.0) {
            z = -z;
        }
        v = Vector3::new(x, y, z);
        let nrm = v.norm();
        return v * (theta / nrm);
    }
    v * (theta / (2.0 * s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turn_about_z() {
        let r = rodrigues(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        // x goes to y.
        let v = r * Vector3::x();
        assert!((v - Vector3::y()).norm() < 1e-15);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for rv in [
            Vector3::new(0.3, -0.2, 0.5),
            Vector3::new(2.9, 0.1, -0.3),
            Vector3::new(1e-3, 2e-3, -1e-3),
        ] {
            let (_, jac) = rodrigues_with_jacobian(&rv);
            for (i, ji) in jac.iter().enumerate() {
                let h = 1e-7;
                let d = Vector3::ith(i, h);
                let fd = (rodrigues(&(rv + d)) - rodrigues(&(rv - d))) / (2.0 * h);
                assert!((fd - ji).norm() < 1e-7, "axis {i}: {fd} vs {ji}");
            }
        }
    }

    #[test]
    fn inverse_round_trip_including_near_pi() {
        for rv in [
            Vector3::new(0.3, -0.2, 0.5),
            Vector3::new(std::f64::consts::PI - 1e-9, 0.0, 0.0),
            Vector3::new(0.0, -2.0, 2.0),
        ] {
            let back = rodrigues_inverse(&rodrigues(&rv));
            let same = (rodrigues(&back) - rodrigues(&rv)).norm();
            assert!(same < 1e-8, "{rv} -> {back}");
        }
        assert_eq!(rodrigues_inverse(&Matrix3::identity()), Vector3::zeros());
    }
}
