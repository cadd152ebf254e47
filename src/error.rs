//! The library's one error type. Every variant names the file (or zip entry) and the problem.

use crate::hint::Hint;

/// Errors returned by the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An operating-system error on a file.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The path does not hold a release.
    #[error("{path}: not a Bengal-HP_RU release: {reason}")]
    NotARelease {
        /// What was opened.
        path: String,
        /// Why it is not a release.
        reason: String,
    },
    /// A zip archive that cannot be read.
    #[error("{path}: bad zip archive: {message}")]
    Zip {
        /// The archive (and entry, when known).
        path: String,
        /// What went wrong.
        message: String,
    },
    /// An `.npz`/`.npy` file that cannot be read.
    #[error("{path}: cannot read annotation: {message}")]
    Npz {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The annotation schema could not be detected; `found` lists every key with dtype and shape.
    #[error("{path}: {message}\nkeys found:\n{found}")]
    Schema {
        /// The file.
        path: String,
        /// What is missing or ambiguous.
        message: String,
        /// One line per key: name, dtype, shape.
        found: String,
    },
    /// A CSV file that cannot be parsed.
    #[error("{path}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Csv {
        /// The file.
        path: String,
        /// 1-based line, when known.
        line: Option<u64>,
        /// What went wrong.
        message: String,
    },
    /// A column the command needs is not in a CSV header.
    #[error("{path}: no {wanted} column found (header: {})", header.join(", "))]
    MissingColumn {
        /// The file.
        path: String,
        /// Which column was wanted and how it was looked for.
        wanted: String,
        /// The header that was found.
        header: Vec<String>,
    },
    /// An image that cannot be read or decoded.
    #[error("{path}: image: {message}")]
    Image {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A bad value in a predictions file.
    #[error("{path}:{line}: {message}")]
    Predictions {
        /// The predictions file.
        path: String,
        /// 1-based line.
        line: u64,
        /// What is wrong, quoting the value.
        message: String,
    },
    /// Several bad lines in a predictions file, listed by kind.
    #[error("{path}: {count} problems:\n{}", lines.join("\n"))]
    PredictionProblems {
        /// The predictions file.
        path: String,
        /// How many problems in all.
        count: usize,
        /// One line per listed problem (`path:line: message`), and a count per kind past the limit.
        lines: Vec<String>,
    },
    /// An output file that cannot be written (or would be overwritten without `--force`).
    #[error("{path}: {message}")]
    Output {
        /// The output file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The PnP pipeline could not run on the points given.
    #[error(transparent)]
    Pnp(#[from] crate::vocab::PnpError),
    /// Bad options or arguments.
    #[error("{0}")]
    Invalid(String),
    /// An error with advice: what the user can change to get past it. Displayed as
    /// the error itself (the advice, spelled by the program's speller, is already in
    /// its message; see [`crate::hint`]).
    #[error(transparent)]
    Hinted(Box<Hinted>),
}

/// An [`Error`] and the [`Hint`] of its advice ([`Error::Hinted`]).
#[derive(Debug)]
pub struct Hinted {
    /// The error.
    pub error: Error,
    /// What the user can change.
    pub hint: Hint,
}

impl std::fmt::Display for Hinted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl std::error::Error for Hinted {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.error)
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl std::fmt::Display, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_string(),
            source,
        }
    }

    /// This error with the hint of its advice ([`Error::Hinted`]).
    pub fn with_hint(self, hint: Hint) -> Self {
        Error::Hinted(Box::new(Hinted { error: self, hint }))
    }

    /// The hint of this error's advice, if it has one.
    pub fn hint(&self) -> Option<&Hint> {
        match self {
            Error::Hinted(h) => Some(&h.hint),
            _ => None,
        }
    }

    /// The error under its hints: the variant to match on.
    pub fn unhinted(&self) -> &Error {
        match self {
            Error::Hinted(h) => h.error.unhinted(),
            e => e,
        }
    }

    /// [`Error::unhinted`], by value.
    pub fn into_unhinted(self) -> Error {
        match self {
            Error::Hinted(h) => h.error.into_unhinted(),
            e => e,
        }
    }
}
