//! `--to imagefolder`: the layout Hugging Face `datasets` loads with
//! `load_dataset("imagefolder", data_dir=DIR)`:
//!
//! ```text
//! DIR/README.md                 dataset card: counts, licences, citation
//! DIR/train/metadata.jsonl      {"file_name": "Foo_0.jpg", "split": ..., "yaw": ..., ...}
//! DIR/train/Foo_0.jpg
//! DIR/test/...
//! ```
//!
//! The metadata columns are `file_name` followed by [`super::table`]'s columns,
//! its `image` renamed [`IMAGE_PATH_KEY`]: `datasets` names the decoded image
//! column `image`, and a metadata column of that name would clash with it.

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;

use super::{mkdir, table, write_file, ImagePlan, Record, CITATION};
use crate::error::Result;
use crate::release::Release;
use crate::sample::Split;

/// The metadata column holding the image's path inside the release.
pub(crate) const IMAGE_PATH_KEY: &str = "release_path";

/// Creates `dir/<split>/` for each split and plans each image at
/// `dir/<split>/<name>`.
pub fn plan(release: &Release, dir: &Path, splits: &[Split]) -> Result<ImagePlan> {
    for &s in splits {
        mkdir(&dir.join(s.name()))?;
    }
    ImagePlan::new(release, splits, |s, image| {
        Ok(dir.join(s.name()).join(image))
    })
}

/// Writes each split's `metadata.jsonl` and the card into `dir` (the images
/// are placed by [`plan`]'s plan); `bound` and `left_out` are the angle bound
/// applied and how many heads it left out, for the card.
pub fn write(
    dir: &Path,
    records: &[Record],
    bound: Option<f64>,
    left_out: usize,
    spelling: crate::error::hint::Spelling,
) -> Result<()> {
    let splits: Vec<Split> = Split::ALL
        .into_iter()
        .filter(|s| records.iter().any(|r| r.split == *s))
        .collect();
    for &s in &splits {
        let part: Vec<&Record> = records.iter().filter(|r| r.split == s).collect();
        // Rows are formatted in parallel chunks, joined in order.
        let chunks: Vec<Vec<u8>> = part
            .par_chunks(256)
            .map(|c| {
                let rows = c.iter().map(|r| {
                    (
                        *r,
                        Some(("file_name", r.image.as_str())),
                        r.image_path.as_str(),
                    )
                });
                table::jsonl(rows, IMAGE_PATH_KEY)
            })
            .collect::<Result<_>>()?;
        write_file(&dir.join(s.name()).join("metadata.jsonl"), &chunks.concat())?;
    }
    write_file(
        &dir.join("README.md"),
        card(records, bound, left_out, spelling).as_bytes(),
    )
}

/// Release text made safe for the card: control and format characters
/// (ESC, bidi overrides) escaped as `\u{..}`, Markdown's table and emphasis
/// characters backslash-escaped, and bounded.
pub(crate) fn card_text(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i == 300 {
            out.push('…');
            break;
        }
        let format = matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2060}'..='\u{206f}' | '\u{feff}');
        if c.is_control()
            || format
            || crate::commands::export::line_boundary_in(&c.to_string()).is_some()
        {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else if "|\\`*_[]<>#".contains(c) {
            out.push('\\');
            out.push(c);
        } else {
            out.push(c);
        }
    }
    out
}

/// The dataset card: no path of the machine that exported it, release text
/// escaped ([`card_text`]), the angle convention and the angle bound.
pub fn card(
    records: &[Record],
    bound: Option<f64>,
    left_out: usize,
    spelling: crate::error::hint::Spelling,
) -> String {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut licences: BTreeMap<&str, usize> = BTreeMap::new();
    for r in records {
        *counts.entry(r.split.name()).or_default() += 1;
        *licences
            .entry(r.license.as_deref().unwrap_or("(no source row linked)"))
            .or_default() += 1;
    }
    let mut s = String::new();
    s.push_str(
        "---\nlicense: other\npretty_name: Bengal-HP_RU\ntags:\n- head-pose-estimation\n---\n\n",
    );
    s.push_str("# Bengal-HP_RU (exported by bengal-hp)\n\n");
    s.push_str(
        "Cropped head images of Bengali people with yaw, pitch and roll labels (degrees) and \
         68 landmarks (pixels), from Wikimedia Commons.\n\n",
    );
    s.push_str(&format!(
        "Exported{}. Load it with\n\n\
         ```python\nfrom datasets import load_dataset\nds = load_dataset(\"imagefolder\", data_dir=\"THIS_FOLDER\")\n```\n\n",
        spelling.text(&crate::error::hint::Text::default().clause(
            " with `bengal-hp export ",
            crate::error::hint::Hint::ExportTo(vec![super::Target::ImageFolder]),
            "`"
        ))
    ));
    s.push_str(
        "## Angles\n\nDegrees, in the image frame (x right, y down), as seen in the image: \
         positive **yaw** turns the nose towards the image's left, positive **pitch** raises \
         it (chin up), positive **roll** tilts the top of the head towards the image's right \
         (clockwise as seen). A horizontal flip of an image negates its yaw and roll.\n\n",
    );
    match bound {
        None => s.push_str(
            "Every head is kept, also those with an angle beyond ±99°: code that bins the \
             angles over [−99°, 99°] (Hopenet's 66 bins; 6DRepNet's and FSA-Net's training \
             lists keep |angle| ≤ 99° only) must leave those out itself.\n\n",
        ),
        Some(b) => s.push_str(&format!(
            "Heads with any |angle| > {b}° are left out ({left_out} of {}; listed in \
             `{}`).\n\n",
            records.len() + left_out,
            super::LEFT_OUT_FILE
        )),
    }
    s.push_str("## Counts\n\n| split | head images |\n| --- | ---: |\n");
    for (k, v) in &counts {
        s.push_str(&format!("| {k} | {v} |\n"));
    }
    s.push_str(&format!("| all | {} |\n\n", records.len()));
    s.push_str(
        "## Licences\n\nEach image keeps the licence of the Wikimedia Commons file it was \
         cropped from (column `license`, with `uploader` and `attribution`); reuse must follow \
         that licence and credit the attribution.\n\n| licence | head images |\n| --- | ---: |\n",
    );
    for (k, v) in &licences {
        s.push_str(&format!("| {} | {v} |\n", card_text(k)));
    }
    s.push_str(
        "\n## Columns\n\n`file_name`, `split`, `release_path` (the image's path inside the release), `yaw`, \
                `pitch`, `roll` (degrees), `bbox_x1`, `bbox_y1`, `bbox_x2`, `bbox_y2` (pixels), \
                `x0`, `y0`, …, `x67`, `y67` (landmarks, pixels), `source_file`, `uploader`, \
                `license`, `attribution`.\n\n",
    );
    s.push_str(&format!("## Citation\n\n{CITATION}\n"));
    s
}
