//! Reading `.npz` archives array by array, without assuming key names or dtypes.
//!
//! The archive is the `zip` crate's (the central directory is walked once more
//! by hand only to find a member named twice, which the crate's index hides).
//! Every array's header is parsed first, and its declared size is checked
//! against the bytes present before anything is allocated, so an absurd shape
//! fails fast. A header spelled exactly as numpy writes it is read directly;
//! any other spelling goes to ndarray-npy's general parser, which reads a
//! Python literal as numpy does (docs/benchmarks.md, "Who reads an npz": the
//! direct reading is where the survey's speed is).

use std::io::{Cursor, Read};

use ndarray::ArrayD;
use ndarray_npy::npy::header::Header;
use serde::Serialize;

use crate::error::hint::Limit;
use crate::error::{Error, LimitExceeded, Result};
use crate::release::limits::Budget;

/// The largest PPMd model an `.npz` member may ask for (numpy never writes
/// PPMd; the zip crate's decoder allocates and zero-fills the whole model
/// each time a member is opened, up to 256 MiB).
pub(crate) const MAX_NPZ_PPMD_MODEL: u64 = 16 << 20;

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
    /// not numeric (see `problem`), or when only the header was read
    /// ([`read_npz_headers`]; then `problem` is `None`).
    #[serde(skip)]
    pub values: Option<Vec<f64>>,
    /// Why the values could not be read, when they could not.
    pub problem: Option<String>,
}

impl NpyArray {
    /// True when the array's values can be read: a numeric dtype and a declared
    /// shape that matches the data present (whether or not the values were loaded).
    pub fn is_readable(&self) -> bool {
        self.problem.is_none()
    }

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
        "i2" | "u2" | "f2" | "e" => Some(2),
        "i1" | "u1" | "b1" | "b" | "B" => Some(1),
        _ => None,
    }
}

/// A dtype the values of which are not read (strings, objects, complex numbers…).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unsupported dtype {0}")]
struct UnsupportedDtype(String);

/// Converts the raw data bytes of a numeric array to f64, in storage order.
fn decode_raw(data: &[u8], descr: &str) -> std::result::Result<Vec<f64>, UnsupportedDtype> {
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
        // IEEE binary16, widened exactly (every half value is a double).
        "f2" | "e" => data
            .chunks_exact(2)
            .map(|c| {
                let bits = if big {
                    u16::from_be_bytes([c[0], c[1]])
                } else {
                    u16::from_le_bytes([c[0], c[1]])
                };
                half::f16::from_bits(bits).to_f64()
            })
            .collect(),
        "i1" | "b" => data.iter().map(|&v| f64::from(v as i8)).collect(),
        "u1" | "B" => data.iter().map(|&v| f64::from(v)).collect(),
        "b1" => data.iter().map(|&v| f64::from(u8::from(v != 0))).collect(),
        _ => return Err(UnsupportedDtype(descr.to_string())),
    })
}

/// A parsed `.npy` header.
struct RawHeader {
    dtype: String,
    fortran: bool,
    shape: Vec<usize>,
    data_start: usize,
}

/// The header exactly as numpy itself writes it (`{'descr': '<f4', 'fortran_order':
/// False, 'shape': (68, 2), }`, then spaces and a newline: `numpy.lib.format`'s
/// `_write_array_header`, keys sorted; ndarray-npy writes the same without the
/// last `, `; both end with the newline ndarray-npy requires), read without a
/// general Python-literal parser. `None` for any other spelling (other key
/// order, other quotes, a key twice, another key, a Python 2 `68L`, a version
/// other than 1.0, 2.0 or 3.0), which then goes to ndarray-npy's full parser: a
/// lenient reading could take the first of two `'descr'` keys where numpy's
/// `literal_eval` takes the last. The fuzz target `npz_fast_path` holds the two
/// readers to the same answer wherever this one reads.
fn numpy_written_header(bytes: &[u8]) -> Option<RawHeader> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return None;
    }
    // Versions 1.0, 2.0 and 3.0 only, as numpy (and ndarray-npy) read.
    let (len, start): (usize, usize) = match (bytes[6], bytes[7]) {
        (1, 0) => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        (2 | 3, 0) if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return None,
    };
    let text = std::str::from_utf8(bytes.get(start..start.checked_add(len)?)?).ok()?;
    // The dict, padded with spaces, and a newline last (ndarray-npy refuses a
    // header without it).
    let rest = text
        .strip_suffix('\n')?
        .trim_end_matches(' ')
        .strip_prefix("{'descr': '")?;
    let (descr, rest) = rest.split_once('\'')?;
    if descr.is_empty()
        || !descr
            .bytes()
            .all(|c| c.is_ascii_alphanumeric() || b"<>|=".contains(&c))
    {
        return None;
    }
    let rest = rest.strip_prefix(", 'fortran_order': ")?;
    let (fortran, rest) = if let Some(r) = rest.strip_prefix("False") {
        (false, r)
    } else {
        (true, rest.strip_prefix("True")?)
    };
    let (shape_text, rest) = rest.strip_prefix(", 'shape': (")?.split_once(')')?;
    // numpy ends with `, }`; ndarray-npy's writer (and `bengal-hp synth`) with `}`.
    if rest != ", }" && rest != "}" {
        return None;
    }
    // Python's repr of a tuple: `()`, `(68,)`, `(68, 2)`.
    let parts: Vec<&str> = match shape_text.strip_suffix(',') {
        Some(one) => vec![one],
        None if shape_text.is_empty() => Vec::new(),
        None => shape_text.split(", ").collect(),
    };
    if parts.len() == 1 && !shape_text.ends_with(',') {
        return None;
    }
    let mut shape = Vec::with_capacity(parts.len());
    for part in parts {
        // Plain decimal, as repr writes it (no sign, no leading zero).
        let plain = !part.is_empty()
            && part.bytes().all(|c| c.is_ascii_digit())
            && (part == "0" || !part.starts_with('0'));
        if !plain {
            return None;
        }
        shape.push(part.parse::<usize>().ok()?);
    }
    Some(RawHeader {
        dtype: descr.to_string(),
        fortran,
        shape,
        data_start: start + len,
    })
}

