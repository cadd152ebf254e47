//! `bengal-hp eval` on prediction files as models actually write them: other column
//! names, delimiters, numpy's savetxt, radians, a peer's sign convention, several
//! runs with one file name. Predictions are the release's labels (as numpy read them,
//! fixtures/stats) plus known offsets, so every MAE follows by hand.

use std::path::{Path, PathBuf};

use crate::support::{close, mini_dir, mini_zip, reference, run, s};
use serde_json::Value;

struct Label {
    image: String,
    pitch: f64,
    yaw: f64,
    roll: f64,
}

fn test_labels() -> Vec<Label> {
    reference()["labels"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l["split"] == "test")
        .map(|l| Label {
            image: l["image"].as_str().unwrap().into(),
            pitch: l["pitch"].as_f64().unwrap(),
            yaw: l["yaw"].as_f64().unwrap(),
            roll: l["roll"].as_f64().unwrap(),
        })
        .collect()
}

/// Writes `header` then one line per label of `cells(label)`, joined by `sep`
/// (image names are quoted when they hold the separator).
fn write(path: &Path, header: &str, sep: &str, cells: impl Fn(&Label) -> [f64; 3]) -> PathBuf {
    let mut out = format!("{header}\n");
    for l in test_labels() {
        let name = if l.image.contains(sep) || l.image.contains(',') {
            format!("\"{}\"", l.image)
        } else {
            l.image.clone()
        };
        let v = cells(&l);
        out.push_str(&format!("{name}{sep}{}{sep}{}{sep}{}\n", v[0], v[1], v[2]));
    }
    std::fs::write(path, out).unwrap();
    path.to_path_buf()
}

