//! `bengal-hp stats` on the mini release, as a folder and as a zip, against the
//! numbers fixtures/stats/make_mini_reference.py computed with numpy from the
//! release's files (fixtures/stats/mini_expected.json), in every format; the
//! hand-checked counts of fixtures/mini/expected.json; `--plot`; unreadable files.

use std::path::Path;

use crate::support::{close, mini_dir, mini_zip, reference, run, s};
use serde_json::Value;

const SPLITS: [&str; 3] = ["train", "test", "all"];
const ANGLES: [&str; 3] = ["yaw", "pitch", "roll"];
const STATS: [&str; 9] = [
    "mean", "std", "min", "p5", "p25", "median", "p75", "p95", "max",
];

fn stats_json(path: &str, extra: &[&str]) -> Value {
    let mut args = vec!["stats", path, "--format", "json"];
    args.extend_from_slice(extra);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "stderr: {err}");
    serde_json::from_str(&out).expect("one JSON document")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The JSON report against the numpy reference for one bin width.
fn check_json(got: &Value, width: &str) {
    let want = &reference()[width]["splits"];
    for split in SPLITS {
        let (g, w) = (&got["splits"][split], &want[split]);
        for k in ["head_images", "source_images", "uploaders"] {
            assert_eq!(g[k], w[k], "{split} {k}");
        }
        for a in ANGLES {
            for st in STATS {
                let (x, y) = (f(&g["angles"][a][st]), f(&w["angles"][a][st]));
                assert!(close(x, y, 1e-9), "{split} {a} {st}: {x} vs numpy {y}");
            }
            assert_eq!(
                g["angles"][a]["histogram"], w["angles"][a]["histogram"],
                "{split} {a} histogram"
            );
        }
        for k in ["yaw_abs_gt_45", "yaw_abs_gt_60"] {
            assert_eq!(g[k]["count"], w[k]["count"], "{split} {k}");
            assert!(close(f(&g[k]["share"]), f(&w[k]["share"]), 1e-12));
        }
        for k in [
            "image_width",
            "image_height",
            "bbox_rel_width",
            "bbox_rel_height",
        ] {
            assert_eq!(g[k]["n"], w[k]["n"], "{split} {k} n");
            for st in STATS {
                let (x, y) = (f(&g[k][st]), f(&w[k][st]));
                assert!(close(x, y, 1e-9), "{split} {k} {st}: {x} vs numpy {y}");
            }
        }
        assert_eq!(
            g["coverage"]["heads_linked"], w["heads_linked"],
            "{split} linked"
        );
        assert_eq!(
            g["head_images_per_source"]["max"], w["head_images_per_source_max"],
            "{split} heads per source"
        );
        let lic: serde_json::Map<String, Value> = g["licenses"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| {
                (
                    l["license"].as_str().unwrap_or("(not given)").to_string(),
                    l["count"].clone(),
                )
            })
            .collect();
        assert_eq!(Value::Object(lic), w["licenses"], "{split} licences");
        let years: serde_json::Map<String, Value> = g["capture_years"]
            .as_array()
            .unwrap()
            .iter()
            .map(|y| {
                (
                    y["year"]
                        .as_i64()
                        .map(|v| v.to_string())
                        .unwrap_or("(not given)".into()),
                    y["count"].clone(),
                )
            })
            .collect();
        assert_eq!(Value::Object(years), w["capture_years"], "{split} years");
    }
    let md = &got["missing_data"];
    assert_eq!(md["annotations"], 0);
    assert_eq!(md["images"], 0);
    assert_eq!(md["metadata"], 0);
}

/// Hand-checked counts (fixtures/mini/expected.json, the generator's own record).
fn check_hand_counts(got: &Value) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/expected.json");
    let e: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    for split in ["train", "test"] {
        for k in ["head_images", "source_images", "uploaders"] {
            assert_eq!(got["splits"][split][k], e[k][split], "{split} {k}");
        }
    }
    assert_eq!(got["splits"]["train"]["head_images"], 56);
    assert_eq!(got["splits"]["test"]["head_images"], 16);
    assert_eq!(got["splits"]["all"]["head_images"], 72);
    assert_eq!(got["splits"]["all"]["source_images"], 35);
    assert_eq!(got["splits"]["all"]["uploaders"], 11);
}

