//! Checks on the metadata CSVs and the split: `counts.*`, `uploaders.disjoint`,
//! `sources.disjoint`, `split.greedy`, `links.head_to_source`, `metadata.licenses`.

use super::check_id::CheckId;
use std::collections::{BTreeMap, BTreeSet};

use serde_json::json;

use super::profile::Profile;
use super::report::{CheckResult, Status};
use crate::error::hint::Text;
use crate::release::link::{Link, Linker};
use crate::release::metadata::{Field, Metadata};
use crate::release::Release;
use crate::sample::Split;
use crate::vocab::greedy::greedy_split;

/// The two CSVs, each parsed or failed.
pub(crate) struct Csvs {
    /// Train's, or why it failed (the error's text, with its advice).
    pub train: Result<Metadata, Text>,
    /// Test's, or why it failed.
    pub test: Result<Metadata, Text>,
}

impl Csvs {
    /// Reads both.
    pub fn read(release: &Release) -> Self {
        let r = |s| release.metadata(s).map_err(|e| e.text());
        Csvs {
            train: r(Split::Train),
            test: r(Split::Test),
        }
    }

    fn get(&self, s: Split) -> &Result<Metadata, Text> {
        match s {
            Split::Train => &self.train,
            Split::Test => &self.test,
        }
    }

    /// Both, or the first error.
    pub fn both(&self) -> Result<(&Metadata, &Metadata), Text> {
        match (&self.train, &self.test) {
            (Ok(a), Ok(b)) => Ok((a, b)),
            (Err(e), _) | (_, Err(e)) => Err(e.clone()),
        }
    }
}

fn compare(id: CheckId, what: &str, expected: [usize; 2], actual: [usize; 2]) -> CheckResult {
    let ok = expected == actual;
    let message = format!(
        "{what}: train {} / test {} / total {} (expected {} / {} / {})",
        actual[0],
        actual[1],
        actual[0] + actual[1],
        expected[0],
        expected[1],
        expected[0] + expected[1]
    );
    let v = |a: [usize; 2]| json!({"train": a[0], "test": a[1], "total": a[0] + a[1]});
    let mut r = CheckResult::new(id, if ok { Status::Pass } else { Status::Fail }, message)
        .values(v(expected), v(actual));
    if !ok {
        r = r.examples(
            Split::ALL
                .iter()
                .enumerate()
                .filter(|(i, _)| expected[*i] != actual[*i])
                .map(|(i, s)| {
                    format!(
                        "{s}: {} found, {} expected ({:+})",
                        actual[i],
                        expected[i],
                        actual[i] as i64 - expected[i] as i64
                    )
                }),
        );
    }
    r
}

/// `counts.head_images`.
pub(crate) fn head_counts(release: &Release, p: &Profile) -> CheckResult {
    let a = Split::ALL.map(|s| release.files(s).images.len());
    compare(
        CheckId::HeadImages,
        "head images",
        [p.head_images.train, p.head_images.test],
        a,
    )
}

/// `counts.source_images` and `counts.uploaders`.
pub(crate) fn source_counts(csvs: &Csvs, p: &Profile) -> Vec<CheckResult> {
    let mut out = Vec::new();
    let errs: Vec<Text> = Split::ALL
        .iter()
        .filter_map(|&s| csvs.get(s).as_ref().err().cloned())
        .collect();
    if !errs.is_empty() {
        out.push(
            CheckResult::new(
                CheckId::SourceImages,
                Status::Fail,
                "a metadata CSV cannot be read",
            )
            .example_texts(errs.clone()),
        );
        out.push(CheckResult::skip(
            CheckId::Uploaders,
            "a metadata CSV cannot be read",
        ));
        return out;
    }
    let rows = Split::ALL.map(|s| csvs.get(s).as_ref().map(|m| m.records.len()).unwrap_or(0));
    let mut sources = compare(
        CheckId::SourceImages,
        "source images (CSV rows)",
        [p.source_images.train, p.source_images.test],
        rows,
    );
    // Rows whose fields are all empty (a spreadsheet's trailing `,,,,`) are no sources:
    // skipped when parsing, counted here.
    let blank = Split::ALL.map(|s| csvs.get(s).as_ref().map(|m| m.blank_rows).unwrap_or(0));
    if blank.iter().any(|&b| b > 0) {
        let blanks = format!(
            "; {} blank row(s) skipped (train {}, test {})",
            blank[0] + blank[1],
            blank[0],
            blank[1]
        );
        sources.message.push_str(&blanks);
        sources.text = std::mem::take(&mut sources.text).plain(blanks);
        if let Some(a) = sources.actual.as_object_mut() {
            a.insert(
                "blank_rows_skipped".into(),
                json!({"train": blank[0], "test": blank[1]}),
            );
        }
    }
    out.push(sources);
    match uploader_sets(csvs) {
        Ok(sets) => out.push(compare(
            CheckId::Uploaders,
            "distinct uploaders",
            [p.uploaders.train, p.uploaders.test],
            [sets[0].len(), sets[1].len()],
        )),
        Err(e) => out.push(
            CheckResult::new(CheckId::Uploaders, Status::Fail, e.clone()).examples([e.to_string()]),
        ),
    }
    out
}

