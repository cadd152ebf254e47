//! The corrections file of `bengal-hp review`: one CSV row per reviewed head
//! (image, split, yaw, pitch, roll, status, annotator, utc, note), the last
//! decision about a head winning.
//!
//! Every save rewrites the whole file durably before it returns: the rows go to
//! a temporary file in the same folder, which is flushed to disk (`fsync`),
//! renamed over the file, and the folder itself is flushed, so a crash or a
//! `kill -9` after a save returned loses nothing and never leaves half a file.
//! One writer at a time: [`CorrectionsFile::open`] takes an exclusive lock on a
//! `FILE.lock` beside the file (released by the kernel when the process ends,
//! however it ends), and a second writer is refused.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{CorrectionProblem, Encoding, Error, Result, ReviewError};
use crate::sample::Split;

/// The columns of the corrections file, in order.
pub const COLUMNS: [&str; 9] = [
    "image",
    "split",
    "yaw",
    "pitch",
    "roll",
    "status",
    "annotator",
    "utc",
    "note",
];

/// The largest corrections file read, bytes.
pub(crate) const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;
/// The longest note kept, characters.
pub(crate) const MAX_NOTE_CHARS: usize = 500;
/// The longest annotator name, characters.
pub(crate) const MAX_ANNOTATOR_CHARS: usize = 64;
/// The largest magnitude of a stored angle, degrees (verify's `annotations.ranges`).
pub(crate) const MAX_ANGLE_DEG: f64 = 180.0;

/// What the annotator decided about a head.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
pub enum Status {
    /// The stored angles are right.
    Kept,
    /// The angles of the row replace the stored ones.
    Corrected,
    /// The head is to be left out of the corrected release.
    Excluded,
}

impl Status {
    /// The name written in the file.
    pub fn name(self) -> &'static str {
        match self {
            Status::Kept => "kept",
            Status::Corrected => "corrected",
            Status::Excluded => "excluded",
        }
    }
}

/// One row of the corrections file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Correction {
    /// The head image's file name.
    pub image: String,
    /// Its split.
    pub split: Split,
    /// Yaw, degrees (empty allowed for an excluded head).
    pub yaw: Option<f64>,
    /// Pitch, degrees.
    pub pitch: Option<f64>,
    /// Roll, degrees.
    pub roll: Option<f64>,
    /// The decision.
    pub status: Status,
    /// Who decided.
    #[serde(default)]
    pub annotator: String,
    /// When, UTC (`YYYY-MM-DDTHH:MM:SSZ`).
    #[serde(default)]
    pub utc: String,
    /// A free note.
    #[serde(default)]
    pub note: String,
}

impl Correction {
    /// The key of the head: (split, image).
    pub fn key(&self) -> (Split, &str) {
        (self.split, self.image.as_str())
    }

    /// The angles as (pitch, yaw, roll), when all three are there.
    pub fn angles(&self) -> Option<crate::vocab::pose::EulerAngles> {
        Some(crate::vocab::pose::EulerAngles::new(
            self.pitch?,
            self.yaw?,
            self.roll?,
        ))
    }

    /// Checks the row's values: angles finite and within ±180° (required for
    /// kept and corrected), the note and the annotator within bounds.
    pub fn check(&self) -> std::result::Result<(), CorrectionProblem> {
        for (name, v) in [
            ("yaw", self.yaw),
            ("pitch", self.pitch),
            ("roll", self.roll),
        ] {
            match v {
                Some(x) if !x.is_finite() || x.abs() > MAX_ANGLE_DEG => {
                    return Err(CorrectionProblem::OutOfRange {
                        angle: name,
                        value: x,
                        max: MAX_ANGLE_DEG,
                    })
                }
                None if self.status != Status::Excluded => {
                    return Err(CorrectionProblem::Missing {
                        angle: name,
                        status: self.status.name(),
                    })
                }
                _ => {}
            }
        }
        if self.image.is_empty() || self.image.contains(['/', '\\', '\0']) {
            return Err(CorrectionProblem::ImageName {
                image: crate::vocab::untrusted::escape(&self.image),
            });
        }
        if self.note.chars().count() > MAX_NOTE_CHARS {
            return Err(CorrectionProblem::NoteTooLong {
                max: MAX_NOTE_CHARS,
            });
        }
        if self.annotator.chars().count() > MAX_ANNOTATOR_CHARS {
            return Err(CorrectionProblem::AnnotatorTooLong {
                max: MAX_ANNOTATOR_CHARS,
            });
        }
        Ok(())
    }
}

