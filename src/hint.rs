//! What the user can change to get past a problem, in the library's terms.
//!
//! The library never names a command-line flag. Where a message would say which
//! setting fixes it ("raise it with …", "pass … to overwrite"), the library words
//! the advice around a typed [`Hint`] and asks the program it runs in how that
//! setting is spelled: the program installs a speller once ([`set_speller`]; the
//! `bengal-hp` CLI installs the one that knows its flags). Without one — a plain
//! library user — the advice is left out of the message, and an error that has
//! advice still carries its hint ([`crate::Error::hint`]) to match on.
//!
//! ```
//! use bengal_hp::hint::{Hint, Limit};
//! use bengal_hp::limits::Limits;
//!
//! let limits = Limits { max_image_pixels: 100, ..Limits::default() };
//! let e = limits.check_image_pixels("a.jpg", 20, 20).unwrap_err();
//! assert_eq!(e.hint(), Some(&Hint::RaiseLimit(Limit::ImagePixels)));
//! // No speller installed here: the message stops before the advice.
//! assert!(e.to_string().ends_with("more than the limit of 100"), "{e}");
//! ```

use std::sync::OnceLock;

use crate::pose::Axis;
use crate::vocab::{
    AngleUnit, BBoxFormat, Field, Format, InputForm, KeyRole, LandmarkUnits, PointSet, Split,
    Target,
};

/// One thing the user can change, typed; one variant per kind of advice.
#[derive(Debug, Clone, PartialEq)]
pub enum Hint {
    /// Overwrite (or write into) an output that exists.
    Force,
    /// Raise one of the resource bounds of [`crate::limits::Limits`].
    RaiseLimit(Limit),
    /// Name the annotation key that holds this role (for [`KeyRole::Unknown`] and
    /// [`KeyRole::Unreadable`]: a schema file naming every key).
    NameKey(KeyRole),
    /// Name every key in a schema file ([`crate::schema::SchemaOverrides::from_json`]).
    SchemaFile,
    /// Read the angles from these scalar keys (the keys for pitch, yaw and roll).
    AngleKeys {
        /// The key holding pitch.
        pitch: String,
        /// The key holding yaw.
        yaw: String,
        /// The key holding roll.
        roll: String,
    },
    /// Read a three-angle vector in this axis order.
    AngleOrder([Axis; 3]),
    /// Read the stored angles in this unit.
    AngleUnit(AngleUnit),
    /// Read the landmark and mesh coordinates in these units.
    LandmarkUnits(LandmarkUnits),
    /// Read the box in this layout.
    BBoxFormat(BBoxFormat),
    /// Name the metadata CSV column of `field`: one of `candidates` (none listed: any).
    NameColumn {
        /// The field.
        field: Field,
        /// The column names (or `#N` positions) it could be.
        candidates: Vec<String>,
    },
    /// Name the predictions column of an axis (`None`: the image column).
    PredColumn(Option<Axis>),
    /// Say which rotation form of a predictions file to score: one of these (none
    /// listed: any).
    PredInput(Vec<InputForm>),
    /// Read the predicted angles in this unit.
    PredUnit(AngleUnit),
    /// Convert predicted rotations with this family's code.
    PredFrame(crate::vocab::Frame),
    /// Read predicted matrices in this layout.
    PredLayout(crate::vocab::MatrixLayout),
    /// Read predicted quaternions in this order.
    PredQuatOrder(crate::vocab::QuatOrder),
    /// Score the nearer of a rotation's two Euler triples.
    NearestTriple,
    /// Read the angles of a labels file in this unit.
    LabelsUnit(AngleUnit),
    /// Score the labelled images that have a prediction and report the coverage.
    AllowMissing,
    /// Negate predicted angles when they are read.
    Negate,
    /// Pick one of these splits.
    Split(Vec<Split>),
    /// Derive the pose from this point set.
    Points(PointSet),
    /// The resolution of PNG figures.
    Dpi,
    /// The smallest side a shown image is scaled up to.
    Upscale,
    /// How many heads a grid shows.
    Grid,
    /// Decode every pixel of every image when verifying.
    Deep,
    /// Compare the copy with a manifest when verifying.
    Manifest,
    /// Write the report in this format.
    Format(Format),
    /// Write every changed head of a comparison into a file.
    ChangesFile,
    /// Export into one of these layouts.
    ExportTo(Vec<Target>),
}

/// One bound of [`crate::limits::Limits`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// [`crate::limits::Limits::max_entry_bytes`].
    EntryBytes,
    /// [`crate::limits::Limits::max_entries`].
    Entries,
    /// [`crate::limits::Limits::max_zip_ratio`].
    ZipRatio,
    /// [`crate::limits::Limits::max_inner_zip_bytes`].
    InnerZipBytes,
    /// [`crate::limits::Limits::max_image_pixels`].
    ImagePixels,
    /// [`crate::limits::Limits::max_csv_field_bytes`].
    CsvField,
    /// [`crate::limits::Limits::max_csv_rows`].
    CsvRows,
    /// [`crate::limits::Limits::max_decode_bytes`].
    DecodeBytes,
    /// [`crate::limits::Limits::max_inflate_bytes`].
    InflateBytes,
}

/// How a program spells a hint: the setting (and value) that does it, in its words.
pub type Speller = fn(&Hint) -> String;

static SPELLER: OnceLock<Speller> = OnceLock::new();

/// Installs the speller every message asks from now on; the first one installed
/// stays (false when one already was).
pub fn set_speller(speller: Speller) -> bool {
    SPELLER.set(speller).is_ok()
}

/// The installed speller's words for `hint`; `None` without a speller.
pub fn spell(hint: &Hint) -> Option<String> {
    SPELLER.get().map(|s| s(hint))
}

/// Advice worded around one or more hints: `words`, given the speller, makes the
/// whole clause (punctuation included); without a speller it is left out (empty).
pub fn advice(words: impl FnOnce(&dyn Fn(&Hint) -> String) -> String) -> String {
    match SPELLER.get() {
        Some(s) => words(&|h| s(h)),
        None => String::new(),
    }
}

impl Hint {
    /// The installed speller's words for this hint; `None` without a speller.
    pub fn spelled(&self) -> Option<String> {
        spell(self)
    }

    /// `before`, the hint spelled, `after`; empty without a speller.
    pub fn clause(&self, before: &str, after: &str) -> String {
        self.spelled()
            .map(|s| format!("{before}{s}{after}"))
            .unwrap_or_default()
    }

    /// The hint spelled, or `fallback` (the library's name for the setting)
    /// without a speller: for a message whose subject is the setting itself.
    pub fn spelled_or(&self, fallback: &str) -> String {
        self.spelled().unwrap_or_else(|| fallback.to_string())
    }
}

/// The advice naming where the angles are: `before`, the key of a three-angle vector
/// or the three scalar keys, spelled, then `after`; empty without a speller. Its
/// hint is `NameKey(KeyRole::AngleVector)`.
pub fn angle_keys_clause(before: &str, after: &str) -> String {
    advice(|s| {
        format!(
            "{before}{} or {}/{}/{}{after}",
            s(&Hint::NameKey(KeyRole::AngleVector)),
            s(&Hint::NameKey(KeyRole::Pitch)),
            s(&Hint::NameKey(KeyRole::Yaw)),
            s(&Hint::NameKey(KeyRole::Roll))
        )
    })
}
