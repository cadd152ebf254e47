//! Which `.npz` key holds what: detection by documented aliases and array shapes,
//! explicit overrides, and an error that lists every key found when detection fails.
//!
//! See `docs/format.md` for the rules.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::release::npz::NpyArray;
use crate::vocab::pose::Axis;
pub use crate::vocab::{AngleUnit, BBoxFormat, KeyRole, LandmarkUnits};

/// Aliases for the 68-landmark array (compared after [`normalise_key`]).
pub(crate) const LANDMARK_ALIASES: &[&str] = &[
    "landmarks",
    "landmarks68",
    "landmark68",
    "landmark",
    "lmk68",
    "lmk",
    "lmks",
    "lm68",
    "lm",
    "pts",
    "pts68",
    "points",
    "kpts",
    "kpts68",
    "keypoints",
    "shape",
    "face_landmarks",
    "facelandmarks",
    "landmarks2d",
    "lms",
];
/// Aliases for the dense mesh.
pub(crate) const MESH_ALIASES: &[&str] = &[
    "mesh",
    "mesh478",
    "mesh468",
    "facemesh",
    "face_mesh",
    "landmarks478",
    "landmarks468",
    "mediapipe",
    "mp_landmarks",
    "vertices",
    "landmarks3d",
];
/// Aliases for the face box.
pub(crate) const BBOX_ALIASES: &[&str] = &[
    "bbox",
    "box",
    "face_bbox",
    "facebbox",
    "face_box",
    "facebox",
    "rect",
    "face_rect",
    "bboxes",
    "boundingbox",
    "bounding_box",
    "det",
    "detection",
];
/// Aliases for one 3-vector of angles.
pub(crate) const ANGLE_VECTOR_ALIASES: &[&str] = &[
    "euler",
    "euler_angles",
    "eulerangles",
    "angles",
    "pose",
    "head_pose",
    "headpose",
    "pyr",
    "ypr",
    "rpy",
    "label",
    "labels",
    "euler_deg",
    "angles_deg",
];

/// Lower-cases a key and drops everything but letters and digits, so that
/// `Face_BBox`, `face-bbox` and `facebbox` compare equal.
pub(crate) fn normalise_key(key: &str) -> String {
    key.chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(char::to_lowercase)
        .collect()
}

fn is_alias(key: &str, aliases: &[&str]) -> bool {
    let k = normalise_key(key);
    aliases.iter().any(|a| normalise_key(a) == k)
}

/// Where the three angles come from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum AngleSource {
    /// Three scalar keys.
    Named {
        /// Key of the pitch scalar.
        pitch: String,
        /// Key of the yaw scalar.
        yaw: String,
        /// Key of the roll scalar.
        roll: String,
    },
    /// One 3-vector key and the axis stored at each position.
    Vector {
        /// The key.
        key: String,
        /// The axis at positions 0, 1, 2.
        order: [Axis; 3],
    },
}

/// The detected (or overridden) schema of a release's annotation files.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Schema {
    /// Key of the (68, 2) or (68, 3) landmarks.
    pub landmarks: String,
    /// Key of the (478|468, 3) mesh, when present.
    pub mesh: Option<String>,
    /// Key of the 4-number face box, when present.
    pub bbox: Option<String>,
    /// Layout of the box numbers.
    pub bbox_format: BBoxFormat,
    /// Where the angles are.
    pub angles: Option<AngleSource>,
    /// The unit the angles are stored in, when named (`None`: degrees).
    pub angle_unit: Option<AngleUnit>,
    /// How the landmark and mesh x, y are stored, when named (`None`: pixels).
    pub landmark_units: Option<LandmarkUnits>,
    /// When the mesh key is in only some of the annotation files: how many have
    /// it. The others are read without a mesh. `None` when every file has it (or
    /// there is no mesh).
    pub mesh_files: Option<Coverage>,
    /// Keys some files use for a role instead of the schema's key (e.g. `points`
    /// (68, 2) where the other files say `landmarks`): unambiguous by alias and
    /// shape in each file that has them, so those files are read through them
    /// (and `annotations.schema` warns). Empty when every file uses one key.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub alternates: Vec<KeyAlternate>,
}

/// A key that some annotation files use for a role where the others use the
/// schema's key; see [`Schema::alternates`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct KeyAlternate {
    /// The role (landmarks, mesh, bbox or angle vector).
    pub role: KeyRole,
    /// The key those files use.
    pub key: String,
    /// The schema's key for the role, which the other files use.
    pub instead_of: String,
    /// How many files use it.
    pub files: usize,
    /// The first of them.
    pub example: String,
}

