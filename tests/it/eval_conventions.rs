//! `eval --frame` presets and `--convention` files against the numbers each repository's
//! own evaluation computes (fixtures/eval/conventions/make_conventions.py writes the
//! formulas down from the repositories' descriptions, with NumPy and SciPy): perfect and
//! noisy models, the release's label range with near-profile heads, full-range labels for
//! 6DRepNet's full-range branch. Without a convention every file is refused naming its
//! preset, never scored wrong with exit 0; with a wrong one named it exits 1.

use std::path::PathBuf;

use serde_json::Value;

use crate::support::run;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/eval/conventions")
}

fn path(name: &str) -> String {
    dir().join(name).display().to_string()
}

fn expected() -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir().join("expected.json")).unwrap()).unwrap()
}

/// (case, labels file, preset, the flags a careful user passes whatever the convention)
const CASES: [(&str, &str, &str, &[&str]); 8] = [
    ("3ddfa", "labels.csv", "3ddfa", &[]),
    ("3ddfa_v2", "labels.csv", "3ddfa-v2", &[]),
    ("3ddfa_euler", "labels.csv", "3ddfa", &["--radians"]),
    ("opal23", "labels.csv", "opal23", &[]),
    ("vggheads", "labels.csv", "vggheads", &[]),
    ("dad3dheads", "labels.csv", "dad3dheads", &[]),
    ("6drepnet_full", "labels_full.csv", "6drepnet-full", &[]),
    (
        "openface",
        "labels.csv",
        "openface",
        &[
            "--pred-column",
            "yaw=pose_Ry",
            "--pred-column",
            "pitch=pose_Rx",
            "--pred-column",
            "roll=pose_Rz",
            "--radians",
        ],
    ),
];

fn eval(labels: &str, pred: &str, flags: &[&str]) -> (i32, String, String) {
    let (l, p) = (path(labels), path(pred));
    let mut a = vec![
        "eval",
        "--labels",
        &l,
        &p,
        "--format",
        "json",
        "--bootstrap",
        "0",
    ];
    a.extend_from_slice(flags);
    run(&a)
}

fn close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() < 1e-6, "{what}: got {got}, want {want}");
}

#[test]
fn every_preset_reproduces_its_repository_s_number() {
    let exp = expected();
    for (case, labels, preset, careful) in CASES {
        for kind in ["perfect", "noisy"] {
            let file = format!("{case}_{kind}.csv");
            let want = &exp[format!("{case}_{kind}")];
            let mut flags = careful.to_vec();
            flags.extend_from_slice(&["--frame", preset, "--convention-checked"]);
            let (code, out, err) = eval(labels, &file, &flags);
            assert_eq!(code, 0, "{file}: {err}");
            let v: Value = serde_json::from_str(&out).unwrap();
            let m = &v["models"][0];
            for axis in ["yaw", "pitch", "roll", "mean"] {
                close(
                    m["mae"][axis].as_f64().unwrap(),
                    want[axis].as_f64().unwrap(),
                    &format!("{file} MAE {axis}"),
                );
            }
            close(
                m["geodesic"]["mean"].as_f64().unwrap(),
                want["geodesic"].as_f64().unwrap(),
                &format!("{file} geodesic"),
            );
            close(
                m["pose_error"].as_f64().unwrap(),
                want["pose_error"].as_f64().unwrap(),
                &format!("{file} pose error"),
            );
            // The settings say the convention in full, in the file's vocabulary.
            let input = &v["settings"]["inputs"][0];
            assert_eq!(input["frame"], preset, "{file}");
            assert!(input["convention"]["sequence"].is_string(), "{input}");
        }
    }
}

#[test]
fn without_a_convention_each_file_is_refused_naming_its_preset() {
    let exp = expected();
    for (case, labels, preset, careful) in CASES {
        for kind in ["perfect", "noisy"] {
            let file = format!("{case}_{kind}.csv");
            let (code, out, err) = eval(labels, &file, careful);
            if code == 0 {
                // Scored as read: then the figure must be the repository's own.
                let v: Value = serde_json::from_str(&out).unwrap();
                let got = v["models"][0]["mae"]["mean"].as_f64().unwrap();
                let want = exp[format!("{case}_{kind}")]["mean"].as_f64().unwrap();
                assert!(
                    (got - want).abs() < 1e-6,
                    "{file}: exit 0 with MAE {got}, not {want}"
                );
                continue;
            }
            assert_eq!(code, 2, "{file}: {err}");
            assert!(
                err.contains(&format!("--frame {preset}")) || err.contains("--convention"),
                "{file}: {err}"
            );
        }
    }
}