/// The rows of a corrections file, one per head (the last row about a head wins),
/// in the order the heads were first reviewed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Corrections {
    rows: Vec<Correction>,
    index: HashMap<(Split, String), usize>,
}

impl Corrections {
    /// No rows.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records a decision: it replaces an earlier one about the same head.
    pub fn set(&mut self, row: Correction) {
        let key = (row.split, row.image.clone());
        match self.index.get(&key) {
            Some(&i) => self.rows[i] = row,
            None => {
                self.index.insert(key, self.rows.len());
                self.rows.push(row);
            }
        }
    }

    /// Forgets the decision about a head ("not decided" again); returns it.
    pub fn remove(&mut self, split: Split, image: &str) -> Option<Correction> {
        let i = self.index.remove(&(split, image.to_string()))?;
        let row = self.rows.remove(i);
        for v in self.index.values_mut() {
            if *v > i {
                *v -= 1;
            }
        }
        Some(row)
    }

    /// The decision about a head, if any.
    pub fn get(&self, split: Split, image: &str) -> Option<&Correction> {
        self.index
            .get(&(split, image.to_string()))
            .map(|&i| &self.rows[i])
    }

    /// The rows.
    pub fn rows(&self) -> &[Correction] {
        &self.rows
    }

    /// Number of heads decided.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when no head is decided.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Parses corrections CSV text; `path` names it in errors. Rows are checked
    /// ([`Correction::check`]); a bad row is an error naming its line.
    pub fn parse(path: &str, text: &[u8]) -> Result<Self> {
        let mut rdr = csv::ReaderBuilder::new().from_reader(text);
        let header = rdr
            .headers()
            .map_err(|e| csv_error(path, None, e.to_string()))?
            .clone();
        for want in ["image", "split", "yaw", "pitch", "roll", "status"] {
            if !header.iter().any(|h| h == want) {
                return Err(Error::MissingColumn {
                    path: path.to_string(),
                    wanted: want.to_string(),
                    header: header.iter().map(str::to_string).collect(),
                });
            }
        }
        let mut out = Corrections::new();
        for rec in rdr.deserialize::<Correction>() {
            let row = rec.map_err(|e| {
                let line = e.position().map(|p| p.line());
                csv_error(path, line, e.to_string())
            })?;
            // The name is the file's text: escaped and cut, as every name printed.
            row.check().map_err(|m| {
                csv_error(
                    path,
                    None,
                    format!(
                        "{} ({}): {m}",
                        crate::vocab::untrusted::escape(&row.image),
                        row.split
                    ),
                )
            })?;
            out.set(row);
        }
        Ok(out)
    }

    /// Reads a corrections file (at most [`MAX_FILE_BYTES`]) of at most the default
    /// [`crate::release::limits::Limits::max_csv_rows`] rows.
    pub fn read(path: &Path) -> Result<Self> {
        Self::read_bounded(path, crate::release::limits::Limits::default().max_csv_rows)
    }

    /// Reads a corrections file (at most [`MAX_FILE_BYTES`]) of at most `max_rows`
    /// data rows: one more is refused naming the line and the limit, before it is
    /// held (a 2-million-row file would otherwise take gigabytes).
    pub fn read_bounded(path: &Path, max_rows: usize) -> Result<Self> {
        let bytes = crate::release::source::read_file_limited(path, MAX_FILE_BYTES)?;
        Self::parse_bounded(&path.display().to_string(), &bytes, max_rows)
    }

    /// [`Corrections::parse`] with a bound on the data rows.
    pub fn parse_bounded(path: &str, text: &[u8], max_rows: usize) -> Result<Self> {
        let rows = text
            .split(|&b| b == b'\n')
            .filter(|l| !l.is_empty())
            .count();
        // The header is one line; a quoted field spanning lines only makes this count
        // larger than the rows, never smaller.
        if rows.saturating_sub(1) > max_rows {
            return Err(crate::error::LimitExceeded::new(
                crate::error::hint::Limit::CsvRows,
                path,
                format!("{} lines after the header", rows - 1),
                Some(rows as u64 - 1),
                max_rows as u64,
            )
            .into());
        }
        Self::parse(path, text)
    }

    /// The CSV text of the rows (header first).
    pub fn to_csv(&self) -> Result<Vec<u8>> {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        let csv_err = |e: csv::Error| Error::Encode {
            what: Encoding::Corrections,
            source: Box::new(e),
        };
        w.write_record(COLUMNS).map_err(csv_err)?;
        for r in &self.rows {
            let num = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
            w.write_record([
                r.image.as_str(),
                r.split.name(),
                &num(r.yaw),
                &num(r.pitch),
                &num(r.roll),
                r.status.name(),
                &r.annotator,
                &r.utc,
                &r.note,
            ])
            .map_err(csv_err)?;
        }
        w.into_inner().map_err(|e| Error::Encode {
            what: Encoding::Corrections,
            source: Box::new(e),
        })
    }
}

