//! Where a release's bytes come from: a directory tree or a zip archive, read in
//! place (a zip is never extracted to disk) and never written to.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rayon::prelude::*;
use std::borrow::Cow;

use crate::error::hint::{Hint, Limit, Text};
use crate::error::{Error, ListingError, Refusal, Result};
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

/// The advice of a file or entry over [`Limits::max_entry_bytes`].
const ENTRY_LIMIT: Hint = Hint::RaiseLimit(Limit::EntryBytes);

/// An [`Error::Refused`] of `kind`, its message to come from its text.
fn refused(kind: Refusal) -> Error {
    Error::Refused {
        kind,
        message: String::new(),
    }
}

/// The refusal of `full`, `len` bytes, over `limit`.
fn too_large(full: &Path, len: u64, limit: u64) -> Error {
    refused(Refusal::EntryBytes).advised(
        ENTRY_LIMIT,
        Text::new(format!(
            "{}: {len} bytes, more than the limit of {limit}",
            full.display()
        ))
        .clause(" (raise it with ", ENTRY_LIMIT, ")"),
    )
}

fn read_limited(mut r: impl Read, limit: u64, size: u64, what: &str) -> Result<Vec<u8>> {
    let mut buf = buffer_for(size);
    r.by_ref()
        .take(limit.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(|e| Error::io(what, e))?;
    if buf.len() as u64 > limit {
        return Err(refused(Refusal::EntryBytes).advised(
            ENTRY_LIMIT,
            Text::new(format!("{what}: larger than the limit of {limit} bytes")).clause(
                " (raise it with ",
                ENTRY_LIMIT,
                ")",
            ),
        ));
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

/// A release unpacked on disk.
#[derive(Debug)]
pub(crate) struct DirSource {
    location: String,
    root: PathBuf,
    entries: Listing,
    issues: Vec<ListingIssue>,
    ignored: Vec<String>,
    budget: Budget,
    /// The folder, every file opened beneath it.
    dir: crate::release::beneath::ReleaseDir,
}

impl DirSource {
    /// Lists every regular file under `root`, following symbolic links that
    /// stay inside it; a link loop, a link leaving `root` (to a file or a
    /// folder: not read, not walked) and a FIFO, socket or device (or a link
    /// to one) are recorded as listing issues and left out. Litter is set aside.
    /// Stops with [`Error::Interrupted`] once `stop` is set (checked at every path
    /// walked).
    pub fn walk(
        root: &Path,
        limits: &Limits,
        stop: &crate::vocab::progress::Cancel,
    ) -> Result<Self> {
        let mut files = Collector::default();
        // The regular files found: path in the listing, on disk, and whether
        // the walk followed a symbolic link to it.
        let mut pending: Vec<(String, PathBuf, bool)> = Vec::new();
        let mut issues = Vec::new();
        let mut leaving = Vec::new();
        let canon_root = std::fs::canonicalize(root).map_err(|e| Error::io(root.display(), e))?;
        // Every folder is walked once, by device and inode: links that reach one folder
        // by several paths (a maze of links with no loop, 2^N paths through N levels)
        // are not walked again. The folders and other non-files walked count against
        // --max-entries as the files do.
        let mut seen_dirs: std::collections::HashSet<(u64, u64)> = Default::default();
        let mut twice = Vec::new();
        let walked = std::cell::Cell::new(0usize);
        let walk = walkdir::WalkDir::new(root)
            .follow_links(true)
            .into_iter()
            .filter_entry(|e| {
                // Files count as the listing's entries below; every other path walked
                // (folders, links to nothing, FIFOs) counts here.
                if !e.file_type().is_file() {
                    walked.set(walked.get() + 1);
                }
                if walked.get() > limits.max_entries || stop.is_cancelled() {
                    return false;
                }
                #[cfg(unix)]
                if e.file_type().is_dir() {
                    use std::os::unix::fs::MetadataExt;
                    if let Ok(m) = e.metadata() {
                        if !seen_dirs.insert((m.dev(), m.ino())) {
                            twice.push(ListingIssue {
                                path: e.path().display().to_string(),
                                problem: "a folder reached again through a symbolic link \
                                          (walked once, not again)"
                                    .into(),
                            });
                            return false;
                        }
                    }
                }
                if e.depth() == 0 || !e.path_is_symlink() {
                    return true;
                }
                match std::fs::canonicalize(e.path()) {
                    Ok(target) if target.starts_with(&canon_root) => true,
                    Ok(target) => {
                        leaving.push(ListingIssue {
                            path: e.path().display().to_string(),
                            problem: format!(
                                "symbolic link leaving the release (to {}; not followed)",
                                crate::vocab::untrusted::escape(&target.display().to_string())
                            ),
                        });
                        false
                    }
                    // A dangling link: reported below as not a regular file.
                    Err(_) => true,
                }
            });
        for item in walk {
            if stop.is_cancelled() {
                return Err(Error::Interrupted);
            }
            let item = match item {
                Ok(i) => i,
                Err(e) => {
                    let path = e
                        .path()
                        .map(|p| p.display().to_string())
                        .unwrap_or_else(|| root.display().to_string());
                    // walkdir's own message repeats the path: the OS error alone.
                    let problem = if e.loop_ancestor().is_some() {
                        "symbolic link loop (not followed)".to_string()
                    } else if let Some(io) = e.io_error() {
                        io.to_string()
                    } else {
                        e.to_string()
                    };
                    issues.push(ListingIssue { path, problem });
                    continue;
                }
            };
            let follow = item.path_is_symlink();
            if !item.file_type().is_file() {
                if !item.file_type().is_dir() {
                    issues.push(ListingIssue {
                        path: item.path().display().to_string(),
                        problem: format!("{} (skipped)", not_regular(&item.file_type())),
                    });
                }
                continue;
            }
            let rel = match item.path().strip_prefix(root) {
                Ok(r) => r,
                Err(_) => continue,
            };
            let Some(rel) = rel.to_str() else {
                issues.push(ListingIssue {
                    path: item.path().display().to_string(),
                    problem: NOT_UTF8.into(),
                });
                continue;
            };
            let rel = rel.replace(std::path::MAIN_SEPARATOR, "/");
            if names::is_litter(&rel) {
                files.ignored.push(rel);
                continue;
            }
            // Sized below, all at once.
            pending.push((rel, item.into_path(), follow));
            if pending.len() > limits.max_entries {
                let hint = Hint::RaiseLimit(Limit::Entries);
                let text = Text::new(format!(
                    "{}: more than {} files",
                    root.display(),
                    limits.max_entries
                ))
                .clause(" (raise the limit with ", hint.clone(), ")");
                return Err(refused(Refusal::Entries).advised(hint, text));
            }
        }
        if stop.is_cancelled() {
            return Err(Error::Interrupted);
        }
        // Each file's size: one `stat` of its path (following the link the
        // walk followed to it), in parallel (the walk itself is serial).
        let sizes: Vec<u64> = pending
            .par_iter()
            .map(|(_, path, follow)| {
                let meta = if *follow {
                    std::fs::metadata(path)
                } else {
                    std::fs::symlink_metadata(path)
                };
                meta.map(|m| m.len()).unwrap_or(0)
            })
            .collect();
        for ((rel, _, _), size) in pending.into_iter().zip(sizes) {
            files.push(
                rel,
                Entry {
                    size,
                    crc32: None,
                    index: None,
                    raw: None,
                },
            );
        }
        if let Some((a, b)) = files.nfc_collision() {
            return Err(ListingError::NfcCollision {
                root: root.display().to_string(),
                message: Collector::nfc_collision_message(&a, &b),
            }
            .into());
        }
        if walked.get() > limits.max_entries {
            let hint = Hint::RaiseLimit(Limit::Entries);
            let text = Text::new(format!(
                "{}: more than {} folders and other non-files walked (links followed)",
                root.display(),
                limits.max_entries
            ))
            .clause(" (raise the limit with ", hint.clone(), ")");
            return Err(refused(Refusal::Entries).advised(hint, text));
        }
        issues.extend(leaving);
        issues.extend(twice);
        issues.sort_by(|a, b| a.path.cmp(&b.path));
        // A folder cannot hold one path twice, and NFC collisions were refused
        // above, so nothing is dropped.
        let (entries, _) = Listing::new(files.entries);
        files.ignored.sort();
        Ok(Self {
            location: root.display().to_string(),
            root: root.to_path_buf(),
            entries,
            issues,
            ignored: files.ignored,
            budget: Budget::new(limits),
            dir: crate::release::beneath::ReleaseDir::open(root)?,
        })
    }

    /// The file on disk of a listed path (through its raw name when that differs).
    fn full_path(&self, path: &str) -> PathBuf {
        let raw = self
            .entries
            .get(path)
            .and_then(|e| e.raw.as_deref())
            .unwrap_or(path);
        self.root.join(raw)
    }

    /// The file on disk of a listed path, opened beneath the release folder and
    /// confirmed regular ([`crate::release::beneath`]: a file or folder swapped for
    /// a link out of the release since the listing is refused); a path the listing
    /// left out is refused with why it was left out.
    fn open_listed(&self, path: &str) -> Result<(PathBuf, File, u64)> {
        let full = self.full_path(path);
        if !self.entries.contains_key(path) {
            let shown = full.display().to_string();
            return Err(match self.issues.iter().find(|i| i.path == shown) {
                Some(i) => ListingError::LeftOut {
                    path: shown,
                    problem: i.problem.clone(),
                }
                .into(),
                None => Error::io(shown, std::io::ErrorKind::NotFound.into()),
            });
        }
        let raw = self
            .entries
            .get(path)
            .and_then(|e| e.raw.as_deref())
            .unwrap_or(path);
        let (f, len) = self.dir.open_file(Path::new(raw))?;
        Ok((full, f, len))
    }
}

impl Source for DirSource {
    fn location(&self) -> &str {
        &self.location
    }
    fn entries(&self) -> &Listing {
        &self.entries
    }
    fn issues(&self) -> &[ListingIssue] {
        &self.issues
    }
    fn ignored(&self) -> &[String] {
        &self.ignored
    }
    /// The path on disk, through the raw name (which a shell can open).
    fn display(&self, path: &str) -> String {
        self.full_path(path).display().to_string()
    }
    fn read(&self, path: &str, limit: u64) -> Result<Vec<u8>> {
        let (full, f, len) = self.open_listed(path)?;
        if len > limit {
            return Err(too_large(&full, len, limit));
        }
        read_limited(f, limit, len, &full.display().to_string())
    }
    fn read_prefix(&self, path: &str, max: u64) -> Result<Vec<u8>> {
        let (full, f, _) = self.open_listed(path)?;
        let mut buf = Vec::new();
        f.take(max)
            .read_to_end(&mut buf)
            .map_err(|e| Error::io(full.display(), e))?;
        Ok(buf)
    }
    fn is_zip(&self) -> bool {
        false
    }
    fn budget(&self) -> &Budget {
        &self.budget
    }
}

/// Where an archive's bytes are: a file on disk (the archive given, or the
/// unlinked temporary file a compressed inner zip is inflated into).
#[derive(Clone)]
enum Backing {
    File(Arc<File>),
}

impl std::fmt::Debug for Backing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Backing::File(file) => f.debug_tuple("File").field(file).finish(),
        }
    }
}

