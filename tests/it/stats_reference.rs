//! The stats report against numbers computed independently with numpy
//! (fixtures/stats/make_reference.py wrote heads.csv, sources.csv and
//! expected.json), in every output format, plus hand-counted cases.

use std::path::{Path, PathBuf};

use bengal_hp::commands::stats::{compute, HeadRecord, SourceRecord, StatsOptions, StatsReport};
use bengal_hp::render::{render, Format};
use bengal_hp::{BBox, EulerAngles, Split};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/stats")
        .join(name)
}

fn rows(name: &str) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path(fixture(name)).expect("fixture csv");
    r.records().map(|x| x.expect("csv row")).collect()
}

fn opt_f(s: &str) -> Option<f64> {
    (!s.is_empty()).then(|| s.parse().expect("number"))
}

fn load() -> (Vec<HeadRecord>, Vec<SourceRecord>) {
    let heads = rows("heads.csv")
        .iter()
        .map(|r| {
            let pose = opt_f(&r[3])
                .map(|yaw| EulerAngles::new(opt_f(&r[2]).unwrap(), yaw, opt_f(&r[4]).unwrap()));
            let size = opt_f(&r[5]).map(|w| (w as u32, opt_f(&r[6]).unwrap() as u32));
            let bbox = opt_f(&r[7]).map(|x1| BBox {
                x1,
                y1: opt_f(&r[8]).unwrap(),
                x2: opt_f(&r[9]).unwrap(),
                y2: opt_f(&r[10]).unwrap(),
            });
            HeadRecord {
                split: r[0].parse().unwrap(),
                image: r[1].to_string(),
                pose,
                image_size: size,
                bbox,
                source: (!r[11].is_empty()).then(|| r[11].to_string()),
            }
        })
        .collect();
    let none_if_empty = |s: &str| (!s.is_empty()).then(|| s.to_string());
    let sources = rows("sources.csv")
        .iter()
        .map(|r| SourceRecord {
            split: r[0].parse().unwrap(),
            file: r[1].to_string(),
            uploader: none_if_empty(&r[2]),
            license: none_if_empty(&r[3]),
            capture_year: (!r[4].is_empty()).then(|| r[4].parse().unwrap()),
        })
        .collect();
    (heads, sources)
}

fn expected() -> Value {
    let s = std::fs::read_to_string(fixture("expected.json")).expect("expected.json");
    serde_json::from_str(&s).expect("expected json")
}

fn report_for(width: &str) -> StatsReport {
    let (heads, sources) = load();
    let opts = StatsOptions {
        bin_width: width.parse().unwrap(),
    };
    compute(&heads, &sources, &opts).expect("compute")
}

