//! Writing outputs safely: to a temporary file in the same folder, then renamed
//! into place, and never over an existing file unless asked to. An output is
//! never written inside the release being read ([`refuse_inside`]), and a target
//! that is not a regular file (a device, a FIFO, `/dev/stdout`) is written
//! through, never renamed over.

use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::hint::{Hint, Text};
use crate::error::{Error, Result};

/// A file's identity: its device and inode (Unix), so that two paths to one
/// folder (a symbolic link, a bind mount, `..`) compare equal.
#[cfg(unix)]
fn identity(m: &std::fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (m.dev(), m.ino())
}

/// Without inodes, the canonical path stands in for the identity.
#[cfg(not(unix))]
fn identity(_: &std::fs::Metadata) -> (u64, u64) {
    (0, 0)
}

/// `path` made absolute (lexically), without touching the disk.
fn absolute(path: &Path) -> Option<PathBuf> {
    if path.is_absolute() {
        Some(path.to_path_buf())
    } else {
        Some(std::env::current_dir().ok()?.join(path))
    }
}

/// The nearest folder (or file) of `path` that exists, canonicalised, and the
/// missing components after it. `None` when nothing of it resolves or the
/// missing tail climbs (`..`) out of a missing folder.
fn existing_part(path: &Path) -> Option<(PathBuf, Vec<std::ffi::OsString>)> {
    let abs = absolute(path)?;
    let mut rest = Vec::new();
    let mut base = abs.as_path();
    loop {
        if let Ok(b) = std::fs::canonicalize(base) {
            rest.reverse();
            return Some((b, rest));
        }
        let name = base.file_name()?;
        if Path::new(name)
            .components()
            .any(|c| c == Component::ParentDir)
        {
            return None;
        }
        rest.push(name.to_os_string());
        base = base.parent()?;
    }
}

/// How an output path stands to the release being read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Relation {
    /// The output is the release (its root folder or its archive) or lies
    /// inside it.
    Inside,
    /// The output is a folder holding the release.
    Holds,
    /// Neither.
    Apart,
}

/// How `out` (which need not exist) stands to `release` (a root folder or a
/// zip archive), by devices and inodes, not by paths: every existing folder
/// from `out` up to `/` is compared with the release, and every folder from
/// the release up with `out`, so that a symbolic link, `..` or a bind mount
/// of the release (same device and inode under another path) is seen through.
pub(crate) fn relation(release: &Path, out: &Path) -> Relation {
    let Ok(root) = std::fs::metadata(release) else {
        return Relation::Apart;
    };
    let root_id = identity(&root);
    #[cfg(not(unix))]
    let root_path = std::fs::canonicalize(release).ok();
    let same = |p: &Path, m: &std::fs::Metadata| {
        #[cfg(unix)]
        {
            let _ = p;
            identity(m) == root_id
        }
        #[cfg(not(unix))]
        {
            let _ = (m, root_id);
            root_path.as_deref() == std::fs::canonicalize(p).ok().as_deref()
        }
    };
    if let Some((base, _)) = existing_part(out) {
        let mut cur = Some(base.as_path());
        while let Some(p) = cur {
            if std::fs::metadata(p).is_ok_and(|m| same(p, &m)) {
                return Relation::Inside;
            }
            cur = p.parent();
        }
    }
    if let (Ok(o), Ok(r)) = (std::fs::metadata(out), std::fs::canonicalize(release)) {
        if o.is_dir() {
            let out_id = identity(&o);
            #[cfg(not(unix))]
            let out_path = std::fs::canonicalize(out).ok();
            let mut cur = r.parent();
            while let Some(p) = cur {
                #[cfg(unix)]
                let hit = std::fs::metadata(p).is_ok_and(|m| identity(&m) == out_id);
                #[cfg(not(unix))]
                let hit = {
                    let _ = out_id;
                    out_path.as_deref() == Some(p)
                };
                if hit {
                    return Relation::Holds;
                }
                cur = p.parent();
            }
        }
    }
    Relation::Apart
}

/// Refuses an output that would land inside the release being read: `release`
/// is its root folder or its zip archive, `out` the file or folder to write
/// (which need not exist yet). Devices and inodes are compared ([`relation`]),
/// so a link or a bind mount of the release is refused too. A folder release
/// refuses every path at or under its root; a zip refuses the archive itself.
/// This holds with or without `--force`: the release is never written to.
pub fn refuse_inside(release: &Path, out: &Path) -> Result<()> {
    if relation(release, out) != Relation::Inside {
        return Ok(());
    }
    let shown = std::fs::canonicalize(release).unwrap_or_else(|_| release.to_path_buf());
    let what = if shown.is_dir() {
        format!("is inside the release being read ({})", shown.display())
    } else {
        format!("is the release archive being read ({})", shown.display())
    };
    Err(Error::Output {
        path: out.display().to_string(),
        message: String::new(),
    }
    .with_text(
        Text::new(format!("{what}; the release is never written to"))
            .clause(", not even with ", Hint::Force, "")
            .plain(": write the output elsewhere"),
    ))
}

