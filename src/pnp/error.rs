//! Why a PnP solve could not run: [`PnpError`], defined in [`crate::vocab`] because
//! [`crate::Error`] and [`crate::sample::SampleError`] carry it.

pub use crate::vocab::PnpError;