#[test]
fn json_matches_numpy_on_folder_and_zip() {
    let tmp = tempfile::tempdir().unwrap();
    let zip = mini_zip(tmp.path());
    for path in [mini_dir(), zip] {
        let got = stats_json(s(&path), &[]);
        check_json(&got, "15");
        check_hand_counts(&got);
        // The same report whichever way the release is read.
        let wide = stats_json(s(&path), &["--bin-width", "25"]);
        check_json(&wide, "25");
    }
}

/// A printed table: title and rows of cells.
struct Printed {
    title: String,
    rows: Vec<Vec<String>>,
}

/// A CSV table read strictly (a header, every row as long), as rows of cells by column name.
fn read_csv_table(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::ReaderBuilder::new()
        .flexible(false)
        .from_reader(text.as_bytes());
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// The CSV tables (`--table all`) against the numpy reference, at full
/// precision: counts exactly, summaries to 1e-9, histogram counts exactly.
fn check_csv_tables(dir: &Path) {
    let want = &reference()["15"]["splits"];
    let read = |name: &str| read_csv_table(&std::fs::read_to_string(dir.join(name)).unwrap());
    let (h, counts) = read("counts.csv");
    assert_eq!(h, ["quantity", "train", "test", "all"]);
    let row = |name: &str| -> Vec<String> {
        counts
            .iter()
            .find(|r| r[0] == name)
            .unwrap_or_else(|| panic!("no row {name:?}"))
            .clone()
    };
    for key in ["head_images", "source_images", "uploaders"] {
        let r = row(key);
        for (i, split) in SPLITS.iter().enumerate() {
            assert_eq!(r[i + 1], want[split][key].to_string(), "{key} {split}");
        }
    }
    let r = row("yaw_abs_gt_45_count");
    for (i, split) in SPLITS.iter().enumerate() {
        assert_eq!(r[i + 1], want[split]["yaw_abs_gt_45"]["count"].to_string());
    }
    let (h, dist) = read("distributions.csv");
    assert_eq!(h[..3], ["split", "quantity", "n"]);
    let mut checked = 0;
    for split in SPLITS {
        for a in ANGLES {
            let r = dist
                .iter()
                .find(|r| r[0] == split && r[1] == a)
                .unwrap_or_else(|| panic!("no row {split} {a}"));
            assert_eq!(r[2], want[split]["angles"][a]["n"].to_string());
            for (k, st) in STATS.iter().enumerate() {
                assert_eq!(h[3 + k], *st);
                let printed: f64 = r[3 + k].parse().unwrap();
                let exact = f(&want[split]["angles"][a][st]);
                assert!(
                    (printed - exact).abs() <= 1e-9 * exact.abs().max(1.0),
                    "{split} {a} {st}: printed {printed}, numpy {exact}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 81);
    let (h, hist) = read("histograms.csv");
    let bins = want["all"]["angles"]["yaw"]["histogram"]
        .as_array()
        .unwrap();
    assert_eq!(hist.len(), bins.len());
    for (i, a) in ANGLES.iter().enumerate() {
        for (j, split) in SPLITS.iter().enumerate() {
            let col = 2 + 3 * i + j;
            assert_eq!(h[col], format!("{a}_{split}"));
            for (b, row) in hist.iter().enumerate() {
                assert_eq!(
                    row[col],
                    want[split]["angles"][a]["histogram"][b]["count"].to_string(),
                    "{a} {split} bin {b}"
                );
            }
        }
    }
}

fn parse_pipes(text: &str, title_prefix: &str, sep: char) -> Vec<Printed> {
    let mut out: Vec<Printed> = Vec::new();
    for line in text.lines() {
        let t = line.trim();
        if let Some(title) = t.strip_prefix(title_prefix) {
            if t.chars()
                .next()
                .is_some_and(|c| c.is_alphanumeric() || c == '#')
            {
                out.push(Printed {
                    title: title.to_string(),
                    rows: Vec::new(),
                });
                continue;
            }
        }
        let is_row = t.starts_with('|') || t.starts_with('│');
        if !is_row || t.starts_with("|-") || t.starts_with("| -") {
            continue;
        }
        let inner = t
            .strip_prefix(['|', '│'])
            .and_then(|x| x.strip_suffix(['|', '│']))
            .unwrap_or(t);
        let cells = split_cells(inner, sep);
        if cells
            .iter()
            .all(|c| c.chars().all(|ch| ch == '-' || ch == ':'))
        {
            continue;
        }
        if let Some(last) = out.last_mut() {
            last.rows.push(cells);
        }
    }
    out
}

/// Splits on `sep` not escaped by a backslash (Markdown's `\|`), unescaping.
fn split_cells(inner: &str, sep: char) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut chars = inner.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\\' && chars.peek() == Some(&sep) {
            cells.last_mut().unwrap().push(sep);
            chars.next();
        } else if c == sep {
            cells.push(String::new());
        } else {
            cells.last_mut().unwrap().push(c);
        }
    }
    cells.into_iter().map(|c| c.trim().to_string()).collect()
}

fn table<'a>(tables: &'a [Printed], title: &str) -> &'a Printed {
    tables
        .iter()
        .find(|t| t.title.starts_with(title))
        .unwrap_or_else(|| {
            panic!(
                "no table {title:?} in {:?}",
                tables.iter().map(|t| &t.title).collect::<Vec<_>>()
            )
        })
}

