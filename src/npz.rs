//! Reading `.npz` archives array by array, without assuming key names or dtypes.
//!
//! Every array's header is parsed first (ndarray-npy's header parser) and its
//! declared size is checked against the bytes present before anything is
//! allocated, so an absurd shape fails fast.

use std::io::{Cursor, Read};

use ndarray::ArrayD;
use ndarray_npy::npy::header::Header;
use ndarray_npy::ReadNpyExt;
use serde::Serialize;

use crate::error::{Error, Result};

/// One array of an `.npz` file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NpyArray {
    /// The key (the entry name without `.npy`).
    pub name: String,
    /// The numpy type descriptor as stored, e.g. `<f4`, `|u1`, `|O`.
    pub dtype: String,
    /// The declared shape; empty for a 0-d scalar.
    pub shape: Vec<usize>,
    /// True when stored in Fortran order.
    pub fortran_order: bool,
    /// The values in C (row-major) order converted to f64; `None` when the dtype is
    /// not numeric (see `problem`).
    #[serde(skip)]
    pub values: Option<Vec<f64>>,
    /// Why the values could not be read, when they could not.
    pub problem: Option<String>,
}

impl NpyArray {
    /// The shape with every axis of length 1 removed.
    pub fn squeezed_shape(&self) -> Vec<usize> {
        self.shape.iter().copied().filter(|&d| d != 1).collect()
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// True for an array with no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `"<f4 (68, 2)"`-style description.
    pub fn describe(&self) -> String {
        let dims: Vec<String> = self.shape.iter().map(|d| d.to_string()).collect();
        let shape = match dims.len() {
            1 => format!("({},)", dims[0]),
            _ => format!("({})", dims.join(", ")),
        };
        format!("{} {}", self.dtype, shape)
    }
}

/// Element size in bytes for the numeric descriptors we can read.
fn numeric_itemsize(descr: &str) -> Option<usize> {
    let code = descr.trim_start_matches(['<', '>', '|', '=']);
    match code {
        "f8" | "i8" | "u8" => Some(8),
        "f4" | "i4" | "u4" => Some(4),
        "i2" | "u2" => Some(2),
        "i1" | "u1" | "b1" | "b" | "B" => Some(1),
        _ => None,
    }
}

fn to_f64<T: Copy + Into<f64>>(a: ArrayD<T>) -> Vec<f64> {
    a.iter().map(|&v| v.into()).collect()
}

fn decode_values(bytes: &[u8], descr: &str) -> std::result::Result<Vec<f64>, String> {
    let code = descr.trim_start_matches(['<', '>', '|', '=']);
    let cur = Cursor::new(bytes);
    let e = |err: ndarray_npy::ReadNpyError| err.to_string();
    Ok(match code {
        "f8" => ArrayD::<f64>::read_npy(cur)
            .map_err(e)?
            .iter()
            .copied()
            .collect(),
        "f4" => to_f64(ArrayD::<f32>::read_npy(cur).map_err(e)?),
        "i8" => ArrayD::<i64>::read_npy(cur)
            .map_err(e)?
            .iter()
            .map(|&v| v as f64)
            .collect(),
        "u8" => ArrayD::<u64>::read_npy(cur)
            .map_err(e)?
            .iter()
            .map(|&v| v as f64)
            .collect(),
        "i4" => to_f64(ArrayD::<i32>::read_npy(cur).map_err(e)?),
        "u4" => to_f64(ArrayD::<u32>::read_npy(cur).map_err(e)?),
        "i2" => to_f64(ArrayD::<i16>::read_npy(cur).map_err(e)?),
        "u2" => to_f64(ArrayD::<u16>::read_npy(cur).map_err(e)?),
        "i1" | "b" => to_f64(ArrayD::<i8>::read_npy(cur).map_err(e)?),
        "u1" | "B" => to_f64(ArrayD::<u8>::read_npy(cur).map_err(e)?),
        "b1" => ArrayD::<bool>::read_npy(cur)
            .map_err(e)?
            .iter()
            .map(|&v| f64::from(u8::from(v)))
            .collect(),
        _ => return Err(format!("unsupported dtype {descr}")),
    })
}

fn unsupported_reason(descr: &str) -> String {
    let code = descr.trim_start_matches(['<', '>', '|', '=']);
    match code.chars().next() {
        Some('O') => {
            "object array (needs Python's pickle; re-save it with allow_pickle=False)".into()
        }
        Some('U') | Some('S') => format!("string array ({descr}): not numeric"),
        Some('c') => format!("complex array ({descr}): not supported"),
        Some('f') if code == "f2" => "float16 array: not supported".into(),
        _ => format!("unsupported dtype {descr}"),
    }
}

/// Parses one `.npy` payload (header + data). Problems are recorded in the
/// returned array's `problem`, never raised: one bad key does not hide the others.
pub fn read_npy(name: &str, bytes: &[u8]) -> NpyArray {
    let mut arr = NpyArray {
        name: name.to_string(),
        dtype: "?".into(),
        shape: Vec::new(),
        fortran_order: false,
        values: None,
        problem: None,
    };
    let mut cur = Cursor::new(bytes);
    let header = match Header::from_reader(&mut cur) {
        Ok(h) => h,
        Err(e) => {
            arr.problem = Some(format!("bad .npy header: {e}"));
            return arr;
        }
    };
    let descr = header.type_descriptor.to_string();
    arr.dtype = descr
        .strip_prefix('\'')
        .and_then(|d| d.strip_suffix('\''))
        .unwrap_or(&descr)
        .to_string();
    arr.shape = header.shape.clone();
    arr.fortran_order = header.layout.is_fortran();
    let Some(itemsize) = numeric_itemsize(&arr.dtype) else {
        arr.problem = Some(unsupported_reason(&arr.dtype));
        return arr;
    };
    let data_len = bytes.len() as u64 - cur.position();
    let needed = arr
        .shape
        .iter()
        .try_fold(itemsize as u64, |acc, &d| acc.checked_mul(d as u64));
    match needed {
        None => {
            arr.problem = Some(format!("declared shape {:?} overflows", arr.shape));
        }
        Some(n) if n != data_len => {
            arr.problem = Some(format!(
                "declared shape {:?} of {} needs {n} data bytes but {data_len} are present{}",
                arr.shape,
                arr.dtype,
                if n > data_len { " (truncated?)" } else { "" }
            ));
        }
        Some(_) => match decode_values(bytes, &arr.dtype) {
            Ok(v) => arr.values = Some(v),
            Err(e) => arr.problem = Some(e),
        },
    }
    arr
}

/// Reads every array of an `.npz` archive held in memory. `path` names the file
/// in errors; `limit` bounds each array's declared size.
pub fn read_npz(path: &str, bytes: &[u8], limit: u64) -> Result<Vec<NpyArray>> {
    let bad = |message: String| Error::Npz {
        path: path.to_string(),
        message,
    };
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes))
        .map_err(|e| bad(format!("not an npz (zip) archive: {e}")))?;
    let mut out = Vec::with_capacity(zip.len());
    for i in 0..zip.len() {
        let mut f = zip
            .by_index(i)
            .map_err(|e| bad(format!("entry #{i}: {e}")))?;
        if f.is_dir() {
            continue;
        }
        let entry = String::from_utf8_lossy(f.name_raw()).into_owned();
        let name = entry.strip_suffix(".npy").unwrap_or(&entry).to_string();
        if f.size() > limit {
            return Err(bad(format!(
                "array {name:?} declares {} bytes, more than the limit of {limit}",
                f.size()
            )));
        }
        let mut data = Vec::with_capacity(f.size() as usize);
        (&mut f)
            .take(limit.saturating_add(1))
            .read_to_end(&mut data)
            .map_err(|e| bad(format!("array {name:?}: {e}")))?;
        out.push(read_npy(&name, &data));
    }
    if out.is_empty() {
        return Err(bad("the archive holds no arrays".into()));
    }
    Ok(out)
}
