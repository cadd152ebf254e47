//! `bengal-hp review`: the paper's Stage 2 correction tool, and what its
//! corrections feed.
//!
//! - [`queue`]: which heads are reviewed, in what order;
//! - [`corrections`]: the corrections CSV, written durably, one writer at a time;
//! - [`apply`]: a corrected copy of the release;
//! - [`agreement`]: a second annotator against the stored labels;
//! - `server` (feature `review`): the local web page the annotator works in.

pub mod agreement;
pub mod apply;
pub(crate) mod corrections;
pub(crate) mod queue;
#[cfg(feature = "review")]
pub mod server;

pub use corrections::{Correction, Corrections, CorrectionsFile, Status};
pub use queue::{build_queue, Filter, Order, QueueItem, QueueOptions};
