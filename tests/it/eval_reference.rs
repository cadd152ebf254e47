//! The eval library against values computed independently with numpy
//! (fixtures/eval/make_reference.py), plus bad-input errors and bootstrap properties.

use std::path::Path;

use bengal_hp::commands::eval::{
    self, Cluster, EvalOptions, EvalReport, Label, Predictions, SplitSel, Vectors, Wrap,
};
use bengal_hp::render::{render, Format};
use bengal_hp::{EulerAngles, Split};
use serde_json::Value;

use crate::support::{
    eval_fixture as fixture, eval_indices as indices, eval_labels as labels, eval_model as model,
};

/// Same keys and shapes, numbers within 1e-6 (relative above 1).
fn assert_close(got: &Value, want: &Value, at: &str) {
    crate::support::assert_json_close(got, want, at, 1e-6);
}

fn expected() -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture("expected.json")).unwrap()).unwrap()
}

fn options(o: &Value) -> (SplitSel, EvalOptions) {
    let split: SplitSel = o["split"].as_str().unwrap().parse().unwrap();
    let opts = EvalOptions {
        wrap: o["wrap"].as_str().unwrap().parse().unwrap(),
        vectors: o["vectors"].as_str().unwrap().parse().unwrap(),
        max_abs_angle: o["max_abs_angle"].as_f64(),
        cluster: o["cluster"].as_str().unwrap().parse().unwrap(),
        allow_missing: o["allow_missing"].as_bool().unwrap(),
        ..Default::default()
    };
    (split, opts)
}

