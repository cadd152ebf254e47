//! The Rust port against OpenCV 4.10's own numbers (fixtures/pnp/make_reference.py).

use bengal_hp::pnp::{
    apply_fix, canonical_model, derive_pose, reprojection_rmse, rodrigues, rodrigues_inverse,
    rq_decomp3x3, solve_pnp_from_guess, DeriveOptions, DeriveStatus, Fix, Solver,
};
use bengal_hp::vocab::pose::{angular_distance, rx};
use bengal_hp::{Camera, EulerAngles};
use nalgebra::{Matrix3, Vector2, Vector3};

const SOLVEPNP: &str = include_str!("../../fixtures/pnp/solvepnp.csv");
const RODRIGUES: &str = include_str!("../../fixtures/pnp/rodrigues.csv");
const RQDECOMP: &str = include_str!("../../fixtures/pnp/rqdecomp.csv");
const EXCEPTIONS: &str = include_str!("../../fixtures/pnp/exceptions.txt");

/// One reference case of solvepnp.csv.
struct Case {
    line: usize,
    kind: String,
    width: u32,
    height: u32,
    noise: f64,
    points: [[f64; 2]; 6],
    rvec: Vector3<f64>,
    tvec: Vector3<f64>,
    raw: EulerAngles,
    fixed: EulerAngles,
    /// The pose the points were rendered from, as the paper's pipeline reports it.
    truth: EulerAngles,
    /// The rotation vector and translation the points were rendered from.
    true_rvec: Vector3<f64>,
    true_tvec: Vector3<f64>,
}

fn cases() -> Vec<Case> {
    let mut lines = SOLVEPNP.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "kind");
    lines
        .enumerate()
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            let v = |k: usize| -> f64 { f[k].parse().unwrap() };
            let points = std::array::from_fn(|j| [v(4 + 2 * j), v(5 + 2 * j)]);
            Case {
                line: i + 2,
                kind: f[0].to_string(),
                width: f[1].parse().unwrap(),
                height: f[2].parse().unwrap(),
                noise: v(3),
                points,
                rvec: Vector3::new(v(16), v(17), v(18)),
                tvec: Vector3::new(v(19), v(20), v(21)),
                raw: EulerAngles::new(v(22), v(23), v(24)),
                fixed: EulerAngles::new(v(25), v(26), v(27)),
                // Rendered as R = Rz(roll)·Ry(yaw)·Rx(pitch)·Rx(180°): what the pipeline
                // reports for it is the mirror-fixed decomposition of that matrix.
                truth: apply_fix(EulerAngles::new(v(28) + 180.0, v(29), v(30)), Fix::Mirror),
                true_rvec: rodrigues_inverse(
                    &(EulerAngles::new(v(28), v(29), v(30)).to_matrix() * rx(180.0)),
                ),
                true_tvec: Vector3::new(v(31), v(32), v(33)),
            }
        })
        .collect()
}

fn max_angle_diff(a: &EulerAngles, b: &EulerAngles) -> f64 {
    angular_distance(a.pitch, b.pitch)
        .max(angular_distance(a.yaw, b.yaw))
        .max(angular_distance(a.roll, b.roll))
}

