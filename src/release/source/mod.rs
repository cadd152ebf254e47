//! Where a release's bytes come from: a directory tree or a zip archive, read in
//! place (a zip is never extracted to disk) and never written to.
//!
//! - this file: the [`Source`] trait, [`open_source`], and what both readers share
//!   (the collector of names, bounded reads, name checks);
//! - [`folder`]: a release unpacked on disk;
//! - [`zip`]: a release read in place from a zip (or a zip inside one);
//! - [`zip_checks`]: what a zip's own records say (methods, local headers, the
//!   declared entry count), checked before its entries are trusted;
//! - [`shared_file`]: the archive's bytes, read at positions from many threads.

mod folder;
mod shared_file;
mod zip;
mod zip_checks;

use std::borrow::Cow;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

pub(crate) use self::folder::DirSource;
pub(crate) use self::zip::ZipSource;
pub(crate) use self::zip_checks::entry_overhead;

use crate::error::hint::Limit;
use crate::error::{Error, LimitExceeded, ListingError, Result};
use crate::release::layout;
use crate::release::limits::{Budget, Limits};
pub use crate::release::listing::{Entry, Listing};
use crate::sample::Split;
use crate::vocab::names;

/// The listing issue of a file whose name is not UTF-8: it is left out of the listing,
/// and a copy of the release (`apply`) refuses to run without it.
pub(crate) const NOT_UTF8: &str = "file name is not valid UTF-8 (skipped)";

/// A problem seen while listing a source that does not stop it from being read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ListingIssue {
    /// The entry concerned, as named in the source.
    pub path: String,
    /// What is wrong with it.
    pub problem: String,
}

/// Read-only access to the files of a release.
pub(crate) trait Source: Send + Sync {
    /// The path the user gave, for messages (`outer.zip!/inner.zip` for a zip
    /// read inside another).
    fn location(&self) -> &str;
    /// Every regular file, keyed by relative path in Unicode NFC, archive
    /// litter left out.
    fn entries(&self) -> &Listing;
    /// Entries that were skipped while listing (unsafe names, links that loop…).
    fn issues(&self) -> &[ListingIssue];
    /// Archive and desktop litter left out of the listing ([`names::is_litter`]:
    /// `__MACOSX/`, `._*`, `.DS_Store`, `Thumbs.db`, `desktop.ini`), as named in the source.
    fn ignored(&self) -> &[String];
    /// Reads a whole file, refusing anything over `limit` bytes.
    fn read(&self, path: &str, limit: u64) -> Result<Vec<u8>>;
    /// Reads at most the first `max` bytes of a file.
    fn read_prefix(&self, path: &str, max: u64) -> Result<Vec<u8>>;
    /// True for a zip archive.
    fn is_zip(&self) -> bool;
    /// The resources this run shares ([`Budget`]): bytes held at once, bytes
    /// inflated in all. One per opened source (a zip read inside another shares
    /// the outer one's).
    fn budget(&self) -> &Budget;
    /// The bytes a read of `path` holds at its peak, beyond the bytes
    /// returned (a PPMd decoder's model), and refusals that need no inflation
    /// (a local header that disagrees with the directory). 0 for a folder.
    fn read_overhead(&self, path: &str) -> Result<u64> {
        let _ = path;
        Ok(0)
    }

    /// A printable name for an entry: `location/path` or `location!/path` inside a zip.
    fn display(&self, path: &str) -> String {
        if self.is_zip() {
            format!("{}!/{}", self.location(), path)
        } else {
            Path::new(self.location()).join(path).display().to_string()
        }
    }
}

/// Opens a directory or a zip archive. A zip that holds no release but exactly
/// one other zip (a repository's "download all") is read through to that inner
/// zip, without extracting it. A single image, annotation or CSV file is refused
/// with what to pass instead.
/// A folder's walk stops once `stop` is set ([`Error::Interrupted`]).
pub(crate) fn open_source(
    path: &Path,
    limits: &Limits,
    stop: &crate::vocab::progress::Cancel,
) -> Result<Box<dyn Source>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path.display(), e))?;
    if meta.is_dir() {
        return Ok(Box::new(DirSource::walk(path, limits, stop)?));
    }
    if let Some(reason) = wrong_kind_of_file(path) {
        return Err(Error::NotARelease {
            path: path.display().to_string(),
            reason,
        });
    }
    let outer = ZipSource::open(path, limits)?;
    match outer.wrapped_zip() {
        Some(inner) => Ok(Box::new(outer.open_inner(&inner, limits)?)),
        None => Ok(Box::new(outer)),
    }
}

