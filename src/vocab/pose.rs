//! Euler angles, rotation matrices and angle wrapping.
//!
//! Convention (the paper's, and OpenCV's `RQDecomp3x3`): angles are in degrees,
//! ordered `(pitch, yaw, roll)`, and the rotation they describe is
//! `R = Rz(roll) · Ry(yaw) · Rx(pitch)`.

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// A head pose in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct EulerAngles {
    /// Rotation about the x axis (nodding), degrees.
    pub pitch: f64,
    /// Rotation about the y axis (turning left/right), degrees.
    pub yaw: f64,
    /// Rotation about the z axis (tilting), degrees.
    pub roll: f64,
}

/// One of the three pose axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Rotation about x.
    Pitch,
    /// Rotation about y.
    Yaw,
    /// Rotation about z.
    Roll,
}

/// A name that is not `pitch`, `yaw` or `roll` (as given, trimmed and lower-cased).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown axis {0:?} (expected pitch, yaw or roll)")]
pub struct UnknownAxis(pub String);

/// `pitch`, `yaw` or `roll`, in any case, surrounding spaces ignored.
impl std::str::FromStr for Axis {
    type Err = UnknownAxis;
    fn from_str(s: &str) -> Result<Self, UnknownAxis> {
        let name = s.trim().to_ascii_lowercase();
        Axis::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or(UnknownAxis(name))
    }
}

/// A set of axes whose angles are negated (a peer's sign convention): read from
/// `"pitch,roll"`, `"Pitch, roll"`, `"none"` or `""` ([`std::str::FromStr`]), the one
/// parser behind every `--negate` (eval's predictions, export's labels).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Negate {
    /// Negate pitch.
    pub pitch: bool,
    /// Negate yaw.
    pub yaw: bool,
    /// Negate roll.
    pub roll: bool,
}

impl Negate {
    /// Whether `axis` is negated.
    pub fn contains(self, axis: Axis) -> bool {
        match axis {
            Axis::Pitch => self.pitch,
            Axis::Yaw => self.yaw,
            Axis::Roll => self.roll,
        }
    }

    /// The negated axes, in the paper's order.
    pub fn axes(self) -> Vec<Axis> {
        Axis::ALL
            .into_iter()
            .filter(|a| self.contains(*a))
            .collect()
    }

    /// Both sets' axes.
    pub fn union(self, other: Negate) -> Negate {
        Negate {
            pitch: self.pitch || other.pitch,
            yaw: self.yaw || other.yaw,
            roll: self.roll || other.roll,
        }
    }
}

impl std::str::FromStr for Negate {
    type Err = UnknownAxis;
    fn from_str(s: &str) -> Result<Self, UnknownAxis> {
        let mut n = Negate::default();
        for part in s.split(',').map(str::trim) {
            if part.is_empty() || part.eq_ignore_ascii_case("none") {
                continue;
            }
            match part.parse::<Axis>()? {
                Axis::Pitch => n.pitch = true,
                Axis::Yaw => n.yaw = true,
                Axis::Roll => n.roll = true,
            }
        }
        Ok(n)
    }
}

impl Axis {
    /// The three axes in the paper's order.
    pub const ALL: [Axis; 3] = [Axis::Pitch, Axis::Yaw, Axis::Roll];

    /// A comma-separated list of axes (`"Pitch, roll"`), in the order given, repeats
    /// kept: the one parser behind every axis list a program takes (an angle order, the
    /// axes to negate); the caller says what a repeat or a missing axis means.
    pub fn parse_list(s: &str) -> Result<Vec<Axis>, UnknownAxis> {
        s.split(',').map(str::parse).collect()
    }

    /// Lower-case name, as used in CSV headers and JSON keys.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Pitch => "pitch",
            Axis::Yaw => "yaw",
            Axis::Roll => "roll",
        }
    }
}

impl EulerAngles {
    /// Builds angles from degrees.
    pub fn new(pitch: f64, yaw: f64, roll: f64) -> Self {
        Self { pitch, yaw, roll }
    }

    /// The angle on one axis.
    pub fn get(&self, axis: Axis) -> f64 {
        match axis {
            Axis::Pitch => self.pitch,
            Axis::Yaw => self.yaw,
            Axis::Roll => self.roll,
        }
    }

