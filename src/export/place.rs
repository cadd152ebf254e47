//! Putting an exported image in place: a copy of the release's file (or a
//! copy-on-write clone where the file system offers one), never a link unless
//! asked ([`LinkMode`]). The release's file is opened once, confirmed to be a
//! regular file inside the release, and copied from that handle: no path is
//! read twice, so a file swapped for a link meanwhile is not followed out.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use serde::Serialize;

use crate::error::{Error, Result};

/// How images reach the output.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LinkMode {
    /// An independent copy (a copy-on-write clone where the file system
    /// offers it): editing the export never touches the release.
    #[default]
    Copy,
    /// A hard link to the release's file: no space used, but an in-place edit
    /// of the exported file (PIL's `save`, `cv2.imwrite` on its path) rewrites
    /// the release's image.
    Hard,
    /// A symbolic link to the release's file (absolute): the export breaks
    /// when the release moves, and writing through it rewrites the release.
    Symlink,
}

/// How many images went which way.
#[derive(Debug, Default)]
pub struct Placed {
    /// Copies made by the process (or the kernel's `copy_file_range`).
    pub copied: AtomicUsize,
    /// Copy-on-write clones (`FICLONE`).
    pub cloned: AtomicUsize,
    /// Hard or symbolic links (`--link`).
    pub linked: AtomicUsize,
}

/// Set once a clone failed for want of support: the rest are copied directly.
static NO_CLONE: AtomicBool = AtomicBool::new(false);

/// Opens `src`, a file of a release folder whose canonical root is `root`,
/// and confirms on the handle that it is a regular file inside `root`
/// (through `/proc/self/fd` where there is one, else by comparing the
/// canonical path's device and inode with the handle's).
pub fn open_inside(src: &Path, root: &Path) -> Result<(File, PathBuf)> {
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
        return Err(Error::Image {
            path: shown(),
            message: "not a regular file (not exported)".into(),
        });
    }
    let real = real_path(&f, src, &meta).ok_or_else(|| Error::Image {
        path: shown(),
        message: "changed while it was opened (not exported)".into(),
    })?;
    if !real.starts_with(root) {
        return Err(Error::Image {
            path: shown(),
            message: format!(
                "resolves outside the release (to {}); not exported",
                crate::render::escape(&real.display().to_string())
            ),
        });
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

/// Places the release file `src` (canonical root `root`) at `dst` as `mode` says.
pub fn place_file(
    src: &Path,
    root: &Path,
    dst: &Path,
    mode: LinkMode,
    placed: &Placed,
) -> Result<()> {
    let (mut f, real) = open_inside(src, root)?;
    let err = |e: std::io::Error| Error::io(dst.display(), e);
    match mode {
        LinkMode::Copy => {
            let mut out = File::create_new(dst).map_err(err)?;
            if !NO_CLONE.load(Ordering::Relaxed) {
                match clone(&f, &out) {
                    Ok(()) => {
                        placed.cloned.fetch_add(1, Ordering::Relaxed);
                        return Ok(());
                    }
                    Err(_) => NO_CLONE.store(true, Ordering::Relaxed),
                }
            }
            // `std::io::copy` between files is `copy_file_range` on Linux.
            std::io::copy(&mut f, &mut out).map_err(err)?;
            placed.copied.fetch_add(1, Ordering::Relaxed);
        }
        LinkMode::Hard => {
            hard_link_handle(&f, &real, dst).map_err(err)?;
            placed.linked.fetch_add(1, Ordering::Relaxed);
        }
        LinkMode::Symlink => {
            symlink(&real, dst).map_err(err)?;
            placed.linked.fetch_add(1, Ordering::Relaxed);
        }
    }
    Ok(())
}

/// A copy-on-write clone of `src`'s bytes into `dst` (`FICLONE`).
fn clone(src: &File, dst: &File) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        rustix::fs::ioctl_ficlone(dst, src).map_err(std::io::Error::from)
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (src, dst);
        Err(std::io::ErrorKind::Unsupported.into())
    }
}

/// A hard link at `dst` to the file `f` has open (through `/proc/self/fd`,
/// so the very file checked is linked), else to its checked path.
fn hard_link_handle(f: &File, real: &Path, dst: &Path) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{linkat, AtFlags, CWD};
        use std::os::unix::io::AsRawFd;
        let proc = format!("/proc/self/fd/{}", f.as_raw_fd());
        if linkat(CWD, proc.as_str(), CWD, dst, AtFlags::SYMLINK_FOLLOW).is_ok() {
            return Ok(());
        }
    }
    let _ = f;
    std::fs::hard_link(real, dst)
}

fn symlink(real: &Path, dst: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(real, dst)
    }
    #[cfg(not(unix))]
    {
        let _ = (real, dst);
        Err(std::io::ErrorKind::Unsupported.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_copy_is_independent_of_its_source() {
        let d = tempfile::tempdir().unwrap();
        let root = std::fs::canonicalize(d.path()).unwrap().join("rel");
        std::fs::create_dir(&root).unwrap();
        let src = root.join("a.jpg");
        std::fs::write(&src, b"original").unwrap();
        let placed = Placed::default();
        let dst = d.path().join("a.jpg");
        place_file(&src, &root, &dst, LinkMode::Copy, &placed).unwrap();
        std::fs::write(&dst, b"edited").unwrap();
        assert_eq!(std::fs::read(&src).unwrap(), b"original");
        assert_eq!(
            placed.copied.load(Ordering::Relaxed) + placed.cloned.load(Ordering::Relaxed),
            1
        );
        // An existing file is never written over.
        assert!(place_file(&src, &root, &dst, LinkMode::Copy, &placed).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_file_resolving_outside_the_release_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let base = std::fs::canonicalize(d.path()).unwrap();
        let root = base.join("rel");
        std::fs::create_dir(&root).unwrap();
        std::fs::write(base.join("secret"), b"s").unwrap();
        std::os::unix::fs::symlink(base.join("secret"), root.join("a.jpg")).unwrap();
        let placed = Placed::default();
        for mode in [LinkMode::Copy, LinkMode::Hard, LinkMode::Symlink] {
            let dst = base.join(format!("out-{mode:?}.jpg"));
            let e = place_file(&root.join("a.jpg"), &root, &dst, mode, &placed).unwrap_err();
            assert!(
                e.to_string().contains("resolves outside the release"),
                "{e}"
            );
            assert!(!dst.exists());
        }
    }
}