/// The header by ndarray-npy's full parser (any Python-literal spelling).
fn full_header(
    bytes: &[u8],
) -> std::result::Result<RawHeader, ndarray_npy::npy::header::ReadHeaderError> {
    let mut cur = Cursor::new(bytes);
    let header = Header::from_reader(&mut cur)?;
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

/// One reading of an `.npy` header: type descriptor, Fortran order, shape, and
/// where the data starts.
pub type HeaderReading = (String, bool, Vec<usize>, usize);

/// An `.npy` payload's header as the reader of numpy's own spelling reads it,
/// and as ndarray-npy's full parser does (`None` where a reader declines or
/// fails). Neither is asked, as in [`read_npy`], when the header is refused
/// before parsing (its declared length runs past `bytes`, it is longer than
/// numpy reads, or its brackets nest too deep). For the fuzz target
/// `npz_fast_path`: where the first reads a header, the second must read it the
/// same.
#[doc(hidden)]
pub fn header_readings(bytes: &[u8]) -> (Option<HeaderReading>, Option<HeaderReading>) {
    let reading = |h: RawHeader| (h.dtype, h.fortran, h.shape, h.data_start);
    if header_len_problem(bytes, bytes.len() as u64).is_some() {
        return (None, None);
    }
    let full = header_depth_problem(bytes)
        .is_none()
        .then(|| full_header(bytes).ok().map(reading))
        .flatten();
    (numpy_written_header(bytes).map(reading), full)
}

fn unsupported_reason(descr: &str) -> String {
    let code = descr.trim_start_matches(['<', '>', '|', '=']);
    match code.chars().next() {
        Some('O') => {
            "object array (needs Python's pickle; re-save it with allow_pickle=False)".into()
        }
        Some('U') | Some('S') => format!("string array ({descr}): not numeric"),
        Some('c') => format!("complex array ({descr}): not supported"),
        _ => format!("unsupported dtype {descr}"),
    }
}

/// The header's declared length must fit in the bytes present (`total`, the
/// payload's whole length; `bytes` may be only its start): ndarray-npy
/// allocates that many bytes before reading them, and a version 2/3 header
/// declares its length in 4 bytes (up to 4 GiB), so a 20-byte payload could
/// otherwise make it allocate gigabytes. `None` when the length fits (or the
/// payload is too short or not `.npy` at all: the header parser says why).
fn header_len_problem(bytes: &[u8], total: u64) -> Option<String> {
    let (start, len) = declared_header(bytes)?;
    let present = total.saturating_sub(start as u64);
    if len > present {
        return Some(format!(
            "bad .npy header: it declares {len} header bytes but only {present} follow"
        ));
    }
    (len > MAX_HEADER_LEN).then(|| {
        format!(
            "bad .npy header: it is {len} bytes long, more than the {MAX_HEADER_LEN} numpy reads (np.load's max_header_size); numpy never writes one this long"
        )
    })
}

/// A header whose brackets nest too deep for ndarray-npy's parser (checked
/// after [`header_len_problem`], only where the direct reader declines).
fn header_depth_problem(bytes: &[u8]) -> Option<String> {
    let (start, len) = declared_header(bytes)?;
    let text = bytes.get(start..start.checked_add(usize::try_from(len).ok()?)?)?;
    let depth = bracket_depth(text);
    (depth > MAX_HEADER_DEPTH).then(|| {
        format!(
            "bad .npy header: its brackets nest {depth} deep, more than the {MAX_HEADER_DEPTH} a numeric array's header needs"
        )
    })
}

/// numpy's `np.load` refuses a header longer than this (its `max_header_size`
/// default since NumPy 1.24), and so does this reader.
const MAX_HEADER_LEN: u64 = 10_000;

/// The deepest bracket nesting handed to ndarray-npy's parser, whose grammar
/// backtracks exponentially in unclosed brackets (found by `npz_fast_path`: a
/// 30-byte header of `{[` ten times took 131 s to refuse, in a release build).
/// A numeric array's header nests 2 deep (the dict, its shape); a structured
/// dtype (refused anyway) a few more.
const MAX_HEADER_DEPTH: usize = 6;

/// How deep the brackets `()[]{}` of a header nest, outside its quoted strings.
fn bracket_depth(text: &[u8]) -> usize {
    let (mut depth, mut deepest) = (0usize, 0usize);
    let mut quote: Option<u8> = None;
    let mut escaped = false;
    for &c in text {
        match quote {
            Some(_) if escaped => escaped = false,
            Some(_) if c == b'\\' => escaped = true,
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None => match c {
                b'\'' | b'"' => quote = Some(c),
                b'(' | b'[' | b'{' => {
                    depth += 1;
                    deepest = deepest.max(depth);
                }
                b')' | b']' | b'}' => depth = depth.saturating_sub(1),
                _ => {}
            },
        }
    }
    deepest
}

/// Where the header dictionary starts and how long it says it is.
fn declared_header(bytes: &[u8]) -> Option<(usize, u64)> {
    if bytes.len() < 10 || !bytes.starts_with(b"\x93NUMPY") {
        return None;
    }
    match bytes[6] {
        1 => Some((10, u64::from(u16::from_le_bytes([bytes[8], bytes[9]])))),
        _ if bytes.len() >= 12 => Some((
            12,
            u64::from(u32::from_le_bytes([
                bytes[8], bytes[9], bytes[10], bytes[11],
            ])),
        )),
        _ => None,
    }
}

/// The header of one `.npy` payload whose first bytes are `bytes` and whose whole
/// length is `total`: name, dtype, shape, order and any problem (unreadable
/// header, unsupported dtype, a shape that does not match the data length).
/// With no problem, also where the data starts.
fn read_header(name: &str, bytes: &[u8], total: u64) -> (NpyArray, Option<usize>) {
    let mut arr = NpyArray {
        name: name.to_string(),
        dtype: "?".into(),
        shape: Vec::new(),
        fortran_order: false,
        values: None,
        problem: None,
    };
    if let Some(problem) = header_len_problem(bytes, total) {
        arr.problem = Some(problem);
        return (arr, None);
    }
    // numpy's own spelling read directly; any other by ndarray-npy's parser,
    // once its brackets are known not to nest too deep for it.
    let header = match numpy_written_header(bytes) {
        Some(h) => h,
        None => {
            if let Some(problem) = header_depth_problem(bytes) {
                arr.problem = Some(problem);
                return (arr, None);
            }
            match full_header(bytes) {
                Ok(h) => h,
                Err(e) => {
                    arr.problem = Some(format!("bad .npy header: {e}"));
                    return (arr, None);
                }
            }
        }
    };
    arr.dtype = header.dtype;
    arr.shape = header.shape;
    arr.fortran_order = header.fortran;
    let Some(itemsize) = numeric_itemsize(&arr.dtype) else {
        arr.problem = Some(unsupported_reason(&arr.dtype));
        return (arr, None);
    };
    let data_len = total.saturating_sub(header.data_start as u64);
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
        Some(_) => return (arr, Some(header.data_start)),
    }
    (arr, None)
}

