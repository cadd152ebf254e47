//! Corrections files (`review`'s, `apply`'s input): parsed under a row bound; what
//! parses has every row checked and each head once, and writes back as a file that
//! parses to the same rows. A refusal's message stays bounded.
#![no_main]

use bengal_hp::review::Corrections;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match Corrections::parse_bounded("fuzz.csv", data, 500) {
        Ok(c) => {
            assert!(c.len() <= 500);
            let mut seen = std::collections::HashSet::new();
            for r in c.rows() {
                assert!(r.check().is_ok(), "a row that fails its check was taken");
                assert!(seen.insert(r.key()), "a head decided twice");
            }
            let text = c.to_csv().expect("written");
            let back = Corrections::parse_bounded("back.csv", &text, 500).expect("reads back");
            assert_eq!(back.rows(), c.rows(), "written and read back differ");
        }
        Err(e) => {
            let m = e.to_string();
            assert!(m.len() < 8 * 1024, "a {}-byte message", m.len());
        }
    }
});