fn uploader_column_missing(m: &Metadata) -> Option<Text> {
    m.columns.index(Field::Uploader).is_none().then(|| {
        Text::new(format!(
            "{}: no uploader column (looked for {}; the artist is attribution, not the uploader",
            m.path,
            Field::Uploader.aliases().join(", ")
        ))
        .clause(
            "; name it with ",
            crate::error::hint::Hint::NameColumn {
                field: Field::Uploader,
                candidates: Vec::new(),
            },
            "",
        )
        .plain(format!("); header: {}", m.header.join(", ")))
    })
}

/// The distinct uploaders of each split, or why they can't be known.
fn uploader_sets(csvs: &Csvs) -> Result<[BTreeSet<String>; 2], Text> {
    let (tr, te) = csvs.both()?;
    if let Some(e) = uploader_column_missing(tr).or_else(|| uploader_column_missing(te)) {
        return Err(e);
    }
    let set = |m: &Metadata| {
        m.records
            .iter()
            .filter_map(|r| r.uploader().map(str::to_string))
            .collect::<BTreeSet<_>>()
    };
    Ok([set(tr), set(te)])
}

/// `uploaders.disjoint`.
pub(crate) fn uploaders_disjoint(csvs: &Csvs) -> CheckResult {
    let sets = match uploader_sets(csvs) {
        Ok(s) => s,
        Err(e) => return CheckResult::skip(CheckId::UploadersDisjoint, e),
    };
    let both: Vec<&String> = sets[0].intersection(&sets[1]).collect();
    let (tr, te) = csvs
        .both()
        .unwrap_or_else(|_| unreachable!("checked by uploader_sets"));
    let without: Vec<String> = [tr, te]
        .iter()
        .flat_map(|m| {
            m.records
                .iter()
                .filter(|r| r.uploader().is_none())
                .map(|r| format!("{}:{}: {:?} has no uploader", m.path, r.line, r.file()))
        })
        .collect();
    let missing = without.len();
    let status = Status::from_flags(!both.is_empty(), missing > 0);
    let message = if both.is_empty() {
        format!(
            "no uploader appears in both splits{}",
            if missing > 0 {
                format!(" ({missing} row(s) without an uploader)")
            } else {
                String::new()
            }
        )
    } else {
        format!(
            "{} uploader(s) appear in both train.csv and test.csv",
            both.len()
        )
    };
    CheckResult::new(CheckId::UploadersDisjoint, status, message)
        .values(
            json!(0),
            json!({"in_both": both.len(), "rows_without_uploader": missing}),
        )
        .examples(
            both.iter()
                .map(|u| {
                    let n = |m: &Metadata| {
                        m.records
                            .iter()
                            .filter(|r| r.uploader() == Some(u.as_str()))
                            .count()
                    };
                    format!("{u}: {} train row(s), {} test row(s)", n(tr), n(te))
                })
                .collect::<Vec<_>>()
                .into_iter()
                .chain(without),
        )
}

/// `sources.disjoint`: no source file in both CSVs, none twice in one.
pub(crate) fn sources_disjoint(csvs: &Csvs) -> CheckResult {
    let (tr, te) = match csvs.both() {
        Ok(x) => x,
        Err(e) => return CheckResult::skip(CheckId::SourcesDisjoint, e),
    };
    let mut problems = Vec::new();
    let mut dups = 0;
    let mut sets: [BTreeMap<&str, u64>; 2] = [BTreeMap::new(), BTreeMap::new()];
    for (i, m) in [tr, te].into_iter().enumerate() {
        for r in &m.records {
            if let Some(first) = sets[i].insert(r.file(), r.line) {
                dups += 1;
                problems.push(format!(
                    "{}: {:?} on lines {first} and {}",
                    m.path,
                    r.file(),
                    r.line
                ));
                sets[i].insert(r.file(), first);
            }
        }
    }
    let both: Vec<&&str> = sets[0]
        .keys()
        .filter(|k| sets[1].contains_key(**k))
        .collect();
    for f in &both {
        problems.insert(
            0,
            format!(
                "{f:?}: train.csv line {}, test.csv line {}",
                sets[0][**f], sets[1][**f]
            ),
        );
    }
    let ok = problems.is_empty();
    CheckResult::new(
        CheckId::SourcesDisjoint,
        if ok { Status::Pass } else { Status::Fail },
        if ok {
            "no source image in both CSVs, none listed twice".to_string()
        } else {
            format!(
                "{} source image(s) in both CSVs, {dups} duplicate row(s)",
                both.len()
            )
        },
    )
    .values(
        json!({"in_both": 0, "duplicates": 0}),
        json!({"in_both": both.len(), "duplicates": dups}),
    )
    .examples(problems)
}