/// A window `[base, base + len)` of a file or buffer that reads at its own
/// position (pread), so that clones of one archive can be read from several
/// threads at once. A zip stored uncompressed inside another zip is such a
/// window of the outer file: it is read in place, nothing is copied.
#[derive(Debug, Clone)]
struct SharedFile {
    backing: Backing,
    base: u64,
    pos: u64,
    len: u64,
    /// The archive's end (its central directory) read into memory while the
    /// archive is opened, shared by every clone: the zip crate reads the
    /// directory record by record, two small reads each, which this serves
    /// from memory. Emptied once the listing is made.
    directory: Arc<std::sync::Mutex<Option<Window>>>,
}

/// Bytes of a [`SharedFile`] held in memory: `bytes` from position `start`.
#[derive(Debug)]
struct Window {
    start: u64,
    bytes: Vec<u8>,
}

/// The most bytes of an archive's end [`SharedFile::hold_directory`] reads
/// into memory; a larger central directory is read from the file.
const HELD_DIRECTORY_MAX: u64 = 64 << 20;

impl SharedFile {
    fn new(backing: Backing, base: u64, len: u64) -> Self {
        Self {
            backing,
            base,
            pos: 0,
            len,
            directory: Arc::default(),
        }
    }

    /// Reads `buf.len()` bytes at `at` from the file (not the held window).
    fn read_exact_at(&self, buf: &mut [u8], at: u64) -> std::io::Result<()> {
        let mut r = Self::new(self.backing.clone(), self.base, self.len);
        r.pos = at;
        r.read_exact(buf)
    }

