//! The metrics `eval` gained for issue 14 (second half): MAEV per vector, accuracy
//! within thresholds, per-axis median and standard deviation, ranked JSON with its
//! settings, `--labels FILE.csv` in place of a release, and `--plot DIR`.
//! Reference values come from numpy (fixtures/eval/make_reference.py) and are
//! compared to 1e-9; the CLI cases use the mini release plus known offsets.

use std::path::{Path, PathBuf};

use crate::support::{close, mini_dir, reference, run, s};
use bengal_hp::commands::eval::{self, EvalOptions, Label, Predictions, SplitSel, Vectors};
use bengal_hp::render::{render, Format};
use bengal_hp::{EulerAngles, Split};
use serde_json::Value;

// ------------------------------------------------------------------ numpy reference

use crate::support::{
    eval_fixture as fixture, eval_indices as indices, eval_labels as ref_labels,
    eval_model as model,
};

/// Numbers within 1e-9 (relative above 1), everything else equal.
fn assert_close_1e9(got: &Value, want: &Value, at: &str) {
    crate::support::assert_json_close(got, want, at, 1e-9);
}

#[test]
fn new_metrics_match_numpy_to_1e9() {
    let labels = ref_labels();
    let exp: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("expected.json")).unwrap()).unwrap();
    let scenarios = exp["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), 6);
    let mut checked = 0;
    for sc in scenarios {
        let name = sc["name"].as_str().unwrap();
        let o = &sc["options"];
        let split: SplitSel = o["split"].as_str().unwrap().parse().unwrap();
        let opts = EvalOptions {
            wrap: o["wrap"].as_str().unwrap().parse().unwrap(),
            vectors: o["vectors"].as_str().unwrap().parse().unwrap(),
            max_abs_angle: o["max_abs_angle"].as_f64(),
            cluster: o["cluster"].as_str().unwrap().parse().unwrap(),
            allow_missing: o["allow_missing"].as_bool().unwrap(),
            ..Default::default()
        };
        let models: Vec<(String, Predictions)> = sc["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| model(f.as_str().unwrap(), &opts))
            .collect();
        let idx = indices(sc["indices"].as_str().unwrap());
        let r = eval::evaluate_with_resamples(&labels, split, &models, &opts, &idx).unwrap();
        let got = serde_json::to_value(&r).unwrap();
        let want = &sc["expected"];
        // Same order (best first) and ranks as numpy's sort by mean MAE.
        let names = |v: &Value| -> Vec<(String, u64)> {
            v["models"]
                .as_array()
                .unwrap()
                .iter()
                .map(|m| {
                    (
                        m["name"].as_str().unwrap().to_string(),
                        m["rank"].as_u64().unwrap(),
                    )
                })
                .collect()
        };
        assert_eq!(names(&got), names(want), "{name}: order");
        for (i, wm) in want["models"].as_array().unwrap().iter().enumerate() {
            let gm = &got["models"][i];
            for key in ["abs_error", "accuracy", "maev"] {
                assert_close_1e9(&gm[key], &wm[key], &format!("{name}.models[{i}].{key}"));
                checked += 1;
            }
        }
        assert_close_1e9(
            &got["settings"],
            &want["settings"],
            &format!("{name}.settings"),
        );
    }
    assert_eq!(checked, 3 * (3 + 3 + 3 + 3 + 2 + 1));
    // The reference is not trivial: shares strictly between 0 and 1 and distinct per-vector values.
    let m = &exp["scenarios"][0]["expected"]["models"][0];
    let acc5 = m["accuracy"][0]["max_axis"].as_f64().unwrap();
    assert!(acc5 > 0.0 && acc5 < 1.0, "{acc5}");
    assert!(m["maev"]["v1"] != m["maev"]["v2"]);
}

fn one_label(image: &str, pitch: f64, yaw: f64, roll: f64) -> Label {
    Label {
        image: image.into(),
        split: Split::Test,
        pose: EulerAngles::new(pitch, yaw, roll),
        uploader: None,
    }
}

#[test]
fn by_hand_small_case() {
    // Four images, zero labels; errors (pitch, yaw, roll): (1,0,0) (0,6,0) (0,0,12) (0,30,0)
    // Largest axis error 1, 6, 12, 30: within 5 → 1/4, 10 → 2/4, 15 → 3/4, 20 → 3/4.
    let labels: Vec<Label> = (0..4)
        .map(|i| one_label(&format!("x{i}.jpg"), 0.0, 0.0, 0.0))
        .collect();
    let csv = "image,yaw,pitch,roll\nx0,0,1,0\nx1,6,0,0\nx2,0,0,12\nx3,30,0,0\n";
    let opts = EvalOptions {
        bootstrap: 0,
        ..Default::default()
    };
    let p = eval::parse_predictions(csv.as_bytes(), "p.csv", &opts).unwrap();
    let r = eval::evaluate(&labels, SplitSel::Test, &[("p".into(), p)], &opts).unwrap();
    let m = &r.models[0];
    let shares: Vec<f64> = m.accuracy.iter().map(|w| w.max_axis).collect();
    assert_eq!(shares, [0.25, 0.5, 0.75, 0.75]);
    // A single-axis error from zero is also the geodesic error.
    let geo: Vec<f64> = m.accuracy.iter().map(|w| w.geodesic).collect();
    assert_eq!(geo, [0.25, 0.5, 0.75, 0.75]);
    // Yaw |errors| 0, 6, 0, 30: median 3, mean 9, std sqrt(((9)²+(3)²+(9)²+(21)²)/4) = sqrt(153).
    assert!(close(m.abs_error.median.yaw, 3.0, 1e-12));
    assert!(close(m.abs_error.std.yaw, 153f64.sqrt(), 1e-12));
    assert!(close(m.abs_error.median.roll, 0.0, 1e-12));
    assert!(close(m.abs_error.std.roll, (27.0f64).sqrt(), 1e-12)); // 0,0,12,0: mean 3
                                                                   // MAEV per column: pitch turns columns 2 and 3, yaw 1 and 3, roll 1 and 2.
                                                                   // column 1: (0 + 6 + 12 + 30)/4 = 12; column 2: (1 + 0 + 12 + 0)/4; column 3: (1 + 6 + 0 + 30)/4.
    assert_eq!(m.maev.vectors, Vectors::Columns);
    assert!(close(m.maev.v1, 12.0, 1e-9), "{:?}", m.maev);
    assert!(close(m.maev.v2, 13.0 / 4.0, 1e-9), "{:?}", m.maev);
    assert!(close(m.maev.v3, 37.0 / 4.0, 1e-9), "{:?}", m.maev);
    assert!(close(m.maev.mean, (12.0 + 3.25 + 9.25) / 3.0, 1e-9));
    // Rows: pitch turns rows 2 and 3, yaw rows 1 and 3, roll rows 1 and 2 (same pattern).
    let rows = EvalOptions {
        vectors: Vectors::Rows,
        bootstrap: 0,
        ..Default::default()
    };
    let p = eval::parse_predictions(csv.as_bytes(), "p.csv", &rows).unwrap();
    let r2 = eval::evaluate(&labels, SplitSel::Test, &[("p".into(), p)], &rows).unwrap();
    assert_eq!(r2.models[0].maev.vectors, Vectors::Rows);
    let v = serde_json::to_value(&r2).unwrap();
    assert_eq!(v["models"][0]["maev"]["vectors"], "rows");
    assert_eq!(v["settings"]["vectors"], "rows");
    // Tables show the new columns (the CSV of old held every table; now the
    // tables for people are in Markdown, and CSV has the accuracy as rows).
    let t = render(&r, Format::Markdown);
    assert!(
        t.contains("max axis ≤ 5°") && t.contains("geodesic ≤ 20°"),
        "{t}"
    );
    assert!(
        t.lines().any(|l| {
            let c: Vec<&str> = l.split('|').map(str::trim).collect();
            c.get(1..6) == Some(&["p", "25.0%", "50.0%", "75.0%", "75.0%"][..])
        }),
        "{t}"
    );
    assert!(t.contains("median yaw") && t.contains("column 3"), "{t}");
    let opts = bengal_hp::render::RenderOptions {
        format: Format::Csv,
        table: Some("accuracy".into()),
        ..Default::default()
    };
    let acc = bengal_hp::render::render_with(&r, &opts).unwrap();
    assert!(
        acc.starts_with("model,threshold,max_axis,geodesic\n"),
        "{acc}"
    );
    assert!(acc.contains("p,5,0.25,"), "{acc}");
}

#[test]
fn bad_thresholds_are_refused() {
    let labels = vec![one_label("a.jpg", 0.0, 0.0, 0.0)];
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let opts = EvalOptions {
            thresholds: vec![5.0, bad],
            bootstrap: 0,
            degrees: true,
            ..Default::default()
        };
        let p =
            eval::parse_predictions(b"image,yaw,pitch,roll\na,1,0,0\n", "p.csv", &opts).unwrap();
        let e = eval::evaluate(&labels, SplitSel::Test, &[("p".into(), p)], &opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("thresholds"), "{e}");
    }
}

