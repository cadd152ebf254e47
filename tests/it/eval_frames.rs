//! `eval --frame`: each family's Euler conversion against the values
//! fixtures/eval/frames/make_frames.py computed with NumPy/SciPy from the formula it writes
//! down (near gimbal lock, full-range labels, ±q quaternions, both quaternion orders), and
//! the prediction files of fixtures/eval/frames/e2e/ scored by the binary: each gives the
//! number its family's own script prints with the flags docs/metrics.md names, and exits 2
//! naming the flag without them.

use std::path::PathBuf;

use bengal_hp::commands::eval::rotation::{nearest_triple, Given, Reading};
use bengal_hp::commands::eval::{Frame, InputForm, MatrixLayout, QuatOrder};
use bengal_hp::release::schema::AngleUnit;
use bengal_hp::EulerAngles;

use crate::support::run;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/eval/frames")
}

struct Case {
    frame: Frame,
    case: u32,
    label: EulerAngles,
    m: [f64; 9],
    q: [f64; 4],
    rv: [f64; 3],
    want: EulerAngles,
}

fn cases() -> Vec<Case> {
    let mut r = csv::Reader::from_path(dir().join("frames.csv")).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let f = |i: usize| rec[i].parse::<f64>().unwrap();
            Case {
                frame: rec[0].parse().unwrap(),
                case: rec[1].parse().unwrap(),
                label: EulerAngles::new(f(2), f(3), f(4)),
                m: std::array::from_fn(|k| f(5 + k)),
                q: std::array::from_fn(|k| f(14 + k)),
                rv: std::array::from_fn(|k| f(18 + k)),
                want: EulerAngles::new(f(21), f(22), f(23)),
            }
        })
        .collect()
}

fn reading(form: InputForm, frame: Frame) -> Reading {
    let r = Reading::of(form, frame.convention());
    assert_eq!(
        r.layout,
        (form == InputForm::Matrix).then_some(MatrixLayout::Rows)
    );
    assert_eq!(
        r.quaternion_order,
        (form == InputForm::Quaternion).then_some(QuatOrder::Wxyz)
    );
    assert_eq!(
        r.unit,
        (form == InputForm::Rotvec).then_some(AngleUnit::Rad)
    );
    assert_eq!(r.given, Given::default());
    r
}

fn assert_close(got: EulerAngles, want: EulerAngles, tol: f64, what: &str) {
    for (g, w) in got.to_array().iter().zip(want.to_array()) {
        assert!((g - w).abs() <= tol, "{what}: got {got:?}, want {want:?}");
    }
}

#[test]
fn every_frame_matches_its_formula_on_matrices_quaternions_and_rotation_vectors() {
    let all = cases();
    assert_eq!(all.len(), 61);
    for c in &all {
        let what = format!("{} case {}", c.frame.name(), c.case);
        let m = reading(InputForm::Matrix, c.frame).convert(&c.m).unwrap();
        assert_close(m.pose, c.want, 1e-6, &format!("{what} matrix"));
        if c.frame == Frame::Synergynet {
            continue; // SynergyNet's P2sRt reads matrices; its quaternions are not its output.
        }
        // Column-major layout of the transposed values reads the same matrix.
        let mut t = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                t[3 * j + i] = c.m[3 * i + j];
            }
        }
        let mut cm = reading(InputForm::Matrix, c.frame);
        cm.layout = Some(MatrixLayout::Columns);
        assert_close(cm.convert(&t).unwrap().pose, c.want, 1e-6, &what);
        // ±q, both orders.
        for sign in [1.0, -1.0] {
            let q = c.q.map(|v| v * sign);
            let p = reading(InputForm::Quaternion, c.frame).convert(&q).unwrap();
            assert_close(p.pose, c.want, 1e-6, &format!("{what} q×{sign}"));
            let mut x = reading(InputForm::Quaternion, c.frame);
            x.quaternion_order = Some(QuatOrder::Xyzw);
            let p = x.convert(&[q[1], q[2], q[3], q[0]]).unwrap();
            assert_close(p.pose, c.want, 1e-6, &format!("{what} xyzw q×{sign}"));
        }
        let p = reading(InputForm::Rotvec, c.frame).convert(&c.rv).unwrap();
        assert_close(p.pose, c.want, 1e-6, &format!("{what} rotvec"));
        let mut d = reading(InputForm::Rotvec, c.frame);
        d.unit = Some(AngleUnit::Deg);
        let p = d.convert(&c.rv.map(f64::to_degrees)).unwrap();
        assert_close(p.pose, c.want, 1e-6, &format!("{what} rotvec in degrees"));
    }
}

