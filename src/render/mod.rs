//! Printers: every report is one serialisable struct, rendered as a table,
//! JSON, CSV or Markdown from the same data so the formats cannot drift apart.

#[cfg(feature = "table")]
use comfy_table::{
    presets, ColumnConstraint, ContentArrangement, Table as Comfy, TableStyle, Width,
};
use serde::Serialize;

pub use crate::vocab::Format;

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

pub use crate::vocab::untrusted::{escape, is_unsafe_char, push_safe, MAX_SHOWN_CHARS};

pub(crate) mod table;
pub use table::{Cell, Column, Table, View};

/// Whole output text for a terminal: every [`is_unsafe_char`] but the line
/// feed escaped, nothing cut (CSV or `sha256sum` lines printed to a
/// terminal; written to a file or a pipe they stay as they are).
pub fn terminal_safe(s: &str) -> String {
    printable(s)
}

/// A table of strings: the common shape every report renders to.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TableData {
    /// Printed above the table (as `### title` in Markdown; never in CSV).
    pub title: Option<String>,
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
    /// The table's machine name (`counts`, `leaderboard`…): how `--table NAME`
    /// picks it among a report's [`Report::data_tables`].
    pub name: String,
    /// Columns of free text (a message, a reason) that may wrap at word
    /// boundaries on a narrow terminal; every other column keeps its width, so
    /// a number, an id or a file name is never broken across lines.
    pub free_text: Vec<usize>,
}

impl TableData {
    /// A table with a title and a header.
    pub fn new<S: Into<String>>(title: Option<&str>, header: impl IntoIterator<Item = S>) -> Self {
        Self {
            title: title.map(str::to_string),
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
            name: String::new(),
            free_text: Vec::new(),
        }
    }

    /// The table with its machine name set.
    pub fn named(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }

    /// The table with column `col` marked as free text (see [`TableData::free_text`]).
    pub fn wrapping(mut self, col: &str) -> Self {
        if let Some(i) = self.header.iter().position(|h| h == col) {
            self.free_text.push(i);
        }
        self
    }

    /// Appends a row.
    pub fn push<S: Into<String>>(&mut self, row: impl IntoIterator<Item = S>) {
        self.rows.push(row.into_iter().map(Into::into).collect());
    }
}

/// A report: serialisable as a whole (JSON), and renderable as tables.
pub trait Report: Serialize {
    /// The report's tables, each built once from typed cells (see [`table`]):
    /// shown to a person in table and Markdown output ([`Report::person_tables`]),
    /// to machines in CSV and `--table NAME` ([`Report::data_tables`]).
    fn tables(&self) -> Vec<Table>;

    /// Free text printed after the tables (details, notes, the verdict): after
    /// the tables in table output, as paragraphs in Markdown, as the `notes`
    /// field in JSON, never in CSV. Empty by default.
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }

    /// The tables as a person sees them (table and Markdown output): numbers
    /// rounded to their digits, `-` for a missing value. Derived from
    /// [`Report::tables`]; not meant to be overridden.
    fn person_tables(&self) -> Vec<TableData> {
        self.tables()
            .iter()
            .filter_map(|t| t.view(View::Person))
            .collect()
    }

    /// The tables for machines (CSV, `--table NAME`): each named, rectangular,
    /// one value per cell (an interval is two columns, a count its own column),
    /// numbers at full precision (shortest round-trip) and missing values empty.
    /// The first is the one written when no table is named; a table without a
    /// name is `table1`, `table2`… by its place. Derived from
    /// [`Report::tables`]; not meant to be overridden.
    fn data_tables(&self) -> Vec<TableData> {
        self.tables()
            .iter()
            .filter_map(|t| t.view(View::Data))
            .enumerate()
            .map(|(i, mut t)| {
                if t.name.is_empty() {
                    t.name = format!("table{}", i + 1);
                }
                t
            })
            .collect()
    }
}

#[cfg(test)]
/// The names of a report's data tables, in order (the first is the default).
pub(crate) fn table_names<R: Report + ?Sized>(report: &R) -> Vec<String> {
    report.data_tables().into_iter().map(|t| t.name).collect()
}

/// How [`render_with`] renders.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// The format.
    pub format: Format,
    /// One data table by name (see [`Report::data_tables`]): all formats but
    /// JSON. `None`: every table (CSV: the first data table).
    pub table: Option<String>,
    /// Terminal width for table output: free-text columns wrap to fit it.
    /// `None`: nothing is wrapped (output that is not a terminal).
    pub width: Option<u16>,
    /// Colour the statuses of table output (PASS green, WARN yellow, FAIL red).
    pub color: bool,
}

