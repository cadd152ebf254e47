//! The per-split metadata CSVs (`train.csv`, `test.csv`): one row per source image.
//!
//! Column names are not known in advance; each column the tool needs is found by
//! documented aliases (case- and punctuation-insensitive) or named explicitly.
//! Spreadsheet dialects (`;` or tab delimiters, UTF-16, `sep=` lines) are handled
//! by [`dialect`]; blank rows are skipped and counted; matching cells are NFC.
//!
//! (About 840 lines besides its tests: the column detection and the records of
//! one kind of file; its text, dialect and bounds are `release::csv_text`'s.)

use serde::Serialize;

use crate::error::hint::{Hint, Text};
use crate::error::{Error, Result};
use crate::release::schema::normalise_key;
use crate::sample::Split;
use crate::vocab::names::nfc;

pub use crate::release::csv_text::dialect;
use crate::release::csv_text::{self, LineIndex};

pub use dialect::{sniff_delimiter, Dialect, Encoding};

pub use crate::vocab::Field;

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

/// A field name that is none of [`Field::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown field {name:?} (expected one of: {})", Field::ALL.map(Field::name).join(", "))]
pub struct UnknownField {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for Field {
    type Err = UnknownField;
    fn from_str(s: &str) -> std::result::Result<Self, UnknownField> {
        Field::ALL
            .into_iter()
            .find(|f| normalise_key(f.name()) == normalise_key(s))
            .ok_or_else(|| UnknownField {
                name: s.to_string(),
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

/// `1 'Uploader'` for messages: a 0-based column index as a 1-based number and its name.
fn column_label(header: &[String], i: usize) -> String {
    format!(
        "{} {:?}",
        i + 1,
        crate::vocab::untrusted::escape(&header[i])
    )
}

/// The error for a field that two or more columns could serve.
fn ambiguous(path: &str, f: Field, header: &[String], hits: &[usize], why: &str) -> Error {
    let cols: Vec<String> = hits.iter().map(|&i| column_label(header, i)).collect();
    let mut names: Vec<&str> = hits.iter().map(|&i| header[i].as_str()).collect();
    names.sort_unstable();
    names.dedup();
    let candidates: Vec<String> = if names.len() == hits.len() {
        hits.iter().map(|&i| header[i].clone()).collect()
    } else {
        hits.iter().map(|&i| format!("#{}", i + 1)).collect()
    };
    let hint = Hint::NameColumn {
        field: f,
        candidates,
    };
    Error::Csv {
        path: path.to_string(),
        line: Some(1),
        message: String::new(),
    }
    .advised(
        hint.clone(),
        Text::new(format!(
            "columns {} {why} the {} field",
            cols.join(" and "),
            f.name()
        ))
        .clause("; name the one to use: ", hint, ""),
    )
}

/// The column `--column FIELD=NAME` names: the column with exactly that name, else
/// the one whose normalised name matches, else (for `#N`) the N-th column.
fn overridden_column(
    path: &str,
    f: Field,
    name: &str,
    header: &[String],
    norm: &[String],
) -> Result<usize> {
    let hits = |pred: &dyn Fn(usize) -> bool| -> Vec<usize> {
        (0..header.len()).filter(|&i| pred(i)).collect()
    };
    let exact = hits(&|i| header[i] == name);
    let hits = if exact.is_empty() {
        let n = normalise_key(name);
        hits(&|i| !n.is_empty() && norm[i] == n)
    } else {
        exact
    };
    match hits.as_slice() {
        [i] => return Ok(*i),
        [_, _, ..] => {
            return Err(ambiguous(
                path,
                f,
                header,
                &hits,
                &format!("all match the name {name:?} given for"),
            ))
        }
        [] => {}
    }
    if let Some(n) = name.strip_prefix('#').and_then(|n| n.parse::<usize>().ok()) {
        if (1..=header.len()).contains(&n) {
            return Ok(n - 1);
        }
    }
    let hint = Hint::NameColumn {
        field: f,
        candidates: vec![name.to_string()],
    };
    Err(Error::MissingColumn {
        path: path.to_string(),
        wanted: String::new(),
        header: shown_header(header),
    }
    .advised(
        hint.clone(),
        Text::new(format!("{} (named {name:?}", f.name()))
            .clause(" by ", hint, "")
            .plain(")"),
    ))
}

/// Finds the column for every field in a header. An alias that two columns match
/// (`Uploader` and `uploader`, `file name` and `file_name`: equal after
/// normalisation) is an error naming both, unless `--column` names the field;
/// columns the tool doesn't use may repeat freely.
pub(crate) fn detect_columns(
    path: &str,
    header: &[String],
    ov: &ColumnOverrides,
) -> Result<ColumnMap> {
    let norm: Vec<String> = header.iter().map(|h| normalise_key(h)).collect();
    let mut map = ColumnMap::default();
    let mut used = vec![false; header.len()];
    for f in Field::ALL {
        if let Some(name) = ov.get(f) {
            let i = overridden_column(path, f, name, header, &norm)?;
            used[i] = true;
            map.found.push((f, header[i].clone(), i));
        }
    }
    for f in Field::ALL {
        if map.index(f).is_some() {
            continue;
        }
        for a in f.aliases() {
            let a = normalise_key(a);
            let hits: Vec<usize> = (0..header.len())
                .filter(|&i| !used[i] && norm[i] == a)
                .collect();
            match hits.as_slice() {
                [] => continue,
                [i] => {
                    used[*i] = true;
                    map.found.push((f, header[*i].clone(), *i));
                }
                _ => {
                    return Err(ambiguous(
                        path,
                        f,
                        header,
                        &hits,
                        if hits.len() == 2 {
                            "are the same name after normalisation, so either could be"
                        } else {
                            "are the same name after normalisation, so any could be"
                        },
                    ))
                }
            }
            break;
        }
    }
    Ok(map)
}

/// One source-image row, kept compact: its six text fields share one buffer
/// (a million rows cost about 140 bytes each, not the 350 of six `String`s).
/// A field that was absent or empty reads as `None`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceRecord {
    /// The split whose CSV holds it.
    pub split: Split,
    /// 1-based line of the row's start in the CSV.
    pub line: u64,
    /// file, uploader, license, artist, upload date and capture date, one after another.
    text: Box<str>,
    /// Where each field but the last ends in `text`.
    ends: [u32; 5],
}

/// The fields of a [`SourceRecord`] as owned strings: what the row holds,
/// for callers that keep or serialise a few rows (see [`SourceRecord::to_row`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SourceRow {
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
    /// A row from its fields (`None` and `Some("")` are the same: no value).
    /// Fails only when the fields together exceed 4 GiB.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        split: Split,
        line: u64,
        file: &str,
        uploader: Option<&str>,
        license: Option<&str>,
        artist: Option<&str>,
        upload_date: Option<&str>,
        capture_date: Option<&str>,
    ) -> Option<Self> {
        let fields = [
            Some(file),
            uploader,
            license,
            artist,
            upload_date,
            capture_date,
        ];
        let len: usize = fields.iter().map(|f| f.map_or(0, str::len)).sum();
        u32::try_from(len).ok()?;
        let mut text = String::with_capacity(len);
        let mut ends = [0u32; 5];
        for (i, f) in fields.iter().enumerate() {
            text.push_str(f.unwrap_or(""));
            if i < 5 {
                ends[i] = text.len() as u32;
            }
        }
        Some(Self {
            split,
            line,
            text: text.into_boxed_str(),
            ends,
        })
    }

    fn field(&self, i: usize) -> &str {
        let start = if i == 0 { 0 } else { self.ends[i - 1] as usize };
        let end = self.ends.get(i).map_or(self.text.len(), |&e| e as usize);
        &self.text[start..end]
    }

    fn optional(&self, i: usize) -> Option<&str> {
        Some(self.field(i)).filter(|s| !s.is_empty())
    }

    /// The source file name (a `File:` prefix and URL path removed).
    pub fn file(&self) -> &str {
        self.field(0)
    }
    /// The uploader, when the column exists and the cell is not empty.
    pub fn uploader(&self) -> Option<&str> {
        self.optional(1)
    }
    /// The licence text, markup removed.
    pub fn license(&self) -> Option<&str> {
        self.optional(2)
    }
    /// The attribution, markup removed.
    pub fn artist(&self) -> Option<&str> {
        self.optional(3)
    }
    /// Upload date as written.
    pub fn upload_date(&self) -> Option<&str> {
        self.optional(4)
    }
    /// Capture date as written.
    pub fn capture_date(&self) -> Option<&str> {
        self.optional(5)
    }

    /// The row's fields as owned strings.
    pub(crate) fn to_row(&self) -> SourceRow {
        let own = |s: Option<&str>| s.map(str::to_string);
        SourceRow {
            split: self.split,
            line: self.line,
            file: self.file().to_string(),
            uploader: own(self.uploader()),
            license: own(self.license()),
            artist: own(self.artist()),
            upload_date: own(self.upload_date()),
            capture_date: own(self.capture_date()),
        }
    }

    /// The four-digit year of the capture date (or the upload date when absent), if any.
    pub fn capture_year(&self) -> Option<i32> {
        self.capture_date()
            .and_then(first_year)
            .or_else(|| self.upload_date().and_then(first_year))
    }
}

impl Serialize for SourceRecord {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.to_row().serialize(s)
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
    /// Rows whose fields are all empty (the `,,,,` lines spreadsheets append),
    /// skipped: they are not source records.
    pub blank_rows: usize,
    /// The encoding and delimiter the file was read with.
    pub dialect: Dialect,
}

/// Removes HTML tags and decodes the common entities (`&amp;`, `&lt;`, `&gt;`,
/// `&quot;`, `&#39;`, `&nbsp;`), collapsing whitespace. Commons' `Artist` and
/// `LicenseShortName` fields often carry markup.
pub(crate) fn strip_markup(s: &str) -> String {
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
pub(crate) fn file_name_of(cell: &str) -> String {
    let s = cell.trim();
    let s = s.rsplit('/').next().unwrap_or(s);
    let s = s
        .strip_prefix("File:")
        .or_else(|| s.strip_prefix("file:"))
        .unwrap_or(s);
    csv_text::percent_decoded(s)
}

fn nonempty(s: &str) -> Option<String> {
    let t = s.trim();
    (!t.is_empty()).then(|| t.to_string())
}

/// Whether a name looks damaged by a legacy code page: a run of two or more `?`
/// (what a non-Unicode export writes for every character it can't represent) or a
/// U+FFFD replacement character.
pub(crate) fn looks_damaged(s: &str) -> bool {
    s.contains('\u{FFFD}') || s.contains("??")
}

/// How the delimiter reads in messages.
fn delimiter_name(d: u8) -> String {
    match d {
        b'\t' => "tab".to_string(),
        d => format!("'{}'", char::from(d)),
    }
}

/// Parses a metadata CSV held in memory.
///
/// Reads UTF-8 (a BOM is dropped) and UTF-16 (with a BOM, or without one when the
/// header shows it), CRLF or CR line ends, quoted delimiters, quotes and newlines;
/// the delimiter (`,`, `;` or tab) is sniffed from the header and the rows after
/// it, or taken from an Excel `sep=X` first line. Rows whose fields are all empty
/// are skipped and counted in [`Metadata::blank_rows`]. File and uploader cells are
/// put in Unicode NFC. Errors name the file and line (and the column, where one is
/// at fault): invalid UTF-8 (with the encoding it probably is), ragged rows, fields
/// over `max_field` bytes, file names or uploaders damaged by a legacy code page,
/// and two columns that could serve one field.
pub fn parse_metadata(
    path: &str,
    bytes: &[u8],
    split: Split,
    ov: &ColumnOverrides,
    max_field: usize,
) -> Result<Metadata> {
    parse_metadata_bounded(path, bytes, split, ov, max_field, DEFAULT_MAX_ROWS)
}

/// The default bound on a metadata CSV's rows ([`parse_metadata`]); the
/// paper's CSVs hold 2,876 and 715.
pub(crate) const DEFAULT_MAX_ROWS: usize = crate::release::limits::DEFAULT_MAX_CSV_ROWS;

/// The header as shown in a message: at most 20 columns, each escaped and cut
/// ([`crate::vocab::untrusted::escape`]), and how many more there are.
fn shown_header(header: &[String]) -> Vec<String> {
    let mut out: Vec<String> = header
        .iter()
        .take(20)
        .map(|h| crate::vocab::untrusted::escape(h))
        .collect();
    if header.len() > 20 {
        out.push(format!("… {} more", header.len() - 20));
    }
    out
}

/// A header error said of line 1 moved to the header's real line.
fn on_header_line(e: Error, header_line: u64) -> Error {
    match e {
        Error::Csv {
            path,
            line: Some(1),
            message,
        } => Error::Csv {
            path,
            line: Some(header_line),
            message,
        },
        Error::Hinted(h) => {
            let crate::error::Hinted { error, hint, text } = *h;
            Error::Hinted(Box::new(crate::error::Hinted {
                error: on_header_line(error, header_line),
                hint,
                text,
            }))
        }
        e => e,
    }
}

/// [`parse_metadata`] with a bound on the rows too: the header as a whole is
/// bounded like one field (`max_field` bytes), and a CSV with more than
/// `max_rows` rows is refused.
pub(crate) fn parse_metadata_bounded(
    path: &str,
    bytes: &[u8],
    split: Split,
    ov: &ColumnOverrides,
    max_field: usize,
    max_rows: usize,
) -> Result<Metadata> {
    let err = |line: Option<u64>, message: String| Error::Csv {
        path: path.to_string(),
        line,
        message,
    };
    let decoded = dialect::decode_text(bytes).map_err(|(l, m)| err(Some(l), m))?;
    // Rows are bounded before anything splits them (the delimiter sniffer,
    // the csv crate; the header, line 1, has its own bound below): a line of
    // millions of empty fields is refused here.
    if let Some(nl) = decoded.bytes.iter().position(|&b| b == b'\n') {
        if let Some(e) = csv_text::long_line(path, &decoded.bytes[nl + 1..], max_field, 2) {
            return Err(e);
        }
    }
    if let Some(at) = decoded.bytes.iter().position(|&b| b == 0) {
        let line = 1 + decoded.bytes[..at].iter().filter(|&&b| b == b'\n').count() as u64;
        return Err(err(
            Some(line),
            "holds NUL bytes: it looks like UTF-16 without a byte order mark, or is not text; re-export the CSV as UTF-8".into(),
        ));
    }
    // The csv crate's line numbers drift on CRLF files and stand still on
    // CR-only ones; plain LF keeps them right (a CR or CRLF inside a quoted
    // field becomes LF, which changes no field we use).
    let lf;
    let text: &[u8] = if decoded.bytes.contains(&b'\r') {
        lf = csv_text::crlf_to_lf(&decoded.bytes);
        &lf
    } else {
        &decoded.bytes
    };
    // Excel's `sep=;` first line names the delimiter; the lines after it are
    // numbered as in the file.
    let (delimiter, text, skipped_lines) = match dialect::strip_sep_line(text) {
        Some((d, rest)) => (d, rest, 1),
        None => (dialect::sniff_delimiter(text), text, 0),
    };
    let dialect = Dialect {
        encoding: decoded.encoding,
        delimiter: char::from(delimiter),
        sep_line: skipped_lines == 1,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .flexible(true)
        .has_headers(false)
        .from_reader(text);
    let lines = LineIndex::new(text, skipped_lines);
    let line_at = |pos: Option<&csv::Position>| lines.line(pos);
    let csv_err = |e: csv::Error| {
        let line = e.position().map(|p| line_at(Some(p)));
        err(line, e.to_string())
    };
    let mut rec = csv::ByteRecord::new();
    if !rdr.read_byte_record(&mut rec).map_err(csv_err)? {
        return Err(err(Some(1), "empty file or empty header".into()));
    }
    let header_line = line_at(rec.position());
    let header_bytes = rec.as_slice().len() + rec.len().saturating_sub(1);
    if header_bytes > max_field {
        return Err(csv_text::field_over(
            path,
            header_line,
            format!(
                "the header has {header_bytes} bytes in {} columns",
                rec.len()
            ),
            header_bytes,
            max_field,
        )
        .detail(" (is it a metadata CSV?)")
        .into());
    }
    let mut header = Vec::with_capacity(rec.len());
    for (i, h) in rec.iter().enumerate() {
        if h.len() > max_field {
            return Err(csv_text::field_over(
                path,
                header_line,
                format!("header column {} has {} bytes", i + 1, h.len()),
                h.len(),
                max_field,
            )
            .into());
        }
        let h = std::str::from_utf8(h).map_err(|e| {
            err(
                Some(header_line),
                format!(
                    "header column {}: {}; re-export the CSV as UTF-8",
                    i + 1,
                    dialect::describe_invalid_utf8(h, &e)
                ),
            )
        })?;
        header.push(nfc(h.trim()).into_owned());
    }
    if header.iter().all(|h| h.is_empty()) {
        return Err(err(Some(header_line), "empty file or empty header".into()));
    }
    // The header is not on line 1 after a `sep=` line or blank lines.
    let columns = detect_columns(path, &header, ov).map_err(|e| on_header_line(e, header_line))?;
    let file_col = columns.index(Field::File).ok_or_else(|| {
        let hint = Hint::NameColumn {
            field: Field::File,
            candidates: Vec::new(),
        };
        Error::MissingColumn {
            path: path.to_string(),
            wanted: String::new(),
            header: shown_header(&header),
        }
        .advised(
            hint.clone(),
            Text::new(format!(
                "file-name column (looked for: {}",
                Field::File.aliases().join(", ")
            ))
            .clause("; name it with ", hint, "")
            .plain(")"),
        )
    })?;
    let mut records = Vec::new();
    let mut blank_rows = 0;
    while rdr.read_byte_record(&mut rec).map_err(csv_err)? {
        let line = line_at(rec.position());
        if records.len() >= max_rows {
            return Err(csv_text::too_many_rows(path, line, max_rows));
        }
        if let Some(f) = rec.iter().find(|f| f.len() > max_field) {
            return Err(csv_text::field_over(
                path,
                line,
                format!("a field of {} bytes", f.len()),
                f.len(),
                max_field,
            )
            .into());
        }
        if dialect::is_blank(&rec) {
            blank_rows += 1;
            continue;
        }
        if rec.len() != header.len() {
            let split_on = if delimiter == b',' {
                String::new()
            } else {
                format!(" (fields split on {})", delimiter_name(delimiter))
            };
            return Err(err(
                Some(line),
                format!(
                    "row has {} fields, the header has {}{split_on}",
                    rec.len(),
                    header.len()
                ),
            ));
        }
        let mut row: Vec<&str> = Vec::with_capacity(header.len());
        for (i, f) in rec.iter().enumerate() {
            row.push(std::str::from_utf8(f).map_err(|e| {
                err(
                    Some(line),
                    format!(
                        "field {:?} (column {}): {}; re-export the CSV as UTF-8",
                        crate::vocab::untrusted::escape(&header[i]),
                        i + 1,
                        dialect::describe_invalid_utf8(f, &e)
                    ),
                )
            })?);
        }
        let cell = |f: Field| {
            columns
                .index(f)
                .and_then(|i| row.get(i).copied())
                .unwrap_or("")
        };
        let file = nfc(&file_name_of(row[file_col])).into_owned();
        let uploader = nonempty(&nfc(cell(Field::Uploader)));
        for (what, value) in [("file name", Some(&file)), ("uploader", uploader.as_ref())] {
            if let Some(v) = value.filter(|v| looks_damaged(v)) {
                return Err(err(
                    Some(line),
                    format!(
                        "{what} '{}' looks damaged by a legacy code page (runs of '?' / U+FFFD): re-export the CSV as UTF-8",
                        crate::vocab::untrusted::escape(v)
                    ),
                ));
            }
        }
        let license = nonempty(&strip_markup(&nfc(cell(Field::License))));
        let artist = nonempty(&strip_markup(&nfc(cell(Field::Artist))));
        let record = SourceRecord::new(
            split,
            line,
            &file,
            uploader.as_deref(),
            license.as_deref(),
            artist.as_deref(),
            nonempty(cell(Field::UploadDate)).as_deref(),
            nonempty(cell(Field::CaptureDate)).as_deref(),
        )
        .ok_or_else(|| err(Some(line), "the row's fields exceed 4 GiB".into()))?;
        records.push(record);
    }
    Ok(Metadata {
        path: path.to_string(),
        header,
        columns,
        records,
        blank_rows,
        dialect,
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
    fn a_row_is_one_buffer_and_reads_back_its_fields() {
        let r = SourceRecord::new(
            Split::Test,
            7,
            "a.jpg",
            Some("Rahim"),
            None,
            Some(""),
            Some("2019-03-01"),
            Some("circa 2006"),
        )
        .unwrap();
        assert_eq!(r.file(), "a.jpg");
        assert_eq!(r.uploader(), Some("Rahim"));
        assert_eq!((r.license(), r.artist()), (None, None));
        assert_eq!(r.upload_date(), Some("2019-03-01"));
        assert_eq!(r.capture_date(), Some("circa 2006"));
        assert_eq!(r.capture_year(), Some(2006));
        let row = r.to_row();
        assert_eq!(
            (row.file.as_str(), row.line, row.split),
            ("a.jpg", 7, Split::Test)
        );
        assert_eq!(row.artist, None);
        // The whole row: split, line, one boxed buffer and five offsets.
        assert!(std::mem::size_of::<SourceRecord>() <= 48);
        assert_eq!(
            serde_json::to_value(&r).unwrap(),
            serde_json::to_value(&row).unwrap()
        );
        let empty = SourceRecord::new(Split::Train, 2, "", None, None, None, None, None).unwrap();
        assert_eq!((empty.file(), empty.capture_date()), ("", None));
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
        assert_eq!(m.records[0].file(), "Baul singer, Kushtia (2019).jpg");
        assert_eq!(m.records[0].artist(), Some("Karim & Co"));
        assert_eq!(m.records[0].capture_year(), Some(2019));
        assert_eq!(m.records[1].file(), "কুষ্টিয়া.jpg");
        assert_eq!((m.records[0].line, m.records[1].line), (2, 3));
        assert_eq!(m.records[1].artist(), Some("multi line"));
        assert_eq!(m.records[1].capture_date(), None);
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
        assert_eq!(m.records[1].uploader(), Some("y"));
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
        assert_eq!(m.records[0].file(), "Foo bar.jpg");
        assert_eq!(m.records[0].uploader(), Some("z"));
        assert_eq!(file_name_of("%E0%A6%95%zz.jpg"), "ক%zz.jpg");
        assert_eq!(file_name_of("ক%"), "ক%");
    }

    fn parse_ov(text: &[u8], ov: &[(Field, &str)]) -> Result<Metadata> {
        let ov = ColumnOverrides(ov.iter().map(|(f, n)| (*f, n.to_string())).collect());
        parse_metadata("t.csv", text, Split::Train, &ov, 1 << 20)
    }

    #[test]
    fn semicolon_and_tab_delimiters_with_quotes() {
        let m =
            parse("filename;user;description\n\"a;1.jpg\";x;\"one, two\"\nb.jpg;y;3,5\n").unwrap();
        assert_eq!(m.dialect.delimiter, ';');
        assert_eq!(m.records.len(), 2);
        assert_eq!(m.records[0].file(), "a;1.jpg");
        assert_eq!(m.records[1].uploader(), Some("y"));
        let m = parse("filename\tuser\n\"a\tb.jpg\"\tx\r\nc.jpg\t\"q\"\"r\"\r\n").unwrap();
        assert_eq!(m.dialect.delimiter, '\t');
        assert_eq!(m.records[0].file(), "a\tb.jpg");
        assert_eq!(m.records[1].uploader(), Some("q\"r"));
        assert_eq!((m.records[0].line, m.records[1].line), (2, 3));
        // A ragged `;` row says what it was split on.
        let e = parse("filename;user\na.jpg;x\nb.jpg\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.csv:3: row has 1 fields, the header has 2 (fields split on ';')"
        );
    }

    #[test]
    fn excel_sep_line_keeps_line_numbers() {
        let m = parse("sep=;\r\nfilename;user\r\na.jpg;x\r\n").unwrap();
        assert!(m.dialect.sep_line);
        assert_eq!(m.dialect.delimiter, ';');
        assert_eq!(m.records[0].line, 3);
        let e = parse("sep=;\nfilename;user\na.jpg;x\nb.jpg\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:4: row has 1 fields"), "{e}");
    }

    #[test]
    fn utf16_with_bom_is_decoded() {
        let text = "filename\tuser\r\nকুষ্টিয়া.jpg\tAna\r\n\"x, y.jpg\"\tBo\r\n";
        for le in [true, false] {
            let mut b: Vec<u8> = if le {
                vec![0xFF, 0xFE]
            } else {
                vec![0xFE, 0xFF]
            };
            for u in text.encode_utf16() {
                b.extend_from_slice(&if le { u.to_le_bytes() } else { u.to_be_bytes() });
            }
            let m = parse_ov(&b, &[]).unwrap();
            let enc = if le {
                Encoding::Utf16Le
            } else {
                Encoding::Utf16Be
            };
            assert_eq!((m.dialect.encoding, m.dialect.delimiter), (enc, '\t'));
            assert_eq!(m.records[0].file(), "কুষ্টিয়া.jpg");
            assert_eq!(m.records[1].file(), "x, y.jpg");
            assert_eq!(m.records[1].line, 3);
        }
        // NUL bytes in what is not recognisably UTF-16 are an error, not column names.
        let e = parse_ov(b"\xe0\x00a\x00,\x00b\x00\n\x00", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("NUL bytes") && e.starts_with("t.csv:1:"), "{e}");
    }

    #[test]
    fn blank_rows_are_skipped_and_counted() {
        let m = parse("filename,user,x\n,,\na.jpg,u,1\n , ,\n,\n\nb.jpg,v,2\n,,\n").unwrap();
        assert_eq!(m.records.len(), 2);
        assert_eq!(m.blank_rows, 4);
        assert_eq!((m.records[0].line, m.records[1].line), (3, 7));
        let e = parse("filename,user\n,\n,\nb.jpg\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:4: row has 1 fields"), "{e}");
    }

    #[test]
    fn file_and_uploader_cells_are_nfc() {
        // "Café শোভা" decomposed: e + U+0301, and ো as U+09C7 U+09BE.
        let nfd = "filename,user\nCafe\u{301} \u{09b6}\u{09c7}\u{09be}\u{09ad}\u{09be}.jpg,Jose\u{301}\nb.jpg,Jos\u{e9}\n";
        let m = parse(nfd).unwrap();
        assert_eq!(
            m.records[0].file(),
            "Caf\u{e9} \u{09b6}\u{09cb}\u{09ad}\u{09be}.jpg"
        );
        assert_eq!(m.records[0].uploader(), m.records[1].uploader());
        // Percent-escaped NFD too.
        let m = parse("url,user\nhttps://x/Cafe%CC%81.jpg,a\n").unwrap();
        assert_eq!(m.records[0].file(), "Caf\u{e9}.jpg");
    }

    #[test]
    fn duplicate_columns_of_a_used_field_are_an_error() {
        let names = |c: &[&str]| c.iter().map(|c| c.to_string()).collect::<Vec<_>>();
        // The advice is the hint (the CLI spells it: src/cli/hint.rs tests).
        let e = parse("filename,Uploader,x,uploader\na.jpg,u,1,v\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv:1: columns 2 \"Uploader\" and 4 \"uploader\" are the same name after normalisation, \
             so either could be the uploader field"
        );
        assert_eq!(
            e.hint(),
            Some(&Hint::NameColumn {
                field: Field::Uploader,
                candidates: names(&["Uploader", "uploader"])
            })
        );
        let e = parse("file name,user,file_name\na.jpg,u,b.jpg\n").unwrap_err();
        assert!(
            e.to_string()
                .contains("columns 1 \"file name\" and 3 \"file_name\""),
            "{e}"
        );
        assert_eq!(
            e.hint(),
            Some(&Hint::NameColumn {
                field: Field::File,
                candidates: names(&["file name", "file_name"])
            })
        );
        // An override resolves it, by exact name or by number.
        let text = b"filename,Uploader,x,uploader\na.jpg,u,1,v\n";
        let m = parse_ov(text, &[(Field::Uploader, "uploader")]).unwrap();
        assert_eq!(m.records[0].uploader(), Some("v"));
        let m = parse_ov(text, &[(Field::Uploader, "#2")]).unwrap();
        assert_eq!(m.records[0].uploader(), Some("u"));
        // Two columns of exactly one name: only a number resolves them.
        let text = b"filename,user,user\na.jpg,u,v\n";
        let e = parse_ov(text, &[]).unwrap_err();
        assert_eq!(
            e.hint(),
            Some(&Hint::NameColumn {
                field: Field::Uploader,
                candidates: names(&["#2", "#3"])
            })
        );
        let e = parse_ov(text, &[(Field::Uploader, "user")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("all match the name \"user\""), "{e}");
        let m = parse_ov(text, &[(Field::Uploader, "#3")]).unwrap();
        assert_eq!(m.records[0].uploader(), Some("v"));
        assert!(parse_ov(text, &[(Field::Uploader, "#4")]).is_err());
        let e = parse("filename,user,User,USER\na.jpg,u,v,w\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("columns 2 \"user\" and 3 \"User\" and 4 \"USER\" are the same name after normalisation, so any could be"), "{e}");
        // Repeats of a column no field uses are fine, and so is a repeat of a
        // lower-preference alias once a better one is found.
        let m = parse("filename,user,notes,Notes,date,Date,date_taken\na.jpg,u,1,2,x,y,2019\n")
            .unwrap();
        assert_eq!(m.columns.name(Field::CaptureDate), Some("date_taken"));
    }

    #[test]
    fn names_damaged_by_a_code_page_are_errors() {
        let e = parse("filename,user\na.jpg,u\nMehedi ??? 27.jpg,u\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.csv:3: file name 'Mehedi ??? 27.jpg' looks damaged by a legacy code page \
             (runs of '?' / U+FFFD): re-export the CSV as UTF-8"
        );
        let e = parse("filename,user\na\u{fffd}.jpg,u\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:2: file name 'a\u{fffd}.jpg' looks damaged"),
            "{e}"
        );
        let e = parse("filename,user\na.jpg,????\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:2: uploader '????' looks damaged"),
            "{e}"
        );
        // One '?' is a character, not damage.
        assert_eq!(
            parse("filename,user\nWhy?.jpg,u?\n").unwrap().records.len(),
            1
        );
    }

    #[test]
    fn invalid_utf8_names_line_field_and_probable_encoding() {
        let e = parse_ov(b"filename,user\na.jpg,x\nCaf\xe9.jpg,y\n", &[])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.csv:3: field \"filename\" (column 1): invalid UTF-8 (byte 0xE9 at offset 3): \
             probably Windows-1252 / Latin-1 (it reads \"Café.jpg\" in that encoding); \
             re-export the CSV as UTF-8"
        );
        let e = parse_ov(b"filename,us\xe9r\na.jpg,x\n", &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:1: header column 2: invalid UTF-8"),
            "{e}"
        );
    }
}
