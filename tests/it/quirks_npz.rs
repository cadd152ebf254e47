//! Issue 12, part 3: every array form reads, and the schema is decided from all
//! annotation files. Each test alters a copy of the mini release at run time and
//! asserts the real outcome: the same values as the unaltered release, or an exact
//! message and exit code.

use std::collections::BTreeMap;
use std::path::Path;

use crate::support::{mini, mini_copy, run, s};
use bengal_hp::commands::rederive::{rederive_release, RederiveOptions};
use bengal_hp::pnp::PointSet;
use bengal_hp::release::npz::{read_npz, NpyArray};
use bengal_hp::release::schema::Coverage;
use bengal_hp::release::Release;
use bengal_hp::{Annotation, Split};

/// Every annotation of a release, by (split, npz name), under its detected schema.
fn annotations(root: &Path) -> BTreeMap<(Split, String), Annotation> {
    let r = Release::open(root).unwrap();
    let schema = r.detect_schema().unwrap();
    let mut out = BTreeMap::new();
    for split in Split::ALL {
        for npz in &r.files(split).npz {
            out.insert(
                (split, npz.clone()),
                r.annotation(split, npz, &schema).unwrap(),
            );
        }
    }
    out
}

/// Every npz file of a release copy, in split and name order.
fn npz_files(root: &Path) -> Vec<std::path::PathBuf> {
    let mut v = Vec::new();
    for dir in ["train/npz_train", "test/npz_test"] {
        for name in crate::support::names(&root.join(dir)) {
            v.push(root.join(dir).join(name));
        }
    }
    v
}

