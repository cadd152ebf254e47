//! `bengal-hp verify` end to end: the mini fixture verifies clean, and each
//! injected fault fails the check meant for it and no check it does not touch,
//! on a directory and on a zip.

use std::collections::BTreeSet;
use std::path::Path;

use crate::support::*;
use assert_cmd::Command;
use serde_json::Value;

fn verify_json(path: &Path, extra: &[&str]) -> (i32, Value) {
    let out = Command::new(crate::support::bin_path())
        .arg("verify")
        .arg(path)
        .arg("--expect")
        .arg(mini_profile())
        .args(["--format", "json"])
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {}\n{stderr}",
            String::from_utf8_lossy(&out.stdout)
        )
    });
    (out.status.code().unwrap(), v)
}

fn failing(v: &Value) -> BTreeSet<String> {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["status"] == "fail")
        .map(|c| c["id"].as_str().unwrap().to_string())
        .collect()
}

fn status(v: &Value, id: &str) -> String {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap()["status"]
        .as_str()
        .unwrap()
        .to_string()
}

#[test]
fn mini_fixture_is_clean_on_dir_parent_and_zips() {
    let tmp = tempfile::tempdir().unwrap();
    let top = tmp.path().join("top.zip");
    zip_dir(&mini(), &top, "");
    let nested = tmp.path().join("nested.zip");
    zip_dir(&mini(), &nested, "Bengal-HP_RU/");
    let parent = mini().parent().unwrap().to_path_buf();
    // The fixture's own manifest, so that files.manifest runs (and passes) too.
    let manifest = tmp.path().join("manifest.json");
    let (code, _, err) = run(&["manifest", s(&mini()), "-o", s(&manifest), "-q"]);
    assert_eq!(code, 0, "{err}");
    for p in [mini(), parent, top, nested] {
        let (code, v) = verify_json(&p, &["--deep", "--manifest", s(&manifest)]);
        assert_eq!(code, 0, "{p:?}: {v:#}");
        assert_eq!(v["ok"], true);
        assert_eq!(v["profile"], "mini");
        let checks = v["checks"].as_array().unwrap();
        assert_eq!(checks.len(), 17);
        for c in checks {
            assert_eq!(c["status"], "pass", "{p:?}: {c:#}");
            for k in ["id", "status", "message", "expected", "actual", "examples"] {
                assert!(c.get(k).is_some(), "missing key {k}");
            }
        }
        // Known counts from the fixture's profile.
        let heads = checks
            .iter()
            .find(|c| c["id"] == "counts.head_images")
            .unwrap();
        assert_eq!(heads["actual"]["train"], 56);
        assert_eq!(heads["actual"]["test"], 16);
        assert_eq!(heads["actual"]["total"], 72);
    }
}

#[test]
fn paper_profile_fails_only_the_counts_on_the_mini_fixture() {
    let out = Command::new(crate::support::bin_path())
        .args(["verify", "--format", "json"])
        .arg(mini())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["profile"], "paper");
    let expected: BTreeSet<String> = [
        "counts.head_images",
        "counts.source_images",
        "counts.uploaders",
    ]
    .map(String::from)
    .into();
    assert_eq!(failing(&v), expected);
}

fn csv_edit(path: &Path, edit: impl Fn(&mut Vec<csv::StringRecord>, &csv::StringRecord)) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().clone();
    let mut rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    edit(&mut rows, &header);
    let mut w = csv::Writer::from_path(path).unwrap();
    w.write_record(&header).unwrap();
    for row in rows {
        w.write_record(&row).unwrap();
    }
    w.flush().unwrap();
}

