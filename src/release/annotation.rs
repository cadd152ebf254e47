//! Turning the arrays of one `.npz` into an [`Annotation`] under a [`Schema`].

use crate::error::{Error, Result};
use crate::release::npz::NpyArray;
use crate::release::schema::{
    describe_keys, point_shape, AngleSource, AngleUnit, BBoxFormat, LandmarkUnits, PointLayout,
    Schema, LANDMARK_COUNTS, MESH_COUNTS,
};
use crate::sample::{Annotation, BBox};
use crate::vocab::pose::EulerAngles;
use crate::vocab::{KeyRole, PointSet};

fn find<'a>(arrays: &'a [NpyArray], key: &str) -> Option<&'a NpyArray> {
    arrays.iter().find(|a| a.name == key)
}

fn values<'a>(path: &str, arrays: &'a [NpyArray], key: &str) -> Result<&'a NpyArray> {
    let a = find(arrays, key).ok_or_else(|| Error::Schema {
        path: path.to_string(),
        message: format!("key {key:?} is missing"),
        found: describe_keys(arrays),
    })?;
    if a.values.is_none() {
        return Err(Error::Npz {
            path: path.to_string(),
            message: format!(
                "key {key:?}: {}",
                a.problem.as_deref().unwrap_or("unreadable")
            ),
        });
    }
    Ok(a)
}

fn points(path: &str, a: &NpyArray, counts: &[usize]) -> Result<(Vec<[f64; 3]>, bool)> {
    let Some(ps) = point_shape(&a.squeezed_shape(), counts) else {
        return Err(Error::Schema {
            path: path.to_string(),
            message: format!(
                "key {:?} has shape {:?}; expected ({n}, 2) or ({n}, 3) (or (2|3, {n}), or {} values)",
                a.name,
                a.shape,
                counts[0] * 2,
                n = counts[0]
            ),
            found: String::new(),
        });
    };
    let v = a.values.as_deref().unwrap_or_default();
    let (n, cols) = (ps.count, ps.cols);
    // Element (i, j) of the (n, cols) points; `v` is in C order.
    let at = |i: usize, j: usize| match ps.layout {
        PointLayout::Rows | PointLayout::Flat => v[i * cols + j],
        PointLayout::Transposed => v[j * n + i],
    };
    if v.len() != n * cols {
        return Err(Error::Npz {
            path: path.to_string(),
            message: format!("key {:?}: values not loaded", a.name),
        });
    }
    let pts = (0..n)
        .map(|i| [at(i, 0), at(i, 1), if cols == 3 { at(i, 2) } else { 0.0 }])
        .collect();
    Ok((pts, cols == 3))
}

/// Converts four numbers to a box in corner form.
pub(crate) fn bbox_from(v: [f64; 4], format: BBoxFormat) -> BBox {
    match format {
        BBoxFormat::Xyxy => BBox {
            x1: v[0],
            y1: v[1],
            x2: v[2],
            y2: v[3],
        },
        BBoxFormat::Xywh => BBox {
            x1: v[0],
            y1: v[1],
            x2: v[0] + v[2],
            y2: v[1] + v[3],
        },
    }
}

/// Stored angles in degrees: multiplied by 180/π when `unit` is radians.
pub(crate) fn angles_in_degrees(e: EulerAngles, unit: Option<AngleUnit>) -> EulerAngles {
    match unit {
        Some(AngleUnit::Rad) => EulerAngles::new(
            e.pitch.to_degrees(),
            e.yaw.to_degrees(),
            e.roll.to_degrees(),
        ),
        Some(AngleUnit::Deg) | None => e,
    }
}

/// Scales normalised x, y (fractions of the image) of landmarks and mesh to pixels
/// of an image `size` = (width, height); z is left as stored.
pub(crate) fn scale_normalised(ann: &mut Annotation, (w, h): (u32, u32)) {
    let (w, h) = (f64::from(w), f64::from(h));
    let scale = |p: &mut [f64; 3]| {
        p[0] *= w;
        p[1] *= h;
    };
    ann.landmarks.iter_mut().for_each(scale);
    if let Some(m) = ann.mesh.as_mut() {
        m.iter_mut().for_each(scale);
    }
}

