//! `inspect`: what an annotation file (or a whole release) holds, and what the
//! detector makes of it.

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;
use serde::Serialize;

use crate::error::Result;
use crate::metadata::Field;
use crate::npz::{read_npz, NpyArray};
use crate::release::Release;
use crate::render::{Report, TableData};
use crate::sample::Split;
use crate::schema::{classify, detect, KeyRole, Schema, SchemaOverrides};

/// One key of an npz file.
#[derive(Debug, Clone, Serialize)]
pub struct KeyInfo {
    /// Key name.
    pub name: String,
    /// numpy descriptor.
    pub dtype: String,
    /// Declared shape.
    pub shape: Vec<usize>,
    /// What the detector makes of it alone.
    pub role: KeyRole,
    /// Why it cannot be read, if so.
    pub problem: Option<String>,
}

impl From<&NpyArray> for KeyInfo {
    fn from(a: &NpyArray) -> Self {
        KeyInfo {
            name: a.name.clone(),
            dtype: a.dtype.clone(),
            shape: a.shape.clone(),
            role: classify(a),
            problem: a.problem.clone(),
        }
    }
}

/// A set of keys (with dtypes and shapes) and how many files have exactly it.
#[derive(Debug, Clone, Serialize)]
pub struct KeySet {
    /// The keys, sorted by name.
    pub keys: Vec<KeyInfo>,
    /// Files with this key set.
    pub files: usize,
    /// One file that has it.
    pub example: String,
}

/// A metadata CSV's detected columns.
#[derive(Debug, Clone, Serialize)]
pub struct CsvInfo {
    /// The split.
    pub split: Split,
    /// Data rows.
    pub rows: usize,
    /// The header.
    pub header: Vec<String>,
    /// field → column name (None when not found).
    pub columns: BTreeMap<String, Option<String>>,
}

/// The inspect report.
#[derive(Debug, Clone, Serialize)]
pub struct InspectReport {
    /// What was inspected.
    pub path: String,
    /// `"npz"` or `"release"`.
    pub kind: String,
    /// Npz files read.
    pub files: usize,
    /// The distinct key sets, most common first.
    pub key_sets: Vec<KeySet>,
    /// Files that could not be read, with the reason (at most 20): npz files,
    /// metadata CSVs, and entries skipped while listing the release (unsafe or
    /// duplicate zip names, encrypted entries, symbolic link loops).
    pub unreadable: Vec<String>,
    /// How many files could not be read (or were skipped).
    pub unreadable_count: usize,
    /// The detected schema, if detection succeeded.
    pub schema: Option<Schema>,
    /// Why detection failed, if it did.
    pub schema_error: Option<String>,
    /// The metadata CSVs (release only).
    pub csv: Vec<CsvInfo>,
}

fn key_signature(arrays: &[NpyArray]) -> Vec<KeyInfo> {
    let mut keys: Vec<KeyInfo> = arrays.iter().map(KeyInfo::from).collect();
    keys.sort_by(|a, b| a.name.cmp(&b.name));
    keys
}

fn sig_string(keys: &[KeyInfo]) -> String {
    keys.iter()
        .map(|k| format!("{}:{}:{:?}", k.name, k.dtype, k.shape))
        .collect::<Vec<_>>()
        .join(";")
}

/// Inspects one `.npz` file on disk.
pub fn inspect_npz_file(
    path: &Path,
    overrides: &SchemaOverrides,
    max_bytes: u64,
) -> Result<InspectReport> {
    let shown = path.display().to_string();
    let bytes = crate::source::read_file_limited(path, max_bytes)?;
    let arrays = read_npz(&shown, &bytes, max_bytes)?;
    let (schema, schema_error) = match detect(&shown, &arrays, overrides) {
        Ok(s) => (Some(s), None),
        Err(e) => (None, Some(e.to_string())),
    };
    Ok(InspectReport {
        path: shown.clone(),
        kind: "npz".into(),
        files: 1,
        key_sets: vec![KeySet {
            keys: key_signature(&arrays),
            files: 1,
            example: shown,
        }],
        unreadable: Vec::new(),
        unreadable_count: 0,
        schema,
        schema_error,
        csv: Vec::new(),
    })
}

