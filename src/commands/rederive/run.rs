//! Re-deriving every sample of a release: one npz read and one image-header read per
//! sample, in parallel, nothing kept but the per-sample [`RederiveRow`].

use rayon::prelude::*;

use super::options::RederiveOptions;
use super::{best_convention, summarize, Convention, RederiveReport, RederiveRow};
use crate::pnp::{derive_from_annotation, Derivation, DeriveOptions, PointSet};
use crate::release::annotation::annotation_from_arrays_for;
use crate::release::npz::NpyArray;
use crate::release::schema::{
    point_shape, KeyRole, MeshNeed, Schema, SchemaNeeds, LANDMARK_COUNTS, MESH_COUNTS,
};
use crate::release::Release;
use crate::sample::{Annotation, SampleError, Split};
use crate::vocab::names::stem;

/// What `rederive` reads ([`Release::detect_schema_for`]): no face box; the mesh only
/// for `PointSet::Mesh`, where it is required (a mesh in only some files is read where
/// present; the others fail with "no mesh in this file").
pub fn schema_needs(points: PointSet) -> SchemaNeeds {
    SchemaNeeds {
        bbox: false,
        mesh: match points {
            PointSet::Landmarks => MeshNeed::Ignore,
            PointSet::Mesh => MeshNeed::Required,
        },
    }
}

/// The samples `rederive` visits: every image of both splits, train first, in file-name
/// order.
pub fn rederive_samples(release: &Release) -> Vec<(Split, &str)> {
    release.images().collect()
}

/// The arrays of one image's annotation file (only the schema's keys decoded, as every
/// command reads them), checked for the points the pipeline uses.
fn read_arrays(
    release: &Release,
    split: Split,
    image: &str,
    schema: &Schema,
    points: PointSet,
) -> Result<(String, Vec<NpyArray>), SampleError> {
    let npz = release
        .npz_for(split, image)
        .ok_or_else(|| SampleError::MissingAnnotation {
            stem: stem(image).to_string(),
        })?;
    let arrays = release
        .npz_arrays_for(split, npz, schema)
        .map_err(SampleError::npz)?;
    let (key, counts) = match points {
        PointSet::Landmarks => (
            Some(schema.key_in(&arrays, KeyRole::Landmarks, &schema.landmarks)),
            LANDMARK_COUNTS,
        ),
        PointSet::Mesh => (
            schema
                .mesh
                .as_deref()
                .map(|k| schema.key_in(&arrays, KeyRole::Mesh, k)),
            MESH_COUNTS,
        ),
    };
    if let Some(key) = key {
        let Some(a) = arrays.iter().find(|a| a.name == key) else {
            return Err(match points {
                PointSet::Mesh => SampleError::NoMesh,
                PointSet::Landmarks => SampleError::MissingLandmarks(format!("no {key:?} array")),
            });
        };
        if point_shape(&a.squeezed_shape(), counts).is_none() {
            return Err(SampleError::MissingLandmarks(format!(
                "{key:?} has shape {:?}, expected ({}, 2) or ({}, 3)",
                a.shape, counts[0], counts[0]
            )));
        }
    }
    Ok((release.display(&release.npz_path(split, npz)), arrays))
}

fn solve(
    ann: &Annotation,
    points: PointSet,
    (w, h): (u32, u32),
    opts: &DeriveOptions,
) -> Result<Derivation, SampleError> {
    Ok(derive_from_annotation(ann, points, w, h, opts)?)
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
    let fail = |reason: SampleError| RederiveRow {
        split,
        image: image.to_string(),
        stored: None,
        result: Err(reason.clone()),
        robust: robust_opts.map(|_| Err(reason)),
    };
    let (display, arrays) = match read_arrays(release, split, image, schema, opts.points) {
        Ok(a) => a,
        Err(reason) => return fail(reason),
    };
    // The image size (header only) places the camera and scales normalised landmarks.
    let size = release.image_size(split, image);
    let size_free;
    let read_with = match size {
        Ok(_) => schema,
        // Without a size the stored angles are still reported beside the failure.
        Err(_) => {
            size_free = Schema {
                landmark_units: None,
                ..schema.clone()
            };
            &size_free
        }
    };
    let ann = match annotation_from_arrays_for(
        &display,
        &arrays,
        read_with,
        size.as_ref().ok().copied(),
        opts.points,
    ) {
        Ok(a) => a,
        Err(e) => return fail(SampleError::npz(e)),
    };
    let size = match size {
        Ok(s) => s,
        Err(e) => {
            return RederiveRow {
                stored: ann.pose,
                ..fail(SampleError::image(e))
            }
        }
    };
    RederiveRow {
        split,
        image: image.to_string(),
        stored: ann.pose,
        result: solve(&ann, opts.points, size, &opts.faithful()),
        robust: robust_opts.map(|o| solve(&ann, opts.points, size, &o)),
    }
}

