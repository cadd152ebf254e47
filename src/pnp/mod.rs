//! The paper's Stage 1 pose pipeline, ported from OpenCV 4.x on nalgebra.
//!
//! `solvePnP(SOLVEPNP_ITERATIVE)` (planarity test, DLT start, the old `CvLevMarq`
//! refinement), `Rodrigues` and `RQDecomp3x3`, then the paper's normalisation and mirror
//! fix. [`derive_pose`] runs the whole chain for six image points; the pieces are public
//! for tests and for the synthetic-release generator ([`project_points`]).
//!
//! Reading the angles: the face model looks along +z with y up, so the frontal pose is
//! `R = Rx(180°)` and raw RQDecomp3x3 pitch is near ±180 for frontal faces; the mirror fix
//! folds it back. A pose the pipeline reports as `(p, y, r)` (with |p|, |r| < 90, |y| < 90)
//! is the rotation `Rz(r)·Ry(y)·Rx(180° − p)`:
//!
//! ```
//! use bengal_hp::pnp::{canonical_model, derive_pose, project_points, rodrigues_inverse, DeriveOptions};
//! use bengal_hp::vocab::pose::{rx, ry, rz};
//! use bengal_hp::Camera;
//! use nalgebra::Vector3;
//!
//! // Render the model at a known pose, then re-derive it.
//! let (p, y, r) = (10.0, -25.0, 5.0);
//! let cam = Camera::for_image(640, 480);
//! let rvec = rodrigues_inverse(&(rz(r) * ry(y) * rx(180.0 - p)));
//! let tvec = Vector3::new(0.0, 0.0, 2000.0);
//! let px = project_points(&canonical_model(), &rvec, &tvec, &cam);
//! let points: [[f64; 2]; 6] = std::array::from_fn(|i| [px[i].x, px[i].y]);
//! let d = derive_pose(&points, 640, 480, &DeriveOptions::default()).unwrap();
//! assert!((d.angles.pitch - p).abs() < 1e-6);
//! assert!((d.angles.yaw - y).abs() < 1e-6);
//! assert!((d.angles.roll - r).abs() < 1e-6);
//! assert!((d.raw.pitch - (180.0 - p)).abs() < 1e-6);
//! ```

mod convention;
mod derive;
mod dlt;
mod error;
mod iterative;
pub(crate) mod levmarq;
mod model;
mod project;
mod robust;
mod rodrigues;
mod rq;

pub use convention::Convention;
pub use derive::{
    apply_fix, derive_from_annotation, derive_pose, Derivation, DeriveOptions, DeriveStatus, Fix,
    Solver,
};
pub use error::PnpError;
pub use iterative::{solve_pnp_from_guess, solve_pnp_iterative, PnpSolution};
pub use model::{
    canonical_model, six_points, PointSet, CANONICAL_MODEL, LANDMARK_POINTS_68, MESH_POINTS,
};
pub use project::project_points;
pub use robust::{is_behind_camera, reprojection_rmse, solve_pnp_robust};
pub use rodrigues::{rodrigues, rodrigues_inverse, rodrigues_with_jacobian, RodriguesJacobian};
pub use rq::{rq_decomp3x3, RqResult};
