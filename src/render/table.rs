//! Tables built once from typed cells.
//!
//! A report builds each of its tables once, as a [`Table`] of [`Cell`]s. The
//! renderer shows it in two views: to a person ([`View::Person`]: table and
//! Markdown output; numbers rounded to their digits, `-` for a missing value,
//! release text escaped) and to a machine ([`View::Data`]: CSV, `--table NAME`;
//! numbers at full precision, the shortest text that reads back as the same
//! `f64`, an empty cell for a missing value, text verbatim). Where the two views
//! really differ, the table says so: a [`Column`] may be for people only, for
//! machines only, or one cell for people and several columns for machines (an
//! interval); a row may be for one view only (the first 20 names for people, all
//! of them for machines); a whole table may be for one view only (a wide matrix
//! for people, its long form for machines).
//!
//! Learned from hyperfine (sharkdp/hyperfine, `src/export/markup.rs`):
//! `MarkupExporter::table_results` builds the results table once and each
//! markup (Markdown, AsciiDoc, Org) only says how a row and a divider look
//! (`table_row`, `table_divider`). Here the cells are typed as well, so that the
//! machine view (which hyperfine writes apart, in `src/export/csv.rs`) comes from
//! the same builder.

use super::{escape, TableData};

/// Which of a table's two views (see the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Table and Markdown output.
    Person,
    /// CSV and `--table NAME`.
    Data,
}

/// One value of a table, typed: how it reads in each [`View`] follows from its kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A count: the same digits in both views.
    Count(u64),
    /// A number: for people with `digits` decimals (`None`: the shortest
    /// round-trip text) or `-` when not finite; for machines the shortest
    /// round-trip text, empty when not finite.
    Num {
        /// The value.
        value: f64,
        /// Decimals shown to a person; `None`: all of them.
        digits: Option<usize>,
    },
    /// A share (0–1): for people a percentage with `digits` decimals (`-` when
    /// not finite); for machines the share itself at full precision.
    Pct {
        /// The share.
        share: f64,
        /// Decimals of the percentage shown to a person.
        digits: usize,
    },
    /// Text the tool wrote: the same in both views.
    Text(String),
    /// Text from the release (a file name, a field value): escaped and bounded
    /// for people ([`escape`]), verbatim for machines.
    Release(String),
    /// A check's status: upper-case for people (`PASS`), as given for machines (`pass`).
    Status(String),
    /// A word spelled once for people and once for machines (`heads in OLD` /
    /// `heads_old`, `same` / `true`).
    Label {
        /// For people.
        person: String,
        /// For machines.
        data: String,
    },
    /// No value: `-` for people, empty for machines (every column it spans).
    Missing,
    /// An interval: `[lo, hi]` with `digits` decimals for people (`-` unless
    /// both ends are finite); two columns for machines.
    Interval {
        /// Low end.
        lo: f64,
        /// High end.
        hi: f64,
        /// Decimals shown to a person.
        digits: usize,
    },
    /// Three numbers (pitch, yaw, roll): `a / b / c` with `digits` decimals for
    /// people (`-` for one that is not finite); three columns for machines.
    Triple {
        /// The numbers.
        values: [f64; 3],
        /// Decimals shown to a person.
        digits: usize,
    },
}

impl Cell {
    /// A count (any unsigned integer).
    pub fn count<N: TryInto<u64>>(n: N) -> Self {
        Cell::Count(n.try_into().unwrap_or(u64::MAX))
    }

    /// A number shown to people with `digits` decimals.
    pub fn num(value: f64, digits: usize) -> Self {
        Cell::Num {
            value,
            digits: Some(digits),
        }
    }

    /// A number shown at full precision in both views.
    pub fn full(value: f64) -> Self {
        Cell::Num {
            value,
            digits: None,
        }
    }

    /// [`Cell::num`] of an optional number; [`Cell::Missing`] when `None`.
    pub(crate) fn num_opt(value: Option<f64>, digits: usize) -> Self {
        value.map_or(Cell::Missing, |v| Cell::num(v, digits))
    }

    /// [`Cell::full`] of an optional number; [`Cell::Missing`] when `None`.
    pub(crate) fn full_opt(value: Option<f64>) -> Self {
        value.map_or(Cell::Missing, Cell::full)
    }