/// Opens an existing non-regular file (a device, a FIFO, a terminal) for
/// writing without blocking on the open (a FIFO with no reader fails instead
/// of hanging), then turns blocking back on for the writes.
#[cfg(unix)]
fn open_through(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    let f = std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let flags = rustix::fs::fcntl_getfl(&f)?;
    rustix::fs::fcntl_setfl(&f, flags - rustix::fs::OFlags::NONBLOCK)?;
    Ok(f)
}

#[cfg(not(unix))]
fn open_through(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::OpenOptions::new().write(true).open(path)
}

/// Writes `bytes` to `path` through a temporary file in the same folder, so
/// a reader never sees a half-written file. Without `force` an existing file
/// is left alone and [`Error::Output`] returned.
///
/// A target that exists and is not a regular file is never renamed over: a
/// device, FIFO or terminal (`/dev/stdout`, `/dev/null`) is written through,
/// with or without `force`; a folder is refused; a symbolic link to a regular
/// file is resolved and its target is the file written (the temporary file
/// goes beside the target, and the link stays a link); a dangling link is refused.
pub fn write_atomic(path: &Path, bytes: &[u8], force: bool) -> Result<()> {
    if let Ok(link) = std::fs::symlink_metadata(path) {
        match std::fs::metadata(path) {
            Err(_) => {
                return Err(Error::Output {
                    path: path.display().to_string(),
                    message: "is a symbolic link to nothing; not replaced (name a file)".into(),
                })
            }
            Ok(m) if m.is_dir() => {
                return Err(Error::Output {
                    path: path.display().to_string(),
                    message: "is a folder; name a file".into(),
                })
            }
            Ok(m) if !m.is_file() => {
                let mut f = open_through(path).map_err(|e| Error::io(path.display(), e))?;
                return f
                    .write_all(bytes)
                    .and_then(|()| f.flush())
                    .map_err(|e| Error::io(path.display(), e));
            }
            Ok(_) if link.file_type().is_symlink() => {
                let real = std::fs::canonicalize(path).map_err(|e| Error::io(path.display(), e))?;
                if !force {
                    return Err(exists(path));
                }
                return write_regular(&real, bytes, Place::Replace);
            }
            Ok(_) => {}
        }
    }
    write_regular(path, bytes, if force { Place::Replace } else { Place::New })
}

/// The refusal to overwrite `path` without force.
fn exists(path: &Path) -> Error {
    Error::Output {
        path: path.display().to_string(),
        message: String::new(),
    }
    .advised(
        Hint::Force,
        Text::new("already exists; not overwritten").clause(
            " (pass ",
            Hint::Force,
            " to overwrite)",
        ),
    )
}

/// How [`write_regular`] puts the finished temporary file in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    /// Only where nothing is at the path (refused with [`exists`] otherwise).
    New,
    /// Over whatever regular file is there.
    Replace,
    /// Over whatever is there, and the folder flushed after the rename, so
    /// that the new name survives a crash too ([`write_durable`]).
    ReplaceDurably,
}

/// The one writer of a single output file: a temporary file beside `path`
/// (created new, so never someone else's), written and flushed to disk, then
/// put in place as `how` says. A failure at any step removes the temporary
/// file, and the error names `path`, never the hidden temporary name.
/// (Not `tempfile`: its errors carry the temporary path in their text, and
/// its files are created 0600 where an output gets the usual permissions.)
fn write_regular(path: &Path, bytes: &[u8], how: Place) -> Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| Error::Output {
            path: path.display().to_string(),
            message: "not a file name".into(),
        })?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create_new(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    };
    let io = |e: std::io::Error| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path.display(), e)
    };
    write().map_err(io)?;
    match how {
        Place::New => match std::fs::hard_link(&tmp, path) {
            // A hard link fails if the target exists: no check-then-write race.
            Ok(()) => std::fs::remove_file(&tmp).map_err(io)?,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let _ = std::fs::remove_file(&tmp);
                return Err(exists(path));
            }
            // File systems without hard links: check, then rename.
            Err(_) if !path.exists() => std::fs::rename(&tmp, path).map_err(io)?,
            Err(e) => return Err(io(e)),
        },
        Place::Replace | Place::ReplaceDurably => std::fs::rename(&tmp, path).map_err(io)?,
    }
    #[cfg(unix)]
    if how == Place::ReplaceDurably {
        std::fs::File::open(&dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| Error::io(path.display(), e))?;
    }
    Ok(())
}

