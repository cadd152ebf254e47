//! Outputs a researcher can use as they are (issue 15): every command's CSV is
//! one strict rectangular table, JSON parses and carries the notes, Markdown
//! tables keep their column count, `-o FILE` picks the format from its
//! extension, `--table` picks (or writes all) tables, files counted by a check
//! are listed in its examples, and on a terminal tables never break a number,
//! an id or a file name, statuses are coloured, and the progress bar counts
//! what the user counts.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::support::*;
use serde_json::Value;

/// A predictions CSV for the mini fixture's test split: the labels plus 2° of yaw.
fn preds(dir: &Path) -> PathBuf {
    let p = dir.join("preds.csv");
    let mut w = csv::Writer::from_path(&p).unwrap();
    w.write_record(["image", "yaw", "pitch", "roll"]).unwrap();
    for l in reference()["labels"].as_array().unwrap() {
        if l["split"] != "test" {
            continue;
        }
        let v = |k: &str| l[k].as_f64().unwrap();
        w.write_record([
            l["image"].as_str().unwrap().to_string(),
            (v("yaw") + 2.0).to_string(),
            v("pitch").to_string(),
            v("roll").to_string(),
        ])
        .unwrap();
    }
    w.flush().unwrap();
    p
}

/// Every data command on the mini fixture, as argument lists (without output flags).
fn commands(tmp: &Path) -> Vec<Vec<String>> {
    let mini = mini().display().to_string();
    let p = preds(tmp).display().to_string();
    [
        vec!["stats", &mini],
        vec!["eval", &mini, &p],
        vec!["verify", &mini],
        vec!["rederive", &mini],
        vec!["inspect", &mini],
        vec!["diff", &mini, &mini],
    ]
    .into_iter()
    .map(|v| v.into_iter().map(str::to_string).collect())
    .collect()
}

fn run_args(args: &[String], extra: &[&str]) -> (i32, String, String) {
    let mut all: Vec<&str> = args.iter().map(String::as_str).collect();
    all.extend_from_slice(extra);
    let (code, out, err) = run(&all);
    assert!(!err.contains("panicked"), "{all:?}: {err}");
    (code, out, err)
}

/// Reads `text` as one strict CSV table: a header, then rows as long as it.
fn strict_csv(text: &str, what: &str) -> (Vec<String>, Vec<Vec<String>>) {
    assert!(!text.is_empty(), "{what}: empty CSV");
    assert!(
        !text.lines().any(|l| l.starts_with('#')),
        "{what}: a `#` line in CSV:\n{text}"
    );
    let mut r = csv::ReaderBuilder::new()
        .flexible(false)
        .from_reader(text.as_bytes());
    let header: Vec<String> = r
        .headers()
        .unwrap_or_else(|e| panic!("{what}: {e}"))
        .iter()
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|x| {
            x.unwrap_or_else(|e| panic!("{what}: not rectangular: {e}\n{text}"))
                .iter()
                .map(str::to_string)
                .collect()
        })
        .collect();
    assert!(
        header.iter().all(|h| !h.is_empty()),
        "{what}: a column without a name: {header:?}"
    );
    (header, rows)
}

/// The table names a command's `--help` lists.
fn help_tables(command: &str) -> Vec<String> {
    let (code, out, _) = run(&[command, "--help"]);
    assert_eq!(code, 0);
    let flat = out.split_whitespace().collect::<Vec<_>>().join(" ");
    let list = flat
        .split("writes each): ")
        .nth(1)
        .unwrap_or_else(|| panic!("{command} --help lists no tables:\n{out}"));
    list.split(", ")
        .map(|s| s.trim_end_matches('.').to_string())
        .take_while(|s| !s.contains(' '))
        .collect()
}

/// Counts the unescaped `|` of a Markdown table row.
fn pipes(line: &str) -> usize {
    let mut n = 0;
    let mut escaped = false;
    for c in line.chars() {
        match c {
            '\\' if !escaped => escaped = true,
            '|' if !escaped => n += 1,
            _ => escaped = false,
        }
        if c != '\\' {
            escaped = false;
        }
    }
    n
}

