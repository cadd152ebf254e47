//! A release unpacked on disk: its walk (links followed while they stay inside) and
//! its reads, every file opened beneath the release folder.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::{not_regular, read_limited, too_large, Collector, ListingIssue, Source, NOT_UTF8};
use crate::error::hint::Limit;
use crate::error::{Error, LimitExceeded, ListingError, Result};
use crate::release::limits::{Budget, Limits};
use crate::release::listing::{Entry, Listing};
use crate::vocab::names;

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
                return Err(LimitExceeded::new(
                    Limit::Entries,
                    root.display(),
                    format!("{} files or more", pending.len()),
                    None,
                    limits.max_entries as u64,
                )
                .into());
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
            return Err(LimitExceeded::new(
                Limit::Entries,
                root.display(),
                format!(
                    "{} folders and other non-files walked (links followed)",
                    walked.get()
                ),
                Some(walked.get() as u64),
                limits.max_entries as u64,
            )
            .into());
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
