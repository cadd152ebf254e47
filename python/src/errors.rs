//! Errors: the library's as the exceptions of `bengal_hp.errors` (one mapping), a
//! panic as `BengalHpError`, and the GIL released (and Ctrl-C heard) around work.

use std::panic::{catch_unwind, AssertUnwindSafe};

use bengal_hp::error::hint::Hint;
use bengal_hp::vocab::progress::Cancel;
use bengal_hp::Error;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use pyo3::PyTypeInfo;

use crate::spell;

/// A library error, or a problem found in the binding itself (a bad option).
pub(crate) enum Fail {
    Lib(Error),
    Py(PyErr),
}

impl From<Error> for Fail {
    fn from(e: Error) -> Self {
        Fail::Lib(e)
    }
}

impl From<PyErr> for Fail {
    fn from(e: PyErr) -> Self {
        Fail::Py(e)
    }
}

pub(crate) type Res<T> = std::result::Result<T, Fail>;

pub(crate) fn invalid(message: impl Into<String>) -> Fail {
    Fail::Lib(bengal_hp::error::OptionError::Argument(message.into()).into())
}

/// The classes of `bengal_hp.errors` (defined in Python, with their `hint` and
/// `setting`), as Rust types: a class is named once, here, and checked when the
/// module is imported ([`check_classes`]).
mod classes {
    pyo3::import_exception!(bengal_hp.errors, BengalHpError);
    pyo3::import_exception!(bengal_hp.errors, ReadError);
    pyo3::import_exception!(bengal_hp.errors, NotAReleaseError);
    pyo3::import_exception!(bengal_hp.errors, ZipError);
    pyo3::import_exception!(bengal_hp.errors, AnnotationError);
    pyo3::import_exception!(bengal_hp.errors, SchemaError);
    pyo3::import_exception!(bengal_hp.errors, UnitError);
    pyo3::import_exception!(bengal_hp.errors, LimitError);
    pyo3::import_exception!(bengal_hp.errors, MetadataError);
    pyo3::import_exception!(bengal_hp.errors, ColumnError);
    pyo3::import_exception!(bengal_hp.errors, ImageError);
    pyo3::import_exception!(bengal_hp.errors, PredictionsError);
    pyo3::import_exception!(bengal_hp.errors, OutputError);
    pyo3::import_exception!(bengal_hp.errors, PnpError);
    pyo3::import_exception!(bengal_hp.errors, InvalidError);
}

/// A class of `bengal_hp.errors`, as its type object.
type Class = for<'py> fn(Python<'py>) -> Bound<'py, PyType>;

/// Every class the mapping raises, so that the module's import fails at once (not
/// the first error) if `bengal_hp/errors.py` lacks one.
const CLASSES: [Class; 15] = [
    classes::BengalHpError::type_object,
    classes::ReadError::type_object,
    classes::NotAReleaseError::type_object,
    classes::ZipError::type_object,
    classes::AnnotationError::type_object,
    classes::SchemaError::type_object,
    classes::UnitError::type_object,
    classes::LimitError::type_object,
    classes::MetadataError::type_object,
    classes::ColumnError::type_object,
    classes::ImageError::type_object,
    classes::PredictionsError::type_object,
    classes::OutputError::type_object,
    classes::PnpError::type_object,
    classes::InvalidError::type_object,
];

/// Imports every class of [`CLASSES`] (at the native module's import; a class
/// `bengal_hp/errors.py` lacks stops the import there, naming it).
pub(crate) fn check_classes(py: Python<'_>) {
    for class in CLASSES {
        class(py);
    }
}

