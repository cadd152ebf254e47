//! Images and rows under the default limits (issue 26): a PNG bomb (a small
//! file whose pixels decode to the largest image the pixel bound allows) and
//! a 5 KB JPEG whose header claims 8192 × 8192, through `show` and
//! `verify --deep`, each run by [`crate::hostile_resources::measured`] (the
//! child's peak RSS, CPU seconds, killed after 60 s) and bounded under the
//! promise of docs/robustness.md (400 MB, 60 s) or refused. And prediction
//! and `--labels` files of many rows, bounded by `--max-csv-rows` as metadata is.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::hostile_resources::{measured, Measured};
use crate::support::*;

/// The promise of docs/robustness.md, in KiB of peak RSS.
const PROMISE_KIB: i64 = 400 * 1000 * 1000 / 1024;
const TIMEOUT: Duration = Duration::from_secs(60);

/// Train images of the mini release the attacks replace.
const VICTIMS: [&str; 4] = [
    "Ashik_Karim_(cropped)_0.jpg",
    "Baul_singer_of_Shantiniketan_-_baul_singer_(50)_0.jpg",
    "Biplob_Majumder_(cropped)_0.jpg",
    "Boy_at_Rajshahi_(2010)_0.jpg",
];

fn run(what: &str, a: &[&str], threads: usize) -> Measured {
    let args: Vec<String> = a.iter().map(|s| s.to_string()).collect();
    let m = measured(&args, threads, TIMEOUT);
    eprintln!(
        "{what}: exit {:?}, peak RSS {} KiB, {:.2} CPU-s; stderr: {}",
        m.code,
        m.peak_rss_kib,
        m.cpu_s,
        m.stderr.lines().take(3).collect::<Vec<_>>().join(" | ")
    );
    assert!(
        m.peak_rss_kib < PROMISE_KIB,
        "{what}: peak RSS {} KiB over the promise",
        m.peak_rss_kib
    );
    assert!(m.cpu_s < 60.0, "{what}: {} CPU-s", m.cpu_s);
    assert!(matches!(m.code, Some(0..=2)), "{what}: exit {:?}", m.code);
    m
}

/// A PNG of `side` × `side` 16-bit RGBA zeros (8 bytes a pixel decoded),
/// compressed as hard as the encoder can.
fn png_bomb(side: u32) -> Vec<u8> {
    use image::ImageEncoder;
    let pixels = vec![0u8; side as usize * side as usize * 8];
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::NoFilter,
    )
    .write_image(&pixels, side, side, image::ExtendedColorType::Rgba16)
    .unwrap();
    out
}

/// The mini release's first train image with its frame header (SOF0) saying
/// `side` × `side`: a few KB whose header claims a huge image.
fn jpeg_claiming(side: u16) -> Vec<u8> {
    let path = mini()
        .join("train/images_train")
        .join("Ashik_Karim_(cropped)_0.jpg");
    let mut bytes = std::fs::read(path).unwrap();
    let sof = bytes
        .windows(2)
        .position(|w| w == [0xFF, 0xC0])
        .expect("a baseline JPEG");
    // FF C0, length (2), precision (1), height (2), width (2).
    bytes[sof + 5..sof + 7].copy_from_slice(&side.to_be_bytes());
    bytes[sof + 7..sof + 9].copy_from_slice(&side.to_be_bytes());
    bytes
}

fn release_with(dir: &Path, image: &[u8], count: usize) -> PathBuf {
    let root = mini_copy(dir);
    for name in &VICTIMS[..count] {
        std::fs::write(root.join("train/images_train").join(name), image).unwrap();
    }
    root
}

#[test]
fn a_png_bomb_at_the_pixel_bound_decodes_within_the_promise_and_one_past_it_is_refused() {
    // 4096² = 16 Mi pixels, the default bound: 128 MiB of 16-bit RGBA from
    // a file of a few hundred KB.
    let bomb = png_bomb(4096);
    eprintln!("PNG bomb: {} bytes", bomb.len());
    assert!(bomb.len() < 600 * 1024, "{}", bomb.len());
    let tmp = tempfile::tempdir().unwrap();
    let root = release_with(tmp.path(), &bomb, 1);
    let out = tmp.path().join("show.png");
    let m = run(
        "show, a 4096² PNG bomb",
        &["show", s(&root), VICTIMS[0], "--out", s(&out)],
        2,
    );
    assert_eq!(m.code, Some(0), "{}", m.stderr);
    let drawn = image::open(&out).unwrap();
    assert_eq!((drawn.width(), drawn.height()), (4096, 4096));
    // Four bombs, eight threads: the decodes share the run's budget (each is
    // estimated at 192 MiB, over the 128 MiB budget, so each runs alone).
    let four = tempfile::tempdir().unwrap();
    let root = release_with(four.path(), &bomb, 4);
    let m = run(
        "verify --deep, four 4096² PNG bombs, 8 threads",
        &["verify", s(&root), "--deep", "--format", "json"],
        8,
    );
    // The content is PNG under a .jpg name: verify says so and fails.
    assert_eq!(m.code, Some(1), "{}", m.stderr);
    assert!(m.stdout.contains("content is Png"), "{}", m.stdout);

    // One pixel row more than the bound: refused from the header.
    let past = png_bomb(4097);
    let tmp = tempfile::tempdir().unwrap();
    let root = release_with(tmp.path(), &past, 1);
    let out = tmp.path().join("show.png");
    let m = run(
        "show, a 4097² PNG bomb",
        &["show", s(&root), VICTIMS[0], "--out", s(&out)],
        2,
    );
    assert_ne!(m.code, Some(0));
    assert!(
        m.stderr
            .contains("4097×4097 = 16785409 pixels, more than the limit of 16777216")
            && m.stderr.contains("--max-image-pixels"),
        "{}",
        m.stderr
    );
    assert!(!out.exists());
}

