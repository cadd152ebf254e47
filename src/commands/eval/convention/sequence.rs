//! Euler sequences in SciPy's notation, composed into matrices and decomposed back.
//!
//! `"xyz"` (lower case) is extrinsic: turns about the fixed x, then y, then z axis, so
//! the angles (a, b, c) give `R = Rz(c)·Ry(b)·Rx(a)`. `"XYZ"` (upper case) is intrinsic:
//! turns about the moving axes, `R = Rx(a)·Ry(b)·Rz(c)`. All 12 sequences are accepted:
//! the six Tait-Bryan ones (three different axes) and the six proper Euler ones (first
//! axis = last). `as_euler(seq)` of SciPy returns the angles in the order written, and
//! so does [`Sequence::decompose`]; docs/conventions.md gives the formulas.

use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// One of the 12 Euler sequences, intrinsic or extrinsic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Sequence {
    /// The axes in the order written (0 = x, 1 = y, 2 = z).
    axes: [usize; 3],
    /// Upper case: turns about the moving axes.
    intrinsic: bool,
}

/// A sequence name that is not one of SciPy's 12 (in either case).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown Euler sequence {0:?}: three of x, y, z with no axis twice in a row, all lower \
     case (extrinsic, e.g. \"xyz\") or all upper case (intrinsic, e.g. \"ZYX\"), as SciPy writes them"
)]
pub struct UnknownSequence(pub String);

impl std::str::FromStr for Sequence {
    type Err = UnknownSequence;
    fn from_str(s: &str) -> Result<Self, UnknownSequence> {
        let bad = || UnknownSequence(s.to_string());
        let chars: Vec<char> = s.trim().chars().collect();
        if chars.len() != 3 {
            return Err(bad());
        }
        let intrinsic = chars.iter().all(|c| c.is_ascii_uppercase());
        if !intrinsic && !chars.iter().all(|c| c.is_ascii_lowercase()) {
            return Err(bad());
        }
        let mut axes = [0usize; 3];
        for (a, c) in axes.iter_mut().zip(&chars) {
            *a = match c.to_ascii_lowercase() {
                'x' => 0,
                'y' => 1,
                'z' => 2,
                _ => return Err(bad()),
            };
        }
        if axes[0] == axes[1] || axes[1] == axes[2] {
            return Err(bad());
        }
        Ok(Sequence { axes, intrinsic })
    }
}

impl TryFrom<String> for Sequence {
    type Error = UnknownSequence;
    fn try_from(s: String) -> Result<Self, UnknownSequence> {
        s.parse()
    }
}

impl std::fmt::Display for Sequence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for &a in &self.axes {
            let c = ['x', 'y', 'z'][a];
            write!(
                f,
                "{}",
                if self.intrinsic {
                    c.to_ascii_uppercase()
                } else {
                    c
                }
            )?;
        }
        Ok(())
    }
}

impl From<Sequence> for String {
    fn from(s: Sequence) -> String {
        s.to_string()
    }
}

/// When a decomposition takes its gimbal-lock branch: the middle angle is then set to
/// exactly ±90° (Tait-Bryan) or 0°/180° (proper Euler), the third angle written to 0,
/// and the first read from what is left (SciPy's rule, and the rule of every repository
/// measured).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Gimbal {
    /// When |sin β| (Tait-Bryan; |cos β| for proper Euler) is at least this
    /// (3DDFA_V2: 0.998; nalgebra's `euler_angles`: 1 − 2⁻⁵²; 3DDFA: 1, exact).
    Sin(f64),
    /// When |cos β| (Tait-Bryan; |sin β| for proper Euler), computed as the hypotenuse
    /// of the two entries beside it, is below this (6DRepNet: `sy < 1e-6`).
    Cos(f64),
    /// When β is within this many radians of the lock (SciPy: 1e-7).
    Angle(f64),
    /// Never (TriNet's `W300_R2EulerAngles` has no branch).
    Never,
}

impl Default for Gimbal {
    fn default() -> Self {
        Gimbal::Sin(1.0 - f64::EPSILON)
    }
}

/// The matrix of a turn about axis `axis` by `rad` radians.
pub(crate) fn turn(axis: usize, rad: f64) -> Matrix3<f64> {
    let (s, c) = rad.sin_cos();
    turn_sc(axis, s, c)
}