/// Applies the schema's units to an annotation read as stored: radians to degrees
/// (`angle_unit`), normalised landmark and mesh coordinates to pixels
/// (`landmark_units`, which needs the paired image's `size`; without one this is an
/// error naming `path`, never unscaled values).
pub(crate) fn apply_units(
    path: &str,
    ann: &mut Annotation,
    schema: &Schema,
    size: Option<(u32, u32)>,
) -> Result<()> {
    ann.pose = ann.pose.map(|p| angles_in_degrees(p, schema.angle_unit));
    if schema.landmark_units == Some(LandmarkUnits::Normalized) {
        let size = size.ok_or_else(|| Error::Schema {
            path: path.to_string(),
            message: "landmarks are read as normalised coordinates, which needs the size of \
                      the paired head image, and it is not known"
                .into(),
            found: String::new(),
        })?;
        scale_normalised(ann, size);
    }
    Ok(())
}

/// Reads one file's arrays under `schema`, with its units applied (see
/// [`apply_units`]; `size` is the paired image's (width, height), needed only for
/// normalised landmarks). Shapes are checked; values are not (NaN and ranges are the
/// verifier's business).
pub(crate) fn annotation_from_arrays_sized(
    path: &str,
    arrays: &[NpyArray],
    schema: &Schema,
    size: Option<(u32, u32)>,
) -> Result<Annotation> {
    annotation_from_arrays_for(path, arrays, schema, size, PointSet::Landmarks)
}

/// [`annotation_from_arrays_sized`] for a pipeline that reads `points`: with
/// `PointSet::Mesh` the landmarks are not required (a file whose landmarks are missing
/// or misshapen is read with none, and its mesh is what counts).
pub(crate) fn annotation_from_arrays_for(
    path: &str,
    arrays: &[NpyArray],
    schema: &Schema,
    size: Option<(u32, u32)>,
    points: PointSet,
) -> Result<Annotation> {
    let mut ann = annotation_as_stored(path, arrays, schema, points)?;
    apply_units(path, &mut ann, schema, size)?;
    Ok(ann)
}

/// [`annotation_from_arrays_sized`] without an image size: normalised landmarks are
/// an error here.
pub fn annotation_from_arrays(
    path: &str,
    arrays: &[NpyArray],
    schema: &Schema,
) -> Result<Annotation> {
    annotation_from_arrays_sized(path, arrays, schema, None)
}

/// Reads one file's arrays under `schema`, values as stored (no units applied).
fn annotation_as_stored(
    path: &str,
    arrays: &[NpyArray],
    schema: &Schema,
    set: PointSet,
) -> Result<Annotation> {
    let lm_key = schema.key_in(arrays, KeyRole::Landmarks, &schema.landmarks);
    let lm = values(path, arrays, lm_key).and_then(|lm| points(path, lm, LANDMARK_COUNTS));
    let (landmarks, landmarks_have_z) = match (lm, set) {
        (Ok(lm), _) => lm,
        (Err(e), PointSet::Landmarks) => return Err(e),
        (Err(_), PointSet::Mesh) => (Vec::new(), false),
    };
    // The mesh is optional per file: a file without the key has none.
    let mesh = match schema
        .mesh
        .as_deref()
        .map(|k| schema.key_in(arrays, KeyRole::Mesh, k))
    {
        Some(k) if find(arrays, k).is_some() => {
            Some(points(path, values(path, arrays, k)?, MESH_COUNTS)?.0)
        }
        _ => None,
    };
    let bbox = match schema
        .bbox
        .as_deref()
        .map(|k| schema.key_in(arrays, KeyRole::BBox, k))
    {
        Some(k) => {
            let a = values(path, arrays, k)?;
            let v = a.values.as_deref().unwrap_or_default();
            if v.len() != 4 {
                return Err(Error::Schema {
                    path: path.to_string(),
                    message: format!("bbox key {k:?} has shape {:?}; expected 4 numbers", a.shape),
                    found: String::new(),
                });
            }
            Some(bbox_from([v[0], v[1], v[2], v[3]], schema.bbox_format))
        }
        None => None,
    };
    let pose = match &schema.angles {
        None => None,
        Some(AngleSource::Vector { key, order }) => {
            let key = schema.key_in(arrays, KeyRole::AngleVector, key).to_string();
            let src = AngleSource::Vector { key, order: *order };
            Some(pose_from_arrays(path, arrays, &src)?)
        }
        Some(src) => Some(pose_from_arrays(path, arrays, src)?),
    };
    Ok(Annotation {
        landmarks,
        landmarks_have_z,
        mesh,
        bbox,
        pose,
    })
}

