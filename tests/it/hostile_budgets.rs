//! Run-wide budgets (issue 26): the 400 MB / 60 s promise under the
//! default limits. Each attack is built at test time, run by
//! [`crate::hostile_resources::measured`] (peak RSS from `wait4`, CPU seconds,
//! killed after 60 s) with the default limits, and its figures printed before
//! anything is asserted (`BENGAL_HP_MEASURE_BIN=old-binary` measures another
//! build on the same inputs).
#![cfg(unix)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::hostile_resources::{measured, Measured};
use crate::support::*;

/// The promise of docs/robustness.md, in KiB of peak RSS.
const PROMISE_KIB: i64 = 400 * 1000 * 1000 / 1024;
const TIMEOUT: Duration = Duration::from_secs(60);

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn report(what: &str, m: &Measured) {
    eprintln!(
        "{what}: exit {:?}, peak RSS {} KiB, {:.2} CPU-s; stderr: {}",
        m.code,
        m.peak_rss_kib,
        m.cpu_s,
        m.stderr.lines().take(3).collect::<Vec<_>>().join(" | ")
    );
}

fn bounded(what: &str, m: &Measured) {
    report(what, m);
    assert!(
        m.peak_rss_kib < PROMISE_KIB,
        "{what}: peak RSS {} KiB over the promise",
        m.peak_rss_kib
    );
    assert!(m.cpu_s < 60.0, "{what}: {} CPU-s", m.cpu_s);
    assert!(matches!(m.code, Some(0..=2)), "{what}: exit {:?}", m.code);
}

/// Zips `root` with every entry under `Bengal-HP_RU/`, each compressed with
/// `method` at `level`.
fn zip_with(root: &Path, zip_path: &Path, method: zip::CompressionMethod, level: Option<i64>) {
    let mut files = Vec::new();
    walk(root, &mut files);
    let mut z = zip::ZipWriter::new(std::fs::File::create(zip_path).unwrap());
    for p in files {
        let rel = p
            .strip_prefix(root)
            .unwrap()
            .to_str()
            .unwrap()
            .replace('\\', "/");
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .compression_level(level)
            .large_file(true);
        z.start_file(format!("Bengal-HP_RU/{rel}"), opts).unwrap();
        z.write_all(&std::fs::read(&p).unwrap()).unwrap();
    }
    z.finish().unwrap();
    keep(zip_path);
}

/// Zips `root` with every entry under `Bengal-HP_RU/` as one and the same
/// PPMd stream at `level` (the first file's bytes, compressed once), copied
/// raw under each name. The attack is the model each entry declares, which
/// the reader refuses before decoding anything; setting up level 9's
/// 256 MiB model once per entry (149) made this fixture 24 of the test's
/// 26 s.
fn zip_one_ppmd_stream(root: &Path, zip_path: &Path, level: i64) {
    let mut files = Vec::new();
    walk(root, &mut files);
    let first = std::fs::read(&files[0]).unwrap();
    let stream = extra_member_at("stream", &first, zip::CompressionMethod::PPMD, Some(level));
    let mut one = zip::ZipArchive::new(std::io::Cursor::new(stream)).unwrap();
    let mut z = zip::ZipWriter::new(std::fs::File::create(zip_path).unwrap());
    for p in files {
        let rel = p
            .strip_prefix(root)
            .unwrap()
            .to_str()
            .unwrap()
            .replace('\\', "/");
        z.raw_copy_file_rename(one.by_index_raw(0).unwrap(), format!("Bengal-HP_RU/{rel}"))
            .unwrap();
    }
    z.finish().unwrap();
    keep(zip_path);
}