/// Re-derives every sample of the release: detects the schema
/// ([`Release::detect_schema_for`] with [`schema_needs`]) and runs [`rederive_rows`].
/// The errors are a release with no readable annotation file, a schema that cannot be
/// detected, and `--points mesh` on a release without a mesh.
pub fn rederive_release(
    release: &Release,
    opts: &RederiveOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> crate::Result<Vec<RederiveRow>> {
    let schema = release.detect_schema_for(schema_needs(opts.points))?;
    Ok(rederive_rows(release, &schema, opts, progress))
}

/// Re-derives every sample of the release (both splits, in parallel) under `schema`;
/// per image the npz is read once (only the schema's keys decoded) and the image size
/// comes from its header only; images are never decoded or kept. Rows come back in
/// [`rederive_samples`] order. `progress` is told the number of samples and counts
/// each finished (from worker threads).
///
/// A per-sample problem (missing or unreadable files, degenerate points, missing
/// landmarks) is that row's [`SampleError`], not an error of the run.
pub fn rederive_rows(
    release: &Release,
    schema: &Schema,
    opts: &RederiveOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Vec<RederiveRow> {
    let samples = rederive_samples(release);
    progress.total(samples.len() as u64);
    samples
        .par_iter()
        .map(|&(split, image)| {
            // Stopped (progress.stopped()): the rest is skipped, the rows incomplete.
            (!progress.stopped()).then(|| {
                let row = rederive_one(release, split, image, schema, opts);
                progress.inc(1);
                row
            })
        })
        .while_some()
        .collect()
}

/// How `rederive` compares the stored angles with the derived ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareOptions {
    /// Degrees: a sample agrees when all three axes are within this.
    pub tolerance_deg: f64,
    /// How many of the worst-agreeing samples to list.
    pub worst: usize,
    /// Try every candidate convention ([`Convention::candidates`]) and report the
    /// best ([`best_convention`]); otherwise the paper's with the options' fix.
    pub auto_convention: bool,
}

/// What `rederive` found: the rows, the convention they were compared under, and
/// the report, which holds the release's plausibility findings (`warnings`).
#[derive(Debug, Clone)]
pub struct Rederived {
    /// One row per sample, in [`rederive_samples`] order.
    pub rows: Vec<RederiveRow>,
    /// The convention of the report (and of the `--out` table).
    pub convention: Convention,
    /// The summary, with its `warnings`.
    pub report: RederiveReport,
}

/// `rederive` of a release under `schema`: [`rederive_rows`], the summary under
/// the paper's convention or the best one ([`CompareOptions::auto_convention`]), and
/// the plausibility findings ([`crate::commands::verify::plausible::release_findings`]) in the
/// report's `warnings`.
pub fn rederive_report(
    release: &Release,
    schema: &Schema,
    opts: &RederiveOptions,
    compare: &CompareOptions,
    progress: &dyn crate::vocab::progress::Progress,
) -> Rederived {
    let rows = rederive_rows(release, schema, opts, progress);
    let (tolerance, worst) = (compare.tolerance_deg, compare.worst);
    let (convention, mut report) = if compare.auto_convention {
        best_convention(&rows, tolerance, worst, &Convention::candidates())
    } else {
        let c = Convention::with_fix(opts.fix());
        (c, summarize(&rows, tolerance, worst, &c))
    };
    report.warnings = crate::commands::verify::plausible::release_findings(release, schema);
    Rederived {
        rows,
        convention,
        report,
    }
}
