//! The physical floor of `verify --deep`: read and decode every JPEG of a release
//! once, with the decoder verify uses (zune-jpeg, strict), on all cores, and
//! nothing else.
//!
//! `cargo bench --bench decode_floor -- RELEASE`

use std::time::Instant;

use bengal_hp::release::Release;
use bengal_hp::verify::scan::jpeg_strict_decode;
use bengal_hp::Split;
use rayon::prelude::*;

fn main() {
    let Some(path) = std::env::args().skip(1).find(|a| !a.starts_with("--")) else {
        eprintln!("usage: cargo bench --bench decode_floor -- RELEASE");
        return;
    };
    let release = Release::open(&path).expect("open release");
    let jobs: Vec<(Split, &String)> = Split::ALL
        .iter()
        .flat_map(|&s| release.files(s).images.iter().map(move |i| (s, i)))
        .collect();
    let start = Instant::now();
    let pixels: u64 = jobs
        .par_iter()
        .map(|(s, name)| {
            let bytes = release.read(&release.image_path(*s, name)).expect("read");
            jpeg_strict_decode(&bytes)
                .map(|img| u64::from(img.width()) * u64::from(img.height()))
                .unwrap_or(0)
        })
        .sum();
    let secs = start.elapsed().as_secs_f64();
    println!(
        "decode floor: {} images, {:.2} gigapixels, {secs:.3} s on {} threads",
        jobs.len(),
        pixels as f64 / 1e9,
        rayon::current_num_threads()
    );
}
