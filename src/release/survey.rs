//! The survey of a release's annotation files: one parallel pass over the headers of
//! every `.npz` of both splits, giving the distinct key sets, the unreadable files and the
//! 4-number arrays' values. Made once per release ([`Release::survey`]); schema
//! detection ([`Release::detect_schema`]) and `inspect` ([`crate::commands::inspect::inspect_release`],
//! which re-exports these) both read that one.

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::Release;
use crate::error::Result;
use crate::release::npz::{read_npz_headers_in, NpyArray};
use crate::sample::Split;

/// One distinct key set seen by [`survey_npz`].
#[derive(Debug, Clone)]
pub struct SurveySet {
    /// The arrays of the first file with this key set (headers; values only of
    /// arrays of at most [`SURVEY_VALUES_UP_TO`] elements), sorted by name.
    pub arrays: Vec<NpyArray>,
    /// How many files have it.
    pub files: usize,
    /// The first file (in split and name order) that has it.
    pub example: String,
}

/// Arrays of at most this many elements keep their values in a survey: the
/// 4-number boxes, whose layout is decided from all of them.
pub const SURVEY_VALUES_UP_TO: usize = 4;

/// What one parallel pass over the headers of every annotation file gives:
/// the distinct key sets with their counts, the files that could not be read,
/// and every 4-number array's values (for the bbox layout).
#[derive(Debug, Clone, Default)]
pub struct NpzSurvey {
    /// Annotation files listed (both splits).
    pub files: usize,
    /// The distinct key sets, most common first.
    pub sets: Vec<SurveySet>,
    /// Files that could not be read: split, position in the split's list, why (with its advice).
    pub unreadable: Vec<(Split, usize, crate::error::hint::Text)>,
    /// Every readable 4-number array, by key: split, npz position, the values.
    pub boxes: BTreeMap<String, Vec<(Split, usize, [f64; 4])>>,
}

/// The headers of every annotation file of both splits, read in parallel (npz
/// directory and `.npy` headers only; values just for 4-number arrays): a copy of
/// the release's one survey ([`Release::survey`], read on first use), which both
/// [`Release::detect_schema`] and [`crate::commands::inspect::inspect_release`] use.
pub fn survey_npz(release: &Release) -> NpzSurvey {
    release.survey().clone()
}

/// One annotation file as [`read_all_npz`] read it: its split, its position in
/// the split's list, and its arrays (or why it could not be read).
pub type NpzRead = ((Split, usize), Result<Vec<NpyArray>>);

/// Reads every annotation file of both splits once, in parallel: the headers of
/// every array and the values of those of at most `values_up_to` elements
/// ([`read_npz_headers_in`], charged to the release's budget). Train first, then test, each in list order. A
/// caller that needs both a survey ([`survey_of`]) and the small arrays' values
/// (the labels) reads each file once this way.
pub fn read_all_npz(release: &Release, values_up_to: usize) -> Vec<NpzRead> {
    read_all_npz_with(release, &|_, _| values_up_to)
}

/// [`read_all_npz`] keeping, for the file at position `i` of `split`'s list,
/// the values of arrays of at most `values_up_to(split, i)` elements (a
/// caller that reads some files whole, e.g. a sample it checks, gets them in
/// the same pass).
pub fn read_all_npz_with(
    release: &Release,
    values_up_to: &(dyn Fn(Split, usize) -> usize + Sync),
) -> Vec<NpzRead> {
    let jobs: Vec<(Split, usize)> = Split::ALL
        .iter()
        .flat_map(|&s| (0..release.files(s).npz.len()).map(move |i| (s, i)))
        .collect();
    let limit = release.options().limits.max_entry_bytes;
    jobs.par_iter()
        .map(|&(split, i)| {
            let rel = release.npz_path(split, &release.files(split).npz[i]);
            let read = release.read(&rel).and_then(|bytes| {
                read_npz_headers_in(
                    &release.display(&rel),
                    &bytes,
                    limit,
                    release.budget(),
                    values_up_to(split, i),
                )
            });
            ((split, i), read)
        })
        .collect()
}

/// The survey of files read by [`read_all_npz`]: the key sets (headers only, no
/// values kept), the unreadable files, and every 4-number array's values.
pub fn survey_of(release: &Release, read: &[NpzRead]) -> NpzSurvey {
    let mut survey = NpzSurvey {
        files: read.len(),
        ..Default::default()
    };
    let mut sets: BTreeMap<String, SurveySet> = BTreeMap::new();
    for ((split, i), r) in read {
        let (split, i) = (*split, *i);
        let arrays = match r {
            Ok(a) => a,
            Err(e) => {
                survey.unreadable.push((split, i, e.text()));
                continue;
            }
        };
        let mut arrays: Vec<NpyArray> = arrays
            .iter()
            .map(|a| {
                if let Some(v) = a.values.as_ref().filter(|v| v.len() == 4) {
                    survey.boxes.entry(a.name.clone()).or_default().push((
                        split,
                        i,
                        [v[0], v[1], v[2], v[3]],
                    ));
                }
                NpyArray {
                    values: None,
                    ..a.clone()
                }
            })
            .collect();
        arrays.sort_by(|a, b| a.name.cmp(&b.name));
        let sig = sig_string(&arrays);
        match sets.get_mut(&sig) {
            Some(set) => set.files += 1,
            None => {
                sets.insert(
                    sig,
                    SurveySet {
                        arrays,
                        files: 1,
                        example: release
                            .display(&release.npz_path(split, &release.files(split).npz[i])),
                    },
                );
            }
        }
    }
    survey.sets = sets.into_values().collect();
    survey.sets.sort_by(|a, b| {
        b.files
            .cmp(&a.files)
            .then_with(|| a.example.cmp(&b.example))
    });
    survey
}

/// Files with the same names, dtypes, shapes and readability share a key set.
fn sig_string(arrays: &[NpyArray]) -> String {
    arrays
        .iter()
        .map(|a| format!("{}:{}:{:?}:{}", a.name, a.dtype, a.shape, a.is_readable()))
        .collect::<Vec<_>>()
        .join(";")
}