/// Every key of `want` must be in `got` with an equal value (numbers to 1e-9 relative).
fn assert_matches(got: &Value, want: &Value, path: &str) {
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            for (k, wv) in w {
                let gv = g
                    .get(k)
                    .unwrap_or_else(|| panic!("{path}.{k}: missing in report"));
                assert_matches(gv, wv, &format!("{path}.{k}"));
            }
        }
        (Value::Array(g), Value::Array(w)) => {
            assert_eq!(g.len(), w.len(), "{path}: length");
            for (i, (gv, wv)) in g.iter().zip(w).enumerate() {
                assert_matches(gv, wv, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            assert!(
                (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                "{path}: got {g}, numpy {w}"
            );
        }
        _ => assert_eq!(got, want, "{path}"),
    }
}

#[test]
fn json_matches_numpy() {
    let exp = expected();
    let widths = exp["bin_widths"].as_object().unwrap();
    assert_eq!(widths.len(), 2);
    for (width, want) in widths {
        let report = report_for(width);
        // The struct itself and the rendered JSON text.
        assert_matches(&serde_json::to_value(&report).unwrap(), want, width);
        let text = render(&report, Format::Json);
        let parsed: Value = serde_json::from_str(&text).expect("rendered json parses");
        assert_matches(&parsed, want, width);
        // The documented shape.
        let yaw = &parsed["splits"]["all"]["angles"]["yaw"];
        for k in [
            "mean", "std", "min", "p5", "p25", "median", "p75", "p95", "max",
        ] {
            assert!(yaw[k].is_number(), "{k}");
        }
        let h = yaw["histogram"].as_array().unwrap();
        assert!(h[0]["lo"].is_null() && h[h.len() - 1]["hi"].is_null());
    }
}

// ---------------------------------------------------------------------------
// Tables, parsed back from CSV, Markdown and the comfy-table text.

#[derive(Debug)]
struct Parsed {
    title: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

/// One data table of `report` (`--table NAME`) as CSV, read back strictly:
/// a header and rows all as long.
fn csv_table(report: &dyn DataTables, name: &str) -> Parsed {
    let text = report.csv(name);
    let mut r = csv::ReaderBuilder::new()
        .flexible(false)
        .from_reader(text.as_bytes());
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    Parsed {
        title: name.to_string(),
        header,
        rows,
    }
}

/// The CSV of one named table of a report.
trait DataTables {
    fn csv(&self, name: &str) -> String;
}

impl<R: bengal_hp::render::Report> DataTables for R {
    fn csv(&self, name: &str) -> String {
        let opts = bengal_hp::render::RenderOptions {
            format: Format::Csv,
            table: Some(name.to_string()),
            ..Default::default()
        };
        bengal_hp::render::render_with(self, &opts).unwrap()
    }
}

/// The CSV tables against numpy at full precision (1e-9): distributions,
/// every histogram bin, every yaw × pitch cell.
fn check_csv_tables(report: &dyn DataTables, want: &Value) {
    let sp = &want["splits"];
    // A missing value is an empty cell in CSV (`-` in the tables for people).
    let assert_cell = |cell: &str, want: &Value, decimals: i32, what: &str| {
        assert_cell(
            if cell.is_empty() { "-" } else { cell },
            want,
            decimals,
            what,
        )
    };
    let t = csv_table(report, "distributions");
    for split in SPLITS {
        for (q, ptr) in [
            ("yaw", "angles/yaw"),
            ("pitch", "angles/pitch"),
            ("roll", "angles/roll"),
            ("image_width_px", "image_width"),
            ("bbox_width_over_image_width", "bbox_rel_width"),
        ] {
            let s = sp[split].pointer(&format!("/{ptr}")).unwrap();
            let r = row(&t, &[split, q]);
            assert_cell(&r[col(&t, "n")], &s["n"], 0, "n");
            for stat in STATS {
                assert_cell(
                    &r[col(&t, stat)],
                    &s[stat],
                    9,
                    &format!("csv {split} {q} {stat}"),
                );
            }
        }
    }
    let t = csv_table(report, "histograms");
    for split in SPLITS {
        for angle in ["yaw", "pitch", "roll"] {
            let c = col(&t, &format!("{angle}_{split}"));
            let h = sp[split]["angles"][angle]["histogram"].as_array().unwrap();
            assert_eq!(t.rows.len(), h.len());
            for (r, b) in t.rows.iter().zip(h) {
                assert_cell(&r[col(&t, "lo")], &b["lo"], 9, "lo");
                assert_cell(&r[col(&t, "hi")], &b["hi"], 9, "hi");
                assert_cell(&r[c], &b["count"], 0, &format!("csv hist {angle} {split}"));
            }
        }
    }
    let t = csv_table(report, "yaw_pitch");
    for split in SPLITS {
        let counts = sp[split]["yaw_pitch"]["counts"].as_array().unwrap();
        let rows: Vec<&Vec<String>> = t.rows.iter().filter(|r| r[0] == split).collect();
        let cells: Vec<&Value> = counts.iter().flat_map(|r| r.as_array().unwrap()).collect();
        assert_eq!(rows.len(), cells.len());
        for (r, w) in rows.iter().zip(cells) {
            assert_cell(&r[col(&t, "count")], w, 0, &format!("csv joint {split}"));
        }
    }
}

/// Splits a Markdown table row on unescaped `|` and unescapes `\|`.
fn md_cells(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut chars = line.trim().chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                cells.last_mut().unwrap().push('|');
                chars.next();
            }
            '|' => cells.push(String::new()),
            _ => cells.last_mut().unwrap().push(c),
        }
    }
    // Drop the empty cells before the first and after the last bar.
    cells.remove(0);
    cells.pop();
    cells.into_iter().map(|c| c.trim().to_string()).collect()
}