/// The printed tables (csv, markdown or table) against the numpy reference:
/// counts exactly, summaries to the printed decimals, histogram counts exactly.
fn check_printed(tables: &[Printed]) {
    let want = &reference()["15"]["splits"];
    let counts = table(tables, "Counts");
    let row = |name: &str| -> &Vec<String> {
        counts
            .rows
            .iter()
            .find(|r| r[0] == name)
            .unwrap_or_else(|| panic!("no row {name:?}"))
    };
    for (key, name) in [
        ("head_images", "head images"),
        ("source_images", "source images"),
        ("uploaders", "uploaders"),
    ] {
        let r = row(name);
        for (i, split) in SPLITS.iter().enumerate() {
            assert_eq!(r[i + 1], want[split][key].to_string(), "{name} {split}");
        }
    }
    let r = row("|yaw| > 45, head images");
    for (i, split) in SPLITS.iter().enumerate() {
        assert_eq!(r[i + 1], want[split]["yaw_abs_gt_45"]["count"].to_string());
    }

    let dist = table(tables, "Distributions");
    let mut checked = 0;
    for split in SPLITS {
        for a in ANGLES {
            let r = dist
                .rows
                .iter()
                .find(|r| r[0] == split && r[1] == a)
                .unwrap_or_else(|| panic!("no row {split} {a}"));
            assert_eq!(r[2], want[split]["angles"][a]["n"].to_string());
            for (k, st) in STATS.iter().enumerate() {
                let printed: f64 = r[3 + k].parse().unwrap();
                let exact = f(&want[split]["angles"][a][st]);
                assert!(
                    (printed - exact).abs() <= 0.0005 + 1e-9,
                    "{split} {a} {st}: printed {printed}, numpy {exact}"
                );
                checked += 1;
            }
        }
        let r = dist
            .rows
            .iter()
            .find(|r| r[0] == split && r[1] == "image width (px)")
            .unwrap();
        let printed: f64 = r[3].parse().unwrap();
        assert!((printed - f(&want[split]["image_width"]["mean"])).abs() <= 0.005 + 1e-9);
    }
    assert_eq!(checked, 81);

    let hist = table(tables, "Angle histograms");
    let bins = want["all"]["angles"]["yaw"]["histogram"]
        .as_array()
        .unwrap();
    // Header row first, then one row per bin.
    assert_eq!(hist.rows.len(), bins.len() + 1);
    for (i, a) in ANGLES.iter().enumerate() {
        for (j, split) in SPLITS.iter().enumerate() {
            let col = 3 + 3 * i + j;
            assert_eq!(hist.rows[0][col], format!("{a} {split}"));
            for (b, row) in hist.rows[1..].iter().enumerate() {
                assert_eq!(
                    row[col],
                    want[split]["angles"][a]["histogram"][b]["count"].to_string(),
                    "{a} {split} bin {b}"
                );
            }
        }
    }
}

