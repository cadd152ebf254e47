//! Issue 18: `bengal-hp export` into the layouts head-pose training code reads.
//! Every format is read back (csv, serde_json, matrw, SciPy's values committed
//! once, ndarray-npy) and compared with the release's labels exactly.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

use crate::support::*;
use assert_cmd::Command;
use bengal_hp::commands::export::w300lp::read_mat;
use bengal_hp::release::link::SourceIndex;
use bengal_hp::release::Release;
use bengal_hp::{Sample, Split};
use ndarray::{Array0, Array2, Array4};
use ndarray_npy::NpzReader;
use serde_json::Value;

/// Runs `export` and returns (code, stdout, stderr).
fn export(release: &Path, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let o = Command::new(crate::support::bin_path())
        .arg("export")
        .arg(release)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        err,
    )
}

/// Every sample of the mini release, keyed by image name.
fn labels() -> BTreeMap<String, Sample> {
    let r = Release::open(mini()).unwrap();
    let schema = r.detect_schema().unwrap();
    let mut m = BTreeMap::new();
    for split in Split::ALL {
        for s in r.samples(split, &schema) {
            let s = s.unwrap();
            m.insert(s.image.clone(), s);
        }
    }
    m
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

/// A number of a JSON line, parsed from its text (serde_json's default float
/// parser may be one ulp off; Rust's `parse` is exact).
fn json_num(line: &str, key: &str) -> Option<f64> {
    let pat = format!("\"{key}\":");
    let at = line.find(&pat)? + pat.len();
    let tail = &line[at..];
    let end = tail.find([',', '}']).unwrap_or(tail.len());
    tail[..end].parse().ok()
}

fn no_temp_beside(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.contains(".export-"), "temporary folder left: {n}");
    }
}

/// Compares one exported row (by column name) with the release's sample.
fn check_row(get: &dyn Fn(&str) -> Option<f64>, s: &Sample) {
    let pose = s.annotation.pose.unwrap();
    assert_eq!(get("yaw"), Some(pose.yaw), "{}", s.image);
    assert_eq!(get("pitch"), Some(pose.pitch), "{}", s.image);
    assert_eq!(get("roll"), Some(pose.roll), "{}", s.image);
    let b = s.annotation.bbox.unwrap();
    assert_eq!(
        [
            get("bbox_x1"),
            get("bbox_y1"),
            get("bbox_x2"),
            get("bbox_y2")
        ],
        [Some(b.x1), Some(b.y1), Some(b.x2), Some(b.y2)]
    );
    for (i, p) in s.annotation.landmarks.iter().enumerate() {
        assert_eq!(get(&format!("x{i}")), Some(p[0]), "{} x{i}", s.image);
        assert_eq!(get(&format!("y{i}")), Some(p[1]), "{} y{i}", s.image);
    }
}

#[test]
fn table_csv_holds_every_label_exactly() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("t");
    let (code, stdout, err) = export(&mini(), &out, &["--to", "table"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("exported 72 head images (train 56, test 16)"),
        "{stdout}"
    );
    let want = labels();
    let r = Release::open(mini()).unwrap();
    let meta = [
        r.metadata(Split::Train).unwrap().records,
        r.metadata(Split::Test).unwrap().records,
    ];
    let index = SourceIndex::new(&meta);
    let mut rd = csv::Reader::from_path(out.join("labels.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header.len(), 149);
    assert_eq!(&header[..5], ["split", "image", "yaw", "pitch", "roll"]);
    assert_eq!(header[9], "x0");
    assert_eq!(header[148], "attribution");
    let mut n = 0;
    let mut with_source = 0;
    for row in rd.records() {
        let row = row.unwrap();
        let col = |k: &str| header.iter().position(|h| h == k).map(|i| &row[i]);
        let path = col("image").unwrap();
        let name = path.rsplit('/').next().unwrap();
        let s = &want[name];
        assert_eq!(col("split"), Some(s.split.name()));
        assert_eq!(path, r.image_path(s.split, name));
        check_row(&|k| col(k).map(num), s);
        let src = index.source_of(name);
        assert_eq!(
            col("source_file").unwrap(),
            src.map(|x| x.file.as_str()).unwrap_or("")
        );
        assert_eq!(
            col("uploader").unwrap(),
            src.and_then(|x| x.uploader.as_deref()).unwrap_or("")
        );
        assert_eq!(
            col("license").unwrap(),
            src.and_then(|x| x.license.as_deref()).unwrap_or("")
        );
        with_source += usize::from(src.is_some());
        n += 1;
    }
    assert_eq!(n, 72);
    assert_eq!(with_source, 72, "every mini head links to a source row");
    no_temp_beside(d.path());
}

#[test]
fn table_jsonl_of_one_split_from_a_zip() {
    let d = tempfile::tempdir().unwrap();
    let zip = d.path().join("r.zip");
    zip_dir(&mini(), &zip, "Bengal-HP_RU/");
    let out = d.path().join("t");
    let (code, _, err) = export(
        &zip,
        &out,
        &["--to", "table", "--format", "jsonl", "--split", "test"],
    );
    assert_eq!(code, 0, "{err}");
    let want = labels();
    let text = std::fs::read_to_string(out.join("labels.jsonl")).unwrap();
    assert_eq!(text.lines().count(), 16);
    for line in text.lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["split"], "test");
        let name = v["image"].as_str().unwrap().rsplit('/').next().unwrap();
        check_row(&|k| json_num(line, k), &want[name]);
        assert!(v["uploader"].is_string());
    }
}

#[cfg(unix)]
/// (copied or cloned, linked) from the summary line.
fn placed(stdout: &str) -> (usize, usize) {
    let n = |after: &str| -> usize {
        let at = stdout
            .find(after)
            .unwrap_or_else(|| panic!("{after:?} in {stdout}"));
        stdout[..at].rsplit(" ").next().unwrap().parse().unwrap()
    };
    (n(" copied,") + n(" cloned (copy-on-write)"), n(" linked"))
}

fn inode(p: &Path) -> u64 {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(p).unwrap().ino()
}

