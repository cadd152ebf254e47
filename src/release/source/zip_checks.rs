//! What a zip's own records say, checked before its entries are trusted: the
//! compression methods this build reads, each entry's local header against the
//! central directory, and the entry count the end record declares.

use std::io::{Read, Seek, SeekFrom};

use super::shared_file::SharedFile;

/// The number of a compression method this build cannot decompress, if `m` is one.
#[allow(deprecated)]
pub(super) fn unsupported_method(m: zip::CompressionMethod) -> Option<u16> {
    match m {
        zip::CompressionMethod::Unsupported(n) => Some(n),
        _ => None,
    }
}

/// A compression method by its number in the zip specification (APPNOTE 4.4.5).
pub(super) fn method_name(n: u16) -> String {
    let name = match n {
        1 => "Shrink",
        2..=5 => "Reduce",
        6 => "Implode",
        10 => "PKWARE DCL Implode",
        14 => "LZMA",
        16 => "IBM z/OS CMPSC",
        18 => "IBM TERSE",
        19 => "IBM LZ77",
        20 => "Zstandard (old method id)",
        94 => "MP3",
        96 => "JPEG",
        97 => "WavPack",
        99 => "AES encryption",
        _ => return format!("number {n}"),
    };
    format!("{name} (method {n})")
}

/// The bytes a zip entry's decoder holds beyond its output: a PPMd model (its
/// size read from the first two bytes of the compressed data, which the raw
/// reader `f` gives), 0 for every other method.
pub(crate) fn entry_overhead<R: Read>(mut f: zip::read::ZipFile<'_, R>) -> u64 {
    if f.compression() != zip::CompressionMethod::PPMD {
        return 0;
    }
    let mut first = [0u8; 2];
    match f.read_exact(&mut first) {
        Ok(()) => crate::release::limits::ppmd_model_bytes(first),
        // Too short to hold its parameters: the decoder refuses it.
        Err(_) => 0,
    }
}

/// An entry's local header, read with one `pread` of its 30 fixed bytes and
/// as many name bytes as the central directory's name holds.
pub(super) struct LocalHeader {
    method: u16,
    name_len: usize,
    extra_len: usize,
    /// The first bytes of the local name (the central name's length of them).
    name: Vec<u8>,
}

impl LocalHeader {
    /// The local header at `start`, guessing its name is `name_len` bytes
    /// long; `None` when those bytes cannot be read or hold no local header
    /// signature (the callers then ask the zip crate, or read it again, to
    /// say what is wrong).
    pub(super) fn read(reader: &SharedFile, start: u64, name_len: usize) -> Option<Self> {
        let mut r = reader.clone();
        let mut buf = vec![0u8; 30 + name_len];
        r.seek(SeekFrom::Start(start)).ok()?;
        r.read_exact(&mut buf).ok()?;
        if &buf[..4] != b"PK\x03\x04" {
            return None;
        }
        Some(Self {
            method: u16::from_le_bytes([buf[8], buf[9]]),
            name_len: usize::from(u16::from_le_bytes([buf[26], buf[27]])),
            extra_len: usize::from(u16::from_le_bytes([buf[28], buf[29]])),
            name: buf.split_off(30),
        })
    }

    /// Where the entry's data ends (`None` on overflow), as the zip crate
    /// computes it when it finds an entry's data.
    pub(super) fn data_end(&self, start: u64, compressed: u64) -> Option<u64> {
        start
            .checked_add(30)?
            .checked_add((self.name_len + self.extra_len) as u64)?
            .checked_add(compressed)
    }