fn eval_json(args: &[&str]) -> Value {
    let mut a = vec!["eval"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--format", "json", "--bootstrap", "0"]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).expect("one JSON document")
}

fn mae(v: &Value, model: usize, axis: &str) -> f64 {
    v["models"][model]["mae"][axis].as_f64().unwrap()
}

#[test]
fn other_column_names_and_delimiters_score_the_same() {
    let tmp = tempfile::tempdir().unwrap();
    let zip = mini_zip(tmp.path());
    // yaw +2, pitch −1, roll +0.5 in every form.
    let off = |l: &Label| [l.yaw + 2.0, l.pitch - 1.0, l.roll + 0.5];
    let forms = [
        write(
            &tmp.path().join("a.csv"),
            "filename,yaw_pred,pitch_pred,roll_pred",
            ",",
            off,
        ),
        write(
            &tmp.path().join("b.csv"),
            "img;Pred Yaw;pred-pitch;ROLL_DEG",
            ";",
            off,
        ),
        write(
            &tmp.path().join("c.tsv"),
            "image_path\tyaw_hat\tpitch_hat\troll_hat",
            "\t",
            off,
        ),
    ];
    for release in [mini_dir(), zip.clone()] {
        for p in &forms {
            let v = eval_json(&[s(&release), s(p)]);
            assert_eq!(v["models"][0]["n"], 16, "{p:?}");
            assert!(close(mae(&v, 0, "yaw"), 2.0, 1e-9), "{p:?}: {v:#}");
            assert!(close(mae(&v, 0, "pitch"), 1.0, 1e-9));
            assert!(close(mae(&v, 0, "roll"), 0.5, 1e-9));
        }
    }
}

#[test]
fn numpy_savetxt_with_its_hash_header_reads() {
    // np.savetxt(f, rows, fmt="%s", header="file yaw pitch roll"): `# ` header, spaces.
    let tmp = tempfile::tempdir().unwrap();
    let mut text = String::from("# file yaw pitch roll\n");
    let mut n = 0;
    for l in test_labels() {
        if l.image.contains(' ') || l.image.contains(',') {
            continue; // savetxt does not quote
        }
        n += 1;
        text.push_str(&format!(
            "{}  {:.17e} {:.17e}   {:.17e}\n",
            l.image,
            l.yaw + 3.0,
            l.pitch,
            l.roll
        ));
    }
    let p = tmp.path().join("savetxt.txt");
    std::fs::write(&p, text).unwrap();
    let v = eval_json(&[s(&mini_dir()), s(&p), "--allow-missing"]);
    assert_eq!(v["models"][0]["n"], n);
    assert!(close(mae(&v, 0, "yaw"), 3.0, 1e-9), "{v:#}");
    assert!(close(mae(&v, 0, "pitch"), 0.0, 1e-9));
}

#[test]
fn a_radians_file_is_refused_until_the_unit_is_given() {
    let tmp = tempfile::tempdir().unwrap();
    let rad = write(
        &tmp.path().join("rad.csv"),
        "image,yaw,pitch,roll",
        ",",
        |l| {
            [
                l.yaw.to_radians(),
                l.pitch.to_radians(),
                l.roll.to_radians(),
            ]
        },
    );
    let (code, out, err) = run(&["eval", s(&mini_dir()), s(&rad)]);
    assert_eq!(code, 2, "{out}");
    assert!(out.is_empty());
    assert!(
        err.contains("rad.csv") && err.contains("radians? pass --radians, or --degrees to confirm"),
        "{err}"
    );
    let v = eval_json(&[s(&mini_dir()), s(&rad), "--radians"]);
    assert!(mae(&v, 0, "yaw") < 1e-9, "{v:#}");
    // --degrees: the user insists; scored as degrees (about the labels' own MAE).
    let v = eval_json(&[s(&mini_dir()), s(&rad), "--degrees"]);
    assert!(mae(&v, 0, "yaw") > 1.0);
}

#[test]
fn negate_applies_a_peers_sign_convention_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let flipped = write(
        &tmp.path().join("hopenet.csv"),
        "image,yaw,pitch,roll",
        ",",
        |l| [l.yaw + 1.0, -l.pitch, -l.roll],
    );
    let v = eval_json(&[s(&mini_dir()), s(&flipped), "--negate", "pitch,roll"]);
    assert!(close(mae(&v, 0, "yaw"), 1.0, 1e-9));
    assert!(
        mae(&v, 0, "pitch") < 1e-9 && mae(&v, 0, "roll") < 1e-9,
        "{v:#}"
    );
    let (code, out, _) = run(&[
        "eval",
        s(&mini_dir()),
        s(&flipped),
        "--negate",
        "pitch,roll",
        "--bootstrap",
        "0",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("Predicted pitch, roll negated when read"),
        "{out}"
    );
    let (code, _, err) = run(&["eval", s(&mini_dir()), s(&flipped), "--negate", "tilt"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown axis \"tilt\""), "{err}");
}

#[test]
fn runs_with_one_file_name_get_distinguishing_names() {
    let tmp = tempfile::tempdir().unwrap();
    let mut paths = Vec::new();
    for (run_name, d) in [("a", 1.0), ("b", 4.0)] {
        let dir = tmp.path().join("runs").join(run_name);
        std::fs::create_dir_all(&dir).unwrap();
        paths.push(write(
            &dir.join("preds.csv"),
            "image,yaw,pitch,roll",
            ",",
            move |l| [l.yaw + d, l.pitch, l.roll],
        ));
    }
    let v = eval_json(&[s(&mini_dir()), s(&paths[0]), s(&paths[1])]);
    let names: Vec<&str> = v["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["a/preds", "b/preds"]);
    let named = format!("best={}", s(&paths[1]));
    let v = eval_json(&[s(&mini_dir()), &named]);
    assert_eq!(v["models"][0]["name"], "best");
    assert!(close(mae(&v, 0, "yaw"), 4.0, 1e-9));
}

#[test]
fn every_bad_line_is_named_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("bad.csv");
    let mut text = String::from("image,yaw,pitch,roll\n");
    for (i, l) in test_labels().iter().enumerate() {
        let yaw = if i % 2 == 0 {
            "nan".to_string()
        } else {
            format!("{}", l.yaw)
        };
        text.push_str(&format!("\"{}\",{yaw},{},{}\n", l.image, l.pitch, l.roll));
    }
    std::fs::write(&p, text).unwrap();
    let (code, _, err) = run(&["eval", s(&mini_dir()), s(&p)]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.csv: 8 problems:"), "{err}");
    assert_eq!(err.matches("is not finite").count(), 8, "{err}");
    assert!(err.contains("bad.csv:2: yaw value \"nan\""), "{err}");
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/eval/rotations")
        .join(name)
}

#[test]
fn matrices_quaternions_and_rotation_vectors_convert_as_scipy_does() {
    // fixtures/eval/rotations/make_rotations.py wrote the same 40 rotations in three
    // forms and their angles by SciPy's Rotation.as_euler("ZYX"), the release's convention.
    let opts = bengal_hp::commands::eval::EvalOptions::default();
    let expected =
        bengal_hp::commands::eval::read_predictions(&fixture("expected.csv"), &opts).unwrap();
    assert_eq!(expected.rows.len(), 40);
    for form in ["matrix.csv", "quaternion.csv", "rotvec.csv"] {
        let got = bengal_hp::commands::eval::read_predictions(&fixture(form), &opts).unwrap();
        assert_eq!(got.rows.len(), 40, "{form}");
        for (g, e) in got.rows.iter().zip(&expected.rows) {
            assert_eq!(g.image, e.image);
            for (a, b) in g.pose.to_array().iter().zip(e.pose.to_array()) {
                assert!(
                    (a - b).abs() < 1e-9,
                    "{form} {}: {:?} vs {:?}",
                    g.image,
                    g.pose,
                    e.pose
                );
            }
        }
    }
}

#[test]
fn a_rotation_form_scores_like_the_angles_it_holds() {
    // The mini release's test labels written as rotation matrices: MAE 0.
    let tmp = tempfile::tempdir().unwrap();
    let mut text = String::from("image,r11,r12,r13,r21,r22,r23,r31,r32,r33\n");
    for l in test_labels() {
        let m = bengal_hp::EulerAngles::new(l.pitch, l.yaw + 2.0, l.roll).to_matrix();
        let cells: Vec<String> = (0..9).map(|k| format!("{:e}", m[(k / 3, k % 3)])).collect();
        text.push_str(&format!("\"{}\",{}\n", l.image, cells.join(",")));
    }
    let p = tmp.path().join("matrices.csv");
    std::fs::write(&p, text).unwrap();
    let zip = mini_zip(tmp.path());
    let v = eval_json(&[s(&zip), s(&p)]);
    assert!(close(mae(&v, 0, "yaw"), 2.0, 1e-9), "{v:#}");
    assert!(mae(&v, 0, "pitch") < 1e-9 && mae(&v, 0, "roll") < 1e-9);
    // A file holding both forms must be told which to read.
    let both = tmp.path().join("both.csv");
    std::fs::write(&both, "image,yaw,pitch,roll,rx,ry,rz\na.jpg,1,2,3,0,0,0\n").unwrap();
    let (code, _, err) = run(&["eval", s(&mini_dir()), s(&both)]);
    assert_eq!(code, 2);
    assert!(err.contains("--input euler or --input rotvec"), "{err}");
    // Not a rotation: named by line.
    let bad = tmp.path().join("bad.csv");
    std::fs::write(&bad, "image,qw,qx,qy,qz\na.jpg,2,0,0,0\n").unwrap();
    let (code, _, err) = run(&["eval", s(&mini_dir()), s(&bad)]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.csv:2: the quaternion for image \"a.jpg\" is not a unit quaternion"),
        "{err}"
    );
}
