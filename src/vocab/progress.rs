//! One progress interface for every long-running library call: the caller
//! passes a [`Progress`]; the library announces the total once it knows it and
//! counts the units done (head images, files, samples: what the user counts).
//! The CLI draws one bar for all of them; [`NoProgress`] ignores both.

/// Receives the progress of a long run, from any thread.
pub trait Progress: Sync {
    /// The number of units the run will do (called once they are known; may be 0).
    fn total(&self, n: u64);
    /// `n` more units done.
    fn inc(&self, n: u64);
    /// True once the caller wants the run to stop (Python's Ctrl-C). A reader
    /// that sees it skips what is left: what it then returns is incomplete, and
    /// the caller that asked for the stop discards it (the library's readers
    /// that return a `Result` return `Error::Interrupted`). Never, by default.
    fn stopped(&self) -> bool {
        false
    }
}

/// A [`Progress`] that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn total(&self, _: u64) {}
    fn inc(&self, _: u64) {}
}

/// A token counts nothing and stops the run once set.
impl Progress for Cancel {
    fn total(&self, _: u64) {}
    fn inc(&self, _: u64) {}
    fn stopped(&self) -> bool {
        self.is_cancelled()
    }
}

/// A closure counting the units done (the total is ignored).
impl<F: Fn(u64) + Sync> Progress for F {
    fn total(&self, _: u64) {}
    fn inc(&self, n: u64) {
        self(n)
    }
}

/// A request to stop, shared between whoever may ask (the CLI's SIGINT
/// handler) and the library's long writers (export, synth, apply, figures),
/// which check it between files and give up cleanly: their staged folder is
/// removed rather than left half-written, and they return
/// `crate::output::interrupted_error`; the readers (a folder's walk, verify, rederive,
/// stats, the records of export) stop between files once it is set, as
/// [`Progress::stopped`] says. The library installs no signal handler; a
/// `Cancel::default()` nobody holds is never set.
#[derive(Debug, Clone, Default)]
pub struct Cancel(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl Cancel {
    /// A fresh token, not set.
    pub fn new() -> Self {
        Self::default()
    }

    /// A token set through `flag` (e.g. by a signal handler that stores `true`).
    pub fn from_flag(flag: std::sync::Arc<std::sync::atomic::AtomicBool>) -> Self {
        Self(flag)
    }

    /// The flag behind the token, to hand to whatever sets it.
    pub fn flag(&self) -> &std::sync::Arc<std::sync::atomic::AtomicBool> {
        &self.0
    }

    /// Asks every holder to stop.
    pub fn cancel(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    /// True once [`Cancel::cancel`] was called (or the flag set).
    pub fn is_cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Two tokens are equal when they are the same token.
impl PartialEq for Cancel {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};

    #[test]
    fn a_closure_counts_and_no_progress_ignores() {
        let done = AtomicU64::new(0);
        let count = |n: u64| {
            done.fetch_add(n, Ordering::Relaxed);
        };
        let p: &dyn Progress = &count;
        p.total(10);
        p.inc(3);
        p.inc(4);
        assert_eq!(done.load(Ordering::Relaxed), 7);
        NoProgress.total(5);
        NoProgress.inc(5);
    }
}
