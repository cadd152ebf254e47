//! Helpers shared by the integration tests: copies of the mini fixture, zips of
//! a release folder, npz rewriting.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// The committed mini release.
pub fn mini() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/Bengal-HP_RU")
}

/// The mini release's profile.
pub fn mini_profile() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/expected.json")
}

/// Copies a folder tree.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), &dst).unwrap();
        }
    }
}

/// A writable copy of the mini release at `dir/Bengal-HP_RU`.
pub fn mini_copy(dir: &Path) -> PathBuf {
    let root = dir.join("Bengal-HP_RU");
    copy_tree(&mini(), &root);
    root
}

fn files_under(root: &Path, base: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_under(&p, base, out);
        } else {
            out.push(p.strip_prefix(base).unwrap().to_path_buf());
        }
    }
}

/// Zips the folder `root` into `zip_path`, with every entry under `prefix`
/// (e.g. "Bengal-HP_RU/" or "" for entries at the top).
pub fn zip_dir(root: &Path, zip_path: &Path, prefix: &str) {
    let mut files = Vec::new();
    files_under(root, root, &mut files);
    let f = std::fs::File::create(zip_path).unwrap();
    let mut z = zip::ZipWriter::new(f);
    for rel in files {
        let name = format!("{prefix}{}", rel.to_str().unwrap().replace('\\', "/"));
        let method = if name.ends_with(".csv") {
            zip::CompressionMethod::Deflated
        } else {
            zip::CompressionMethod::Stored
        };
        let opts = zip::write::SimpleFileOptions::default().compression_method(method);
        z.start_file(name, opts).unwrap();
        z.write_all(&std::fs::read(root.join(&rel)).unwrap())
            .unwrap();
    }
    z.finish().unwrap();
}

/// Rewrites an npz file, letting `edit` change the arrays (name, shape, values).
pub fn rewrite_npz(path: &Path, edit: impl Fn(&mut Vec<(String, Vec<usize>, Vec<f64>)>)) {
    let bytes = std::fs::read(path).unwrap();
    let arrays = bengal_hp::npz::read_npz("t", &bytes, u64::MAX).unwrap();
    let mut v: Vec<(String, Vec<usize>, Vec<f64>)> = arrays
        .into_iter()
        .map(|a| (a.name, a.shape, a.values.unwrap()))
        .collect();
    edit(&mut v);
    let mut w = ndarray_npy::NpzWriter::new(std::fs::File::create(path).unwrap());
    for (name, shape, values) in v {
        let arr = ndarray::ArrayD::from_shape_vec(ndarray::IxDyn(&shape), values).unwrap();
        w.add_array(name.as_str(), &arr).unwrap();
    }
    w.finish().unwrap();
}

/// The file names in a folder, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

// ---- Helpers of the CLI tests (cli_stats, cli_show, cli_eval). ----

/// The mini release folder (the same as [`mini`]).
pub fn mini_dir() -> PathBuf {
    mini()
}

/// Zips the release folder `root` into `zip_path` the way it is published,
/// every entry under `Bengal-HP_RU/`.
pub fn zip_tree(root: &Path, zip_path: &Path) {
    zip_dir(root, zip_path, "Bengal-HP_RU/");
}

/// The mini release zipped into `dir`.
pub fn mini_zip(dir: &Path) -> PathBuf {
    let p = dir.join("Bengal-HP_RU.zip");
    zip_tree(&mini(), &p);
    p
}

/// fixtures/stats/mini_expected.json (written by fixtures/stats/make_mini_reference.py).
pub fn reference() -> serde_json::Value {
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