/// Copies an attack into `BENGAL_HP_KEEP_ATTACKS` when set (to measure it by hand).
fn keep(p: &Path) {
    if let Some(dir) = std::env::var_os("BENGAL_HP_KEEP_ATTACKS") {
        std::fs::copy(p, Path::new(&dir).join(p.file_name().unwrap())).unwrap();
    }
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    for p in v {
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn npz_files(root: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for split in ["train/npz_train", "test/npz_test"] {
        walk(&root.join(split), &mut v);
    }
    v.retain(|p| p.extension().is_some_and(|e| e == "npz"));
    v
}

/// The `.npy` bytes of a `<f8` array of `n` zeros.
fn zeros_npy(n: usize) -> Vec<u8> {
    let mut h = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({n},), }}");
    while !(10 + h.len() + 1).is_multiple_of(64) {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.resize(out.len() + n * 8, 0);
    out
}

/// A one-entry zip holding `name` = `data` compressed by `method`, whose
/// entry [`recompress_npz`] copies into each npz as it is (compressed once).
fn extra_member(name: &str, data: &[u8], method: zip::CompressionMethod) -> Vec<u8> {
    let level = (method != zip::CompressionMethod::Stored).then_some(9);
    extra_member_at(name, data, method, level)
}

/// [`extra_member`] at a given compression level.
fn extra_member_at(
    name: &str,
    data: &[u8],
    method: zip::CompressionMethod,
    level: Option<i64>,
) -> Vec<u8> {
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(method)
        .compression_level(level)
        .large_file(true);
    z.start_file(name, opts).unwrap();
    z.write_all(data).unwrap();
    z.finish().unwrap().into_inner()
}

/// Rewrites the npz at `path` with its members re-compressed by `method`,
/// and the entry of `extra` (an [`extra_member`] zip) copied in when given.
fn recompress_npz(
    path: &Path,
    method: zip::CompressionMethod,
    level: Option<i64>,
    extra: Option<&[u8]>,
) {
    let bytes = std::fs::read(path).unwrap();
    let mut src = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for i in 0..src.len() {
        let mut f = src.by_index(i).unwrap();
        let name = f.name().unwrap().to_string();
        let mut data = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut data).unwrap();
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .compression_level(level);
        z.start_file(name, opts).unwrap();
        z.write_all(&data).unwrap();
    }
    if let Some(extra) = extra {
        let mut e = zip::ZipArchive::new(std::io::Cursor::new(extra)).unwrap();
        z.raw_copy_file(e.by_index_raw(0).unwrap()).unwrap();
    }
    z.finish().unwrap();
}

fn verify_args(release: &Path) -> Vec<String> {
    let expect = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/expected.json");
    args(&[
        "verify",
        s(release),
        "--expect",
        s(&expect),
        "--format",
        "json",
    ])
}

#[test]
fn a_ppmd_level_9_release_zip_is_bounded_and_refused_past_the_run_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let z = tmp.path().join("ppmd.zip");
    zip_one_ppmd_stream(&mini(), &z, 9);
    for (what, a, threads) in [
        (
            "stats, PPMd level 9",
            args(&["stats", s(&z), "--format", "json"]),
            2,
        ),
        (
            "inspect, PPMd level 9, 8 threads",
            args(&["inspect", s(&z), "--format", "json"]),
            8,
        ),
        ("verify, PPMd level 9", verify_args(&z), 2),
    ] {
        let m = measured(&a, threads, TIMEOUT);
        bounded(what, &m);
        assert_ne!(m.code, Some(0), "{what}: {}", m.stderr);
        assert!(
            m.all_text().contains("PPMd: a 268435456-byte model")
                && m.all_text().contains("--max-inflate-bytes"),
            "{what}: {}",
            m.all_text()
        );
    }
    // A small model (level 1: 1 MiB): PPMd's slow decoding is budgeted by
    // the bytes decoded; the mini release's inspect fits, its verify and
    // stats are bounded (read, or refused past the budget).
    let small = tmp.path().join("ppmd1.zip");
    zip_with(&mini(), &small, zip::CompressionMethod::PPMD, Some(1));
    for (what, a) in [
        (
            "inspect, PPMd level 1",
            args(&["inspect", s(&small), "--format", "json"]),
        ),
        (
            "stats, PPMd level 1",
            args(&["stats", s(&small), "--format", "json"]),
        ),
        ("verify, PPMd level 1", verify_args(&small)),
    ] {
        let m = measured(&a, 2, TIMEOUT);
        bounded(what, &m);
        assert!(m.cpu_s < 30.0, "{what}: {} CPU-s", m.cpu_s);
    }
}