#[test]
fn frame_matrices_match_the_script_and_the_nearest_triple_gives_the_label_back() {
    for c in cases().iter().filter(|c| c.case != 99) {
        let what = format!("{} case {}", c.frame.name(), c.case);
        // The frame's matrix of a label is the script's, written independently.
        let m = c.frame.matrix(&c.label);
        for i in 0..3 {
            for j in 0..3 {
                assert!((m[(i, j)] - c.m[3 * i + j]).abs() < 1e-12, "{what}: {m}");
            }
        }
        if c.frame == Frame::Synergynet {
            continue; // matrix2angle is no exact inverse of any product (docs/conventions.md).
        }
        // Within ±90° yaw the conversion returns the label; beyond, the other triple,
        // and the nearest of the two is the label.
        if c.label.yaw.abs() < 90.0 {
            assert_close(c.want, c.label, 1e-6, &what);
        } else {
            assert!((c.want.yaw.abs() - c.label.yaw.abs()).abs() > 1.0, "{what}");
        }
        assert_close(nearest_triple(&c.want, &c.label), c.label, 1e-6, &what);
    }
    // 6DRepNet's singular branch: roll 0, pitch from the second row.
    let lock = cases().into_iter().find(|c| c.case == 99).unwrap();
    assert_eq!(lock.want.roll, 0.0);
    assert!((lock.want.yaw - 90.0).abs() < 1e-9);
}

fn e2e(name: &str) -> String {
    dir().join("e2e").join(name).display().to_string()
}

fn expected(case: &str) -> f64 {
    let text = std::fs::read_to_string(dir().join("e2e/expected.csv")).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{case},")))
        .unwrap()
        .parse()
        .unwrap()
}

/// Runs eval on the e2e labels; `(code, stdout json or stderr)`.
fn eval(pred: &str, flags: &[&str]) -> (i32, String, String) {
    let labels = e2e("labels.csv");
    let pred = e2e(pred);
    let mut a = vec![
        "eval",
        "--labels",
        &labels,
        &pred,
        "--format",
        "json",
        "--bootstrap",
        "0",
    ];
    a.extend_from_slice(flags);
    run(&a)
}

fn mae(out: &str, key: &str) -> f64 {
    let v: serde_json::Value = serde_json::from_str(out).unwrap();
    v["models"][0][key]["mean"].as_f64().unwrap()
}

