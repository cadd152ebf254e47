//! Figures a researcher can use as they are (issue 15, figures): Bengali text is
//! shaped and drawn (uploader names, model names, file names on contact sheets),
//! `--dpi` gives paper-ready PNGs that record their resolution, the heatmap
//! matches its committed reference, `show` scales small crops up so the values
//! fit and tells stored from re-derived axes in a legend, and contact-sheet
//! captions wrap instead of being cut. Releases are built from the mini fixture
//! at run time.
#![cfg(feature = "plot")]

use std::path::{Path, PathBuf};

use crate::support::{mini_copy, mini_dir, reference, run, s};
use bengal_hp::figures::text::{self, Align, Face, VAlign};

const BENGALI: &str = "রহিম";
/// Two characters neither embedded font has: two `.notdef` boxes.
const NOTDEF: &str = "漢漢";

/// A mini copy whose most prolific train uploader is called `name`.
fn release_with_uploader(dir: &Path, name: &str) -> PathBuf {
    let root = mini_copy(dir);
    let csv_path = root.join("train.csv");
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let header = r.headers().unwrap().clone();
    let col = header.iter().position(|h| h == "uploader").unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let first = rows[0].get(col).unwrap().to_string();
    let mut w = csv::Writer::from_path(&csv_path).unwrap();
    w.write_record(&header).unwrap();
    for row in rows {
        let fields: Vec<&str> = row
            .iter()
            .enumerate()
            .map(|(i, f)| if i == col && f == first { name } else { f })
            .collect();
        w.write_record(&fields).unwrap();
    }
    w.flush().unwrap();
    root
}

fn png(path: &Path) -> image::RgbImage {
    image::open(path).unwrap().to_rgb8()
}

/// The pixels-per-metre of a PNG's pHYs chunk.
fn phys(path: &Path) -> Option<u32> {
    let b = std::fs::read(path).unwrap();
    let i = b.windows(4).position(|w| w == b"pHYs")?;
    Some(u32::from_be_bytes(b[i + 4..i + 8].try_into().unwrap()))
}

/// Bounding box (x0, y0, x1, y1) of the pixels where two images differ.
fn diff_box(a: &image::RgbImage, b: &image::RgbImage) -> Option<(u32, u32, u32, u32)> {
    assert_eq!(a.dimensions(), b.dimensions());
    let mut bx: Option<(u32, u32, u32, u32)> = None;
    for (x, y, p) in a.enumerate_pixels() {
        if p.0 != b.get_pixel(x, y).0 {
            bx = Some(match bx {
                None => (x, y, x, y),
                Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
            });
        }
    }
    bx
}

/// Pixels darker than `level` in every channel.
fn ink(img: &image::RgbImage, level: u8) -> usize {
    img.pixels()
        .filter(|p| p.0.iter().all(|c| *c < level))
        .count()
}

