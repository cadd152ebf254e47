//! Who reads an `.npz`: the survey's reader (`read_npz_headers`: the `zip`
//! crate's archive, stored members read through so that the crate checks their
//! CRC, and the reader of numpy's own header spelling) against the crates alone
//! (the `zip` crate's archive, every member read to its end, and ndarray-npy's
//! general header parser), on every annotation file of a release, held in
//! memory first, one thread. Both use the same zip layer, so the ratio is the
//! header layer's. The annotation read (`read_npz`: the zip crate, then every
//! array's values) is timed beside them for scale. The figures decide the owner
//! of each npz layer (docs/benchmarks.md, "Who reads an npz").
//!
//! `cargo bench --bench npz -- RELEASE [--passes N]`

use std::io::{Cursor, Read};
use std::time::Instant;

use bengal_hp::release::npz::{read_npz, read_npz_headers};
use bengal_hp::release::Release;
use bengal_hp::Split;

/// The survey keeps the values of arrays of at most this many elements (a box).
const VALUES_UP_TO: usize = 4;
const LIMIT: u64 = 64 << 20;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args
        .iter()
        .find(|a| !a.starts_with("--") && a.parse::<usize>().is_err())
    else {
        eprintln!("usage: cargo bench --bench npz -- RELEASE [--passes N]");
        return;
    };
    let passes: usize = args
        .iter()
        .position(|a| a == "--passes")
        .and_then(|i| args.get(i + 1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(5);
    let release = Release::open(path).expect("open release");
    let files: Vec<Vec<u8>> = Split::ALL
        .iter()
        .flat_map(|&s| {
            let release = &release;
            release.files(s).npz.iter().map(move |n| {
                release
                    .read(&release.npz_path(s, n))
                    .expect("read")
                    .to_vec()
            })
        })
        .collect();
    let bytes: usize = files.iter().map(Vec::len).sum();
    println!(
        "{} annotation files, {:.1} MB in memory, {passes} passes each, one thread",
        files.len(),
        bytes as f64 / 1e6
    );

    // The two survey readers must agree before they are timed.
    let mut members = 0usize;
    for (i, b) in files.iter().enumerate() {
        let ours = read_npz_headers("bench.npz", b, LIMIT, VALUES_UP_TO).expect("ours");
        let theirs = crates_headers(b);
        assert_eq!(ours.len(), theirs.len(), "file {i}: member counts differ");
        for (a, (name, dtype, shape)) in ours.iter().zip(&theirs) {
            assert_eq!((&a.name, &a.shape), (name, shape), "file {i}");
            assert!(
                dtype.contains(a.dtype.as_str()),
                "file {i}: {dtype} vs {}",
                a.dtype
            );
        }
        members += ours.len();
    }
    println!("both survey readers agree on all {members} members' names, dtypes and shapes");

    let ours = time(passes, || {
        files
            .iter()
            .map(|b| {
                read_npz_headers("bench.npz", b, LIMIT, VALUES_UP_TO)
                    .expect("ours")
                    .len()
            })
            .sum()
    });
    let crates = time(passes, || {
        files.iter().map(|b| crates_headers(b).len()).sum()
    });
    let annotations = time(passes, || {
        files
            .iter()
            .map(|b| read_npz("bench.npz", b, LIMIT).expect("read_npz").len())
            .sum()
    });
    let per_file = |s: f64| s / files.len() as f64 * 1e6;
    println!("| reader | best s | median s | per file µs (median) |");
    println!("|---|---|---|---|");
    for (name, (best, median)) in [
        (
            "survey (`read_npz_headers`: zip crate + own header reader)",
            ours,
        ),
        (
            "survey, the crates alone (zip crate + ndarray-npy header)",
            crates,
        ),
        (
            "annotation read (`read_npz`: zip crate, values)",
            annotations,
        ),
    ] {
        println!(
            "| {name} | {best:.4} | {median:.4} | {:.2} |",
            per_file(median)
        );
    }
    println!(
        "crates alone / survey reader: {:.2}x best, {:.2}x median",
        crates.0 / ours.0,
        crates.1 / ours.1
    );
}

/// Every member's name, type descriptor and shape, by the crates alone.
fn crates_headers(b: &[u8]) -> Vec<(String, String, Vec<usize>)> {
    let mut zip = zip::ZipArchive::new(Cursor::new(b)).expect("zip");
    let mut out = Vec::with_capacity(zip.len());
    let mut data = Vec::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).expect("member");
        let raw = String::from_utf8_lossy(f.name_raw()).into_owned();
        let name = raw.trim_end_matches(".npy").to_string();
        data.clear();
        f.read_to_end(&mut data).expect("member read");
        let header =
            ndarray_npy::npy::header::Header::from_reader(&mut Cursor::new(&data)).expect("header");
        out.push((name, header.type_descriptor.to_string(), header.shape));
    }
    out
}

/// Best and median seconds of `passes` runs of `f` (its result kept alive).
fn time(passes: usize, f: impl Fn() -> usize) -> (f64, f64) {
    let mut secs: Vec<f64> = (0..passes)
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(f());
            start.elapsed().as_secs_f64()
        })
        .collect();
    secs.sort_by(f64::total_cmp);
    (secs[0], secs[secs.len() / 2])
}
