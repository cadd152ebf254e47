//! RQ decomposition of a 3×3 matrix by three Givens rotations, as OpenCV 4.x
//! `RQDecomp3x3` computes it, with its sign fix and its Euler angles.

use nalgebra::Matrix3;

use crate::vocab::pose::EulerAngles;

/// The result of [`rq_decomp3x3`]: `m = r · q`, `q = Qzᵀ·Qyᵀ·Qxᵀ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RqResult {
    /// Upper-triangular factor.
    pub r: Matrix3<f64>,
    /// Orthogonal factor.
    pub q: Matrix3<f64>,
    /// OpenCV's `(x, y, z)` angles in degrees, read as (pitch, yaw, roll). For a rotation
    /// matrix they satisfy `m = Rz(roll)·Ry(yaw)·Rx(pitch)` (up to OpenCV's sign-fix branch).
    pub angles: EulerAngles,
}

/// A Givens pair `(c, s)` zeroing `a` against `b`, with OpenCV's guards: below
/// `f64::EPSILON` the rotation is the identity, and the norm gets `f64::EPSILON` added.
fn givens(a: f64, b: f64, negate: bool) -> (f64, f64) {
    let (mut s, mut c) = if a.abs() > f64::EPSILON {
        (if negate { -a } else { a }, b)
    } else {
        (0.0, 1.0)
    };
    let z = 1.0 / (c * c + s * s + f64::EPSILON).sqrt();
    c *= z;
    s *= z;
    (c, s)
}

/// Decomposes `m` into an upper-triangular `r` and an orthogonal `q` (`m = r·q`), and
/// returns OpenCV's Euler angles of the three Givens rotations.
pub fn rq_decomp3x3(m: &Matrix3<f64>) -> RqResult {
    // Qx zeroes m[2][1].
    let (c, s) = givens(m[(2, 1)], m[(2, 2)], false);
    let mut qx = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c);
    let mut r = m * qx;
    r[(2, 1)] = 0.0;

    // Qy zeroes r[2][0].
    let (c, s) = givens(r[(2, 0)], r[(2, 2)], true);
    let mut qy = Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c);
    let mut mm = r * qy;
    mm[(2, 0)] = 0.0;

    // Qz zeroes mm[1][0].
    let (c, s) = givens(mm[(1, 0)], mm[(1, 1)], false);
    let mut qz = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
    let mut r = mm * qz;
    r[(1, 0)] = 0.0;

    // OpenCV's ambiguity fix: make the first two diagonal entries of r positive by a
    // further 180° turn, bookkept on the Givens factors exactly as OpenCV does.
    if r[(0, 0)] < 0.0 {
        if r[(1, 1)] < 0.0 {
            r[(0, 0)] *= -1.0;
            r[(0, 1)] *= -1.0;
            r[(1, 1)] *= -1.0;
            qz[(0, 0)] *= -1.0;
            qz[(0, 1)] *= -1.0;
            qz[(1, 0)] *= -1.0;
            qz[(1, 1)] *= -1.0;
        } else {
            r[(0, 0)] *= -1.0;
            r[(0, 2)] *= -1.0;
            r[(1, 2)] *= -1.0;
            r[(2, 2)] *= -1.0;
            qz.transpose_mut();
            qy[(0, 0)] *= -1.0;
            qy[(0, 2)] *= -1.0;
            qy[(2, 0)] *= -1.0;
            qy[(2, 2)] *= -1.0;
        }
    } else if r[(1, 1)] < 0.0 {
        r[(0, 1)] *= -1.0;
        r[(0, 2)] *= -1.0;
        r[(1, 1)] *= -1.0;
        r[(1, 2)] *= -1.0;
        r[(2, 2)] *= -1.0;
        qz.transpose_mut();
        qy.transpose_mut();
        qx[(1, 1)] *= -1.0;
        qx[(1, 2)] *= -1.0;
        qx[(2, 1)] *= -1.0;
        qx[(2, 2)] *= -1.0;
    }

    let signed_acos = |cos: f64, sign_of: f64| {
        let a = cos.acos().to_degrees();
        if sign_of >= 0.0 {
            a
        } else {
            -a
        }
    };
    let angles = EulerAngles::new(
        signed_acos(qx[(1, 1)], qx[(1, 2)]),
        signed_acos(qy[(0, 0)], qy[(2, 0)]),
        signed_acos(qz[(0, 0)], qz[(0, 1)]),
    );
    let q = qz.transpose() * qy.transpose() * qx.transpose();
    RqResult { r, q, angles }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_rebuild_the_rotation() {
        // A hand-picked pose: M = Rz(roll)·Ry(yaw)·Rx(pitch) must decompose back.
        let e = EulerAngles::new(-20.0, 35.0, 10.0);
        let res = rq_decomp3x3(&e.to_matrix());
        assert!((res.angles.pitch + 20.0).abs() < 1e-9, "{:?}", res.angles);
        assert!((res.angles.yaw - 35.0).abs() < 1e-9);
        assert!((res.angles.roll - 10.0).abs() < 1e-9);
        assert!((res.r - Matrix3::identity()).norm() < 1e-9);
    }
}
