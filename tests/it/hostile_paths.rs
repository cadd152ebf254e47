//! Outputs and paths under attack (first filed as issue 17): outputs aimed into the release, non-regular
//! files and links leaving the release. Each run is bounded in time and address
//! space by `crate::support::run_cli` (see docs/robustness.md).

// Runs the binary under `sh -c 'ulimit -v …'` and makes FIFOs and links: Unix only.
#![cfg(unix)]

use std::path::Path;

use crate::support::*;

/// A writable copy of the mini release at `dir/Bengal-HP_RU`.
fn mini_copy(dir: &Path) -> std::path::PathBuf {
    let root = dir.join("Bengal-HP_RU");
    copy_tree(&mini(), &root);
    root
}

/// Zips the folder `root` into `zip` with every entry under `prefix`.
fn zip_dir(root: &Path, zip: &Path, prefix: &str) {
    let entries: Vec<(String, Vec<u8>)> = files_of(root)
        .into_iter()
        .map(|(k, v)| (format!("{prefix}{k}"), v))
        .collect();
    write_zip(zip, &entries);
}

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Every output flag, as `(args, out)` with `{r}` for the release and `{o}` for the output.
const OUTPUT_FLAGS: &[&[&str]] = &[
    &["verify", "{r}", "-o", "{o}"],
    &["inspect", "{r}", "-o", "{o}"],
    &["stats", "{r}", "-o", "{o}"],
    &["stats", "{r}", "--plot", "{o}"],
    &["show", "{r}", "--grid", "2", "--out", "{o}.png"],
    &["rederive", "{r}", "--out", "{o}"],
    &["diff", "{r}", "{r}", "--out", "{o}"],
    &["diff", "{r}", "{r}", "-o", "{o}"],
    &["manifest", "{r}", "-o", "{o}"],
];

fn fill_in(cmd: &[&str], release: &Path, out: &Path, force: bool) -> Vec<String> {
    let mut v: Vec<String> = cmd
        .iter()
        .map(|a| {
            a.replace("{r}", &release.display().to_string())
                .replace("{o}", &out.display().to_string())
        })
        .collect();
    if force {
        v.push("--force".into());
    }
    v
}

#[test]
fn outputs_inside_the_release_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let zip = d.path().join("rel.zip");
    zip_dir(&root, &zip, "Bengal-HP_RU/");
    let before = files_of(&root);
    let zip_bytes = std::fs::read(&zip).unwrap();
    for cmd in OUTPUT_FLAGS {
        for force in [false, true] {
            // Into the folder (a new file, and over an existing one with --force).
            for out in [root.join("report"), root.join("train.csv")] {
                let out = if cmd.iter().any(|a| a.ends_with(".png")) {
                    out.with_extension("")
                } else {
                    out
                };
                let r = run_cli(&fill_in(cmd, &root, &out, force), d.path());
                r.assert_sane(&[2]);
                assert!(
                    r.stderr.contains("is inside the release being read"),
                    "{}\n{}",
                    r.line,
                    r.stderr
                );
            }
            // Over the archive itself (`verify rel.zip -o rel.zip --force`).
            if !cmd.iter().any(|a| a.ends_with(".png") || *a == "--plot") {
                let r = run_cli(&fill_in(cmd, &zip, &zip, force), d.path());
                r.assert_sane(&[2]);
                assert!(
                    r.stderr.contains("is the release archive being read"),
                    "{}\n{}",
                    r.line,
                    r.stderr
                );
            }
        }
    }
    assert_eq!(files_of(&root), before, "the release folder changed");
    assert_eq!(std::fs::read(&zip).unwrap(), zip_bytes, "the zip changed");
    // Outside the release the same output is written.
    let out = d.path().join("report.json");
    let r = run_cli(&fill_in(OUTPUT_FLAGS[0], &zip, &out, false), d.path());
    r.assert_sane(&[0, 1]);
    assert!(out.is_file());
}