    /// Reads the archive's central directory (from the end record's size and
    /// position, found in the last 64 KiB) into memory for the clones to read
    /// from, up to [`HELD_DIRECTORY_MAX`] bytes. Whatever is found, the bytes
    /// held are the file's own, so a wrong guess only means reads from the file.
    fn hold_directory(&self) {
        let tail_len = self.len.min(65_535 + 22);
        let mut tail = vec![0u8; tail_len as usize];
        if self.read_exact_at(&mut tail, self.len - tail_len).is_err() {
            return;
        }
        let Some(at) = (0..tail.len().saturating_sub(21))
            .rev()
            .find(|&i| tail[i..].starts_with(b"PK\x05\x06"))
        else {
            return;
        };
        let size = u64::from(u32::from_le_bytes([
            tail[at + 12],
            tail[at + 13],
            tail[at + 14],
            tail[at + 15],
        ]));
        // Room for a zip64 end record and locator before the end record.
        let end = self.len - tail_len + at as u64;
        let start = end.saturating_sub(size.saturating_add(56 + 20));
        if size == 0xFFFF_FFFF || self.len - start > HELD_DIRECTORY_MAX {
            return;
        }
        let mut bytes = vec![0u8; (self.len - start) as usize];
        if self.read_exact_at(&mut bytes, start).is_ok() {
            *self.directory.lock().unwrap_or_else(|p| p.into_inner()) =
                Some(Window { start, bytes });
        }
    }

    /// Lets go of the bytes [`SharedFile::hold_directory`] read (for every clone).
    fn drop_directory(&self) {
        *self.directory.lock().unwrap_or_else(|p| p.into_inner()) = None;
    }

    /// Fills the start of `buf` from the held window, if it holds the
    /// current position; how many bytes.
    fn read_held(&self, buf: &mut [u8]) -> Option<usize> {
        let held = self.directory.lock().unwrap_or_else(|p| p.into_inner());
        let w = held.as_ref()?;
        let off = usize::try_from(self.pos.checked_sub(w.start)?).ok()?;
        let src = w.bytes.get(off..)?;
        let n = buf.len().min(src.len());
        if n == 0 {
            return None;
        }
        buf[..n].copy_from_slice(&src[..n]);
        Some(n)
    }
}

impl Read for SharedFile {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = self.len.saturating_sub(self.pos);
        let want = buf.len().min(usize::try_from(left).unwrap_or(usize::MAX));
        if want == 0 {
            return Ok(0);
        }
        let buf = &mut buf[..want];
        if let Some(n) = self.read_held(buf) {
            self.pos += n as u64;
            return Ok(n);
        }
        let n = match &self.backing {
            #[cfg(unix)]
            Backing::File(f) => {
                std::os::unix::fs::FileExt::read_at(&**f, buf, self.base + self.pos)?
            }
            #[cfg(windows)]
            Backing::File(f) => {
                std::os::windows::fs::FileExt::seek_read(&**f, buf, self.base + self.pos)?
            }
        };
        self.pos += n as u64;
        Ok(n)
    }
}

impl Seek for SharedFile {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let new = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::End(d) => self.len.checked_add_signed(d),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        self.pos = new.ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "seek before start")
        })?;
        Ok(self.pos)
    }
}

/// The number of a compression method this build cannot decompress, if `m` is one.
#[allow(deprecated)]
fn unsupported_method(m: zip::CompressionMethod) -> Option<u16> {
    match m {
        zip::CompressionMethod::Unsupported(n) => Some(n),
        _ => None,
    }
}

