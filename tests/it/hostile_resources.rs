//! Resources under attack (first filed as issue 17): memory that grows with threads, files
//! named by flags, compact CSV rows, no partial output after an interruption,
//! CMYK and huge-APP-segment JPEGs, and I/O errors said once. Every run is
//! bounded in time (and, where memory is the point, its peak RSS is measured).

// Measures a child's peak RSS with wait4, makes FIFOs and sends SIGINT: Unix only.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::*;

fn bin() -> &'static Path {
    crate::support::bin_path()
}

/// The binary [`measured`] runs: `BENGAL_HP_MEASURE_BIN` when set (to measure
/// an older build on the same inputs; its figures are printed before any
/// assertion), else this build's.
fn measured_bin() -> PathBuf {
    std::env::var_os("BENGAL_HP_MEASURE_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| bin().to_path_buf())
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
pub(crate) struct Measured {
    pub(crate) code: Option<i32>,
    pub(crate) stdout: String,
    pub(crate) stderr: String,
    pub(crate) peak_rss_kib: i64,
    /// User + system CPU seconds.
    pub(crate) cpu_s: f64,
}

/// Runs the binary with `threads` rayon threads, killed after `timeout`, and
/// returns its exit code, output and peak resident set size: the child's own
/// high-water mark (`VmHWM` of its address space), read when it stops at its exit
/// under ptrace (`PTRACE_O_TRACEEXIT`: its memory is still mapped then), so a child
/// that ends within a millisecond is measured as well as one that runs for minutes.
/// `ru_maxrss` is not used: it counts the memory this test process had when the
/// child was spawned (the kernel keeps that high-water mark across exec).
pub(crate) fn measured(args: &[String], threads: usize, timeout: Duration) -> Measured {
    use std::os::unix::process::CommandExt;
    let logs = tempfile::tempdir().unwrap();
    let out = logs.path().join("stdout");
    let err = logs.path().join("stderr");
    let mut cmd = Command::new(measured_bin());
    cmd.args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .env("MALLOC_ARENA_MAX", "2")
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap());
    // SAFETY: ptrace(PTRACE_TRACEME) is async-signal-safe; the child stops at its
    // exec and waits for this process.
    unsafe {
        cmd.pre_exec(|| {
            if libc::ptrace(libc::PTRACE_TRACEME, 0, 0, 0) == -1 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    // Reaped by wait4 below (for its rusage), not by Child::wait.
    #[allow(clippy::zombie_processes)]
    let child = cmd.spawn().unwrap();
    let pid = child.id() as libc::pid_t;
    let start = Instant::now();
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 and ptrace act on our own child, whose
    // handle is not waited on afterwards.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // The stop at exec: from here on, stop at the exit too.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert!(
        r == pid && libc::WIFSTOPPED(status),
        "the child did not stop at exec"
    );
    unsafe {
        libc::ptrace(
            libc::PTRACE_SETOPTIONS,
            pid,
            0,
            libc::PTRACE_O_TRACEEXIT as libc::c_long,
        );
        libc::ptrace(libc::PTRACE_CONT, pid, 0, 0);
    }
    let status_file = format!("/proc/{pid}/status");
    let read_hwm = || {
        std::fs::read_to_string(&status_file).ok().and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<i64>().ok())
        })
    };
    let mut hwm_kib: Option<i64> = None;
    loop {
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            if libc::WIFEXITED(status) || libc::WIFSIGNALED(status) {
                break;
            }
            if libc::WIFSTOPPED(status) {
                let event = (status >> 16) & 0xff;
                let signal = if event == libc::PTRACE_EVENT_EXIT {
                    // Stopped in exit, its memory still mapped: the last reading.
                    if let Some(kib) = read_hwm() {
                        hwm_kib = Some(hwm_kib.map_or(kib, |h| h.max(kib)));
                    }
                    0
                } else {
                    libc::WSTOPSIG(status)
                };
                // Deliver what stopped it (a signal), or go on from the exit stop.
                unsafe { libc::ptrace(libc::PTRACE_CONT, pid, 0, signal as libc::c_long) };
                continue;
            }
        }
        assert!(r == 0 || r == pid, "wait4 failed");
        if let Some(kib) = read_hwm() {
            hwm_kib = Some(hwm_kib.map_or(kib, |h| h.max(kib)));
        }
        if start.elapsed() > timeout {
            unsafe { libc::kill(pid, libc::SIGKILL) };
            unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
            panic!("{args:?}: still running after {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(3));
    }
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    let m = Measured {
        code,
        stdout: read(&out),
        stderr: read(&err),
        peak_rss_kib: hwm_kib.expect("the child's VmHWM, read at its exit stop"),
        cpu_s: (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) as f64
            + (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) as f64 / 1e6,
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

const PROFILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mini/expected.json");
const BOY: &str = "Boy_at_Rajshahi_(2010)_0.jpg";

/// Runs every command that reads images on `release` (bounded by the
/// harness: address space, 60 s), writing into `out`, and returns what each
/// answered: its exit code and its report (outputs read back as bytes).
fn image_answers(release: &Path, out: &Path) -> Vec<(String, Option<i32>, Vec<u8>)> {
    std::fs::create_dir_all(out).unwrap();
    let r = release.to_str().unwrap();
    let o = |name: &str| out.join(name).display().to_string();
    let runs: Vec<(&str, Vec<String>, Option<String>)> = vec![
        (
            "verify",
            args(&["verify", r, "--expect", PROFILE, "--format", "json"]),
            None,
        ),
        (
            "verify --deep",
            args(&[
                "verify", r, "--deep", "--expect", PROFILE, "--format", "json",
            ]),
            None,
        ),
        (
            "show",
            args(&["show", r, BOY, "--out", &o("show.png")]),
            Some(o("show.png")),
        ),
        ("stats", args(&["stats", r, "--format", "json"]), None),
        (
            "export table",
            args(&["export", r, "--to", "table", "--out", &o("table"), "-q"]),
            Some(o("table/labels.csv")),
        ),
        (
            "export fsanet-npz",
            args(&[
                "export",
                r,
                "--to",
                "fsanet-npz",
                "--out",
                &o("fsanet"),
                "-q",
            ]),
            Some(o("fsanet/train.npz")),
        ),
    ];
    runs.into_iter()
        .map(|(name, a, file)| {
            let run = run_cli(&a, out);
            run.assert_sane(&[0, 1, 2]);
            let answer = match file {
                Some(f) => std::fs::read(&f).unwrap_or_default(),
                None => run.stdout.into_bytes(),
            };
            (name.to_string(), run.code, answer)
        })
        .collect()
}

#[test]
fn a_jpeg_with_a_100_mb_app_segment_gets_the_same_answer_from_every_command() {
    // A JPEG segment's length field has 16 bits, so "a 100 MB APP segment" is
    // a run of 1,600 APP1 segments of 64 KiB each (as a huge XMP or ICC
    // extension is stored) after the start-of-image marker: 105 MB of
    // metadata before the frame header.
    let d = tempfile::tempdir().unwrap();
    let clean = mini_copy(&d.path().join("clean"));
    let padded = mini_copy(&d.path().join("padded"));
    let img = padded.join("train/images_train").join(BOY);
    let bytes = std::fs::read(&img).unwrap();
    let mut app = Vec::with_capacity(1600 * 65537 + bytes.len());
    app.extend(&bytes[..2]);
    let body = vec![b'x'; 65533];
    for _ in 0..1600 {
        app.extend([0xFF, 0xE1, 0xFF, 0xFF]);
        app.extend(&body);
    }
    app.extend(&bytes[2..]);
    assert!(app.len() > 100_000_000);
    std::fs::write(&img, &app).unwrap();
    drop(app);
    let want = image_answers(&clean, &d.path().join("out-clean"));
    let got = image_answers(&padded, &d.path().join("out-padded"));
    for ((name, want_code, want_out), (_, got_code, got_out)) in want.iter().zip(&got) {
        assert_eq!(want_code, &Some(0), "{name} on the clean copy");
        let strip = |b: &[u8]| {
            // Reports name the release folder; compare without it.
            String::from_utf8_lossy(b)
                .replace(clean.to_str().unwrap(), "REL")
                .replace(padded.to_str().unwrap(), "REL")
                .into_bytes()
        };
        assert_eq!(got_code, want_code, "{name}");
        assert!(
            strip(got_out) == strip(want_out),
            "{name}: the padded JPEG got another answer\n{}",
            String::from_utf8_lossy(got_out)
                .chars()
                .take(3000)
                .collect::<String>()
        );
    }
}

/// The status of check `id` in a verify JSON report.
fn check_status(json: &str, id: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .map(|c| c["status"].as_str().unwrap().to_string())
        .unwrap_or_else(|| panic!("no check {id} in {json}"))
}

#[test]
fn a_cmyk_jpeg_decodes_under_verify_deep() {
    // fixtures/hostile/cmyk.jpg (made by make_cmyk_jpeg.py there): four
    // components and an Adobe APP14 marker. The strict luma decoder has no
    // CMYK→luma mapping ("Unimplemented colorspace mapping from CMYK to
    // Luma" failed images.decode); it is now converted to RGB first.
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let cmyk = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/hostile/cmyk.jpg");
    std::fs::copy(&cmyk, root.join("train/images_train").join(BOY)).unwrap();
    let r = root.to_str().unwrap();
    let deep = run_cli(
        &args(&[
            "verify", r, "--deep", "--expect", PROFILE, "--format", "json",
        ]),
        d.path(),
    );
    deep.assert_sane(&[0, 1]);
    assert_eq!(
        check_status(&deep.stdout, "images.decode"),
        "pass",
        "{}",
        deep.stdout
    );
    assert!(!deep.stdout.contains("colorspace"), "{}", deep.stdout);
    // show reads it too (through the image crate, which converts CMYK to RGB).
    let show = run_cli(
        &args(&[
            "show",
            r,
            BOY,
            "--out",
            d.path().join("s.png").to_str().unwrap(),
        ]),
        d.path(),
    );
    show.assert_sane(&[0]);
}

#[test]
fn files_named_by_flags_are_read_with_a_bound() {
    // /dev/zero (which reports size 0 and never ends) and a FIFO (whose open
    // blocks until a writer comes) in place of each file a flag names: an
    // error naming the path and the flag, in well under a second, never 256 MiB
    // read or a hang.
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("fifo.json");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let r = mini();
    let r = r.to_str().unwrap();
    let preds = predictions().to_str().unwrap();
    for bad in ["/dev/zero", fifo.to_str().unwrap()] {
        let cases: Vec<(&str, Vec<String>)> = vec![
            ("--expect", args(&["verify", r, "--expect", bad])),
            ("--schema", args(&["stats", r, "--schema", bad])),
            ("--manifest", args(&["verify", r, "--manifest", bad])),
            ("--model", args(&["rederive", r, "--model", bad])),
            ("--labels", args(&["eval", "--labels", bad, preds])),
            ("predictions", args(&["eval", r, bad])),
        ];
        for (flag, a) in cases {
            let run = run_cli(&a, d.path());
            run.assert_sane(&[2]);
            assert!(run.elapsed < Duration::from_secs(10), "{}", run.line);
            let what = if bad == "/dev/zero" {
                "a device, not a regular file (not read)"
            } else {
                "a FIFO (named pipe), not a regular file (not read)"
            };
            assert!(
                run.stderr.contains(&format!("{bad}: {what}")),
                "{}: {}",
                run.line,
                run.stderr
            );
            if flag.starts_with("--") {
                assert!(run.stderr.contains(flag), "{}: {}", run.line, run.stderr);
            }
            assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
        }
    }
}

#[test]
fn io_errors_name_the_path_once_and_the_os_error_once() {
    let d = tempfile::tempdir().unwrap();
    let r = mini();
    let r = r.to_str().unwrap();
    let file = d.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let under_file = file.join("figs");
    let cases: Vec<(Vec<String>, String, &str)> = vec![
        (
            args(&["verify", r, "-o", "/nonexistent/dir/x.json"]),
            "/nonexistent/dir/x.json".into(),
            "No such file or directory (os error 2)",
        ),
        (
            args(&["stats", r, "--plot", under_file.to_str().unwrap()]),
            under_file.display().to_string(),
            "its parent is not a folder",
        ),
        (
            args(&["verify", r, "--expect", "/nonexistent/profile.json"]),
            "/nonexistent/profile.json".into(),
            "No such file or directory (os error 2)",
        ),
    ];
    for (a, path, os) in cases {
        let run = run_cli(&a, d.path());
        run.assert_sane(&[2]);
        let err = run.stderr.trim_end();
        assert!(
            err.starts_with(&format!("bengal-hp: error: {path}: {os}")),
            "{err}"
        );
        assert_eq!(err.matches(path.as_str()).count(), 1, "{err}");
        assert!(err.matches("os error").count() <= 1, "{err}");
        let base = d.path().to_str().unwrap();
        assert!(
            !err.replace(base, "DIR").contains(".tmp"),
            "names a temporary file: {err}"
        );
    }
    assert_eq!(
        std::fs::read_dir(d.path()).unwrap().count(),
        1,
        "nothing left behind"
    );
}

/// Entries of `dir` whose names start with `.` (temporary folders).
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

#[test]
fn synth_interrupted_by_sigint_leaves_no_out_folder() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let mut child = Command::new(bin())
        .args([
            "synth",
            "--out",
            out.to_str().unwrap(),
            "--scale",
            "4000",
            "-q",
        ])
        .env("RAYON_NUM_THREADS", "2")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupted once it has written some heads into its temporary folder.
    let written = |dir: &Path| {
        walkdir::WalkDir::new(dir)
            .into_iter()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_type().is_file())
            .count()
    };
    interrupt_when(&mut child, "synth", Duration::from_millis(20), || {
        let tmp = hidden(d.path());
        assert!(!out.exists(), "--out appears only when complete");
        tmp.len() == 1 && written(&d.path().join(&tmp[0])) > 20
    });
    assert!(!out.exists(), "no --out folder after SIGINT");
    assert_eq!(
        hidden(d.path()),
        Vec::<String>::new(),
        "no temporary folder left"
    );
}

#[test]
fn synth_and_plots_leave_no_temporary_folder_after_an_error() {
    let d = tempfile::tempdir().unwrap();
    // A file-size limit (the shell's `ulimit -f`, in 512-byte blocks, with
    // SIGXFSZ ignored) makes the zip's writes fail with EFBIG part-way, as a
    // full disk would.
    let out = d.path().join("out");
    let status = Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 400 && exec \"$0\" \"$@\"")
        .arg(bin())
        .args([
            "synth",
            "--out",
            out.to_str().unwrap(),
            "--scale",
            "mini",
            "--zip",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&status.stderr);
    assert_eq!(status.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("File too large"), "{stderr}");
    // The error names the archive asked for, not the hidden temporary folder.
    assert!(
        stderr.contains(&format!("{}: ", out.join("Bengal-HP_RU.zip").display())),
        "{stderr}"
    );
    assert!(
        !stderr
            .replace(d.path().to_str().unwrap(), "DIR")
            .contains(".tmp"),
        "{stderr}"
    );
    assert!(!out.exists(), "no --out folder after a failed write");
    assert_eq!(
        hidden(d.path()),
        Vec::<String>::new(),
        "no temporary folder left"
    );
    // --plot into a folder already holding one of the figures: refused before
    // anything is moved in; the folder keeps exactly what it held.
    let figs = d.path().join("figs");
    let r = mini();
    let first = run_cli(
        &args(&[
            "stats",
            r.to_str().unwrap(),
            "--plot",
            figs.to_str().unwrap(),
            "-q",
        ]),
        d.path(),
    );
    first.assert_sane(&[0]);
    let before = files_of(&figs);
    assert!(before.len() >= 2, "{before:?}");
    let name = before.keys().next().unwrap().clone();
    for f in before.keys().skip(1) {
        std::fs::remove_file(figs.join(f)).unwrap();
    }
    let again = run_cli(
        &args(&[
            "stats",
            r.to_str().unwrap(),
            "--plot",
            figs.to_str().unwrap(),
            "-q",
        ]),
        d.path(),
    );
    again.assert_sane(&[2]);
    assert!(
        again.stderr.contains("exists; not overwritten"),
        "{}",
        again.stderr
    );
    assert_eq!(files_of(&figs).keys().collect::<Vec<_>>(), vec![&name]);
    assert_eq!(
        hidden(d.path()),
        Vec::<String>::new(),
        "no temporary folder left"
    );
}

#[test]
fn csv_rows_are_kept_compact() {
    // 200,000 metadata rows of ~100 bytes (a file, an uploader among 300,
    // a licence, an artist, two dates): the peak RSS of `inspect` grows by
    // what the rows cost. Six Strings a row cost ~350 bytes plus the file's
    // own bytes (~450 a row in all); one buffer a row ~140 (~250 in all).
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let csv = root.join("train.csv");
    let mut text = std::fs::read_to_string(&csv).unwrap();
    let rows = 200_000;
    let licences = ["CC BY-SA 4.0", "CC BY-SA 3.0", "CC BY 2.0", "CC0"];
    let columns = text.lines().next().unwrap().split(',').count();
    assert_eq!(columns, 11, "the mini header changed: {text}");
    for i in 0..rows {
        let u = i % 300;
        text.push_str(&format!(
            "Photo_{i:07}.jpg,File:Photo_{i:07}.jpg,https://u.org/{i},https://c.org/{i},User_{u},2019-0{}-11T05:45:13Z,2018-05-0{},Market,User_{u},{},People\n",
            1 + i % 9,
            1 + i % 9,
            licences[i % 4]
        ));
    }
    std::fs::write(&csv, &text).unwrap();
    let bytes = text.len() as i64;
    drop(text);
    let small = measured(
        &args(&["inspect", mini().to_str().unwrap(), "--format", "json"]),
        2,
        Duration::from_secs(60),
    );
    let big = measured(
        // Over the default row bound (200,000 since issue 26).
        &args(&[
            "inspect",
            root.to_str().unwrap(),
            "--format",
            "json",
            "--max-csv-rows",
            "1000000",
        ]),
        2,
        Duration::from_secs(120),
    );
    assert_eq!(big.code, Some(0), "{}", big.stderr);
    assert!(big.stdout.contains("200028"), "the rows were all read");
    let per_row = (big.peak_rss_kib - small.peak_rss_kib) * 1024 / rows as i64;
    eprintln!(
        "CSV of {bytes} bytes, {rows} rows: peak RSS {} KiB (mini {} KiB), {per_row} bytes a row",
        big.peak_rss_kib, small.peak_rss_kib
    );
    assert!(per_row < 320, "{per_row} bytes a row");
}

/// `stats --plot DIR`: Ctrl-C while the figures are drawn stops the run (exit
/// 2, "nothing was written"), `DIR` never appears and its staging folder is
/// removed. (That the hook is not kept once the figures are written is
/// checked in the binary's `cli::interrupt` tests, by raising SIGINT after.)
#[test]
fn stats_plot_interrupted_by_sigint_leaves_no_figures() {
    let d = tempfile::tempdir().unwrap();
    let figs = d.path().join("figs");
    let mut child = Command::new(bin())
        .arg("stats")
        .arg(mini())
        // 600 dpi: seconds of drawing in a debug build, so the signal comes
        // while the staging folder is being filled.
        .args(["--dpi", "600", "-q", "--plot"])
        .arg(&figs)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    interrupt_when(&mut child, "stats", Duration::from_millis(2), || {
        hidden(d.path()).len() == 1
    });
    assert!(!figs.exists(), "no figures folder after Ctrl-C");
    assert_eq!(
        hidden(d.path()),
        Vec::<String>::new(),
        "no staging folder left"
    );
}

#[test]
fn apply_does_not_inflate_an_angle_member_declaring_hundreds_of_megabytes() {
    use std::io::{Read, Write};
    let dir = tempfile::tempdir().unwrap();
    let root = mini_copy(dir.path());
    let npz = root.join("train/npz_train/DSC_4190_1.npz");
    // The file's members as they are, but yaw.npy: a valid header declaring
    // 32 M float64 values, and 256 MiB of zeros (a few hundred kB deflated).
    let bytes = std::fs::read(&npz).unwrap();
    let mut zin = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(&npz).unwrap());
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(false);
    for i in 0..zin.len() {
        let mut f = zin.by_index(i).unwrap();
        let name = f.name().unwrap().into_owned();
        zout.start_file(name.as_str(), deflated).unwrap();
        if name == "yaw.npy" {
            let mut h =
                "{'descr': '<f8', 'fortran_order': False, 'shape': (33554432,), }".to_string();
            while !(10 + h.len() + 1).is_multiple_of(64) {
                h.push(' ');
            }
            h.push('\n');
            zout.write_all(b"\x93NUMPY\x01\x00").unwrap();
            zout.write_all(&(h.len() as u16).to_le_bytes()).unwrap();
            zout.write_all(h.as_bytes()).unwrap();
            let zeros = vec![0u8; 1 << 20];
            for _ in 0..256 {
                zout.write_all(&zeros).unwrap();
            }
        } else {
            let mut v = Vec::new();
            f.read_to_end(&mut v).unwrap();
            zout.write_all(&v).unwrap();
        }
    }
    zout.finish().unwrap();
    assert!(std::fs::metadata(&npz).unwrap().len() < 2 << 20);
    let csv = dir.path().join("fix.csv");
    std::fs::write(
        &csv,
        "image,split,yaw,pitch,roll,status,annotator,utc,note\n\
         DSC_4190_1.jpg,train,10,10,10,corrected,A,2026-12-22T00:00:00Z,\n",
    )
    .unwrap();
    let out = dir.path().join("fixed");
    let m = measured(
        &args(&["apply", s(&root), s(&csv), "--out", s(&out)]),
        2,
        Duration::from_secs(60),
    );
    eprintln!(
        "apply: exit {:?}, peak {} MiB: {}",
        m.code,
        m.peak_rss_kib / 1024,
        m.stderr
    );
    assert_ne!(m.code, Some(0), "{}", m.stderr);
    assert!(m.stderr.contains("DSC_4190_1"), "{}", m.stderr);
    assert!(m.peak_rss_kib < 100 * 1024, "peak {} KiB", m.peak_rss_kib);
    assert!(!out.exists());
}