/// `split.greedy`: the paper's rule reproduces the published split.
pub fn greedy(csvs: &Csvs, p: &Profile) -> CheckResult {
    let id = CheckId::GreedySplit;
    let sets = match uploader_sets(csvs) {
        Ok(s) => s,
        Err(e) => return CheckResult::skip(id, e),
    };
    if !sets[0].is_disjoint(&sets[1]) {
        return CheckResult::skip(
            id,
            "uploaders are not disjoint, so no uploader split exists to re-derive",
        );
    }
    let (tr, te) = csvs
        .both()
        .unwrap_or_else(|_| unreachable!("checked by uploader_sets"));
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for r in tr.records.iter().chain(&te.records) {
        if let Some(u) = r.uploader() {
            *counts.entry(u.to_string()).or_default() += 1;
        }
    }
    let pairs: Vec<(String, usize)> = counts.into_iter().collect();
    let g = greedy_split(&pairs, p.train_fraction);
    let to_test: Vec<&String> = sets[0].iter().filter(|u| g.test.contains(*u)).collect();
    let to_train: Vec<&String> = sets[1].iter().filter(|u| g.train.contains(*u)).collect();
    let ok = to_test.is_empty() && to_train.is_empty();
    let n = |u: &String| {
        pairs
            .iter()
            .find(|(x, _)| x == u)
            .map(|(_, c)| *c)
            .unwrap_or(0)
    };
    let message = if ok {
        format!(
            "re-running the rule ({:.0}% of sources, uploaders by count desc, ties by name) gives the published split: {} / {} uploaders, {} / {} sources",
            100.0 * p.train_fraction,
            g.train.len(),
            g.test.len(),
            g.train_sources,
            g.test_sources
        )
    } else {
        format!("{} published-train uploader(s) would go to test, {} published-test uploader(s) to train", to_test.len(), to_train.len())
    };
    CheckResult::new(id, if ok { Status::Pass } else { Status::Fail }, message)
        .values(
            json!({"train_uploaders": g.train.len(), "test_uploaders": g.test.len(), "train_sources": g.train_sources, "test_sources": g.test_sources}),
            json!({"train_uploaders": sets[0].len(), "test_uploaders": sets[1].len(), "train_sources": tr.records.len(), "test_sources": te.records.len()}),
        )
        .examples(
            to_test
                .iter()
                .map(|u| format!("{u} ({} sources): published in train, the rule puts it in test", n(u)))
                .chain(to_train.iter().map(|u| format!("{u} ({} sources): published in test, the rule puts it in train", n(u)))),
        )
}

/// The share of heads the naming scheme must link for an unlinked head to fail
/// `links.head_to_source` (below it, the scheme is in doubt and it warns).
pub(crate) const LINK_SCHEME_SHARE: f64 = 0.95;

/// `links.head_to_source`: every head names its source row, in its own split.
pub fn links(release: &Release, csvs: &Csvs) -> CheckResult {
    let id = CheckId::HeadToSource;
    let (tr, te) = match csvs.both() {
        Ok(x) => x,
        Err(e) => return CheckResult::skip(id, e),
    };
    let linker = Linker::new(&tr.records, &te.records);
    let (mut linked, mut unlinked, mut ambiguous) = (0usize, Vec::new(), Vec::new());
    let mut cross = Vec::new();
    let mut total = 0;
    for split in Split::ALL {
        for img in &release.files(split).images {
            total += 1;
            match linker.link(img) {
                Link::Linked { split: s, index } => {
                    if s == split {
                        linked += 1;
                    } else {
                        let r = if s == Split::Train {
                            &tr.records[index]
                        } else {
                            &te.records[index]
                        };
                        cross.push(format!(
                            "{}: links to {:?} in {s}.csv line {}",
                            release.image_path(split, img),
                            r.file(),
                            r.line
                        ));
                    }
                }
                Link::Unlinked => unlinked.push(release.image_path(split, img)),
                Link::Ambiguous => ambiguous.push(format!(
                    "{}: several source rows match",
                    release.image_path(split, img)
                )),
            }
        }
    }
    // When the scheme links nearly every head, an unlinked head is a missing
    // source row (no uploader to check disjointness by, no licence to attribute):
    // a failure. Below the bar the scheme itself is in doubt: a warning.
    let scheme_holds = (linked + cross.len()) as f64 >= LINK_SCHEME_SHARE * total as f64;
    let status = Status::from_flags(
        !cross.is_empty() || (scheme_holds && !unlinked.is_empty()),
        !unlinked.is_empty() || !ambiguous.is_empty(),
    );
    let scheme = if linked + cross.len() == 0 && total > 0 {
        "no naming scheme detected (tried <source stem>_<k>)"
    } else {
        "<source stem>_<k>.<ext>"
    };
    let mut message = format!(
        "scheme {scheme}: {linked} of {total} heads linked to a source of their split, {} to the other split, {} unlinked, {} ambiguous",
        cross.len(),
        unlinked.len(),
        ambiguous.len()
    );
    if !unlinked.is_empty() {
        message.push_str(if scheme_holds {
            "; an unlinked head has no source row (no uploader, no licence)"
        } else {
            "; the naming scheme links under 95% of the heads, so it is unclear how heads name their sources"
        });
    }
    CheckResult::new(id, status, message)
        .values(json!({"linked": total, "other_split": 0}), json!({"scheme": scheme, "linked": linked, "other_split": cross.len(), "unlinked": unlinked.len(), "ambiguous": ambiguous.len()}))
        .examples(cross.into_iter().chain(ambiguous).chain(unlinked.into_iter().map(|u| format!("{u}: no source row"))))
}

