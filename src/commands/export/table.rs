//! `--to table`: one row per head image, as CSV (`labels.csv`) or JSON Lines
//! (`labels.jsonl`), for pandas and PyTorch `Dataset`s.
//!
//! Columns, in order: `split`, `image` (the path relative to the release root),
//! `yaw`, `pitch`, `roll` (degrees), `bbox_x1`, `bbox_y1`, `bbox_x2`, `bbox_y2`
//! (pixels; empty / null when the release stores no box), `x0`, `y0`, …, `x67`,
//! `y67` (the landmarks, pixels), `source_file`, `uploader`, `license`,
//! `attribution` (from the source row the head links to; empty / null when none
//! links). Numbers are written in the shortest form that reads back to the same
//! `f64`.

use std::path::Path;

use serde::ser::{SerializeMap, Serializer};

use super::{write_file, Record, TableFormat};
use crate::error::{Encoding, Error, Result};

/// The file name each format writes.
pub fn file_name(format: TableFormat) -> &'static str {
    match format {
        TableFormat::Csv => "labels.csv",
        TableFormat::Jsonl => "labels.jsonl",
    }
}

/// The column names, in order.
pub fn columns() -> Vec<String> {
    let mut c: Vec<String> = ["split", "image", "yaw", "pitch", "roll"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    c.extend(["bbox_x1", "bbox_y1", "bbox_x2", "bbox_y2"].map(String::from));
    for i in 0..68 {
        c.push(format!("x{i}"));
        c.push(format!("y{i}"));
    }
    c.extend(["source_file", "uploader", "license", "attribution"].map(String::from));
    c
}

/// A value of one cell.
enum Cell<'a> {
    Text(&'a str),
    Num(f64),
    None,
}

/// The cells of a record, in column order; `image` is the value of the image column.
fn cells<'a>(r: &'a Record, image: &'a str) -> Vec<Cell<'a>> {
    let mut v = vec![
        Cell::Text(r.split.name()),
        Cell::Text(image),
        Cell::Num(r.yaw),
        Cell::Num(r.pitch),
        Cell::Num(r.roll),
    ];
    match r.bbox {
        Some(b) => v.extend([b.x1, b.y1, b.x2, b.y2].map(Cell::Num)),
        None => v.extend([Cell::None, Cell::None, Cell::None, Cell::None]),
    }
    for p in &r.landmarks {
        v.push(Cell::Num(p[0]));
        v.push(Cell::Num(p[1]));
    }
    for s in [&r.source_file, &r.uploader, &r.license, &r.attribution] {
        v.push(s.as_deref().map_or(Cell::None, Cell::Text));
    }
    v
}

/// One record as a JSON object: `first` (e.g. `file_name`) then the columns.
pub(crate) struct JsonRow<'a> {
    pub first: Option<(&'a str, &'a str)>,
    pub record: &'a Record,
    pub image: &'a str,
    pub columns: &'a [String],
}

impl serde::Serialize for JsonRow<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let cells = cells(self.record, self.image);
        let mut m = s.serialize_map(Some(cells.len() + usize::from(self.first.is_some())))?;
        if let Some((k, v)) = self.first {
            m.serialize_entry(k, v)?;
        }
        for (name, cell) in self.columns.iter().zip(&cells) {
            match cell {
                Cell::Text(t) => m.serialize_entry(name, t)?,
                Cell::Num(x) => m.serialize_entry(name, x)?,
                Cell::None => m.serialize_entry(name, &())?,
            }
        }
        m.end()
    }
}

/// JSON Lines of the records, each with `first` prepended when given; the
/// image column is named `image_key`.
pub(crate) fn jsonl<'a>(
    records: impl Iterator<Item = (&'a Record, Option<(&'a str, &'a str)>, &'a str)>,
    image_key: &str,
) -> Result<Vec<u8>> {
    let mut columns = columns();
    columns[1] = image_key.to_string();
    let mut out = Vec::new();
    for (record, first, image) in records {
        let row = JsonRow {
            first,
            record,
            image,
            columns: &columns,
        };
        serde_json::to_writer(&mut out, &row).map_err(|e| Error::Encode {
            what: Encoding::Json,
            source: Box::new(e),
        })?;
        out.push(b'\n');
    }
    Ok(out)
}

