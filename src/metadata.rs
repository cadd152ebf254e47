//! The per-split metadata CSVs (`train.csv`, `test.csv`): one row per source image.
//!
//! Column names are not known in advance; each column the tool needs is found by
//! documented aliases (case- and punctuation-insensitive) or named explicitly.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::sample::Split;
use crate::schema::normalise_key;

/// A column the tool knows how to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Field {
    /// The source image's file name (or a title / URL it can be derived from).
    File,
    /// The Wikimedia Commons uploader (account), never the artist.
    Uploader,
    /// The licence.
    License,
    /// The attribution (artist, author).
    Artist,
    /// When the file was uploaded.
    UploadDate,
    /// When the photo was taken.
    CaptureDate,
}

impl Field {
    /// Every field, in report order.
    pub const ALL: [Field; 6] = [
        Field::File,
        Field::Uploader,
        Field::License,
        Field::Artist,
        Field::UploadDate,
        Field::CaptureDate,
    ];

    /// The field's name as used by `--column FIELD=NAME`.
    pub fn name(self) -> &'static str {
        match self {
            Field::File => "file",
            Field::Uploader => "uploader",
            Field::License => "license",
            Field::Artist => "artist",
            Field::UploadDate => "upload_date",
            Field::CaptureDate => "capture_date",
        }
    }

    /// Aliases in order of preference (compared after normalisation).
    pub fn aliases(self) -> &'static [&'static str] {
        match self {
            Field::File => &[
                "filename",
                "file_name",
                "file",
                "source_file",
                "source_image",
                "image_name",
                "imagename",
                "original_filename",
                "image",
                "name",
                "title",
                "page_title",
                "image_url",
                "url",
            ],
            Field::Uploader => &[
                "uploader",
                "user",
                "username",
                "user_name",
                "uploaded_by",
                "uploader_name",
                "uploader_id",
                "userid",
                "uploader_username",
                "commons_user",
            ],
            Field::License => &[
                "license",
                "licence",
                "licenseshortname",
                "license_short_name",
                "license_name",
                "licensename",
                "usageterms",
                "license_type",
                "licence_name",
                "rights",
            ],
            Field::Artist => &[
                "artist",
                "author",
                "attribution",
                "creator",
                "credit",
                "photographer",
                "attributionrequired_by",
                "artist_name",
            ],
            Field::UploadDate => &[
                "upload_date",
                "uploaded",
                "timestamp",
                "upload_time",
                "date_uploaded",
                "uploaded_at",
                "upload_timestamp",
            ],
            Field::CaptureDate => &[
                "date_taken",
                "datetimeoriginal",
                "capture_date",
                "date_original",
                "datetime_original",
                "taken",
                "date_captured",
                "original_date",
                "date_time_original",
                "date",
                "datetime",
            ],
        }
    }
}

impl std::str::FromStr for Field {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Field::ALL
            .into_iter()
            .find(|f| normalise_key(f.name()) == normalise_key(s))
            .ok_or_else(|| {
                format!(
                    "unknown field {s:?} (expected one of: {})",
                    Field::ALL.map(Field::name).join(", ")
                )
            })
    }
}

/// Explicit column names, by field.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ColumnOverrides(pub Vec<(Field, String)>);

impl ColumnOverrides {
    fn get(&self, f: Field) -> Option<&str> {
        self.0
            .iter()
            .find(|(g, _)| *g == f)
            .map(|(_, n)| n.as_str())
    }
}

/// Which header column serves each field.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct ColumnMap {
    /// `(field, column name, column index)` for every field found.
    pub found: Vec<(Field, String, usize)>,
}

impl ColumnMap {
    /// The index of a field's column.
    pub fn index(&self, f: Field) -> Option<usize> {
        self.found
            .iter()
            .find(|(g, _, _)| *g == f)
            .map(|(_, _, i)| *i)
    }
    /// The header name of a field's column.
    pub fn name(&self, f: Field) -> Option<&str> {
        self.found
            .iter()
            .find(|(g, _, _)| *g == f)
            .map(|(_, n, _)| n.as_str())
    }
}

