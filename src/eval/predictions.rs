//! Reading and checking a predictions CSV.
//!
//! The header must name an image column (the first of [`IMAGE_COLUMNS`] present, any case)
//! and `yaw`, `pitch`, `roll` columns (any case). Other columns are ignored. A UTF-8 byte
//! order mark, CRLF line ends and quoted fields are accepted. Every row must have a
//! non-empty image and three finite numbers; two rows for the same file name are an error.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};
use crate::pose::{Axis, EulerAngles};

use super::matching::basename;
use super::EvalOptions;

/// Accepted names of the image column, in order of preference.
pub const IMAGE_COLUMNS: [&str; 5] = ["image", "file", "filename", "name", "path"];

/// One row of a predictions file.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionRow {
    /// 1-based line of the row in the file.
    pub line: u64,
    /// The image value as written (trimmed).
    pub image: String,
    /// The prediction, degrees (converted when the file is in radians).
    pub pose: EulerAngles,
}

/// A parsed predictions file.
#[derive(Debug, Clone, PartialEq)]
pub struct Predictions {
    /// The file, as named in errors.
    pub path: String,
    /// The rows, in file order.
    pub rows: Vec<PredictionRow>,
}

/// Reads and checks the predictions file at `path` (only `opts.radians` is used).
pub fn read_predictions(path: &Path, opts: &EvalOptions) -> Result<Predictions> {
    read_predictions_limited(path, opts, crate::limits::Limits::default().max_entry_bytes)
}

/// [`read_predictions`], refusing a file larger than `max_bytes` before reading it
/// (the CLI passes `--max-entry-bytes`).
pub fn read_predictions_limited(
    path: &Path,
    opts: &EvalOptions,
    max_bytes: u64,
) -> Result<Predictions> {
    let bytes = crate::source::read_file_limited(path, max_bytes)?;
    parse_predictions(&bytes, &path.display().to_string(), opts)
}

/// Parses predictions from any reader; `path` names the source in errors.
pub fn read_predictions_from_reader<R: Read>(
    mut reader: R,
    path: &str,
    opts: &EvalOptions,
) -> Result<Predictions> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    parse_predictions(&bytes, path, opts)
}

fn perr(path: &str, line: u64, message: String) -> Error {
    Error::Predictions {
        path: path.to_string(),
        line,
        message,
    }
}

/// 1-based physical line numbers from byte offsets. The csv crate's own line count is off by
/// one after CRLF line ends, and its record offsets may point at the line end before a
/// record, so line ends at the offset are skipped.
struct Lines<'a> {
    bytes: &'a [u8],
    newlines: Vec<usize>,
}

impl<'a> Lines<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        // A lone CR ends a line too (the csv crate treats it as a record end).
        let newlines = bytes
            .iter()
            .enumerate()
            .filter(|&(i, b)| *b == b'\n' || (*b == b'\r' && bytes.get(i + 1) != Some(&b'\n')))
            .map(|(i, _)| i)
            .collect();
        Self { bytes, newlines }
    }

    fn line(&self, pos: Option<&csv::Position>) -> u64 {
        let Some(pos) = pos else { return 0 };
        let mut at = usize::try_from(pos.byte())
            .unwrap_or(usize::MAX)
            .min(self.bytes.len());
        while at < self.bytes.len() && matches!(self.bytes[at], b'\r' | b'\n') {
            at += 1;
        }
        1 + self.newlines.partition_point(|&n| n < at) as u64
    }
}

fn csv_error(path: &str, lines: &Lines, e: &csv::Error) -> Error {
    let line = lines.line(e.position());
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("row has {len} fields, but the header has {expected_len}"),
        csv::ErrorKind::Utf8 { err, .. } => format!("not valid UTF-8 ({err})"),
        _ => e.to_string(),
    };
    if line == 0 {
        Error::Csv {
            path: path.to_string(),
            line: None,
            message,
        }
    } else {
        perr(path, line, message)
    }
}