/// True for the free licences Commons accepts for photos: CC BY, CC BY-SA, CC0,
/// public domain (and their versions and ports).
pub(crate) fn is_free_license(s: &str) -> bool {
    let l: String = s
        .to_ascii_lowercase()
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '.' {
                c
            } else {
                ' '
            }
        })
        .collect();
    let words: Vec<&str> = l.split_whitespace().collect();
    let joined = words.join(" ");
    if joined.contains("public domain") || words.first() == Some(&"pd") || joined.starts_with("pd ")
    {
        return true;
    }
    if words.contains(&"cc0") || joined.contains("cc zero") {
        return true;
    }
    let cc = joined.starts_with("cc ")
        || joined.contains("creative commons")
        || joined.starts_with("cc-");
    let restricted = words.iter().any(|w| {
        *w == "nc" || *w == "nd" || w.starts_with("noncommercial") || w.starts_with("noderiv")
    });
    let by = words.iter().any(|w| *w == "by" || *w == "attribution");
    cc && by && !restricted
}

/// `metadata.licenses`.
pub fn licenses(csvs: &Csvs) -> CheckResult {
    let id = CheckId::Licenses;
    let (tr, te) = match csvs.both() {
        Ok(x) => x,
        Err(e) => return CheckResult::skip(id, e),
    };
    let mut bad = Vec::new();
    let mut n = 0;
    for m in [tr, te] {
        let no_lic = m.columns.index(Field::License).is_none();
        let no_art = m.columns.index(Field::Artist).is_none();
        if no_lic || no_art {
            return CheckResult::new(
                id,
                Status::Fail,
                format!(
                    "{}: no {} column (header: {})",
                    m.path,
                    if no_lic {
                        "licence"
                    } else {
                        "attribution (artist/author)"
                    },
                    m.header.join(", ")
                ),
            );
        }
        for r in &m.records {
            n += 1;
            match r.license() {
                None => bad.push(format!(
                    "{}:{}: {:?} has no licence",
                    m.path,
                    r.line,
                    r.file()
                )),
                Some(l) if !is_free_license(l) => bad.push(format!(
                    "{}:{}: {:?} is licensed {l:?}",
                    m.path,
                    r.line,
                    r.file()
                )),
                _ => {}
            }
            if r.artist().is_none() {
                bad.push(format!(
                    "{}:{}: {:?} has no attribution",
                    m.path,
                    r.line,
                    r.file()
                ));
            }
        }
    }
    let ok = bad.is_empty();
    CheckResult::new(
        id,
        if ok { Status::Pass } else { Status::Fail },
        if ok {
            format!("all {n} source rows carry a free licence and an attribution")
        } else {
            format!("{} problem(s) in {n} source rows", bad.len())
        },
    )
    .values(
        json!("CC BY, CC BY-SA, CC0 or public domain, with an attribution"),
        json!({"rows": n, "problems": bad.len()}),
    )
    .examples(bad)
}

#[cfg(test)]
mod tests {
    use super::is_free_license;

    #[test]
    fn licences() {
        for ok in [
            "CC BY-SA 4.0",
            "CC-BY-3.0",
            "cc-by-sa-2.5-in",
            "CC0",
            "Public domain",
            "PD-self",
            "Creative Commons Attribution-Share Alike 3.0",
        ] {
            assert!(is_free_license(ok), "{ok}");
        }
        for bad in [
            "CC BY-NC 4.0",
            "CC BY-NC-SA 2.0",
            "CC BY-ND 4.0",
            "All rights reserved",
            "GFDL",
            "",
        ] {
            assert!(!is_free_license(bad), "{bad}");
        }
    }
}