/// A compression method by its number in the zip specification (APPNOTE 4.4.5).
fn method_name(n: u16) -> String {
    let name = match n {
        1 => "Shrink",
        2..=5 => "Reduce",
        6 => "Implode",
        10 => "PKWARE DCL Implode",
        14 => "LZMA",
        16 => "IBM z/OS CMPSC",
        18 => "IBM TERSE",
        19 => "IBM LZ77",
        20 => "Zstandard (old method id)",
        94 => "MP3",
        96 => "JPEG",
        97 => "WavPack",
        99 => "AES encryption",
        _ => return format!("number {n}"),
    };
    format!("{name} (method {n})")
}

/// The bytes a zip entry's decoder holds beyond its output: a PPMd model (its
/// size read from the first two bytes of the compressed data, which the raw
/// reader `f` gives), 0 for every other method.
pub(crate) fn entry_overhead<R: Read>(mut f: zip::read::ZipFile<'_, R>) -> u64 {
    if f.compression() != zip::CompressionMethod::PPMD {
        return 0;
    }
    let mut first = [0u8; 2];
    match f.read_exact(&mut first) {
        Ok(()) => crate::release::limits::ppmd_model_bytes(first),
        // Too short to hold its parameters: the decoder refuses it.
        Err(_) => 0,
    }
}

/// An entry's local header, read with one `pread` of its 30 fixed bytes and
/// as many name bytes as the central directory's name holds.
struct LocalHeader {
    method: u16,
    name_len: usize,
    extra_len: usize,
    /// The first bytes of the local name (the central name's length of them).
    name: Vec<u8>,
}

impl LocalHeader {
    /// The local header at `start`, guessing its name is `name_len` bytes
    /// long; `None` when those bytes cannot be read or hold no local header
    /// signature (the callers then ask the zip crate, or read it again, to
    /// say what is wrong).
    fn read(reader: &SharedFile, start: u64, name_len: usize) -> Option<Self> {
        let mut r = reader.clone();
        let mut buf = vec![0u8; 30 + name_len];
        r.seek(SeekFrom::Start(start)).ok()?;
        r.read_exact(&mut buf).ok()?;
        if &buf[..4] != b"PK\x03\x04" {
            return None;
        }
        Some(Self {
            method: u16::from_le_bytes([buf[8], buf[9]]),
            name_len: usize::from(u16::from_le_bytes([buf[26], buf[27]])),
            extra_len: usize::from(u16::from_le_bytes([buf[28], buf[29]])),
            name: buf.split_off(30),
        })
    }

    /// Where the entry's data ends (`None` on overflow), as the zip crate
    /// computes it when it finds an entry's data.
    fn data_end(&self, start: u64, compressed: u64) -> Option<u64> {
        start
            .checked_add(30)?
            .checked_add((self.name_len + self.extra_len) as u64)?
            .checked_add(compressed)
    }

    /// [`local_header_disagrees`] from this read: `None` when it cannot
    /// tell (the local name is not the length of the central one).
    fn verdict(&self, name: &str, method: zip::CompressionMethod) -> Option<Option<String>> {
        if self.name_len != self.name.len() {
            return None;
        }
        let local_name = String::from_utf8_lossy(&self.name);
        if local_name != name {
            return Some(Some(format!(
                "its local header names it {} (a reader going by local headers would write another file): skipped",
                crate::vocab::untrusted::escape(&local_name)
            )));
        }
        #[allow(deprecated)]
        let central = method.to_u16();
        if self.method != central {
            return Some(Some(format!(
                "its local header says compression method {}, the central directory {central}: skipped",
                self.method
            )));
        }
        Some(None)
    }
}

/// Why an entry's local header (at `start`) disagrees with the central
/// directory's record of it (`name`, `method`), if it does: a reader that
/// goes by the local header (a streaming unzip) would see another file, or
/// another method, than the directory lists.
fn local_header_disagrees(
    reader: &SharedFile,
    start: u64,
    name: &str,
    method: zip::CompressionMethod,
) -> Option<String> {
    let mut r = reader.clone();
    let mut head = [0u8; 30];
    if r.seek(SeekFrom::Start(start)).is_err() || r.read_exact(&mut head).is_err() {
        return Some("its local header is missing (past the end of the archive): skipped".into());
    }
    if &head[..4] != b"PK\x03\x04" {
        return Some("no local header where the central directory says it starts: skipped".into());
    }
    let n = usize::from(u16::from_le_bytes([head[26], head[27]]));
    let mut local_name = vec![0u8; n];
    if r.read_exact(&mut local_name).is_err() {
        return Some("its local header is cut short: skipped".into());
    }
    let header = LocalHeader {
        method: u16::from_le_bytes([head[8], head[9]]),
        name_len: n,
        extra_len: usize::from(u16::from_le_bytes([head[28], head[29]])),
        name: local_name,
    };
    header.verdict(name, method).flatten()
}

/// The number of entries a zip's end-of-central-directory record declares
/// (its zip64 record's when the classic one says 0xFFFF), read from the last
/// 64 KiB + 22 bytes; `None` when no end record is found there (the zip crate
/// then says what is wrong).
fn declared_entries(reader: &SharedFile) -> Option<u64> {
    let tail_len = reader.len.min(65_535 + 22);
    let mut r = reader.clone();
    r.seek(SeekFrom::Start(reader.len - tail_len)).ok()?;
    let mut tail = vec![0u8; tail_len as usize];
    r.read_exact(&mut tail).ok()?;
    let at = (0..tail.len().checked_sub(21)?)
        .rev()
        .find(|&i| tail[i..].starts_with(b"PK\x05\x06"))?;
    let total = u16::from_le_bytes([tail[at + 10], tail[at + 11]]);
    if total != 0xFFFF {
        return Some(u64::from(total));
    }
    // The zip64 locator sits just before the end record.
    let loc = at.checked_sub(20)?;
    if !tail[loc..].starts_with(b"PK\x06\x07") {
        return Some(u64::from(total));
    }
    let off = u64::from_le_bytes(tail[loc + 8..loc + 16].try_into().ok()?);
    let mut rec = [0u8; 40];
    r.seek(SeekFrom::Start(off)).ok()?;
    r.read_exact(&mut rec).ok()?;
    if !rec.starts_with(b"PK\x06\x06") {
        return None;
    }
    Some(u64::from_le_bytes(rec[32..40].try_into().ok()?))
}

