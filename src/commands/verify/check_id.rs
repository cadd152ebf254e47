//! The checks `verify` runs, by id: one enum the report's order, the ids' spelling
//! and their count derive from. A new check is a variant here and its function.

use serde::Serialize;

/// A check of `verify`, named by its stable id (`counts.head_images`), in the report's
/// order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum CheckId {
    /// `layout`.
    #[serde(rename = "layout")]
    Layout,
    /// `counts.head_images`.
    #[serde(rename = "counts.head_images")]
    HeadImages,
    /// `counts.source_images`.
    #[serde(rename = "counts.source_images")]
    SourceImages,
    /// `counts.uploaders`.
    #[serde(rename = "counts.uploaders")]
    Uploaders,
    /// `pairing`.
    #[serde(rename = "pairing")]
    Pairing,
    /// `uploaders.disjoint`.
    #[serde(rename = "uploaders.disjoint")]
    UploadersDisjoint,
    /// `sources.disjoint`.
    #[serde(rename = "sources.disjoint")]
    SourcesDisjoint,
    /// `split.greedy`.
    #[serde(rename = "split.greedy")]
    GreedySplit,
    /// `links.head_to_source`.
    #[serde(rename = "links.head_to_source")]
    HeadToSource,
    /// `annotations.schema`.
    #[serde(rename = "annotations.schema")]
    Schema,
    /// `annotations.finite`.
    #[serde(rename = "annotations.finite")]
    Finite,
    /// `annotations.ranges`.
    #[serde(rename = "annotations.ranges")]
    Ranges,
    /// `annotations.plausible`.
    #[serde(rename = "annotations.plausible")]
    Plausible,
    /// `images.decode`.
    #[serde(rename = "images.decode")]
    Decode,
    /// `images.duplicates`.
    #[serde(rename = "images.duplicates")]
    Duplicates,
    /// `metadata.licenses`.
    #[serde(rename = "metadata.licenses")]
    Licenses,
    /// `files.manifest`.
    #[serde(rename = "files.manifest")]
    Manifest,
}

impl CheckId {
    /// Every check, in report order.
    pub const ALL: &'static [CheckId] = &[
        CheckId::Layout,
        CheckId::HeadImages,
        CheckId::SourceImages,
        CheckId::Uploaders,
        CheckId::Pairing,
        CheckId::UploadersDisjoint,
        CheckId::SourcesDisjoint,
        CheckId::GreedySplit,
        CheckId::HeadToSource,
        CheckId::Schema,
        CheckId::Finite,
        CheckId::Ranges,
        CheckId::Plausible,
        CheckId::Decode,
        CheckId::Duplicates,
        CheckId::Licenses,
        CheckId::Manifest,
    ];

    /// The stable id (`counts.head_images`).
    pub fn name(self) -> &'static str {
        match self {
            CheckId::Layout => "layout",
            CheckId::HeadImages => "counts.head_images",
            CheckId::SourceImages => "counts.source_images",
            CheckId::Uploaders => "counts.uploaders",
            CheckId::Pairing => "pairing",
            CheckId::UploadersDisjoint => "uploaders.disjoint",
            CheckId::SourcesDisjoint => "sources.disjoint",
            CheckId::GreedySplit => "split.greedy",
            CheckId::HeadToSource => "links.head_to_source",
            CheckId::Schema => "annotations.schema",
            CheckId::Finite => "annotations.finite",
            CheckId::Ranges => "annotations.ranges",
            CheckId::Plausible => "annotations.plausible",
            CheckId::Decode => "images.decode",
            CheckId::Duplicates => "images.duplicates",
            CheckId::Licenses => "metadata.licenses",
            CheckId::Manifest => "files.manifest",
        }
    }
}

impl std::fmt::Display for CheckId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl PartialEq<&str> for CheckId {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_unique_and_serialise_as_their_names() {
        let mut seen = std::collections::HashSet::new();
        for &c in CheckId::ALL {
            assert!(seen.insert(c.name()), "{c} twice");
            assert_eq!(
                serde_json::to_string(&c).unwrap(),
                format!("\"{}\"", c.name())
            );
        }
    }
}