/// A turn about `axis` given its sine and cosine (exact entries for exact values).
fn turn_sc(axis: usize, s: f64, c: f64) -> Matrix3<f64> {
    match axis {
        0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// The angle of a turn about `axis` whose matrix is (close to) `n`.
fn angle_of_turn(axis: usize, n: &Matrix3<f64>) -> f64 {
    let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
    n[(a2, a1)].atan2(n[(a1, a1)])
}

impl Sequence {
    /// The release's: extrinsic x, y, z, `R = Rz(roll)·Ry(yaw)·Rx(pitch)`.
    pub const RELEASE: Sequence = Sequence {
        axes: [0, 1, 2],
        intrinsic: false,
    };

    /// First axis = last (a proper Euler sequence such as `"zxz"`).
    pub fn is_proper(self) -> bool {
        self.axes[0] == self.axes[2]
    }

    /// The sequence as turns about moving axes, and whether the angles are reversed
    /// (an extrinsic `abc` is the intrinsic `CBA` of the reversed angles).
    fn as_intrinsic(self) -> ([usize; 3], bool) {
        if self.intrinsic {
            (self.axes, false)
        } else {
            ([self.axes[2], self.axes[1], self.axes[0]], true)
        }
    }

    /// The matrix of the angles (radians, in the order written).
    pub fn compose(self, angles: [f64; 3]) -> Matrix3<f64> {
        let (ax, rev) = self.as_intrinsic();
        let a = if rev {
            [angles[2], angles[1], angles[0]]
        } else {
            angles
        };
        turn(ax[0], a[0]) * turn(ax[1], a[1]) * turn(ax[2], a[2])
    }

    /// The angles (radians, in the order written) of `m`, with the branch rules given.
    /// `full_range` (Tait-Bryan only; 6DRepNet's `full_range=True` in the forks that have
    /// it) gives the middle angle's cosine the sign of the first angle's cosine entry
    /// (6DRepNet: `sy` negated when R₁₁ < 0), so the middle angle spans ±180°; the first
    /// and third are read over that signed cosine, which makes the three the rotation's
    /// other triple whole.
    pub fn decompose(self, m: &Matrix3<f64>, gimbal: Gimbal, full_range: bool) -> [f64; 3] {
        let (ax, rev) = self.as_intrinsic();
        let (i, j, k) = (ax[0], ax[1], ax[2]);
        let half_pi = std::f64::consts::FRAC_PI_2;
        // (α, β, γ) of R = Ri(α)·Rj(β)·Rk(γ).
        let (alpha, beta, gamma);
        if i != k {
            // Tait-Bryan: s = +1 for a cyclic (i, j, k).
            let s = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
            let sb = s * m[(i, k)];
            let flip = full_range && m[(k, k)] < 0.0;
            let mut cb = m[(j, k)].hypot(m[(k, k)]);
            if flip {
                cb = -cb;
            }
            // Over a negative cosine the first and third angles turn by 180° too: the
            // other triple of the same rotation, whole.
            let f = if flip { -1.0 } else { 1.0 };
            let b = sb.atan2(cb);
            let locked = match gimbal {
                Gimbal::Sin(t) => sb.abs() >= t,
                Gimbal::Cos(t) => cb.abs() < t,
                Gimbal::Angle(t) => (b.abs() - half_pi).abs() <= t,
                Gimbal::Never => false,
            };
            if locked {
                let sign = if sb >= 0.0 { 1.0 } else { -1.0 };
                let (a, g) = if rev {
                    // The third angle written is the first intrinsic one: α = 0, and
                    // R = Rj(±90°)·Rk(γ), whose row k is σ·(row i of Rk(γ)) with
                    // σ = −s·sin β (3DDFA_V2's and nalgebra's entries for "xyz": R₁₂, R₁₃).
                    let sigma = -s * sign;
                    let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
                    let g = if i == k1 {
                        (-sigma * m[(k, k2)]).atan2(sigma * m[(k, k1)])
                    } else {
                        (sigma * m[(k, k1)]).atan2(sigma * m[(k, k2)])
                    };
                    (0.0, g)
                } else {
                    // γ = 0: R = Ri(α)·Rj(±90°), whose column j is Ri(α)'s.
                    let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
                    let a = if j == i1 {
                        m[(i2, j)].atan2(m[(i1, j)])
                    } else {
                        (-m[(i1, j)]).atan2(m[(i2, j)])
                    };
                    (a, 0.0)
                };
                (alpha, beta, gamma) = (a, sign * half_pi, g);
            } else {
                alpha = (-s * f * m[(j, k)]).atan2(f * m[(k, k)]);
                beta = b;
                gamma = (-s * f * m[(i, j)]).atan2(f * m[(i, i)]);
            }
        } else {
            // Proper Euler: R = Ri(α)·Rj(β)·Ri(γ); l is the third axis.
            let l = 3 - i - j;
            let s = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
            let cb = m[(i, i)];
            let sb = m[(i, j)].hypot(m[(i, l)]);
            let b = sb.atan2(cb);
            let locked = match gimbal {
                Gimbal::Sin(t) => cb.abs() >= t,
                Gimbal::Cos(t) => sb < t,
                Gimbal::Angle(t) => b <= t || (b - std::f64::consts::PI).abs() <= t,
                Gimbal::Never => false,
            };
            if locked {
                let (sv, cv) = if cb >= 0.0 { (0.0, 1.0) } else { (0.0, -1.0) };
                let bj = turn_sc(j, sv, cv);
                let (a, g) = if rev {
                    (0.0, angle_of_turn(k, &(bj.transpose() * m)))
                } else {
                    (angle_of_turn(i, &(m * bj.transpose())), 0.0)
                };
                (alpha, beta, gamma) = (a, if cb >= 0.0 { 0.0 } else { std::f64::consts::PI }, g);
            } else {
                alpha = m[(j, i)].atan2(-s * m[(l, i)]);
                beta = b;
                gamma = m[(i, j)].atan2(s * m[(i, l)]);
            }
        }
        if rev {
            [gamma, beta, alpha]
        } else {
            [alpha, beta, gamma]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [&str; 12] = [
        "xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
    ];

    #[test]
    fn names_round_trip_and_bad_ones_are_refused() {
        for n in ALL {
            for name in [n.to_string(), n.to_ascii_uppercase()] {
                let s: Sequence = name.parse().unwrap();
                assert_eq!(s.to_string(), name);
            }
        }
        for bad in ["xxy", "xYz", "xy", "xyzx", "abc", "yyx"] {
            assert!(bad.parse::<Sequence>().is_err(), "{bad}");
        }
    }

    #[test]
    fn every_sequence_decomposes_what_it_composes() {
        let angles = [0.3, -0.7, 1.1];
        for n in ALL {
            for name in [n.to_string(), n.to_ascii_uppercase()] {
                let s: Sequence = name.parse().unwrap();
                let proper = s.axes[0] == s.axes[2];
                // A proper Euler middle angle lies in [0, π].
                let a = if proper { [0.3, 0.7, 1.1] } else { angles };
                let m = s.compose(a);
                let back = s.decompose(&m, Gimbal::default(), false);
                for (x, y) in back.iter().zip(a) {
                    assert!((x - y).abs() < 1e-12, "{name}: {back:?} vs {a:?}");
                }
            }
        }
    }

    #[test]
    fn the_release_sequence_is_rz_ry_rx() {
        let m = Sequence::RELEASE.compose([0.1, 0.2, 0.3]);
        let want = turn(2, 0.3) * turn(1, 0.2) * turn(0, 0.1);
        assert!((m - want).abs().max() < 1e-15);
    }

    #[test]
    fn at_gimbal_lock_the_third_angle_written_is_zero() {
        let x: Sequence = "xyz".parse().unwrap();
        let m = x.compose([0.4, std::f64::consts::FRAC_PI_2, 0.0]);
        let a = x.decompose(&m, Gimbal::default(), false);
        assert_eq!(a[2], 0.0);
        assert!((a[0] - 0.4).abs() < 1e-12 && (a[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let big: Sequence = "XYZ".parse().unwrap();
        let m = big.compose([0.0, -std::f64::consts::FRAC_PI_2, 0.25]);
        let a = big.decompose(&m, Gimbal::Angle(1e-7), false);
        assert_eq!(a[2], 0.0);
        assert!((a[0] + 0.25).abs() < 1e-12, "{a:?}");
    }
}
