//! `bengal-hp eval` on the mini release, as a folder and as a zip. Predictions
//! are written here from the labels numpy read out of the release's npz files
//! (fixtures/stats/mini_expected.json) plus known offsets, so every expected
//! metric follows by hand: +2° yaw on every image gives yaw MAE 2, pitch and roll
//! 0, geodesic 2; MAEV has a closed form (below); +182° yaw wraps across ±180°.
//! Bad inputs exit 2 naming the file and line.

use std::path::{Path, PathBuf};

use crate::support::{close, mini_dir, mini_zip, reference, run, s};
use serde_json::Value;

#[derive(Clone)]
struct Label {
    split: String,
    image: String,
    pitch: f64,
    yaw: f64,
    roll: f64,
}

fn labels(split: &str) -> Vec<Label> {
    reference()["labels"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| split == "all" || l["split"] == split)
        .map(|l| Label {
            split: l["split"].as_str().unwrap().into(),
            image: l["image"].as_str().unwrap().into(),
            pitch: l["pitch"].as_f64().unwrap(),
            yaw: l["yaw"].as_f64().unwrap(),
            roll: l["roll"].as_f64().unwrap(),
        })
        .collect()
}

/// Writes a predictions CSV (image, yaw, pitch, roll) of `f(label)`.
fn write_preds(
    path: &Path,
    labels: &[Label],
    f: impl Fn(&Label) -> [f64; 3], // yaw, pitch, roll
) -> PathBuf {
    let mut w = csv::Writer::from_path(path).unwrap();
    w.write_record(["image", "yaw", "pitch", "roll"]).unwrap();
    for l in labels {
        let [y, p, r] = f(l);
        w.write_record([l.image.clone(), y.to_string(), p.to_string(), r.to_string()])
            .unwrap();
    }
    w.flush().unwrap();
    path.to_path_buf()
}

