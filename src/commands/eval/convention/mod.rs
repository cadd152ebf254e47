//! How a repository turns its output into yaw, pitch and roll, as data.
//!
//! A [`Convention`] says, in the field's own vocabulary, how a repository builds its
//! rotation matrix from a label and reads angles back from a matrix:
//!
//! - `sequence`: the Euler sequence in SciPy's notation (`"xyz"` extrinsic, `"XYZ"`
//!   intrinsic, all 12), `angles`: which pose angle each of its three angles is;
//! - `signs` and `offsets`: the sequence's angle for an axis is `sign · label + offset`
//!   (degrees), e.g. VGGHeads' `Rx(pitch + 180°)` is `offsets = { pitch = 180 }`;
//! - `transpose`: the matrix written is the transpose of the composed one (camera →
//!   head instead of head → camera);
//! - the decomposition's branch rules: `gimbal` and `full_range` (6DRepNet's forks);
//!   `formula = "synergynet"` for SynergyNet's `matrix2angle`, which is no exact inverse
//!   of any sequence;
//! - `camera_matrix`: the 3×3 is a scaled camera matrix, read through `P2sRt`;
//! - `layout`, `quaternion_order`: how its matrices and quaternions are written;
//! - `[euler]`: how a file of its Euler angles composes into its matrix (another
//!   sequence, other signs, a unit). Without it a file's yaw, pitch and roll are the
//!   label's own angles.
//!
//! A matrix is scored by the repository's own decomposition; an Euler triple is first
//! composed into its rotation by `[euler]`, then read like a matrix (when `[euler]` has
//! the matrix's sequence and axes, angle by angle, so a triple is kept as written). The
//! geodesic error compares the predicted matrix with the label's matrix built by the
//! same convention: both in one frame. docs/conventions.md gives every preset with the
//! repository, file and function it reproduces.

mod presets;
mod sequence;

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

pub use presets::{preset, preset_of, PRESETS};
pub use sequence::{Gimbal, Sequence, UnknownSequence};

use crate::release::schema::AngleUnit;
use crate::vocab::pose::{wrap180, Axis, EulerAngles};
use crate::vocab::{MatrixLayout, QuatOrder};

/// One number per pose axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerAxis {
    /// Pitch's.
    #[serde(default = "zero")]
    pub pitch: f64,
    /// Yaw's.
    #[serde(default = "zero")]
    pub yaw: f64,
    /// Roll's.
    #[serde(default = "zero")]
    pub roll: f64,
}

fn zero() -> f64 {
    0.0
}

fn one() -> f64 {
    1.0
}

impl PerAxis {
    /// Zero on every axis.
    pub const ZERO: PerAxis = PerAxis {
        pitch: 0.0,
        yaw: 0.0,
        roll: 0.0,
    };

    /// The value of `axis`.
    pub fn get(&self, axis: Axis) -> f64 {
        match axis {
            Axis::Pitch => self.pitch,
            Axis::Yaw => self.yaw,
            Axis::Roll => self.roll,
        }
    }
}

/// Signs: `+1` unless given; a table of signs in a file may name some axes only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Signs {
    /// Pitch's sign.
    #[serde(default = "one")]
    pub pitch: f64,
    /// Yaw's sign.
    #[serde(default = "one")]
    pub yaw: f64,
    /// Roll's sign.
    #[serde(default = "one")]
    pub roll: f64,
}

impl Default for Signs {
    fn default() -> Self {
        Signs {
            pitch: 1.0,
            yaw: 1.0,
            roll: 1.0,
        }
    }
}

impl Signs {
    fn per_axis(self) -> PerAxis {
        PerAxis {
            pitch: self.pitch,
            yaw: self.yaw,
            roll: self.roll,
        }
    }

    /// The sign of `axis`.
    pub fn get(&self, axis: Axis) -> f64 {
        self.per_axis().get(axis)
    }

