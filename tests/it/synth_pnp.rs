//! Synth stores Stage 1's own output: unperturbed samples re-derive to their stored
//! angles exactly, perturbed ones fall outside a 1° tolerance.

use std::fs::File;

use bengal_hp::pnp::{derive_pose, DeriveOptions};
use bengal_hp::synth::{self, Scale, SynthOptions};
use ndarray::{Array0, Array2};
use ndarray_npy::NpzReader;

#[test]
fn stored_angles_are_the_pipeline_output_except_perturbed() {
    let tmp = tempfile::tempdir().expect("tmp");
    synth::generate(&SynthOptions::new(tmp.path(), Scale::Heads(400), 11)).expect("gen");
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("synth_manifest.json")).expect("m"),
    )
    .expect("json");
    let perturbed: std::collections::BTreeSet<String> = manifest["perturbed"]
        .as_array()
        .expect("list")
        .iter()
        .map(|p| p["image"].as_str().expect("s").to_string())
        .collect();
    let root = tmp.path().join("Bengal-HP_RU");
    let (mut same, mut off, mut behind) = (0, 0, 0);
    for (img_dir, npz_dir) in [
        ("train/images_train", "train/npz_train"),
        ("test/images_test", "test/npz_test"),
    ] {
        for e in std::fs::read_dir(root.join(npz_dir)).expect("dir") {
            let p = e.expect("e").path();
            let stem = p.file_stem().expect("stem").to_string_lossy().to_string();
            let (w, h) = image::image_dimensions(root.join(img_dir).join(format!("{stem}.jpg")))
                .expect("img");
            let mut r = NpzReader::new(File::open(&p).expect("open")).expect("npz");
            let lm: Array2<f32> = r.by_name("landmarks_68").expect("lm");
            let mut get = |k: &str| -> f64 {
                let a: Array0<f64> = r.by_name(k).expect(k);
                a.into_scalar()
            };
            let stored = [get("pitch"), get("yaw"), get("roll")];
            let pts: [[f64; 2]; 6] =
                [30, 8, 36, 45, 48, 54].map(|i| [f64::from(lm[[i, 0]]), f64::from(lm[[i, 1]])]);
            let d = derive_pose(&pts, w, h, &DeriveOptions::default()).expect("derive");
            if d.status != bengal_hp::pnp::DeriveStatus::Ok {
                behind += 1;
            }
            let a = d.angles.to_array();
            let err = (0..3).map(|k| (a[k] - stored[k]).abs()).fold(0.0, f64::max);
            if perturbed.contains(&format!("{stem}.jpg")) {
                assert!(err >= 3.0 - 1e-9, "{stem}: perturbed but within {err}");
                off += 1;
            } else {
                assert!(err < 1e-9, "{stem}: stored {stored:?} derived {a:?}");
                same += 1;
            }
        }
    }
    assert_eq!(same + off, 400);
    assert!(off > 10 && same > 300, "{same} {off}");
    eprintln!("same {same} perturbed {off} behind {behind}");
}
