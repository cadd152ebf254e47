//! Synthetic releases: determinism, the paper's counts, the committed mini
//! fixture, and what the files contain.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::path::{Path, PathBuf};

use bengal_hp::synth::{self, CsvVariant, NpzVariant, Scale, SynthOptions};
use bengal_hp::vocab::greedy::greedy_split;
use bengal_hp::Error;
use ndarray::{Array0, Array1, Array2};
use ndarray_npy::NpzReader;

fn files_under(root: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p
                    .strip_prefix(base)
                    .expect("prefix")
                    .to_string_lossy()
                    .replace('\\', "/");
                out.insert(rel, std::fs::read(&p).expect("read"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mini")
}

#[test]
fn same_seed_gives_the_same_bytes() {
    let a = tempfile::tempdir().expect("tmp");
    let b = tempfile::tempdir().expect("tmp");
    let c = tempfile::tempdir().expect("tmp");
    let sa = synth::generate(&SynthOptions::new(a.path(), Scale::Mini, 7)).expect("gen a");
    synth::generate(&SynthOptions::new(b.path(), Scale::Mini, 7)).expect("gen b");
    synth::generate(&SynthOptions::new(c.path(), Scale::Mini, 8)).expect("gen c");
    let (fa, fb, fc) = (
        files_under(a.path()),
        files_under(b.path()),
        files_under(c.path()),
    );
    // csvs, demo.py, manifest, 72 images and 72 npz files.
    assert_eq!(fa.len(), 3 + 1 + 2 * 72);
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (k, v) in &fa {
        assert!(
            fb[k] == *v,
            "{k} differs between two runs with the same seed"
        );
    }
    assert_eq!(
        sa.bytes,
        fa.iter()
            .filter(|(k, _)| k.starts_with("Bengal-HP_RU/"))
            .map(|(_, v)| v.len() as u64)
            .sum::<u64>()
    );
    // Another seed changes the content.
    assert_ne!(
        fa.get("Bengal-HP_RU/train.csv"),
        fc.get("Bengal-HP_RU/train.csv")
    );

    // The zip form is deterministic too.
    let z1 = tempfile::tempdir().expect("tmp");
    let z2 = tempfile::tempdir().expect("tmp");
    for z in [&z1, &z2] {
        let mut o = SynthOptions::new(z.path(), Scale::Heads(30), 3);
        o.zip = true;
        synth::generate(&o).expect("zip");
    }
    let r1 = std::fs::read(z1.path().join("Bengal-HP_RU.zip")).expect("zip 1");
    let r2 = std::fs::read(z2.path().join("Bengal-HP_RU.zip")).expect("zip 2");
    assert!(r1 == r2, "zip bytes differ between runs");
}

#[test]
fn paper_scale_reproduces_table_1_and_the_greedy_split() {
    for seed in [1u64, 2, 99] {
        let l = synth::plan_layout(Scale::Paper, seed).expect("plan");
        let uploaders = |s: usize| {
            l.sources[s]
                .iter()
                .map(|r| r.1.clone())
                .collect::<BTreeSet<_>>()
        };
        let (tr, te) = (uploaders(0), uploaders(1));
        assert_eq!((tr.len(), te.len(), tr.len() + te.len()), (21, 275, 296));
        assert!(tr.is_disjoint(&te));
        assert_eq!((l.sources[0].len(), l.sources[1].len()), (2876, 715));
        assert_eq!((l.heads[0].len(), l.heads[1].len()), (10494, 2400));
        // Sources and heads unique across the release.
        let files: BTreeSet<_> = l.sources.iter().flatten().map(|r| r.0.clone()).collect();
        assert_eq!(files.len(), 3591);
        let heads: BTreeSet<_> = l.heads.iter().flatten().collect();
        assert_eq!(heads.len(), 12894);
        // Greedy rule on the counts read back from the rows.
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        for r in l.sources.iter().flatten() {
            *counts.entry(r.1.clone()).or_default() += 1;
        }
        let pairs: Vec<(String, usize)> = counts.into_iter().collect();
        let g = greedy_split(&pairs, 0.8);
        assert_eq!(g.train, tr);
        assert_eq!(g.test, te);
        assert_eq!((g.train_sources, g.test_sources), (2876, 715));
    }
    // Heads(N) keeps the proportions.
    let l = synth::plan_layout(Scale::Heads(1289), 4).expect("plan");
    assert_eq!(l.heads[0].len() + l.heads[1].len(), 1289);
    assert_eq!(
        l.counts.train.head_images,
        (1289.0f64 * 10494.0 / 12894.0).round() as usize
    );
}

/// Regenerates the committed fixture (`bengal-hp synth --out fixtures/mini --scale mini --seed 1`)
/// and compares it byte for byte. `BENGAL_HP_BLESS=1 cargo test --test synth` rewrites it.
#[test]
fn mini_fixture_is_reproduced_byte_for_byte() {
    let tmp = tempfile::tempdir().expect("tmp");
    let s = synth::generate(&SynthOptions::new(tmp.path(), Scale::Mini, 1)).expect("gen");
    let profile = s.counts.profile_json("mini");
    let made = files_under(tmp.path());
    if std::env::var_os("BENGAL_HP_BLESS").is_some() {
        let dir = fixture();
        let mut o = SynthOptions::new(&dir, Scale::Mini, 1);
        o.force = true;
        synth::generate(&o).expect("bless");
        std::fs::write(dir.join("expected.json"), &profile).expect("expected.json");
    }
    let mut committed = files_under(&fixture());
    let expected = committed
        .remove("expected.json")
        .expect("fixtures/mini/expected.json");
    assert_eq!(String::from_utf8(expected).expect("utf8"), profile);
    assert_eq!(
        committed.keys().collect::<Vec<_>>(),
        made.keys().collect::<Vec<_>>()
    );
    for (k, v) in &made {
        assert!(
            committed[k] == *v,
            "fixtures/mini/{k} differs from a fresh generation"
        );
    }
    let total: usize = made.values().map(Vec::len).sum();
    assert!(total < 2_000_000, "mini fixture is {total} bytes");
}

#[test]
fn mini_profile_has_the_documented_figures() {
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture().join("expected.json")).expect("read"),
    )
    .expect("json");
    assert_eq!(v["name"], "mini");
    assert_eq!(v["head_images"]["train"], 56);
    assert_eq!(v["head_images"]["test"], 16);
    assert_eq!(v["source_images"]["train"], 28);
    assert_eq!(v["source_images"]["test"], 7);
    assert_eq!(v["uploaders"]["train"], 5);
    assert_eq!(v["uploaders"]["test"], 6);
    assert_eq!(v["train_fraction"], 0.8);
}