#[test]
fn bengali_uploader_name_is_drawn_from_its_shaped_glyph_run() {
    // What the shaper makes of the name: Bengali glyphs, none of them .notdef.
    let shaped = text::shape(BENGALI, 13.0);
    assert_eq!(shaped.glyphs.len(), 4, "{:?}", shaped.glyphs);
    assert!(shaped
        .glyphs
        .iter()
        .all(|g| g.face == Face::Bengali && g.id != 0));
    let boxes = text::shape(NOTDEF, 13.0);
    assert_eq!(boxes.notdef(), 2);

    let tmp = tempfile::tempdir().unwrap();
    let mut figs = Vec::new();
    for (i, name) in [BENGALI, NOTDEF].iter().enumerate() {
        let rel = release_with_uploader(&tmp.path().join(format!("r{i}")), name);
        let out = tmp.path().join(format!("p{i}"));
        let (code, _, err) = run(&["stats", s(&rel), "--plot", s(&out), "-q"]);
        assert_eq!(code, 0, "{err}");
        figs.push(out);
    }
    let (a, b) = (
        png(&figs[0].join("uploaders.png")),
        png(&figs[1].join("uploaders.png")),
    );
    assert_eq!(a.dimensions(), (1160, 540));
    // Only the name differs, so the pictures differ only where it is drawn: right
    // aligned left of the train panel's bars (its label column, x < 200).
    let (x0, y0, x1, y1) = diff_box(&a, &b).expect("the names are drawn differently");
    assert!(x1 < 200 && y1 < 540, "{x0},{y0} - {x1},{y1}");
    // The Bengali run is drawn: ink in that box, about as wide as the shaped run
    // (not the width of the boxes).
    let crop = image::imageops::crop_imm(&a, x0, y0, x1 - x0 + 1, y1 - y0 + 1).to_image();
    assert!(ink(&crop, 128) >= 20, "{}", ink(&crop, 128));
    let inked: Vec<u32> = crop
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0.iter().all(|c| *c < 200))
        .map(|(x, _, _)| x)
        .collect();
    let width = (inked.iter().max().unwrap() - inked.iter().min().unwrap() + 1) as f32;
    assert!(
        (width - shaped.width).abs() <= 3.0,
        "ink {width} px wide, shaped run {} px",
        shaped.width
    );
    // Its ink (the summed coverage, which does not depend on the sub-pixel
    // position) matches the shaped run drawn alone at the same size, and not
    // four .notdef boxes (about as wide).
    let coverage = |im: &image::RgbImage| -> f64 {
        im.pixels().map(|p| f64::from(255 - p.0[0])).sum::<f64>() / 255.0
    };
    let alone = |t: &str| {
        let mut im = image::RgbImage::from_pixel(200, 40, image::Rgb([255, 255, 255]));
        text::draw_rgb(
            &mut im,
            t,
            13.0,
            (4.3, 4.6),
            (Align::Left, VAlign::Top),
            [0, 0, 0],
        );
        coverage(&im)
    };
    let (want, four_boxes) = (alone(BENGALI), alone("漢漢漢漢"));
    let got = coverage(&crop);
    assert!(
        (got - want).abs() <= 0.05 * want,
        "ink {got}, shaped run alone {want}"
    );
    assert!(
        (four_boxes - want).abs() > 0.2 * want,
        "{four_boxes} vs {want}"
    );
    // SVG names the font families and carries the name as text.
    let svg = std::fs::read_to_string(figs[0].join("uploaders.svg")).unwrap();
    assert!(svg.contains(text::FAMILIES), "font-family");
    assert!(svg.contains(BENGALI));
}

