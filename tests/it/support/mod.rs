//! Helpers shared by the integration tests (one binary, `tests/it/`): copies of the
//! mini fixture, zips of a release folder, npz rewriting, the CLI runners; for the
//! robustness tests, the table of subcommands, a bounded runner and builders for
//! broken copies of the mini release.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The committed mini release.
pub fn mini() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/Bengal-HP_RU")
}

/// The mini release's profile.
pub fn mini_profile() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/expected.json")
}

/// Copies a folder tree.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), &dst).unwrap();
        }
    }
}

/// A writable copy of the mini release at `dir/Bengal-HP_RU`.
pub fn mini_copy(dir: &Path) -> PathBuf {
    let root = dir.join("Bengal-HP_RU");
    copy_tree(&mini(), &root);
    root
}

fn files_under(root: &Path, base: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_under(&p, base, out);
        } else {
            out.push(p.strip_prefix(base).unwrap().to_path_buf());
        }
    }
}

/// Zips the folder `root` into `zip_path`, with every entry under `prefix`
/// (e.g. "Bengal-HP_RU/" or "" for entries at the top).
pub fn zip_dir(root: &Path, zip_path: &Path, prefix: &str) {
    zip_dir_with(root, zip_path, prefix, None)
}

/// [`zip_dir`] with every entry compressed by `method` (`None`: CSVs deflated, the
/// rest stored).
pub fn zip_dir_with(
    root: &Path,
    zip_path: &Path,
    prefix: &str,
    method: Option<zip::CompressionMethod>,
) {
    let mut files = Vec::new();
    files_under(root, root, &mut files);
    let f = std::fs::File::create(zip_path).unwrap();
    let mut z = zip::ZipWriter::new(f);
    for rel in files {
        let name = format!("{prefix}{}", rel.to_str().unwrap().replace('\\', "/"));
        let method = if let Some(m) = method {
            m
        } else if name.ends_with(".csv") {
            zip::CompressionMethod::Deflated
        } else {
            zip::CompressionMethod::Stored
        };
        let opts = zip::write::SimpleFileOptions::default().compression_method(method);
        z.start_file(name, opts).unwrap();
        z.write_all(&std::fs::read(root.join(&rel)).unwrap())
            .unwrap();
    }
    z.finish().unwrap();
}

/// Rewrites an npz file, letting `edit` change the arrays (name, shape, values).
pub fn rewrite_npz(path: &Path, edit: impl Fn(&mut Vec<(String, Vec<usize>, Vec<f64>)>)) {
    let bytes = std::fs::read(path).unwrap();
    let arrays = bengal_hp::release::npz::read_npz("t", &bytes, u64::MAX).unwrap();
    let mut v: Vec<(String, Vec<usize>, Vec<f64>)> = arrays
        .into_iter()
        .map(|a| (a.name, a.shape, a.values.unwrap()))
        .collect();
    edit(&mut v);
    let mut w = ndarray_npy::NpzWriter::new(std::fs::File::create(path).unwrap());
    for (name, shape, values) in v {
        let arr = ndarray::ArrayD::from_shape_vec(ndarray::IxDyn(&shape), values).unwrap();
        w.add_array(name.as_str(), &arr).unwrap();
    }
    w.finish().unwrap();
}

/// The file names in a folder, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

// ---- Helpers of the CLI tests (cli_stats, cli_show, cli_eval). ----

/// The mini release folder (the same as [`mini`]).
pub fn mini_dir() -> PathBuf {
    mini()
}

/// Zips the release folder `root` into `zip_path` the way it is published,
/// every entry under `Bengal-HP_RU/`.
pub fn zip_tree(root: &Path, zip_path: &Path) {
    zip_dir(root, zip_path, "Bengal-HP_RU/");
}

/// The mini release zipped into `dir`.
pub fn mini_zip(dir: &Path) -> PathBuf {
    let p = dir.join("Bengal-HP_RU.zip");
    zip_tree(&mini(), &p);
    p
}

