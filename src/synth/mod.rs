//! Synthetic releases in exactly the published layout, deterministic per seed.
//!
//! [`generate`] writes `OUT/Bengal-HP_RU/` (or `OUT/Bengal-HP_RU.zip`) and
//! `OUT/synth_manifest.json`. Every random choice comes from a ChaCha stream
//! seeded by `(seed, purpose, index)`, so the bytes do not depend on thread
//! scheduling: the same seed gives byte-identical files.
//!
//! What is in it:
//! - uploaders and their source counts laid out so that the paper's greedy rule
//!   ([`crate::vocab::greedy::greedy_split`], fraction 0.8) reproduces the split;
//!   [`Scale::Paper`] reproduces Table 1 (21/275 uploaders, 2,876/715 sources,
//!   10,494/2,400 heads);
//! - head images `<source stem>_<k>.jpg` (spaces in the stem become `_`, `k` from 0),
//!   drawn from a 3D 68-point face ([`face`]) projected at a sampled pose with
//!   the paper's camera, plus 0–2 px landmark noise;
//! - one `<image stem>.npz` each ([`NpzVariant`] chooses the key layout);
//! - `train.csv` / `test.csv` with Wikimedia-like metadata ([`CsvVariant`]);
//! - stored angles = the paper's Stage 1 output for the landmarks
//!   ([`face::pipeline_angles`]); a fraction [`head::PERTURBED_FRACTION`] of the
//!   samples is offset by 3–8° on one to three axes to mimic manual correction,
//!   and the manifest lists them.

pub(crate) mod face;
pub mod head;
pub(crate) mod image;
pub(crate) mod metadata;
pub(crate) mod npz;
pub(crate) mod plan;
pub(crate) mod writer;

use std::path::{Path, PathBuf};

use rand::seq::SliceRandom;
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rayon::prelude::*;
use serde::Serialize;

pub use metadata::CsvVariant;
pub use npz::NpzVariant;
pub(crate) use plan::Targets;

use crate::error::{Error, Result};
use crate::release::layout;
use crate::sample::Split;
use crate::vocab::pose::EulerAngles;
use writer::{DirSink, EntryKind, Sink, ZipSink};

/// The name of the release root folder (and of the zip, plus `.zip`).
pub(crate) const ROOT_NAME: &str = "Bengal-HP_RU";
/// The manifest written next to the root.
pub(crate) const MANIFEST_NAME: &str = "synth_manifest.json";

/// How big a release to make.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// The committed fixture: 5/6 uploaders, 28/7 sources, 56/16 heads, images 64–160 px.
    Mini,
    /// The paper's Table 1 exactly, images 150–600 px.
    Paper,
    /// `N` head images with the paper's proportions, images 150–600 px.
    Heads(usize),
}

impl Scale {
    /// The range of head-image widths (and heights), pixels.
    pub fn widths(self) -> (u32, u32) {
        match self {
            Scale::Mini => (64, 160),
            _ => (150, 600),
        }
    }

    /// `mini`, `paper` or the number.
    pub fn label(self) -> String {
        match self {
            Scale::Mini => "mini".into(),
            Scale::Paper => "paper".into(),
            Scale::Heads(n) => n.to_string(),
        }
    }
}

impl std::str::FromStr for Scale {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "mini" => Ok(Scale::Mini),
            "paper" => Ok(Scale::Paper),
            other => other
                .replace(['_', ','], "")
                .parse::<usize>()
                .map(Scale::Heads)
                .map_err(|_| {
                    format!("unknown scale {s:?} (expected mini, paper or a number of head images)")
                }),
        }
    }
}

/// Options of [`generate`].
#[derive(Debug, Clone, PartialEq)]
pub struct SynthOptions {
    /// The output folder; must be empty or absent unless `force`.
    pub out: PathBuf,
    /// How many images.
    pub scale: Scale,
    /// The seed: same seed, same bytes.
    pub seed: u64,
    /// Write `OUT/Bengal-HP_RU.zip` instead of the folder.
    pub zip: bool,
    /// Store the dense mesh in each npz.
    pub mesh: bool,
    /// Deflate the arrays inside each npz (numpy's `savez_compressed`).
    pub npz_compressed: bool,
    /// Key layout of the npz files.
    pub npz_variant: NpzVariant,
    /// Column naming of the CSVs.
    pub csv_variant: CsvVariant,
    /// Write into a non-empty `out` (replacing a previous release and manifest there).
    pub force: bool,
    /// Checked between batches of heads: once set, nothing is written and the
    /// staged folder is removed.
    pub cancel: crate::output::Cancel,
}