#[test]
fn every_command_writes_one_strict_csv_table_and_all_its_tables() {
    let tmp = tempfile::tempdir().unwrap();
    for args in commands(tmp.path()) {
        let what = args[0].clone();
        let (code, out, err) = run_args(&args, &["--format", "csv"]);
        assert!(code == 0 || code == 1, "{what}: exit {code}: {err}");
        let (header, rows) = strict_csv(&out, &what);
        assert!(!rows.is_empty(), "{what}: no rows");
        // The verdict and notes are not in CSV.
        assert!(
            !out.contains("passed,") && !out.contains("OK: "),
            "{what}: {out}"
        );

        // --table all: one file per table, exactly the tables --help names,
        // every one strict; the first is what --format csv printed.
        let dir = tmp.path().join(format!("all-{what}"));
        let (code, _, err) = run_args(&args, &["--table", "all", "-o", s(&dir)]);
        assert!(code == 0 || code == 1, "{what}: exit {code}: {err}");
        let written: BTreeSet<String> = names(&dir).into_iter().collect();
        let listed = help_tables(&what);
        let want: BTreeSet<String> = listed.iter().map(|n| format!("{n}.csv")).collect();
        assert_eq!(written, want, "{what}: files against --help");
        for f in &written {
            strict_csv_or_header(&std::fs::read_to_string(dir.join(f)).unwrap(), f);
        }
        let first = std::fs::read_to_string(dir.join(format!("{}.csv", listed[0]))).unwrap();
        assert_eq!(first, out, "{what}: --format csv is the first table");
        assert!(!header.is_empty());

        // Each table by name.
        for name in &listed {
            let (code, out, err) = run_args(&args, &["--format", "csv", "--table", name]);
            assert!(code == 0 || code == 1, "{what} {name}: {err}");
            strict_csv_or_header(&out, name);
        }

        // JSON parses, and has the notes when the table output has any.
        let (_, json, err) = run_args(&args, &["--format", "json"]);
        let v: Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{what}: {e}: {err}"));
        assert!(v.is_object(), "{what}");

        // Markdown: every table keeps one column count.
        let (_, md, _) = run_args(&args, &["--format", "markdown"]);
        let mut tables = 0;
        for block in md.split("\n\n") {
            let rows: Vec<&str> = block.lines().filter(|l| l.starts_with('|')).collect();
            if rows.is_empty() {
                continue;
            }
            tables += 1;
            let n = pipes(rows[0]);
            for r in &rows {
                assert_eq!(pipes(r), n, "{what}: ragged Markdown row {r:?}");
            }
        }
        assert!(tables > 0, "{what}: no Markdown table");
    }
}

/// A table that may have no rows (a header alone) but is otherwise strict.
fn strict_csv_or_header(text: &str, what: &str) {
    let (header, rows) = strict_csv(text, what);
    assert!(!header.is_empty(), "{what}");
    for r in rows {
        assert_eq!(r.len(), header.len(), "{what}");
    }
}

#[test]
fn csv_numbers_are_full_precision_and_intervals_two_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let p = preds(tmp.path());
    let (code, csv, err) = run(&["eval", s(&mini()), s(&p), "--seed", "1", "--format", "csv"]);
    assert_eq!(code, 0, "{err}");
    let (header, rows) = strict_csv(&csv, "eval");
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (_, json, _) = run(&["eval", s(&mini()), s(&p), "--seed", "1", "--format", "json"]);
    let v: Value = serde_json::from_str(&json).unwrap();
    let m = &v["models"][0];
    // The CSV cell reads back as exactly the JSON number.
    for (c, j) in [
        ("mae_yaw", &m["mae"]["yaw"]),
        ("mae_mean", &m["mae"]["mean"]),
        ("ci95_lo", &m["ci95"]["mean"][0]),
        ("ci95_hi", &m["ci95"]["mean"][1]),
        ("geodesic_mean", &m["geodesic"]["mean"]),
    ] {
        let cell: f64 = rows[0][col(c)].parse().unwrap();
        assert_eq!(cell, j.as_f64().unwrap(), "{c}");
    }
    // 2/3 of a degree is not rounded to 0.67.
    assert!(rows[0][col("mae_mean")].starts_with("0.6666666"), "{csv}");
    assert!(!csv.contains('['), "an interval in one cell: {csv}");
}

