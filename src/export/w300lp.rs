//! `--to 300w-lp`: the layout the 300W-LP / AFLW2000 loaders of Hopenet,
//! 6DRepNet, WHENet and TokenHPE read:
//!
//! ```text
//! DIR/train.txt            one name per line, no extension, relative to DIR/train: Foo_0
//! DIR/train/Foo_0.jpg
//! DIR/train/Foo_0.mat      Pose_Para (1 × 7 double: pitch, yaw, roll in radians, then
//!                          four zeros), pt2d (2 × 68 double: row 1 x, row 2 y, pixels)
//! DIR/test.txt, DIR/test/...
//! ```
//!
//! so that `--data_dir DIR/train --filename_list DIR/train.txt` feeds them
//! unchanged. Each split is its own root: a list script that walks the folder
//! it is given (6DRepNet's and TokenHPE's `create_filename_list.py
//! --root_dir DIR/train`) sees that split only.
//! The `.mat` files are MATLAB level-5 MAT-files (what SciPy's `loadmat` and
//! MATLAB's `load` read; `matrw` calls the uncompressed form "v7"), in the
//! layout the `matrw` crate writes: one file per export is written and read
//! back with it ([`MatTemplate`]), and each image's file is those bytes with
//! its own values.
//! The angles' signs match this release's (see docs/conventions.md); `--negate`
//! flips named axes for code that expects otherwise.

use std::path::Path;

use matrw::{MatFile, MatVariable, MatlabType, NumericArray};
use rayon::prelude::*;

use super::{mkdir, write_file, ImagePlan, Negate, Record};
use crate::error::{Error, Result};
use crate::names::{has_extension, stem};
use crate::release::Release;
use crate::sample::Split;

/// `Pose_Para` of a record: pitch, yaw, roll in radians (degrees ×
/// π/180, `f64::to_radians`), after `negate`, then four zeros (the translation
/// and scale 300W-LP stores; unused by the training code).
pub fn pose_para(r: &Record, negate: Negate) -> [f64; 7] {
    let (p, y, ro) = negate.apply(r);
    [
        p.to_radians(),
        y.to_radians(),
        ro.to_radians(),
        0.0,
        0.0,
        0.0,
        0.0,
    ]
}

/// `pt2d` in MATLAB's column-major order: x0, y0, x1, y1, … (a 2 × 68 matrix).
pub fn pt2d(r: &Record) -> Vec<f64> {
    r.landmarks.iter().flat_map(|p| [p[0], p[1]]).collect()
}

fn numeric(dim: Vec<usize>, v: Vec<f64>) -> Result<MatVariable> {
    NumericArray::new(dim, MatlabType::from(v), None)
        .map(MatVariable::NumericArray)
        .map_err(|e| Error::Invalid(format!("building a MAT-file array: {e}")))
}

/// Writes one `.mat` file with `matrw` and reads it back: `matrw` reports no
/// write error itself, so the values read back must be the ones written.
/// [`write`] writes every file from a [`MatTemplate`] instead.
pub fn write_mat(path: &Path, pose: &[f64; 7], pt2d: &[f64]) -> Result<()> {
    let shown = path.display().to_string();
    let fail = |message: String| Error::Output {
        path: shown.clone(),
        message,
    };
    let name = path
        .to_str()
        .ok_or_else(|| fail("the path is not UTF-8".into()))?;
    let mut m = MatFile::new();
    m.insert("Pose_Para", numeric(vec![1, 7], pose.to_vec())?);
    m.insert("pt2d", numeric(vec![2, pt2d.len() / 2], pt2d.to_vec())?);
    matrw::save_matfile_v7(name, m, false).map_err(|e| fail(format!("writing: {e}")))?;
    let (p, l) = read_mat(path)?;
    if p.as_slice() != pose.as_slice() || l != pt2d {
        return Err(fail(
            "the values read back differ from those written".into(),
        ));
    }
    Ok(())
}

/// The bytes `matrw` writes for a `.mat` file of this layout, with where its
/// 7 `Pose_Para` and 136 `pt2d` doubles lie. Every file of an export has the
/// same layout (two double arrays of fixed shape, no compression), so each is
/// the template with its own values in those places: one file is written and
/// read back with `matrw` per export, not one per image, and every file is
/// written with `std::fs::write`, which reports I/O errors (`matrw`'s writer
/// does not).
#[derive(Debug, Clone)]
pub struct MatTemplate {
    bytes: Vec<u8>,
    pose_at: usize,
    pt2d_at: usize,
}

/// The 116 bytes of text every exported `.mat` file starts with (MATLAB pads
/// its own with spaces): no date, no machine, so the files are reproducible.
const HEADER_TEXT: [u8; 116] = {
    let text = b"MATLAB 5.0 MAT-file, written by bengal-hp export";
    let mut h = [b' '; 116];
    let mut i = 0;
    while i < text.len() {
        h[i] = text[i];
        i += 1;
    }
    h
};

/// The number of `pt2d` values: 2 × 68.
const PT2D_LEN: usize = 136;

