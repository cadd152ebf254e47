//! Predictions CSV parsing (`eval`). The first byte picks degrees or radians
//! (bit 0) and the default bounds or small ones (bit 1: 4 rows, 16-byte fields).
#![no_main]

use bengal_hp::commands::eval::{parse_predictions_bounded, EvalOptions};
use bengal_hp::release::limits::Limits;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let opts = EvalOptions {
        radians: mode & 1 == 1,
        ..EvalOptions::default()
    };
    let limits = if mode & 2 == 2 {
        Limits {
            max_csv_rows: 4,
            max_csv_field_bytes: 16,
            ..Limits::default()
        }
    } else {
        Limits::default()
    };
    match parse_predictions_bounded(rest, "fuzz.csv", &opts, &limits) {
        Ok(p) => {
            assert!(
                p.rows.len() <= limits.max_csv_rows,
                "more rows than the bound"
            );
            for r in &p.rows {
                assert!(r.line >= 2, "data rows start on line 2 or later");
                assert!(
                    r.pose.yaw.is_finite() && r.pose.pitch.is_finite() && r.pose.roll.is_finite()
                );
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
