//! Opening a release: any copy of it (root folder, the folder holding it, a zip),
//! its layout, its files per split, and typed access to each piece.
//!
//! (About 880 lines, on purpose: `Release` is the one type every command reads
//! through, and its methods are its API; the layout, the survey, the listing,
//! the schema and the sources it calls are modules of their own.)

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::error::hint::{Hint, Limit, Text};
use crate::error::{Error, Result};
use crate::release::limits::Limits;
use crate::release::metadata::{parse_metadata_bounded, ColumnOverrides, Metadata};
use crate::release::npz::NpyArray;
use crate::release::schema::{
    demo_script_keys, detect_from_key_sets, infer_bbox_format, BBoxFormat, BoxSample, KeySetRef,
    Schema, SchemaOverrides,
};
use crate::release::source::{open_source, Entry, Listing, ListingIssue, Source};
use crate::sample::{Annotation, Sample, Split};
use crate::vocab::names::{self, has_extension, stem};

pub mod annotation;
pub(crate) mod beneath;
pub mod csv_text;
pub mod image_io;
pub(crate) mod layout;
pub mod limits;
pub mod link;
pub(crate) mod listing;
pub mod metadata;
pub mod npz;
pub mod schema;
pub mod source;
pub(crate) mod survey;

/// How much of `demo.py` [`Release::demo_keys`] reads.
pub(crate) const DEMO_SCRIPT_BYTES: u64 = 1 << 20;

/// How to open a release.
#[derive(Debug, Clone, Default)]
pub struct OpenOptions {
    /// Resource bounds.
    pub limits: Limits,
    /// Explicit npz keys.
    pub schema: SchemaOverrides,
    /// Explicit CSV columns.
    pub columns: ColumnOverrides,
    /// Stops the opening (a folder's walk) once set: [`Error::Interrupted`].
    pub stop: crate::vocab::progress::Cancel,
}

/// The files of one split, by file name (no directories), sorted.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct SplitFiles {
    /// Head images (by accepted extension) in the images folder.
    pub images: Vec<String>,
    /// `.npz` files in the annotation folder.
    pub npz: Vec<String>,
    /// Other files in either folder, or in sub-folders of them (relative to the root).
    pub other: Vec<String>,
    /// Positions in `npz`, ordered by stem: the index images pair through (a stem
    /// order differs from the name order: `a-b.npz` < `a.npz`, but `a` < `a-b`).
    #[serde(skip)]
    npz_by_stem: Vec<u32>,
}

impl SplitFiles {
    fn index_stems(&mut self) {
        let mut order: Vec<u32> = (0..self.npz.len() as u32).collect();
        order.sort_by(|&a, &b| stem(&self.npz[a as usize]).cmp(stem(&self.npz[b as usize])));
        self.npz_by_stem = order;
    }

    /// The position in `npz` of the annotation file whose stem is `stem` (its
    /// extension in any case: `Foo_0.NPZ` pairs with `Foo_0.jpg`).
    pub(crate) fn npz_with_stem(&self, want: &str) -> Option<usize> {
        self.npz_by_stem
            .binary_search_by(|&i| stem(&self.npz[i as usize]).cmp(want))
            .ok()
            .map(|i| self.npz_by_stem[i] as usize)
    }
}

/// A release opened read-only.
pub struct Release {
    source: Box<dyn Source>,
    /// The root's prefix inside the source ("" or "Folder/").
    root: String,
    options: OpenOptions,
    splits: BTreeMap<Split, SplitFiles>,
    /// Root-relative paths of files outside the known layout.
    extra: Vec<String>,
    /// Required layout pieces that are missing (root-relative).
    missing: Vec<String>,
    /// The survey of the annotation files, made on first use ([`Release::survey`]).
    survey: std::sync::OnceLock<survey::NpzSurvey>,
}

impl std::fmt::Debug for Release {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Release")
            .field("location", &self.source.location())
            .field("root", &self.root)
            .finish_non_exhaustive()
    }
}

fn is_image_name(name: &str) -> bool {
    has_extension(name, &layout::IMAGE_EXTENSIONS)
}

