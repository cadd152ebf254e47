//! The library's one error type. Every variant names the file (or zip entry) and the problem.

use crate::hint::{Hint, Speller, Text};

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
    /// An image whose header or pixels cannot be decoded, with the decoder's error.
    #[error("{path}: image: {source}")]
    Decode {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: DecodeError,
    },
    /// The PnP pipeline could not run on the points given.
    #[error(transparent)]
    Pnp(#[from] crate::vocab::PnpError),
    /// Bad options or arguments.
    #[error("{0}")]
    Invalid(String),
    /// An error with advice: what the user can change to get past it. Displayed as
    /// the error itself, without the advice; [`Error::spelled`] words the advice
    /// in a program's terms (see [`crate::hint`]).
    #[error(transparent)]
    Hinted(Box<Hinted>),
}

/// Why an image could not be decoded (the file is named by [`Error::Decode`], or by
/// the caller).
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    /// The `image` crate's error (the format guessed, the header, the pixels).
    #[error("{0}")]
    Image(#[from] image::ImageError),
    /// The strict JPEG decoder's error (zune-jpeg's, as it words it).
    #[error("{0}")]
    Jpeg(String),
    /// A JPEG whose last scan has no end-of-image marker after it.
    #[error("truncated JPEG: no end-of-image marker after the last scan")]
    Truncated,
    /// The decoder's output is not what its header said.
    #[error("{0}")]
    Output(&'static str),
    /// Refused by a bound of [`crate::limits::Limits`]: the message without the
    /// file's name, and the bound's error (its hint).
    #[error("{message}")]
    Refused {
        /// The refusal, without the file's name.
        message: String,
        /// The error of the bound.
        #[source]
        error: Box<Error>,
    },
}

impl DecodeError {
    /// The message as a [`Text`], with the advice of a refusal by a bound.
    pub fn text(&self) -> Text {
        if let DecodeError::Refused { error, .. } = self {
            if let Error::Hinted(h) = &**error {
                if let Some(t) = &h.text {
                    if matches!(h.error.unhinted(), Error::Image { .. }) {
                        return t.clone();
                    }
                }
            }
        }
        Text::new(self.to_string())
    }
}

/// An [`Error`] and the [`Hint`] of its advice ([`Error::Hinted`]).
#[derive(Debug)]
pub struct Hinted {
    /// The error.
    pub error: Error,
    /// What the user can change (`None`: the advice names no fix, e.g. a refusal
    /// that no setting lifts).
    pub hint: Option<Hint>,
    /// The error's message with its advice (the message of `error` is this text
    /// as it is, advice left out); `None`: the message has no advice to spell.
    pub text: Option<Text>,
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
        Error::Hinted(Box::new(Hinted {
            error: self,
            hint: Some(hint),
            text: None,
        }))
    }

    /// This error with the hint of its advice and its message as `text`: the
    /// message shows `text` as it is (advice left out), [`Error::spelled`] with
    /// the advice. (An error with no message of its own keeps it.)
    pub fn advised(self, hint: Hint, text: Text) -> Self {
        self.worded(Some(hint), text)
    }

    /// [`Error::advised`] with no hint to match on: advice that names a setting
    /// without being the fix (e.g. "not even with --force"), or the text of other
    /// errors quoted in this one. A text without advice is the plain message.
    pub fn with_text(self, text: Text) -> Self {
        self.worded(None, text)
    }

    fn worded(mut self, hint: Option<Hint>, text: Text) -> Self {
        self.set_message(text.to_string());
        if hint.is_none() && text.hints().is_empty() {
            // Nothing to spell: the error as it is.
            return self;
        }
        Error::Hinted(Box::new(Hinted {
            error: self,
            hint,
            text: Some(text),
        }))
    }

    /// The error as a program prints it: its message with the advice, every hint
    /// spelled by `speller` (the [`std::fmt::Display`] of the error leaves the
    /// advice out).
    pub fn spelled(&self, speller: Speller) -> String {
        self.text().spell(speller)
    }

    /// The error's whole message as a [`Text`]: shown as it is, the error's
    /// [`std::fmt::Display`]; spelled, with its advice. For a report that keeps
    /// the text of an error (a file that could not be read, and why).
    pub fn text(&self) -> Text {
        match self {
            Error::Hinted(h) => match &h.text {
                Some(t) => {
                    // The message's place in the whole: the error shown around a mark.
                    const MARK: &str = "\u{0}";
                    match h.error.unhinted().with_message(MARK.to_string()) {
                        Some(e) => {
                            let whole = e.to_string();
                            match whole.split_once(MARK) {
                                Some((before, after)) => {
                                    Text::new(before).append(t.clone()).plain(after)
                                }
                                None => Text::new(self.to_string()),
                            }
                        }
                        None => h.error.text(),
                    }
                }
                None => h.error.text(),
            },
            e => Text::new(e.to_string()),
        }
    }

    /// Puts `message` in the field that holds the variant's message (the lines of
    /// [`Error::PredictionProblems`], one per line); false for a variant without one.
    fn set_message(&mut self, message: String) -> bool {
        if let Error::PredictionProblems { lines, .. } = self {
            *lines = message.split('\n').map(str::to_string).collect();
            return true;
        }
        match self.message_mut() {
            Some(m) => {
                *m = message;
                true
            }
            None => false,
        }
    }

    /// The field that holds the variant's message (the reason, the wanted column).
    fn message_mut(&mut self) -> Option<&mut String> {
        match self {
            Error::NotARelease { reason, .. } => Some(reason),
            Error::Zip { message, .. }
            | Error::Npz { message, .. }
            | Error::Schema { message, .. }
            | Error::Csv { message, .. }
            | Error::Image { message, .. }
            | Error::Predictions { message, .. }
            | Error::Output { message, .. } => Some(message),
            Error::MissingColumn { wanted, .. } => Some(wanted),
            Error::Invalid(m) => Some(m),
            Error::Hinted(h) => h.error.message_mut(),
            Error::Io { .. }
            | Error::PredictionProblems { .. }
            | Error::Decode { .. }
            | Error::Pnp(_) => None,
        }
    }

    /// A copy of this error with `message` in place of its message; `None` for a
    /// variant without one.
    fn with_message(&self, message: String) -> Option<Error> {
        let mut e = match self {
            Error::NotARelease { path, reason } => Error::NotARelease {
                path: path.clone(),
                reason: reason.clone(),
            },
            Error::Zip { path, message } => Error::Zip {
                path: path.clone(),
                message: message.clone(),
            },
            Error::Npz { path, message } => Error::Npz {
                path: path.clone(),
                message: message.clone(),
            },
            Error::Schema {
                path,
                message,
                found,
            } => Error::Schema {
                path: path.clone(),
                message: message.clone(),
                found: found.clone(),
            },
            Error::Csv {
                path,
                line,
                message,
            } => Error::Csv {
                path: path.clone(),
                line: *line,
                message: message.clone(),
            },
            Error::MissingColumn {
                path,
                wanted,
                header,
            } => Error::MissingColumn {
                path: path.clone(),
                wanted: wanted.clone(),
                header: header.clone(),
            },
            Error::Image { path, message } => Error::Image {
                path: path.clone(),
                message: message.clone(),
            },
            Error::Predictions {
                path,
                line,
                message,
            } => Error::Predictions {
                path: path.clone(),
                line: *line,
                message: message.clone(),
            },
            Error::Output { path, message } => Error::Output {
                path: path.clone(),
                message: message.clone(),
            },
            Error::PredictionProblems { path, count, lines } => Error::PredictionProblems {
                path: path.clone(),
                count: *count,
                lines: lines.clone(),
            },
            Error::Invalid(m) => Error::Invalid(m.clone()),
            Error::Io { .. } | Error::Decode { .. } | Error::Pnp(_) | Error::Hinted(_) => {
                return None
            }
        };
        e.set_message(message).then_some(e)
    }

    /// The hint of this error's advice, if it has one.
    pub fn hint(&self) -> Option<&Hint> {
        match self {
            Error::Hinted(h) => h.hint.as_ref().or_else(|| h.error.hint()),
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