#[test]
fn force_writes_through_dev_stdout_and_never_renames_over_a_link() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    // /dev/stdout (a link to the run's stdout file) is written through.
    let r = run_cli(
        &args(&[
            "inspect",
            root.to_str().unwrap(),
            "-o",
            "/dev/stdout",
            "--force",
        ]),
        d.path(),
    );
    r.assert_sane(&[0, 1]);
    assert!(r.stdout.contains("train"), "{}", r.stdout);
    assert!(Path::new("/dev/stdout").exists());
    // A link to a regular file outside: its target is replaced, the link stays.
    let real = d.path().join("real.json");
    std::fs::write(&real, b"old").unwrap();
    let link = d.path().join("link.json");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let line = args(&[
        "inspect",
        root.to_str().unwrap(),
        "-o",
        link.to_str().unwrap(),
    ]);
    let r = run_cli(&line, d.path());
    r.assert_sane(&[2]);
    assert!(r.stderr.contains("already exists"), "{}", r.stderr);
    let mut forced = line.clone();
    forced.push("--force".into());
    run_cli(&forced, d.path()).assert_sane(&[0, 1]);
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_ne!(std::fs::read(&real).unwrap(), b"old");
}

/// Runs every subcommand of `crate::support::SUBCOMMANDS` on `release`; each must end
/// by itself within the caps, exit 1 or 2 when `fails` (else 0 or 1), and
/// never print `never` (text the release must not leak).
fn every_subcommand(release: &Path, fails: bool, never: Option<&str>) -> Vec<Run> {
    let out = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for sub in SUBCOMMANDS {
        let r = run_cli(&fill(sub.args, release, out.path()), out.path());
        if fails && sub.checks.contains(&Aspect::Csv) {
            r.assert_sane(&[1, 2]);
        } else {
            r.assert_sane(&[0, 1, 2]);
        }
        if let Some(text) = never {
            assert!(
                !r.all().contains(text),
                "{}: leaked {text}\n{}",
                r.line,
                r.all()
            );
        }
        runs.push(r);
    }
    runs
}

fn inspect_json(release: &Path) -> String {
    let out = tempfile::tempdir().unwrap();
    let r = run_cli(
        &args(&["inspect", release.to_str().unwrap(), "--format", "json"]),
        out.path(),
    );
    r.assert_sane(&[1]);
    r.stdout
}

#[test]
fn a_fifo_named_train_csv_does_not_hang() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    std::fs::remove_file(root.join("train.csv")).unwrap();
    let c = std::ffi::CString::new(root.join("train.csv").to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    let runs = every_subcommand(&root, true, None);
    for r in runs.iter().filter(|r| r.line.contains(" verify ")) {
        assert!(
            r.all()
                .contains("train.csv: a FIFO (named pipe), not a regular file (skipped)"),
            "{}\n{}",
            r.line,
            r.all()
        );
    }
    assert!(inspect_json(&root).contains("a FIFO (named pipe), not a regular file (skipped)"));
}

#[test]
fn train_csv_linked_to_dev_zero_is_not_read() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    std::fs::remove_file(root.join("train.csv")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", root.join("train.csv")).unwrap();
    for r in every_subcommand(&root, true, None) {
        // Reading 256 MiB of zeros takes far longer than listing the mini release.
        assert!(
            !r.all().contains("larger than the limit"),
            "{}\n{}",
            r.line,
            r.all()
        );
    }
    assert!(inspect_json(&root)
        .contains("train.csv: symbolic link leaving the release (to /dev/zero; not followed)"));
}

#[test]
fn a_csv_linked_outside_the_release_is_not_read() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let secret = d.path().join("secret.csv");
    std::fs::write(&secret, "SECRET_TOKEN,x\n1,2\n").unwrap();
    std::fs::remove_file(root.join("test.csv")).unwrap();
    std::os::unix::fs::symlink(&secret, root.join("test.csv")).unwrap();
    every_subcommand(&root, true, Some("SECRET_TOKEN"));
    let json = inspect_json(&root);
    assert!(
        json.contains("test.csv: symbolic link leaving the release"),
        "{json}"
    );
}