/// fixtures/stats/mini_expected.json (written by fixtures/stats/make_mini_reference.py).
pub fn reference() -> serde_json::Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/stats/mini_expected.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The CLI under test: `BENGAL_HP_BIN` when set (CI builds the release binary before
/// `cargo test` and points the tests at it: the same tests in a fraction of the time),
/// else the debug binary cargo built for this test run.
pub fn bin_path() -> &'static Path {
    static PATH: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PATH.get_or_init(|| match std::env::var_os("BENGAL_HP_BIN") {
        Some(p) if !p.is_empty() => {
            let p = PathBuf::from(p);
            assert!(p.is_file(), "BENGAL_HP_BIN={} is not a file", p.display());
            p
        }
        _ => assert_cmd::cargo::cargo_bin!("bengal-hp").to_path_buf(),
    })
}

/// The binary.
pub fn bin() -> assert_cmd::Command {
    assert_cmd::Command::new(bin_path())
}

/// Runs the binary; returns (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// `a` and `b` agree to `tol` relative to their size (at least absolute `tol`).
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// A path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

// ---- the robustness tests' part (was tests/harness) ----

/// What part of a release an input breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aspect {
    /// The listing itself: zip structure, entry names, links, an empty folder.
    Listing,
    /// An `.npz` annotation file.
    Npz,
    /// A metadata CSV that cannot be parsed.
    Csv,
    /// A metadata CSV that parses but holds no rows.
    CsvRows,
    /// A head image that cannot be decoded (or would be too large to).
    Image,
    /// A head image whose content does not match its name (a PNG named .jpg).
    ImageName,
}

/// A subcommand that reads a release.
pub struct Sub {
    /// The name, for messages.
    pub name: &'static str,
    /// Its arguments; `{release}` becomes the release path, `{out}` a fresh
    /// folder outside the release, `{fixtures}` the committed fixtures folder,
    /// `{preds}` a predictions CSV for every mini head (see [`predictions`]).
    pub args: &'static [&'static str],
    /// Extra arguments that make it write its outputs (for the read-only test),
    /// and the files (relative to `{out}`) it must then have written.
    pub write_args: &'static [&'static str],
    /// The files it writes with `write_args`, relative to `{out}`.
    pub writes: &'static [&'static str],
    /// The aspects it must flag (exit 1 or 2, naming the file) when broken.
    /// For the others it must only not panic, hang or blow up.
    pub checks: &'static [Aspect],
}

