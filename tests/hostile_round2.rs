//! Hostile inputs, round 2 (issue 17): memory that grows with threads, files
//! named by flags, compact CSV rows, no partial output after an interruption,
//! CMYK and huge-APP-segment JPEGs, and I/O errors said once. Every run is
//! bounded in time (and, where memory is the point, its peak RSS is measured).

// Measures a child's peak RSS with wait4, makes FIFOs and sends SIGINT: Unix only.
#![cfg(unix)]

mod harness;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use harness::*;

fn bin() -> &'static Path {
    assert_cmd::cargo::cargo_bin!("bengal-hp")
}

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn mini_copy(dir: &Path) -> PathBuf {
    let root = dir.join("Bengal-HP_RU");
    copy_tree(&mini(), &root);
    root
}

/// What one measured run did.
#[derive(Debug)]
struct Measured {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    peak_rss_kib: i64,
}

/// Runs the binary with `threads` rayon threads, killed after `timeout`, and
/// returns its exit code, output and peak resident set size (`ru_maxrss` from
/// `wait4`, as `benches/peak_rss.rs` reads it; the child is started from this
/// test process directly, so no shell's memory is counted).
fn measured(args: &[String], threads: usize, timeout: Duration) -> Measured {
    let logs = tempfile::tempdir().unwrap();
    let out = logs.path().join("stdout");
    let err = logs.path().join("stderr");
    let child = Command::new(bin())
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .env("MALLOC_ARENA_MAX", "2")
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let start = Instant::now();
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 reaps our own child, whose handle is
    // not waited on afterwards.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        assert!(r == 0, "wait4 failed");
        if start.elapsed() > timeout {
            unsafe { libc::kill(pid, libc::SIGKILL) };
            unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
            panic!("{args:?}: still running after {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    let m = Measured {
        code,
        stdout: read(&out),
        stderr: read(&err),
        peak_rss_kib: usage.ru_maxrss,
    };
    assert!(!m.stderr.contains("panicked"), "{args:?}: {}", m.stderr);
    m
}

/// A JPEG of `w`×`h` with a little texture, quality 90.
fn big_jpeg(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb([(x / 7) as u8, (y / 5) as u8, ((x ^ y) & 0x3F) as u8])
    });
    let mut out = std::io::Cursor::new(Vec::new());
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90)
        .encode_image(&img)
        .unwrap();
    out.into_inner()
}

/// The first `n` head images of the train split, sorted by name.
fn train_images(root: &Path, n: usize) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root.join("train/images_train"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v.truncate(n);
    v
}

#[test]
fn deep_verify_memory_does_not_grow_with_threads() {
    // Eight large, legal images (4096² JPEG and PNG, 16 Mi pixels each). Before
    // the decode budget, eight threads decoded them all at once; now the bytes
    // being decoded are bounded by one budget (--max-decode-bytes; an image
    // larger than the budget decodes alone).
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let jpg = big_jpeg(4096, 4096);
    let png = {
        let img = image::RgbImage::from_fn(4096, 4096, |x, y| {
            image::Rgb([(x / 16) as u8, (y / 16) as u8, 9])
        });
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).unwrap();
        out.into_inner()
    };
    let imgs = train_images(&root, 8);
    for (i, p) in imgs.iter().enumerate() {
        if i % 2 == 0 {
            std::fs::write(p, &jpg).unwrap();
        } else {
            // A PNG keeps the PNG name it should have, so only decoding is at stake.
            std::fs::remove_file(p).unwrap();
            std::fs::write(p.with_extension("png"), &png).unwrap();
        }
    }
    let run = |threads: usize, budget: &str| {
        let mut a = args(&[
            "verify",
            root.to_str().unwrap(),
            "--deep",
            "--format",
            "json",
        ]);
        a.extend(args(&["--max-decode-bytes", budget]));
        measured(&a, threads, Duration::from_secs(120))
    };
    // A budget of 64 MiB: every image is larger, so each decodes alone.
    let one = run(1, "67108864");
    let eight = run(8, "67108864");
    for m in [&one, &eight] {
        assert!(
            matches!(m.code, Some(0 | 1)),
            "exit {:?}: {}",
            m.code,
            m.stderr
        );
        assert!(m.stdout.contains("\"images.decode\""), "{}", m.stdout);
        assert!(
            !m.stdout.contains("decode_error") || !m.stdout.contains("4096"),
            "{}",
            m.stdout
        );
    }
    eprintln!(
        "peak RSS: 1 thread {} KiB, 8 threads {} KiB",
        one.peak_rss_kib, eight.peak_rss_kib
    );
    // Eight concurrent decodes would cost ~8 times one; the budget keeps eight
    // threads within a small margin of one.
    assert!(
        eight.peak_rss_kib < one.peak_rss_kib + 96 * 1024,
        "8 threads {} KiB vs 1 thread {} KiB",
        eight.peak_rss_kib,
        one.peak_rss_kib
    );
}
