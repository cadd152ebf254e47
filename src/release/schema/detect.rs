//! Detection: each array classified by shape first, then name; one file's schema,
//! or a release's from the key sets of all its files; an error listing every key
//! found when detection fails.

use super::*;
use crate::error::{Error, Result};
use crate::release::npz::NpyArray;
use crate::vocab::pose::Axis;

/// Classifies one array by shape first, then name.
pub fn classify(a: &NpyArray) -> KeyRole {
    if !a.is_readable() {
        return KeyRole::Unreadable;
    }
    let s = a.squeezed_shape();
    if point_shape(&s, LANDMARK_COUNTS).is_some() {
        return KeyRole::Landmarks;
    }
    if point_shape(&s, MESH_COUNTS).is_some() {
        return KeyRole::Mesh;
    }
    match s.as_slice() {
        [4] | [2, 2] => KeyRole::BBox,
        [3] => KeyRole::AngleVector,
        [] => match axis_of_key(&a.name) {
            Some(Axis::Pitch) => KeyRole::Pitch,
            Some(Axis::Yaw) => KeyRole::Yaw,
            Some(Axis::Roll) => KeyRole::Roll,
            None => KeyRole::Unknown,
        },
        _ => KeyRole::Unknown,
    }
}

/// One line per key: `name  dtype shape  (role)`.
pub fn describe_keys(arrays: &[NpyArray]) -> String {
    arrays
        .iter()
        .map(|a| {
            let mut line = format!("  {:<20} {}", a.name, a.describe());
            if let Some(p) = &a.problem {
                line.push_str(&format!("  [{p}]"));
            }
            line
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn pick<'a>(
    arrays: &'a [NpyArray],
    role: KeyRole,
    aliases: &[&str],
    what: &str,
    preferred: &[String],
) -> std::result::Result<Option<&'a NpyArray>, DetectProblem> {
    let cands: Vec<&NpyArray> = arrays.iter().filter(|a| classify(a) == role).collect();
    match cands.len() {
        0 => Ok(None),
        1 => Ok(Some(cands[0])),
        _ => {
            // The release's own demo script settles it when it reads exactly one of them.
            let read: Vec<&&NpyArray> = cands
                .iter()
                .filter(|a| preferred.contains(&a.name))
                .collect();
            if read.len() == 1 {
                return Ok(Some(read[0]));
            }
            let named: Vec<&&NpyArray> = cands
                .iter()
                .filter(|a| is_alias(&a.name, aliases))
                .collect();
            if named.len() == 1 {
                Ok(Some(named[0]))
            } else {
                Err(DetectProblem::Ambiguous {
                    what: what.to_string(),
                    keys: cands.iter().map(|a| a.name.clone()).collect(),
                })
            }
        }
    }
}

fn order_for_vector_key(key: &str) -> [Axis; 3] {
    match normalise_key(key).as_str() {
        "ypr" => [Axis::Yaw, Axis::Pitch, Axis::Roll],
        "rpy" => [Axis::Roll, Axis::Pitch, Axis::Yaw],
        _ => [Axis::Pitch, Axis::Yaw, Axis::Roll],
    }
}

fn require_key<'a>(
    arrays: &'a [NpyArray],
    key: &str,
) -> std::result::Result<&'a NpyArray, DetectProblem> {
    arrays
        .iter()
        .find(|a| a.name == key)
        .ok_or_else(|| DetectProblem::NotInFile {
            key: key.to_string(),
        })
}