/// Every subcommand that reads a release, one entry each. Add a new one here and
/// the hostile corpus, the read-only test and the no-panic sweep cover it. (`diff`
/// is not here: its exit 1 means "the copies differ", which every altered copy does;
/// tests/it/diff.rs covers it. Nor `manifest`, which reads files in path order, so
/// the bound tests' "first file named" differs; tests/it/manifest.rs covers it.)
pub const SUBCOMMANDS: &[Sub] = &[
    Sub {
        name: "inspect",
        args: &["inspect", "{release}", "--format", "json"],
        write_args: &["-o", "{out}/inspect.json"],
        writes: &["inspect.json"],
        checks: &[Aspect::Listing, Aspect::Npz, Aspect::Csv, Aspect::CsvRows],
    },
    Sub {
        name: "verify",
        args: &[
            "verify",
            "{release}",
            "--expect",
            "{fixtures}/mini/expected.json",
            "--format",
            "json",
        ],
        write_args: &["-o", "{out}/verify.json"],
        writes: &["verify.json"],
        checks: &[
            Aspect::Listing,
            Aspect::Npz,
            Aspect::Csv,
            Aspect::CsvRows,
            Aspect::ImageName,
        ],
    },
    Sub {
        name: "verify-deep",
        args: &[
            "verify",
            "{release}",
            "--deep",
            "--expect",
            "{fixtures}/mini/expected.json",
            "--format",
            "json",
        ],
        write_args: &["-o", "{out}/verify.json"],
        writes: &["verify.json"],
        checks: &[
            Aspect::Listing,
            Aspect::Npz,
            Aspect::Csv,
            Aspect::CsvRows,
            Aspect::Image,
            Aspect::ImageName,
        ],
    },
    Sub {
        name: "stats",
        args: &["stats", "{release}", "--format", "json"],
        write_args: &["-o", "{out}/stats.json", "--plot", "{out}/plots"],
        writes: &["plots", "stats.json"],
        checks: &[Aspect::Npz, Aspect::Csv, Aspect::CsvRows],
    },
    Sub {
        name: "show",
        args: &[
            "show",
            "{release}",
            "Boy_at_Rajshahi_(2010)_0.jpg",
            "--out",
            "{out}/show.png",
        ],
        write_args: &[],
        writes: &["show.png"],
        checks: &[Aspect::Npz, Aspect::Image],
    },
    Sub {
        name: "eval",
        args: &[
            "eval",
            "{release}",
            "{preds}",
            "--split",
            "all",
            "--bootstrap",
            "100",
            "--format",
            "json",
        ],
        write_args: &["-o", "{out}/eval.json"],
        writes: &["eval.json"],
        checks: &[Aspect::Npz, Aspect::Csv, Aspect::CsvRows],
    },
    Sub {
        name: "rederive",
        args: &["rederive", "{release}", "--format", "json"],
        write_args: &["-o", "{out}/rederive.json", "--out", "{out}/rederive.csv"],
        writes: &["rederive.csv", "rederive.json"],
        // None: an unreadable annotation is a `failed` sample, named on stderr
        // (see docs/robustness.md), so only no panic/hang/blow-up is checked here.
        checks: &[],
    },
    Sub {
        name: "export",
        args: &[
            "export",
            "{release}",
            "--to",
            "table",
            "--out",
            "{out}/export",
        ],
        write_args: &[],
        writes: &["export"],
        // An annotation that cannot be read, or metadata that cannot be parsed,
        // fails the whole export (a training label is never invented).
        checks: &[Aspect::Npz, Aspect::Csv],
    },
    Sub {
        name: "apply",
        args: &[
            "apply",
            "{release}",
            "{fixtures}/review/second_annotator.csv",
            "--out",
            "{out}/fixed",
        ],
        write_args: &[],
        writes: &["fixed"],
        // Only no panic, hang or blow-up: a broken file apply copies is copied as
        // it is (verify of the copy names it), one it rewrites fails the run.
        checks: &[],
    },
    Sub {
        name: "review-report",
        args: &[
            "review",
            "{release}",
            "--corrections",
            "{fixtures}/review/second_annotator.csv",
            "--report",
            "--format",
            "json",
        ],
        write_args: &["-o", "{out}/agreement.json"],
        writes: &["agreement.json"],
        checks: &[],
    },
];

/// The address-space cap (KiB) each CLI run gets through `ulimit -v`. An
/// attempt to allocate past it makes the run abort (a signal, not exit 1/2),
/// which the tests catch. With two rayon threads and two malloc arenas, the
/// mini release needs well under a quarter of it.
pub const ADDRESS_SPACE_KIB: u64 = 512 * 1024;

/// The wall-clock cap per CLI run.
pub const RUN_TIMEOUT: Duration = Duration::from_secs(60);

/// What one bounded CLI run did.
#[derive(Debug)]
pub struct Run {
    /// The command line, for messages.
    pub line: String,
    /// The exit code (None when killed by a signal).
    pub code: Option<i32>,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
    /// Wall time.
    pub elapsed: Duration,
}

impl Run {
    /// Both streams.
    pub fn all(&self) -> String {
        format!("{}\n{}", self.stdout, self.stderr)
    }

    /// Panics unless the run ended by itself with a code in `codes` and no panic message.
    pub fn assert_sane(&self, codes: &[i32]) {
        assert!(
            !self.all().contains("panicked"),
            "{}: panicked\n{}",
            self.line,
            self.stderr
        );
        // Past the cap an allocation either aborts ("memory allocation of N
        // bytes failed", and a signal) or, in `read_to_end`, comes back as an
        // "out of memory" I/O error that would otherwise pass as a clean refusal.
        let all = self.all();
        assert!(
            !all.contains("memory allocation of") && !all.contains("out of memory"),
            "{}: ran out of the {ADDRESS_SPACE_KIB} KiB address space\n{}",
            self.line,
            all
        );
        match self.code {
            Some(c) if codes.contains(&c) => {}
            other => panic!(
                "{}: exit {other:?}, expected one of {codes:?}\nstdout:\n{}\nstderr:\n{}",
                self.line, self.stdout, self.stderr
            ),
        }
    }
}

