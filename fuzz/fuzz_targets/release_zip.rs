//! Opening a release from zip bytes: the bytes are written to a temporary file,
//! opened with `Release::open_with`, then inspected, and every sample, image
//! header and metadata row is read.
#![no_main]

use std::io::Write;

use bengal_hp::commands::inspect::inspect_release;
use bengal_hp::release::limits::Limits;
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::Split;
use libfuzzer_sys::fuzz_target;

fn temp_path() -> std::path::PathBuf {
    let dir = std::env::var_os("TMPDIR").unwrap_or_else(|| "/tmp".into());
    std::path::Path::new(&dir).join(format!("bengal-hp-fuzz-{}.zip", std::process::id()))
}

fuzz_target!(|data: &[u8]| {
    let path = temp_path();
    {
        let mut f = std::fs::File::create(&path).expect("temp file");
        f.write_all(data).expect("write temp file");
    }
    let options = OpenOptions {
        limits: Limits {
            max_entry_bytes: 1 << 22,
            max_image_pixels: 1 << 22,
            max_csv_field_bytes: 1 << 16,
            max_entries: 10_000,
            ..Limits::default()
        },
        ..OpenOptions::default()
    };
    let Ok(release) = Release::open_with(&path, options) else {
        return;
    };
    let _ = (
        release.missing(),
        release.extra_files(),
        release.listing_issues(),
    );
    if let Ok(report) = inspect_release(&release) {
        let _ = bengal_hp::render::render(&report, bengal_hp::render::Format::Json);
    }
    let schema = release.detect_schema().ok();
    for split in Split::ALL {
        let _ = release.metadata(split);
        for image in release.files(split).images.iter().take(16) {
            let _ = release.image_size(split, image);
            if let Some(s) = &schema {
                let _ = release.sample(split, image, s);
            }
        }
    }
});