/// The position of the one column called `wanted` (any case), if any.
fn find_column(path: &str, header: &[String], wanted: &str) -> Result<Option<usize>> {
    let hits: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.eq_ignore_ascii_case(wanted))
        .map(|(i, _)| i)
        .collect();
    match hits.as_slice() {
        [] => Ok(None),
        [one] => Ok(Some(*one)),
        many => Err(Error::Csv {
            path: path.to_string(),
            line: Some(1),
            message: format!(
                "column {wanted:?} appears {} times (columns {})",
                many.len(),
                many.iter()
                    .map(|i| (i + 1).to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// Parses predictions from bytes; `path` names the source in errors.
pub fn parse_predictions(bytes: &[u8], path: &str, opts: &EvalOptions) -> Result<Predictions> {
    let lines = Lines::new(bytes);
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| csv_error(path, &lines, &e))?
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').trim().to_string())
        .collect();
    let mut image_col = None;
    for c in IMAGE_COLUMNS {
        if let Some(i) = find_column(path, &header, c)? {
            image_col = Some(i);
            break;
        }
    }
    let Some(image_col) = image_col else {
        return Err(Error::MissingColumn {
            path: path.to_string(),
            wanted: format!("image ({}; any case)", IMAGE_COLUMNS.join(", ")),
            header,
        });
    };
    let mut axis_cols = [0usize; 3];
    for (slot, axis) in axis_cols.iter_mut().zip(Axis::ALL) {
        *slot = find_column(path, &header, axis.name())?.ok_or_else(|| Error::MissingColumn {
            path: path.to_string(),
            wanted: axis.name().to_string(),
            header: header.clone(),
        })?;
    }

    let mut rows = Vec::new();
    let mut first_line: HashMap<String, u64> = HashMap::new();
    let mut record = csv::StringRecord::new();
    loop {
        match rdr.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(path, &lines, &e)),
        }
        let line = lines.line(record.position());
        let image = record.get(image_col).unwrap_or("").to_string();
        if basename(&image).is_empty() {
            return Err(perr(
                path,
                line,
                format!(
                    "empty image value {:?} in column {:?}",
                    image, header[image_col]
                ),
            ));
        }
        let mut v = [0.0f64; 3];
        for ((out, &col), axis) in v.iter_mut().zip(&axis_cols).zip(Axis::ALL) {
            let raw = record.get(col).unwrap_or("");
            let x: f64 = raw.parse().map_err(|_| {
                perr(
                    path,
                    line,
                    format!(
                        "{} value {raw:?} for image {image:?} is not a number",
                        axis.name()
                    ),
                )
            })?;
            if !x.is_finite() {
                return Err(perr(
                    path,
                    line,
                    format!(
                        "{} value {raw:?} for image {image:?} is not finite",
                        axis.name()
                    ),
                ));
            }
            *out = x;
        }
        let pose = if opts.radians {
            EulerAngles::from_radians(v[0], v[1], v[2])
        } else {
            EulerAngles::new(v[0], v[1], v[2])
        };
        let key = basename(&image).to_string();
        if let Some(prev) = first_line.insert(key.clone(), line) {
            return Err(perr(
                path,
                line,
                format!("duplicate prediction for {key:?} (first on line {prev})"),
            ));
        }
        rows.push(PredictionRow { line, image, pose });
    }
    Ok(Predictions {
        path: path.to_string(),
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Predictions> {
        parse_predictions(s.as_bytes(), "p.csv", &EvalOptions::default())
    }

    #[test]
    fn a_predictions_file_over_the_limit_is_refused_before_reading() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("big.csv");
        std::fs::write(&p, "image,yaw,pitch,roll\na.jpg,1,2,3\n").unwrap();
        let e = read_predictions_limited(&p, &EvalOptions::default(), 10).unwrap_err();
        assert!(
            e.to_string().contains("big.csv") && e.to_string().contains("--max-entry-bytes"),
            "{e}"
        );
        assert!(read_predictions_limited(&p, &EvalOptions::default(), 1000).is_ok());
    }

    #[test]
    fn bom_crlf_quotes_and_case() {
        let p =
            parse("\u{feff}\"File\",Yaw,PITCH,roll\r\n\"dir/a b.jpg\",\"1.5\",2,3\r\nc,4,5,6\r\n")
                .unwrap();
        assert_eq!(p.rows.len(), 2);
        assert_eq!(p.rows[0].image, "dir/a b.jpg");
        assert_eq!(p.rows[0].pose, EulerAngles::new(2.0, 1.5, 3.0));
        assert_eq!(p.rows[0].line, 2);
        assert_eq!(p.rows[1].line, 3);
        // Blank lines and a quoted field spanning two lines count as physical lines.
        let p = parse("image,yaw,pitch,roll\r\n\r\n\"a\r\nb\",1,2,3\r\nc,4,5,6\r\n").unwrap();
        assert_eq!((p.rows[0].line, p.rows[1].line), (3, 5));
    }

    /// Found by `cargo fuzz run predictions_csv` (the same input shape as in
    /// the metadata CSV): with CR-only line ends every row was on line 1.
    #[test]
    fn cr_only_line_ends_count_lines() {
        let p = parse("image,yaw,pitch,roll\ra,1,2,3\rb,4,5,6\r").unwrap();
        assert_eq!((p.rows[0].line, p.rows[1].line), (2, 3));
        let e = parse("image,yaw,pitch,roll\ra,1,2,3\rb,x,5,6\r")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("p.csv:3:"), "{e}");
    }

    #[test]
    fn radians_convert() {
        let opts = EvalOptions {
            radians: true,
            ..Default::default()
        };
        let p = parse_predictions(
            b"image,yaw,pitch,roll\na,3.141592653589793,0,-1.5707963267948966\n",
            "r.csv",
            &opts,
        )
        .unwrap();
        let pose = p.rows[0].pose;
        assert!(
            (pose.yaw - 180.0).abs() < 1e-12
                && pose.pitch == 0.0
                && (pose.roll + 90.0).abs() < 1e-12
        );
    }

    #[test]
    fn image_column_preference() {
        let p = parse("path,name,yaw,pitch,roll\nx/p.jpg,n.jpg,0,0,0\n").unwrap();
        assert_eq!(p.rows[0].image, "n.jpg");
    }

    #[test]
    fn twice_named_column() {
        let e = parse("image,yaw,pitch,roll,YAW\na,1,2,3,4\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("p.csv:1") && e.contains("\"yaw\" appears 2 times"),
            "{e}"
        );
    }
}
