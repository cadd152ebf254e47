//! The conventions of the repositories measured, as values of [`Convention`].
//!
//! Each is written down from the repository's own description of its code (the
//! repository, file and function are in docs/conventions.md); none is a copy of it.
//! `fixtures/eval/conventions/make_conventions.py` computes every preset's reference
//! values from those descriptions with NumPy and SciPy.

use super::{Convention, EulerInput, Formula, Gimbal, PerAxis, Sequence, Signs};
use crate::release::schema::AngleUnit;
use crate::vocab::pose::Axis;
use crate::vocab::Frame;

const PYR: [Axis; 3] = [Axis::Pitch, Axis::Yaw, Axis::Roll];

fn base(name: &str) -> Convention {
    Convention {
        name: name.to_string(),
        sequence: Sequence::RELEASE,
        angles: PYR,
        signs: Signs::default(),
        offsets: PerAxis::ZERO,
        transpose: false,
        camera_matrix: false,
        gimbal: Gimbal::default(),
        full_range: false,
        formula: Formula::Sequence,
        layout: None,
        quaternion_order: None,
        euler: None,
    }
}

fn signs(pitch: f64, yaw: f64, roll: f64) -> Signs {
    Signs { pitch, yaw, roll }
}

fn intrinsic_xyz() -> Sequence {
    "XYZ".parse().expect("a SciPy sequence")
}

/// The release's own convention: `R = Rz(roll)·Ry(yaw)·Rx(pitch)` (SciPy's extrinsic
/// `"xyz"`), decomposed as nalgebra's `euler_angles` does.
pub(crate) fn release() -> Convention {
    base("release")
}

/// The preset of a frame name.
pub fn preset_of(frame: Frame) -> Convention {
    match frame {
        Frame::Release => release(),
        Frame::SixDRepNet => Convention {
            gimbal: Gimbal::Cos(1e-6),
            ..base("6drepnet")
        },
        Frame::SixDRepNetFull => Convention {
            gimbal: Gimbal::Cos(1e-6),
            full_range: true,
            ..base("6drepnet-full")
        },
        Frame::Img2pose => Convention {
            transpose: true,
            signs: signs(1.0, -1.0, -1.0),
            gimbal: Gimbal::Angle(1e-7),
            ..base("img2pose")
        },
        Frame::Trinet => Convention {
            sequence: intrinsic_xyz(),
            signs: signs(1.0, -1.0, 1.0),
            gimbal: Gimbal::Never,
            ..base("trinet")
        },
        Frame::Synergynet => Convention {
            transpose: true,
            camera_matrix: true,
            formula: Formula::Synergynet,
            ..base("synergynet")
        },
        Frame::ThreeDdfa | Frame::ThreeDdfaV2 => Convention {
            signs: signs(-1.0, -1.0, -1.0),
            camera_matrix: true,
            gimbal: if frame == Frame::ThreeDdfa {
                Gimbal::Sin(1.0)
            } else {
                Gimbal::Sin(0.998)
            },
            euler: Some(EulerInput {
                sequence: Sequence::RELEASE,
                angles: PYR,
                signs: signs(1.0, -1.0, 1.0),
                offsets: PerAxis::ZERO,
                transpose: false,
                unit: Some(AngleUnit::Rad),
            }),
            ..base(frame.name())
        },
        Frame::Opal23 => Convention {
            sequence: intrinsic_xyz(),
            gimbal: Gimbal::Angle(1e-7),
            ..base("opal23")
        },
        Frame::Openface => Convention {
            euler: Some(EulerInput {
                sequence: intrinsic_xyz(),
                angles: PYR,
                signs: Signs::default(),
                offsets: PerAxis::ZERO,
                transpose: false,
                unit: Some(AngleUnit::Rad),
            }),
            ..base("openface")
        },
        Frame::Vggheads => Convention {
            transpose: true,
            offsets: PerAxis {
                pitch: 180.0,
                ..PerAxis::ZERO
            },
            ..base("vggheads")
        },
        Frame::Dad3dheads => Convention {
            signs: signs(-1.0, 1.0, 1.0),
            offsets: PerAxis {
                pitch: 180.0,
                ..PerAxis::ZERO
            },
            ..base("dad3dheads")
        },
    }
}

/// Every preset's name, the default first.
pub const PRESETS: [&str; 12] = [
    "release",
    "6drepnet",
    "6drepnet-full",
    "img2pose",
    "trinet",
    "synergynet",
    "3ddfa",
    "3ddfa-v2",
    "opal23",
    "openface",
    "vggheads",
    "dad3dheads",
];

/// The preset named `name` (a frame name or one of its aliases).
pub fn preset(name: &str) -> Option<Convention> {
    name.parse::<Frame>().ok().map(preset_of)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_frame_has_its_preset_under_its_own_name() {
        assert_eq!(Frame::ALL.len(), PRESETS.len());
        for (f, n) in Frame::ALL.iter().zip(PRESETS) {
            assert_eq!(f.name(), n);
            assert_eq!(preset_of(*f).name, n);
            assert_eq!(preset(n).unwrap(), preset_of(*f));
            assert_eq!(preset_of(*f).clone().checked().unwrap(), preset_of(*f));
        }
    }
}
