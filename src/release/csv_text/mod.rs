//! The text of a CSV file, under both CSV parsers (the metadata's and eval's
//! predictions'): its encoding and dialect ([`dialect`]), line ends made one,
//! the line of a record from its byte offset, the bounds on lines and rows, and
//! percent-decoding of URL-encoded cells.

pub mod dialect;

use crate::error::hint::Limit;
use crate::error::{Error, LimitExceeded};

/// The line numbers of a CSV text from byte offsets. The csv crate's own line
/// count misses blank lines, drifts on CRLF and stands still on a lone CR (which
/// it takes as a record end); this counts LF, CRLF and a lone CR as one line end.
pub(crate) struct LineIndex<'a> {
    bytes: &'a [u8],
    /// Where each line ends (its `\n`, or a lone `\r`).
    ends: Vec<usize>,
    /// Lines before `bytes` in the file (an Excel `sep=` line cut off).
    before: u64,
}

impl<'a> LineIndex<'a> {
    /// The index of `bytes`, whose first line is line `before + 1` of the file.
    pub(crate) fn new(bytes: &'a [u8], before: u64) -> Self {
        let ends = bytes
            .iter()
            .enumerate()
            .filter(|&(i, b)| *b == b'\n' || (*b == b'\r' && bytes.get(i + 1) != Some(&b'\n')))
            .map(|(i, _)| i)
            .collect();
        Self {
            bytes,
            ends,
            before,
        }
    }

    /// The 1-based line of the record at `pos` (the csv crate's position, which
    /// may point at the line end before the record: skipped); 0 without one.
    pub(crate) fn line(&self, pos: Option<&csv::Position>) -> u64 {
        let Some(pos) = pos else { return 0 };
        let mut at = usize::try_from(pos.byte())
            .unwrap_or(usize::MAX)
            .min(self.bytes.len());
        while at < self.bytes.len() && matches!(self.bytes[at], b'\r' | b'\n') {
            at += 1;
        }
        1 + self.ends.partition_point(|&n| n < at) as u64 + self.before
    }
}

/// CRLF and a lone CR (both line ends to the csv crate) become LF.
pub(crate) fn crlf_to_lf(b: &[u8]) -> Vec<u8> {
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

/// The first line of `bytes` (line `first` of `path` and on) longer than
/// [`crate::release::limits::CSV_LINE_FIELDS`] fields of `max_field` bytes:
/// refused before the csv crate splits it (a line of commas is millions of fields).
pub(crate) fn long_line(path: &str, bytes: &[u8], max_field: usize, first: u64) -> Option<Error> {
    let max_line = max_field.saturating_mul(crate::release::limits::CSV_LINE_FIELDS);
    crate::release::limits::long_line(path, bytes, max_line, first).map(Error::from)
}

/// A field on `line` of `path` over [`Limits::max_csv_field_bytes`]
/// ([`crate::release::limits::Limits`]): `what`, of `got` bytes.
pub(crate) fn field_over(
    path: &str,
    line: u64,
    what: String,
    got: usize,
    max_field: usize,
) -> LimitExceeded {
    LimitExceeded::new(
        Limit::CsvField,
        format!("{path}:{line}"),
        what,
        Some(got as u64),
        max_field as u64,
    )
}

/// The refusal of a CSV of more than `max_rows` data rows, at `line` of `path`
/// (the row past the bound).
pub(crate) fn too_many_rows(path: &str, line: u64, max_rows: usize) -> Error {
    let max = max_rows as u64;
    LimitExceeded::new(
        Limit::CsvRows,
        format!("{path}:{line}"),
        format!("{} rows or more", max.saturating_add(1)),
        None,
        max,
    )
    .into()
}

/// A cell's `%XX` escapes decoded (a Wikimedia Commons file URL); the cell as
/// it is when they do not decode to UTF-8.
pub(crate) fn percent_decoded(s: &str) -> String {
    match percent_encoding::percent_decode_str(s).decode_utf8() {
        Ok(d) => d.into_owned(),
        Err(_) => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_count_lf_crlf_and_a_lone_cr() {
        let text = b"h\na\r\nb\rc\n\nd";
        let ix = LineIndex::new(text, 0);
        let at = |byte: u64| {
            let mut p = csv::Position::new();
            p.set_byte(byte);
            ix.line(Some(&p))
        };
        assert_eq!(at(0), 1);
        assert_eq!(at(2), 2); // "a"
        assert_eq!(at(5), 3); // "b", after CRLF
        assert_eq!(at(7), 4); // "c", after a lone CR
        assert_eq!(at(10), 6); // "d", after a blank line
        assert_eq!(at(1), 2); // at a line end: the record after it
        assert_eq!(
            LineIndex::new(b"x\ny", 1).line(Some(&{
                let mut p = csv::Position::new();
                p.set_byte(2);
                p
            })),
            3
        );
        assert_eq!(ix.line(None), 0);
        assert_eq!(crlf_to_lf(b"a\r\nb\rc"), b"a\nb\nc");
    }

    #[test]
    fn percent_escapes_decode_to_utf8_or_stay() {
        assert_eq!(percent_decoded("A%20B_%E0%A6%95.jpg"), "A B_ক.jpg");
        assert_eq!(percent_decoded("100%"), "100%");
        assert_eq!(percent_decoded("%zz"), "%zz");
        // %FF alone is no UTF-8: the cell as it is.
        assert_eq!(percent_decoded("a%FFb"), "a%FFb");
    }
}
