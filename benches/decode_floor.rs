//! The physical floor of `verify --deep`: read and decode every JPEG of a release
//! once, with the decoder verify uses (zune-jpeg, strict, luma plane), on all
//! cores, and nothing else. With `--rgb`, the same decoder reconstructs every
//! colour plane and converts to RGB instead (what `cv2.imread` does): for
//! comparison only, verify does not do that work.
//!
//! `cargo bench --bench decode_floor -- RELEASE [--rgb]`

use std::time::Instant;

use bengal_hp::release::image_io::jpeg_strict_decode;
use bengal_hp::release::Release;
use bengal_hp::Split;
use rayon::prelude::*;

fn main() {
    let Some(path) = std::env::args().skip(1).find(|a| !a.starts_with("--")) else {
        eprintln!("usage: cargo bench --bench decode_floor -- RELEASE [--rgb]");
        return;
    };
    let rgb = std::env::args().any(|a| a == "--rgb");
    let release = Release::open(&path).expect("open release");
    let jobs: Vec<(Split, &String)> = Split::ALL
        .iter()
        .flat_map(|&s| release.files(s).images.iter().map(move |i| (s, i)))
        .collect();
    let start = Instant::now();
    let pixels: u64 = jobs
        .par_iter()
        .map(|(s, name)| {
            let bytes = release.read(&release.image_path(*s, name)).expect("read");
            if rgb {
                rgb_strict_decode(&bytes)
            } else {
                jpeg_strict_decode(&bytes)
                    .map(|img| u64::from(img.width()) * u64::from(img.height()))
                    .unwrap_or(0)
            }
        })
        .sum();
    let secs = start.elapsed().as_secs_f64();
    println!(
        "decode floor ({}): {} images, {:.2} gigapixels, {secs:.3} s on {} threads",
        if rgb { "RGB" } else { "luma" },
        jobs.len(),
        pixels as f64 / 1e9,
        rayon::current_num_threads()
    );
}

/// Pixels of one JPEG decoded to RGB by zune-jpeg in strict mode (0 on error).
fn rgb_strict_decode(bytes: &[u8]) -> u64 {
    use zune_core::bytestream::ZCursor;
    use zune_core::colorspace::ColorSpace;
    use zune_core::options::DecoderOptions;
    let opts = DecoderOptions::default()
        .set_strict_mode(true)
        .jpeg_set_out_colorspace(ColorSpace::RGB);
    let mut dec = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), opts);
    match (dec.decode(), dec.dimensions()) {
        (Ok(p), Some((w, h))) if p.len() == w * h * 3 => (w * h) as u64,
        _ => 0,
    }
}
