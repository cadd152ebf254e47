//! The paper's six key points and its canonical 3D face model.

use nalgebra::Vector3;

use super::error::PnpError;

/// 0-based iBUG-68 indices of nose tip, chin, left eye corner, right eye corner,
/// left mouth corner, right mouth corner.
pub const LANDMARK_POINTS_68: [usize; 6] = [30, 8, 36, 45, 48, 54];

/// MediaPipe FaceMesh (468/478) indices of the same six points.
pub const MESH_POINTS: [usize; 6] = [1, 152, 33, 263, 61, 291];

/// The canonical model, same order as [`LANDMARK_POINTS_68`] (x right, y up, z out of the face).
pub const CANONICAL_MODEL: [[f64; 3]; 6] = [
    [0.0, 0.0, 0.0],
    [0.0, -330.0, -65.0],
    [-225.0, 170.0, -135.0],
    [225.0, 170.0, -135.0],
    [-150.0, -150.0, -125.0],
    [150.0, -150.0, -125.0],
];

pub use crate::vocab::PointSet;

impl PointSet {
    /// The six indices of this point set.
    pub fn indices(self) -> [usize; 6] {
        match self {
            PointSet::Landmarks => LANDMARK_POINTS_68,
            PointSet::Mesh => MESH_POINTS,
        }
    }
}

/// The canonical model as nalgebra vectors.
pub fn canonical_model() -> [Vector3<f64>; 6] {
    CANONICAL_MODEL.map(|p| Vector3::new(p[0], p[1], p[2]))
}

/// Picks the six 2D points (x, y) out of stored points (x, y[, z]) by `set`.
pub fn six_points(points: &[[f64; 3]], set: PointSet) -> Result<[[f64; 2]; 6], PnpError> {
    let mut out = [[0.0; 2]; 6];
    for (o, &i) in out.iter_mut().zip(set.indices().iter()) {
        let p = points.get(i).ok_or(PnpError::MissingLandmarks {
            needed: i,
            available: points.len(),
        })?;
        *o = [p[0], p[1]];
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_six_points_in_order() {
        let pts: Vec<[f64; 3]> = (0..478).map(|i| [i as f64, -(i as f64), 0.5]).collect();
        let l = six_points(&pts[..68], PointSet::Landmarks).unwrap();
        assert_eq!(l[0], [30.0, -30.0]);
        assert_eq!(l[5], [54.0, -54.0]);
        let m = six_points(&pts, PointSet::Mesh).unwrap();
        assert_eq!(m[1], [152.0, -152.0]);
        assert_eq!(m[3], [263.0, -263.0]);
        assert_eq!(
            six_points(&pts[..68], PointSet::Mesh),
            Err(PnpError::MissingLandmarks {
                needed: 152,
                available: 68
            })
        );
    }
}
