//! Annotations that read without error but mean something else (issue 12, part 4):
//! angles in radians, landmarks normalised to [0, 1], boxes in the other layout,
//! angles in another axis order; and releases where nothing (or not everything) is
//! read. Each altered release is built at runtime from the mini fixture and checked
//! as a folder and as a zip.

use std::path::{Path, PathBuf};

use crate::support::*;
use serde_json::Value;

type Arrays = Vec<(String, Vec<usize>, Vec<f64>)>;

/// Every `.npz` of a release folder with the (width, height) of its image.
fn npz_files(root: &Path) -> Vec<(PathBuf, (u32, u32))> {
    let mut out = Vec::new();
    for (imgs, npzs) in [
        ("train/images_train", "train/npz_train"),
        ("test/images_test", "test/npz_test"),
    ] {
        for n in names(&root.join(npzs)) {
            let stem = n.trim_end_matches(".npz");
            let img = root.join(imgs).join(format!("{stem}.jpg"));
            let size = image::image_dimensions(&img).unwrap();
            out.push((root.join(npzs).join(&n), size));
        }
    }
    out
}

/// Rewrites every annotation of `root` with `edit(arrays, image size)`.
fn edit_all(root: &Path, edit: impl Fn(&mut Arrays, (u32, u32))) {
    for (p, size) in npz_files(root) {
        rewrite_npz(&p, |a| edit(a, size));
    }
}

fn array<'a>(a: &'a mut Arrays, name: &str) -> &'a mut Vec<f64> {
    &mut a.iter_mut().find(|x| x.0 == name).unwrap().2
}

/// A mini copy in `dir` altered by `edit`, and the same zipped.
fn altered(dir: &Path, edit: impl Fn(&mut Arrays, (u32, u32))) -> (PathBuf, PathBuf) {
    let root = mini_copy(dir);
    edit_all(&root, edit);
    let zip = dir.join("altered.zip");
    zip_tree(&root, &zip);
    (root, zip)
}

fn verify(path: &Path, extra: &[&str]) -> (i32, Value, String) {
    let profile = crate::support::mini_profile();
    let mut args = vec![
        "verify",
        s(path),
        "--expect",
        s(&profile),
        "--format",
        "json",
    ];
    args.extend(extra);
    let (code, out, err) = run(&args);
    assert!(!err.contains("panicked"), "{err}");
    (code, serde_json::from_str(&out).expect("json"), err)
}

fn check<'a>(v: &'a Value, id: &str) -> &'a Value {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap()
}

fn with_status(v: &Value, status: &str) -> Vec<String> {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["status"] == status)
        .map(|c| c["id"].as_str().unwrap().to_string())
        .collect()
}