    /// A share shown to people as a percentage with `digits` decimals.
    pub(crate) fn pct(share: f64, digits: usize) -> Self {
        Cell::Pct { share, digits }
    }

    /// Text the tool wrote.
    pub fn text(s: impl Into<String>) -> Self {
        Cell::Text(s.into())
    }

    /// Text from the release.
    pub fn release(s: impl Into<String>) -> Self {
        Cell::Release(s.into())
    }

    /// [`Cell::release`] of optional text; [`Cell::Missing`] when `None`.
    pub(crate) fn release_opt(s: Option<&str>) -> Self {
        s.map_or(Cell::Missing, Cell::release)
    }

    /// A check's status.
    pub fn status(s: impl Into<String>) -> Self {
        Cell::Status(s.into())
    }

    /// A word spelled for people and for machines.
    pub fn label(person: impl Into<String>, data: impl Into<String>) -> Self {
        Cell::Label {
            person: person.into(),
            data: data.into(),
        }
    }

    /// An interval `[lo, hi]`.
    pub fn interval(v: [f64; 2], digits: usize) -> Self {
        Cell::Interval {
            lo: v[0],
            hi: v[1],
            digits,
        }
    }

    /// Three numbers.
    pub fn triple(values: [f64; 3], digits: usize) -> Self {
        Cell::Triple { values, digits }
    }

    /// The cell for a person.
    pub(crate) fn person(&self) -> String {
        match self {
            Cell::Count(n) => n.to_string(),
            Cell::Num { value, digits } => match digits {
                Some(d) => super::fmt_f(*value, *d),
                None if value.is_finite() => format!("{value}"),
                None => "-".into(),
            },
            Cell::Pct { share, digits } => super::fmt_pct(*share, *digits),
            Cell::Text(s) => s.clone(),
            Cell::Release(s) => escape(s),
            Cell::Status(s) => s.to_uppercase(),
            Cell::Label { person, .. } => person.clone(),
            Cell::Missing => "-".into(),
            Cell::Interval { lo, hi, digits } => {
                if lo.is_finite() && hi.is_finite() {
                    format!(
                        "[{}, {}]",
                        super::fmt_f(*lo, *digits),
                        super::fmt_f(*hi, *digits)
                    )
                } else {
                    "-".into()
                }
            }
            Cell::Triple { values, digits } => values.map(|v| super::fmt_f(v, *digits)).join(" / "),
        }
    }

    /// The cell for a machine: `span` cells (the columns of its [`Column`]).
    pub fn data(&self, span: usize) -> Vec<String> {
        let mut out = match self {
            Cell::Count(n) => vec![n.to_string()],
            Cell::Num { value, .. } => vec![super::num(*value)],
            Cell::Pct { share, .. } => vec![super::num(*share)],
            Cell::Text(s) | Cell::Release(s) | Cell::Status(s) => vec![s.clone()],
            Cell::Label { data, .. } => vec![data.clone()],
            Cell::Missing => Vec::new(),
            Cell::Interval { lo, hi, .. } => vec![super::num(*lo), super::num(*hi)],
            Cell::Triple { values, .. } => values.map(super::num).into(),
        };
        debug_assert!(
            out.len() <= span,
            "a cell of {} values in a column of {span}",
            out.len()
        );
        out.resize(span, String::new());
        out
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::Text(s.to_string())
    }
}

impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::Text(s)
    }
}

impl From<usize> for Cell {
    fn from(n: usize) -> Self {
        Cell::count(n)
    }
}

/// One column: its name for people and its names for machines (none: for
/// people only; two or more: one cell for people, split for machines).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Column {
    /// The header for people; `None`: the column is for machines only.
    pub person: Option<String>,
    /// The headers for machines (empty: for people only).
    pub data: Vec<String>,
    /// Free text that may wrap at word boundaries in a person's terminal table
    /// (see [`TableData::free_text`]).
    pub wraps: bool,
}

impl Column {
    /// A column named the same in both views.
    pub fn new(name: &str) -> Self {
        Self::named(name, name)
    }

    /// A column named `person` for people and `data` for machines.
    pub fn named(person: &str, data: &str) -> Self {
        Self {
            person: Some(person.to_string()),
            data: vec![data.to_string()],
            wraps: false,
        }
    }

    /// A column for people only.
    pub(crate) fn person_only(person: &str) -> Self {
        Self {
            person: Some(person.to_string()),
            ..Self::default()
        }
    }