fn csv_error(path: &str, line: Option<u64>, message: String) -> Error {
    Error::Csv {
        path: path.to_string(),
        line,
        message,
    }
}

/// A corrections file held open for writing by one process.
#[derive(Debug)]
pub struct CorrectionsFile {
    path: PathBuf,
    rows: Corrections,
    _lock: std::fs::File,
}

/// The lock file beside a corrections file.
pub(crate) fn lock_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".lock");
    path.with_file_name(name)
}

/// Takes the exclusive lock on `f` without waiting: `Ok(false)` when another
/// process holds it.
#[cfg(unix)]
fn try_lock(f: &std::fs::File) -> std::io::Result<bool> {
    use rustix::fs::{flock, FlockOperation};
    match flock(f, FlockOperation::NonBlockingLockExclusive) {
        Ok(()) => Ok(true),
        Err(rustix::io::Errno::WOULDBLOCK) => Ok(false),
        Err(e) => Err(e.into()),
    }
}

#[cfg(not(unix))]
fn try_lock(_f: &std::fs::File) -> std::io::Result<bool> {
    Ok(true)
}

impl CorrectionsFile {
    /// Opens (or prepares to create) the corrections file at `path`, reading the
    /// rows it holds, and locks it: a second writer of the same file is refused.
    /// `release` is the release's root folder or zip: a file inside it is refused
    /// ([`crate::output::refuse_inside`]).
    pub fn open(path: &Path, release: &Path) -> Result<Self> {
        Self::open_bounded(
            path,
            release,
            crate::release::limits::Limits::default().max_csv_rows,
        )
    }

    /// [`CorrectionsFile::open`], reading at most `max_rows` rows
    /// ([`Corrections::read_bounded`]). Temporary files a killed save left beside the
    /// file (`.NAME.PID.N.tmp`) are removed once the lock is held: no other writer of
    /// this file can be running then.
    pub fn open_bounded(path: &Path, release: &Path, max_rows: usize) -> Result<Self> {
        crate::output::refuse_inside(release, path)?;
        // One lock per file, however it is named (a link, another relative path, a
        // link to a file not written yet).
        let path = &canonical(path);
        if path.is_dir() {
            return Err(Error::Output {
                path: path.display().to_string(),
                message: "is a folder; name a .csv file".into(),
            });
        }
        let lock = lock_path(path);
        let f = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock)
            .map_err(|e| Error::io(lock.display(), e))?;
        if !try_lock(&f).map_err(|e| Error::io(lock.display(), e))? {
            return Err(Error::Output {
                path: path.display().to_string(),
                message: format!(
                    "is being written by another review (its lock {} is held); \
                     one reviewer per corrections file",
                    lock.display()
                ),
            });
        }
        remove_stale_temps(path);
        let rows = if path.exists() {
            Corrections::read_bounded(path, max_rows)?
        } else {
            Corrections::new()
        };
        Ok(Self {
            path: path.to_path_buf(),
            rows,
            _lock: f,
        })
    }

    /// The rows held.
    pub fn rows(&self) -> &Corrections {
        &self.rows
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Forgets the decision about a head and writes the file durably before returning
    /// (the head is "not decided" again). Nothing is written when it had none.
    pub fn clear(&mut self, split: Split, image: &str) -> Result<Option<Correction>> {
        let mut next = self.rows.clone();
        let Some(old) = next.remove(split, image) else {
            return Ok(None);
        };
        crate::output::write_durable(&self.path, &next.to_csv()?)?;
        self.rows = next;
        Ok(Some(old))
    }

    /// Records a decision and writes the file durably before returning. A row
    /// that fails [`Correction::check`] is refused and nothing is written; when
    /// the write fails the decision is not kept either.
    pub fn save(&mut self, row: Correction) -> Result<()> {
        row.check().map_err(|m| ReviewError::BadRow {
            image: row.image.clone(),
            split: row.split.to_string(),
            problem: m,
        })?;
        let mut next = self.rows.clone();
        next.set(row);
        crate::output::write_durable(&self.path, &next.to_csv()?)?;
        self.rows = next;
        Ok(())
    }
}

