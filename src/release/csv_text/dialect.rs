//! How a CSV file is written: its text encoding and its field delimiter.
//!
//! Spreadsheets export "CSV" in several dialects: UTF-8 with or without a byte
//! order mark, UTF-16 ("Unicode text", usually tab-separated), `;` as the delimiter
//! where the decimal separator is a comma, an Excel `sep=;` first line. Everything
//! here turns such bytes into UTF-8 text and finds the delimiter; what cannot be
//! decoded is reported with the line and a guess at the real encoding.

use std::borrow::Cow;

use serde::Serialize;

/// The text encoding a CSV was read in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Encoding {
    /// UTF-8 without a byte order mark.
    Utf8,
    /// UTF-8 with a byte order mark (Excel's "CSV UTF-8").
    Utf8Bom,
    /// UTF-16, little-endian (Excel's "Unicode text"), with or without a BOM.
    Utf16Le,
    /// UTF-16, big-endian, with or without a BOM.
    Utf16Be,
}

impl Encoding {
    /// A name for messages.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Utf8 => "UTF-8",
            Encoding::Utf8Bom => "UTF-8 with BOM",
            Encoding::Utf16Le => "UTF-16LE",
            Encoding::Utf16Be => "UTF-16BE",
        }
    }
}

/// The delimiters tried by [`sniff_delimiter`], the default first.
pub(crate) const DELIMITERS: [u8; 3] = [b',', b';', b'\t'];

/// How many rows after the header [`sniff_delimiter`] looks at.
const SNIFF_ROWS: usize = 20;

/// How the file was written: the encoding it was decoded from and the delimiter used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Dialect {
    /// The encoding of the file's bytes.
    pub encoding: Encoding,
    /// The field delimiter.
    pub delimiter: char,
    /// Whether the file started with Excel's `sep=X` line (skipped).
    pub sep_line: bool,
}

/// Text decoded to UTF-8 bytes, or why not (a message without the file name).
pub struct Decoded<'a> {
    /// UTF-8 bytes (validated per field by the caller).
    pub bytes: Cow<'a, [u8]>,
    /// What they were decoded from.
    pub encoding: Encoding,
}

/// Decodes a text file to UTF-8 bytes: a UTF-8 BOM is dropped; UTF-16 with a BOM
/// (either byte order), or without one when its first characters are ASCII with
/// every other byte zero, is transcoded. Anything else is passed through as it is
/// (invalid UTF-8 is left for the caller to report per line and field, see
/// [`describe_invalid_utf8`]). The error, for undecodable UTF-16, names the line.
pub fn decode_text(bytes: &[u8]) -> Result<Decoded<'_>, (u64, String)> {
    if let Some(rest) = bytes.strip_prefix(b"\xEF\xBB\xBF") {
        return Ok(Decoded {
            bytes: Cow::Borrowed(rest),
            encoding: Encoding::Utf8Bom,
        });
    }
    let utf16 = if let Some(rest) = bytes.strip_prefix(b"\xFF\xFE") {
        Some((rest, Encoding::Utf16Le))
    } else if let Some(rest) = bytes.strip_prefix(b"\xFE\xFF") {
        Some((rest, Encoding::Utf16Be))
    } else {
        bomless_utf16(bytes).map(|e| (bytes, e))
    };
    match utf16 {
        Some((rest, encoding)) => Ok(Decoded {
            bytes: Cow::Owned(utf16_to_utf8(rest, encoding == Encoding::Utf16Le)?.into_bytes()),
            encoding,
        }),
        None => Ok(Decoded {
            bytes: Cow::Borrowed(bytes),
            encoding: Encoding::Utf8,
        }),
    }
}

/// UTF-16 without a BOM, recognised when its first line (or the first 32 code
/// units of it, at least two) is all non-zero ASCII characters with a zero high
/// byte: no UTF-8 text holds NUL bytes, and a CSV header is ASCII.
fn bomless_utf16(b: &[u8]) -> Option<Encoding> {
    let first_line = |lo: usize, hi: usize| {
        let mut n = 0;
        for p in b.chunks_exact(2).take(32) {
            if p[hi] != 0 || p[lo] == 0 || p[lo] >= 0x80 {
                return false;
            }
            n += 1;
            if p[lo] == b'\n' || p[lo] == b'\r' {
                break;
            }
        }
        n >= 2
    };
    if first_line(0, 1) {
        Some(Encoding::Utf16Le)
    } else if first_line(1, 0) {
        Some(Encoding::Utf16Be)
    } else {
        None
    }
}

