//! Resource bounds applied to every input, so that hostile files fail fast.
//!
//! | bound | default | flag | enforced in |
//! |---|---|---|---|
//! | [`Limits::max_entry_bytes`] | 128 MiB | `--max-entry-bytes` | `source` (every file / zip entry read, declared size checked first), `npz` (every array) |
//! | [`Limits::max_image_pixels`] | 16 Mi pixels | `--max-image-pixels` | [`crate::release::image_io::decode`] (header checked before decoding) |
//! | [`Limits::max_csv_field_bytes`] | 1 MiB | `--max-csv-field` | `metadata::parse_metadata` |
//! | [`Limits::max_csv_rows`] | 200,000 | `--max-csv-rows` | `metadata::parse_metadata_bounded` (the header as a whole is bounded by `--max-csv-field`), `eval::parse_predictions_bounded` (predictions and `--labels` files) |
//! | [`Limits::max_entries`] | 200,000 | `--max-entries` | `source` (zip central directory, directory walk) |
//! | [`Limits::max_zip_ratio`] | 200 | `--max-zip-ratio` | `source` (a zip's entries may declare at most this many times their compressed bytes, + 1 GiB, in all) |
//! | [`Limits::max_decode_bytes`] | 128 MiB | `--max-decode-bytes` | [`Budget::reserve`], one pool per run owned by the source (and so by the release): the bytes of entries read and held at once and the pixels [`crate::release::image_io`] decodes (estimated from each header), by all threads together; a request larger than the pool runs alone |
//! | [`Limits::max_inner_zip_bytes`] | 256 MiB | `--max-inner-zip-bytes` | `source` (a compressed release zip inside the downloaded zip, streamed to an unlinked temporary file; a stored one is read in place) |
//! | [`Limits::max_inflate_bytes`] | 512 MiB | `--max-inflate-bytes` | [`Budget::charge_inflate`]: what every compressed zip entry and `.npz` member of one run inflates to beyond 4× its compressed size, plus each PPMd model, counted for the whole run |
//!
//! See `docs/robustness.md` for what each hostile input gets.

use serde::Serialize;

use crate::error::hint::Limit;
use crate::error::{LimitExceeded, Result};

/// Explicit bounds on what the tool reads. Every bound is overridable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Limits {
    /// The largest single file or zip entry read into memory (an `.npz`, a CSV,
    /// an image, an array inside an `.npz`), in bytes.
    pub max_entry_bytes: u64,
    /// The most pixels decoded from one image (width × height).
    pub max_image_pixels: u64,
    /// The largest CSV field, in bytes.
    pub max_csv_field_bytes: usize,
    /// The most entries in a zip archive or files in a directory tree.
    pub max_entries: usize,
    /// The largest release zip inflated into memory when the downloaded zip holds
    /// it compressed (a zip inside a zip stored without compression is read in
    /// place and needs no memory), in bytes.
    pub max_inner_zip_bytes: u64,
    /// How many times its compressed bytes a zip's entries may declare in all
    /// (plus 1 GiB): a cumulative inflation budget for the whole archive.
    pub max_zip_ratio: u64,
    /// The most data rows in one metadata, predictions or labels CSV.
    pub max_csv_rows: usize,
    /// The most bytes held at once across all threads of a run: entries read
    /// and decoded pixels (and decoder buffers, estimated from each image's
    /// header), in one pool ([`Budget`]); a request larger than this runs alone.
    pub max_decode_bytes: u64,
    /// The bytes every compressed zip entry and `.npz` member of one run may
    /// inflate to beyond [`INFLATE_FREE_RATIO`] times its compressed size, in
    /// all (each PPMd decoder's model counted in full): a budget for the whole
    /// run, kept by the source's [`Budget`].
    pub max_inflate_bytes: u64,
}

/// Inflating up to this many times its compressed size costs an entry nothing
/// against [`Limits::max_inflate_bytes`]: JPEGs, float arrays and metadata text
/// deflate by less; zeros and repeated bytes (zip bombs) by far more.
pub(crate) const INFLATE_FREE_RATIO: u64 = 4;

