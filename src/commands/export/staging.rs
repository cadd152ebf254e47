//! The output folder of an export: built in a temporary folder beside `--out`
//! and moved into place at the end, atomically against what is at `--out`
//! then (not only what was there when the export began).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::output::{exchange, name_target, no_replace_rename, Relation, StagedDir};
use crate::release::Release;

/// A folder's identity: device and inode (zeros without Unix inodes).
fn identity(m: &std::fs::Metadata) -> (u64, u64) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        (m.dev(), m.ino())
    }
    #[cfg(not(unix))]
    {
        let _ = m;
        (0, 0)
    }
}

/// `p` made absolute with every symbolic link resolved, also when its last
/// components do not exist yet.
pub(crate) fn resolve(p: &Path) -> Result<PathBuf> {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()
            .map_err(|e| Error::io(".", e))?
            .join(p)
    };
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(c) = std::fs::canonicalize(cur) {
            let mut c = c;
            for part in rest.iter().rev() {
                c.push(part);
            }
            return Ok(c);
        }
        match (cur.parent(), cur.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                cur = parent;
            }
            _ => return Ok(abs),
        }
    }
}

/// An output folder being written: a temporary folder beside `out`, moved to
/// `out` by [`Staging::finish`] and removed if dropped before (an error, an
/// interruption).
#[derive(Debug)]
pub(crate) struct Staging {
    /// The temporary folder (removed when dropped unfinished).
    staged: StagedDir,
    out: PathBuf,
    shown: String,
    force: bool,
    /// The folder at `out` when the export began (an empty one, or with
    /// `force` any): the only folder [`Staging::finish`] replaces without `force`.
    found: Option<(u64, u64)>,
}

impl Staging {
    /// Checks `out` (not inside the release nor holding it, by device and
    /// inode; an existing non-empty folder only with `force`) and creates the
    /// temporary folder.
    pub fn new(release: &Release, out: &Path, force: bool) -> Result<Self> {
        let shown = out.display().to_string();
        let target = resolve(out)?;
        // `outer.zip!/inner.zip`: the file on disk is the outer zip.
        let loc = release.location();
        let loc = loc.split_once("!/").map_or(loc, |(a, _)| a);
        let rel = crate::output::relation(Path::new(loc), &target);
        if rel != Relation::Apart {
            return Err(Error::Output {
                path: shown,
                message: format!(
                    "is {} the release {}; export never writes into the release or \
                     replaces a folder holding it (choose a folder outside it)",
                    if rel == Relation::Inside {
                        "inside"
                    } else {
                        "a folder holding"
                    },
                    crate::render::escape(loc)
                ),
            });
        }
        let found = match std::fs::symlink_metadata(&target) {
            Ok(m) if !m.is_dir() => {
                return Err(Error::Output {
                    path: shown,
                    message: "exists and is not a folder; not replaced".into(),
                })
            }
            Ok(m) => {
                let mut it = std::fs::read_dir(&target).map_err(|e| Error::io(&shown, e))?;
                if it.next().is_some() && !force {
                    let hint = crate::error::hint::Hint::Force;
                    let text = crate::error::hint::Text::new(
                        "already exists and is not empty; not replaced",
                    )
                    .clause(" (pass ", hint.clone(), " to replace it)");
                    return Err(Error::Output {
                        path: shown,
                        message: String::new(),
                    }
                    .advised(hint, text));
                }
                Some(identity(&m))
            }
            Err(_) => None,
        };
        // The one staged-folder type: `.NAME.export-PID-N.tmp` beside `--out`.
        let staged = StagedDir::new(&target, "export").map_err(|e| name_target(&target, out, e))?;
        Ok(Self {
            staged,
            out: target,
            shown,
            force,
            found,
        })
    }

    /// The temporary folder to write into.
    pub fn path(&self) -> &Path {
        self.staged.path()
    }

    /// The refusal when `--out` changed during the run.
    fn changed(&self, what: &str) -> Error {
        let hint = crate::error::hint::Hint::Force;
        let text = crate::error::hint::Text::new(format!(
            "{what} while the export ran; not replaced, and the export was discarded"
        ))
        .clause(
            " (run it again, or pass ",
            hint.clone(),
            " to replace what is there)",
        );
        Error::Output {
            path: self.shown.clone(),
            message: String::new(),
        }
        .advised(hint, text)
    }