/// Why one file's schema could not be detected (the message of [`Error::Schema`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
enum DetectProblem {
    /// An override naming a key the file does not hold.
    #[error("override names key {key:?}, which is not in the file")]
    NotInFile {
        /// The key named.
        key: String,
    },
    /// Several keys of one role.
    #[error("several keys could be the {what} ({}); name one with an override", keys.join(", "))]
    Ambiguous {
        /// The role.
        what: String,
        /// The keys.
        keys: Vec<String>,
    },
    /// Several scalar keys for one angle.
    #[error("several scalar keys could be the {} ({}); name one with --{}-key", axis.name(), keys.join(", "), axis.name())]
    AmbiguousAngle {
        /// The angle.
        axis: Axis,
        /// The keys.
        keys: Vec<String>,
    },
    /// No landmarks.
    #[error(
        "no landmarks found: expected an array of shape (68, 2) or (68, 3) (aliases: landmarks, lmk68, pts, …)"
    )]
    NoLandmarks,
    /// Scalars for some angles but not all.
    #[error("angle scalars found for some axes but not for {missing}")]
    SomeAngles {
        /// The angles missing (`yaw, roll`).
        missing: String,
    },
}

/// Detects the schema of one annotation file. `path` names it in the error.
pub fn detect(path: &str, arrays: &[NpyArray], ov: &SchemaOverrides) -> Result<Schema> {
    detect_inner(arrays, ov, &[]).map_err(|problem| Error::Schema {
        path: path.to_string(),
        message: problem.to_string(),
        found: describe_keys(arrays),
    })
}

/// One distinct key set of a release's annotation files and how many files have it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KeySetRef<'a> {
    /// The arrays of one file with this key set (values need not be loaded).
    pub arrays: &'a [NpyArray],
    /// How many files have it.
    pub files: usize,
    /// The first file with this key set (named by [`KeyAlternate::example`]).
    pub example: &'a str,
}

/// Detects the schema of a release from the key sets of all its annotation
/// files. Detection runs on the union of their keys (per key the dtype and
/// shape most files have), so a key counts wherever it is present. A mesh key
/// missing from some files is optional (`mesh_files` says how many have it);
/// the landmarks and angles are required: files without them fail when read.
/// `preferred` (the keys the release's demo script reads) settles a choice
/// between several arrays that fit a field. `example` names the error.
pub(crate) fn detect_from_key_sets(
    example: &str,
    sets: &[KeySetRef<'_>],
    ov: &SchemaOverrides,
    preferred: &[String],
) -> Result<Schema> {
    let total: usize = sets.iter().map(|s| s.files).sum();
    // name -> (files with the key, each distinct (dtype, shape) with its files).
    type Variants<'b> = (usize, Vec<(&'b NpyArray, usize)>);
    let mut union: std::collections::BTreeMap<&str, Variants<'_>> = Default::default();
    for set in sets {
        for a in set.arrays {
            let e = union.entry(a.name.as_str()).or_default();
            e.0 += set.files;
            match e.1.iter_mut().find(|(r, _)| {
                r.dtype == a.dtype && r.shape == a.shape && r.is_readable() == a.is_readable()
            }) {
                Some((_, n)) => *n += set.files,
                None => e.1.push((a, set.files)),
            }
        }
    }
    let files_with = |key: &str| union.get(key).map_or(0, |e| e.0);
    let alternates = key_alternates(sets, ov, preferred);
    let arrays: Vec<NpyArray> = union
        .iter()
        .filter(|(name, _)| !alternates.iter().any(|alt| alt.key == **name))
        .map(|(_, (_, variants))| {
            let best = variants
                .iter()
                .max_by_key(|(a, n)| (a.is_readable(), *n))
                .map(|(a, _)| *a)
                .expect("a key has at least one variant");
            best.clone()
        })
        .collect();
    let mut schema = detect_inner(&arrays, ov, preferred).map_err(|problem| Error::Schema {
        path: example.to_string(),
        message: problem.to_string(),
        found: describe_keys_counted(&arrays, &files_with, total),
    })?;
    schema.alternates = alternates;
    if let Some(k) = &schema.mesh {
        let n = files_with(k)
            + schema
                .alternates
                .iter()
                .filter(|alt| alt.role == KeyRole::Mesh)
                .map(|alt| alt.files)
                .sum::<usize>();
        if n < total {
            schema.mesh_files = Some(Coverage {
                files: n,
                of: total,
            });
        }
    }
    Ok(schema)
}

