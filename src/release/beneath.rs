//! Files of a release folder opened beneath it: the folder is opened once and
//! each file beneath its handle (`openat2` with `RESOLVE_BENEATH` on Linux: the
//! kernel refuses a path, `..` or symbolic link leading out), else by path and
//! checked on the handle (`/proc/self/fd`, or the device and inode of the
//! canonical path). A file or folder swapped for a link to outside the release
//! while a command runs is refused, naming the file; links that stay inside work.
//! Every reader of a folder release opens through here: the listing's reads
//! ([`crate::release::source`]), export's copies and crops.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, ListingError, Result};

/// Set once `openat2` is found missing (an old kernel, a seccomp filter): the
/// rest are opened by path and checked through `/proc/self/fd`.
static NO_OPENAT2: AtomicBool = AtomicBool::new(false);

/// A release folder the images are read from: its canonical path, and on
/// Linux the folder opened once, so that each file is opened beneath it
/// (`openat2` with `RESOLVE_BENEATH`: the kernel refuses a path, `..` or
/// symbolic link that leads out of the folder) with no per-file `/proc`
/// look-up.
#[derive(Debug)]
pub(crate) struct ReleaseDir {
    /// The folder as given (the base of the paths errors show).
    given: PathBuf,
    /// Its canonical path.
    root: PathBuf,
    #[cfg(target_os = "linux")]
    fd: Option<std::os::fd::OwnedFd>,
}

impl ReleaseDir {
    /// Opens the release folder `dir`.
    pub fn open(dir: &Path) -> Result<Self> {
        let root = std::fs::canonicalize(dir).map_err(|e| Error::io(dir.display(), e))?;
        #[cfg(target_os = "linux")]
        let fd = {
            use rustix::fs::{open, Mode, OFlags};
            open(
                &root,
                OFlags::PATH | OFlags::DIRECTORY | OFlags::CLOEXEC,
                Mode::empty(),
            )
            .ok()
        };
        Ok(Self {
            given: dir.to_path_buf(),
            root,
            #[cfg(target_os = "linux")]
            fd,
        })
    }

    /// Opens `rel` (a path relative to the folder) for reading and confirms
    /// on the handle that it is a regular file inside the folder: beneath the
    /// folder's handle where the kernel offers `openat2`, else through
    /// [`open_inside`]. Returns the file and its size.
    pub(crate) fn open_file(&self, rel: &Path) -> Result<(File, u64)> {
        let shown = || self.given.join(rel).display().to_string();
        #[cfg(target_os = "linux")]
        if let Some(fd) = self
            .fd
            .as_ref()
            .filter(|_| !NO_OPENAT2.load(Ordering::Relaxed))
        {
            use rustix::fs::{openat2, Mode, OFlags, ResolveFlags};
            use rustix::io::Errno;
            let flags = OFlags::RDONLY | OFlags::NONBLOCK | OFlags::CLOEXEC;
            let resolve = ResolveFlags::BENEATH | ResolveFlags::NO_MAGICLINKS;
            let mut tries = 0;
            loop {
                match openat2(fd, rel, flags, Mode::empty(), resolve) {
                    Ok(owned) => {
                        let f = File::from(owned);
                        let meta = f.metadata().map_err(|e| Error::io(shown(), e))?;
                        if !meta.is_file() {
                            return Err(not_regular(shown(), &meta));
                        }
                        return Ok((f, meta.len()));
                    }
                    // Out of the folder, or an absolute link (which may
                    // still land inside): decided by the path check below.
                    Err(Errno::XDEV) => break,
                    // A rename elsewhere in the tree raced the look-up: again.
                    Err(Errno::AGAIN) if tries < 3 => tries += 1,
                    Err(Errno::NOSYS | Errno::PERM | Errno::INVAL | Errno::AGAIN) => {
                        NO_OPENAT2.store(true, Ordering::Relaxed);
                        break;
                    }
                    Err(e) => return Err(Error::io(shown(), e.into())),
                }
            }
        }
        let (f, _) = open_inside(&self.given.join(rel), &self.root)?;
        let len = f.metadata().map_err(|e| Error::io(shown(), e))?.len();
        Ok((f, len))
    }

    /// The checked real path of `f`, opened as `rel` (for links, which name it).
    pub(crate) fn real_of(&self, f: &File, rel: &Path) -> Result<PathBuf> {
        let src = self.given.join(rel);
        let meta = f.metadata().map_err(|e| Error::io(src.display(), e))?;
        let real = real_path(f, &src, &meta).ok_or_else(|| changed(src.display().to_string()))?;
        if !real.starts_with(&self.root) {
            return Err(outside(src.display().to_string(), &real));
        }
        Ok(real)
    }
}

