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
//! MATLAB's `load` read), written by [`super::mat5`] with a fixed header text
//! (no date), so two exports are byte-identical; the first file of each export
//! is read back with the `matrw` crate, and its bytes are the ones `matrw`
//! writes but for the header's text (a unit test).
//! The angles' signs match this release's (see docs/conventions.md); `--negate`
//! flips named axes for code that expects otherwise.

use std::path::Path;

use rayon::prelude::*;

use super::{mat5, mkdir, write_file, ImagePlan, Negate, Record};
use crate::error::{Error, Result};
use crate::release::Release;
use crate::sample::Split;
use crate::vocab::names::{has_extension, stem};

/// `Pose_Para` of a record: pitch, yaw, roll in radians (degrees ×
/// π/180, `f64::to_radians`), after `negate`, then four zeros (the translation
/// and scale 300W-LP stores; unused by the training code).
pub(crate) fn pose_para(r: &Record, negate: Negate) -> [f64; 7] {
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

/// The 116 bytes of text every exported `.mat` file starts with (MATLAB pads
/// its own with spaces): no date, no machine, so the files are reproducible.
pub(crate) const HEADER_TEXT: &str = "MATLAB 5.0 MAT-file, written by bengal-hp export";

/// The number of `pt2d` values: 2 × 68.
const PT2D_LEN: usize = 136;

/// The `.mat` file of one record: `Pose_Para` (1 × 7) and `pt2d` (2 × 68,
/// column-major), written by [`super::mat5`].
pub(crate) fn mat_bytes(pose: &[f64; 7], pt2d: &[f64]) -> Result<Vec<u8>> {
    if pt2d.len() != PT2D_LEN {
        return Err(crate::error::ExportError::Points {
            len: pt2d.len(),
            expected: PT2D_LEN,
        }
        .into());
    }
    Ok(mat5::file(
        HEADER_TEXT,
        &[
            mat5::Matrix {
                name: "Pose_Para",
                rows: 1,
                cols: 7,
                values: pose,
            },
            mat5::Matrix {
                name: "pt2d",
                rows: 2,
                cols: PT2D_LEN / 2,
                values: pt2d,
            },
        ],
    ))
}

/// Reads `bytes` back with `matrw` (another implementation of the format) and
/// checks they hold `pose` and `pt2d`: done for the first file of each export.
fn check_reads_back(path: &Path, bytes: &[u8], pose: &[f64; 7], pt2d: &[f64]) -> Result<()> {
    let (p, l) = mat_values(path, bytes)?;
    if p.as_slice() != pose.as_slice() || l != pt2d {
        return Err(Error::Output {
            path: path.display().to_string(),
            message: "the .mat values read back differ from those written".into(),
        });
    }
    Ok(())
}

/// Reads `Pose_Para` (7 values) and `pt2d` (column-major) from a `.mat` file
/// with `matrw`, checking their shapes (1 × 7 and 2 × 68).
pub fn read_mat(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path.display(), e))?;
    mat_values(path, &bytes)
}

/// [`read_mat`] of bytes already read (`path` names them in errors).
fn mat_values(path: &Path, bytes: &[u8]) -> Result<(Vec<f64>, Vec<f64>)> {
    let shown = path.display().to_string();
    let fail = |message: String| Error::Output {
        path: shown.clone(),
        message,
    };
    let m = matrw::load_matfile_from_u8(bytes).map_err(|e| fail(format!("reading: {e}")))?;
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
        let hint = crate::error::hint::Hint::ExportTo(vec![
            super::Target::ImageFolder,
            super::Target::Table(super::TableFormat::Csv),
        ]);
        let text = crate::error::hint::Text::new("not a .jpg: the 300W-LP loaders open <name>.jpg")
            .clause(" (use ", hint.clone(), ")");
        return Err(Error::Image {
            path: shown(),
            message: String::new(),
        }
        .advised(hint, text));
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
    let checked = std::sync::Once::new();
    records.par_iter().zip(&names).try_for_each(|(r, n)| {
        if cancel.is_cancelled() {
            return Err(super::interrupted());
        }
        let (pose, pts) = (pose_para(r, negate), pt2d(r));
        let bytes = mat_bytes(&pose, &pts)?;
        let path = dir.join(r.split.name()).join(format!("{n}.mat"));
        let mut check = Ok(());
        checked.call_once(|| check = check_reads_back(&path, &bytes, &pose, &pts));
        check?;
        write_file(&path, &bytes)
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
    use matrw::{MatFile, MatVariable, MatlabType, NumericArray};

    #[test]
    fn a_mat_file_reads_back() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.mat");
        let pose = [0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 0.0];
        let pts: Vec<f64> = (0..136).map(|i| i as f64 * 1.5).collect();
        std::fs::write(&p, mat_bytes(&pose, &pts).unwrap()).unwrap();
        let (a, b) = read_mat(&p).unwrap();
        assert_eq!(a, pose);
        assert_eq!(b, pts);
        assert_eq!(&std::fs::read(&p).unwrap()[..10], b"MATLAB 5.0");
    }

    fn numeric(dim: Vec<usize>, v: Vec<f64>) -> MatVariable {
        MatVariable::NumericArray(NumericArray::new(dim, MatlabType::from(v), None).unwrap())
    }

    #[test]
    fn the_bytes_are_those_matrw_writes_but_the_header_text() {
        let d = tempfile::tempdir().unwrap();
        for k in 0..4 {
            let f = k as f64;
            // Integers, zeros and a negative zero too: a writer that stored
            // those as smaller types would differ.
            let pose = [0.5 - f, -0.0, 100.0 * f, 0.0, 0.0, 0.0, 1e-300];
            let pts: Vec<f64> = (0..136).map(|i| (i as f64 - 60.0) * (f + 0.25)).collect();
            let direct = d.path().join(format!("{k}.mat"));
            let mut m = MatFile::new();
            m.insert("Pose_Para", numeric(vec![1, 7], pose.to_vec()));
            m.insert("pt2d", numeric(vec![2, 68], pts.clone()));
            matrw::save_matfile_v7(direct.to_str().unwrap(), m, false).unwrap();
            let ours = mat_bytes(&pose, &pts).unwrap();
            let theirs = std::fs::read(&direct).unwrap();
            // matrw's header text holds the time of writing; ours is fixed.
            assert!(theirs.starts_with(b"MATLAB 5.0 MAT-file"));
            assert!(ours.starts_with(HEADER_TEXT.as_bytes()));
            assert!(ours[HEADER_TEXT.len()..116].iter().all(|&b| b == b' '));
            assert_eq!(ours[116..], theirs[116..], "record {k}");
        }
    }

    #[test]
    fn a_wrong_shape_is_refused() {
        let e = mat_bytes(&[0.0; 7], &[1.0; 10]).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Export(crate::error::ExportError::Points {
                    len: 10,
                    expected: 136
                })
            ),
            "{e:?}"
        );
    }
}
