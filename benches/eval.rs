//! Wall time of `eval`: 3 models × 2,400 test images × 1,000 bootstrap resamples.
//!
//! Run: `cargo bench --bench eval` (release profile). Prints the time to parse the three
//! prediction CSVs and the time of `evaluate` (image and uploader bootstrap), best and
//! median of several runs. `evaluate` computes every metric (MAE, wrapped MAE, geodesic,
//! MAEV per vector, per-axis median and standard deviation, accuracy within the default
//! thresholds, |yaw| bins, per-image curves); the budget is 1 s per evaluation, and the
//! bench exits 1 when the median exceeds it. A third case gives the same three models as
//! rotation matrices (`r11` … `r33`, the release's frame) read without `--frame`, so the
//! reading check (every frame, the transposed layout) runs inside `evaluate` too.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use bengal_hp::commands::eval::{self, Cluster, EvalOptions, Label, Predictions, SplitSel, Wrap};
use bengal_hp::{EulerAngles, Split};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

const IMAGES: usize = 2400;
const MODELS: usize = 3;
const RUNS: usize = 7;

fn data() -> (Vec<Label>, Vec<String>, Vec<String>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2400);
    let labels: Vec<Label> = (0..IMAGES)
        .map(|i| Label {
            image: format!("Uploader{}_{i:04}_0.jpg", i % 275),
            split: Split::Test,
            pose: EulerAngles::new(
                rng.random_range(-40.0..40.0),
                rng.random_range(-90.0..90.0),
                rng.random_range(-30.0..30.0),
            ),
            uploader: Some(format!("Uploader{}", i % 275)),
        })
        .collect();
    let mut matrices = Vec::new();
    let csvs = (0..MODELS)
        .map(|m| {
            let noise =
                Normal::new(0.0, 3.0 + 2.0 * m as f64).unwrap_or(Normal::new(0.0, 1.0).unwrap());
            let mut s = String::from("image,yaw,pitch,roll\n");
            let mut r = String::from("image,r11,r12,r13,r21,r22,r23,r31,r32,r33\n");
            for l in &labels {
                let p = l.pose;
                let q = EulerAngles::new(
                    p.pitch + noise.sample(&mut rng),
                    p.yaw + noise.sample(&mut rng),
                    p.roll + noise.sample(&mut rng),
                );
                let _ = writeln!(s, "test/{},{},{},{}", l.image, q.yaw, q.pitch, q.roll);
                let m = q.to_matrix();
                let _ = write!(r, "test/{}", l.image);
                for i in 0..3 {
                    for j in 0..3 {
                        let _ = write!(r, ",{}", m[(i, j)]);
                    }
                }
                r.push('\n');
            }
            matrices.push(r);
            s
        })
        .collect();
    (labels, csvs, matrices)
}

fn stats(mut t: Vec<Duration>) -> String {
    t.sort();
    format!(
        "best {:.1} ms, median {:.1} ms",
        t[0].as_secs_f64() * 1e3,
        t[t.len() / 2].as_secs_f64() * 1e3
    )
}

fn main() {
    let (labels, csvs, matrices) = data();
    let opts = EvalOptions {
        bootstrap: 1000,
        seed: 1,
        wrap: Wrap::SixDRepNet,
        ..Default::default()
    };
    let mut parse_t = Vec::new();
    let mut models: Vec<(String, Predictions)> = Vec::new();
    for _ in 0..RUNS {
        let t = Instant::now();
        models = csvs
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let p = eval::parse_predictions(c.as_bytes(), &format!("m{i}.csv"), &opts)
                    .expect("parse");
                (format!("m{i}"), p)
            })
            .collect();
        parse_t.push(t.elapsed());
    }
    println!("parse {MODELS} CSVs of {IMAGES} rows: {}", stats(parse_t));
    for cluster in [Cluster::Image, Cluster::Uploader] {
        let o = EvalOptions {
            cluster,
            ..opts.clone()
        };
        let mut t_eval = Vec::new();
        let mut report = None;
        for _ in 0..RUNS {
            let t = Instant::now();
            report = Some(eval::evaluate(&labels, SplitSel::Test, &models, &o).expect("evaluate"));
            t_eval.push(t.elapsed());
        }
        let r = report.expect("ran");
        let median = {
            let mut t = t_eval.clone();
            t.sort();
            t[t.len() / 2]
        };
        println!(
            "evaluate {MODELS} models x {IMAGES} images x {} resamples (cluster {}): {}  [{} threads; m0 MAE {:.3}, CI {:.3}..{:.3}]",
            o.bootstrap,
            cluster.name(),
            stats(t_eval),
            rayon::current_num_threads(),
            r.models[0].mae.mean,
            r.models[0].ci95.mean[0],
            r.models[0].ci95.mean[1],
        );
        let m = &r.models[0];
        println!(
            "  {}: MAEV {:.3} ({:.3}, {:.3}, {:.3}); median |yaw err| {:.3}, std {:.3}; within 10° (max axis) {:.1}%, (geodesic) {:.1}%",
            m.name,
            m.maev.mean,
            m.maev.v1,
            m.maev.v2,
            m.maev.v3,
            m.abs_error.median.yaw,
            m.abs_error.std.yaw,
            100.0 * m.accuracy[1].max_axis,
            100.0 * m.accuracy[1].geodesic,
        );
        if median > Duration::from_secs(1) {
            eprintln!("over budget: median {median:?} > 1 s");
            std::process::exit(1);
        }
    }
    let matrix_models: Vec<(String, Predictions)> = matrices
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let p = eval::parse_predictions(c.as_bytes(), &format!("r{i}.csv"), &opts)
                .expect("parse matrices");
            (format!("r{i}"), p)
        })
        .collect();
    let mut t_eval = Vec::new();
    let mut report = None;
    for _ in 0..RUNS {
        let t = Instant::now();
        report =
            Some(eval::evaluate(&labels, SplitSel::Test, &matrix_models, &opts).expect("evaluate"));
        t_eval.push(t.elapsed());
    }
    let r = report.expect("ran");
    let median = {
        let mut t = t_eval.clone();
        t.sort();
        t[t.len() / 2]
    };
    println!(
        "evaluate {MODELS} matrix models x {IMAGES} images x {} resamples, reading check included: {}  [r0 MAE {:.3}]",
        opts.bootstrap,
        stats(t_eval),
        r.models[0].mae.mean,
    );
    if median > Duration::from_secs(1) {
        eprintln!("over budget: median {median:?} > 1 s");
        std::process::exit(1);
    }
}
