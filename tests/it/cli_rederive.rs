//! `bengal-hp rederive` end to end, on a folder and on a zip of the same release.
//!
//! The release built here holds OpenCV 4.10's own answers: each sample's six points,
//! image size and stored angles come from a row of `fixtures/pnp/solvepnp.csv`
//! (written by `fixtures/pnp/make_reference.py`: cv2.solvePnP + cv2.Rodrigues +
//! cv2.RQDecomp3x3 + the mirror fix), some labels are shifted by hand to stand for manual
//! corrections, and a few samples are broken on purpose. The mini fixture's tests (stored
//! labels = the pipeline's output, perturbed samples listed in its manifest) are at the end.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use ndarray::{arr0, Array2};
use ndarray_npy::NpzWriter;
use serde_json::Value;

use crate::support::{bin, copy_tree, mini, png, zip_dir_with};

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One row of the OpenCV reference.
#[derive(Debug, Clone)]
struct Case {
    width: u32,
    height: u32,
    points: [[f64; 2]; 6],
    /// OpenCV's tvec z.
    tz: f64,
    /// OpenCV's angles after the mirror fix: pitch, yaw, roll.
    fixed: [f64; 3],
}

fn opencv_cases(n: usize) -> Vec<Case> {
    let path = manifest_dir().join("fixtures/pnp/solvepnp.csv");
    let mut r = csv::Reader::from_path(&path).expect("solvepnp.csv");
    let h = r.headers().expect("header").clone();
    let col = |name: &str| h.iter().position(|c| c == name).expect(name);
    let (kind, w, hh, tz) = (col("kind"), col("width"), col("height"), col("tz"));
    let (p, y, ro) = (col("pitch"), col("yaw"), col("roll"));
    let uv: Vec<(usize, usize)> = (0..6)
        .map(|i| (col(&format!("u{i}")), col(&format!("v{i}"))))
        .collect();
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.expect("record");
        let num = |i: usize| rec[i].parse::<f64>().expect("number");
        let width: u32 = rec[w].parse().expect("width");
        // Normal cases with images small enough to write quickly.
        if &rec[kind] != "normal" || width > 1000 {
            continue;
        }
        out.push(Case {
            width,
            height: rec[hh].parse().expect("height"),
            points: std::array::from_fn(|i| [num(uv[i].0), num(uv[i].1)]),
            tz: num(tz),
            fixed: [num(p), num(y), num(ro)],
        });
        if out.len() == n {
            break;
        }
    }
    out
}

/// What one sample of the built release holds.
#[derive(Debug, Clone)]
enum Content {
    /// Six points (the rest of the 68 landmarks zero), a mesh with the same six points
    /// at MediaPipe's indices, and stored angles.
    Good { case: Case, stored: [f64; 3] },
    /// All six points at one place.
    Degenerate,
    /// An image with no npz.
    NoAnnotation,
    /// An npz, but the image is not an image.
    BadImage,
    /// Only 30 landmarks stored.
    ShortLandmarks,
}

struct Sample {
    train: bool,
    name: String,
    content: Content,
}

fn npz(landmarks: Array2<f64>, mesh: Option<Array2<f64>>, stored: [f64; 3]) -> Vec<u8> {
    let mut w = NpzWriter::new(std::io::Cursor::new(Vec::new()));
    w.add_array("landmarks_68", &landmarks).expect("lm");
    if let Some(m) = mesh {
        w.add_array("mesh_478", &m).expect("mesh");
    }
    w.add_array("pitch", &arr0(stored[0])).expect("pitch");
    w.add_array("yaw", &arr0(stored[1])).expect("yaw");
    w.add_array("roll", &arr0(stored[2])).expect("roll");
    w.finish().expect("finish").into_inner()
}

const SIX_68: [usize; 6] = [30, 8, 36, 45, 48, 54];
const SIX_MESH: [usize; 6] = [1, 152, 33, 263, 61, 291];