/// Parses one `.npy` payload (header + data). Problems are recorded in the
/// returned array's `problem`, never raised: one bad key does not hide the others.
pub fn read_npy(name: &str, bytes: &[u8]) -> NpyArray {
    let (arr, start) = read_header(name, bytes, bytes.len() as u64);
    match start {
        Some(start) => with_values(arr, &bytes[start.min(bytes.len())..]),
        None => arr,
    }
}

/// `arr` (a readable header) with its values decoded from `data`.
fn with_values(mut arr: NpyArray, data: &[u8]) -> NpyArray {
    match decode_raw(data, &arr.dtype) {
        Ok(v) if arr.fortran_order && arr.shape.len() > 1 => {
            // Storage order is column-major: reorder to row-major.
            let shape = ndarray::IxDyn(&arr.shape);
            match ArrayD::from_shape_vec(ndarray::ShapeBuilder::f(shape), v) {
                Ok(a) => arr.values = Some(a.iter().copied().collect()),
                Err(e) => arr.problem = Some(e.to_string()),
            }
        }
        Ok(v) => arr.values = Some(v),
        Err(e) => arr.problem = Some(e.to_string()),
    }
    arr
}

/// Reads every array of an `.npz` archive held in memory. `path` names the file
/// in errors; `limit` bounds each array's declared size.
///
/// The values decoded from one file, widened to `f64` (8 bytes a value,
/// whatever the stored type), with the raw bytes of the array being decoded,
/// may total at most `limit` bytes too (at least 16 MiB): a small
/// compressed file holding a huge array of zeros is refused before that array
/// is decoded.
pub fn read_npz(path: &str, bytes: &[u8], limit: u64) -> Result<Vec<NpyArray>> {
    read_npz_with(
        path,
        bytes,
        limit,
        &Budget::unbounded(),
        usize::MAX,
        &|_| true,
    )
}