fn utf16_to_utf8(b: &[u8], le: bool) -> Result<String, (u64, String)> {
    let units = b.chunks_exact(2).map(|p| {
        if le {
            u16::from_le_bytes([p[0], p[1]])
        } else {
            u16::from_be_bytes([p[0], p[1]])
        }
    });
    let name = if le { "UTF-16LE" } else { "UTF-16BE" };
    let mut out = String::with_capacity(b.len() / 2 + b.len() / 8);
    let mut line = 1u64;
    for c in char::decode_utf16(units) {
        match c {
            Ok(c) => {
                if c == '\n' {
                    line += 1;
                }
                out.push(c);
            }
            Err(e) => {
                return Err((
                    line,
                    format!(
                        "not valid {name}: unpaired surrogate 0x{:04X}; re-export the CSV as UTF-8",
                        e.unpaired_surrogate()
                    ),
                ))
            }
        }
    }
    if b.len() % 2 == 1 {
        return Err((
            line,
            format!(
                "not valid {name}: the file ends in the middle of a character (odd byte count; truncated?)"
            ),
        ));
    }
    Ok(out)
}

/// Excel's `sep=X` first line: the delimiter it names and the bytes after that line.
pub fn strip_sep_line(text: &[u8]) -> Option<(u8, &[u8])> {
    let rest = text.strip_prefix(b"sep=")?;
    let (&d, rest) = rest.split_first()?;
    let rest = rest
        .strip_prefix(b"\r\n")
        .or_else(|| rest.strip_prefix(b"\n"))
        .or_else(|| rest.strip_prefix(b"\r"))?;
    (d.is_ascii() && d != b'"' && !d.is_ascii_alphanumeric()).then_some((d, rest))
}

/// The delimiter of a CSV's text: of `,`, `;` and tab, the one that splits the
/// header line into the most fields (at least two) and splits each of the next
/// rows (up to 20, rows of empty fields left out) into as many; a delimiter whose
/// rows disagree with its header loses to one whose rows agree. Quoted fields are
/// honoured. `,` when no candidate splits the header.
pub fn sniff_delimiter(text: &[u8]) -> u8 {
    let mut best: Option<(bool, usize, u8)> = None;
    for d in DELIMITERS {
        let mut rdr = csv::ReaderBuilder::new()
            .delimiter(d)
            .has_headers(false)
            .flexible(true)
            .from_reader(text);
        let mut rec = csv::ByteRecord::new();
        let header = match rdr.read_byte_record(&mut rec) {
            Ok(true) => rec.len(),
            _ => continue,
        };
        if header < 2 {
            continue;
        }
        let mut consistent = true;
        let mut seen = 0;
        while seen < SNIFF_ROWS {
            match rdr.read_byte_record(&mut rec) {
                Ok(true) => {}
                _ => break,
            }
            if is_blank(&rec) {
                continue;
            }
            seen += 1;
            if rec.len() != header {
                consistent = false;
                break;
            }
        }
        let better = match best {
            None => true,
            Some((c, n, _)) => (consistent, header) > (c, n),
        };
        if better {
            best = Some((consistent, header, d));
        }
    }
    best.map_or(b',', |(_, _, d)| d)
}

/// Whether every field of a record is empty or whitespace (a spreadsheet's `,,,,` row).
pub(crate) fn is_blank(rec: &csv::ByteRecord) -> bool {
    rec.iter().all(|f| f.iter().all(u8::is_ascii_whitespace))
}

/// Windows-1252's characters for the bytes 0x80–0x9F (`None`: undefined there).
const CP1252_HIGH: [Option<char>; 32] = [
    Some('€'),
    None,
    Some('‚'),
    Some('ƒ'),
    Some('„'),
    Some('…'),
    Some('†'),
    Some('‡'),
    Some('ˆ'),
    Some('‰'),
    Some('Š'),
    Some('‹'),
    Some('Œ'),
    None,
    Some('Ž'),
    None,
    None,
    Some('‘'),
    Some('’'),
    Some('“'),
    Some('”'),
    Some('•'),
    Some('–'),
    Some('—'),
    Some('˜'),
    Some('™'),
    Some('š'),
    Some('›'),
    Some('œ'),
    None,
    Some('ž'),
    Some('Ÿ'),
];

/// The bytes read as Windows-1252 (Latin-1 for 0xA0–0xFF), if every byte is
/// defined there and there are no control characters other than tab.
fn as_cp1252(b: &[u8]) -> Option<String> {
    b.iter()
        .map(|&c| match c {
            0x80..=0x9F => CP1252_HIGH[usize::from(c - 0x80)],
            b'\t' | 0x20..=0x7E | 0xA0..=0xFF => Some(char::from(c)),
            _ => None,
        })
        .collect()
}