/// Finds the column for every field in a header.
pub fn detect_columns(path: &str, header: &[String], ov: &ColumnOverrides) -> Result<ColumnMap> {
    let norm: Vec<String> = header.iter().map(|h| normalise_key(h)).collect();
    let mut map = ColumnMap::default();
    let mut used = vec![false; header.len()];
    for f in Field::ALL {
        if let Some(name) = ov.get(f) {
            let i = header
                .iter()
                .position(|h| h == name)
                .or_else(|| norm.iter().position(|h| *h == normalise_key(name)))
                .ok_or_else(|| Error::MissingColumn {
                    path: path.to_string(),
                    wanted: format!("{} (named {name:?} by --column)", f.name()),
                    header: header.to_vec(),
                })?;
            used[i] = true;
            map.found.push((f, header[i].clone(), i));
        }
    }
    for f in Field::ALL {
        if map.index(f).is_some() {
            continue;
        }
        let hit = f.aliases().iter().find_map(|a| {
            let a = normalise_key(a);
            norm.iter()
                .enumerate()
                .position(|(i, h)| !used[i] && *h == a)
        });
        if let Some(i) = hit {
            used[i] = true;
            map.found.push((f, header[i].clone(), i));
        }
    }
    Ok(map)
}

/// One source-image row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceRecord {
    /// The split whose CSV holds it.
    pub split: Split,
    /// 1-based line of the row's start in the CSV.
    pub line: u64,
    /// The source file name (a `File:` prefix and URL path removed).
    pub file: String,
    /// The uploader, when the column exists and the cell is not empty.
    pub uploader: Option<String>,
    /// The licence text, markup removed.
    pub license: Option<String>,
    /// The attribution, markup removed.
    pub artist: Option<String>,
    /// Upload date as written.
    pub upload_date: Option<String>,
    /// Capture date as written.
    pub capture_date: Option<String>,
}

impl SourceRecord {
    /// The four-digit year of the capture date (or the upload date when absent), if any.
    pub fn capture_year(&self) -> Option<i32> {
        self.capture_date
            .as_deref()
            .and_then(first_year)
            .or_else(|| self.upload_date.as_deref().and_then(first_year))
    }
}

fn first_year(s: &str) -> Option<i32> {
    let b = s.as_bytes();
    (0..b.len().saturating_sub(3)).find_map(|i| {
        let w = &b[i..i + 4];
        let before_ok = i == 0 || !b[i - 1].is_ascii_digit();
        let after_ok = i + 4 == b.len() || !b[i + 4].is_ascii_digit();
        (w.iter().all(u8::is_ascii_digit) && before_ok && after_ok)
            .then(|| std::str::from_utf8(w).ok()?.parse().ok())
            .flatten()
            .filter(|y| (1800..=2100).contains(y))
    })
}

/// A parsed metadata CSV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metadata {
    /// The file, for messages.
    pub path: String,
    /// The header as found.
    pub header: Vec<String>,
    /// Which column serves which field.
    pub columns: ColumnMap,
    /// Every data row.
    pub records: Vec<SourceRecord>,
}