/// The key a file holds for `role`, whose schema key is `key`: `key` when
/// `holds(key)`, else the first of `alternates` for that role and key that the
/// file holds, else `key` (whose absence the reader then reports). The one rule
/// behind [`Schema::key_in`] (a file's arrays) and `review apply` (a file's
/// members).
pub fn key_held<'a>(
    alternates: &'a [KeyAlternate],
    holds: impl Fn(&str) -> bool,
    role: KeyRole,
    key: &'a str,
) -> &'a str {
    if holds(key) {
        return key;
    }
    alternates
        .iter()
        .filter(|alt| alt.role == role && alt.instead_of == key)
        .find(|alt| holds(&alt.key))
        .map_or(key, |alt| alt.key.as_str())
}

/// What a command reads from the annotation files, handed to
/// [`crate::release::Release::detect_schema_for`]: the one schema detection entry point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SchemaNeeds {
    /// Whether the face box is read (its key and layout detected); without it the
    /// schema has no box.
    pub bbox: bool,
    /// Whether the 478/468-point mesh is read.
    pub mesh: MeshNeed,
}

/// How a command uses the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshNeed {
    /// Not read: the schema has no mesh key.
    Ignore,
    /// Read where a file stores it (the mesh may be in some files only).
    IfStored,
    /// Required: detection fails when no annotation file stores a mesh.
    Required,
}

impl SchemaNeeds {
    /// Everything stored: the box, and the mesh where present.
    pub const ALL: SchemaNeeds = SchemaNeeds {
        bbox: true,
        mesh: MeshNeed::IfStored,
    };

    /// Applies these needs to a schema detected with [`SchemaNeeds::ALL`]; `location`
    /// names the release in the error for a required mesh that no file stores.
    pub fn apply(self, mut schema: Schema, location: &str) -> crate::Result<Schema> {
        if !self.bbox {
            schema.bbox = None;
            schema.alternates.retain(|alt| alt.role != KeyRole::BBox);
        }
        match self.mesh {
            MeshNeed::Ignore => {
                schema.mesh = None;
                schema.mesh_files = None;
                schema.alternates.retain(|alt| alt.role != KeyRole::Mesh);
            }
            MeshNeed::Required if schema.mesh.is_none() => {
                use crate::error::hint::{Hint, Text, Word};
                use crate::vocab::PointSet;
                let key = Hint::NameKey(KeyRole::Mesh);
                let text = Text::new(format!("{location}: "))
                    .named(
                        Hint::Points(PointSet::Mesh),
                        "the pose is derived from the mesh",
                    )
                    .plain(", but the annotation files store no 478/468-point mesh")
                    .advice([
                        Word::from(" (name its key with "),
                        Word::Hint(key.clone()),
                        Word::from(", or use "),
                        Word::Hint(Hint::Points(PointSet::Landmarks)),
                        Word::from(")"),
                    ]);
                return Err(crate::Error::Refused {
                    kind: crate::error::Refusal::NoMesh,
                    message: String::new(),
                }
                .advised(key, text));
            }
            MeshNeed::IfStored | MeshNeed::Required => {}
        }
        Ok(schema)
    }
}

/// In how many of the files read a key is present.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Coverage {
    /// Files holding the key.
    pub files: usize,
    /// Files read.
    pub of: usize,
}

/// How a stored points array maps to `count` rows of `cols` coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum PointLayout {
    /// `(count, cols)`: as stored.
    Rows,
    /// `(cols, count)`: one row per coordinate, read transposed.
    Transposed,
    /// `(count * cols,)`: read as numpy's `reshape(count, cols)`, i.e.
    /// x0, y0, x1, y1, … (x0, y0, z0, x1, … for three columns).
    Flat,
}

/// The point count, the columns and the layout of a points array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct PointShape {
    /// Rows (68, 478 or 468).
    pub count: usize,
    /// Coordinates per point (2 or 3).
    pub cols: usize,
    /// How the stored shape maps to rows.
    pub layout: PointLayout,
}

/// Reads a squeezed shape as `count` points of 2 or 3 coordinates, `count` one of
/// `counts`: `(n, c)` as stored, `(c, n)` transposed, `(n * c,)` as numpy's
/// `reshape(n, c)`. The flat lengths of the counts used (68: 136, 204; 478: 956,
/// 1434; 468: 936, 1404) are all distinct and none is a bbox (4) or an angle
/// vector (3), so a flat vector is never read as two things.
pub(crate) fn point_shape(squeezed: &[usize], counts: &[usize]) -> Option<PointShape> {
    let shape = |count, cols, layout| {
        Some(PointShape {
            count,
            cols,
            layout,
        })
    };
    match *squeezed {
        [n, c] if counts.contains(&n) && (c == 2 || c == 3) => shape(n, c, PointLayout::Rows),
        [c, n] if counts.contains(&n) && (c == 2 || c == 3) => shape(n, c, PointLayout::Transposed),
        [len] => counts.iter().find_map(|&n| {
            [2, 3]
                .into_iter()
                .find(|&c| n * c == len)
                .and_then(|c| shape(n, c, PointLayout::Flat))
        }),
        _ => None,
    }
}