/// Runs the CLI with `args` under an address-space cap and a timeout, in `cwd`.
/// stdout and stderr go to files (no pipe can fill and stall the child).
pub fn run_cli(args: &[String], cwd: &Path) -> Run {
    let bin = bin_path();
    let logs = tempfile::tempdir().unwrap();
    let out_path = logs.path().join("stdout");
    let err_path = logs.path().join("stderr");
    let line = format!("bengal-hp {}", args.join(" "));
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""
        ))
        .arg(bin)
        .args(args)
        .current_dir(cwd)
        .env("RAYON_NUM_THREADS", "2")
        .env("MALLOC_ARENA_MAX", "2")
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .expect("spawn sh");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > RUN_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{line}: still running after {RUN_TIMEOUT:?} (a hang?)");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let elapsed = start.elapsed();
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    Run {
        line,
        code: status.code(),
        stdout: read(&out_path),
        stderr: read(&err_path),
        elapsed,
    }
}

/// A subcommand's arguments with the placeholders filled in.
pub fn fill(args: &[&str], release: &Path, out: &Path) -> Vec<String> {
    args.iter()
        .map(|a| {
            a.replace("{release}", &release.display().to_string())
                .replace("{out}", &out.display().to_string())
                .replace(
                    "{fixtures}",
                    concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures"),
                )
                .replace("{preds}", &predictions().display().to_string())
        })
        .collect()
}

/// Every regular file under `dir` (relative, `/`-separated) with its bytes.
pub fn files_of(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in walkdir::WalkDir::new(dir).sort_by_file_name() {
        let e = e.unwrap();
        if e.file_type().is_file() {
            let rel = e.path().strip_prefix(dir).unwrap();
            let rel = rel.to_str().unwrap().replace('\\', "/");
            out.insert(rel, std::fs::read(e.path()).unwrap());
        }
    }
    out
}

/// Writes a zip holding `entries` (name, bytes), deflated, in order. Names are
/// written as given (the zip writer refuses duplicates: use [`patch_bytes`]).
pub fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) {
    let f = std::fs::File::create(path).unwrap();
    let mut z = zip::ZipWriter::new(f);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in entries {
        z.start_file(name.as_str(), opts).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
}

/// The mini release as zip entries under a top folder `Bengal-HP_RU/`.
pub fn mini_entries() -> Vec<(String, Vec<u8>)> {
    files_of(&mini())
        .into_iter()
        .map(|(k, v)| (format!("Bengal-HP_RU/{k}"), v))
        .collect()
}

/// Replaces every occurrence of `from` by `to` (same length) in `bytes`.
pub fn patch_bytes(bytes: &mut [u8], from: &[u8], to: &[u8]) -> usize {
    assert_eq!(from.len(), to.len());
    let mut n = 0;
    let mut i = 0;
    while i + from.len() <= bytes.len() {
        if &bytes[i..i + from.len()] == from {
            bytes[i..i + from.len()].copy_from_slice(to);
            n += 1;
            i += from.len();
        } else {
            i += 1;
        }
    }
    n
}

fn u16_at(b: &[u8], i: usize) -> usize {
    u16::from_le_bytes([b[i], b[i + 1]]) as usize
}

fn u32_at(b: &[u8], i: usize) -> usize {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]) as usize
}