/// The refusal of a file that is not a regular file.
fn not_regular(shown: String, meta: &std::fs::Metadata) -> Error {
    ListingError::NotRegular {
        path: shown,
        what: what_is(&meta.file_type()),
    }
    .into()
}

/// What a file that is neither a regular file nor a folder is, for messages.
pub(crate) fn what_is(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe), not a regular file";
        }
        if t.is_socket() {
            return "a socket, not a regular file";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device, not a regular file";
        }
    }
    if t.is_symlink() {
        return "a symbolic link to nothing";
    }
    "not a regular file"
}

/// The refusal of a file that resolves outside the release (to `real`).
fn outside(shown: String, real: &Path) -> Error {
    ListingError::Outside {
        path: shown,
        target: crate::vocab::untrusted::escape(&real.display().to_string()),
    }
    .into()
}

/// The refusal of a file that changed between its open and its check.
fn changed(shown: String) -> Error {
    ListingError::Changed { path: shown }.into()
}

/// Opens `src`, a file of a release folder whose canonical root is `root`,
/// and confirms on the handle that it is a regular file inside `root`
/// (through `/proc/self/fd` where there is one, else by comparing the
/// canonical path's device and inode with the handle's).
pub(crate) fn open_inside(src: &Path, root: &Path) -> Result<(File, PathBuf)> {
    let shown = || src.display().to_string();
    let mut opts = std::fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.custom_flags(libc::O_NONBLOCK);
    }
    let f = opts.open(src).map_err(|e| Error::io(shown(), e))?;
    let meta = f.metadata().map_err(|e| Error::io(shown(), e))?;
    if !meta.is_file() {
        return Err(not_regular(shown(), &meta));
    }
    let real = real_path(&f, src, &meta).ok_or_else(|| changed(shown()))?;
    if !real.starts_with(root) {
        return Err(outside(shown(), &real));
    }
    Ok((f, real))
}

/// The path of the file `f` has open.
fn real_path(f: &File, src: &Path, meta: &std::fs::Metadata) -> Option<PathBuf> {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::io::AsRawFd;
        if let Ok(p) = std::fs::read_link(format!("/proc/self/fd/{}", f.as_raw_fd())) {
            return Some(p);
        }
    }
    let _ = f;
    let p = std::fs::canonicalize(src).ok()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(&p).ok()?;
        if (m.dev(), m.ino()) != (meta.dev(), meta.ino()) {
            return None;
        }
    }
    #[cfg(not(unix))]
    let _ = meta;
    Some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_file_or_folder_swapped_for_a_link_outside_is_refused_and_inside_links_work() {
        let d = tempfile::tempdir().unwrap();
        let base = std::fs::canonicalize(d.path()).unwrap();
        let root = base.join("rel");
        std::fs::create_dir_all(root.join("imgs")).unwrap();
        std::fs::create_dir_all(base.join("elsewhere")).unwrap();
        std::fs::write(root.join("imgs/a.jpg"), b"inside").unwrap();
        std::fs::write(base.join("elsewhere/a.jpg"), b"outside").unwrap();
        std::fs::write(base.join("secret"), b"outside").unwrap();
        let dir = ReleaseDir::open(&root).unwrap();
        let read = |rel: &str| -> Result<Vec<u8>> {
            let (mut f, _) = dir.open_file(Path::new(rel))?;
            let mut v = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut v).unwrap();
            Ok(v)
        };
        assert_eq!(read("imgs/a.jpg").unwrap(), b"inside");
        // A link inside, relative and absolute: followed.
        std::os::unix::fs::symlink("imgs/a.jpg", root.join("r.jpg")).unwrap();
        std::os::unix::fs::symlink(root.join("imgs/a.jpg"), root.join("abs.jpg")).unwrap();
        assert_eq!(read("r.jpg").unwrap(), b"inside");
        assert_eq!(read("abs.jpg").unwrap(), b"inside");
        // The file swapped for a link out: refused, naming it.
        std::fs::remove_file(root.join("imgs/a.jpg")).unwrap();
        std::os::unix::fs::symlink(base.join("secret"), root.join("imgs/a.jpg")).unwrap();
        let e = read("imgs/a.jpg").unwrap_err();
        assert!(
            matches!(e, Error::Listing(ListingError::Outside { .. })),
            "{e:?}"
        );
        assert!(
            e.to_string().contains("imgs/a.jpg") && e.to_string().contains("outside the release"),
            "{e}"
        );
        // The folder swapped for a link out: refused.
        std::fs::remove_file(root.join("imgs/a.jpg")).unwrap();
        std::fs::remove_dir(root.join("imgs")).unwrap();
        std::os::unix::fs::symlink(base.join("elsewhere"), root.join("imgs")).unwrap();
        let e = read("imgs/a.jpg").unwrap_err();
        assert!(
            matches!(e, Error::Listing(ListingError::Outside { .. })),
            "{e:?}"
        );
    }
}