/// How many bytes of [`Limits::max_inflate_bytes`] one byte a PPMd decoder
/// writes costs: the zip crate's PPMd decoder (ppmd-rust) ran at about
/// 100 KB/s in this build (the mini release re-zipped with PPMd level 1 took
/// `stats` 15 CPU-s), some thousand times slower than Deflate, so PPMd output
/// is budgeted by time: the default budget lets about 0.5 MiB of PPMd output
/// be decoded in one run (a few seconds), then refuses with the advice to
/// re-zip.
pub(crate) const PPMD_COST_FACTOR: u64 = 1024;

/// The default bound on the rows of one metadata CSV ([`Limits::max_csv_rows`]).
pub(crate) const DEFAULT_MAX_CSV_ROWS: usize = 200_000;

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_entry_bytes: 128 * 1024 * 1024,
            max_image_pixels: 16 * 1024 * 1024,
            max_csv_field_bytes: 1024 * 1024,
            max_entries: 200_000,
            max_inner_zip_bytes: 256 * 1024 * 1024,
            max_zip_ratio: 200,
            max_csv_rows: DEFAULT_MAX_CSV_ROWS,
            max_decode_bytes: 128 * 1024 * 1024,
            max_inflate_bytes: 512 * 1024 * 1024,
        }
    }
}

impl Limits {
    /// Checks a declared image size against [`Limits::max_image_pixels`] before
    /// anything is decoded. `path` names the file in the error.
    pub fn check_image_pixels(&self, path: &str, width: u32, height: u32) -> Result<()> {
        let pixels = u64::from(width) * u64::from(height);
        if pixels > self.max_image_pixels {
            return Err(LimitExceeded::new(
                Limit::ImagePixels,
                path,
                format!("declares {width}×{height} = {pixels} pixels"),
                Some(pixels),
                self.max_image_pixels,
            )
            .into());
        }
        Ok(())
    }
}

/// The longest line of a CSV read (metadata, predictions, labels), as a
/// multiple of [`Limits::max_csv_field_bytes`]: a row of this many maximal
/// fields. Checked on the bytes before the csv crate splits them, so a line of
/// 100 MB of commas (100 M fields, each an 8-byte bound in the record) is
/// refused instead of split.
pub(crate) const CSV_LINE_FIELDS: usize = 4;

/// The first line (`\n`-separated) of `bytes` longer than `max` bytes (a bound
/// of [`CSV_LINE_FIELDS`] × [`Limits::max_csv_field_bytes`]), refused as
/// `path:LINE` (the first line of `bytes` is line `first`): its length, the
/// limit, and its start escaped and cut ([`crate::vocab::untrusted::escape`]),
/// never the whole line.
pub fn long_line(path: &str, bytes: &[u8], max: usize, first: u64) -> Option<LimitExceeded> {
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        if line.len() > max {
            let head = &line[..line.len().min(4 * crate::vocab::untrusted::MAX_SHOWN_CHARS)];
            return Some(
                LimitExceeded::new(
                    Limit::CsvField,
                    format!("{path}:{}", first + i as u64),
                    format!("a line of {} bytes", line.len()),
                    Some(line.len() as u64),
                    max as u64,
                )
                .detail(format!(
                    " ({CSV_LINE_FIELDS} times the largest field); it starts: {}",
                    crate::vocab::untrusted::escape(&String::from_utf8_lossy(head))
                )),
            );
        }
    }
    None
}

/// The resources one run shares, owned by the source it reads (and so by the
/// release) and cloned by value into whatever reads it: no global state.
///
/// - bytes held at once by all threads ([`Budget::reserve`]): the entries
///   read ([`Held`]) and the images being decoded
///   ([`crate::release::image_io::decode`], [`crate::release::image_io::decode_luma_strict`]),
///   one counting semaphore of [`Limits::max_decode_bytes`] for the run; a
///   request larger than it waits until nothing else is held, then runs alone;
/// - bytes inflated past [`INFLATE_FREE_RATIO`]× their compressed size, and
///   PPMd models, for the whole run ([`Budget::charge_inflate`]), against
///   [`Limits::max_inflate_bytes`].
#[derive(Debug, Clone)]
pub struct Budget {
    inner: std::sync::Arc<BudgetInner>,
}