/// The landmark count.
pub(crate) const LANDMARK_COUNTS: &[usize] = &[68];
/// The mesh point counts (MediaPipe with and without the iris points).
pub(crate) const MESH_COUNTS: &[usize] = &[478, 468];

impl PointShape {
    /// How a stored `shape` was read, when not as stored: `"(2, 68) read
    /// transposed as (68, 2)"`, `"(136,) read as reshape(68, 2): x0, y0, x1, y1, …"`.
    pub fn reading(&self, shape: &[usize]) -> Option<String> {
        let stored = shape_text(shape);
        let rows = format!("({}, {})", self.count, self.cols);
        match self.layout {
            PointLayout::Rows => None,
            PointLayout::Transposed => Some(format!("{stored} read transposed as {rows}")),
            PointLayout::Flat => Some(format!(
                "{stored} read as numpy's reshape{rows}: x0, y0, {}x1, …",
                if self.cols == 3 { "z0, " } else { "" }
            )),
        }
    }
}

/// `(68, 2)`, `(136,)`, `()`: a shape as numpy prints it.
pub(crate) fn shape_text(shape: &[usize]) -> String {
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

impl Schema {
    /// The key one file's arrays hold for `role`: the schema's `key` when the file
    /// has it, else the file's [`KeyAlternate`] for the role, else `key` (whose
    /// absence the reader then reports).
    pub(crate) fn key_in<'a>(
        &'a self,
        arrays: &[NpyArray],
        role: KeyRole,
        key: &'a str,
    ) -> &'a str {
        key_held(
            &self.alternates,
            |k| arrays.iter().any(|a| a.name == k),
            role,
            key,
        )
    }

    /// The npz keys this schema reads (landmarks, mesh, box, angles, and their
    /// alternates): the only arrays whose values are decoded when an annotation is read.
    pub fn keys(&self) -> Vec<&str> {
        let mut keys: Vec<&str> = vec![self.landmarks.as_str()];
        keys.extend(self.alternates.iter().map(|alt| alt.key.as_str()));
        keys.extend(self.mesh.as_deref());
        keys.extend(self.bbox.as_deref());
        match &self.angles {
            Some(AngleSource::Named { pitch, yaw, roll }) => {
                keys.extend([pitch.as_str(), yaw.as_str(), roll.as_str()])
            }
            Some(AngleSource::Vector { key, .. }) => keys.push(key),
            None => {}
        }
        keys
    }
}

/// Explicit choices that take precedence over detection. Every field is optional;
/// loadable from a JSON schema file (see `docs/format.md`).
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SchemaOverrides {
    /// Landmarks key.
    pub landmarks: Option<String>,
    /// Mesh key.
    pub mesh: Option<String>,
    /// Bbox key.
    pub bbox: Option<String>,
    /// Bbox layout.
    pub bbox_format: Option<BBoxFormat>,
    /// Key of a 3-vector of angles.
    pub angles: Option<String>,
    /// Axis order of that vector, e.g. `["yaw", "pitch", "roll"]`.
    pub angle_order: Option<[Axis; 3]>,
    /// Pitch scalar key.
    pub pitch: Option<String>,
    /// Yaw scalar key.
    pub yaw: Option<String>,
    /// Roll scalar key.
    pub roll: Option<String>,
    /// The unit of the stored angles.
    pub angle_unit: Option<AngleUnit>,
    /// How the landmark and mesh x, y are stored.
    pub landmark_units: Option<LandmarkUnits>,
}

impl SchemaOverrides {
    /// Reads overrides from a JSON file's text.
    pub fn from_json(path: &str, text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|source| {
            crate::error::ConfigError::Schema {
                path: path.to_string(),
                source,
            }
            .into()
        })
    }

    /// Fills every field left empty here from `other`.
    pub fn or(self, other: SchemaOverrides) -> SchemaOverrides {
        SchemaOverrides {
            landmarks: self.landmarks.or(other.landmarks),
            mesh: self.mesh.or(other.mesh),
            bbox: self.bbox.or(other.bbox),
            bbox_format: self.bbox_format.or(other.bbox_format),
            angles: self.angles.or(other.angles),
            angle_order: self.angle_order.or(other.angle_order),
            pitch: self.pitch.or(other.pitch),
            yaw: self.yaw.or(other.yaw),
            roll: self.roll.or(other.roll),
            angle_unit: self.angle_unit.or(other.angle_unit),
            landmark_units: self.landmark_units.or(other.landmark_units),
        }
    }
}

