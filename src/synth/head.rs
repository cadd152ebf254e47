//! One synthetic head: image size, pose, placement, noisy landmarks, box and labels.

use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, Normal};

use super::face;
use crate::vocab::camera::Camera;
use crate::vocab::pose::EulerAngles;

/// Fraction of samples whose stored label is perturbed, mimicking manual correction.
pub(crate) const PERTURBED_FRACTION: f64 = 0.10;
/// Smallest perturbation on a perturbed axis, degrees.
pub(crate) const PERTURB_MIN_DEG: f64 = 3.0;
/// Largest perturbation on a perturbed axis, degrees.
pub(crate) const PERTURB_MAX_DEG: f64 = 8.0;
/// Largest landmark noise, pixels (each coordinate).
pub(crate) const NOISE_MAX_PX: f64 = 2.0;

/// Everything generated for one head image except its pixels.
#[derive(Debug, Clone)]
pub struct Head {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// 68 landmarks in pixels, with noise.
    pub landmarks: Vec<[f64; 2]>,
    /// Relative depth per landmark, pixels.
    pub depth: Vec<f64>,
    /// The 478-point mesh, MediaPipe pixel form.
    pub mesh: Vec<[f64; 3]>,
    /// Face box `[x1, y1, x2, y2]`, inside the image.
    pub bbox: [i32; 4],
    /// The pose the face was rendered at (paper convention).
    pub sampled: EulerAngles,
    /// What the paper's Stage 1 gives for the stored landmarks.
    pub pipeline: EulerAngles,
    /// Stage 1 put this face behind the camera.
    pub behind_camera: bool,
    /// The stored label: `pipeline`, plus `perturbation` when there is one.
    pub stored: EulerAngles,
    /// The manual-correction offset added to this sample, if any.
    pub perturbation: Option<EulerAngles>,
    /// The landmark noise level (standard deviation, px).
    pub noise_sigma: f64,
}

fn clamp(v: f64, lo: f64, hi: f64) -> f64 {
    v.max(lo).min(hi)
}

/// Samples a pose like an in-the-wild dataset: yaw wide (±85°), pitch and roll narrower.
pub(crate) fn sample_pose<R: Rng>(rng: &mut R) -> EulerAngles {
    let n = |s: f64| Normal::new(0.0, s).unwrap_or_else(|_| unreachable_normal());
    let yaw = if rng.random_bool(0.7) {
        n(25.0).sample(rng)
    } else {
        rng.random_range(-85.0..85.0)
    };
    let pitch = n(12.0).sample(rng);
    let roll = n(8.0).sample(rng);
    EulerAngles::new(
        clamp(pitch, -50.0, 50.0),
        clamp(yaw, -85.0, 85.0),
        clamp(roll, -40.0, 40.0),
    )
}

// Normal::new only fails for a negative or NaN deviation; the constants above are positive.
fn unreachable_normal() -> Normal<f64> {
    Normal::new(0.0, 1.0).unwrap_or_else(|_| unreachable!("unit normal"))
}

