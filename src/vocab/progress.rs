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
}

/// A [`Progress`] that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn total(&self, _: u64) {}
    fn inc(&self, _: u64) {}
}

/// A closure counting the units done (the total is ignored).
impl<F: Fn(u64) + Sync> Progress for F {
    fn total(&self, _: u64) {}
    fn inc(&self, n: u64) {
        self(n)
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
