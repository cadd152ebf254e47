//! Linking head images to the source rows they were cropped from.
//!
//! The scheme tried is `<source stem>_<k>.<ext>` (also `-<k>`, or the bare
//! stem), comparing stems case-insensitively with spaces and underscores equal.

use std::collections::HashMap;

use serde::Serialize;

use crate::release::metadata::{SourceRecord, SourceRow};
use crate::sample::Split;
use crate::vocab::names::stem;

/// The normal form of a stem used for matching.
pub(crate) fn link_key(s: &str) -> String {
    s.trim()
        .chars()
        .map(|c| if c == ' ' || c == '-' { '_' } else { c })
        .flat_map(char::to_lowercase)
        .collect()
}

/// Where one head image links to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub enum Link {
    /// Exactly one source row, in the given split, at the given record index.
    Linked {
        /// Split of the source row.
        split: Split,
        /// Index into that split's records.
        index: usize,
    },
    /// No source row matches.
    Unlinked,
    /// Several source rows match.
    Ambiguous,
}

/// The rows one key names: almost always one, kept inline.
#[derive(Debug, Clone)]
enum Rows {
    One(Split, u32),
    Many(Vec<(Split, u32)>),
}

/// A lookup from head-image names to source rows of both splits. Kept compact
/// (a boxed key and an inline row per source file), since a CSV may hold
/// millions of rows.
#[derive(Debug, Default)]
pub struct Linker {
    by_key: HashMap<Box<str>, Rows>,
}

impl Linker {
    /// Indexes the source rows of both splits.
    pub fn new(train: &[SourceRecord], test: &[SourceRecord]) -> Self {
        Self::from_files(
            train.iter().map(SourceRecord::file),
            test.iter().map(SourceRecord::file),
        )
    }

    /// Indexes source file names of both splits, in row order.
    pub(crate) fn from_files<'s>(
        train: impl Iterator<Item = &'s str>,
        test: impl Iterator<Item = &'s str>,
    ) -> Self {
        let mut by_key: HashMap<Box<str>, Rows> = HashMap::new();
        let both = train
            .enumerate()
            .map(|(i, f)| (Split::Train, i, f))
            .chain(test.enumerate().map(|(i, f)| (Split::Test, i, f)));
        for (split, i, file) in both {
            // Row indices past u32 cannot occur: rows are bounded far below.
            let i = u32::try_from(i).unwrap_or(u32::MAX);
            let key = link_key(stem(file)).into_boxed_str();
            match by_key.get_mut(&key) {
                None => {
                    by_key.insert(key, Rows::One(split, i));
                }
                Some(Rows::One(s0, i0)) => {
                    let first = (*s0, *i0);
                    by_key.insert(key, Rows::Many(vec![first, (split, i)]));
                }
                Some(Rows::Many(v)) => v.push((split, i)),
            }
        }
        by_key.shrink_to_fit();
        Self { by_key }
    }

    /// Links one head image by name.
    pub fn link(&self, image: &str) -> Link {
        let key = link_key(stem(image));
        let mut candidates = vec![key.as_str()];
        if let Some((base, k)) = key.rsplit_once('_') {
            if !k.is_empty() && k.chars().all(|c| c.is_ascii_digit()) {
                candidates.insert(0, base);
            }
        }
        for c in candidates {
            match self.by_key.get(c) {
                Some(Rows::One(split, index)) => {
                    return Link::Linked {
                        split: *split,
                        index: *index as usize,
                    }
                }
                Some(Rows::Many(v)) if v.len() > 1 => return Link::Ambiguous,
                Some(Rows::Many(v)) if v.len() == 1 => {
                    return Link::Linked {
                        split: v[0].0,
                        index: v[0].1 as usize,
                    }
                }
                _ => {}
            }
        }
        Link::Unlinked
    }
}

