//! The paper's pinhole camera: focal length = image width, principal point at the centre.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Pinhole intrinsics without distortion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl Camera {
    /// The paper's approximation for an image of `width` × `height` pixels:
    /// `fx = fy = width`, `cx = width / 2`, `cy = height / 2`.
    pub fn for_image(width: u32, height: u32) -> Self {
        let w = f64::from(width);
        let h = f64::from(height);
        Self {
            fx: w,
            fy: w,
            cx: w / 2.0,
            cy: h / 2.0,
        }
    }

    /// The 3×3 camera matrix K.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// Projects a model point through rotation `r` and translation `t`
    /// (camera = r · model + t), ignoring cheirality.
    pub fn project(
        &self,
        r: &Matrix3<f64>,
        t: &Vector3<f64>,
        model: &Vector3<f64>,
    ) -> Vector2<f64> {
        let p = r * model + t;
        Vector2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy)
    }
}