/// The records as CSV bytes (header first).
pub(crate) fn csv_bytes(records: &[Record]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let err = |e: csv::Error| Error::Encode {
        what: Encoding::Csv,
        source: Box::new(e),
    };
    w.write_record(columns()).map_err(err)?;
    for r in records {
        let row: Vec<String> = cells(r, &r.image_path)
            .into_iter()
            .map(|c| match c {
                Cell::Text(t) => t.to_string(),
                Cell::Num(x) => x.to_string(),
                Cell::None => String::new(),
            })
            .collect();
        w.write_record(&row).map_err(err)?;
    }
    w.into_inner().map_err(|e| Error::Encode {
        what: Encoding::Csv,
        source: Box::new(e),
    })
}

/// Writes `labels.csv` or `labels.jsonl` into `dir`.
pub fn write(dir: &Path, records: &[Record], format: TableFormat) -> Result<()> {
    let bytes = match format {
        TableFormat::Csv => csv_bytes(records)?,
        TableFormat::Jsonl => jsonl(
            records.iter().map(|r| (r, None, r.image_path.as_str())),
            "image",
        )?,
    };
    write_file(&dir.join(file_name(format)), &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::{BBox, Split};

    fn rec() -> Record {
        Record {
            split: Split::Test,
            image: "a, \"b\".jpg".into(),
            image_path: "test/images_test/a, \"b\".jpg".into(),
            yaw: 0.1 + 0.2,
            pitch: -1e-9,
            roll: 179.99999999999997,
            bbox: Some(BBox {
                x1: 1.0,
                y1: 2.5,
                x2: 100.0,
                y2: 120.25,
            }),
            landmarks: (0..68).map(|i| [i as f64 / 3.0, 1e6 + i as f64]).collect(),
            source_file: Some("a.jpg".into()),
            uploader: None,
            license: Some("CC BY-SA 4.0".into()),
            attribution: Some("Ann, \"B\"".into()),
        }
    }

    #[test]
    fn csv_reads_back_bit_for_bit() {
        let r = rec();
        let bytes = csv_bytes(std::slice::from_ref(&r)).unwrap();
        let mut rd = csv::Reader::from_reader(bytes.as_slice());
        assert_eq!(rd.headers().unwrap().len(), 5 + 4 + 136 + 4);
        let row = rd.records().next().unwrap().unwrap();
        assert_eq!(&row[1], r.image_path);
        assert_eq!(row[2].parse::<f64>().unwrap(), r.yaw);
        assert_eq!(row[3].parse::<f64>().unwrap(), r.pitch);
        assert_eq!(row[4].parse::<f64>().unwrap(), r.roll);
        assert_eq!(row[9 + 2 * 67 + 1].parse::<f64>().unwrap(), 1e6 + 67.0);
        assert_eq!(row[9 + 2].parse::<f64>().unwrap(), 1.0 / 3.0);
        assert_eq!(&row[146], "");
        assert_eq!(&row[148], "Ann, \"B\"");
    }

    #[test]
    fn jsonl_keeps_column_order_and_nulls() {
        let mut r = rec();
        r.bbox = None;
        let bytes = jsonl(
            std::iter::once((&r, Some(("file_name", "x.jpg")), "img")),
            "image",
        )
        .unwrap();
        let text = String::from_utf8(bytes).unwrap();
        assert!(
            text.starts_with("{\"file_name\":\"x.jpg\",\"split\":\"test\",\"image\":\"img\""),
            "{text}"
        );
        let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
        assert!(v["bbox_x1"].is_null());
        assert!(v["uploader"].is_null());
        assert_eq!(v["yaw"].as_f64().unwrap(), r.yaw);
        assert_eq!(v["x1"].as_f64().unwrap(), 1.0 / 3.0);
    }
}