fn eval_json(args: &[&str]) -> Value {
    let mut a = vec!["eval"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--format", "json"]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).expect("one JSON document")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The angle (degrees) between `v` and `v` turned by `theta` about an axis, when
/// `c2` is the squared cosine between `v` and that axis:
/// cos α = c2 + (1 − c2)·cos θ.
fn turned(c2: f64, theta_deg: f64) -> f64 {
    (c2 + (1.0 - c2) * theta_deg.to_radians().cos())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// MAEV over columns for a pure yaw error `t`: with R = Rz(r)·Ry(y)·Rx(p), the
/// columns of both matrices differ by a turn of `t` about y applied to
/// Rx(p)·e_k, whose y components are 0, cos p, sin p.
fn maev_columns_yaw(labels: &[Label], t: f64) -> f64 {
    labels
        .iter()
        .map(|l| {
            let p = l.pitch.to_radians();
            (turned(0.0, t) + turned(p.cos().powi(2), t) + turned(p.sin().powi(2), t)) / 3.0
        })
        .sum::<f64>()
        / labels.len() as f64
}

/// The row variant: rows are columns of Rᵀ = Rx(−p)·Ry(−y)·Rz(−r); they differ
/// by a turn of `t` about y applied to Ry(−y)·Rz(−r)·e_k, whose y components are
/// −sin r, cos r, 0.
fn maev_rows_yaw(labels: &[Label], t: f64) -> f64 {
    labels
        .iter()
        .map(|l| {
            let r = l.roll.to_radians();
            (turned(r.sin().powi(2), t) + turned(r.cos().powi(2), t) + turned(0.0, t)) / 3.0
        })
        .sum::<f64>()
        / labels.len() as f64
}

fn yaw_bin_counts(labels: &[Label]) -> [u64; 4] {
    let mut c = [0; 4];
    for l in labels {
        let a = l.yaw.abs();
        c[if a < 30.0 {
            0
        } else if a < 60.0 {
            1
        } else if a < 90.0 {
            2
        } else {
            3
        }] += 1;
    }
    c
}

#[test]
fn plus_two_degrees_yaw_on_folder_and_zip() {
    let tmp = tempfile::tempdir().unwrap();
    let zip = mini_zip(tmp.path());
    let test = labels("test");
    assert_eq!(test.len(), 16);
    let pred = write_preds(&tmp.path().join("plus2.csv"), &test, |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    for path in [mini_dir(), zip] {
        let v = eval_json(&[s(&path), s(&pred), "--bootstrap", "200", "--seed", "5"]);
        for k in ["split", "n_labels", "models", "pairs"] {
            assert!(v.get(k).is_some(), "key {k}");
        }
        assert_eq!(v["split"], "test");
        assert_eq!(v["n_labels"], 16);
        assert_eq!(v["pairs"].as_array().unwrap().len(), 0);
        let m = &v["models"][0];
        for k in [
            "name",
            "n",
            "missing",
            "dropped",
            "mae",
            "wrap",
            "ci95",
            "geodesic",
            "maev",
            "by_yaw_bin",
        ] {
            assert!(m.get(k).is_some(), "model key {k}");
        }
        assert!(m.get("mae_wrapped").is_none(), "no wrap asked");
        assert_eq!(m["name"], "plus2");
        assert_eq!(m["n"], 16);
        assert_eq!(m["missing"], 0);
        assert_eq!(m["dropped"], 0);
        assert_eq!(m["wrap"], "none");
        for (axis, want) in [
            ("yaw", 2.0),
            ("pitch", 0.0),
            ("roll", 0.0),
            ("mean", 2.0 / 3.0),
        ] {
            assert!(
                close(f(&m["mae"][axis]), want, 1e-9),
                "{axis}: {}",
                m["mae"][axis]
            );
            // Every error is the same, so every resample is too.
            for end in 0..2 {
                assert!(close(f(&m["ci95"][axis][end]), want, 1e-9), "ci {axis}");
            }
        }
        assert!(close(f(&m["geodesic"]["mean"]), 2.0, 1e-6));
        assert!(close(f(&m["geodesic"]["median"]), 2.0, 1e-6));
        let maev = maev_columns_yaw(&test, 2.0);
        assert!(
            (f(&m["maev"]["mean"]) - maev).abs() < 1e-6,
            "{} vs {maev}",
            m["maev"]
        );
        let counts = yaw_bin_counts(&test);
        let bins = m["by_yaw_bin"].as_array().unwrap();
        assert_eq!(bins.len(), 4);
        for (b, want) in bins.iter().zip(counts) {
            assert_eq!(b["n"].as_u64().unwrap(), want, "{b}");
            if want > 0 {
                assert!(close(f(&b["mae"]["yaw"]), 2.0, 1e-9));
            }
        }
        assert_eq!(
            (f(&bins[0]["lo"]), f(&bins[1]["lo"]), bins[3]["hi"].clone()),
            (0.0, 30.0, Value::Null)
        );
    }
}

#[test]
fn rows_variant_and_wrapping_across_180() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let test = labels("test");
    let plus2 = write_preds(&tmp.path().join("p.csv"), &test, |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    let v = eval_json(&[s(&mini), s(&plus2), "--vectors", "rows", "--bootstrap", "0"]);
    let want = maev_rows_yaw(&test, 2.0);
    assert!((f(&v["models"][0]["maev"]["mean"]) - want).abs() < 1e-6);
    assert!(
        (want - maev_columns_yaw(&test, 2.0)).abs() > 1e-3,
        "the variants differ here"
    );

    // +182° yaw: plain 182; min(|d|, 360 − |d|) = 178; 6DRepNet's min(.., |d − 180|) = 2.
    let wrap = write_preds(&tmp.path().join("w.csv"), &test, |l| {
        [l.yaw + 182.0, l.pitch, l.roll]
    });
    // Read as written, 180° on yaw fits far better: refused with no convention named …
    let (code, _, err) = run(&["eval", s(&mini), s(&wrap), "--bootstrap", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("with 180° added to yaw") && err.contains("--convention"),
        "{err}"
    );
    // … and scored as written once the convention is named and accepted.
    let named = ["--frame", "release", "--convention-checked"];
    for (mode, wrapped) in [("360", 178.0), ("6drepnet", 2.0)] {
        let mut a = vec![s(&mini), s(&wrap), "--wrap", mode, "--bootstrap", "0"];
        a.extend_from_slice(&named);
        let v = eval_json(&a);
        let m = &v["models"][0];
        assert_eq!(m["wrap"], mode);
        assert!(close(f(&m["mae"]["yaw"]), 182.0, 1e-9));
        assert!(close(f(&m["mae_wrapped"]["yaw"]), wrapped, 1e-9), "{mode}");
        assert!(close(f(&m["mae_wrapped"]["pitch"]), 0.0, 1e-9));
        // A turn of 182° about y is one of 178°.
        assert!(close(f(&m["geodesic"]["mean"]), 178.0, 1e-6));
    }
    // Labels near ±180 are not in the mini fixture; a prediction of −(180 − ε) for a
    // label near 180 is the same angle modulo 360: write label − 360 + 1.
    let minus = write_preds(&tmp.path().join("m.csv"), &test, |l| {
        [l.yaw - 359.0, l.pitch, l.roll]
    });
    let v = eval_json(&[s(&mini), s(&minus), "--wrap", "360", "--bootstrap", "0"]);
    assert!(close(f(&v["models"][0]["mae"]["yaw"]), 359.0, 1e-9));
    assert!(close(f(&v["models"][0]["mae_wrapped"]["yaw"]), 1.0, 1e-9));
    assert!(close(f(&v["models"][0]["geodesic"]["median"]), 1.0, 1e-6));
}

#[test]
fn two_models_leaderboard_and_paired_bootstrap() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let test = labels("test");
    let a = write_preds(&tmp.path().join("a.csv"), &test, |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    let b = write_preds(&tmp.path().join("b.csv"), &test, |l| {
        [l.yaw, l.pitch - 3.0, l.roll]
    });
    // B first on the command line; A ranks first by mean MAE.
    let v = eval_json(&[
        s(&mini),
        s(&b),
        s(&a),
        "--name",
        "Bee",
        "--name",
        "Ay",
        "--bootstrap",
        "300",
    ]);
    // The JSON lists the models as the tables do, best first, with their rank.
    assert_eq!(v["models"][0]["name"], "Ay");
    assert_eq!(v["models"][0]["rank"], 1);
    assert_eq!(v["models"][1]["name"], "Bee");
    assert_eq!(v["models"][1]["rank"], 2);
    assert!(close(f(&v["models"][1]["mae"]["pitch"]), 3.0, 1e-9));
    assert!(close(f(&v["models"][1]["mae"]["mean"]), 1.0, 1e-9));
    let pairs = v["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 1);
    assert_eq!(pairs[0]["a"], "Bee");
    assert_eq!(pairs[0]["b"], "Ay");
    assert!(close(f(&pairs[0]["diff_mean_mae"]), 1.0 / 3.0, 1e-9));
    assert!(close(f(&pairs[0]["ci95"][0]), 1.0 / 3.0, 1e-9));
    assert!(close(f(&pairs[0]["ci95"][1]), 1.0 / 3.0, 1e-9));
    assert_eq!(f(&pairs[0]["flip_share"]), 0.0);

    // The same numbers in the other formats, best first.
    let args = [
        "eval",
        s(&mini),
        s(&b),
        s(&a),
        "--name",
        "Bee",
        "--name",
        "Ay",
    ];
    let (code, out, err) = run(&[&args[..], &["--format", "csv"]].concat());
    assert_eq!(code, 0, "{err}");
    // One table (the leaderboard), full precision, no `#` title line (issue 15).
    let board: Vec<&str> = out.lines().collect();
    assert!(
        board[0].starts_with(
            "rank,model,n,missing,dropped,mae_yaw,mae_pitch,mae_roll,mae_mean,ci95_lo,ci95_hi"
        ),
        "{out}"
    );
    let cells = |line: &str| -> Vec<String> { line.split(',').map(str::to_string).collect() };
    let close = |got: &str, want: f64| (got.parse::<f64>().unwrap() - want).abs() < 1e-9;
    for (line, want) in [
        (board[1], ["1", "Ay", "16", "0", "0"]),
        (board[2], ["2", "Bee", "16", "0", "0"]),
    ] {
        assert_eq!(cells(line)[..5], want, "{line}");
    }
    let (ay, bee) = (cells(board[1]), cells(board[2]));
    for (i, (a, b)) in [(2.0, 0.0), (0.0, 3.0), (0.0, 0.0), (2.0 / 3.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        assert!(close(&ay[5 + i], a), "{}", board[1]);
        assert!(close(&bee[5 + i], b), "{}", board[2]);
    }
    // Full precision: the mean MAE is not rounded to 0.67.
    assert!(ay[8].starts_with("0.66666666"), "{}", board[1]);
    assert_eq!(board.len(), 3, "{out}");
    let (code, out, _) = run(&[&args[..], &["--format", "markdown"]].concat());
    assert_eq!(code, 0);
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("| 1 ") || l.starts_with("| 2 "))
        .collect();
    assert!(
        rows[0].contains("| Ay ") && rows[0].contains("| 2.00 "),
        "{out}"
    );
    assert!(
        rows[1].contains("| Bee ") && rows[1].contains("| 3.00 "),
        "{out}"
    );
    let (code, out, _) = run(&args);
    assert_eq!(code, 0);
    assert!(out.find("Ay").unwrap() < out.find("Bee").unwrap());
    assert!(out.contains("Paired bootstrap"));
}

#[test]
fn splits_coverage_filter_radians_and_clusters() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let all = labels("all");
    assert_eq!(all.len(), 72);
    assert_eq!(all.iter().filter(|l| l.split == "train").count(), 56);
    let pall = write_preds(&tmp.path().join("all.csv"), &all, |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    let v = eval_json(&[s(&mini), s(&pall), "--split", "all", "--bootstrap", "0"]);
    assert_eq!(v["split"], "all");
    assert_eq!(v["n_labels"], 72);
    assert_eq!(v["models"][0]["n"], 72);
    let counts = yaw_bin_counts(&all);
    for (b, want) in v["models"][0]["by_yaw_bin"]
        .as_array()
        .unwrap()
        .iter()
        .zip(counts)
    {
        assert_eq!(b["n"].as_u64().unwrap(), want);
    }

    // --max-abs-angle: drop labels beyond it on any axis.
    let limit = 50.0;
    let dropped = all
        .iter()
        .filter(|l| [l.pitch, l.yaw, l.roll].iter().any(|a| a.abs() > limit))
        .count();
    assert!(dropped > 0 && dropped < 72);
    let v = eval_json(&[
        s(&mini),
        s(&pall),
        "--split",
        "all",
        "--max-abs-angle",
        "50",
        "--bootstrap",
        "0",
    ]);
    assert_eq!(
        v["models"][0]["dropped"].as_u64().unwrap() as usize,
        dropped
    );
    assert_eq!(v["models"][0]["n"].as_u64().unwrap() as usize, 72 - dropped);

    // Train only, from the same file: the test rows are "other split" errors.
    let (code, _, err) = run(&["eval", s(&mini), s(&pall), "--split", "train"]);
    assert_eq!(code, 2, "{err}");
    let train = labels("train");
    let ptrain = write_preds(&tmp.path().join("train.csv"), &train, |l| {
        [l.yaw, l.pitch + 2.0, l.roll]
    });
    let v = eval_json(&[s(&mini), s(&ptrain), "--split", "train", "--bootstrap", "0"]);
    assert_eq!(v["n_labels"], 56);
    assert!(close(f(&v["models"][0]["mae"]["pitch"]), 2.0, 1e-9));

    // Half the test images, with --allow-missing.
    let test = labels("test");
    let half = write_preds(&tmp.path().join("half.csv"), &test[..8], |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    let (code, _, err) = run(&["eval", s(&mini), s(&half)]);
    assert_eq!(code, 2);
    assert!(err.contains("half.csv: 8 labelled image(s)"), "{err}");
    assert!(err.contains("have no prediction"), "{err}");
    assert!(
        err.contains("pass --allow-missing"),
        "the hint names the real flag: {err}"
    );
    let v = eval_json(&[s(&mini), s(&half), "--allow-missing", "--bootstrap", "0"]);
    assert_eq!(v["models"][0]["n"], 8);
    assert_eq!(v["models"][0]["missing"], 8);
    assert!(close(f(&v["models"][0]["mae"]["yaw"]), 2.0, 1e-9));

    // Radians.
    let rad = write_preds(&tmp.path().join("rad.csv"), &test, |l| {
        [
            (l.yaw + 2.0).to_radians(),
            l.pitch.to_radians(),
            l.roll.to_radians(),
        ]
    });
    let v = eval_json(&[s(&mini), s(&rad), "--radians", "--bootstrap", "0"]);
    assert!(close(f(&v["models"][0]["mae"]["yaw"]), 2.0, 1e-9));
    assert!(f(&v["models"][0]["mae"]["pitch"]).abs() < 1e-9);

    // Uploader clusters: every test image has an uploader; constant errors keep
    // the interval a point.
    let p = write_preds(&tmp.path().join("p.csv"), &test, |l| {
        [l.yaw + 2.0, l.pitch, l.roll]
    });
    let v = eval_json(&[
        s(&mini),
        s(&p),
        "--cluster",
        "uploader",
        "--bootstrap",
        "100",
    ]);
    assert!(close(f(&v["models"][0]["ci95"]["yaw"][0]), 2.0, 1e-9));
}

fn write_text(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_inputs_exit_2_naming_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let test = labels("test");
    let good_rows: Vec<String> = test
        .iter()
        .map(|l| format!("\"{}\",{},{},{}", l.image, l.yaw, l.pitch, l.roll))
        .collect();
    let with_line = |k: usize, row: &str| -> String {
        // Header is line 1, the k-th row (0-based) is line k + 2.
        let mut rows = good_rows.clone();
        rows[k] = row.to_string();
        format!("image,yaw,pitch,roll\n{}\n", rows.join("\n"))
    };
    let img3 = &test[3].image;
    let cases: Vec<(&str, String, Vec<String>)> = vec![
        (
            "nan.csv",
            with_line(3, &format!("\"{img3}\",NaN,0,0")),
            vec!["nan.csv:5".into(), "NaN".into()],
        ),
        (
            "inf.csv",
            with_line(3, &format!("\"{img3}\",1,inf,0")),
            vec!["inf.csv:5".into()],
        ),
        (
            "text.csv",
            with_line(3, &format!("\"{img3}\",1,2,abc")),
            vec!["text.csv:5".into(), "abc".into()],
        ),
        (
            "dup.csv",
            format!(
                "image,yaw,pitch,roll\n{}\n{}\n",
                good_rows.join("\n"),
                good_rows[0]
            ),
            vec![format!("dup.csv:{}", test.len() + 2), "duplicate".into()],
        ),
        (
            "unknown.csv",
            format!(
                "image,yaw,pitch,roll\n{}\nNot_in_release_0.jpg,1,2,3\n",
                good_rows.join("\n")
            ),
            vec![
                format!("unknown.csv:{}", test.len() + 2),
                "Not_in_release_0.jpg".into(),
            ],
        ),
        (
            "nocol.csv",
            format!(
                "image,yaw,pitch\n{}\n",
                test.iter()
                    .map(|l| format!("\"{}\",1,2", l.image))
                    .collect::<Vec<_>>()
                    .join("\n")
            ),
            vec!["nocol.csv".into(), "roll".into()],
        ),
        (
            "missing.csv",
            format!("image,yaw,pitch,roll\n{}\n", good_rows[1..].join("\n")),
            vec!["missing.csv".into(), test[0].image.clone()],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write_text(tmp.path(), name, &text);
        let (code, out, err) = run(&["eval", s(&mini), s(&p)]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(out.is_empty(), "{name}: nothing on stdout");
        for n in needles {
            assert!(err.contains(&n), "{name}: {n:?} not in {err}");
        }
    }
    let good = write_text(
        tmp.path(),
        "good.csv",
        &format!("image,yaw,pitch,roll\n{}\n", good_rows.join("\n")),
    );
    let args: [&[&str]; 5] = [
        &["--name", "a", "--name", "b"],
        &["--wrap", "720"],
        &["--split", "validation"],
        &["--max-abs-angle", "-3"],
        &["--cluster", "country"],
    ];
    for extra in args {
        let mut a = vec!["eval", s(&mini), s(&good)];
        a.extend_from_slice(extra);
        let (code, _, err) = run(&a);
        assert_eq!(code, 2, "{extra:?}: {err}");
    }
    // The words of a typed library error, as the CLI prints them (the library's
    // tests match the kind, error::OptionError::DuplicateModel).
    let (a, b) = (format!("m={}", s(&good)), format!("m={}", s(&good)));
    let (code, _, err) = run(&["eval", s(&mini), &a, &b]);
    assert_eq!(code, 2, "{err}");
    let g = s(&good);
    assert!(
        err.contains(&format!(
            "two models are named \"m\" ({g} and {g}); give them distinct names"
        )),
        "{err}"
    );
    let (code, _, err) = run(&["eval", s(&mini), "/no/such/preds.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("/no/such/preds.csv"), "{err}");
    // The good file itself is fine.
    assert_eq!(run(&["eval", s(&mini), s(&good), "--bootstrap", "0"]).0, 0);
}

#[test]
fn a_sample_without_a_pose_is_an_error_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("Bengal-HP_RU");
    crate::support::copy_tree(&mini_dir(), &root);
    let test = labels("test");
    // Rewrite one npz without its angles (a zip of .npy members, as numpy writes).
    let stem = test[0].image.trim_end_matches(".jpg");
    let npz = root.join(format!("test/npz_test/{stem}.npz"));
    let src = std::fs::File::open(&npz).unwrap();
    let mut zin = zip::ZipArchive::new(src).unwrap();
    let mut kept = Vec::new();
    for i in 0..zin.len() {
        let mut e = zin.by_index(i).unwrap();
        let name = e.name().unwrap().to_string();
        if ["pitch.npy", "yaw.npy", "roll.npy"].contains(&name.as_str()) {
            continue;
        }
        let mut bytes: Vec<u8> = Vec::new();
        std::io::Read::read_to_end(&mut e, &mut bytes).unwrap();
        kept.push((name, bytes));
    }
    drop(zin);
    let out = std::fs::File::create(&npz).unwrap();
    let mut zw = zip::ZipWriter::new(out);
    for (name, bytes) in kept {
        zw.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        std::io::Write::write_all(&mut zw, &bytes).unwrap();
    }
    zw.finish().unwrap();
    let pred = write_preds(&tmp.path().join("p.csv"), &test, |l| {
        [l.yaw, l.pitch, l.roll]
    });
    let (code, _, err) = run(&["eval", s(&root), s(&pred)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{stem}.npz")), "{err}");
}

#[test]
fn a_predictions_file_over_max_entry_bytes_is_refused() {
    let mini = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini/Bengal-HP_RU");
    // The bound sits at the release's largest file, so only the predictions exceed it.
    let mut largest = 0u64;
    let mut stack = vec![std::path::PathBuf::from(mini)];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let m = e.metadata().unwrap();
            if m.is_dir() {
                stack.push(e.path());
            } else {
                largest = largest.max(m.len());
            }
        }
    }
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("preds.csv");
    let mut csv = String::from("image,yaw,pitch,roll,note\n");
    while (csv.len() as u64) <= largest {
        csv.push_str("x.jpg,1,2,3,padding padding padding padding padding\n");
    }
    std::fs::write(&p, &csv).unwrap();
    let bound = largest.to_string();
    let (code, _, err) = run(&["eval", mini, s(&p), "--max-entry-bytes", &bound]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("preds.csv")
            && err.contains(&format!("more than the limit of {largest}"))
            && err.contains("--max-entry-bytes"),
        "{err}"
    );
    // Raised to the file's size it is read (and then fails only on its unknown image).
    let (code, _, err) = run(&[
        "eval",
        mini,
        s(&p),
        "--max-entry-bytes",
        &csv.len().to_string(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("--max-entry-bytes"), "{err}");
}
