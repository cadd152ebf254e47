//! The labels of a release, for [`super::evaluate`].

use rayon::prelude::*;

use super::Label;
use crate::error::{Error, Result};
use crate::release::link::SourceIndex;
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::Split;

/// Every head image of both splits with its stored pose, and its uploader
/// through the metadata (see [`crate::release::link`]), train first, in file-name order.
///
/// Detects the schema first ([`Release::detect_schema`]). A head image without an
/// annotation, an annotation that cannot be read, one without a pose, or a
/// metadata CSV that cannot be parsed is an error naming the file; so are a split
/// with no head images and labels that look like radians while no angle unit was
/// named (see [`crate::commands::verify::plausible`]).
pub fn labels_from_release(release: &Release) -> Result<Vec<Label>> {
    let schema = release.detect_schema()?;
    labels_from_release_with(release, &schema)
}

/// [`labels_from_release`] under a given schema.
pub fn labels_from_release_with(release: &Release, schema: &Schema) -> Result<Vec<Label>> {
    let recs = [
        release.metadata(Split::Train)?.records,
        release.metadata(Split::Test)?.records,
    ];
    let index = SourceIndex::new(&recs);
    let work: Vec<(Split, &str)> = release.images().collect();
    for split in Split::ALL {
        if release.files(split).images.is_empty() {
            return Err(crate::error::EvalError::NoImages {
                location: release.location().to_string(),
                split: split.to_string(),
                images: crate::release::layout::images_dir(split).to_string(),
                annotations: crate::release::layout::npz_dir(split).to_string(),
            }
            .into());
        }
    }
    // Labels in radians read as degrees would score every model wrongly: refused.
    if let Some(f) = crate::commands::verify::plausible::release_findings(release, schema)
        .into_iter()
        .find(|f| f.id == "angle_unit")
    {
        return Err(Error::Refused {
            kind: crate::error::Refusal::Misread,
            message: String::new(),
        }
        .with_text(
            crate::error::hint::Text::new(format!(
                "{}: the labels look misread: ",
                release.location()
            ))
            .append(f.text),
        ));
    }
    work.par_iter()
        .map(|&(split, image)| {
            let sample = release.sample(split, image, schema)?;
            let pose = sample.annotation.pose.ok_or_else(|| Error::Npz {
                path: release.display(&release.npz_path(split, &sample.npz)),
                message: "no pose (pitch, yaw, roll) in the annotation; eval needs one per image"
                    .into(),
            })?;
            Ok(Label {
                image: image.to_string(),
                split,
                pose,
                uploader: index
                    .record_of(image)
                    .and_then(|r| r.uploader().map(str::to_string)),
            })
        })
        .collect()
}