fn markers(prefix: &str) -> [String; 6] {
    [
        format!("{prefix}{}", layout::csv_path(Split::Train)),
        format!("{prefix}{}", layout::csv_path(Split::Test)),
        format!("{prefix}{}/", layout::images_dir(Split::Train)),
        format!("{prefix}{}/", layout::npz_dir(Split::Train)),
        format!("{prefix}{}/", layout::images_dir(Split::Test)),
        format!("{prefix}{}/", layout::npz_dir(Split::Test)),
    ]
}

/// How many of the six layout markers a candidate root prefix has.
fn score_root(entries: &Listing, prefix: &str) -> usize {
    markers(prefix)
        .iter()
        .filter(|m| {
            if m.ends_with('/') {
                entries.has_prefix(m)
            } else {
                entries.contains_key(m)
            }
        })
        .count()
}

/// How many folders deep the root may be inside what was passed
/// (`xbw9kr37jb-2/Bengal-HP_RU/…` is two): the one release root within this
/// many levels is read whatever else lies beside it.
pub(crate) const MAX_ROOT_DEPTH: usize = 4;

/// The split sub-folders a root holds (`images_train`, …), by name.
fn split_folder_names() -> [&'static str; 4] {
    let leaf = |p: &'static str| p.rsplit_once('/').map_or(p, |(_, l)| l);
    [
        leaf(layout::images_dir(Split::Train)),
        leaf(layout::npz_dir(Split::Train)),
        leaf(layout::images_dir(Split::Test)),
        leaf(layout::npz_dir(Split::Test)),
    ]
}

