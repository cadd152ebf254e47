//! Turning the arrays of one `.npz` into an [`Annotation`] under a [`Schema`].

use crate::error::{Error, Result};
use crate::npz::NpyArray;
use crate::pose::EulerAngles;
use crate::sample::{Annotation, BBox};
use crate::schema::{
    describe_keys, point_shape, AngleSource, BBoxFormat, PointLayout, Schema, LANDMARK_COUNTS,
    MESH_COUNTS,
};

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
pub fn bbox_from(v: [f64; 4], format: BBoxFormat) -> BBox {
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

/// Reads one file's arrays under `schema`. Shapes are checked; values are not
/// (NaN and ranges are the verifier's business).
pub fn annotation_from_arrays(
    path: &str,
    arrays: &[NpyArray],
    schema: &Schema,
) -> Result<Annotation> {
    let lm = values(path, arrays, &schema.landmarks)?;
    let (landmarks, landmarks_have_z) = points(path, lm, LANDMARK_COUNTS)?;
    // The mesh is optional per file: a file without the key has none.
    let mesh = match &schema.mesh {
        Some(k) if find(arrays, k).is_some() => {
            Some(points(path, values(path, arrays, k)?, MESH_COUNTS)?.0)
        }
        _ => None,
    };
    let bbox = match &schema.bbox {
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

/// The stored angles of one file's arrays, from where `source` says they are.
pub fn pose_from_arrays(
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

/// The points stored under `key` in one file's arrays: shape (n, 2) or (n, 3) with `n`
/// one of `counts` (or (2|3, n), read transposed, or (n * 2|3,), read as numpy's
/// `reshape(n, 2|3)`; see [`point_shape`]), as (x, y, z) with z = 0 for two columns.
pub fn points_from_arrays(
    path: &str,
    arrays: &[NpyArray],
    key: &str,
    counts: &[usize],
) -> Result<Vec<[f64; 3]>> {
    Ok(points(path, values(path, arrays, key)?, counts)?.0)
}
