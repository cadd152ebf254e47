//! `verify`: is this copy of the release the one the paper describes?
//!
//! Every check has a stable id and ends pass, warn, fail or skip, with the
//! expected and actual figures and up to ten examples. File-level checks share
//! one parallel pass over the files ([`scan`]).

pub(crate) mod check_id;
pub(crate) mod files;
pub(crate) mod manifest;
pub(crate) mod near;
pub mod plausible;
pub(crate) mod profile;
pub(crate) mod report;
pub(crate) mod scan;
pub(crate) mod sources;

pub use check_id::CheckId;
pub use profile::{PerSplit, Profile};
pub use report::{CheckResult, Status, VerifyReport};

use crate::release::Release;

/// How to verify.
#[derive(Debug, Clone)]
pub struct VerifyOptions {
    /// The expected figures.
    pub profile: Profile,
    /// Decode every image (strict JPEG decoding of the whole stream, luma plane
    /// rebuilt) and compare perceptual hashes.
    pub deep: bool,
    /// A manifest or checksum file to compare every file with (`files.manifest`;
    /// skipped without one). Its digests are taken in the same pass as the scan.
    pub manifest: Option<crate::commands::manifest::Expected>,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            profile: Profile::paper(),
            deep: false,
            manifest: None,
        }
    }
}

/// Runs every check. `progress` counts the head images read (with their
/// annotations), and annotation files without an image.
pub fn verify(
    release: &Release,
    opts: &VerifyOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> VerifyReport {
    let p = &opts.profile;
    let (schema, schema_error) = match release.detect_schema() {
        Ok(s) => (Some(s), None),
        Err(e) => (None, Some(e.to_string())),
    };
    // The checks that need no file contents run first, so that the CSVs and
    // their indexes are gone before the scan's per-file facts pile up.
    let mut checks = vec![files::layout(release), sources::head_counts(release, p)];
    let licenses = {
        let csvs = sources::Csvs::read(release);
        checks.extend(sources::source_counts(&csvs, p));
        checks.push(files::pairing(release));
        checks.push(sources::uploaders_disjoint(&csvs));
        checks.push(sources::sources_disjoint(&csvs));
        checks.push(sources::greedy(&csvs, p));
        checks.push(sources::links(release, &csvs));
        sources::licenses(&csvs)
    };
    let digest = opts.manifest.as_ref().map(|m| m.kind);
    let facts = scan::scan(release, schema.as_ref(), opts.deep, digest, progress);
    let (annotation_checks, warnings) =
        files::annotations(release, &facts, schema.as_ref(), schema_error.as_deref());
    checks.extend(annotation_checks);
    checks.push(files::decode(release, &facts, opts.deep));
    checks.push(files::duplicates(release, &facts, opts.deep));
    checks.push(licenses);
    checks.push(manifest::check(release, &facts, opts.manifest.as_ref()));
    debug_assert_eq!(
        checks.iter().map(|c| c.id).collect::<Vec<_>>(),
        CheckId::ALL
    );
    let mut report = VerifyReport::new(release.location().to_string(), p.name.clone(), checks);
    report.warnings = warnings;
    report
}