fn npz_names(path: &Path) -> Vec<String> {
    let mut r = NpzReader::new(File::open(path).expect("open")).expect("npz");
    let mut n: Vec<String> = r
        .names()
        .expect("names")
        .into_iter()
        .map(|s| s.trim_end_matches(".npy").to_string())
        .collect();
    n.sort();
    n
}

struct Loaded {
    lm: Array2<f32>,
    mesh: Array2<f32>,
    bbox: Array1<i32>,
    angles: [f64; 3],
}

fn load_default(path: &Path) -> Loaded {
    let mut r = NpzReader::new(File::open(path).expect("open")).expect("npz");
    let a = |r: &mut NpzReader<File>, k: &str| -> f64 {
        let v: Array0<f64> = r.by_name(k).expect(k);
        v.into_scalar()
    };
    Loaded {
        lm: r.by_name("landmarks_68").expect("landmarks_68"),
        mesh: r.by_name("mesh_478").expect("mesh_478"),
        bbox: r.by_name("bbox").expect("bbox"),
        angles: [a(&mut r, "pitch"), a(&mut r, "yaw"), a(&mut r, "roll")],
    }
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).expect("csv");
    let header = r
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    let rows = r
        .records()
        .map(|x| x.expect("row").iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

#[test]
fn mini_fixture_content_is_consistent() {
    let root = fixture().join("Bengal-HP_RU");
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture().join("synth_manifest.json")).expect("manifest"),
    )
    .expect("json");
    let perturbed: BTreeMap<String, [f64; 3]> = manifest["perturbed"]
        .as_array()
        .expect("list")
        .iter()
        .map(|p| {
            let d = &p["delta"];
            let f = |k: &str| d[k].as_f64().expect("delta");
            (
                p["image"].as_str().expect("image").to_string(),
                [f("pitch"), f("yaw"), f("roll")],
            )
        })
        .collect();
    // Samples whose Stage 1 solution lies behind the camera carry a label far from the
    // rendered pose (as the paper's would); the geometric checks below skip them.
    let behind: BTreeSet<String> = manifest["behind_camera"]
        .as_array()
        .expect("list")
        .iter()
        .map(|v| {
            v.as_str()
                .expect("name")
                .rsplit('/')
                .next()
                .expect("image")
                .to_string()
        })
        .collect();
    assert!(
        (1..=20).contains(&perturbed.len()),
        "{} perturbed",
        perturbed.len()
    );
    for d in perturbed.values() {
        assert!(d.iter().any(|v| v.abs() >= 3.0));
        assert!(
            d.iter()
                .all(|v| *v == 0.0 || (3.0..=8.0).contains(&v.abs())),
            "{d:?}"
        );
    }

    let mut all_uploaders: Vec<BTreeSet<String>> = Vec::new();
    let (mut ratios_up, mut ratios_down) = (Vec::new(), Vec::new());
    let mut roll_err = Vec::new();
    let mut yaw_checked = 0;
    for (split, csv_name, img_dir, npz_dir) in [
        (
            "train",
            "train.csv",
            "train/images_train",
            "train/npz_train",
        ),
        ("test", "test.csv", "test/images_test", "test/npz_test"),
    ] {
        let (header, rows) = read_csv(&root.join(csv_name));
        assert_eq!(header, CsvVariant::Default.header());
        let stems: BTreeSet<String> = rows
            .iter()
            .map(|r| r[0].rsplit_once('.').expect("ext").0.replace(' ', "_"))
            .collect();
        all_uploaders.push(rows.iter().map(|r| r[4].clone()).collect());
        for r in &rows {
            assert!(
                r[9].starts_with("CC") || r[9] == "Public domain",
                "licence {}",
                r[9]
            );
            assert!(
                r[2].starts_with("https://upload.wikimedia.org/")
                    && r[3].starts_with("https://commons.wikimedia.org/wiki/File:")
            );
        }
        let images: Vec<PathBuf> = std::fs::read_dir(root.join(img_dir))
            .expect("dir")
            .map(|e| e.expect("e").path())
            .collect();
        let n_npz = std::fs::read_dir(root.join(npz_dir)).expect("dir").count();
        assert_eq!(images.len(), n_npz, "{split}");
        for img in images {
            let name = img.file_name().expect("name").to_string_lossy().to_string();
            let stem = name.strip_suffix(".jpg").expect("jpg");
            let source_stem = stem.rsplit_once('_').expect("_k").0;
            assert!(
                stems.contains(source_stem),
                "{name} links to no {split} source"
            );
            let (w, h) = image::image_dimensions(&img).expect("jpeg header");
            assert!((64..=160).contains(&w), "{name} width {w}");
            let npz = root.join(npz_dir).join(format!("{stem}.npz"));
            assert_eq!(
                npz_names(&npz),
                ["bbox", "landmarks_68", "mesh_478", "pitch", "roll", "yaw"]
            );
            let l = load_default(&npz);
            assert_eq!(l.lm.dim(), (68, 2));
            assert_eq!(l.mesh.dim(), (478, 3));
            let b = &l.bbox;
            assert!(
                b[0] >= 0
                    && b[1] >= 0
                    && b[0] < b[2]
                    && b[1] < b[3]
                    && b[2] < w as i32
                    && b[3] < h as i32,
                "{name} bbox {b}"
            );
            for p in l.lm.rows() {
                assert!(
                    p[0] >= 0.0 && p[0] <= (w - 1) as f32 && p[1] >= 0.0 && p[1] <= (h - 1) as f32,
                    "{name}"
                );
            }
            // MediaPipe 1,152,33,263,61,291 are iBUG 30,8,36,45,48,54.
            for (m, i) in [(1, 30), (152, 8), (33, 36), (263, 45), (61, 48), (291, 54)] {
                assert_eq!(
                    (l.mesh[[m, 0]], l.mesh[[m, 1]]),
                    (l.lm[[i, 0]], l.lm[[i, 1]]),
                    "{name} mesh {m}"
                );
            }
            // Geometry against the angles, derived by hand for the camera rotation
            // Rz(roll)·Ry(yaw)·Rx(180° - pitch): the eye midpoint projects to x ∝ +135·sin(yaw),
            // the nose tip stays at the origin; the 36→45 eye line turns by +roll.
            if behind.contains(&name) {
                continue;
            }
            let [pitch, yaw, roll] = l.angles;
            let lm = |i: usize| (f64::from(l.lm[[i, 0]]), f64::from(l.lm[[i, 1]]));
            let (eye_l, eye_r, nose, chin) = (lm(36), lm(45), lm(30), lm(8));
            let eye_mid = ((eye_l.0 + eye_r.0) / 2.0, (eye_l.1 + eye_r.1) / 2.0);
            if yaw.abs() > 20.0 {
                assert_eq!(
                    (nose.0 - eye_mid.0).signum(),
                    -yaw.signum(),
                    "{name} yaw {yaw}"
                );
                yaw_checked += 1;
            }
            let ratio = (nose.1 - eye_mid.1) / (chin.1 - eye_mid.1);
            if yaw.abs() < 40.0 && roll.abs() < 15.0 {
                if pitch > 10.0 {
                    ratios_up.push(ratio);
                } else if pitch < -10.0 {
                    ratios_down.push(ratio);
                }
            }
            if yaw.abs() < 25.0 && pitch.abs() < 25.0 && !perturbed.contains_key(&name) {
                let seen = (eye_r.1 - eye_l.1).atan2(eye_r.0 - eye_l.0).to_degrees();
                roll_err.push((seen - roll).abs());
            }
        }
    }
    assert!(all_uploaders[0].is_disjoint(&all_uploaders[1]));
    assert_eq!((all_uploaders[0].len(), all_uploaders[1].len()), (5, 6));
    assert!(
        yaw_checked >= 10,
        "only {yaw_checked} samples with |yaw| > 20"
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(!ratios_up.is_empty() && !ratios_down.is_empty());
    assert!(
        mean(&ratios_up) < mean(&ratios_down),
        "pitch: {ratios_up:?} vs {ratios_down:?}"
    );
    assert!(
        roll_err.len() >= 5 && mean(&roll_err) < 6.0,
        "roll errors {roll_err:?}"
    );
}