#[test]
fn a_folder_linked_to_sys_is_not_walked() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    std::os::unix::fs::symlink("/sys", root.join("train/sys")).unwrap();
    // A link that stays inside the release is followed (an extra file, listed).
    std::os::unix::fs::symlink("../train.csv", root.join("train/copy.csv")).unwrap();
    let json = inspect_json(&root);
    assert!(
        json.contains("train/sys: symbolic link leaving the release (to /sys; not followed)"),
        "{json}"
    );
    let out = tempfile::tempdir().unwrap();
    let r = run_cli(&fill(SUBCOMMANDS[1].args, &root, out.path()), out.path());
    r.assert_sane(&[0, 1]);
    assert!(
        r.elapsed < std::time::Duration::from_secs(20),
        "{:?}",
        r.elapsed
    );
    assert!(r.stdout.contains("train/copy.csv"), "{}", r.stdout);
}

/// The mini release with one extra deflated array of `mib` MiB of zeros
/// (`descr`) added to the usual annotation file: a 262 KB file in the issue.
fn with_zero_array(dir: &Path, descr: &str, mib: usize) -> std::path::PathBuf {
    use std::io::Write;
    let root = mini_copy(dir);
    let path = root.join("train/npz_train/Boy_at_Rajshahi_(2010)_0.npz");
    let old = std::fs::read(&path).unwrap();
    let mut src = zip::ZipArchive::new(std::io::Cursor::new(old)).unwrap();
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for i in 0..src.len() {
        w.raw_copy_file(src.by_index(i).unwrap()).unwrap();
    }
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(true);
    w.start_file("junk.npy", opts).unwrap();
    let bytes = mib << 20;
    let item = if descr.ends_with('8') { 8 } else { 4 };
    let dict = format!(
        "{{'descr': '{descr}', 'fortran_order': False, 'shape': ({},), }}",
        bytes / item
    );
    let header = npy(&dict, &[]);
    w.write_all(&header).unwrap();
    let chunk = vec![0u8; 1 << 20];
    for _ in 0..mib {
        w.write_all(&chunk).unwrap();
    }
    let out = w.finish().unwrap().into_inner();
    assert!(out.len() < 2 << 20, "{} bytes", out.len());
    std::fs::write(&path, out).unwrap();
    root
}

#[test]
fn an_npz_with_a_huge_zero_array_is_bounded() {
    for descr in ["<f8", "<f4"] {
        let d = tempfile::tempdir().unwrap();
        let root = with_zero_array(d.path(), descr, 255);
        // Every subcommand stays inside the address-space cap (512 MiB), which
        // decoding the array as f64 (255 MiB or 510 MiB) beside its bytes would break.
        let runs = every_subcommand(&root, false, None);
        // stats reads only the schema's keys: the junk array is never decoded.
        let stats = runs.iter().find(|r| r.line.contains(" stats ")).unwrap();
        assert_eq!(stats.code, Some(0), "{}\n{}", stats.line, stats.all());
        // verify reads the same keys: the same answer as stats, within the same cap.
        let verify = runs.iter().find(|r| r.line.contains(" verify ")).unwrap();
        assert_eq!(verify.code, Some(0), "{}", verify.all());
    }
}

/// A zip of the mini release whose central directory gains `copies` records
/// of `train.csv`'s, renamed `train.cs0`…, all pointing at its one local entry
/// (the "better zip bomb" shape: many entries, one compressed body).
fn overlapping_zip(copies: usize) -> Vec<u8> {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("rel.zip");
    write_zip(&p, &mini_entries());
    let mut b = std::fs::read(&p).unwrap();
    let name = "Bengal-HP_RU/train.csv";
    let (central, _) = entry_headers(&b, name);
    let len = 46
        + name.len()
        + u16::from_le_bytes([b[central + 30], b[central + 31]]) as usize
        + u16::from_le_bytes([b[central + 32], b[central + 33]]) as usize;
    let record = b[central..central + len].to_vec();
    let eocd = b.len() - 22;
    assert_eq!(&b[eocd..eocd + 4], b"PK\x05\x06");
    let tail = b.split_off(eocd);
    for i in 0..copies {
        let mut r = record.clone();
        let at = 46 + name.len() - 1;
        r[at] = b'0' + (i % 10) as u8;
        r[at - 1] = b'a' + (i / 10 % 26) as u8;
        b.extend(r);
    }
    let mut tail = tail;
    let count = u16::from_le_bytes([tail[10], tail[11]]) as usize + copies;
    let size = u32::from_le_bytes(tail[12..16].try_into().unwrap()) as usize + copies * len;
    tail[8..10].copy_from_slice(&(count as u16).to_le_bytes());
    tail[10..12].copy_from_slice(&(count as u16).to_le_bytes());
    tail[12..16].copy_from_slice(&(size as u32).to_le_bytes());
    b.extend(tail);
    b
}

