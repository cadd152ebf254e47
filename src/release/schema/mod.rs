//! Which `.npz` key holds what: detection by documented aliases and array shapes,
//! explicit overrides, and an error that lists every key found when detection fails.
//!
//! See `docs/format.md` for the rules.
//!
//! - this file: the schema (which key holds what) and what a command needs of it;
//! - [`aliases`]: the documented names of each role, and how keys compare;
//! - [`points`]: how a points array's shape reads as rows of coordinates;
//! - [`detect`]: detection from shapes and names, one file or a release's key sets;
//! - [`overrides`]: the explicit choices (flags, a schema file) that come first;
//! - [`demo_py`]: the keys a release's Python demo reads, scanned, never run.

mod aliases;
mod demo_py;
mod detect;
mod overrides;
mod points;

pub(crate) use self::aliases::*;
pub(crate) use self::demo_py::demo_script_keys;
pub(crate) use self::detect::*;
pub use self::detect::{classify, describe_keys, detect};
pub use self::overrides::SchemaOverrides;
pub(crate) use self::points::*;

use serde::Serialize;

use crate::release::npz::NpyArray;
use crate::vocab::pose::Axis;
pub use crate::vocab::{AngleUnit, BBoxFormat, KeyRole, LandmarkUnits};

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
