//! Reading `.npz` archives array by array, without assuming key names or dtypes.
//!
//! Every array's header is parsed first and its declared size is checked against the
//! bytes present before anything is allocated, so an absurd shape fails fast. The
//! headers numpy writes (`{'descr': '<f4', 'fortran_order': False, 'shape': (68, 2), }`)
//! and C-ordered numeric data are read by a small direct parser ([`parse_header`]);
//! anything else goes through ndarray-npy's general (and much slower) parser.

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

/// A `.npy` header as numpy writes it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NpyHeader<'a> {
    /// The type descriptor, e.g. `<f4`.
    pub descr: &'a str,
    /// Fortran (column-major) order.
    pub fortran_order: bool,
    /// The shape; empty for a scalar.
    pub shape: Vec<usize>,
    /// Where the data starts.
    pub data_offset: usize,
}

/// Parses the header of a `.npy` payload written the way numpy writes it: the magic,
/// version 1, 2 or 3, and a dict of exactly `descr` (a plain type string),
/// `fortran_order` and `shape` in any order. `None` for anything else (a structured
/// dtype, an odd literal, a malformed header), which the general parser then handles.
pub fn parse_header(bytes: &[u8]) -> Option<NpyHeader<'_>> {
    let rest = bytes.strip_prefix(b"\x93NUMPY")?;
    let (len, start): (usize, usize) = match rest.first()? {
        1 => (
            u16::from_le_bytes([*rest.get(2)?, *rest.get(3)?]) as usize,
            10,
        ),
        2 | 3 => (
            u32::from_le_bytes([*rest.get(2)?, *rest.get(3)?, *rest.get(4)?, *rest.get(5)?])
                as usize,
            12,
        ),
        _ => return None,
    };
    let end = start.checked_add(len)?;
    let text = std::str::from_utf8(bytes.get(start..end)?).ok()?;
    let mut p = Lit { s: text.trim() };
    p.eat('{')?;
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    loop {
        if p.eat('}').is_some() {
            break;
        }
        let key = p.string()?;
        p.eat(':')?;
        match key {
            "descr" => descr = Some(p.string()?),
            "fortran_order" => fortran = Some(p.boolean()?),
            "shape" => shape = Some(p.tuple()?),
            _ => return None,
        }
        if p.eat(',').is_none() {
            p.eat('}')?;
            break;
        }
    }
    if !p.s.is_empty() {
        return None;
    }
    Some(NpyHeader {
        descr: descr?,
        fortran_order: fortran?,
        shape: shape?,
        data_offset: end,
    })
}

/// A cursor over a Python literal.
struct Lit<'a> {
    s: &'a str,
}

impl<'a> Lit<'a> {
    fn eat(&mut self, c: char) -> Option<()> {
        self.s = self.s.trim_start().strip_prefix(c)?;
        Some(())
    }

    fn string(&mut self) -> Option<&'a str> {
        let s = self.s.trim_start();
        let q = s.chars().next().filter(|c| *c == '\'' || *c == '"')?;
        let body = &s[1..];
        let close = body.find(q)?;
        let out = &body[..close];
        if out.contains('\\') {
            return None;
        }
        self.s = &body[close + 1..];
        Some(out)
    }

    fn boolean(&mut self) -> Option<bool> {
        let s = self.s.trim_start();
        for (word, v) in [("True", true), ("False", false)] {
            if let Some(rest) = s.strip_prefix(word) {
                self.s = rest;
                return Some(v);
            }
        }
        None
    }

    fn tuple(&mut self) -> Option<Vec<usize>> {
        self.eat('(')?;
        let mut out = Vec::new();
        loop {
            if self.eat(')').is_some() {
                return Some(out);
            }
            let s = self.s.trim_start();
            let digits = s.bytes().take_while(u8::is_ascii_digit).count();
            if digits == 0 {
                return None;
            }
            out.push(s[..digits].parse().ok()?);
            self.s = &s[digits..];
            if self.eat(',').is_none() {
                self.eat(')')?;
                return Some(out);
            }
        }
    }
}