#[test]
fn each_family_gets_its_own_number_with_the_flags_and_a_refusal_without() {
    // (file, flags that reproduce, MAE key, the flag the refusal names)
    let table: [(&str, &[&str], &str, &str); 6] = [
        (
            "img2pose.csv",
            &["--frame", "img2pose"],
            "mae",
            "--frame img2pose",
        ),
        (
            "trinet.csv",
            &["--frame", "trinet", "--wrap", "6drepnet"],
            "mae_wrapped",
            "--frame trinet",
        ),
        (
            "synergynet.csv",
            &["--frame", "synergynet"],
            "mae",
            "--frame synergynet",
        ),
        (
            "sixd_colmajor.csv",
            &[
                "--layout", "columns", "--frame", "6drepnet", "--wrap", "6drepnet",
            ],
            "mae_wrapped",
            "--layout columns",
        ),
        (
            "quat_xyzw.csv",
            &[
                "--quat-order",
                "xyzw",
                "--frame",
                "6drepnet",
                "--wrap",
                "6drepnet",
            ],
            "mae_wrapped",
            "--quat-order xyzw",
        ),
        (
            "rotvec_deg.csv",
            &["--degrees", "--frame", "6drepnet", "--wrap", "6drepnet"],
            "mae_wrapped",
            "--degrees",
        ),
    ];
    for (file, flags, key, named) in table {
        let case = file.trim_end_matches(".csv");
        let (code, out, err) = eval(file, flags);
        assert_eq!(code, 0, "{file}: {err}");
        let got = mae(&out, key);
        assert!(
            (got - expected(case)).abs() < 1e-4,
            "{file}: {got} vs {}",
            expected(case)
        );
        let (code, _, err) = eval(file, &[]);
        assert_eq!(code, 2, "{file} without flags must be refused: {err}");
        assert!(err.contains(named), "{file}: {err}");
    }
    // A sign flip does not stand in for the frame: img2pose's rotation vectors with
    // --negate pitch (7.55° in the run) are refused too, naming the frame.
    let (code, _, err) = eval("img2pose.csv", &["--negate", "pitch"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--frame img2pose") && err.contains("leave out --negate"),
        "{err}"
    );
    // Labels and predictions in one file: refused naming both, scored once named.
    let (code, _, err) = eval("both.csv", &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("\"pitch\" (column 3)") && err.contains("\"pitch_pred\" (column 6)"),
        "{err}"
    );
    assert!(err.contains("--pred-column"), "{err}");
    let (code, out, err) = eval(
        "both.csv",
        &[
            "--pred-column",
            "yaw=yaw_pred",
            "--pred-column",
            "pitch=pitch_pred",
            "--pred-column",
            "roll=roll_pred",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!((mae(&out, "mae") - expected("both")).abs() < 1e-9);
}

#[test]
fn trinet_raw_vectors_give_trinet_s_maev_and_wrapped_mae() {
    // The form names its frame: no flag needed, nothing to refuse. MAEV compares the
    // columns of TriNet's own matrices (its W300_Get_MAE_NPY), in its frame.
    let (code, out, err) = eval(
        "trinet_vectors.csv",
        &["--wrap", "6drepnet", "--vectors", "columns"],
    );
    assert_eq!(code, 0, "{err}");
    assert!((mae(&out, "mae_wrapped") - expected("trinet_vectors")).abs() < 1e-4);
    assert!(
        (mae(&out, "maev") - expected("trinet_vectors_maev")).abs() < 1e-4,
        "{out}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let input = &v["settings"]["inputs"][0];
    assert_eq!(input["form"], "trinet-vectors");
    assert_eq!(input["frame"], "trinet");
}

#[test]
fn labels_beyond_the_frame_s_reach_are_reported_and_the_nearest_triple_scores_zero() {
    let labels = e2e("labels_far.csv");
    let pred = e2e("sixd_far.csv");
    let base = ["eval", "--labels", &labels, &pred, "--frame", "6drepnet"];
    let mut a = base.to_vec();
    a.extend_from_slice(&["--wrap", "6drepnet", "--format", "json", "--bootstrap", "0"]);
    let (code, out, err) = run(&a);
    assert_eq!(code, 0, "{err}");
    // 6DRepNet's own number (its test.py: wrapped), and the plain one.
    assert!((mae(&out, "mae_wrapped") - expected("sixd_far")).abs() < 1e-4);
    assert!((mae(&out, "mae") - expected("sixd_far_plain")).abs() < 1e-4);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let reach = &v["models"][0]["beyond_reach"];
    assert_eq!(reach["n"], 8);
    assert!(reach["geodesic_mean"].as_f64().unwrap() < 1e-6, "{reach}");
    assert!(reach["mae_nearest"].as_f64().unwrap() < 1e-6, "{reach}");
    // The table says so in words, naming the flag.
    let mut t = base.to_vec();
    t.extend_from_slice(&["--bootstrap", "0"]);
    let (code, table, err) = run(&t);
    assert_eq!(code, 0, "{err}");
    assert!(
        table.contains("8 scored label(s) have |yaw| > 90°") && table.contains("--triple nearest"),
        "{table}"
    );
    // --triple nearest: a perfect rotation scores 0 in every metric, two models paired.
    let two_a = format!("A={pred}");
    let two_b = format!("B={pred}");
    let (code, out, err) = run(&[
        "eval",
        "--labels",
        &labels,
        &two_a,
        &two_b,
        "--frame",
        "6drepnet",
        "--triple",
        "nearest",
        "--format",
        "json",
        "--bootstrap",
        "200",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["settings"]["triple"], "nearest");
    for m in v["models"].as_array().unwrap() {
        for axis in ["yaw", "pitch", "roll", "mean"] {
            // Zero to the float32 text the predictions were written in.
            assert!(m["mae"][axis].as_f64().unwrap() < 1e-6, "{m}");
            for k in 0..2 {
                assert!(m["ci95"][axis][k].as_f64().unwrap() < 1e-6, "{m}");
            }
        }
        assert!(m["geodesic"]["mean"].as_f64().unwrap() < 1e-6);
        for b in m["by_yaw_bin"].as_array().unwrap() {
            if b["n"].as_u64().unwrap() > 0 {
                assert!(b["mae"]["mean"].as_f64().unwrap() < 1e-6, "{b}");
            }
        }
        for w in m["accuracy"].as_array().unwrap() {
            assert_eq!(w["max_axis"], 1.0);
            assert_eq!(w["geodesic"], 1.0);
        }
    }
    let pair = &v["pairs"][0];
    assert!(pair["diff_mean_mae"].as_f64().unwrap().abs() < 1e-12);
}

#[test]
fn units_and_too_few_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let labels = tmp.path().join("gt.csv");
    std::fs::write(
        &labels,
        "image,yaw,pitch,roll\na,10,5,0\nb,-20,0,3\nc,170,0,0\n",
    )
    .unwrap();
    let labels = labels.display().to_string();
    // A rotation vector longer than π is refused, naming the unit flag.
    let rv = tmp.path().join("rv.csv");
    std::fs::write(&rv, "image,rx,ry,rz\na,5,10,0\nb,0,-20,3\nc,0,170,0\n").unwrap();
    let rv = rv.display().to_string();
    let (code, _, err) = run(&["eval", "--labels", &labels, &rv]);
    assert_eq!(code, 2);
    assert!(
        err.contains("more than π") && err.contains("--degrees"),
        "{err}"
    );
    // --radians is the predictions' unit: the labels (degrees, beyond ±π) stay as they are.
    let rr = tmp.path().join("rr.csv");
    std::fs::write(
        &rr,
        "image,rx,ry,rz\na,0.0872664626,0.1745329252,0\nb,0,-0.3490658504,0.05\nc,0,1,0\n",
    )
    .unwrap();
    let rr = rr.display().to_string();
    let (code, out, err) = run(&[
        "eval",
        "--labels",
        &labels,
        &rr,
        "--radians",
        "--format",
        "json",
        "--bootstrap",
        "0",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["settings"]["inputs"][0]["unit"], "rad");
    assert_eq!(v["settings"]["inputs"][0]["frame"], "release");
    // Three rows: too few to check the other readings; the report says which was used.
    let note = v["models"][0]["unchecked"].as_str().unwrap();
    assert!(
        note.contains("only 3 scored row(s)") && note.contains("release convention"),
        "{note}"
    );
    // A labels file in radians is refused naming its own flag, then read with it.
    let lr = tmp.path().join("gt_rad.csv");
    std::fs::write(
        &lr,
        "image,yaw,pitch,roll\na,0.1,0.2,0\nb,-0.3,0,0.1\nc,1,0,0\n",
    )
    .unwrap();
    let lr = lr.display().to_string();
    let ea = tmp.path().join("e.csv");
    std::fs::write(
        &ea,
        "image,yaw,pitch,roll\na,5.7,11.5,0\nb,-17,0,5.7\nc,57,0,0\n",
    )
    .unwrap();
    let ea = ea.display().to_string();
    let (code, _, err) = run(&["eval", "--labels", &lr, &ea]);
    assert_eq!(code, 2);
    assert!(err.contains("--labels-unit rad"), "{err}");
    let (code, _, err) = run(&["eval", "--labels", &lr, &ea, "--labels-unit", "rad"]);
    assert_eq!(code, 0, "{err}");
}
