//! Printers: every report is one serialisable struct, rendered as a table,
//! JSON, CSV or Markdown from the same data so the formats cannot drift apart.

use comfy_table::{presets, ContentArrangement, Table, TableStyle};
use serde::Serialize;

/// Output format shared by every subcommand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Format {
    /// Human-readable tables (comfy-table).
    #[default]
    Table,
    /// Exactly one JSON document: the report struct itself.
    Json,
    /// The report's tables as CSV blocks.
    Csv,
    /// The report's tables as Markdown (pastes into a paper or a README).
    Markdown,
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "table" => Ok(Format::Table),
            "json" => Ok(Format::Json),
            "csv" => Ok(Format::Csv),
            "markdown" | "md" => Ok(Format::Markdown),
            other => Err(format!(
                "unknown format {other:?} (expected table, json, csv or markdown)"
            )),
        }
    }
}

/// Most characters of one untrusted value (a name or CSV field from the release)
/// shown in a table or message.
pub const MAX_SHOWN_CHARS: usize = 200;

/// Untrusted text made safe to print: control characters (ESC sequences that
/// would retitle or clear a terminal, newlines, NUL…) shown escaped (`\u{1b}`),
/// and cut to [`MAX_SHOWN_CHARS`] characters with `…`.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(4 * MAX_SHOWN_CHARS));
    for (i, c) in s.chars().enumerate() {
        if i == MAX_SHOWN_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A table of strings: the common shape every report renders to.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TableData {
    /// Printed above the table (as `# title` in CSV, `### title` in Markdown).
    pub title: Option<String>,
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl TableData {
    /// A table with a title and a header.
    pub fn new<S: Into<String>>(title: Option<&str>, header: impl IntoIterator<Item = S>) -> Self {
        Self {
            title: title.map(str::to_string),
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row.
    pub fn push<S: Into<String>>(&mut self, row: impl IntoIterator<Item = S>) {
        self.rows.push(row.into_iter().map(Into::into).collect());
    }
}

/// A report: serialisable as a whole (JSON), and renderable as tables.
pub trait Report: Serialize {
    /// The tables that show this report to a person; CSV and Markdown use them too.
    fn tables(&self) -> Vec<TableData>;

    /// Free text printed after the tables in table mode (details, notes); empty by default.
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Renders a report in the chosen format. The result ends with a newline.
pub fn render<R: Report + ?Sized>(report: &R, format: Format) -> String {
    match format {
        Format::Json => {
            let mut s = serde_json::to_string_pretty(report)
                .unwrap_or_else(|e| format!("{{\"error\": \"serialisation failed: {e}\"}}"));
            s.push('\n');
            s
        }
        Format::Table => {
            let mut out = String::new();
            for t in report.tables() {
                if let Some(title) = &t.title {
                    out.push_str(title);
                    out.push('\n');
                }
                out.push_str(&comfy(
                    &t,
                    presets::UTF8_FULL_CONDENSED,
                    ContentArrangement::Dynamic,
                ));
                out.push_str("\n\n");
            }
            for n in report.notes() {
                out.push_str(&n);
                out.push('\n');
            }
            out
        }
        Format::Markdown => {
            let mut out = String::new();
            for t in report.tables() {
                if let Some(title) = &t.title {
                    out.push_str(&format!("### {title}\n\n"));
                }
                out.push_str(&markdown(&t));
                out.push('\n');
            }
            out
        }
        Format::Csv => {
            let mut out = String::new();
            let tables = report.tables();
            let many = tables.len() > 1;
            for (i, t) in tables.iter().enumerate() {
                if i > 0 {
                    out.push('\n');
                }
                if many {
                    if let Some(title) = &t.title {
                        out.push_str(&format!("# {title}\n"));
                    }
                }
                out.push_str(&csv_block(t));
            }
            out
        }
    }
}

/// A cell for a terminal: control characters other than the line breaks a cell
/// may hold (names and CSV fields from the release can carry ESC sequences that
/// would retitle or clear the terminal) shown escaped, as [`escape`] does.
fn printable(cell: &str) -> String {
    let mut out = String::with_capacity(cell.len());
    for c in cell.chars() {
        if c.is_control() && c != '\n' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

fn comfy(t: &TableData, style: TableStyle, arrangement: ContentArrangement) -> String {
    let mut table = Table::new();
    table
        .load_style(style)
        .set_content_arrangement(arrangement)
        .set_header(t.header.iter().map(|h| printable(h)));
    for r in &t.rows {
        table.add_row(r.iter().map(|c| printable(c)));
    }
    table.to_string()
}

fn markdown(t: &TableData) -> String {
    let esc = |s: &String| s.replace('|', "\\|").replace(['\n', '\r'], " ");
    let t = TableData {
        title: None,
        header: t.header.iter().map(esc).collect(),
        rows: t.rows.iter().map(|r| r.iter().map(esc).collect()).collect(),
    };
    let mut s = comfy(&t, presets::ASCII_MARKDOWN, ContentArrangement::Disabled);
    s.push('\n');
    s
}

fn csv_block(t: &TableData) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    // Writing to a Vec cannot fail.
    let _ = w.write_record(&t.header);
    for r in &t.rows {
        let _ = w.write_record(r);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// Formats a float with a fixed number of decimals, `-` for NaN/missing.
pub fn fmt_f(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "-".to_string()
    }
}

/// Formats a share (0–1) as a percentage with `decimals` decimals, `-` for NaN.
pub fn fmt_pct(share: f64, decimals: usize) -> String {
    if share.is_finite() {
        format!("{:.decimals$}%", 100.0 * share)
    } else {
        "-".to_string()
    }
}

/// Formats an optional float.
pub fn fmt_opt(v: Option<f64>, decimals: usize) -> String {
    v.map(|x| fmt_f(x, decimals)).unwrap_or_else(|| "-".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_show_control_characters_escaped() {
        let mut t = TableData::new(Some("t"), ["name", "n"]);
        t.push(["evil\u{1b}]0;pwned\u{7}.jpg", "1"]);
        t.push(["two\nlines", "2"]);
        struct R(TableData);
        impl Serialize for R {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str("r")
            }
        }
        impl Report for R {
            fn tables(&self) -> Vec<TableData> {
                vec![self.0.clone()]
            }
        }
        for f in [Format::Table, Format::Markdown] {
            let out = render(&R(t.clone()), f);
            assert!(
                !out.contains('\u{1b}') && !out.contains('\u{7}'),
                "{f:?}: {out:?}"
            );
            assert!(
                out.contains("evil\\u{1b}]0;pwned\\u{7}.jpg"),
                "{f:?}: {out}"
            );
        }
        // A line break inside a cell stays one in a terminal table.
        assert!(render(&R(t), Format::Table).contains("lines"));
    }

    #[test]
    fn untrusted_text_is_escaped_and_bounded() {
        assert_eq!(
            escape("a\u{1b}]0;pwned\u{7}b\nc"),
            "a\\u{1b}]0;pwned\\u{7}b\\nc"
        );
        assert_eq!(escape("জেলে 27.jpg"), "জেলে 27.jpg");
        let long = "x".repeat(500);
        assert_eq!(escape(&long).chars().count(), MAX_SHOWN_CHARS + 1);
        assert!(escape(&long).ends_with('…'));
    }

    #[derive(Serialize)]
    struct R {
        n: u32,
    }
    impl Report for R {
        fn tables(&self) -> Vec<TableData> {
            let mut t = TableData::new(Some("t"), ["a", "b"]);
            t.push([self.n.to_string(), "x,y".to_string()]);
            vec![t]
        }
    }

    #[test]
    fn percentages_and_missing_values() {
        assert_eq!(fmt_pct(0.5, 2), "50.00%");
        assert_eq!(fmt_pct(1.0 / 3.0, 1), "33.3%");
        assert_eq!(fmt_pct(f64::NAN, 2), "-");
    }

    #[test]
    fn formats_agree() {
        let r = R { n: 7 };
        assert_eq!(render(&r, Format::Csv), "a,b\n7,\"x,y\"\n");
        assert!(
            render(&r, Format::Markdown).contains("| 7 | x,y |"),
            "{}",
            render(&r, Format::Markdown)
        );
        assert_eq!(render(&r, Format::Json).trim(), "{\n  \"n\": 7\n}");
        assert!(render(&r, Format::Table).contains('7'));
    }
}

#[cfg(feature = "plot")]
pub mod overlay;
#[cfg(feature = "plot")]
pub mod plot;
#[cfg(feature = "plot")]
pub mod text;
