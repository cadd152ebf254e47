//! A release read in place from a zip archive, or from a zip inside one (stored:
//! a window of the outer file; compressed: inflated into an unlinked temporary
//! file). Never extracted, never written to.

use std::fs::File;
use std::io::Read;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;

use super::shared_file::{Backing, SharedFile};
use super::zip_checks::{
    declared_entries, entry_overhead, local_header_disagrees, method_name, unsupported_method,
    LocalHeader,
};
use super::{buffer_for, is_unsafe_name, normalised_name, Collector, ListingIssue, Source};
use crate::error::hint::Limit;
use crate::error::{Error, LimitExceeded, Result};
use crate::release::layout;
use crate::release::limits::{Budget, Limits};
use crate::release::listing::{Entry, Listing};
use crate::sample::Split;
use crate::vocab::names;

/// A new file in the system's temporary folder, opened for reading and
/// writing and unlinked at once (owner-only permissions while it has a name).
fn unlinked_temp_file() -> std::io::Result<File> {
    let dir = std::env::temp_dir();
    for n in 0..100u32 {
        let path = dir.join(format!(".bengal-hp-inner-{}-{n}.zip", std::process::id()));
        let mut opts = std::fs::OpenOptions::new();
        opts.read(true).write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            opts.mode(0o600);
        }
        match opts.open(&path) {
            Ok(f) => {
                std::fs::remove_file(&path)?;
                return Ok(f);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::ErrorKind::AlreadyExists.into())
}

/// A release read in place from a zip archive (or from a zip inside one).
#[derive(Debug)]
pub(crate) struct ZipSource {
    location: String,
    reader: SharedFile,
    archive: zip::ZipArchive<SharedFile>,
    entries: Listing,
    issues: Vec<ListingIssue>,
    ignored: Vec<String>,
    budget: Budget,
}

impl ZipSource {
    /// Reads the central directory of `path`.
    pub fn open(path: &Path, limits: &Limits) -> Result<Self> {
        let location = path.display().to_string();
        let file = File::open(path).map_err(|e| Error::io(&location, e))?;
        let len = file.metadata().map_err(|e| Error::io(&location, e))?.len();
        let reader = SharedFile::new(Backing::File(Arc::new(file)), 0, len);
        Self::from_reader(location, reader, limits, Budget::new(limits))
    }

    /// Lists an archive, in phases: the entry count its end record declares,
    /// the central directory, where each entry's bytes lie, the entries
    /// themselves, then what the listing as a whole shows.
    fn from_reader(
        location: String,
        reader: SharedFile,
        limits: &Limits,
        budget: Budget,
    ) -> Result<Self> {
        // The entry count the end record declares, checked before the zip
        // crate reads (and holds) the whole central directory.
        if let Some(n) = declared_entries(&reader).filter(|&n| n > limits.max_entries as u64) {
            return Err(too_many_entries(location, n, limits));
        }
        // The directory, read once into memory for the zip crate's many small
        // reads of it; let go of once the listing is made.
        reader.hold_directory();
        let mut archive = Self::directory(&location, &reader, limits)?;
        let local = Self::extents(&location, &reader, &mut archive, limits)?;
        let listed = Self::list(&reader, &mut archive, &local);
        let (files, mut issues) = listed.checked(&location)?;
        reader.drop_directory();
        let (entries, dropped) = Listing::new(files.entries);
        issues.extend(dropped.into_iter().map(|path| ListingIssue {
            path,
            problem: "duplicate entry name: only the first is used".into(),
        }));
        let mut ignored = files.ignored;
        ignored.sort();
        Ok(Self {
            location,
            reader,
            archive,
            entries,
            issues,
            ignored,
            budget,
        })
    }

    /// Phase 1: the central directory, refused when it is not a whole release
    /// zip's (a truncated download), names one entry twice, or holds more
    /// entries than the limit.
    fn directory(
        location: &str,
        reader: &SharedFile,
        limits: &Limits,
    ) -> Result<zip::ZipArchive<SharedFile>> {
        let zip_error = |message: &str| Error::Zip {
            path: location.to_string(),
            message: message.to_string(),
            source: None,
        };
        let archive = zip::ZipArchive::new(reader.clone()).map_err(|e| Error::Zip {
            path: location.to_string(),
            message: format!("{e} (is it a zip file, and was the download complete?)"),
            source: Some(e),
        })?;
        // A release zip cut short has lost its own directory; the last one left
        // is that of an `.npz` stored inside it, found past the file's start.
        if archive.offset() > 0
            && !archive.is_empty()
            && archive
                .file_names()
                .all(|n| n.is_ok_and(|n| n.ends_with(".npy")))
        {
            return Err(zip_error("the download is truncated: the archive's end is missing, and the only directory left is that of an .npz stored inside it (download it again)"));
        }
        // The zip crate keeps one entry per name (the last), so which copy a
        // reader gets would depend on the reader: refuse rather than guess.
        if archive.has_duplicate_names() {
            return Err(zip_error("it holds several entries under one name (a damaged or tampered archive: zip tools disagree on which one is read)"));
        }
        if archive.len() > limits.max_entries {
            return Err(too_many_entries(
                location.to_string(),
                archive.len() as u64,
                limits,
            ));
        }
        Ok(archive)
    }

    /// Phase 2: where each entry's bytes lie. Each entry's local header is read
    /// once (one `pread`, in parallel: the reads are spread over the archive),
    /// which tells whether the zip crate can find its data (the test
    /// `by_index_raw` makes, asked of the crate itself only where this read
    /// finds a problem) and, in phase 3, whether it agrees with the central
    /// directory. Refused: two entries whose bytes overlap, two names that are
    /// one once normalised, and sizes declared past the zip-ratio bound.
    fn extents(
        location: &str,
        reader: &SharedFile,
        archive: &mut zip::ZipArchive<SharedFile>,
        limits: &Limits,
    ) -> Result<Vec<Located>> {
        let zip_error = |message: String| Error::Zip {
            path: location.to_string(),
            message,
            source: None,
        };
        let places: Vec<Option<(u64, u64, usize)>> = (0..archive.len())
            .map(|i| {
                let f = archive.by_index_data(i).ok()?;
                Some((f.header_start(), f.compressed_size(), f.name_raw().len()))
            })
            .collect();
        let headers: Vec<Option<LocalHeader>> = places
            .par_iter()
            .map(|place| {
                let (start, compressed, name_len) = (*place)?;
                LocalHeader::read(reader, start, name_len)
                    .filter(|h| h.data_end(start, compressed).is_some())
            })
            .collect();
        let located: Vec<Located> = headers
            .into_iter()
            .enumerate()
            .map(|(i, header)| {
                let readable = header.is_some() || archive.by_index_raw(i).is_ok();
                Located { header, readable }
            })
            .collect();
        // Where each entry's bytes lie (local header to end of data, at least),
        // and each name normalised, for the overlap and duplicate tests.
        let mut ranges: Vec<(u64, u64, usize)> = Vec::with_capacity(archive.len());
        let mut normalised: std::collections::HashMap<String, String> = Default::default();
        let (mut declared, mut compressed) = (0u64, 0u64);
        for (i, _) in located.iter().enumerate().filter(|(_, l)| l.readable) {
            let Ok(f) = archive.by_index_data(i) else {
                continue;
            };
            let start = f.header_start();
            ranges.push((
                start,
                start.saturating_add(30).saturating_add(f.compressed_size()),
                i,
            ));
            declared = declared.saturating_add(f.size());
            compressed = compressed.saturating_add(f.compressed_size());
            let raw = String::from_utf8_lossy(f.name_raw()).into_owned();
            let key = normalised_name(&raw);
            if !key.is_empty() && !f.is_dir() {
                if let Some(first) = normalised.insert(key, raw.clone()) {
                    return Err(zip_error(format!(
                        "it holds several entries under one name once normalised ({} and {}; a damaged or tampered archive: zip tools disagree on which one is read)",
                        crate::vocab::untrusted::escape(&first),
                        crate::vocab::untrusted::escape(&raw)
                    )));
                }
            }
        }
        ranges.sort_unstable();
        if let Some(w) = ranges.windows(2).find(|w| w[1].0 < w[0].1) {
            return Err(zip_error(format!(
                "entries #{} and #{} overlap in the archive (a zip bomb, or a tampered archive): not read",
                w[0].2.min(w[1].2),
                w[0].2.max(w[1].2)
            )));
        }
        let allowed = compressed
            .saturating_mul(limits.max_zip_ratio)
            .saturating_add(1 << 30);
        if declared > allowed {
            return Err(LimitExceeded::new(
                Limit::ZipRatio,
                location,
                format!(
                    "its entries declare {declared} bytes uncompressed from {compressed} compressed"
                ),
                None,
                limits.max_zip_ratio,
            )
            .detail(" times as much (+1 GiB): a zip bomb?")
            .into());
        }
        Ok(located)
    }

    /// Phase 3: the entries, one by one. What a release has no use for or this
    /// build cannot read is set aside (litter), counted (methods, encryption)
    /// or recorded as a listing issue (an unsafe or non-UTF-8 name, a link, a
    /// local header that disagrees with the directory); the rest is listed.
    fn list(
        reader: &SharedFile,
        archive: &mut zip::ZipArchive<SharedFile>,
        located: &[Located],
    ) -> Listed {
        let mut out = Listed::default();
        for (i, place) in located.iter().enumerate() {
            if !place.readable {
                if let Err(e) = archive.by_index_raw(i) {
                    out.issues.push(ListingIssue {
                        path: format!("entry #{i}"),
                        problem: e.to_string(),
                    });
                    continue;
                }
            }
            let f = match archive.by_index_data(i) {
                Ok(f) => f,
                Err(e) => {
                    out.issues.push(ListingIssue {
                        path: format!("entry #{i}"),
                        problem: e.to_string(),
                    });
                    continue;
                }
            };
            let raw_name = String::from_utf8_lossy(f.name_raw()).into_owned();
            if f.is_dir() {
                continue;
            }
            let mut skip = |path: String, problem: &str| {
                out.issues.push(ListingIssue {
                    path,
                    problem: problem.into(),
                })
            };
            let Some(safe) = f.enclosed_name().filter(|_| !is_unsafe_name(&raw_name)) else {
                skip(
                    raw_name,
                    "unsafe entry name (absolute or with `..`): skipped",
                );
                continue;
            };
            let Some(rel) = safe.to_str().map(|s| s.replace('\\', "/")) else {
                skip(raw_name, "entry name is not valid UTF-8: skipped");
                continue;
            };
            if names::is_litter(&rel) {
                out.files.ignored.push(rel);
                continue;
            }
            if let Some(n) = unsupported_method(f.compression()) {
                out.unreadable.entry(n).or_insert((0, rel.clone())).0 += 1;
                continue;
            }
            if f.encrypted() {
                out.encrypted += 1;
                skip(rel, "encrypted entry: skipped");
                continue;
            }
            if f.is_symlink() {
                skip(rel, "symbolic link entry: skipped");
                continue;
            }
            let method = f.compression();
            let start = f.header_start();
            // From the header read in phase 2; read again only where that read
            // could not tell (the local name's length differs from the central one).
            let disagrees = match place
                .header
                .as_ref()
                .and_then(|h| h.verdict(&raw_name, method))
            {
                Some(v) => v,
                None => local_header_disagrees(reader, start, &raw_name, method),
            };
            if let Some(problem) = disagrees {
                out.issues.push(ListingIssue { path: rel, problem });
                continue;
            }
            out.files.push(
                rel,
                Entry {
                    size: f.size(),
                    crc32: Some(f.crc32()),
                    index: Some(i),
                    raw: None,
                },
            );
        }
        out
    }

    /// The one `.zip` entry of an archive that holds no release itself (no
    /// `train.csv`, `test.csv` or split folder at any depth) and exactly one
    /// zip: a repository's "download all" around the release zip.
    pub(super) fn wrapped_zip(&self) -> Option<String> {
        let dirs: Vec<String> = Split::ALL
            .iter()
            .flat_map(|s| [layout::images_dir(*s), layout::npz_dir(*s)])
            .map(|d| format!("{d}/"))
            .collect();
        let marker = |k: &str| {
            let base = names::basename(k);
            Split::ALL.iter().any(|s| base == layout::csv_path(*s))
                || dirs.iter().any(|d| k.contains(d.as_str()))
        };
        if self.entries.keys().any(marker) {
            return None;
        }
        let mut zips = self
            .entries
            .keys()
            .filter(|k| names::has_extension(k, &["zip"]));
        match (zips.next(), zips.next()) {
            (Some(z), None) => Some(z.to_string()),
            _ => None,
        }
    }

    /// Opens the zip entry `key` of this archive as an archive of its own: a
    /// stored entry as a window of this archive's bytes (read in place), a
    /// compressed one inflated into memory, up to
    /// [`Limits::max_inner_zip_bytes`]. It is never written to disk.
    pub(super) fn open_inner(self, key: &str, limits: &Limits) -> Result<ZipSource> {
        let (mut archive, i) = self.reader_for(key)?;
        let what = self.display(key);
        let f = archive.by_index_raw(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
            source: Some(e),
        })?;
        let stored = f.compression() == zip::CompressionMethod::Stored;
        let (declared, packed, start) = (f.size(), f.compressed_size(), f.data_start());
        drop(f);
        let reader = match start {
            Some(start) if stored && packed == declared => {
                let end = start
                    .checked_add(declared)
                    .filter(|e| *e <= self.reader.len);
                if end.is_none() {
                    return Err(Error::Zip {
                        path: what,
                        message: format!(
                            "the inner archive runs past the end of {} (was the download complete?)",
                            self.location
                        ),
                        source: None,
                    });
                }
                SharedFile::new(
                    self.reader.backing.clone(),
                    self.reader.base + start,
                    declared,
                )
            }
            _ => {
                let limit = limits.max_inner_zip_bytes;
                if declared > limit {
                    return Err(LimitExceeded::new(
                        Limit::InnerZipBytes,
                        what,
                        format!("this release zip is compressed inside the outer one and declares {declared} bytes"),
                        Some(declared),
                        limit,
                    )
                    .detail(format!(
                        " inflated to a temporary file (or extract {key} from the outer zip and pass it)"
                    ))
                    .into());
                }
                let file = self.inflate_to_temp(key, declared, &what)?;
                SharedFile::new(Backing::File(Arc::new(file)), 0, declared)
            }
        };
        let mut inner = ZipSource::from_reader(what, reader, limits, self.budget.clone())?;
        // What was set aside or skipped in the outer archive is named in full.
        inner
            .ignored
            .extend(self.ignored.iter().map(|p| self.display(p)));
        inner
            .issues
            .extend(self.issues.iter().map(|i| ListingIssue {
                path: self.display(&i.path),
                problem: i.problem.clone(),
            }));
        Ok(inner)
    }

    /// Inflates a whole entry of `declared` bytes into a temporary file that
    /// is unlinked as soon as it is created (so nothing is left behind, even
    /// on Ctrl-C or a crash; only this process's open handle keeps it), never
    /// into memory; an entry holding more or less than it declares is an
    /// error.
    fn inflate_to_temp(&self, key: &str, declared: u64, what: &str) -> Result<File> {
        let (mut archive, i) = self.reader_for(key)?;
        let err = |message: String| Error::Zip {
            path: what.to_string(),
            message,
            source: None,
        };
        self.charge(&mut archive, i, what)?;
        let f = archive.by_index(i).map_err(|e| err(e.to_string()))?;
        let mut file = unlinked_temp_file().map_err(|e| {
            err(format!(
                "cannot create a temporary file to inflate it into ({e}): extract {key} from the outer zip and pass it"
            ))
        })?;
        let copied =
            std::io::copy(&mut f.take(declared.saturating_add(1)), &mut file).map_err(|e| {
                err(format!(
                    "corrupt entry, or the temporary file could not be written: {e}"
                ))
            })?;
        if copied != declared {
            return Err(err(format!(
                "entry declares {declared} bytes but holds {}",
                if copied > declared {
                    "more".to_string()
                } else {
                    copied.to_string()
                }
            )));
        }
        Ok(file)
    }

    /// Charges entry `i`'s inflation (and PPMd model) to the run's budget
    /// before it is opened ([`Budget::charge_inflate`]).
    fn charge(
        &self,
        archive: &mut zip::ZipArchive<SharedFile>,
        i: usize,
        what: &str,
    ) -> Result<()> {
        let f = archive.by_index_raw(i).map_err(|e| Error::Zip {
            path: what.to_string(),
            message: e.to_string(),
            source: Some(e),
        })?;
        if f.compression() == zip::CompressionMethod::Stored {
            return Ok(());
        }
        let (size, packed) = (f.size(), f.compressed_size());
        let model = entry_overhead(f);
        self.budget.charge_inflate(what, size, packed, model)
    }

    fn reader_for(&self, path: &str) -> Result<(zip::ZipArchive<SharedFile>, usize)> {
        let i = self
            .entries
            .get(path)
            .and_then(|e| e.index)
            .ok_or_else(|| Error::Zip {
                path: self.display(path),
                message: "no such entry".into(),
                source: None,
            })?;
        Ok((self.archive.clone(), i))
    }
}