#[test]
fn every_metric_matches_numpy() {
    let labels = labels();
    let exp = expected();
    let scenarios = exp["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), 6);
    for s in scenarios {
        let name = s["name"].as_str().unwrap();
        let (split, opts) = options(&s["options"]);
        let models: Vec<(String, Predictions)> = s["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| model(f.as_str().unwrap(), &opts))
            .collect();
        let idx = indices(s["indices"].as_str().unwrap());
        let report = eval::evaluate_with_resamples(&labels, split, &models, &opts, &idx).unwrap();
        let got = serde_json::to_value(&report).unwrap();
        assert_close(&got, &s["expected"], name);
        // The JSON renderer prints the same document.
        // (plus the notes printed under the tables, as the `notes` field)
        let mut printed: Value = serde_json::from_str(&render(&report, Format::Json)).unwrap();
        let notes = printed.as_object_mut().unwrap().remove("notes");
        assert!(notes.is_some_and(|n| n.is_array()), "{name}: no notes");
        assert_close(&printed, &got, name);
    }
}

#[test]
fn radians_file_scores_like_degrees_file() {
    let labels = labels();
    let deg = EvalOptions::default();
    let rad = EvalOptions {
        radians: true,
        ..Default::default()
    };
    let idx = indices("indices_basic.csv");
    let a = eval::evaluate_with_resamples(
        &labels,
        SplitSel::Test,
        &[model("model_c.csv", &deg)],
        &deg,
        &idx,
    )
    .unwrap();
    let mut b = eval::evaluate_with_resamples(
        &labels,
        SplitSel::Test,
        &[model("model_c_rad.csv", &rad)],
        &rad,
        &idx,
    )
    .unwrap();
    b.models[0].name = "model_c".into();
    // The settings differ by design (radians); everything scored agrees.
    assert!(b.settings.radians && !a.settings.radians);
    b.settings.radians = false;
    assert_close(
        &serde_json::to_value(&b).unwrap(),
        &serde_json::to_value(&a).unwrap(),
        "radians",
    );
    // And both match numpy's model_c of the basic scenario.
    let exp = expected();
    assert_close(
        &serde_json::to_value(&b.models[0]).unwrap(),
        exp["scenarios"][0]["expected"]["models"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["name"] == "model_c")
            .unwrap(),
        "radians vs numpy",
    );
}

#[test]
fn json_shape_is_the_issue_s() {
    let labels = labels();
    let opts = EvalOptions {
        bootstrap: 50,
        ..Default::default()
    };
    let models = vec![model("model_a.csv", &opts), model("model_b.csv", &opts)];
    let r = eval::evaluate(&labels, SplitSel::Test, &models, &opts).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    let keys = |v: &Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(
        keys(&v),
        ["models", "n_labels", "pairs", "settings", "split"]
    );
    assert_eq!(v["split"], "test");
    assert_eq!(
        keys(&v["models"][0]),
        [
            "abs_error",
            "accuracy",
            "by_yaw_bin",
            "ci95",
            "dropped",
            "geodesic",
            "mae",
            "maev",
            "missing",
            "n",
            "name",
            "pose_error",
            "rank",
            "wrap"
        ]
    );
    assert_eq!(v["models"][0]["wrap"], "none");
    assert_eq!(
        keys(&v["models"][0]["mae"]),
        ["mean", "pitch", "roll", "yaw"]
    );
    assert_eq!(
        keys(&v["models"][0]["by_yaw_bin"][3]),
        ["hi", "lo", "mae", "n"]
    );
    assert_eq!(v["models"][0]["by_yaw_bin"][3]["hi"], Value::Null);
    assert_eq!(
        keys(&v["pairs"][0]),
        ["a", "b", "ci95", "diff_mean_mae", "flip_share"]
    );
    // With a wrap, mae_wrapped appears and the wrap is named.
    let w = EvalOptions {
        wrap: Wrap::SixDRepNet,
        ..opts.clone()
    };
    let r = eval::evaluate(&labels, SplitSel::Test, &models, &w).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["models"][1]["wrap"], "6drepnet");
    assert!(
        v["models"][1]["mae_wrapped"]["mean"].as_f64().unwrap()
            < v["models"][1]["mae"]["mean"].as_f64().unwrap()
    );
    // The table is a leaderboard sorted by mean MAE: model_a (8.29) above model_b (10.13).
    let t = render(&r, Format::Table);
    let (pa, pb) = (t.find("model_a").unwrap(), t.find("model_b").unwrap());
    assert!(pa < pb, "{t}");
    assert!(
        t.contains("6drepnet") && t.contains("Paired bootstrap"),
        "{t}"
    );
    let md = render(&r, Format::Markdown);
    assert!(md.contains("| 1 | model_a |"), "{md}");
}

// ------------------------------------------------------------------ bad input

fn small_labels() -> Vec<Label> {
    let l = |image: &str, split, y: f64, up: Option<&str>| Label {
        image: image.into(),
        split,
        pose: EulerAngles::new(1.0, y, -1.0),
        uploader: up.map(str::to_string),
    };
    vec![
        l("a_0.jpg", Split::Test, 10.0, Some("u1")),
        l("b_0.jpg", Split::Test, 40.0, Some("u1")),
        l("c_0.jpg", Split::Test, -70.0, None),
        l("t_0.jpg", Split::Train, 0.0, Some("u2")),
    ]
}

/// Scores `csv` on the small labels. These hand-made files hold angles of a few
/// degrees, all within ±π, so the unit is confirmed (`degrees`) unless the
/// options say radians; the unit check itself has its own tests.
fn try_eval(csv: &str, opts: &EvalOptions) -> Result<EvalReport, String> {
    let opts = &EvalOptions {
        degrees: !opts.radians,
        ..opts.clone()
    };
    let p =
        eval::parse_predictions(csv.as_bytes(), "preds.csv", opts).map_err(|e| e.to_string())?;
    eval::evaluate(&small_labels(), SplitSel::Test, &[("m".into(), p)], opts)
        .map_err(|e| e.to_string())
}

fn err(csv: &str) -> String {
    try_eval(csv, &EvalOptions::default()).unwrap_err()
}

const HEAD: &str = "image,yaw,pitch,roll\n";

fn with_rows(rows: &str) -> String {
    format!("{HEAD}{rows}")
}

#[test]
fn bad_values_name_file_line_and_value() {
    let e = err(&with_rows(
        "a_0.jpg,1,2,3\nb_0.jpg,abc,2,3\nc_0.jpg,1,2,3\n",
    ));
    assert!(
        e.starts_with("preds.csv:3:") && e.contains("\"abc\"") && e.contains("yaw"),
        "{e}"
    );
    let e = err(&with_rows(
        "a_0.jpg,1,2,3\nb_0.jpg,1,NaN,3\nc_0.jpg,1,2,3\n",
    ));
    assert!(
        e.starts_with("preds.csv:3:") && e.contains("\"NaN\"") && e.contains("not finite"),
        "{e}"
    );
    let e = err(&with_rows(
        "a_0.jpg,1,2,3\nb_0.jpg,1,2,3\nc_0.jpg,1,2,-inf\n",
    ));
    assert!(
        e.starts_with("preds.csv:4:") && e.contains("\"-inf\"") && e.contains("roll"),
        "{e}"
    );
    let e = err(&with_rows("a_0.jpg,1,2,\n"));
    assert!(
        e.starts_with("preds.csv:2:") && e.contains("\"\"") && e.contains("roll"),
        "{e}"
    );
    let e = err(&with_rows("a_0.jpg,1,2,3\n,1,2,3\n"));
    assert!(
        e.starts_with("preds.csv:3:") && e.contains("empty image"),
        "{e}"
    );
    let e = err(&with_rows("a_0.jpg,1,2,3\nb_0.jpg,1,2\n"));
    assert!(
        e.starts_with("preds.csv:3:") && e.contains("3 fields") && e.contains("4"),
        "{e}"
    );
    // CRLF line ends keep the line numbers right.
    let e = err("image,yaw,pitch,roll\r\na_0.jpg,1,2,3\r\nb_0.jpg,x1,2,3\r\n");
    assert!(e.starts_with("preds.csv:3:") && e.contains("\"x1\""), "{e}");
}

#[test]
fn missing_columns_are_named() {
    let e = err("image,yaw,pitch\na_0.jpg,1,2\n");
    assert!(
        e.contains("preds.csv") && e.contains("no roll column") && e.contains("image, yaw, pitch"),
        "{e}"
    );
    let e = err("picture,yaw,pitch,roll\na_0.jpg,1,2,3\n");
    assert!(
        e.contains("preds.csv") && e.contains("no image") && e.contains("picture"),
        "{e}"
    );
    let e = err("");
    assert!(e.contains("preds.csv") && e.contains("no image"), "{e}");
}

#[test]
fn duplicates_unknown_and_other_split() {
    let e = err(&with_rows(
        "a_0.jpg,1,2,3\nb_0.jpg,1,2,3\na_0.jpg,1,2,3\nc_0.jpg,1,2,3\n",
    ));
    assert!(
        e.starts_with("preds.csv:4:")
            && e.contains("duplicate")
            && e.contains("a_0.jpg")
            && e.contains("line 2"),
        "{e}"
    );
    // Two spellings of one image.
    let e = err(&with_rows(
        "test/a_0.jpg,1,2,3\nb_0.jpg,1,2,3\nx/a_0,1,2,3\nc_0.jpg,1,2,3\n",
    ));
    assert!(
        e.starts_with("preds.csv:4:")
            && e.contains("duplicate")
            && e.contains("\"x/a_0\"")
            && e.contains("line 2"),
        "{e}"
    );
    let e = err(&with_rows("a_0.jpg,1,2,3\nzzz.jpg,1,2,3\n"));
    assert!(
        e.starts_with("preds.csv:3:") && e.contains("unknown image \"zzz.jpg\""),
        "{e}"
    );
    let e = err(&with_rows(
        "a_0.jpg,1,2,3\nb_0.jpg,1,2,3\nc_0.jpg,1,2,3\nt_0.jpg,1,2,3\n",
    ));
    assert!(
        e.starts_with("preds.csv:5:") && e.contains("t_0.jpg") && e.contains("train split"),
        "{e}"
    );
}

#[test]
fn ambiguous_stems_are_errors() {
    let mut labels = small_labels();
    labels.push(Label {
        image: "a_0.png".into(),
        split: Split::Test,
        pose: EulerAngles::default(),
        uploader: None,
    });
    let opts = EvalOptions {
        degrees: true,
        ..Default::default()
    };
    let p = eval::parse_predictions(
        with_rows("b_0.jpg,1,2,3\ndir/a_0,1,2,3\n").as_bytes(),
        "preds.csv",
        &opts,
    )
    .unwrap();
    let e = eval::evaluate(&labels, SplitSel::Test, &[("m".into(), p)], &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("preds.csv:3:")
            && e.contains("\"dir/a_0\"")
            && e.contains("ambiguous")
            && e.contains("a_0.png"),
        "{e}"
    );
    // The full name is not ambiguous.
    let p = eval::parse_predictions(
        with_rows("a_0.jpg,1,2,3\nb_0.jpg,1,2,3\nc_0.jpg,1,2,3\na_0.png,1,2,3\n").as_bytes(),
        "preds.csv",
        &opts,
    )
    .unwrap();
    assert!(eval::evaluate(&labels, SplitSel::Test, &[("m".into(), p)], &opts).is_ok());
}

#[test]
fn missing_predictions_error_or_coverage() {
    let e = err(&with_rows("a_0.jpg,1,2,3\n"));
    assert!(
        e.starts_with("preds.csv:")
            && e.contains("2 labelled image(s)")
            && e.contains("b_0.jpg")
            && e.contains("c_0.jpg"),
        "{e}"
    );
    let opts = EvalOptions {
        allow_missing: true,
        bootstrap: 20,
        ..Default::default()
    };
    let r = try_eval(&with_rows("a_0.jpg,11,3,-2\n"), &opts).unwrap();
    let m = &r.models[0];
    assert_eq!((m.n, m.missing, r.n_labels), (1, 2, 3));
    assert!((m.coverage() - 1.0 / 3.0).abs() < 1e-12);
    // Hand-computed: |11-10| = 1, |3-1| = 2, |-2+1| = 1.
    assert!(
        (m.mae.yaw - 1.0).abs() < 1e-12
            && (m.mae.pitch - 2.0).abs() < 1e-12
            && (m.mae.mean - 4.0 / 3.0).abs() < 1e-12
    );
    assert!(render(&r, Format::Table).contains("coverage 33.3%"));
}

#[test]
fn bad_options_and_labels() {
    let rows = with_rows("a_0.jpg,1,2,3\nb_0.jpg,1,2,3\nc_0.jpg,1,2,3\n");
    let nan = EvalOptions {
        max_abs_angle: Some(f64::NAN),
        ..Default::default()
    };
    assert!(try_eval(&rows, &nan).unwrap_err().contains("max_abs_angle"));
    let by_uploader = EvalOptions {
        cluster: Cluster::Uploader,
        ..Default::default()
    };
    let e = try_eval(&rows, &by_uploader).unwrap_err();
    assert!(e.contains("no uploader") && e.contains("c_0.jpg"), "{e}");
    let opts = EvalOptions {
        degrees: true,
        ..Default::default()
    };
    let p = eval::parse_predictions(rows.as_bytes(), "preds.csv", &opts).unwrap();
    let e = eval::evaluate(
        &small_labels(),
        SplitSel::Test,
        &[("m".into(), p.clone()), ("m".into(), p)],
        &opts,
    )
    .unwrap_err();
    assert!(
        matches!(
            e.unhinted(),
            bengal_hp::Error::Options(bengal_hp::error::OptionError::DuplicateModel { name, first, second })
                if name == "m" && first == "preds.csv" && second == "preds.csv"
        ),
        "{e:?}"
    );
    let mut labels = small_labels();
    labels[0].pose.roll = f64::INFINITY;
    let p = eval::parse_predictions(rows.as_bytes(), "preds.csv", &opts).unwrap();
    let e = eval::evaluate(&labels, SplitSel::Test, &[("m".into(), p)], &opts).unwrap_err();
    assert!(
        matches!(
            e.unhinted(),
            bengal_hp::Error::Eval(bengal_hp::error::EvalError::LabelNotFinite { image, pose, .. })
                if image == "a_0.jpg" && pose.roll.is_infinite()
        ),
        "{e:?}"
    );
    let e = eval::read_predictions(Path::new("/nonexistent/p.csv"), &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/p.csv"), "{e}");
}

// ------------------------------------------------------------------ bootstrap properties

/// `n` labels with yaw spread over ±80 and a model whose error on each axis is
/// `scale · |sin(7i)|`-like: deterministic, varied, no RNG.
fn synthetic(n: usize, offset: f64) -> (Vec<Label>, Predictions) {
    let mut labels = Vec::new();
    let mut rows = Vec::new();
    for i in 0..n {
        let x = i as f64;
        let pose = EulerAngles::new(
            (x * 0.37).sin() * 20.0,
            (x * 0.11).sin() * 80.0,
            (x * 0.53).cos() * 15.0,
        );
        let err = EulerAngles::new(
            (x * 7.1).sin() * 6.0,
            (x * 3.3).cos() * 8.0 + offset,
            (x * 5.7).sin() * 4.0,
        );
        labels.push(Label {
            image: format!("img_{i}.jpg"),
            split: Split::Test,
            pose,
            uploader: Some(format!("up{}", i % 37)),
        });
        rows.push(eval::PredictionRow {
            line: i as u64 + 2,
            image: format!("img_{i}.jpg"),
            pose: EulerAngles::new(
                pose.pitch + err.pitch,
                pose.yaw + err.yaw,
                pose.roll + err.roll,
            ),
            values: Vec::new(),
        });
    }
    (
        labels,
        Predictions {
            path: "synthetic.csv".into(),
            rows,
            reading: eval::Reading::euler(),
        },
    )
}

fn width(v: [f64; 2]) -> f64 {
    v[1] - v[0]
}

#[test]
fn bootstrap_intervals_behave() {
    let labels = labels();
    let opts = EvalOptions {
        bootstrap: 1000,
        seed: 42,
        ..Default::default()
    };
    let models = vec![
        model("model_a.csv", &opts),
        model("model_b.csv", &opts),
        model("model_c.csv", &opts),
    ];
    let r1 = eval::evaluate(&labels, SplitSel::Test, &models, &opts).unwrap();
    let r2 = eval::evaluate(&labels, SplitSel::Test, &models, &opts).unwrap();
    assert_eq!(r1, r2, "same seed, same report");
    let other = EvalOptions {
        seed: 43,
        ..opts.clone()
    };
    let r3 = eval::evaluate(&labels, SplitSel::Test, &models, &other).unwrap();
    assert_ne!(
        r1.models[0].ci95, r3.models[0].ci95,
        "another seed, other resamples"
    );
    assert_eq!(r1.models[0].mae, r3.models[0].mae);
    for m in &r1.models {
        let pairs = [
            (m.mae.yaw, m.ci95.yaw),
            (m.mae.pitch, m.ci95.pitch),
            (m.mae.roll, m.ci95.roll),
            (m.mae.mean, m.ci95.mean),
        ];
        for (point, ci) in pairs {
            assert!(
                ci[0] < point && point < ci[1],
                "{}: {point} not in {ci:?}",
                m.name
            );
        }
    }
    for p in &r1.pairs {
        assert!(
            p.ci95[0] <= p.diff_mean_mae && p.diff_mean_mae <= p.ci95[1],
            "{p:?}"
        );
        assert!((0.0..=1.0).contains(&p.flip_share));
        // An interval that excludes zero means few flips; a flip share of 2.5% or more puts zero inside.
        if p.ci95[0] > 0.0 || p.ci95[1] < 0.0 {
            assert!(p.flip_share < 0.025, "{p:?}");
        }
    }
    // Clustering by uploader (8 uploaders, unequal sizes) still gives proper intervals.
    let up = EvalOptions {
        cluster: Cluster::Uploader,
        ..opts.clone()
    };
    let r4 = eval::evaluate(&labels, SplitSel::Test, &models, &up).unwrap();
    assert!(width(r4.models[2].ci95.mean) > 0.0);
}

#[test]
fn interval_width_shrinks_with_n() {
    let opts = EvalOptions {
        bootstrap: 1000,
        seed: 7,
        ..Default::default()
    };
    let (l100, p100) = synthetic(100, 0.0);
    let (l2400, p2400) = synthetic(2400, 0.0);
    let small = eval::evaluate(&l100, SplitSel::Test, &[("m".into(), p100)], &opts).unwrap();
    let large = eval::evaluate(&l2400, SplitSel::Test, &[("m".into(), p2400)], &opts).unwrap();
    let (ws, wl) = (
        width(small.models[0].ci95.mean),
        width(large.models[0].ci95.mean),
    );
    // Widths scale like 1/sqrt(n): the ratio should be near sqrt(24) = 4.9.
    assert!(ws / wl > 3.0 && ws / wl < 8.0, "{ws} vs {wl}");
}

#[test]
fn paired_bootstrap_of_a_constant_offset() {
    // Model b = model a + 3 degrees of yaw on every image where a's yaw error is positive
    // => |error| grows by exactly 3 there, so b is worse in every resample.
    let (labels, a) = synthetic(300, 0.5);
    let mut b = a.clone();
    for (row, l) in b.rows.iter_mut().zip(&labels) {
        if row.pose.yaw >= l.pose.yaw {
            row.pose.yaw += 3.0;
        }
    }
    let opts = EvalOptions {
        bootstrap: 500,
        seed: 1,
        ..Default::default()
    };
    let r = eval::evaluate(
        &labels,
        SplitSel::Test,
        &[("a".into(), a.clone()), ("b".into(), b)],
        &opts,
    )
    .unwrap();
    let p = &r.pairs[0];
    assert!(p.diff_mean_mae < 0.0);
    assert_eq!(p.flip_share, 0.0);
    assert!(p.ci95[1] < 0.0);
    // Identical models: every resampled difference is 0, never a flip.
    let r = eval::evaluate(
        &labels,
        SplitSel::Test,
        &[("a".into(), a.clone()), ("a2".into(), a)],
        &opts,
    )
    .unwrap();
    assert_eq!(r.pairs[0].diff_mean_mae, 0.0);
    assert_eq!(r.pairs[0].ci95, [0.0, 0.0]);
    assert_eq!(r.pairs[0].flip_share, 0.0);
}

#[test]
fn percentile_interval_covers_the_true_mean() {
    // 200 data sets of 80 iid errors from a known distribution (uniform on [0, 10], mean 5):
    // the 95% interval should contain 5 in roughly 95% of them (percentile bootstrap of a mean
    // undercovers slightly at this n).
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    let mut hits = 0;
    let trials = 200;
    for t in 0..trials {
        let mut labels = Vec::new();
        let mut rows = Vec::new();
        for i in 0..80 {
            let e: f64 = rng.random_range(0.0..10.0);
            labels.push(Label {
                image: format!("{i}.jpg"),
                split: Split::Test,
                pose: EulerAngles::default(),
                uploader: None,
            });
            rows.push(eval::PredictionRow {
                line: i + 2,
                image: format!("{i}.jpg"),
                pose: EulerAngles::new(e, e, e),
                values: Vec::new(),
            });
        }
        let p = Predictions {
            path: "x".into(),
            rows,
            reading: eval::Reading::euler(),
        };
        let opts = EvalOptions {
            bootstrap: 400,
            seed: t,
            ..Default::default()
        };
        let r = eval::evaluate(&labels, SplitSel::Test, &[("m".into(), p)], &opts).unwrap();
        let ci = r.models[0].ci95.mean;
        if ci[0] <= 5.0 && 5.0 <= ci[1] {
            hits += 1;
        }
    }
    let cover = hits as f64 / trials as f64;
    assert!((0.88..=0.99).contains(&cover), "coverage {cover}");
}

#[test]
fn vectors_and_wrap_parse() {
    assert_eq!("rows".parse::<Vectors>().unwrap(), Vectors::Rows);
    assert_eq!("360".parse::<Wrap>().unwrap(), Wrap::W360);
    assert_eq!("6DRepNet".parse::<Wrap>().unwrap(), Wrap::SixDRepNet);
    assert!("7".parse::<Wrap>().is_err());
    assert_eq!("all".parse::<SplitSel>().unwrap(), SplitSel::All);
    assert_eq!("uploader".parse::<Cluster>().unwrap(), Cluster::Uploader);
}

#[test]
fn random_bytes_never_panic() {
    // CSV-ish noise: every outcome must be Ok or an error, never a panic.
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let alphabet = b"image,yaw,pitch,roll\"\r\n\xef\xbb\xbf a_0.jpg-1e308NaNinf\\/.\xff";
    let opts = EvalOptions {
        bootstrap: 5,
        allow_missing: true,
        ..Default::default()
    };
    for _ in 0..3000 {
        let len = rng.random_range(0..80);
        let mut bytes: Vec<u8> = b"image,yaw,pitch,roll\n".to_vec();
        if rng.random_bool(0.3) {
            bytes.clear();
        }
        bytes.extend((0..len).map(|_| alphabet[rng.random_range(0..alphabet.len())]));
        if let Ok(p) = eval::parse_predictions(&bytes, "fuzz.csv", &opts) {
            let _ = eval::evaluate(&small_labels(), SplitSel::All, &[("m".into(), p)], &opts);
        }
    }
}