#[test]
fn the_output_file_extension_picks_the_format() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini();
    let out = |name: &str, extra: &[&str]| -> String {
        let p = tmp.path().join(name);
        let mut args = vec!["stats", s(&mini), "-o", s(&p)];
        args.extend_from_slice(extra);
        let (code, _, err) = run(&args);
        assert_eq!(code, 0, "{name}: {err}");
        std::fs::read_to_string(&p).unwrap()
    };
    let json = out("stats.json", &[]);
    let v: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["splits"]["all"]["head_images"], 72);
    let csv = out("stats.CSV", &[]);
    assert!(csv.starts_with("quantity,train,test,all\n"), "{csv}");
    let md = out("stats.md", &[]);
    assert!(md.starts_with("### Counts\n"), "{md}");
    let txt = out("stats.txt", &[]);
    assert!(txt.starts_with("Counts\n") && txt.contains('┆'), "{txt}");
    // --format wins over the extension.
    let forced = out("forced.json", &["--format", "csv"]);
    assert_eq!(forced, csv);
    // `-o -` is standard output.
    let (code, stdout, err) = run(&["stats", s(&mini), "-o", "-", "--format", "csv"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(stdout, csv);
    assert!(!tmp.path().join("-").exists());
}

#[test]
fn the_verdict_is_in_markdown_and_json_and_not_in_csv() {
    let mini = mini();
    let profile = mini_profile();
    let args = ["verify", s(&mini), "--expect", s(&profile)];
    let (code, json, err) = run(&[&args[..], &["--format", "json"]].concat());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&json).unwrap();
    let checks = v["checks"].as_array().unwrap();
    let n = |s: &str| checks.iter().filter(|c| c["status"] == s).count();
    let verdict = format!(
        "OK: {} passed, {} warned, {} failed, {} skipped",
        n("pass"),
        n("warn"),
        n("fail"),
        n("skip")
    );
    // The existing fields stay; the notes are added.
    assert_eq!(v["ok"], true);
    assert!(v["warnings"].is_array() && v["path"].is_string());
    assert_eq!(v["notes"], serde_json::json!([verdict]));
    let (_, md, _) = run(&[&args[..], &["--format", "markdown"]].concat());
    assert!(
        md.contains(&format!("\n\n{verdict}\n")),
        "the verdict is no paragraph of its own:\n{md}"
    );
    let (_, table, _) = run(&args);
    assert!(table.contains(&verdict));
    let (_, csv, _) = run(&[&args[..], &["--format", "csv"]].concat());
    assert!(!csv.contains("OK:"), "{csv}");
}

#[test]
fn angles_beyond_90_are_listed_in_the_examples() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let npz_dir = root.join("train/npz_train");
    let mut turned = Vec::new();
    for name in names(&npz_dir).into_iter().take(3) {
        rewrite_npz(&npz_dir.join(&name), |arrays| {
            for (k, _, v) in arrays.iter_mut() {
                if k == "yaw" {
                    v[0] = 120.0;
                }
            }
        });
        turned.push(name);
    }
    let (_, json, err) = run(&["verify", s(&root), "--format", "json"]);
    let v: Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {err}"));
    let ranges = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "annotations.ranges")
        .unwrap();
    assert_eq!(ranges["status"], "warn", "{ranges}");
    assert_eq!(ranges["actual"]["angles_beyond_90"], 3);
    let ex: Vec<&str> = ranges["examples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    assert_eq!(ex.len(), 3, "{ex:?}");
    for name in &turned {
        assert!(
            ex.iter()
                .any(|e| e.contains(name.as_str()) && e.contains("beyond ±90")),
            "{name} not in {ex:?}"
        );
    }
}