#[test]
fn csv_keeps_the_hard_cases_and_round_trips() {
    let root = fixture().join("Bengal-HP_RU");
    let mut fields = Vec::new();
    for f in ["train.csv", "test.csv"] {
        let (_, rows) = read_csv(&root.join(f));
        for r in rows {
            assert_eq!(r.len(), 11);
            fields.extend(r);
        }
    }
    let bengali = |s: &str| s.chars().any(|c| ('\u{0980}'..='\u{09FF}').contains(&c));
    assert!(
        fields.iter().any(|f| f.contains('\n')),
        "no newline in any field"
    );
    assert!(fields.iter().any(|f| f.contains('"')), "no quote");
    assert!(fields.iter().any(|f| f.contains(',')), "no comma");
    assert!(fields.iter().any(|f| f.contains("<a href=")), "no HTML");
    assert!(fields.iter().any(|f| bengali(f)), "no Bengali script");
}

#[test]
fn refuses_a_non_empty_folder_unless_forced() {
    let tmp = tempfile::tempdir().expect("tmp");
    std::fs::write(tmp.path().join("keep.txt"), b"x").expect("write");
    let mut o = SynthOptions::new(tmp.path(), Scale::Heads(10), 1);
    match synth::generate(&o) {
        Err(e) if matches!(e.unhinted(), Error::Output { .. }) => {
            assert_eq!(e.hint(), Some(&bengal_hp::error::hint::Hint::Force));
        }
        other => panic!("expected an output error, got {other:?}"),
    }
    assert!(!tmp.path().join("Bengal-HP_RU").exists());
    o.force = true;
    let s = synth::generate(&o).expect("forced");
    assert_eq!(s.counts.train.head_images + s.counts.test.head_images, 10);
    assert!(tmp.path().join("keep.txt").exists());
}