/// Inspects every annotation file and both CSVs of a release.
pub fn inspect_release(release: &Release) -> Result<InspectReport> {
    let jobs: Vec<(Split, &String)> = Split::ALL
        .iter()
        .flat_map(|&s| release.files(s).npz.iter().map(move |n| (s, n)))
        .collect();
    let results: Vec<(String, Result<Vec<KeyInfo>>)> = jobs
        .par_iter()
        .map(|(split, npz)| {
            let shown = release.display(&release.npz_path(*split, npz));
            (
                shown,
                release.npz_arrays(*split, npz).map(|a| key_signature(&a)),
            )
        })
        .collect();
    let mut sets: BTreeMap<String, KeySet> = BTreeMap::new();
    let mut unreadable = Vec::new();
    let mut unreadable_count = 0;
    let mut note = |message: String| {
        unreadable_count += 1;
        if unreadable.len() < 20 {
            unreadable.push(message);
        }
    };
    for issue in release.listing_issues() {
        let shown = if release.is_zip() {
            format!("{}!/{}", release.location(), issue.path)
        } else {
            issue.path.clone()
        };
        note(format!("{shown}: {}", issue.problem));
    }
    for (shown, r) in results {
        match r {
            Ok(keys) => {
                let e = sets.entry(sig_string(&keys)).or_insert_with(|| KeySet {
                    keys,
                    files: 0,
                    example: shown,
                });
                e.files += 1;
            }
            Err(e) => note(e.to_string()),
        }
    }
    let mut key_sets: Vec<KeySet> = sets.into_values().collect();
    key_sets.sort_by(|a, b| {
        b.files
            .cmp(&a.files)
            .then_with(|| a.example.cmp(&b.example))
    });
    let (schema, schema_error) = match release.detect_schema() {
        Ok(s) => (Some(s), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let mut csv = Vec::new();
    for split in Split::ALL {
        match release.metadata(split) {
            Ok(m) => csv.push(CsvInfo {
                split,
                rows: m.records.len(),
                header: m.header.clone(),
                columns: Field::ALL
                    .iter()
                    .map(|f| (f.name().to_string(), m.columns.name(*f).map(str::to_string)))
                    .collect(),
            }),
            Err(e) => note(e.to_string()),
        }
    }
    Ok(InspectReport {
        path: release.location().to_string(),
        kind: "release".into(),
        files: jobs.len(),
        key_sets,
        unreadable,
        unreadable_count,
        schema,
        schema_error,
        csv,
    })
}

impl InspectReport {
    /// True when nothing is wrong: a schema was detected, every file could be
    /// read, and no key holds an array that cannot be read (object/pickle,
    /// strings, a shape that does not match the data…).
    pub fn is_clean(&self) -> bool {
        self.schema.is_some()
            && self.unreadable_count == 0
            && self
                .key_sets
                .iter()
                .all(|s| s.keys.iter().all(|k| k.problem.is_none()))
    }
}

fn shape_str(shape: &[usize]) -> String {
    match shape.len() {
        0 => "()".into(),
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

impl Report for InspectReport {
    fn tables(&self) -> Vec<TableData> {
        let mut out = Vec::new();
        for (i, set) in self.key_sets.iter().enumerate() {
            let title = format!(
                "Key set {} of {}: {} file(s), e.g. {}",
                i + 1,
                self.key_sets.len(),
                set.files,
                set.example
            );
            let mut t = TableData::new(
                Some(&title),
                ["key", "dtype", "shape", "detected as", "problem"],
            );
            for k in &set.keys {
                t.push([
                    k.name.clone(),
                    k.dtype.clone(),
                    shape_str(&k.shape),
                    serde_json::to_value(k.role)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    k.problem.clone().unwrap_or_default(),
                ]);
            }
            out.push(t);
        }
        let mut s = TableData::new(Some("Schema"), ["field", "key"]);
        match &self.schema {
            Some(sc) => {
                s.push(["landmarks".to_string(), sc.landmarks.clone()]);
                s.push([
                    "mesh".to_string(),
                    sc.mesh.clone().unwrap_or_else(|| "-".into()),
                ]);
                s.push([
                    "bbox".to_string(),
                    sc.bbox
                        .as_ref()
                        .map(|b| format!("{b} ({:?})", sc.bbox_format).to_lowercase())
                        .unwrap_or_else(|| "-".into()),
                ]);
                let angles = match &sc.angles {
                    None => "-".to_string(),
                    Some(crate::schema::AngleSource::Named { pitch, yaw, roll }) => {
                        format!("pitch={pitch}, yaw={yaw}, roll={roll}")
                    }
                    Some(crate::schema::AngleSource::Vector { key, order }) => format!(
                        "{key} as [{}]",
                        order
                            .iter()
                            .map(|a| a.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                };
                s.push(["angles".to_string(), angles]);
            }
            None => s.push([
                "error".to_string(),
                self.schema_error.clone().unwrap_or_default(),
            ]),
        }
        out.push(s);
        for c in &self.csv {
            let mut t = TableData::new(
                Some(&format!("{}.csv: {} rows", c.split, c.rows)),
                ["field", "column"],
            );
            for (f, col) in &c.columns {
                t.push([
                    f.clone(),
                    col.clone().unwrap_or_else(|| "(not found)".into()),
                ]);
            }
            out.push(t);
        }
        out
    }

    fn notes(&self) -> Vec<String> {
        let mut n = Vec::new();
        for set in &self.key_sets {
            for k in set.keys.iter().filter(|k| k.problem.is_some()) {
                n.push(format!(
                    "{} file(s) hold key {:?} that cannot be read, e.g. {}",
                    set.files, k.name, set.example
                ));
            }
        }
        if self.unreadable_count > 0 {
            n.push(format!(
                "{} file(s) could not be read:",
                self.unreadable_count
            ));
            n.extend(self.unreadable.iter().map(|u| format!("  {u}")));
        }
        n
    }
}
