//! Where a release's bytes come from: a directory tree or a zip archive, read in
//! place (a zip is never extracted to disk) and never written to.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::limits::Limits;
pub use crate::listing::{Entry, Listing};

/// A problem seen while listing a source that does not stop it from being read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ListingIssue {
    /// The entry concerned, as named in the source.
    pub path: String,
    /// What is wrong with it.
    pub problem: String,
}

/// Read-only access to the files of a release.
pub trait Source: Send + Sync {
    /// The path the user gave, for messages.
    fn location(&self) -> &str;
    /// Every regular file, keyed by relative path.
    fn entries(&self) -> &Listing;
    /// Entries that were skipped while listing (unsafe names, encrypted, links that loop…).
    fn issues(&self) -> &[ListingIssue];
    /// Reads a whole file, refusing anything over `limit` bytes.
    fn read(&self, path: &str, limit: u64) -> Result<Vec<u8>>;
    /// Reads at most the first `max` bytes of a file.
    fn read_prefix(&self, path: &str, max: u64) -> Result<Vec<u8>>;
    /// True for a zip archive.
    fn is_zip(&self) -> bool;

    /// A printable name for an entry: `location/path` or `location!/path` inside a zip.
    fn display(&self, path: &str) -> String {
        if self.is_zip() {
            format!("{}!/{}", self.location(), path)
        } else {
            Path::new(self.location()).join(path).display().to_string()
        }
    }
}

/// Opens a directory or a zip archive.
pub fn open_source(path: &Path, limits: &Limits) -> Result<Box<dyn Source>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path.display(), e))?;
    if meta.is_dir() {
        Ok(Box::new(DirSource::open(path, limits)?))
    } else {
        Ok(Box::new(ZipSource::open(path, limits)?))
    }
}

/// Buffers are sized up front to a file's known length up to this much; past it
/// they grow as the bytes arrive (a zip entry's declared size may be a lie).
const PREALLOCATE_MAX: u64 = 16 << 20;

fn buffer_for(size: u64) -> Vec<u8> {
    // +1: room for the read that finds the end, so the buffer never grows.
    Vec::with_capacity(size.min(PREALLOCATE_MAX) as usize + 1)
}

fn read_limited(mut r: impl Read, limit: u64, size: u64, what: &str) -> Result<Vec<u8>> {
    let mut buf = buffer_for(size);
    r.by_ref()
        .take(limit.saturating_add(1))
        .read_to_end(&mut buf)
        .map_err(|e| Error::io(what, e))?;
    if buf.len() as u64 > limit {
        return Err(Error::Invalid(format!(
            "{what}: larger than the limit of {limit} bytes (raise it with --max-entry-bytes)"
        )));
    }
    Ok(buf)
}

/// Reads a whole file from disk, refusing one over `limit` bytes from its size
/// before reading any of it (and never reading past `limit` + 1 bytes, should it
/// grow meanwhile).
pub fn read_file_limited(full: &Path, limit: u64) -> Result<Vec<u8>> {
    let f = File::open(full).map_err(|e| Error::io(full.display(), e))?;
    let len = f
        .metadata()
        .map_err(|e| Error::io(full.display(), e))?
        .len();
    if len > limit {
        return Err(Error::Invalid(format!(
            "{}: {len} bytes, more than the limit of {limit} (raise it with --max-entry-bytes)",
            full.display()
        )));
    }
    read_limited(f, limit, len, &full.display().to_string())
}

/// An absolute name (`/x`, `\\x`, `C:x`) or one with a `..` component. The
/// zip crate's `enclosed_name` accepts both when they stay inside the archive
/// (it drops the root and resolves `a/../b`); a release has no reason to hold
/// either, and such a name could shadow a real entry, so they are skipped.
fn is_unsafe_name(raw: &str) -> bool {
    raw.starts_with(['/', '\\'])
        || raw.as_bytes().get(1) == Some(&b':')
        || raw.split(['/', '\\']).any(|c| c == "..")
}

/// A release unpacked on disk.
#[derive(Debug)]
pub struct DirSource {
    location: String,
    root: PathBuf,
    entries: Listing,
    issues: Vec<ListingIssue>,
}