/// The axis a scalar key names, if any: `pitch`, `Yaw_deg`, `final_roll`…
pub(crate) fn axis_of_key(key: &str) -> Option<Axis> {
    let k = normalise_key(key);
    Axis::ALL.into_iter().find(|a| {
        let n = a.name();
        k == n
            || (k.contains(n)
                && !k.contains("raw")
                && !k.contains("pnp")
                && !k.contains("auto")
                && !k.contains("init"))
    })
}

fn exact_axis(key: &str) -> Option<Axis> {
    let k = normalise_key(key);
    Axis::ALL.into_iter().find(|a| k == a.name())
}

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

/// The string keys a Python script reads from a loaded npz, in first-seen order:
/// `data['k']`, `npz["k"]`, `f['k']` and `x.get('k')`. When the script binds
/// names to `np.load(…)` (`data = np.load(p)`, `with np.load(p) as f:`), only
/// reads from those names count; otherwise every such read does. The text is
/// only scanned (comments skipped), never run.
pub(crate) fn demo_script_keys(text: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().map(strip_comment).collect();
    let mut bound: Vec<&str> = Vec::new();
    for line in &lines {
        let Some(at) = line.find("load(") else {
            continue;
        };
        let t = line.trim_start();
        if t.starts_with("with ") {
            if let Some((_, after)) = line[at..].split_once(" as ") {
                let name = ident_prefix(after.trim_start());
                if !name.is_empty() {
                    bound.push(name);
                }
            }
        } else if let Some(eq) = line[..at].rfind('=') {
            let before = &line[..eq];
            if !before.ends_with(['=', '!', '<', '>']) && !line[eq + 1..at].contains('=') {
                let name = ident_suffix(before.trim_end());
                if !name.is_empty() {
                    bound.push(name);
                }
            }
        }
    }
    let mut out: Vec<String> = Vec::new();
    for line in &lines {
        for (receiver, key) in subscripts(line) {
            if (bound.is_empty() || bound.contains(&receiver)) && !out.iter().any(|k| k == key) {
                out.push(key.to_string());
            }
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

fn ident_prefix(s: &str) -> &str {
    let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
    &s[..end]
}

fn ident_suffix(s: &str) -> &str {
    let start = s
        .char_indices()
        .rev()
        .find(|&(_, c)| !is_ident(c))
        .map_or(0, |(i, c)| i + c.len_utf8());
    &s[start..]
}

/// The line up to a `#` that is not inside a string literal.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return &line[..i],
            (None, '\'' | '"') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

/// A string literal at the start of `s` (after spaces): its text and the rest.
fn literal(s: &str) -> Option<(&str, &str)> {
    let s = s.trim_start();
    let q = s.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let body = &s[1..];
    let end = body.find(q)?;
    let key = &body[..end];
    (!key.is_empty() && !key.contains('\\')).then(|| (key, body[end + 1..].trim_start()))
}

/// `(receiver, key)` for every `receiver['key']` and `receiver.get('key'…` on a line.
fn subscripts(line: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    for (i, _) in line.match_indices('[') {
        let receiver = ident_suffix(&line[..i]);
        if let (false, Some((key, rest))) = (receiver.is_empty(), literal(&line[i + 1..])) {
            if rest.starts_with(']') {
                out.push((receiver, key));
            }
        }
    }
    for (i, m) in line.match_indices(".get(") {
        let receiver = ident_suffix(&line[..i]);
        if let (false, Some((key, rest))) = (receiver.is_empty(), literal(&line[i + m.len()..])) {
            if rest.starts_with([',', ')']) {
                out.push((receiver, key));
            }
        }
    }
    out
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
    fn key_normalisation() {
        assert_eq!(normalise_key("Face_BBox"), "facebbox");
        assert!(is_alias("LMK-68", LANDMARK_ALIASES));
        assert_eq!(axis_of_key("Yaw_deg"), Some(Axis::Yaw));
        assert_eq!(axis_of_key("pitch_pnp"), None);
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

    #[test]
    fn demo_script_keys_are_scanned_not_run() {
        let text = r#"
import numpy as np
cfg = {"path": "x"}
print(cfg['path'])            # not a loaded npz
data = np.load(p)
lm = data['lm'] ; box = data[ "box" ]
pose = data.get('pose', None)
# data['commented']
with np.load(q) as f:
    r = f["roll"]
    k = f[key]
"#;
        assert_eq!(demo_script_keys(text), ["lm", "box", "pose", "roll"]);
        // No np.load binding: every literal subscript counts.
        assert_eq!(demo_script_keys("x = d['a'] + e.get(\"b\")"), ["a", "b"]);
        assert!(demo_script_keys("print('hello [x]')").is_empty());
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
}
