//! No build step: the library has nothing to generate. This script exists for its
//! build-dependency (Cargo.toml, `[build-dependencies]`): it makes the host-side
//! features of `syn` 3 those the Python binding's build needs (pyo3's macros), so
//! that building the CLI and then the binding (`pip install .`) compiles the
//! shared dependency tree once, not twice (docs/architecture.md, "CI time").
fn main() {}
