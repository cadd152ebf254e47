//! Real-download name quirks handled by the pairing and linking rules: extensions in
//! any case, decomposed (NFD) names in a predictions file, and heads whose source row
//! is missing. Each altered copy is built here from the mini fixture and must read
//! exactly as the unaltered release, or fail naming the file.

use std::path::Path;

use crate::support::*;
use serde_json::Value;
use unicode_normalization::UnicodeNormalization;

fn json_of(args: &[&str]) -> (i32, Value, String) {
    let (code, out, err) = run(args);
    let v = serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}\n{err}"));
    (code, v, err)
}

fn check<'a>(v: &'a Value, id: &str) -> &'a Value {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no check {id}"))
}

/// Renames every file in `dir` by `f(name)`.
fn rename_all(dir: &Path, f: impl Fn(&str) -> String) {
    for n in names(dir) {
        std::fs::rename(dir.join(&n), dir.join(f(&n))).unwrap();
    }
}

fn upper_ext(name: &str, ext: &str) -> String {
    format!("{}.{ext}", name.rsplit_once('.').unwrap().0)
}

#[test]
fn extensions_in_any_case_read_as_the_clean_release() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    rename_all(&root.join("train/npz_train"), |n| upper_ext(n, "NPZ"));
    rename_all(&root.join("test/npz_test"), |n| upper_ext(n, "Npz"));
    rename_all(&root.join("train/images_train"), |n| upper_ext(n, "JPG"));
    rename_all(&root.join("test/images_test"), |n| upper_ext(n, "jpeg"));
    let zip = tmp.path().join("upper.zip");
    zip_dir(&root, &zip, "Bengal-HP_RU/");
    let clean_stats = json_of(&["stats", s(&mini()), "--format", "json"]).1;
    for p in [&root, &zip] {
        let (code, v, err) = json_of(&[
            "verify",
            s(p),
            "--expect",
            s(&mini_profile()),
            "--format",
            "json",
        ]);
        assert_eq!(code, 0, "{p:?}: {v:#}\n{err}");
        assert_eq!(check(&v, "pairing")["status"], "pass");
        assert_eq!(check(&v, "links.head_to_source")["actual"]["linked"], 72);
        // Every one of the 72 samples is derived, as on the clean release.
        let (code, r, err) = json_of(&["rederive", s(p), "--format", "json"]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(r["n"], 72, "{r:#}");
        assert_eq!(r["failed"], 0, "{r:#}");
        // stats reads the same angles.
        let (code, st, err) = json_of(&["stats", s(p), "--format", "json"]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(st["splits"], clean_stats["splits"], "{p:?}");
    }
}

#[test]
fn two_annotation_files_with_one_stem_fail_pairing() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let dir = root.join("test/npz_test");
    let n = names(&dir)[0].clone();
    std::fs::copy(dir.join(&n), dir.join(upper_ext(&n, "NPZ"))).unwrap();
    let (code, v, _) = json_of(&[
        "verify",
        s(&root),
        "--expect",
        s(&mini_profile()),
        "--format",
        "json",
    ]);
    assert_eq!(code, 1);
    let c = check(&v, "pairing");
    assert_eq!(c["status"], "fail");
    assert_eq!(c["actual"]["test"]["npz_sharing_a_stem"], 1);
}

/// Drops the train.csv rows for which `drop(file cell)` holds.
fn drop_rows(root: &Path, drop: impl Fn(&str) -> bool) -> usize {
    let path = root.join("train.csv");
    let mut rd = csv::Reader::from_path(&path).unwrap();
    let header = rd.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    let mut w = csv::Writer::from_path(&path).unwrap();
    w.write_record(&header).unwrap();
    let mut dropped = 0;
    for r in rows {
        if drop(&r[0]) {
            dropped += 1;
        } else {
            w.write_record(&r).unwrap();
        }
    }
    w.flush().unwrap();
    dropped
}