/// What a single file of the release is and what to pass instead, when `path`
/// names one (by extension: an image, an `.npz`/`.npy`, a `.csv`).
fn wrong_kind_of_file(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    let what = if names::has_extension(name, &layout::IMAGE_EXTENSIONS) {
        "it is one head image"
    } else if names::has_extension(name, &["npz", "npy"]) {
        "it is one annotation file (`bengal-hp inspect FILE.npz` reads it alone)"
    } else if names::has_extension(name, &["csv"]) {
        "it is one metadata CSV"
    } else {
        return None;
    };
    let pass = match release_folder_above(path) {
        Some(root) => format!("pass the release root folder, {}", root.display()),
        None => "pass the release root folder (the one holding train.csv, test.csv, train/ and test/) or the release .zip".to_string(),
    };
    Some(format!("{what}; {pass}"))
}

/// The nearest folder above `path` (itself included, up to four levels up)
/// holding `train.csv` or `test.csv`.
pub(crate) fn release_folder_above(path: &Path) -> Option<PathBuf> {
    path.ancestors()
        .skip(1)
        .take(4)
        .find(|d| {
            Split::ALL
                .iter()
                .any(|s| d.join(layout::csv_path(*s)).is_file())
        })
        .map(Path::to_path_buf)
}

/// Collects the files of a source: litter is set aside, names are put in NFC
/// (the raw name kept in the entry), and two raw names that are one name in
/// NFC are refused.
#[derive(Default)]
struct Collector {
    entries: Vec<(Box<str>, Entry)>,
    ignored: Vec<String>,
    renamed: bool,
}

impl Collector {
    fn push(&mut self, rel: String, mut entry: Entry) {
        if names::is_litter(&rel) {
            self.ignored.push(rel);
            return;
        }
        // ASCII is always NFC: the common case costs one byte scan.
        let key = if rel.is_ascii() {
            rel
        } else {
            match names::nfc(&rel) {
                Cow::Borrowed(_) => rel,
                Cow::Owned(n) => {
                    entry.raw = Some(rel.into_boxed_str());
                    self.renamed = true;
                    n
                }
            }
        };
        self.entries.push((key.into_boxed_str(), entry));
    }

    /// Two different raw names with one NFC form, if any (in listing order).
    fn nfc_collision(&self) -> Option<(String, String)> {
        if !self.renamed {
            return None;
        }
        let mut seen: std::collections::HashMap<&str, &str> = Default::default();
        for (key, e) in &self.entries {
            let raw = e.raw.as_deref().unwrap_or(key);
            if let Some(first) = seen.insert(key, raw) {
                if first != raw {
                    return Some((first.to_string(), raw.to_string()));
                }
            }
        }
        None
    }

    fn nfc_collision_message(a: &str, b: &str) -> String {
        format!(
            "{a:?} and {b:?} are one name once Unicode-normalised (NFC): which file is meant is ambiguous; rename or remove one"
        )
    }
}

/// Buffers are sized up front to a file's known length up to this much; past it
/// they grow as the bytes arrive (a zip entry's declared size may be a lie).
const PREALLOCATE_MAX: u64 = 16 << 20;

fn buffer_for(size: u64) -> Vec<u8> {
    // +1: room for the read that finds the end, so the buffer never grows.
    Vec::with_capacity(size.min(PREALLOCATE_MAX) as usize + 1)
}

/// The refusal of `full`, `len` bytes, over `limit`.
fn too_large(full: &Path, len: u64, limit: u64) -> Error {
    LimitExceeded::new(
        Limit::EntryBytes,
        full.display(),
        format!("{len} bytes"),
        Some(len),
        limit,
    )
    .into()
}