/// The stored angles of one file's arrays, from where `source` says they are, as
/// stored (see [`angles_in_degrees`] for the unit).
pub(crate) fn pose_from_arrays(
    path: &str,
    arrays: &[NpyArray],
    source: &AngleSource,
) -> Result<EulerAngles> {
    Ok(match source {
        AngleSource::Named { pitch, yaw, roll } => {
            let mut out = [0.0; 3];
            for (slot, key) in out.iter_mut().zip([pitch, yaw, roll]) {
                let a = values(path, arrays, key)?;
                let v = a.values.as_deref().unwrap_or_default();
                if v.len() != 1 {
                    return Err(Error::Schema {
                        path: path.to_string(),
                        message: format!(
                            "angle key {key:?} has shape {:?}; expected a scalar",
                            a.shape
                        ),
                        found: String::new(),
                    });
                }
                *slot = v[0];
            }
            EulerAngles::new(out[0], out[1], out[2])
        }
        AngleSource::Vector { key, order } => {
            let a = values(path, arrays, key)?;
            let v = a.values.as_deref().unwrap_or_default();
            if v.len() != 3 {
                return Err(Error::Schema {
                    path: path.to_string(),
                    message: format!(
                        "angle key {key:?} has shape {:?}; expected 3 numbers",
                        a.shape
                    ),
                    found: String::new(),
                });
            }
            let mut e = EulerAngles::default();
            for (axis, val) in order.iter().zip(v) {
                match axis {
                    crate::Axis::Pitch => e.pitch = *val,
                    crate::Axis::Yaw => e.yaw = *val,
                    crate::Axis::Roll => e.roll = *val,
                }
            }
            e
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocab::pose::Axis;

    fn arrays() -> Vec<NpyArray> {
        let arr = |name: &str, shape: &[usize], values: Vec<f64>| NpyArray {
            name: name.into(),
            dtype: "<f8".into(),
            shape: shape.to_vec(),
            fortran_order: false,
            values: Some(values),
            problem: None,
        };
        vec![
            arr(
                "lm",
                &[68, 2],
                (0..136).map(|i| 0.25 + 0.001 * i as f64).collect(),
            ),
            arr("angles", &[3], vec![0.5, -1.0, std::f64::consts::PI]),
        ]
    }

    fn schema() -> Schema {
        Schema {
            landmarks: "lm".into(),
            mesh: None,
            bbox: None,
            bbox_format: BBoxFormat::Xyxy,
            angles: Some(AngleSource::Vector {
                key: "angles".into(),
                order: Axis::ALL,
            }),
            angle_unit: None,
            landmark_units: None,
            mesh_files: None,
            alternates: Vec::new(),
        }
    }

    #[test]
    fn units_are_applied_when_named() {
        let a = annotation_from_arrays("x.npz", &arrays(), &schema()).unwrap();
        assert_eq!(
            a.pose,
            Some(EulerAngles::new(0.5, -1.0, std::f64::consts::PI))
        );
        assert_eq!(a.landmarks[0], [0.25, 0.251, 0.0]);
        let s = Schema {
            angle_unit: Some(AngleUnit::Rad),
            landmark_units: Some(LandmarkUnits::Normalized),
            ..schema()
        };
        let a = annotation_from_arrays_sized("x.npz", &arrays(), &s, Some((200, 100))).unwrap();
        let p = a.pose.unwrap();
        assert!((p.roll - 180.0).abs() < 1e-12 && (p.yaw + 57.29577951308232).abs() < 1e-9);
        assert!((a.landmarks[0][0] - 50.0).abs() < 1e-12);
        assert!((a.landmarks[0][1] - 25.1).abs() < 1e-12);
        // Normalised without an image size: an error, not unscaled values.
        let e = annotation_from_arrays("x.npz", &arrays(), &s).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("x.npz: landmarks are read as normalised coordinates"),
            "{e}"
        );
    }
}