#[test]
fn zip_entries_are_stored_deflated_and_dated_as_documented() {
    let tmp = tempfile::tempdir().expect("tmp");
    let mut o = SynthOptions::new(tmp.path(), Scale::Heads(20), 2);
    o.zip = true;
    synth::generate(&o).expect("zip");
    assert!(!tmp.path().join("Bengal-HP_RU").exists());
    let mut z =
        zip::ZipArchive::new(File::open(tmp.path().join("Bengal-HP_RU.zip")).expect("open"))
            .expect("zip");
    let mut seen = BTreeSet::new();
    for i in 0..z.len() {
        let e = z.by_index(i).expect("entry");
        let name = e.name().expect("name").to_string();
        assert!(name.starts_with("Bengal-HP_RU/"), "{name}");
        let t = e.last_modified().expect("time");
        assert_eq!(
            (t.year(), t.month(), t.day(), t.hour(), t.minute()),
            (2025, 1, 1, 0, 0)
        );
        let method = e.compression();
        if name.ends_with(".jpg") || name.ends_with(".npz") {
            assert_eq!(method, zip::CompressionMethod::Stored, "{name}");
        } else if name.ends_with(".csv") {
            assert_eq!(method, zip::CompressionMethod::Deflated, "{name}");
        }
        seen.insert(name);
    }
    for want in [
        "Bengal-HP_RU/",
        "Bengal-HP_RU/train.csv",
        "Bengal-HP_RU/test.csv",
        "Bengal-HP_RU/demo.py",
        "Bengal-HP_RU/train/images_train/",
        "Bengal-HP_RU/test/npz_test/",
    ] {
        assert!(seen.contains(want), "missing {want}");
    }
    assert_eq!(seen.iter().filter(|n| n.ends_with(".jpg")).count(), 20);
    assert_eq!(seen.iter().filter(|n| n.ends_with(".npz")).count(), 20);
}

