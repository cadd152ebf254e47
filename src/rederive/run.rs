//! Re-deriving every sample of a release: one npz read and one image-header read per
//! sample, in parallel, nothing kept but the per-sample [`RederiveRow`].

use rayon::prelude::*;

use super::options::RederiveOptions;
use super::RederiveRow;
use crate::annotation::{
    angles_in_degrees, points_from_arrays, pose_from_arrays, scale_normalised,
};
use crate::error::{Error, Result};
use crate::names::stem;
use crate::pnp::{derive_from_annotation, Derivation, DeriveOptions, PointSet};
use crate::release::Release;
use crate::sample::{Annotation, Split};
use crate::schema::{point_shape, Schema, LANDMARK_COUNTS, MESH_COUNTS};

/// The schema `rederive` reads with: [`Release::detect_schema`] (every annotation
/// file's key set, the release's overrides). The face box is not needed and dropped;
/// the mesh key is kept only for `PointSet::Mesh`, which fails here when no file stores
/// a mesh. A mesh in only some files is read where present; the others fail with
/// "no mesh in this file".
pub fn rederive_schema(release: &Release, points: PointSet) -> Result<Schema> {
    let mut schema = release.detect_schema()?;
    schema.bbox = None;
    match points {
        PointSet::Landmarks => {
            schema.mesh = None;
            schema.mesh_files = None;
        }
        PointSet::Mesh if schema.mesh.is_none() => {
            return Err(Error::Invalid(format!(
                "{}: --points mesh, but the annotation files store no 478/468-point mesh \
                 (name its key with --mesh-key, or use --points landmarks)",
                release.location()
            )))
        }
        PointSet::Mesh => {}
    }
    Ok(schema)
}

/// The samples `rederive` visits: every image of both splits, train first, in file-name
/// order.
pub fn rederive_samples(release: &Release) -> Vec<(Split, &str)> {
    release.images().collect()
}

/// Whether a row's failure reason says its annotation is missing or unreadable (no
/// `.npz`, an npz that cannot be read, landmarks missing or misshapen), as opposed to
/// the pipeline failing on what was read or the image.
pub fn is_annotation_failure(reason: &str) -> bool {
    ["missing annotation", "unreadable npz", "missing landmarks"]
        .iter()
        .any(|p| reason.starts_with(p))
}

/// Reads the annotation of one image: `Err` is the failure reason for the row.
fn read_annotation(
    release: &Release,
    split: Split,
    image: &str,
    schema: &Schema,
    points: PointSet,
) -> std::result::Result<Annotation, String> {
    let npz = release
        .npz_for(split, image)
        .ok_or_else(|| format!("missing annotation: no {}.npz", stem(image)))?;
    let arrays = release
        .npz_arrays(split, npz)
        .map_err(|e| format!("unreadable npz: {e}"))?;
    let key = match points {
        PointSet::Landmarks => Some(&schema.landmarks),
        PointSet::Mesh => schema.mesh.as_ref(),
    };
    let counts = match points {
        PointSet::Landmarks => LANDMARK_COUNTS,
        PointSet::Mesh => MESH_COUNTS,
    };
    if let Some(key) = key {
        let Some(a) = arrays.iter().find(|a| &a.name == key) else {
            return Err(match points {
                PointSet::Mesh => "no mesh in this file".to_string(),
                PointSet::Landmarks => format!("missing landmarks: no {key:?} array"),
            });
        };
        if point_shape(&a.squeezed_shape(), counts).is_none() {
            return Err(format!(
                "missing landmarks: {key:?} has shape {:?}, expected ({}, 2) or ({}, 3)",
                a.shape, counts[0], counts[0]
            ));
        }
    }
    let display = release.display(&release.npz_path(split, npz));
    let unreadable = |e: Error| format!("unreadable npz: {e}");
    let mut ann = Annotation::default();
    match (points, key) {
        (PointSet::Landmarks, Some(key)) => {
            ann.landmarks =
                points_from_arrays(&display, &arrays, key, counts).map_err(unreadable)?
        }
        (PointSet::Mesh, Some(key)) => {
            ann.mesh = Some(points_from_arrays(&display, &arrays, key, counts).map_err(unreadable)?)
        }
        (_, None) => {}
    }
    if let Some(src) = &schema.angles {
        let stored = pose_from_arrays(&display, &arrays, src).map_err(unreadable)?;
        ann.pose = Some(angles_in_degrees(stored, schema.angle_unit));
    }
    Ok(ann)
}

fn solve(
    ann: &Annotation,
    points: PointSet,
    (w, h): (u32, u32),
    opts: &DeriveOptions,
) -> std::result::Result<Derivation, String> {
    derive_from_annotation(ann, points, w, h, opts).map_err(|e| e.to_string())
}

/// One sample's row.
pub fn rederive_one(
    release: &Release,
    split: Split,
    image: &str,
    schema: &Schema,
    opts: &RederiveOptions,
) -> RederiveRow {
    let robust_opts = opts.robust();
    let fail = |reason: String| RederiveRow {
        split,
        image: image.to_string(),
        stored: None,
        result: Err(reason.clone()),
        robust: robust_opts.map(|_| Err(reason)),
    };
    let ann = match read_annotation(release, split, image, schema, opts.points) {
        Ok(a) => a,
        Err(reason) => return fail(reason),
    };
    let size = match release.image_size(split, image) {
        Ok(s) => s,
        Err(e) => {
            return RederiveRow {
                stored: ann.pose,
                ..fail(format!("unreadable image: {e}"))
            }
        }
    };
    let mut ann = ann;
    if schema.landmark_units == Some(crate::schema::LandmarkUnits::Normalized) {
        scale_normalised(&mut ann, size);
    }
    RederiveRow {
        split,
        image: image.to_string(),
        stored: ann.pose,
        result: solve(&ann, opts.points, size, &opts.faithful()),
        robust: robust_opts.map(|o| solve(&ann, opts.points, size, &o)),
    }
}

/// Re-derives every sample of the release (both splits, in parallel): the schema is
/// detected once ([`rederive_schema`]); per image the npz is read once and the image
/// size comes from its header only; images are never decoded or kept. Rows come back
/// in [`rederive_samples`] order. `progress` is told the number of samples and
/// counts each finished (from worker threads).
///
/// A per-sample problem (missing or unreadable files, degenerate points, missing
/// landmarks) is that row's failure, not an error; the errors are a release with no
/// readable annotation file, a schema that cannot be detected, and `--points mesh` on a
/// release without a mesh (a mesh in some files only is read where present).
pub fn rederive_release(
    release: &Release,
    opts: &RederiveOptions,
    progress: &dyn crate::progress::Progress,
) -> Result<Vec<RederiveRow>> {
    let schema = rederive_schema(release, opts.points)?;
    let samples = rederive_samples(release);
    progress.total(samples.len() as u64);
    Ok(samples
        .par_iter()
        .map(|&(split, image)| {
            let row = rederive_one(release, split, image, &schema, opts);
            progress.inc(1);
            row
        })
        .collect())
}