fn sample_files(s: &Sample) -> Vec<(String, Vec<u8>)> {
    let (img_dir, npz_dir) = if s.train {
        ("train/images_train", "train/npz_train")
    } else {
        ("test/images_test", "test/npz_test")
    };
    let stem = s.name.trim_end_matches(".png");
    let img = format!("{img_dir}/{}", s.name);
    let ann = format!("{npz_dir}/{stem}.npz");
    match &s.content {
        Content::Good { case, stored } => {
            let mut lm = Array2::<f64>::zeros((68, 2));
            let mut mesh = Array2::<f64>::zeros((478, 3));
            for k in 0..6 {
                for c in 0..2 {
                    lm[[SIX_68[k], c]] = case.points[k][c];
                    mesh[[SIX_MESH[k], c]] = case.points[k][c];
                }
            }
            vec![
                (img, png(case.width, case.height)),
                (ann, npz(lm, Some(mesh), *stored)),
            ]
        }
        Content::Degenerate => {
            let lm = Array2::<f64>::from_elem((68, 2), 50.0);
            let mesh = Array2::<f64>::from_elem((478, 3), 50.0);
            vec![(img, png(100, 120)), (ann, npz(lm, Some(mesh), [0.0; 3]))]
        }
        Content::NoAnnotation => vec![(img, png(100, 120))],
        Content::BadImage => {
            let lm = Array2::<f64>::zeros((68, 2));
            let mesh = Array2::<f64>::zeros((478, 3));
            vec![
                (img, b"not an image at all".to_vec()),
                (ann, npz(lm, Some(mesh), [0.0; 3])),
            ]
        }
        Content::ShortLandmarks => {
            let lm = Array2::<f64>::zeros((30, 2));
            let mesh = Array2::<f64>::zeros((478, 3));
            vec![(img, png(100, 120)), (ann, npz(lm, Some(mesh), [0.0; 3]))]
        }
    }
}

const CSV_HEAD: &str = "filename,uploader\n";

/// Writes the release as `dir/Bengal-HP_RU/` and as `dir/Bengal-HP_RU.zip` (root folder
/// inside); returns both paths.
fn write_release(dir: &Path, samples: &[Sample]) -> (PathBuf, PathBuf) {
    let mut files: Vec<(String, Vec<u8>)> = vec![
        ("train.csv".into(), CSV_HEAD.as_bytes().to_vec()),
        ("test.csv".into(), CSV_HEAD.as_bytes().to_vec()),
    ];
    for s in samples {
        files.extend(sample_files(s));
    }
    let root = dir.join("Bengal-HP_RU");
    for (rel, bytes) in &files {
        let p = root.join(rel);
        std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
        std::fs::write(&p, bytes).expect("write");
    }
    let zip_path = dir.join("Bengal-HP_RU.zip");
    zip_dir_with(
        &root,
        &zip_path,
        "Bengal-HP_RU/",
        Some(zip::CompressionMethod::Deflated),
    );
    (root, zip_path)
}

/// The hand-made label shifts, by sample index: (axis, degrees).
const SHIFTS: [(usize, usize, f64); 6] = [
    (3, 1, 5.0),
    (7, 0, -4.0),
    (11, 2, 2.5),
    (19, 1, -1.5),
    (25, 0, 8.0),
    (33, 1, 3.0),
];
const GOOD: usize = 40;
const TRAIN_GOOD: usize = 30;

/// 40 OpenCV cases (30 train, 10 test), six of them with shifted labels, and four broken
/// samples in train. With `flip_yaw` every stored yaw is negated.
fn reference_samples(flip_yaw: bool) -> (Vec<Sample>, Vec<Case>) {
    let cases = opencv_cases(GOOD);
    assert_eq!(cases.len(), GOOD);
    let mut samples = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let mut stored = c.fixed;
        for &(k, axis, d) in &SHIFTS {
            if k == i {
                stored[axis] += d;
            }
        }
        if flip_yaw {
            stored[1] = -stored[1];
        }
        samples.push(Sample {
            train: i < TRAIN_GOOD,
            name: format!("case_{i:02}_0.png"),
            content: Content::Good {
                case: c.clone(),
                stored,
            },
        });
    }
    for (name, content) in [
        ("zz_degenerate_0.png", Content::Degenerate),
        ("zz_no_annotation_0.png", Content::NoAnnotation),
        ("zz_bad_image_0.png", Content::BadImage),
        ("zz_short_landmarks_0.png", Content::ShortLandmarks),
    ] {
        samples.push(Sample {
            train: true,
            name: name.into(),
            content,
        });
    }
    (samples, cases)
}