impl DirSource {
    /// Lists every regular file under `root`, following symbolic links; a link
    /// loop is recorded as a listing issue, not followed.
    pub fn open(root: &Path, limits: &Limits) -> Result<Self> {
        let mut entries = Vec::new();
        let mut issues = Vec::new();
        for item in walkdir::WalkDir::new(root).follow_links(true) {
            let item = match item {
                Ok(i) => i,
                Err(e) => {
                    let path = e
                        .path()
                        .map(|p| p.display().to_string())
                        .unwrap_or_else(|| root.display().to_string());
                    let problem = if e.loop_ancestor().is_some() {
                        "symbolic link loop (not followed)".to_string()
                    } else {
                        e.to_string()
                    };
                    issues.push(ListingIssue { path, problem });
                    continue;
                }
            };
            if !item.file_type().is_file() {
                continue;
            }
            let rel = match item.path().strip_prefix(root) {
                Ok(r) => r,
                Err(_) => continue,
            };
            let Some(rel) = rel.to_str() else {
                issues.push(ListingIssue {
                    path: item.path().display().to_string(),
                    problem: "file name is not valid UTF-8 (skipped)".into(),
                });
                continue;
            };
            let rel = rel.replace(std::path::MAIN_SEPARATOR, "/");
            let size = item.metadata().map(|m| m.len()).unwrap_or(0);
            entries.push((
                rel.into_boxed_str(),
                Entry {
                    size,
                    crc32: None,
                    index: None,
                },
            ));
            if entries.len() > limits.max_entries {
                return Err(Error::Invalid(format!(
                    "{}: more than {} files (raise the limit with --max-entries)",
                    root.display(),
                    limits.max_entries
                )));
            }
        }
        // A folder cannot hold one path twice, so nothing is dropped.
        let (entries, _) = Listing::new(entries);
        Ok(Self {
            location: root.display().to_string(),
            root: root.to_path_buf(),
            entries,
            issues,
        })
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
    fn read(&self, path: &str, limit: u64) -> Result<Vec<u8>> {
        read_file_limited(&self.root.join(path), limit)
    }
    fn read_prefix(&self, path: &str, max: u64) -> Result<Vec<u8>> {
        let full = self.root.join(path);
        let f = File::open(&full).map_err(|e| Error::io(full.display(), e))?;
        let mut buf = Vec::new();
        f.take(max)
            .read_to_end(&mut buf)
            .map_err(|e| Error::io(full.display(), e))?;
        Ok(buf)
    }
    fn is_zip(&self) -> bool {
        false
    }
}

/// A file handle that reads at its own position (pread), so that clones of one
/// archive can be read from several threads at once.
#[derive(Debug, Clone)]
struct SharedFile {
    file: Arc<File>,
    pos: u64,
    len: u64,
}

impl Read for SharedFile {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        #[cfg(unix)]
        let n = std::os::unix::fs::FileExt::read_at(&*self.file, buf, self.pos)?;
        #[cfg(windows)]
        let n = std::os::windows::fs::FileExt::seek_read(&*self.file, buf, self.pos)?;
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

/// A release read in place from a zip archive.
#[derive(Debug)]
pub struct ZipSource {
    location: String,
    archive: zip::ZipArchive<SharedFile>,
    entries: Listing,
    issues: Vec<ListingIssue>,
}

impl ZipSource {
    /// Reads the central directory of `path`.
    pub fn open(path: &Path, limits: &Limits) -> Result<Self> {
        let location = path.display().to_string();
        let file = File::open(path).map_err(|e| Error::io(&location, e))?;
        let len = file.metadata().map_err(|e| Error::io(&location, e))?.len();
        let reader = SharedFile {
            file: Arc::new(file),
            pos: 0,
            len,
        };
        let mut archive = zip::ZipArchive::new(reader).map_err(|e| Error::Zip {
            path: location.clone(),
            message: format!("{e} (is it a zip file, and was the download complete?)"),
        })?;
        // The zip crate keeps one entry per name (the last), so which copy a
        // reader gets would depend on the reader: refuse rather than guess.
        if archive.has_duplicate_names() {
            return Err(Error::Zip {
                path: location,
                message: "it holds several entries under one name (a damaged or tampered archive: zip tools disagree on which one is read)".into(),
            });
        }
        if archive.len() > limits.max_entries {
            return Err(Error::Zip {
                path: location,
                message: format!(
                    "{} entries, more than the limit of {} (raise it with --max-entries)",
                    archive.len(),
                    limits.max_entries
                ),
            });
        }
        let mut entries = Vec::new();
        let mut issues = Vec::new();
        for i in 0..archive.len() {
            let f = match archive.by_index_raw(i) {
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
            if f.encrypted() {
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
            if rel.starts_with("__MACOSX/") {
                continue;
            }
            entries.push((
                rel.into_boxed_str(),
                Entry {
                    size: f.size(),
                    crc32: Some(f.crc32()),
                    index: Some(i),
                },
            ));
        }
        let (entries, dropped) = Listing::new(entries);
        issues.extend(dropped.into_iter().map(|path| ListingIssue {
            path,
            problem: "duplicate entry name: only the first is used".into(),
        }));
        Ok(Self {
            location,
            archive,
            entries,
            issues,
        })
    }

    fn reader_for(&self, path: &str) -> Result<(zip::ZipArchive<SharedFile>, usize)> {
        let i = self
            .entries
            .get(path)
            .and_then(|e| e.index)
            .ok_or_else(|| Error::Zip {
                path: self.display(path),
                message: "no such entry".into(),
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
    fn read(&self, path: &str, limit: u64) -> Result<Vec<u8>> {
        let (mut archive, i) = self.reader_for(path)?;
        let what = self.display(path);
        let f = archive.by_index(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
        })?;
        if f.size() > limit {
            return Err(Error::Zip {
                path: what,
                message: format!(
                    "declares {} bytes, more than the limit of {limit} (a zip bomb? raise it with --max-entry-bytes)",
                    f.size()
                ),
            });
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
            });
        }
        Ok(buf)
    }
    fn read_prefix(&self, path: &str, max: u64) -> Result<Vec<u8>> {
        let (mut archive, i) = self.reader_for(path)?;
        let what = self.display(path);
        let f = archive.by_index(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
        })?;
        let mut buf = Vec::new();
        f.take(max).read_to_end(&mut buf).map_err(|e| Error::Zip {
            path: what,
            message: format!("corrupt entry: {e}"),
        })?;
        Ok(buf)
    }
    fn is_zip(&self) -> bool {
        true
    }
}
