//! Rotation forms a predictions file may hold, and their conversion to the
//! release's angles.
//!
//! A matrix is read row-major (`r11 r12 r13 r21 … r33`, or `--layout columns`), a
//! quaternion scalar first (`qw qx qy qz`), a rotation vector as axis × angle in radians
//! (`rx ry rz`). Each becomes the repository's matrix, which its
//! [`Convention`] turns into (pitch, yaw, roll); an Euler triple is composed by the
//! convention first (docs/conventions.md).

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;

use super::convention::{preset_of, Convention};
use crate::vocab::pose::EulerAngles;

pub use crate::vocab::{Frame, InputForm, MatrixLayout, QuatOrder};

impl InputForm {
    /// The name used on the command line and in messages.
    pub fn name(self) -> &'static str {
        match self {
            InputForm::Auto => "auto",
            InputForm::Euler => "euler",
            InputForm::Matrix => "matrix",
            InputForm::Quaternion => "quaternion",
            InputForm::Rotvec => "rotvec",
            InputForm::TrinetVectors => "trinet-vectors",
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
            InputForm::TrinetVectors => &[
                "v1x", "v1y", "v1z", "v2x", "v2y", "v2z", "v3x", "v3y", "v3z",
            ],
            InputForm::Auto | InputForm::Euler => &[],
        }
    }
}

/// How far from orthonormal (max |RᵀR − I|) a predicted matrix may be; it is
/// then replaced by the nearest rotation.
pub(crate) const MATRIX_TOLERANCE: f64 = 1e-3;

impl From<Frame> for &'static str {
    fn from(f: Frame) -> Self {
        f.name()
    }
}

/// A frame name that is none of [`Frame::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown frame {name:?} (expected one of {})", Frame::ALL.map(Frame::name).join(", "))]
pub struct UnknownFrame {
    /// The name given.
    pub name: String,
}

impl TryFrom<String> for Frame {
    type Error = UnknownFrame;
    fn try_from(s: String) -> Result<Self, UnknownFrame> {
        s.parse().map_err(|_| UnknownFrame { name: s })
    }
}

impl Frame {
    /// Every frame, the default first.
    pub const ALL: [Frame; 12] = [
        Frame::Release,
        Frame::SixDRepNet,
        Frame::SixDRepNetFull,
        Frame::Img2pose,
        Frame::Trinet,
        Frame::Synergynet,
        Frame::ThreeDdfa,
        Frame::ThreeDdfaV2,
        Frame::Opal23,
        Frame::Openface,
        Frame::Vggheads,
        Frame::Dad3dheads,
    ];

    /// The name on the command line, in messages and in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Frame::Release => "release",
            Frame::SixDRepNet => "6drepnet",
            Frame::SixDRepNetFull => "6drepnet-full",
            Frame::Img2pose => "img2pose",
            Frame::Trinet => "trinet",
            Frame::Synergynet => "synergynet",
            Frame::ThreeDdfa => "3ddfa",
            Frame::ThreeDdfaV2 => "3ddfa-v2",
            Frame::Opal23 => "opal23",
            Frame::Openface => "openface",
            Frame::Vggheads => "vggheads",
            Frame::Dad3dheads => "dad3dheads",
        }
    }

    /// The repository's convention.
    pub fn convention(self) -> Convention {
        preset_of(self)
    }

    /// The repository's (pitch, yaw, roll) of its matrix `m`, as its code computes them.
    pub fn euler(self, m: &Matrix3<f64>) -> EulerAngles {
        self.convention().angles(m)
    }

    /// The repository's matrix of the angles `e` (what its code builds from a label).
    pub fn matrix(self, e: &EulerAngles) -> Matrix3<f64> {
        self.convention().matrix(e)
    }
}

impl MatrixLayout {
    /// `rows` or `columns`.
    pub fn name(self) -> &'static str {
        match self {
            MatrixLayout::Rows => "rows",
            MatrixLayout::Columns => "columns",
        }
    }
}