fn parse_markdown(text: &str) -> Vec<Parsed> {
    let mut out: Vec<Parsed> = Vec::new();
    for line in text.lines() {
        if let Some(t) = line.strip_prefix("### ") {
            out.push(Parsed {
                title: t.to_string(),
                header: Vec::new(),
                rows: Vec::new(),
            });
        } else if line.starts_with('|') {
            let p = out.last_mut().expect("table after a title");
            let cells = md_cells(line);
            if cells
                .iter()
                .all(|c| c.chars().all(|ch| ch == '-' || ch == ':'))
            {
                continue; // the separator row
            }
            if p.header.is_empty() {
                p.header = cells;
            } else {
                p.rows.push(cells);
            }
        }
    }
    out
}

fn parse_table(text: &str) -> Vec<Parsed> {
    let mut out: Vec<Parsed> = Vec::new();
    let mut expect_title = true;
    for line in text.lines() {
        if line.is_empty() {
            expect_title = true;
            continue;
        }
        if line.starts_with('│') {
            let cells: Vec<String> = line
                .split(['│', '┆'])
                .map(|c| c.trim().to_string())
                .collect::<Vec<_>>();
            let cells = cells[1..cells.len() - 1].to_vec();
            let p = out.last_mut().unwrap();
            if p.header.is_empty() {
                p.header = cells;
            } else {
                p.rows.push(cells);
            }
        } else if expect_title && !line.starts_with(['┌', '╞', '├', '└']) {
            out.push(Parsed {
                title: line.to_string(),
                header: Vec::new(),
                rows: Vec::new(),
            });
            expect_title = false;
        }
    }
    out
}

fn table<'a>(tables: &'a [Parsed], prefix: &str) -> &'a Parsed {
    tables
        .iter()
        .find(|t| t.title.starts_with(prefix))
        .unwrap_or_else(|| panic!("no table titled {prefix}…"))
}

fn col(t: &Parsed, name: &str) -> usize {
    t.header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("{}: no column {name} in {:?}", t.title, t.header))
}

fn row<'a>(t: &'a Parsed, key: &[&str]) -> &'a Vec<String> {
    t.rows
        .iter()
        .find(|r| r.iter().zip(key).all(|(a, b)| a == b))
        .unwrap_or_else(|| panic!("{}: no row {key:?}", t.title))
}

/// A printed cell against numpy's value, allowing for the printed rounding.
fn assert_cell(cell: &str, want: &Value, decimals: i32, what: &str) {
    if want.is_null() {
        assert_eq!(cell, "-", "{what}");
        return;
    }
    let w = want.as_f64().unwrap();
    let g: f64 = cell
        .parse()
        .unwrap_or_else(|_| panic!("{what}: {cell:?} is not a number"));
    let tol = 0.5 * 10f64.powi(-decimals) + 1e-9;
    assert!((g - w).abs() <= tol, "{what}: printed {g}, numpy {w}");
}

const SPLITS: [&str; 3] = ["train", "test", "all"];
const STATS: [&str; 9] = [
    "mean", "std", "min", "p5", "p25", "median", "p75", "p95", "max",
];