fn json(path: &Path, extra: &[&str]) -> Value {
    let out = bin()
        .arg("rederive")
        .arg(path)
        .args(["--format", "json"])
        .args(extra)
        .output()
        .expect("run");
    // Exit 1 exactly when some sample's annotation is missing or unreadable (the
    // reference release has zz_no_annotation and zz_short_landmarks), else 0.
    let err = String::from_utf8_lossy(&out.stderr);
    let unread = ["missing annotation", "unreadable npz", "missing landmarks"]
        .iter()
        .any(|r| err.contains(r));
    assert_eq!(
        out.status.code(),
        Some(if unread { 1 } else { 0 }),
        "rederive: {err}"
    );
    serde_json::from_slice(&out.stdout).expect("json")
}

/// `--out` rows by image name: every column by header name.
fn csv_rows(path: &Path) -> (Vec<String>, BTreeMap<String, BTreeMap<String, String>>) {
    let mut r = csv::Reader::from_path(path).expect("csv");
    let header: Vec<String> = r
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let mut rows = BTreeMap::new();
    for rec in r.records() {
        let rec = rec.expect("record");
        let m: BTreeMap<String, String> = header
            .iter()
            .cloned()
            .zip(rec.iter().map(String::from))
            .collect();
        assert!(
            rows.insert(m["image"].clone(), m).is_none(),
            "one row per image"
        );
    }
    (header, rows)
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

fn wrapped_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

const HEADER: &str = "split,image,stored_pitch,stored_yaw,stored_roll,derived_pitch,derived_yaw,derived_roll,reproj_rmse_px,status";

#[test]
fn agrees_with_opencv_on_folder_and_zip() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, cases) = reference_samples(false);
    let (dir, zip) = write_release(tmp.path(), &samples);
    for (k, release) in [dir, zip].iter().enumerate() {
        let out_csv = tmp.path().join(format!("rows_{k}.csv"));
        let v = json(
            release,
            &["--out", out_csv.to_str().expect("utf8"), "--worst", "6"],
        );

        // Counts: 44 samples, 4 broken; 40 compared, 34 of them unshifted.
        assert_eq!(v["n"], 44);
        assert_eq!(v["solved"], 40);
        assert_eq!(v["failed"], 4);
        assert_eq!(v["tolerance_deg"], 1.0);
        assert_eq!(v["convention"], "paper");
        let within = v["within_tolerance"].as_f64().expect("within");
        assert!((within - 34.0 / 40.0).abs() < 1e-12, "{within}");
        assert_eq!(v["splits"]["train"]["n"], 34);
        assert_eq!(v["splits"]["train"]["failed"], 4);
        assert_eq!(v["splits"]["test"]["n"], 10);
        // Test split: 10 samples, one shifted (case 33).
        let wt = v["splits"]["test"]["within_tolerance"].as_f64().expect("w");
        assert!((wt - 0.9).abs() < 1e-12);
        // The largest errors are the largest shifts: pitch 8 (case 25), yaw 5 (case 3),
        // roll 2.5 (case 11).
        let pmax = v["axes"]["pitch"]["max"].as_f64().expect("max");
        assert!((pmax - 8.0).abs() < 1e-3, "pitch max {pmax}");
        let ymax = v["axes"]["yaw"]["max"].as_f64().expect("max");
        assert!((ymax - 5.0).abs() < 1e-3, "yaw max {ymax}");
        let rmax = v["axes"]["roll"]["max"].as_f64().expect("max");
        assert!((rmax - 2.5).abs() < 1e-3, "roll max {rmax}");
        // Roll errors: 39 zeros and one 2.5: MAE = 2.5 / 40.
        let rmae = v["axes"]["roll"]["mae"].as_f64().expect("mae");
        assert!((rmae - 2.5 / 40.0).abs() < 1e-3 / 40.0, "{rmae}");
        // The worst six are the six shifted samples, largest shift first.
        let worst: Vec<&str> = v["worst"]
            .as_array()
            .expect("worst")
            .iter()
            .map(|w| w["image"].as_str().expect("image"))
            .collect();
        assert_eq!(
            worst,
            [
                "case_25_0.png",
                "case_03_0.png",
                "case_07_0.png",
                "case_33_0.png",
                "case_11_0.png",
                "case_19_0.png"
            ]
        );

        let text = std::fs::read_to_string(&out_csv).expect("csv");
        assert_eq!(text.lines().next(), Some(HEADER));
        let (header, rows) = csv_rows(&out_csv);
        assert_eq!(header.len(), 10);
        assert_eq!(rows.len(), 44);
        for (i, c) in cases.iter().enumerate() {
            let r = &rows[&format!("case_{i:02}_0.png")];
            assert_eq!(r["split"], if i < TRAIN_GOOD { "train" } else { "test" });
            for (a, name) in ["derived_pitch", "derived_yaw", "derived_roll"]
                .iter()
                .enumerate()
            {
                let d = wrapped_diff(num(&r[*name]), c.fixed[a]);
                assert!(
                    d < 1e-3,
                    "case {i} {name}: {} vs OpenCV {}",
                    r[*name],
                    c.fixed[a]
                );
            }
            // OpenCV put these behind the camera; the port flags them.
            if c.tz < 0.0 {
                assert_eq!(r["status"], "behind_camera", "case {i}");
            }
            if r["status"] == "ok" {
                assert!(c.tz > 0.0);
            }
        }
        let status = |n: &str| rows[n]["status"].clone();
        assert!(status("zz_degenerate_0.png").starts_with("failed: degenerate points"));
        assert!(status("zz_no_annotation_0.png").starts_with("failed: missing annotation"));
        assert!(status("zz_bad_image_0.png").starts_with("failed: unreadable image"));
        assert!(status("zz_short_landmarks_0.png").starts_with("failed: missing landmarks"));
        assert_eq!(rows["zz_bad_image_0.png"]["derived_yaw"], "");
    }
    // At least one OpenCV case in the set is behind the camera, so the flag was exercised.
    assert!(cases.iter().any(|c| c.tz < 0.0));
}

