//! `inspect`: what an annotation file (or a whole release) holds, and what the
//! detector makes of it.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::error::Result;
use crate::release::metadata::Field;
use crate::release::npz::{read_npz, NpyArray};
use crate::release::schema::{
    classify, detect_from_key_sets, infer_bbox_format, point_shape, shape_text, KeyRole, KeySetRef,
    Schema, SchemaOverrides, LANDMARK_COUNTS, MESH_COUNTS,
};
pub use crate::release::survey::{
    read_all_npz, survey_npz, survey_of, NpzRead, NpzSurvey, SurveySet, SURVEY_VALUES_UP_TO,
};
use crate::release::Release;
use crate::render::Report;
use crate::sample::Split;

mod report;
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

/// The texts of an [`InspectReport`] with their advice.
#[derive(Debug, Clone, Default)]
pub struct InspectTexts {
    /// One per [`InspectReport::unreadable`].
    pub unreadable: Vec<crate::error::hint::Text>,
    /// [`InspectReport::schema_error`].
    pub schema_error: Option<crate::error::hint::Text>,
}

impl crate::error::hint::Spell for InspectReport {
    fn spell(&mut self, speller: crate::error::hint::Speller) {
        for (u, t) in self.unreadable.iter_mut().zip(&self.texts.unreadable) {
            *u = t.spell(speller);
        }
        if let (Some(e), Some(t)) = (&mut self.schema_error, &self.texts.schema_error) {
            *e = t.spell(speller);
        }
    }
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
    /// `unreadable` and `schema_error` with their advice (see [`crate::error::hint`]),
    /// spelled into them by [`crate::error::hint::Spell::spell`].
    #[serde(skip)]
    pub texts: InspectTexts,
    /// The metadata CSVs (release only).
    pub csv: Vec<CsvInfo>,
    /// How points keys were read where not as stored (transposed, reshaped) and
    /// how many files have an optional key, one line each.
    pub readings: Vec<String>,
    /// The npz keys the release's `demo.py` reads (release only; `None` without one).
    pub demo_reads: Option<Vec<String>>,
}

fn key_signature(arrays: &[NpyArray]) -> Vec<KeyInfo> {
    let mut keys: Vec<KeyInfo> = arrays.iter().map(KeyInfo::from).collect();
    keys.sort_by(|a, b| a.name.cmp(&b.name));
    keys
}

/// Inspects one `.npz` file on disk.
pub fn inspect_npz_file(
    path: &Path,
    overrides: &SchemaOverrides,
    max_bytes: u64,
) -> Result<InspectReport> {
    let shown = path.display().to_string();
    let bytes = crate::release::source::read_file_limited(path, max_bytes)?;
    let arrays = read_npz(&shown, &bytes, max_bytes)?;
    // The release's rules for one file: the demo.py of the release it lies in
    // (if any) settles a choice, and the box layout is inferred from its box.
    let demo_reads = demo_keys_above(path);
    let sets = [KeySetRef {
        arrays: &arrays,
        files: 1,
        example: &shown,
    }];
    let detected = detect_from_key_sets(
        &shown,
        &sets,
        overrides,
        demo_reads.as_deref().unwrap_or(&[]),
    )
    .map(|mut s| {
        let values = s
            .bbox
            .as_ref()
            .and_then(|k| arrays.iter().find(|a| &a.name == k))
            .and_then(|a| a.values.as_deref())
            .filter(|v| v.len() == 4);
        if let (Some(v), None) = (values, overrides.bbox_format) {
            if let Some(f) = infer_bbox_format(&[([v[0], v[1], v[2], v[3]], None)]) {
                s.bbox_format = f;
            }
        }
        s
    });
    let (schema, schema_error) = match detected {
        Ok(s) => (Some(s), None),
        Err(e) => (None, Some(e.text())),
    };
    let keys = key_signature(&arrays);
    let readings = schema
        .as_ref()
        .map(|sc| readings(sc, std::iter::once((keys.as_slice(), 1))))
        .unwrap_or_default();
    Ok(InspectReport {
        path: shown.clone(),
        kind: "npz".into(),
        files: 1,
        key_sets: vec![KeySet {
            keys,
            files: 1,
            example: shown,
        }],
        readings,
        demo_reads,
        unreadable: Vec::new(),
        unreadable_count: 0,
        schema,
        schema_error: schema_error.as_ref().map(|t| t.to_string()),
        texts: InspectTexts {
            unreadable: Vec::new(),
            schema_error,
        },
        csv: Vec::new(),
    })
}

