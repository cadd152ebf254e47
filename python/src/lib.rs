//! `bengal_hp._native`: the PyO3 layer under the `bengal_hp` Python package.
//!
//! Thin by design (as pydantic-core and polars keep theirs): every function calls one
//! library function, hands reports over as the CLI's JSON text (the same
//! `bengal_hp::render` output `--format json` prints) and arrays as NumPy arrays that
//! own the Rust buffers (no copy). Errors become the exceptions of
//! `bengal_hp.errors`, carrying the library's typed hint; a panic is caught and raised
//! as `BengalHpError`, never unwound into Python. Work that reads or decodes runs with
//! the GIL released.

use pyo3::prelude::*;

mod dataset;
mod errors;
mod eval;
mod options;
mod release;
mod spell;

use eval::{default_model_names, euler_to_matrix, evaluate};
use options::{keys_of, EvalArgs, OpenArgs};
use release::{open, PyRelease};

/// The Rust library of bengal-hp under the `bengal_hp` package: a release opened
/// read-only (`open`, `Release`), its labels and images as NumPy arrays, crops in
/// Rust with the GIL released, and `evaluate`. Not a public API: use the package's
/// names (`bengal_hp.open`, `HeadPoseDataset`, `evaluate`), which document it.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // NumPy's C API is looked up now, once: looked up on a first array, it could
    // meet a pending Ctrl-C and fail there.
    numpy::PyArray1::<u8>::zeros(m.py(), 0, false);
    // The exception classes, imported now: a missing one fails the import.
    errors::check_classes(m.py());
    m.add_class::<PyRelease>()?;
    m.add_function(wrap_pyfunction!(open, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(euler_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(default_model_names, m)?)?;
    // The keywords, read off the option structs (options.rs).
    m.add("OPEN_KEYS", keys_of::<OpenArgs>())?;
    m.add("EVAL_KEYS", keys_of::<EvalArgs>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