#[test]
fn json_keys_are_exactly_the_issues() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, _) = reference_samples(false);
    let (dir, _) = write_release(tmp.path(), &samples);
    let v = json(&dir, &[]);
    let keys = |v: &Value| -> Vec<String> {
        let mut k: Vec<String> = v.as_object().expect("object").keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(
        keys(&v),
        [
            "axes",
            "convention",
            "failed",
            "n",
            // The notes under the tables (issue 15: in every format).
            "notes",
            "solved",
            "splits",
            "tolerance_deg",
            "within_tolerance",
            "worst"
        ]
    );
    assert_eq!(keys(&v["axes"]), ["pitch", "roll", "yaw"]);
    assert_eq!(keys(&v["axes"]["yaw"]), ["mae", "max", "median", "p95"]);
    assert_eq!(keys(&v["splits"]), ["test", "train"]);
    assert_eq!(
        keys(&v["splits"]["train"]),
        ["axes", "failed", "n", "solved", "within_tolerance"]
    );
    assert_eq!(v["worst"].as_array().expect("worst").len(), 10);
    assert_eq!(keys(&v["worst"][0]), ["derived", "image", "stored"]);
    assert_eq!(keys(&v["worst"][0]["stored"]), ["pitch", "roll", "yaw"]);
    assert_eq!(keys(&v["worst"][0]["derived"]), ["pitch", "roll", "yaw"]);
}

#[test]
fn auto_finds_flipped_yaw() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, _) = reference_samples(true);
    let (dir, zip) = write_release(tmp.path(), &samples);
    for release in [&dir, &zip] {
        let paper = json(release, &[]);
        let within = paper["within_tolerance"].as_f64().expect("w");
        assert!(within < 0.5, "paper convention should disagree: {within}");
        let auto = json(release, &["--convention", "auto"]);
        assert_eq!(auto["convention"], "pitch+ yaw- roll+ fix=mirror");
        let within = auto["within_tolerance"].as_f64().expect("w");
        assert!((within - 34.0 / 40.0).abs() < 1e-12, "{within}");
    }
}