#[test]
fn overlapping_zip_entries_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let zip = d.path().join("bomb.zip");
    std::fs::write(&zip, overlapping_zip(200)).unwrap();
    for sub in SUBCOMMANDS {
        let r = run_cli(&fill(sub.args, &zip, d.path()), d.path());
        r.assert_sane(&[2]);
        assert!(
            r.stderr.contains("overlap in the archive"),
            "{}\n{}",
            r.line,
            r.stderr
        );
        assert!(
            r.elapsed < std::time::Duration::from_secs(10),
            "{:?}",
            r.elapsed
        );
    }
}

#[test]
fn a_zip_declaring_far_more_than_it_holds_is_refused() {
    // 8 × 250 MiB of zeros (about 2 MB deflated): past 200× + 1 GiB in all, refused at open.
    let d = tempfile::tempdir().unwrap();
    let zip = d.path().join("z.zip");
    let mut entries = mini_entries();
    let mut line = vec!["verify".to_string(), zip.display().to_string()];
    for i in 0..8 {
        entries.push((
            format!("Bengal-HP_RU/extra/zeros{i}.bin"),
            vec![0u8; 250 << 20],
        ));
    }
    write_zip(&zip, &entries);
    let r = run_cli(&line, d.path());
    r.assert_sane(&[2]);
    assert!(
        r.stderr
            .contains("a zip bomb? (raise it with --max-zip-ratio)"),
        "{}",
        r.stderr
    );
    line.extend(["--max-zip-ratio".into(), "100000".into()]);
    run_cli(&line, d.path()).assert_sane(&[0, 1]);
}

#[test]
fn zip_names_are_normalised_before_the_duplicate_test() {
    for (a, b) in [
        ("Bengal-HP_RU/train.csv", "./Bengal-HP_RU/train.csv"),
        ("Bengal-HP_RU/train.csv", "Bengal-HP_RU//train.csv"),
        ("Bengal-HP_RU/test.csv", "Bengal-HP_RU\\test.csv"),
    ] {
        let d = tempfile::tempdir().unwrap();
        let zip = d.path().join("dup.zip");
        let mut entries = mini_entries();
        let bytes = entries.iter().find(|(n, _)| n == a).unwrap().1.clone();
        entries.push((b.to_string(), bytes));
        write_zip(&zip, &entries);
        let r = run_cli(&args(&["verify", zip.to_str().unwrap()]), d.path());
        r.assert_sane(&[2]);
        assert!(
            r.stderr
                .contains("several entries under one name once normalised"),
            "{b}: {}",
            r.stderr
        );
    }
}

#[test]
fn an_all_encrypted_zip_says_encrypted() {
    let d = tempfile::tempdir().unwrap();
    let zip = d.path().join("enc.zip");
    let entries = mini_entries();
    write_zip(&zip, &entries);
    let mut b = std::fs::read(&zip).unwrap();
    for (name, _) in &entries {
        set_entry_flags(&mut b, name, 1);
    }
    std::fs::write(&zip, b).unwrap();
    let r = run_cli(&args(&["verify", zip.to_str().unwrap()]), d.path());
    r.assert_sane(&[2]);
    assert!(
        r.stderr.contains("is encrypted (password-protected)"),
        "{}",
        r.stderr
    );
}

