//! A folder release built from the bytes: folders, files, symbolic links (inside,
//! leaving the release, dangling, looping, to folders), names that are not UTF-8,
//! under the layout's own folder names. `Release::open_with` walks it under small
//! limits; every head image and annotation listed is then read. The walk ends (the
//! limits bound it), and nothing read is ever the file outside the release.
#![no_main]

use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};

use bengal_hp::release::limits::Limits;
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::Split;
use libfuzzer_sys::fuzz_target;

const OUTSIDE: &[u8] = b"OUTSIDE-THE-RELEASE";

const NAMES: &[&[u8]] = &[
    b"Bengal-HP_RU",
    b"train",
    b"test",
    b"images_train",
    b"npz_train",
    b"images_test",
    b"npz_test",
    b"a.jpg",
    b"a.npz",
    b"b.jpg",
    b"train.csv",
    b"x",
    "\u{e9}.jpg".as_bytes(),
    b"\xff\xfe.jpg",
    b".DS_Store",
    b"e\xcc\x81.jpg",
];

fuzz_target!(|data: &[u8]| {
    let Ok(dir) = tempfile::tempdir() else {
        return;
    };
    let base = dir.path();
    let root = base.join("root");
    let outside = base.join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("a.jpg"), OUTSIDE).unwrap();
    std::fs::create_dir_all(&root).unwrap();
    // The folders made so far (root first), and every path made.
    let mut dirs: Vec<PathBuf> = vec![root.clone()];
    let mut made: Vec<PathBuf> = vec![root.clone()];
    for (k, op) in data.chunks_exact(3).take(48).enumerate() {
        let parent = dirs[op[1] as usize % dirs.len()].clone();
        let name = std::ffi::OsStr::from_bytes(NAMES[(op[2] & 15) as usize]);
        let path = parent.join(name);
        if path.symlink_metadata().is_ok() {
            continue;
        }
        let other = made[(op[2] >> 4) as usize % made.len()].clone();
        let ok = match op[0] % 7 {
            0 | 1 => std::fs::create_dir(&path).is_ok(),
            2 | 3 => std::fs::write(&path, format!("file {k}")).is_ok(),
            // A link to another path made, absolute or relative to the link's folder.
            4 => std::os::unix::fs::symlink(&other, &path).is_ok(),
            5 => {
                let rel = pathdiff(&other, &parent);
                std::os::unix::fs::symlink(rel, &path).is_ok()
            }
            // Out of the release, or to itself.
            _ => {
                let to = if op[1] & 1 == 0 { outside.join("a.jpg") } else { path.clone() };
                std::os::unix::fs::symlink(&to, &path).is_ok()
            }
        };
        if ok {
            if path.is_dir() && !path.is_symlink() {
                dirs.push(path.clone());
            }
            made.push(path);
        }
    }
    let options = OpenOptions {
        limits: Limits {
            max_entries: 2_000,
            max_entry_bytes: 1 << 16,
            ..Limits::default()
        },
        ..OpenOptions::default()
    };
    let release = match Release::open_with(&root, options) {
        Ok(r) => r,
        Err(e) => {
            assert!(e.to_string().len() < 64 * 1024, "a {}-byte message", e.to_string().len());
            return;
        }
    };
    for split in Split::ALL {
        let files = release.files(split);
        for image in &files.images {
            if let Ok(bytes) = release.read(&release.image_path(split, image)) {
                assert_ne!(&bytes[..], OUTSIDE, "read the file outside the release");
            }
        }
        for npz in &files.npz {
            if let Ok(bytes) = release.read(&release.npz_path(split, npz)) {
                assert_ne!(&bytes[..], OUTSIDE, "read the file outside the release");
            }
        }
    }
});

/// `to` relative to the folder `from` (both under the same temporary folder).
fn pathdiff(to: &Path, from: &Path) -> PathBuf {
    let t: Vec<_> = to.components().collect();
    let f: Vec<_> = from.components().collect();
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}
