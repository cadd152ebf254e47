//! A 3D 68-point face in the paper's canonical model frame, a 478-point mesh
//! around it, and their projection at a sampled pose.
//!
//! Units and axes are those of the paper's 6-point model: the nose tip is the
//! origin, `y` points up, the face looks along `+z`. The six anchor points of the
//! paper (iBUG 0-based 30, 8, 36, 45, 48, 54) sit exactly at the canonical
//! coordinates, so the 6-point PnP recovers the pose exactly without noise.

use nalgebra::{Matrix3, Vector3};

use crate::vocab::camera::Camera;
use crate::vocab::pose::{rx, EulerAngles};

/// The paper's canonical 6-point model and the indices of its points among the
/// 68 landmarks and in the mesh: the PnP port's own constants, so the generator
/// and the pipeline cannot disagree.
pub use crate::pnp::{
    CANONICAL_MODEL as CANONICAL_6, LANDMARK_POINTS_68 as IBUG_6, MESH_POINTS as MEDIAPIPE_6,
};

/// Number of points in the dense mesh (MediaPipe with irises).
pub const MESH_POINTS: usize = 478;

/// The 68-point model (iBUG order), in canonical model units.
pub(crate) fn model_68() -> [[f64; 3]; 68] {
    let mut m = [[0.0; 3]; 68];
    // Jaw 0..16: from the right of the image-left side, round the chin (8), up the other side.
    for (i, p) in m.iter_mut().enumerate().take(17) {
        let t = std::f64::consts::PI * i as f64 / 16.0;
        let (s, c) = t.sin_cos();
        *p = [
            -330.0 * c,
            160.0 - 490.0 * s.powf(1.3),
            -65.0 - 355.0 * c * c,
        ];
    }
    m[8] = [0.0, -330.0, -65.0];
    // Brows 17..21 (image-left) and 22..26 mirrored.
    let brow = [
        [-270.0, 225.0, -150.0],
        [-220.0, 255.0, -115.0],
        [-160.0, 265.0, -95.0],
        [-105.0, 258.0, -85.0],
        [-55.0, 240.0, -85.0],
    ];
    for (k, b) in brow.iter().enumerate() {
        m[17 + k] = *b;
        m[26 - k] = [-b[0], b[1], b[2]];
    }
    // Nose bridge 27..30 and nostrils 31..35.
    m[27] = [0.0, 170.0, -95.0];
    m[28] = [0.0, 113.0, -63.0];
    m[29] = [0.0, 57.0, -30.0];
    m[30] = [0.0, 0.0, 0.0];
    let nostrils = [
        [-70.0, -45.0, -75.0],
        [-35.0, -52.0, -55.0],
        [0.0, -55.0, -45.0],
        [35.0, -52.0, -55.0],
        [70.0, -45.0, -75.0],
    ];
    m[31..36].copy_from_slice(&nostrils);
    // Eyes: 36..41 (outer corner first, clockwise) and 42..47 (inner corner first).
    let eye = [
        [-225.0, 170.0, -135.0],
        [-190.0, 195.0, -125.0],
        [-140.0, 195.0, -120.0],
        [-95.0, 170.0, -125.0],
        [-140.0, 150.0, -120.0],
        [-190.0, 150.0, -125.0],
    ];
    m[36..42].copy_from_slice(&eye);
    // Right eye mirrored: 42 inner, 43, 44 top, 45 outer, 46, 47 bottom.
    let mirror = |p: [f64; 3]| [-p[0], p[1], p[2]];
    m[42] = mirror(eye[3]);
    m[43] = mirror(eye[2]);
    m[44] = mirror(eye[1]);
    m[45] = mirror(eye[0]);
    m[46] = mirror(eye[5]);
    m[47] = mirror(eye[4]);
    // Outer lips 48..59.
    let lips = [
        [-150.0, -150.0, -125.0],
        [-100.0, -125.0, -95.0],
        [-45.0, -115.0, -80.0],
        [0.0, -120.0, -75.0],
        [45.0, -115.0, -80.0],
        [100.0, -125.0, -95.0],
        [150.0, -150.0, -125.0],
        [100.0, -180.0, -100.0],
        [45.0, -195.0, -85.0],
        [0.0, -200.0, -80.0],
        [-45.0, -195.0, -85.0],
        [-100.0, -180.0, -100.0],
    ];
    m[48..60].copy_from_slice(&lips);
    // Inner lips 60..67.
    let inner = [
        [-130.0, -150.0, -115.0],
        [-45.0, -140.0, -85.0],
        [0.0, -142.0, -80.0],
        [45.0, -140.0, -85.0],
        [130.0, -150.0, -115.0],
        [45.0, -160.0, -85.0],
        [0.0, -162.0, -80.0],
        [-45.0, -160.0, -85.0],
    ];
    m[60..68].copy_from_slice(&inner);
    m
}