fn check_tables(tables: &[Parsed], want: &Value, format: &str) {
    let sp = &want["splits"];
    // Counts.
    let t = table(tables, "Counts");
    for split in SPLITS {
        let c = col(t, split);
        let s = &sp[split];
        let checks: [(&str, &Value, i32); 12] = [
            ("head images", &s["head_images"], 0),
            ("source images", &s["source_images"], 0),
            ("uploaders", &s["uploaders"], 0),
            (
                "head images with a pose",
                &s["coverage"]["heads_with_pose"],
                0,
            ),
            (
                "head images per source image, mean",
                &s["head_images_per_source"]["mean"],
                3,
            ),
            (
                "head images per source image, median",
                &s["head_images_per_source"]["median"],
                1,
            ),
            (
                "head images per source image, max",
                &s["head_images_per_source"]["max"],
                0,
            ),
            (
                "source images per uploader, min",
                &s["images_per_uploader"]["source_images"]["min"],
                0,
            ),
            (
                "source images per uploader, median",
                &s["images_per_uploader"]["source_images"]["median"],
                1,
            ),
            (
                "head images per uploader, max",
                &s["images_per_uploader"]["head_images"]["max"],
                0,
            ),
            ("|yaw| > 45, share", &s["yaw_abs_gt_45"]["share"], 4),
            ("|yaw| > 60, head images", &s["yaw_abs_gt_60"]["count"], 0),
        ];
        for (label, v, d) in checks {
            assert_cell(
                &row(t, &[label])[c],
                v,
                d,
                &format!("{format} counts {label} {split}"),
            );
        }
    }
    // Distributions.
    let t = table(tables, "Distributions");
    let quantities = [
        ("yaw", "angles/yaw", 3),
        ("pitch", "angles/pitch", 3),
        ("roll", "angles/roll", 3),
        ("image width (px)", "image_width", 2),
        ("image height (px)", "image_height", 2),
        ("bbox width / image width", "bbox_rel_width", 4),
        ("bbox height / image height", "bbox_rel_height", 4),
    ];
    for split in SPLITS {
        for (label, ptr, d) in quantities {
            let s = sp[split].pointer(&format!("/{ptr}")).unwrap();
            let r = row(t, &[split, label]);
            assert_cell(&r[col(t, "n")], &s["n"], 0, "n");
            for stat in STATS {
                assert_cell(
                    &r[col(t, stat)],
                    &s[stat],
                    d,
                    &format!("{format} {split} {label} {stat}"),
                );
            }
        }
    }
    // Histograms: every bin of every angle and split.
    let t = table(tables, "Angle histograms");
    for split in SPLITS {
        for angle in ["yaw", "pitch", "roll"] {
            let c = col(t, &format!("{angle} {split}"));
            let h = sp[split]["angles"][angle]["histogram"].as_array().unwrap();
            assert_eq!(t.rows.len(), h.len());
            for (r, b) in t.rows.iter().zip(h) {
                assert_cell(&r[col(t, "lo")], &b["lo"], 9, "lo");
                assert_cell(&r[col(t, "hi")], &b["hi"], 9, "hi");
                assert_cell(
                    &r[c],
                    &b["count"],
                    0,
                    &format!("{format} hist {angle} {split}"),
                );
            }
        }
    }
    // Yaw x pitch, every cell.
    for split in SPLITS {
        let t = table(tables, &format!("Yaw x pitch, {split}"));
        let counts = sp[split]["yaw_pitch"]["counts"].as_array().unwrap();
        assert_eq!(t.rows.len(), counts.len());
        for (r, want_row) in t.rows.iter().zip(counts) {
            let want_row = want_row.as_array().unwrap();
            assert_eq!(r.len(), want_row.len() + 1);
            for (cell, w) in r[1..].iter().zip(want_row) {
                assert_cell(cell, w, 0, &format!("{format} joint {split}"));
            }
        }
    }
    // Top uploaders.
    let t = table(tables, "Top uploaders");
    for split in SPLITS {
        for (i, u) in sp[split]["images_per_uploader"]["top"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            let r = row(t, &[split, &(i + 1).to_string()]);
            assert_eq!(r[col(t, "uploader")], u["uploader"].as_str().unwrap());
            assert_cell(
                &r[col(t, "source images")],
                &u["source_images"],
                0,
                "top src",
            );
            assert_cell(&r[col(t, "head images")], &u["head_images"], 0, "top heads");
        }
    }
    // Licences and years.
    let t = table(tables, "Licences");
    for split in SPLITS {
        for l in sp[split]["licenses"].as_array().unwrap() {
            let name = l["license"].as_str().unwrap_or("(not given)");
            assert_cell(&row(t, &[name])[col(t, split)], &l["count"], 0, "licence");
        }
    }
    let t = table(tables, "Capture years");
    for split in SPLITS {
        for y in sp[split]["capture_years"].as_array().unwrap() {
            let name = y["year"]
                .as_i64()
                .map(|v| v.to_string())
                .unwrap_or("(not given)".into());
            assert_cell(&row(t, &[&name])[col(t, split)], &y["count"], 0, "year");
        }
    }
}

#[test]
fn csv_markdown_and_table_match_numpy() {
    let exp = expected();
    for (width, want) in exp["bin_widths"].as_object().unwrap() {
        let report = report_for(width);
        check_csv_tables(&report, want);
        check_tables(
            &parse_markdown(&render(&report, Format::Markdown)),
            want,
            "markdown",
        );
        check_tables(&parse_table(&render(&report, Format::Table)), want, "table");
    }
}

// ---------------------------------------------------------------------------
// Hand-computed cases.

