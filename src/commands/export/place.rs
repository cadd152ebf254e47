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
pub(crate) use crate::release::beneath::ReleaseDir;

/// How images reach the output.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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

/// Set once `copy_file_range` is refused: the rest are copied through memory.
static NO_COPY_RANGE: AtomicBool = AtomicBool::new(false);

/// Places the file `rel` of the release folder `dir` at `dst` as `mode` says.
/// Per copied file: one open beneath the folder, one `fstat`, one create, the
/// kernel's `copy_file_range` until it reports the end (the first file also
/// tries a clone); no path is looked up twice.
pub(crate) fn place_file(
    dir: &ReleaseDir,
    rel: &Path,
    dst: &Path,
    mode: LinkMode,
    placed: &Placed,
) -> Result<()> {
    let (mut f, len) = dir.open_file(rel)?;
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
            copy(&mut f, &mut out, len).map_err(err)?;
            placed.copied.fetch_add(1, Ordering::Relaxed);
        }
        LinkMode::Hard | LinkMode::Symlink => {
            let real = real_of(&f, dir, rel)?;
            if mode == LinkMode::Hard {
                hard_link_handle(&f, &real, dst).map_err(err)?;
            } else {
                symlink(&real, dst).map_err(err)?;
            }
            placed.linked.fetch_add(1, Ordering::Relaxed);
        }
    }
    Ok(())
}

/// The checked path of the file `f` has open (for the links, which name it).
fn real_of(f: &File, dir: &ReleaseDir, rel: &Path) -> Result<PathBuf> {
    dir.real_of(f, rel)
}

/// Copies `src` (of `len` bytes when opened) into `dst`: `copy_file_range`
/// until it returns 0 (a file that grew meanwhile is copied whole), or
/// through memory where the kernel refuses it.
fn copy(src: &mut File, dst: &mut File, len: u64) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    if !NO_COPY_RANGE.load(Ordering::Relaxed) {
        use rustix::io::Errno;
        let mut done = 0u64;
        loop {
            let want = usize::try_from(len.saturating_sub(done))
                .unwrap_or(usize::MAX)
                .clamp(1 << 16, 1 << 30);
            match rustix::fs::copy_file_range(&*src, None, &*dst, None, want) {
                Ok(0) => return Ok(()),
                Ok(n) => done += n as u64,
                Err(Errno::INTR) => {}
                Err(Errno::XDEV | Errno::INVAL | Errno::NOSYS | Errno::OPNOTSUPP | Errno::PERM)
                    if done == 0 =>
                {
                    NO_COPY_RANGE.store(true, Ordering::Relaxed);
                    break;
                }
                Err(e) => return Err(e.into()),
            }
        }
    }
    let _ = len;
    std::io::copy(src, dst).map(|_| ())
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
        let dir = ReleaseDir::open(&root).unwrap();
        place_file(&dir, Path::new("a.jpg"), &dst, LinkMode::Copy, &placed).unwrap();
        std::fs::write(&dst, b"edited").unwrap();
        assert_eq!(std::fs::read(&src).unwrap(), b"original");
        assert_eq!(
            placed.copied.load(Ordering::Relaxed) + placed.cloned.load(Ordering::Relaxed),
            1
        );
        // An existing file is never written over.
        assert!(place_file(&dir, Path::new("a.jpg"), &dst, LinkMode::Copy, &placed).is_err());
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
            let dir = ReleaseDir::open(&root).unwrap();
            let e = place_file(&dir, Path::new("a.jpg"), &dst, mode, &placed).unwrap_err();
            assert!(
                e.to_string().contains("resolves outside the release"),
                "{e}"
            );
            assert!(!dst.exists());
        }
    }

    #[cfg(unix)]
    #[test]
    fn large_files_are_copied_whole_and_links_inside_are_followed() {
        let d = tempfile::tempdir().unwrap();
        let base = std::fs::canonicalize(d.path()).unwrap();
        let root = base.join("rel");
        std::fs::create_dir_all(root.join("train")).unwrap();
        // 3 MiB and a bit of xorshift bytes: several copy_file_range calls.
        let mut x = 0x9E37_79B9_u32;
        let big: Vec<u8> = (0..3 * 1024 * 1024 + 17)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x as u8
            })
            .collect();
        std::fs::write(root.join("train/big.jpg"), &big).unwrap();
        std::fs::write(root.join("empty.jpg"), b"").unwrap();
        // A relative link and an absolute one, both landing inside.
        std::os::unix::fs::symlink("train/big.jpg", root.join("rel.jpg")).unwrap();
        std::os::unix::fs::symlink(root.join("train/big.jpg"), root.join("abs.jpg")).unwrap();
        std::fs::create_dir(root.join("sub")).unwrap();
        std::fs::write(base.join("secret"), b"s").unwrap();
        let dir = ReleaseDir::open(&root).unwrap();
        let placed = Placed::default();
        for (i, name) in ["train/big.jpg", "rel.jpg", "abs.jpg"].iter().enumerate() {
            let dst = base.join(format!("out{i}.jpg"));
            place_file(&dir, Path::new(name), &dst, LinkMode::Copy, &placed).unwrap();
            assert_eq!(std::fs::read(&dst).unwrap(), big, "{name}");
        }
        let dst = base.join("empty-out.jpg");
        place_file(&dir, Path::new("empty.jpg"), &dst, LinkMode::Copy, &placed).unwrap();
        assert_eq!(std::fs::read(&dst).unwrap(), b"");
        // `..` out of the folder, and a folder: refused, nothing created.
        let dst = base.join("esc.jpg");
        let e = place_file(
            &dir,
            Path::new("sub/../../secret"),
            &dst,
            LinkMode::Copy,
            &placed,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("resolves outside the release"), "{e}");
        let e = place_file(&dir, Path::new("sub"), &dst, LinkMode::Copy, &placed)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
        assert!(!dst.exists());
        assert_eq!(
            placed.copied.load(Ordering::Relaxed) + placed.cloned.load(Ordering::Relaxed),
            4
        );
    }
}