/// Renders a report in the chosen format. The result ends with a newline.
pub fn render<R: Report + ?Sized>(report: &R, format: Format) -> String {
    let opts = RenderOptions {
        format,
        ..RenderOptions::default()
    };
    // Without a table name, rendering cannot fail.
    render_with(report, &opts).unwrap_or_default()
}

/// The data table of `report` named `name`; the error lists the names there are.
pub(crate) fn find_table<R: Report + ?Sized>(report: &R, name: &str) -> crate::Result<TableData> {
    let tables = report.data_tables();
    let names: Vec<String> = tables.iter().map(|t| t.name.clone()).collect();
    tables.into_iter().find(|t| t.name == name).ok_or_else(|| {
        crate::error::OptionError::NoTable {
            name: escape(name),
            tables: names,
        }
        .into()
    })
}

/// Renders a report as `opts` asks. Fails only when `opts.table` names no
/// table of the report, or a table is asked of JSON output.
pub fn render_with<R: Report + ?Sized>(report: &R, opts: &RenderOptions) -> crate::Result<String> {
    if let Some(name) = &opts.table {
        if opts.format == Format::Json {
            return Err(crate::error::OptionError::TableOfJson.into());
        }
        let t = find_table(report, name)?;
        return Ok(render_table(&t, opts));
    }
    Ok(match opts.format {
        Format::Json => json(report),
        Format::Table => {
            let mut out = String::new();
            for t in report.person_tables() {
                out.push_str(&terminal_table(&t, opts));
            }
            for n in report.notes() {
                // Notes quote release text (file names, CSV fields): escaped on a
                // terminal, a pipe or a file alike.
                out.push_str(&printable(&n));
                out.push('\n');
            }
            out
        }
        Format::Markdown => {
            let mut out = String::new();
            for t in report.person_tables() {
                out.push_str(&markdown_table(&t));
            }
            for n in report.notes() {
                out.push_str(&markdown_text(&n));
                out.push_str("\n\n");
            }
            out
        }
        Format::Csv => report
            .data_tables()
            .first()
            .map(csv_block)
            .unwrap_or_default(),
    })
}

/// One table alone in `opts.format` (JSON: an array of objects, one per row).
pub fn render_table(t: &TableData, opts: &RenderOptions) -> String {
    match opts.format {
        Format::Csv => csv_block(t),
        Format::Markdown => markdown_table(t),
        Format::Table => terminal_table(t, opts),
        Format::Json => {
            let rows: Vec<serde_json::Map<String, serde_json::Value>> = t
                .rows
                .iter()
                .map(|r| {
                    t.header
                        .iter()
                        .cloned()
                        .zip(r.iter().map(|c| serde_json::Value::String(c.clone())))
                        .collect()
                })
                .collect();
            let mut s = serde_json::to_string_pretty(&rows).unwrap_or_default();
            s.push('\n');
            s
        }
    }
}

/// The report's JSON, with its notes added as a `notes` field (when it has
/// notes and no field of that name).
fn json<R: Report + ?Sized>(report: &R) -> String {
    #[derive(Serialize)]
    struct WithNotes<'a, R: Serialize + ?Sized> {
        #[serde(flatten)]
        report: &'a R,
        notes: &'a [String],
    }
    let notes = report.notes();
    let plain = || {
        serde_json::to_string_pretty(report)
            .unwrap_or_else(|e| format!("{{\"error\": \"serialisation failed: {e}\"}}"))
    };
    let mut s = if notes.is_empty() {
        plain()
    } else {
        match serde_json::to_value(report) {
            Ok(serde_json::Value::Object(m)) if !m.contains_key("notes") => {
                serde_json::to_string_pretty(&WithNotes {
                    report,
                    notes: &notes,
                })
                .unwrap_or_else(|_| plain())
            }
            _ => plain(),
        }
    };
    s.push('\n');
    s
}

/// A note or title as Markdown text: control characters escaped, a line break
/// kept as one.
fn markdown_text(s: &str) -> String {
    printable(s).replace('\n', "  \n")
}

fn terminal_table(t: &TableData, opts: &RenderOptions) -> String {
    let mut out = String::new();
    if let Some(title) = &t.title {
        out.push_str(&printable(title));
        out.push('\n');
    }
    #[cfg(feature = "table")]
    out.push_str(&comfy(
        t,
        presets::UTF8_FULL_CONDENSED,
        opts.width,
        opts.color,
    ));
    #[cfg(not(feature = "table"))]
    {
        let _ = opts;
        out.push_str(markdown(t).trim_end());
    }
    out.push_str("\n\n");
    out
}