#[test]
fn ppmd_npz_members_of_a_folder_release_are_refused_above_16_mib() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // Level 6: a 32 MiB model (level 9's 256 MiB is refused alike). The first
    // npz is re-compressed member by member, and every other npz becomes a
    // copy of it: 72 npz of 6 PPMd members each, as before (the model, not
    // the arrays, is the attack; 432 model set-ups made this fixture 11 s).
    let npz = npz_files(&root);
    recompress_npz(&npz[0], zip::CompressionMethod::PPMD, Some(6), None);
    for p in &npz[1..] {
        std::fs::copy(&npz[0], p).unwrap();
    }
    let m = measured(&args(&["stats", s(&root), "--format", "json"]), 2, TIMEOUT);
    bounded("stats, PPMd level 6 npz members", &m);
    assert_ne!(m.code, Some(0));
    assert!(
        m.all_text()
            .contains("is PPMd-compressed with a 33554432-byte model"),
        "{}",
        m.all_text()
    );
}

#[test]
fn a_tiny_bzip2_member_that_inflates_to_120_mib_is_not_inflated_or_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // 120 MiB: under the entry bound, so that the run's budget is what
    // refuses it where it is read.
    let junk = extra_member(
        "junk.npy",
        &zeros_npy((120 << 20) / 8),
        zip::CompressionMethod::BZIP2,
    );
    for p in npz_files(&root) {
        recompress_npz(&p, zip::CompressionMethod::Stored, None, Some(&junk));
    }
    let size: u64 = walk_size(&root);
    eprintln!("release folder: {size} bytes");
    // The annotation does not need `junk`: its header suffices.
    let m = measured(&args(&["stats", s(&root), "--format", "json"]), 2, TIMEOUT);
    bounded("stats, 120 MiB bzip2 member in every npz", &m);
    assert_eq!(m.code, Some(0), "{}", m.all_text());
    // verify and inspect do not need it either; bounded, never inflated.
    for a in [
        verify_args(&root),
        args(&["inspect", s(&root), "--format", "json"]),
    ] {
        let m = measured(&a, 2, TIMEOUT);
        bounded(&format!("{}, 120 MiB bzip2 member in every npz", a[0]), &m);
        assert!(m.cpu_s < 5.0, "{}", m.cpu_s);
    }
}

fn walk_size(root: &Path) -> u64 {
    let mut v = Vec::new();
    walk(root, &mut v);
    v.iter().map(|p| p.metadata().unwrap().len()).sum()
}

#[test]
fn large_entries_read_in_parallel_stay_under_the_budget() {
    // Four annotation files of 100 MiB (a zero array beside the real ones),
    // deflated in the release zip to about 100 KiB each.
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let junk = extra_member(
        "junk.npy",
        &zeros_npy((100 << 20) / 8),
        zip::CompressionMethod::Stored,
    );
    for p in npz_files(&root).iter().take(4) {
        recompress_npz(p, zip::CompressionMethod::Stored, None, Some(&junk));
    }
    let z = tmp.path().join("big.zip");
    zip_with(&root, &z, zip::CompressionMethod::Deflated, Some(1));
    for threads in [2, 8] {
        let m = measured(
            &args(&["stats", s(&z), "--format", "json"]),
            threads,
            TIMEOUT,
        );
        bounded(
            &format!("stats, 4 x 100 MiB deflated entries, {threads} threads"),
            &m,
        );
        let m = measured(&verify_args(&z), threads, TIMEOUT);
        bounded(
            &format!("verify, 4 x 100 MiB deflated entries, {threads} threads"),
            &m,
        );
    }
}