/// A new file in the system's temporary folder, opened for reading and
/// writing and unlinked at once (owner-only permissions while it has a name).
fn unlinked_temp_file() -> std::io::Result<File> {
    let dir = std::env::temp_dir();
    for n in 0..100u32 {
        let path = dir.join(format!(".bengal-hp-inner-{}-{n}.zip", std::process::id()));
        let mut opts = std::fs::OpenOptions::new();
        opts.read(true).write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            opts.mode(0o600);
        }
        match opts.open(&path) {
            Ok(f) => {
                std::fs::remove_file(&path)?;
                return Ok(f);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::ErrorKind::AlreadyExists.into())
}

/// A release read in place from a zip archive (or from a zip inside one).
#[derive(Debug)]
pub(crate) struct ZipSource {
    location: String,
    reader: SharedFile,
    archive: zip::ZipArchive<SharedFile>,
    entries: Listing,
    issues: Vec<ListingIssue>,
    ignored: Vec<String>,
    budget: Budget,
}

impl ZipSource {
    /// Reads the central directory of `path`.
    pub fn open(path: &Path, limits: &Limits) -> Result<Self> {
        let location = path.display().to_string();
        let file = File::open(path).map_err(|e| Error::io(&location, e))?;
        let len = file.metadata().map_err(|e| Error::io(&location, e))?.len();
        let reader = SharedFile::new(Backing::File(Arc::new(file)), 0, len);
        Self::from_reader(location, reader, limits, Budget::new(limits))
    }

    fn from_reader(
        location: String,
        reader: SharedFile,
        limits: &Limits,
        budget: Budget,
    ) -> Result<Self> {
        // The entry count the end record declares, checked before the zip
        // crate reads (and holds) the whole central directory.
        if let Some(n) = declared_entries(&reader).filter(|&n| n > limits.max_entries as u64) {
            let hint = Hint::RaiseLimit(Limit::Entries);
            let text = Text::new(format!(
                "{n} entries, more than the limit of {}",
                limits.max_entries
            ))
            .clause(" (raise it with ", hint.clone(), ")");
            return Err(Error::Zip {
                path: location,
                message: String::new(),
                source: None,
            }
            .advised(hint, text));
        }
        // The directory, read once into memory for the zip crate's many small
        // reads of it; let go of once the listing is made.
        reader.hold_directory();
        let mut archive = zip::ZipArchive::new(reader.clone()).map_err(|e| Error::Zip {
            path: location.clone(),
            message: format!("{e} (is it a zip file, and was the download complete?)"),
            source: Some(e),
        })?;
        // A release zip cut short has lost its own directory; the last one left
        // is that of an `.npz` stored inside it, found past the file's start.
        if archive.offset() > 0
            && !archive.is_empty()
            && archive
                .file_names()
                .all(|n| n.is_ok_and(|n| n.ends_with(".npy")))
        {
            return Err(Error::Zip {
                path: location,
                message: "the download is truncated: the archive's end is missing, and the only directory left is that of an .npz stored inside it (download it again)".into(),
                source: None,
            });
        }
        // The zip crate keeps one entry per name (the last), so which copy a
        // reader gets would depend on the reader: refuse rather than guess.
        if archive.has_duplicate_names() {
            return Err(Error::Zip {
                path: location,
                message: "it holds several entries under one name (a damaged or tampered archive: zip tools disagree on which one is read)".into(),
                source: None,
            });
        }
        if archive.len() > limits.max_entries {
            let hint = Hint::RaiseLimit(Limit::Entries);
            let text = Text::new(format!(
                "{} entries, more than the limit of {}",
                archive.len(),
                limits.max_entries
            ))
            .clause(" (raise it with ", hint.clone(), ")");
            return Err(Error::Zip {
                path: location,
                message: String::new(),
                source: None,
            }
            .advised(hint, text));
        }
        let mut files = Collector::default();
        let mut issues = Vec::new();
        // Entries this build cannot decompress, by method number: (count, first name).
        let mut unreadable: std::collections::BTreeMap<u16, (usize, String)> = Default::default();
        // Where each entry's bytes lie (local header to end of data, at least),
        // and each name normalised, for the overlap and duplicate tests.
        let mut ranges: Vec<(u64, u64, usize)> = Vec::with_capacity(archive.len());
        let mut normalised: std::collections::HashMap<String, String> = Default::default();
        let (mut declared, mut compressed) = (0u64, 0u64);
        let mut encrypted = 0usize;
        // Each entry's local header, read once (one `pread`): whether the zip
        // crate can find its data (the test `by_index_raw` makes, asked of the
        // crate itself only where this read finds a problem) and, below,
        // whether it agrees with the central directory.
        // (The reads are spread over the archive: made in parallel.)
        let places: Vec<Option<(u64, u64, usize)>> = (0..archive.len())
            .map(|i| {
                let f = archive.by_index_data(i).ok()?;
                Some((f.header_start(), f.compressed_size(), f.name_raw().len()))
            })
            .collect();
        let local: Vec<Option<LocalHeader>> = places
            .par_iter()
            .map(|place| {
                let (start, compressed, name_len) = (*place)?;
                LocalHeader::read(&reader, start, name_len)
                    .filter(|h| h.data_end(start, compressed).is_some())
            })
            .collect();
        let readable: Vec<bool> = (0..archive.len())
            .map(|i| local[i].is_some() || archive.by_index_raw(i).is_ok())
            .collect();
        for (i, _) in readable.iter().enumerate().filter(|(_, r)| **r) {
            if let Ok(f) = archive.by_index_data(i) {
                let start = f.header_start();
                ranges.push((
                    start,
                    start.saturating_add(30).saturating_add(f.compressed_size()),
                    i,
                ));
                declared = declared.saturating_add(f.size());
                compressed = compressed.saturating_add(f.compressed_size());
                let raw = String::from_utf8_lossy(f.name_raw()).into_owned();
                let key = normalised_name(&raw);
                if !key.is_empty() && !f.is_dir() {
                    if let Some(first) = normalised.insert(key, raw.clone()) {
                        return Err(Error::Zip {
                            path: location,
                            message: format!(
                                "it holds several entries under one name once normalised ({} and {}; a damaged or tampered archive: zip tools disagree on which one is read)",
                                crate::vocab::untrusted::escape(&first),
                                crate::vocab::untrusted::escape(&raw)
                            ),
                            source: None,
                        });
                    }
                }
            }
        }
        ranges.sort_unstable();
        if let Some(w) = ranges.windows(2).find(|w| w[1].0 < w[0].1) {
            return Err(Error::Zip {
                path: location,
                message: format!(
                    "entries #{} and #{} overlap in the archive (a zip bomb, or a tampered archive): not read",
                    w[0].2.min(w[1].2),
                    w[0].2.max(w[1].2)
                ),
                source: None,
            });
        }
        let allowed = compressed
            .saturating_mul(limits.max_zip_ratio)
            .saturating_add(1 << 30);
        if declared > allowed {
            let hint = Hint::RaiseLimit(Limit::ZipRatio);
            let text = Text::new(format!(
                "its entries declare {declared} bytes uncompressed from {compressed} compressed, more than {} times as much (+1 GiB): a zip bomb?",
                limits.max_zip_ratio
            ))
            .clause(" (raise it with ", hint.clone(), ")");
            return Err(Error::Zip {
                path: location,
                message: String::new(),
                source: None,
            }
            .advised(hint, text));
        }
        for i in 0..archive.len() {
            if !readable[i] {
                if let Err(e) = archive.by_index_raw(i) {
                    issues.push(ListingIssue {
                        path: format!("entry #{i}"),
                        problem: e.to_string(),
                    });
                    continue;
                }
            }
            let f = match archive.by_index_data(i) {
                Ok(f) => f,
                Err(e) => {
                    issues.push(ListingIssue {
                        path: format!("entry #{i}"),
                        problem: e.to_string(),
                    });
                    continue;
                }
            };
            let raw_name = String::from_utf8_lossy(f.name_raw()).into_owned();
            if f.is_dir() {
                continue;
            }
            let Some(safe) = f.enclosed_name().filter(|_| !is_unsafe_name(&raw_name)) else {
                issues.push(ListingIssue {
                    path: raw_name,
                    problem: "unsafe entry name (absolute or with `..`): skipped".into(),
                });
                continue;
            };
            let Some(rel) = safe.to_str().map(|s| s.replace('\\', "/")) else {
                issues.push(ListingIssue {
                    path: raw_name,
                    problem: "entry name is not valid UTF-8: skipped".into(),
                });
                continue;
            };
            if names::is_litter(&rel) {
                files.ignored.push(rel);
                continue;
            }
            if let Some(n) = unsupported_method(f.compression()) {
                unreadable.entry(n).or_insert((0, rel.clone())).0 += 1;
                continue;
            }
            if f.encrypted() {
                encrypted += 1;
                issues.push(ListingIssue {
                    path: rel,
                    problem: "encrypted entry: skipped".into(),
                });
                continue;
            }
            if f.is_symlink() {
                issues.push(ListingIssue {
                    path: rel,
                    problem: "symbolic link entry: skipped".into(),
                });
                continue;
            }
            let method = f.compression();
            let start = f.header_start();
            // From the header read above; read again only where that read
            // could not tell (the local name's length differs from the central one).
            let disagrees = match local[i].as_ref().and_then(|h| h.verdict(&raw_name, method)) {
                Some(v) => v,
                None => local_header_disagrees(&reader, start, &raw_name, method),
            };
            if let Some(problem) = disagrees {
                issues.push(ListingIssue { path: rel, problem });
                continue;
            }
            files.push(
                rel,
                Entry {
                    size: f.size(),
                    crc32: Some(f.crc32()),
                    index: Some(i),
                    raw: None,
                },
            );
        }
        if !unreadable.is_empty() {
            let total: usize = unreadable.values().map(|(c, _)| c).sum();
            let methods: Vec<String> = unreadable.keys().map(|n| method_name(*n)).collect();
            let (_, example) = unreadable.values().next().expect("not empty");
            return Err(Error::Zip {
                path: location,
                message: format!(
                    "{total} entr{} (e.g. {example}) use{} compression method {}, which this build cannot read: re-zip with Deflate, or extract the archive with a tool that reads it and pass the folder",
                    if total == 1 { "y" } else { "ies" },
                    if total == 1 { "s" } else { "" },
                    methods.join(", ")
                ),
                source: None,
            });
        }
        if files.entries.is_empty() && encrypted > 0 {
            return Err(Error::Zip {
                path: location,
                message: format!(
                    "every readable entry ({encrypted}) is encrypted (password-protected): extract it with its password and pass the folder"
                ),
                source: None,
            });
        }
        if let Some((a, b)) = files.nfc_collision() {
            return Err(Error::Zip {
                path: location,
                message: format!(
                    "it holds two entries under one name: {}",
                    Collector::nfc_collision_message(&a, &b)
                ),
                source: None,
            });
        }
        reader.drop_directory();
        let (entries, dropped) = Listing::new(files.entries);
        issues.extend(dropped.into_iter().map(|path| ListingIssue {
            path,
            problem: "duplicate entry name: only the first is used".into(),
        }));
        files.ignored.sort();
        Ok(Self {
            location,
            reader,
            archive,
            entries,
            issues,
            ignored: files.ignored,
            budget,
        })
    }

    /// The one `.zip` entry of an archive that holds no release itself (no
    /// `train.csv`, `test.csv` or split folder at any depth) and exactly one
    /// zip: a repository's "download all" around the release zip.
    fn wrapped_zip(&self) -> Option<String> {
        let dirs: Vec<String> = Split::ALL
            .iter()
            .flat_map(|s| [layout::images_dir(*s), layout::npz_dir(*s)])
            .map(|d| format!("{d}/"))
            .collect();
        let marker = |k: &str| {
            let base = names::basename(k);
            Split::ALL.iter().any(|s| base == layout::csv_path(*s))
                || dirs.iter().any(|d| k.contains(d.as_str()))
        };
        if self.entries.keys().any(marker) {
            return None;
        }
        let mut zips = self
            .entries
            .keys()
            .filter(|k| names::has_extension(k, &["zip"]));
        match (zips.next(), zips.next()) {
            (Some(z), None) => Some(z.to_string()),
            _ => None,
        }
    }

    /// Opens the zip entry `key` of this archive as an archive of its own: a
    /// stored entry as a window of this archive's bytes (read in place), a
    /// compressed one inflated into memory, up to
    /// [`Limits::max_inner_zip_bytes`]. It is never written to disk.
    fn open_inner(self, key: &str, limits: &Limits) -> Result<ZipSource> {
        let (mut archive, i) = self.reader_for(key)?;
        let what = self.display(key);
        let f = archive.by_index_raw(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
            source: Some(e),
        })?;
        let stored = f.compression() == zip::CompressionMethod::Stored;
        let (declared, packed, start) = (f.size(), f.compressed_size(), f.data_start());
        drop(f);
        let reader = match start {
            Some(start) if stored && packed == declared => {
                let end = start
                    .checked_add(declared)
                    .filter(|e| *e <= self.reader.len);
                if end.is_none() {
                    return Err(Error::Zip {
                        path: what,
                        message: format!(
                            "the inner archive runs past the end of {} (was the download complete?)",
                            self.location
                        ),
                        source: None,
                    });
                }
                SharedFile::new(
                    self.reader.backing.clone(),
                    self.reader.base + start,
                    declared,
                )
            }
            _ => {
                let limit = limits.max_inner_zip_bytes;
                if declared > limit {
                    let hint = Hint::RaiseLimit(Limit::InnerZipBytes);
                    let text = Text::new(format!(
                        "this release zip is compressed inside the outer one and declares {declared} bytes, more than the limit of {limit} inflated to a temporary file: "
                    ))
                    .clause("raise it with ", hint.clone(), ", or ")
                    .plain(format!("extract {key} from the outer zip and pass it"));
                    return Err(Error::Zip {
                        path: what,
                        message: String::new(),
                        source: None,
                    }
                    .advised(hint, text));
                }
                let file = self.inflate_to_temp(key, declared, &what)?;
                SharedFile::new(Backing::File(Arc::new(file)), 0, declared)
            }
        };
        let mut inner = ZipSource::from_reader(what, reader, limits, self.budget.clone())?;
        // What was set aside or skipped in the outer archive is named in full.
        inner
            .ignored
            .extend(self.ignored.iter().map(|p| self.display(p)));
        inner
            .issues
            .extend(self.issues.iter().map(|i| ListingIssue {
                path: self.display(&i.path),
                problem: i.problem.clone(),
            }));
        Ok(inner)
    }

    /// Inflates a whole entry of `declared` bytes into a temporary file that
    /// is unlinked as soon as it is created (so nothing is left behind, even
    /// on Ctrl-C or a crash; only this process's open handle keeps it), never
    /// into memory; an entry holding more or less than it declares is an
    /// error.
    fn inflate_to_temp(&self, key: &str, declared: u64, what: &str) -> Result<File> {
        let (mut archive, i) = self.reader_for(key)?;
        let err = |message: String| Error::Zip {
            path: what.to_string(),
            message,
            source: None,
        };
        self.charge(&mut archive, i, what)?;
        let f = archive.by_index(i).map_err(|e| err(e.to_string()))?;
        let mut file = unlinked_temp_file().map_err(|e| {
            err(format!(
                "cannot create a temporary file to inflate it into ({e}): extract {key} from the outer zip and pass it"
            ))
        })?;
        let copied =
            std::io::copy(&mut f.take(declared.saturating_add(1)), &mut file).map_err(|e| {
                err(format!(
                    "corrupt entry, or the temporary file could not be written: {e}"
                ))
            })?;
        if copied != declared {
            return Err(err(format!(
                "entry declares {declared} bytes but holds {}",
                if copied > declared {
                    "more".to_string()
                } else {
                    copied.to_string()
                }
            )));
        }
        Ok(file)
    }

    /// Charges entry `i`'s inflation (and PPMd model) to the run's budget
    /// before it is opened ([`Budget::charge_inflate`]).
    fn charge(
        &self,
        archive: &mut zip::ZipArchive<SharedFile>,
        i: usize,
        what: &str,
    ) -> Result<()> {
        let f = archive.by_index_raw(i).map_err(|e| Error::Zip {
            path: what.to_string(),
            message: e.to_string(),
            source: Some(e),
        })?;
        if f.compression() == zip::CompressionMethod::Stored {
            return Ok(());
        }
        let (size, packed) = (f.size(), f.compressed_size());
        let model = entry_overhead(f);
        self.budget.charge_inflate(what, size, packed, model)
    }

    fn reader_for(&self, path: &str) -> Result<(zip::ZipArchive<SharedFile>, usize)> {
        let i = self
            .entries
            .get(path)
            .and_then(|e| e.index)
            .ok_or_else(|| Error::Zip {
                path: self.display(path),
                message: "no such entry".into(),
                source: None,
            })?;
        Ok((self.archive.clone(), i))
    }
}