impl SynthOptions {
    /// Defaults: mesh on, uncompressed npz, default variants, directory output.
    pub fn new(out: impl Into<PathBuf>, scale: Scale, seed: u64) -> Self {
        Self {
            out: out.into(),
            scale,
            seed,
            zip: false,
            mesh: true,
            npz_compressed: false,
            npz_variant: NpzVariant::Default,
            csv_variant: CsvVariant::Default,
            force: false,
            cancel: crate::output::Cancel::default(),
        }
    }
}

/// Counts of one split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct SplitCounts {
    /// Distinct uploaders.
    pub uploaders: usize,
    /// Source images (CSV rows).
    pub source_images: usize,
    /// Head images (= npz files).
    pub head_images: usize,
}

/// Counts of both splits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Counts {
    /// `train/`.
    pub train: SplitCounts,
    /// `test/`.
    pub test: SplitCounts,
}

impl Counts {
    /// The counts of one split.
    pub fn get(&self, split: Split) -> SplitCounts {
        match split {
            Split::Train => self.train,
            Split::Test => self.test,
        }
    }

    /// The verify profile (`--expect FILE`) these counts describe, as pretty JSON.
    pub fn profile_json(&self, name: &str) -> String {
        #[derive(Serialize)]
        struct Pair {
            train: usize,
            test: usize,
        }
        #[derive(Serialize)]
        struct Profile<'a> {
            name: &'a str,
            head_images: Pair,
            source_images: Pair,
            uploaders: Pair,
            train_fraction: f64,
        }
        let pair = |f: fn(&SplitCounts) -> usize| Pair {
            train: f(&self.train),
            test: f(&self.test),
        };
        let v = Profile {
            name,
            head_images: pair(|c| c.head_images),
            source_images: pair(|c| c.source_images),
            uploaders: pair(|c| c.uploaders),
            train_fraction: plan::TRAIN_FRACTION,
        };
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }
}

/// What [`generate`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthSummary {
    /// The release: `OUT/Bengal-HP_RU` or `OUT/Bengal-HP_RU.zip`.
    pub release: PathBuf,
    /// `OUT/synth_manifest.json`.
    pub manifest: PathBuf,
    /// Counts per split.
    pub counts: Counts,
    /// Samples whose stored label was perturbed.
    pub perturbed: usize,
    /// Bytes written (file contents, or the zip's size).
    pub bytes: u64,
}

/// `synth`'s summary is a report like every command's: its counts as a table, the
/// line the CLI prints as its note.
impl crate::render::Report for SynthSummary {
    fn tables(&self) -> Vec<crate::render::Table> {
        let mut t = crate::render::TableData::new(
            Some("Written"),
            ["split", "head_images", "source_images", "uploaders"],
        )
        .named("counts");
        for split in Split::ALL {
            let c = self.counts.get(split);
            t.push([
                split.to_string(),
                c.head_images.to_string(),
                c.source_images.to_string(),
                c.uploaders.to_string(),
            ]);
        }
        vec![t.into()]
    }

    fn notes(&self) -> Vec<String> {
        let c = &self.counts;
        vec![format!(
            "wrote {}: {} + {} head images, {} + {} source images, {} + {} uploaders; {} labels perturbed (see {})",
            self.release.display(),
            c.train.head_images,
            c.test.head_images,
            c.train.source_images,
            c.test.source_images,
            c.train.uploaders,
            c.test.uploaders,
            self.perturbed,
            self.manifest.display()
        )]
    }
}

/// One perturbed sample, as the manifest records it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Perturbed {
    /// Its split.
    pub split: Split,
    /// The head image file name.
    pub image: String,
    /// Stored minus pipeline angles, degrees.
    pub delta: EulerAngles,
    /// What the pipeline gives.
    pub pipeline: EulerAngles,
    /// What the npz stores.
    pub stored: EulerAngles,
}