fn read_limited(mut r: impl Read, limit: u64, size: u64, what: &str) -> Result<Vec<u8>> {
    let mut buf = buffer_for(size);
    r.by_ref()
        .take(limit.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(|e| Error::io(what, e))?;
    if buf.len() as u64 > limit {
        // More than its size said: the file grew, or the entry's data ran past it.
        return Err(LimitExceeded::new(
            Limit::EntryBytes,
            what,
            format!("{} bytes or more, as read", limit.saturating_add(1)),
            None,
            limit,
        )
        .into());
    }
    Ok(buf)
}

/// Reads a whole file from disk, refusing one over `limit` bytes from its size
/// before reading any of it (and never reading past `limit` + 1 bytes, should it
/// grow meanwhile).
///
/// The file must be a regular file (or a link to one), confirmed after the
/// open: a FIFO is opened without blocking and refused, and a device such as
/// `/dev/zero` is refused rather than read up to the bound.
pub fn read_file_limited(full: &Path, limit: u64) -> Result<Vec<u8>> {
    let (f, len) = open_regular(full)?;
    if len > limit {
        return Err(too_large(full, len, limit));
    }
    read_limited(f, limit, len, &full.display().to_string())
}

/// [`read_file_limited`] for a file already opened (and checked) by the
/// caller: `len` is its size from `fstat`, `full` names it in errors.
pub(crate) fn read_opened(f: File, len: u64, full: &Path, limit: u64) -> Result<Vec<u8>> {
    if len > limit {
        return Err(too_large(full, len, limit));
    }
    read_limited(f, limit, len, &full.display().to_string())
}

/// Opens a file of a folder release for reading, confirming after the open
/// (fstat) that it is a regular file: a FIFO, socket or device put in a
/// listed file's place is refused, and the open itself does not block on a
/// FIFO (`O_NONBLOCK`, which has no effect on a regular file's reads).
fn open_regular(full: &Path) -> Result<(File, u64)> {
    let mut opts = std::fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.custom_flags(libc::O_NONBLOCK);
    }
    let f = opts.open(full).map_err(|e| Error::io(full.display(), e))?;
    let meta = f.metadata().map_err(|e| Error::io(full.display(), e))?;
    if !meta.is_file() {
        return Err(ListingError::NotRegular {
            path: full.display().to_string(),
            what: not_regular(&meta.file_type()),
        }
        .into());
    }
    Ok((f, meta.len()))
}

use crate::release::beneath::what_is as not_regular;

/// An absolute name (`/x`, `\\x`, `C:x`) or one with a `..` component. The
/// zip crate's `enclosed_name` accepts both when they stay inside the archive
/// (it drops the root and resolves `a/../b`); a release has no reason to hold
/// either, and such a name could shadow a real entry, so they are skipped.
fn is_unsafe_name(raw: &str) -> bool {
    raw.starts_with(['/', '\\'])
        || raw.as_bytes().get(1) == Some(&b':')
        || raw.split(['/', '\\']).any(|c| c == "..")
}

/// A zip entry name as the duplicate test compares it: `\\` read as `/`,
/// leading slashes, empty and `.` components dropped (`./a`, `//a`, `a` and
/// `a\\b` / `a/b` are each one name).
fn normalised_name(raw: &str) -> String {
    raw.split(['/', '\\'])
        .filter(|c| !c.is_empty() && *c != ".")
        .collect::<Vec<_>>()
        .join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry() -> Entry {
        Entry {
            size: 0,
            crc32: None,
            index: None,
            raw: None,
        }
    }

    #[test]
    fn the_collector_sets_litter_aside_and_keys_names_in_nfc() {
        let mut c = Collector::default();
        for p in [
            "__MACOSX/Bengal-HP_RU/._train.csv",
            "Bengal-HP_RU/train/npz_train/._a_0.npz",
            "Bengal-HP_RU/.DS_Store",
            "Bengal-HP_RU/train/npz_train/a_0.npz",
            "Bengal-HP_RU/train/npz_train/Cafe\u{301}_0.npz",
        ] {
            c.push(p.to_string(), entry());
        }
        assert_eq!(c.ignored.len(), 3);
        let keys: Vec<&str> = c.entries.iter().map(|(k, _)| &**k).collect();
        assert_eq!(
            keys,
            [
                "Bengal-HP_RU/train/npz_train/a_0.npz",
                "Bengal-HP_RU/train/npz_train/Caf\u{e9}_0.npz"
            ]
        );
        assert_eq!(c.entries[0].1.raw, None);
        assert_eq!(
            c.entries[1].1.raw.as_deref(),
            Some("Bengal-HP_RU/train/npz_train/Cafe\u{301}_0.npz")
        );
        assert_eq!(c.nfc_collision(), None);
        c.push(
            "Bengal-HP_RU/train/npz_train/Caf\u{e9}_0.npz".into(),
            entry(),
        );
        let (a, b) = c.nfc_collision().unwrap();
        assert_eq!(a, "Bengal-HP_RU/train/npz_train/Cafe\u{301}_0.npz");
        assert_eq!(b, "Bengal-HP_RU/train/npz_train/Caf\u{e9}_0.npz");
    }

    #[test]
    fn single_files_of_a_release_are_told_apart() {
        let p = |s: &str| wrong_kind_of_file(Path::new(s));
        assert!(p("/nowhere/x_0.JPG")
            .unwrap()
            .starts_with("it is one head image; "));
        assert!(p("/nowhere/x_0.npz")
            .unwrap()
            .starts_with("it is one annotation file"));
        assert!(p("/nowhere/train.csv")
            .unwrap()
            .starts_with("it is one metadata CSV; "));
        assert_eq!(p("/nowhere/Bengal-HP_RU.zip"), None);
        assert_eq!(p("/nowhere/download"), None);
    }
}
