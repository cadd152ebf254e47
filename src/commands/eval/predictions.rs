//! Reading and checking a predictions CSV.
//!
//! The header must name an image column (the first of [`IMAGE_ALIASES`] present, compared
//! after normalisation: case, `_`, `-` and spaces ignored) and one column per axis: `yaw`,
//! `pitch`, `roll`, or the axis with one of [`AXIS_AFFIXES`] before or after it
//! (`yaw_pred`, `pred_yaw`, `Yaw_deg`, `yaw_hat`); `--pred-column FIELD=NAME` names the
//! rest. Other columns are ignored. `,`, `;`, tab and runs of spaces (numpy's `savetxt`)
//! separate fields (sniffed); a UTF-8 or UTF-16 byte order mark, CRLF line ends and quoted
//! fields are accepted. Every row must have a non-empty image and three finite numbers; two
//! rows for the same file name are an error. Every bad line is reported, up to
//! [`MAX_PROBLEMS_PER_KIND`] per kind, not the first one only. A file whose values all lie
//! within ±π is refused unless the unit is given (`radians` or `degrees`).
//!
//! (About 880 lines besides its tests: the columns, the forms and the bounded
//! parse of one file; the CSV text itself is `release::csv_text`'s, the
//! rotation forms `rotation`'s.)

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use crate::error::hint::{Hint, Text, Word};
use crate::error::{Error, Result};
use crate::release::csv_text::{self, LineIndex};
use crate::release::limits::Limits;
use crate::vocab::pose::{Axis, EulerAngles};

use super::matching::basename;
use super::rotation::{Frame, Given, InputForm, Reading};
use super::EvalOptions;
use crate::release::schema::{normalise_key, AngleUnit};

/// One row of a predictions file.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionRow {
    /// 1-based line of the row in the file.
    pub line: u64,
    /// The image value as written (trimmed).
    pub image: String,
    /// The prediction, degrees (converted when the file is in radians).
    pub pose: EulerAngles,
    /// The values as written, in the form's column order (pitch, yaw, roll for Euler
    /// angles): `eval` re-reads them to compare other frames, layouts and orders.
    pub values: Vec<f64>,
}

/// A parsed predictions file.
#[derive(Debug, Clone, PartialEq)]
pub struct Predictions {
    /// The file, as named in errors.
    pub path: String,
    /// The rows, in file order.
    pub rows: Vec<PredictionRow>,
    /// How the value columns were read.
    pub reading: Reading,
}

/// Reads and checks the predictions file at `path` (only `opts.radians` is used).
pub fn read_predictions(path: &Path, opts: &EvalOptions) -> Result<Predictions> {
    read_predictions_bounded(path, opts, &Limits::default())
}

/// [`read_predictions`], refusing a file larger than `max_bytes` before reading it
/// (the other bounds at their defaults; see [`read_predictions_bounded`]).
pub fn read_predictions_limited(
    path: &Path,
    opts: &EvalOptions,
    max_bytes: u64,
) -> Result<Predictions> {
    let limits = Limits {
        max_entry_bytes: max_bytes,
        ..Limits::default()
    };
    read_predictions_bounded(path, opts, &limits)
}

