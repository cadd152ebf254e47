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
//! ## The public entry points, per layer
//!
//! The library is one folder per layer (docs/architecture.md); what is `pub` here is
//! what the CLI, the Python binding, the tests, the benchmarks and the fuzz targets
//! use, everything else is `pub(crate)`.
//!
//! - **vocabulary** ([`vocab`]): the shared enums ([`Split`], [`vocab::Format`]…),
//!   [`EulerAngles`] and [`Axis`] ([`vocab::pose`]), [`Camera`], file-name rules
//!   ([`vocab::names`]), [`vocab::progress::Progress`], [`render::escape`] (release text made safe to print).
//! - **errors** ([`error`]): [`Error`] and [`Result`]; advice as data,
//!   [`error::hint::Hint`] and [`error::hint::Text`].
//! - **model** ([`sample`]): [`Sample`], [`Annotation`], [`BBox`], [`sample::SampleError`].
//! - **geometry** ([`pnp`]): the Stage 1 PnP pipeline ([`pnp::derive_from_annotation`]).
//! - **reading** ([`release`]): [`release::Release::open`] (any copy: folder, zip, zip in
//!   a zip), [`release::Release::detect_schema`], [`release::Release::samples`]; the
//!   bounds ([`release::limits::Limits`]), the annotation reader ([`release::npz`]), the
//!   metadata CSVs ([`release::metadata`]).
//! - **writing** ([`output`]): atomic, no-clobber outputs ([`output::write_atomic`]).
//! - **render** ([`render`]): [`render::Report`], [`render::render`] in every
//!   [`render::Format`].
//! - **commands** ([`commands`]): one call per command, each returning its report:
//!   [`commands::verify::verify`], [`commands::rederive::rederive_report`],
//!   [`commands::stats::release_stats`], [`commands::eval::evaluate`],
//!   [`commands::diff::diff`], [`commands::manifest::build`],
//!   [`commands::export::export`], [`commands::inspect::inspect_release`].
//! - **figures** (`figures`, feature `plot`): `figures::show::show_sample`,
//!   `figures::plot` (the stats and eval figures).
//! - **tools** ([`review`]): the Stage 2 review queue, corrections and their apply.
//! - **synthetic** (`synth`, feature `synth`): `synth::generate`, releases for tests.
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