/// Depth of the face surface at `(x, y)` in model units (a smooth ellipsoid-like
/// shell with a nose ridge), used for the dense mesh.
fn surface_z(x: f64, y: f64) -> f64 {
    let base = -100.0 - 320.0 * (x / 310.0).powi(2) - 60.0 * ((y + 30.0) / 300.0).powi(2);
    let nose =
        94.0 * (-(x * x) / (2.0 * 40.0 * 40.0) - (y - 40.0).powi(2) / (2.0 * 90.0 * 90.0)).exp();
    base + nose
}

/// The dense 478-point mesh in model units. The six MediaPipe anchor indices
/// hold the canonical points exactly; 468..477 are two irises (centre + 4 each);
/// the rest are spread over the face surface on a sunflower spiral.
pub(crate) fn mesh_model() -> Vec<[f64; 3]> {
    let mut mesh = vec![[0.0; 3]; MESH_POINTS];
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let n = 468usize;
    for (i, p) in mesh.iter_mut().enumerate().take(n) {
        let r = ((i as f64 + 0.5) / n as f64).sqrt();
        let a = i as f64 * golden;
        let x = 300.0 * r * a.cos();
        let y = -35.0 + 295.0 * r * a.sin();
        *p = [x, y, surface_z(x, y)];
    }
    for (k, c) in [[-160.0, 172.0, -122.0], [160.0, 172.0, -122.0]]
        .iter()
        .enumerate()
    {
        let base = 468 + 5 * k;
        mesh[base] = *c;
        for (j, (dx, dy)) in [(22.0, 0.0), (0.0, 22.0), (-22.0, 0.0), (0.0, -22.0)]
            .iter()
            .enumerate()
        {
            mesh[base + 1 + j] = [c[0] + dx, c[1] + dy, c[2] + 2.0];
        }
    }
    for (idx, p) in MEDIAPIPE_6.iter().zip(CANONICAL_6.iter()) {
        mesh[*idx] = *p;
    }
    mesh
}

/// The camera rotation for a pose given in the paper's stored convention: the
/// unique rotation (for |yaw| < 90°, |roll| < 90°) whose `RQDecomp3x3` angles,
/// after the paper's normalisation and mirror fix, are exactly `pose`.
///
/// It is `Rz(roll) · Ry(yaw) · Rx(180° − pitch)`: the model rotated by the pose
/// and flipped 180° about x (the model's y points up, the camera's down).
pub(crate) fn camera_rotation(pose: &EulerAngles) -> Matrix3<f64> {
    crate::vocab::pose::rz(pose.roll) * crate::vocab::pose::ry(pose.yaw) * rx(180.0 - pose.pitch)
}

/// A face placed in front of the camera.
#[derive(Debug, Clone)]
pub(crate) struct Projection {
    /// The 68 landmarks in pixels.
    pub landmarks: Vec<[f64; 2]>,
    /// Relative depth of each landmark in pixels (camera z minus the translation's z, times fx / tz).
    pub landmark_depth: Vec<f64>,
    /// The mesh in MediaPipe's pixel form: x, y in pixels, z relative depth scaled like x.
    pub mesh: Vec<[f64; 3]>,
}

/// Projects the 68-point model and the mesh with rotation `r` and translation `t`.
pub(crate) fn project(
    cam: &Camera,
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    model: &[[f64; 3]],
    mesh: &[[f64; 3]],
) -> Projection {
    let scale = cam.fx / t.z;
    let mut landmarks = Vec::with_capacity(model.len());
    let mut landmark_depth = Vec::with_capacity(model.len());
    for p in model {
        let v = Vector3::new(p[0], p[1], p[2]);
        let q = cam.project(r, t, &v);
        landmarks.push([q.x, q.y]);
        landmark_depth.push(((r * v).z) * scale);
    }
    let mut out_mesh = Vec::with_capacity(mesh.len());
    for p in mesh {
        let v = Vector3::new(p[0], p[1], p[2]);
        let q = cam.project(r, t, &v);
        out_mesh.push([q.x, q.y, (r * v).z * scale]);
    }
    Projection {
        landmarks,
        landmark_depth,
        mesh: out_mesh,
    }
}

/// The six 2D points the paper's pipeline feeds to `solvePnP`, from 68 landmarks.
pub fn six_points(landmarks: &[[f64; 2]]) -> [[f64; 2]; 6] {
    let mut out = [[0.0; 2]; 6];
    for (o, &i) in out.iter_mut().zip(IBUG_6.iter()) {
        *o = landmarks[i];
    }
    out
}

/// What the paper's Stage 1 gives for one sample's landmarks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PipelineOutput {
    /// The angles, after normalisation and the mirror fix.
    pub angles: EulerAngles,
    /// The solution put the face behind the camera (the DLT trap): the label is
    /// what the pipeline gives, far from the rendered pose.
    pub behind_camera: bool,
}