/// The roles whose key may differ from file to file, with their aliases.
const ALTERNATE_ROLES: [(KeyRole, &[&str]); 4] = [
    (KeyRole::Landmarks, LANDMARK_ALIASES),
    (KeyRole::Mesh, MESH_ALIASES),
    (KeyRole::BBox, BBOX_ALIASES),
    (KeyRole::AngleVector, ANGLE_VECTOR_ALIASES),
];

/// Keys that name one role in some files and another key names in the others
/// (`points` (68, 2) in a few files, `landmarks` (68, 2) in the rest). A role
/// qualifies when it is not overridden, every candidate key is one of the role's
/// aliases with the role's shape, no file holds two of them, and (for an angle
/// vector) every key implies the same axis order. The key most files use (or the
/// one the demo script reads) stays the schema's; the others are returned.
fn key_alternates(
    sets: &[KeySetRef<'_>],
    ov: &SchemaOverrides,
    preferred: &[String],
) -> Vec<KeyAlternate> {
    let mut out = Vec::new();
    for (role, aliases) in ALTERNATE_ROLES {
        let overridden = match role {
            KeyRole::Landmarks => ov.landmarks.is_some(),
            KeyRole::Mesh => ov.mesh.is_some(),
            KeyRole::BBox => ov.bbox.is_some(),
            _ => ov.angles.is_some(),
        };
        if overridden {
            continue;
        }
        // name -> (files, first example), in first-seen order.
        let mut cands: Vec<(&str, usize, &str)> = Vec::new();
        let mut one_per_file = true;
        for set in sets {
            let here: Vec<&NpyArray> = set.arrays.iter().filter(|a| classify(a) == role).collect();
            one_per_file &= here.len() <= 1;
            for a in here {
                match cands.iter_mut().find(|(n, _, _)| *n == a.name) {
                    Some((_, files, _)) => *files += set.files,
                    None => cands.push((&a.name, set.files, set.example)),
                }
            }
        }
        let fits = cands.len() > 1
            && one_per_file
            && cands.iter().all(|(n, _, _)| is_alias(n, aliases))
            && (role != KeyRole::AngleVector
                || cands
                    .iter()
                    .all(|(n, _, _)| order_for_vector_key(n) == order_for_vector_key(cands[0].0)));
        if !fits {
            continue;
        }
        let read: Vec<usize> = (0..cands.len())
            .filter(|&i| preferred.iter().any(|p| p == cands[i].0))
            .collect();
        let main = match read.as_slice() {
            [i] => *i,
            _ => (0..cands.len())
                .max_by(|&i, &j| {
                    cands[i]
                        .1
                        .cmp(&cands[j].1)
                        .then_with(|| cands[j].0.cmp(cands[i].0))
                })
                .unwrap_or(0),
        };
        for (i, (key, files, example)) in cands.iter().enumerate() {
            if i != main {
                out.push(KeyAlternate {
                    role,
                    key: key.to_string(),
                    instead_of: cands[main].0.to_string(),
                    files: *files,
                    example: example.to_string(),
                });
            }
        }
    }
    out
}

/// [`describe_keys`] with "in k of N files" after a key that not every file has.
fn describe_keys_counted(
    arrays: &[NpyArray],
    files_with: &dyn Fn(&str) -> usize,
    total: usize,
) -> String {
    describe_keys(arrays)
        .lines()
        .zip(arrays)
        .map(|(line, a)| match files_with(&a.name) {
            n if n < total => format!("{line}  (in {n} of {total} files)"),
            _ => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn detect_inner(
    arrays: &[NpyArray],
    ov: &SchemaOverrides,
    preferred: &[String],
) -> std::result::Result<Schema, DetectProblem> {
    let landmarks = match &ov.landmarks {
        Some(k) => require_key(arrays, k)?.name.clone(),
        None => pick(
            arrays,
            KeyRole::Landmarks,
            LANDMARK_ALIASES,
            "landmarks",
            preferred,
        )?
        .map(|a| a.name.clone())
        .ok_or(DetectProblem::NoLandmarks)?,
    };
    let mesh = match &ov.mesh {
        Some(k) => Some(require_key(arrays, k)?.name.clone()),
        None => {
            pick(arrays, KeyRole::Mesh, MESH_ALIASES, "mesh", preferred)?.map(|a| a.name.clone())
        }
    };
    let bbox = match &ov.bbox {
        Some(k) => Some(require_key(arrays, k)?.name.clone()),
        None => {
            pick(arrays, KeyRole::BBox, BBOX_ALIASES, "bbox", preferred)?.map(|a| a.name.clone())
        }
    };
    let angles = detect_angles(arrays, ov, preferred)?;
    Ok(Schema {
        landmarks,
        mesh,
        bbox,
        bbox_format: ov.bbox_format.unwrap_or_default(),
        angles,
        angle_unit: ov.angle_unit,
        landmark_units: ov.landmark_units,
        mesh_files: None,
        alternates: Vec::new(),
    })
}

fn detect_angles(
    arrays: &[NpyArray],
    ov: &SchemaOverrides,
    preferred: &[String],
) -> std::result::Result<Option<AngleSource>, DetectProblem> {
    if let Some(k) = &ov.angles {
        let a = require_key(arrays, k)?;
        return Ok(Some(AngleSource::Vector {
            key: a.name.clone(),
            order: ov.angle_order.unwrap_or_else(|| order_for_vector_key(k)),
        }));
    }
    // Named scalars: overrides first, then exact names, then names containing the axis.
    let mut named: [Option<String>; 3] = [ov.pitch.clone(), ov.yaw.clone(), ov.roll.clone()];
    for n in named.iter().flatten() {
        require_key(arrays, n)?;
    }
    for (i, axis) in Axis::ALL.into_iter().enumerate() {
        if named[i].is_some() {
            continue;
        }
        let scalar = |a: &&NpyArray| a.is_readable() && a.squeezed_shape().is_empty();
        let exact: Vec<&NpyArray> = arrays
            .iter()
            .filter(scalar)
            .filter(|a| exact_axis(&a.name) == Some(axis))
            .collect();
        let loose: Vec<&NpyArray> = arrays
            .iter()
            .filter(scalar)
            .filter(|a| axis_of_key(&a.name) == Some(axis))
            .collect();
        let read: Vec<&&NpyArray> = loose
            .iter()
            .filter(|a| preferred.contains(&a.name))
            .collect();
        named[i] = match (exact.len(), loose.len()) {
            (_, n) if n > 1 && read.len() == 1 => Some(read[0].name.clone()),
            (1, _) => Some(exact[0].name.clone()),
            (0, 1) => Some(loose[0].name.clone()),
            (0, 0) => None,
            _ => {
                return Err(DetectProblem::AmbiguousAngle {
                    axis,
                    keys: loose.iter().map(|a| a.name.clone()).collect(),
                })
            }
        };
    }
    match named {
        [Some(p), Some(y), Some(r)] => {
            return Ok(Some(AngleSource::Named {
                pitch: p,
                yaw: y,
                roll: r,
            }))
        }
        [None, None, None] => {}
        _ => {
            let missing: Vec<&str> = Axis::ALL
                .iter()
                .zip(&named)
                .filter(|(_, n)| n.is_none())
                .map(|(a, _)| a.name())
                .collect();
            return Err(DetectProblem::SomeAngles {
                missing: missing.join(", "),
            });
        }
    }
    match pick(
        arrays,
        KeyRole::AngleVector,
        ANGLE_VECTOR_ALIASES,
        "angle vector",
        preferred,
    )? {
        Some(a) => Ok(Some(AngleSource::Vector {
            key: a.name.clone(),
            order: ov
                .angle_order
                .unwrap_or_else(|| order_for_vector_key(&a.name)),
        })),
        None => Ok(None),
    }
}

/// Four raw box numbers and, where known, the image's (width, height).
pub(crate) type BoxSample = ([f64; 4], Option<(u32, u32)>);

/// Infers the bbox layout from raw boxes and, where known, their image sizes:
/// `xywh` when some box read as corners would be empty or inverted (x2 <= x1 or
/// y2 <= y1), `xyxy` when some box read as x, y, w, h would leave the image.
/// `None` when the boxes fit both readings (then the default, xyxy, applies) or
/// contradict both.
pub(crate) fn infer_bbox_format(boxes: &[BoxSample]) -> Option<BBoxFormat> {
    let not_xyxy = boxes.iter().any(|(b, _)| b[2] <= b[0] || b[3] <= b[1]);
    let not_xywh = boxes.iter().any(|(b, size)| {
        size.is_some_and(|(w, h)| {
            b[0] + b[2] > f64::from(w) + 1.0 || b[1] + b[3] > f64::from(h) + 1.0
        })
    });
    match (not_xyxy, not_xywh) {
        (true, false) => Some(BBoxFormat::Xywh),
        (false, true) => Some(BBoxFormat::Xyxy),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bbox_inference() {
        // x2 < x1 as corners: must be x, y, w, h.
        assert_eq!(
            infer_bbox_format(&[([50.0, 40.0, 30.0, 30.0], None)]),
            Some(BBoxFormat::Xywh)
        );
        // as x, y, w, h it would end at 150 > 120: corners.
        assert_eq!(
            infer_bbox_format(&[([50.0, 40.0, 100.0, 90.0], Some((120, 120)))]),
            Some(BBoxFormat::Xyxy)
        );
        assert_eq!(
            infer_bbox_format(&[([5.0, 6.0, 50.0, 60.0], Some((120, 120)))]),
            None
        );
    }

    fn arr(name: &str, dtype: &str, shape: &[usize]) -> NpyArray {
        NpyArray {
            name: name.into(),
            dtype: dtype.into(),
            shape: shape.to_vec(),
            fortran_order: false,
            values: Some(vec![0.0; shape.iter().product()]),
            problem: None,
        }
    }

    #[test]
    fn ambiguous_landmarks_need_alias() {
        let a = [arr("foo", "<f4", &[68, 2]), arr("bar", "<f4", &[68, 2])];
        let e = detect("x.npz", &a, &SchemaOverrides::default()).unwrap_err();
        assert!(
            e.to_string()
                .contains("several keys could be the landmarks"),
            "{e}"
        );
        let a = [arr("foo", "<f4", &[68, 2]), arr("pts", "<f4", &[68, 2])];
        let s = detect("x.npz", &a, &SchemaOverrides::default()).unwrap();
        assert_eq!(s.landmarks, "pts");
    }

    #[test]
    fn vector_order_from_name_and_override() {
        let a = [arr("lm", "<f8", &[1, 68, 3]), arr("ypr", "<f4", &[3])];
        let s = detect("x.npz", &a, &SchemaOverrides::default()).unwrap();
        assert_eq!(
            s.angles,
            Some(AngleSource::Vector {
                key: "ypr".into(),
                order: [Axis::Yaw, Axis::Pitch, Axis::Roll]
            })
        );
        let ov = SchemaOverrides {
            angle_order: Some([Axis::Roll, Axis::Yaw, Axis::Pitch]),
            ..Default::default()
        };
        let s = detect("x.npz", &a, &ov).unwrap();
        assert!(matches!(
            s.angles,
            Some(AngleSource::Vector {
                order: [Axis::Roll, Axis::Yaw, Axis::Pitch],
                ..
            })
        ));
    }

    #[test]
    fn exact_scalar_beats_loose() {
        let a = [
            arr("landmarks", "<f4", &[68, 2]),
            arr("pitch", "<f8", &[]),
            arr("pitch_final", "<f8", &[]),
            arr("yaw", "<f8", &[]),
            arr("roll", "<f8", &[]),
        ];
        let s = detect("x.npz", &a, &SchemaOverrides::default()).unwrap();
        assert!(matches!(s.angles, Some(AngleSource::Named { ref pitch, .. }) if pitch == "pitch"));
    }

    #[test]
    fn key_sets_union_makes_a_partial_mesh_optional() {
        let full = [
            arr("lm", "<f4", &[68, 2]),
            arr("mesh", "<f4", &[478, 3]),
            arr("yaw", "<f8", &[]),
            arr("pitch", "<f8", &[]),
            arr("roll", "<f8", &[]),
        ];
        let bare = [arr("lm", "<f4", &[68, 2]), arr("yaw", "<f8", &[])];
        let sets = [
            KeySetRef {
                arrays: &bare,
                files: 34,
                example: "x.npz",
            },
            KeySetRef {
                arrays: &full,
                files: 28,
                example: "x.npz",
            },
        ];
        let s = detect_from_key_sets("a.npz", &sets, &SchemaOverrides::default(), &[]).unwrap();
        assert_eq!(s.mesh.as_deref(), Some("mesh"));
        assert_eq!(s.mesh_files, Some(Coverage { files: 28, of: 62 }));
        assert!(matches!(s.angles, Some(AngleSource::Named { .. })));
        // Nothing usable: the error lists the union with per-key counts.
        let sets = [
            KeySetRef {
                arrays: &bare[1..],
                files: 2,
                example: "x.npz",
            },
            KeySetRef {
                arrays: &full[2..],
                files: 1,
                example: "x.npz",
            },
        ];
        let e = detect_from_key_sets("a.npz", &sets, &SchemaOverrides::default(), &[])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("a.npz: no landmarks found"), "{e}");
        assert!(
            e.contains("pitch                <f8 ()  (in 1 of 3 files)"),
            "{e}"
        );
    }

    #[test]
    fn point_shapes_and_their_readings() {
        let p = |s: &[usize], c: &[usize]| point_shape(s, c).map(|p| (p.count, p.cols, p.layout));
        use PointLayout::*;
        assert_eq!(p(&[68, 2], LANDMARK_COUNTS), Some((68, 2, Rows)));
        assert_eq!(p(&[3, 68], LANDMARK_COUNTS), Some((68, 3, Transposed)));
        assert_eq!(p(&[136], LANDMARK_COUNTS), Some((68, 2, Flat)));
        assert_eq!(p(&[204], LANDMARK_COUNTS), Some((68, 3, Flat)));
        assert_eq!(p(&[1404], MESH_COUNTS), Some((468, 3, Flat)));
        assert_eq!(p(&[956], MESH_COUNTS), Some((478, 2, Flat)));
        assert_eq!(p(&[2, 478], MESH_COUNTS), Some((478, 2, Transposed)));
        assert_eq!(p(&[137], LANDMARK_COUNTS), None);
        assert_eq!(p(&[4, 68], LANDMARK_COUNTS), None);
        assert_eq!(p(&[136], MESH_COUNTS), None);
        // A flat landmark vector is no bbox, angle vector or mesh.
        assert_eq!(classify(&arr("v", "<f8", &[1, 136])), KeyRole::Landmarks);
        assert_eq!(classify(&arr("v", "<f8", &[1434])), KeyRole::Mesh);
        assert_eq!(
            point_shape(&[2, 68], LANDMARK_COUNTS)
                .unwrap()
                .reading(&[1, 2, 68])
                .as_deref(),
            Some("(1, 2, 68) read transposed as (68, 2)")
        );
        assert_eq!(
            point_shape(&[68, 2], LANDMARK_COUNTS)
                .unwrap()
                .reading(&[68, 2]),
            None
        );
    }
}