    /// [`local_header_disagrees`] from this read: `None` when it cannot
    /// tell (the local name is not the length of the central one).
    pub(super) fn verdict(
        &self,
        name: &str,
        method: zip::CompressionMethod,
    ) -> Option<Option<String>> {
        if self.name_len != self.name.len() {
            return None;
        }
        let local_name = String::from_utf8_lossy(&self.name);
        if local_name != name {
            return Some(Some(format!(
                "its local header names it {} (a reader going by local headers would write another file): skipped",
                crate::vocab::untrusted::escape(&local_name)
            )));
        }
        #[allow(deprecated)]
        let central = method.to_u16();
        if self.method != central {
            return Some(Some(format!(
                "its local header says compression method {}, the central directory {central}: skipped",
                self.method
            )));
        }
        Some(None)
    }
}

/// Why an entry's local header (at `start`) disagrees with the central
/// directory's record of it (`name`, `method`), if it does: a reader that
/// goes by the local header (a streaming unzip) would see another file, or
/// another method, than the directory lists.
pub(super) fn local_header_disagrees(
    reader: &SharedFile,
    start: u64,
    name: &str,
    method: zip::CompressionMethod,
) -> Option<String> {
    let mut r = reader.clone();
    let mut head = [0u8; 30];
    if r.seek(SeekFrom::Start(start)).is_err() || r.read_exact(&mut head).is_err() {
        return Some("its local header is missing (past the end of the archive): skipped".into());
    }
    if &head[..4] != b"PK\x03\x04" {
        return Some("no local header where the central directory says it starts: skipped".into());
    }
    let n = usize::from(u16::from_le_bytes([head[26], head[27]]));
    let mut local_name = vec![0u8; n];
    if r.read_exact(&mut local_name).is_err() {
        return Some("its local header is cut short: skipped".into());
    }
    let header = LocalHeader {
        method: u16::from_le_bytes([head[8], head[9]]),
        name_len: n,
        extra_len: usize::from(u16::from_le_bytes([head[28], head[29]])),
        name: local_name,
    };
    header.verdict(name, method).flatten()
}

/// The number of entries a zip's end-of-central-directory record declares
/// (its zip64 record's when the classic one says 0xFFFF), read from the last
/// 64 KiB + 22 bytes; `None` when no end record is found there (the zip crate
/// then says what is wrong).
pub(super) fn declared_entries(reader: &SharedFile) -> Option<u64> {
    let tail_len = reader.len.min(65_535 + 22);
    let mut r = reader.clone();
    r.seek(SeekFrom::Start(reader.len - tail_len)).ok()?;
    let mut tail = vec![0u8; tail_len as usize];
    r.read_exact(&mut tail).ok()?;
    let at = (0..tail.len().checked_sub(21)?)
        .rev()
        .find(|&i| tail[i..].starts_with(b"PK\x05\x06"))?;
    let total = u16::from_le_bytes([tail[at + 10], tail[at + 11]]);
    if total != 0xFFFF {
        return Some(u64::from(total));
    }
    // The zip64 locator sits just before the end record.
    let loc = at.checked_sub(20)?;
    if !tail[loc..].starts_with(b"PK\x06\x07") {
        return Some(u64::from(total));
    }
    let off = u64::from_le_bytes(tail[loc + 8..loc + 16].try_into().ok()?);
    let mut rec = [0u8; 40];
    r.seek(SeekFrom::Start(off)).ok()?;
    r.read_exact(&mut rec).ok()?;
    if !rec.starts_with(b"PK\x06\x06") {
        return None;
    }
    Some(u64::from_le_bytes(rec[32..40].try_into().ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_are_named_by_number() {
        assert_eq!(method_name(99), "AES encryption (method 99)");
        assert_eq!(method_name(6), "Implode (method 6)");
        assert_eq!(method_name(4242), "number 4242");
        assert_eq!(unsupported_method(zip::CompressionMethod::Deflated), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::DEFLATE64), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::LZMA), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::ZSTD), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::BZIP2), None);
        assert_eq!(unsupported_method(zip::CompressionMethod::AES), Some(99));
        assert_eq!(unsupported_method(zip::CompressionMethod::IMPLODE), Some(6));
    }
}