fn dims(shape: &[usize]) -> String {
    match shape {
        [] => "()".into(),
        [d] => format!("({d},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// An `.npy` payload of `descr` (`<f8` or `<f2`) holding `values` under `shape`.
fn npy_of(descr: &str, shape: &[usize], values: &[f64]) -> Vec<u8> {
    let data: Vec<u8> = match descr {
        "<f8" => values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        "<f2" => values
            .iter()
            .flat_map(|&v| half::f16::from_f64(v).to_bits().to_le_bytes())
            .collect(),
        _ => unreachable!(),
    };
    let header = format!(
        "{{'descr': '{descr}', 'fortran_order': False, 'shape': {}, }}",
        dims(shape)
    );
    // Version 1.0: magic, 2-byte length, the dict padded to 64 bytes, the data.
    let mut h = header.into_bytes();
    h.extend(std::iter::repeat_n(
        b' ',
        (64 - (10 + h.len() + 1) % 64) % 64,
    ));
    h.push(b'\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h);
    out.extend(data);
    out
}

/// A stored `.npz` of `entries` (`name` → `name.npy`).
fn npz_of(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    use std::io::Write;
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, bytes) in entries {
        z.start_file(format!("{name}.npy"), opts).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap().into_inner()
}

/// Rewrites one npz file: `edit` gets its index among all files and the arrays, and
/// returns the new entries (name, `.npy` payload).
fn rewrite_all(root: &Path, edit: impl Fn(usize, Vec<NpyArray>) -> Vec<(String, Vec<u8>)>) {
    for (i, path) in npz_files(root).iter().enumerate() {
        let arrays = read_npz("t", &std::fs::read(path).unwrap(), u64::MAX).unwrap();
        std::fs::write(path, npz_of(&edit(i, arrays))).unwrap();
    }
}

/// The same array as an `<f8` payload.
fn same(a: &NpyArray) -> (String, Vec<u8>) {
    (
        a.name.clone(),
        npy_of("<f8", &a.shape, a.values.as_ref().unwrap()),
    )
}

/// `values` (68 × 2 or n × 3 in C order) transposed to (cols, n), C order.
fn transposed(values: &[f64], cols: usize) -> Vec<f64> {
    let n = values.len() / cols;
    (0..cols)
        .flat_map(|j| (0..n).map(move |i| values[i * cols + j]))
        .collect()
}

fn f16(v: f64) -> f64 {
    half::f16::from_f64(v).to_f64()
}

#[test]
fn float16_landmarks_and_angles_read_widened_to_f64() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    rewrite_all(&root, |_, arrays| {
        arrays
            .iter()
            .map(|a| match a.name.as_str() {
                "landmarks_68" | "pitch" | "yaw" | "roll" => (
                    a.name.clone(),
                    npy_of("<f2", &a.shape, a.values.as_ref().unwrap()),
                ),
                _ => same(a),
            })
            .collect()
    });
    let before = annotations(&mini());
    let after = annotations(&root);
    assert_eq!(after.len(), 72);
    for (k, a) in &after {
        let b = &before[k];
        let want: Vec<[f64; 3]> = b
            .landmarks
            .iter()
            .map(|p| [f16(p[0]), f16(p[1]), 0.0])
            .collect();
        assert_eq!(a.landmarks, want, "{k:?}");
        let (pa, pb) = (a.pose.unwrap(), b.pose.unwrap());
        assert_eq!(
            [pa.pitch, pa.yaw, pa.roll],
            [f16(pb.pitch), f16(pb.yaw), f16(pb.roll)]
        );
        assert_eq!(a.bbox, b.bbox);
        assert_eq!(a.mesh, b.mesh);
    }
    // inspect: no key is unreadable any more, the schema is the usual one, exit 0.
    let (code, out, err) = run(&["inspect", s(&root), "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["schema"]["landmarks"], "landmarks_68");
    assert_eq!(v["key_sets"][0]["files"], 72);
}

#[test]
fn flat_and_transposed_points_are_reshaped_and_said_so() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // Even files: landmarks (136,) and mesh (1434,); odd files: (2, 68) and (3, 478).
    rewrite_all(&root, |i, arrays| {
        arrays
            .iter()
            .map(|a| {
                let v = a.values.as_ref().unwrap();
                match (a.name.as_str(), i % 2) {
                    ("landmarks_68", 0) => (a.name.clone(), npy_of("<f8", &[136], v)),
                    ("landmarks_68", _) => {
                        (a.name.clone(), npy_of("<f8", &[2, 68], &transposed(v, 2)))
                    }
                    ("mesh_478", 0) => (a.name.clone(), npy_of("<f8", &[1434], v)),
                    ("mesh_478", _) => {
                        (a.name.clone(), npy_of("<f8", &[3, 478], &transposed(v, 3)))
                    }
                    _ => same(a),
                }
            })
            .collect()
    });
    assert_eq!(annotations(&root), annotations(&mini()));
    // The Stage 1 pipeline gives the same angles, from the landmarks and from the mesh.
    for points in [PointSet::Landmarks, PointSet::Mesh] {
        let opts = RederiveOptions {
            points,
            ..Default::default()
        };
        let angles = |root: &Path| -> Vec<_> {
            rederive_release(
                &Release::open(root).unwrap(),
                &opts,
                &bengal_hp::vocab::progress::NoProgress,
            )
            .unwrap()
            .into_iter()
            .map(|r| r.result.map(|d| d.angles))
            .collect()
        };
        let got = angles(&root);
        assert_eq!(got.len(), 72);
        assert!(got.iter().all(Result::is_ok), "{points:?}: {got:?}");
        assert_eq!(got, angles(&mini()), "{points:?}");
    }
    let (code, out, err) = run(&["inspect", s(&root)]);
    assert_eq!(code, 0, "{err}");
    for line in [
        "landmarks: `landmarks_68` (136,) read as numpy's reshape(68, 2): x0, y0, x1, … (in 36 files)",
        "landmarks: `landmarks_68` (2, 68) read transposed as (68, 2) (in 36 files)",
        "mesh: `mesh_478` (1434,) read as numpy's reshape(478, 3): x0, y0, z0, x1, … (in 36 files)",
        "mesh: `mesh_478` (3, 478) read transposed as (478, 3) (in 36 files)",
    ] {
        assert!(out.lines().any(|l| l == line), "{line}\n{out}");
    }
    // One file on its own says the same, without counts.
    let one = root
        .join("train/npz_train")
        .join(&crate::support::names(&root.join("train/npz_train"))[1]);
    let (code, out, _) = run(&["inspect", s(&one)]);
    assert_eq!(code, 0);
    assert!(
        out.lines()
            .any(|l| l == "landmarks: `landmarks_68` (2, 68) read transposed as (68, 2)"),
        "{out}"
    );
}

#[test]
fn a_mesh_in_some_files_is_optional_and_rederive_uses_it_where_present() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // The mesh stays in 28 of the 72 files (every third file, a few more).
    let keeps = |i: usize| i.is_multiple_of(3) || i >= 67;
    assert_eq!((0..72).filter(|&i| keeps(i)).count(), 28);
    rewrite_all(&root, |i, arrays| {
        arrays
            .iter()
            .filter(|a| a.name != "mesh_478" || keeps(i))
            .map(same)
            .collect()
    });
    let r = Release::open(&root).unwrap();
    let schema = r.detect_schema().unwrap();
    assert_eq!(schema.mesh.as_deref(), Some("mesh_478"));
    assert_eq!(schema.mesh_files, Some(Coverage { files: 28, of: 72 }));
    // verify reads every file: the ones without a mesh are not schema failures.
    let (code, out, err) = run(&[
        "verify",
        s(&root),
        "--expect",
        s(&crate::support::mini_profile()),
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let check = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "annotations.schema")
        .unwrap();
    assert_eq!(check["status"], "pass");
    // rederive --points mesh: derived where the mesh is, "no mesh in this file" elsewhere;
    // where derived, the same angles as from the unaltered release.
    let opts = RederiveOptions {
        points: PointSet::Mesh,
        ..Default::default()
    };
    let rows = rederive_release(&r, &opts, &bengal_hp::vocab::progress::NoProgress).unwrap();
    let full = rederive_release(
        &Release::open(mini()).unwrap(),
        &opts,
        &bengal_hp::vocab::progress::NoProgress,
    )
    .unwrap();
    assert_eq!(rows.len(), 72);
    let mut ok = 0;
    for (i, (row, full)) in rows.iter().zip(&full).enumerate() {
        if keeps(i) {
            ok += 1;
            assert_eq!(
                row.result.as_ref().map(|d| d.angles),
                full.result.as_ref().map(|d| d.angles)
            );
        } else {
            assert_eq!(
                row.result
                    .as_ref()
                    .err()
                    .map(ToString::to_string)
                    .as_deref(),
                Some("no mesh in this file")
            );
        }
    }
    assert_eq!(ok, 28);
    // The CLI, with the key named: 28 solved, 44 failed with the reason in the rows file.
    let rows_csv = tmp.path().join("rows.csv");
    let (code, out, err) = run(&[
        "rederive",
        s(&root),
        "--points",
        "mesh",
        "--mesh-key",
        "mesh_478",
        "--format",
        "json",
        "--out",
        s(&rows_csv),
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["solved"].as_u64(), v["failed"].as_u64()),
        (Some(28), Some(44))
    );
    let rows_text = std::fs::read_to_string(&rows_csv).unwrap();
    assert_eq!(
        rows_text.matches("no mesh in this file").count(),
        44,
        "{rows_text}"
    );
    let (code, out, _) = run(&["inspect", s(&root)]);
    assert_eq!(code, 0);
    assert!(out.contains(
        "mesh: `mesh_478` is in 28 of 72 files (optional: the others are read without a mesh)"
    ));
    assert!(out.contains("mesh_478 (in 28 of 72 files)"), "{out}");
}

#[test]
fn landmarks_missing_in_some_files_are_picked_and_those_files_fail() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // The very first train file lacks the landmarks: detection still finds them.
    rewrite_all(&root, |i, arrays| {
        arrays
            .iter()
            .filter(|a| a.name != "landmarks_68" || !matches!(i, 0 | 40 | 70))
            .map(same)
            .collect()
    });
    let schema = Release::open(&root).unwrap().detect_schema().unwrap();
    assert_eq!(schema.landmarks, "landmarks_68");
    assert_eq!(schema.mesh_files, None);
    let (code, out, _) = run(&[
        "verify",
        s(&root),
        "--expect",
        s(&crate::support::mini_profile()),
        "--format",
        "json",
    ]);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let check = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "annotations.schema")
        .unwrap();
    assert_eq!(check["status"], "fail", "{check}");
    let text = check.to_string();
    assert!(
        text.contains("key \\\"landmarks_68\\\" is missing"),
        "{text}"
    );
}

fn bbox_widths(root: &Path) -> serde_json::Value {
    let (code, out, err) = run(&["stats", s(root), "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mut w = serde_json::Map::new();
    for (split, stats) in v["splits"].as_object().unwrap() {
        w.insert(split.clone(), stats["bbox_rel_width"].clone());
    }
    serde_json::Value::Object(w)
}

#[test]
fn compact_boxes_are_read_as_xywh_from_all_boxes() {
    let tmp = tempfile::tempdir().unwrap();
    let (def, compact) = (tmp.path().join("d"), tmp.path().join("c"));
    for (out, variant) in [(&def, "default"), (&compact, "compact")] {
        let (code, _, err) = run(&[
            "synth",
            "--out",
            s(out),
            "--scale",
            "mini",
            "--npz-variant",
            variant,
            "--quiet",
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let c = compact.join("Bengal-HP_RU");
    let schema = Release::open(&c).unwrap().detect_schema().unwrap();
    assert_eq!(schema.bbox.as_deref(), Some("face_box"));
    assert_eq!(
        schema.bbox_format,
        bengal_hp::release::schema::BBoxFormat::Xywh
    );
    let (wd, wc) = (bbox_widths(&def.join("Bengal-HP_RU")), bbox_widths(&c));
    assert_eq!(wc, wd);
    for split in wc.as_object().unwrap().values() {
        assert!(split["min"].as_f64().unwrap() > 0.0, "{split}");
    }
    // In the mini release only file 27 has a box whose width is below its x. Move that
    // evidence to the very last test file: it still decides, as all boxes are read.
    let tmp2 = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp2.path());
    let last = npz_files(&root).len() - 1;
    let to_xywh = |decisive_last: bool| {
        move |i: usize, arrays: Vec<NpyArray>| -> Vec<(String, Vec<u8>)> {
            arrays
                .iter()
                .map(|a| match a.name.as_str() {
                    "bbox" => {
                        let b = a.values.as_ref().unwrap();
                        let mut v = [b[0], b[1], b[2] - b[0], b[3] - b[1]];
                        if i == 27 {
                            assert_eq!(v, [40.0, 21.0, 39.0, 51.0]);
                            v[0] = 38.0;
                        }
                        if i == last && decisive_last {
                            assert!(v[0] > 0.0 && v[2] > v[0], "{v:?}");
                            v[2] = v[0];
                        }
                        (a.name.clone(), npy_of("<f8", &[4], &v))
                    }
                    _ => same(a),
                })
                .collect()
        }
    };
    rewrite_all(&root, to_xywh(false));
    let schema = Release::open(&root).unwrap().detect_schema().unwrap();
    // Nothing decides: the default stays (a documented limit).
    assert_eq!(
        schema.bbox_format,
        bengal_hp::release::schema::BBoxFormat::Xyxy
    );
    let tmp3 = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp3.path());
    rewrite_all(&root, to_xywh(true));
    let schema = Release::open(&root).unwrap().detect_schema().unwrap();
    assert_eq!(
        schema.bbox_format,
        bengal_hp::release::schema::BBoxFormat::Xywh
    );
}

#[test]
fn demo_py_settles_two_landmark_arrays() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // Two (68, 2) arrays, neither name an alias: `pts_a` (the real one) and `pts_b`
    // (shifted by 7 px).
    rewrite_all(&root, |_, arrays| {
        let mut out: Vec<(String, Vec<u8>)> = Vec::new();
        for a in &arrays {
            if a.name == "landmarks_68" {
                let v = a.values.as_ref().unwrap();
                let shifted: Vec<f64> = v.iter().map(|x| x + 7.0).collect();
                out.push(("face_a".into(), npy_of("<f8", &a.shape, v)));
                out.push(("face_b".into(), npy_of("<f8", &a.shape, &shifted)));
            } else {
                out.push(same(a));
            }
        }
        out
    });
    let demo = root.join("demo.py");
    let text = std::fs::read_to_string(&demo).unwrap();
    std::fs::write(&demo, text.replace("landmarks_68", "face_a")).unwrap();
    let schema = Release::open(&root).unwrap().detect_schema().unwrap();
    assert_eq!(schema.landmarks, "face_a");
    let want: Vec<_> = annotations(&mini())
        .into_values()
        .map(|a| a.landmarks)
        .collect();
    let got: Vec<_> = annotations(&root)
        .into_values()
        .map(|a| a.landmarks)
        .collect();
    assert_eq!(got, want);
    let (code, out, err) = run(&["inspect", s(&root)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.lines()
            .any(|l| l == "demo.py reads: face_a, bbox, pitch, yaw, roll"),
        "{out}"
    );
    // `inspect FILE` of one annotation file follows the same rules: the demo.py of
    // the release it lies in settles the choice.
    let one = root
        .join("train/npz_train")
        .join(annotations(&root).keys().next().unwrap().1.clone());
    let (code, json, err) = run(&["inspect", s(&one), "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["schema"]["landmarks"], "face_a", "{v}");
    assert_eq!(v["demo_reads"][0], "face_a", "{v}");
    // Without demo.py nothing tells them apart: exit 2, both named, the fix given.
    std::fs::remove_file(&demo).unwrap();
    let (_, json, _) = run(&["inspect", s(&one), "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["schema"].is_null(), "{v}");
    assert!(
        v["schema_error"]
            .as_str()
            .unwrap()
            .contains("several keys could be the landmarks (face_a, face_b)"),
        "{v}"
    );
    let (code, _, err) = run(&["stats", s(&root)]);
    assert_eq!(code, 2);
    assert!(
        err.contains(
            "several keys could be the landmarks (face_a, face_b); name one with an override"
        ),
        "{err}"
    );
}

#[test]
fn inspect_of_one_file_infers_its_box_layout() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // Boxes stored as x, y, w, h where w < x: impossible as corners.
    rewrite_all(&root, |_, arrays| {
        arrays
            .iter()
            .map(|a| {
                if a.name != "bbox" {
                    return same(a);
                }
                let v = a.values.as_ref().unwrap();
                let xywh = [v[0] + 40.0, v[1] + 40.0, 10.0, 10.0];
                ("bbox".to_string(), npy_of("<f8", &[4], &xywh))
            })
            .collect()
    });
    let one = root
        .join("train/npz_train")
        .join(annotations(&mini()).keys().next().unwrap().1.clone());
    let (code, json, err) = run(&["inspect", s(&one), "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["schema"]["bbox_format"], "xywh", "{v}");
    // Named, the layout is the one given.
    let (_, json, _) = run(&[
        "inspect",
        s(&one),
        "--format",
        "json",
        "--bbox-format",
        "xyxy",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["schema"]["bbox_format"], "xyxy", "{v}");
}

#[test]
fn the_mini_demo_py_is_read() {
    let (code, out, _) = run(&["inspect", s(&mini())]);
    assert_eq!(code, 0);
    assert!(out
        .lines()
        .any(|l| l == "demo.py reads: landmarks_68, bbox, pitch, yaw, roll"));
    let (_, json, _) = run(&["inspect", s(&mini()), "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        v["demo_reads"],
        serde_json::json!(["landmarks_68", "bbox", "pitch", "yaw", "roll"])
    );
}

#[test]
fn a_damaged_npz_entry_is_still_unreadable_for_inspect() {
    // The survey reads headers only, but every entry's CRC is still checked: one
    // flipped data byte makes the file unreadable, named, exit 1 (as a full read did).
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let path = &npz_files(&root)[5];
    let mut b = std::fs::read(path).unwrap();
    let arrays = read_npz("t", &b, u64::MAX).unwrap();
    let yaw = arrays
        .iter()
        .find(|a| a.name == "yaw")
        .unwrap()
        .values
        .clone()
        .unwrap()[0];
    let at = b.windows(8).position(|w| w == yaw.to_le_bytes()).unwrap();
    b[at] ^= 1;
    std::fs::write(path, &b).unwrap();
    let (code, out, err) = run(&["inspect", s(&root)]);
    assert_eq!(code, 1, "{out}{err}");
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(out.contains("1 file(s) could not be read:"), "{out}");
    assert!(
        out.lines()
            .any(|l| l.contains(name) && l.contains("\"yaw\"")),
        "{out}"
    );
}

/// The `annotations.schema` check of `verify --format json` on `root`.
fn schema_check(root: &Path) -> (i32, serde_json::Value) {
    let profile = crate::support::mini_profile();
    let (code, out, err) = run(&[
        "verify",
        s(root),
        "--expect",
        s(&profile),
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {err}"));
    let check = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "annotations.schema")
        .unwrap()
        .clone();
    (code, check)
}

#[test]
fn a_role_under_another_alias_in_some_files_is_read_and_warned() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // Three files say `points` (68, 2) and `box` (4,) where the rest say
    // `landmarks_68` and `bbox`: each unambiguous by alias and shape.
    rewrite_all(&root, |i, arrays| {
        arrays
            .iter()
            .map(|a| {
                let (name, bytes) = same(a);
                let renamed = match (name.as_str(), i) {
                    ("landmarks_68", 0 | 40 | 70) => "points".to_string(),
                    ("bbox", 3) => "box".to_string(),
                    _ => name,
                };
                (renamed, bytes)
            })
            .collect()
    });
    let schema = Release::open(&root).unwrap().detect_schema().unwrap();
    assert_eq!(schema.landmarks, "landmarks_68");
    assert_eq!(schema.bbox.as_deref(), Some("bbox"));
    let alts: Vec<(String, String, usize)> = schema
        .alternates
        .iter()
        .map(|a| (a.key.clone(), a.instead_of.clone(), a.files))
        .collect();
    assert_eq!(
        alts,
        [
            ("points".to_string(), "landmarks_68".to_string(), 3),
            ("box".to_string(), "bbox".to_string(), 1)
        ]
    );
    // Every annotation reads as the unaltered release's.
    assert_eq!(annotations(&root), annotations(&mini()));
    let (code, check) = schema_check(&root);
    assert_eq!(code, 0, "{check}");
    assert_eq!(check["status"], "warn", "{check}");
    let text = check.to_string();
    assert!(
        text.contains(
            "3 file(s) name the landmarks \\\"points\\\" where the rest say \\\"landmarks_68\\\""
        ),
        "{text}"
    );
    assert!(
        text.contains("1 file(s) name the bbox \\\"box\\\""),
        "{text}"
    );
    let (code, out, _) = run(&["inspect", s(&root)]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("landmarks: `points` in 3 file(s) where the rest say `landmarks_68`"),
        "{out}"
    );
    // The rederived poses are the unaltered release's.
    let solved = |r: &Path| {
        let rel = Release::open(r).unwrap();
        let rows = rederive_release(
            &rel,
            &RederiveOptions::default(),
            &bengal_hp::vocab::progress::NoProgress,
        )
        .unwrap();
        rows.iter()
            .map(|r| format!("{:?}", r.result.as_ref().map(|d| d.angles).ok()))
            .collect::<Vec<_>>()
    };
    assert_eq!(solved(&root), solved(&mini()));
}

#[test]
fn two_landmark_aliases_in_one_file_still_fail() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    // One file holds both `points` and `landmarks_68`: no longer one per file (and
    // no demo.py to say which it reads).
    std::fs::remove_file(root.join("demo.py")).unwrap();
    rewrite_all(&root, |i, arrays| {
        let mut out: Vec<(String, Vec<u8>)> = arrays.iter().map(same).collect();
        if i == 5 {
            let lm = out
                .iter()
                .find(|(n, _)| n == "landmarks_68")
                .unwrap()
                .1
                .clone();
            out.push(("points".to_string(), lm));
        }
        out
    });
    let e = Release::open(&root).unwrap().detect_schema().unwrap_err();
    assert!(
        e.to_string()
            .contains("several keys could be the landmarks"),
        "{e}"
    );
}

#[test]
fn review_apply_rewrites_an_angle_vector_under_the_alias_its_file_holds() {
    use bengal_hp::commands::verify::Profile;
    use bengal_hp::output::Cancel;
    use bengal_hp::release::schema::{AngleSource, KeyRole};
    use bengal_hp::review::{apply::apply, Corrections};
    use bengal_hp::synth::{self, NpzVariant, Scale, SynthOptions};
    use bengal_hp::vocab::progress::NoProgress;

    // A synthetic release whose files hold the angles as `pose` (3,) [pitch, yaw,
    // roll]; one of them names it `euler`, another alias of the angle vector.
    let tmp = tempfile::tempdir().unwrap();
    let mut o = SynthOptions::new(tmp.path().join("s"), Scale::Heads(12), 5);
    o.npz_variant = NpzVariant::Plain;
    synth::generate(&o).unwrap();
    let root = tmp.path().join("s/Bengal-HP_RU");
    let release = Release::open(&root).unwrap();
    let (split, image) = release
        .images()
        .find(|(s, _)| *s == Split::Train)
        .map(|(s, i)| (s, i.to_string()))
        .unwrap();
    let npz = root.join(format!(
        "train/npz_train/{}.npz",
        image.rsplit_once('.').unwrap().0
    ));
    let arrays = read_npz("t", &std::fs::read(&npz).unwrap(), u64::MAX).unwrap();
    let renamed: Vec<(String, Vec<u8>)> = arrays
        .iter()
        .map(|a| {
            let (name, bytes) = same(a);
            (if name == "pose" { "euler".into() } else { name }, bytes)
        })
        .collect();
    std::fs::write(&npz, npz_of(&renamed)).unwrap();
    let release = Release::open(&root).unwrap();
    let schema = release.detect_schema().unwrap();
    assert!(
        matches!(&schema.angles, Some(AngleSource::Vector { key, .. }) if key == "pose"),
        "{schema:?}"
    );
    let alts: Vec<(KeyRole, &str, &str, usize)> = schema
        .alternates
        .iter()
        .map(|a| (a.role, a.key.as_str(), a.instead_of.as_str(), a.files))
        .collect();
    assert_eq!(alts, [(KeyRole::AngleVector, "euler", "pose", 1)]);

    // Correct that head: its `euler` member is rewritten, no `pose` member added.
    let csv = tmp.path().join("fix.csv");
    std::fs::write(
        &csv,
        format!(
            "image,split,yaw,pitch,roll,status,annotator,utc,note\n\
             {image},train,40.5,-3.25,2,corrected,A,2026-12-22T00:00:00Z,\n"
        ),
    )
    .unwrap();
    let out = tmp.path().join("fixed");
    let summary = apply(
        &release,
        &schema,
        &Corrections::read(&csv).unwrap(),
        &out,
        &Profile::paper(),
        false,
        &NoProgress,
        &Cancel::default(),
    )
    .unwrap();
    assert_eq!(summary.corrected.len(), 1);
    let fixed_npz = out.join(npz.strip_prefix(&root).unwrap());
    let names = |p: &Path| -> Vec<String> {
        read_npz("t", &std::fs::read(p).unwrap(), u64::MAX)
            .unwrap()
            .into_iter()
            .map(|a| a.name)
            .collect()
    };
    assert_eq!(names(&fixed_npz), names(&npz));
    assert!(names(&fixed_npz).contains(&"euler".to_string()));
    // Read back through the library: the corrected pose, and the others as stored.
    let fixed = Release::open(&out).unwrap();
    let fixed_schema = fixed.detect_schema().unwrap();
    let pose = fixed
        .sample(split, &image, &fixed_schema)
        .unwrap()
        .annotation
        .pose
        .unwrap();
    assert_eq!((pose.pitch, pose.yaw, pose.roll), (-3.25, 40.5, 2.0));
    for (s, other) in release.images().filter(|(_, i)| *i != image) {
        assert_eq!(
            fixed
                .sample(s, other, &fixed_schema)
                .unwrap()
                .annotation
                .pose,
            release.sample(s, other, &schema).unwrap().annotation.pose,
            "{other}"
        );
    }
}
