//! `files.manifest`: every file of the copy present with the size and digest a
//! manifest (or a `sha256sum` / `md5sum` file) gives for it.

use super::check_id::CheckId;
use std::collections::HashMap;

use serde_json::json;

use super::report::{CheckResult, Status, MAX_EXAMPLES};
use super::scan::ScanFacts;
use crate::commands::manifest::{compare, ActualFile, Expected};
use crate::release::Release;

/// The check id.
pub(crate) const ID: CheckId = CheckId::Manifest;

/// Compares the copy with `expected`. Images and annotations were digested by
/// the scan (`facts`); the few other files (CSVs, `demo.py`, extras) are read here.
pub fn check(release: &Release, facts: &ScanFacts, expected: Option<&Expected>) -> CheckResult {
    let Some(expected) = expected else {
        let hint = crate::error::hint::Hint::Manifest;
        return CheckResult::skip(
            ID,
            crate::error::hint::Text::new("no manifest given").clause(" (", hint.clone(), ")"),
        )
        .hint(hint);
    };
    let mut scanned: HashMap<String, Option<&str>> = HashMap::new();
    for i in facts.images() {
        let rel = release.image_path(i.split, i.name(release));
        scanned.insert(rel, i.digest.as_deref());
    }
    for n in facts.npz() {
        let rel = release.npz_path(n.split, n.name(release));
        scanned.insert(rel, n.digest.as_deref());
    }
    let actual: Vec<ActualFile> = release
        .file_paths()
        .map(|(path, size)| {
            let digest = match scanned.get(path) {
                Some(d) => d.map(str::to_string),
                None => release.read(path).ok().map(|b| expected.kind.hex(&b)),
            };
            ActualFile {
                path: path.to_string(),
                size,
                digest,
            }
        })
        .collect();
    let c = compare(expected, &actual);
    let status = Status::from_flags(!c.is_clean(), false);
    let message = if c.is_clean() {
        format!(
            "all {} files of {} match ({})",
            c.matched,
            expected.source,
            expected.kind.name()
        )
    } else {
        format!(
            "against {}: {} match, {} missing, {} extra, {} changed",
            expected.source,
            c.matched,
            c.missing.len(),
            c.extra.len(),
            c.changed.len()
        )
    };
    let first = |v: &[String]| v.iter().take(MAX_EXAMPLES).cloned().collect::<Vec<_>>();
    let examples: Vec<String> = c
        .missing
        .iter()
        .map(|p| format!("{p}: missing"))
        .take(MAX_EXAMPLES)
        .chain(c.extra.iter().map(|p| format!("{p}: not in the manifest")))
        .take(MAX_EXAMPLES)
        .chain(c.changed.iter().cloned())
        .collect();
    CheckResult::new(ID, status, message)
        .values(
            json!({"files": expected.files.len(), "digest": expected.kind.name(), "source": expected.source}),
            json!({
                "matched": c.matched,
                "missing": c.missing.len(),
                "extra": c.extra.len(),
                "changed": c.changed.len(),
                "missing_examples": first(&c.missing),
                "extra_examples": first(&c.extra),
                "changed_examples": first(&c.changed),
            }),
        )
        .examples(examples)
}