/// A [`Linker`] over both splits' metadata rows that hands back the row itself.
/// Exact repeats of a file name within one split are indexed once (they list one
/// source image twice; they are not two candidates).
#[derive(Debug)]
pub struct SourceIndex<'a> {
    records: [Vec<&'a SourceRecord>; 2],
    linker: Linker,
    /// The rows as owned strings, made on the first [`SourceIndex::source_of`].
    rows: std::sync::OnceLock<[Vec<SourceRow>; 2]>,
}

impl<'a> SourceIndex<'a> {
    /// Indexes `[train rows, test rows]`.
    pub fn new(recs: &'a [Vec<SourceRecord>; 2]) -> Self {
        let records = [0, 1].map(|i| {
            let mut seen = std::collections::HashSet::new();
            recs[i]
                .iter()
                .filter(|r| seen.insert(r.file()))
                .collect::<Vec<_>>()
        });
        let linker = Linker::from_files(
            records[0].iter().map(|r| r.file()),
            records[1].iter().map(|r| r.file()),
        );
        Self {
            records,
            linker,
            rows: std::sync::OnceLock::new(),
        }
    }

    /// The metadata row a head image links to, when exactly one matches.
    pub(crate) fn record_of(&self, image: &str) -> Option<&'a SourceRecord> {
        match self.linker.link(image) {
            Link::Linked { split, index } => {
                let i = usize::from(split == Split::Test);
                self.records[i].get(index).copied()
            }
            Link::Unlinked | Link::Ambiguous => None,
        }
    }

    /// [`SourceIndex::record_of`] with the row's fields as owned strings (the
    /// rows are converted once, on the first call).
    pub fn source_of(&self, image: &str) -> Option<&SourceRow> {
        let rows = self
            .rows
            .get_or_init(|| [0, 1].map(|i| self.records[i].iter().map(|r| r.to_row()).collect()));
        match self.linker.link(image) {
            Link::Linked { split, index } => rows[usize::from(split == Split::Test)].get(index),
            Link::Unlinked | Link::Ambiguous => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(split: Split, file: &str) -> SourceRecord {
        SourceRecord::new(split, 2, file, None, None, None, None, None).unwrap()
    }

    #[test]
    fn links_by_stem_and_index() {
        let train = [
            rec(Split::Train, "Baul singer at Kushtia (2019).jpg"),
            rec(Split::Train, "A.jpg"),
        ];
        let test = [rec(Split::Test, "B_2.JPG"), rec(Split::Test, "a.png")];
        let l = Linker::new(&train, &test);
        assert_eq!(
            l.link("Baul_singer_at_Kushtia_(2019)_3.jpg"),
            Link::Linked {
                split: Split::Train,
                index: 0
            }
        );
        // "B_2" exists as a source stem itself: the head "B_2_0" links to it.
        assert_eq!(
            l.link("B_2_0.jpg"),
            Link::Linked {
                split: Split::Test,
                index: 0
            }
        );
        assert_eq!(l.link("A_0.jpg"), Link::Ambiguous);
        assert_eq!(l.link("C_1.jpg"), Link::Unlinked);
    }

    #[test]
    fn source_index_counts_a_repeated_row_once() {
        let recs = [
            vec![
                rec(Split::Train, "A.jpg"),
                rec(Split::Train, "B.jpg"),
                rec(Split::Train, "A.jpg"),
            ],
            vec![rec(Split::Test, "C.jpg"), rec(Split::Test, "b.jpg")],
        ];
        let idx = SourceIndex::new(&recs);
        // The plain linker sees two "A" rows; the index sees one.
        assert_eq!(
            Linker::new(&recs[0], &recs[1]).link("A_0.jpg"),
            Link::Ambiguous
        );
        assert_eq!(
            idx.source_of("A_0.jpg").map(|r| r.file.as_str()),
            Some("A.jpg")
        );
        assert_eq!(idx.source_of("C_3.jpg").map(|r| r.split), Some(Split::Test));
        // "B.jpg" (train) and "b.jpg" (test) are two files with one key.
        assert_eq!(idx.source_of("B_0.jpg"), None);
        assert_eq!(idx.source_of("D_0.jpg"), None);
    }
}