/// Where the paper's pipeline output becomes the stored label.
///
/// The stored (unperturbed) angles are what Stage 1 gives for the stored
/// landmarks: `solvePnP` on [`six_points`] with [`Camera::for_image`], then
/// `RQDecomp3x3`, normalisation and the mirror fix. Until `crate::pnp` is merged
/// this returns the sampled pose, which is what that pipeline gives for
/// noise-free landmarks. Once it is, the body becomes:
///
/// ```text
/// match crate::pnp::derive_pose(points, width, height, &crate::pnp::DeriveOptions::default()) {
///     Ok(d) => PipelineOutput { angles: d.angles, behind_camera: d.status == crate::pnp::DeriveStatus::BehindCamera },
///     Err(_) => PipelineOutput { angles: *sampled, behind_camera: false },
/// }
/// ```
/// and [`ANGLES_SOURCE`] says so.
pub fn pipeline_angles(
    points: &[[f64; 2]; 6],
    width: u32,
    height: u32,
    sampled: &EulerAngles,
) -> PipelineOutput {
    match crate::pnp::derive_pose(points, width, height, &crate::pnp::DeriveOptions::default()) {
        Ok(d) => PipelineOutput {
            angles: d.angles,
            behind_camera: d.status == crate::pnp::DeriveStatus::BehindCamera,
        },
        Err(_) => PipelineOutput {
            angles: *sampled,
            behind_camera: false,
        },
    }
}

/// What [`pipeline_angles`] computes, recorded in the manifest.
pub(crate) const ANGLES_SOURCE: &str =
    "paper Stage 1 (crate::pnp::derive_pose, faithful solver, mirror fix) on the stored landmarks";

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent ZYX decomposition (M = Rz·Ry·Rx) plus the paper's mirror fix.
    fn paper_angles(m: &Matrix3<f64>) -> [f64; 3] {
        let yaw = (-m[(2, 0)]).asin().to_degrees();
        let pitch = m[(2, 1)].atan2(m[(2, 2)]).to_degrees();
        let roll = m[(1, 0)].atan2(m[(0, 0)]).to_degrees();
        let fix = |a: f64| {
            if a > 90.0 {
                180.0 - a
            } else if a < -90.0 {
                -180.0 - a
            } else {
                a
            }
        };
        [fix(pitch), yaw, fix(roll)]
    }

    #[test]
    fn anchors_match_the_canonical_model() {
        let m = model_68();
        for (k, &i) in IBUG_6.iter().enumerate() {
            assert_eq!(m[i], CANONICAL_6[k], "landmark {i}");
        }
        let mesh = mesh_model();
        assert_eq!(mesh.len(), 478);
        for (k, &i) in MEDIAPIPE_6.iter().enumerate() {
            assert_eq!(mesh[i], CANONICAL_6[k], "mesh {i}");
        }
    }

    #[test]
    fn rotation_decomposes_to_the_pose() {
        for &(p, y, r) in &[
            (0.0, 0.0, 0.0),
            (20.0, -60.0, 10.0),
            (-35.0, 80.0, -25.0),
            (10.0, 5.0, 40.0),
        ] {
            let m = camera_rotation(&EulerAngles::new(p, y, r));
            let a = paper_angles(&m);
            assert!(
                (a[0] - p).abs() < 1e-9 && (a[1] - y).abs() < 1e-9 && (a[2] - r).abs() < 1e-9,
                "{a:?} vs {p},{y},{r}"
            );
        }
    }

    #[test]
    fn frontal_face_is_upright_in_the_image() {
        let cam = Camera::for_image(200, 200);
        let r = camera_rotation(&EulerAngles::default());
        let t = Vector3::new(0.0, 0.0, 1100.0);
        let pr = project(&cam, &r, &t, &model_68(), &mesh_model());
        // nose tip at the centre, chin below it (image y grows downwards), eye 36 left of 45.
        assert!(
            (pr.landmarks[30][0] - 100.0).abs() < 1e-9
                && (pr.landmarks[30][1] - 100.0).abs() < 1e-9
        );
        // chin (0,-330,-65) flipped to (0,330,65): y = 100 + 200 * 330 / (1100 + 65)
        let chin_y = 100.0 + 200.0 * 330.0 / (1100.0 + 65.0);
        assert!((pr.landmarks[8][1] - chin_y).abs() < 1e-9);
        assert!(pr.landmarks[36][0] < pr.landmarks[45][0]);
        // mesh anchors coincide with landmark anchors.
        for k in 0..6 {
            let a = pr.landmarks[IBUG_6[k]];
            let b = pr.mesh[MEDIAPIPE_6[k]];
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
        }
    }
}
