//! Encodes one head's annotation as an `.npz` file, in one of a few key layouts.

use std::io::Cursor;

use ndarray::{arr0, Array1, Array2};
use ndarray_npy::NpzWriter;
use serde::{Deserialize, Serialize};
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

use super::head::Head;
use super::writer::fixed_time;
use crate::error::{Error, Result};

/// Which key names, dtypes and shapes the `.npz` files use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum NpzVariant {
    /// `landmarks_68` (68,2) float32 pixels, `mesh_478` (478,3) float32,
    /// `bbox` (4,) int32 `[x1,y1,x2,y2]`, `pitch`, `yaw`, `roll` 0-d float64.
    #[default]
    Default,
    /// `lmk68` (68,3) float64 (x, y, relative depth), `face_mesh` (468,3) float64,
    /// `face_box` (4,) float64 `[x,y,w,h]`, `euler` (3,) float32 `[pitch,yaw,roll]`.
    Compact,
    /// `landmarks` (68,2) float64, `mesh` (478,3) float64, `box` (4,) float32
    /// `[x1,y1,x2,y2]`, `pose` (3,) float64 `[pitch,yaw,roll]`.
    Plain,
}

impl NpzVariant {
    /// All variants.
    pub const ALL: [NpzVariant; 3] = [NpzVariant::Default, NpzVariant::Compact, NpzVariant::Plain];

    /// The variant's name as used on the command line and in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            NpzVariant::Default => "default",
            NpzVariant::Compact => "compact",
            NpzVariant::Plain => "plain",
        }
    }
}

fn npz_err(name: &str, e: impl std::fmt::Display) -> Error {
    Error::Npz {
        path: name.to_string(),
        message: format!("writing failed: {e}"),
    }
}

/// Encodes `head` as npz bytes. `mesh` includes the dense mesh; `compressed` deflates the arrays.
pub fn encode(
    head: &Head,
    variant: NpzVariant,
    mesh: bool,
    compressed: bool,
    name: &str,
) -> Result<Vec<u8>> {
    let method = if compressed {
        CompressionMethod::Deflated
    } else {
        CompressionMethod::Stored
    };
    let options = SimpleFileOptions::default()
        .compression_method(method)
        .last_modified_time(fixed_time());
    let mut npz = NpzWriter::new_with_options(Cursor::new(Vec::new()), options);
    let e = |err| npz_err(name, err);
    let lm = &head.landmarks;
    let b = head.bbox;
    let s = head.stored;
    match variant {
        NpzVariant::Default => {
            let l = Array2::from_shape_fn((lm.len(), 2), |(i, j)| lm[i][j] as f32);
            npz.add_array("landmarks_68", &l).map_err(e)?;
            if mesh {
                let m =
                    Array2::from_shape_fn((head.mesh.len(), 3), |(i, j)| head.mesh[i][j] as f32);
                npz.add_array("mesh_478", &m).map_err(e)?;
            }
            npz.add_array("bbox", &Array1::from_vec(b.to_vec()))
                .map_err(e)?;
            npz.add_array("pitch", &arr0(s.pitch)).map_err(e)?;
            npz.add_array("yaw", &arr0(s.yaw)).map_err(e)?;
            npz.add_array("roll", &arr0(s.roll)).map_err(e)?;
        }
        NpzVariant::Compact => {
            let l =
                Array2::from_shape_fn(
                    (lm.len(), 3),
                    |(i, j)| if j < 2 { lm[i][j] } else { head.depth[i] },
                );
            npz.add_array("lmk68", &l).map_err(e)?;
            if mesh {
                let m = Array2::from_shape_fn((468, 3), |(i, j)| head.mesh[i][j]);
                npz.add_array("face_mesh", &m).map_err(e)?;
            }
            let xywh = [b[0], b[1], b[2] - b[0], b[3] - b[1]].map(f64::from);
            npz.add_array("face_box", &Array1::from_vec(xywh.to_vec()))
                .map_err(e)?;
            let euler = Array1::from_vec(vec![s.pitch as f32, s.yaw as f32, s.roll as f32]);
            npz.add_array("euler", &euler).map_err(e)?;
        }
        NpzVariant::Plain => {
            let l = Array2::from_shape_fn((lm.len(), 2), |(i, j)| lm[i][j]);
            npz.add_array("landmarks", &l).map_err(e)?;
            if mesh {
                let m = Array2::from_shape_fn((head.mesh.len(), 3), |(i, j)| head.mesh[i][j]);
                npz.add_array("mesh", &m).map_err(e)?;
            }
            let bx = Array1::from_vec(b.iter().map(|&v| v as f32).collect());
            npz.add_array("box", &bx).map_err(e)?;
            npz.add_array("pose", &Array1::from_vec(s.to_array().to_vec()))
                .map_err(e)?;
        }
    }
    let cursor = npz.finish().map_err(e)?;
    Ok(cursor.into_inner())
}