#[test]
fn stderr_on_a_full_device_exits_2_without_a_panic() {
    let d = tempfile::tempdir().unwrap();
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let mini = mini();
    let out = d.path().join("v.json");
    for line in [
        // An error message, and a "wrote …" note after a good run.
        vec![
            "verify".to_string(),
            d.path().join("nothing").display().to_string(),
        ],
        args(&[
            "verify",
            mini.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]),
    ] {
        let status = std::process::Command::new(crate::support::bin_path())
            .args(&line)
            .stdout(std::process::Stdio::null())
            .stderr(full())
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(2), "{line:?}");
    }
    assert!(out.is_file(), "the report was still written");
}

#[test]
fn an_8_mb_csv_header_is_refused_quickly_and_not_echoed() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let mut csv = "c,".repeat(4 << 20);
    csv.push_str("\nx\n");
    std::fs::write(root.join("train.csv"), csv).unwrap();
    for sub in SUBCOMMANDS
        .iter()
        .filter(|s| s.checks.contains(&Aspect::Csv))
    {
        let r = run_cli(&fill(sub.args, &root, d.path()), d.path());
        r.assert_sane(&[1, 2]);
        assert!(
            r.all().contains(
                "the header has 8388608 bytes in 4194305 columns, more than the limit of 1048576 (is it a metadata CSV?)"
            ),
            "{}\n{}",
            r.line,
            &r.all()[..r.all().len().min(2000)]
        );
        // The promise of docs/robustness.md is 60 s; the refusal takes well under a
        // second on a quiet machine, 10-20 s in a debug build under a load of 20.
        assert!(
            r.elapsed < std::time::Duration::from_secs(60),
            "{}: {:?}",
            r.line,
            r.elapsed
        );
        assert!(
            r.all().len() < 64 << 10,
            "{}: {} bytes of output",
            r.line,
            r.all().len()
        );
    }
}

#[test]
fn a_wide_header_without_a_file_column_is_shown_cut() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let header: Vec<String> = (0..5000).map(|i| format!("col\x1b[2J{i}")).collect();
    std::fs::write(root.join("train.csv"), format!("{}\n", header.join(","))).unwrap();
    let r = run_cli(&args(&["stats", root.to_str().unwrap()]), d.path());
    r.assert_sane(&[1]);
    let all = r.all();
    assert!(all.contains("no file-name column"), "{all}");
    assert!(all.contains("col\\u{1b}[2J19, … 4980 more)"), "{all}");
    assert!(
        !all.contains('\x1b'),
        "an escape sequence reached the terminal"
    );
    assert!(all.len() < 64 << 10, "{} bytes", all.len());
}

#[test]
fn max_csv_rows_bounds_the_rows() {
    let d = tempfile::tempdir().unwrap();
    let mini = mini();
    let line = args(&["stats", mini.to_str().unwrap(), "--max-csv-rows", "3"]);
    let r = run_cli(&line, d.path());
    r.assert_sane(&[1, 2]);
    assert!(
        r.all().contains(
            "train.csv:5: 4 rows or more, more than the limit of 3 (raise it with --max-csv-rows)"
        ),
        "{}",
        r.all()
    );
    let ok = args(&["stats", mini.to_str().unwrap(), "--max-csv-rows", "28"]);
    run_cli(&ok, d.path()).assert_sane(&[0]);
}

#[test]
fn a_truncated_zip_of_stored_npz_says_truncated() {
    let d = tempfile::tempdir().unwrap();
    let zip = d.path().join("rel.zip");
    let f = std::fs::File::create(&zip).unwrap();
    let mut z = zip::ZipWriter::new(f);
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, bytes) in mini_entries() {
        use std::io::Write;
        z.start_file(name.as_str(), opts).unwrap();
        z.write_all(&bytes).unwrap();
    }
    z.finish().unwrap();
    let b = std::fs::read(&zip).unwrap();
    std::fs::write(&zip, &b[..b.len() * 6 / 10]).unwrap();
    let r = run_cli(&args(&["inspect", zip.to_str().unwrap()]), d.path());
    r.assert_sane(&[2]);
    assert!(
        r.stderr.contains("the download is truncated"),
        "{}",
        r.stderr
    );
}