/// Writes `bytes` to `path` durably, replacing what is there: a temporary
/// file in the same folder, flushed to disk, renamed over `path`, then the
/// folder flushed. When this returns the new content survives a crash, and a
/// crash before leaves the old content whole (review's corrections file).
pub(crate) fn write_durable(path: &Path, bytes: &[u8]) -> Result<()> {
    write_regular(path, bytes, Place::ReplaceDurably)
}

pub use crate::vocab::progress::Cancel;

impl Cancel {
    /// `Err(`[`interrupted_error`]`(out))` once cancelled: `out` is what the
    /// caller was writing.
    pub fn check(&self, out: &Path) -> Result<()> {
        if self.is_cancelled() {
            Err(interrupted_error(out))
        } else {
            Ok(())
        }
    }
}

/// The error a writer returns once its [`Cancel`] is set: `out` is what it
/// was writing.
pub(crate) fn interrupted_error(out: &Path) -> Error {
    Error::Output {
        path: out.display().to_string(),
        message: "interrupted; nothing was written".into(),
    }
}

/// `e` with every path inside the hidden staging folder `tmp` named as the
/// same path under `out` (the folder the user asked for, as they wrote it):
/// a full disk or a failed write names the user's output, never the staging
/// folder, which is removed by then anyway.
pub fn name_target(tmp: &Path, out: &Path, e: Error) -> Error {
    let from = tmp.display().to_string();
    let to = out.display().to_string();
    let swap = |p: &mut String| {
        if let Some(rest) = p.strip_prefix(&from) {
            *p = format!("{to}{rest}");
        }
    };
    match e {
        Error::Io { mut path, source } => {
            swap(&mut path);
            Error::Io { path, source }
        }
        Error::Output { mut path, message } => {
            swap(&mut path);
            Error::Output { path, message }
        }
        Error::Image { mut path, message } => {
            swap(&mut path);
            Error::Image { path, message }
        }
        Error::Hinted(mut h) => {
            h.error = name_target(tmp, out, h.error);
            Error::Hinted(h)
        }
        e => e,
    }
}

/// Renames `from` to `to` unless `to` exists: `Ok(false)` when it does.
/// Atomic (`renameat2` with `RENAME_NOREPLACE`) on Linux; where the file
/// system does not support the flag, a check then a rename.
pub(crate) fn no_replace_rename(from: &Path, to: &Path) -> std::io::Result<bool> {
    #[cfg(any(target_os = "linux", target_os = "android"))]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        match renameat_with(CWD, from, CWD, to, RenameFlags::NOREPLACE) {
            Ok(()) => return Ok(true),
            Err(rustix::io::Errno::EXIST) => return Ok(false),
            Err(rustix::io::Errno::INVAL | rustix::io::Errno::NOSYS) => {}
            Err(e) => return Err(e.into()),
        }
    }
    if std::fs::symlink_metadata(to).is_ok() {
        return Ok(false);
    }
    std::fs::rename(from, to).map(|()| true)
}

/// Swaps two folders: atomic (`RENAME_EXCHANGE`) on Linux, else by a third name.
pub(crate) fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    #[cfg(any(target_os = "linux", target_os = "android"))]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        match renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE) {
            Ok(()) => return Ok(()),
            Err(rustix::io::Errno::INVAL | rustix::io::Errno::NOSYS) => {}
            Err(e) => return Err(e.into()),
        }
    }
    let third = a.with_extension("swap");
    std::fs::rename(b, &third)?;
    if let Err(e) = std::fs::rename(a, b) {
        let _ = std::fs::rename(&third, b);
        return Err(e);
    }
    std::fs::rename(&third, a)
}

/// A folder of outputs being built: a hidden temporary folder
/// (`.NAME.TAG-PID-N.tmp`) beside the target, moved into place at the end and
/// removed if dropped before (an error, a full disk, an interruption). The
/// target therefore either does not appear at all or appears whole. Every
/// command that stages uses it: `synth` and `--plot` through
/// [`StagedDir::finish`] (merged into an existing folder), `export` and
/// `apply` through `export::Staging` (the whole folder, never over what
/// appeared meanwhile), which builds on it.
#[derive(Debug)]
pub struct StagedDir {
    tmp: PathBuf,
    out: PathBuf,
    done: bool,
}

