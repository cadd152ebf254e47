//! Solves per second on one thread for the whole Stage 1 chain (solvePnP iterative +
//! Rodrigues + RQDecomp3x3 + fix) over the OpenCV reference inputs.
//!
//! Run: `cargo bench --bench pnp` (release build). Compare with
//! `python3 benches/pnp_opencv.py`, which times the OpenCV call chain on the same inputs.

use std::hint::black_box;
use std::time::Instant;

use bengal_hp::pnp::{derive_pose, DeriveOptions, Solver};

const SOLVEPNP: &str = include_str!("../fixtures/pnp/solvepnp.csv");

fn inputs() -> Vec<([[f64; 2]; 6], u32, u32)> {
    SOLVEPNP
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = |k: usize| -> f64 { f[k].parse().expect("number") };
            (
                std::array::from_fn(|j| [v(4 + 2 * j), v(5 + 2 * j)]),
                f[1].parse().expect("width"),
                f[2].parse().expect("height"),
            )
        })
        .collect()
}

fn time(label: &str, cases: &[([[f64; 2]; 6], u32, u32)], opts: &DeriveOptions, min_secs: f64) {
    // Warm up once over all cases.
    for (p, w, h) in cases {
        black_box(derive_pose(p, *w, *h, opts).ok());
    }
    let start = Instant::now();
    let mut n = 0usize;
    while start.elapsed().as_secs_f64() < min_secs {
        for (p, w, h) in cases {
            black_box(derive_pose(black_box(p), *w, *h, opts).ok());
        }
        n += cases.len();
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{label}: {n} solves in {secs:.3} s = {:.0} solves/s, {:.2} us per solve (1 thread)",
        n as f64 / secs,
        1e6 * secs / n as f64
    );
}

fn main() {
    let cases = inputs();
    println!(
        "{} reference inputs (fixtures/pnp/solvepnp.csv)",
        cases.len()
    );
    time(
        "faithful (OpenCV 4.x SOLVEPNP_ITERATIVE + Rodrigues + RQDecomp3x3)",
        &cases,
        &DeriveOptions::default(),
        3.0,
    );
    let robust = DeriveOptions {
        solver: Solver::Robust,
        ..DeriveOptions::default()
    };
    time("robust (10 starts)", &cases, &robust, 2.0);
}