/// Every number in `a` within `tol` (relative, see [`close`]) of the one in `b`;
/// everything else equal.
fn json_close(a: &Value, b: &Value, tol: f64, at: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(close(x, y, tol), "{at}: {x} vs {y}");
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                json_close(p, q, tol, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, p) in x {
                json_close(p, &y[k], tol, &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

fn json_of(args: &[&str], want: i32) -> (Value, String) {
    let (code, out, err) = run(args);
    assert_eq!(code, want, "{args:?}\n{err}");
    (serde_json::from_str(&out).expect("json"), err)
}

const ANGLES: [&str; 3] = ["pitch", "yaw", "roll"];

fn to_radians(a: &mut Arrays, _: (u32, u32)) {
    for k in ANGLES {
        let v = array(a, k);
        v[0] = v[0].to_radians();
    }
}

fn normalise(a: &mut Arrays, (w, h): (u32, u32)) {
    for (k, cols) in [("landmarks_68", 2), ("mesh_478", 3)] {
        for p in array(a, k).chunks_mut(cols) {
            p[0] /= f64::from(w);
            p[1] /= f64::from(h);
        }
    }
}

#[test]
fn radians_fail_verify_and_read_right_with_angle_unit_rad() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, zip) = altered(tmp.path(), to_radians);
    for path in [&root, &zip] {
        let (code, v, _) = verify(path, &[]);
        assert_eq!(code, 1);
        assert_eq!(with_status(&v, "fail"), ["annotations.plausible"]);
        let c = check(&v, "annotations.plausible");
        let msg = c["message"].as_str().unwrap();
        assert!(
            msg.starts_with("every stored angle of 72 file(s) is within ±π"),
            "{msg}"
        );
        assert!(
            msg.contains(
                "radians suspected, e.g. train/npz_train/Ashik_Karim_(cropped)_0.npz: pitch "
            ),
            "{msg}"
        );
        assert!(msg.contains("pass --angle-unit rad"), "{msg}");
        assert_eq!(v["warnings"][0]["id"], "angle_unit");
        assert_eq!(v["warnings"][0]["fix"], "--angle-unit rad");
        assert_eq!(v["warnings"][0]["status"], "fail");
        // Named, the copy verifies clean: 16 checks pass.
        let (code, v, _) = verify(path, &["--angle-unit", "rad"]);
        assert_eq!(code, 0, "{v}");
        assert_eq!(with_status(&v, "pass").len(), 16);
        assert_eq!(v["warnings"], serde_json::json!([]));
    }
    // The same unit from a schema file.
    let schema = tmp.path().join("schema.json");
    std::fs::write(&schema, r#"{"angle_unit": "rad"}"#).unwrap();
    let (code, _, _) = verify(&zip, &["--schema", s(&schema)]);
    assert_eq!(code, 0);
}

#[test]
fn radians_copy_gives_the_degree_figures_in_every_command() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, zip) = altered(tmp.path(), to_radians);
    let (want, _) = json_of(&["stats", s(&mini()), "--format", "json"], 0);
    let (want_rd, _) = json_of(&["rederive", s(&mini()), "--format", "json"], 0);
    for path in [&root, &zip] {
        // Unnamed: the figures are printed, but exit 1 and the fix on stderr.
        let (v, err) = json_of(&["stats", s(path), "--format", "json"], 1);
        assert!(err.contains("error: every stored angle"), "{err}");
        assert!(err.contains("--angle-unit rad"), "{err}");
        assert_eq!(v["warnings"][0]["id"], "angle_unit");
        let (_, err) = json_of(&["rederive", s(path), "--format", "json"], 1);
        assert!(err.contains("--angle-unit rad"), "{err}");
        // Named: the same statistics and agreement as the degree release.
        let (v, err) = json_of(
            &["stats", s(path), "--format", "json", "--angle-unit", "rad"],
            0,
        );
        assert!(!err.contains("error"), "{err}");
        json_close(&v, &want, 1e-9, "stats");
        let (v, _) = json_of(
            &[
                "rederive",
                s(path),
                "--format",
                "json",
                "--angle-unit",
                "rad",
            ],
            0,
        );
        json_close(&v, &want_rd, 1e-6, "rederive");
    }
    // eval reads the converted labels: predictions equal to the degree labels score 0.
    let pred = tmp.path().join("pred.csv");
    let mut w = csv::Writer::from_path(&pred).unwrap();
    w.write_record(["image", "yaw", "pitch", "roll"]).unwrap();
    for l in reference()["labels"].as_array().unwrap() {
        if l["split"] == "test" {
            let f = |k: &str| l[k].as_f64().unwrap().to_string();
            w.write_record([
                l["image"].as_str().unwrap().to_string(),
                f("yaw"),
                f("pitch"),
                f("roll"),
            ])
            .unwrap();
        }
    }
    w.flush().unwrap();
    let (code, _, err) = run(&["eval", s(&root), s(&pred), "--bootstrap", "0"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("the labels look misread: every stored angle of 72 file(s) is within ±π"),
        "{err}"
    );
    assert!(err.contains("--angle-unit rad"), "{err}");
    let (v, _) = json_of(
        &[
            "eval",
            s(&zip),
            s(&pred),
            "--bootstrap",
            "0",
            "--format",
            "json",
            "--angle-unit",
            "rad",
        ],
        0,
    );
    let m = &v["models"][0];
    assert_eq!(m["n"], 16);
    let mae = m["mae"]["mean"].as_f64().unwrap();
    assert!(mae.abs() < 1e-9, "{mae}");
}

#[test]
fn normalised_landmarks_fail_verify_and_read_right_when_named() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, zip) = altered(tmp.path(), normalise);
    let (want_rd, _) = json_of(&["rederive", s(&mini()), "--format", "json"], 0);
    for path in [&root, &zip] {
        let (code, v, _) = verify(path, &[]);
        assert_eq!(code, 1);
        assert_eq!(with_status(&v, "fail"), ["annotations.plausible"]);
        let msg = check(&v, "annotations.plausible")["message"]
            .as_str()
            .unwrap()
            .to_string();
        assert!(
            msg.starts_with("every landmark and mesh point of 72 file(s) is inside [0, 1]² (give or take 0.25): normalised coordinates suspected, e.g. train/npz_train/Ashik_Karim_(cropped)_0.npz: landmark at ("),
            "{msg}"
        );
        assert!(msg.contains("pass --landmark-units normalized"), "{msg}");
        let (code, v, _) = verify(path, &["--landmark-units", "normalized"]);
        assert_eq!(code, 0, "{v}");
        assert_eq!(with_status(&v, "pass").len(), 16);
        // rederive: unnamed it fails on every sample's geometry and says why; named it
        // agrees with the pixel release.
        let (_, err) = json_of(&["rederive", s(path), "--format", "json"], 1);
        assert!(err.contains("--landmark-units normalized"), "{err}");
        let (v, _) = json_of(
            &[
                "rederive",
                s(path),
                "--format",
                "json",
                "--landmark-units",
                "normalized",
            ],
            0,
        );
        for k in ["n", "solved", "failed", "within_tolerance", "convention"] {
            assert_eq!(v[k], want_rd[k], "{k}");
        }
        json_close(&v["axes"], &want_rd["axes"], 1e-4, "rederive.axes");
        json_close(&v["splits"], &want_rd["splits"], 1e-4, "rederive.splits");
    }
}

