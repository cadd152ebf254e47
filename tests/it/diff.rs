//! `bengal-hp diff OLD NEW` on the mini fixture against copies altered in known
//! ways: each change is reported with its exact figures, and a copy that differs
//! only in form (zip, npz key names) reads the same.

use std::path::Path;

use crate::support::*;
use serde_json::{json, Value};

fn diff_json(old: &Path, new: &Path, extra: &[&str]) -> (i32, Value) {
    let mut args = vec!["diff", s(old), s(new), "--format", "json"];
    args.extend_from_slice(extra);
    let (code, out, err) = run(&args);
    let v = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}\n{err}"));
    (code, v)
}

#[test]
fn a_copy_in_another_form_and_schema_reads_the_same() {
    let tmp = tempfile::tempdir().unwrap();
    let zip = tmp.path().join("m.zip");
    zip_dir(&mini(), &zip, "Bengal-HP_RU/");
    // NEW names its landmark key differently: the values are what is compared.
    let root = mini_copy(tmp.path());
    for dir in ["train/npz_train", "test/npz_test"] {
        for n in names(&root.join(dir)) {
            rewrite_npz(&root.join(dir).join(n), |arrays| {
                for a in arrays.iter_mut() {
                    if a.0 == "landmarks_68" {
                        a.0 = "lmk68".into();
                    }
                }
            });
        }
    }
    for new in [&zip, &root] {
        let (code, v) = diff_json(&mini(), new, &[]);
        assert_eq!(code, 0, "{v:#}");
        assert_eq!(v["same"], true);
        assert_eq!(v["heads_in_both"], 72);
        assert_eq!(v["heads_changed"], 0);
    }
    let (_, v) = diff_json(&mini(), &root, &[]);
    assert_eq!(v["old_schema"]["landmarks"], "landmarks_68");
    assert_eq!(v["new_schema"]["landmarks"], "lmk68");
}

#[test]
fn moved_heads_changed_labels_and_licences_are_named_with_their_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // 1. One head moved from test to train.
    for (from, to, ext) in [
        ("test/images_test", "train/images_train", "jpg"),
        ("test/npz_test", "train/npz_train", "npz"),
    ] {
        std::fs::rename(
            root.join(from).join(format!("DSC_9050_0.{ext}")),
            root.join(to).join(format!("DSC_9050_0.{ext}")),
        )
        .unwrap();
    }
    // 2. One head's labels changed: yaw +5°, roll −2.5°, landmark 0 moved by (3, 4).
    let npz = root.join("train/npz_train/Tasnim_Sultana_2009_0.npz");
    rewrite_npz(&npz, |arrays| {
        for a in arrays.iter_mut() {
            match a.0.as_str() {
                "yaw" => a.2[0] += 5.0,
                "roll" => a.2[0] -= 2.5,
                "landmarks_68" => {
                    a.2[0] += 3.0;
                    a.2[1] += 4.0;
                }
                _ => {}
            }
        }
    });
    // 3. One licence changed.
    let csv = root.join("test.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let line = text.lines().nth(1).unwrap().to_string();
    assert!(
        line.starts_with("DSC_9050.JPG,") && line.contains(",CC BY 2.0,"),
        "{line}"
    );
    let old_licence = "CC BY 2.0";
    std::fs::write(
        &csv,
        text.replacen(&line, &line.replacen(",CC BY 2.0,", ",CC0 1.0,", 1), 1),
    )
    .unwrap();

    let out = tmp.path().join("changes.csv");
    let zip = tmp.path().join("new.zip");
    zip_dir(&root, &zip, "Bengal-HP_RU/");
    for new in [&root, &zip] {
        let _ = std::fs::remove_file(&out);
        let (code, v) = diff_json(&mini(), new, &["--out", s(&out)]);
        assert_eq!(code, 1, "{v:#}");
        assert_eq!(v["same"], false);
        assert_eq!(v["heads"]["moved"], json!(["DSC_9050_0.jpg: test → train"]));
        assert_eq!(v["heads"]["added"], json!([]));
        assert_eq!(v["heads"]["removed"], json!([]));
        assert_eq!(v["heads_changed"], 2);
        assert_eq!(v["images_changed"], 0);
        assert_eq!(v["annotations_changed"], 1);
        assert_eq!(
            v["source_fields"],
            json!([{"file": "DSC_9050.JPG", "field": "license", "old": old_licence, "new": "CC0 1.0"}])
        );
        let changed: Vec<&Value> = v["changes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["image"] == "Tasnim_Sultana_2009_0.jpg")
            .collect();
        let c = changed[0];
        assert!(close(c["d_yaw"].as_f64().unwrap(), 5.0, 1e-9), "{c:#}");
        assert!(close(c["d_roll"].as_f64().unwrap(), -2.5, 1e-9));
        assert_eq!(c["d_pitch"], 0.0);
        assert!(close(
            c["landmark_max_move_px"].as_f64().unwrap(),
            5.0,
            1e-9
        ));
        assert_eq!(c["bbox_max_change_px"], 0.0);
        assert_eq!(c["image_identical"], true);
        // The summary over the heads whose angle changed: one head per axis.
        let yaw = v["angles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["axis"] == "yaw")
            .unwrap();
        assert_eq!(yaw["changed"], 1);
        assert!(close(yaw["max"].as_f64().unwrap(), 5.0, 1e-9));
        let pitch = v["angles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["axis"] == "pitch")
            .unwrap();
        assert_eq!(pitch["changed"], 0);
        assert_eq!(pitch["max"], Value::Null);
        // --out: one row per changed head, readable as a CSV table.
        let mut rd = csv::Reader::from_path(&out).unwrap();
        assert_eq!(rd.headers().unwrap().len(), 10);
        let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), 2);
        let moved = rows.iter().find(|r| &r[1] == "DSC_9050_0.jpg").unwrap();
        assert_eq!(&moved[0], "train");
        assert_eq!(&moved[2], "test");
    }
}

#[test]
fn added_removed_and_unreadable() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    for ext in ["jpg", "npz"] {
        let dir = if ext == "jpg" {
            "test/images_test"
        } else {
            "test/npz_test"
        };
        std::fs::remove_file(root.join(dir).join(format!("DSC_9050_0.{ext}"))).unwrap();
    }
    let (code, v) = diff_json(&mini(), &root, &[]);
    assert_eq!(code, 1);
    assert_eq!(v["heads"]["removed"], json!(["test/DSC_9050_0.jpg"]));
    // Reversed: the same head is added.
    let (code, v) = diff_json(&root, &mini(), &[]);
    assert_eq!(code, 1);
    assert_eq!(v["heads"]["added"], json!(["test/DSC_9050_0.jpg"]));
    assert_eq!(v["heads_new"], 72);
    assert_eq!(v["heads_old"], 71);
    // A side that is not a release: exit 2, nothing printed as a result.
    let (code, out, err) = run(&["diff", s(&mini()), s(tmp.path().join("nope").as_path())]);
    assert_eq!(code, 2, "{out}");
    assert!(err.contains("nope"), "{err}");
}