fn markdown_table(t: &TableData) -> String {
    let mut out = String::new();
    if let Some(title) = &t.title {
        out.push_str(&format!("### {}\n\n", markdown_text(title)));
    }
    out.push_str(&markdown(t));
    out.push('\n');
    out
}

/// A cell for a terminal: control characters other than the line breaks a cell
/// may hold (names and CSV fields from the release can carry ESC sequences that
/// would retitle or clear the terminal) shown escaped, as [`escape`] does.
fn printable(cell: &str) -> String {
    let mut out = String::with_capacity(cell.len());
    for c in cell.chars() {
        if c == '\n' {
            out.push(c);
        } else {
            push_safe(&mut out, c);
        }
    }
    out
}

/// Most characters of one cell of a terminal or Markdown table: a cell of
/// release text (a 100,000-character path) is cut there with `…`, so one
/// value cannot make a table of megabytes.
pub const MAX_CELL_CHARS: usize = 4 * MAX_SHOWN_CHARS;

#[cfg(feature = "table")]
fn cut_cell(cell: &str) -> std::borrow::Cow<'_, str> {
    match cell.char_indices().nth(MAX_CELL_CHARS) {
        None => std::borrow::Cow::Borrowed(cell),
        Some((at, _)) => std::borrow::Cow::Owned(format!("{}…", &cell[..at])),
    }
}

/// Display width of the longest word (run without whitespace) of a cell.
#[cfg(feature = "table")]
fn longest_word(s: &str) -> usize {
    s.split_whitespace()
        .map(unicode_width::UnicodeWidthStr::width)
        .max()
        .unwrap_or(0)
}

#[cfg(feature = "table")]
fn styled(text: String, header: &str, color: bool) -> comfy_table::Cell {
    use comfy_table::Color;
    let cell = comfy_table::Cell::new(&text);
    if !color || !header.eq_ignore_ascii_case("status") {
        return cell;
    }
    match text.to_ascii_uppercase().as_str() {
        "PASS" => cell.fg(Color::Green),
        "WARN" => cell.fg(Color::Yellow),
        "FAIL" => cell.fg(Color::Red),
        _ => cell,
    }
}

#[cfg(feature = "table")]
fn comfy(t: &TableData, style: TableStyle, width: Option<u16>, color: bool) -> String {
    let mut table = Comfy::new();
    table.load_style(style).force_no_tty();
    if color {
        table.enforce_styling();
    }
    table.set_header(t.header.iter().map(|h| printable(&cut_cell(h))));
    for r in &t.rows {
        table.add_row(r.iter().enumerate().map(|(i, c)| {
            styled(
                printable(&cut_cell(c)),
                t.header.get(i).map_or("", |h| h),
                color,
            )
        }));
    }
    match width {
        Some(w) => {
            table
                .set_content_arrangement(ContentArrangement::Dynamic)
                .set_width(w);
            let constraints: Vec<ColumnConstraint> = (0..t.header.len())
                .map(|i| {
                    if t.free_text.contains(&i) {
                        // At least as wide as its longest word: wrapping happens
                        // at word boundaries only.
                        let longest = std::iter::once(&t.header[i])
                            .chain(t.rows.iter().filter_map(|r| r.get(i)))
                            .map(|c| longest_word(&printable(c)))
                            .max()
                            .unwrap_or(0);
                        // The boundary counts the cell's padding (one space each side).
                        ColumnConstraint::LowerBoundary(Width::Fixed(
                            u16::try_from(longest + 2).unwrap_or(u16::MAX),
                        ))
                    } else {
                        ColumnConstraint::ContentWidth
                    }
                })
                .collect();
            table.set_constraints(constraints);
        }
        None => {
            table.set_content_arrangement(ContentArrangement::Disabled);
        }
    }
    table.to_string()
}

fn markdown(t: &TableData) -> String {
    let esc = |s: &String| s.replace('|', "\\|").replace(['\n', '\r'], " ");
    let t = TableData {
        title: None,
        header: t.header.iter().map(esc).collect(),
        rows: t.rows.iter().map(|r| r.iter().map(esc).collect()).collect(),
        ..TableData::default()
    };
    #[cfg(feature = "table")]
    let mut s = comfy(&t, presets::ASCII_MARKDOWN, None, false);
    #[cfg(not(feature = "table"))]
    let mut s = plain_markdown(&t);
    s.push('\n');
    s
}