/// The manifest written next to the release.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Manifest {
    /// Generator and version.
    pub generator: String,
    /// The seed.
    pub seed: u64,
    /// `mini`, `paper` or the head count.
    pub scale: String,
    /// npz key layout.
    pub npz_variant: NpzVariant,
    /// Arrays deflated inside each npz.
    pub npz_compressed: bool,
    /// Dense mesh stored.
    pub mesh: bool,
    /// CSV column naming.
    pub csv_variant: CsvVariant,
    /// Written as a zip.
    pub zip: bool,
    /// Head image widths, pixels.
    pub image_widths: (u32, u32),
    /// Largest landmark noise, pixels.
    pub noise_max_px: f64,
    /// How the unperturbed stored angles were obtained.
    pub angles_source: String,
    /// Probability of a sample being perturbed.
    pub perturbed_fraction: f64,
    /// Perturbation range per perturbed axis, degrees (either sign).
    pub perturbation_deg: (f64, f64),
    /// Counts per split.
    pub counts: Counts,
    /// Every perturbed sample.
    pub perturbed: Vec<Perturbed>,
    /// Head images whose Stage 1 solution lies behind the camera (`split/image`).
    pub behind_camera: Vec<String>,
}

/// A ChaCha stream for `(seed, purpose, index)`.
pub(crate) fn rng_for(seed: u64, purpose: &str, index: u64) -> ChaCha12Rng {
    let mut h = blake3::Hasher::new();
    h.update(b"bengal-hp synth v1\0");
    h.update(&seed.to_le_bytes());
    h.update(purpose.as_bytes());
    h.update(&[0]);
    h.update(&index.to_le_bytes());
    ChaCha12Rng::from_seed(*h.finalize().as_bytes())
}

/// The layout of a release without any pixels: what [`generate`] would write
/// for a scale and seed (cheap: no images are drawn).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReleaseLayout {
    /// Counts per split.
    pub counts: Counts,
    /// `(file name, uploader)` of every CSV row, `[train, test]`.
    pub sources: [Vec<(String, String)>; 2],
    /// Head image file names, `[train, test]`.
    pub heads: [Vec<String>; 2],
}

/// The planned layout for `scale` and `seed`: the same uploaders, sources and
/// head names [`generate`] writes.
pub fn plan_layout(scale: Scale, seed: u64) -> Result<ReleaseLayout> {
    let p = make_plan(scale, seed)?;
    let rows = |s: usize| -> Vec<(String, String)> {
        p.rows[s]
            .iter()
            .map(|r| (r.filename.clone(), r.uploader.clone()))
            .collect()
    };
    let heads = |split: Split| -> Vec<String> {
        p.heads
            .iter()
            .filter(|h| h.split == split)
            .map(|h| h.image.clone())
            .collect()
    };
    Ok(ReleaseLayout {
        counts: p.counts,
        sources: [rows(0), rows(1)],
        heads: [heads(Split::Train), heads(Split::Test)],
    })
}

/// A finished head: JPEG bytes, npz bytes, and what was generated.
type Made = (Vec<u8>, Vec<u8>, head::Head);

/// One planned head image.
#[derive(Debug, Clone)]
struct PlannedHead {
    split: Split,
    image: String,
}

/// The whole layout before any pixels are drawn.
struct Plan {
    counts: Counts,
    rows: [Vec<metadata::SourceMeta>; 2],
    heads: Vec<PlannedHead>,
}

fn make_plan(scale: Scale, seed: u64) -> Result<Plan> {
    let t = Targets::for_scale(scale)?;
    let mut rng = rng_for(seed, "plan", 0);
    let counts = plan::uploader_counts(&mut rng, &t)?;
    let all_names = metadata::uploader_names(&mut rng, t.uploaders[0] + t.uploaders[1]);
    let names = [
        all_names[..t.uploaders[0]].to_vec(),
        all_names[t.uploaders[0]..].to_vec(),
    ];
    plan::check_greedy(&names, &counts)?;
    let files = metadata::source_names(&mut rng, t.sources[0] + t.sources[1]);
    let mut rows: [Vec<metadata::SourceMeta>; 2] = [Vec::new(), Vec::new()];
    let mut heads = Vec::new();
    let mut file_iter = files.into_iter();
    let mut source_index = 0u64;
    for (s, split) in Split::ALL.into_iter().enumerate() {
        let mut owners: Vec<&str> = names[s]
            .iter()
            .zip(counts[s].iter())
            .flat_map(|(n, &c)| std::iter::repeat_n(n.as_str(), c))
            .collect();
        owners.shuffle(&mut rng);
        let per_source = plan::heads_per_source(&mut rng, t.sources[s], t.heads[s])?;
        for (owner, &k) in owners.iter().zip(per_source.iter()) {
            let file = file_iter
                .next()
                .ok_or(crate::error::InternalError::SynthNames)?;
            let mut mrng = rng_for(seed, "meta", source_index);
            source_index += 1;
            let stem = metadata::head_stem(&file);
            for j in 0..k {
                heads.push(PlannedHead {
                    split,
                    image: format!("{stem}_{j}.jpg"),
                });
            }
            rows[s].push(metadata::source_meta(&mut mrng, &file, owner));
        }
    }
    let split_counts = |s: usize| SplitCounts {
        uploaders: t.uploaders[s],
        source_images: t.sources[s],
        head_images: t.heads[s],
    };
    Ok(Plan {
        counts: Counts {
            train: split_counts(0),
            test: split_counts(1),
        },
        rows,
        heads,
    })
}

