//! What `HeadPoseDataset` reads through: crops as NumPy arrays.

use bengal_hp::commands::export::crops::{Crop, CropItem, CropPixels, PixelLayout};
use numpy::ndarray::Array3;
use numpy::PyArray;
use pyo3::prelude::*;

use crate::errors::*;

/// A crop as a NumPy array owning its buffer: `H × W × 3` uint8 or `3 × H × W`
/// float32.
pub(crate) fn crop_array(py: Python<'_>, c: Crop) -> PyResult<Py<PyAny>> {
    let shape_err =
        |e: numpy::ndarray::ShapeError| pyo3::exceptions::PyRuntimeError::new_err(e.to_string());
    Ok(match c.pixels {
        CropPixels::Uint8(px) => {
            let a = Array3::from_shape_vec((c.height, c.width, 3), px).map_err(shape_err)?;
            PyArray::from_owned_array(py, a).into_any().unbind()
        }
        CropPixels::Float32(px) => {
            let a = Array3::from_shape_vec((3, c.height, c.width), px).map_err(shape_err)?;
            PyArray::from_owned_array(py, a).into_any().unbind()
        }
    })
}

/// The pixel layout `mean` and `std` ask for: float32 CHW when both are given.
pub(crate) fn layout_of(mean: Option<[f32; 3]>, std: Option<[f32; 3]>) -> Res<PixelLayout> {
    match (mean, std) {
        (None, None) => Ok(PixelLayout::Uint8),
        (Some(mean), Some(std)) => Ok(PixelLayout::Float32 { mean, std }.checked()?),
        _ => Err(invalid(
            "mean and std: give both (float32 output) or neither (uint8)",
        )),
    }
}

pub(crate) fn item_of(name: &str, bbox: Option<[f64; 4]>, flip: bool) -> CropItem {
    CropItem {
        image: name.to_string(),
        bbox: bbox.map(|[x1, y1, x2, y2]| bengal_hp::BBox { x1, y1, x2, y2 }),
        flip,
    }
}