/// The byte offsets of a named entry's central-directory record and local
/// header, found by walking the central directory from the end record
/// (PKWARE APPNOTE 4.3.12, 4.3.16; no zip64).
pub fn entry_headers(bytes: &[u8], name: &str) -> (usize, usize) {
    let eocd = (0..=bytes.len() - 22)
        .rev()
        .find(|&i| bytes[i..i + 4] == *b"PK\x05\x06")
        .expect("end of central directory");
    let count = u16_at(bytes, eocd + 10);
    let mut at = u32_at(bytes, eocd + 16);
    for _ in 0..count {
        assert_eq!(&bytes[at..at + 4], b"PK\x01\x02");
        let n = u16_at(bytes, at + 28);
        let extra = u16_at(bytes, at + 30);
        let comment = u16_at(bytes, at + 32);
        if &bytes[at + 46..at + 46 + n] == name.as_bytes() {
            return (at, u32_at(bytes, at + 42));
        }
        at += 46 + n + extra + comment;
    }
    panic!("no entry {name}");
}

/// Sets general-purpose flag bits of a named entry (bit 0: encrypted).
pub fn set_entry_flags(bytes: &mut [u8], name: &str, bits: u16) {
    let (central, local) = entry_headers(bytes, name);
    for at in [central + 8, local + 6] {
        let v = u16::from_le_bytes([bytes[at], bytes[at + 1]]) | bits;
        bytes[at..at + 2].copy_from_slice(&v.to_le_bytes());
    }
}

/// Rewrites the declared uncompressed size of a named entry (a lying header).
pub fn set_entry_size(bytes: &mut [u8], name: &str, size: u32) {
    let (central, local) = entry_headers(bytes, name);
    for at in [central + 24, local + 22] {
        bytes[at..at + 4].copy_from_slice(&size.to_le_bytes());
    }
}

/// Start of the central directory.
pub fn central_directory_offset(bytes: &[u8]) -> usize {
    let eocd = (0..=bytes.len() - 22)
        .rev()
        .find(|&i| bytes[i..i + 4] == *b"PK\x05\x06")
        .expect("end of central directory");
    u32_at(bytes, eocd + 16)
}

/// A version 1.0 `.npy` payload with a literal header dict and raw data.
pub fn npy(header_dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = header_dict.as_bytes().to_vec();
    let total = 10 + h.len() + 1;
    let pad = (64 - total % 64) % 64;
    h.extend(std::iter::repeat_n(b' ', pad));
    h.push(b'\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h);
    out.extend(data);
    out
}

/// An in-memory `.npz` (stored, uncompressed) holding `arrays` as `name.npy`.
pub fn npz(arrays: &[(&str, Vec<u8>)]) -> Vec<u8> {
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, bytes) in arrays {
        z.start_file(format!("{name}.npy"), opts).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap().into_inner()
}

/// Little-endian f64 bytes.
pub fn f64s(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The mini `train.csv` with the `description` of its first data row (line 2)
/// replaced by `len` bytes of `x`: same rows, same sources, one long field.
pub fn csv_with_long_field(len: usize) -> Vec<u8> {
    let bytes = std::fs::read(mini().join("train.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(&bytes[..]);
    let header = rdr.headers().unwrap().clone();
    let col = header.iter().position(|h| h == "description").unwrap();
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).unwrap();
    for (i, r) in rdr.records().enumerate() {
        let r = r.unwrap();
        let row: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(j, f)| {
                if i == 0 && j == col {
                    "x".repeat(len)
                } else {
                    f.to_string()
                }
            })
            .collect();
        w.write_record(&row).unwrap();
    }
    w.into_inner().unwrap()
}

/// A predictions CSV for every head of the mini release (train and test): the
/// stored angles plus one degree of yaw, written once per test process.
pub fn predictions() -> &'static Path {
    static FILE: std::sync::OnceLock<(tempfile::TempDir, PathBuf)> = std::sync::OnceLock::new();
    let (_, p) = FILE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("preds.csv");
        let r = bengal_hp::release::Release::open(mini()).unwrap();
        let schema = r.detect_schema().unwrap();
        let mut w = csv::Writer::from_path(&p).unwrap();
        w.write_record(["image", "yaw", "pitch", "roll"]).unwrap();
        for split in bengal_hp::Split::ALL {
            for s in r.samples(split, &schema) {
                let s = s.unwrap();
                let pose = s.annotation.pose.unwrap();
                w.write_record([
                    s.image.clone(),
                    (pose.yaw + 1.0).to_string(),
                    pose.pitch.to_string(),
                    pose.roll.to_string(),
                ])
                .unwrap();
            }
        }
        w.flush().unwrap();
        (dir, p)
    });
    p
}