/// Checks `out` before anything is written: absent, an empty folder, or (with
/// `force`) a folder whose previous release is replaced at the end.
fn check_out(opts: &SynthOptions) -> Result<()> {
    let out = &opts.out;
    let shown = out.display();
    if out.exists() {
        if !out.is_dir() {
            return Err(Error::Output {
                path: shown.to_string(),
                message: "exists and is not a folder".into(),
            });
        }
        let mut entries = std::fs::read_dir(out).map_err(|e| Error::io(&shown, e))?;
        if entries.next().is_some() && !opts.force {
            let hint = crate::error::hint::Hint::Force;
            let text = crate::error::hint::Text::new("folder is not empty").clause(
                " (use ",
                hint.clone(),
                " to write into it)",
            );
            return Err(Error::Output {
                path: shown.to_string(),
                message: String::new(),
            }
            .advised(hint, text));
        }
    }
    Ok(())
}

/// Removes a previous release and manifest from `out` (with `force`), just
/// before the new ones are moved in.
fn clear_previous(out: &Path) -> Result<()> {
    let root = out.join(ROOT_NAME);
    if root.is_dir() {
        std::fs::remove_dir_all(&root).map_err(|e| Error::io(root.display(), e))?;
    }
    for f in [
        out.join(format!("{ROOT_NAME}.zip")),
        out.join(MANIFEST_NAME),
    ] {
        if f.is_file() {
            std::fs::remove_file(&f).map_err(|e| Error::io(f.display(), e))?;
        }
    }
    Ok(())
}

/// Writes a synthetic release; see the module documentation.
pub fn generate(opts: &SynthOptions) -> Result<SynthSummary> {
    generate_with_progress(opts, &crate::vocab::progress::NoProgress)
}

