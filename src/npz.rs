//! Reading `.npz` archives array by array, without assuming key names or dtypes.
//!
//! Every array's header is parsed first (ndarray-npy's header parser) and its
//! declared size is checked against the bytes present before anything is
//! allocated, so an absurd shape fails fast.

use std::io::{Cursor, Read};

use ndarray::ArrayD;
use ndarray_npy::npy::header::Header;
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

/// Converts the raw data bytes of a numeric array to f64, in storage order.
fn decode_raw(data: &[u8], descr: &str) -> std::result::Result<Vec<f64>, String> {
    let big = descr.starts_with('>');
    let code = descr.trim_start_matches(['<', '>', '|', '=']);
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            data.chunks_exact($n)
                .map(|c| {
                    let mut b = [0u8; $n];
                    b.copy_from_slice(c);
                    (if big {
                        <$t>::from_be_bytes(b)
                    } else {
                        <$t>::from_le_bytes(b)
                    }) as f64
                })
                .collect()
        };
    }
    Ok(match code {
        "f8" => conv!(f64, 8),
        "f4" => conv!(f32, 4),
        "i8" => conv!(i64, 8),
        "u8" => conv!(u64, 8),
        "i4" => conv!(i32, 4),
        "u4" => conv!(u32, 4),
        "i2" => conv!(i16, 2),
        "u2" => conv!(u16, 2),
        "i1" | "b" => data.iter().map(|&v| f64::from(v as i8)).collect(),
        "u1" | "B" => data.iter().map(|&v| f64::from(v)).collect(),
        "b1" => data.iter().map(|&v| f64::from(u8::from(v != 0))).collect(),
        _ => return Err(format!("unsupported dtype {descr}")),
    })
}

/// A parsed `.npy` header.
struct RawHeader {
    dtype: String,
    fortran: bool,
    shape: Vec<usize>,
    data_start: usize,
}

/// The header as numpy itself writes it (`{'descr': '<f4', 'fortran_order':
/// False, 'shape': (68, 2), }`), read without a general Python-literal parser.
/// `None` for anything else, which then goes to ndarray-npy's full parser.
fn numpy_written_header(bytes: &[u8]) -> Option<RawHeader> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return None;
    }
    let (len, start): (usize, usize) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return None,
    };
    let text = std::str::from_utf8(bytes.get(start..start.checked_add(len)?)?).ok()?;
    let body = text
        .trim()
        .strip_prefix('{')?
        .trim_end()
        .strip_suffix('}')?;
    let after = |key: &str| body.split_once(key).map(|(_, rest)| rest.trim_start());
    let descr = after("'descr':")?.strip_prefix('\'')?;
    let descr = &descr[..descr.find('\'')?];
    let fortran = match after("'fortran_order':")? {
        r if r.starts_with("False") => false,
        r if r.starts_with("True") => true,
        _ => return None,
    };
    let shape_text = after("'shape':")?.strip_prefix('(')?;
    let shape_text = &shape_text[..shape_text.find(')')?];
    let mut shape = Vec::new();
    for part in shape_text
        .split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
    {
        shape.push(part.parse::<usize>().ok()?);
    }
    Some(RawHeader {
        dtype: descr.to_string(),
        fortran,
        shape,
        data_start: start + len,
    })
}

fn parse_header(bytes: &[u8]) -> std::result::Result<RawHeader, String> {
    if let Some(h) = numpy_written_header(bytes) {
        return Ok(h);
    }
    let mut cur = Cursor::new(bytes);
    let header = Header::from_reader(&mut cur).map_err(|e| format!("bad .npy header: {e}"))?;
    let descr = header.type_descriptor.to_string();
    Ok(RawHeader {
        dtype: descr
            .strip_prefix('\'')
            .and_then(|d| d.strip_suffix('\''))
            .unwrap_or(&descr)
            .to_string(),
        fortran: header.layout.is_fortran(),
        shape: header.shape,
        data_start: cur.position() as usize,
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
    let header = match parse_header(bytes) {
        Ok(h) => h,
        Err(e) => {
            arr.problem = Some(e);
            return arr;
        }
    };
    arr.dtype = header.dtype;
    arr.shape = header.shape;
    arr.fortran_order = header.fortran;
    let Some(itemsize) = numeric_itemsize(&arr.dtype) else {
        arr.problem = Some(unsupported_reason(&arr.dtype));
        return arr;
    };
    let data = &bytes[header.data_start.min(bytes.len())..];
    let data_len = data.len() as u64;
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
        Some(_) => match decode_raw(data, &arr.dtype) {
            Ok(v) if arr.fortran_order && arr.shape.len() > 1 => {
                // Storage order is column-major: reorder to row-major.
                let shape = ndarray::IxDyn(&arr.shape);
                match ArrayD::from_shape_vec(ndarray::ShapeBuilder::f(shape), v) {
                    Ok(a) => arr.values = Some(a.iter().copied().collect()),
                    Err(e) => arr.problem = Some(e.to_string()),
                }
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(header: &str, data: &[u8]) -> Vec<u8> {
        let mut h = header.to_string();
        while !(10 + h.len() + 1).is_multiple_of(64) {
            h.push(' ');
        }
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(h.len() as u16).to_le_bytes());
        out.extend_from_slice(h.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn big_endian_and_fortran_order() {
        let data: Vec<u8> = [1i32, 2, 3, 4, 5, 6]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        let a = read_npy(
            "x",
            &npy(
                "{'descr': '>i4', 'fortran_order': True, 'shape': (2, 3), }",
                &data,
            ),
        );
        assert_eq!(a.problem, None);
        // Column-major storage of [[1, 3, 5], [2, 4, 6]].
        assert_eq!(a.values.unwrap(), [1.0, 3.0, 5.0, 2.0, 4.0, 6.0]);
    }

    #[test]
    fn unusual_header_goes_to_the_full_parser() {
        let data: Vec<u8> = [0.5f64, -2.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        // Keys in another order, double quotes: not numpy's own spelling.
        let bytes = npy(
            "{\"shape\": (2,), \"fortran_order\": False, \"descr\": \"<f8\"}",
            &data,
        );
        assert!(numpy_written_header(&bytes).is_none());
        let a = read_npy("x", &bytes);
        assert_eq!((a.dtype.as_str(), a.shape.as_slice()), ("<f8", &[2][..]));
        assert_eq!(a.values.unwrap(), [0.5, -2.0]);
        // 0-d scalar through the fast path.
        let a = read_npy(
            "s",
            &npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (), }",
                &3.25f64.to_le_bytes(),
            ),
        );
        assert_eq!((a.shape.len(), a.values.unwrap()), (0, vec![3.25]));
    }
}
