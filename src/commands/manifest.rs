//! Pinning a copy: a manifest of every file of the release (root-relative path,
//! size, SHA-256), and the comparison of a copy against a manifest, or against a
//! `sha256sum` / `md5sum` file as data repositories publish them.
//!
//! Paths are relative to the release root, so the folder, the folder holding it,
//! the zip and a zip holding the zip give the same manifest, byte for byte.

use std::collections::BTreeMap;

use md5::Md5;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, ManifestError, Result};
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::Split;

/// The digest a manifest or checksum file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DigestKind {
    /// SHA-256 (what `manifest` writes and `sha256sum` prints).
    Sha256,
    /// MD5 (`md5sum`).
    Md5,
}

impl DigestKind {
    /// The lower-case hex digest of `bytes`.
    pub fn hex(self, bytes: &[u8]) -> String {
        match self {
            DigestKind::Sha256 => hex::encode(Sha256::digest(bytes)),
            DigestKind::Md5 => hex::encode(Md5::digest(bytes)),
        }
    }

    /// The number of hex digits of this digest.
    pub fn hex_len(self) -> usize {
        match self {
            DigestKind::Sha256 => 64,
            DigestKind::Md5 => 32,
        }
    }

    /// `"sha256"` or `"md5"`.
    pub fn name(self) -> &'static str {
        match self {
            DigestKind::Sha256 => "sha256",
            DigestKind::Md5 => "md5",
        }
    }
}

/// One file of a manifest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ManifestFile {
    /// Path relative to the release root, `/`-separated, NFC.
    pub path: String,
    /// Size in bytes.
    pub size: u64,
    /// Lower-case hex SHA-256 of the bytes.
    pub sha256: String,
}

/// What one split holds, as counted when the manifest was written.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SplitCounts {
    /// Head images.
    pub head_images: usize,
    /// Annotation files.
    pub annotations: usize,
    /// Rows of the split's metadata CSV (`null` when it cannot be read).
    pub source_rows: Option<usize>,
}

/// A manifest: one JSON document pinning a copy of the release.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Manifest {
    /// `"bengal-hp"`.
    pub tool: String,
    /// The tool's version.
    pub version: String,
    /// The annotation schema detected (`null` when none was).
    pub schema: Option<Schema>,
    /// Counts per split.
    pub counts: BTreeMap<Split, SplitCounts>,
    /// How many files, and their total size in bytes.
    pub total_files: usize,
    /// Total size in bytes.
    pub total_bytes: u64,
    /// Every file, sorted by path.
    pub files: Vec<ManifestFile>,
    /// Entries of the copy that are not in `files` because the listing skipped
    /// them (an unsafe name, an encrypted entry, a link leaving the release…),
    /// each with why: a manifest that leaves something out says so (the CLI
    /// then exits 1). Archive litter (`__MACOSX/`…) is not listed here.
    pub left_out: Vec<LeftOut>,
}

/// One entry a manifest left out, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct LeftOut {
    /// The entry, as the source names it.
    pub path: String,
    /// Why it was skipped.
    pub problem: String,
}