fn head(split: Split, yaw: f64, pitch: f64, source: Option<&str>) -> HeadRecord {
    HeadRecord {
        split,
        image: format!("{yaw}.jpg"),
        pose: Some(EulerAngles::new(pitch, yaw, 0.0)),
        image_size: Some((100, 200)),
        bbox: Some(BBox {
            x1: 10.0,
            y1: 20.0,
            x2: 60.0,
            y2: 120.0,
        }),
        source: source.map(str::to_string),
    }
}

#[test]
fn tiny_release_by_hand() {
    // Bin width 60: under, [-90,-30), [-30,30), [30,90], over.
    let heads = vec![
        head(Split::Train, -95.0, 0.0, Some("a")),
        head(Split::Train, -90.0, 0.0, Some("a")),
        head(Split::Train, -30.0, 31.0, Some("a")),
        head(Split::Train, 50.0, 95.0, Some("b")),
        head(Split::Test, 90.0, -100.0, Some("c")),
        head(Split::Test, 90.5, 0.0, None),
        HeadRecord {
            pose: None,
            ..head(Split::Test, 0.0, 0.0, Some("c"))
        },
    ];
    let src = |split, file: &str, up: Option<&str>| SourceRecord {
        split,
        file: file.into(),
        uploader: up.map(str::to_string),
        license: Some("CC0".into()),
        capture_year: Some(2020),
    };
    let sources = vec![
        src(Split::Train, "a", Some("U1")),
        src(Split::Train, "b", Some("U1")),
        src(Split::Train, "d", Some("U2")),
        src(Split::Test, "c", None),
    ];
    let r = compute(&heads, &sources, &StatsOptions { bin_width: 60.0 }).unwrap();
    let counts = |s: &bengal_hp::commands::stats::SplitStats| -> Vec<u64> {
        s.angles.yaw.histogram.iter().map(|b| b.count).collect()
    };
    assert_eq!(counts(&r.splits.train), vec![1, 1, 1, 1, 0]);
    assert_eq!(counts(&r.splits.test), vec![0, 0, 0, 1, 1]);
    assert_eq!(counts(&r.splits.all), vec![1, 1, 1, 2, 1]);
    let pitch: Vec<u64> = r
        .splits
        .all
        .angles
        .pitch
        .histogram
        .iter()
        .map(|b| b.count)
        .collect();
    assert_eq!(pitch, vec![1, 0, 3, 1, 1]);
    // Joint: yaw -95 & pitch 0 -> [0][2]; yaw 50 & pitch 95 -> [3][4]; yaw 90 & pitch -100 -> [3][0].
    let j = &r.splits.all.yaw_pitch.counts;
    assert_eq!((j[0][2], j[3][4], j[3][0], j[4][2]), (1, 1, 1, 1));
    assert_eq!(j.iter().flatten().sum::<u64>(), 6);
    // |yaw| > 45: -95, -90, 50, 90, 90.5 -> 5 of 6; > 60: 4 of 6.
    assert_eq!(r.splits.all.yaw_abs_gt_45.count, 5);
    assert_eq!(r.splits.all.yaw_abs_gt_60.share, Some(4.0 / 6.0));
    // Counts: train sources a, b, d; U1 has a+b (4 heads), U2 has d (0 heads).
    let t = &r.splits.train;
    assert_eq!((t.head_images, t.source_images, t.uploaders), (4, 3, 2));
    let top = &t.images_per_uploader.top;
    assert_eq!(
        (
            top[0].uploader.as_str(),
            top[0].source_images,
            top[0].head_images
        ),
        ("U1", 2, 4)
    );
    assert_eq!(t.head_images_per_source.mean, Some(4.0 / 3.0));
    assert_eq!(t.head_images_per_source.median, Some(1.0));
    assert_eq!(r.splits.test.uploaders, 0);
    assert_eq!(r.splits.all.coverage.heads_linked, 6);
    // Relative box: 50/100 and 100/200.
    assert_eq!(r.splits.all.bbox_rel_width.median, Some(0.5));
    assert_eq!(r.splits.all.bbox_rel_height.max, Some(0.5));
    // The JSON shape of the under/overflow bins.
    let v = serde_json::to_value(&r).unwrap();
    let h = &v["splits"]["all"]["angles"]["yaw"]["histogram"];
    assert_eq!(
        h[0],
        serde_json::json!({"lo": null, "hi": -90.0, "count": 1})
    );
    assert_eq!(
        h[4],
        serde_json::json!({"lo": 90.0, "hi": null, "count": 1})
    );
    assert_eq!(
        h[3],
        serde_json::json!({"lo": 30.0, "hi": 90.0, "count": 2})
    );
}

