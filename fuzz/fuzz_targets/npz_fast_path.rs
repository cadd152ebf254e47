//! The npz fast paths against the crates' readings of the same bytes:
//! - the reader of numpy's own header spelling (`npz::header_readings`) against
//!   ndarray-npy's full parser: where the first reads a header, the second reads
//!   it the same (a lenient fast reader could take the first of two keys where
//!   numpy takes the last);
//! - the survey's headers-only read (`read_npz_headers`) against the full read
//!   (`read_npz`): where both read an archive, they agree on its arrays.
#![no_main]

use bengal_hp::release::npz::{header_readings, read_npz, read_npz_headers};
use libfuzzer_sys::fuzz_target;

const LIMIT: u64 = 1 << 20;

fuzz_target!(|data: &[u8]| {
    // The bytes as one `.npy` payload.
    if let (Some(fast), full) = header_readings(data) {
        assert_eq!(Some(&fast), full.as_ref(), "the header readers differ");
    }
    // The bytes as an `.npz`.
    let fast = read_npz_headers("fuzz.npz", data, LIMIT, usize::MAX);
    let slow = read_npz("fuzz.npz", data, LIMIT);
    if let (Ok(f), Ok(s)) = (&fast, &slow) {
        assert_eq!(f.len(), s.len(), "array counts differ");
        for (a, b) in f.iter().zip(s) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.dtype, b.dtype);
            assert_eq!(a.shape, b.shape);
            assert_eq!(a.is_readable(), b.is_readable(), "{}", a.name);
        }
    }
});
