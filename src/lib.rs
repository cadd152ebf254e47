//! # bengal_hp
//!
//! A library for the Bengal-HP_RU head pose dataset: open any copy of the release
//! (directory or zip), detect its annotation schema, verify it against the paper,
//! re-derive the Stage 1 PnP angles, summarise the pose distribution and score
//! model predictions.
#![deny(missing_docs)]

pub mod annotation;
pub mod camera;
pub mod error;
pub mod eval;
pub mod greedy;
pub mod inspect;
pub mod layout;
pub mod limits;
pub mod link;
pub mod metadata;
pub mod npz;
pub mod output;
pub mod pnp;
pub mod pose;
pub mod rederive;
pub mod release;
pub mod render;
pub mod sample;
pub mod schema;
#[cfg(feature = "plot")]
pub mod show;
pub mod source;
pub mod stats;
pub mod synth;

pub use camera::Camera;
pub use error::{Error, Result};
pub use pose::{Axis, EulerAngles};
pub use sample::{Annotation, BBox, Sample, Split};