#[test]
fn a_deflated_inner_zip_goes_to_a_temporary_file_not_to_memory() {
    // The release zip holds a 200 MiB stored entry; the outer zip deflates
    // it to about 200 KiB.
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    std::fs::write(root.join("padding.bin"), vec![0u8; 200 << 20]).unwrap();
    let inner = tmp.path().join("Bengal-HP_RU.zip");
    zip_with(&root, &inner, zip::CompressionMethod::Stored, None);
    std::fs::remove_file(root.join("padding.bin")).unwrap();
    let outer = tmp.path().join("download.zip");
    {
        let mut z = zip::ZipWriter::new(std::fs::File::create(&outer).unwrap());
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(true);
        z.start_file("Bengal-HP_RU.zip", opts).unwrap();
        z.write_all(&std::fs::read(&inner).unwrap()).unwrap();
        z.finish().unwrap();
    }
    std::fs::remove_file(&inner).unwrap();
    eprintln!("download: {} bytes", outer.metadata().unwrap().len());
    let m = measured(&verify_args(&outer), 2, TIMEOUT);
    bounded("verify, deflated inner zip of 200 MiB", &m);
    // Inflated to a file, the 200 MiB never sit in memory.
    assert!(m.peak_rss_kib < 150 * 1024, "{}", m.peak_rss_kib);
    // The inner zip's own entries are read (the padding is an extra file).
    assert!(
        m.all_text().contains("download.zip!/Bengal-HP_RU.zip"),
        "{}",
        m.all_text()
    );
    // Nothing is left in the temporary folder: the file was unlinked at once.
    let left: Vec<_> = std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(".bengal-hp-inner-")
        })
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_million_empty_zip_entries_are_refused_under_the_default_entry_bound() {
    let tmp = tempfile::tempdir().unwrap();
    let z = tmp.path().join("many.zip");
    {
        let mut w =
            zip::ZipWriter::new(std::io::BufWriter::new(std::fs::File::create(&z).unwrap()));
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        for i in 0..1_000_000u32 {
            w.start_file(format!("Bengal-HP_RU/train/images_train/{i}.jpg"), opts)
                .unwrap();
        }
        w.finish().unwrap();
    }
    let m = measured(&args(&["inspect", s(&z), "--format", "json"]), 2, TIMEOUT);
    bounded("inspect, 1,000,000 empty entries", &m);
    assert_eq!(m.code, Some(2), "{}", m.all_text());
    assert!(
        m.stderr
            .contains("1000000 entries, more than the limit of 200000"),
        "{}",
        m.stderr
    );
}

#[test]
fn duplicate_npz_members_are_refused_naming_the_file_and_the_array() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let p = root.join("train/npz_train/Boy_at_Rajshahi_(2010)_0.npz");
    // A second `landmarks_68.npy` (zeros), after the first: NumPy reads it.
    let zeros = zeros_npy(136);
    for method in [
        zip::CompressionMethod::Stored,
        zip::CompressionMethod::Deflated,
    ] {
        std::fs::copy(
            mini().join("train/npz_train/Boy_at_Rajshahi_(2010)_0.npz"),
            &p,
        )
        .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let mut src = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
        let mut z = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
        let opts = zip::write::SimpleFileOptions::default().compression_method(method);
        let mut names = Vec::new();
        for i in 0..src.len() {
            let mut f = src.by_index(i).unwrap();
            let name = f.name().unwrap().to_string();
            names.push(name.clone());
            let mut data = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut data).unwrap();
            z.start_file(name, opts).unwrap();
            z.write_all(&data).unwrap();
        }
        let dup = names
            .iter()
            .find(|n| n.starts_with("landmarks"))
            .unwrap()
            .clone();
        // The zip writer refuses a second entry of one name: rename a copy
        // to an equally long name, then patch it back in the bytes.
        let alias: String = dup
            .chars()
            .map(|c| if c == 'l' { 'L' } else { c })
            .collect();
        z.start_file(alias.as_str(), opts).unwrap();
        z.write_all(&zeros).unwrap();
        z.finish().unwrap();
        let mut b = std::fs::read(&p).unwrap();
        let (a, d) = (alias.as_bytes(), dup.as_bytes());
        let mut at = 0;
        while let Some(i) = b[at..].windows(a.len()).position(|w| w == a) {
            b[at + i..at + i + a.len()].copy_from_slice(d);
            at += i + a.len();
        }
        std::fs::write(&p, &b).unwrap();
        for a in [
            args(&["inspect", s(&root), "--format", "json"]),
            args(&["stats", s(&root), "--format", "json"]),
            verify_args(&root),
        ] {
            let m = measured(&a, 2, TIMEOUT);
            bounded(&format!("{} duplicate member ({method:?})", a[0]), &m);
            assert_ne!(m.code, Some(0), "{}", m.all_text());
            let text = m.all_text();
            assert!(
                text.contains("Boy_at_Rajshahi_(2010)_0.npz")
                    && text.contains(&format!(
                        "holds the array {} twice",
                        dup.trim_end_matches(".npy")
                    )),
                "{text}"
            );
        }
    }
}