#[test]
fn empty_input_and_bad_width() {
    let r = compute(&[], &[], &StatsOptions::default()).unwrap();
    assert_eq!(r.splits.all.angles.yaw.summary.mean, None);
    assert_eq!(r.splits.all.angles.yaw.histogram.len(), 14);
    // Every format renders without panicking.
    for f in [Format::Table, Format::Json, Format::Csv, Format::Markdown] {
        assert!(!render(&r, f).is_empty());
    }
    assert!(compute(&[], &[], &StatsOptions { bin_width: 0.0 }).is_err());
    assert!(compute(
        &[],
        &[],
        &StatsOptions {
            bin_width: f64::NAN
        }
    )
    .is_err());
}

// ---------------------------------------------------------------------------
// Figures.

#[cfg(feature = "plot")]
mod plots {
    use super::*;
    use bengal_hp::figures::plot::write_plots;

    const STEMS: [(&str, (u32, u32)); 5] = [
        ("hist_yaw", (820, 500)),
        ("hist_pitch", (820, 500)),
        ("hist_roll", (820, 500)),
        ("yaw_pitch_heatmap", (820, 760)),
        ("uploaders", (1160, 540)),
    ];

    #[test]
    fn plots_are_written_decodable_and_not_blank() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("figs");
        let report = report_for("15");
        let paths = write_plots(&report, &out, false).expect("plots");
        assert_eq!(paths.len(), 10);
        for (stem, (w, h)) in STEMS {
            let png = out.join(format!("{stem}.png"));
            assert!(paths.contains(&png), "{stem}.png not reported");
            let img = image::open(&png).expect("decodes as PNG").to_rgb8();
            assert_eq!(img.dimensions(), (w, h), "{stem}");
            // Not blank: many distinct colours and plenty of non-white pixels.
            let mut colours = std::collections::HashSet::new();
            let mut inked = 0usize;
            for p in img.pixels() {
                colours.insert(p.0);
                if p.0 != [255, 255, 255] {
                    inked += 1;
                }
            }
            assert!(colours.len() > 20, "{stem}: {} colours", colours.len());
            assert!(
                inked > (w * h / 50) as usize,
                "{stem}: {inked} inked pixels"
            );
            let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
            assert!(svg.contains("<svg") && svg.contains("</svg>"), "{stem}.svg");
            assert!(svg.contains("<text"), "{stem}.svg has no text");
        }
        // No temporary files are left behind.
        let names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 10, "{names:?}");
        // A second run refuses to overwrite, and leaves the files as they were.
        let before = std::fs::read(out.join("hist_yaw.png")).unwrap();
        let err = write_plots(&report, &out, false).unwrap_err();
        assert!(
            matches!(err.unhinted(), bengal_hp::Error::Output { .. }),
            "{err}"
        );
        assert_eq!(err.hint(), Some(&bengal_hp::error::hint::Hint::Force));
        assert_eq!(std::fs::read(out.join("hist_yaw.png")).unwrap(), before);
        // With force it overwrites.
        assert_eq!(write_plots(&report, &out, true).unwrap().len(), 10);
    }

    #[test]
    fn plots_of_an_empty_report_do_not_fail() {
        let dir = tempfile::tempdir().unwrap();
        let r = compute(&[], &[], &StatsOptions::default()).unwrap();
        assert_eq!(write_plots(&r, dir.path(), false).unwrap().len(), 10);
    }
}