    /// A column for machines only.
    pub(crate) fn data_only(data: &str) -> Self {
        Self {
            data: vec![data.to_string()],
            ..Self::default()
        }
    }

    /// One column for people, several for machines (an [`Cell::Interval`]'s two
    /// ends, a [`Cell::Triple`]'s three numbers).
    pub fn split(person: &str, data: &[&str]) -> Self {
        Self {
            person: Some(person.to_string()),
            data: data.iter().map(|d| d.to_string()).collect(),
            wraps: false,
        }
    }

    /// The column marked as free text (see [`Column::wraps`]).
    pub fn wrapping(mut self) -> Self {
        self.wraps = true;
        self
    }
}

/// Which views a table or a row is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum In {
    Both,
    Only(View),
}

impl In {
    fn has(self, v: View) -> bool {
        match self {
            In::Both => true,
            In::Only(w) => w == v,
        }
    }
}

/// A table of typed cells, shown to people and to machines (see the module's documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    name: String,
    title: Option<String>,
    data_title: Option<String>,
    columns: Vec<Column>,
    rows: Vec<(In, Vec<Cell>)>,
    views: In,
    person_needs_rows: bool,
}

impl Table {
    /// A table in both views, named `name` (how `--table NAME` picks it; empty:
    /// `table1`, `table2`… by its place), with `title` above it in both.
    pub fn new(name: &str, title: Option<&str>, columns: impl IntoIterator<Item = Column>) -> Self {
        Self {
            name: name.to_string(),
            title: title.map(str::to_string),
            data_title: title.map(str::to_string),
            columns: columns.into_iter().collect(),
            rows: Vec::new(),
            views: In::Both,
            person_needs_rows: false,
        }
    }

    /// A table for people only (table and Markdown output).
    pub(crate) fn person(title: Option<&str>, columns: impl IntoIterator<Item = Column>) -> Self {
        Self {
            views: In::Only(View::Person),
            ..Self::new("", title, columns)
        }
    }

    /// A table for machines only (CSV, `--table NAME`).
    pub fn data(
        name: &str,
        title: Option<&str>,
        columns: impl IntoIterator<Item = Column>,
    ) -> Self {
        Self {
            views: In::Only(View::Data),
            ..Self::new(name, title, columns)
        }
    }

    /// The table with another title for machines (`--table NAME` in table or
    /// Markdown output prints it).
    pub(crate) fn data_title(mut self, title: Option<&str>) -> Self {
        self.data_title = title.map(str::to_string);
        self
    }

    /// The table shown to people only when it has a row for them (machines
    /// always get it, with its header).
    pub(crate) fn person_when_rows(mut self) -> Self {
        self.person_needs_rows = true;
        self
    }

    /// Appends a row for both views: one cell per column.
    pub fn push(&mut self, cells: impl IntoIterator<Item = Cell>) {
        self.push_in(In::Both, cells);
    }

    /// Appends a row for people only (`… and 12 more`).
    pub(crate) fn push_person(&mut self, cells: impl IntoIterator<Item = Cell>) {
        self.push_in(In::Only(View::Person), cells);
    }

    /// Appends a row for machines only.
    pub(crate) fn push_data(&mut self, cells: impl IntoIterator<Item = Cell>) {
        self.push_in(In::Only(View::Data), cells);
    }

    /// Appends a row for people too when `person` holds, for machines always
    /// (the first rows of a long list).
    pub(crate) fn push_if_person(&mut self, person: bool, cells: impl IntoIterator<Item = Cell>) {
        if person {
            self.push(cells);
        } else {
            self.push_data(cells);
        }
    }

    fn push_in(&mut self, views: In, cells: impl IntoIterator<Item = Cell>) {
        let cells: Vec<Cell> = cells.into_iter().collect();
        debug_assert_eq!(
            cells.len(),
            self.columns.len(),
            "a row of {} cells in table {:?} of {} columns",
            cells.len(),
            self.name,
            self.columns.len()
        );
        self.rows.push((views, cells));
    }

