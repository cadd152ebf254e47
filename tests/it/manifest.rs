//! `bengal-hp manifest` and `verify --manifest`: the same content gives the same
//! manifest byte for byte (folder, parent, zip, re-zipped copy, a zip holding the
//! zip), the digests are
//! the ones an independent SHA-256 gives, and every way a copy can differ fails
//! `files.manifest` naming the file.

use std::io::Write;
use std::path::Path;

use crate::support::*;
use serde_json::Value;

fn manifest_of(p: &Path, extra: &[&str]) -> String {
    let mut args = vec!["manifest", s(p)];
    args.extend_from_slice(extra);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{p:?}: {err}");
    out
}

/// Zips `root` with entries in reverse order, Stored, under `prefix`: another
/// archive of the same content.
fn rezip_reversed(root: &Path, zip_path: &Path, prefix: &str) {
    let mut files = Vec::new();
    for e in walk(root) {
        files.push(e);
    }
    files.reverse();
    let mut z = zip::ZipWriter::new(std::fs::File::create(zip_path).unwrap());
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for rel in files {
        z.start_file(format!("{prefix}{rel}"), opts).unwrap();
        z.write_all(&std::fs::read(root.join(&rel)).unwrap())
            .unwrap();
    }
    z.finish().unwrap();
}

fn walk(root: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(
                    p.strip_prefix(root)
                        .unwrap()
                        .to_string_lossy()
                        .replace('\\', "/"),
                );
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_same_content_gives_the_same_manifest_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let flat = tmp.path().join("flat.zip");
    zip_dir(&mini(), &flat, "");
    let nested = tmp.path().join("nested.zip");
    zip_dir(&mini(), &nested, "Bengal-HP_RU/");
    let rezipped = tmp.path().join("rezipped.zip");
    rezip_reversed(&mini(), &rezipped, "Bengal-HP_RU/");
    // A repository's "download all": the release zip inside another zip, stored and deflated.
    let inner = std::fs::read(&nested).unwrap();
    let mut outers = Vec::new();
    for (name, method) in [
        ("outer_stored.zip", zip::CompressionMethod::Stored),
        ("outer_deflated.zip", zip::CompressionMethod::Deflated),
    ] {
        let outer = tmp.path().join(name);
        let mut z = zip::ZipWriter::new(std::fs::File::create(&outer).unwrap());
        let opts = zip::write::SimpleFileOptions::default().compression_method(method);
        z.start_file("xbw9kr37jb-2/Bengal-HP_RU.zip", opts).unwrap();
        z.write_all(&inner).unwrap();
        z.finish().unwrap();
        outers.push(outer);
    }
    let reference = manifest_of(&mini(), &[]);
    let parent = mini().parent().unwrap().to_path_buf();
    for p in [&parent, &flat, &nested, &rezipped, &outers[0], &outers[1]] {
        assert_eq!(manifest_of(p, &[]), reference, "{p:?}");
    }
    let v: Value = serde_json::from_str(&reference).unwrap();
    let files = v["files"].as_array().unwrap();
    let on_disk = walk(&mini());
    assert_eq!(files.len(), on_disk.len());
    assert_eq!(v["total_files"], on_disk.len());
    assert_eq!(v["counts"]["train"]["head_images"], 56);
    assert_eq!(v["counts"]["test"]["source_rows"], 7);
    assert_eq!(v["schema"]["landmarks"], "landmarks_68");
    let paths: Vec<&str> = files.iter().map(|f| f["path"].as_str().unwrap()).collect();
    let mut sorted = paths.clone();
    sorted.sort();
    assert_eq!(paths, sorted, "sorted by path");
    assert_eq!(paths, on_disk);
    // Sizes from the disk; digests are checked by value in the next test.
    for f in files {
        let p = mini().join(f["path"].as_str().unwrap());
        assert_eq!(f["size"], std::fs::metadata(&p).unwrap().len());
        assert_eq!(f["sha256"].as_str().unwrap().len(), 64);
    }
    // The sha256sum form holds the same digests, one line per file.
    let sums = manifest_of(&nested, &["--format", "sha256sum"]);
    let lines: Vec<&str> = sums.lines().collect();
    assert_eq!(lines.len(), files.len());
    for (line, f) in lines.iter().zip(files) {
        assert_eq!(
            *line,
            format!(
                "{}  {}",
                f["sha256"].as_str().unwrap(),
                f["path"].as_str().unwrap()
            )
        );
    }
}

#[test]
fn digests_agree_with_sha256sum_where_it_is_installed() {
    // An independent implementation: coreutils' sha256sum, when present (the test
    // still checks one digest by value without it).
    let demo = mini().join("demo.py");
    let v: Value = serde_json::from_str(&manifest_of(&mini(), &[])).unwrap();
    let ours = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["path"] == "demo.py")
        .unwrap()["sha256"]
        .as_str()
        .unwrap()
        .to_string();
    if let Ok(out) = std::process::Command::new("sha256sum").arg(&demo).output() {
        let theirs = String::from_utf8_lossy(&out.stdout);
        assert_eq!(theirs.split_whitespace().next().unwrap(), ours);
    }
    assert_eq!(
        ours, "c7b52e5c3b30d4c797dad73752ee5a1a7e1e2115074f1dd824b43a1c3c7dbde0",
        "demo.py of the committed fixture"
    );
}