/// A paper-scale synthetic release (counts as in the paper's Table 1), seeded.
#[cfg(feature = "plot")]
fn synthetic_paper_scale() -> (Vec<HeadRecord>, Vec<SourceRecord>) {
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, LogNormal, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    // (split, uploaders, source images, head images)
    let plan = [
        (Split::Train, 21usize, 2876usize, 10494usize),
        (Split::Test, 275, 715, 2400),
    ];
    let licences = ["CC BY-SA 4.0", "CC BY-SA 3.0", "CC BY 4.0", "CC0", "GFDL"];
    let (mut heads, mut sources) = (Vec::new(), Vec::new());
    let yaw_core = Normal::new(0.0, 24.0).unwrap();
    let yaw_wide = Normal::new(0.0, 55.0).unwrap();
    let pitch = Normal::new(-4.0, 13.0).unwrap();
    let roll = Normal::new(0.0, 9.0).unwrap();
    let size = LogNormal::new(5.6, 0.45).unwrap();
    for (split, n_up, n_src, n_heads) in plan {
        // Zipf-like uploader weights; every uploader gets at least one source.
        let weights: Vec<f64> = (1..=n_up).map(|k| 1.0 / (k as f64).powf(1.1)).collect();
        let wsum: f64 = weights.iter().sum();
        let mut per_up: Vec<usize> = vec![1; n_up];
        for _ in n_up..n_src {
            let mut t = rng.random::<f64>() * wsum;
            let mut k = 0;
            while k + 1 < n_up && t > weights[k] {
                t -= weights[k];
                k += 1;
            }
            per_up[k] += 1;
        }
        let first = sources.len();
        for (u, count) in per_up.iter().enumerate() {
            for _ in 0..*count {
                let i = sources.len() - first;
                sources.push(SourceRecord {
                    split,
                    file: format!("{split}_{i:05}.jpg"),
                    uploader: Some(format!("{}_uploader_{u:03}", split.name())),
                    license: Some(licences[rng.random_range(0..licences.len())].to_string()),
                    capture_year: (rng.random::<f64>() > 0.1).then(|| rng.random_range(2005..2025)),
                });
            }
        }
        for h in 0..n_heads {
            let src = if h < n_src {
                h
            } else {
                rng.random_range(0..n_src)
            };
            let yaw: f64 = if rng.random::<f64>() < 0.8 {
                yaw_core.sample(&mut rng)
            } else {
                yaw_wide.sample(&mut rng)
            };
            let w = (size.sample(&mut rng) as u32).clamp(64, 2000);
            let hgt = (f64::from(w) * rng.random_range(1.0..1.3)) as u32;
            let rel = rng.random_range(0.45..0.8);
            let bw = f64::from(w) * rel;
            let bh = f64::from(hgt) * rel * rng.random_range(0.9..1.1);
            heads.push(HeadRecord {
                split,
                image: format!("{split}_{h:05}.jpg"),
                pose: Some(EulerAngles::new(
                    pitch.sample(&mut rng),
                    yaw.clamp(-120.0, 120.0),
                    roll.sample(&mut rng),
                )),
                image_size: Some((w, hgt)),
                bbox: Some(BBox {
                    x1: 0.1 * bw,
                    y1: 0.1 * bh,
                    x2: 1.1 * bw,
                    y2: 1.1 * bh,
                }),
                source: Some(sources[first + src].file.clone()),
            });
        }
    }
    (heads, sources)
}

