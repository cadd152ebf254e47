//! `--to 300w-lp`: the layout the 300W-LP / AFLW2000 loaders of Hopenet,
//! 6DRepNet, WHENet and TokenHPE read:
//!
//! ```text
//! DIR/train.txt            one name per line, no extension: train/Foo_0
//! DIR/train/Foo_0.jpg
//! DIR/train/Foo_0.mat      Pose_Para (1 × 7 double: pitch, yaw, roll in radians, then
//!                          four zeros), pt2d (2 × 68 double: row 1 x, row 2 y, pixels)
//! DIR/test.txt, DIR/test/...
//! ```
//!
//! so that `--data_dir DIR --filename_list DIR/train.txt` feeds them unchanged.
//! The `.mat` files are MATLAB level-5 MAT-files (what SciPy's `loadmat` and
//! MATLAB's `load` read; `matrw` calls the uncompressed form "v7"), written with
//! the `matrw` crate and read back with it before the export counts as done.
//! The angles' signs match this release's (see docs/conventions.md); `--negate`
//! flips named axes for code that expects otherwise.

use std::path::Path;

use matrw::{MatFile, MatVariable, MatlabType, NumericArray};
use rayon::prelude::*;

use super::{mkdir, place_images, write_file, Negate, Placed, Record};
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

/// Writes one `.mat` file and reads it back: `matrw` reports no write error
/// itself, so the values read back must be the ones written.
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

/// The name a record gets in the layout (`<split>/<stem>`), refusing an image
/// that is not a JPEG by name (the loaders append `.jpg`) or a stem that would
/// break the one-name-per-line list.
fn list_name(release: &Release, r: &Record) -> Result<String> {
    let shown = || release.display(&r.image_path);
    if !has_extension(&r.image, &["jpg", "jpeg"]) {
        return Err(Error::Image {
            path: shown(),
            message:
                "not a .jpg: the 300W-LP loaders open <name>.jpg (use --to imagefolder or table)"
                    .into(),
        });
    }
    let s = stem(&r.image);
    if s.contains(['\n', '\r']) || s.trim() != s {
        return Err(Error::Image {
            path: shown(),
            message:
                "the name has a line break or surrounding spaces, which a file list cannot hold"
                    .into(),
        });
    }
    Ok(format!("{}/{s}", r.split.name()))
}

/// Writes the images, `.mat` files and file lists into `dir`.
pub fn write(
    release: &Release,
    dir: &Path,
    records: &[Record],
    splits: &[Split],
    negate: Negate,
    progress: &dyn crate::progress::Progress,
) -> Result<Placed> {
    let names: Vec<String> = records
        .iter()
        .map(|r| list_name(release, r))
        .collect::<Result<_>>()?;
    let mut seen = std::collections::HashSet::new();
    for (r, n) in records.iter().zip(&names) {
        if !seen.insert(n.to_lowercase()) {
            return Err(Error::Image {
                path: release.display(&r.image_path),
                message: format!("a second image named {n}.jpg in the export (names differ only in extension or case)"),
            });
        }
    }
    for &s in splits {
        mkdir(&dir.join(s.name()))?;
    }
    records.par_iter().zip(&names).try_for_each(|(r, n)| {
        write_mat(
            &dir.join(format!("{n}.mat")),
            &pose_para(r, negate),
            &pt2d(r),
        )
    })?;
    let by_name: std::collections::HashMap<&str, &str> = records
        .iter()
        .zip(&names)
        .map(|(r, n)| (r.image_path.as_str(), n.as_str()))
        .collect();
    let placed = place_images(
        release,
        records,
        |r| dir.join(format!("{}.jpg", by_name[r.image_path.as_str()])),
        progress,
    )?;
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
    Ok(placed)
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