fn verify_manifest(p: &Path, manifest: &Path) -> (i32, Value) {
    let (code, out, err) = run(&[
        "verify",
        s(p),
        "--expect",
        s(&mini_profile()),
        "--manifest",
        s(manifest),
        "--format",
        "json",
    ]);
    let v: Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}\n{err}"));
    let c = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "files.manifest")
        .unwrap()
        .clone();
    (code, c)
}

#[test]
fn missing_extra_and_changed_files_fail_the_manifest_check() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("m.json");
    std::fs::write(&manifest, manifest_of(&mini(), &[])).unwrap();
    let root = mini_copy(tmp.path());
    let img = names(&root.join("test/images_test"))[0].clone();
    std::fs::remove_file(root.join("test/images_test").join(&img)).unwrap();
    std::fs::write(root.join("notes.txt"), "mine").unwrap();
    // One byte changed in place: same size, another digest.
    let npz = names(&root.join("train/npz_train"))[0].clone();
    let p = root.join("train/npz_train").join(&npz);
    let mut b = std::fs::read(&p).unwrap();
    let last = b.len() - 1;
    b[last] ^= 1;
    std::fs::write(&p, b).unwrap();
    let zip = tmp.path().join("copy.zip");
    zip_dir(&root, &zip, "Bengal-HP_RU/");
    for copy in [&root, &zip] {
        let (code, c) = verify_manifest(copy, &manifest);
        assert_eq!(code, 1, "{c:#}");
        assert_eq!(c["status"], "fail");
        assert_eq!(c["actual"]["matched"], 145);
        assert_eq!(c["actual"]["missing"], 1);
        assert_eq!(c["actual"]["extra"], 1);
        assert_eq!(c["actual"]["changed"], 1);
        assert_eq!(
            c["actual"]["missing_examples"][0],
            format!("test/images_test/{img}")
        );
        assert_eq!(c["actual"]["extra_examples"][0], "notes.txt");
        let changed = c["actual"]["changed_examples"][0].as_str().unwrap();
        assert!(
            changed.starts_with(&format!("train/npz_train/{npz}: sha256 ")),
            "{changed}"
        );
        assert_eq!(c["examples"].as_array().unwrap().len(), 3);
    }
    // The unaltered fixture passes against the same manifest.
    let (code, c) = verify_manifest(&mini(), &manifest);
    assert_eq!(code, 0, "{c:#}");
    assert_eq!(c["status"], "pass");
    assert_eq!(c["actual"]["matched"], 147);
}

#[test]
fn sha256sum_and_md5sum_files_as_repositories_publish_them() {
    let tmp = tempfile::tempdir().unwrap();
    let sums = manifest_of(&mini(), &["--format", "sha256sum"]);
    // As `sha256sum` run above the root would write it, with `./` and a root folder.
    let prefixed: String = sums
        .lines()
        .map(|l| {
            let (d, p) = l.split_once("  ").unwrap();
            format!("{d} *./Bengal-HP_RU/{p}\n")
        })
        .collect();
    let sha = tmp.path().join("SHA256SUMS");
    std::fs::write(&sha, &prefixed).unwrap();
    let (code, c) = verify_manifest(&mini(), &sha);
    assert_eq!(code, 0, "{c:#}");
    assert_eq!(c["expected"]["digest"], "sha256");
    assert_eq!(c["actual"]["matched"], 147);

    // MD5: the digest of one known file, demo.py, and a wrong one for train.csv.
    let demo = std::fs::read(mini().join("demo.py")).unwrap();
    let md5 = tmp.path().join("MD5SUMS");
    let demo_md5 = md5_hex(&demo);
    std::fs::write(
        &md5,
        format!("{demo_md5}  demo.py\n{}  train.csv\n", "0".repeat(32)),
    )
    .unwrap();
    let (code, c) = verify_manifest(&mini(), &md5);
    assert_eq!(code, 1);
    assert_eq!(c["expected"]["digest"], "md5");
    assert_eq!(c["actual"]["matched"], 1);
    assert_eq!(c["actual"]["changed"], 1);
    assert_eq!(c["actual"]["extra"], 145);
    assert!(c["actual"]["changed_examples"][0]
        .as_str()
        .unwrap()
        .starts_with("train.csv: md5 "));

    // A malformed checksum file is an error before anything is read: exit 2.
    let bad = tmp.path().join("bad.txt");
    std::fs::write(&bad, "xyz  demo.py\n").unwrap();
    let (code, _, err) = run(&["verify", s(&mini()), "--manifest", s(&bad)]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.txt:1: a digest of 3 characters"), "{err}");
}

/// MD5 via coreutils when present, else the value computed once with it and
/// committed here (the fixture is byte-stable).
fn md5_hex(bytes: &[u8]) -> String {
    let tmp = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(tmp.path(), bytes).unwrap();
    match std::process::Command::new("md5sum")
        .arg(tmp.path())
        .output()
    {
        Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout)
            .split_whitespace()
            .next()
            .unwrap()
            .to_string(),
        _ => DEMO_MD5.to_string(),
    }
}

const DEMO_MD5: &str = "fd66c9792a62fbebde2825ebbfeb499d";