// ------------------------------------------------------------------ CLI

struct MiniLabel {
    image: String,
    pitch: f64,
    yaw: f64,
    roll: f64,
}

fn mini_test_labels() -> Vec<MiniLabel> {
    let mut v: Vec<MiniLabel> = reference()["labels"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l["split"] == "test")
        .map(|l| MiniLabel {
            image: l["image"].as_str().unwrap().into(),
            pitch: l["pitch"].as_f64().unwrap(),
            yaw: l["yaw"].as_f64().unwrap(),
            roll: l["roll"].as_f64().unwrap(),
        })
        .collect();
    v.sort_by(|a, b| a.image.cmp(&b.image));
    v
}

fn write_csv(path: &Path, header: [&str; 4], rows: impl Iterator<Item = [String; 4]>) -> PathBuf {
    let mut w = csv::Writer::from_path(path).unwrap();
    w.write_record(header).unwrap();
    for r in rows {
        w.write_record(r).unwrap();
    }
    w.flush().unwrap();
    path.to_path_buf()
}

/// Predictions (image, yaw, pitch, roll) of `f(label)`.
fn preds(path: &Path, labels: &[MiniLabel], f: impl Fn(&MiniLabel) -> [f64; 3]) -> PathBuf {
    write_csv(
        path,
        ["image", "yaw", "pitch", "roll"],
        labels.iter().map(|l| {
            let [y, p, r] = f(l);
            [l.image.clone(), y.to_string(), p.to_string(), r.to_string()]
        }),
    )
}