#[derive(Debug, Default)]
struct HeldState {
    total: u64,
    /// What each thread holds.
    by_thread: std::collections::HashMap<std::thread::ThreadId, u64>,
    /// The threads that hold a share and wait for more (an image's bytes
    /// waiting for room to decode them). A holder waits only while another
    /// holder is not waiting, so the last one goes ahead and nothing
    /// deadlocks.
    waiting_holders: std::collections::HashSet<std::thread::ThreadId>,
}

#[derive(Debug)]
struct BudgetInner {
    held: std::sync::Mutex<HeldState>,
    released: std::sync::Condvar,
    hold_cap: u64,
    inflated: std::sync::atomic::AtomicU64,
    inflate_cap: u64,
    /// The most held at once so far.
    peak: std::sync::atomic::AtomicU64,
}

/// A share of a [`Budget`]'s held bytes, returned when dropped.
#[derive(Debug)]
pub struct Permit {
    budget: Budget,
    bytes: u64,
    owner: std::thread::ThreadId,
}

impl Drop for Permit {
    fn drop(&mut self) {
        let inner = &self.budget.inner;
        let mut held = inner.held.lock().unwrap_or_else(|p| p.into_inner());
        held.total = held.total.saturating_sub(self.bytes);
        if let Some(mine) = held.by_thread.get_mut(&self.owner) {
            *mine = mine.saturating_sub(self.bytes);
            if *mine == 0 {
                held.by_thread.remove(&self.owner);
            }
        }
        inner.released.notify_all();
    }
}

/// Bytes read from a source, with the share of its [`Budget`] they hold: the
/// share is returned when the bytes are dropped.
#[derive(Debug)]
pub struct Held {
    bytes: Vec<u8>,
    _permit: Permit,
}

impl Held {
    /// The bytes, giving the share back.
    pub(crate) fn into_vec(self) -> Vec<u8> {
        self.bytes
    }
}

impl std::ops::Deref for Held {
    type Target = Vec<u8>;
    fn deref(&self) -> &Vec<u8> {
        &self.bytes
    }
}

impl AsRef<[u8]> for Held {
    fn as_ref(&self) -> &[u8] {
        &self.bytes
    }
}

/// The PPMd decoder's parameters, from the first two bytes of an entry's
/// compressed data (APPNOTE 5.10: order − 1 in bits 0–3, model size in MiB − 1
/// in bits 4–11): the model size in bytes, which the decoder allocates and
/// zero-fills every time the entry is opened.
pub(crate) fn ppmd_model_bytes(first: [u8; 2]) -> u64 {
    let p = u16::from_le_bytes(first);
    (u64::from((p >> 4) & 0xFF) + 1) << 20
}

impl Budget {
    /// A fresh budget for one run under `limits`.
    pub fn new(limits: &Limits) -> Self {
        Self {
            inner: std::sync::Arc::new(BudgetInner {
                held: std::sync::Mutex::new(HeldState::default()),
                released: std::sync::Condvar::new(),
                hold_cap: limits.max_decode_bytes,
                inflated: std::sync::atomic::AtomicU64::new(0),
                inflate_cap: limits.max_inflate_bytes,
                peak: std::sync::atomic::AtomicU64::new(0),
            }),
        }
    }

    /// A budget that never waits or refuses (for readers given bytes by a
    /// caller that bounds them itself).
    pub(crate) fn unbounded() -> Self {
        Self::new(&Limits {
            max_decode_bytes: u64::MAX,
            max_inflate_bytes: u64::MAX,
            ..Limits::default()
        })
    }