    fn flip(&mut self, axis: Axis) {
        match axis {
            Axis::Pitch => self.pitch = -self.pitch,
            Axis::Yaw => self.yaw = -self.yaw,
            Axis::Roll => self.roll = -self.roll,
        }
    }
}

impl Default for PerAxis {
    fn default() -> Self {
        PerAxis::ZERO
    }
}

/// A decomposition formula other than a sequence's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Formula {
    /// The inverse of `sequence` with the branch rules given.
    #[default]
    Sequence,
    /// SynergyNet's `matrix2angle` (`benchmark.py`): yaw = asin M₃₁, pitch =
    /// atan2(M₂₃, M₃₃), roll = atan2(M₁₂, M₁₁) (each over cos yaw), on the matrix as
    /// written; at M₃₁ = ∓1 exactly, yaw = ±90°, roll = 0, pitch = atan2(±M₁₂, ±M₁₃).
    Synergynet,
}

/// How a file of the repository's Euler angles composes into its matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EulerInput {
    /// The sequence the file's three angles compose by (SciPy's notation).
    pub sequence: Sequence,
    /// Which of the file's angles is each of the sequence's, in its order.
    pub angles: [Axis; 3],
    /// The sequence's angle for an axis is `sign · value + offset`.
    #[serde(default)]
    pub signs: Signs,
    /// Degrees added (see `signs`).
    #[serde(default)]
    pub offsets: PerAxis,
    /// The composed matrix is transposed.
    #[serde(default)]
    pub transpose: bool,
    /// The unit of the file's angles (`deg` unless given; `--radians`/`--degrees` win).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<AngleUnit>,
}

/// How a repository turns its output into yaw, pitch and roll (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Convention {
    /// A name for messages and the report (a preset's name, or the file's).
    #[serde(default)]
    pub name: String,
    /// The Euler sequence the repository composes a label's matrix by.
    pub sequence: Sequence,
    /// Which pose angle each of the sequence's three angles is, in its order.
    pub angles: [Axis; 3],
    /// The sequence's angle for an axis is `sign · label + offset` (degrees).
    #[serde(default)]
    pub signs: Signs,
    /// Degrees added to the signed label (see `signs`).
    #[serde(default)]
    pub offsets: PerAxis,
    /// The matrix written is the transpose of the composed one.
    #[serde(default)]
    pub transpose: bool,
    /// The 3×3 is a scaled camera matrix: `P2sRt` (rows 1 and 2 normalised, row 3
    /// their cross product) gives the rotation (3DDFA, SynergyNet).
    #[serde(default)]
    pub camera_matrix: bool,
    /// When the decomposition takes its gimbal-lock branch.
    #[serde(default)]
    pub gimbal: Gimbal,
    /// The middle angle spans ±180° (6DRepNet's `full_range=True` forks).
    #[serde(default)]
    pub full_range: bool,
    /// The decomposition's formula.
    #[serde(default)]
    pub formula: Formula,
    /// The layout of its matrices under r11 … r33 (`--layout` wins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<MatrixLayout>,
    /// The order of its quaternions under qw qx qy qz (`--quat-order` wins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion_order: Option<QuatOrder>,
    /// How a file of its Euler angles composes into its matrix (default: the file's
    /// yaw, pitch and roll are the label's angles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub euler: Option<EulerInput>,
}

pub use crate::error::ConventionProblem;

impl Default for Convention {
    fn default() -> Self {
        presets::release()
    }
}

impl EulerInput {
    fn matrix(&self, e: &EulerAngles) -> Matrix3<f64> {
        composed(
            self.sequence,
            &self.angles,
            &self.signs,
            &self.offsets,
            self.transpose,
            e,
        )
    }
}

/// The matrix of `e` by a sequence: its angle for an axis is `sign · e + offset`
/// (degrees), transposed when asked (a label's matrix, and a file's Euler triple's).
fn composed(
    sequence: Sequence,
    angles: &[Axis; 3],
    signs: &Signs,
    offsets: &PerAxis,
    transpose: bool,
    e: &EulerAngles,
) -> Matrix3<f64> {
    let a = angles.map(|ax| (signs.get(ax) * e.get(ax) + offsets.get(ax)).to_radians());
    let m = sequence.compose(a);
    if transpose {
        m.transpose()
    } else {
        m
    }
}