/// Finds the root prefix ("" or "a/b/") of the one release in `source`: the
/// top if it holds a layout marker, else the one folder within
/// [`MAX_ROOT_DEPTH`] levels below it that does, whatever else lies beside it
/// (the zip, notes, a checksum file, other folders). Folders below a root are
/// not searched. Two roots are refused, naming both.
fn find_root(source: &dyn Source) -> Result<String> {
    let entries = source.entries();
    if score_root(entries, "") > 0 {
        return Ok(String::new());
    }
    let mut roots: Vec<String> = Vec::new();
    let mut level = vec![String::new()];
    for _ in 0..MAX_ROOT_DEPTH {
        let mut next = Vec::new();
        for prefix in &level {
            for (child, dir) in entries.children(prefix) {
                if !dir {
                    continue;
                }
                let p = format!("{prefix}{child}/");
                if score_root(entries, &p) > 0 {
                    roots.push(p);
                } else {
                    next.push(p);
                }
            }
        }
        level = next;
    }
    match roots.as_slice() {
        [one] => Ok(one.clone()),
        [] => {
            // Where a search through single folders stops: what the message names.
            let mut prefix = String::new();
            while prefix.matches('/').count() < MAX_ROOT_DEPTH {
                match entries.children(&prefix).as_slice() {
                    [(only, true)] => prefix = format!("{prefix}{only}/"),
                    _ => break,
                }
            }
            Err(Error::NotARelease {
                path: source.location().to_string(),
                reason: not_a_release_reason(source, &prefix),
            })
        }
        many => Err(Error::NotARelease {
            path: source.location().to_string(),
            reason: format!(
                "it holds several releases ({}); pass one of them",
                many.iter()
                    .map(|r| r.trim_end_matches('/'))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// Why no root was found, and what to pass instead when that can be told.
/// `prefix` is where the search stopped.
fn not_a_release_reason(source: &dyn Source, prefix: &str) -> String {
    let entries = source.entries();
    if entries.is_empty() {
        return if source.ignored().is_empty() {
            "it is empty".to_string()
        } else {
            format!(
                "it holds only archive litter ({} file(s) such as {})",
                source.ignored().len(),
                source.ignored()[0]
            )
        };
    }
    let joined = |rel: &str| {
        if source.is_zip() {
            source.display(rel)
        } else {
            Path::new(source.location()).join(rel).display().to_string()
        }
    };
    // The train/ or test/ folder of a release, or one of their sub-folders.
    let children = entries.children(prefix);
    let split_dirs = split_folder_names();
    let is_split_folder = children
        .iter()
        .any(|(c, dir)| *dir && split_dirs.contains(c));
    if is_split_folder && !source.is_zip() {
        let here = Path::new(source.location()).join(prefix.trim_end_matches('/'));
        let parent = here
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "..".into());
        return format!(
            "it is the train/ or test/ folder of a release (it holds {}); pass its parent folder, {parent}",
            children
                .iter()
                .filter(|(c, dir)| *dir && split_dirs.contains(c))
                .map(|(c, _)| format!("{c}/"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let in_split_subfolder = Path::new(source.location())
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| split_dirs.contains(&n));
    if in_split_subfolder && !source.is_zip() && prefix.is_empty() {
        let pass = crate::release::source::release_folder_above(Path::new(source.location()))
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "the folder two levels up".into());
        return format!(
            "it is one of a release's image or annotation folders; pass the release root, {pass}"
        );
    }
    let zips: Vec<&str> = entries
        .keys()
        .filter(|k| names::has_extension(k, &["zip"]))
        .collect();
    match zips.as_slice() {
        [one] if !source.is_zip() => {
            return format!(
                "it holds the release zip, not the release; pass {}",
                joined(one)
            )
        }
        [one] => {
            return format!(
                "it only wraps another archive, {one:?}, which holds no release either; extract it (e.g. `unzip {}`) and pass what it unpacks to",
                source.location()
            )
        }
        [] => {}
        many if !source.is_zip() => {
            return format!(
                "it holds {} zip files and no release ({}); pass the release zip itself",
                many.len(),
                many.iter().map(|z| joined(z)).collect::<Vec<_>>().join(", ")
            )
        }
        many => {
            return format!(
                "it holds {} zip files and no release ({}); extract the release zip (e.g. `unzip {}`) and pass it",
                many.len(),
                many.join(", "),
                source.location()
            )
        }
    }
    let shown: Vec<&str> = entries.keys().take(10).collect();
    let deeper = if prefix.matches('/').count() >= MAX_ROOT_DEPTH {
        format!(
            "; the search stops {MAX_ROOT_DEPTH} folders down, at {}: pass the release root folder itself",
            joined(prefix.trim_end_matches('/'))
        )
    } else {
        String::new()
    };
    format!(
        "no train.csv, test.csv, train/ or test/ at the top or in the folders below it (found: {}{}){deeper}",
        shown.join(", "),
        if entries.len() > 10 { ", …" } else { "" }
    )
}

impl Release {
    /// Opens a release with default options.
    pub fn open(path: impl AsRef<Path>) -> Result<Release> {
        Self::open_with(path, OpenOptions::default())
    }

    /// Opens a release: `path` is its root, a folder holding it (through up to
    /// [`MAX_ROOT_DEPTH`] levels of single folders), a `.zip` holding it the same
    /// way, or a `.zip` holding that `.zip`.
    pub fn open_with(path: impl AsRef<Path>, options: OpenOptions) -> Result<Release> {
        let source = open_source(path.as_ref(), &options.limits, &options.stop)?;
        Self::from_source(source, options)
    }

    /// Opens a release from an already opened source.
    pub(crate) fn from_source(source: Box<dyn Source>, options: OpenOptions) -> Result<Release> {
        let root = find_root(source.as_ref())?;
        let mut splits: BTreeMap<Split, SplitFiles> = BTreeMap::new();
        let mut extra = Vec::new();
        let img_dirs = Split::ALL.map(|s| format!("{}/", layout::images_dir(s)));
        let npz_dirs = Split::ALL.map(|s| format!("{}/", layout::npz_dir(s)));
        for key in source.entries().keys() {
            let Some(rel) = key.strip_prefix(root.as_str()) else {
                continue;
            };
            let mut placed = false;
            for (i, split) in Split::ALL.into_iter().enumerate() {
                let files = splits.entry(split).or_default();
                if let Some(name) = rel.strip_prefix(img_dirs[i].as_str()) {
                    if !name.contains('/') && is_image_name(name) {
                        files.images.push(name.to_string());
                    } else {
                        files.other.push(rel.to_string());
                    }
                    placed = true;
                } else if let Some(name) = rel.strip_prefix(npz_dirs[i].as_str()) {
                    if !name.contains('/') && has_extension(name, &["npz"]) {
                        files.npz.push(name.to_string());
                    } else {
                        files.other.push(rel.to_string());
                    }
                    placed = true;
                }
            }
            let known = rel == layout::csv_path(Split::Train)
                || rel == layout::csv_path(Split::Test)
                || rel == layout::DEMO_SCRIPT;
            if !placed && !known {
                extra.push(rel.to_string());
            }
        }
        let mut missing = Vec::new();
        for split in Split::ALL {
            let csv = format!("{root}{}", layout::csv_path(split));
            if !source.entries().contains_key(&csv) {
                missing.push(layout::csv_path(split).to_string());
            }
            let f = splits.entry(split).or_default();
            f.index_stems();
            // A folder is missing when nothing at all was found under it.
            for (found, dir) in [
                (&f.images, layout::images_dir(split)),
                (&f.npz, layout::npz_dir(split)),
            ] {
                if found.is_empty() && !f.other.iter().any(|o| o.starts_with(dir)) {
                    missing.push(format!("{dir}/"));
                }
            }
        }
        Ok(Release {
            source,
            root,
            options,
            splits,
            extra,
            missing,
            survey: std::sync::OnceLock::new(),
        })
    }

    /// The path the user gave.
    pub fn location(&self) -> &str {
        self.source.location()
    }

    /// The root folder inside the source ("" when the source is the root).
    pub fn root_prefix(&self) -> &str {
        &self.root
    }

    /// True when read from a zip archive.
    pub fn is_zip(&self) -> bool {
        self.source.is_zip()
    }

    /// The head images `name` names in `splits`, in their order: in each split
    /// the file of that exact name, or else every file whose [`stem`] it is (so
    /// `name` may leave out the extension). `name` may be a path: its last
    /// component is the name. The one lookup under [`Release::find_head`] and
    /// `show`'s `figures::show::find_image`, which differ only in what they do
    /// with several hits.
    pub fn heads_named(&self, name: &str, splits: &[Split]) -> Vec<(Split, &str)> {
        let base = names::basename(name);
        let mut hits = Vec::new();
        for &s in splits {
            let images = &self.files(s).images;
            let exact = match images.binary_search_by(|i| i.as_str().cmp(base)) {
                Ok(i) => Some(i),
                Err(_) => images.iter().position(|i| i.as_str() == base),
            };
            match exact {
                Some(i) => hits.push((s, images[i].as_str())),
                None => hits.extend(
                    images
                        .iter()
                        .filter(|i| stem(i) == base)
                        .map(|i| (s, i.as_str())),
                ),
            }
        }
        hits
    }

    /// The split and file name of head image `name` (a file name, or a path whose
    /// last component is one) in the first of `splits` that holds a file of that
    /// exact name ([`Release::heads_named`]); an
    /// [`crate::error::OptionError::NoSuchHead`] when none does.
    pub fn find_head(&self, name: &str, splits: &[Split]) -> Result<(Split, &str)> {
        let base = names::basename(name);
        self.heads_named(name, splits)
            .into_iter()
            .find(|(_, i)| *i == base)
            .ok_or_else(|| {
                crate::error::OptionError::NoSuchHead {
                    name: name.to_string(),
                    splits: splits
                        .iter()
                        .map(|s| s.name())
                        .collect::<Vec<_>>()
                        .join(" or "),
                }
                .into()
            })
    }

    /// The options it was opened with.
    pub fn options(&self) -> &OpenOptions {
        &self.options
    }

    /// The files of one split.
    pub fn files(&self, split: Split) -> &SplitFiles {
        static EMPTY: SplitFiles = SplitFiles {
            images: Vec::new(),
            npz: Vec::new(),
            other: Vec::new(),
            npz_by_stem: Vec::new(),
        };
        self.splits.get(&split).unwrap_or(&EMPTY)
    }

    /// The one list of heads: every head image of `splits` as (split, file name),
    /// in the order given, each split's images sorted by name.
    pub(crate) fn images_of<'a>(
        &'a self,
        splits: &'a [Split],
    ) -> impl Iterator<Item = (Split, &'a str)> + 'a {
        splits
            .iter()
            .flat_map(move |&s| self.files(s).images.iter().map(move |i| (s, i.as_str())))
    }

    /// [`Release::images_of`] both splits, train first.
    pub fn images(&self) -> impl Iterator<Item = (Split, &str)> + '_ {
        self.images_of(&Split::ALL)
    }

    /// Required layout pieces that are missing (root-relative).
    pub fn missing(&self) -> &[String] {
        &self.missing
    }

    /// Files outside the known layout (root-relative).
    pub fn extra_files(&self) -> &[String] {
        &self.extra
    }

    /// Entries skipped while listing the source.
    pub fn listing_issues(&self) -> &[ListingIssue] {
        self.source.issues()
    }

    /// Archive and desktop litter (`__MACOSX/`, `._*`, `.DS_Store`, …) that was
    /// left out of the listing, as named in the source.
    pub(crate) fn ignored_files(&self) -> &[String] {
        self.source.ignored()
    }

    /// The source entry of a root-relative path.
    pub fn entry(&self, rel: &str) -> Option<&Entry> {
        self.source.entries().get(&format!("{}{rel}", self.root))
    }

    /// Every file under the root: root-relative path and size, sorted by path.
    pub(crate) fn file_paths(&self) -> impl Iterator<Item = (&str, u64)> + '_ {
        let root = self.root.as_str();
        self.source
            .entries()
            .iter()
            .filter_map(move |(k, e)| k.strip_prefix(root).map(|rel| (rel, e.size)))
    }

    /// Root-relative path of a split's image.
    pub fn image_path(&self, split: Split, image: &str) -> String {
        format!("{}/{image}", layout::images_dir(split))
    }

    /// Root-relative path of a split's annotation file.
    pub fn npz_path(&self, split: Split, npz: &str) -> String {
        format!("{}/{npz}", layout::npz_dir(split))
    }

    /// A printable name for a root-relative path.
    pub fn display(&self, rel: &str) -> String {
        self.source.display(&format!("{}{rel}", self.root))
    }

    /// Reads a root-relative file, bounded by the entry limit. The bytes hold
    /// a share of the source's [`crate::release::limits::Budget`] until dropped (their
    /// size, a PPMd decoder's model, and for an `.npz` as much again for its
    /// values widened to f64), so threads reading large files wait for room
    /// instead of piling up.
    pub fn read(&self, rel: &str) -> Result<crate::release::limits::Held> {
        let path = format!("{}{rel}", self.root);
        let limit = self.options.limits.max_entry_bytes;
        let size = self
            .source
            .entries()
            .get(&path)
            .map_or(0, |e| e.size.min(limit));
        let widened = if rel.ends_with(".npz") { size } else { 0 };
        let overhead = self.source.read_overhead(&path)?;
        let budget = self.source.budget();
        let permit = budget.reserve(size.saturating_add(widened).saturating_add(overhead));
        let bytes = self.source.read(&path, limit)?;
        Ok(crate::release::limits::Budget::hold(bytes, permit))
    }

    /// The resources this run shares (see [`crate::release::limits::Budget`]).
    pub fn budget(&self) -> &crate::release::limits::Budget {
        self.source.budget()
    }

    /// Reads the first `max` bytes of a root-relative file.
    pub(crate) fn read_prefix(&self, rel: &str, max: u64) -> Result<Vec<u8>> {
        self.source.read_prefix(&format!("{}{rel}", self.root), max)
    }

    /// Parses a split's metadata CSV. A CSV with a header and no rows is an error
    /// too: a split's metadata describes the source image of every head it holds.
    pub fn metadata(&self, split: Split) -> Result<Metadata> {
        let rel = layout::csv_path(split);
        let bytes = self.read(rel)?;
        let path = self.display(rel);
        let m = parse_metadata_bounded(
            &path,
            &bytes,
            split,
            &self.options.columns,
            self.options.limits.max_csv_field_bytes,
            self.options.limits.max_csv_rows,
        )?;
        if m.records.is_empty() {
            return Err(Error::Csv {
                path,
                line: Some(2),
                message:
                    "no rows under the header: a split's metadata needs one row per source image"
                        .into(),
            });
        }
        Ok(m)
    }

    /// Every array of one annotation file.
    pub(crate) fn npz_arrays(&self, split: Split, npz: &str) -> Result<Vec<NpyArray>> {
        let rel = self.npz_path(split, npz);
        let bytes = self.read(&rel)?;
        crate::release::npz::read_npz_in(
            &self.display(&rel),
            &bytes,
            self.options.limits.max_entry_bytes,
            self.source.budget(),
            &|_| true,
        )
    }

    /// The survey of every annotation file of both splits (headers, and the values of
    /// 4-number arrays: [`survey::survey_npz`]), read once per release: the first
    /// call reads, later calls (schema detection again, `inspect`) get the same one.
    /// The release is read-only, so what the files hold cannot change in between.
    pub fn survey(&self) -> &survey::NpzSurvey {
        self.survey.get_or_init(|| {
            survey::survey_of(
                self,
                &survey::read_all_npz(self, survey::SURVEY_VALUES_UP_TO),
            )
        })
    }

    /// [`Release::survey`], made from files already read by
    /// [`survey::read_all_npz`] when it was not made yet (export reads every
    /// file once for its labels and surveys that read): one survey per release.
    pub(crate) fn survey_from(&self, read: &[survey::NpzRead]) -> &survey::NpzSurvey {
        self.survey.get_or_init(|| survey::survey_of(self, read))
    }

    /// Detects the schema from the key sets of every annotation file of both
    /// splits ([`Release::survey`], headers only), preferring the keys
    /// the release's `demo.py` reads when several arrays fit a field, and
    /// applying the overrides; see [`Release::detect_schema_from`].
    pub fn detect_schema(&self) -> Result<Schema> {
        self.detect_schema_for(crate::release::schema::SchemaNeeds::ALL)
    }

    /// The one schema detection entry point: [`Release::detect_schema`]'s rules,
    /// keeping what the caller reads (`needs`: the box, the mesh); a mesh that is
    /// required and stored by no file is an error.
    pub fn detect_schema_for(&self, needs: crate::release::schema::SchemaNeeds) -> Result<Schema> {
        let schema = self.detect_schema_from(self.survey())?;
        needs.apply(schema, self.location())
    }

    /// [`Release::detect_schema`] from a survey already made. The bbox layout,
    /// unless overridden, is decided from every box of both splits (see
    /// [`infer_bbox_format`]; image sizes are read only when some box cannot be
    /// corners).
    pub(crate) fn detect_schema_from(&self, survey: &survey::NpzSurvey) -> Result<Schema> {
        let Some(first) = survey.sets.first() else {
            // No file could be read: the first one's own error says why.
            if let Some(&(split, i, _)) = survey.unreadable.first() {
                self.npz_arrays(split, &self.files(split).npz[i])?;
            }
            return Err(Error::NotARelease {
                path: self.location().to_string(),
                reason: "no .npz annotation files found".into(),
            });
        };
        let sets: Vec<KeySetRef<'_>> = survey
            .sets
            .iter()
            .map(|s| KeySetRef {
                arrays: &s.arrays,
                files: s.files,
                example: &s.example,
            })
            .collect();
        let preferred = self.demo_keys().unwrap_or_default();
        let mut schema =
            detect_from_key_sets(&first.example, &sets, &self.options.schema, &preferred)?;
        if let (Some(key), None) = (&schema.bbox, self.options.schema.bbox_format) {
            // The boxes under the schema's key and under its alternates.
            let found: Vec<(Split, usize, [f64; 4])> = std::iter::once(key.as_str())
                .chain(
                    schema
                        .alternates
                        .iter()
                        .filter(|alt| alt.role == crate::release::schema::KeyRole::BBox)
                        .map(|alt| alt.key.as_str()),
                )
                .flat_map(|k| survey.boxes.get(k).map(Vec::as_slice).unwrap_or_default())
                .copied()
                .collect();
            let mut boxes: Vec<BoxSample> = found.iter().map(|&(_, _, b)| (b, None)).collect();
            // Sizes matter only when some box is impossible as corners.
            if infer_bbox_format(&boxes) == Some(BBoxFormat::Xywh) {
                let mut sizes: BTreeMap<(Split, usize), (u32, u32)> = BTreeMap::new();
                for split in Split::ALL {
                    for image in &self.files(split).images {
                        if let (Some(i), Ok(size)) = (
                            self.npz_index_for(split, image),
                            self.image_size(split, image),
                        ) {
                            sizes.insert((split, i), size);
                        }
                    }
                }
                boxes = found
                    .iter()
                    .map(|&(split, i, b)| (b, sizes.get(&(split, i)).copied()))
                    .collect();
            }
            if let Some(f) = infer_bbox_format(&boxes) {
                schema.bbox_format = f;
            }
        }
        Ok(schema)
    }

    /// The npz keys the release's `demo.py` reads by name (see
    /// [`demo_script_keys`]): its first [`DEMO_SCRIPT_BYTES`] are scanned as text,
    /// never run. `None` when there is no `demo.py` or it cannot be read.
    pub(crate) fn demo_keys(&self) -> Option<Vec<String>> {
        self.entry(layout::DEMO_SCRIPT)?;
        let bytes = self
            .read_prefix(layout::DEMO_SCRIPT, DEMO_SCRIPT_BYTES)
            .ok()?;
        Some(demo_script_keys(&String::from_utf8_lossy(&bytes)))
    }

    /// The arrays of one annotation file that `schema` uses, decoded; the
    /// others header only ([`crate::release::npz::read_npz_in`]).
    pub(crate) fn npz_arrays_for(
        &self,
        split: Split,
        npz: &str,
        schema: &Schema,
    ) -> Result<Vec<NpyArray>> {
        let bytes = self.read(&self.npz_path(split, npz))?;
        self.npz_arrays_of(split, npz, &bytes, schema)
    }

    /// [`Release::npz_arrays_for`] of an annotation file's bytes already read.
    pub(crate) fn npz_arrays_of(
        &self,
        split: Split,
        npz: &str,
        bytes: &[u8],
        schema: &Schema,
    ) -> Result<Vec<NpyArray>> {
        let keys = schema.keys();
        crate::release::npz::read_npz_in(
            &self.display(&self.npz_path(split, npz)),
            bytes,
            self.options.limits.max_entry_bytes,
            self.source.budget(),
            &|name| keys.contains(&name),
        )
    }

    /// The one annotation read every command uses: the schema's arrays of one
    /// annotation file's `bytes` ([`Release::npz_arrays_of`]), with the schema's units
    /// applied ([`crate::release::annotation::annotation_from_arrays_sized`]; `size` is the
    /// paired image's, needed only for normalised landmarks).
    pub(crate) fn annotation_of(
        &self,
        split: Split,
        npz: &str,
        bytes: &[u8],
        schema: &Schema,
        size: Option<(u32, u32)>,
    ) -> Result<Annotation> {
        let arrays = self.npz_arrays_of(split, npz, bytes, schema)?;
        self.annotation_from_arrays(split, npz, &arrays, schema, size)
    }

    /// The second step of [`Release::annotation_of`], for arrays already read (at
    /// least the schema's keys with their values): the schema's units applied
    /// ([`crate::release::annotation::annotation_from_arrays_sized`]).
    pub fn annotation_from_arrays(
        &self,
        split: Split,
        npz: &str,
        arrays: &[NpyArray],
        schema: &Schema,
        size: Option<(u32, u32)>,
    ) -> Result<Annotation> {
        crate::release::annotation::annotation_from_arrays_sized(
            &self.display(&self.npz_path(split, npz)),
            arrays,
            schema,
            size,
        )
    }

    /// Reads one annotation file under `schema` ([`Release::annotation_of`] without an
    /// image size: normalised landmarks are an error here; see [`Release::sample`]).
    pub fn annotation(&self, split: Split, npz: &str, schema: &Schema) -> Result<Annotation> {
        let bytes = self.read(&self.npz_path(split, npz))?;
        self.annotation_of(split, npz, &bytes, schema, None)
    }

    /// Decodes one head image, bounded by the byte and pixel limits (the
    /// header's width × height is checked first; see [`crate::release::image_io::decode`]).
    pub fn load_image(&self, split: Split, image: &str) -> Result<image::DynamicImage> {
        let rel = self.image_path(split, image);
        let bytes = self.read(&rel)?;
        crate::release::image_io::decode(
            &self.display(&rel),
            &bytes,
            &self.options.limits,
            self.budget(),
        )
    }

    /// The annotation file name that pairs with an image (same stem), if present.
    pub fn npz_for(&self, split: Split, image: &str) -> Option<&str> {
        self.npz_index_for(split, image)
            .map(|i| self.files(split).npz[i].as_str())
    }

    /// [`Release::npz_for`] as a position in the split's annotation list.
    pub(crate) fn npz_index_for(&self, split: Split, image: &str) -> Option<usize> {
        self.files(split).npz_with_stem(stem(image))
    }

    /// One sample: an image and its paired annotation.
    pub fn sample(&self, split: Split, image: &str, schema: &Schema) -> Result<Sample> {
        let npz = self.npz_for(split, image).ok_or_else(|| Error::Npz {
            path: self.display(&self.image_path(split, image)),
            message: format!(
                "no annotation {}.npz in {}",
                stem(image),
                layout::npz_dir(split)
            ),
        })?;
        let arrays = self.npz_arrays_for(split, npz, schema)?;
        self.sample_from_arrays(split, image, npz, &arrays, schema)
    }

    /// [`Release::sample`] from the arrays of its annotation file `npz`, already
    /// read (at least the schema's keys with their values).
    pub(crate) fn sample_from_arrays(
        &self,
        split: Split,
        image: &str,
        npz: &str,
        arrays: &[NpyArray],
        schema: &Schema,
    ) -> Result<Sample> {
        // Normalised landmarks are scaled by the image's size (its header only).
        let size = match schema.landmark_units {
            Some(crate::release::schema::LandmarkUnits::Normalized) => {
                Some(self.image_size(split, image)?)
            }
            _ => None,
        };
        let annotation = self.annotation_from_arrays(split, npz, arrays, schema, size)?;
        Ok(Sample {
            split,
            image: image.to_string(),
            npz: npz.to_string(),
            annotation,
        })
    }

    /// Iterates lazily over a split's samples (one file read per step).
    pub fn samples<'a>(
        &'a self,
        split: Split,
        schema: &'a Schema,
    ) -> impl Iterator<Item = Result<Sample>> + 'a {
        self.files(split)
            .images
            .iter()
            .map(move |img| self.sample(split, img, schema))
    }

    /// The pixel size of an image, from its header only.
    pub fn image_size(&self, split: Split, image: &str) -> Result<(u32, u32)> {
        let rel = self.image_path(split, image);
        let limit = self.options.limits.max_entry_bytes;
        let mut max = (16 * 1024).min(limit);
        loop {
            let bytes = self.read_prefix(&rel, max)?;
            match crate::release::image_io::dimensions(&bytes) {
                Ok(d) => return Ok(d),
                Err(source) if (bytes.len() as u64) < max => {
                    return Err(Error::Decode {
                        path: self.display(&rel),
                        source,
                    })
                }
                // The last step reads up to the entry bound itself, as every
                // command that reads the whole file does, so a header after
                // megabytes of metadata segments is found by all of them.
                Err(_) if max >= limit => {
                    let hint = Hint::RaiseLimit(Limit::EntryBytes);
                    let text =
                        Text::new(format!("no image header found in the first {limit} bytes"))
                            .clause(" (raise the limit with ", hint.clone(), ")");
                    return Err(Error::Image {
                        path: self.display(&rel),
                        message: String::new(),
                    }
                    .advised(hint, text));
                }
                Err(_) => max = max.saturating_mul(8).min(limit),
            }
        }
    }
}