fn col(header: &csv::StringRecord, name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

fn set(row: &mut csv::StringRecord, i: usize, value: &str) {
    let mut v: Vec<String> = row.iter().map(String::from).collect();
    v[i] = value.to_string();
    *row = csv::StringRecord::from(v);
}

/// One fault: a name, how to make it in a release root, the checks that must fail.
type Fault = (&'static str, fn(&Path), &'static [&'static str]);

fn first(root: &Path, dir: &str) -> String {
    names(&root.join(dir))[0].clone()
}

const FAULTS: &[Fault] = &[
    (
        "missing npz",
        |r| {
            let n = first(r, "test/npz_test");
            std::fs::remove_file(r.join("test/npz_test").join(n)).unwrap();
        },
        &["pairing"],
    ),
    (
        "missing image",
        |r| {
            let n = first(r, "test/images_test");
            std::fs::remove_file(r.join("test/images_test").join(n)).unwrap();
        },
        &["pairing", "counts.head_images"],
    ),
    (
        "uploader in both CSVs",
        |r| {
            let train: Vec<csv::StringRecord> = csv::Reader::from_path(r.join("train.csv"))
                .unwrap()
                .records()
                .map(|x| x.unwrap())
                .collect();
            let up_col = col(
                csv::Reader::from_path(r.join("train.csv"))
                    .unwrap()
                    .headers()
                    .unwrap(),
                "uploader",
            );
            let someone = train[0][up_col].to_string();
            csv_edit(&r.join("test.csv"), |rows, h| {
                set(&mut rows[0], col(h, "uploader"), &someone)
            });
        },
        &["uploaders.disjoint", "counts.uploaders"],
    ),
    (
        "source in both CSVs",
        |r| {
            let mut rd = csv::Reader::from_path(r.join("train.csv")).unwrap();
            let fcol = col(rd.headers().unwrap(), "filename");
            let file = rd.records().next().unwrap().unwrap()[fcol].to_string();
            csv_edit(&r.join("test.csv"), |rows, h| {
                set(&mut rows[0], col(h, "filename"), &file)
            });
        },
        // The test row that was overwritten no longer names its heads' source:
        // they are unlinked, which fails the link check (the scheme links > 95%).
        &["sources.disjoint", "links.head_to_source"],
    ),
    (
        "truncated JPEG",
        |r| {
            let p = r
                .join("test/images_test")
                .join(first(r, "test/images_test"));
            let b = std::fs::read(&p).unwrap();
            std::fs::write(&p, &b[..b.len() / 2]).unwrap();
        },
        &["images.decode"],
    ),
    (
        "NaN landmarks",
        |r| {
            let p = r.join("test/npz_test").join(first(r, "test/npz_test"));
            rewrite_npz(&p, |arrays| {
                let lm = arrays.iter_mut().find(|a| a.0 == "landmarks_68").unwrap();
                lm.2[5] = f64::NAN;
            });
        },
        &["annotations.finite"],
    ),
    (
        "wrong landmark shape",
        |r| {
            let p = r.join("test/npz_test").join(first(r, "test/npz_test"));
            rewrite_npz(&p, |arrays| {
                let lm = arrays.iter_mut().find(|a| a.0 == "landmarks_68").unwrap();
                lm.1 = vec![67, 2];
                lm.2.truncate(134);
            });
        },
        &["annotations.schema"],
    ),
    (
        "3 heads deleted",
        |r| {
            for n in names(&r.join("train/images_train")).iter().take(3) {
                std::fs::remove_file(r.join("train/images_train").join(n)).unwrap();
                let npz = format!("{}.npz", n.rsplit_once('.').unwrap().0);
                std::fs::remove_file(r.join("train/npz_train").join(npz)).unwrap();
            }
        },
        &["counts.head_images"],
    ),
    (
        "non-free licence",
        |r| {
            csv_edit(&r.join("train.csv"), |rows, h| {
                set(&mut rows[1], col(h, "license"), "CC BY-NC 4.0")
            });
        },
        &["metadata.licenses"],
    ),
    (
        "byte-identical image across splits",
        |r| {
            let src = r
                .join("train/images_train")
                .join(first(r, "train/images_train"));
            let dst = r
                .join("test/images_test")
                .join(first(r, "test/images_test"));
            std::fs::copy(src, dst).unwrap();
        },
        &["images.duplicates"],
    ),
    (
        "garbage npz",
        |r| {
            let p = r.join("test/npz_test").join(first(r, "test/npz_test"));
            std::fs::write(p, b"\x00garbage, not a zip archive\xff".repeat(7)).unwrap();
        },
        &["annotations.schema"],
    ),
];

#[test]
fn each_fault_fails_its_check_and_only_the_checks_it_touches() {
    for (name, make, expect) in FAULTS {
        let tmp = tempfile::tempdir().unwrap();
        let root = mini_copy(tmp.path());
        make(&root);
        let zip = tmp.path().join("faulty.zip");
        zip_dir(&root, &zip, "Bengal-HP_RU/");
        let expect: BTreeSet<String> = expect.iter().map(|s| s.to_string()).collect();
        for p in [&root, &zip] {
            let (code, v) = verify_json(p, &["--deep"]);
            assert_eq!(code, 1, "{name} on {p:?}: exit code");
            assert_eq!(v["ok"], false);
            assert_eq!(failing(&v), expect, "{name} on {p:?}:\n{v:#}");
            let failed = v["checks"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|c| c["status"] == "fail");
            for c in failed {
                assert!(
                    !c["examples"].as_array().unwrap().is_empty(),
                    "{name}: {} lists no example",
                    c["id"]
                );
            }
        }
    }
}

#[test]
fn truncated_jpeg_without_deep_is_a_warning_about_the_end_marker() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let name = first(&root, "test/images_test");
    let p = root.join("test/images_test").join(&name);
    let b = std::fs::read(&p).unwrap();
    std::fs::write(&p, &b[..b.len() / 2]).unwrap();
    let (code, v) = verify_json(&root, &[]);
    assert_eq!(code, 0);
    assert_eq!(status(&v, "images.decode"), "warn");
    let c = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "images.decode")
        .unwrap();
    assert!(c["examples"][0].as_str().unwrap().contains(&name));
}

#[test]
fn table_output_and_bad_arguments() {
    Command::new(crate::support::bin_path())
        .arg("verify")
        .arg(mini())
        .arg("--expect")
        .arg(mini_profile())
        .assert()
        .success()
        .stdout(
            predicates::str::contains("split.greedy").and(predicates::str::contains("16 passed")),
        );
    Command::new(crate::support::bin_path())
        .args(["verify", "/nonexistent/release"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("/nonexistent/release"));
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("p.json");
    std::fs::write(&bad, "{\"name\": 3}").unwrap();
    Command::new(crate::support::bin_path())
        .arg("verify")
        .arg(mini())
        .arg("--expect")
        .arg(&bad)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("p.json"));
}

use predicates::prelude::PredicateBooleanExt;

#[test]
fn a_reencoded_train_image_in_test_is_a_near_duplicate_with_deep() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let src = root
        .join("train/images_train")
        .join(first(&root, "train/images_train"));
    let dst_name = first(&root, "test/images_test");
    let img = image::open(&src).unwrap().to_rgb8();
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 70)
        .encode_image(&img)
        .unwrap();
    assert_ne!(bytes, std::fs::read(&src).unwrap());
    std::fs::write(root.join("test/images_test").join(&dst_name), &bytes).unwrap();
    let (_, v) = verify_json(&root, &["--deep"]);
    assert_eq!(status(&v, "images.duplicates"), "warn", "{v:#}");
    let c = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "images.duplicates")
        .unwrap();
    assert_eq!(c["actual"]["identical_groups"], 0);
    assert!(
        c["actual"]["near_duplicates_across_splits"]
            .as_u64()
            .unwrap()
            >= 1
    );
    assert!(c["examples"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e.as_str().unwrap().contains(&dst_name)));
    // Without --deep, no pixels are looked at.
    let (_, v) = verify_json(&root, &[]);
    assert_eq!(status(&v, "images.duplicates"), "pass");
}