/// `path` with links resolved: the file itself when it exists, else its folder
/// resolved and the name appended (as given when neither resolves). A link to a file
/// not written yet is followed (up to 40 links, as the kernel does), so a review on
/// `fixes.csv` and one on a link to it take the same lock before the first save.
fn canonical(path: &Path) -> PathBuf {
    let mut path = path.to_path_buf();
    for _ in 0..40 {
        if let Ok(p) = std::fs::canonicalize(&path) {
            return p;
        }
        match std::fs::read_link(&path) {
            Ok(target) => {
                path = match path.parent() {
                    Some(d) if target.is_relative() => d.join(target),
                    _ => target,
                };
            }
            Err(_) => break,
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (std::fs::canonicalize(dir), path.file_name()) {
        (Ok(d), Some(n)) => d.join(n),
        _ => path.to_path_buf(),
    }
}

/// Removes the temporary files [`crate::output::write_durable`] writes beside `path`
/// (`.NAME.PID.N.tmp`) that a killed save left behind. Called with the lock held.
fn remove_stale_temps(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
        return;
    };
    let prefix = format!(".{}.", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let n = e.file_name();
        let n = n.to_string_lossy();
        let Some(rest) = n.strip_prefix(&prefix).and_then(|r| r.strip_suffix(".tmp")) else {
            continue;
        };
        // PID.N, both decimal: nothing else of the user's is ever matched.
        let ours = rest.split_once('.').is_some_and(|(a, b)| {
            !a.is_empty()
                && !b.is_empty()
                && a.bytes().all(|c| c.is_ascii_digit())
                && b.bytes().all(|c| c.is_ascii_digit())
        });
        if ours && e.file_type().is_ok_and(|t| t.is_file()) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

#[cfg(feature = "review")]
/// The time now as `YYYY-MM-DDTHH:MM:SSZ` (UTC).
pub(crate) fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    utc_text(secs)
}

#[cfg(any(feature = "review", test))]
/// Seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ`.
pub(crate) fn utc_text(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(image: &str, yaw: f64, status: Status) -> Correction {
        Correction {
            image: image.into(),
            split: Split::Train,
            yaw: Some(yaw),
            pitch: Some(1.5),
            roll: Some(-2.0),
            status,
            annotator: "a, \"b\"".into(),
            utc: utc_text(0),
            note: "line\nbreak".into(),
        }
    }

    #[test]
    fn a_long_bad_name_is_cut_in_the_message() {
        // The fuzzer's find: a 3,500-character name with a '/' gave an 8,753-byte
        // message (the name twice, whole).
        let name = format!("a/{}", "R".repeat(3500));
        let text = format!(
            "image,split,yaw,pitch,roll,status,annotator,utc,note\n{name},train,1,2,3,corrected,A,,\n"
        );
        let e = Corrections::parse("c.csv", text.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.len() < 1024, "{} bytes: {e}", e.len());
        assert!(
            e.contains("is not a head image's file name") && e.contains('…'),
            "{e}"
        );
    }

    #[test]
    fn utc_text_matches_known_dates() {
        assert_eq!(utc_text(0), "1970-01-01T00:00:00Z");
        // date -u -d @951782400 → 2000-02-29 00:00:00
        assert_eq!(utc_text(951_782_400), "2000-02-29T00:00:00Z");
        // date -u -d @1798000000 +%FT%TZ
        assert_eq!(utc_text(1_798_000_000), "2026-12-23T04:26:40Z");
    }

    #[test]
    fn last_decision_wins_and_round_trips() {
        let mut c = Corrections::new();
        c.set(row("a.jpg", 10.0, Status::Corrected));
        c.set(row("b.jpg", 20.0, Status::Kept));
        c.set(row("a.jpg", 11.0, Status::Excluded));
        assert_eq!(c.len(), 2);
        assert_eq!(c.rows()[0].yaw, Some(11.0));
        let text = c.to_csv().unwrap();
        let back = Corrections::parse("x.csv", &text).unwrap();
        assert_eq!(back, c);
        // A file with a repeated head: the later row wins.
        let doubled = b"image,split,yaw,pitch,roll,status\na.jpg,train,1,2,3,kept\na.jpg,train,4,5,6,corrected\n";
        let d = Corrections::parse("d.csv", doubled).unwrap();
        assert_eq!(d.len(), 1);
        assert_eq!(d.rows()[0].yaw, Some(4.0));
        assert_eq!(d.rows()[0].status, Status::Corrected);
    }

    #[test]
    fn bad_rows_are_refused() {
        for bad in [
            "image,split,yaw,pitch,roll,status\na.jpg,train,181,0,0,corrected\n",
            "image,split,yaw,pitch,roll,status\na.jpg,train,NaN,0,0,corrected\n",
            "image,split,yaw,pitch,roll,status\na.jpg,train,,0,0,kept\n",
            "image,split,yaw,pitch,roll,status\na.jpg,val,1,0,0,kept\n",
            "image,split,yaw,pitch,roll,status\na.jpg,train,1,0,0,maybe\n",
            "image,split,yaw,pitch,roll,status\n../a.jpg,train,1,0,0,kept\n",
            "image,split,yaw,pitch,status\na.jpg,train,1,0,kept\n",
        ] {
            assert!(
                Corrections::parse("b.csv", bad.as_bytes()).is_err(),
                "{bad}"
            );
        }
        let ok = "image,split,yaw,pitch,roll,status\na.jpg,test,,,,excluded\n";
        assert_eq!(
            Corrections::parse("ok.csv", ok.as_bytes()).unwrap().len(),
            1
        );
    }

    #[test]
    fn a_second_writer_is_refused_and_saves_are_on_disk() {
        let dir = tempfile::tempdir().unwrap();
        let release = dir.path().join("release");
        std::fs::create_dir(&release).unwrap();
        let path = dir.path().join("c.csv");
        let mut f = CorrectionsFile::open(&path, &release).unwrap();
        assert!(CorrectionsFile::open(&path, &release).is_err());
        f.save(row("a.jpg", 3.0, Status::Corrected)).unwrap();
        assert!(f.save(row("b.jpg", 300.0, Status::Corrected)).is_err());
        let on_disk = Corrections::read(&path).unwrap();
        assert_eq!(on_disk.rows(), f.rows().rows());
        drop(f);
        let again = CorrectionsFile::open(&path, &release).unwrap();
        assert_eq!(again.rows().len(), 1);
        // The same file through a link is the same lock.
        #[cfg(unix)]
        {
            let link = dir.path().join("link.csv");
            std::os::unix::fs::symlink(&path, &link).unwrap();
            assert!(CorrectionsFile::open(&link, &release).is_err());
        }
        assert!(CorrectionsFile::open(&release.join("c.csv"), &release).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_link_to_a_file_not_written_yet_takes_the_same_lock() {
        let dir = tempfile::tempdir().unwrap();
        let release = dir.path().join("release");
        std::fs::create_dir(&release).unwrap();
        let path = dir.path().join("fixes.csv");
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("fixes.csv", &link).unwrap();
        let mut a = CorrectionsFile::open(&path, &release).unwrap();
        let Err(e) = CorrectionsFile::open(&link, &release) else {
            panic!("a second writer through the link was let in");
        };
        assert!(e.to_string().contains("another review"), "{e}");
        a.save(row("a.jpg", 3.0, Status::Corrected)).unwrap();
        // The save wrote the file, not over the link.
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(Corrections::read(&link).unwrap().len(), 1);
    }

    #[test]
    fn a_killed_save_s_temporary_file_is_removed_at_start() {
        let dir = tempfile::tempdir().unwrap();
        let release = dir.path().join("release");
        std::fs::create_dir(&release).unwrap();
        let path = dir.path().join("c.csv");
        let stale = dir.path().join(".c.csv.4242.7.tmp");
        std::fs::write(&stale, b"half a file").unwrap();
        let mine = dir.path().join(".c.csv.notes.tmp");
        std::fs::write(&mine, b"the user's").unwrap();
        let _f = CorrectionsFile::open(&path, &release).unwrap();
        assert!(!stale.exists(), "stale temp removed");
        assert!(mine.exists(), "nothing else touched");
    }

    #[test]
    fn a_file_of_more_rows_than_the_bound_is_refused_naming_it() {
        let mut text = String::from("image,split,yaw,pitch,roll,status,annotator,utc,note\n");
        for i in 0..11 {
            text.push_str(&format!(
                "a{i}.jpg,test,1,2,3,corrected,x,2026-01-01T00:00:00Z,\n"
            ));
        }
        let e = Corrections::parse_bounded("c.csv", text.as_bytes(), 10).unwrap_err();
        assert_eq!(
            e.hint(),
            Some(&crate::error::hint::Hint::RaiseLimit(
                crate::error::hint::Limit::CsvRows
            ))
        );
        assert!(
            matches!(
                e.unhinted(),
                crate::Error::LimitExceeded(l) if l.path == "c.csv" && l.got == Some(11) && l.max == 10
            ),
            "{e:?}"
        );
        assert_eq!(
            Corrections::parse_bounded("c.csv", text.as_bytes(), 11)
                .unwrap()
                .len(),
            11
        );
    }
}