/// An entry's place in an archive, from phase 2 of [`ZipSource::from_reader`].
struct Located {
    /// Its local header, when one read of it found the entry's data.
    header: Option<LocalHeader>,
    /// Whether the zip crate can find its data.
    readable: bool,
}

/// What phase 3 of [`ZipSource::from_reader`] found.
#[derive(Default)]
struct Listed {
    files: Collector,
    issues: Vec<ListingIssue>,
    /// Entries this build cannot decompress, by method number: (count, first name).
    unreadable: std::collections::BTreeMap<u16, (usize, String)>,
    /// Encrypted entries.
    encrypted: usize,
}

impl Listed {
    /// Phase 4: the listing as a whole, refused when entries use a method this
    /// build cannot read, when every readable entry is encrypted, or when two
    /// names are one in NFC.
    fn checked(self, location: &str) -> Result<(Collector, Vec<ListingIssue>)> {
        let zip_error = |message: String| Error::Zip {
            path: location.to_string(),
            message,
            source: None,
        };
        if !self.unreadable.is_empty() {
            let total: usize = self.unreadable.values().map(|(c, _)| c).sum();
            let methods: Vec<String> = self.unreadable.keys().map(|n| method_name(*n)).collect();
            let (_, example) = self.unreadable.values().next().expect("not empty");
            return Err(zip_error(format!(
                "{total} entr{} (e.g. {example}) use{} compression method {}, which this build cannot read: re-zip with Deflate, or extract the archive with a tool that reads it and pass the folder",
                if total == 1 { "y" } else { "ies" },
                if total == 1 { "s" } else { "" },
                methods.join(", ")
            )));
        }
        if self.files.entries.is_empty() && self.encrypted > 0 {
            return Err(zip_error(format!(
                "every readable entry ({}) is encrypted (password-protected): extract it with its password and pass the folder",
                self.encrypted
            )));
        }
        if let Some((a, b)) = self.files.nfc_collision() {
            return Err(zip_error(format!(
                "it holds two entries under one name: {}",
                Collector::nfc_collision_message(&a, &b)
            )));
        }
        Ok((self.files, self.issues))
    }
}