impl QuatOrder {
    /// `wxyz` or `xyzw`.
    pub fn name(self) -> &'static str {
        match self {
            QuatOrder::Wxyz => "wxyz",
            QuatOrder::Xyzw => "xyzw",
        }
    }
}

/// How the value columns of a predictions file were read: the form, the convention,
/// and the layout, quaternion order and unit. Recorded per model in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reading {
    /// The form the values hold (never `auto`).
    pub form: InputForm,
    /// The convention's name: a preset's (`--frame`), or the one a `--convention` file gives.
    pub frame: String,
    /// The convention the values were read by, in full (as a `--convention` file says it).
    pub convention: Convention,
    /// The matrix layout (matrices only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layout: Option<MatrixLayout>,
    /// The quaternion order (quaternions only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quaternion_order: Option<QuatOrder>,
    /// The unit of the angles (Euler angles, rotation vectors); `None` for matrices,
    /// quaternions and vectors.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<crate::release::schema::AngleUnit>,
    /// Which of convention, layout, order and unit were given rather than defaulted.
    #[serde(skip)]
    pub given: Given,
}

/// Which parts of a [`Reading`] the options named.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Given {
    /// The convention was named (`--frame` or `--convention`).
    pub frame: bool,
    /// The matrix layout was named.
    pub layout: bool,
    /// The quaternion order was named.
    pub order: bool,
    /// The unit was named (by a flag, or by the named convention's `[euler]` unit).
    pub unit: bool,
    /// The unit was named by a flag (`--radians`, `--degrees`): the guard then tries no
    /// other unit.
    pub unit_flag: bool,
}

/// One predicted rotation after reading: the repository's angles, its matrix (for the
/// geodesic error, against the label's matrix by the same convention) and the vectors
/// MAEV compares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converted {
    /// The angles, degrees, as the repository's code computes them.
    pub pose: EulerAngles,
    /// The repository's matrix of the prediction.
    pub rotation: Matrix3<f64>,
    /// The matrix whose rows or columns MAEV compares (`rotation`, except for TriNet's raw
    /// vectors, which are not orthonormal).
    pub vectors: Matrix3<f64>,
}

/// Why one row's values are no rotation (the message names the value's problem; the
/// caller names the file, line and image).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotARotation {
    /// A matrix row without nine values.
    #[error("nine values expected")]
    NotNineValues,
    /// An Euler row without three values.
    #[error("three values expected")]
    NotThreeValues,
    /// A scaled camera matrix with a zero first or second row.
    #[error("not a camera rotation (a zero first or second row)")]
    ZeroCameraRow,
    /// A matrix that is not orthonormal with determinant 1 (to [`MATRIX_TOLERANCE`]).
    #[error("not a rotation matrix (max |RᵀR − I| = {off:.3e}, det = {det:.4})")]
    Matrix {
        /// The largest entry of |RᵀR − I|.
        off: f64,
        /// The determinant.
        det: f64,
    },
    /// A quaternion far from unit length.
    #[error("not a unit quaternion (norm {norm})")]
    Quaternion {
        /// Its norm.
        norm: f64,
    },
    /// A TriNet vector of length zero (or not a number).
    #[error("a zero vector")]
    ZeroVector,
    /// TriNet vectors forming a left-handed frame.
    #[error("the vectors form a left-handed frame (det ≤ 0)")]
    LeftHanded,
}

/// SynergyNet's `P2sRt` on the rotation part: the first two rows normalised, the third
/// their cross product.
fn p2srt(m: &Matrix3<f64>) -> Result<Matrix3<f64>, NotARotation> {
    let r1 = m.row(0).transpose();
    let r2 = m.row(1).transpose();
    let (n1, n2) = (r1.norm(), r2.norm());
    if !(n1 > 0.0 && n2 > 0.0) {
        return Err(NotARotation::ZeroCameraRow);
    }
    let (r1, r2) = (r1 / n1, r2 / n2);
    let r3 = r1.cross(&r2);
    Ok(Matrix3::from_rows(&[
        r1.transpose(),
        r2.transpose(),
        r3.transpose(),
    ]))
}