#[test]
fn histogram_at_300_dpi_is_three_times_the_pixels_with_text_scaled() {
    let tmp = tempfile::tempdir().unwrap();
    let (lo, hi) = (tmp.path().join("100"), tmp.path().join("300"));
    let (code, _, err) = run(&["stats", s(&mini_dir()), "--plot", s(&lo), "-q"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&[
        "stats",
        s(&mini_dir()),
        "--plot",
        s(&hi),
        "--dpi",
        "300",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    for (stem, w, h) in [
        ("hist_yaw", 820, 500),
        ("hist_pitch", 820, 500),
        ("hist_roll", 820, 500),
        ("yaw_pitch_heatmap", 820, 760),
        ("uploaders", 1160, 540),
    ] {
        let (a, b) = (
            png(&lo.join(format!("{stem}.png"))),
            png(&hi.join(format!("{stem}.png"))),
        );
        assert_eq!(a.dimensions(), (w, h), "{stem}");
        assert_eq!(b.dimensions(), (3 * w, 3 * h), "{stem}");
        // 100 and 300 dpi in pixels per metre.
        assert_eq!(phys(&lo.join(format!("{stem}.png"))), Some(3937), "{stem}");
        assert_eq!(phys(&hi.join(format!("{stem}.png"))), Some(11811), "{stem}");
        // Text and lines scale with the figure: dark ink grows about 9 times
        // (a figure whose text kept its pixel size would grow about 3 times).
        let ratio = ink(&b, 100) as f64 / ink(&a, 100) as f64;
        assert!((6.0..12.0).contains(&ratio), "{stem}: ink ratio {ratio}");
        // SVG is the same at any resolution.
        assert_eq!(
            std::fs::read(lo.join(format!("{stem}.svg"))).unwrap(),
            std::fs::read(hi.join(format!("{stem}.svg"))).unwrap(),
            "{stem}"
        );
    }
    // Outside 50..=600: refused before anything is read.
    let (code, _, err) = run(&["stats", s(&mini_dir()), "--plot", s(&lo), "--dpi", "20"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--dpi") && err.contains("20"), "{err}");
}

/// Mean absolute difference per channel, and the share of pixels off by more than 64.
fn compare(a: &image::RgbImage, b: &image::RgbImage) -> (f64, f64) {
    assert_eq!(a.dimensions(), b.dimensions());
    let (mut sum, mut off) = (0u64, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d: Vec<u64> =
            p.0.iter()
                .zip(q.0)
                .map(|(x, y)| u64::from(x.abs_diff(y)))
                .collect();
        sum += d.iter().sum::<u64>();
        if d.iter().any(|v| *v > 64) {
            off += 1;
        }
    }
    let n = f64::from(a.width() * a.height());
    (sum as f64 / (3.0 * n), off as f64 / n)
}

/// `fixtures/figures/`: reference renders (regenerate with BENGAL_HP_BLESS=1).
fn reference_png(name: &str, got: &Path) -> image::RgbImage {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/figures")
        .join(name);
    if std::env::var_os("BENGAL_HP_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::copy(got, &path).unwrap();
    }
    png(&path)
}

#[test]
fn heatmap_matches_its_reference_and_writes_the_counts() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    let (code, _, err) = run(&["stats", s(&mini_dir()), "--plot", s(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let got_path = out.join("yaw_pitch_heatmap.png");
    let got = png(&got_path);
    let want = reference_png("yaw_pitch_heatmap_mini.png", &got_path);
    let (mean, off) = compare(&got, &want);
    assert!(mean < 0.5 && off < 0.002, "mean {mean}, off {off}");
    // The mini fixture has 72 heads; the densest 15° cell holds 9 (numpy).
    let total: u64 = reference()["labels"].as_array().unwrap().len() as u64;
    assert_eq!(total, 72);
    // The counts are written in the cells: black text on the bright (yellow)
    // densest cell. Find it and look for dark pixels inside.
    let yellow: Vec<(u32, u32)> = got
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] > 200 && p.0[1] > 200 && p.0[2] < 80)
        .map(|(x, y, _)| (x, y))
        .filter(|(x, _)| *x < 700) // not the colour bar
        .collect();
    assert!(yellow.len() > 500, "{}", yellow.len());
    let (x0, x1) = (
        yellow.iter().map(|p| p.0).min().unwrap(),
        yellow.iter().map(|p| p.0).max().unwrap(),
    );
    let (y0, y1) = (
        yellow.iter().map(|p| p.1).min().unwrap(),
        yellow.iter().map(|p| p.1).max().unwrap(),
    );
    let cell = image::imageops::crop_imm(&got, x0, y0, x1 - x0 + 1, y1 - y0 + 1).to_image();
    assert!(
        ink(&cell, 90) >= 15,
        "the count 9 in its cell: {}",
        ink(&cell, 90)
    );
    // Finer bins: the figure grows so that counts still fit their cells.
    let fine = tmp.path().join("fine");
    let (code, _, err) = run(&[
        "stats",
        s(&mini_dir()),
        "--plot",
        s(&fine),
        "--bin-width",
        "5",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let f = png(&fine.join("yaw_pitch_heatmap.png"));
    assert!(
        f.width() > 1200 && f.height() > 1100,
        "{:?}",
        f.dimensions()
    );
}

#[test]
fn eval_figures_name_models_in_bengali_and_take_dpi() {
    let tmp = tempfile::tempdir().unwrap();
    let labels = reference()["labels"].as_array().unwrap().clone();
    let pred = tmp.path().join("p.csv");
    let mut w = csv::Writer::from_path(&pred).unwrap();
    w.write_record(["image", "yaw", "pitch", "roll"]).unwrap();
    for (i, l) in labels.iter().filter(|l| l["split"] == "test").enumerate() {
        let e = 1.0 + (i % 5) as f64;
        w.write_record([
            l["image"].as_str().unwrap().to_string(),
            (l["yaw"].as_f64().unwrap() + e).to_string(),
            l["pitch"].as_f64().unwrap().to_string(),
            l["roll"].as_f64().unwrap().to_string(),
        ])
        .unwrap();
    }
    w.flush().unwrap();
    let mut dirs = Vec::new();
    for (i, (name, dpi)) in [(BENGALI, "100"), (NOTDEF, "100"), (BENGALI, "300")]
        .iter()
        .enumerate()
    {
        let out = tmp.path().join(format!("e{i}"));
        let (code, _, err) = run(&[
            "eval",
            s(&mini_dir()),
            s(&pred),
            "--name",
            name,
            "--plot",
            s(&out),
            "--dpi",
            dpi,
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
        dirs.push(out);
    }
    for stem in ["eval_ced_mae", "eval_ced_geodesic", "eval_error_vs_yaw"] {
        let f = |i: usize| png(&dirs[i].join(format!("{stem}.png")));
        let (a, b, big) = (f(0), f(1), f(2));
        assert_eq!(a.dimensions(), (900, 560), "{stem}");
        assert_eq!(big.dimensions(), (2700, 1680), "{stem}");
        assert_eq!(phys(&dirs[2].join(format!("{stem}.png"))), Some(11811));
        // The model's name is in the legend (shaped), and only there.
        let (x0, y0, x1, y1) = diff_box(&a, &b).expect(stem);
        assert!(
            x1 - x0 < 120 && y1 - y0 < 40,
            "{stem}: {x0},{y0} - {x1},{y1}"
        );
        let svg = std::fs::read_to_string(dirs[0].join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.contains(BENGALI) && svg.contains(text::FAMILIES),
            "{stem}"
        );
    }
}

#[test]
fn show_scales_a_small_crop_up_so_values_and_legend_fit() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s.png");
    let (code, _, err) = run(&[
        "show",
        s(&mini_dir()),
        "DSC_9050_0.jpg",
        "--derived",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    // 81 x 100 scaled to 512 on its longer side.
    let img = png(&out);
    assert_eq!(img.dimensions(), (415, 512));
    assert_eq!(phys(&out), Some(3937));
    // Two value lines, each in its dark box ending inside the image (the full
    // line's width: "re-derived P -0.7  Y 50.5  R -5.3" is not cut at the edge).
    let (w, _) = img.dimensions();
    let dark_run = |y: u32| {
        (0..w)
            .take_while(|x| img.get_pixel(*x, y).0[0] < 140)
            .count() as u32
    };
    let first = (2..60).map(dark_run).max().unwrap();
    assert!(
        first > 100 && first < w - 4,
        "box of the values: {first} of {w}"
    );
    // The legend in the bottom-left corner: white solid and dashed samples.
    let white = |x: u32, y: u32| img.get_pixel(x, y).0.iter().all(|c| *c > 230);
    let runs = |y: u32| {
        let mut r = Vec::new();
        let mut len = 0;
        for x in 0..100 {
            if white(x, y) {
                len += 1;
            } else if len > 0 {
                r.push(len);
                len = 0;
            }
        }
        r
    };
    let rows: Vec<Vec<u32>> = (400..512).map(runs).collect();
    assert!(
        rows.iter().any(|r| r.iter().any(|l| *l >= 40)),
        "solid sample"
    );
    assert!(
        rows.iter()
            .any(|r| r.len() >= 4 && r.iter().all(|l| *l < 15)),
        "dashed sample"
    );
    // --dpi 300: three times the default size; --no-upscale: the crop's own.
    let big = tmp.path().join("b.png");
    let (code, _, err) = run(&[
        "show",
        s(&mini_dir()),
        "DSC_9050_0",
        "--dpi",
        "300",
        "--out",
        s(&big),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(png(&big).dimensions(), (1244, 1536));
    assert_eq!(phys(&big), Some(11811));
    let own = tmp.path().join("o.png");
    let (code, _, err) = run(&[
        "show",
        s(&mini_dir()),
        "DSC_9050_0",
        "--no-upscale",
        "--out",
        s(&own),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(png(&own).dimensions(), (81, 100));
    let (code, _, err) = run(&[
        "show",
        s(&mini_dir()),
        "DSC_9050_0",
        "--no-upscale",
        "--upscale",
        "300",
        "--out",
        s(&own),
    ]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn contact_sheet_captions_wrap_and_render_bengali_file_names() {
    // Captions as the sheet writes them, wrapped to a 96 px tile: nothing dropped,
    // every line inside the tile, the Bengali name shaped without .notdef.
    let caption = "yaw 12.3 জেলে 27.jpg";
    let lines = text::wrap(caption, 10.0, 96.0);
    assert_eq!(lines.join(" "), caption);
    for l in &lines {
        assert!(text::shape(l, 10.0).width <= 96.0, "{l}");
        assert_eq!(text::shape(l, 10.0).notdef(), 0, "{l}");
    }
    let long = "Δ7.5° Baul_singer_of_Shantiniketan_-_baul_singer_(50)_0.jpg";
    let lines = text::wrap(long, 10.0, 96.0);
    assert!(lines.len() >= 3, "{lines:?}");
    assert_eq!(lines.concat().replace(' ', ""), long.replace(' ', ""));

    // The whole test split on one sheet of 96 px tiles: the caption strip holds
    // the longest caption's lines, and text is drawn on its lower lines too.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("g.png");
    let (code, _, err) = run(&[
        "show",
        s(&mini_dir()),
        "--grid",
        "16",
        "--split",
        "test",
        "--columns",
        "4",
        "--tile",
        "96",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let listed = err.lines().filter(|l| l.starts_with("  test/")).count() as u32;
    assert_eq!(listed, 16, "{err}");
    let img = png(&out);
    assert_eq!(img.width(), 4 * 100 + 4);
    let rows = 4;
    let cap = (img.height() - 4) / rows - 100;
    assert_eq!((img.height() - 4) % rows, 0);
    assert!(cap >= 3 * 11, "caption strip {cap} px: several lines");
    // Light caption pixels in the strip's lower third, under some tile.
    let strip_top = 4 + 96;
    let lit = (0..img.width()).any(|x| {
        (strip_top + 2 * cap / 3..strip_top + cap).any(|y| img.get_pixel(x, y).0[0] > 150)
    });
    assert!(lit, "the last caption lines are drawn");
}

#[test]
fn text_anchor_and_rasterised_area() {
    // Anchors: centred text is centred on its point, right-aligned ends there.
    let mut img = image::RgbImage::from_pixel(200, 60, image::Rgb([0, 0, 0]));
    let s = text::draw_rgb(
        &mut img,
        BENGALI,
        24.0,
        (100.0, 30.0),
        (Align::Center, VAlign::Middle),
        [255, 255, 255],
    );
    let xs: Vec<u32> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] > 100)
        .map(|(x, _, _)| x)
        .collect();
    let (lo, hi) = (*xs.iter().min().unwrap(), *xs.iter().max().unwrap());
    let mid = (lo + hi) as f32 / 2.0;
    assert!((mid - 100.0).abs() < 4.0, "{lo}..{hi}");
    assert!(((hi - lo) as f32 - s.width).abs() < 4.0);
}