#[test]
fn a_link_to_itself_is_named_once() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let link = root.join("train/npz_train/self.npz");
    std::os::unix::fs::symlink("self.npz", &link).unwrap();
    let json = inspect_json(&root);
    let shown = link.display().to_string();
    assert!(json.contains("Too many levels of symbolic links"), "{json}");
    let line = json
        .lines()
        .find(|l| l.contains("Too many levels"))
        .unwrap();
    assert_eq!(line.matches(&shown).count(), 1, "{line}");
}

/// A maze of links with no loop (levels x0 … x24, each with links `a` and `b` to the
/// next: 2^24 paths) is walked once per folder, by device and inode: inspect, verify
/// and manifest finish in seconds and say which folders were reached again.
#[test]
fn a_symlink_maze_is_walked_once_per_folder() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let maze = root.join("train/maze");
    std::fs::create_dir(&maze).unwrap();
    for level in 0..=24 {
        std::fs::create_dir(maze.join(format!("x{level}"))).unwrap();
    }
    for level in 0..24 {
        for link in ["a", "b"] {
            std::os::unix::fs::symlink(
                format!("../x{}", level + 1),
                maze.join(format!("x{level}/{link}")),
            )
            .unwrap();
        }
    }
    let out = tempfile::tempdir().unwrap();
    let r = run_cli(
        &args(&["inspect", root.to_str().unwrap(), "--format", "json"]),
        out.path(),
    );
    r.assert_sane(&[0, 1]);
    assert!(
        r.elapsed < std::time::Duration::from_secs(20),
        "{:?}",
        r.elapsed
    );
    assert!(
        r.stdout
            .contains("a folder reached again through a symbolic link"),
        "{}",
        r.stdout
    );
    for cmd in [
        vec!["verify", root.to_str().unwrap()],
        vec!["manifest", root.to_str().unwrap(), "-o", "-"],
    ] {
        let r = run_cli(&args(&cmd), out.path());
        r.assert_sane(&[0, 1]);
        assert!(
            r.elapsed < std::time::Duration::from_secs(20),
            "{cmd:?}: {:?}",
            r.elapsed
        );
    }
}

/// A file name with terminal control characters (`ESC ] 0 ; … BEL` retitles a
/// terminal) is printed escaped on a pipe as on a terminal: in inspect's list of files
/// that could not be read, in rederive's and verify's output, and in the messages of
/// apply and review --report about a corrections row naming it.
#[test]
fn control_characters_in_names_are_escaped_on_a_pipe() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let evil = "\u{1b}]0;owned\u{7}";
    std::fs::write(
        root.join(format!("train/npz_train/{evil}.npz")),
        b"not a zip",
    )
    .unwrap();
    let corrections = d.path().join("c.csv");
    std::fs::write(
        &corrections,
        format!(
            "image,split,yaw,pitch,roll,status,annotator,utc,note\n\
             {evil}.jpg,train,999,0,0,corrected,x,2026-01-01T00:00:00Z,\n"
        ),
    )
    .unwrap();
    let out = tempfile::tempdir().unwrap();
    let r = root.to_str().unwrap();
    let c = corrections.to_str().unwrap();
    let fixed = out.path().join("fixed");
    for cmd in [
        vec!["inspect", r],
        vec!["verify", r],
        vec!["rederive", r],
        vec!["stats", r],
        vec!["apply", r, c, "--out", fixed.to_str().unwrap()],
        vec!["review", r, "--corrections", c, "--report"],
    ] {
        let run = run_cli(&args(&cmd), out.path());
        run.assert_sane(&[0, 1, 2]);
        assert!(
            !run.stdout.contains('\u{1b}') && !run.stderr.contains('\u{1b}'),
            "{cmd:?} printed a raw ESC:\n{}\n{}",
            run.stdout,
            run.stderr
        );
    }
    let run = run_cli(&args(&["inspect", r]), out.path());
    assert!(
        run.stdout.contains("\\u{1b}]0;owned\\u{7}.npz"),
        "{}",
        run.stdout
    );
}