/// Removes HTML tags and decodes the common entities (`&amp;`, `&lt;`, `&gt;`,
/// `&quot;`, `&#39;`, `&nbsp;`), collapsing whitespace. Commons' `Artist` and
/// `LicenseShortName` fields often carry markup.
pub fn strip_markup(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut in_tag = false;
    for c in s.chars() {
        match c {
            '<' => in_tag = true,
            '>' if in_tag => {
                in_tag = false;
                out.push(' ');
            }
            _ if !in_tag => out.push(c),
            _ => {}
        }
    }
    let out = out
        .replace("&nbsp;", " ")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&");
    out.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The bare file name from a cell: a `File:` prefix, a URL's path and
/// percent-escapes are removed.
pub fn file_name_of(cell: &str) -> String {
    let s = cell.trim();
    let s = s.rsplit('/').next().unwrap_or(s);
    let s = s
        .strip_prefix("File:")
        .or_else(|| s.strip_prefix("file:"))
        .unwrap_or(s);
    percent_decode(s)
}

fn percent_decode(s: &str) -> String {
    if !s.contains('%') {
        return s.to_string();
    }
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8(out).unwrap_or_else(|_| s.to_string())
}

/// CRLF and a lone CR (both line ends to the csv crate) become LF.
fn crlf_to_lf(b: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(b.len());
    for (i, &c) in b.iter().enumerate() {
        if c != b'\r' {
            out.push(c);
        } else if b.get(i + 1) != Some(&b'\n') {
            out.push(b'\n');
        }
    }
    out
}

fn nonempty(s: &str) -> Option<String> {
    let t = s.trim();
    (!t.is_empty()).then(|| t.to_string())
}

/// Parses a metadata CSV held in memory. Handles a UTF-8 BOM, CRLF, quoted
/// commas, quotes and newlines; rejects invalid UTF-8, ragged rows and fields
/// over `max_field` bytes with an error naming the file and line.
pub fn parse_metadata(
    path: &str,
    bytes: &[u8],
    split: Split,
    ov: &ColumnOverrides,
    max_field: usize,
) -> Result<Metadata> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    // The csv crate's line numbers drift on CRLF files and stand still on
    // CR-only ones; plain LF keeps them right (a CR or CRLF inside a quoted
    // field becomes LF, which changes no field we use).
    let lf;
    let bytes = if bytes.contains(&b'\r') {
        lf = crlf_to_lf(bytes);
        &lf[..]
    } else {
        bytes
    };
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(false)
        .has_headers(true)
        .from_reader(bytes);
    let csv_err = |e: csv::Error| {
        let line = e.position().map(|p| p.line());
        let message = match e.kind() {
            csv::ErrorKind::Utf8 { err, .. } => format!("invalid UTF-8 ({err})"),
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => format!("row has {len} fields, the header has {expected_len}"),
            _ => e.to_string(),
        };
        Error::Csv {
            path: path.to_string(),
            line,
            message,
        }
    };
    let header: Vec<String> = rdr
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    if header.iter().all(|h| h.is_empty()) {
        return Err(Error::Csv {
            path: path.to_string(),
            line: Some(1),
            message: "empty file or empty header".into(),
        });
    }
    let columns = detect_columns(path, &header, ov)?;
    let file_col = columns
        .index(Field::File)
        .ok_or_else(|| Error::MissingColumn {
            path: path.to_string(),
            wanted: format!(
                "file-name column (looked for: {}; name it with --column file=NAME)",
                Field::File.aliases().join(", ")
            ),
            header: header.clone(),
        })?;
    let mut records = Vec::new();
    for row in rdr.records() {
        let row = row.map_err(csv_err)?;
        let line = row.position().map(|p| p.line()).unwrap_or(0);
        if let Some(f) = row.iter().find(|f| f.len() > max_field) {
            return Err(Error::Csv {
                path: path.to_string(),
                line: Some(line),
                message: format!(
                    "a field of {} bytes exceeds the limit of {max_field} (raise it with --max-csv-field)",
                    f.len()
                ),
            });
        }
        let cell = |f: Field| columns.index(f).and_then(|i| row.get(i)).unwrap_or("");
        let file = file_name_of(row.get(file_col).unwrap_or(""));
        records.push(SourceRecord {
            split,
            line,
            file,
            uploader: nonempty(cell(Field::Uploader)),
            license: nonempty(&strip_markup(cell(Field::License))),
            artist: nonempty(&strip_markup(cell(Field::Artist))),
            upload_date: nonempty(cell(Field::UploadDate)),
            capture_date: nonempty(cell(Field::CaptureDate)),
        });
    }
    Ok(Metadata {
        path: path.to_string(),
        header,
        columns,
        records,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Metadata> {
        parse_metadata(
            "t.csv",
            text.as_bytes(),
            Split::Train,
            &ColumnOverrides::default(),
            1 << 20,
        )
    }

    #[test]
    fn commons_api_names_and_markup() {
        let text = "\u{feff}title,user,Artist,LicenseShortName,DateTimeOriginal\r\n\
            \"File:Baul singer, Kushtia (2019).jpg\",Rahim,\"<a href=\"\"x\"\">Karim &amp; Co</a>\",CC BY-SA 4.0,2019-03-01 10:00\r\n\
            \"File:কুষ্টিয়া.jpg\",Ana,\"multi\nline\",CC0,\r\n";
        let m = parse(text).unwrap();
        assert_eq!(m.columns.name(Field::File), Some("title"));
        assert_eq!(m.columns.name(Field::Uploader), Some("user"));
        assert_eq!(m.columns.name(Field::Artist), Some("Artist"));
        assert_eq!(m.records.len(), 2);
        assert_eq!(m.records[0].file, "Baul singer, Kushtia (2019).jpg");
        assert_eq!(m.records[0].artist.as_deref(), Some("Karim & Co"));
        assert_eq!(m.records[0].capture_year(), Some(2019));
        assert_eq!(m.records[1].file, "কুষ্টিয়া.jpg");
        assert_eq!((m.records[0].line, m.records[1].line), (2, 3));
        assert_eq!(m.records[1].artist.as_deref(), Some("multi line"));
        assert_eq!(m.records[1].capture_date, None);
    }

    #[test]
    fn uploader_is_never_the_artist() {
        let m = parse("filename,author\na.jpg,Bob\n").unwrap();
        assert_eq!(m.columns.index(Field::Uploader), None);
        assert_eq!(m.columns.name(Field::Artist), Some("author"));
    }

    #[test]
    fn errors_name_line_and_header() {
        let e = parse("filename,user\na.jpg,x\nb.jpg\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:3:"), "{e}");
        let e = parse("foo,bar\n1,2\n").unwrap_err().to_string();
        assert!(e.contains("header: foo, bar"), "{e}");
        let bad = b"filename,user\n\xff\xfe.jpg,x\n";
        let e = parse_metadata("t.csv", bad, Split::Test, &ColumnOverrides::default(), 100)
            .unwrap_err()
            .to_string();
        assert!(e.contains("invalid UTF-8") && e.contains("t.csv:2"), "{e}");
    }

    /// Found by `cargo fuzz run metadata_csv`: with CR-only line ends every
    /// row was reported on line 1.
    #[test]
    fn cr_only_line_ends_count_lines() {
        let m = parse("filename,user\ra.jpg,x\rb.jpg,y\r").unwrap();
        assert_eq!(m.records.len(), 2);
        assert_eq!((m.records[0].line, m.records[1].line), (2, 3));
        assert_eq!(m.records[1].uploader.as_deref(), Some("y"));
        let e = parse("filename,user\ra.jpg,x\rb.jpg\r")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:3:"), "{e}");
        // Mixed: CRLF, then a lone CR.
        let m = parse("filename,user\r\na.jpg,x\rb.jpg,y\n").unwrap();
        assert_eq!((m.records[0].line, m.records[1].line), (2, 3));
    }

    #[test]
    fn overrides_and_urls() {
        let ov = ColumnOverrides(vec![(Field::Uploader, "Who".into())]);
        let m = parse_metadata(
            "t.csv",
            b"url,Who\nhttps://upload.wikimedia.org/a/ab/Foo%20bar.jpg,z\n",
            Split::Train,
            &ov,
            100,
        )
        .unwrap();
        assert_eq!(m.records[0].file, "Foo bar.jpg");
        assert_eq!(m.records[0].uploader.as_deref(), Some("z"));
        assert_eq!(file_name_of("%E0%A6%95%zz.jpg"), "ক%zz.jpg");
        assert_eq!(file_name_of("ক%"), "ক%");
    }
}