impl StagedDir {
    /// Creates the temporary folder beside `out` (its parent folders are
    /// created if missing; `out` itself is not). `tag` names the writer in the
    /// temporary folder's name.
    pub fn new(out: &Path, tag: &str) -> Result<Self> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| Error::Output {
                path: out.display().to_string(),
                message: "not a folder name".into(),
            })?;
        let parent = match out.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if std::fs::metadata(&parent).is_ok_and(|m| !m.is_dir()) {
            return Err(Error::Output {
                path: out.display().to_string(),
                message: "its parent is not a folder".into(),
            });
        }
        std::fs::create_dir_all(&parent).map_err(|e| Error::io(out.display(), e))?;
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = parent.join(format!(".{name}.{tag}-{}-{n}.tmp", std::process::id()));
        std::fs::create_dir(&tmp).map_err(|e| Error::io(out.display(), e))?;
        Ok(Self {
            tmp,
            out: out.to_path_buf(),
            done: false,
        })
    }

    /// The temporary folder to write into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The folder the outputs end up in.
    pub fn target(&self) -> &Path {
        &self.out
    }

    /// Hands the temporary folder over to the caller, who moves it: it is no
    /// longer removed on drop. Returns its path.
    pub(crate) fn keep(mut self) -> PathBuf {
        self.done = true;
        std::mem::take(&mut self.tmp)
    }

    /// Moves the outputs into place. When the target does not exist the whole
    /// temporary folder is renamed to it (one atomic step that never replaces
    /// a folder that appeared meanwhile, [`no_replace_rename`]). When it does
    /// (an existing folder the caller accepted), each top-level item of the
    /// temporary folder replaces its namesake there, then the temporary
    /// folder is removed; items of the target not written are kept.
    pub fn finish(mut self) -> Result<()> {
        let shown = self.out.display().to_string();
        let moved = std::fs::symlink_metadata(&self.out).is_err()
            && no_replace_rename(&self.tmp, &self.out).map_err(|e| Error::io(&shown, e))?;
        if !moved {
            let items = std::fs::read_dir(&self.tmp).map_err(|e| Error::io(&shown, e))?;
            for item in items {
                let item = item.map_err(|e| Error::io(&shown, e))?;
                let dst = self.out.join(item.file_name());
                if std::fs::symlink_metadata(&dst).is_ok_and(|m| m.is_dir()) {
                    std::fs::remove_dir_all(&dst).map_err(|e| Error::io(dst.display(), e))?;
                }
                std::fs::rename(item.path(), &dst).map_err(|e| Error::io(dst.display(), e))?;
            }
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
        self.done = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_inside_the_release_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let root = d.path().join("Bengal-HP_RU");
        std::fs::create_dir_all(root.join("train")).unwrap();
        let zip = d.path().join("rel.zip");
        std::fs::write(&zip, b"PK").unwrap();
        for out in [
            root.join("report.json"),
            root.join("train/new/deeper.png"),
            root.join("train/../x.csv"),
            root.clone(),
        ] {
            let e = refuse_inside(&root, &out).unwrap_err().to_string();
            assert!(e.contains("is inside the release being read"), "{e}");
        }
        assert!(refuse_inside(&root, &d.path().join("report.json")).is_ok());
        assert!(refuse_inside(&root, &d.path().join("Bengal-HP_RU2/x")).is_ok());
        let e = refuse_inside(&zip, &d.path().join("./rel.zip"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("is the release archive being read"), "{e}");
        assert!(refuse_inside(&zip, &d.path().join("rel.zip.json")).is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn a_link_into_the_release_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let root = d.path().join("rel");
        std::fs::create_dir(&root).unwrap();
        std::fs::write(root.join("train.csv"), b"x").unwrap();
        std::os::unix::fs::symlink(root.join("train.csv"), d.path().join("out.csv")).unwrap();
        std::os::unix::fs::symlink(&root, d.path().join("dir")).unwrap();
        assert!(refuse_inside(&root, &d.path().join("out.csv")).is_err());
        assert!(refuse_inside(&root, &d.path().join("dir/new.json")).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn force_never_renames_over_a_link_or_a_device() {
        let d = tempfile::tempdir().unwrap();
        let real = d.path().join("real.json");
        std::fs::write(&real, b"old").unwrap();
        let link = d.path().join("link.json");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        assert!(write_atomic(&link, b"new", false).is_err());
        write_atomic(&link, b"new", true).unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        let dangling = d.path().join("dangling.json");
        std::os::unix::fs::symlink(d.path().join("nothing"), &dangling).unwrap();
        let e = write_atomic(&dangling, b"x", true).unwrap_err().to_string();
        assert!(e.contains("symbolic link to nothing"), "{e}");
        // A device is written through, with or without --force, and stays a device.
        write_atomic(Path::new("/dev/null"), b"x", false).unwrap();
        write_atomic(Path::new("/dev/null"), b"x", true).unwrap();
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            3,
            "no temp file left"
        );
    }

    #[test]
    fn a_staged_folder_appears_whole_or_not_at_all() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("new/figs");
        // Dropped before finishing (an error): nothing is left, not even the temp folder.
        let st = StagedDir::new(&out, "plot").unwrap();
        std::fs::write(st.path().join("a.png"), b"a").unwrap();
        drop(st);
        assert!(!out.exists());
        assert_eq!(std::fs::read_dir(d.path().join("new")).unwrap().count(), 0);
        // Finished into a missing target: renamed into place.
        let st = StagedDir::new(&out, "plot").unwrap();
        std::fs::write(st.path().join("a.png"), b"a").unwrap();
        st.finish().unwrap();
        assert_eq!(std::fs::read(out.join("a.png")).unwrap(), b"a");
        // Finished into an existing folder: namesakes replaced, the rest kept.
        std::fs::write(out.join("keep.txt"), b"k").unwrap();
        let st = StagedDir::new(&out, "plot").unwrap();
        std::fs::write(st.path().join("a.png"), b"b").unwrap();
        st.finish().unwrap();
        assert_eq!(std::fs::read(out.join("a.png")).unwrap(), b"b");
        assert_eq!(std::fs::read(out.join("keep.txt")).unwrap(), b"k");
        assert_eq!(std::fs::read_dir(d.path().join("new")).unwrap().count(), 1);
    }

    #[test]
    fn refuses_to_overwrite_without_force() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.json");
        write_atomic(&p, b"1", false).unwrap();
        let e = write_atomic(&p, b"2", false).unwrap_err();
        assert!(e.to_string().contains("already exists"), "{e}");
        assert_eq!(e.hint(), Some(&Hint::Force));
        assert_eq!(std::fs::read(&p).unwrap(), b"1");
        write_atomic(&p, b"2", true).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"2");
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            1,
            "no temp file left"
        );
    }

    #[test]
    fn errors_in_the_staging_folder_name_the_target() {
        let tmp = Path::new("/o/.out.export-1-0.tmp");
        let out = Path::new("my/out");
        let full = std::io::Error::from_raw_os_error(28);
        let e = name_target(tmp, out, Error::io(tmp.join("train/a.jpg").display(), full));
        assert_eq!(e.to_string().split(':').next(), Some("my/out/train/a.jpg"));
        let e = Error::Output {
            path: tmp.join("test.npz").display().to_string(),
            message: "x".into(),
        }
        .with_hint(Hint::Force);
        let e = name_target(tmp, out, e);
        assert!(e.to_string().starts_with("my/out/test.npz"), "{e}");
        assert_eq!(e.hint(), Some(&Hint::Force));
        // A path elsewhere is left as it is.
        let e = name_target(
            tmp,
            out,
            Error::io("/release/a.jpg", std::io::ErrorKind::Other.into()),
        );
        assert!(e.to_string().starts_with("/release/a.jpg"), "{e}");
    }

    #[test]
    fn a_durable_write_replaces_and_leaves_no_temporary_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("c.csv");
        write_durable(&p, b"1").unwrap();
        write_durable(&p, b"22").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"22");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
        #[cfg(unix)]
        {
            // The permissions of a file made the usual way (the umask
            // applied to 0666).
            use std::os::unix::fs::PermissionsExt;
            let usual = d.path().join("usual");
            std::fs::write(&usual, b"u").unwrap();
            let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(&p), mode(&usual));
            std::fs::remove_file(&usual).unwrap();
        }
        let e = write_durable(&d.path().join("no/such/dir/c.csv"), b"1").unwrap_err();
        assert!(e.to_string().contains("no/such/dir/c.csv"), "{e}");
    }

    #[test]
    fn a_cancel_token_is_shared_by_its_clones() {
        let c = Cancel::new();
        let held = c.clone();
        assert!(c.check(Path::new("o")).is_ok());
        assert_eq!(c, held);
        assert_ne!(c, Cancel::default());
        held.cancel();
        assert!(c.is_cancelled());
        let e = c.check(Path::new("o")).unwrap_err().to_string();
        assert!(e.contains("interrupted; nothing was written"), "{e}");
    }
}
