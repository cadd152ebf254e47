//! `eval --frame`: each family's Euler conversion against the values
//! fixtures/eval/frames/make_frames.py computed with NumPy/SciPy from the formula it writes
//! down (near gimbal lock, full-range labels, ±q quaternions, both quaternion orders), and
//! the prediction files of fixtures/eval/frames/e2e/ scored by the binary: each gives the
//! number its family's own script prints with the flags docs/metrics.md names, and exits 2
//! naming the flag without them.

use std::path::PathBuf;

use bengal_hp::eval::rotation::{nearest_triple, Given, Reading};
use bengal_hp::eval::{Frame, InputForm, MatrixLayout, QuatOrder};
use bengal_hp::schema::AngleUnit;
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
    Reading {
        form,
        frame,
        layout: (form == InputForm::Matrix).then_some(MatrixLayout::Rows),
        quaternion_order: (form == InputForm::Quaternion).then_some(QuatOrder::Wxyz),
        unit: (form == InputForm::Rotvec).then_some(AngleUnit::Rad),
        given: Given::default(),
    }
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
        ("img2pose.csv", &["--frame", "img2pose"], "mae", "--frame img2pose"),
        ("trinet.csv", &["--frame", "trinet", "--wrap", "6drepnet"], "mae_wrapped", "--frame trinet"),
        ("synergynet.csv", &["--frame", "synergynet"], "mae", "--frame synergynet"),
        (
            "sixd_colmajor.csv",
            &["--layout", "columns", "--frame", "6drepnet", "--wrap", "6drepnet"],
            "mae_wrapped",
            "--layout columns",
        ),
        (
            "quat_xyzw.csv",
            &["--quat-order", "xyzw", "--frame", "6drepnet", "--wrap", "6drepnet"],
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
        assert!((got - expected(case)).abs() < 1e-4, "{file}: {got} vs {}", expected(case));
        let (code, _, err) = eval(file, &[]);
        assert_eq!(code, 2, "{file} without flags must be refused: {err}");
        assert!(err.contains(named), "{file}: {err}");
    }
    // Labels and predictions in one file: refused naming both, scored once named.
    let (code, _, err) = eval("both.csv", &[]);
    assert_eq!(code, 2);
    assert!(err.contains("\"pitch\" (column 3)") && err.contains("\"pitch_pred\" (column 6)"), "{err}");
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
