//! An archive's bytes: a file (or a window of one) read at positions, so that
//! clones of one archive read from several threads at once, with its central
//! directory held in memory while the listing is made.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::sync::Arc;

/// Where an archive's bytes are: a file on disk (the archive given, or the
/// unlinked temporary file a compressed inner zip is inflated into).
#[derive(Clone)]
pub(super) enum Backing {
    File(Arc<File>),
}

impl std::fmt::Debug for Backing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Backing::File(file) => f.debug_tuple("File").field(file).finish(),
        }
    }
}

/// A window `[base, base + len)` of a file or buffer that reads at its own
/// position (pread), so that clones of one archive can be read from several
/// threads at once. A zip stored uncompressed inside another zip is such a
/// window of the outer file: it is read in place, nothing is copied.
#[derive(Debug, Clone)]
pub(super) struct SharedFile {
    pub(super) backing: Backing,
    pub(super) base: u64,
    pos: u64,
    pub(super) len: u64,
    /// The archive's end (its central directory) read into memory while the
    /// archive is opened, shared by every clone: the zip crate reads the
    /// directory record by record, two small reads each, which this serves
    /// from memory. Emptied once the listing is made.
    directory: Arc<std::sync::Mutex<Option<Window>>>,
}

/// Bytes of a [`SharedFile`] held in memory: `bytes` from position `start`.
#[derive(Debug)]
struct Window {
    start: u64,
    bytes: Vec<u8>,
}

/// The most bytes of an archive's end [`SharedFile::hold_directory`] reads
/// into memory; a larger central directory is read from the file.
const HELD_DIRECTORY_MAX: u64 = 64 << 20;

impl SharedFile {
    pub(super) fn new(backing: Backing, base: u64, len: u64) -> Self {
        Self {
            backing,
            base,
            pos: 0,
            len,
            directory: Arc::default(),
        }
    }

    /// Reads `buf.len()` bytes at `at` from the file (not the held window).
    pub(super) fn read_exact_at(&self, buf: &mut [u8], at: u64) -> std::io::Result<()> {
        let mut r = Self::new(self.backing.clone(), self.base, self.len);
        r.pos = at;
        r.read_exact(buf)
    }

    /// Reads the archive's central directory (from the end record's size and
    /// position, found in the last 64 KiB) into memory for the clones to read
    /// from, up to [`HELD_DIRECTORY_MAX`] bytes. Whatever is found, the bytes
    /// held are the file's own, so a wrong guess only means reads from the file.
    pub(super) fn hold_directory(&self) {
        let tail_len = self.len.min(65_535 + 22);
        let mut tail = vec![0u8; tail_len as usize];
        if self.read_exact_at(&mut tail, self.len - tail_len).is_err() {
            return;
        }
        let Some(at) = (0..tail.len().saturating_sub(21))
            .rev()
            .find(|&i| tail[i..].starts_with(b"PK\x05\x06"))
        else {
            return;
        };
        let size = u64::from(u32::from_le_bytes([
            tail[at + 12],
            tail[at + 13],
            tail[at + 14],
            tail[at + 15],
        ]));
        // Room for a zip64 end record and locator before the end record.
        let end = self.len - tail_len + at as u64;
        let start = end.saturating_sub(size.saturating_add(56 + 20));
        if size == 0xFFFF_FFFF || self.len - start > HELD_DIRECTORY_MAX {
            return;
        }
        let mut bytes = vec![0u8; (self.len - start) as usize];
        if self.read_exact_at(&mut bytes, start).is_ok() {
            *self.directory.lock().unwrap_or_else(|p| p.into_inner()) =
                Some(Window { start, bytes });
        }
    }

    /// Lets go of the bytes [`SharedFile::hold_directory`] read (for every clone).
    pub(super) fn drop_directory(&self) {
        *self.directory.lock().unwrap_or_else(|p| p.into_inner()) = None;
    }

    /// Fills the start of `buf` from the held window, if it holds the
    /// current position; how many bytes.
    fn read_held(&self, buf: &mut [u8]) -> Option<usize> {
        let held = self.directory.lock().unwrap_or_else(|p| p.into_inner());
        let w = held.as_ref()?;
        let off = usize::try_from(self.pos.checked_sub(w.start)?).ok()?;
        let src = w.bytes.get(off..)?;
        let n = buf.len().min(src.len());
        if n == 0 {
            return None;
        }
        buf[..n].copy_from_slice(&src[..n]);
        Some(n)
    }
}

impl Read for SharedFile {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = self.len.saturating_sub(self.pos);
        let want = buf.len().min(usize::try_from(left).unwrap_or(usize::MAX));
        if want == 0 {
            return Ok(0);
        }
        let buf = &mut buf[..want];
        if let Some(n) = self.read_held(buf) {
            self.pos += n as u64;
            return Ok(n);
        }
        let n = match &self.backing {
            #[cfg(unix)]
            Backing::File(f) => {
                std::os::unix::fs::FileExt::read_at(&**f, buf, self.base + self.pos)?
            }
            #[cfg(windows)]
            Backing::File(f) => {
                std::os::windows::fs::FileExt::seek_read(&**f, buf, self.base + self.pos)?
            }
        };
        self.pos += n as u64;
        Ok(n)
    }
}

impl Seek for SharedFile {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let new = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::End(d) => self.len.checked_add_signed(d),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        self.pos = new.ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "seek before start")
        })?;
        Ok(self.pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_reads_only_its_range_of_a_file() {
        let bytes: Vec<u8> = (0..=255u8).collect();
        let tmp = tempfile_path();
        std::fs::write(&tmp, &bytes).unwrap();
        {
            let mut w = SharedFile::new(Backing::File(Arc::new(File::open(&tmp).unwrap())), 10, 20);
            let mut all = Vec::new();
            w.clone().read_to_end(&mut all).unwrap();
            assert_eq!(all, (10..30u8).collect::<Vec<_>>());
            assert_eq!(w.seek(SeekFrom::End(-5)).unwrap(), 15);
            let mut tail = [0u8; 8];
            assert_eq!(w.read(&mut tail).unwrap(), 5);
            assert_eq!(&tail[..5], &[25, 26, 27, 28, 29]);
            assert_eq!(w.read(&mut tail).unwrap(), 0);
            assert!(w.seek(SeekFrom::Current(-100)).is_err());
        }
        std::fs::remove_file(tmp).unwrap();
    }

    fn tempfile_path() -> std::path::PathBuf {
        std::env::temp_dir().join(format!("bengal-hp-window-{}", std::process::id()))
    }
}
