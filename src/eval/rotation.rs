//! Rotation forms a predictions file may hold, and their conversion to the
//! release's angles.
//!
//! The release's convention (docs/conventions.md): `R = Rz(roll) · Ry(yaw) · Rx(pitch)`,
//! angles in degrees — an intrinsic Z-Y-X sequence. A matrix is read row-major
//! (`r11 r12 r13 r21 … r33`), a quaternion scalar first (`qw qx qy qz`), a rotation
//! vector as axis × angle in radians (`rx ry rz`). Each is turned into `R` (nalgebra),
//! then into (pitch, yaw, roll) by the Z-Y-X decomposition.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::pose::EulerAngles;

pub use crate::vocab::InputForm;

impl InputForm {
    /// The name used on the command line and in messages.
    pub fn name(self) -> &'static str {
        match self {
            InputForm::Auto => "auto",
            InputForm::Euler => "euler",
            InputForm::Matrix => "matrix",
            InputForm::Quaternion => "quaternion",
            InputForm::Rotvec => "rotvec",
        }
    }

    /// The normalised column names of a form with a fixed layout, in reading order.
    pub fn columns(self) -> &'static [&'static str] {
        match self {
            InputForm::Matrix => &[
                "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
            ],
            InputForm::Quaternion => &["qw", "qx", "qy", "qz"],
            InputForm::Rotvec => &["rx", "ry", "rz"],
            InputForm::Auto | InputForm::Euler => &[],
        }
    }
}

/// How far from orthonormal (max |RᵀR − I|) a predicted matrix may be; it is
/// then replaced by the nearest rotation.
pub const MATRIX_TOLERANCE: f64 = 1e-3;

/// The release's angles of a rotation matrix `R = Rz(roll)·Ry(yaw)·Rx(pitch)`.
pub fn euler_of_rotation(r: &Rotation3<f64>) -> EulerAngles {
    // nalgebra's euler_angles() returns (about x, about y, about z) for
    // R = Rz(c)·Ry(b)·Rx(a): the release's (pitch, yaw, roll).
    let (x, y, z) = r.euler_angles();
    EulerAngles::from_radians(x, y, z)
}

/// A row-major matrix read from a file, checked to be a rotation.
pub fn from_matrix(m: [f64; 9]) -> Result<EulerAngles, String> {
    let m = Matrix3::from_row_slice(&m);
    let off = (m.transpose() * m - Matrix3::identity()).abs().max();
    if off > MATRIX_TOLERANCE || m.determinant() <= 0.0 {
        return Err(format!(
            "not a rotation matrix (max |RᵀR − I| = {off:.3e}, det = {:.4})",
            m.determinant()
        ));
    }
    // Orthonormal to rounding: read as it is; otherwise the nearest rotation.
    let r = if off < 1e-12 {
        Rotation3::from_matrix_unchecked(m)
    } else {
        Rotation3::from_matrix_eps(&m, 1e-15, 100, Rotation3::identity())
    };
    Ok(euler_of_rotation(&r))
}

/// A quaternion (scalar first); normalised, refused when far from unit length.
pub fn from_quaternion(q: [f64; 4]) -> Result<EulerAngles, String> {
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    let n = q.norm();
    if (n - 1.0).abs() > 1e-2 {
        return Err(format!("not a unit quaternion (norm {n})"));
    }
    Ok(euler_of_rotation(
        &UnitQuaternion::from_quaternion(q).to_rotation_matrix(),
    ))
}

/// A rotation vector (axis × angle, radians).
pub fn from_rotvec(v: [f64; 3]) -> EulerAngles {
    euler_of_rotation(&Rotation3::new(Vector3::new(v[0], v[1], v[2])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_the_release_convention() {
        for (p, y, r) in [(10.0, -30.0, 5.0), (-60.0, 80.0, 170.0), (0.0, 0.0, 0.0)] {
            let e = EulerAngles::new(p, y, r);
            let m = e.to_matrix();
            let mut row = [0.0; 9];
            for i in 0..3 {
                for j in 0..3 {
                    row[3 * i + j] = m[(i, j)];
                }
            }
            let back = from_matrix(row).unwrap();
            for (a, b) in back.to_array().iter().zip(e.to_array()) {
                assert!((a - b).abs() < 1e-9, "{back:?} vs {e:?}");
            }
        }
    }

    #[test]
    fn bad_forms_are_refused() {
        assert!(from_matrix([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0])
            .unwrap_err()
            .contains("det"));
        assert!(from_matrix([2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]).is_err());
        assert!(from_quaternion([2.0, 0.0, 0.0, 0.0])
            .unwrap_err()
            .contains("unit quaternion"));
    }
}
