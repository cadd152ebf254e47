//! Helpers shared by the CLI tests: the mini fixture as a folder and as a zip,
//! the numpy reference values, and running the binary.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::Value;

/// The mini release folder.
pub fn mini_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/Bengal-HP_RU")
}

/// Copies a folder tree.
pub fn copy_tree(from: &Path, to: &Path) {
    for e in walkdir::WalkDir::new(from) {
        let e = e.unwrap();
        let rel = e.path().strip_prefix(from).unwrap();
        let dst = to.join(rel);
        if e.file_type().is_dir() {
            std::fs::create_dir_all(&dst).unwrap();
        } else {
            std::fs::copy(e.path(), &dst).unwrap();
        }
    }
}

/// Zips the folder `root` into `zip_path`, every entry under `Bengal-HP_RU/`
/// (the way the release is published), deflated.
pub fn zip_tree(root: &Path, zip_path: &Path) {
    let file = std::fs::File::create(zip_path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut entries: Vec<_> = walkdir::WalkDir::new(root)
        .into_iter()
        .map(|e| e.unwrap())
        .collect();
    entries.sort_by(|a, b| a.path().cmp(b.path()));
    for e in entries {
        let rel = e.path().strip_prefix(root).unwrap();
        if rel.as_os_str().is_empty() {
            continue;
        }
        let name = format!("Bengal-HP_RU/{}", rel.to_string_lossy().replace('\\', "/"));
        if e.file_type().is_dir() {
            zip.add_directory(format!("{name}/"), opts).unwrap();
        } else {
            zip.start_file(name, opts).unwrap();
            zip.write_all(&std::fs::read(e.path()).unwrap()).unwrap();
        }
    }
    zip.finish().unwrap();
}

/// The mini release zipped into `dir`.
pub fn mini_zip(dir: &Path) -> PathBuf {
    let p = dir.join("Bengal-HP_RU.zip");
    zip_tree(&mini_dir(), &p);
    p
}

/// fixtures/stats/mini_expected.json (written by fixtures/stats/make_mini_reference.py).
pub fn reference() -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/stats/mini_expected.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The binary.
pub fn bin() -> assert_cmd::Command {
    assert_cmd::Command::new(assert_cmd::cargo::cargo_bin!("bengal-hp"))
}

/// Runs the binary; returns (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// `a` and `b` agree to `tol` relative to their size (at least absolute `tol`).
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// A path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