    /// Waits until `bytes` fit beside what is held (or nothing is held by
    /// other threads), and holds them.
    ///
    /// A thread that already holds a share (an image's bytes, asking for room
    /// to decode them) waits too, but only while some other holder is not
    /// itself waiting: that one will give its share back. When every other
    /// holder waits, it goes ahead past the budget, so nothing deadlocks; the
    /// peak then exceeds the budget by at most what that one thread holds.
    pub(crate) fn reserve(&self, bytes: u64) -> Permit {
        let inner = &self.inner;
        let owner = std::thread::current().id();
        let mut held = inner.held.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            let mine = held.by_thread.get(&owner).copied().unwrap_or(0);
            let others = held.total.saturating_sub(mine);
            if others == 0 || held.total.saturating_add(bytes) <= inner.hold_cap {
                break;
            }
            if mine > 0 {
                let another_runs = held
                    .by_thread
                    .keys()
                    .any(|t| *t != owner && !held.waiting_holders.contains(t));
                if !another_runs {
                    break;
                }
                held.waiting_holders.insert(owner);
            }
            held = inner.released.wait(held).unwrap_or_else(|p| p.into_inner());
            held.waiting_holders.remove(&owner);
        }
        held.total = held.total.saturating_add(bytes);
        inner
            .peak
            .fetch_max(held.total, std::sync::atomic::Ordering::Relaxed);
        *held.by_thread.entry(owner).or_insert(0) += bytes;
        Permit {
            budget: self.clone(),
            bytes,
            owner,
        }
    }

    /// `bytes` with the share `permit` holds for them.
    pub fn hold(bytes: Vec<u8>, permit: Permit) -> Held {
        Held {
            bytes,
            _permit: permit,
        }
    }

    /// The bytes held now (for tests).
    pub fn held(&self) -> u64 {
        self.inner
            .held
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .total
    }

    /// The most bytes held at once so far (for tests and benchmarks).
    pub fn peak(&self) -> u64 {
        self.inner.peak.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The bytes charged so far against [`Limits::max_inflate_bytes`].
    pub fn inflated(&self) -> u64 {
        self.inner
            .inflated
            .load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Charges the inflation of one compressed entry (declared `size` from
    /// `compressed` bytes; `model`: a PPMd decoder's model, 0 for other
    /// methods) before it is inflated. `what` names it in the refusal.
    pub(crate) fn charge_inflate(
        &self,
        what: &str,
        size: u64,
        compressed: u64,
        model: u64,
    ) -> Result<()> {
        let cost = if model > 0 {
            // PPMd: every byte costs, by time (see PPMD_COST_FACTOR).
            size.saturating_mul(PPMD_COST_FACTOR).saturating_add(model)
        } else {
            size.saturating_sub(compressed.saturating_mul(INFLATE_FREE_RATIO))
        };
        if cost == 0 {
            return Ok(());
        }
        let before = self
            .inner
            .inflated
            .fetch_add(cost, std::sync::atomic::Ordering::Relaxed);
        let cap = self.inner.inflate_cap;
        if before.saturating_add(cost) > cap {
            let model = if model > 0 {
                format!(
                    " (PPMd: a {model}-byte model, and each byte decoded counts {PPMD_COST_FACTOR} times, PPMd decoding being slow; re-zip with Deflate)"
                )
            } else {
                String::new()
            };
            let total = before.saturating_add(cost);
            return Err(LimitExceeded::new(
                Limit::InflateBytes,
                what,
                format!(
                    "inflating {size} bytes from {compressed}{model} would take this run to {total} bytes inflated beyond {INFLATE_FREE_RATIO}x their compressed size"
                ),
                Some(total),
                cap,
            )
            .detail(" (a zip bomb?)")
            .into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eight threads each running `round` `rounds` times against `b` (its
    /// result held while the bytes held are measured): the peak held.
    fn peak_held<T>(b: &Budget, rounds: usize, round: impl Fn(&Budget) -> T + Sync) -> u64 {
        let peak = std::sync::atomic::AtomicU64::new(0);
        std::thread::scope(|s| {
            for _ in 0..8 {
                let (peak, round) = (&peak, &round);
                s.spawn(move || {
                    for _ in 0..rounds {
                        let _held = round(b);
                        peak.fetch_max(b.held(), std::sync::atomic::Ordering::Relaxed);
                        std::thread::yield_now();
                    }
                });
            }
        });
        peak.into_inner()
    }

    fn budget_of_100() -> Budget {
        Budget::new(&Limits {
            max_decode_bytes: 100,
            ..Limits::default()
        })
    }

    #[test]
    fn held_bytes_wait_for_room_and_a_large_request_runs_alone() {
        let b = budget_of_100();
        assert_eq!(peak_held(&b, 20, |b| b.reserve(60)), 60);
        assert_eq!(b.held(), 0);
        let held = Budget::hold(vec![1, 2, 3], b.reserve(500));
        assert_eq!(b.held(), 500);
        assert_eq!(held.as_slice(), &[1, 2, 3]);
        drop(held);
        assert_eq!(b.held(), 0);
        // A thread holding a share goes ahead with its next request (no
        // deadlock on itself), even past the budget.
        let first = b.reserve(90);
        let second = b.reserve(90);
        assert_eq!(b.held(), 180);
        drop((first, second));
        assert_eq!(b.held(), 0);
    }

    #[test]
    fn holders_asking_for_more_wait_for_room_and_never_deadlock() {
        // Eight threads each hold a file's bytes (5) and ask for room to
        // decode it (40) under a cap of 100: decodes overlap only as far as
        // the cap allows, counted with the bytes held. (When a holder could
        // never wait, as before issue 26's second round, this peaked at 8 × 45.)
        let b = budget_of_100();
        let peak = peak_held(&b, 50, |b| {
            let file = b.reserve(5);
            (file, b.reserve(40))
        });
        assert!((45..=100).contains(&peak), "{peak}");
        assert_eq!(b.held(), 0);
        // Holders whose next requests cannot all fit (50 held, 50 more asked,
        // by two threads under 100): the last to ask goes ahead, nothing hangs.
        let both_held = std::sync::Barrier::new(2);
        std::thread::scope(|s| {
            for _ in 0..2 {
                let (b, both_held) = (b.clone(), &both_held);
                s.spawn(move || {
                    let _first = b.reserve(50);
                    both_held.wait();
                    let _second = b.reserve(50);
                });
            }
        });
        assert_eq!(b.held(), 0);
    }

    #[test]
    fn inflation_is_charged_for_the_run_past_four_times_the_compressed_bytes() {
        let b = Budget::new(&Limits {
            max_inflate_bytes: 1000,
            ..Limits::default()
        });
        // A JPEG or float array deflates by less than 4x: free.
        b.charge_inflate("a", 400, 100, 0).unwrap();
        assert_eq!(b.inflated(), 0);
        b.charge_inflate("b", 900, 100, 0).unwrap();
        assert_eq!(b.inflated(), 500);
        let e = b.charge_inflate("c.npz", 600, 0, 0).unwrap_err();
        assert!(
            matches!(
                e.unhinted(),
                crate::Error::LimitExceeded(l) if l.limit == Limit::InflateBytes && l.max == 1000
            ),
            "{e:?}"
        );
        let e = e.to_string();
        assert!(e.starts_with("c.npz: inflating 600 bytes from 0 "), "{e}");
        assert!(e.contains("to 1100 bytes"), "{e}");
        // A PPMd model counts in full.
        let b = Budget::new(&Limits::default());
        let model = ppmd_model_bytes([0xf7, 0x0f]);
        assert_eq!(model, 256 << 20);
        b.charge_inflate("p", 10, 10, model).unwrap();
        assert_eq!(b.inflated(), (256 << 20) + 10 * PPMD_COST_FACTOR);
        // A second 256 MiB model and its output pass the 512 MiB budget.
        assert!(b.charge_inflate("p", 10, 10, model).is_err());
        assert_eq!(ppmd_model_bytes([0x05, 0x00]), 1 << 20);
    }
}