#[test]
fn other_variants_use_their_own_keys_and_columns() {
    let tmp = tempfile::tempdir().expect("tmp");
    let mut o = SynthOptions::new(tmp.path(), Scale::Heads(12), 5);
    o.npz_variant = NpzVariant::Compact;
    o.csv_variant = CsvVariant::Commons;
    o.npz_compressed = true;
    synth::generate(&o).expect("compact");
    let root = tmp.path().join("Bengal-HP_RU");
    let dir = root.join("train/npz_train");
    let first = std::fs::read_dir(&dir)
        .expect("dir")
        .next()
        .expect("one")
        .expect("e")
        .path();
    assert_eq!(
        npz_names(&first),
        ["euler", "face_box", "face_mesh", "lmk68"]
    );
    let mut r = NpzReader::new(File::open(&first).expect("open")).expect("npz");
    let lmk: Array2<f64> = r.by_name("lmk68").expect("lmk68");
    assert_eq!(lmk.dim(), (68, 3));
    let mesh: Array2<f64> = r.by_name("face_mesh").expect("mesh");
    assert_eq!(mesh.dim(), (468, 3));
    let euler: Array1<f32> = r.by_name("euler").expect("euler");
    assert_eq!(euler.len(), 3);
    let fb: Array1<f64> = r.by_name("face_box").expect("box");
    assert!(fb[2] > 0.0 && fb[3] > 0.0);
    // The nose tip of the 68 and mesh index 1 agree.
    assert_eq!((lmk[[30, 0]], lmk[[30, 1]]), (mesh[[1, 0]], mesh[[1, 1]]));
    let (header, _) = read_csv(&root.join("train.csv"));
    assert_eq!(header[..4], ["title", "url", "descriptionurl", "user"]);

    let tmp2 = tempfile::tempdir().expect("tmp");
    let mut o = SynthOptions::new(tmp2.path(), Scale::Heads(12), 5);
    o.npz_variant = NpzVariant::Plain;
    o.csv_variant = CsvVariant::Spreadsheet;
    o.mesh = false;
    synth::generate(&o).expect("plain");
    let root = tmp2.path().join("Bengal-HP_RU");
    let first = std::fs::read_dir(root.join("test/npz_test"))
        .expect("dir")
        .next()
        .expect("one")
        .expect("e")
        .path();
    assert_eq!(npz_names(&first), ["box", "landmarks", "pose"]);
    let raw = std::fs::read(root.join("test.csv")).expect("csv");
    assert!(raw.starts_with(b"\xEF\xBB\xBFFile Name,Title,"));
    assert!(raw.windows(2).any(|w| w == b"\r\n"));
}