/// [`generate`], telling `progress` the number of head images once the plan is
/// made and counting them as they are written.
pub fn generate_with_progress(
    opts: &SynthOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Result<SynthSummary> {
    let mut tmp = None;
    let r = generate_staged(opts, progress, &mut tmp);
    // A failed write (a full disk) names the file under `out`, never the
    // hidden staging folder, which is gone by then.
    match tmp {
        Some(t) => r.map_err(|e| crate::output::name_target(&t, &opts.out, e)),
        None => r,
    }
}

/// [`generate_with_progress`]; `tmp` is set to the staging folder once made.
fn generate_staged(
    opts: &SynthOptions,
    progress: &dyn crate::vocab::progress::Progress,
    tmp: &mut Option<PathBuf>,
) -> Result<SynthSummary> {
    let plan = make_plan(opts.scale, opts.seed)?;
    check_out(opts)?;
    // Everything is written into a temporary folder beside `out` and moved
    // into place at the end: an error, a full disk or an interruption leaves
    // neither `out` nor the temporary folder behind.
    let staged = crate::output::StagedDir::new(&opts.out, "synth")?;
    *tmp = Some(staged.path().to_path_buf());
    let release_name = if opts.zip {
        format!("{ROOT_NAME}.zip")
    } else {
        ROOT_NAME.to_string()
    };
    let release = opts.out.join(&release_name);
    let mut sink: Box<dyn Sink> = if opts.zip {
        Box::new(ZipSink::create(
            &staged.path().join(&release_name),
            &release,
            ROOT_NAME,
        )?)
    } else {
        Box::new(DirSink::create(
            &staged.path().join(&release_name),
            &release,
        )?)
    };

    for split in Split::ALL {
        let name = layout::csv_path(split);
        let bytes = metadata::csv_bytes(opts.csv_variant, &plan.rows[split as usize], name)?;
        sink.write(name, &bytes, EntryKind::Text)?;
    }
    sink.write(
        layout::DEMO_SCRIPT,
        metadata::DEMO_PY.as_bytes(),
        EntryKind::Text,
    )?;

    let model = face::model_68();
    let mesh_model = face::mesh_model();
    let widths = opts.scale.widths();
    let total = plan.heads.len();
    progress.total(total as u64);
    let mut perturbed = Vec::new();
    let mut behind_camera = Vec::new();
    const CHUNK: usize = 256;
    for (c, chunk) in plan.heads.chunks(CHUNK).enumerate() {
        opts.cancel.check(&opts.out)?;
        let made: Vec<Result<Made>> = chunk
            .par_iter()
            .enumerate()
            .map(|(i, ph)| {
                let index = (c * CHUNK + i) as u64;
                let mut rng = rng_for(opts.seed, "head", index);
                let h = head::generate(&mut rng, widths, &model, &mesh_model);
                let img = image::draw(&mut rng, h.width, h.height, &h.landmarks);
                let quality = rng.random_range(80..=92u8);
                let jpg = image::encode_jpeg(&img, quality, &ph.image)?;
                let npz = npz::encode(
                    &h,
                    opts.npz_variant,
                    opts.mesh,
                    opts.npz_compressed,
                    &ph.image,
                )?;
                Ok((jpg, npz, h))
            })
            .collect();
        for (ph, m) in chunk.iter().zip(made) {
            let (jpg, npz_bytes, h) = m?;
            let stem = crate::vocab::names::stem(&ph.image);
            sink.write(
                &format!("{}/{}", layout::images_dir(ph.split), ph.image),
                &jpg,
                EntryKind::Image,
            )?;
            sink.write(
                &format!("{}/{stem}.npz", layout::npz_dir(ph.split)),
                &npz_bytes,
                EntryKind::Npz,
            )?;
            if h.behind_camera {
                behind_camera.push(format!("{}/{}", ph.split, ph.image));
            }
            if let Some(d) = h.perturbation {
                perturbed.push(Perturbed {
                    split: ph.split,
                    image: ph.image.clone(),
                    delta: d,
                    pipeline: h.pipeline,
                    stored: h.stored,
                });
            }
        }
        progress.inc(chunk.len() as u64);
    }
    let bytes = sink.finish()?;

    let manifest = Manifest {
        generator: format!("bengal-hp synth {}", env!("CARGO_PKG_VERSION")),
        seed: opts.seed,
        scale: opts.scale.label(),
        npz_variant: opts.npz_variant,
        npz_compressed: opts.npz_compressed,
        mesh: opts.mesh,
        csv_variant: opts.csv_variant,
        zip: opts.zip,
        image_widths: widths,
        noise_max_px: head::NOISE_MAX_PX,
        angles_source: face::ANGLES_SOURCE.into(),
        perturbed_fraction: head::PERTURBED_FRACTION,
        perturbation_deg: (head::PERTURB_MIN_DEG, head::PERTURB_MAX_DEG),
        counts: plan.counts,
        perturbed,
        behind_camera,
    };
    write_manifest(
        &staged.path().join(MANIFEST_NAME),
        &opts.out.join(MANIFEST_NAME),
        &manifest,
    )?;
    opts.cancel.check(&opts.out)?;
    if opts.out.exists() {
        clear_previous(&opts.out)?;
    }
    staged.finish()?;
    let manifest_path = opts.out.join(MANIFEST_NAME);
    Ok(SynthSummary {
        release,
        manifest: manifest_path,
        counts: plan.counts,
        perturbed: manifest.perturbed.len(),
        bytes,
    })
}

fn write_manifest(path: &Path, shown: &Path, m: &Manifest) -> Result<()> {
    let mut s = serde_json::to_string_pretty(m).map_err(|e| Error::Output {
        path: shown.display().to_string(),
        message: e.to_string(),
    })?;
    s.push('\n');
    std::fs::write(path, s).map_err(|e| Error::io(shown.display(), e))
}
