//! Explicit choices that take precedence over detection: the CLI's flags, the
//! Python keywords, a JSON schema file.

use serde::{Deserialize, Serialize};

use super::{AngleUnit, BBoxFormat, LandmarkUnits};
use crate::error::Result;
use crate::vocab::pose::Axis;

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