#[test]
fn a_head_without_its_source_row_fails_the_link_check_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // "Tasnim Sultana 2009.jpg" has one head: Tasnim_Sultana_2009_0.jpg.
    assert_eq!(
        drop_rows(&root, |f| f.starts_with("Tasnim Sultana 2009")),
        1
    );
    let zip = tmp.path().join("r.zip");
    zip_dir(&root, &zip, "Bengal-HP_RU/");
    for p in [&root, &zip] {
        let (code, v, _) = json_of(&[
            "verify",
            s(p),
            "--expect",
            s(&mini_profile()),
            "--format",
            "json",
        ]);
        assert_eq!(code, 1);
        let c = check(&v, "links.head_to_source");
        assert_eq!(c["status"], "fail", "{c:#}");
        assert_eq!(c["actual"]["unlinked"], 1);
        assert_eq!(
            c["examples"][0],
            "train/images_train/Tasnim_Sultana_2009_0.jpg: no source row"
        );
        assert!(c["message"]
            .as_str()
            .unwrap()
            .contains("no source row (no uploader, no licence)"));
    }
}

#[test]
fn an_unclear_naming_scheme_only_warns() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // Rename every train head and its npz so that 56 of 72 heads (78%) link to nothing.
    for (dir, ext) in [("train/images_train", "jpg"), ("train/npz_train", "npz")] {
        let d = root.join(dir);
        for (i, n) in names(&d).iter().enumerate() {
            std::fs::rename(d.join(n), d.join(format!("head{i:03}.{ext}"))).unwrap();
        }
    }
    let (code, v, _) = json_of(&[
        "verify",
        s(&root),
        "--expect",
        s(&mini_profile()),
        "--format",
        "json",
    ]);
    let c = check(&v, "links.head_to_source");
    assert_eq!(c["status"], "warn", "{c:#}");
    assert_eq!(c["actual"]["unlinked"], 56);
    assert!(c["message"]
        .as_str()
        .unwrap()
        .contains("links under 95% of the heads"));
    // Other checks (the greedy split, by uploader) may still fail; the link check does not.
    assert!(code == 0 || code == 1);
}

#[test]
fn predictions_with_decomposed_names_match_the_release() {
    let tmp = tempfile::tempdir().unwrap();
    // Give one test head a name with a decomposable character, in NFC on disk and in
    // the CSV, and write the predictions file in NFD (as macOS tools do).
    let root = mini_copy(tmp.path());
    let old = "DSC_9050";
    let new = "Caf\u{e9}_\u{995}\u{9cb}_9050"; // é and Bengali ো (U+09CB), both composed
    for (dir, ext) in [("test/images_test", "jpg"), ("test/npz_test", "npz")] {
        let d = root.join(dir);
        std::fs::rename(
            d.join(format!("{old}_0.{ext}")),
            d.join(format!("{new}_0.{ext}")),
        )
        .unwrap();
    }
    let csv_path = root.join("test.csv");
    let text = std::fs::read_to_string(&csv_path).unwrap();
    assert!(text.contains("DSC_9050.JPG"));
    std::fs::write(&csv_path, text.replace("DSC_9050", new)).unwrap();
    let (code, labels, err) = json_of(&["stats", s(&root), "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(labels["splits"]["all"]["head_images"], 72, "{labels:#}");
    assert_eq!(
        labels["splits"]["all"]["coverage"]["heads_linked"], 72,
        "{labels:#}"
    );
    let preds = tmp.path().join("preds.csv");
    let mut w = csv::Writer::from_path(&preds).unwrap();
    w.write_record(["image", "yaw", "pitch", "roll"]).unwrap();
    for n in names(&root.join("test/images_test")) {
        let nfd: String = n.nfd().collect();
        w.write_record([nfd.as_str(), "0", "0", "0"]).unwrap();
    }
    w.flush().unwrap();
    drop(w);
    let written = std::fs::read_to_string(&preds).unwrap();
    assert!(
        written.contains("e\u{301}"),
        "the predictions file holds the NFD form"
    );
    let (code, v, err) = json_of(&["eval", s(&root), s(&preds), "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(v["models"][0]["n"], 16, "{v:#}");
}