    /// The table's machine name (empty when it has none).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The table as `view` shows it; `None` when it is not in that view.
    pub fn view(&self, view: View) -> Option<TableData> {
        if !self.views.has(view) {
            return None;
        }
        let rows: Vec<&Vec<Cell>> = self
            .rows
            .iter()
            .filter(|(i, _)| i.has(view))
            .map(|(_, r)| r)
            .collect();
        if view == View::Person && self.person_needs_rows && rows.is_empty() {
            return None;
        }
        let mut t = match view {
            View::Person => {
                let cols: Vec<(usize, &Column)> = self
                    .columns
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.person.is_some())
                    .collect();
                let mut t = TableData::new(
                    self.title.as_deref(),
                    cols.iter()
                        .map(|(_, c)| c.person.clone().unwrap_or_default()),
                );
                t.free_text = cols
                    .iter()
                    .enumerate()
                    .filter(|(_, (_, c))| c.wraps)
                    .map(|(i, _)| i)
                    .collect();
                for r in rows {
                    t.push(cols.iter().map(|(i, _)| r[*i].person()));
                }
                t
            }
            View::Data => {
                let mut t = TableData::new(
                    self.data_title.as_deref(),
                    self.columns.iter().flat_map(|c| c.data.iter().cloned()),
                );
                for r in rows {
                    let mut cells = Vec::with_capacity(t.header.len());
                    for (c, cell) in self.columns.iter().zip(r) {
                        if !c.data.is_empty() {
                            cells.extend(cell.data(c.data.len()));
                        }
                    }
                    t.push(cells);
                }
                t
            }
        };
        t.name = self.name.clone();
        Some(t)
    }
}