/// An `.npy` header of unclosed brackets (`{[` twelve times, 24 bytes) in every
/// annotation file: ndarray-npy's parser backtracks exponentially on it (ten
/// pairs took 131 s for one member, a release build, before the depth bound;
/// found by the fuzz target `npz_fast_path`). Refused from its bracket depth,
/// naming the array, within the promise.
#[test]
fn deeply_nested_npy_headers_are_refused_before_the_parser_backtracks() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let nested = npy(&"{[".repeat(12), &[]);
    let extra = extra_member("nested.npy", &nested, zip::CompressionMethod::Stored);
    let files = npz_files(&root);
    for p in &files {
        recompress_npz(p, zip::CompressionMethod::Stored, None, Some(&extra));
    }
    for a in [
        args(&["inspect", s(&root)]),
        args(&["inspect", s(&files[0])]),
        verify_args(&root),
        args(&["stats", s(&root), "--format", "json"]),
    ] {
        let m = measured(&a, 2, TIMEOUT);
        bounded(&format!("{} nested header", a[0]), &m);
        let text = m.all_text();
        if a[0] == "inspect" {
            // The array is named unreadable, and why.
            assert_eq!(m.code, Some(1), "{text}");
            assert!(
                text.contains("nested") && text.contains("nest 24 deep"),
                "{text}"
            );
        } else {
            // No role uses it: the annotations read as the mini release's.
            assert_eq!(m.code, Some(0), "{text}");
        }
        if a[0] == "stats" {
            let plain = measured(
                &args(&["stats", s(&mini()), "--format", "json"]),
                2,
                TIMEOUT,
            );
            assert_eq!(m.stdout, plain.stdout);
        }
    }
}

impl Measured {
    fn all_text(&self) -> String {
        format!("{}\n{}", self.stdout, self.stderr)
    }
}

/// Runs the binary (bounded, measured) and returns the run.
fn run_measured(a: &[&str]) -> Measured {
    let m = measured(&args(a), 2, TIMEOUT);
    report(&a.join(" "), &m);
    m
}

#[test]
fn a_csv_row_of_millions_of_commas_is_refused_before_it_is_split_and_not_echoed() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let csv = root.join("train.csv");
    let mut text = std::fs::read(&csv).unwrap();
    // Line 3: 20 MiB of commas after an ESC sequence.
    let second = text.iter().position(|&b| b == b'\n').unwrap() + 1;
    let mut row = b"\x1b]0;owned\x07".to_vec();
    row.resize(20 << 20, b',');
    row.push(b'\n');
    let at = second + text[second..].iter().position(|&b| b == b'\n').unwrap() + 1;
    text.splice(at..at, row);
    std::fs::write(&csv, &text).unwrap();
    let m = run_measured(&["inspect", s(&root), "--format", "json"]);
    bounded("inspect, a 20 MiB row of commas", &m);
    assert_eq!(m.code, Some(1), "{}", m.all_text());
    let text = m.all_text();
    assert!(
        text.contains("train.csv:3: a line of 20971520 bytes, more than the limit of 4194304"),
        "{text}"
    );
    // (JSON doubles the backslash of the escape.)
    assert!(
        text.contains("it starts: \\\\u{1b}]0;owned\\\\u{7},,,"),
        "{text}"
    );
    assert!(
        !text.contains('\x1b') && text.len() < 64 * 1024,
        "{} bytes",
        text.len()
    );
    assert!(text.contains("--max-csv-field"), "{text}");
}

#[test]
fn a_predictions_line_of_commas_is_refused_with_its_start_only() {
    let tmp = tempfile::tempdir().unwrap();
    let preds = tmp.path().join("preds.csv");
    let mut text = b"image,yaw,pitch,roll\n".to_vec();
    text.resize(text.len() + (30 << 20), b',');
    text.push(b'\n');
    std::fs::write(&preds, &text).unwrap();
    let m = run_measured(&["eval", s(&mini()), s(&preds), "--format", "json"]);
    bounded("eval, a 30 MiB line of commas", &m);
    assert_eq!(m.code, Some(2), "{}", m.all_text());
    assert!(
        m.stderr.contains("preds.csv")
            && m.stderr.contains(":2")
            && m.stderr.contains("a line of 31457280 bytes"),
        "{}",
        m.stderr
    );
    assert!(
        m.stderr.len() < 16 * 1024,
        "{} bytes of stderr",
        m.stderr.len()
    );
}