#[test]
fn export_refuses_misread_labels_and_writes_them_when_named() {
    // Radians read as degrees, normalised landmarks read as pixels: exported,
    // they would be wrong training labels (exit 0 would say "read correctly").
    let tmp = tempfile::tempdir().unwrap();
    type Edit = fn(&mut Arrays, (u32, u32));
    let cases: [(&str, Edit, [&str; 2], &str); 2] = [
        (
            "rad",
            to_radians,
            ["--angle-unit", "rad"],
            "--angle-unit rad",
        ),
        (
            "norm",
            normalise,
            ["--landmark-units", "normalized"],
            "--landmark-units normalized",
        ),
    ];
    let export = |path: &Path, out: &Path, extra: &[&str]| {
        let o = bin()
            .args(["export", s(path), "--to", "table", "--out", s(out), "-q"])
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.code().unwrap(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let want_out = tmp.path().join("want");
    assert_eq!(export(&mini(), &want_out, &[]).0, 0);
    let want = std::fs::read_to_string(want_out.join("labels.csv")).unwrap();
    for (name, edit, flag, hint) in cases {
        let dir = tmp.path().join(name);
        std::fs::create_dir(&dir).unwrap();
        let (root, zip) = altered(&dir, edit);
        for path in [&root, &zip] {
            let out = dir.join("out");
            let (code, err) = export(path, &out, &[]);
            assert_eq!(code, 2, "{name}: {err}");
            assert!(
                err.contains("the labels look misread") && err.contains(hint),
                "{err}"
            );
            assert!(!out.exists(), "{name}: nothing written");
            let (code, err) = export(path, &out, &flag);
            assert_eq!(code, 0, "{name}: {err}");
            let got = std::fs::read_to_string(out.join("labels.csv")).unwrap();
            // The same rows as the unaltered release's (values to float rounding).
            assert_eq!(got.lines().count(), want.lines().count(), "{name}");
            assert_eq!(got.lines().next(), want.lines().next(), "{name}");
            std::fs::remove_dir_all(&out).unwrap();
        }
    }
}

#[test]
fn inverted_boxes_fail_with_the_box_and_the_other_layout() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // One box inverted; as x, y, w, h the others leave the image, so xyxy stays.
    let file = root.join("train/npz_train/Ashik_Karim_(cropped)_0.npz");
    rewrite_npz(&file, |a| {
        let b = array(a, "bbox");
        b.swap(0, 2);
    });
    let zip = tmp.path().join("box.zip");
    zip_tree(&root, &zip);
    for path in [&root, &zip] {
        let (code, v, _) = verify(path, &[]);
        assert_eq!(code, 1);
        assert_eq!(
            with_status(&v, "fail"),
            ["annotations.ranges", "annotations.plausible"]
        );
        let msg = check(&v, "annotations.plausible")["message"]
            .as_str()
            .unwrap()
            .to_string();
        assert!(
            msg.starts_with("1 box(es) empty or inverted read as xyxy, e.g. train/npz_train/Ashik_Karim_(cropped)_0.npz: ["),
            "{msg}"
        );
        assert!(msg.ends_with("]; pass --bbox-format xywh"), "{msg}");
        assert_eq!(v["warnings"][0]["fix"], "--bbox-format xywh");
    }
    // Chosen xywh, a box of width 0 proposes xyxy.
    let root2 = mini_copy(&tmp.path().join("b"));
    let file = root2
        .join("test/npz_test")
        .join(&names(&root2.join("test/npz_test"))[0]);
    rewrite_npz(&file, |a| array(a, "bbox")[2] = 0.0);
    let (code, v, _) = verify(&root2, &["--bbox-format", "xywh"]);
    assert_eq!(code, 1);
    assert_eq!(v["warnings"][0]["fix"], "--bbox-format xyxy");
    let msg = v["warnings"][0]["message"].as_str().unwrap();
    assert!(
        msg.starts_with("1 box(es) empty or inverted read as xywh, e.g. test/npz_test/"),
        "{msg}"
    );
}

#[test]
fn swapped_yaw_and_pitch_warn_with_the_order_that_fits() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, zip) = altered(tmp.path(), |a, _| {
        let p = array(a, "pitch")[0];
        let y = array(a, "yaw")[0];
        array(a, "pitch")[0] = y;
        array(a, "yaw")[0] = p;
    });
    for path in [&root, &zip] {
        let (code, v, _) = verify(path, &[]);
        assert_eq!(code, 0, "a warning only");
        assert_eq!(with_status(&v, "warn"), ["annotations.plausible"]);
        assert!(with_status(&v, "fail").is_empty());
        let msg = check(&v, "annotations.plausible")["message"]
            .as_str()
            .unwrap()
            .to_string();
        assert!(
            msg.starts_with("the stored angles agree with the ones re-derived from the landmarks far better in the axis order yaw,pitch,roll (--angle-order yaw,pitch,roll)"),
            "{msg}"
        );
        assert!(
            msg.ends_with("over 72 heads; pass --pitch-key yaw --yaw-key pitch --roll-key roll"),
            "{msg}"
        );
        assert_eq!(v["warnings"][0]["status"], "warn");
        // The fix named, it passes.
        let (code, v, _) = verify(path, &["--pitch-key", "yaw", "--yaw-key", "pitch"]);
        assert_eq!(code, 0);
        assert_eq!(check(&v, "annotations.plausible")["status"], "pass");
        // stats, rederive and show print the same warning on stderr (exit 0).
        let (_, err) = json_of(&["stats", s(path), "--format", "json"], 0);
        assert!(err.contains("warning: the stored angles agree"), "{err}");
        let (_, err) = json_of(&["rederive", s(path), "--format", "json"], 0);
        assert!(err.contains("--pitch-key yaw --yaw-key pitch"), "{err}");
    }
    let png = tmp.path().join("one.png");
    let (code, _, err) = run(&[
        "show",
        s(&zip),
        "Ashik_Karim_(cropped)_0.jpg",
        "--out",
        s(&png),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning: the stored angles agree"), "{err}");
}

#[test]
fn a_permuted_angle_vector_names_the_angle_order() {
    let tmp = tempfile::tempdir().unwrap();
    // One vector "angles" holding (yaw, pitch, roll), read by default as pitch, yaw, roll.
    let (root, zip) = altered(tmp.path(), |a, _| {
        let v: Vec<f64> = ["yaw", "pitch", "roll"]
            .iter()
            .map(|k| array(a, k)[0])
            .collect();
        a.retain(|x| !ANGLES.contains(&x.0.as_str()));
        a.push(("angles".into(), vec![3], v));
    });
    for path in [&root, &zip] {
        let (code, v, _) = verify(path, &[]);
        assert_eq!(code, 0);
        assert_eq!(v["warnings"][0]["fix"], "--angle-order yaw,pitch,roll");
        let (code, v, _) = verify(path, &["--angle-order", "yaw,pitch,roll"]);
        assert_eq!(code, 0);
        assert_eq!(with_status(&v, "pass").len(), 16);
    }
}

#[test]
fn no_angles_fail_the_schema_check_and_stats_eval_refuse() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, zip) = altered(tmp.path(), |a, _| {
        a.retain(|x| !ANGLES.contains(&x.0.as_str()))
    });
    for path in [&root, &zip] {
        let (code, v, _) = verify(path, &[]);
        assert_eq!(code, 1);
        let c = check(&v, "annotations.schema");
        assert_eq!(c["status"], "fail");
        assert_eq!(
            c["message"],
            "72 of 72 annotation files hold no angles under the detected schema (landmarks \"landmarks_68\"; no pitch/yaw/roll scalars or 3-vector found): name them with --angles-key or --pitch-key/--yaw-key/--roll-key"
        );
        let (code, out, err) = run(&["stats", s(path)]);
        assert_eq!(code, 2, "{out}");
        assert!(out.is_empty());
        assert!(err.contains("the train split has no labels: none of its 56 annotation files in train/npz_train holds angles"), "{err}");
    }
    let pred = tmp.path().join("p.csv");
    std::fs::write(&pred, "image,yaw,pitch,roll\nx_0.jpg,1,2,3\n").unwrap();
    let (code, _, err) = run(&["eval", s(&zip), s(&pred)]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no pose (pitch, yaw, roll) in the annotation"),
        "{err}"
    );
}