fn json(args: &[&str]) -> Value {
    let mut a = vec!["eval"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--format", "json"]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).expect("one JSON document")
}

#[test]
fn labels_file_scores_like_the_release() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let test = mini_test_labels();
    assert_eq!(test.len(), 16);
    // The labels under other column names and order, images as paths without extension.
    let lab = write_csv(
        &tmp.path().join("gt.csv"),
        ["file_name", "Pitch", "Roll", "Yaw"],
        test.iter().map(|l| {
            let stem = l.image.trim_end_matches(".jpg");
            [
                format!("imgs/{stem}"),
                l.pitch.to_string(),
                l.roll.to_string(),
                l.yaw.to_string(),
            ]
        }),
    );
    let a = preds(&tmp.path().join("a.csv"), &test, |l| {
        [l.yaw + 2.0, l.pitch, l.roll - 1.0]
    });
    let b = preds(&tmp.path().join("b.csv"), &test, |l| {
        [l.yaw, l.pitch + 7.0, l.roll]
    });
    let common_args = [
        "--bootstrap",
        "200",
        "--seed",
        "3",
        "--thresholds",
        "1.5,5,30",
    ];
    let from_release = json(&[&[s(&mini), s(&b), s(&a)][..], &common_args].concat());
    let from_file = json(&[&["--labels", s(&lab), s(&b), s(&a)][..], &common_args].concat());
    assert_eq!(from_file["n_labels"], 16);
    // Equal up to the last digits of the labels as printed (the release stores them in npz).
    assert_close_1e9(&from_file["models"], &from_release["models"], "models");
    assert_close_1e9(&from_file["pairs"], &from_release["pairs"], "pairs");
    assert_eq!(from_file["settings"]["labels"], s(&lab));
    assert_eq!(from_release["settings"]["labels"], "release");
    // Known values: a has yaw 2, roll 1 → largest axis error 2 on every image.
    let m = &from_file["models"][0];
    assert_eq!(m["name"], "a");
    assert_eq!(m["rank"], 1);
    let acc: Vec<f64> = m["accuracy"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["max_axis"].as_f64().unwrap())
        .collect();
    assert_eq!(acc, [0.0, 1.0, 1.0]);
    assert!(close(
        m["abs_error"]["median"]["yaw"].as_f64().unwrap(),
        2.0,
        1e-9
    ));
    assert!(m["abs_error"]["std"]["yaw"].as_f64().unwrap() < 1e-9);
    assert_eq!(from_file["models"][1]["name"], "b");
    assert_eq!(from_file["models"][1]["rank"], 2);
    // The table's notes say where the labels came from.
    let (code, out, err) = run(&["eval", "--labels", s(&lab), s(&a), "--bootstrap", "0"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("Labels read from") && out.contains("gt.csv"),
        "{out}"
    );
}

#[test]
fn labels_file_refusals() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let test = mini_test_labels();
    let lab = write_csv(
        &tmp.path().join("gt.csv"),
        ["image", "yaw", "pitch", "roll"],
        test.iter().map(|l| {
            [
                l.image.clone(),
                l.yaw.to_string(),
                l.pitch.to_string(),
                l.roll.to_string(),
            ]
        }),
    );
    let a = preds(&tmp.path().join("a.csv"), &test, |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    // No uploaders in a labels file.
    let (code, _, err) = run(&["eval", "--labels", s(&lab), s(&a), "--cluster", "uploader"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--cluster uploader") && err.contains("--cluster image"),
        "{err}"
    );
    // No splits either.
    let (code, _, err) = run(&["eval", "--labels", s(&lab), s(&a), "--split", "train"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--split train"), "{err}");
    // A release given as well: said, not read as a predictions file.
    let (code, _, err) = run(&["eval", "--labels", s(&lab), s(&mini), s(&a)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--labels replaces the release"), "{err}");
    // Without --labels, a release and a predictions file are both needed.
    let (code, _, err) = run(&["eval", s(&a)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--labels FILE.csv"), "{err}");
    // Labels in radians: refused, naming the labels file and the flags.
    let rad = write_csv(
        &tmp.path().join("gt_rad.csv"),
        ["image", "yaw", "pitch", "roll"],
        test.iter().map(|l| {
            [
                l.image.clone(),
                l.yaw.to_radians().to_string(),
                l.pitch.to_radians().to_string(),
                l.roll.to_radians().to_string(),
            ]
        }),
    );
    let (code, out, err) = run(&["eval", "--labels", s(&rad), s(&a)]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("gt_rad.csv") && err.contains("--labels-unit rad"),
        "{err}"
    );
    // A labelled image without a prediction is the usual error.
    let half = preds(&tmp.path().join("half.csv"), &test[..8], |l| {
        [l.yaw, l.pitch, l.roll]
    });
    let (code, _, err) = run(&["eval", "--labels", s(&lab), s(&half)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--allow-missing"), "{err}");
}

#[test]
fn settings_in_the_json_as_in_the_footer() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let test = mini_test_labels();
    let a = preds(&tmp.path().join("a.csv"), &test, |l| {
        [l.yaw + 2.0, -l.pitch, l.roll]
    });
    let v = json(&[
        s(&mini),
        s(&a),
        "--wrap",
        "6drepnet",
        "--vectors",
        "rows",
        "--max-abs-angle",
        "99",
        "--bootstrap",
        "50",
        "--seed",
        "9",
        "--negate",
        "pitch",
        "--cluster",
        "uploader",
        "--thresholds",
        "3,30",
    ]);
    let st = &v["settings"];
    assert_eq!(st["labels"], "release");
    assert_eq!(st["wrap"], "6drepnet");
    assert_eq!(st["vectors"], "rows");
    assert_eq!(st["max_abs_angle"], 99.0);
    assert_eq!(st["bootstrap"], 50);
    assert_eq!(st["seed"], 9);
    assert_eq!(st["negate"], serde_json::json!(["pitch"]));
    assert_eq!(st["cluster"], "uploader");
    assert_eq!(st["radians"], false);
    assert_eq!(st["thresholds"], serde_json::json!([3.0, 30.0]));
    assert_eq!(v["models"][0]["maev"]["vectors"], "rows");
    let thr: Vec<f64> = v["models"][0]["accuracy"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["threshold"].as_f64().unwrap())
        .collect();
    assert_eq!(thr, [3.0, 30.0]);
    // The negated pitch is undone: only the +2 yaw remains.
    assert!(close(
        v["models"][0]["mae"]["mean"].as_f64().unwrap(),
        2.0 / 3.0,
        1e-9
    ));
    // A bad threshold is exit 2, naming it.
    let (code, _, err) = run(&["eval", s(&mini), s(&a), "--thresholds", "5,-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("thresholds") && err.contains("-1"), "{err}");
}

#[cfg(feature = "plot")]
#[test]
fn plot_writes_figures_with_model_names() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let test = mini_test_labels();
    let a = preds(&tmp.path().join("a.csv"), &test, |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    let b = preds(&tmp.path().join("b.csv"), &test, |l| {
        [l.yaw + 9.0, l.pitch, l.roll]
    });
    let dir = tmp.path().join("figs");
    let args = [
        "eval",
        s(&mini),
        &format!("SmallErr={}", s(&a)),
        &format!("BigErr={}", s(&b)),
        "--bootstrap",
        "0",
        "--plot",
        s(&dir),
    ]
    .map(String::from);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, _, err) = run(&argv);
    assert_eq!(code, 0, "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "eval_ced_geodesic.png",
            "eval_ced_geodesic.svg",
            "eval_ced_mae.png",
            "eval_ced_mae.svg",
            "eval_error_vs_yaw.png",
            "eval_error_vs_yaw.svg"
        ]
    );
    for n in &names {
        let bytes = std::fs::read(dir.join(n)).unwrap();
        if n.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{n}");
            assert!(bytes.len() > 5_000, "{n}: {} bytes", bytes.len());
        } else {
            let svg = String::from_utf8(bytes).unwrap();
            assert!(svg.contains("SmallErr") && svg.contains("BigErr"), "{n}");
        }
    }
    // Existing figures are not replaced without --force (exit 2, naming one), and are with it.
    let (code, _, err) = run(&argv);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("eval_ced_") && err.contains("--force"),
        "{err}"
    );
    let mut forced = argv.clone();
    forced.push("--force");
    let (code, _, err) = run(&forced);
    assert_eq!(code, 0, "{err}");
}
