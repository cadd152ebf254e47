//! The expected figures a release is verified against.

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, Result};
use crate::sample::Split;

/// A figure per split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerSplit {
    /// Train.
    pub train: usize,
    /// Test.
    pub test: usize,
}

impl PerSplit {
    /// The figure of one split.
    pub fn get(&self, split: Split) -> usize {
        match split {
            Split::Train => self.train,
            Split::Test => self.test,
        }
    }
    /// Both splits together.
    pub fn total(&self) -> usize {
        self.train + self.test
    }
}

/// Expected counts and the split rule's fraction (the `--expect FILE` format).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Shown in reports.
    pub name: String,
    /// Head images (= annotation files) per split.
    pub head_images: PerSplit,
    /// Source images (CSV rows) per split.
    pub source_images: PerSplit,
    /// Distinct uploaders per split.
    pub uploaders: PerSplit,
    /// The greedy rule's train share of source images.
    pub train_fraction: f64,
}

impl Profile {
    /// The paper's Table 1: 10,494 / 2,400 heads, 2,876 / 715 sources, 21 / 275 uploaders, 80%.
    pub fn paper() -> Self {
        Profile {
            name: "paper".into(),
            head_images: PerSplit {
                train: 10_494,
                test: 2_400,
            },
            source_images: PerSplit {
                train: 2_876,
                test: 715,
            },
            uploaders: PerSplit {
                train: 21,
                test: 275,
            },
            train_fraction: 0.8,
        }
    }

    /// Parses a profile file's JSON text; `path` names it in errors.
    pub fn from_json(path: &str, text: &str) -> Result<Self> {
        let p: Profile = serde_json::from_str(text).map_err(|source| ConfigError::Profile {
            path: path.to_string(),
            source,
        })?;
        if !(p.train_fraction > 0.0 && p.train_fraction < 1.0) {
            return Err(ConfigError::TrainFraction {
                path: path.to_string(),
                got: p.train_fraction,
            }
            .into());
        }
        Ok(p)
    }
}