#[test]
fn a_split_without_annotations_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    for n in names(&root.join("test/npz_test")) {
        std::fs::remove_file(root.join("test/npz_test").join(n)).unwrap();
    }
    let zip = tmp.path().join("r.zip");
    zip_tree(&root, &zip);
    for path in [&root, &zip] {
        let (code, out, err) = run(&["stats", s(path)]);
        assert_eq!(code, 2, "{out}");
        assert!(
            err.contains("the test split has no labels: none of its 16 head images has a readable annotation in test/npz_test; e.g. "),
            "{err}"
        );
        // rederive reads what it can and exits 1: 16 labels were not read.
        let (code, _, err) = run(&["rederive", s(path)]);
        assert_eq!(code, 1);
        assert!(err.contains("16 sample(s) could not be derived:"), "{err}");
        assert!(err.contains("missing annotation: no "), "{err}");
    }
}

#[test]
fn one_missing_annotation_makes_rederive_exit_1() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    std::fs::remove_file(root.join("train/npz_train/Ashik_Karim_(cropped)_0.npz")).unwrap();
    let (code, out, err) = run(&["rederive", s(&root), "--format", "json"]);
    assert_eq!(code, 1, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["failed"], 1);
    assert!(
        err.contains(
            "train/Ashik_Karim_(cropped)_0.jpg: missing annotation: no Ashik_Karim_(cropped)_0.npz"
        ),
        "{err}"
    );
    // The clean fixture exits 0.
    let (code, _, _) = run(&["rederive", s(&mini()), "-q"]);
    assert_eq!(code, 0);
}

