//! The commands' library side: one module per command, each a function (or a few)
//! that reads a release and returns its report (`Report`, `Serialize`); the CLI
//! parses, calls it and prints it through `render`.

pub mod diff;
pub mod eval;
pub mod export;
pub mod inspect;
pub mod manifest;
pub mod rederive;
pub mod stats;
pub mod verify;