    /// `[pitch, yaw, roll]`.
    pub fn to_array(&self) -> [f64; 3] {
        [self.pitch, self.yaw, self.roll]
    }

    /// True when all three angles are finite.
    pub fn is_finite(&self) -> bool {
        self.pitch.is_finite() && self.yaw.is_finite() && self.roll.is_finite()
    }

    /// Each angle wrapped into `[-180, 180)`.
    pub fn wrapped(&self) -> Self {
        Self::new(wrap180(self.pitch), wrap180(self.yaw), wrap180(self.roll))
    }

    /// The rotation matrix `Rz(roll) · Ry(yaw) · Rx(pitch)`.
    pub fn to_matrix(&self) -> Matrix3<f64> {
        rz(self.roll) * ry(self.yaw) * rx(self.pitch)
    }

    /// Angles in radians converted to degrees.
    pub(crate) fn from_radians(pitch: f64, yaw: f64, roll: f64) -> Self {
        Self::new(pitch.to_degrees(), yaw.to_degrees(), roll.to_degrees())
    }
}

/// Wraps an angle in degrees into `[-180, 180)`.
pub fn wrap180(deg: f64) -> f64 {
    let w = (deg + 180.0).rem_euclid(360.0) - 180.0;
    // rem_euclid can return 360.0 for tiny negative inputs through rounding.
    if w >= 180.0 {
        w - 360.0
    } else {
        w
    }
}

/// The smallest absolute difference between two angles on the circle, in `[0, 180]`.
pub fn angular_distance(a: f64, b: f64) -> f64 {
    wrap180(a - b).abs()
}

/// Rotation about x by `deg` degrees.
pub fn rx(deg: f64) -> Matrix3<f64> {
    let (s, c) = deg.to_radians().sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `deg` degrees.
pub fn ry(deg: f64) -> Matrix3<f64> {
    let (s, c) = deg.to_radians().sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `deg` degrees.
pub fn rz(deg: f64) -> Matrix3<f64> {
    let (s, c) = deg.to_radians().sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_names_parse_in_any_case_and_lists_keep_their_order() {
        assert_eq!(" YAW ".parse::<Axis>(), Ok(Axis::Yaw));
        assert_eq!(
            Axis::parse_list("Roll, pitch,roll"),
            Ok(vec![Axis::Roll, Axis::Pitch, Axis::Roll])
        );
        let e = Axis::parse_list("pitch, Tilt").unwrap_err();
        assert_eq!(e, UnknownAxis("tilt".into()));
        assert_eq!(
            e.to_string(),
            r#"unknown axis "tilt" (expected pitch, yaw or roll)"#
        );
        assert_eq!(Axis::parse_list(""), Err(UnknownAxis(String::new())));
        let n: Negate = "Pitch, roll".parse().unwrap();
        assert_eq!(n.axes(), [Axis::Pitch, Axis::Roll]);
        assert_eq!("none".parse::<Negate>().unwrap(), Negate::default());
        assert_eq!(
            "yaw"
                .parse::<Negate>()
                .unwrap()
                .union("yaw,roll".parse().unwrap())
                .axes(),
            [Axis::Yaw, Axis::Roll]
        );
        assert_eq!(
            "pitch,tilt".parse::<Negate>(),
            Err(UnknownAxis("tilt".into()))
        );
    }

    #[test]
    fn wrap_examples() {
        assert_eq!(wrap180(190.0), -170.0);
        assert_eq!(wrap180(-190.0), 170.0);
        assert_eq!(wrap180(180.0), -180.0);
        assert_eq!(wrap180(720.0 + 5.0), 5.0);
        assert!((angular_distance(179.0, -179.0) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn matrix_of_pure_yaw() {
        let m = EulerAngles::new(0.0, 90.0, 0.0).to_matrix();
        // Ry(90) maps x to -z.
        let v = m * nalgebra::Vector3::new(1.0, 0.0, 0.0);
        assert!((v.z + 1.0).abs() < 1e-12 && v.x.abs() < 1e-12);
    }
}