/// [`read_predictions`] under `limits`: a file larger than
/// [`Limits::max_entry_bytes`] is refused before it is read, then
/// [`parse_predictions_bounded`] bounds its lines and rows (the CLI passes
/// the reading flags, for a predictions file and a `--labels` file alike).
pub fn read_predictions_bounded(
    path: &Path,
    opts: &EvalOptions,
    limits: &Limits,
) -> Result<Predictions> {
    let bytes = crate::release::source::read_file_limited(path, limits.max_entry_bytes)?;
    parse_predictions_bounded(&bytes, &path.display().to_string(), opts, limits)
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

fn csv_error(path: &str, lines: &LineIndex, e: &csv::Error) -> Error {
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

/// Default model names for predictions files: each file's stem when the stems
/// differ, otherwise the shortest path suffix (in whole components) that tells the
/// files apart: `runs/a/preds.csv`, `runs/b/preds.csv` → `a/preds`, `b/preds`.
pub fn default_model_names(paths: &[&Path]) -> Vec<String> {
    let parts: Vec<Vec<String>> = paths
        .iter()
        .map(|p| {
            let mut c: Vec<String> = p
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if let Some(last) = c.last_mut() {
                *last = crate::vocab::names::stem(last).to_string();
            }
            c
        })
        .collect();
    let longest = parts.iter().map(Vec::len).max().unwrap_or(0);
    let suffix = |c: &[String], k: usize| c[c.len().saturating_sub(k)..].join("/");
    for k in 1..=longest {
        let names: Vec<String> = parts.iter().map(|c| suffix(c, k)).collect();
        let unique: std::collections::HashSet<&String> = names.iter().collect();
        if unique.len() == names.len() {
            return names;
        }
    }
    // The same path given twice: number them.
    parts
        .iter()
        .enumerate()
        .map(|(i, c)| format!("{}#{}", suffix(c, longest), i + 1))
        .collect()
}

/// Most problems of one kind listed in an error (then a count).
pub(crate) const MAX_PROBLEMS_PER_KIND: usize = 20;

/// Accepted names of the image column after normalisation (lower case, letters and
/// digits only), in order of preference.
pub const IMAGE_ALIASES: [&str; 12] = [
    "image",
    "img",
    "file",
    "filename",
    "name",
    "imagename",
    "imgname",
    "imagefile",
    "imagepath",
    "imgpath",
    "filepath",
    "path",
];

/// Prefixes and suffixes a predicted-angle column may carry around the axis name
/// (after normalisation): `pred_yaw`, `yaw_pred`, `Yaw_deg`, `yaw_hat`,
/// `predicted_yaw`, `yaw_est`.
pub(crate) const AXIS_AFFIXES: [&str; 7] = [
    "pred",
    "predicted",
    "prediction",
    "deg",
    "degrees",
    "hat",
    "est",
];

/// Whether a normalised column name names `axis` as a predicted angle.
fn names_axis(norm: &str, axis: &str) -> bool {
    let Some(at) = norm.find(axis) else {
        return false;
    };
    let (pre, post) = (&norm[..at], &norm[at + axis.len()..]);
    let affix = |a: &str| a.is_empty() || AXIS_AFFIXES.contains(&a);
    // At most one affix on each side: `predyawdeg` is fine, `gtyaw` is not.
    affix(pre) && (affix(post) || post.strip_prefix("pred").is_some_and(affix))
}

/// Whether a normalised column name marks `axis` as a prediction (`yaw_pred`, `pred_yaw`,
/// `yaw_hat`, `yaw_est`), not merely a unit (`yaw_deg`).
fn names_prediction(norm: &str, axis: &str) -> bool {
    ["pred", "predicted", "prediction", "hat", "est"]
        .iter()
        .any(|a| norm.starts_with(a) || norm.ends_with(a) || norm.contains(&format!("{axis}{a}")))
        && names_axis(norm, axis)
}

/// The columns of every rotation form, for messages.
fn rotation_columns() -> String {
    [
        InputForm::Matrix,
        InputForm::Quaternion,
        InputForm::Rotvec,
        InputForm::TrinetVectors,
    ]
    .iter()
    .map(|f| {
        let c = f.columns();
        format!("{} {}…{}", f.name(), c[0], c[c.len() - 1])
    })
    .collect::<Vec<_>>()
    .join("; ")
}

/// Columns of a predictions header: the image column and one per axis.
struct Columns {
    image: usize,
    /// The rotation form the value columns hold.
    form: InputForm,
    /// The value columns, in the form's reading order (pitch, yaw, roll for Euler).
    values: Vec<usize>,
    /// What each value column is, for messages.
    names: Vec<&'static str>,
}

/// The forms with fixed column names whose columns are all in `norm`.
fn fixed_forms(norm: &[String]) -> Vec<(InputForm, Vec<usize>)> {
    [
        InputForm::Matrix,
        InputForm::Quaternion,
        InputForm::Rotvec,
        InputForm::TrinetVectors,
    ]
    .into_iter()
    .filter_map(|f| {
        f.columns()
            .iter()
            .map(|c| norm.iter().position(|n| n == c))
            .collect::<Option<Vec<usize>>>()
            .map(|v| (f, v))
    })
    .collect()
}

fn header_error(path: &str, message: String) -> Error {
    Error::Csv {
        path: path.to_string(),
        line: Some(1),
        message,
    }
}

/// Picks the columns: an explicit `--pred-column FIELD=NAME` first (FIELD one of
/// image, yaw, pitch, roll; NAME compared exactly, then after normalisation), then
/// the aliases. Two columns that fit one field are an error naming both.
fn find_columns(
    path: &str,
    header: &[String],
    overrides: &[(String, String)],
    input: InputForm,
) -> Result<Columns> {
    let norm: Vec<String> = header.iter().map(|h| normalise_key(h)).collect();
    let listed = |hits: &[usize]| {
        hits.iter()
            .map(|&i| format!("{:?} (column {})", header[i], i + 1))
            .collect::<Vec<_>>()
            .join(" and ")
    };
    let explicit = |field: &str| -> Result<Option<usize>> {
        let Some((_, want)) = overrides.iter().find(|(f, _)| f == field) else {
            return Ok(None);
        };
        header
            .iter()
            .position(|h| h == want)
            .or_else(|| norm.iter().position(|n| *n == normalise_key(want)))
            .map(Some)
            .ok_or_else(|| Error::MissingColumn {
                path: path.to_string(),
                wanted: format!("{want:?} (named for {field})"),
                header: header.to_vec(),
            })
    };
    let image = match explicit("image")? {
        Some(i) => i,
        None => {
            let mut found = None;
            for alias in IMAGE_ALIASES {
                let hits: Vec<usize> = (0..norm.len()).filter(|&i| norm[i] == alias).collect();
                match hits.as_slice() {
                    [] => continue,
                    [one] => {
                        found = Some(*one);
                        break;
                    }
                    many => {
                        let hint = Hint::PredColumn(None);
                        let text =
                            Text::new(format!("columns {} both name the image", listed(many)))
                                .clause("; name one with ", hint.clone(), "");
                        return Err(header_error(path, String::new()).advised(hint, text));
                    }
                }
            }
            found.ok_or_else(|| {
                let hint = Hint::PredColumn(None);
                let text = Text::new(format!(
                    "image ({}; any case, `_`/`-`/space ignored",
                    IMAGE_ALIASES.join(", ")
                ))
                .clause("; or ", hint.clone(), "")
                .plain(")");
                Error::MissingColumn {
                    path: path.to_string(),
                    wanted: String::new(),
                    header: header.to_vec(),
                }
                .advised(hint, text)
            })?
        }
    };
    let fixed = fixed_forms(&norm);
    let euler_present = Axis::ALL.iter().all(|a| {
        overrides.iter().any(|(f, _)| f == a.name())
            || norm
                .iter()
                .enumerate()
                .any(|(i, n)| i != image && names_axis(n, a.name()))
    });
    let chosen = match input {
        InputForm::Euler => None,
        InputForm::Auto => match (fixed.as_slice(), euler_present) {
            ([], _) => None,
            ([(f, _)], true) => {
                let hint = Hint::PredInput(vec![InputForm::Euler, *f]);
                let text = Text::new(format!(
                    "it holds yaw, pitch and roll columns and {} columns ({})",
                    f.name(),
                    f.columns().join(", ")
                ))
                .clause(": say which to score with ", hint.clone(), "");
                return Err(header_error(path, String::new()).advised(hint, text));
            }
            ([one], false) => Some(one.clone()),
            (many, _) => {
                let hint = Hint::PredInput(Vec::new());
                let text = Text::new(format!(
                    "it holds the columns of several rotation forms ({})",
                    many.iter()
                        .map(|(f, _)| f.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .clause(": say which with ", hint.clone(), "");
                return Err(header_error(path, String::new()).advised(hint, text));
            }
        },
        form => Some(
            fixed
                .iter()
                .find(|(f, _)| *f == form)
                .cloned()
                .ok_or_else(|| Error::MissingColumn {
                    path: path.to_string(),
                    wanted: format!("{} ({})", form.name(), form.columns().join(", ")),
                    header: header.to_vec(),
                })?,
        ),
    };
    if let Some((form, values)) = chosen {
        return Ok(Columns {
            image,
            form,
            values,
            names: form.columns().to_vec(),
        });
    }
    let mut axes = [0usize; 3];
    for (slot, axis) in axes.iter_mut().zip(Axis::ALL) {
        if let Some(i) = explicit(axis.name())? {
            *slot = i;
            continue;
        }
        let exact: Vec<usize> = (0..norm.len())
            .filter(|&i| i != image && norm[i] == axis.name())
            .collect();
        let affixed: Vec<usize> = (0..norm.len())
            .filter(|&i| i != image && norm[i] != axis.name() && names_axis(&norm[i], axis.name()))
            .collect();
        if let (Some(&plain), Some(&pred)) = (
            exact.first(),
            affixed
                .iter()
                .find(|&&i| names_prediction(&norm[i], axis.name())),
        ) {
            // `yaw` beside `yaw_pred`: the plain one may well be the label.
            let hint = Hint::PredColumn(Some(axis));
            let text = Text::new(format!(
                "columns {} and {} both may hold the predicted {}: the first looks like a \
                 label, the second like a prediction",
                listed(&[plain]),
                listed(&[pred]),
                axis.name()
            ))
            .clause("; say which with ", hint.clone(), "");
            return Err(header_error(path, String::new()).advised(hint, text));
        }
        let hits = if exact.is_empty() { affixed } else { exact };
        *slot = match hits.as_slice() {
            [one] => *one,
            [] => {
                let any_axis = Axis::ALL
                    .iter()
                    .any(|a| (0..norm.len()).any(|i| i != image && names_axis(&norm[i], a.name())));
                if !any_axis {
                    // Neither angles nor a rotation form: say what each form needs.
                    let hint = Hint::PredInput(Vec::new());
                    let text = Text::new(format!(
                        "no yaw, pitch, roll columns and no rotation columns found \
                         (header: {}); a rotation needs the columns of one of: {}",
                        header.join(", "),
                        rotation_columns()
                    ))
                    .clause(" (or name the form with ", hint.clone(), ")");
                    return Err(header_error(path, String::new()).advised(hint, text));
                }
                return Err(Error::MissingColumn {
                    path: path.to_string(),
                    wanted: axis.name().to_string(),
                    header: header.to_vec(),
                });
            }
            many if many.iter().all(|&i| norm[i] == axis.name()) => {
                let hint = Hint::PredColumn(Some(axis));
                let text = Text::new(format!(
                    "column {:?} appears {} times (columns {})",
                    axis.name(),
                    many.len(),
                    many.iter()
                        .map(|i| (i + 1).to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .clause("; name one with ", hint.clone(), "");
                return Err(header_error(path, String::new()).advised(hint, text));
            }
            many => {
                let hint = Hint::PredColumn(Some(axis));
                let text = Text::new(format!(
                    "columns {} all look like the predicted {}",
                    listed(many),
                    axis.name()
                ))
                .clause("; name one with ", hint.clone(), "");
                return Err(header_error(path, String::new()).advised(hint, text));
            }
        };
    }
    Ok(Columns {
        image,
        form: InputForm::Euler,
        values: axes.to_vec(),
        names: Axis::ALL.iter().map(|a| a.name()).collect(),
    })
}

/// One kind of problem: its description, the first [`MAX_PROBLEMS_PER_KIND`]
/// (line, message) pairs, and how many in all.
type ProblemKind = (&'static str, Vec<(u64, Text)>, usize);

/// Problems found in the rows, collected so that all are reported at once.
#[derive(Default)]
struct Problems {
    kinds: Vec<ProblemKind>,
}

impl Problems {
    fn push(&mut self, kind: &'static str, line: u64, message: impl Into<Text>) {
        let message = message.into();
        let i = match self.kinds.iter().position(|k| k.0 == kind) {
            Some(i) => i,
            None => {
                self.kinds.push((kind, Vec::new(), 0));
                self.kinds.len() - 1
            }
        };
        let k = &mut self.kinds[i];
        k.2 += 1;
        if k.1.len() < MAX_PROBLEMS_PER_KIND {
            k.1.push((line, message));
        }
    }

    fn total(&self) -> usize {
        self.kinds.iter().map(|k| k.2).sum()
    }

    /// `Ok` when there were none; one problem is an [`Error::Predictions`] as
    /// before, several an [`Error::PredictionProblems`] listing them by kind.
    fn into_result(self, path: &str) -> Result<()> {
        match self.total() {
            0 => Ok(()),
            1 => {
                let (_, mut v, _) = self.kinds.into_iter().next().expect("one kind");
                let (line, message) = v.remove(0);
                Err(perr(path, line, String::new()).with_text(message))
            }
            total => {
                let mut lines = Text::default();
                let mut sep = "";
                for (kind, shown, count) in self.kinds {
                    let listed = shown.len();
                    for (line, m) in shown {
                        lines = lines.plain(format!("{sep}  {path}:{line}: ")).append(m);
                        sep = "\n";
                    }
                    if count > listed {
                        lines = lines.plain(format!(
                            "{sep}  … and {} more line(s): {kind}",
                            count - listed
                        ));
                        sep = "\n";
                    }
                }
                let e = Error::PredictionProblems {
                    path: path.to_string(),
                    count: total,
                    lines: Vec::new(),
                };
                Err(e.with_text(lines))
            }
        }
    }
}

/// The text of a predictions file as UTF-8 with `,`, `;` or tab between fields.
/// A first line starting with `#` loses it (numpy's `savetxt` writes its header
/// as `# …`). Whitespace-separated files (`savetxt`'s default `' '`, aligned
/// columns) are recognised when the header has no `,`, `;` or tab but several
/// words, and re-joined with tabs.
fn normalised_text(bytes: &[u8], path: &str) -> Result<(Vec<u8>, u8)> {
    let decoded =
        crate::release::csv_text::dialect::decode_text(bytes).map_err(|(line, message)| {
            Error::Csv {
                path: path.to_string(),
                line: Some(line),
                message,
            }
        })?;
    let mut text = decoded.bytes.into_owned();
    // numpy's savetxt writes its header after `# ` (its default `comments`).
    if text.starts_with(b"#") {
        let skip = 1 + text[1..].iter().take_while(|&&b| b == b' ').count();
        text.drain(..skip);
    }
    let header_end = text
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .unwrap_or(text.len());
    let header = &text[..header_end];
    let has_delim = header.iter().any(|b| matches!(b, b',' | b';' | b'\t'));
    let words = header
        .split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
        .count();
    if !has_delim && words > 1 {
        // One record per line: runs of spaces or tabs become one tab; lines keep
        // their count so that line numbers stay right.
        let mut out = Vec::with_capacity(text.len());
        for (i, line) in text.split(|&b| b == b'\n').enumerate() {
            if i > 0 {
                out.push(b'\n');
            }
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            let fields: Vec<&[u8]> = line
                .split(|b| *b == b' ' || *b == b'\t')
                .filter(|w| !w.is_empty())
                .collect();
            out.extend(fields.join(&b'\t'));
        }
        return Ok((out, b'\t'));
    }
    let d = crate::release::csv_text::dialect::sniff_delimiter(&text);
    Ok((text, d))
}

/// How `opts` read values of `form`: the convention (a `--convention` file, a `--frame`
/// preset, or the release's), `--negate` folded into it, and the layout, order and unit
/// the flags give (else the convention's, else the defaults).
fn reading_of(form: InputForm, opts: &EvalOptions) -> Reading {
    let named = opts
        .convention
        .clone()
        .or_else(|| opts.frame.map(Frame::convention));
    let convention = named.clone().unwrap_or_else(|| match form {
        // TriNet's raw vectors name their convention by their form.
        InputForm::TrinetVectors => Frame::Trinet.convention(),
        _ => Frame::Release.convention(),
    });
    let euler = matches!(form, InputForm::Euler | InputForm::Auto);
    let convention_unit = convention.euler.as_ref().and_then(|e| e.unit);
    let mut r = Reading::of(form, convention.negated(&opts.negate, euler));
    if form == InputForm::Matrix {
        if let Some(l) = opts.layout {
            r.layout = Some(l);
        }
    }
    if form == InputForm::Quaternion {
        if let Some(o) = opts.quaternion_order {
            r.quaternion_order = Some(o);
        }
    }
    if euler || form == InputForm::Rotvec {
        if opts.degrees {
            r.unit = Some(AngleUnit::Deg);
        } else if opts.radians {
            r.unit = Some(AngleUnit::Rad);
        }
    }
    r.given = Given {
        frame: named.is_some() || form == InputForm::TrinetVectors,
        layout: opts.layout.is_some() || (named.is_some() && convention.layout.is_some()),
        order: opts.quaternion_order.is_some()
            || (named.is_some() && convention.quaternion_order.is_some()),
        unit: opts.radians || opts.degrees || (euler && convention_unit.is_some()),
        unit_flag: opts.radians || opts.degrees,
    };
    r
}

/// Parses predictions from bytes under the default [`Limits`]; `path` names
/// the source in errors.
pub fn parse_predictions(bytes: &[u8], path: &str, opts: &EvalOptions) -> Result<Predictions> {
    parse_predictions_bounded(bytes, path, opts, &Limits::default())
}

/// Parses predictions from bytes; `path` names the source in errors. A line
/// longer than [`crate::release::limits::CSV_LINE_FIELDS`] ×
/// [`Limits::max_csv_field_bytes`] is refused before it is split, and a file of
/// more than [`Limits::max_csv_rows`] data rows when the row after the bound is
/// reached, as a metadata CSV is; each error names the line and the limit's
/// [`Hint`].
pub fn parse_predictions_bounded(
    bytes: &[u8],
    path: &str,
    opts: &EvalOptions,
    limits: &Limits,
) -> Result<Predictions> {
    // Bounded before the csv crate splits a line (a line of commas is
    // millions of fields); the line's start is shown escaped, never all of it.
    if let Some(e) = csv_text::long_line(path, bytes, limits.max_csv_field_bytes, 1) {
        return Err(e);
    }
    let (text, delimiter) = normalised_text(bytes, path)?;
    let bytes = text.as_slice();
    let lines = LineIndex::new(bytes, 0);
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .delimiter(delimiter)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| csv_error(path, &lines, &e))?
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').trim().to_string())
        .collect();
    let cols = find_columns(path, &header, &opts.pred_columns, opts.input)?;
    let image_col = cols.image;
    let reading = reading_of(cols.form, opts);

    let mut rows = Vec::new();
    let mut problems = Problems::default();
    let mut first_line: HashMap<String, u64> = HashMap::new();
    let mut record = csv::StringRecord::new();
    let mut largest = 0.0f64;
    let mut largest_norm = 0.0f64;
    let max_rows = limits.max_csv_rows;
    let mut read = 0usize;
    loop {
        let next = rdr.read_record(&mut record);
        if !matches!(next, Ok(false)) {
            if read >= max_rows {
                let line = match &next {
                    Ok(_) => lines.line(record.position()),
                    Err(e) => lines.line(e.position()),
                };
                return Err(csv_text::too_many_rows(path, line, max_rows));
            }
            read += 1;
        }
        match next {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                // A ragged row: report it and go on with the next.
                let err = csv_error(path, &lines, &e);
                match &e.kind() {
                    csv::ErrorKind::UnequalLengths { .. } => {
                        let line = lines.line(e.position());
                        let msg = err.to_string();
                        let msg = msg
                            .strip_prefix(&format!("{path}:{line}: "))
                            .unwrap_or(&msg)
                            .to_string();
                        problems.push(
                            "a row with another number of fields than the header",
                            line,
                            msg,
                        );
                        continue;
                    }
                    _ => return Err(err),
                }
            }
        }
        let line = lines.line(record.position());
        let image = record.get(image_col).unwrap_or("").to_string();
        if basename(&image).is_empty() {
            problems.push(
                "an empty image value",
                line,
                format!(
                    "empty image value {:?} in column {:?}",
                    image, header[image_col]
                ),
            );
            continue;
        }
        let mut v = vec![0.0f64; cols.values.len()];
        let mut ok = true;
        for ((out, &col), what) in v.iter_mut().zip(&cols.values).zip(&cols.names) {
            let raw = record.get(col).unwrap_or("");
            match raw.parse::<f64>() {
                Err(_) => {
                    problems.push(
                        "a value that is not a number",
                        line,
                        format!("{what} value {raw:?} for image {image:?} is not a number"),
                    );
                    ok = false;
                }
                Ok(x) if !x.is_finite() => {
                    problems.push(
                        "a value that is not finite",
                        line,
                        format!("{what} value {raw:?} for image {image:?} is not finite"),
                    );
                    ok = false;
                }
                Ok(x) => *out = x,
            }
        }
        let key = basename(&image).to_string();
        if let Some(prev) = first_line.get(&key) {
            problems.push(
                "a duplicate image",
                line,
                format!("duplicate prediction for {key:?} (first on line {prev})"),
            );
            continue;
        }
        first_line.insert(key, line);
        if !ok {
            continue;
        }
        match cols.form {
            InputForm::Euler | InputForm::Auto => {
                largest = v.iter().fold(largest, |m, x| m.max(x.abs()));
            }
            InputForm::Rotvec => {
                largest_norm = largest_norm.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
            }
            _ => {}
        }
        let converted = reading.convert(&v).map(|c| c.pose);
        let pose = match converted {
            Ok(p) => p,
            Err(why) => {
                // A scaled camera matrix is SynergyNet's (3DDFA's) output: P2sRt reads it.
                let mut message = Text::new(format!(
                    "the {} for image {image:?} is {why}",
                    cols.form.name()
                ));
                if cols.form == InputForm::Matrix && !reading.convention.camera_matrix {
                    message = message
                        .clause(
                            " (a scaled camera matrix? ",
                            Hint::PredFrame(Frame::ThreeDdfa),
                            ",",
                        )
                        .clause(" ", Hint::PredFrame(Frame::ThreeDdfaV2), " or")
                        .clause(
                            " ",
                            Hint::PredFrame(Frame::Synergynet),
                            " read it through P2sRt)",
                        );
                }
                problems.push("a value that is not a rotation", line, message);
                continue;
            }
        };
        rows.push(PredictionRow {
            line,
            image,
            pose,
            values: v,
        });
    }
    problems.into_result(path)?;
    // Every value within ±π (and some not 0): degrees are very unlikely.
    if !reading.given.unit
        && matches!(reading.form, InputForm::Euler | InputForm::Auto)
        && !rows.is_empty()
        && largest > 0.0
        && largest <= std::f64::consts::PI
    {
        let (rad, deg) = (
            Hint::PredUnit(AngleUnit::Rad),
            Hint::PredUnit(AngleUnit::Deg),
        );
        let text = Text::new(format!(
            "{path}: every predicted angle lies within ±π (the largest |value| is {largest}): radians?"
        ))
        .advice([
            Word::from(" pass "),
            Word::Hint(rad.clone()),
            Word::from(", or "),
            Word::Hint(deg),
            Word::from(" to confirm they are degrees"),
        ]);
        return Err(Error::Refused {
            kind: crate::error::Refusal::RadiansAsDegrees,
            message: String::new(),
        }
        .advised(rad, text));
    }
    // A rotation vector longer than π is no rotation in radians: degrees?
    if reading.form == InputForm::Rotvec
        && reading.unit == Some(AngleUnit::Rad)
        && largest_norm > std::f64::consts::PI + 1e-9
    {
        let deg = Hint::PredUnit(AngleUnit::Deg);
        let text = Text::new(format!(
            "{path}: a rotation vector has norm {largest_norm:.4}, more than π: not radians"
        ))
        .clause(
            " (if the vectors are axis × angle in degrees, pass ",
            deg.clone(),
            ")",
        );
        return Err(Error::Refused {
            kind: crate::error::Refusal::RotvecNorm,
            message: String::new(),
        }
        .advised(deg, text));
    }
    Ok(Predictions {
        path: path.to_string(),
        rows,
        reading,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses with the unit confirmed as degrees (these hand-made rows hold
    /// small angles, all within ±π).
    fn parse(s: &str) -> Result<Predictions> {
        parse_predictions(s.as_bytes(), "p.csv", &degrees())
    }

    fn degrees() -> EvalOptions {
        EvalOptions {
            degrees: true,
            ..Default::default()
        }
    }

    #[test]
    fn a_predictions_file_over_the_limit_is_refused_before_reading() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("big.csv");
        std::fs::write(&p, "image,yaw,pitch,roll\na.jpg,1,2,3\n").unwrap();
        let e = read_predictions_limited(&p, &degrees(), 10).unwrap_err();
        // The advice is the hint (the CLI spells it: tests/it/cli_eval.rs).
        assert!(e.to_string().contains("big.csv"), "{e}");
        assert_eq!(
            e.hint(),
            Some(&Hint::RaiseLimit(crate::error::hint::Limit::EntryBytes))
        );
        assert!(read_predictions_limited(&p, &degrees(), 1000).is_ok());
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
    fn rows_past_the_bound_are_refused_naming_the_line_and_the_limit() {
        let limits = Limits {
            max_csv_rows: 2,
            ..Limits::default()
        };
        let two = "image,yaw,pitch,roll\na,10,20,30\n\nb,40,50,60\n";
        let p = parse_predictions_bounded(two.as_bytes(), "p.csv", &degrees(), &limits).unwrap();
        assert_eq!(p.rows.len(), 2);
        // A third row, even a ragged one, is past the bound: named on its line.
        for third in ["c,70,80,90\n", "c,70\n"] {
            let e = parse_predictions_bounded(
                format!("{two}{third}").as_bytes(),
                "p.csv",
                &degrees(),
                &limits,
            )
            .unwrap_err();
            assert_eq!(
                e.hint(),
                Some(&Hint::RaiseLimit(crate::error::hint::Limit::CsvRows))
            );
            assert!(
                matches!(e.unhinted(), Error::LimitExceeded(l) if l.path == "p.csv:5" && l.max == 2),
                "{e:?}"
            );
        }
        // The line bound follows the field bound given (4 × 8 bytes here).
        let limits = Limits {
            max_csv_field_bytes: 8,
            ..Limits::default()
        };
        let long = format!("image,yaw,pitch,roll\n{},1,2,3\n", "x".repeat(40));
        let e = parse_predictions_bounded(long.as_bytes(), "p.csv", &degrees(), &limits)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("p.csv:2: a line of 46 bytes, more than the limit of 32"),
            "{e}"
        );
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
    fn model_names_are_the_shortest_distinguishing_suffix() {
        let n = |ps: &[&str]| {
            let paths: Vec<&Path> = ps.iter().map(Path::new).collect();
            default_model_names(&paths)
        };
        assert_eq!(n(&["a.csv", "x/b.csv"]), ["a", "b"]);
        assert_eq!(
            n(&["runs/a/preds.csv", "runs/b/preds.csv"]),
            ["a/preds", "b/preds"]
        );
        assert_eq!(n(&["x/r/a/p.csv", "y/r/a/p.csv"]), ["x/r/a/p", "y/r/a/p"]);
        assert_eq!(n(&["p.csv", "p.csv"]), ["p#1", "p#2"]);
    }

    #[test]
    fn aliases_delimiters_and_units() {
        for text in [
            "filename,yaw_pred,pitch_pred,roll_pred\na.jpg,10,20,30\n",
            "img;Pred Yaw;pred-pitch;ROLL_DEG\na.jpg;10;20;30\n",
            "image_path\tyaw_hat\tpitch_hat\troll_hat\na.jpg\t10\t20\t30\n",
            "# file_name   yaw    pitch   roll\na.jpg       10.0   20.0    30.0\n",
            "\u{feff}File_Name,Yaw,Pitch,Roll,yaw_gt\na.jpg,10,20,30,99\n",
        ] {
            let p = parse_predictions(text.as_bytes(), "p.csv", &EvalOptions::default())
                .unwrap_or_else(|e| panic!("{text:?}: {e}"));
            assert_eq!(p.rows[0].image, "a.jpg", "{text:?}");
            assert_eq!(
                p.rows[0].pose,
                EulerAngles::new(20.0, 10.0, 30.0),
                "{text:?}"
            );
        }
        // Named explicitly.
        let opts = EvalOptions {
            pred_columns: vec![("yaw".into(), "y_p".into())],
            ..Default::default()
        };
        let p = parse_predictions(b"image,y_p,pitch,roll\na,10,20,30\n", "p.csv", &opts).unwrap();
        assert_eq!(p.rows[0].pose.yaw, 10.0);
        // Two candidates for one axis: an error naming both and the flag.
        let e = parse_predictions(
            b"image,yaw_pred,pred_yaw,pitch,roll\na,1,1,20,30\n",
            "p.csv",
            &EvalOptions::default(),
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("\"yaw_pred\" (column 2) and \"pred_yaw\" (column 3)"),
            "{e}"
        );
        assert_eq!(e.hint(), Some(&Hint::PredColumn(Some(Axis::Yaw))));
        // Radians suspected: refused unless the unit is given.
        let rad = b"image,yaw,pitch,roll\na,0.5,-1.2,3.1\nb,0.1,0.2,0.3\n";
        let e = parse_predictions(rad, "r.csv", &EvalOptions::default()).unwrap_err();
        assert!(
            e.to_string().contains("r.csv") && e.to_string().ends_with("radians?"),
            "{e}"
        );
        assert_eq!(e.hint(), Some(&Hint::PredUnit(AngleUnit::Rad)));
        assert!(parse_predictions(rad, "r.csv", &degrees()).is_ok());
        let opts = EvalOptions {
            radians: true,
            ..Default::default()
        };
        assert!(
            (parse_predictions(rad, "r.csv", &opts).unwrap().rows[0]
                .pose
                .yaw
                - 0.5f64.to_degrees())
            .abs()
                < 1e-12
        );
        // --negate flips the named axes.
        let opts = EvalOptions {
            negate: vec![Axis::Pitch, Axis::Roll],
            ..Default::default()
        };
        let p = parse_predictions(b"image,yaw,pitch,roll\na,10,20,30\n", "p.csv", &opts).unwrap();
        assert_eq!(p.rows[0].pose, EulerAngles::new(-20.0, 10.0, -30.0));
    }

    #[test]
    fn every_bad_line_is_reported_up_to_twenty_per_kind() {
        let mut text = String::from("image,yaw,pitch,roll\n");
        for i in 0..25 {
            text.push_str(&format!("n{i},x,20,30\n"));
        }
        text.push_str("ok,10,20,30\nok,10,20,30\n,10,20,30\n");
        let e = parse(&text).unwrap_err().to_string();
        assert!(e.starts_with("p.csv: 27 problems:"), "{e}");
        assert!(
            e.contains("p.csv:2: yaw value \"x\" for image \"n0\" is not a number"),
            "{e}"
        );
        assert!(
            e.contains("p.csv:21: yaw value \"x\" for image \"n19\""),
            "{e}"
        );
        assert!(!e.contains("\"n20\""), "{e}");
        assert!(
            e.contains("… and 5 more line(s): a value that is not a number"),
            "{e}"
        );
        assert!(
            e.contains("p.csv:28: duplicate prediction for \"ok\" (first on line 27)"),
            "{e}"
        );
        assert!(e.contains("p.csv:29: empty image value"), "{e}");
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
