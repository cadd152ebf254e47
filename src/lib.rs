//! # bengal_hp
//!
//! A library for the Bengal-HP_RU head pose dataset: open any copy of the release
//! (directory or zip), detect its annotation schema, verify it against the paper,
//! re-derive the Stage 1 PnP angles, summarise the pose distribution and score
//! model predictions.
//!
//! The flow is one direction: a [`release::source`] (folder or zip, read in place) →
//! a [`release::Release`] (layout, metadata CSVs, detected annotation
//! [`release::schema`]) → lazily read [`Sample`]s → pure functions that check, re-derive,
//! summarise or score them and return serialisable reports → [`render`].
//!
//! ```
//! use bengal_hp::release::Release;
//! use bengal_hp::commands::verify::{verify, Profile, VerifyOptions};
//! use bengal_hp::Split;
//!
//! let root = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini");
//! let release = Release::open(root)?;
//! let schema = release.detect_schema()?;
//! let first = release.samples(Split::Test, &schema).next().unwrap()?;
//! assert_eq!(first.annotation.landmarks.len(), 68);
//!
//! let profile = Profile::from_json("expected.json", &std::fs::read_to_string(
//!     concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini/expected.json")).unwrap())?;
//! let report = verify(&release, &VerifyOptions { profile, ..Default::default() }, &|_| {});
//! assert!(report.ok);
//! # Ok::<(), bengal_hp::Error>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod commands;
pub mod error;
#[cfg(feature = "plot")]
pub mod figures;
pub mod output;
pub mod pnp;
pub mod release;
pub mod render;
pub mod review;
pub mod sample;
#[cfg(feature = "synth")]
pub mod synth;
pub mod vocab;

pub use error::{Error, Result};
pub use sample::{Annotation, BBox, Sample, Split};
pub use vocab::camera::Camera;
pub use vocab::pose::{Axis, EulerAngles};
