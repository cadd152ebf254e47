//! The paper's greedy uploader split.
//!
//! Uploaders are sorted by their number of source images, descending (ties broken
//! by uploader name, ascending); they are assigned to train while the train count
//! is below `fraction` of all source images, and every remaining uploader goes to test.

use std::collections::BTreeSet;

/// The outcome of the greedy rule.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct GreedySplit {
    /// Uploaders assigned to train.
    pub train: BTreeSet<String>,
    /// Uploaders assigned to test.
    pub test: BTreeSet<String>,
    /// Source images in train.
    pub train_sources: usize,
    /// Source images in test.
    pub test_sources: usize,
}

/// Applies the greedy rule to `(uploader, source image count)` pairs.
pub fn greedy_split(counts: &[(String, usize)], fraction: f64) -> GreedySplit {
    let mut sorted: Vec<&(String, usize)> = counts.iter().collect();
    sorted.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    let total: usize = counts.iter().map(|c| c.1).sum();
    let target = fraction * total as f64;
    let mut out = GreedySplit::default();
    for (name, n) in sorted {
        if (out.train_sources as f64) < target {
            out.train.insert(name.clone());
            out.train_sources += n;
        } else {
            out.test.insert(name.clone());
            out.test_sources += n;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_example_by_hand() {
        // total 20, target 16: a(9) -> 9, then b(5) and c(5) tie, b first -> 14 < 16 -> c -> 19.
        let c = |n: &str, k| (n.to_string(), k);
        let s = greedy_split(&[c("c", 5), c("a", 9), c("d", 1), c("b", 5)], 0.8);
        assert_eq!(
            s.train.iter().map(String::as_str).collect::<Vec<_>>(),
            ["a", "b", "c"]
        );
        assert_eq!(s.test.iter().map(String::as_str).collect::<Vec<_>>(), ["d"]);
        assert_eq!((s.train_sources, s.test_sources), (19, 1));
    }
}