/// The keys the `demo.py` of the release folder above `path` reads (its first
/// [`crate::release::DEMO_SCRIPT_BYTES`]), when there is one.
fn demo_keys_above(path: &Path) -> Option<Vec<String>> {
    use std::io::Read;
    let root = crate::release::source::release_folder_above(path)?;
    let f = std::fs::File::open(root.join(crate::release::layout::DEMO_SCRIPT)).ok()?;
    let mut text = Vec::new();
    f.take(crate::release::DEMO_SCRIPT_BYTES)
        .read_to_end(&mut text)
        .ok()?;
    Some(crate::release::schema::demo_script_keys(
        &String::from_utf8_lossy(&text),
    ))
}

/// Inspects every annotation file and both CSVs of a release.
pub fn inspect_release(release: &Release) -> Result<InspectReport> {
    let survey = release.survey();
    let mut unreadable: Vec<crate::error::hint::Text> = Vec::new();
    let mut unreadable_count = 0;
    let mut note = |message: crate::error::hint::Text| {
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
        note(format!("{shown}: {}", issue.problem).into());
    }
    for (_, _, e) in &survey.unreadable {
        note(e.clone());
    }
    let key_sets: Vec<KeySet> = survey
        .sets
        .iter()
        .map(|set| KeySet {
            keys: set.arrays.iter().map(KeyInfo::from).collect(),
            files: set.files,
            example: set.example.clone(),
        })
        .collect();
    let demo_reads = release.demo_keys();
    let (schema, schema_error) = match release.detect_schema_from(survey) {
        Ok(s) => (Some(s), None),
        Err(e) => (None, Some(e.text())),
    };
    let readings = schema
        .as_ref()
        .map(|sc| readings(sc, key_sets.iter().map(|k| (k.keys.as_slice(), k.files))))
        .unwrap_or_default();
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
            Err(e) => note(e.text()),
        }
    }
    Ok(InspectReport {
        path: release.location().to_string(),
        kind: "release".into(),
        files: survey.files,
        key_sets,
        unreadable: unreadable.iter().map(|t| t.to_string()).collect(),
        unreadable_count,
        schema,
        schema_error: schema_error.as_ref().map(|t| t.to_string()),
        texts: InspectTexts {
            unreadable,
            schema_error,
        },
        csv,
        readings,
        demo_reads,
    })
}

/// How the schema's points keys were read where not as stored, and how many files
/// have an optional key: `landmarks: `lm` (2, 68) read transposed as (68, 2)`.
fn readings<'a>(
    schema: &Schema,
    sets: impl Iterator<Item = (&'a [KeyInfo], usize)>,
) -> Vec<String> {
    let mut out = Vec::new();
    let sets: Vec<(&[KeyInfo], usize)> = sets.collect();
    let fields = [
        ("landmarks", Some(&schema.landmarks), LANDMARK_COUNTS),
        ("mesh", schema.mesh.as_ref(), MESH_COUNTS),
    ];
    for (field, key, counts) in fields {
        let Some(key) = key else { continue };
        let mut seen: Vec<(Vec<usize>, usize)> = Vec::new();
        for (keys, files) in &sets {
            for k in keys.iter().filter(|k| &k.name == key) {
                match seen.iter_mut().find(|(s, _)| *s == k.shape) {
                    Some((_, n)) => *n += files,
                    None => seen.push((k.shape.clone(), *files)),
                }
            }
        }
        let many = seen.len() > 1;
        for (shape, files) in seen {
            let squeezed: Vec<usize> = shape.iter().copied().filter(|&d| d != 1).collect();
            if let Some(how) = point_shape(&squeezed, counts).and_then(|p| p.reading(&shape)) {
                let count = if many {
                    format!(" (in {files} files)")
                } else {
                    String::new()
                };
                out.push(format!("{field}: `{key}` {how}{count}"));
            }
        }
    }
    for alt in &schema.alternates {
        out.push(format!(
            "{}: `{}` in {} file(s) where the rest say `{}` (read as the {}; first: {})",
            alt.role.noun(),
            alt.key,
            alt.files,
            alt.instead_of,
            alt.role.noun(),
            crate::vocab::untrusted::escape(&alt.example)
        ));
    }
    if let (Some(key), Some(c)) = (&schema.mesh, schema.mesh_files) {
        out.push(format!(
            "mesh: `{key}` is in {} of {} files (optional: the others are read without a mesh)",
            c.files, c.of
        ));
    }
    out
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
