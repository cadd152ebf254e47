//! The documented names of each role (compared after [`normalise_key`]), and the
//! axis a scalar key's name gives.

use crate::vocab::pose::Axis;

/// Aliases for the 68-landmark array (compared after [`normalise_key`]).
pub(crate) const LANDMARK_ALIASES: &[&str] = &[
    "landmarks",
    "landmarks68",
    "landmark68",
    "landmark",
    "lmk68",
    "lmk",
    "lmks",
    "lm68",
    "lm",
    "pts",
    "pts68",
    "points",
    "kpts",
    "kpts68",
    "keypoints",
    "shape",
    "face_landmarks",
    "facelandmarks",
    "landmarks2d",
    "lms",
];
/// Aliases for the dense mesh.
pub(crate) const MESH_ALIASES: &[&str] = &[
    "mesh",
    "mesh478",
    "mesh468",
    "facemesh",
    "face_mesh",
    "landmarks478",
    "landmarks468",
    "mediapipe",
    "mp_landmarks",
    "vertices",
    "landmarks3d",
];
/// Aliases for the face box.
pub(crate) const BBOX_ALIASES: &[&str] = &[
    "bbox",
    "box",
    "face_bbox",
    "facebbox",
    "face_box",
    "facebox",
    "rect",
    "face_rect",
    "bboxes",
    "boundingbox",
    "bounding_box",
    "det",
    "detection",
];
/// Aliases for one 3-vector of angles.
pub(crate) const ANGLE_VECTOR_ALIASES: &[&str] = &[
    "euler",
    "euler_angles",
    "eulerangles",
    "angles",
    "pose",
    "head_pose",
    "headpose",
    "pyr",
    "ypr",
    "rpy",
    "label",
    "labels",
    "euler_deg",
    "angles_deg",
];

/// Lower-cases a key and drops everything but letters and digits, so that
/// `Face_BBox`, `face-bbox` and `facebbox` compare equal.
pub(crate) fn normalise_key(key: &str) -> String {
    key.chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(char::to_lowercase)
        .collect()
}

pub(crate) fn is_alias(key: &str, aliases: &[&str]) -> bool {
    let k = normalise_key(key);
    aliases.iter().any(|a| normalise_key(a) == k)
}

/// The axis a scalar key names, if any: `pitch`, `Yaw_deg`, `final_roll`…
pub(crate) fn axis_of_key(key: &str) -> Option<Axis> {
    let k = normalise_key(key);
    Axis::ALL.into_iter().find(|a| {
        let n = a.name();
        k == n
            || (k.contains(n)
                && !k.contains("raw")
                && !k.contains("pnp")
                && !k.contains("auto")
                && !k.contains("init"))
    })
}

pub(crate) fn exact_axis(key: &str) -> Option<Axis> {
    let k = normalise_key(key);
    Axis::ALL.into_iter().find(|a| k == a.name())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_normalisation() {
        assert_eq!(normalise_key("Face_BBox"), "facebbox");
        assert!(is_alias("LMK-68", LANDMARK_ALIASES));
        assert_eq!(axis_of_key("Yaw_deg"), Some(Axis::Yaw));
        assert_eq!(axis_of_key("pitch_pnp"), None);
    }
}
