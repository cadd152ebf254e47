//! `.npz` / `.npy` reading, schema detection and annotation extraction.
//!
//! The first byte picks the mode: even, the rest is a whole `.npz` archive;
//! odd, the rest is split at every `\n--\n` into raw `.npy` payloads (so the
//! fuzzer reaches the npy header parser without having to forge zip CRCs).
#![no_main]

use bengal_hp::release::annotation::annotation_from_arrays;
use bengal_hp::release::npz::{read_npy, read_npz, NpyArray};
use bengal_hp::release::schema::{classify, describe_keys, detect, SchemaOverrides};
use libfuzzer_sys::fuzz_target;

/// The per-array bound used here (the default is far larger; what matters is that
/// it is enforced before allocation).
const LIMIT: u64 = 1 << 20;

fn split_payloads(data: &[u8]) -> Vec<&[u8]> {
    let sep = b"\n--\n";
    let mut out = Vec::new();
    let mut rest = data;
    while let Some(i) = rest.windows(sep.len()).position(|w| w == sep) {
        out.push(&rest[..i]);
        rest = &rest[i + sep.len()..];
    }
    out.push(rest);
    out
}

const NAMES: [&str; 8] = [
    "landmarks",
    "bbox",
    "pitch",
    "yaw",
    "roll",
    "euler",
    "mesh",
    "ypr",
];

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let arrays: Vec<NpyArray> = if mode % 2 == 0 {
        match read_npz("fuzz.npz", rest, LIMIT) {
            Ok(a) => a,
            Err(e) => {
                let _ = e.to_string();
                return;
            }
        }
    } else {
        split_payloads(rest)
            .into_iter()
            .enumerate()
            .map(|(i, p)| read_npy(NAMES[i % NAMES.len()], p))
            .collect()
    };
    for a in &arrays {
        let _ = (a.describe(), a.squeezed_shape(), a.len(), classify(a));
        if let Some(v) = &a.values {
            assert_eq!(v.len(), a.len(), "values must match the declared shape");
        }
    }
    let _ = describe_keys(&arrays);
    if let Ok(schema) = detect("fuzz.npz", &arrays, &SchemaOverrides::default()) {
        let _ = annotation_from_arrays("fuzz.npz", &arrays, &schema);
    }
});