#[test]
fn imagefolder_copies_images_and_writes_metadata_and_a_card() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("hf");
    let (code, stdout, err) = export(&mini(), &out, &["--to", "imagefolder"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(placed(&stdout), (72, 0), "{stdout}");
    let want = labels();
    let r = Release::open(mini()).unwrap();
    for (split, count) in [(Split::Train, 56), (Split::Test, 16)] {
        let dir = out.join(split.name());
        let text = std::fs::read_to_string(dir.join("metadata.jsonl")).unwrap();
        assert_eq!(text.lines().count(), count);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), count + 1);
        for line in text.lines() {
            let v: Value = serde_json::from_str(line).unwrap();
            let name = v["file_name"].as_str().unwrap();
            let s = &want[name];
            assert_eq!(s.split, split);
            assert_eq!(v["release_path"], r.image_path(split, name));
            assert!(
                v.get("image").is_none(),
                "no column clashes with datasets' image"
            );
            check_row(&|k| json_num(line, k), s);
            let src = mini().join(r.image_path(split, name));
            assert_eq!(
                std::fs::read(dir.join(name)).unwrap(),
                std::fs::read(&src).unwrap()
            );
            #[cfg(unix)]
            assert_ne!(inode(&dir.join(name)), inode(&src), "{name} is a copy");
        }
    }
    let card = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        card.contains("| train | 56 |") && card.contains("| test | 16 |"),
        "{card}"
    );
    assert!(card.contains("| all | 72 |"));
    assert!(card.contains("Bengal-HP_RU: A Dataset of Bengal People For Head Pose Estimation"));
    assert!(card.contains("CC BY-SA 4.0"));
}

#[test]
fn imagefolder_from_a_zip_copies_the_bytes() {
    let d = tempfile::tempdir().unwrap();
    let zip = d.path().join("r.zip");
    zip_dir(&mini(), &zip, "");
    let out = d.path().join("hf");
    let (code, stdout, err) = export(&zip, &out, &["--to", "imagefolder", "--split", "train"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(placed(&stdout), (56, 0), "{stdout}");
    assert!(!out.join("test").exists());
    let r = Release::open(mini()).unwrap();
    for name in &r.files(Split::Train).images {
        assert_eq!(
            std::fs::read(out.join("train").join(name)).unwrap(),
            std::fs::read(mini().join(r.image_path(Split::Train, name))).unwrap()
        );
    }
}

#[test]
fn w300lp_mat_files_hold_the_labels_in_radians() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("w");
    let (code, _, err) = export(&mini(), &out, &["--to", "300w-lp"]);
    assert_eq!(code, 0, "{err}");
    let want = labels();
    let mut n = 0;
    for (split, count) in [(Split::Train, 56), (Split::Test, 16)] {
        let list = std::fs::read_to_string(out.join(format!("{}.txt", split.name()))).unwrap();
        assert_eq!(list.lines().count(), count);
        // Names relative to the split's own folder: --data_dir DIR/train.
        let root = out.join(split.name());
        for line in list.lines() {
            assert!(!line.contains('/'), "{line}");
            let s = &want[&format!("{line}.jpg")];
            assert!(root.join(format!("{line}.jpg")).is_file());
            let (pose, pt2d) = read_mat(&root.join(format!("{line}.mat"))).unwrap();
            let p = s.annotation.pose.unwrap();
            assert_eq!(
                pose,
                [
                    p.pitch.to_radians(),
                    p.yaw.to_radians(),
                    p.roll.to_radians(),
                    0.0,
                    0.0,
                    0.0,
                    0.0
                ]
            );
            // What Hopenet computes from it: pose * 180 / pi.
            assert!((pose[1] * 180.0 / std::f64::consts::PI - p.yaw).abs() < 1e-12);
            for (i, q) in s.annotation.landmarks.iter().enumerate() {
                assert_eq!([pt2d[2 * i], pt2d[2 * i + 1]], [q[0], q[1]]);
            }
            n += 1;
        }
    }
    assert_eq!(n, 72);
}

#[test]
fn w300lp_negate_flips_the_named_axes() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("w");
    let (code, _, err) = export(
        &mini(),
        &out,
        &[
            "--to",
            "300w-lp",
            "--split",
            "test",
            "--negate",
            "pitch,roll",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(!out.join("train.txt").exists());
    let want = labels();
    let list = std::fs::read_to_string(out.join("test.txt")).unwrap();
    let line = list.lines().next().unwrap();
    let s = &want[&format!("{line}.jpg")];
    let (pose, _) = read_mat(&out.join(format!("test/{line}.mat"))).unwrap();
    let p = s.annotation.pose.unwrap();
    assert_eq!(
        &pose[..3],
        [
            (-p.pitch).to_radians(),
            p.yaw.to_radians(),
            (-p.roll).to_radians()
        ]
    );
}

/// `fixtures/export/loadmat.py` read three `.mat` files of the mini release's
/// test split with SciPy's `loadmat` and wrote what it saw; the files written
/// now must read the same.
#[test]
fn w300lp_reads_in_scipy_as_committed() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("w");
    let (code, _, err) = export(&mini(), &out, &["--to", "300w-lp", "--split", "test"]);
    assert_eq!(code, 0, "{err}");
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/export/loadmat.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let files = reference["files"].as_object().unwrap();
    assert_eq!(files.len(), 3);
    let want = labels();
    for (name, v) in files {
        assert_eq!(v["Pose_Para_shape"], serde_json::json!([1, 7]));
        assert_eq!(v["pt2d_shape"], serde_json::json!([2, 68]));
        assert_eq!(v["Pose_Para_dtype"], "float64");
        let (pose, pt2d) = read_mat(&out.join(format!("test/{name}.mat"))).unwrap();
        let sp: Vec<f64> = v["Pose_Para"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| num(x.as_str().unwrap()))
            .collect();
        assert_eq!(pose, sp, "{name}");
        // SciPy's row 0 is x, row 1 is y: what Hopenet's crop reads.
        let xs: Vec<f64> = v["pt2d_x"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| num(x.as_str().unwrap()))
            .collect();
        let ys: Vec<f64> = v["pt2d_y"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| num(x.as_str().unwrap()))
            .collect();
        let s = &want[&format!("{name}.jpg")];
        for i in 0..68 {
            assert_eq!([xs[i], ys[i]], [pt2d[2 * i], pt2d[2 * i + 1]]);
            assert_eq!(xs[i], s.annotation.landmarks[i][0]);
            assert_eq!(ys[i], s.annotation.landmarks[i][1]);
        }
        let p = s.annotation.pose.unwrap();
        let deg: Vec<f64> = v["pitch_yaw_roll_degrees"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| num(x.as_str().unwrap()))
            .collect();
        for (a, b) in deg.iter().zip([p.pitch, p.yaw, p.roll]) {
            assert!((a - b).abs() < 1e-12, "{name}: {a} vs {b}");
        }
    }
}

#[test]
fn fsanet_npz_holds_crops_and_poses() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("f");
    let (code, _, err) = export(
        &mini(),
        &out,
        &[
            "--to",
            "fsanet-npz",
            "--size",
            "32",
            "--margin",
            "0.4",
            "--channels",
            "rgb",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let want = labels();
    let r = Release::open(mini()).unwrap();
    for (split, count) in [(Split::Train, 56usize), (Split::Test, 16)] {
        let mut z =
            NpzReader::new(File::open(out.join(format!("{}.npz", split.name()))).unwrap()).unwrap();
        let images: Array4<u8> = z.by_name("image").unwrap();
        let pose: Array2<f64> = z.by_name("pose").unwrap();
        let size: Array0<i64> = z.by_name("img_size").unwrap();
        assert_eq!(images.shape(), [count, 32, 32, 3]);
        assert_eq!(pose.shape(), [count, 3]);
        assert_eq!(size.into_scalar(), 32);
        for (i, name) in r.files(split).images.iter().enumerate() {
            let p = want[name].annotation.pose.unwrap();
            assert_eq!(
                [pose[[i, 0]], pose[[i, 1]], pose[[i, 2]]],
                [p.yaw, p.pitch, p.roll]
            );
        }
        // The first crop, re-derived here: the box grown by 0.4 per side, clamped, resized.
        let name = &r.files(split).images[0];
        let b = want[name].annotation.bbox.unwrap();
        let img = r.load_image(split, name).unwrap().into_rgb8();
        let (w, h) = (img.width() as f64, img.height() as f64);
        let (bw, bh) = (b.x2 - b.x1, b.y2 - b.y1);
        let x0 = (b.x1 - 0.4 * bw).floor().clamp(0.0, w) as u32;
        let x1 = (b.x2 + 0.4 * bw).ceil().clamp(0.0, w) as u32;
        let y0 = (b.y1 - 0.4 * bh).floor().clamp(0.0, h) as u32;
        let y1 = (b.y2 + 0.4 * bh).ceil().clamp(0.0, h) as u32;
        // Resized as OpenCV's INTER_LINEAR does (resize_crop: tested against
        // OpenCV's bytes in src/commands/export/fsanet.rs).
        let small = bengal_hp::commands::export::fsanet::resize_crop(
            img.as_raw(),
            img.width(),
            img.height(),
            (x0, y0, x1 - x0, y1 - y0),
            32,
        )
        .unwrap();
        let got: Vec<u8> = images
            .index_axis(ndarray::Axis(0), 0)
            .iter()
            .copied()
            .collect();
        assert_eq!(got, small);
    }
}

#[test]
fn an_output_inside_the_release_is_refused_even_with_force() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let before = std::fs::read_dir(root.join("train")).unwrap().count();
    for extra in [&[][..], &["--force"][..]] {
        let mut args = vec!["--to", "table"];
        args.extend(extra);
        let (code, _, err) = export(&root, &root.join("train/labels"), &args);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("inside the release"), "{err}");
        // A folder holding the release would be replaced: refused too.
        let (code, _, err) = export(&root, d.path(), &args);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("a folder holding the release"), "{err}");
    }
    assert_eq!(
        std::fs::read_dir(root.join("train")).unwrap().count(),
        before
    );
    no_temp_beside(&root.join("train"));
}

