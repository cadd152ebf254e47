//! The CSV dialect reader: encoding detection (`decode_text`), Excel's
//! `sep=` line and delimiter sniffing, and the line bound read before the
//! csv crate splits rows. Never a panic; a delimiter is ASCII; messages are
//! short whatever the input.
#![no_main]

use bengal_hp::release::csv_text::dialect::{decode_text, sniff_delimiter, strip_sep_line};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match decode_text(data) {
        Ok(d) => {
            let text: &[u8] = &d.bytes;
            let d = match strip_sep_line(text) {
                Some((d, _rest)) => d,
                None => sniff_delimiter(text),
            };
            assert!(d.is_ascii(), "delimiter {d}");
        }
        Err((line, message)) => {
            assert!(line >= 1);
            assert!(message.len() < 4096);
        }
    }
    // Bounded lines: the message of a long line is cut.
    if let Some(e) = bengal_hp::release::limits::long_line("f.csv", data, 64, 1) {
        assert!(e.max == 64 && e.got.is_some_and(|g| g > 64));
        assert!(e.to_string().len() < 2048);
    }
});