/// Digests every file of the release (in parallel, each read once, bounded by the
/// entry limit). `progress` is told the number of files and counts each.
pub fn build(
    release: &Release,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<Manifest> {
    let paths: Vec<(&str, u64)> = release.file_paths().collect();
    progress.total(paths.len() as u64);
    let files = paths
        .par_iter()
        .map(|&(path, _)| {
            if progress.stopped() {
                return Err(Error::Interrupted);
            }
            let bytes = release.read(path)?;
            progress.inc(1);
            Ok(ManifestFile {
                path: path.to_string(),
                size: bytes.len() as u64,
                sha256: DigestKind::Sha256.hex(&bytes),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let counts = Split::ALL
        .into_iter()
        .map(|s| {
            let f = release.files(s);
            let rows = release.metadata(s).ok().map(|m| m.records.len());
            (
                s,
                SplitCounts {
                    head_images: f.images.len(),
                    annotations: f.npz.len(),
                    source_rows: rows,
                },
            )
        })
        .collect();
    Ok(Manifest {
        tool: "bengal-hp".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        schema: release.detect_schema().ok(),
        counts,
        total_files: files.len(),
        total_bytes: files.iter().map(|f| f.size).sum(),
        files,
        left_out: release
            .listing_issues()
            .iter()
            .map(|i| LeftOut {
                path: i.path.clone(),
                problem: i.problem.clone(),
            })
            .collect(),
    })
}

impl Manifest {
    /// The pretty-printed JSON document, ending with a newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("a manifest always serialises");
        s.push('\n');
        s
    }

    /// The `sha256sum` text format: `<digest>  <path>` per line, in GNU's
    /// escaped form for a path holding a backslash, a newline or a carriage
    /// return (the line starts with a backslash, and those are written as
    /// backslash-backslash, backslash-n and backslash-r), so that
    /// `sha256sum -c` and [`parse_expected`] read it back.
    pub fn to_sha256sum(&self) -> String {
        self.files
            .iter()
            .map(|f| sha256sum_line(&f.sha256, &f.path))
            .collect()
    }
}

/// One `sha256sum` line for `path` (GNU coreutils' escaping, as its
/// `src/digest.c` writes a file name holding a backslash, a newline or a
/// carriage return; learned from coreutils' documentation of `--check`).
pub fn sha256sum_line(digest: &str, path: &str) -> String {
    if path.contains(['\\', '\n', '\r']) {
        let escaped = path
            .replace('\\', "\\\\")
            .replace('\n', "\\n")
            .replace('\r', "\\r");
        format!("\\{digest}  {escaped}\n")
    } else {
        format!("{digest}  {path}\n")
    }
}

/// A GNU-escaped file name read back (backslash-backslash, backslash-n and
/// backslash-r); `None` for any other escape.
fn unescape_gnu(path: &str) -> Option<String> {
    let mut out = String::with_capacity(path.len());
    let mut chars = path.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        out.push(match chars.next()? {
            '\\' => '\\',
            'n' => '\n',
            'r' => '\r',
            _ => return None,
        });
    }
    Some(out)
}

/// The longest line of a checksum file read: a path is at most 4 KiB on
/// Linux, so a longer line is not a checksum line (and is refused before
/// it is split or echoed).
pub(crate) const MAX_CHECKSUM_LINE: usize = 64 * 1024;

impl Manifest {}

/// One file a manifest or checksum file expects.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExpectedFile {
    /// Root-relative path.
    pub path: String,
    /// Size, when the file says it (a manifest does; checksum files don't).
    pub size: Option<u64>,
    /// Lower-case hex digest.
    pub digest: String,
}

/// What a manifest or checksum file expects of a copy.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expected {
    /// The file it was read from.
    pub source: String,
    /// Which digest it holds.
    pub kind: DigestKind,
    /// The files, in the order given.
    pub files: Vec<ExpectedFile>,
}

#[derive(Deserialize)]
struct ManifestIn {
    files: Vec<ManifestFile>,
}

/// Reads a manifest written by [`Manifest::to_json`], or a `sha256sum` / `md5sum`
/// text file (`<hex>  <path>` or `<hex> *<path>` per line; `#` lines and blank
/// lines skipped). Paths lose a leading `./`; when every path starts with one
/// common folder (`Bengal-HP_RU/train.csv`), it is taken as the root and dropped.
pub fn parse_expected(source: &str, text: &str) -> Result<Expected> {
    parse_expected_bounded(
        source,
        text,
        crate::release::limits::Limits::default().max_entries,
    )
}

/// [`parse_expected`] listing at most `max_files` files (more is refused,
/// as a release of more files would be). A checksum line is at most
/// [`MAX_CHECKSUM_LINE`] bytes; a file listed twice is refused (`sha256sum -c`
/// checks both lines, a map would keep one). GNU's escaped lines (a leading
/// backslash) are read.
pub fn parse_expected_bounded(source: &str, text: &str, max_files: usize) -> Result<Expected> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let bad = |line: usize, message: String| -> Error {
        ManifestError::Line {
            file: source.to_string(),
            line,
            message,
        }
        .into()
    };
    let (kind, mut files) = if text.trim_start().starts_with('{') {
        let m: ManifestIn = serde_json::from_str(text).map_err(|e| {
            // serde_json's message quotes the offending value whole: escaped and cut
            // (a checksum_file fuzz find: a 4 KB message).
            ManifestError::NotAManifest {
                file: source.to_string(),
                message: crate::vocab::untrusted::escape(&e.to_string()),
            }
        })?;
        // A digest that is not 64 hex digits is refused (found by the
        // checksum_file fuzzer: 65 characters with a `$` were accepted).
        if let Some(f) = m
            .files
            .iter()
            .find(|f| f.sha256.len() != 64 || !f.sha256.bytes().all(|b| b.is_ascii_hexdigit()))
        {
            return Err(ManifestError::DigestNotHex {
                file: source.to_string(),
                path: crate::vocab::untrusted::escape(&f.path),
                digest: crate::vocab::untrusted::escape(&f.sha256),
            }
            .into());
        }
        let files = m
            .files
            .into_iter()
            .map(|f| ExpectedFile {
                path: f.path,
                size: Some(f.size),
                digest: f.sha256.to_ascii_lowercase(),
            })
            .collect();
        (DigestKind::Sha256, files)
    } else {
        let mut kind = None;
        let mut files = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim_end_matches('\r');
            if line.len() > MAX_CHECKSUM_LINE {
                return Err(bad(
                    i + 1,
                    format!(
                        "a line of {} bytes, more than {MAX_CHECKSUM_LINE}: not a checksum line (it starts {})",
                        line.len(),
                        crate::render::escape(line)
                    ),
                ));
            }
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            if files.len() >= max_files {
                return Err(crate::error::LimitExceeded::new(
                    crate::error::hint::Limit::Entries,
                    format!("{source}:{}", i + 1),
                    format!("{} files listed or more", max_files.saturating_add(1)),
                    None,
                    max_files as u64,
                )
                .into());
            }
            let (escaped, line) = match line.strip_prefix('\\') {
                Some(rest) => (true, rest),
                None => (false, line),
            };
            let (digest, rest) = line.split_once(' ').ok_or_else(|| {
                bad(
                    i + 1,
                    format!(
                        "expected `<digest>  <path>`, found {}",
                        crate::render::escape(line)
                    ),
                )
            })?;
            let path = rest
                .strip_prefix(' ')
                .or_else(|| rest.strip_prefix('*'))
                .unwrap_or(rest);
            let path = if escaped {
                unescape_gnu(path).ok_or_else(|| {
                    bad(
                        i + 1,
                        format!(
                            "an escaped line (starting with a backslash) whose name {} holds an escape other than \\\\, \\n or \\r",
                            crate::render::escape(path)
                        ),
                    )
                })?
            } else {
                path.replace('\\', "/")
            };
            let k = match digest.len() {
                64 => DigestKind::Sha256,
                32 => DigestKind::Md5,
                n => {
                    return Err(bad(
                        i + 1,
                        format!("a digest of {n} characters: neither SHA-256 (64) nor MD5 (32)"),
                    ))
                }
            };
            if !digest.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(bad(
                    i + 1,
                    format!("{} is not a hex digest", crate::render::escape(digest)),
                ));
            }
            if *kind.get_or_insert(k) != k {
                return Err(bad(
                    i + 1,
                    "SHA-256 and MD5 digests mixed in one file".into(),
                ));
            }
            files.push(ExpectedFile {
                path,
                size: None,
                digest: digest.to_ascii_lowercase(),
            });
        }
        let kind = kind.ok_or_else(|| ManifestError::NoDigests {
            file: source.to_string(),
        })?;
        (kind, files)
    };
    for f in &mut files {
        while let Some(p) = f.path.strip_prefix("./") {
            f.path = p.to_string();
        }
        f.path = crate::vocab::names::nfc(&f.path).into_owned();
    }
    let mut seen = std::collections::HashSet::new();
    if let Some(f) = files.iter().find(|f| !seen.insert(f.path.as_str())) {
        return Err(ManifestError::ListedTwice {
            file: source.to_string(),
            path: crate::render::escape(&f.path),
        }
        .into());
    }
    strip_common_root(&mut files);
    Ok(Expected {
        source: source.to_string(),
        kind,
        files,
    })
}