#[test]
fn a_non_empty_output_needs_force() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "x").unwrap();
    let (code, _, err) = export(&mini(), &out, &["--to", "table"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("not empty") && err.contains("--force"),
        "{err}"
    );
    assert!(out.join("keep.txt").exists());
    let (code, _, err) = export(&mini(), &out, &["--to", "table", "--force"]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.join("keep.txt").exists());
    assert!(out.join("labels.csv").exists());
    // An empty folder is fine without --force.
    let empty = d.path().join("e");
    std::fs::create_dir(&empty).unwrap();
    assert_eq!(export(&mini(), &empty, &["--to", "table"]).0, 0);
    no_temp_beside(d.path());
}

#[test]
fn an_unreadable_annotation_fails_and_leaves_nothing() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let npz = root.join("test/npz_test");
    let first = std::fs::read_dir(&npz)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::write(&first, b"not an npz").unwrap();
    let out = d.path().join("hf");
    let (code, _, err) = export(&root, &out, &["--to", "imagefolder"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(first.file_name().unwrap().to_str().unwrap()),
        "{err}"
    );
    assert!(!out.exists());
    no_temp_beside(d.path());
}

#[test]
fn flags_of_another_format_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let (code, _, err) = export(&mini(), &out, &["--to", "imagefolder", "--size", "32"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--size and --margin apply to --to fsanet-npz only"),
        "{err}"
    );
    let (code, _, err) = export(&mini(), &out, &["--to", "300w-lp", "--negate", "tilt"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown axis"), "{err}");
    assert!(!out.exists());
}

#[test]
fn the_one_pass_read_gives_the_labels_of_the_per_file_read() {
    // `export` detects the schema and reads the labels in one pass over the
    // annotation files; it must give exactly what detection plus one read per
    // file gives.
    let r = Release::open(mini()).unwrap();
    let schema = r.detect_schema().unwrap();
    let none = |_: u64| {};
    let (got_schema, got) =
        bengal_hp::commands::export::read_records(&r, &Split::ALL, &none).unwrap();
    let want = bengal_hp::commands::export::records(&r, &schema, &Split::ALL, &none).unwrap();
    assert_eq!(got_schema, schema);
    assert_eq!(got.len(), 72);
    assert_eq!(got, want);
    let test_only = bengal_hp::commands::export::read_records(&r, &[Split::Test], &none)
        .unwrap()
        .1;
    assert_eq!(test_only, want[56..].to_vec());
}

#[cfg(unix)]
#[test]
fn a_symlinked_image_is_copied_from_its_target_or_linked_when_asked() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let r = Release::open(&root).unwrap();
    let name = r.files(Split::Train).images[3].clone();
    let img = root.join(r.image_path(Split::Train, &name));
    // The bytes move elsewhere inside the release; a relative link takes their place.
    let target = root.join("moved.jpg");
    std::fs::rename(&img, &target).unwrap();
    std::os::unix::fs::symlink("../../moved.jpg", &img).unwrap();
    assert!(img.is_file(), "the link resolves");
    let out = d.path().join("hf");
    let (code, stdout, err) = export(&root, &out, &["--to", "imagefolder"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(placed(&stdout), (72, 0), "{stdout}");
    let got = out.join("train").join(&name);
    assert!(
        std::fs::symlink_metadata(&got)
            .unwrap()
            .file_type()
            .is_file(),
        "a file, not a link"
    );
    assert_ne!(inode(&got), inode(&target));
    assert_eq!(
        std::fs::read(&got).unwrap(),
        std::fs::read(&target).unwrap()
    );
    // --link hard: the file the link names, hard-linked (and said so).
    let out = d.path().join("hard");
    let (code, stdout, err) = export(&root, &out, &["--to", "imagefolder", "--link", "hard"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(placed(&stdout), (0, 72), "{stdout}");
    assert!(
        err.contains("an in-place edit of one rewrites the release"),
        "{err}"
    );
    assert_eq!(inode(&out.join("train").join(&name)), inode(&target));
    // --link symlink: absolute links to the release's files.
    let out = d.path().join("soft");
    let (code, _, err) = export(&root, &out, &["--to", "300w-lp", "--link", "symlink"]);
    assert_eq!(code, 0, "{err}");
    let stem = name.rsplit_once('.').unwrap().0;
    let l = std::fs::read_link(out.join("train").join(format!("{stem}.jpg"))).unwrap();
    assert_eq!(l, std::fs::canonicalize(&target).unwrap());
}

#[cfg(unix)]
#[test]
fn an_image_the_listing_leaves_out_fails_the_export() {
    // A link leaving the release is not read (the listing records it): the
    // export must not quietly write 71 of 72 heads.
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let r = Release::open(&root).unwrap();
    let name = r.files(Split::Train).images[3].clone();
    let img = root.join(r.image_path(Split::Train, &name));
    std::fs::rename(&img, d.path().join("outside.jpg")).unwrap();
    std::os::unix::fs::symlink("../../../outside.jpg", &img).unwrap();
    let out = d.path().join("hf");
    let (code, _, err) = export(&root, &out, &["--to", "imagefolder"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&name), "{err}");
    assert!(err.contains("symbolic link leaving the release"), "{err}");
    assert!(
        err.contains("export would leave it out (1 such entry"),
        "{err}"
    );
    assert!(!out.exists());
    no_temp_beside(d.path());
    // The test split alone does not hold it: that export goes ahead.
    let (code, stdout, err) = export(&root, &out, &["--to", "table", "--split", "test"]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("exported 16 head images"), "{stdout}");
}

#[test]
fn an_annotation_without_its_image_fails_the_export() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let r = Release::open(&root).unwrap();
    let name = r.files(Split::Test).images[5].clone();
    std::fs::remove_file(root.join(r.image_path(Split::Test, &name))).unwrap();
    let out = d.path().join("t");
    let (code, _, err) = export(&root, &out, &["--to", "table"]);
    assert_eq!(code, 2, "{err}");
    let stem = name.rsplit_once('.').unwrap().0;
    assert!(err.contains(&format!("{stem}.npz")), "{err}");
    assert!(
        err.contains(
            "no head image with its name in test/images_test (1 annotation file without an image)"
        ),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn fsanet_default_margin_is_fsanets_0_6() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("f");
    let (code, _, err) = export(
        &mini(),
        &out,
        &["--to", "fsanet-npz", "--size", "16", "--channels", "rgb"],
    );
    assert_eq!(code, 0, "{err}");
    let want = labels();
    let r = Release::open(mini()).unwrap();
    let mut z = NpzReader::new(File::open(out.join("train.npz")).unwrap()).unwrap();
    let images: Array4<u8> = z.by_name("image").unwrap();
    for i in [0usize, 7, 55] {
        let name = &r.files(Split::Train).images[i];
        let b = want[name].annotation.bbox.unwrap();
        let img = r.load_image(Split::Train, name).unwrap().into_rgb8();
        let (w, h) = (img.width() as f64, img.height() as f64);
        let (bw, bh) = (b.x2 - b.x1, b.y2 - b.y1);
        let x0 = (b.x1 - 0.6 * bw).floor().clamp(0.0, w) as u32;
        let x1 = (b.x2 + 0.6 * bw).ceil().clamp(0.0, w) as u32;
        let y0 = (b.y1 - 0.6 * bh).floor().clamp(0.0, h) as u32;
        let y1 = (b.y2 + 0.6 * bh).ceil().clamp(0.0, h) as u32;
        assert_eq!(
            bengal_hp::commands::export::fsanet::crop_rect(
                &b,
                bengal_hp::commands::export::fsanet::DEFAULT_MARGIN,
                img.width(),
                img.height()
            ),
            Some((x0, y0, x1, y1))
        );
        let small = bengal_hp::commands::export::fsanet::resize_crop(
            img.as_raw(),
            img.width(),
            img.height(),
            (x0, y0, x1 - x0, y1 - y0),
            16,
        )
        .unwrap();
        let got: Vec<u8> = images
            .index_axis(ndarray::Axis(0), i)
            .iter()
            .copied()
            .collect();
        assert_eq!(got, small, "crop {i} ({name})");
    }
}

#[test]
fn fsanet_crops_match_fsanets_own_opencv_pipeline() {
    // fixtures/export/cv2_mini_crops.py: cv2.imread, the same crop rectangle,
    // cv2.resize(crop, (16, 16)) as FSA-Net's TYY_create_db_type1.py calls it,
    // BGR turned to RGB. The export's default order is FSA-Net's own, BGR: its
    // crops are the fixture's with the last axis reversed. The decoders differ
    // (libjpeg-turbo there, zune-jpeg here) and so do the fixed-point weights:
    // a level at most.
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("f");
    let (code, _, err) = export(&mini(), &out, &["--to", "fsanet-npz", "--size", "16"]);
    assert_eq!(code, 0, "{err}");
    let mut z = NpzReader::new(File::open(out.join("train.npz")).unwrap()).unwrap();
    let images: Array4<u8> = z.by_name("image").unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/export/cv2_mini_crops.npz");
    let mut want = NpzReader::new(File::open(path).unwrap()).unwrap();
    let r = Release::open(mini()).unwrap();
    for k in 0..3 {
        let i: Array0<i64> = want.by_name(&format!("index{k}")).unwrap();
        let i = i.into_scalar() as usize;
        let name: ndarray::Array1<u8> = want.by_name(&format!("name{k}")).unwrap();
        let name = String::from_utf8(name.to_vec()).unwrap();
        assert_eq!(r.files(Split::Train).images[i], name, "row {i}");
        let cv: ndarray::Array3<u8> = want.by_name(&format!("crop{k}")).unwrap();
        let mut cv = cv;
        cv.invert_axis(ndarray::Axis(2));
        let got = images.index_axis(ndarray::Axis(0), i);
        assert_eq!(got.shape(), cv.shape());
        let diffs: Vec<i32> = got
            .iter()
            .zip(cv.iter())
            .map(|(&a, &b)| (i32::from(a) - i32::from(b)).abs())
            .collect();
        let worst = diffs.iter().copied().max().unwrap();
        let off = diffs.iter().filter(|&&v| v > 0).count();
        assert!(worst <= 1, "{name}: a byte {worst} levels from OpenCV's");
        assert!(
            off * 4 <= diffs.len(),
            "{name}: {off} of {} bytes differ",
            diffs.len()
        );
    }
}

#[test]
fn w300lp_leaves_only_images_and_mat_files() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("w");
    let (code, _, err) = export(&mini(), &out, &["--to", "300w-lp", "--split", "test"]);
    assert_eq!(code, 0, "{err}");
    let mut names: Vec<String> = std::fs::read_dir(out.join("test"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 32, "{names:?}");
    assert!(names
        .iter()
        .all(|n| n.ends_with(".jpg") || n.ends_with(".mat")));
    let mut top: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    top.sort();
    assert_eq!(top, ["test", "test.txt"]);
    // Every file reads with matrw and holds its own record's values.
    let want = labels();
    for n in names.iter().filter(|n| n.ends_with(".mat")) {
        let (pose, _) = read_mat(&out.join("test").join(n)).unwrap();
        let p = want[&n.replace(".mat", ".jpg")].annotation.pose.unwrap();
        assert_eq!(pose[1], p.yaw.to_radians(), "{n}");
    }
}

// ---- Issue 25: never through to the release, no traps for training code ----

/// Every format, as `--to` arguments.
const FORMATS: [&[&str]; 5] = [
    &["--to", "table"],
    &["--to", "table", "--format", "jsonl"],
    &["--to", "imagefolder"],
    &["--to", "300w-lp"],
    &["--to", "fsanet-npz", "--size", "16"],
];

/// Rewrites a file in place as PIL's `save` and `cv2.imwrite` do: open the
/// path for writing (truncating it) and write new bytes.
fn rewrite_in_place(p: &Path) {
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .truncate(true)
        .open(p)
        .unwrap();
    std::io::Write::write_all(&mut f, b"\xFF\xD8edited in place\xFF\xD9").unwrap();
}

#[test]
fn an_in_place_edit_of_an_export_leaves_the_release_unchanged() {
    let d = tempfile::tempdir().unwrap();
    let data = d.path().join("data");
    let root = mini_copy(&data);
    let zip = d.path().join("r.zip");
    zip_dir(&root, &zip, "Bengal-HP_RU/");
    let before = files_of(d.path());
    for (i, release) in [&root, &zip].into_iter().enumerate() {
        for (k, args) in FORMATS.iter().enumerate() {
            let out = d.path().join(format!("out-{i}-{k}"));
            let (code, _, err) = export(release, &out, args);
            assert_eq!(code, 0, "{args:?}: {err}");
            let files = files_of(&out);
            assert!(!files.is_empty());
            for rel in files.keys() {
                rewrite_in_place(&out.join(rel));
            }
            let now = files_of(d.path());
            for (p, bytes) in &before {
                assert_eq!(
                    now.get(p),
                    Some(bytes),
                    "{args:?} from {release:?}: {p} changed"
                );
            }
            std::fs::remove_dir_all(&out).unwrap();
        }
    }
}

#[test]
fn an_in_place_edit_through_link_hard_reaches_the_release_as_its_help_says() {
    // The one way through, asked for by name: the release's image changes.
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    let out = d.path().join("w");
    let (code, _, err) = export(&root, &out, &["--to", "300w-lp", "--link", "hard"]);
    assert_eq!(code, 0, "{err}");
    let r = Release::open(&root).unwrap();
    let name = &r.files(Split::Test).images[0];
    let stem = name.rsplit_once('.').unwrap().0;
    rewrite_in_place(&out.join("test").join(format!("{stem}.jpg")));
    let src = std::fs::read(root.join(r.image_path(Split::Test, name))).unwrap();
    assert_eq!(src, b"\xFF\xD8edited in place\xFF\xD9");
    // From a zip there is nothing to link to: refused, not silently copied.
    let zip = d.path().join("r.zip");
    zip_dir(&mini(), &zip, "");
    let (code, _, err) = export(
        &zip,
        &d.path().join("z"),
        &["--to", "imagefolder", "--link", "hard"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("a release folder"), "{err}");
}

/// What 6DRepNet's and TokenHPE's `create_filename_list.py --root_dir DIR`
/// lists: every `.jpg` under DIR (os.walk), as `./sub/NAME` without extension.
fn create_filename_list(root_dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = walkdir::WalkDir::new(root_dir)
        .into_iter()
        .map(|e| e.unwrap())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".jpg"))
        .map(|e| {
            let rel = e.path().strip_prefix(root_dir).unwrap().to_str().unwrap();
            format!("./{}", rel.strip_suffix(".jpg").unwrap())
        })
        .collect();
    v.sort();
    v
}

#[test]
fn each_split_is_its_own_root_for_the_tools_that_walk_a_folder() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("w");
    let (code, _, err) = export(&mini(), &out, &["--to", "300w-lp"]);
    assert_eq!(code, 0, "{err}");
    let r = Release::open(mini()).unwrap();
    for (split, count) in [(Split::Train, 56), (Split::Test, 16)] {
        let data_dir = out.join(split.name());
        let walked = create_filename_list(&data_dir);
        assert_eq!(
            walked.len(),
            count,
            "{split:?}: the walk sees this split only"
        );
        let mut stems: Vec<String> = r
            .files(split)
            .images
            .iter()
            .map(|n| format!("./{}", n.rsplit_once('.').unwrap().0))
            .collect();
        stems.sort();
        assert_eq!(walked, stems);
        // Hopenet's loader: os.path.join(data_dir, line + '.jpg' / '.mat').
        let list = std::fs::read_to_string(out.join(format!("{}.txt", split.name()))).unwrap();
        for line in list.lines() {
            assert!(data_dir.join(format!("{line}.jpg")).is_file(), "{line}");
            assert!(data_dir.join(format!("{line}.mat")).is_file(), "{line}");
        }
    }
    // imagefolder: each split folder holds its images and its metadata only.
    let hf = d.path().join("hf");
    let (code, _, err) = export(&mini(), &hf, &["--to", "imagefolder"]);
    assert_eq!(code, 0, "{err}");
    for (split, count) in [(Split::Train, 56), (Split::Test, 16)] {
        let names = names(&hf.join(split.name()));
        assert_eq!(names.len(), count + 1);
        for n in names.iter().filter(|n| *n != "metadata.jsonl") {
            assert!(r.files(split).images.contains(n), "{n} in {split:?}");
        }
    }
}

/// A copy of the mini release with the first two train heads at yaw −100.8°
/// (as two paper-scale heads are); returns the root and their names.
fn mini_beyond_99(dir: &Path) -> (std::path::PathBuf, Vec<String>) {
    let root = mini_copy(dir);
    let r = Release::open(&root).unwrap();
    let mut names = Vec::new();
    for image in &r.files(Split::Train).images[..2] {
        let npz = r.npz_for(Split::Train, image).unwrap().to_string();
        rewrite_npz(&root.join(r.npz_path(Split::Train, &npz)), |v| {
            for (name, _, values) in v.iter_mut() {
                if name == "yaw" {
                    values[0] = -100.8;
                }
            }
        });
        names.push(image.clone());
    }
    (root, names)
}

/// Hopenet's bin of an angle: `np.digitize(angle, range(-99, 102, 3)) - 1`.
fn hopenet_bin(angle: f64) -> i64 {
    let edges: Vec<f64> = (-99..102).step_by(3).map(f64::from).collect();
    edges.iter().filter(|&&e| angle >= e).count() as i64 - 1
}

#[test]
fn w300lp_leaves_out_heads_beyond_99_degrees_and_lists_them() {
    let d = tempfile::tempdir().unwrap();
    let (root, beyond) = mini_beyond_99(&d.path().join("data"));
    assert_eq!(hopenet_bin(-100.8), -1, "the bin CrossEntropyLoss refuses");
    let out = d.path().join("w");
    let (code, _, err) = export(&root, &out, &["--to", "300w-lp"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("left out 2 heads with an angle beyond ±99°"),
        "{err}"
    );
    assert!(err.contains("left_out.csv"), "{err}");
    let list = std::fs::read_to_string(out.join("train.txt")).unwrap();
    assert_eq!(list.lines().count(), 54);
    for line in list.lines() {
        let (pose, _) = read_mat(&out.join("train").join(format!("{line}.mat"))).unwrap();
        for a in &pose[..3] {
            let bin = hopenet_bin(a.to_degrees());
            assert!((0..66).contains(&bin), "{line}: bin {bin}");
        }
    }
    let mut rd = csv::Reader::from_path(out.join("left_out.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    for (row, name) in rows.iter().zip(&beyond) {
        assert_eq!(&row[0], "train");
        assert!(row[1].ends_with(name.as_str()), "{row:?}");
        assert_eq!(row[2].parse::<f64>().unwrap(), -100.8);
        let stem = name.rsplit_once('.').unwrap().0;
        assert!(!out.join("train").join(format!("{stem}.jpg")).exists());
        assert!(!out.join("train").join(format!("{stem}.mat")).exists());
    }
    // --max-abs-angle none keeps them; other formats keep every head by default.
    let all = d.path().join("all");
    let (code, _, err) = export(&root, &all, &["--to", "300w-lp", "--max-abs-angle", "none"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(all.join("train.txt"))
            .unwrap()
            .lines()
            .count(),
        56
    );
    assert!(!all.join("left_out.csv").exists());
    let t = d.path().join("t");
    let (code, _, err) = export(&root, &t, &["--to", "table"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(t.join("labels.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 72
    );
    assert!(!t.join("left_out.csv").exists());
}

#[test]
fn max_abs_angle_applies_to_every_format_when_asked() {
    // Counted here from the labels the library reads: |angle| > 30° anywhere.
    let want = labels();
    let r = Release::open(mini()).unwrap();
    let kept = |split: Split| {
        r.files(split)
            .images
            .iter()
            .filter(|n| {
                let p = want[*n].annotation.pose.unwrap();
                [p.yaw, p.pitch, p.roll].iter().all(|a| a.abs() <= 30.0)
            })
            .count()
    };
    let (train, test) = (kept(Split::Train), kept(Split::Test));
    assert_eq!(
        (train, test),
        (34, 14),
        "the fixture's counts (numpy agrees)"
    );
    let d = tempfile::tempdir().unwrap();
    let hf = d.path().join("hf");
    let (code, _, err) = export(
        &mini(),
        &hf,
        &["--to", "imagefolder", "--max-abs-angle", "30"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("left out 24 heads"), "{err}");
    assert_eq!(names(&hf.join("train")).len(), train + 1);
    assert_eq!(names(&hf.join("test")).len(), test + 1);
    let card = std::fs::read_to_string(hf.join("README.md")).unwrap();
    assert!(
        card.contains("Heads with any |angle| > 30° are left out (24 of 72"),
        "{card}"
    );
    let f = d.path().join("f");
    let (code, _, err) = export(
        &mini(),
        &f,
        &["--to", "fsanet-npz", "--size", "8", "--max-abs-angle", "30"],
    );
    assert_eq!(code, 0, "{err}");
    let mut z = NpzReader::new(File::open(f.join("train.npz")).unwrap()).unwrap();
    let pose: Array2<f64> = z.by_name("pose").unwrap();
    assert_eq!(pose.shape(), [train, 3]);
    assert!(pose.iter().all(|a| a.abs() <= 30.0));
    for bad in ["-1", "ninety", "inf"] {
        let flag = format!("--max-abs-angle={bad}");
        let (code, _, err) = export(&mini(), &d.path().join("x"), &["--to", "table", &flag]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--max-abs-angle"), "{err}");
    }
}

/// The raw `.npy` bytes of one member of an npz.
fn npz_member(path: &Path, name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(File::open(path).unwrap()).unwrap();
    let mut m = z.by_name(name).unwrap();
    let mut v = Vec::new();
    std::io::Read::read_to_end(&mut m, &mut v).unwrap();
    v
}

#[test]
fn fsanet_npz_is_bgr_by_default_and_records_the_order() {
    let d = tempfile::tempdir().unwrap();
    let (bgr, rgb) = (d.path().join("bgr"), d.path().join("rgb"));
    let (code, _, err) = export(&mini(), &bgr, &["--to", "fsanet-npz", "--size", "16"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = export(
        &mini(),
        &rgb,
        &["--to", "fsanet-npz", "--size", "16", "--channels", "rgb"],
    );
    assert_eq!(code, 0, "{err}");
    for split in ["train", "test"] {
        let read = |dir: &Path| -> Array4<u8> {
            NpzReader::new(File::open(dir.join(format!("{split}.npz"))).unwrap())
                .unwrap()
                .by_name("image")
                .unwrap()
        };
        let mut flipped = read(&rgb);
        flipped.invert_axis(ndarray::Axis(3));
        assert_eq!(read(&bgr), flipped, "{split}: BGR is RGB reversed");
        for (dir, order) in [(&bgr, b"BGR"), (&rgb, b"RGB")] {
            let m = npz_member(&dir.join(format!("{split}.npz")), "channels.npy");
            let header = String::from_utf8_lossy(&m[..m.len() - 3]).into_owned();
            assert!(header.contains("'descr': '|S3'"), "{header}");
            assert!(header.contains("'shape': ()"), "{header}");
            assert_eq!(&m[m.len() - 3..], order);
        }
    }
    let (code, _, err) = export(
        &mini(),
        &d.path().join("x"),
        &["--to", "table", "--channels", "rgb"],
    );
    assert_eq!(code, 2, "{err}");
}

#[cfg(unix)]
#[test]
fn names_with_a_line_boundary_are_refused_in_every_format_with_a_list() {
    for c in ['\u{2028}', '\u{85}', '\u{0c}', '\u{1e}'] {
        let d = tempfile::tempdir().unwrap();
        let root = mini_copy(d.path());
        let r = Release::open(&root).unwrap();
        let image = r.files(Split::Train).images[5].clone();
        let npz = r.npz_for(Split::Train, &image).unwrap().to_string();
        let (stem, _) = image.rsplit_once('.').unwrap();
        let new_stem = format!("{}{c}x_0", stem.rsplit_once('_').unwrap().0);
        std::fs::rename(
            root.join(r.image_path(Split::Train, &image)),
            root.join(r.image_path(Split::Train, &format!("{new_stem}.jpg"))),
        )
        .unwrap();
        std::fs::rename(
            root.join(r.npz_path(Split::Train, &npz)),
            root.join(r.npz_path(Split::Train, &format!("{new_stem}.npz"))),
        )
        .unwrap();
        for args in &FORMATS[..4] {
            let out = d.path().join("out");
            let (code, _, err) = export(&root, &out, args);
            assert_eq!(code, 2, "U+{:04X} {args:?}: {err}", c as u32);
            assert!(
                err.contains(&format!("line boundary U+{:04X}", c as u32)),
                "{err}"
            );
            assert!(!out.exists());
        }
        // fsanet-npz writes no names: exported.
        let (code, _, err) = export(&root, &d.path().join("f"), FORMATS[4]);
        assert_eq!(code, 0, "U+{:04X}: {err}", c as u32);
    }
}

#[test]
fn two_exports_are_byte_identical_from_the_folder_and_the_zip() {
    use sha2::Digest;
    let d = tempfile::tempdir().unwrap();
    let zip = d.path().join("r.zip");
    zip_dir(&mini(), &zip, "Bengal-HP_RU/");
    for args in FORMATS {
        let mut seen: Vec<BTreeMap<String, Vec<u8>>> = Vec::new();
        for (i, release) in [mini(), mini(), zip.clone(), zip.clone()]
            .iter()
            .enumerate()
        {
            let out = d.path().join(format!("o{i}"));
            let (code, _, err) = export(release, &out, args);
            assert_eq!(code, 0, "{err}");
            seen.push(files_of(&out));
            std::fs::remove_dir_all(&out).unwrap();
            // The first two a second apart: any time stamp would differ.
            if i == 0 {
                std::thread::sleep(std::time::Duration::from_millis(1100));
            }
        }
        // A manifest of each (path, size, SHA-256 per file) is equal too.
        let manifest = |m: &BTreeMap<String, Vec<u8>>| -> Vec<(String, usize, String)> {
            m.iter()
                .map(|(p, b)| (p.clone(), b.len(), hex::encode(sha2::Sha256::digest(b))))
                .collect()
        };
        for other in &seen[1..] {
            assert_eq!(manifest(other), manifest(&seen[0]), "{args:?}");
            assert!(*other == seen[0], "{args:?}");
        }
        let text: String = seen[0]
            .iter()
            .filter(|(p, _)| {
                p.ends_with(".md")
                    || p.ends_with(".csv")
                    || p.ends_with(".jsonl")
                    || p.ends_with(".txt")
            })
            .map(|(_, b)| String::from_utf8_lossy(b).into_owned())
            .collect();
        let here = env!("CARGO_MANIFEST_DIR");
        assert!(
            !text.contains(here),
            "{args:?}: a machine path in the export"
        );
        assert!(!text.contains(d.path().to_str().unwrap()), "{args:?}");
    }
}

#[test]
fn the_card_says_the_angle_convention_and_escapes_release_text() {
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    // A licence holding ESC, a bidi override and a table bar.
    let csv = root.join("train.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lic = "CC BY-SA 4.0";
    assert!(text.contains(lic));
    std::fs::write(&csv, text.replacen(lic, "CC\u{1b}[2J BY\u{202e}gpj|x", 1)).unwrap();
    let out = d.path().join("hf");
    let (code, _, err) = export(&root, &out, &["--to", "imagefolder"]);
    assert_eq!(code, 0, "{err}");
    let card = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        !card.contains('\u{1b}') && !card.contains('\u{202e}'),
        "{card}"
    );
    assert!(card.contains("CC\\u{1b}\\[2J BY\\u{202e}gpj\\|x"), "{card}");
    assert!(
        card.contains("positive **yaw** turns the nose towards the image's left"),
        "{card}"
    );
    assert!(
        card.contains("positive **pitch** raises it (chin up)"),
        "{card}"
    );
    assert!(
        card.contains("positive **roll** tilts the top of the head towards the image's right"),
        "{card}"
    );
    assert!(card.contains("±99°"), "{card}");
    assert!(!card.contains(d.path().to_str().unwrap()), "{card}");
}

#[cfg(unix)]
#[test]
fn ctrl_c_during_an_export_leaves_no_staging_folder() {
    use std::process::Stdio;
    use std::time::Duration;
    let d = tempfile::tempdir().unwrap();
    let rel = d.path().join("rel");
    let (code, _, err) = run(&[
        "synth",
        "--out",
        rel.to_str().unwrap(),
        "--scale",
        "300",
        "--no-mesh",
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let outs = d.path().join("outs");
    std::fs::create_dir(&outs).unwrap();
    let out = outs.join("hf");
    let mut child = std::process::Command::new(crate::support::bin_path())
        .arg("export")
        .arg(rel.join("Bengal-HP_RU"))
        // fsanet-npz decodes every image (seconds on one thread in a debug
        // build): it is still running when the signal comes.
        .args(["--to", "fsanet-npz", "-q", "--out"])
        .arg(&out)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let hidden = || hidden_entries(&outs);
    interrupt_when(&mut child, "export", Duration::from_millis(5), || {
        let ready = hidden().len() == 1;
        if ready {
            // Into the export, not just after the staging folder appears (the release
            // CLI writes these 300 heads in about 0.3 s on one thread).
            std::thread::sleep(Duration::from_millis(20));
        }
        ready
    });
    assert!(!out.exists(), "no --out after Ctrl-C");
    assert_eq!(
        hidden(),
        Vec::<std::path::PathBuf>::new(),
        "no staging folder left"
    );
}

#[test]
fn the_readme_export_examples_run_as_written() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = &readme[readme.find("### export: train on it").unwrap()..];
    let block = &section[section.find("```sh").unwrap() + 5..];
    let block = &block[..block.find("```").unwrap()];
    // Continuation lines joined, comments dropped.
    let joined = block.replace("\\\n", " ");
    let lines: Vec<&str> = joined
        .lines()
        .map(|l| l.split(" # ").next().unwrap().trim())
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    let d = tempfile::tempdir().unwrap();
    let root = mini_copy(d.path());
    zip_dir(&root, &d.path().join("Bengal-HP_RU.zip"), "Bengal-HP_RU/");
    let mut ran = 0;
    for line in &lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        if words[0] == "bengal-hp" {
            let o = Command::new(crate::support::bin_path())
                .args(&words[1..])
                .current_dir(d.path())
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{line}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            ran += 1;
            continue;
        }
        // The training code's own lines: every folder and list they name exists,
        // and a data folder holds one split.
        for w in words.windows(2) {
            let p = d.path().join(w[1]);
            match w[0] {
                "--data_dir" | "--root_dir" => {
                    assert!(p.is_dir(), "{line}: {}", w[1]);
                    let split = if w[1].contains("train") {
                        "train"
                    } else {
                        "test"
                    };
                    let want = if split == "train" { 56 } else { 16 };
                    assert_eq!(create_filename_list(&p).len(), want, "{line}: one split");
                }
                "--filename_list" if !w[1].ends_with("files.txt") => {
                    assert!(p.is_file(), "{line}: {}", w[1]);
                }
                "cp" => assert!(p.is_file(), "{line}: {}", w[1]),
                _ => {}
            }
        }
        for quoted in line.split('\'').skip(1).step_by(2) {
            if quoted.contains('/') || quoted == "hf" {
                assert!(d.path().join(quoted).exists(), "{line}: {quoted}");
            }
        }
    }
    assert_eq!(ran, 4, "one export per format");
}

/// A write that fails part-way (a file-size limit: the shell's `ulimit -f`,
/// 512-byte blocks, SIGXFSZ ignored, fails writes with EFBIG as a full disk
/// fails them with ENOSPC): every format exits 2 naming a file under the
/// `--out` the user gave, never the hidden staging folder, and leaves neither.
#[cfg(unix)]
#[test]
fn a_failed_write_names_the_out_folder_not_the_staging_folder() {
    let d = tempfile::tempdir().unwrap();
    let outs = d.path().join("outs");
    std::fs::create_dir(&outs).unwrap();
    for to in ["table", "imagefolder", "300w-lp", "fsanet-npz"] {
        let out = outs.join(to);
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg("trap '' XFSZ; ulimit -f 4 && exec \"$0\" \"$@\"")
            .arg(crate::support::bin_path())
            .arg("export")
            .arg(mini())
            .args(["--to", to, "-q", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {stderr}");
        assert!(stderr.contains("File too large"), "{to}: {stderr}");
        // One error, ours: no stray message from the zip writer's drop before it.
        assert!(!stderr.contains("ZipWriter::drop"), "{to}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{to}: {stderr}");
        assert!(
            stderr.contains(&format!("{}/", out.display())),
            "{to}: names a file under --out: {stderr}"
        );
        assert!(
            !stderr
                .replace(d.path().to_str().unwrap(), "DIR")
                .contains(".tmp"),
            "{to}: {stderr}"
        );
        assert!(!out.exists(), "{to}: no --out after a failed write");
        let left: Vec<_> = std::fs::read_dir(&outs).unwrap().collect();
        assert!(left.is_empty(), "{to}: no staging folder left");
    }
    // synth --zip on the same full disk: one error, no stray message.
    let zip_out = outs.join("synth");
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 40 && exec \"$0\" \"$@\"")
        .arg(crate::support::bin_path())
        .args(["synth", "--scale", "mini", "--zip", "-q", "--out"])
        .arg(&zip_out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "synth --zip: {stderr}");
    assert!(!stderr.contains("ZipWriter::drop"), "synth --zip: {stderr}");
}