/// The refusal of an archive of `n` entries, over [`Limits::max_entries`].
fn too_many_entries(location: String, n: u64, limits: &Limits) -> Error {
    LimitExceeded::new(
        Limit::Entries,
        location,
        format!("{n} entries"),
        Some(n),
        limits.max_entries as u64,
    )
    .into()
}

impl Source for ZipSource {
    fn location(&self) -> &str {
        &self.location
    }
    fn entries(&self) -> &Listing {
        &self.entries
    }
    fn issues(&self) -> &[ListingIssue] {
        &self.issues
    }
    fn ignored(&self) -> &[String] {
        &self.ignored
    }
    fn read(&self, path: &str, limit: u64) -> Result<Vec<u8>> {
        let (mut archive, i) = self.reader_for(path)?;
        let what = self.display(path);
        self.charge(&mut archive, i, &what)?;
        let f = archive.by_index(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
            source: Some(e),
        })?;
        if f.size() > limit {
            return Err(LimitExceeded::new(
                Limit::EntryBytes,
                what,
                format!("declares {} bytes", f.size()),
                Some(f.size()),
                limit,
            )
            .detail(" (a zip bomb?)")
            .into());
        }
        let declared = f.size();
        // Never inflate more than one byte past the declared size: an entry that
        // lies about its size (a zip bomb) stops there instead of at the limit.
        let mut buf = buffer_for(declared);
        f.take(declared.saturating_add(1))
            .read_to_end(&mut buf)
            .map_err(|e| Error::Zip {
                path: what.clone(),
                message: format!("corrupt entry: {e}"),
                source: None,
            })?;
        if buf.len() as u64 != declared {
            let holds = if buf.len() as u64 > declared {
                "more".to_string()
            } else {
                buf.len().to_string()
            };
            return Err(Error::Zip {
                path: what,
                message: format!("entry declares {declared} bytes but holds {holds}"),
                source: None,
            });
        }
        Ok(buf)
    }
    fn read_prefix(&self, path: &str, max: u64) -> Result<Vec<u8>> {
        let (mut archive, i) = self.reader_for(path)?;
        let what = self.display(path);
        self.charge(&mut archive, i, &what)?;
        let f = archive.by_index(i).map_err(|e| Error::Zip {
            path: what.clone(),
            message: e.to_string(),
            source: Some(e),
        })?;
        let mut buf = Vec::new();
        f.take(max).read_to_end(&mut buf).map_err(|e| Error::Zip {
            path: what,
            message: format!("corrupt entry: {e}"),
            source: None,
        })?;
        Ok(buf)
    }
    fn is_zip(&self) -> bool {
        true
    }
    fn budget(&self) -> &Budget {
        &self.budget
    }
    fn read_overhead(&self, path: &str) -> Result<u64> {
        let (mut archive, i) = self.reader_for(path)?;
        let f = archive.by_index_raw(i).map_err(|e| Error::Zip {
            path: self.display(path),
            message: e.to_string(),
            source: Some(e),
        })?;
        Ok(entry_overhead(f))
    }
}