#[test]
fn mesh_points_give_the_landmarks_result() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, _) = reference_samples(false);
    let (dir, _) = write_release(tmp.path(), &samples);
    let (a, b) = (tmp.path().join("lm.csv"), tmp.path().join("mesh.csv"));
    for (p, points) in [(&a, "landmarks"), (&b, "mesh")] {
        bin()
            .arg("rederive")
            .arg(&dir)
            .args(["--points", points, "-q", "--out"])
            .arg(p)
            .assert()
            // zz_no_annotation has no annotation: exit 1 (the rest is still written).
            .code(1);
    }
    let (_, ra) = csv_rows(&a);
    let (_, rb) = csv_rows(&b);
    for (image, row) in &ra {
        if image == "zz_short_landmarks_0.png" {
            // The mesh is complete there: only the landmarks are short.
            assert!(rb[image]["status"].starts_with("failed: degenerate points"));
            continue;
        }
        assert_eq!(row, &rb[image], "{image}");
    }
}

#[test]
fn robust_solver_reported_beside_faithful() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, cases) = reference_samples(false);
    let (dir, _) = write_release(tmp.path(), &samples);
    let out = tmp.path().join("robust.csv");
    let v = json(
        &dir,
        &["--solver", "robust", "--out", out.to_str().expect("utf8")],
    );
    // The main figures stay the faithful ones.
    assert!((v["within_tolerance"].as_f64().expect("w") - 34.0 / 40.0).abs() < 1e-12);
    let r = &v["robust"];
    assert_eq!(r["solved"], 40);
    assert_eq!(r["behind_camera"], 0);
    let behind = cases.iter().filter(|c| c.tz < 0.0).count() as u64;
    assert!(r["faithful_behind_camera"].as_u64().expect("n") >= behind);
    let (header, rows) = csv_rows(&out);
    assert_eq!(header.len(), 15);
    assert_eq!(header[..10].join(","), HEADER);
    for (i, c) in cases.iter().enumerate() {
        let row = &rows[&format!("case_{i:02}_0.png")];
        assert_eq!(row["robust_status"], "ok");
        if c.tz > 0.0 && row["status"] == "ok" {
            // In front already: the robust solve finds the same pose.
            for a in ["pitch", "yaw", "roll"] {
                let d = wrapped_diff(
                    num(&row[&format!("derived_{a}")]),
                    num(&row[&format!("robust_{a}")]),
                );
                assert!(d < 1e-3, "case {i} {a}");
            }
        }
    }
}

#[test]
fn out_refuses_to_overwrite_without_force() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, _) = reference_samples(false);
    let (dir, _) = write_release(tmp.path(), &samples);
    let out = tmp.path().join("rows.csv");
    std::fs::write(&out, "keep me").expect("write");
    bin()
        .arg("rederive")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("already exists"));
    assert_eq!(std::fs::read_to_string(&out).expect("read"), "keep me");
    bin()
        .arg("rederive")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .args(["--force", "-q"])
        .assert()
        // zz_no_annotation has no annotation: exit 1 (the file is still written).
        .code(1)
        .stdout("");
    let text = std::fs::read_to_string(&out).expect("read");
    assert_eq!(text.lines().next(), Some(HEADER));
    assert_eq!(text.lines().count(), 45);
}

