//! Metadata CSV parsing (`train.csv` / `test.csv`) and head-to-source linking.
//! The first byte picks the split and the field limit.
#![no_main]

use bengal_hp::release::link::Linker;
use bengal_hp::release::metadata::{parse_metadata, ColumnOverrides};
use bengal_hp::Split;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let split = if mode & 1 == 0 {
        Split::Train
    } else {
        Split::Test
    };
    let max_field = if mode & 2 == 0 { 1 << 20 } else { 16 };
    match parse_metadata(
        "fuzz.csv",
        rest,
        split,
        &ColumnOverrides::default(),
        max_field,
    ) {
        Ok(m) => {
            for r in &m.records {
                let _ = r.capture_year();
                assert!(r.line >= 2, "data rows start on line 2 or later");
            }
            let linker = Linker::new(&m.records, &[]);
            for r in m.records.iter().take(8) {
                let _ = linker.link(&format!("{}_0.jpg", r.file()));
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