/// A black `width` × `height` PNG.
pub fn png(width: u32, height: u32) -> Vec<u8> {
    let img = image::GrayImage::new(width, height);
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .expect("encode png");
    out.into_inner()
}

// ---- the eval reference fixtures (fixtures/eval, written by make_reference.py) ----

/// A file of `fixtures/eval`.
pub fn eval_fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/eval")
        .join(name)
}

/// The reference labels (`fixtures/eval/labels.csv`).
pub fn eval_labels() -> Vec<bengal_hp::commands::eval::Label> {
    let mut r = csv::Reader::from_path(eval_fixture("labels.csv")).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let f = |i: usize| rec[i].parse::<f64>().unwrap();
            bengal_hp::commands::eval::Label {
                image: rec[0].to_string(),
                split: rec[1].parse().unwrap(),
                pose: bengal_hp::EulerAngles::new(f(2), f(3), f(4)),
                uploader: Some(rec[5].to_string()),
            }
        })
        .collect()
}

/// The bootstrap draws numpy made (`fixtures/eval/indices_*.csv`), one row per resample.
pub fn eval_indices(name: &str) -> Vec<Vec<u32>> {
    std::fs::read_to_string(eval_fixture(name))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
}

/// One model's predictions from `fixtures/eval`, named by the file's stem.
pub fn eval_model(
    file: &str,
    opts: &bengal_hp::commands::eval::EvalOptions,
) -> (String, bengal_hp::commands::eval::Predictions) {
    let p = bengal_hp::commands::eval::read_predictions(&eval_fixture(file), opts).unwrap();
    (file.trim_end_matches(".csv").to_string(), p)
}

/// Compares a report's JSON with numpy's: the same keys and shapes, numbers within
/// `tol` (relative above 1), everything else equal; `at` names the place in messages.
pub fn assert_json_close(got: &serde_json::Value, want: &serde_json::Value, at: &str, tol: f64) {
    use serde_json::Value;
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            let mut gk: Vec<&String> = g.keys().collect();
            let mut wk: Vec<&String> = w.keys().collect();
            gk.sort();
            wk.sort();
            assert_eq!(gk, wk, "keys at {at}");
            for (k, wv) in w {
                assert_json_close(&g[k], wv, &format!("{at}.{k}"), tol);
            }
        }
        (Value::Array(g), Value::Array(w)) => {
            assert_eq!(g.len(), w.len(), "length at {at}");
            for (i, (gv, wv)) in g.iter().zip(w).enumerate() {
                assert_json_close(gv, wv, &format!("{at}[{i}]"), tol);
            }
        }
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            assert!(
                (g - w).abs() <= tol * w.abs().max(1.0),
                "{at}: got {g}, numpy {w}"
            );
        }
        _ => assert_eq!(got, want, "at {at}"),
    }
}

/// Entries of `dir` whose names start with `.` (a command's staging folders).
pub fn hidden_entries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect()
}

/// Ctrl-C in the middle of a write: polls every `poll` (for at most 60 s) until
/// `ready()` while `child` (spawned with its stderr piped) still runs, sends it
/// SIGINT, waits for it to end (at most 60 s more) and checks that it stopped
/// as interrupted: exit 2 and "interrupted; nothing was written". Returns its
/// stderr. `what` names the command in a failure.
#[cfg(unix)]
pub fn interrupt_when(
    child: &mut std::process::Child,
    what: &str,
    poll: Duration,
    mut ready: impl FnMut() -> bool,
) -> String {
    let start = Instant::now();
    while !ready() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{what} ended before it was interrupted"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{what}: nothing to interrupt after 60 s"
        );
        std::thread::sleep(poll);
    }
    // SAFETY: kill(2) on the child's pid, which has not been reaped yet.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let waited = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if waited.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("{what} did not stop after SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("interrupted; nothing was written"),
        "{stderr}"
    );
    stderr
}
