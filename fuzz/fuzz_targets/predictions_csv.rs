//! Predictions CSV parsing (`eval`). The first byte picks degrees or radians.
#![no_main]

use bengal_hp::eval::{parse_predictions, EvalOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let opts = EvalOptions {
        radians: mode & 1 == 1,
        ..EvalOptions::default()
    };
    match parse_predictions(rest, "fuzz.csv", &opts) {
        Ok(p) => {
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