/// Decodes C-ordered data of a plain numeric descriptor straight from the bytes;
/// `None` for what only the general path reads (bool, odd byte orders).
fn direct_values(descr: &str, data: &[u8]) -> Option<Vec<f64>> {
    let (order, code) = match descr.as_bytes().first()? {
        b'<' => ('<', &descr[1..]),
        b'>' => ('>', &descr[1..]),
        b'|' | b'=' => ('=', &descr[1..]),
        _ => ('=', descr),
    };
    macro_rules! read {
        ($t:ty, $n:expr) => {
            Some(
                data.chunks_exact($n)
                    .map(|c| {
                        let mut b = [0u8; $n];
                        b.copy_from_slice(c);
                        (match order {
                            '<' => <$t>::from_le_bytes(b),
                            '>' => <$t>::from_be_bytes(b),
                            _ => <$t>::from_ne_bytes(b),
                        }) as f64
                    })
                    .collect(),
            )
        };
    }
    match code {
        "f8" => read!(f64, 8),
        "f4" => read!(f32, 4),
        "i8" => read!(i64, 8),
        "u8" => read!(u64, 8),
        "i4" => read!(i32, 4),
        "u4" => read!(u32, 4),
        "i2" => read!(i16, 2),
        "u2" => read!(u16, 2),
        "i1" | "b" => read!(i8, 1),
        "u1" | "B" => read!(u8, 1),
        _ => None,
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
    let (descr, fortran, shape, offset) = match parse_header(bytes) {
        Some(h) => (h.descr.to_string(), h.fortran_order, h.shape, h.data_offset),
        None => {
            let mut cur = Cursor::new(bytes);
            let header = match Header::from_reader(&mut cur) {
                Ok(h) => h,
                Err(e) => {
                    arr.problem = Some(format!("bad .npy header: {e}"));
                    return arr;
                }
            };
            let descr = header.type_descriptor.to_string();
            let descr = descr
                .strip_prefix('\'')
                .and_then(|d| d.strip_suffix('\''))
                .unwrap_or(&descr)
                .to_string();
            (
                descr,
                header.layout.is_fortran(),
                header.shape.clone(),
                cur.position() as usize,
            )
        }
    };
    arr.dtype = descr;
    arr.shape = shape;
    arr.fortran_order = fortran;
    let Some(itemsize) = numeric_itemsize(&arr.dtype) else {
        arr.problem = Some(unsupported_reason(&arr.dtype));
        return arr;
    };
    let data_len = bytes.len().saturating_sub(offset) as u64;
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
        Some(_) => {
            let direct = if arr.fortran_order {
                None
            } else {
                direct_values(&arr.dtype, &bytes[offset..])
            };
            match direct
                .map(Ok)
                .unwrap_or_else(|| decode_values(bytes, &arr.dtype))
            {
                Ok(v) => arr.values = Some(v),
                Err(e) => arr.problem = Some(e),
            }
        }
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
            .take(limit + 1)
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
    use ndarray::{Array, IxDyn};
    use ndarray_npy::WriteNpyExt;

    fn npy<T: ndarray_npy::WritableElement + Copy>(a: &ArrayD<T>) -> Vec<u8> {
        let mut out = Vec::new();
        a.write_npy(&mut out).unwrap();
        out
    }

    /// A version-1 payload with a hand-written header dict.
    fn payload(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut h = dict.to_string();
        while !(10 + h.len() + 1).is_multiple_of(64) {
            h.push(' ');
        }
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((h.len() as u16).to_le_bytes());
        out.extend(h.as_bytes());
        out.extend(data);
        out
    }

    #[test]
    fn direct_reading_matches_ndarray_npy_for_every_numeric_dtype() {
        let shapes: [&[usize]; 4] = [&[], &[3], &[2, 3], &[68, 2]];
        for shape in shapes {
            let n: usize = shape.iter().product();
            let vals: Vec<f64> = (0..n).map(|i| i as f64 * 1.5 - 7.0).collect();
            let check = |bytes: Vec<u8>, descr: &str, want: Vec<f64>| {
                let h = parse_header(&bytes).expect("numpy-style header");
                assert_eq!(h.descr, descr);
                assert_eq!(h.shape, shape);
                assert!(!h.fortran_order);
                let a = read_npy("k", &bytes);
                assert_eq!(a.problem, None);
                assert_eq!(a.dtype, descr);
                assert_eq!(a.shape, shape);
                assert_eq!(a.values.as_deref(), Some(&want[..]), "{descr} {shape:?}");
                assert_eq!(decode_values(&bytes, descr).unwrap(), want);
            };
            let a = Array::from_shape_vec(IxDyn(shape), vals.clone()).unwrap();
            check(npy(&a), "<f8", vals.clone());
            let f32s = a.mapv(|v| v as f32);
            check(npy(&f32s), "<f4", vals.clone());
            // Integers, each within its type's range, so every value survives the cast.
            let ints = a.mapv(|v| (v * 2.0) as i64);
            macro_rules! int {
                ($t:ty, $descr:expr, $src:expr) => {{
                    let narrow = $src.mapv(|v| v as $t);
                    let want: Vec<f64> = narrow.iter().map(|&v| v as f64).collect();
                    check(npy(&narrow), $descr, want);
                }};
            }
            int!(i64, "<i8", ints);
            int!(i32, "<i4", ints);
            int!(i16, "<i2", ints);
            int!(i8, "|i1", ints.mapv(|v| v % 100));
            let uns = a.mapv(|v| (v + 7.0) as u64);
            int!(u64, "<u8", uns);
            int!(u32, "<u4", uns);
            int!(u16, "<u2", uns);
            int!(u8, "|u1", uns.mapv(|v| v % 200));
        }
    }

    #[test]
    fn big_endian_fortran_and_bool() {
        let mut data = Vec::new();
        for v in [1.5f64, -2.0, 1e300] {
            data.extend(v.to_be_bytes());
        }
        let b = payload(
            "{\"shape\":(3,),\"fortran_order\":False,\"descr\":\">f8\"}",
            &data,
        );
        let a = read_npy("be", &b);
        assert_eq!(a.values, Some(vec![1.5, -2.0, 1e300]));
        assert_eq!(decode_values(&b, ">f8").unwrap(), vec![1.5, -2.0, 1e300]);
        // Column-major (2, 3): stored 0 3 1 4 2 5 for the C-order 0 1 2 3 4 5.
        let c = Array::from_shape_vec(IxDyn(&[3, 2]), vec![0.0f64, 3.0, 1.0, 4.0, 2.0, 5.0])
            .unwrap()
            .reversed_axes();
        let bytes = npy(&c);
        assert!(parse_header(&bytes).unwrap().fortran_order);
        let a = read_npy("f", &bytes);
        assert_eq!(a.shape, vec![2, 3]);
        assert_eq!(a.values, Some(vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]));
        let bools = Array::from_shape_vec(IxDyn(&[3]), vec![true, false, true]).unwrap();
        assert_eq!(
            read_npy("b", &npy(&bools)).values,
            Some(vec![1.0, 0.0, 1.0])
        );
    }

    #[test]
    fn odd_headers_fall_back_or_fail_softly() {
        // A structured dtype: not for the direct parser, and not numeric.
        let b = payload(
            "{'descr': [('x', '<f4'), ('y', '<f4')], 'fortran_order': False, 'shape': (2,), }",
            &[0u8; 16],
        );
        assert_eq!(parse_header(&b), None);
        let a = read_npy("s", &b);
        assert!(a.values.is_none() && a.problem.is_some(), "{a:?}");
        for bad in [
            b"garbage".to_vec(),
            payload("{'descr': '<f8', 'shape': (2,), }", &[0u8; 16]),
            payload(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)",
                &[0u8; 16],
            ),
            payload(
                "{'descr': '<f8', 'fortran_order': Maybe, 'shape': (2,), }",
                &[0u8; 16],
            ),
            payload(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (-2,), }",
                &[0u8; 16],
            ),
        ] {
            assert_eq!(parse_header(&bad), None);
            let a = read_npy("bad", &bad);
            assert!(a.values.is_none(), "{a:?}");
            assert!(
                a.problem.as_deref().unwrap_or("").contains("header"),
                "{a:?}"
            );
        }
        // Truncated data is caught before decoding.
        let b = payload(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }",
            &[0u8; 16],
        );
        let a = read_npy("t", &b);
        assert!(a.problem.as_deref().unwrap().contains("truncated"), "{a:?}");
    }
    #[test]
    fn fixture_files_read_the_same_both_ways() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
        let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(root.join("npz"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        let mini = root.join("mini/Bengal-HP_RU/train/npz_train");
        files.extend(
            std::fs::read_dir(mini)
                .unwrap()
                .take(5)
                .map(|e| e.unwrap().path()),
        );
        let mut compared = 0;
        for f in files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "npz"))
        {
            let bytes = std::fs::read(f).unwrap();
            let Ok(mut zip) = zip::ZipArchive::new(Cursor::new(&bytes[..])) else {
                continue;
            };
            for i in 0..zip.len() {
                let mut data = Vec::new();
                zip.by_index(i).unwrap().read_to_end(&mut data).unwrap();
                let a = read_npy("x", &data);
                let Ok(h) = Header::from_reader(&mut Cursor::new(&data[..])) else {
                    assert!(a.problem.is_some());
                    continue;
                };
                assert_eq!(a.shape, h.shape, "{}", f.display());
                assert_eq!(a.fortran_order, h.layout.is_fortran());
                if a.values.is_some() {
                    assert_eq!(a.values, decode_values(&data, &a.dtype).ok());
                    compared += 1;
                }
            }
        }
        assert!(compared >= 20, "{compared}");
    }
}