#[test]
fn bad_input_exits_2() {
    let tmp = tempfile::tempdir().expect("tmp");
    let missing = tmp.path().join("nope");
    bin().arg("rederive").arg(&missing).assert().code(2);
    // A folder that is no release.
    std::fs::create_dir_all(tmp.path().join("empty")).expect("mkdir");
    bin()
        .arg("rederive")
        .arg(tmp.path().join("empty"))
        .assert()
        .code(2);
    let (samples, _) = reference_samples(false);
    let (dir, _) = write_release(tmp.path(), &samples);
    // Bad flags and a bad model file.
    for args in [
        vec!["--tolerance", "-1"],
        vec!["--tolerance", "nan"],
        vec!["--points", "dots"],
        vec!["--convention", "sideways"],
    ] {
        bin().arg("rederive").arg(&dir).args(&args).assert().code(2);
    }
    let model = tmp.path().join("model.json");
    std::fs::write(&model, "[[0, 0, 0]]").expect("write");
    bin()
        .arg("rederive")
        .arg(&dir)
        .arg("--model")
        .arg(&model)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("bad model file"));
}

#[test]
fn model_file_replaces_the_canonical_model() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, _) = reference_samples(false);
    let (dir, _) = write_release(tmp.path(), &samples);
    // The canonical model written out gives the same figures as the default.
    let model = tmp.path().join("canonical.json");
    std::fs::write(
        &model,
        "[[0,0,0],[0,-330,-65],[-225,170,-135],[225,170,-135],[-150,-150,-125],[150,-150,-125]]",
    )
    .expect("write");
    let a = json(&dir, &[]);
    let b = json(&dir, &["--model", model.to_str().expect("utf8")]);
    assert_eq!(a, b);
    // A model scaled by 2 gives the same rotations (only the depth doubles).
    std::fs::write(
        &model,
        "[[0,0,0],[0,-660,-130],[-450,340,-270],[450,340,-270],[-300,-300,-250],[300,-300,-250]]",
    )
    .expect("write");
    let c = json(&dir, &["--model", model.to_str().expect("utf8")]);
    for axis in ["pitch", "yaw", "roll"] {
        let (x, y) = (
            a["axes"][axis]["mae"].as_f64().expect("mae"),
            c["axes"][axis]["mae"].as_f64().expect("mae"),
        );
        assert!((x - y).abs() < 1e-6, "{axis}: {x} vs {y}");
    }
}

// ---------------------------------------------------------------------------------------
// The mini fixture: `synth` stores the pipeline's own output for its unperturbed samples
// and lists the perturbed (hand-shifted) ones in fixtures/mini/synth_manifest.json.

fn mini_manifest() -> Value {
    let text = std::fs::read_to_string(manifest_dir().join("fixtures/mini/synth_manifest.json"))
        .expect("manifest");
    serde_json::from_str(&text).expect("manifest json")
}

/// The fixture's manifest must say its labels are the pipeline's output (not the
/// sampled pose synth stored before the PnP port was wired in).
fn mini_stores_pipeline_output() -> bool {
    let m = mini_manifest();
    let source = m["angles_source"].as_str().unwrap_or("");
    assert!(
        !source.contains("not yet wired") && !source.is_empty(),
        "the mini fixture does not store the pipeline output: {source}"
    );
    true
}

/// `split/image` of every perturbed sample, with its stored-minus-pipeline shift.
fn mini_perturbed() -> BTreeMap<String, Value> {
    mini_manifest()["perturbed"]
        .as_array()
        .expect("perturbed")
        .iter()
        .map(|p| {
            (
                format!(
                    "{}/{}",
                    p["split"].as_str().expect("split"),
                    p["image"].as_str().expect("image")
                ),
                p.clone(),
            )
        })
        .collect()
}