/// Line numbers (in solvepnp.csv) of the listed, explained exceptions.
fn listed_exceptions() -> Vec<usize> {
    EXCEPTIONS
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn solvepnp_agrees_with_opencv() {
    let cases = cases();
    assert!(cases.len() >= 2000, "{} cases", cases.len());
    let listed = listed_exceptions();
    let opts = DeriveOptions::default();
    let mut agree = 0;
    let (mut worst_angle, mut worst_rvec) = (0.0f64, 0.0f64);
    let mut unexplained = Vec::new();
    for c in &cases {
        let d = derive_pose(&c.points, c.width, c.height, &opts)
            .unwrap_or_else(|e| panic!("line {}: {e}", c.line));
        let da = max_angle_diff(&d.raw, &c.raw).max(max_angle_diff(&d.angles, &c.fixed));
        let dr = (d.rvec - c.rvec).amax();
        let ok = da <= 0.01 && dr <= 1e-5;
        if ok {
            agree += 1;
            worst_angle = worst_angle.max(da);
            worst_rvec = worst_rvec.max(dr);
        } else if !listed.contains(&c.line) {
            unexplained.push(format!(
                "line {} ({}, noise {}): angles off by {da:.3e} deg, rvec by {dr:.3e}; ours {:?} tz {:.1} iters {}, opencv {:?} tz {:.1}",
                c.line, c.kind, c.noise, d.raw, d.tvec.z, d.iterations, c.raw, c.tvec.z
            ));
        }
    }
    let frac = agree as f64 / cases.len() as f64;
    eprintln!(
        "agreement: {agree}/{} = {:.4}%; largest differences among them: {worst_angle:.2e} deg, rvec {worst_rvec:.2e}",
        cases.len(),
        100.0 * frac
    );
    assert!(
        unexplained.is_empty(),
        "unlisted disagreements:\n{}",
        unexplained.join("\n")
    );
    assert!(frac >= 0.995, "only {:.3}% agree", 100.0 * frac);
}

#[test]
fn paper_fix_matches_reference_fixed_angles() {
    // The fixed columns were computed in Python from OpenCV's raw angles.
    for c in cases() {
        let f = apply_fix(c.raw, Fix::Mirror);
        assert!(max_angle_diff(&f, &c.fixed) < 1e-9, "line {}", c.line);
    }
}

#[test]
fn behind_camera_cases_are_flagged_and_robust_recovers_them() {
    let mut flagged = 0;
    let mut recovered = 0;
    let robust = DeriveOptions {
        solver: Solver::Robust,
        ..DeriveOptions::default()
    };
    for c in cases().iter().filter(|c| c.kind == "normal") {
        let d = derive_pose(&c.points, c.width, c.height, &DeriveOptions::default()).unwrap();
        assert_eq!(
            d.status == DeriveStatus::BehindCamera,
            c.tvec.z < 0.0,
            "line {}: flag must follow OpenCV's tz {}",
            c.line,
            c.tvec.z
        );
        if d.status != DeriveStatus::BehindCamera {
            continue;
        }
        flagged += 1;
        let r = derive_pose(&c.points, c.width, c.height, &robust).unwrap();
        assert_eq!(r.status, DeriveStatus::Ok, "line {}", c.line);
        // The robust solution is at least as good a fit as OpenCV's own refinement
        // started from the true pose (the in-front minimum near the truth).
        let image: Vec<Vector2<f64>> = c.points.iter().map(|p| Vector2::new(p[0], p[1])).collect();
        let cam = Camera::for_image(c.width, c.height);
        let model = canonical_model();
        let from_truth =
            solve_pnp_from_guess(&model, &image, &cam, &c.true_rvec, &c.true_tvec).unwrap();
        let truth_fit = reprojection_rmse(&model, &image, &from_truth.rvec, &from_truth.tvec, &cam);
        assert!(
            r.reproj_rmse_px <= truth_fit + 1e-6,
            "line {}: robust fit {} px, refinement from the truth {} px",
            c.line,
            r.reproj_rmse_px,
            truth_fit
        );
        // The points carry up to 3 px of noise on a face as small as 30 px, so the
        // recovered pose is judged against the rendered truth with a loose bound.
        let err = max_angle_diff(&r.angles, &c.truth);
        if err < 15.0 {
            recovered += 1;
        }
    }
    eprintln!("behind camera: {flagged}, recovered within 15 deg: {recovered}");
    assert!(flagged >= 50, "the trap should show up: {flagged}");
    assert!(
        recovered as f64 >= 0.9 * flagged as f64,
        "{recovered}/{flagged}"
    );
}

#[test]
fn robust_equals_faithful_when_faithful_is_in_front_on_clean_data() {
    for c in cases()
        .iter()
        .filter(|c| c.noise == 0.0 && c.kind == "normal")
        .take(300)
    {
        let f = derive_pose(&c.points, c.width, c.height, &DeriveOptions::default()).unwrap();
        let r = derive_pose(
            &c.points,
            c.width,
            c.height,
            &DeriveOptions {
                solver: Solver::Robust,
                ..DeriveOptions::default()
            },
        )
        .unwrap();
        assert_eq!(f.status, DeriveStatus::Ok, "line {}", c.line);
        assert!(
            max_angle_diff(&f.angles, &r.angles) < 1e-3,
            "line {}",
            c.line
        );
        // Noise-free points are rendered from the truth: both find it.
        assert!(
            max_angle_diff(&r.angles, &c.truth) < 1e-3,
            "line {}: {:?} vs {:?}",
            c.line,
            r.angles,
            c.truth
        );
    }
}

fn parse_row(l: &str) -> Vec<f64> {
    l.split(',').map(|x| x.parse().unwrap()).collect()
}

fn mat(v: &[f64]) -> Matrix3<f64> {
    Matrix3::from_row_slice(&v[..9])
}

#[test]
fn rodrigues_matches_opencv() {
    let mut n = 0;
    for l in RODRIGUES.lines().skip(1) {
        let (dir, rest) = l.split_once(',').unwrap();
        let v = parse_row(rest);
        match dir {
            "v2m" => {
                let m = rodrigues(&Vector3::new(v[0], v[1], v[2]));
                assert!((m - mat(&v[9..])).amax() < 1e-12, "{l}\n{m}");
            }
            "m2v" => {
                let r = rodrigues_inverse(&mat(&v));
                let want = Vector3::new(v[9], v[10], v[11]);
                assert!((r - want).amax() < 1e-9, "{l}\nours {r}");
            }
            _ => panic!("{dir}"),
        }
        n += 1;
    }
    assert!(n > 80);
}

#[test]
fn rq_decomp_matches_opencv() {
    let mut n = 0;
    for l in RQDECOMP.lines().skip(1) {
        let v = parse_row(l);
        let res = rq_decomp3x3(&mat(&v));
        let scale = mat(&v).amax().max(1.0);
        assert!(
            (res.r - mat(&v[9..])).amax() < 1e-9 * scale,
            "{l}\nR {}",
            res.r
        );
        assert!((res.q - mat(&v[18..])).amax() < 1e-9, "{l}\nQ {}", res.q);
        let want = EulerAngles::new(v[27], v[28], v[29]);
        assert!(
            max_angle_diff(&res.angles, &want) < 1e-7,
            "{l}\n{:?}",
            res.angles
        );
        n += 1;
    }
    assert!(n > 100);
}

#[test]
fn euler_matrix_euler_round_trip() {
    // Inside the principal ranges, RQDecomp3x3 inverts Rz·Ry·Rx exactly.
    for p in (-170..=170).step_by(17) {
        for y in (-85..=85).step_by(17) {
            for r in (-170..=170).step_by(34) {
                let e = EulerAngles::new(p as f64 + 0.5, y as f64 + 0.25, r as f64 - 0.5);
                let back = rq_decomp3x3(&e.to_matrix()).angles;
                assert!(max_angle_diff(&e, &back) < 1e-9, "{e:?} -> {back:?}");
            }
        }
    }
}

#[test]
fn rq_angles_rebuild_the_matrix_for_solvepnp_outputs() {
    // A checked fact of the pipeline: M = Rz(roll)·Ry(yaw)·Rx(pitch) for the raw angles.
    for c in cases().iter().take(300) {
        let m = rodrigues(&c.rvec);
        let e = rq_decomp3x3(&m).angles;
        assert!((e.to_matrix() - m).amax() < 1e-9, "line {}", c.line);
    }
}

#[test]
fn canonical_model_is_the_papers() {
    let m = canonical_model();
    assert_eq!(m[1], Vector3::new(0.0, -330.0, -65.0));
    assert_eq!(m[5], Vector3::new(150.0, -150.0, -125.0));
}
