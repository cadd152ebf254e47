//! Schema detection on npz files written by numpy (fixtures/npz/make_npz.py):
//! three key layouts and dtypes, overrides, and the error that lists the keys.

use std::path::Path;

use bengal_hp::release::annotation::annotation_from_arrays;
use bengal_hp::release::npz::read_npz;
use bengal_hp::release::schema::{detect, AngleSource, BBoxFormat, SchemaOverrides};
use bengal_hp::{Axis, EulerAngles};

fn arrays(name: &str) -> Vec<bengal_hp::release::npz::NpyArray> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/npz")
        .join(name);
    read_npz(name, &std::fs::read(p).unwrap(), 1 << 20).unwrap()
}

/// The landmarks make_npz.py writes: arange(136).reshape(68, 2) * 0.5 + 10.
fn lm(i: usize, j: usize) -> f64 {
    (i * 2 + j) as f64 * 0.5 + 10.0
}

#[test]
fn named_scalars_float32_uncompressed() {
    let a = arrays("a_named_scalars.npz");
    let s = detect("a", &a, &SchemaOverrides::default()).unwrap();
    assert_eq!(s.landmarks, "landmarks_68");
    assert_eq!(s.mesh.as_deref(), Some("mesh_478"));
    assert_eq!(s.bbox.as_deref(), Some("bbox"));
    let ann = annotation_from_arrays("a", &a, &s).unwrap();
    assert_eq!(ann.landmarks.len(), 68);
    assert_eq!(ann.landmarks[67][1], lm(67, 1));
    assert!(!ann.landmarks_have_z);
    assert_eq!(ann.mesh.as_ref().unwrap().len(), 478);
    assert_eq!(ann.pose, Some(EulerAngles::new(-12.5, 33.25, 4.0)));
    let b = ann.bbox.unwrap();
    assert_eq!((b.x1, b.y1, b.x2, b.y2), (5.0, 6.0, 105.0, 126.0));
}

#[test]
fn vector_float64_with_depth_compressed_and_xywh_override() {
    let a = arrays("b_vector_compressed.npz");
    let ov = SchemaOverrides {
        bbox_format: Some(BBoxFormat::Xywh),
        ..Default::default()
    };
    let s = detect("b", &a, &ov).unwrap();
    assert_eq!(s.landmarks, "lmk68");
    assert_eq!(
        s.angles,
        Some(AngleSource::Vector {
            key: "euler".into(),
            order: [Axis::Pitch, Axis::Yaw, Axis::Roll]
        })
    );
    let ann = annotation_from_arrays("b", &a, &s).unwrap();
    assert!(ann.landmarks_have_z);
    assert_eq!(ann.landmarks[3], [lm(3, 0), lm(3, 1), -7.0]);
    // float32 1.5, -60, 2.5 are exact in binary.
    assert_eq!(ann.pose, Some(EulerAngles::new(1.5, -60.0, 2.5)));
    let b = ann.bbox.unwrap();
    assert_eq!((b.x1, b.y1, b.x2, b.y2), (5.0, 6.0, 105.0, 126.0));
}

#[test]
fn ypr_vector_int16_batch_axis_and_fortran_box() {
    let a = arrays("c_ypr_batch.npz");
    let s = detect("c", &a, &SchemaOverrides::default()).unwrap();
    assert_eq!(s.landmarks, "pts");
    let ann = annotation_from_arrays("c", &a, &s).unwrap();
    // int16 truncates 10.5 to 10.
    assert_eq!(ann.landmarks[1][0], lm(1, 0).trunc());
    // ypr = [70, -5, 10] → pitch -5, yaw 70, roll 10.
    assert_eq!(ann.pose, Some(EulerAngles::new(-5.0, 70.0, 10.0)));
    // [[5, 6], [105, 126]] stored in Fortran order reads back in logical order.
    let b = ann.bbox.unwrap();
    assert_eq!((b.x1, b.y1, b.x2, b.y2), (5.0, 6.0, 105.0, 126.0));
    // An explicit order overrides the name's.
    let ov = SchemaOverrides {
        angle_order: Some([Axis::Pitch, Axis::Yaw, Axis::Roll]),
        ..Default::default()
    };
    let s = detect("c", &a, &ov).unwrap();
    let ann = annotation_from_arrays("c", &a, &s).unwrap();
    assert_eq!(ann.pose, Some(EulerAngles::new(70.0, -5.0, 10.0)));
}

#[test]
fn nothing_recognisable_lists_every_key_with_dtype_and_shape() {
    let a = arrays("d_unknown.npz");
    let e = detect("d_unknown.npz", &a, &SchemaOverrides::default())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("d_unknown.npz: no landmarks found"), "{e}");
    for line in [
        "foo",
        "<f8 (10, 2)",
        "bar",
        "<U1 (2,)",
        "not numeric",
        "baz",
        "|u1 ()",
    ] {
        assert!(e.contains(line), "missing {line:?} in:\n{e}");
    }
}

#[test]
fn override_naming_a_missing_key_is_an_error() {
    let a = arrays("a_named_scalars.npz");
    let ov = SchemaOverrides {
        landmarks: Some("nope".into()),
        ..Default::default()
    };
    let e = detect("a", &a, &ov).unwrap_err().to_string();
    assert!(e.contains("\"nope\"") && e.contains("landmarks_68"), "{e}");
}

#[test]
fn pickles_absurd_shapes_and_garbage_are_reported_not_read() {
    let a = arrays("e_object.npz");
    let meta = a.iter().find(|x| x.name == "meta").unwrap();
    assert!(meta.values.is_none());
    assert!(meta.problem.as_deref().unwrap().contains("pickle"));
    // The other keys still work.
    assert!(detect("e", &a, &SchemaOverrides::default()).is_ok());

    let g = arrays("g_absurd_shape.npz");
    assert!(g[0]
        .problem
        .as_deref()
        .unwrap()
        .contains("needs 54400000000000 data bytes but 16"));

    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/npz/f_garbage.npz");
    let e = read_npz("f_garbage.npz", &std::fs::read(p).unwrap(), 1 << 20).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("f_garbage.npz: cannot read annotation: not an npz"),
        "{e}"
    );
}