impl Convention {
    /// Reads a convention from a TOML or JSON text (JSON when it starts with `{`).
    pub fn parse(text: &str) -> Result<Convention, ConventionProblem> {
        let c: Convention = if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| ConventionProblem::Syntax(e.to_string()))?
        } else {
            toml::from_str(text).map_err(|e| ConventionProblem::Syntax(e.to_string()))?
        };
        c.checked()
    }

    /// Reads a convention file (TOML, or JSON when it starts with `{`) of at most 1 MiB;
    /// its name is the file's stem unless it gives one.
    pub fn read(path: &std::path::Path) -> crate::error::Result<Convention> {
        use std::io::Read;
        let name = path.display().to_string();
        let bad = |problem| crate::error::ConfigError::Convention {
            path: name.clone(),
            problem,
        };
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take((1 << 20) + 1).read_to_string(&mut text))
            .map_err(|e| bad(ConventionProblem::Syntax(e.to_string())))?;
        if text.len() > 1 << 20 {
            return Err(bad(ConventionProblem::Syntax("larger than 1 MiB".into())).into());
        }
        let mut c = Convention::parse(&text).map_err(bad)?;
        if c.name.is_empty() {
            c.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "convention".into());
        }
        Ok(c)
    }

    /// The convention if its values make sense.
    pub fn checked(self) -> Result<Convention, ConventionProblem> {
        let check_angles = |a: &[Axis; 3]| {
            for (i, x) in a.iter().enumerate() {
                if a[..i].contains(x) {
                    return Err(ConventionProblem::AxisTwice(x.name()));
                }
            }
            Ok(())
        };
        let check_signs = |s: &Signs, o: &PerAxis| {
            for ax in Axis::ALL {
                let v = s.get(ax);
                if v != 1.0 && v != -1.0 {
                    return Err(ConventionProblem::Sign {
                        axis: ax.name(),
                        value: v,
                    });
                }
                if !o.get(ax).is_finite() {
                    return Err(ConventionProblem::NotFinite("an offset"));
                }
            }
            Ok(())
        };
        check_angles(&self.angles)?;
        check_signs(&self.signs, &self.offsets)?;
        if let Some(e) = &self.euler {
            check_angles(&e.angles)?;
            check_signs(&e.signs, &e.offsets)?;
        }
        match self.gimbal {
            Gimbal::Sin(t) | Gimbal::Cos(t) | Gimbal::Angle(t) if !t.is_finite() => {
                return Err(ConventionProblem::NotFinite("the gimbal threshold"))
            }
            _ => {}
        }
        Ok(self)
    }

    /// The repository's matrix of a label.
    pub fn matrix(&self, label: &EulerAngles) -> Matrix3<f64> {
        composed(
            self.sequence,
            &self.angles,
            &self.signs,
            &self.offsets,
            self.transpose,
            label,
        )
    }

    /// The angles the repository reads from its matrix `m` (a rotation).
    pub fn angles(&self, m: &Matrix3<f64>) -> EulerAngles {
        if self.formula == Formula::Synergynet {
            return synergynet(m);
        }
        let t = if self.transpose { m.transpose() } else { *m };
        let a = self.sequence.decompose(&t, self.gimbal, self.full_range);
        let mut out = EulerAngles::default();
        for (k, &ax) in self.angles.iter().enumerate() {
            let off = self.offsets.get(ax);
            let v = self.signs.get(ax) * (a[k].to_degrees() - off);
            *angle_mut(&mut out, ax) = if off != 0.0 { wrap180(v) } else { v };
        }
        out
    }

    /// The Euler reading of a file (the label's own angles when none is given).
    pub fn euler_input(&self) -> EulerInput {
        self.euler.clone().unwrap_or(EulerInput {
            sequence: self.sequence,
            angles: self.angles,
            signs: self.signs,
            offsets: self.offsets,
            transpose: self.transpose,
            unit: None,
        })
    }

    /// A file's Euler triple `e` (degrees) read: the angles scored and the repository's
    /// matrix of it. When `[euler]` composes by the matrix's own sequence and axes, the
    /// angles map one by one (a triple beyond |yaw| 90° is kept as written, and a
    /// decomposition that is no exact inverse, SynergyNet's, is not applied); otherwise
    /// the composed matrix is read by [`Convention::angles`].
    pub fn read_euler(&self, e: &EulerAngles) -> (EulerAngles, Matrix3<f64>) {
        let input = self.euler_input();
        let m = input.matrix(e);
        if input.sequence == self.sequence
            && input.angles == self.angles
            && input.transpose == self.transpose
        {
            let mut out = EulerAngles::default();
            for ax in Axis::ALL {
                let seq = input.signs.get(ax) * e.get(ax) + input.offsets.get(ax);
                let off = self.offsets.get(ax);
                let v = self.signs.get(ax) * (seq - off);
                let changed = off != 0.0 || input.offsets.get(ax) != 0.0;
                *angle_mut(&mut out, ax) = if changed { wrap180(v) } else { v };
            }
            (out, m)
        } else {
            (self.angles(&m), m)
        }
    }

    /// The same convention with the scored sign of `axes` flipped (`--negate`): for a
    /// rotation input the label's sign in the matrix, for Euler input the file's sign.
    pub fn negated(&self, axes: &[Axis], euler: bool) -> Convention {
        let mut c = self.clone();
        if axes.is_empty() {
            return c;
        }
        if euler {
            let mut e = c.euler_input();
            for &a in axes {
                e.signs.flip(a);
            }
            c.euler = Some(e);
        } else {
            for &a in axes {
                c.signs.flip(a);
            }
        }
        c
    }

    /// Whether the label `l` lies within `margin` degrees of this convention's gimbal
    /// lock (its middle angle at ±90° for a Tait-Bryan sequence, 0° or 180° for a proper
    /// Euler one), where readings differ by their branch rules rather than by convention.
    pub fn near_lock(&self, l: &EulerAngles, margin: f64) -> bool {
        let ax = self.angles[1];
        let a = (self.signs.get(ax) * l.get(ax) + self.offsets.get(ax)).to_radians();
        let edge = margin.to_radians().sin();
        if self.sequence.is_proper() {
            a.sin().abs() < edge
        } else {
            a.cos().abs() < edge
        }
    }

    /// The other Euler triple of the same rotation: in the sequence's own angles
    /// (a, b, c) → (a + 180°, 180° − b, c + 180°) for Tait-Bryan sequences, (a + 180°, −b,
    /// c + 180°) for proper Euler ones; each wrapped into [−180, 180).
    pub fn other_triple(&self, e: &EulerAngles) -> EulerAngles {
        let proper = self.sequence.is_proper();
        let mut out = EulerAngles::default();
        for (k, &ax) in self.angles.iter().enumerate() {
            let (s, o) = (self.signs.get(ax), self.offsets.get(ax));
            let a = s * e.get(ax) + o;
            let twin = match (k, proper) {
                (1, false) => 180.0 - a,
                (1, true) => -a,
                _ => a + 180.0,
            };
            *angle_mut(&mut out, ax) = wrap180(s * (twin - o));
        }
        out
    }

    /// Of the two triples of `pred`'s rotation, the one nearer `label` (least sum of
    /// circular per-axis distances), each angle moved by whole turns to lie nearest it.
    pub fn nearest_triple(&self, pred: &EulerAngles, label: &EulerAngles) -> EulerAngles {
        let near = |e: &EulerAngles| {
            let d = [
                wrap180(e.pitch - label.pitch),
                wrap180(e.yaw - label.yaw),
                wrap180(e.roll - label.roll),
            ];
            (
                d.iter().map(|x| x.abs()).sum::<f64>(),
                EulerAngles::new(label.pitch + d[0], label.yaw + d[1], label.roll + d[2]),
            )
        };
        let (a, ea) = near(pred);
        let (b, eb) = near(&self.other_triple(pred));
        if b < a {
            eb
        } else {
            ea
        }
    }

    /// The convention as a TOML text a user can save and pass with `--convention`.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