/// A matrix checked to be a rotation (to [`MATRIX_TOLERANCE`]) and, unless orthonormal to
/// rounding, replaced by the nearest rotation.
fn checked_rotation(m: &Matrix3<f64>) -> Result<Matrix3<f64>, NotARotation> {
    let off = (m.transpose() * m - Matrix3::identity()).abs().max();
    if off > MATRIX_TOLERANCE || m.determinant() <= 0.0 {
        return Err(NotARotation::Matrix {
            off,
            det: m.determinant(),
        });
    }
    Ok(if off < 1e-12 { *m } else { nearest_rotation(m) })
}

/// The rotation nearest `m` (Frobenius): `U·Vᵀ` of its SVD (NumPy's `U @ V_T`).
fn nearest_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => u * v_t,
        _ => *m,
    }
}

impl Reading {
    /// Euler angles in degrees (the release's convention): what a predictions file of
    /// yaw, pitch and roll columns is read as by default.
    pub fn euler() -> Reading {
        Reading::of(InputForm::Euler, Convention::default())
    }

    /// `form` read by `convention`, with the defaults of layout, order and unit.
    pub fn of(form: InputForm, convention: Convention) -> Reading {
        use crate::release::schema::AngleUnit;
        let unit = match form {
            InputForm::Euler | InputForm::Auto => Some(
                convention
                    .euler
                    .as_ref()
                    .and_then(|e| e.unit)
                    .unwrap_or(AngleUnit::Deg),
            ),
            InputForm::Rotvec => Some(AngleUnit::Rad),
            _ => None,
        };
        Reading {
            form,
            frame: convention.name.clone(),
            layout: (form == InputForm::Matrix).then(|| convention.layout.unwrap_or_default()),
            quaternion_order: (form == InputForm::Quaternion)
                .then(|| convention.quaternion_order.unwrap_or_default()),
            unit,
            convention,
            given: Given::default(),
        }
    }

    /// In words, for the report's notes: "matrix, img2pose's convention, rows layout".
    pub fn describe(&self) -> String {
        let mut parts = vec![self.form.name().to_string()];
        if self.form != InputForm::Euler || self.frame != "release" {
            parts.push(format!("{} convention", self.frame));
        }
        if let Some(l) = self.layout {
            parts.push(format!("{} layout", l.name()));
        }
        if let Some(o) = self.quaternion_order {
            parts.push(format!("{} order", o.name()));
        }
        if let Some(u) = self.unit {
            parts.push(match u {
                crate::release::schema::AngleUnit::Deg => "degrees".to_string(),
                crate::release::schema::AngleUnit::Rad => "radians".to_string(),
            });
        }
        parts.join(", ")
    }