/// Writes the documentation figures (PNG only) when BENGAL_HP_FIGURES names a folder:
/// `BENGAL_HP_FIGURES=docs/figures cargo test --test stats_reference doc_figures -- --ignored`
#[cfg(feature = "plot")]
#[test]
#[ignore]
fn doc_figures() {
    let Ok(dir) = std::env::var("BENGAL_HP_FIGURES") else {
        return;
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let (h, s) = synthetic_paper_scale();
    let synth = compute(&h, &s, &StatsOptions::default()).unwrap();
    assert_eq!(synth.splits.all.head_images, 12894);
    assert_eq!(synth.splits.all.source_images, 3591);
    assert_eq!(synth.splits.all.uploaders, 296);
    for (name, report) in [("stats_reference", report_for("15")), ("synthetic", synth)] {
        let sub = dir.join(name);
        for p in bengal_hp::figures::plot::write_plots(&report, &sub, true).unwrap() {
            if p.extension().is_some_and(|e| e == "svg") {
                std::fs::remove_file(p).unwrap();
            }
        }
        std::fs::write(sub.join("stats.md"), render(&report, Format::Markdown)).unwrap();
    }
}

/// A drawn stand-in for a head image: a rough 68-point face template rotated by
/// `pose` and projected orthographically, so the axis can be checked by eye.
#[cfg(feature = "plot")]
fn synthetic_face(pose: EulerAngles, size: u32) -> (image::RgbImage, bengal_hp::Annotation) {
    use std::f64::consts::PI;
    let mut p: Vec<[f64; 3]> = Vec::new();
    for i in 0..17 {
        let t = PI * i as f64 / 16.0;
        p.push([-t.cos(), 0.1 + t.sin(), 0.6 * (1.0 - t.sin())]);
    }
    for side in [-1.0, 1.0] {
        for k in 0..5 {
            let x = if side < 0.0 {
                -0.8 + 0.15 * k as f64
            } else {
                0.2 + 0.15 * k as f64
            };
            p.push([x, -0.55, -0.1]);
        }
    }
    for k in 0..4 {
        p.push([0.0, -0.4 + 0.15 * k as f64, -0.1 - 0.12 * k as f64]);
    }
    for k in 0..5 {
        p.push([-0.2 + 0.1 * k as f64, 0.15, -0.2]);
    }
    for cx in [-0.45, 0.45] {
        for k in 0..6 {
            let t = 2.0 * PI * k as f64 / 6.0;
            p.push([cx - 0.15 * t.cos(), -0.3 - 0.06 * t.sin(), 0.0]);
        }
    }
    for (n, rx, ry) in [(12, 0.35, 0.12), (8, 0.25, 0.05)] {
        for k in 0..n {
            let t = 2.0 * PI * k as f64 / n as f64;
            p.push([-rx * t.cos(), 0.5 - ry * t.sin(), -0.1]);
        }
    }
    assert_eq!(p.len(), 68);
    let r = pose.to_matrix();
    let (c, s) = (f64::from(size) / 2.0, f64::from(size) * 0.3);
    let landmarks: Vec<[f64; 3]> = p
        .iter()
        .map(|q| {
            let v = r * nalgebra::Vector3::new(q[0], q[1], q[2]);
            [c + s * v.x, c + s * v.y, s * v.z]
        })
        .collect();
    let (xs, ys): (Vec<f64>, Vec<f64>) = landmarks.iter().map(|l| (l[0], l[1])).unzip();
    let fold = |v: &[f64], f: fn(f64, f64) -> f64, init: f64| v.iter().copied().fold(init, f);
    let bbox = BBox {
        x1: fold(&xs, f64::min, f64::INFINITY) - 8.0,
        y1: fold(&ys, f64::min, f64::INFINITY) - 20.0,
        x2: fold(&xs, f64::max, f64::NEG_INFINITY) + 8.0,
        y2: fold(&ys, f64::max, f64::NEG_INFINITY) + 8.0,
    };
    let img = image::RgbImage::from_fn(size, size, |x, y| {
        image::Rgb([60 + (x * 80 / size) as u8, 70, 90 + (y * 80 / size) as u8])
    });
    let ann = bengal_hp::Annotation {
        landmarks,
        bbox: Some(bbox),
        pose: Some(pose),
        ..Default::default()
    };
    (img, ann)
}

/// Writes example overlays for the docs when BENGAL_HP_FIGURES names a folder.
#[cfg(feature = "plot")]
#[test]
#[ignore]
fn doc_overlays() {
    use bengal_hp::figures::overlay::{contact_sheet, draw_annotation, save_png};
    let Ok(dir) = std::env::var("BENGAL_HP_FIGURES") else {
        return;
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    std::fs::create_dir_all(&dir).unwrap();
    let pose = EulerAngles::new(-10.0, 30.0, 10.0);
    let (img, ann) = synthetic_face(pose, 320);
    let derived = EulerAngles::new(-4.0, 38.0, 6.0);
    let out = draw_annotation(&img, &ann, Some(pose), Some(derived));
    save_png(&out, &dir.join("overlay_example.png"), true).unwrap();
    let tiles: Vec<(String, image::RgbImage)> = [-60.0, -30.0, 0.0, 30.0, 60.0, 85.0]
        .iter()
        .enumerate()
        .map(|(i, &yaw)| {
            let p = EulerAngles::new(-15.0 + 6.0 * i as f64, yaw, -8.0 + 3.0 * i as f64);
            let (img, ann) = synthetic_face(p, 240);
            (
                format!("synthetic_{i}.jpg yaw {yaw}"),
                draw_annotation(&img, &ann, Some(p), None),
            )
        })
        .collect();
    save_png(
        &contact_sheet(&tiles, 3, 200),
        &dir.join("contact_sheet_example.png"),
        true,
    )
    .unwrap();
}