/// Drops one leading folder that every path shares, when the paths under it look
/// like a release root (one of them is `train.csv` or `test.csv`, or starts with
/// `train/` or `test/`).
fn strip_common_root(files: &mut [ExpectedFile]) {
    let Some(first) = files
        .first()
        .and_then(|f| f.path.split_once('/'))
        .map(|x| x.0)
    else {
        return;
    };
    let prefix = format!("{first}/");
    let all = files.iter().all(|f| f.path.starts_with(&prefix));
    // Only paths under the prefix are cut (never at a byte inside a character:
    // a checksum_file fuzz find).
    let looks_like_root = files
        .iter()
        .filter_map(|f| f.path.strip_prefix(prefix.as_str()))
        .any(|rel| {
            rel == "train.csv"
                || rel == "test.csv"
                || rel.starts_with("train/")
                || rel.starts_with("test/")
        });
    if all && looks_like_root && first != "train" && first != "test" {
        for f in files.iter_mut() {
            if let Some(rel) = f.path.strip_prefix(prefix.as_str()) {
                f.path = rel.to_string();
            }
        }
    }
}

/// A file of the copy, as [`compare`] sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ActualFile {
    /// Root-relative path.
    pub path: String,
    /// Size in bytes.
    pub size: u64,
    /// Digest of the kind the expectation uses; `None` when it could not be read.
    pub digest: Option<String>,
}

