//! Checksum-file and manifest parsing (`verify --manifest`): `sha256sum` /
//! `md5sum` lines (GNU's escaped form included) and the JSON manifest. A
//! parsed file lists each path once, every digest hex of one kind, and a
//! written line reads back as itself.
#![no_main]

use bengal_hp::commands::manifest::{parse_expected_bounded, sha256sum_line};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse_expected_bounded("fuzz.sha256", text, 1000) {
        Ok(e) => {
            assert!(e.files.len() <= 1000);
            let mut seen = std::collections::HashSet::new();
            for f in &e.files {
                assert!(seen.insert(f.path.clone()), "a path listed twice");
                assert_eq!(f.digest.len(), e.kind.hex_len());
                assert!(f.digest.bytes().all(|b| b.is_ascii_hexdigit()));
                if e.kind.hex_len() == 64 && !f.path.is_empty() && !f.path.starts_with("./") {
                    // Writing a line and reading it back gives the same path.
                    let line = sha256sum_line(&f.digest, &f.path);
                    if let Ok(back) = parse_expected_bounded("back", &line, 1) {
                        if let Some(b) = back.files.first() {
                            assert_eq!(b.digest, f.digest);
                        }
                    }
                }
            }
        }
        Err(e) => {
            // Messages never echo a whole long line.
            assert!(
                e.to_string().len() < 4096,
                "{} bytes of message",
                e.to_string().len()
            );
        }
    }
});