fn angle_mut(e: &mut EulerAngles, axis: Axis) -> &mut f64 {
    match axis {
        Axis::Pitch => &mut e.pitch,
        Axis::Yaw => &mut e.yaw,
        Axis::Roll => &mut e.roll,
    }
}

/// SynergyNet's `matrix2angle` (see [`Formula::Synergynet`]).
fn synergynet(m: &Matrix3<f64>) -> EulerAngles {
    let r20 = m[(2, 0)];
    let half_pi = std::f64::consts::FRAC_PI_2;
    let (p, y, r) = if r20 != 1.0 && r20 != -1.0 {
        let x = r20.clamp(-1.0, 1.0).asin();
        let c = x.cos();
        let y = (m[(1, 2)] / c).atan2(m[(2, 2)] / c);
        let z = (m[(0, 1)] / c).atan2(m[(0, 0)] / c);
        (y, x, z)
    } else if r20 == -1.0 {
        (m[(0, 1)].atan2(m[(0, 2)]), half_pi, 0.0)
    } else {
        ((-m[(0, 1)]).atan2(-m[(0, 2)]), -half_pi, 0.0)
    };
    EulerAngles::from_radians(p, y, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_says_a_convention_in_toml_or_json() {
        let t = r#"
            name = "mine"
            sequence = "XYZ"
            angles = ["pitch", "yaw", "roll"]
            signs = { yaw = -1 }
            offsets = { pitch = 180 }
            transpose = true
            gimbal = { sin = 0.998 }
        "#;
        let c = Convention::parse(t).unwrap();
        assert_eq!(c.sequence.to_string(), "XYZ");
        assert_eq!(c.signs.yaw, -1.0);
        assert_eq!(c.signs.pitch, 1.0);
        assert_eq!(c.offsets.pitch, 180.0);
        assert_eq!(c.gimbal, Gimbal::Sin(0.998));
        let j = serde_json::to_string(&c).unwrap();
        assert_eq!(Convention::parse(&j).unwrap(), c);
        assert_eq!(Convention::parse(&c.to_toml()).unwrap(), c);
        // Mistakes are named.
        let twice = t.replace("\"roll\"]", "\"yaw\"]");
        assert_eq!(
            Convention::parse(&twice).unwrap_err(),
            ConventionProblem::AxisTwice("yaw")
        );
        let sign = t.replace("yaw = -1", "yaw = 2");
        assert!(matches!(
            Convention::parse(&sign).unwrap_err(),
            ConventionProblem::Sign { axis: "yaw", .. }
        ));
        let unknown = format!("{t}\nframe = \"x\"\n");
        assert!(matches!(
            Convention::parse(&unknown).unwrap_err(),
            ConventionProblem::Syntax(_)
        ));
    }

    #[test]
    fn a_convention_reads_back_the_labels_it_composes() {
        for p in PRESETS {
            let c = preset(p).unwrap();
            for l in [
                EulerAngles::new(10.0, -30.0, 5.0),
                EulerAngles::new(-40.0, 70.0, -25.0),
            ] {
                let back = c.angles(&c.matrix(&l));
                // SynergyNet's matrix2angle is no exact inverse: right to second order.
                let tol = if c.formula == Formula::Synergynet {
                    5.0
                } else {
                    1e-9
                };
                for (a, b) in back.to_array().iter().zip(l.to_array()) {
                    assert!((a - b).abs() < tol, "{p}: {back:?} vs {l:?}");
                }
            }
        }
    }
}