/// How a copy differs from a manifest.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct Comparison {
    /// Files that match.
    pub matched: usize,
    /// Expected, not present.
    pub missing: Vec<String>,
    /// Present, not expected.
    pub extra: Vec<String>,
    /// Present with another size or digest: `path: what differs`.
    pub changed: Vec<String>,
}

impl Comparison {
    /// True when nothing is missing, extra or changed.
    pub fn is_clean(&self) -> bool {
        self.missing.is_empty() && self.extra.is_empty() && self.changed.is_empty()
    }
}

/// Compares the files of a copy with what a manifest expects.
pub fn compare(expected: &Expected, actual: &[ActualFile]) -> Comparison {
    let want: BTreeMap<&str, &ExpectedFile> = expected
        .files
        .iter()
        .map(|f| (f.path.as_str(), f))
        .collect();
    let have: BTreeMap<&str, &ActualFile> = actual.iter().map(|f| (f.path.as_str(), f)).collect();
    let mut c = Comparison::default();
    for (path, e) in &want {
        let Some(a) = have.get(path) else {
            c.missing.push(path.to_string());
            continue;
        };
        if let Some(size) = e.size.filter(|&s| s != a.size) {
            c.changed
                .push(format!("{path}: {} bytes, expected {size}", a.size));
        } else {
            match &a.digest {
                None => c.changed.push(format!("{path}: could not be read")),
                Some(d) if *d != e.digest => c.changed.push(format!(
                    "{path}: {} {}…, expected {}…",
                    expected.kind.name(),
                    &d[..12.min(d.len())],
                    &e.digest[..12.min(e.digest.len())]
                )),
                Some(_) => c.matched += 1,
            }
        }
    }
    c.extra = have
        .keys()
        .filter(|p| !want.contains_key(*p))
        .map(|p| p.to_string())
        .collect();
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_json_manifest_digest_that_is_not_64_hex_digits_is_refused() {
        // fuzz/crashes/checksum_file-json-digest-not-hex: 65 characters, one `$`.
        let bad = include_str!("../../fuzz/crashes/checksum_file-json-digest-not-hex");
        let e = parse_expected_bounded("m.json", bad, 10).unwrap_err();
        assert!(
            matches!(&e, Error::Manifest(ManifestError::DigestNotHex { file, path, .. }) if file == "m.json" && path == "a"),
            "{e:?}"
        );
        let good = format!(
            r#"{{"files":[{{"path":"a","size":1,"sha256":"{}"}}]}}"#,
            "e".repeat(64)
        );
        let ok = parse_expected_bounded("m.json", &good, 10).unwrap();
        assert_eq!(ok.files[0].digest, "e".repeat(64));
    }

    #[test]
    fn a_path_shorter_than_the_first_ones_folder_is_not_cut_inside_a_character() {
        // fuzz/crashes/checksum_file-strip-root-char-boundary: the first path's
        // folder is longer than a later path, which ends in a two-byte character.
        let bytes = include_bytes!("../../fuzz/crashes/checksum_file-strip-root-char-boundary");
        let text = String::from_utf8_lossy(bytes);
        let _ = parse_expected_bounded("c.sha256", &text, 1000);
        let d = "d".repeat(64);
        // `aaa/` is 4 bytes; byte 4 of `aaa\u{61e}` is inside its last character.
        let text = format!("{d}  aaa/train.csv\n{d}  aaa\u{61e}\n");
        let e = parse_expected_bounded("c.sha256", &text, 10).unwrap();
        let paths: Vec<&str> = e.files.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(paths, ["aaa/train.csv", "aaa\u{61e}"]);
        let text = format!("{d}  top/train.csv\n{d}  top/test/x.jpg\n");
        let e = parse_expected_bounded("c.sha256", &text, 10).unwrap();
        let paths: Vec<&str> = e.files.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(paths, ["train.csv", "test/x.jpg"]);
    }

    #[test]
    fn a_json_error_does_not_echo_a_long_value() {
        // fuzz/crashes/checksum_file-json-error-echoes-value.
        let bytes = include_bytes!("../../fuzz/crashes/checksum_file-json-error-echoes-value");
        let text = String::from_utf8_lossy(bytes);
        let e = parse_expected_bounded("m.json", &text, 1000)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.json: not a bengal-hp manifest: "), "{e}");
        assert!(e.len() < 1024, "{} bytes", e.len());
    }

    #[test]
    fn digests_match_the_reference_values() {
        // FIPS 180-2 and RFC 1321 test vectors.
        assert_eq!(
            DigestKind::Sha256.hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            DigestKind::Md5.hex(b"abc"),
            "900150983cd24fb0d6963f7d28e17f72"
        );
    }

    #[test]
    fn checksum_files_in_both_spellings() {
        let text = "# made by sha256sum\n\
            ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad  ./Bengal-HP_RU/train.csv\r\n\
            BA7816BF8F01CFEA414140DE5DAE2223B00361A396177A9CB410FF61F20015AD *Bengal-HP_RU/train/npz_train/a.npz\n\n";
        let e = parse_expected("sums.txt", text).unwrap();
        assert_eq!(e.kind, DigestKind::Sha256);
        let paths: Vec<&str> = e.files.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(paths, ["train.csv", "train/npz_train/a.npz"]);
        assert!(e
            .files
            .iter()
            .all(|f| f.digest.starts_with("ba7816") && f.size.is_none()));
        let md5 = parse_expected("m", "900150983cd24fb0d6963f7d28e17f72  test.csv\n").unwrap();
        assert_eq!(md5.kind, DigestKind::Md5);
        assert_eq!(md5.files[0].path, "test.csv");
    }

    #[test]
    fn bad_checksum_lines_name_the_line() {
        let e = parse_expected("s.txt", "abc  x\n").unwrap_err().to_string();
        assert!(e.contains("s.txt:1: a digest of 3 characters"), "{e}");
        let mixed = format!("{}  a\n{}  b\n", "0".repeat(64), "1".repeat(32));
        let e = parse_expected("s.txt", &mixed).unwrap_err().to_string();
        assert!(e.contains("s.txt:2: SHA-256 and MD5 digests mixed"), "{e}");
        let e = parse_expected("s.txt", "\n# only comments\n").unwrap_err();
        assert!(
            matches!(&e, Error::Manifest(ManifestError::NoDigests { file }) if file == "s.txt"),
            "{e:?}"
        );
    }

    #[test]
    fn comparison_names_missing_extra_and_changed() {
        let exp = Expected {
            source: "m".into(),
            kind: DigestKind::Sha256,
            files: vec![
                ExpectedFile {
                    path: "a".into(),
                    size: Some(3),
                    digest: "aa".repeat(32),
                },
                ExpectedFile {
                    path: "b".into(),
                    size: Some(3),
                    digest: "bb".repeat(32),
                },
                ExpectedFile {
                    path: "c".into(),
                    size: Some(3),
                    digest: "cc".repeat(32),
                },
                ExpectedFile {
                    path: "d".into(),
                    size: Some(3),
                    digest: "dd".repeat(32),
                },
            ],
        };
        let act = |p: &str, size, d: &str| ActualFile {
            path: p.into(),
            size,
            digest: Some(d.repeat(32)),
        };
        let got = compare(
            &exp,
            &[
                act("a", 3, "aa"),
                act("b", 4, "bb"),
                act("c", 3, "ee"),
                act("z", 1, "00"),
            ],
        );
        assert_eq!(got.matched, 1);
        assert_eq!(got.missing, ["d"]);
        assert_eq!(got.extra, ["z"]);
        assert_eq!(
            got.changed,
            [
                "b: 4 bytes, expected 3",
                "c: sha256 eeeeeeeeeeee…, expected cccccccccccc…"
            ]
        );
        assert!(!got.is_clean());
    }
}