/// A table of strings as a table of text cells, the same in both views (its
/// free-text columns wrap for people).
impl From<TableData> for Table {
    fn from(t: TableData) -> Self {
        let columns = t.header.iter().enumerate().map(|(i, h)| {
            let c = Column::new(h);
            if t.free_text.contains(&i) {
                c.wrapping()
            } else {
                c
            }
        });
        let mut out = Table::new(&t.name, t.title.as_deref(), columns);
        for r in t.rows {
            out.rows
                .push((In::Both, r.into_iter().map(Cell::Text).collect()));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn both(c: &Cell, span: usize) -> (String, Vec<String>) {
        (c.person(), c.data(span))
    }

    #[test]
    fn each_kind_of_cell_for_people_and_for_machines() {
        assert_eq!(
            both(&Cell::count(12894), 1),
            ("12894".into(), vec!["12894".into()])
        );
        assert_eq!(
            both(&Cell::num(2.0 / 3.0, 2), 1),
            ("0.67".into(), vec!["0.6666666666666666".into()])
        );
        assert_eq!(both(&Cell::num(-0.5, 0), 1).0, "-0");
        assert_eq!(
            both(&Cell::full(0.1 + 0.2), 1),
            (
                "0.30000000000000004".into(),
                vec!["0.30000000000000004".into()]
            )
        );
        assert_eq!(
            both(&Cell::full(-90.0), 1),
            ("-90".into(), vec!["-90".into()])
        );
        assert_eq!(
            both(&Cell::pct(1.0 / 3.0, 1), 1),
            ("33.3%".into(), vec!["0.3333333333333333".into()])
        );
        assert_eq!(
            both(&Cell::text("x,y"), 1),
            ("x,y".into(), vec!["x,y".into()])
        );
        assert_eq!(
            both(&Cell::release("a\u{1b}]0;b\nc"), 1),
            ("a\\u{1b}]0;b\\nc".into(), vec!["a\u{1b}]0;b\nc".into()])
        );
        assert_eq!(
            both(&Cell::status("warn"), 1),
            ("WARN".into(), vec!["warn".into()])
        );
        assert_eq!(
            both(&Cell::label("heads in OLD", "heads_old"), 1),
            ("heads in OLD".into(), vec!["heads_old".into()])
        );
        assert_eq!(
            both(&Cell::interval([1.004, 2.5], 2), 2),
            ("[1.00, 2.50]".into(), vec!["1.004".into(), "2.5".into()])
        );
        assert_eq!(
            both(&Cell::triple([10.04, -3.0, 0.25], 1), 3),
            (
                "10.0 / -3.0 / 0.2".into(),
                vec!["10.04".into(), "-3".into(), "0.25".into()]
            )
        );
    }

    #[test]
    fn missing_values_are_a_dash_for_people_and_empty_for_machines() {
        for c in [
            Cell::Missing,
            Cell::num(f64::NAN, 3),
            Cell::num_opt(None, 3),
            Cell::full(f64::INFINITY),
            Cell::full_opt(None),
            Cell::pct(f64::NAN, 2),
            Cell::release_opt(None),
        ] {
            assert_eq!(both(&c, 1), ("-".into(), vec![String::new()]), "{c:?}");
        }
        // Every column a missing value spans is empty.
        assert_eq!(both(&Cell::Missing, 2).1, ["", ""]);
        // An interval with an end that is not finite: one dash, two cells (the finite one kept).
        assert_eq!(
            both(&Cell::interval([f64::NAN, 2.0], 2), 2),
            ("-".into(), vec![String::new(), "2".into()])
        );
        assert_eq!(
            both(&Cell::triple([1.0, f64::NAN, 3.0], 1), 3),
            (
                "1.0 / - / 3.0".into(),
                vec!["1".into(), String::new(), "3".into()]
            )
        );
    }

    fn sample() -> Table {
        let mut t = Table::new(
            "board",
            Some("Leaderboard (degrees)"),
            [
                Column::named("#", "rank"),
                Column::new("model"),
                Column::named("MAE", "mae"),
                Column::split("95% CI", &["ci95_lo", "ci95_hi"]),
                Column::person_only("shown"),
                Column::data_only("note").wrapping(),
            ],
        )
        .data_title(Some("Leaderboard"));
        t.push([
            Cell::count(1),
            Cell::release("a|b"),
            Cell::num(1.23456, 2),
            Cell::interval([1.0, 1.5], 2),
            Cell::label("same", "true"),
            Cell::Missing,
        ]);
        t.push_person([
            Cell::text("…"),
            Cell::text("1 more"),
            Cell::Missing,
            Cell::Missing,
            Cell::Missing,
            Cell::Missing,
        ]);
        t.push_data([
            Cell::count(2),
            Cell::text("c"),
            Cell::full(2.0),
            Cell::Missing,
            Cell::Missing,
            Cell::text("only here"),
        ]);
        t
    }

    #[test]
    fn one_table_two_views() {
        let t = sample();
        let p = t.view(View::Person).unwrap();
        assert_eq!(p.title.as_deref(), Some("Leaderboard (degrees)"));
        assert_eq!(p.header, ["#", "model", "MAE", "95% CI", "shown"]);
        assert_eq!(
            p.rows,
            [
                ["1", "a|b", "1.23", "[1.00, 1.50]", "same"],
                ["…", "1 more", "-", "-", "-"]
            ]
        );
        // The free-text column is for machines only: nothing wraps for people.
        assert!(p.free_text.is_empty());
        let d = t.view(View::Data).unwrap();
        assert_eq!(d.name, "board");
        assert_eq!(d.title.as_deref(), Some("Leaderboard"));
        assert_eq!(
            d.header,
            ["rank", "model", "mae", "ci95_lo", "ci95_hi", "note"]
        );
        assert_eq!(
            d.rows,
            [
                ["1", "a|b", "1.23456", "1", "1.5", ""],
                ["2", "c", "2", "", "", "only here"]
            ]
        );
    }

    #[test]
    fn tables_for_one_view_and_tables_shown_only_with_rows() {
        let p = Table::person(Some("p"), [Column::new("a")]);
        assert!(p.view(View::Data).is_none());
        assert_eq!(p.view(View::Person).unwrap().rows.len(), 0);
        let d = Table::data("d", None, [Column::new("a")]);
        assert!(d.view(View::Person).is_none());
        let mut r = Table::new("r", None, [Column::new("a").wrapping()]).person_when_rows();
        assert!(r.view(View::Person).is_none());
        assert_eq!(r.view(View::Data).unwrap().header, ["a"]);
        r.push_data([Cell::text("x")]);
        assert!(r.view(View::Person).is_none());
        r.push([Cell::text("y")]);
        let p = r.view(View::Person).unwrap();
        assert_eq!(p.rows, [["y"]]);
        assert_eq!(p.free_text, [0]);
    }

    #[test]
    fn a_table_of_strings_is_the_same_in_both_views() {
        let mut s = TableData::new(Some("t"), ["a", "b"])
            .named("n")
            .wrapping("b");
        s.push(["1", "x y"]);
        let t = Table::from(s.clone());
        assert_eq!(t.view(View::Person).unwrap(), s);
        let d = t.view(View::Data).unwrap();
        assert_eq!((d.header, d.rows, d.name), (s.header, s.rows, s.name));
    }
}