#[test]
fn a_wrong_named_convention_exits_1_naming_the_better_one() {
    // OPAL23's matrices read as the release's: scored as told, and warned.
    let (code, out, err) = eval("labels.csv", "opal23_noisy.csv", &["--frame", "release"]);
    assert_eq!(code, 1, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let check = &v["models"][0]["convention_check"];
    assert_eq!(check["accepted"], false);
    assert!(
        check["better"].as_str().unwrap().contains("opal23"),
        "{check}"
    );
    assert!(check["better_mae"].as_f64().unwrap() < check["mae"].as_f64().unwrap() / 2.0);
    assert!(
        err.contains("warning:") && err.contains("--convention-checked"),
        "{err}"
    );
    // Accepted: exit 0, and the finding stays in the report as a note.
    let (code, out, _) = eval(
        "labels.csv",
        "opal23_noisy.csv",
        &["--frame", "release", "--convention-checked"],
    );
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["models"][0]["convention_check"]["accepted"], true);
}

#[test]
fn a_convention_file_says_what_a_preset_says() {
    let tmp = tempfile::tempdir().unwrap();
    // VGGHeads' preset, written as a user would from its description.
    let toml = tmp.path().join("vgg.toml");
    std::fs::write(
        &toml,
        "sequence = \"xyz\"\nangles = [\"pitch\", \"yaw\", \"roll\"]\ntranspose = true\n\
         offsets = { pitch = 180 }\n",
    )
    .unwrap();
    let t = toml.display().to_string();
    let (code, out, err) = eval("labels.csv", "vggheads_noisy.csv", &["--convention", &t]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let want = expected()["vggheads_noisy"]["mean"].as_f64().unwrap();
    close(
        v["models"][0]["mae"]["mean"].as_f64().unwrap(),
        want,
        "vgg.toml",
    );
    assert_eq!(v["settings"]["inputs"][0]["frame"], "vgg");
    assert_eq!(
        v["settings"]["inputs"][0]["convention"]["offsets"]["pitch"],
        180.0
    );
    // The same in JSON.
    let json = tmp.path().join("vgg.json");
    std::fs::write(
        &json,
        r#"{"name": "VGG", "sequence": "xyz", "angles": ["pitch", "yaw", "roll"],
            "transpose": true, "offsets": {"pitch": 180}}"#,
    )
    .unwrap();
    let j = json.display().to_string();
    let (code, out, _) = eval("labels.csv", "vggheads_noisy.csv", &["--convention", &j]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    close(
        v["models"][0]["mae"]["mean"].as_f64().unwrap(),
        want,
        "vgg.json",
    );
    // A mistake is named with the file.
    let bad = tmp.path().join("bad.toml");
    std::fs::write(
        &bad,
        "sequence = \"xyx\"\nangles = [\"pitch\", \"yaw\", \"pitch\"]\n",
    )
    .unwrap();
    let b = bad.display().to_string();
    let (code, _, err) = eval("labels.csv", "vggheads_noisy.csv", &["--convention", &b]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.toml") && err.contains("pitch twice"),
        "{err}"
    );
}

#[test]
fn a_bad_model_whose_readings_are_alike_is_never_refused() {
    // Predictions unrelated to the labels: every reading fits about as badly.
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("random.csv");
    let mut text = String::from("image,yaw,pitch,roll\n");
    let mut s = 7u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 160.0 - 80.0
    };
    for k in 0..120 {
        text.push_str(&format!(
            "img_{k:03}.jpg,{},{},{}\n",
            next(),
            next() / 2.0,
            next() / 2.0
        ));
    }
    std::fs::write(&p, text).unwrap();
    let (l, pp) = (path("labels.csv"), p.display().to_string());
    let (code, out, err) = run(&[
        "eval",
        "--labels",
        &l,
        &pp,
        "--format",
        "json",
        "--bootstrap",
        "0",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!(v["models"][0]["mae"]["mean"].as_f64().unwrap() > 20.0);
}

/// A preset's own unit is checked like any other part: a file of degrees read with
/// `--frame openface` (radians) is scored as told but warned (exit 1), naming degrees.
#[test]
fn a_preset_s_unit_is_checked_too() {
    let m = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/eval/mini_model.csv");
    let mini = crate::support::mini();
    let (code, out, err) = run(&[
        "eval",
        mini.to_str().unwrap(),
        m.to_str().unwrap(),
        "--frame",
        "openface",
        "--bootstrap",
        "0",
        "--format",
        "json",
    ]);
    assert_eq!(code, 1, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let check = &v["models"][0]["convention_check"];
    assert!(
        check["better"].as_str().unwrap().contains("degrees"),
        "{check}"
    );
    assert!(check["better_mae"].as_f64().unwrap() < 5.0, "{check}");
}