    /// The repository's angles and matrix of one row's values (in the form's column
    /// order; pitch, yaw, roll for Euler angles).
    pub fn convert(&self, v: &[f64]) -> Result<Converted, NotARotation> {
        let conv = &self.convention;
        let plain = |m: Matrix3<f64>| Converted {
            pose: conv.angles(&m),
            rotation: m,
            vectors: m,
        };
        match self.form {
            InputForm::Matrix => {
                let a: [f64; 9] = v.try_into().map_err(|_| NotARotation::NotNineValues)?;
                let m = match self.layout.unwrap_or_default() {
                    MatrixLayout::Rows => Matrix3::from_row_slice(&a),
                    MatrixLayout::Columns => Matrix3::from_column_slice(&a),
                };
                let m = if conv.camera_matrix { p2srt(&m)? } else { m };
                if conv.camera_matrix {
                    // The repository reads P2sRt's rows as they are; the geodesic error
                    // takes the nearest rotation.
                    let r = checked_rotation(&m)?;
                    return Ok(Converted {
                        pose: conv.angles(&m),
                        rotation: r,
                        vectors: r,
                    });
                }
                Ok(plain(checked_rotation(&m)?))
            }
            InputForm::Quaternion => {
                let q = match self.quaternion_order.unwrap_or_default() {
                    QuatOrder::Wxyz => Quaternion::new(v[0], v[1], v[2], v[3]),
                    QuatOrder::Xyzw => Quaternion::new(v[3], v[0], v[1], v[2]),
                };
                let n = q.norm();
                if (n - 1.0).abs() > 1e-2 {
                    return Err(NotARotation::Quaternion { norm: n });
                }
                Ok(plain(
                    *UnitQuaternion::from_quaternion(q)
                        .to_rotation_matrix()
                        .matrix(),
                ))
            }
            InputForm::Rotvec => {
                let k = match self.unit {
                    Some(crate::release::schema::AngleUnit::Deg) => std::f64::consts::PI / 180.0,
                    _ => 1.0,
                };
                Ok(plain(
                    *Rotation3::new(Vector3::new(v[0] * k, v[1] * k, v[2] * k)).matrix(),
                ))
            }
            InputForm::TrinetVectors => {
                let cols: Vec<Vector3<f64>> = (0..3)
                    .map(|k| Vector3::new(v[3 * k], v[3 * k + 1], v[3 * k + 2]))
                    .collect();
                if cols.iter().any(|c| c.norm().is_nan() || c.norm() == 0.0) {
                    return Err(NotARotation::ZeroVector);
                }
                let raw = Matrix3::from_columns(&[
                    cols[0] / cols[0].norm(),
                    cols[1] / cols[1].norm(),
                    cols[2] / cols[2].norm(),
                ]);
                let r = nearest_rotation(&raw);
                if r.determinant() <= 0.0 {
                    return Err(NotARotation::LeftHanded);
                }
                Ok(Converted {
                    pose: conv.angles(&r),
                    rotation: r,
                    vectors: raw,
                })
            }
            InputForm::Euler | InputForm::Auto => {
                if v.len() != 3 {
                    return Err(NotARotation::NotThreeValues);
                }
                let e = match self.unit {
                    Some(crate::release::schema::AngleUnit::Rad) => {
                        EulerAngles::from_radians(v[0], v[1], v[2])
                    }
                    _ => EulerAngles::new(v[0], v[1], v[2]),
                };
                let (pose, m) = conv.read_euler(&e);
                Ok(Converted {
                    pose,
                    rotation: m,
                    vectors: m,
                })
            }
        }
    }
}

/// The other Euler triple of the same rotation in the release's convention,
/// `(p + 180, 180 − y, r + 180)`, each wrapped into [−180, 180).
#[cfg(test)]
pub(crate) fn other_triple(e: &EulerAngles) -> EulerAngles {
    Convention::default().other_triple(e)
}

/// Of the two triples of `pred`'s rotation in the release's convention, the one nearer
/// `label` (least sum of circular per-axis distances), each angle moved by whole turns
/// to lie nearest its label ([`Convention::nearest_triple`] for another convention).
pub fn nearest_triple(pred: &EulerAngles, label: &EulerAngles) -> EulerAngles {
    Convention::default().nearest_triple(pred, label)
}

/// The release's angles of a rotation matrix `R = Rz(roll)·Ry(yaw)·Rx(pitch)`.
#[cfg(test)]
pub(crate) fn euler_of_rotation(r: &Rotation3<f64>) -> EulerAngles {
    // nalgebra's euler_angles() returns (about x, about y, about z) for
    // R = Rz(c)·Ry(b)·Rx(a): the release's (pitch, yaw, roll).
    let (x, y, z) = r.euler_angles();
    EulerAngles::from_radians(x, y, z)
}