/// A Markdown table without padding, for builds without the `table` feature:
/// the same header, separator and cells, one row per line.
#[cfg(not(feature = "table"))]
fn plain_markdown(t: &TableData) -> String {
    let line = |cells: &[String]| {
        let cells: Vec<String> = cells.iter().map(|c| printable(c)).collect();
        format!("| {} |", cells.join(" | "))
    };
    let mut s = line(&t.header);
    s.push('\n');
    s.push_str(&format!("|{}", "-----|".repeat(t.header.len())));
    for r in &t.rows {
        s.push('\n');
        s.push_str(&line(r));
    }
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

/// A number for a data table: full precision (the shortest text that reads
/// back as the same `f64`), empty when missing or not finite.
pub fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// Formats a float with a fixed number of decimals, `-` for NaN/missing.
pub(crate) fn fmt_f(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "-".to_string()
    }
}

/// Formats a share (0–1) as a percentage with `decimals` decimals, `-` for NaN.
pub(crate) fn fmt_pct(share: f64, decimals: usize) -> String {
    if share.is_finite() {
        format!("{:.decimals$}%", 100.0 * share)
    } else {
        "-".to_string()
    }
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
            fn tables(&self) -> Vec<Table> {
                vec![self.0.clone().into()]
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
        fn tables(&self) -> Vec<Table> {
            let mut t = TableData::new(Some("t"), ["a", "b"]);
            t.push([self.n.to_string(), "x,y".to_string()]);
            vec![t.into()]
        }
    }

    #[derive(Serialize)]
    struct Wide {
        n: u32,
    }
    impl Report for Wide {
        fn tables(&self) -> Vec<Table> {
            let mut t = Table::person(
                Some("Checks"),
                [
                    Column::new("check"),
                    Column::new("status"),
                    Column::new("message").wrapping(),
                ],
            );
            t.push([
                Cell::text("annotations.ranges_long_id"),
                Cell::text("PASS"),
                Cell::text("0 angle(s) outside ±180, 0 empty box(es); 3 file(s) with an angle beyond ±90 in Bengal-HP_RU/train/npz_train/a_file_name_0.npz"),
            ]);
            t.push([
                Cell::text("counts.head_images"),
                Cell::text("FAIL"),
                Cell::text("12894 expected"),
            ]);
            let mut xy = Table::data("xy", None, [Column::new("x"), Column::new("y")]);
            xy.push([Cell::full(1.0 / 3.0), Cell::full(f64::NAN)]);
            let e = Table::data("empty", None, [Column::new("z")]);
            vec![t, xy, e]
        }
        fn notes(&self) -> Vec<String> {
            vec!["FAILED: 1 passed".into()]
        }
    }

    #[test]
    fn free_text_wraps_at_words_and_nothing_else_breaks() {
        let r = Wide { n: 1 };
        for width in [40u16, 60, 80] {
            let opts = RenderOptions {
                width: Some(width),
                ..RenderOptions::default()
            };
            let out = render_with(&r, &opts).unwrap();
            for word in [
                "annotations.ranges_long_id",
                "Bengal-HP_RU/train/npz_train/a_file_name_0.npz",
                "12894",
                "±180,",
                "counts.head_images",
            ] {
                assert!(
                    out.lines().any(|l| l.contains(word)),
                    "{width}: {word} split:\n{out}"
                );
            }
            // The message wrapped (it is longer than any of these widths).
            assert!(out.lines().count() > 8, "{out}");
        }
        // Without a width nothing wraps.
        let out = render(&r, Format::Table);
        assert!(out.contains("beyond ±90 in Bengal"), "{out}");
    }

    #[test]
    fn statuses_are_coloured_only_when_asked() {
        let r = Wide { n: 1 };
        let plain = render(&r, Format::Table);
        assert!(!plain.contains('\u{1b}'), "{plain}");
        let opts = RenderOptions {
            color: true,
            ..RenderOptions::default()
        };
        let coloured = render_with(&r, &opts).unwrap();
        assert!(coloured.contains("\u{1b}[38;5;10m PASS"), "{coloured:?}");
        assert!(coloured.contains("\u{1b}[38;5;9m FAIL"), "{coloured:?}");
        // Markdown is never coloured.
        let md = RenderOptions {
            format: Format::Markdown,
            color: true,
            ..RenderOptions::default()
        };
        assert!(!render_with(&r, &md).unwrap().contains('\u{1b}'));
    }

    #[test]
    fn csv_is_one_data_table_and_notes_go_to_json_and_markdown() {
        let r = Wide { n: 3 };
        // The first data table, full precision, a missing value empty.
        assert_eq!(render(&r, Format::Csv), "x,y\n0.3333333333333333,\n");
        let pick = |name: &str, format| {
            render_with(
                &r,
                &RenderOptions {
                    format,
                    table: Some(name.into()),
                    ..RenderOptions::default()
                },
            )
        };
        assert_eq!(pick("empty", Format::Csv).unwrap(), "z\n");
        let e = pick("nope", Format::Csv).unwrap_err();
        assert!(
            matches!(
                &e,
                crate::Error::Options(crate::error::OptionError::NoTable { name, tables })
                    if name == "nope" && tables == &["xy", "empty"]
            ),
            "{e:?}"
        );
        assert!(matches!(
            pick("xy", Format::Json),
            Err(crate::Error::Options(
                crate::error::OptionError::TableOfJson
            ))
        ));
        assert_eq!(table_names(&r), ["xy", "empty"]);
        let json: serde_json::Value = serde_json::from_str(&render(&r, Format::Json)).unwrap();
        assert_eq!(
            json,
            serde_json::json!({"n": 3, "notes": ["FAILED: 1 passed"]})
        );
        let md = render(&r, Format::Markdown);
        assert!(md.ends_with("\n\nFAILED: 1 passed\n\n"), "{md:?}");
        assert!(!render(&r, Format::Csv).contains("FAILED"));
    }

    #[test]
    fn percentages_and_missing_values() {
        assert_eq!(fmt_pct(0.5, 2), "50.00%");
        assert_eq!(fmt_pct(1.0 / 3.0, 1), "33.3%");
        assert_eq!(fmt_pct(f64::NAN, 2), "-");
    }

    /// One cell of every kind, in one typed table.
    #[derive(Serialize)]
    struct Kinds;
    impl Report for Kinds {
        fn tables(&self) -> Vec<Table> {
            let mut t = Table::new(
                "kinds",
                Some("Kinds"),
                [
                    Column::new("count"),
                    Column::named("num 2", "num"),
                    Column::new("full"),
                    Column::named("share", "share"),
                    Column::new("text"),
                    Column::new("release"),
                    Column::new("status"),
                    Column::named("label", "label"),
                    Column::new("missing"),
                    Column::split("95% CI", &["ci95_lo", "ci95_hi"]),
                    Column::split("p/y/r", &["pitch", "yaw", "roll"]),
                ],
            );
            t.push([
                Cell::count(3),
                Cell::num(2.0 / 3.0, 2),
                Cell::full(0.1),
                Cell::pct(0.125, 1),
                Cell::text("x,y"),
                Cell::release("a|b\u{1b}"),
                Cell::status("fail"),
                Cell::label("heads in OLD", "heads_old"),
                Cell::Missing,
                Cell::interval([1.0, 2.25], 2),
                Cell::triple([1.0, f64::NAN, -3.5], 1),
            ]);
            vec![t]
        }
    }

    #[test]
    fn typed_cells_in_table_markdown_and_csv() {
        let md = render(&Kinds, Format::Markdown);
        assert!(
            md.contains(
                "| 3     | 0.67  | 0.1  | 12.5% | x,y  | a\\|b\\u{1b} | FAIL   | heads in OLD | -       | [1.00, 2.25] | 1.0 / - / -3.5 |"
            ),
            "{md}"
        );
        let table = render(&Kinds, Format::Table);
        assert!(table.starts_with("Kinds\n"), "{table}");
        assert!(table.contains("┆ 0.67  ┆"), "{table}");
        assert!(table.contains("┆ -       ┆ [1.00, 2.25] ┆"), "{table}");
        // CSV: full precision, the share as a share, missing values empty, the
        // interval and the triple as columns of their own.
        assert_eq!(
            render(&Kinds, Format::Csv),
            "count,num,full,share,text,release,status,label,missing,ci95_lo,ci95_hi,pitch,yaw,roll\n\
             3,0.6666666666666666,0.1,0.125,\"x,y\",a|b\u{1b},fail,heads_old,,1,2.25,1,,-3.5\n"
        );
        // `--table NAME` in Markdown shows the machine view.
        let opts = RenderOptions {
            format: Format::Markdown,
            table: Some("kinds".into()),
            ..RenderOptions::default()
        };
        let md = render_with(&Kinds, &opts).unwrap();
        assert!(md.contains("| 0.6666666666666666 |"), "{md}");
        assert!(md.contains("| heads_old |"), "{md}");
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