/// Values no label has, to find in the template where each value lies: not
/// integers (a writer could store those as a smaller integer type).
fn sentinels() -> ([f64; 7], Vec<f64>) {
    let pose = std::array::from_fn(|i| -1234.015625 - i as f64 * 0.5078125);
    let pts = (0..PT2D_LEN)
        .map(|i| 98765.03125 + i as f64 * 1.0078125)
        .collect();
    (pose, pts)
}

fn ne_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_ne_bytes()).collect()
}

/// Where `needle` occurs in `hay`, when it occurs exactly once.
fn find_once(hay: &[u8], needle: &[u8]) -> Option<usize> {
    let mut at = hay.windows(needle.len()).enumerate();
    let first = at.find(|(_, w)| *w == needle)?.0;
    at.all(|(_, w)| w != needle).then_some(first)
}

impl MatTemplate {
    /// Writes the template's file at `scratch` with `matrw`, reads it back,
    /// checks that its values are where they are looked for, and removes it.
    pub fn new(scratch: &Path) -> Result<Self> {
        let (pose, pts) = sentinels();
        let made = write_mat(scratch, &pose, &pts)
            .and_then(|()| std::fs::read(scratch).map_err(|e| Error::io(scratch.display(), e)));
        let _ = std::fs::remove_file(scratch);
        let mut bytes = made?;
        // The header's text holds the time of writing ("Created on: …"): a
        // fixed text instead, so that two exports are byte-identical.
        if bytes.len() < 128 || !bytes.starts_with(b"MATLAB 5.0 MAT-file") {
            return Err(Error::Output {
                path: scratch.display().to_string(),
                message:
                    "matrw wrote no MATLAB 5.0 header (this version of the crate is not supported)"
                        .into(),
            });
        }
        bytes[..116].copy_from_slice(&HEADER_TEXT);
        let fail = || Error::Output {
            path: scratch.display().to_string(),
            message: "matrw wrote the .mat file in a layout other than two double arrays \
                      (this version of the crate is not supported)"
                .into(),
        };
        let (pn, ln) = (ne_bytes(&pose), ne_bytes(&pts));
        let pose_at = find_once(&bytes, &pn).ok_or_else(fail)?;
        let pt2d_at = find_once(&bytes, &ln).ok_or_else(fail)?;
        // Each must be a whole miDOUBLE (type 9) data element, tag just before.
        let tag = |at: usize, n: usize| {
            at >= 8
                && bytes[at - 8..at - 4] == 9u32.to_ne_bytes()
                && bytes[at - 4..at] == ((n * 8) as u32).to_ne_bytes()
        };
        if !tag(pose_at, 7) || !tag(pt2d_at, PT2D_LEN) {
            return Err(fail());
        }
        Ok(Self {
            bytes,
            pose_at,
            pt2d_at,
        })
    }

    /// The file for one record's values.
    pub fn bytes(&self, pose: &[f64; 7], pt2d: &[f64]) -> Result<Vec<u8>> {
        if pt2d.len() != PT2D_LEN {
            return Err(Error::Invalid(format!(
                "pt2d holds {} values, expected {PT2D_LEN} (2 × 68)",
                pt2d.len()
            )));
        }
        let mut b = self.bytes.clone();
        b[self.pose_at..self.pose_at + 56].copy_from_slice(&ne_bytes(pose));
        b[self.pt2d_at..self.pt2d_at + PT2D_LEN * 8].copy_from_slice(&ne_bytes(pt2d));
        Ok(b)
    }
}