#[test]
fn mini_unperturbed_rederive_to_their_labels() {
    if !mini_stores_pipeline_output() {
        return;
    }
    let perturbed = mini_perturbed();
    assert!(!perturbed.is_empty());
    let behind: Vec<String> = mini_manifest()["behind_camera"]
        .as_array()
        .expect("behind_camera")
        .iter()
        .map(|v| v.as_str().expect("name").to_string())
        .collect();
    let tmp = tempfile::tempdir().expect("tmp");
    let zip = tmp.path().join("Bengal-HP_RU.zip");
    zip_dir_with(
        &mini(),
        &zip,
        "Bengal-HP_RU/",
        Some(zip::CompressionMethod::Deflated),
    );
    for (k, release) in [mini(), zip].iter().enumerate() {
        let out = tmp.path().join(format!("mini_{k}.csv"));
        let v = json(release, &["--out", out.to_str().expect("utf8")]);
        let (header, rows) = csv_rows(&out);
        assert_eq!(header.join(","), HEADER);
        let n = v["n"].as_u64().expect("n") as usize;
        assert_eq!(rows.len(), n);
        assert_eq!(v["failed"], 0);
        let mut unperturbed = 0;
        for row in rows.values() {
            let key = format!("{}/{}", row["split"], row["image"]);
            let err: Vec<f64> = ["pitch", "yaw", "roll"]
                .iter()
                .map(|a| {
                    wrapped_diff(
                        num(&row[&format!("stored_{a}")]),
                        num(&row[&format!("derived_{a}")]),
                    )
                })
                .collect();
            match perturbed.get(&key) {
                Some(p) => {
                    // Outside the tolerance, and the derived angles are the pipeline's.
                    assert!(err.iter().any(|e| *e > 1.0), "{key}: {err:?}");
                    for a in ["pitch", "yaw", "roll"] {
                        let want = p["pipeline"][a].as_f64().expect("pipeline");
                        let got = num(&row[&format!("derived_{a}")]);
                        assert!(wrapped_diff(got, want) < 1e-3, "{key} {a}: {got} vs {want}");
                    }
                }
                None => {
                    unperturbed += 1;
                    assert!(err.iter().all(|e| *e < 1e-3), "{key}: {err:?}");
                }
            }
            assert_eq!(
                row["status"] == "behind_camera",
                behind.contains(&key),
                "{key}: status {}",
                row["status"]
            );
        }
        assert_eq!(unperturbed + perturbed.len(), n);
        let within = v["within_tolerance"].as_f64().expect("within");
        assert!(
            (within - unperturbed as f64 / n as f64).abs() < 1e-12,
            "{within} vs {unperturbed}/{n}"
        );
    }
}

#[test]
fn mini_mesh_points_match_the_landmarks() {
    if !mini_stores_pipeline_output() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tmp");
    let a = json(&mini(), &[]);
    let b = json(&mini(), &["--points", "mesh"]);
    assert_eq!(a, b);
    let (x, y) = (tmp.path().join("lm.csv"), tmp.path().join("mesh.csv"));
    for (p, points) in [(&x, "landmarks"), (&y, "mesh")] {
        bin()
            .arg("rederive")
            .arg(mini())
            .args(["--points", points, "-q", "--out"])
            .arg(p)
            .assert()
            .success();
    }
    let (_, rx) = csv_rows(&x);
    let (_, ry) = csv_rows(&y);
    assert_eq!(rx.len(), ry.len());
    for (image, row) in &rx {
        for a in ["pitch", "yaw", "roll"] {
            let k = format!("derived_{a}");
            assert!(
                wrapped_diff(num(&row[&k]), num(&ry[image][&k])) < 1e-3,
                "{image} {a}"
            );
        }
    }
}

/// Rewrites every npz under `dir` with the stored yaw negated, keeping every other
/// array (and its dtype) as it was.
fn flip_yaw_in(dir: &Path) {
    use ndarray::{ArrayD, OwnedRepr};
    use ndarray_npy::NpzReader;
    enum Any {
        F64(ArrayD<f64>),
        F32(ArrayD<f32>),
        I32(ArrayD<i32>),
        I64(ArrayD<i64>),
    }
    for e in std::fs::read_dir(dir).expect("read_dir") {
        let p = e.expect("entry").path();
        if p.extension().is_none_or(|x| x != "npz") {
            continue;
        }
        let mut r = NpzReader::new(File::open(&p).expect("open")).expect("npz");
        let names = r.names().expect("names");
        let mut arrays = Vec::new();
        for name in names {
            let a = if let Ok(a) = r.by_name::<OwnedRepr<f64>, ndarray::IxDyn>(&name) {
                Any::F64(a)
            } else if let Ok(a) = r.by_name::<OwnedRepr<f32>, ndarray::IxDyn>(&name) {
                Any::F32(a)
            } else if let Ok(a) = r.by_name::<OwnedRepr<i32>, ndarray::IxDyn>(&name) {
                Any::I32(a)
            } else {
                Any::I64(
                    r.by_name::<OwnedRepr<i64>, ndarray::IxDyn>(&name)
                        .unwrap_or_else(|e| panic!("{}: {name}: {e}", p.display())),
                )
            };
            arrays.push((name.trim_end_matches(".npy").to_string(), a));
        }
        let mut w = NpzWriter::new(File::create(&p).expect("create"));
        for (name, a) in arrays {
            match a {
                Any::F64(a) if name == "yaw" => w.add_array(name, &a.mapv(|v| -v)),
                Any::F64(a) => w.add_array(name, &a),
                Any::F32(a) => w.add_array(name, &a),
                Any::I32(a) => w.add_array(name, &a),
                Any::I64(a) => w.add_array(name, &a),
            }
            .expect("add");
        }
        w.finish().expect("finish");
    }
}