/// Only the arrays `wanted` accepts decoded, within a run's [`Budget`]: every compressed member's
/// inflation (and PPMd model) is charged to it before the member is opened.
pub(crate) fn read_npz_in(
    path: &str,
    bytes: &[u8],
    limit: u64,
    budget: &Budget,
    wanted: &dyn Fn(&str) -> bool,
) -> Result<Vec<NpyArray>> {
    read_npz_with(path, bytes, limit, budget, usize::MAX, wanted)
}

/// The decoded-size bound of one file is the entry bound, but never under
/// this (a real annotation file decodes to about 13 KB), so that an entry
/// bound set to a file's exact size still lets it be decoded.
const DECODE_FLOOR: u64 = 16 << 20;

/// How much of an array not decoded is kept to read its header (a numpy
/// header is at most a few KiB; a longer one is reported as unreadable).
const HEADER_PREFIX: u64 = 64 * 1024;

/// Like [`read_npz`], but only each array's header is parsed (dtype, shape, and
/// whether the declared shape matches the data length), except for arrays of at
/// most `values_up_to` elements, whose values are read too. The other arrays
/// come back with `values: None` and, when readable, `problem: None`
/// ([`NpyArray::is_readable`]). Detection needs no more than this.
pub fn read_npz_headers(
    path: &str,
    bytes: &[u8],
    limit: u64,
    values_up_to: usize,
) -> Result<Vec<NpyArray>> {
    read_npz_headers_in(path, bytes, limit, &Budget::unbounded(), values_up_to)
}

/// [`read_npz_headers`] within a run's [`Budget`] (see [`read_npz_in`]).
pub(crate) fn read_npz_headers_in(
    path: &str,
    bytes: &[u8],
    limit: u64,
    budget: &Budget,
    values_up_to: usize,
) -> Result<Vec<NpyArray>> {
    read_npz_with(path, bytes, limit, budget, values_up_to, &|_| true)
}

/// The entry names of a zip's central directory, in order (the end record
/// found within its last 64 KiB; no zip64). `None` when it cannot be walked.
fn central_names(b: &[u8]) -> Option<Vec<String>> {
    let from = b.len().saturating_sub(65_535 + 22);
    let eocd = (from..b.len().checked_sub(21)?)
        .rev()
        .find(|&i| b[i..].starts_with(b"PK\x05\x06"))?;
    let total = le16(b, eocd + 10)?;
    let mut at = le32(b, eocd + 16)?;
    let mut out = Vec::with_capacity(total);
    for _ in 0..total {
        if b.get(at..at + 4)? != b"PK\x01\x02" {
            return None;
        }
        let (n, e, c) = (le16(b, at + 28)?, le16(b, at + 30)?, le16(b, at + 32)?);
        out.push(String::from_utf8_lossy(b.get(at + 46..at + 46 + n)?).into_owned());
        at += 46 + n + e + c;
    }
    Some(out)
}

/// The first name met twice, if any.
fn duplicate<'a>(names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut seen = std::collections::HashSet::new();
    names.into_iter().find(|n| !seen.insert(*n))
}

/// The refusal of an archive holding one member twice: NumPy's `np.load`
/// reads the last, a zip reader going by the first would read another array.
fn duplicate_member(path: &str, name: &str) -> Error {
    Error::Npz {
        path: path.to_string(),
        message: format!(
            "it holds the array {} twice (NumPy reads the last, other readers the first: which is meant is ambiguous); re-save it with one",
            crate::vocab::untrusted::escape(name)
        ),
    }
}