#[test]
fn checksum_files_bound_their_lines_and_refuse_a_file_listed_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let sum = tmp.path().join("SHA256SUMS");
    // A 5 MB line of escape sequences: refused, its start shown escaped.
    let mut text = Vec::new();
    for _ in 0..(5 << 20) / 4 {
        text.extend_from_slice(b"\x1b[2J");
    }
    std::fs::write(&sum, &text).unwrap();
    let m = run_measured(&[
        "verify",
        s(&mini()),
        "--manifest",
        s(&sum),
        "--format",
        "json",
    ]);
    bounded("verify --manifest, a 5 MiB line", &m);
    assert_eq!(m.code, Some(2), "{}", m.all_text());
    assert!(
        m.stderr.contains("SHA256SUMS:1: a line of 5242880 bytes"),
        "{}",
        m.stderr
    );
    assert!(
        !m.stderr.contains('\x1b') && m.stderr.len() < 16 * 1024,
        "{}",
        m.stderr.len()
    );
    // One file listed twice: `sha256sum -c` checks both lines; refused.
    let digest = "0".repeat(64);
    std::fs::write(
        &sum,
        format!("{digest}  train.csv\n{digest}  test.csv\n{digest}  ./train.csv\n"),
    )
    .unwrap();
    let m = run_measured(&[
        "verify",
        s(&mini()),
        "--manifest",
        s(&sum),
        "--format",
        "json",
    ]);
    assert_eq!(m.code, Some(2), "{}", m.all_text());
    assert!(
        m.stderr.contains("SHA256SUMS: train.csv is listed twice"),
        "{}",
        m.stderr
    );
}

#[test]
fn sha256sum_lines_are_written_and_read_in_gnu_escaped_form() {
    use bengal_hp::commands::manifest::{parse_expected, sha256sum_line};
    let d = "ab".repeat(32);
    let name = "train/images_train/a\\b\nc.jpg";
    let line = sha256sum_line(&d, name);
    // As GNU sha256sum writes it: a leading backslash, then \\ and \n.
    assert_eq!(line, format!("\\{d}  train/images_train/a\\\\b\\nc.jpg\n"));
    let plain = sha256sum_line(&d, "train.csv");
    let e = parse_expected("SUMS", &format!("{line}{plain}")).unwrap();
    let paths: Vec<&str> = e.files.iter().map(|f| f.path.as_str()).collect();
    assert_eq!(paths, [name, "train.csv"]);
    // Another escape on an escaped line is refused, naming the line.
    let bad = format!("\\{d}  a\\tb\n");
    let err = parse_expected("SUMS", &bad).unwrap_err().to_string();
    assert!(err.starts_with("SUMS:1: an escaped line"), "{err}");
}

#[test]
fn manifest_names_what_it_left_out_and_exits_1() {
    let tmp = tempfile::tempdir().unwrap();
    let z = tmp.path().join("rel.zip");
    zip_dir(&mini(), &z, "Bengal-HP_RU/");
    // Append an entry with an unsafe name (skipped by the listing).
    {
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&z)
            .unwrap();
        let mut w = zip::ZipWriter::new_append(f).unwrap();
        w.start_file(
            "Bengal-HP_RU/../../evil.npz",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        w.write_all(b"x").unwrap();
        w.finish().unwrap();
    }
    let out = tmp.path().join("m.json");
    let m = run_measured(&["manifest", s(&z), "-o", s(&out), "--quiet"]);
    assert_eq!(m.code, Some(1), "{}", m.all_text());
    assert!(
        m.stderr
            .contains("left out of the manifest: Bengal-HP_RU/../../evil.npz: unsafe entry name"),
        "{}",
        m.stderr
    );
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(json["left_out"][0]["path"], "Bengal-HP_RU/../../evil.npz");
    assert_eq!(json["total_files"], json["files"].as_array().unwrap().len());
}

