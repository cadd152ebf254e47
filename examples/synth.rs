//! Writes a synthetic release until the CLI's `bengal-hp synth` lands:
//! `cargo run --release --example synth -- OUT [mini|paper|N] [SEED] [--zip] [--force]`.
//! The committed fixture is `cargo run --example synth -- fixtures/mini mini 1 --force`
//! (plus `expected.json`, written by `BENGAL_HP_BLESS=1 cargo test --test synth`).

use std::time::Instant;

use bengal_hp::synth::{self, Scale, SynthOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flags: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| a.starts_with("--"))
        .collect();
    let pos: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let out = pos
        .first()
        .ok_or("usage: synth OUT [mini|paper|N] [SEED] [--zip] [--force]")?;
    let scale: Scale = pos.get(1).copied().unwrap_or("mini").parse()?;
    let seed: u64 = pos.get(2).copied().unwrap_or("1").parse()?;
    let mut opts = SynthOptions::new(out, scale, seed);
    opts.zip = flags.contains(&"--zip");
    opts.force = flags.contains(&"--force");
    let start = Instant::now();
    let s = synth::generate(&opts)?;
    eprintln!(
        "{}: {} + {} heads, {} bytes, {} perturbed, {:.2} s",
        s.release.display(),
        s.counts.train.head_images,
        s.counts.test.head_images,
        s.bytes,
        s.perturbed,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