/// Generates one head with width drawn from `widths` (log-uniform) and height
/// 1.0–1.25 times that, capped at the top of the range.
pub fn generate<R: Rng>(
    rng: &mut R,
    widths: (u32, u32),
    model: &[[f64; 3]; 68],
    mesh_model: &[[f64; 3]],
) -> Head {
    let (lo, hi) = (f64::from(widths.0), f64::from(widths.1));
    let width = (lo * (hi / lo).powf(rng.random::<f64>())).round() as u32;
    // Crops are a little taller than wide; both sides stay within the range.
    let height = ((f64::from(width) * rng.random_range(1.0..1.25)).round() as u32).min(widths.1);
    let cam = Camera::for_image(width, height);
    let sampled = sample_pose(rng);
    let r = face::camera_rotation(&sampled);
    let (w, h) = (f64::from(width), f64::from(height));
    let margin = 3.0;

    let mut tz = rng.random_range(1000.0..1300.0);
    let mut proj = None;
    for _ in 0..12 {
        let tx = rng.random_range(-0.04..0.04) * tz;
        // Landmarks span model y 265 (brows) to -330 (chin); a crop also holds the forehead
        // and hair, so the landmarks sit a little below the centre.
        let ty = rng.random_range(-0.02..0.06) * tz;
        let t = Vector3::new(tx, ty, tz);
        let p = face::project(&cam, &r, &t, model, mesh_model);
        let inside = p.landmarks.iter().all(|q| {
            q[0] >= margin && q[0] <= w - 1.0 - margin && q[1] >= margin && q[1] <= h - 1.0 - margin
        });
        proj = Some(p);
        if inside {
            break;
        }
        tz *= 1.08;
    }
    let proj = proj.unwrap_or_else(|| {
        face::project(&cam, &r, &Vector3::new(0.0, 0.0, 2000.0), model, mesh_model)
    });

    let sigma: f64 = rng.random_range(0.0..1.0);
    let noise = Normal::new(0.0, sigma.max(1e-9)).unwrap_or_else(|_| unreachable_normal());
    let jitter = |rng: &mut R| clamp(noise.sample(rng), -NOISE_MAX_PX, NOISE_MAX_PX);
    let landmarks: Vec<[f64; 2]> = proj
        .landmarks
        .iter()
        .map(|q| {
            // Rounded to float32, the precision the default layout stores, so that
            // Stage 1 on the stored landmarks gives exactly the stored label.
            let x = f64::from(clamp(q[0] + jitter(rng), 0.0, w - 1.0) as f32);
            let y = f64::from(clamp(q[1] + jitter(rng), 0.0, h - 1.0) as f32);
            [x, y]
        })
        .collect();
    let mut mesh: Vec<[f64; 3]> = proj
        .mesh
        .iter()
        .map(|q| [q[0] + jitter(rng), q[1] + jitter(rng), q[2]])
        .collect();
    for (&mi, &li) in face::MEDIAPIPE_6.iter().zip(face::IBUG_6.iter()) {
        mesh[mi][0] = landmarks[li][0];
        mesh[mi][1] = landmarks[li][1];
    }

    let bbox = face_box(rng, &landmarks, width, height);
    let out = face::pipeline_angles(&face::six_points(&landmarks), width, height, &sampled);
    let pipeline = out.angles;
    let perturbation = rng
        .random_bool(PERTURBED_FRACTION)
        .then(|| perturbation(rng));
    let stored = match perturbation {
        Some(d) => EulerAngles::new(
            pipeline.pitch + d.pitch,
            pipeline.yaw + d.yaw,
            pipeline.roll + d.roll,
        ),
        None => pipeline,
    };
    Head {
        width,
        height,
        landmarks,
        depth: proj.landmark_depth,
        mesh,
        bbox,
        sampled,
        pipeline,
        behind_camera: out.behind_camera,
        stored,
        perturbation,
        noise_sigma: sigma,
    }
}

/// A correction of 3–8° (either sign) on one to three axes; the others stay 0.
fn perturbation<R: Rng>(rng: &mut R) -> EulerAngles {
    let mut d = [0.0f64; 3];
    let first = rng.random_range(0..3usize);
    for (i, v) in d.iter_mut().enumerate() {
        if i == first || rng.random_bool(0.3) {
            let mag = rng.random_range(PERTURB_MIN_DEG..PERTURB_MAX_DEG);
            let mag = (mag * 100.0).round() / 100.0;
            *v = if rng.random_bool(0.5) { mag } else { -mag };
        }
    }
    EulerAngles::new(d[0], d[1], d[2])
}

/// A detector-like face box around the landmarks (forehead margin on top), clamped to the image.
fn face_box<R: Rng>(rng: &mut R, lm: &[[f64; 2]], width: u32, height: u32) -> [i32; 4] {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in lm {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    let (fw, fh) = (x1 - x0, y1 - y0);
    let j = |rng: &mut R| rng.random_range(-0.02..0.02);
    let (wm, hm) = (f64::from(width) - 1.0, f64::from(height) - 1.0);
    let bx0 = clamp(x0 - (0.06 + j(rng)) * fw, 0.0, wm).floor();
    let bx1 = clamp(x1 + (0.06 + j(rng)) * fw, 0.0, wm).ceil();
    let by0 = clamp(y0 - (0.22 + j(rng)) * fh, 0.0, hm).floor();
    let by1 = clamp(y1 + (0.04 + j(rng)) * fh, 0.0, hm).ceil();
    let (bx1, by1) = (bx1.max(bx0 + 1.0).min(wm), by1.max(by0 + 1.0).min(hm));
    [bx0 as i32, by0 as i32, bx1 as i32, by1 as i32]
}