#[test]
fn no_annotation_files_at_all_fail() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    for d in ["train/npz_train", "test/npz_test"] {
        for n in names(&root.join(d)) {
            std::fs::remove_file(root.join(d).join(n)).unwrap();
        }
    }
    let (code, v, _) = verify(&root, &[]);
    assert_eq!(code, 1);
    let c = check(&v, "annotations.schema");
    assert_eq!(c["status"], "fail");
    assert!(
        c["message"]
            .as_str()
            .unwrap()
            .starts_with("no schema detected"),
        "{c}"
    );
    assert_eq!(check(&v, "annotations.plausible")["status"], "skip");
    let (code, _, err) = run(&["stats", s(&root)]);
    assert_eq!(code, 2);
    assert!(err.contains("no .npz annotation files found"), "{err}");
}

#[test]
fn the_clean_fixture_has_no_findings() {
    let tmp = tempfile::tempdir().unwrap();
    for path in [mini(), mini_zip(tmp.path())] {
        let (code, v, _) = verify(&path, &[]);
        assert_eq!(code, 0);
        assert_eq!(with_status(&v, "pass").len(), 16);
        assert_eq!(
            check(&v, "annotations.plausible")["message"],
            "angles read as degrees, landmarks as pixels, boxes as xyxy; the axis order fits the poses re-derived for 72 sampled heads"
        );
        let (_, err) = json_of(&["stats", s(&path), "--format", "json"], 0);
        assert!(err.is_empty(), "{err}");
    }
}
