//! `bengal-hp show` on the mini release, as a folder and as a zip: the PNG has
//! the head image's size (read here from the fixture file with the image crate),
//! is drawn on, is never overwritten without --force; unknown and ambiguous
//! names are errors naming them; --grid picks the samples the filter says
//! (the yaw list comes from fixtures/stats/mini_expected.json, written by numpy).

use std::path::Path;

use crate::support::{mini_dir, mini_zip, reference, run, s};

const IMAGE: &str = "DSC_9050_0.jpg";

fn fixture_image(split: &str, name: &str) -> image::RgbImage {
    image::open(
        mini_dir()
            .join(split)
            .join(format!("images_{split}"))
            .join(name),
    )
    .unwrap()
    .to_rgb8()
}

/// Share of pixels that differ noticeably from the original.
fn changed_share(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    let n = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| {
            p.0.iter()
                .zip(q.0.iter())
                .any(|(x, y)| (i32::from(*x) - i32::from(*y)).abs() > 40)
        })
        .count();
    n as f64 / f64::from(a.width() * a.height())
}

#[test]
fn writes_the_image_with_its_annotation_at_its_size() {
    let tmp = tempfile::tempdir().unwrap();
    let zip = mini_zip(tmp.path());
    let original = fixture_image("test", IMAGE);
    for (i, path) in [mini_dir(), zip].iter().enumerate() {
        let out = tmp.path().join(format!("show{i}.png"));
        // --no-upscale: this 81 × 100 crop is otherwise scaled up to 512 (tests/figures.rs).
        let (code, _, err) = run(&["show", s(path), IMAGE, "--no-upscale", "--out", s(&out)]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("test/DSC_9050_0.jpg"), "{err}");
        let png = image::open(&out).unwrap().to_rgb8();
        assert_eq!(png.dimensions(), original.dimensions());
        let share = changed_share(&original, &png);
        assert!(
            share > 0.03 && share < 0.9,
            "landmarks, box, axis and text drawn on a visible image: {share}"
        );

        // The stem alone and a path with folders name the same image.
        let out2 = tmp.path().join(format!("stem{i}.png"));
        let (code, _, err) = run(&[
            "show",
            s(path),
            "test/images_test/DSC_9050_0",
            "--no-upscale",
            "--out",
            s(&out2),
        ]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&out2).unwrap());
    }
}

#[test]
fn derived_pose_is_drawn_too() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let plain = tmp.path().join("plain.png");
    let derived = tmp.path().join("derived.png");
    assert_eq!(run(&["show", s(&mini), IMAGE, "--out", s(&plain)]).0, 0);
    let (code, _, err) = run(&["show", s(&mini), IMAGE, "--derived", "--out", s(&derived)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("derived pitch"), "{err}");
    let (a, b) = (
        image::open(&plain).unwrap().to_rgb8(),
        image::open(&derived).unwrap().to_rgb8(),
    );
    assert_eq!(a.dimensions(), b.dimensions());
    assert!(changed_share(&a, &b) > 0.005, "a second axis and text line");

    // --upscale draws at a larger size, keeping the aspect ratio.
    let big = tmp.path().join("big.png");
    let (code, _, err) = run(&[
        "show",
        s(&mini),
        IMAGE,
        "--upscale",
        "400",
        "--out",
        s(&big),
    ]);
    assert_eq!(code, 0, "{err}");
    let (w, h) = image::open(&big).unwrap().to_rgb8().dimensions();
    let (w0, h0) = fixture_image("test", IMAGE).dimensions();
    assert_eq!(w.max(h), 400);
    let ratio = f64::from(w) / f64::from(h) / (f64::from(w0) / f64::from(h0));
    assert!((ratio - 1.0).abs() < 0.02, "{w}x{h} vs {w0}x{h0}");
}