/// Up to `max` characters of `s`, with `…` when cut.
fn preview(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// What is wrong with a field that is not valid UTF-8 and what it probably is:
/// the first bad byte and, when the field reads as Windows-1252 / Latin-1, what it
/// would say in that encoding. No file, line or column: the caller adds them.
pub(crate) fn describe_invalid_utf8(field: &[u8], err: &std::str::Utf8Error) -> String {
    let at = err.valid_up_to();
    let byte = field.get(at).copied().unwrap_or(0);
    let guess = if field.contains(&0) {
        "it holds NUL bytes: UTF-16 without a byte order mark, or not text".to_string()
    } else if let Some(s) = as_cp1252(field) {
        format!(
            "probably Windows-1252 / Latin-1 (it reads {:?} in that encoding)",
            preview(&s, 60)
        )
    } else {
        "probably a legacy single-byte code page".to_string()
    };
    format!("invalid UTF-8 (byte 0x{byte:02X} at offset {at}): {guess}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn utf16(s: &str, le: bool, bom: bool) -> Vec<u8> {
        let mut out = Vec::new();
        if bom {
            out.extend_from_slice(if le { b"\xFF\xFE" } else { b"\xFE\xFF" });
        }
        for u in s.encode_utf16() {
            out.extend_from_slice(&if le { u.to_le_bytes() } else { u.to_be_bytes() });
        }
        out
    }

    #[test]
    fn decodes_boms_and_utf16() {
        let text = "filename\tuser\nকুষ্টিয়া.jpg\tAna\n";
        for (le, bom) in [(true, true), (false, true), (true, false), (false, false)] {
            let b = utf16(text, le, bom);
            let d = decode_text(&b).unwrap();
            assert_eq!(std::str::from_utf8(&d.bytes).unwrap(), text, "{le} {bom}");
            let want = if le {
                Encoding::Utf16Le
            } else {
                Encoding::Utf16Be
            };
            assert_eq!(d.encoding, want);
        }
        let d = decode_text(b"\xEF\xBB\xBFa,b\n").unwrap();
        assert_eq!(
            (&d.bytes[..], d.encoding),
            (&b"a,b\n"[..], Encoding::Utf8Bom)
        );
        let d = decode_text("a,b\nকু,x\n".as_bytes()).unwrap();
        assert_eq!(d.encoding, Encoding::Utf8);
        assert!(matches!(d.bytes, Cow::Borrowed(_)));
        // A lone surrogate on line 2; an odd byte count.
        let mut b = utf16("a,b\n", true, true);
        b.extend_from_slice(&0xD800u16.to_le_bytes());
        let (line, msg) = decode_text(&b).err().unwrap();
        assert_eq!(line, 2);
        assert!(msg.contains("UTF-16LE") && msg.contains("0xD800"), "{msg}");
        let mut b = utf16("a,b\n", false, true);
        b.push(b'x');
        let (_, msg) = decode_text(&b).err().unwrap();
        assert!(msg.contains("odd byte count"), "{msg}");
    }

    #[test]
    fn sniffs_the_delimiter() {
        assert_eq!(sniff_delimiter(b"a,b,c\n1,2,3\n"), b',');
        assert_eq!(sniff_delimiter(b"a;b;c\n1,5;2;3\n"), b';');
        assert_eq!(sniff_delimiter(b"a\tb\tc\n\"x\ty\"\t2\t3\n"), b'\t');
        // A comma inside a quoted `;` field; a header with one `,` in a name.
        assert_eq!(
            sniff_delimiter(b"file;\"user, name\";c\n\"a;b\";x;y\n;;\n"),
            b';'
        );
        // No delimiter at all, or only one column: the default.
        assert_eq!(sniff_delimiter(b"filename\na.jpg\n"), b',');
        assert_eq!(sniff_delimiter(b""), b',');
        // Equal header counts: the rows decide; a tie goes to the comma.
        assert_eq!(sniff_delimiter(b"a,b;c\n1,2\n"), b',');
        assert_eq!(sniff_delimiter(b"a,b;c\n1;2\n"), b';');
    }

    #[test]
    fn sep_line() {
        assert_eq!(
            strip_sep_line(b"sep=;\r\na;b\n"),
            Some((b';', &b"a;b\n"[..]))
        );
        assert_eq!(
            strip_sep_line(b"sep=\t\na\tb\n"),
            Some((b'\t', &b"a\tb\n"[..]))
        );
        assert_eq!(strip_sep_line(b"sep=;x\n"), None);
        assert_eq!(strip_sep_line(b"separator,b\n"), None);
    }

    fn describe(b: &[u8]) -> String {
        describe_invalid_utf8(b, &std::str::from_utf8(b).unwrap_err())
    }

    #[test]
    fn guesses_the_encoding_of_bad_bytes() {
        let m = describe(b"Caf\xe9 \x80.jpg");
        assert_eq!(
            m,
            "invalid UTF-8 (byte 0xE9 at offset 3): probably Windows-1252 / Latin-1 (it reads \"Café €.jpg\" in that encoding)"
        );
        let m = describe(b"a\x81b");
        assert!(
            m.ends_with("probably a legacy single-byte code page"),
            "{m}"
        );
        let m = describe(b"a\x00\xffb");
        assert!(m.contains("NUL bytes"), "{m}");
    }
}