fn le16(b: &[u8], at: usize) -> Option<usize> {
    Some(usize::from(u16::from_le_bytes(
        b.get(at..at + 2)?.try_into().ok()?,
    )))
}

fn le32(b: &[u8], at: usize) -> Option<usize> {
    usize::try_from(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?)).ok()
}

fn read_npz_with(
    path: &str,
    bytes: &[u8],
    limit: u64,
    budget: &Budget,
    values_up_to: usize,
    wanted: &dyn Fn(&str) -> bool,
) -> Result<Vec<NpyArray>> {
    let mut decoded: u64 = 0;
    let bad = |message: String| Error::Npz {
        path: path.to_string(),
        message,
    };
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes))
        .map_err(|e| bad(format!("not an npz (zip) archive: {e}")))?;
    if zip.has_duplicate_names() {
        // The zip crate keeps one entry per name: the names are read from
        // the central directory itself.
        let names = central_names(bytes).unwrap_or_default();
        let name = duplicate(names.iter().map(String::as_str)).unwrap_or("?");
        return Err(duplicate_member(
            path,
            name.strip_suffix(".npy").unwrap_or(name),
        ));
    }
    let mut out = Vec::with_capacity(zip.len());
    for i in 0..zip.len() {
        // What opening the member costs is charged before it is opened: its
        // inflation past 4x (only its header's worth for a member not
        // decoded) and a PPMd decoder's model.
        {
            let raw = zip
                .by_index_raw(i)
                .map_err(|e| bad(format!("entry #{i}: {e}")))?;
            if raw.compression() != zip::CompressionMethod::Stored && !raw.is_dir() {
                let entry = String::from_utf8_lossy(raw.name_raw()).into_owned();
                let name = entry.strip_suffix(".npy").unwrap_or(&entry).to_string();
                let (size, packed) = (raw.size(), raw.compressed_size());
                // Its header's worth now; the rest only if its values are read.
                let size = size.min(HEADER_PREFIX);
                let model = crate::release::source::entry_overhead(raw);
                if model > MAX_NPZ_PPMD_MODEL {
                    return Err(bad(format!(
                        "array {name:?} is PPMd-compressed with a {model}-byte model, more than the {MAX_NPZ_PPMD_MODEL} bytes allowed in an .npz (numpy never writes PPMd): re-save it with numpy"
                    )));
                }
                budget.charge_inflate(&format!("{path}: array {name:?}"), size, packed, model)?;
            }
        }
        let mut f = zip
            .by_index(i)
            .map_err(|e| bad(format!("entry #{i}: {e}")))?;
        if f.is_dir() {
            continue;
        }
        let entry = String::from_utf8_lossy(f.name_raw()).into_owned();
        let name = entry.strip_suffix(".npy").unwrap_or(&entry).to_string();
        // The header first. A compressed member whose values are not read (not
        // wanted, or larger than `values_up_to`, or unreadable from its header)
        // is not inflated further (a member of a few hundred bytes may inflate
        // to hundreds of MiB): its declared size stands for its length, and its
        // CRC goes unchecked. A stored one is read through (below).
        let mut data = Vec::with_capacity(f.size().min(HEADER_PREFIX) as usize);
        (&mut f)
            .take(HEADER_PREFIX)
            .read_to_end(&mut data)
            .map_err(|e| bad(format!("array {name:?}: {e}")))?;
        let declared = f.size().max(data.len() as u64);
        let (head, start) = read_header(&name, &data, declared);
        let values = wanted(&name) && start.is_some() && head.len() <= values_up_to;
        if !values {
            if f.compression() == zip::CompressionMethod::Stored {
                // A stored member costs no inflation (its bytes are in the
                // archive): it is read through so that the zip crate checks its
                // CRC, as in a full read.
                std::io::copy(&mut f, &mut std::io::sink())
                    .map_err(|e| bad(format!("array {name:?}: {e}")))?;
            }
            out.push(head);
            continue;
        }
        if f.size() > limit {
            return Err(LimitExceeded::new(
                Limit::EntryBytes,
                path,
                format!("array {name:?} declares {} bytes", f.size()),
                Some(f.size()),
                limit,
            )
            .into());
        }
        if declared > HEADER_PREFIX && f.compression() != zip::CompressionMethod::Stored {
            budget.charge_inflate(
                &format!("{path}: array {name:?}"),
                declared - HEADER_PREFIX,
                f.compressed_size(),
                0,
            )?;
        }
        // The declared size is only a hint: a hostile entry may declare the
        // limit and hold nothing, so the reservation is capped. The rest is
        // read to its end, so that the zip crate checks its CRC.
        data.reserve(f.size().saturating_sub(data.len() as u64).min(1 << 20) as usize);
        (&mut f)
            .take(limit.saturating_add(1))
            .read_to_end(&mut data)
            .map_err(|e| bad(format!("array {name:?}: {e}")))?;
        let (arr, start) = read_header(&name, &data, data.len() as u64);
        out.push(match start {
            Some(start) if arr.len() <= values_up_to => {
                // The raw bytes are held while they are widened: both count.
                decoded = decoded.saturating_add((arr.len() as u64).saturating_mul(8));
                let budget = limit.max(DECODE_FLOOR);
                let held = decoded.saturating_add(data.len() as u64);
                if held > budget {
                    return Err(LimitExceeded::new(
                        Limit::EntryBytes,
                        path,
                        format!(
                            "its arrays decode to {held} bytes as 64-bit floats (at array {name:?}, {} values)",
                            arr.len()
                        ),
                        Some(held),
                        budget,
                    )
                    .into());
                }
                with_values(arr, &data[start..])
            }
            _ => arr,
        });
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

    /// The direct reader is where the survey's speed is (docs/benchmarks.md):
    /// it must read what numpy (`fixtures/npz/make_npz.py`'s files) and
    /// ndarray-npy (`bengal-hp synth`) write, the same as the full parser.
    #[test]
    fn numpy_and_ndarray_npy_headers_take_the_direct_reader() {
        use ndarray_npy::WriteNpyExt;
        let mut payloads = Vec::new();
        for file in [
            &include_bytes!("../../fixtures/npz/a_named_scalars.npz")[..],
            &include_bytes!("../../fixtures/npz/b_vector_compressed.npz")[..],
            &include_bytes!("../../fixtures/npz/c_ypr_batch.npz")[..],
        ] {
            let mut z = zip::ZipArchive::new(Cursor::new(file)).unwrap();
            for i in 0..z.len() {
                let mut data = Vec::new();
                z.by_index(i).unwrap().read_to_end(&mut data).unwrap();
                payloads.push(data);
            }
        }
        assert_eq!(payloads.len(), 6 + 3 + 3);
        for shape in [vec![], vec![4], vec![68, 2], vec![1, 68, 3]] {
            let mut data = Vec::new();
            ArrayD::<f32>::zeros(shape).write_npy(&mut data).unwrap();
            payloads.push(data);
        }
        for data in &payloads {
            let (fast, full) = header_readings(data);
            assert!(
                fast.is_some(),
                "{:?}",
                String::from_utf8_lossy(&data[..128])
            );
            assert_eq!(fast, full);
        }
    }

    /// numpy's `literal_eval` takes the last of two `'descr'` keys (NumPy 2.4:
    /// `np.load` of these bytes gives `[1.5, -2.0]` as `<f4`): the reader of
    /// numpy's own spelling declines the header rather than take the first
    /// (`<i4`, which would read the float bits as integers).
    #[test]
    fn a_key_given_twice_is_not_read_by_the_first() {
        let data: Vec<u8> = [1.5f32, -2.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let bytes = npy(
            "{'descr': '<i4', 'fortran_order': False, 'shape': (2,), 'descr': '<f4', }",
            &data,
        );
        assert!(numpy_written_header(&bytes).is_none());
        // ndarray-npy's parser, like numpy, takes the last.
        let a = read_npy("x", &bytes);
        assert_eq!((a.dtype.as_str(), &a.shape), ("<f4", &vec![2]));
        assert_eq!((a.values, a.problem), (Some(vec![1.5, -2.0]), None));
        // A key numpy refuses (`extra`) is not numpy's spelling either.
        let bytes = npy(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'extra': 1, }",
            &data,
        );
        assert!(numpy_written_header(&bytes).is_none());
        let a = read_npy("x", &bytes);
        assert_eq!(a.values, None);
        let problem = a
            .problem
            .expect("a header with an unknown key is a problem");
        assert!(
            problem.contains("unknown key") && problem.contains("extra"),
            "{problem}"
        );
        // numpy's own spellings (and ndarray-npy's, without the last comma)
        // still take the fast reader, 0-d to 2-d.
        for (header, shape) in [
            (
                "{'descr': '<f4', 'fortran_order': False, 'shape': (2,)}",
                vec![2],
            ),
            (
                "{'descr': '<f4', 'fortran_order': False, 'shape': (), }",
                vec![],
            ),
            (
                "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }",
                vec![2],
            ),
            (
                "{'descr': '<f4', 'fortran_order': True, 'shape': (1, 2), }",
                vec![1, 2],
            ),
        ] {
            let h = numpy_written_header(&npy(header, &data)).expect(header);
            assert_eq!((h.dtype.as_str(), h.shape), ("<f4", shape), "{header}");
        }
        // A minor version numpy does not write (`1.32`): numpy and ndarray-npy
        // refuse the file, so the direct reader declines it (found by
        // `npz_fast_path`: fuzz/crashes/npz_fast_path-minor-version).
        let mut minor = npy(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }",
            &data,
        );
        minor[7] = 32;
        assert!(numpy_written_header(&minor).is_none());
        let a = read_npy("x", &minor);
        assert_eq!(a.values, None);
        assert!(a.problem.is_some(), "{a:?}");
        // No newline at the end (numpy always writes one; ndarray-npy refuses
        // the file without it): declined too (npz_fast_path-no-newline).
        let mut no_newline = npy(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }",
            &data,
        );
        let last = no_newline.len() - data.len() - 1;
        assert_eq!(no_newline[last], b'\n');
        no_newline[last] = b' ';
        assert!(numpy_written_header(&no_newline).is_none());
        assert!(read_npy("x", &no_newline).problem.is_some());
        // Not a tuple, a sign, a leading zero: the full parser's.
        for header in [
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2), }",
            "{'descr': '<f4', 'fortran_order': False, 'shape': (+2,), }",
            "{'descr': '<f4', 'fortran_order': False, 'shape': (02,), }",
        ] {
            assert!(
                numpy_written_header(&npy(header, &data)).is_none(),
                "{header}"
            );
        }
    }

    /// Found by `npz_fast_path`: ndarray-npy's parser backtracks exponentially
    /// in unclosed brackets (`{[` ten times: 131 s for one 30-byte header, a
    /// release build). Headers nesting deeper than a numeric array's need, or
    /// longer than numpy reads, are refused before that parser sees them.
    #[test]
    fn deep_or_long_headers_are_refused_before_the_full_parser() {
        let nested = npy(&"{[".repeat(10), &[]);
        let a = read_npy("x", &nested);
        let problem = a.problem.expect("refused");
        assert!(problem.contains("nest 20 deep"), "{problem}");
        assert_eq!(header_readings(&nested), (None, None));
        // The fuzzer's own input (a slow unit, kept): refused at once.
        let slow = include_bytes!("../../fuzz/crashes/npz_fast_path-nested-brackets-slow");
        assert!(read_npy("x", slow).problem.unwrap().contains("deep"));
        // Brackets inside a quoted string do not count; a structured dtype
        // (3 deep) still reaches the parser and is refused as before.
        assert_eq!(bracket_depth(b"{'descr': '[[[[[[[[', 'x': ((1,),)}"), 3);
        assert_eq!(bracket_depth(b"{'a': '\\'[[[[[[[[', }"), 1);
        let structured = npy(
            "{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (2,), }",
            &[0; 8],
        );
        let problem = read_npy("x", &structured).problem.unwrap();
        assert!(!problem.contains("deep"), "{problem}");
        // Longer than numpy's 10,000 bytes (np.load refuses it too).
        let long = format!(
            "{{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }}{}",
            " ".repeat(10_000)
        );
        let mut b = b"\x93NUMPY\x02\x00".to_vec();
        let h = format!("{long}\n");
        b.extend((h.len() as u32).to_le_bytes());
        b.extend(h.as_bytes());
        b.extend([0; 8]);
        let problem = read_npy("x", &b).problem.unwrap();
        assert!(
            problem.contains("more than the 10000 numpy reads"),
            "{problem}"
        );
    }

    /// Found by `cargo fuzz run npz`: a version 2.0 header declaring a
    /// 3.6 GB header length over a few bytes made ndarray-npy allocate it.
    #[test]
    fn a_header_length_past_the_end_is_refused_before_allocating() {
        let mut b = b"\x93NUMPY\x02\x00".to_vec();
        b.extend(0xD885_0576u32.to_le_bytes());
        b.extend(b"{'descr': '<U1'");
        let a = read_npy("k", &b);
        assert_eq!(
            a.problem.as_deref(),
            Some("bad .npy header: it declares 3632596342 header bytes but only 15 follow")
        );
        // Version 1.0: a 2-byte length.
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend(500u16.to_le_bytes());
        b.extend([b' '; 20]);
        let a = read_npy("k", &b);
        assert_eq!(
            a.problem.as_deref(),
            Some("bad .npy header: it declares 500 header bytes but only 20 follow")
        );
    }

    #[test]
    fn a_well_formed_version_2_header_still_reads() {
        let dict = b"{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }";
        let mut h = dict.to_vec();
        while !(12 + h.len() + 1).is_multiple_of(64) {
            h.push(b' ');
        }
        h.push(b'\n');
        let mut b = b"\x93NUMPY\x02\x00".to_vec();
        b.extend((h.len() as u32).to_le_bytes());
        b.extend(&h);
        b.extend(1.5f64.to_le_bytes());
        b.extend((-2.0f64).to_le_bytes());
        let a = read_npy("k", &b);
        assert_eq!(a.problem, None);
        assert_eq!(a.values, Some(vec![1.5, -2.0]));
    }

    #[test]
    fn float16_in_both_byte_orders_widens_exactly() {
        // 1.5, -2.0, 65504 (the largest half), 2^-24 (the smallest subnormal).
        let bits = [0x3E00u16, 0xC000, 0x7BFF, 0x0001];
        let le: Vec<u8> = bits.iter().flat_map(|b| b.to_le_bytes()).collect();
        let be: Vec<u8> = bits.iter().flat_map(|b| b.to_be_bytes()).collect();
        let want = vec![1.5, -2.0, 65504.0, 2f64.powi(-24)];
        for (d, data) in [("<f2", le), (">f2", be)] {
            let h = format!("{{'descr': '{d}', 'fortran_order': False, 'shape': (4,), }}");
            let a = read_npy("h", &npy(&h, &data));
            assert_eq!(a.problem, None, "{d}");
            assert_eq!(a.values.as_ref(), Some(&want), "{d}");
        }
    }

    #[test]
    fn headers_only_keep_small_values_and_report_problems() {
        let big: Vec<u8> = (0..136).flat_map(|v| f64::from(v).to_le_bytes()).collect();
        let small: Vec<u8> = [1.0f64, 2.0, 3.0, 4.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let entries = [
            (
                "lm",
                npy(
                    "{'descr': '<f8', 'fortran_order': False, 'shape': (136,), }",
                    &big,
                ),
            ),
            (
                "box",
                npy(
                    "{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }",
                    &small,
                ),
            ),
            (
                "cut",
                npy(
                    "{'descr': '<f8', 'fortran_order': False, 'shape': (68, 2), }",
                    &small,
                ),
            ),
            (
                "s",
                npy(
                    "{'descr': '<U3', 'fortran_order': False, 'shape': (), }",
                    &[0; 12],
                ),
            ),
        ];
        let mut z = zip::ZipWriter::new(Cursor::new(Vec::new()));
        for (name, bytes) in &entries {
            z.start_file(
                format!("{name}.npy"),
                zip::write::SimpleFileOptions::default(),
            )
            .unwrap();
            std::io::Write::write_all(&mut z, bytes).unwrap();
        }
        let bytes = z.finish().unwrap().into_inner();
        let heads = read_npz_headers("x.npz", &bytes, u64::MAX, 4).unwrap();
        let full = read_npz("x.npz", &bytes, u64::MAX).unwrap();
        // Deflated entries and stored ones: the same answer.
        let mut z = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        for (name, bytes) in &entries {
            z.start_file(format!("{name}.npy"), stored).unwrap();
            std::io::Write::write_all(&mut z, bytes).unwrap();
        }
        let plain = z.finish().unwrap().into_inner();
        assert_eq!(
            read_npz_headers("x.npz", &plain, u64::MAX, 4).unwrap(),
            heads
        );
        // Cut short: the zip crate says why.
        assert!(read_npz_headers("x.npz", &plain[..plain.len() - 1], u64::MAX, 4).is_err());
        // One data byte flipped (a value of `lm`, not a header, and not decoded
        // here): a stored member is read through, so the CRC catches it, as in a
        // full read.
        let at = plain
            .windows(8)
            .position(|w| w == 100f64.to_le_bytes())
            .unwrap();
        let mut flipped = plain.clone();
        flipped[at] ^= 1;
        let e = read_npz_headers("x.npz", &flipped, u64::MAX, 4).unwrap_err();
        assert!(e.to_string().contains("lm"), "{e}");
        assert!(read_npz("x.npz", &flipped, u64::MAX).is_err());
        let at = bytes.len() / 2;
        let mut flipped = bytes.clone();
        flipped[at] ^= 0x55;
        assert!(read_npz_headers("x.npz", &flipped, u64::MAX, 4).is_err());
        assert_eq!(heads.len(), 4);
        for (h, f) in heads.iter().zip(&full) {
            assert_eq!((&h.name, &h.dtype, &h.shape), (&f.name, &f.dtype, &f.shape));
            assert_eq!(h.problem, f.problem, "{}", h.name);
        }
        assert!(heads[0].is_readable() && heads[0].values.is_none());
        assert_eq!(heads[1].values, Some(vec![1.0, 2.0, 3.0, 4.0]));
        assert_eq!(
            heads[2].problem.as_deref(),
            Some("declared shape [68, 2] of <f8 needs 1088 data bytes but 32 are present (truncated?)")
        );
        assert_eq!(
            heads[3].problem.as_deref(),
            Some("string array (<U3): not numeric")
        );
    }
}
