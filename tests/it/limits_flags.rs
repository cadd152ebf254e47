//! Each resource bound of `bengal_hp::release::limits::Limits` is enforced where the
//! reading happens and can be moved with its flag, for every subcommand in
//! `crate::support::SUBCOMMANDS` that reads what it bounds.

// Runs the binary under `sh -c 'ulimit -v …'` (and makes symbolic links): Unix only.
#![cfg(unix)]

use std::path::{Path, PathBuf};

use crate::support::*;

struct Fixture {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    zip: PathBuf,
    out: PathBuf,
}

/// The mini release (folder and zip), with `train.csv` replaced if asked.
fn fixture(train_csv: Option<Vec<u8>>) -> Fixture {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("Bengal-HP_RU");
    copy_tree(&mini(), &dir);
    if let Some(b) = train_csv {
        std::fs::write(dir.join("train.csv"), b).unwrap();
    }
    let zip = tmp.path().join("release.zip");
    let entries: Vec<(String, Vec<u8>)> = files_of(&dir)
        .into_iter()
        .map(|(k, v)| (format!("Bengal-HP_RU/{k}"), v))
        .collect();
    write_zip(&zip, &entries);
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    Fixture {
        _tmp: tmp,
        dir,
        zip,
        out,
    }
}

/// Runs `sub` with `extra` flags, its outputs in a fresh folder under `out`.
fn run_with(sub: &Sub, release: &Path, out: &Path, extra: &[&str]) -> Run {
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let out = out.join(format!("run-{n}"));
    std::fs::create_dir(&out).unwrap();
    let out = out.as_path();
    let mut args = fill(sub.args, release, out);
    args.extend(extra.iter().map(|s| s.to_string()));
    run_cli(&args, out)
}

fn largest_file(dir: &Path) -> u64 {
    files_of(dir)
        .values()
        .map(|v| v.len() as u64)
        .max()
        .unwrap()
}

#[test]
fn max_entry_bytes_refuses_larger_files_and_the_flag_raises_it() {
    let f = fixture(None);
    let largest = largest_file(&f.dir);
    for sub in SUBCOMMANDS {
        for release in [&f.dir, &f.zip] {
            let run = run_with(sub, release, &f.out, &["--max-entry-bytes", "4096"]);
            run.assert_sane(&[1, 2]);
            let all = run.all();
            assert!(
                all.contains("more than the limit of 4096") && all.contains("--max-entry-bytes"),
                "{}: no word about the limit\n{all}",
                run.line
            );
            assert!(
                all.contains("Ashik_Karim_(cropped)_0.npz"),
                "{}: names the (first) file\n{all}",
                run.line
            );
            let ok = run_with(
                sub,
                release,
                &f.out,
                &["--max-entry-bytes", &largest.to_string()],
            );
            ok.assert_sane(&[0]);
        }
    }
}

#[test]
fn max_csv_field_refuses_longer_fields_and_the_flag_raises_it() {
    let f = fixture(Some(csv_with_long_field(5000)));
    for sub in SUBCOMMANDS
        .iter()
        .filter(|s| s.checks.contains(&Aspect::Csv))
    {
        for release in [&f.dir, &f.zip] {
            let run = run_with(sub, release, &f.out, &["--max-csv-field", "4096"]);
            run.assert_sane(&[1, 2]);
            let all = run.all();
            let want = "train.csv:2: a field of 5000 bytes, more than the limit of 4096 (raise it with --max-csv-field)";
            assert!(all.contains(want), "{}: wanted {want:?}\n{all}", run.line);
            run_with(sub, release, &f.out, &["--max-csv-field", "5000"]).assert_sane(&[0]);
        }
    }
}

#[test]
fn max_entries_refuses_larger_releases_and_the_flag_raises_it() {
    let f = fixture(None);
    let n = files_of(&f.dir).len();
    for sub in SUBCOMMANDS {
        let run = run_with(sub, &f.zip, &f.out, &["--max-entries", "10"]);
        run.assert_sane(&[2]);
        assert!(
            run.stderr.contains(&format!(
                "{n} entries, more than the limit of 10 (raise it with --max-entries)"
            )),
            "{}\n{}",
            run.line,
            run.stderr
        );
        let run = run_with(sub, &f.dir, &f.out, &["--max-entries", "10"]);
        run.assert_sane(&[2]);
        assert!(
            run.stderr.contains(
                "11 files or more, more than the limit of 10 (raise it with --max-entries)"
            ),
            "{}\n{}",
            run.line,
            run.stderr
        );
        for release in [&f.dir, &f.zip] {
            run_with(sub, release, &f.out, &["--max-entries", &n.to_string()]).assert_sane(&[0]);
        }
    }
}

/// Subcommands that decode images must refuse one over `--max-image-pixels`
/// (the mini images are at least 32×32 pixels) and accept it with a higher bound.
/// The bound itself is tested on the library in tests/hostile.rs.
#[test]
fn max_image_pixels_applies_to_every_subcommand_that_decodes_images() {
    let f = fixture(None);
    for sub in SUBCOMMANDS
        .iter()
        .filter(|s| s.checks.contains(&Aspect::Image))
    {
        for release in [&f.dir, &f.zip] {
            let run = run_with(sub, release, &f.out, &["--max-image-pixels", "1000"]);
            run.assert_sane(&[1, 2]);
            assert!(
                run.all().contains("--max-image-pixels"),
                "{}\n{}",
                run.line,
                run.all()
            );
            run_with(sub, release, &f.out, &["--max-image-pixels", "100000000"]).assert_sane(&[0]);
        }
    }
}