#[test]
fn csv_markdown_and_table_print_the_numpy_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    let zip = mini_zip(tmp.path());
    for path in [mini_dir(), zip] {
        // CSV: one table each (issue 15), here every table into a folder.
        let dir = tmp.path().join(format!("tables-{}", path.is_dir()));
        let (code, _, err) = run(&["stats", s(&path), "--table", "all", "-o", s(&dir)]);
        assert_eq!(code, 0, "{err}");
        check_csv_tables(&dir);
        let (code, out, err) = run(&["stats", s(&path), "--format", "csv"]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(
            out,
            std::fs::read_to_string(dir.join("counts.csv")).unwrap()
        );

        let (code, out, err) = run(&["stats", s(&path), "--format", "markdown"]);
        assert_eq!(code, 0, "{err}");
        check_printed(&parse_pipes(&out, "### ", '|'));

        let (code, out, err) = run(&["stats", s(&path)]);
        assert_eq!(code, 0, "{err}");
        check_printed(&parse_pipes(&out, "", '┆'));
    }
}

#[test]
fn output_file_is_not_overwritten_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("stats.json");
    let mini = mini_dir();
    let args = ["stats", s(&mini), "--format", "json", "-o", s(&out)];
    let (code, stdout, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.is_empty());
    let v: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    check_hand_counts(&v);
    std::fs::write(&out, "keep me").unwrap();
    let (code, _, err) = run(&args);
    assert_eq!(code, 2);
    assert!(err.contains("already exists"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    let mut forced = args.to_vec();
    forced.push("--force");
    assert_eq!(run(&forced).0, 0);
    assert_ne!(std::fs::read_to_string(&out).unwrap(), "keep me");
}

#[test]
fn plot_writes_ten_figures_and_refuses_to_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("figs");
    let mini = mini_dir();
    let (code, _, err) = run(&["stats", s(&mini), "--plot", s(&dir), "-q"]);
    assert_eq!(code, 0, "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let stems = [
        "hist_pitch",
        "hist_roll",
        "hist_yaw",
        "uploaders",
        "yaw_pitch_heatmap",
    ];
    let mut want: Vec<String> = stems
        .iter()
        .flat_map(|st| [format!("{st}.png"), format!("{st}.svg")])
        .collect();
    want.sort();
    assert_eq!(names, want);
    for st in stems {
        let img = image::open(dir.join(format!("{st}.png"))).expect("a PNG");
        assert!(img.width() >= 400 && img.height() >= 300, "{st}");
        let svg = std::fs::read_to_string(dir.join(format!("{st}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{st}.svg");
    }
    let before = std::fs::read(dir.join("hist_yaw.png")).unwrap();

    let (code, _, err) = run(&["stats", s(&mini), "--plot", s(&dir), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("exists"), "{err}");
    assert_eq!(std::fs::read(dir.join("hist_yaw.png")).unwrap(), before);

    // A different bin width changes the histograms; --force replaces them.
    let (code, _, err) = run(&[
        "stats",
        s(&mini),
        "--plot",
        s(&dir),
        "--force",
        "--bin-width",
        "5",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_ne!(std::fs::read(dir.join("hist_yaw.png")).unwrap(), before);
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        10,
        "no temp files left"
    );
}

#[test]
fn unreadable_files_are_missing_data_not_a_crash() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("Bengal-HP_RU");
    crate::support::copy_tree(&mini_dir(), &root);
    let npz_dir = root.join("test/npz_test");
    let img_dir = root.join("train/images_train");
    let first = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v.remove(0)
    };
    let npz = first(&npz_dir);
    std::fs::write(&npz, b"not a zip at all").unwrap();
    let img = first(&img_dir);
    std::fs::write(&img, b"\xff\xd8garbage").unwrap();
    // A train image whose annotation is gone.
    let mut train_npz: Vec<_> = std::fs::read_dir(root.join("train/npz_train"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    train_npz.sort();
    let gone = train_npz.pop().unwrap();
    std::fs::remove_file(&gone).unwrap();

    for path in [root.clone(), {
        let z = tmp.path().join("broken.zip");
        crate::support::zip_tree(&root, &z);
        z
    }] {
        let (code, out, err) = run(&["stats", s(&path), "--format", "json"]);
        assert_eq!(code, 1, "ran, found a problem: {err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["missing_data"]["annotations"], 2);
        assert_eq!(v["missing_data"]["images"], 1);
        assert_eq!(v["missing_data"]["metadata"], 0);
        let files = v["missing_data"]["files"].as_array().unwrap();
        let names: Vec<&str> = files.iter().map(|f| f["file"].as_str().unwrap()).collect();
        let npz_name = npz.file_name().unwrap().to_str().unwrap();
        let img_name = img.file_name().unwrap().to_str().unwrap();
        assert!(names.iter().any(|n| n.ends_with(npz_name)), "{names:?}");
        assert!(names.iter().any(|n| n.ends_with(img_name)), "{names:?}");
        // Every head image is still counted; the unreadable pose is left out.
        assert_eq!(v["splits"]["all"]["head_images"], 72);
        assert_eq!(v["splits"]["test"]["angles"]["yaw"]["n"], 15);
        assert_eq!(v["splits"]["train"]["angles"]["yaw"]["n"], 55);
        assert_eq!(v["splits"]["train"]["image_width"]["n"], 55);
        let (_, table, _) = run(&["stats", s(&path)]);
        assert!(table.contains("could not be read"), "{table}");
    }

    // An unreadable metadata CSV: its split has no source rows, the rest is counted.
    std::fs::write(root.join("test.csv"), b"filename,uploader\n\xff\xfe,x\n").unwrap();
    let (code, out, err) = run(&["stats", s(&root), "--format", "json"]);
    assert_eq!(code, 1, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["missing_data"]["metadata"], 1);
    assert_eq!(v["splits"]["test"]["source_images"], 0);
    assert_eq!(v["splits"]["train"]["source_images"], 28);
    assert_eq!(v["splits"]["test"]["head_images"], 16);
}

#[test]
fn bad_arguments_exit_2() {
    let mini = mini_dir();
    let (code, _, err) = run(&["stats", s(&mini), "--bin-width", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("bin width"), "{err}");
    let (code, _, err) = run(&["stats", "/no/such/release"]);
    assert_eq!(code, 2);
    assert!(err.contains("/no/such/release"), "{err}");
}

#[test]
fn thousands_of_unreadable_files_are_counted_exactly_and_the_first_ten_thousand_listed() {
    // 5,001 head images without annotation or pixels: two problems each, 10,002.
    let dir = tempfile::tempdir().unwrap();
    let root = crate::support::mini_copy(dir.path());
    for i in 0..5001 {
        std::fs::write(
            root.join(format!("train/images_train/zz_empty_{i:05}.jpg")),
            b"",
        )
        .unwrap();
    }
    let (code, out, err) = run(&["stats", s(&root), "--format", "json"]);
    assert_eq!(code, 1, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let m = &v["missing_data"];
    assert_eq!(m["annotations"], 5001);
    assert_eq!(m["images"], 5001);
    assert_eq!(m["files"].as_array().unwrap().len(), 10_000);
    assert_eq!(m["not_listed"], 2);
    let (_, table, _) = run(&["stats", s(&root)]);
    assert!(
        table.contains("the first 10000 are listed in --format json"),
        "{table}"
    );
    // The mini release lists every file: no `not_listed` key.
    let v = stats_json(s(&mini_dir()), &[]);
    assert!(v["missing_data"].get("not_listed").is_none());
}
