//! The conventions `--convention auto` tries: how raw RQDecomp3x3 angles may have
//! become the stored labels (fix, signs, swap). Here, beside [`Fix`], because both
//! `rederive` and `verify`'s plausibility checks use it (re-exported as
//! [`crate::commands::rederive::Convention`]).

use super::{apply_fix, Fix};
use crate::vocab::pose::EulerAngles;

/// How a release may have turned the pipeline's raw angles into stored labels:
/// `fix` on the raw RQDecomp3x3 angles, then a sign per axis, then optionally pitch and
/// yaw swapped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Convention {
    /// Sign applied to (pitch, yaw, roll), each +1 or −1.
    pub signs: [i8; 3],
    /// Normalisation/mirror fix applied to the raw angles first.
    pub fix: Fix,
    /// Whether stored pitch is derived yaw and stored yaw is derived pitch.
    pub swap_pitch_yaw: bool,
}

impl Convention {
    /// The paper's convention: mirror fix, no sign change, no swap.
    pub fn paper() -> Self {
        Self::with_fix(Fix::Mirror)
    }

    /// No sign change, no swap, and `fix` (the paper's when `fix` is mirror).
    pub fn with_fix(fix: Fix) -> Self {
        Self {
            signs: [1, 1, 1],
            fix,
            swap_pitch_yaw: false,
        }
    }

    /// All 32 conventions `--convention auto` tries (signs × fix × swap), the paper's first.
    pub fn candidates() -> Vec<Self> {
        let mut out = vec![Self::paper()];
        for swap_pitch_yaw in [false, true] {
            for fix in [Fix::Mirror, Fix::None] {
                for bits in 0..8u8 {
                    let s = |b: u8| if bits & b != 0 { -1 } else { 1 };
                    let c = Self {
                        signs: [s(1), s(2), s(4)],
                        fix,
                        swap_pitch_yaw,
                    };
                    if c != Self::paper() {
                        out.push(c);
                    }
                }
            }
        }
        out
    }

    /// The stored-label form of raw RQDecomp3x3 angles under this convention.
    pub fn apply(&self, raw: EulerAngles) -> EulerAngles {
        let f = apply_fix(raw, self.fix);
        let sg = |v: f64, s: i8| {
            if s < 0 {
                crate::vocab::pose::wrap180(-v)
            } else {
                v
            }
        };
        let (p, y, r) = (
            sg(f.pitch, self.signs[0]),
            sg(f.yaw, self.signs[1]),
            sg(f.roll, self.signs[2]),
        );
        if self.swap_pitch_yaw {
            EulerAngles::new(y, p, r)
        } else {
            EulerAngles::new(p, y, r)
        }
    }
}

impl std::fmt::Display for Convention {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if *self == Self::paper() {
            return f.write_str("paper");
        }
        let s = |v: i8| if v < 0 { '-' } else { '+' };
        write!(
            f,
            "pitch{} yaw{} roll{} fix={}{}",
            s(self.signs[0]),
            s(self.signs[1]),
            s(self.signs[2]),
            match self.fix {
                Fix::Mirror => "mirror",
                Fix::None => "none",
            },
            if self.swap_pitch_yaw {
                " swap=pitch-yaw"
            } else {
                ""
            }
        )
    }
}