    /// Moves the temporary folder into place and returns the output's path.
    ///
    /// Where `--out` is missing, one `renameat2(RENAME_NOREPLACE)`: a folder
    /// that appeared meanwhile (another export, the user) is never replaced.
    /// Where a folder is there: without `force`, only the empty folder found
    /// when the export began, by one `rename` (which fails if anything was
    /// put into it meanwhile); with `force`, the two are exchanged atomically
    /// (`RENAME_EXCHANGE`) and the old one removed.
    pub fn finish(self) -> Result<String> {
        let io = |e: std::io::Error| Error::io(&self.shown, e);
        let tmp = self.staged.path();
        if !no_replace_rename(tmp, &self.out).map_err(io)? {
            let now = match std::fs::symlink_metadata(&self.out) {
                Ok(m) => m,
                Err(e) => return Err(io(e)),
            };
            if !now.is_dir() {
                return Err(self.changed("became something other than a folder"));
            }
            if self.force {
                exchange(tmp, &self.out).map_err(io)?;
                // The temporary path now holds what `--out` held.
                let old = self.staged.keep();
                let _ = std::fs::remove_dir_all(&old);
                return Ok(self.out.display().to_string());
            }
            if self.found != Some(identity(&now)) {
                return Err(self.changed("appeared or was replaced by another folder"));
            }
            if let Err(e) = std::fs::rename(tmp, &self.out) {
                return Err(match e.kind() {
                    std::io::ErrorKind::DirectoryNotEmpty | std::io::ErrorKind::AlreadyExists => {
                        self.changed("was written into")
                    }
                    _ if std::fs::read_dir(&self.out).is_ok_and(|mut d| d.next().is_some()) => {
                        self.changed("was written into")
                    }
                    _ => io(e),
                });
            }
        }
        self.staged.keep();
        Ok(self.out.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolve_keeps_missing_tails() {
        let d = tempfile::tempdir().unwrap();
        let base = std::fs::canonicalize(d.path()).unwrap();
        assert_eq!(resolve(&d.path().join("a/b")).unwrap(), base.join("a/b"));
        assert_eq!(resolve(d.path()).unwrap(), base);
    }

    fn mini() -> Release {
        Release::open(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/mini/Bengal-HP_RU"
        ))
        .unwrap()
    }

    /// Entries beside `out` whose names start with a dot (temporary folders).
    fn hidden(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect()
    }

    fn copy_dir(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() {
                copy_dir(&e.path(), &to.join(e.file_name()));
            } else {
                std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
            }
        }
    }

    fn stage(out: &Path, force: bool, file: &str) -> Staging {
        let st = Staging::new(&mini(), out, force).unwrap();
        std::fs::write(st.path().join(file), file).unwrap();
        st
    }

    #[test]
    fn an_out_that_changed_during_the_run_is_not_replaced() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        // Missing at the start; the user made it and wrote into it meanwhile.
        let st = stage(&out, false, "ours");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("mine.txt"), b"user").unwrap();
        let e = st.finish().unwrap_err().to_string();
        assert!(e.contains("appeared or was replaced"), "{e}");
        assert_eq!(std::fs::read(out.join("mine.txt")).unwrap(), b"user");
        assert!(!out.join("ours").exists());
        // Empty at the start; written into meanwhile.
        std::fs::remove_dir_all(&out).unwrap();
        std::fs::create_dir(&out).unwrap();
        let st = stage(&out, false, "ours");
        std::fs::write(out.join("mine.txt"), b"user").unwrap();
        let e = st.finish().unwrap_err().to_string();
        assert!(e.contains("was written into"), "{e}");
        assert_eq!(std::fs::read(out.join("mine.txt")).unwrap(), b"user");
        // Two exports to one missing --out: the first to finish wins, the
        // second fails and its output is discarded, not swapped in.
        std::fs::remove_dir_all(&out).unwrap();
        let (a, b) = (stage(&out, false, "a"), stage(&out, false, "b"));
        a.finish().unwrap();
        assert!(b.finish().is_err());
        assert!(out.join("a").exists() && !out.join("b").exists());
        assert_eq!(
            hidden(d.path()),
            Vec::<String>::new(),
            "no temporary folder left"
        );
    }

    #[test]
    fn an_unchanged_empty_out_is_replaced_and_force_exchanges() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("out");
        std::fs::create_dir(&out).unwrap();
        stage(&out, false, "a").finish().unwrap();
        assert!(out.join("a").exists());
        // Non-empty: refused without force, exchanged with it.
        assert!(Staging::new(&mini(), &out, false).is_err());
        stage(&out, true, "b").finish().unwrap();
        assert!(out.join("b").exists() && !out.join("a").exists());
        assert_eq!(
            hidden(d.path()),
            Vec::<String>::new(),
            "no temporary folder left"
        );
    }

    #[test]
    fn an_out_inside_the_release_is_refused_by_inode() {
        let d = tempfile::tempdir().unwrap();
        let root = d.path().join("rel");
        copy_dir(
            Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/fixtures/mini/Bengal-HP_RU"
            )),
            &root,
        );
        let r = Release::open(&root).unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(&root, d.path().join("view")).unwrap();
        let mut outs = vec![root.join("train/x"), root.clone(), d.path().to_path_buf()];
        #[cfg(unix)]
        outs.push(d.path().join("view/new"));
        for out in outs {
            let e = Staging::new(&r, &out, true).unwrap_err().to_string();
            assert!(e.contains("the release"), "{}: {e}", out.display());
        }
        assert!(Staging::new(&r, &d.path().join("elsewhere"), false).is_ok());
    }

    #[test]
    fn a_no_replace_rename_never_replaces() {
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (d.path().join("a"), d.path().join("b"));
        std::fs::create_dir(&a).unwrap();
        std::fs::create_dir(&b).unwrap();
        // Even an empty folder is not replaced.
        assert!(!no_replace_rename(&a, &b).unwrap());
        assert!(a.exists());
        std::fs::write(a.join("x"), b"x").unwrap();
        std::fs::write(b.join("y"), b"y").unwrap();
        exchange(&a, &b).unwrap();
        assert!(a.join("y").exists() && b.join("x").exists());
        std::fs::remove_dir_all(&b).unwrap();
        assert!(no_replace_rename(&a, &b).unwrap());
        assert!(b.join("y").exists() && !a.exists());
    }
}
