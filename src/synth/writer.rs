//! Where a synthetic release goes: a new directory tree, or one zip archive.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::error::{Error, Result};

/// What a file is, which decides how it is stored in a zip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum EntryKind {
    /// A head image (stored: JPEG does not deflate).
    Image,
    /// An annotation (stored, as a download tool would leave it).
    Npz,
    /// CSV or script text (deflated).
    Text,
}

/// The fixed timestamp of every zip entry (and of the arrays inside each npz).
pub(crate) fn fixed_time() -> DateTime {
    DateTime::from_date_and_time(2025, 1, 1, 0, 0, 0).unwrap_or_default()
}

/// A destination for the files of a release, addressed by paths relative to the root.
pub(crate) trait Sink {
    /// Writes one file; parent folders are created as needed.
    fn write(&mut self, rel: &str, bytes: &[u8], kind: EntryKind) -> Result<()>;
    /// Finishes the output; returns the bytes written (file contents for a
    /// directory, the archive size for a zip).
    fn finish(self: Box<Self>) -> Result<u64>;
}

/// Writes files under a root directory.
pub(crate) struct DirSink {
    root: PathBuf,
    shown: PathBuf,
    bytes: u64,
}

impl DirSink {
    /// Creates `root` (and its parents). Errors name files under `shown`
    /// instead: the place the release ends up in, when `root` is a temporary
    /// folder moved there at the end.
    pub fn create(root: &Path, shown: &Path) -> Result<Self> {
        fs::create_dir_all(root).map_err(|e| Error::io(shown.display(), e))?;
        Ok(Self {
            root: root.to_path_buf(),
            shown: shown.to_path_buf(),
            bytes: 0,
        })
    }
}

impl Sink for DirSink {
    fn write(&mut self, rel: &str, bytes: &[u8], _kind: EntryKind) -> Result<()> {
        let path = self.root.join(rel);
        let shown = self.shown.join(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(|e| Error::io(shown.display(), e))?;
        }
        fs::write(&path, bytes).map_err(|e| Error::io(shown.display(), e))?;
        self.bytes += bytes.len() as u64;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<u64> {
        Ok(self.bytes)
    }
}

/// Writes files into a zip archive, all under one top folder (`prefix/`), with
/// folder entries, fixed timestamps, images and npz stored and text deflated.
pub(crate) struct ZipSink {
    path: PathBuf,
    shown: PathBuf,
    prefix: String,
    /// `None` once a write failed: the writer is then let go unfinished (its drop
    /// would try to finish the archive on the same full disk and print its own error
    /// before ours; the caller removes the file).
    zip: Option<ZipWriter<BufWriter<File>>>,
    dirs: std::collections::BTreeSet<String>,
}

impl ZipSink {
    /// Creates the archive at `path`; entries go under `prefix/`. Errors name
    /// `shown` (where the archive ends up, when `path` is a temporary file).
    pub fn create(path: &Path, shown: &Path, prefix: &str) -> Result<Self> {
        let file = File::create(path).map_err(|e| Error::io(shown.display(), e))?;
        let mut sink = Self {
            path: path.to_path_buf(),
            shown: shown.to_path_buf(),
            prefix: prefix.trim_end_matches('/').to_string(),
            zip: Some(ZipWriter::new(BufWriter::new(file))),
            dirs: Default::default(),
        };
        let top = format!("{}/", sink.prefix);
        sink.add_dir(&top)?;
        Ok(sink)
    }

    fn err(&self, e: impl std::fmt::Display) -> Error {
        Error::Zip {
            path: self.shown.display().to_string(),
            message: e.to_string(),
            source: None,
        }
    }

    /// The writer, or the error of the write that failed before.
    fn zip(&mut self) -> Result<&mut ZipWriter<BufWriter<File>>> {
        let shown = self.shown.display().to_string();
        self.zip.as_mut().ok_or_else(|| Error::Zip {
            path: shown,
            message: "an earlier write failed".into(),
            source: None,
        })
    }

    /// `e`, after letting the writer go unfinished (see [`ZipSink::zip`]'s field).
    fn failed(&mut self, e: Error) -> Error {
        if let Some(z) = self.zip.take() {
            std::mem::forget(z);
        }
        e
    }

    fn add_dir(&mut self, dir: &str) -> Result<()> {
        if self.dirs.insert(dir.to_string()) {
            let opts = SimpleFileOptions::default()
                .last_modified_time(fixed_time())
                .unix_permissions(0o755);
            if let Err(e) = self.zip()?.add_directory(dir, opts) {
                let e = self.err(e);
                return Err(self.failed(e));
            }
        }
        Ok(())
    }
}

impl Sink for ZipSink {
    fn write(&mut self, rel: &str, bytes: &[u8], kind: EntryKind) -> Result<()> {
        let name = format!("{}/{}", self.prefix, rel);
        // Folder entries for every parent, outermost first.
        let mut acc = String::new();
        let parts: Vec<&str> = name.split('/').collect();
        for part in &parts[..parts.len().saturating_sub(1)] {
            acc.push_str(part);
            acc.push('/');
            let dir = acc.clone();
            self.add_dir(&dir)?;
        }
        let method = match kind {
            EntryKind::Image | EntryKind::Npz => CompressionMethod::Stored,
            EntryKind::Text => CompressionMethod::Deflated,
        };
        let opts = SimpleFileOptions::default()
            .compression_method(method)
            .last_modified_time(fixed_time())
            .unix_permissions(0o644)
            .large_file(false);
        if let Err(e) = self.zip()?.start_file(name.as_str(), opts) {
            let e = self.err(e);
            return Err(self.failed(e));
        }
        if let Err(e) = self.zip()?.write_all(bytes) {
            let e = Error::io(self.shown.display(), e);
            return Err(self.failed(e));
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<u64> {
        let path = self.path.clone();
        let shown = self.shown.clone();
        let zip = self.zip.take().ok_or_else(|| Error::Zip {
            path: shown.display().to_string(),
            message: "an earlier write failed".into(),
            source: None,
        })?;
        let mut inner = zip.finish().map_err(|e| Error::Zip {
            path: shown.display().to_string(),
            message: e.to_string(),
            source: Some(e),
        })?;
        inner.flush().map_err(|e| Error::io(shown.display(), e))?;
        drop(inner);
        let len = fs::metadata(&path)
            .map_err(|e| Error::io(shown.display(), e))?
            .len();
        Ok(len)
    }
}