#[test]
fn progress_reaches_the_total_and_tiny_scales_are_refused() {
    let tmp = tempfile::tempdir().expect("tmp");
    // Records (done, total) after each step, as the callback of old did.
    /// Units done, the total, and each step's (done, total).
    type Steps = (usize, usize, Vec<(usize, usize)>);
    struct Seen(std::sync::Mutex<Steps>);
    impl bengal_hp::vocab::progress::Progress for Seen {
        fn total(&self, n: u64) {
            self.0.lock().expect("lock").1 = n as usize;
        }
        fn inc(&self, n: u64) {
            let mut g = self.0.lock().expect("lock");
            g.0 += n as usize;
            let step = (g.0, g.1);
            g.2.push(step);
        }
    }
    let seen = Seen(std::sync::Mutex::new((0, 0, Vec::new())));
    let o = SynthOptions::new(tmp.path(), Scale::Heads(260), 1);
    synth::generate_with_progress(&o, &seen).expect("gen");
    let seen = seen.0.into_inner().expect("lock").2;
    // 260 heads in chunks of 256: two calls.
    assert_eq!(seen, vec![(256, 260), (260, 260)]);
    let t2 = tempfile::tempdir().expect("tmp");
    match synth::generate(&SynthOptions::new(t2.path(), Scale::Heads(5), 1)) {
        Err(Error::Options(bengal_hp::error::OptionError::SynthScale { heads: 5 })) => {}
        other => panic!("expected OptionError::SynthScale, got {other:?}"),
    }
    assert_eq!("12,894".parse::<Scale>(), Ok(Scale::Heads(12894)));
    assert_eq!("Paper".parse::<Scale>(), Ok(Scale::Paper));
    assert!("huge".parse::<Scale>().is_err());
}

/// OpenCV's Stage 1 on the fixture's landmarks (fixtures/synth/opencv_mini.py) against the
/// stored labels. While `face::pipeline_angles` returns the rendered pose the agreement is
/// within landmark noise; once it runs the PnP port, unperturbed labels equal OpenCV's.
#[test]
fn stored_labels_agree_with_opencv_stage_1() {
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture().join("synth_manifest.json")).expect("manifest"),
    )
    .expect("json");
    let perturbed: BTreeSet<String> = manifest["perturbed"]
        .as_array()
        .expect("list")
        .iter()
        .map(|p| p["image"].as_str().expect("s").to_string())
        .collect();
    let behind: BTreeSet<String> = manifest["behind_camera"]
        .as_array()
        .expect("list")
        .iter()
        .map(|v| v.as_str().expect("s").to_string())
        .collect();
    let wired = manifest["angles_source"]
        .as_str()
        .expect("source")
        .contains("pnp");
    let (_, rows) =
        read_csv(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/synth/opencv_mini.csv"));
    assert_eq!(rows.len(), 72);
    let root = fixture().join("Bengal-HP_RU");
    let mut errs: Vec<[f64; 3]> = Vec::new();
    let mut cv_behind = BTreeSet::new();
    for r in &rows {
        let (split, image) = (&r[0], &r[1]);
        let cv: Vec<f64> = r[2..6].iter().map(|v| v.parse().expect("number")).collect();
        if cv[3] < 0.0 {
            cv_behind.insert(format!("{split}/{image}"));
        }
        if perturbed.contains(image) || (cv[3] < 0.0 && !wired) {
            continue;
        }
        let stem = image.strip_suffix(".jpg").expect("jpg");
        let l = load_default(&root.join(format!("{split}/npz_{split}/{stem}.npz")));
        errs.push([0, 1, 2].map(|k| (l.angles[k] - cv[k]).abs()));
    }
    assert!(errs.len() >= 50, "{}", errs.len());
    if wired {
        assert_eq!(behind, cv_behind);
        for e in &errs {
            assert!(e.iter().all(|v| *v < 0.01), "{e:?}");
        }
    } else {
        assert!(behind.is_empty());
        for k in 0..3 {
            let mut v: Vec<f64> = errs.iter().map(|e| e[k]).collect();
            v.sort_by(f64::total_cmp);
            let median = v[v.len() / 2];
            let within5 = v.iter().filter(|x| **x < 5.0).count() as f64 / v.len() as f64;
            assert!(
                median < 1.5 && within5 >= 0.85,
                "axis {k}: median {median}, within 5° {within5}"
            );
        }
    }
}
