//! The read-only guarantee: running every subcommand of `crate::support::SUBCOMMANDS`
//! on a release (folder and zip) changes no byte, time stamp or file of it and
//! of the folder around it, and writes only the outputs asked for, atomically
//! (no temporary left behind) and never over an existing file without --force.

// Runs the binary under `sh -c 'ulimit -v …'` (and makes symbolic links): Unix only.
#![cfg(unix)]

use std::collections::BTreeMap;
use std::path::Path;
use std::time::SystemTime;

use crate::support::*;

/// Every path under `dir` (folders too) → (kind, size, mtime, BLAKE3 of the bytes).
fn snapshot(dir: &Path) -> BTreeMap<String, (char, u64, SystemTime, String)> {
    let mut out = BTreeMap::new();
    for e in walkdir::WalkDir::new(dir).sort_by_file_name() {
        let e = e.unwrap();
        let rel = e.path().strip_prefix(dir).unwrap().display().to_string();
        let meta = std::fs::symlink_metadata(e.path()).unwrap();
        let (kind, hash) = if meta.is_file() {
            let bytes = std::fs::read(e.path()).unwrap();
            ('f', blake3::hash(&bytes).to_hex().to_string())
        } else if meta.is_dir() {
            ('d', String::new())
        } else {
            ('l', String::new())
        };
        let size = if kind == 'd' { 0 } else { meta.len() };
        out.insert(rel, (kind, size, meta.modified().unwrap(), hash));
    }
    out
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn no_subcommand_writes_into_the_release_or_anywhere_unasked() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let root = data.join("Bengal-HP_RU");
    copy_tree(&mini(), &root);
    let zip = data.join("Bengal-HP_RU.zip");
    write_zip(&zip, &mini_entries());
    // Make the release read-only on disk too? No: the point is that the tool
    // does not try; a writable copy shows an attempt instead of hiding it.
    let before = snapshot(&data);
    assert!(before.len() > 100, "the snapshot covers the release");
    let cwd = tmp.path().join("cwd");
    std::fs::create_dir(&cwd).unwrap();
    for sub in SUBCOMMANDS {
        for (i, release) in [&root, &zip].into_iter().enumerate() {
            let out = tmp.path().join(format!("out-{}-{i}", sub.name));
            std::fs::create_dir(&out).unwrap();
            let mut args = fill(sub.args, release, &out);
            args.extend(fill(sub.write_args, release, &out));

            // Once, writing the outputs.
            let run = run_cli(&args, &cwd);
            run.assert_sane(&[0]);
            let mut want: Vec<String> = sub.writes.iter().map(|s| s.to_string()).collect();
            want.sort();
            assert_eq!(
                listing(&out),
                want,
                "{}: outputs (and nothing else)",
                run.line
            );
            // Files only: the folder's own time stamp moves when a refused
            // write removes its temporary file.
            let files = |d: &Path| {
                let mut m = snapshot(d);
                m.retain(|_, v| v.0 == 'f');
                m
            };
            let written = files(&out);

            // Again: the outputs exist, so it must refuse and leave them alone.
            let again = run_cli(&args, &cwd);
            again.assert_sane(&[2]);
            assert!(
                again.stderr.contains("--force") || again.stderr.contains("exists"),
                "{}: no word about the existing output\n{}",
                again.line,
                again.stderr
            );
            assert_eq!(
                files(&out),
                written,
                "{}: overwrote without --force",
                again.line
            );

            // With --force it replaces them, still leaving no temporary file.
            args.push("--force".into());
            let forced = run_cli(&args, &cwd);
            forced.assert_sane(&[0]);
            assert_eq!(
                listing(&out),
                want,
                "{}: outputs after --force",
                forced.line
            );

            assert_eq!(snapshot(&data), before, "{}: the release changed", run.line);
            assert!(
                listing(&cwd).is_empty(),
                "{}: wrote into the working directory",
                run.line
            );
        }
    }
}

/// `synth` reads no release; it must write only under `--out`, refuse to
/// write into a non-empty folder or over a file without `--force`, and leave
/// the working directory alone.
#[test]
fn synth_writes_only_where_asked() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path().join("cwd");
    std::fs::create_dir(&cwd).unwrap();
    for (target, extra) in [("out", &[][..]), ("out.zip", &["--zip"][..])] {
        let out = tmp.path().join(target);
        let mut args = vec![
            "synth".to_string(),
            "--out".into(),
            out.display().to_string(),
            "-q".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let before: Vec<String> = listing(tmp.path());
        run_cli(&args, &cwd).assert_sane(&[0]);
        let mut after = before.clone();
        after.push(target.to_string());
        after.sort();
        assert_eq!(listing(tmp.path()), after, "only {target} appeared");
        assert!(
            listing(&cwd).is_empty(),
            "synth wrote into the working directory"
        );
        let written = snapshot(&out);
        let again = run_cli(&args, &cwd);
        again.assert_sane(&[2]);
        assert!(again.stderr.contains("--force"), "{}", again.stderr);
        assert_eq!(snapshot(&out), written, "{target} changed without --force");
        args.push("--force".into());
        run_cli(&args, &cwd).assert_sane(&[0]);
        assert_eq!(listing(tmp.path()), after);
    }
}

/// Issue 26: "inside the release" compares devices and inodes, so a bind mount
/// of the release folder (the same folder under another path) is seen through.
/// Runs each command in a private mount namespace (`unshare -rm`); where the
/// machine offers none the test says so and checks nothing.
#[test]
fn a_bind_mount_of_the_release_is_inside_it() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("data/Bengal-HP_RU");
    copy_tree(&mini(), &root);
    let view = tmp.path().join("view");
    std::fs::create_dir(&view).unwrap();
    let probe = std::process::Command::new("unshare")
        .args(["-rm", "sh", "-c", "mount --bind \"$0\" \"$1\""])
        .arg(&root)
        .arg(&view)
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!("no private mount namespace here (unshare -rm): not checked");
        return;
    }
    let before = snapshot(&root);
    let bin = crate::support::bin_path();
    let v = view.display().to_string();
    let cases: Vec<Vec<String>> = vec![
        vec![
            "export".into(),
            root.display().to_string(),
            "--to".into(),
            "table".into(),
            "--out".into(),
            format!("{v}/train/labels"),
        ],
        vec![
            "verify".into(),
            root.display().to_string(),
            "-o".into(),
            format!("{v}/verify.json"),
        ],
        vec![
            "manifest".into(),
            root.display().to_string(),
            "-o".into(),
            format!("{v}/manifest.json"),
        ],
        #[cfg(feature = "plot")]
        vec![
            "stats".into(),
            root.display().to_string(),
            "--plot".into(),
            format!("{v}/plots"),
        ],
        vec![
            "export".into(),
            root.display().to_string(),
            "--to".into(),
            "table".into(),
            "--out".into(),
            v.clone(),
            "--force".into(),
        ],
    ];
    for args in cases {
        let o = std::process::Command::new("unshare")
            .args([
                "-rm",
                "sh",
                "-c",
                "mount --bind \"$0\" \"$1\" && shift && exec \"$@\"",
            ])
            .arg(&root)
            .arg(&view)
            .arg(bin)
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("the release"), "{args:?}: {err}");
        assert_eq!(snapshot(&root), before, "{args:?} wrote into the release");
    }
}