impl Source for ZipSource {
    fn location(&self) -> &str {
        &self.location
    }
    fn entries(&self) -> &Listing {
        &self.entries
    }
    fn issues(&self) -> &[ListingIssue] {
        &self.issues
    }
    fn ignored(&self) -> &[String] {
        &self.ignored
    }
    fn read(&self, path: &str, limit: u64) -> Result<Vec<u8>> {
        let (mut archive, i) = self.reader_for(path)?;
        let what = self.display(path);
        self.charge(&mut archive, i, &what)?;
        let f = archive.by_index(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
            source: Some(e),
        })?;
        if f.size() > limit {
            let text = Text::new(format!(
                "declares {} bytes, more than the limit of {limit} (a zip bomb?",
                f.size()
            ))
            .clause(" raise it with ", ENTRY_LIMIT, "")
            .plain(")");
            return Err(Error::Zip {
                path: what,
                message: String::new(),
                source: None,
            }
            .advised(ENTRY_LIMIT, text));
        }
        let declared = f.size();
        // Never inflate more than one byte past the declared size: an entry that
        // lies about its size (a zip bomb) stops there instead of at the limit.
        let mut buf = buffer_for(declared);
        f.take(declared.saturating_add(1))
            .read_to_end(&mut buf)
            .map_err(|e| Error::Zip {
                path: what.clone(),
                message: format!("corrupt entry: {e}"),
                source: None,
            })?;
        if buf.len() as u64 != declared {
            let holds = if buf.len() as u64 > declared {
                "more".to_string()
            } else {
                buf.len().to_string()
            };
            return Err(Error::Zip {
                path: what,
                message: format!("entry declares {declared} bytes but holds {holds}"),
                source: None,
            });
        }
        Ok(buf)
    }
    fn read_prefix(&self, path: &str, max: u64) -> Result<Vec<u8>> {
        let (mut archive, i) = self.reader_for(path)?;
        let what = self.display(path);
        self.charge(&mut archive, i, &what)?;
        let f = archive.by_index(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
            source: Some(e),
        })?;
        let mut buf = Vec::new();
        f.take(max).read_to_end(&mut buf).map_err(|e| Error::Zip {
            path: what,
            message: format!("corrupt entry: {e}"),
            source: None,
        })?;
        Ok(buf)
    }
    fn is_zip(&self) -> bool {
        true
    }
    fn budget(&self) -> &Budget {
        &self.budget
    }
    fn read_overhead(&self, path: &str) -> Result<u64> {
        let (mut archive, i) = self.reader_for(path)?;
        let f = archive.by_index_raw(i).map_err(|e| Error::Zip {
            path: self.display(path),
            message: e.to_string(),
            source: Some(e),
        })?;
        Ok(entry_overhead(f))
    }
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
    fn a_window_reads_only_its_range_of_a_file() {
        let bytes: Vec<u8> = (0..=255u8).collect();
        let tmp = tempfile_path();
        std::fs::write(&tmp, &bytes).unwrap();
        {
            let mut w = SharedFile::new(Backing::File(Arc::new(File::open(&tmp).unwrap())), 10, 20);
            let mut all = Vec::new();
            w.clone().read_to_end(&mut all).unwrap();
            assert_eq!(all, (10..30u8).collect::<Vec<_>>());
            assert_eq!(w.seek(SeekFrom::End(-5)).unwrap(), 15);
            let mut tail = [0u8; 8];
            assert_eq!(w.read(&mut tail).unwrap(), 5);
            assert_eq!(&tail[..5], &[25, 26, 27, 28, 29]);
            assert_eq!(w.read(&mut tail).unwrap(), 0);
            assert!(w.seek(SeekFrom::Current(-100)).is_err());
        }
        std::fs::remove_file(tmp).unwrap();
    }

    fn tempfile_path() -> PathBuf {
        std::env::temp_dir().join(format!("bengal-hp-window-{}", std::process::id()))
    }

    #[test]
    fn methods_are_named_by_number() {
        assert_eq!(method_name(99), "AES encryption (method 99)");
        assert_eq!(method_name(6), "Implode (method 6)");
        assert_eq!(method_name(4242), "number 4242");
        assert_eq!(unsupported_method(zip::CompressionMethod::Deflated), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::DEFLATE64), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::LZMA), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::ZSTD), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::BZIP2), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::AES), Some(99));
        assert_eq!(unsupported_method(zip::CompressionMethod::IMPLODE), Some(6));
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