/// Reads `Pose_Para` (7 values) and `pt2d` (column-major) from a `.mat` file
/// with `matrw`, checking their shapes (1 × 7 and 2 × 68).
pub fn read_mat(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let shown = path.display().to_string();
    let fail = |message: String| Error::Output {
        path: shown.clone(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| Error::io(&shown, e))?;
    let m = matrw::load_matfile_from_u8(&bytes).map_err(|e| fail(format!("reading: {e}")))?;
    let get = |key: &str, dim: &[usize]| -> Result<Vec<f64>> {
        let v = &m[key];
        if v.dim() != dim {
            return Err(fail(format!("{key} is {:?}, expected {dim:?}", v.dim())));
        }
        v.to_vec::<f64>()
            .ok_or_else(|| fail(format!("{key} is not a double array")))
    };
    Ok((get("Pose_Para", &[1, 7])?, get("pt2d", &[2, 68])?))
}

/// The name an image gets in its split's list and folder (`<stem>`), refusing an image
/// that is not a JPEG by name (the loaders append `.jpg`) or a stem that would
/// break the one-name-per-line list.
fn list_name(release: &Release, split: Split, image: &str) -> Result<String> {
    let shown = || release.display(&release.image_path(split, image));
    if !has_extension(image, &["jpg", "jpeg"]) {
        let hint = crate::hint::Hint::ExportTo(vec![
            super::Target::ImageFolder,
            super::Target::Table(super::TableFormat::Csv),
        ]);
        return Err(Error::Image {
            path: shown(),
            message: format!(
                "not a .jpg: the 300W-LP loaders open <name>.jpg{}",
                hint.clause(" (use ", ")")
            ),
        }
        .with_hint(hint));
    }
    let s = stem(image);
    if super::line_boundary_in(s).is_some() || s.trim() != s {
        return Err(Error::Image {
            path: crate::render::escape(&shown()),
            message:
                "the name has a line boundary or surrounding spaces, which a file list cannot hold"
                    .into(),
        });
    }
    Ok(s.to_string())
}

/// Every exported image's layout name, refusing two that differ only in
/// extension or case.
fn list_names(release: &Release, splits: &[Split]) -> Result<Vec<(Split, String)>> {
    let mut names = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for &split in splits {
        for image in &release.files(split).images {
            let n = list_name(release, split, image)?;
            if !seen.insert((split, n.to_lowercase())) {
                return Err(Error::Image {
                    path: release.display(&release.image_path(split, image)),
                    message: format!("a second image named {n}.jpg in the export (names differ only in extension or case)"),
                });
            }
            names.push((split, n));
        }
    }
    Ok(names)
}

/// Checks every name, creates `dir/<split>/` and plans each image at
/// `dir/<split>/<stem>.jpg`.
pub fn plan(release: &Release, dir: &Path, splits: &[Split]) -> Result<ImagePlan> {
    list_names(release, splits)?;
    for &s in splits {
        mkdir(&dir.join(s.name()))?;
    }
    ImagePlan::new(release, splits, |split, image| {
        Ok(dir
            .join(split.name())
            .join(format!("{}.jpg", list_name(release, split, image)?)))
    })
}

/// Writes the `.mat` files and file lists into `dir` (the images are placed
/// by [`plan`]'s plan).
pub fn write(
    release: &Release,
    dir: &Path,
    records: &[Record],
    splits: &[Split],
    negate: Negate,
    cancel: &crate::output::Cancel,
) -> Result<()> {
    let names: Vec<String> = records
        .iter()
        .map(|r| list_name(release, r.split, &r.image))
        .collect::<Result<_>>()?;
    let template = MatTemplate::new(&dir.join(".template.mat"))?;
    records.par_iter().zip(&names).try_for_each(|(r, n)| {
        if cancel.is_cancelled() {
            return Err(super::interrupted());
        }
        let bytes = template.bytes(&pose_para(r, negate), &pt2d(r))?;
        write_file(&dir.join(r.split.name()).join(format!("{n}.mat")), &bytes)
    })?;
    for &s in splits {
        let mut list = String::new();
        for (r, n) in records.iter().zip(&names) {
            if r.split == s {
                list.push_str(n);
                list.push('\n');
            }
        }
        write_file(&dir.join(format!("{}.txt", s.name())), list.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mat_file_reads_back() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.mat");
        let pose = [0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 0.0];
        let pts: Vec<f64> = (0..136).map(|i| i as f64 * 1.5).collect();
        write_mat(&p, &pose, &pts).unwrap();
        let (a, b) = read_mat(&p).unwrap();
        assert_eq!(a, pose);
        assert_eq!(b, pts);
        assert_eq!(&std::fs::read(&p).unwrap()[..10], b"MATLAB 5.0");
    }

    #[test]
    fn template_files_are_the_bytes_matrw_writes() {
        let d = tempfile::tempdir().unwrap();
        let scratch = d.path().join("t.mat");
        let t = MatTemplate::new(&scratch).unwrap();
        assert!(!scratch.exists(), "the template's file is removed");
        for k in 0..4 {
            let f = k as f64;
            // Integers, zeros and a negative zero too: a writer that stored
            // those as smaller types would differ from the template.
            let pose = [0.5 - f, -0.0, 100.0 * f, 0.0, 0.0, 0.0, 1e-300];
            let pts: Vec<f64> = (0..136).map(|i| (i as f64 - 60.0) * (f + 0.25)).collect();
            let direct = d.path().join(format!("{k}.mat"));
            write_mat(&direct, &pose, &pts).unwrap();
            let bytes = t.bytes(&pose, &pts).unwrap();
            // The same bytes but the header's text, which is fixed (matrw's holds the time).
            assert_eq!(&bytes[..116], &HEADER_TEXT[..], "record {k}");
            assert_eq!(
                bytes[116..],
                std::fs::read(&direct).unwrap()[116..],
                "record {k}"
            );
            let m = matrw::load_matfile_from_u8(&bytes).unwrap();
            assert_eq!(m["Pose_Para"].to_vec::<f64>().unwrap(), pose);
            assert_eq!(m["pt2d"].to_vec::<f64>().unwrap(), pts);
        }
        assert!(t.bytes(&[0.0; 7], &[1.0; 10]).is_err());
    }

    #[test]
    fn a_wrong_shape_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.mat");
        let e = write_mat(&p, &[0.0; 7], &[1.0; 10]).unwrap_err();
        assert!(
            e.to_string().contains("pt2d is [2, 5], expected [2, 68]"),
            "{e}"
        );
    }
}