#[cfg(test)]
/// A row-major matrix read from a file, checked to be a rotation.
pub(crate) fn from_matrix(m: [f64; 9]) -> Result<EulerAngles, NotARotation> {
    let m = Matrix3::from_row_slice(&m);
    let off = (m.transpose() * m - Matrix3::identity()).abs().max();
    if off > MATRIX_TOLERANCE || m.determinant() <= 0.0 {
        return Err(NotARotation::Matrix {
            off,
            det: m.determinant(),
        });
    }
    // Orthonormal to rounding: read as it is; otherwise the nearest rotation.
    let r = if off < 1e-12 {
        Rotation3::from_matrix_unchecked(m)
    } else {
        Rotation3::from_matrix_eps(&m, 1e-15, 100, Rotation3::identity())
    };
    Ok(euler_of_rotation(&r))
}

#[cfg(test)]
/// A quaternion (scalar first); normalised, refused when far from unit length.
pub(crate) fn from_quaternion(q: [f64; 4]) -> Result<EulerAngles, NotARotation> {
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    let n = q.norm();
    if (n - 1.0).abs() > 1e-2 {
        return Err(NotARotation::Quaternion { norm: n });
    }
    Ok(euler_of_rotation(
        &UnitQuaternion::from_quaternion(q).to_rotation_matrix(),
    ))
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
    fn option_types_parse_by_name_and_round_trip_through_serde() {
        for f in Frame::ALL {
            assert_eq!(f.name().parse::<Frame>().unwrap(), f);
            let j = serde_json::to_string(&f).unwrap();
            assert_eq!(j, format!("\"{}\"", f.name()));
            assert_eq!(serde_json::from_str::<Frame>(&j).unwrap(), f);
        }
        assert_eq!("TokenHPE".parse::<Frame>().unwrap(), Frame::SixDRepNet);
        // 3DDFA's matrix2angle is not SynergyNet's: each has its own preset.
        assert_eq!("3ddfa".parse::<Frame>().unwrap(), Frame::ThreeDdfa);
        assert!(serde_json::from_str::<Frame>("\"hopenet\"").is_err());
        assert_eq!(
            "column-major".parse::<MatrixLayout>().unwrap(),
            MatrixLayout::Columns
        );
        assert_eq!(
            serde_json::from_str::<QuatOrder>("\"xyzw\"").unwrap(),
            QuatOrder::Xyzw
        );
        assert_eq!(
            "trinet-vectors".parse::<InputForm>().unwrap(),
            InputForm::TrinetVectors
        );
    }

    #[test]
    fn the_other_triple_is_the_same_rotation() {
        for f in Frame::ALL {
            let e = EulerAngles::new(20.0, 130.0, -40.0);
            let o = other_triple(&e);
            let (a, b) = (f.matrix(&e), f.matrix(&o));
            assert!((a - b).abs().max() < 1e-12, "{f:?}");
            // The frame returns |yaw| ≤ 90°: the other triple, except for SynergyNet's
            // matrix2angle, which is no exact inverse, and the full-range branch, which
            // returns the label itself.
            if f == Frame::SixDRepNetFull {
                let back = f.euler(&a);
                let d = (back.yaw - e.yaw).abs().max((back.pitch - e.pitch).abs());
                assert!(d < 1e-9 && (back.roll - e.roll).abs() < 1e-9, "{back:?}");
            } else if f != Frame::Synergynet {
                let back = f.euler(&a);
                assert!((back.yaw - o.yaw).abs() < 1e-9, "{f:?} {back:?} {o:?}");
                let n = nearest_triple(&back, &e);
                assert!((n.yaw - e.yaw).abs() < 1e-9 && (n.roll - e.roll).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn bad_forms_are_refused() {
        let e = from_matrix([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0]).unwrap_err();
        assert!(
            matches!(e, NotARotation::Matrix { det, .. } if (det + 1.0).abs() < 1e-12),
            "{e}"
        );
        assert!(e.to_string().contains("det = -1.0000"), "{e}");
        assert!(from_matrix([2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]).is_err());
        assert_eq!(
            from_quaternion([2.0, 0.0, 0.0, 0.0]).unwrap_err(),
            NotARotation::Quaternion { norm: 2.0 }
        );
    }
}