#[test]
fn never_overwrites_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let out = tmp.path().join("x.png");
    std::fs::write(&out, b"precious").unwrap();
    let (code, _, err) = run(&["show", s(&mini), IMAGE, "--out", s(&out)]);
    assert_eq!(code, 2);
    assert!(err.contains("already exists"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    let (code, _, err) = run(&["show", s(&mini), IMAGE, "--out", s(&out), "--force"]);
    assert_eq!(code, 0, "{err}");
    assert!(image::open(&out).is_ok());
    assert_eq!(
        std::fs::read_dir(tmp.path()).unwrap().count(),
        1,
        "no temp files"
    );
}

#[test]
fn unknown_and_ambiguous_names_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let out = tmp.path().join("x.png");
    let (code, _, err) = run(&["show", s(&mini), "No_such_head_3.jpg", "--out", s(&out)]);
    assert_eq!(code, 2);
    assert!(err.contains("No_such_head_3.jpg"), "{err}");
    assert!(!out.exists());

    // Put a test image (and its npz) into train as well.
    let root = tmp.path().join("Bengal-HP_RU");
    crate::support::copy_tree(&mini, &root);
    let stem = IMAGE.trim_end_matches(".jpg");
    std::fs::copy(
        root.join("test/images_test").join(IMAGE),
        root.join("train/images_train").join(IMAGE),
    )
    .unwrap();
    std::fs::copy(
        root.join(format!("test/npz_test/{stem}.npz")),
        root.join(format!("train/npz_train/{stem}.npz")),
    )
    .unwrap();
    let zip = tmp.path().join("amb.zip");
    crate::support::zip_tree(&root, &zip);
    for path in [&root, &zip] {
        // The file name, and its stem (the extension left out), alike.
        for name in [IMAGE, stem] {
            let (code, _, err) = run(&["show", s(path), name, "--out", s(&out)]);
            assert_eq!(code, 2, "{name}");
            assert!(
                err.contains("train/images_train/DSC_9050_0.jpg")
                    && err.contains("test/images_test/DSC_9050_0.jpg"),
                "{name}: {err}"
            );
        }
        let (code, _, err) = run(&[
            "show",
            s(path),
            IMAGE,
            "--split",
            "train",
            "--out",
            s(&out),
            "--force",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("train/DSC_9050_0.jpg"), "{err}");
        std::fs::remove_file(&out).unwrap();
    }
}

/// Contact sheet size for `n` tiles in `cols` columns of `tile` pixels:
/// 4 px padding around and between cells, a caption strip under each row of at
/// least tile/9 pixels (14 to 28), taller when a caption wraps onto more lines
/// (captions are never cut). Returns the strip's height.
fn check_sheet(img: &image::DynamicImage, n: u32, cols: u32, tile: u32) -> u32 {
    let min_caption = (tile / 9).clamp(14, 28);
    let rows = n.div_ceil(cols);
    assert_eq!(img.width(), cols * (tile + 4) + 4);
    let inner = img.height() - 4;
    assert_eq!(inner % rows, 0, "{} rows in {}", rows, img.height());
    let caption = inner / rows - tile - 4;
    assert!(caption >= min_caption, "caption strip {caption}");
    caption
}

#[test]
fn grid_takes_the_samples_the_filter_says() {
    let tmp = tempfile::tempdir().unwrap();
    let zip = mini_zip(tmp.path());
    let at_least_45 = reference()["yaw_at_least_45"].as_array().unwrap().len() as u32;
    assert!(at_least_45 >= 2);
    for (i, path) in [mini_dir(), zip].iter().enumerate() {
        let p = |name: &str| tmp.path().join(format!("{name}{i}.png"));
        // A yaw bin: every match (fewer than asked), near-square layout.
        let (code, _, err) = run(&[
            "show",
            s(path),
            "--grid",
            "50",
            "--filter",
            "yaw:45:",
            "--tile",
            "64",
            "--out",
            s(&p("yaw")),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            err.contains(&format!("{at_least_45} of 50 samples")),
            "{err}"
        );
        // Exactly the images numpy found with yaw >= 45, listed by increasing yaw.
        let listed: Vec<(String, f64)> = err
            .lines()
            .filter_map(|l| {
                let (name, y) = l.trim().split_once("  yaw ")?;
                let image = name.split_once('/')?.1.to_string();
                Some((image, y.parse().ok()?))
            })
            .collect();
        assert!(listed.windows(2).all(|w| w[0].1 <= w[1].1), "{err}");
        let mut names: Vec<&str> = listed.iter().map(|(n, _)| n.as_str()).collect();
        names.sort();
        let r = reference();
        let want: Vec<&str> = r["yaw_at_least_45"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(names, want);
        let cols = f64::from(at_least_45).sqrt().ceil() as u32;
        let img = image::open(p("yaw")).unwrap();
        check_sheet(&img, at_least_45, cols, 64);

        // Random with a seed: the same picture twice, another with another seed.
        for (name, seed) in [("r1", "3"), ("r2", "3"), ("r3", "4")] {
            let (code, _, err) = run(&[
                "show",
                s(path),
                "--grid",
                "6",
                "--filter",
                "random",
                "--seed",
                seed,
                "--columns",
                "3",
                "--tile",
                "48",
                "--out",
                s(&p(name)),
            ]);
            assert_eq!(code, 0, "{err}");
        }
        let r1 = std::fs::read(p("r1")).unwrap();
        assert_eq!(r1, std::fs::read(p("r2")).unwrap());
        assert_ne!(r1, std::fs::read(p("r3")).unwrap());
        let img = image::open(p("r1")).unwrap();
        check_sheet(&img, 6, 3, 48);

        // Largest disagreements.
        let (code, _, err) = run(&[
            "show",
            s(path),
            "--grid",
            "4",
            "--filter",
            "disagreement",
            "--tile",
            "64",
            "--out",
            s(&p("dis")),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("4 of 4 samples"), "{err}");
        let img = image::open(p("dis")).unwrap();
        check_sheet(&img, 4, 2, 64);
    }
}

#[test]
fn bad_grid_arguments_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let mini = mini_dir();
    let out = tmp.path().join("g.png");
    let cases: [&[&str]; 6] = [
        &["--grid", "4", "--filter", "pitch:1:2"],
        &["--grid", "4", "--filter", "yaw:50:10"],
        &["--grid", "0"],
        &["--grid", "4", "--filter", "yaw:100:"],
        &[IMAGE, "--filter", "random"],
        &[IMAGE, "--grid", "4"],
    ];
    for extra in cases {
        let mut args = vec!["show", s(&mini), "--out", s(&out)];
        args.extend_from_slice(extra);
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?}");
    }
    let (code, _, err) = run(&[
        "show",
        s(&mini),
        IMAGE,
        "--out",
        s(&tmp.path().join("x.jpg")),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("PNG"), "{err}");
    assert!(!Path::new(&tmp.path().join("x.jpg")).exists());
}

/// The generator perturbed a few stored labels by known amounts
/// (fixtures/mini/synth_manifest.json) and stored the pipeline's own output for
/// the rest: the largest disagreements are exactly the perturbed samples, each
/// by its largest perturbation.
#[test]
fn disagreement_grid_finds_the_perturbed_labels() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini/synth_manifest.json");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    let mut want: Vec<(String, f64)> = manifest["perturbed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            let d = &x["delta"];
            let m = ["pitch", "yaw", "roll"]
                .iter()
                .map(|k| d[k].as_f64().unwrap().abs())
                .fold(0.0, f64::max);
            (
                format!(
                    "{}/{}",
                    x["split"].as_str().unwrap(),
                    x["image"].as_str().unwrap()
                ),
                m,
            )
        })
        .collect();
    want.sort_by(|a, b| a.0.cmp(&b.0));
    let n = want.len();
    assert!(n >= 3);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("d.png");
    let n_text = n.to_string();
    let (code, _, err) = run(&[
        "show",
        s(&mini_dir()),
        "--grid",
        &n_text,
        "--filter",
        "disagreement",
        "--tile",
        "32",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut got: Vec<(String, f64)> = err
        .lines()
        .filter_map(|l| {
            let (name, rest) = l.trim().split_once("  disagreement ")?;
            Some((name.to_string(), rest.trim_end_matches('°').parse().ok()?))
        })
        .collect();
    assert_eq!(got.len(), n, "{err}");
    // Listed largest first.
    assert!(got.windows(2).all(|w| w[0].1 >= w[1].1), "{err}");
    got.sort_by(|a, b| a.0.cmp(&b.0));
    for ((gn, gd), (wn, wd)) in got.iter().zip(&want) {
        assert_eq!(gn, wn);
        assert!((gd - wd).abs() < 0.01, "{gn}: {gd} vs perturbation {wd}");
    }
}
