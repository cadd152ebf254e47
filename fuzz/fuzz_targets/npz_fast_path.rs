//! The npz fast path (`read_npz_headers`: a stored npz's headers read in
//! place, without the zip crate) against the zip crate's reading of the same
//! bytes: where both read an archive, they agree on its arrays.
#![no_main]

use bengal_hp::release::npz::{read_npz, read_npz_headers};
use libfuzzer_sys::fuzz_target;

const LIMIT: u64 = 1 << 20;

fuzz_target!(|data: &[u8]| {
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