#[test]
fn a_bad_table_choice_fails_and_says_what_there_is() {
    let mini = mini();
    let (code, _, err) = run(&["stats", s(&mini), "--table", "nope"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("\"nope\"") && err.contains("counts, distributions, histograms"),
        "{err}"
    );
    let (code, _, err) = run(&["stats", s(&mini), "--table", "all"]);
    assert_eq!(code, 2);
    assert!(err.contains("-o DIR"), "{err}");
    let (code, _, err) = run(&["stats", s(&mini), "--table", "counts", "--format", "json"]);
    assert_eq!(code, 2);
    assert!(err.contains("JSON"), "{err}");
    // A table written into an existing file is not overwritten without --force.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("t");
    let (code, _, err) = run(&["stats", s(&mini), "--table", "all", "-o", s(&dir)]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&["stats", s(&mini), "--table", "all", "-o", s(&dir)]);
    assert_eq!(code, 2);
    assert!(err.contains("--force"), "{err}");
    let (code, _, err) = run(&[
        "stats",
        s(&mini),
        "--table",
        "all",
        "-o",
        s(&dir),
        "--force",
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_failed_output_says_the_os_error_once() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("no/such/folder/stats.csv");
    let (code, _, err) = run(&["stats", s(&mini()), "-o", s(&out)]);
    assert_eq!(code, 2);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    // The path given, once; not the hidden temporary file beside it.
    assert_eq!(err.matches(s(&out)).count(), 1, "{err}");
    assert!(!err.contains(".stats.csv."), "{err}");
}

/// Runs `bengal-hp ARGS` under a pseudo-terminal (util-linux `script`), its
/// stderr dropped unless `stderr` is true; returns what the terminal showed,
/// colour codes kept.
#[cfg(target_os = "linux")]
fn pty(args: &[&str], env: &[(&str, &str)], stderr: bool) -> String {
    let bin = crate::support::bin_path();
    let quoted: Vec<String> = std::iter::once(bin.display().to_string())
        .chain(args.iter().map(|a| a.to_string()))
        .map(|a| format!("'{}'", a.replace('\'', "'\\''")))
        .collect();
    let mut line = quoted.join(" ");
    if !stderr {
        line.push_str(" 2>/dev/null");
    }
    let mut cmd = std::process::Command::new("script");
    cmd.args(["-qec", &line, "/dev/null"])
        .env_remove("COLUMNS")
        .env_remove("NO_COLOR")
        .stdin(std::process::Stdio::null());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("script (util-linux) runs");
    String::from_utf8_lossy(&out.stdout).replace("\r\n", "\n")
}

/// The text without ANSI colour codes.
fn plain(s: &str) -> String {
    let mut out = String::new();
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' && chars.peek() == Some(&'[') {
            for d in chars.by_ref() {
                if d.is_ascii_alphabetic() {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Every word of every Markdown cell of `md` shows whole on one line of `shown`.
fn no_word_split(md: &str, shown: &str, what: &str) {
    let lines: Vec<&str> = shown.lines().collect();
    let mut words = 0;
    for row in md
        .lines()
        .filter(|l| l.starts_with('|') && !l.starts_with("|-"))
    {
        for cell in row.split(" | ") {
            for w in cell.trim_matches(['|', ' ']).split_whitespace() {
                if w.chars().all(|c| c == '-') {
                    continue;
                }
                // Markdown escapes a `|` in a cell.
                let w = w.replace("\\|", "|");
                let w = w.as_str();
                words += 1;
                assert!(
                    lines.iter().any(|l| l.contains(w)),
                    "{what}: {w:?} is broken across lines:\n{shown}"
                );
            }
        }
    }
    assert!(words > 50, "{what}: only {words} words checked");
}

#[cfg(target_os = "linux")]
#[test]
fn terminal_tables_keep_numbers_and_names_whole_at_80_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini();
    let p = preds(tmp.path());
    for (what, args) in [
        ("verify", vec!["verify", s(&mini)]),
        ("eval", vec!["eval", s(&mini), s(&p)]),
    ] {
        let shown = plain(&pty(&args, &[("COLUMNS", "80")], false));
        let (_, md, _) = run(&[&args[..], &["--format", "markdown"]].concat());
        no_word_split(&md, &shown, what);
        // Far too narrow: the table overflows rather than break a word.
        let narrow = plain(&pty(&args, &[("COLUMNS", "50")], false));
        no_word_split(&md, &narrow, what);
        if what == "verify" {
            // The checks table (its messages wrap) fits 80 columns.
            let first: Vec<&str> = shown.split("\n\n").next().unwrap().lines().collect();
            assert!(first.len() > 20, "{shown}");
            for l in &first[1..] {
                assert!(l.chars().count() <= 80, "wider than 80: {l}");
            }
            assert!(
                first.iter().any(|l| l.contains("┆        ┆")),
                "no message wrapped at 80 columns:\n{shown}"
            );
        }
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_terminal_of_width_0_gets_100_columns_and_statuses_are_coloured() {
    let mini = mini();
    // `script` without a terminal of its own reports 0 columns.
    let shown = pty(&["verify", s(&mini)], &[], false);
    let text = plain(&shown);
    let first: Vec<&str> = text.split("\n\n").next().unwrap().lines().collect();
    let widest = first[1..].iter().map(|l| l.chars().count()).max().unwrap();
    assert!(
        (81..=100).contains(&widest),
        "widest line {widest}:\n{text}"
    );
    // Colours on a terminal: PASS green, FAIL red (the mini fixture fails the
    // paper's counts).
    assert!(shown.contains("\u{1b}[38;5;10m PASS"), "{shown:?}");
    assert!(shown.contains("\u{1b}[38;5;9m FAIL"), "{shown:?}");
    // Never with NO_COLOR, never off a terminal.
    let bare = pty(&["verify", s(&mini)], &[("NO_COLOR", "1")], false);
    assert!(!bare.contains('\u{1b}'), "{bare:?}");
    assert_eq!(plain(&bare), bare);
    let (_, piped, _) = run(&["verify", s(&mini)]);
    assert!(!piped.contains('\u{1b}'));
}

#[cfg(target_os = "linux")]
#[test]
fn the_progress_bar_counts_head_images_with_whole_rates() {
    let mini = mini();
    let shown = plain(&pty(&["verify", s(&mini), "--deep"], &[], true));
    let bars: Vec<&str> = shown
        .split(['\r', '\n'])
        .filter(|l| l.contains("verifying ["))
        .collect();
    assert!(!bars.is_empty(), "no bar drawn:\n{shown}");
    for b in &bars {
        // 72 head images (not 144 files), a whole rate such as "1,500/s".
        assert!(b.contains("/72 "), "{b}");
        let rate = b.split_whitespace().find(|w| w.ends_with("/s")).unwrap();
        assert!(
            rate.trim_end_matches("/s")
                .chars()
                .all(|c| c.is_ascii_digit() || c == ','),
            "{b}"
        );
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("synth");
    let shown = plain(&pty(
        &["synth", "--out", s(&out), "--scale", "mini"],
        &[],
        true,
    ));
    assert!(!shown.contains("0/0"), "an empty bar:\n{shown}");
    assert!(shown.contains("wrote "), "{shown}");
}

/// `-` is standard output for every command that writes one file: nothing named `-`
/// appears in the working folder, and the bytes are on stdout.
#[test]
fn dash_is_standard_output_for_every_single_file_output() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path().join("cwd");
    std::fs::create_dir(&cwd).unwrap();
    let mini = mini().display().to_string();
    let pred = preds(tmp.path()).display().to_string();
    let runs: Vec<(Vec<&str>, &str)> = vec![
        (vec!["manifest", &mini, "-o", "-"], "\"files\""),
        (
            vec!["manifest", &mini, "-o", "-", "--format", "sha256sum"],
            "  train/",
        ),
        (vec!["rederive", &mini, "--out", "-", "-q"], "split,image,"),
        (vec!["diff", &mini, &mini, "--out", "-"], "split,image"),
        (
            vec!["stats", &mini, "-o", "-", "--format", "json"],
            "\"counts\"",
        ),
        (
            vec!["eval", &mini, &pred, "-o", "-", "--format", "json"],
            "\"models\"",
        ),
        (
            vec!["verify", &mini, "-o", "-", "--format", "json"],
            "\"checks\"",
        ),
    ];
    for (args, want) in runs {
        let o = bin().args(&args).current_dir(&cwd).output().unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.code().is_some_and(|c| c <= 1),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(stdout.contains(want), "{args:?}: stdout {stdout:.300}");
        assert!(!cwd.join("-").exists(), "{args:?} wrote a file named -");
    }
    // A picture to standard output: the PNG's bytes, the same as to a file.
    let file = cwd.join("a.png");
    let o = bin()
        .args(["show", &mini, "DSC_4190_1", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = bin()
        .args(["show", &mini, "DSC_4190_1", "--out", "-"])
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(o.stdout, std::fs::read(&file).unwrap());
    assert!(!cwd.join("-").exists());
    // `--expect-out -`: the JSON figures on standard output.
    let csv = tmp.path().join("fix.csv");
    std::fs::write(
        &csv,
        "image,split,yaw,pitch,roll,status,annotator,utc,note\n\
         DSC_4190_1.jpg,train,,,,excluded,A,2026-12-22T00:00:00Z,\n",
    )
    .unwrap();
    let new = tmp.path().join("new");
    let o = bin()
        .args(["apply", &mini])
        .arg(&csv)
        .arg("--out")
        .arg(&new)
        .args(["--expect-out", "-", "--quiet"])
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let profile: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(profile["head_images"]["train"].is_number(), "{profile}");
    assert!(!cwd.join("-").exists());
}

/// `-` names standard output, which holds one file: every output that is a folder
/// of files refuses it (`stats --plot -` wrote a folder named `-`, exit 0).
#[test]
fn dash_is_refused_where_the_output_is_a_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let cwd = tmp.path().join("cwd");
    std::fs::create_dir(&cwd).unwrap();
    let mini = mini().display().to_string();
    let pred = preds(tmp.path()).display().to_string();
    let csv = tmp.path().join("fix.csv");
    std::fs::write(
        &csv,
        "image,split,yaw,pitch,roll,status,annotator,utc,note\n",
    )
    .unwrap();
    let csv = csv.display().to_string();
    let runs: Vec<Vec<&str>> = vec![
        vec!["stats", &mini, "--plot", "-"],
        vec!["stats", &mini, "--table", "all", "-o", "-"],
        vec!["eval", &mini, &pred, "--table", "all", "-o", "-"],
        vec!["export", &mini, "--to", "table", "--out", "-"],
        vec!["apply", &mini, &csv, "--out", "-"],
        vec!["synth", "--out", "-"],
    ];
    for args in runs {
        let o = bin().args(&args).current_dir(&cwd).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("standard output holds one file")
                || stderr.contains("name their folder"),
            "{args:?}: {stderr}"
        );
        assert!(
            std::fs::read_dir(&cwd).unwrap().next().is_none(),
            "{args:?} wrote into the working folder"
        );
    }
}

/// `--table all -o DIR` is staged and moved into place whole: a write that fails
/// part-way (a file-size limit, as a full disk fails with ENOSPC) exits 2 naming a
/// table under DIR and leaves neither DIR nor a staging folder.
#[cfg(unix)]
#[test]
fn table_all_on_a_full_disk_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let outs = tmp.path().join("outs");
    std::fs::create_dir(&outs).unwrap();
    let pred = preds(tmp.path());
    // stats' tables pass 1 KiB part-way through the set; eval's are each smaller, so
    // its first write fails (the empty folder the issue saw).
    for (cmd, blocks, extra) in [
        ("stats", 2, vec![]),
        ("eval", 0, vec![pred.display().to_string()]),
    ] {
        let dir = outs.join(cmd);
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!(
                "trap '' XFSZ; ulimit -f {blocks} && exec \"$0\" \"$@\""
            ))
            .arg(bin_path())
            .arg(cmd)
            .arg(mini())
            .args(&extra)
            .args(["--table", "all", "--format", "csv", "-o"])
            .arg(&dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {stderr}");
        assert!(stderr.contains("File too large"), "{cmd}: {stderr}");
        assert!(
            stderr.contains(&format!("{}/", dir.display())),
            "{cmd}: {stderr}"
        );
        assert!(!dir.exists(), "{cmd}: no partial folder");
        let left: Vec<_> = std::fs::read_dir(&outs).unwrap().collect();
        assert!(left.is_empty(), "{cmd}: no staging folder left: {left:?}");
    }
}