/// The `bengal_hp.errors` class an error is raised as: by its hint first (what the
/// user can change says most), else by its kind.
pub(crate) fn class_of(e: &Error) -> Class {
    match e.hint() {
        Some(Hint::RaiseLimit(_)) => return classes::LimitError::type_object,
        Some(
            Hint::AngleUnit(_)
            | Hint::LandmarkUnits(_)
            | Hint::BBoxFormat(_)
            | Hint::AngleOrder(_)
            | Hint::PredUnit(_),
        ) => return classes::UnitError::type_object,
        Some(Hint::NameKey(_) | Hint::SchemaFile | Hint::AngleKeys { .. }) => {
            return classes::SchemaError::type_object
        }
        Some(Hint::NameColumn { .. }) => return classes::ColumnError::type_object,
        Some(
            Hint::AllowMissing
            | Hint::PredColumn(_)
            | Hint::PredInput(_)
            | Hint::Negate
            | Hint::PredFrame(_)
            | Hint::PredLayout(_)
            | Hint::PredQuatOrder(_)
            | Hint::ConventionFile
            | Hint::ConventionChecked,
        ) => return classes::PredictionsError::type_object,
        Some(Hint::Force) => return classes::OutputError::type_object,
        _ => {}
    }
    match e.unhinted() {
        Error::Io { .. } => classes::ReadError::type_object,
        Error::NotARelease { .. } => classes::NotAReleaseError::type_object,
        Error::Zip { .. } => classes::ZipError::type_object,
        Error::Npz { .. } => classes::AnnotationError::type_object,
        Error::Schema { .. } => classes::SchemaError::type_object,
        Error::Csv { .. } | Error::MissingColumn { .. } => classes::MetadataError::type_object,
        Error::Image { .. } | Error::Decode { .. } => classes::ImageError::type_object,
        Error::Predictions { .. } | Error::PredictionProblems { .. } => {
            classes::PredictionsError::type_object
        }
        Error::Output { .. } => classes::OutputError::type_object,
        Error::Pnp(_) => classes::PnpError::type_object,
        // A bug: the base class, as docs/python.md says.
        Error::Internal(_) => classes::BengalHpError::type_object,
        _ => classes::InvalidError::type_object,
    }
}

/// The Python exception of a library error: `bengal_hp.errors.<class>(message,
/// hint=..., setting=...)`.
pub(crate) fn to_py(py: Python<'_>, e: Error) -> PyErr {
    if matches!(e.unhinted(), Error::Interrupted) {
        return pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted");
    }
    let class = class_of(&e);
    let (hint, setting) = match e.hint() {
        Some(h) => (Some(spell::key(h)), Some(spell::python(h))),
        None => (None, None),
    };
    let message = e.spelled(spell::python);
    let make = || -> PyResult<PyErr> {
        let cls = class(py);
        let kwargs = PyDict::new(py);
        kwargs.set_item("hint", hint.clone())?;
        kwargs.set_item("setting", setting.clone())?;
        let exc = cls.call((message.clone(),), Some(&kwargs))?;
        Ok(PyErr::from_value(exc))
    };
    make().unwrap_or_else(|err| err)
}

/// Runs `f`, turning its error into the Python exception and a panic into
/// `BengalHpError` (never unwound through Python).
pub(crate) fn guard<T>(py: Python<'_>, f: impl FnOnce() -> Res<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(Fail::Lib(e))) => Err(to_py(py, e)),
        Ok(Err(Fail::Py(e))) => Err(e),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(to_py(
                py,
                bengal_hp::error::InternalError::Panic(what).into(),
            ))
        }
    }
}

/// [`guard`] with the GIL released while `f` runs (`f` touches no Python object).
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Res<T> + Send) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    guard(py, || match out {
        Ok(r) => r,
        Err(panic) => std::panic::resume_unwind(panic),
    })
}

/// [`detached`] for long work, which Ctrl-C stops: `f` runs on a thread of its own
/// while this one, the GIL released, looks at Python's signals every
/// [`SIGNAL_POLL`]. A signal's exception (`KeyboardInterrupt` for Ctrl-C) sets the
/// token `f` is given; the library's readers stop between files once it is set
/// (their partial result is dropped here), and the exception is raised as it is.
/// Nothing is cached from a stopped run, so the next call works.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&Cancel) -> Res<T> + Send,
) -> PyResult<T> {
    use std::sync::mpsc::{channel, RecvTimeoutError};
    let stop = Cancel::new();
    let (out, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = channel();
            let token = &stop;
            s.spawn(move || {
                let _ = tx.send(catch_unwind(AssertUnwindSafe(|| f(token))));
            });
            let mut signal: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(SIGNAL_POLL) {
                    Ok(out) => return (Some(out), signal),
                    Err(RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                stop.cancel();
                                signal = Some(e);
                            }
                        }
                    }
                    // The worker catches its panics, so it always sends.
                    Err(RecvTimeoutError::Disconnected) => return (None, signal),
                }
            }
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    guard(py, || match out {
        Some(Ok(r)) => r,
        Some(Err(panic)) => std::panic::resume_unwind(panic),
        None => Err(Fail::Lib(
            bengal_hp::error::InternalError::Panic(
                "the worker thread ended without a result".into(),
            )
            .into(),
        )),
    })
}

/// How often [`interruptible`] looks at Python's signals.
pub(crate) const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(40);
