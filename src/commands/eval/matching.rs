//! Matching prediction rows to labels by image file name.
//!
//! A prediction's image value is reduced to its file name (the part after the last `/` or
//! `\`). It matches a label whose file name is equal; otherwise a label whose stem (the name
//! without its last extension) equals the value; otherwise a label whose stem equals the
//! value's stem (so `Foo_0.png` finds `Foo_0.jpg`). More than one candidate at the first step
//! that finds any is an ambiguity, which is an error. Names are compared in NFC.

use std::collections::HashMap;

use crate::error::hint::Hint;
use crate::error::{Error, Result};

use super::{Label, Predictions, SplitSel};

use crate::vocab::names::nfc;
pub use crate::vocab::names::{basename, stem};

/// Labels indexed by file name and by stem.
pub(crate) struct LabelIndex<'a> {
    by_name: HashMap<&'a str, Vec<usize>>,
    by_stem: HashMap<&'a str, Vec<usize>>,
}

/// The outcome of a lookup: label positions (into `labels`).
enum Lookup {
    Found(usize),
    Unknown,
    Ambiguous(Vec<usize>),
}

impl<'a> LabelIndex<'a> {
    /// Indexes `labels[i]` for every `i` in `which`.
    pub(crate) fn new(labels: &'a [Label], which: &[usize]) -> Self {
        let mut by_name: HashMap<&str, Vec<usize>> = HashMap::new();
        let mut by_stem: HashMap<&str, Vec<usize>> = HashMap::new();
        for &i in which {
            let name = basename(&labels[i].image);
            by_name.entry(name).or_default().push(i);
            by_stem.entry(stem(name)).or_default().push(i);
        }
        Self { by_name, by_stem }
    }

    fn lookup(&self, value: &str) -> Lookup {
        // Label names come from the listing, which is in NFC; a predictions file
        // written on macOS may hold the decomposed form.
        let value = nfc(value);
        let name = basename(&value);
        let s = stem(name);
        let steps = [
            self.by_name.get(name),
            self.by_stem.get(name),
            if s != name { self.by_stem.get(s) } else { None },
        ];
        for hits in steps.into_iter().flatten() {
            match hits.as_slice() {
                [] => {}
                [one] => return Lookup::Found(*one),
                many => return Lookup::Ambiguous(many.to_vec()),
            }
        }
        Lookup::Unknown
    }
}

fn perr(preds: &Predictions, line: u64, message: String) -> Error {
    Error::Predictions {
        path: preds.path.clone(),
        line,
        message,
    }
}

/// For each selected label (by position in `selected`), the row of the prediction that matched it.
pub(crate) fn match_predictions(
    preds: &Predictions,
    labels: &[Label],
    selected: &[usize],
    index: &LabelIndex,
    all_index: &LabelIndex,
    split: SplitSel,
) -> Result<Vec<Option<usize>>> {
    let pos: HashMap<usize, usize> = selected.iter().enumerate().map(|(k, &i)| (i, k)).collect();
    let mut slots: Vec<Option<usize>> = vec![None; selected.len()];
    let mut line_of: Vec<u64> = vec![0; selected.len()];
    for (r, row) in preds.rows.iter().enumerate() {
        let i = match index.lookup(&row.image) {
            Lookup::Found(i) => i,
            Lookup::Ambiguous(many) => {
                let names: Vec<String> = many
                    .iter()
                    .map(|&i| format!("{} ({})", labels[i].image, labels[i].split))
                    .collect();
                return Err(perr(
                    preds,
                    row.line,
                    format!(
                        "image {:?} is ambiguous: it matches {}; give the full file name",
                        row.image,
                        names.join(", ")
                    ),
                ));
            }
            Lookup::Unknown => {
                let hint = match all_index.lookup(&row.image) {
                    Lookup::Found(i) => format!(
                        " (it is in the {} split, but the {} split is evaluated)",
                        labels[i].split,
                        split.name()
                    ),
                    _ => String::new(),
                };
                return Err(perr(
                    preds,
                    row.line,
                    format!("prediction for unknown image {:?}{hint}", row.image),
                ));
            }
        };
        // `index` only holds selected labels, so `i` is in `pos`.
        let Some(&k) = pos.get(&i) else {
            return Err(perr(
                preds,
                row.line,
                format!("internal: {:?} not selected", row.image),
            ));
        };
        if slots[k].is_some() {
            return Err(perr(
                preds,
                row.line,
                format!(
                    "duplicate prediction for {}: {:?} matches the same image as line {}",
                    labels[i].image, row.image, line_of[k]
                ),
            ));
        }
        slots[k] = Some(r);
        line_of[k] = row.line;
    }
    Ok(slots)
}

/// The error for labelled images that have no prediction (`missing` are positions into `selected`).
pub(crate) fn missing_error(
    preds: &Predictions,
    labels: &[Label],
    selected: &[usize],
    missing: &[usize],
    split: SplitSel,
) -> Error {
    let shown: Vec<&str> = missing
        .iter()
        .take(5)
        .map(|&k| labels[selected[k]].image.as_str())
        .collect();
    let more = if missing.len() > shown.len() {
        format!(" and {} more", missing.len() - shown.len())
    } else {
        String::new()
    };
    Error::Csv {
        path: preds.path.clone(),
        line: None,
        message: String::new(),
    }
    .advised(
        Hint::AllowMissing,
        crate::error::hint::Text::new(format!(
            "{} labelled image(s) of the {} split have no prediction: {}{more}",
            missing.len(),
            split.name(),
            shown.join(", ")
        ))
        .clause(
            " (pass ",
            Hint::AllowMissing,
            " to score the rest and report coverage)",
        ),
    )
}
