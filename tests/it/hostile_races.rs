//! Files and folders of a folder release swapped for links to outside it while a
//! reading command runs (a process beside the tool, as an attacker who controls the
//! download could run): every read goes beneath the release folder
//! (`release::beneath`), so no run ever reads the outside file. A run that meets
//! the swap fails naming the file; one that does not is unchanged.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::support::*;

/// Bytes no release file holds: a file outside the release the links point to.
fn outside_bytes() -> Vec<u8> {
    b"OUTSIDE-THE-RELEASE ".repeat(64)
}

/// Swaps, until `stop`, either the image `name` of the train split for a link to
/// `outside/name` (`folder == false`), or the whole train image folder for a link to
/// `outside` (`folder == true`), and back; the swaps are renames, so the release
/// always holds one or the other (the folder swap has a moment with neither).
fn swapper(
    root: PathBuf,
    scratch: PathBuf,
    outside: PathBuf,
    name: String,
    folder: bool,
    stop: Arc<AtomicBool>,
    swaps: Arc<AtomicUsize>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let images = root.join("train/images_train");
        let target = images.join(&name);
        let real = scratch.join("real.jpg");
        std::fs::copy(&target, &real).unwrap();
        let held = scratch.join("held_images");
        let mut k = 0u64;
        while !stop.load(Ordering::Relaxed) {
            k += 1;
            if folder {
                std::fs::rename(&images, &held).unwrap();
                std::os::unix::fs::symlink(&outside, &images).unwrap();
                std::thread::sleep(Duration::from_micros(300 + (k % 7) * 150));
                std::fs::remove_file(&images).unwrap();
                std::fs::rename(&held, &images).unwrap();
            } else {
                let link = scratch.join("link.jpg");
                std::os::unix::fs::symlink(outside.join(&name), &link).unwrap();
                std::fs::rename(&link, &target).unwrap();
                std::thread::sleep(Duration::from_micros(300 + (k % 7) * 150));
                let back = scratch.join("back.jpg");
                std::fs::hard_link(&real, &back).unwrap();
                std::fs::rename(&back, &target).unwrap();
            }
            swaps.fetch_add(1, Ordering::Relaxed);
            std::thread::sleep(Duration::from_micros(200 + (k % 5) * 200));
        }
    })
}

struct Race {
    _dir: tempfile::TempDir,
    base: PathBuf,
    root: PathBuf,
    name: String,
}

/// A copy of the mini release, an outside folder holding every train image name
/// with [`outside_bytes`], and the name to swap.
fn race() -> Race {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::canonicalize(dir.path()).unwrap();
    let root = mini_copy(&base);
    let outside = base.join("outside");
    std::fs::create_dir(&outside).unwrap();
    let mut names: Vec<String> = std::fs::read_dir(root.join("train/images_train"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    for n in &names {
        std::fs::write(outside.join(n), outside_bytes()).unwrap();
    }
    std::fs::create_dir(base.join("scratch")).unwrap();
    Race {
        base,
        root,
        name: names[0].clone(),
        _dir: dir,
    }
}

/// Runs `check(run)` for `runs` runs of `args(k)` (which may name files under
/// `race.base`) while the swapper swaps; returns how many runs met the swap (failed).
fn under_swaps(
    race: &Race,
    folder: bool,
    runs: usize,
    args: &dyn Fn(usize) -> Vec<String>,
    check: &dyn Fn(usize, &Run),
) -> usize {
    let stop = Arc::new(AtomicBool::new(false));
    let swaps = Arc::new(AtomicUsize::new(0));
    let h = swapper(
        race.root.clone(),
        race.base.join("scratch"),
        race.base.join("outside"),
        race.name.clone(),
        folder,
        stop.clone(),
        swaps.clone(),
    );
    let mut failed = 0;
    for k in 0..runs {
        let run = run_cli(&args(k), &race.base);
        if run.code != Some(0) {
            failed += 1;
        }
        check(k, &run);
    }
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert!(swaps.load(Ordering::Relaxed) > runs, "the swapper ran");
    failed
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn manifest_never_records_a_file_outside_the_release_swapped_in_during_the_run() {
    for folder in [false, true] {
        let race = race();
        let outside = sha256_hex(&outside_bytes());
        let root = race.root.display().to_string();
        let base = race.base.clone();
        under_swaps(
            &race,
            folder,
            15,
            &|k| {
                vec![
                    "manifest".into(),
                    root.clone(),
                    "-o".into(),
                    base.join(format!("m{k}.json")).display().to_string(),
                ]
            },
            &|k, run| {
                run.assert_sane(&[0, 1, 2]);
                if let Ok(text) = std::fs::read_to_string(base.join(format!("m{k}.json"))) {
                    assert!(
                        !text.contains(&outside),
                        "run {k} (folder {folder}) recorded the outside file"
                    );
                }
                if run.code != Some(0) {
                    assert!(
                        ["outside the release", "leaving the release", "No such file"]
                            .iter()
                            .any(|w| run.all().contains(w)),
                        "run {k}: exit {:?}: {}",
                        run.code,
                        run.all()
                    );
                }
            },
        );
    }
}

#[test]
fn show_never_draws_a_file_outside_the_release_swapped_in_during_the_run() {
    for folder in [false, true] {
        let race = race();
        let root = race.root.display().to_string();
        let base = race.base.clone();
        let name = race.name.clone();
        under_swaps(
            &race,
            folder,
            15,
            &|k| {
                vec![
                    "show".into(),
                    root.clone(),
                    name.clone(),
                    "--out".into(),
                    base.join(format!("s{k}.png")).display().to_string(),
                ]
            },
            &|k, run| {
                run.assert_sane(&[0, 2]);
                // The outside bytes are no image: had they been read, the decoder
                // would have said so.
                assert!(
                    !run.all().contains("could not be determined"),
                    "run {k} (folder {folder}) read the outside file: {}",
                    run.all()
                );
            },
        );
    }
}

#[test]
fn apply_never_copies_a_file_outside_the_release_swapped_in_during_the_run() {
    for folder in [false, true] {
        let race = race();
        let csv = race.base.join("fix.csv");
        std::fs::write(
            &csv,
            "image,split,yaw,pitch,roll,status,annotator,utc,note\n\
             DSC_4190_1.jpg,train,10,10,10,corrected,A,2026-12-22T00:00:00Z,\n",
        )
        .unwrap();
        let root = race.root.display().to_string();
        let base = race.base.clone();
        let name = race.name.clone();
        let outside = outside_bytes();
        let copies = AtomicUsize::new(0);
        under_swaps(
            &race,
            folder,
            15,
            &|k| {
                vec![
                    "apply".into(),
                    root.clone(),
                    csv.display().to_string(),
                    "--out".into(),
                    base.join(format!("a{k}")).display().to_string(),
                ]
            },
            &|k, run| {
                run.assert_sane(&[0, 1, 2]);
                let copy: &Path = &base.join(format!("a{k}"));
                if run.code == Some(0) {
                    copies.fetch_add(1, Ordering::Relaxed);
                    let got = std::fs::read(copy.join("train/images_train").join(&name)).unwrap();
                    assert_ne!(
                        got, outside,
                        "run {k} (folder {folder}) copied the outside file"
                    );
                } else {
                    assert!(
                        !copy.exists(),
                        "run {k}: a failed apply left {}",
                        copy.display()
                    );
                }
            },
        );
        let _ = copies.load(Ordering::Relaxed);
    }
}