#[test]
fn out_writes_the_reports_changes_table_with_empty_cells_for_nan() {
    // NEW: one head's stored yaw is NaN and its landmark 0 moved by (3, 4).
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let npz = root.join("train/npz_train/Tasnim_Sultana_2009_0.npz");
    rewrite_npz(&npz, |arrays| {
        for a in arrays.iter_mut() {
            match a.0.as_str() {
                "yaw" => a.2[0] = f64::NAN,
                "landmarks_68" => {
                    a.2[0] += 3.0;
                    a.2[1] += 4.0;
                }
                _ => {}
            }
        }
    });
    let out = tmp.path().join("changes.csv");
    let (code, v) = diff_json(&mini(), &root, &["--out", s(&out)]);
    assert_eq!(code, 1, "{v:#}");
    assert_eq!(v["heads_changed"], 1);
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(!written.contains("NaN"), "{written}");
    // The same table as `--table changes --format csv` prints: one table.
    let (code, table, err) = run(&[
        "diff",
        s(&mini()),
        s(&root),
        "--format",
        "csv",
        "--table",
        "changes",
    ]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(written, table);
    let mut rd = csv::Reader::from_reader(written.as_bytes());
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "split",
            "image",
            "moved_from",
            "image_identical",
            "landmark_max_move_px",
            "bbox_max_change_px",
            "d_yaw",
            "d_pitch",
            "d_roll",
            "note"
        ]
    );
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    assert_eq!(&r[0], "train");
    assert_eq!(&r[1], "Tasnim_Sultana_2009_0.jpg");
    assert_eq!(&r[2], "");
    assert_eq!(&r[3], "true");
    assert_eq!(&r[4], "5");
    assert_eq!(&r[5], "0");
    // NaN − stored yaw is no number: empty, as in every CSV of the tool.
    assert_eq!(&r[6], "");
    assert_eq!(&r[7], "0");
    assert_eq!(&r[8], "0");
}