#[test]
fn mini_auto_finds_flipped_yaw() {
    if !mini_stores_pipeline_output() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tmp");
    let copy = tmp.path().join("Bengal-HP_RU");
    copy_tree(&mini(), &copy);
    flip_yaw_in(&copy.join("train/npz_train"));
    flip_yaw_in(&copy.join("test/npz_test"));
    let original = json(&mini(), &[]);
    let paper = json(&copy, &[]);
    assert!(
        paper["within_tolerance"].as_f64().expect("w")
            < original["within_tolerance"].as_f64().expect("w")
    );
    let auto = json(&copy, &["--convention", "auto"]);
    assert_eq!(auto["convention"], "pitch+ yaw- roll+ fix=mirror");
    assert_eq!(auto["within_tolerance"], original["within_tolerance"]);
    for axis in ["pitch", "yaw", "roll"] {
        for f in ["mae", "max"] {
            let (x, y) = (
                auto["axes"][axis][f].as_f64().expect("num"),
                original["axes"][axis][f].as_f64().expect("num"),
            );
            assert!((x - y).abs() < 1e-9, "{axis} {f}: {x} vs {y}");
        }
    }
}

#[test]
fn library_rows_and_progress() {
    use bengal_hp::commands::rederive::{rederive_release, RederiveOptions};
    use std::sync::atomic::{AtomicU64, Ordering};
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, cases) = reference_samples(false);
    let (dir, zip) = write_release(tmp.path(), &samples);
    for release in [dir, zip] {
        let release = bengal_hp::release::Release::open(&release).expect("open");
        let done = AtomicU64::new(0);
        let tick = |n: u64| {
            done.fetch_add(n, Ordering::Relaxed);
        };
        let rows = rederive_release(&release, &RederiveOptions::default(), &tick).expect("run");
        assert_eq!(rows.len(), 44);
        assert_eq!(done.load(Ordering::Relaxed), 44);
        // Train first, then test, each in file-name order.
        assert_eq!(rows[0].image, "case_00_0.png");
        assert_eq!(rows[33].image, "zz_short_landmarks_0.png");
        assert_eq!(rows[34].image, "case_30_0.png");
        assert!(rows.iter().all(|r| r.robust.is_none()));
        let d = rows[34].result.as_ref().expect("solved");
        assert!((d.angles.yaw - cases[30].fixed[1]).abs() < 1e-3);
        assert!(rows[31].result.is_err());
    }
}

#[test]
fn no_progress_bar_when_stderr_is_not_a_terminal() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (samples, _) = reference_samples(false);
    let (dir, _) = write_release(tmp.path(), &samples);
    let out = bin().arg("rederive").arg(&dir).output().expect("run");
    // zz_no_annotation and zz_short_landmarks: annotations not read, exit 1.
    assert_eq!(out.status.code(), Some(1));
    // No bar drawing (carriage returns, escapes); only the list of samples that failed.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains('\r') && !err.contains('\u{1b}'), "{err:?}");
    for line in err.lines() {
        assert!(
            line.ends_with("could not be derived:") || line.starts_with("  "),
            "{line:?}"
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Re-derived samples") && text.contains("case_25_0.png"));
}