#[test]
fn a_5_kb_jpeg_claiming_8192_squared_is_refused_from_its_header() {
    let claim = jpeg_claiming(8192);
    assert!(claim.len() < 64 * 1024, "{}", claim.len());
    let tmp = tempfile::tempdir().unwrap();
    let root = release_with(tmp.path(), &claim, 4);
    let out = tmp.path().join("show.png");
    let m = run(
        "show, a JPEG claiming 8192²",
        &["show", s(&root), VICTIMS[0], "--out", s(&out)],
        2,
    );
    assert_ne!(m.code, Some(0));
    assert!(
        m.stderr.contains("8192×8192 = 67108864 pixels") && m.stderr.contains("--max-image-pixels"),
        "{}",
        m.stderr
    );
    assert!(!out.exists());
    let m = run(
        "verify --deep, four JPEGs claiming 8192², 8 threads",
        &["verify", s(&root), "--deep", "--format", "json"],
        8,
    );
    assert_eq!(m.code, Some(1), "{}", m.stderr);
    assert!(
        m.stdout
            .contains("8192×8192 = 67108864 pixels, more than the decode limit"),
        "{}",
        m.stdout
    );
}

#[test]
fn a_jpeg_claiming_4096_squared_over_5_kb_of_scan_is_bounded() {
    // Inside the pixel bound: the decoders run out of scan data. `show`'s
    // lenient decoder may fill the rest; `verify --deep`'s strict one fails.
    let claim = jpeg_claiming(4096);
    let tmp = tempfile::tempdir().unwrap();
    let root = release_with(tmp.path(), &claim, 4);
    let out = tmp.path().join("show.png");
    run(
        "show, a JPEG claiming 4096²",
        &["show", s(&root), VICTIMS[0], "--out", s(&out)],
        2,
    );
    let m = run(
        "verify --deep, four JPEGs claiming 4096², 8 threads",
        &["verify", s(&root), "--deep", "--format", "json"],
        8,
    );
    // The declared size differs from the annotation's image size, or the
    // strict decoder fails: either way verify fails, naming the file.
    assert_eq!(m.code, Some(1), "{}", m.stderr);
    assert!(m.stdout.contains(VICTIMS[0]), "{}", m.stdout);
}

/// A predictions (or labels) CSV of `rows` rows, `img{i}.jpg,1,2,3`.
fn many_rows(path: &Path, rows: usize) {
    use std::io::Write;
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(f, "image,yaw,pitch,roll").unwrap();
    for i in 0..rows {
        writeln!(f, "img{i}.jpg,10,20,30").unwrap();
    }
}

#[test]
fn predictions_and_labels_files_are_bounded_in_rows_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    // 2 M short rows (about 40 MB): the row after the 200,000th is refused.
    let big = tmp.path().join("big.csv");
    many_rows(&big, 2_000_000);
    let small = tmp.path().join("small.csv");
    many_rows(&small, 3);
    let m = run(
        "eval, 2 M prediction rows",
        &["eval", s(&mini()), s(&big), "--format", "json"],
        2,
    );
    assert_eq!(m.code, Some(2), "{}", m.stderr);
    assert!(
        m.stderr
            .contains("big.csv:200002: 200001 rows or more, more than the limit of 200000")
            && m.stderr.contains("--max-csv-rows"),
        "{}",
        m.stderr
    );
    let m = run(
        "eval --labels, 2 M label rows",
        &["eval", "--labels", s(&big), s(&small), "--format", "json"],
        2,
    );
    assert_eq!(m.code, Some(2), "{}", m.stderr);
    assert!(
        m.stderr
            .contains("big.csv:200002: 200001 rows or more, more than the limit of 200000")
            && m.stderr.contains("--max-csv-rows"),
        "{}",
        m.stderr
    );
    // The flag sets the bound for both files: 3 label rows pass under 3,
    // a predictions file of 4 rows is refused on its fifth line, and passes
    // under 4 (against labels of the same 4 rows: a perfect model).
    let four = tmp.path().join("four.csv");
    many_rows(&four, 4);
    let m = run(
        "eval --labels, --max-csv-rows 3",
        &[
            "eval",
            "--labels",
            s(&small),
            s(&four),
            "--max-csv-rows",
            "3",
            "--format",
            "json",
        ],
        2,
    );
    assert_eq!(m.code, Some(2), "{}", m.stderr);
    assert!(
        m.stderr
            .contains("four.csv:5: 4 rows or more, more than the limit of 3"),
        "{}",
        m.stderr
    );
    let m = run(
        "eval --labels, --max-csv-rows 4",
        &[
            "eval",
            "--labels",
            s(&four),
            s(&four),
            "--max-csv-rows",
            "4",
            "--format",
            "json",
        ],
        2,
    );
    assert_eq!(m.code, Some(0), "{}", m.stderr);
    assert!(m.stdout.contains("\"n\": 4"), "{}", m.stdout);
}