#[test]
fn a_local_header_that_disagrees_with_the_central_directory_is_refused_naming_the_entry() {
    let tmp = tempfile::tempdir().unwrap();
    let z = tmp.path().join("rel.zip");
    zip_dir(&mini(), &z, "Bengal-HP_RU/");
    let mut b = std::fs::read(&z).unwrap();
    let name = b"Bengal-HP_RU/train/npz_train/Boy_at_Rajshahi_(2010)_0.npz";
    let evil = b"Bengal-HP_RU/train/npz_train/../../../../../../../evi.npz";
    assert_eq!(name.len(), evil.len());
    // The first occurrence is the local header's copy of the name.
    let at = b.windows(name.len()).position(|w| w == name).unwrap();
    assert_eq!(&b[at - 30..at - 26], b"PK\x03\x04");
    b[at..at + name.len()].copy_from_slice(evil);
    std::fs::write(&z, &b).unwrap();
    let m = run_measured(&["inspect", s(&z), "--format", "json"]);
    bounded("inspect, a local header naming ../evil.npz", &m);
    assert_eq!(m.code, Some(1), "{}", m.all_text());
    let text = m.all_text();
    assert!(
        text.contains("Boy_at_Rajshahi_(2010)_0.npz")
            && text.contains("its local header names it Bengal-HP_RU/train/npz_train/../../../../../../../evi.npz"),
        "{text}"
    );
    // Another method in the local header: refused too.
    let mut b = std::fs::read(&z).unwrap();
    b[at..at + name.len()].copy_from_slice(name);
    b[at - 30 + 8] = 8; // Deflate, where the directory says Stored
    std::fs::write(&z, &b).unwrap();
    let m = run_measured(&["inspect", s(&z), "--format", "json"]);
    assert_eq!(m.code, Some(1), "{}", m.all_text());
    assert!(
        m.all_text()
            .contains("its local header says compression method 8, the central directory 0"),
        "{}",
        m.all_text()
    );
}

#[test]
fn bidi_overrides_and_format_characters_are_escaped_for_terminals() {
    use bengal_hp::render::{
        escape, render_table, terminal_safe, Format, RenderOptions, TableData,
    };
    assert_eq!(escape("bidi\u{202e}gpj.exe"), "bidi\\u{202e}gpj.exe");
    for c in [
        '\u{202a}',
        '\u{202d}',
        '\u{2066}',
        '\u{2069}',
        '\u{200b}',
        '\u{feff}',
        '\u{2028}',
        '\u{e0041}',
    ] {
        assert!(!escape(&format!("a{c}b")).contains(c), "{c:?}");
    }
    // Letters of every script stay as they are.
    assert_eq!(escape("বাংলা café ñ 日本"), "বাংলা café ñ 日本");
    let t = TableData {
        header: vec!["file".into()],
        rows: vec![vec!["bidi\u{202e}gpj.exe\x1b]0;x\x07".into()]],
        ..TableData::default()
    };
    for format in [Format::Table, Format::Markdown] {
        let out = render_table(
            &t,
            &RenderOptions {
                format,
                ..RenderOptions::default()
            },
        );
        assert!(!out.contains('\u{202e}') && !out.contains('\x1b'), "{out}");
        assert!(
            out.contains("bidi\\u{202e}gpj.exe\\u{1b}]0;x\\u{7}"),
            "{out}"
        );
    }
    // CSV keeps the data as it is (for a file or a pipe); on a terminal the
    // CLI passes it through `terminal_safe`.
    let csv = render_table(
        &t,
        &RenderOptions {
            format: Format::Csv,
            ..RenderOptions::default()
        },
    );
    assert!(csv.contains('\u{202e}'));
    let shown = terminal_safe(&csv);
    assert!(!shown.contains('\u{202e}') && !shown.contains('\x1b') && shown.ends_with('\n'));
}

#[test]
fn a_100000_character_cell_is_cut_in_tables() {
    use bengal_hp::render::{render_table, Format, RenderOptions, TableData, MAX_CELL_CHARS};
    let t = TableData {
        header: vec!["file".into()],
        rows: vec![vec!["a/".repeat(50_000)]],
        ..TableData::default()
    };
    for format in [Format::Table, Format::Markdown] {
        let out = render_table(
            &t,
            &RenderOptions {
                format,
                ..RenderOptions::default()
            },
        );
        assert!(out.contains('…'), "{format:?}");
        // Borders and the padded header are as wide as the cut cell: a few
        // of its widths, against 100,000 characters a line uncut.
        let chars = out.chars().count();
        assert!(
            chars < MAX_CELL_CHARS * 6 + 100,
            "{format:?}: {chars} characters\n{out}"
        );
    }
}
