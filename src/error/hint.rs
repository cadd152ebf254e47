//! What the user can change to get past a problem, in the library's terms.
//!
//! The library never names a command-line flag, and it holds no speller: advice is
//! data. A [`Hint`] is one setting that fixes something; a [`Text`] is a message
//! with advice in it (plain words, and clauses of words and hints). Shown as it is
//! ([`std::fmt::Display`]) a `Text` leaves its advice out; the program the library
//! runs in spells it when it prints ([`Text::spell`] with its [`Speller`]: the
//! `bengal-hp` CLI's flags, the Python binding's keyword arguments).
//!
//! An error with advice carries its hint ([`crate::Error::hint`], to match on) and
//! its text ([`crate::Error::spelled`] prints it with the advice); a report whose
//! text advises something implements [`Spell`], which the program calls before it
//! renders the report (its findings' `fix`, its messages and notes).
//!
//! ```
//! use bengal_hp::error::hint::{Hint, Limit};
//! use bengal_hp::release::limits::Limits;
//!
//! let limits = Limits { max_image_pixels: 100, ..Limits::default() };
//! let e = limits.check_image_pixels("a.jpg", 20, 20).unwrap_err();
//! assert_eq!(e.hint(), Some(&Hint::RaiseLimit(Limit::ImagePixels)));
//! // As it is, the message stops before the advice …
//! assert!(e.to_string().ends_with("more than the limit of 100"), "{e}");
//! // … and a program spells the advice in its own words.
//! fn speller(h: &Hint) -> String {
//!     format!("{h:?}")
//! }
//! assert!(e.spelled(speller).ends_with("(raise it with RaiseLimit(ImagePixels))"));
//! ```

use crate::vocab::pose::Axis;
use crate::vocab::{
    AngleUnit, BBoxFormat, Field, Format, InputForm, KeyRole, LandmarkUnits, PointSet, Split,
    Target,
};

/// One thing the user can change, typed; one variant per kind of advice.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Hint {
    /// Overwrite (or write into) an output that exists.
    Force,
    /// Raise one of the resource bounds of [`crate::release::limits::Limits`].
    RaiseLimit(Limit),
    /// Name the annotation key that holds this role (for [`KeyRole::Unknown`] and
    /// [`KeyRole::Unreadable`]: a schema file naming every key).
    NameKey(KeyRole),
    /// Name every key in a schema file ([`crate::release::schema::SchemaOverrides::from_json`]).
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
    /// Give a repository's convention in full, in a file (TOML or JSON).
    ConventionFile,
    /// Accept the named convention although another reading fits better.
    ConventionChecked,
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
    /// Export every head, whatever its angles (no angle bound).
    KeepAllAngles,
}

/// One bound of [`crate::release::limits::Limits`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// [`crate::release::limits::Limits::max_entry_bytes`].
    EntryBytes,
    /// [`crate::release::limits::Limits::max_entries`].
    Entries,
    /// [`crate::release::limits::Limits::max_zip_ratio`].
    ZipRatio,
    /// [`crate::release::limits::Limits::max_inner_zip_bytes`].
    InnerZipBytes,
    /// [`crate::release::limits::Limits::max_image_pixels`].
    ImagePixels,
    /// [`crate::release::limits::Limits::max_csv_field_bytes`].
    CsvField,
    /// [`crate::release::limits::Limits::max_csv_rows`].
    CsvRows,
    /// [`crate::release::limits::Limits::max_decode_bytes`].
    DecodeBytes,
    /// [`crate::release::limits::Limits::max_inflate_bytes`].
    InflateBytes,
}

/// How a program spells a hint: the setting (and value) that does it, in its words.
pub(crate) type Speller = fn(&Hint) -> String;

/// The speller a report spells its notes and titles with when it renders them
/// (set by [`Spell::spell`]; `None`: the advice left out). Every two compare equal:
/// how a report is worded is no part of what it says.
#[derive(Debug, Clone, Copy, Default)]
pub struct Spelling(pub Option<Speller>);

impl Spelling {
    /// `text` spelled, or as it is without a speller.
    pub fn text(&self, text: &Text) -> String {
        text.spell_or_plain(self.0)
    }
}

impl PartialEq for Spelling {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Eq for Spelling {}

/// One word of a clause of advice: text, or a hint the program spells.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Word {
    /// Words as they are.
    Text(String),
    /// A setting, spelled by the program.
    Hint(Hint),
}

impl From<&str> for Word {
    fn from(s: &str) -> Self {
        Word::Text(s.to_string())
    }
}

impl From<String> for Word {
    fn from(s: String) -> Self {
        Word::Text(s)
    }
}

impl From<Hint> for Word {
    fn from(h: Hint) -> Self {
        Word::Hint(h)
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Piece {
    /// Words shown whether or not the text is spelled.
    Plain(String),
    /// A clause of advice: shown only when the text is spelled.
    Advice(Vec<Word>),
    /// A setting that is the subject of the sentence: spelled, or the library's
    /// name for it when the text is shown as it is.
    Named(Hint, String),
}

/// A message with advice in it, as data. [`std::fmt::Display`] shows it without
/// the advice; [`Text::spell`] with it, in a program's words.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Text(Vec<Piece>);

impl Text {
    /// A text of plain words.
    pub fn new(plain: impl Into<String>) -> Self {
        Text(vec![Piece::Plain(plain.into())])
    }

    /// Appends plain words.
    pub fn plain(mut self, s: impl Into<String>) -> Self {
        self.0.push(Piece::Plain(s.into()));
        self
    }

    /// Appends a clause of advice: `before`, `hint` spelled, `after`.
    pub(crate) fn clause(self, before: &str, hint: Hint, after: &str) -> Self {
        self.advice([Word::from(before), Word::Hint(hint), Word::from(after)])
    }

    /// Appends a clause of advice made of `words` (none: nothing).
    pub fn advice<W: Into<Word>>(mut self, words: impl IntoIterator<Item = W>) -> Self {
        let words: Vec<Word> = words.into_iter().map(Into::into).collect();
        if !words.is_empty() {
            self.0.push(Piece::Advice(words));
        }
        self
    }

    /// Appends the name of a setting that is the sentence's subject: `hint`
    /// spelled, or `fallback` (the library's words for it) shown as it is.
    pub fn named(mut self, hint: Hint, fallback: &str) -> Self {
        self.0.push(Piece::Named(hint, fallback.to_string()));
        self
    }

    /// Appends another text.
    pub fn append(mut self, other: Text) -> Self {
        self.0.extend(other.0);
        self
    }

    /// Appends the advice naming where the angles are: `before`, the key of a
    /// three-angle vector or the three scalar keys, then `after`. Its hint is
    /// `NameKey(KeyRole::AngleVector)`.
    pub(crate) fn angle_keys(self, before: &str, after: &str) -> Self {
        self.advice([
            Word::from(before),
            Word::Hint(Hint::NameKey(KeyRole::AngleVector)),
            Word::from(" or "),
            Word::Hint(Hint::NameKey(KeyRole::Pitch)),
            Word::from("/"),
            Word::Hint(Hint::NameKey(KeyRole::Yaw)),
            Word::from("/"),
            Word::Hint(Hint::NameKey(KeyRole::Roll)),
            Word::from(after),
        ])
    }

    /// Every hint of the text, in order.
    pub fn hints(&self) -> Vec<&Hint> {
        let mut out = Vec::new();
        for p in &self.0 {
            match p {
                Piece::Plain(_) => {}
                Piece::Named(h, _) => out.push(h),
                Piece::Advice(words) => out.extend(words.iter().filter_map(|w| match w {
                    Word::Hint(h) => Some(h),
                    Word::Text(_) => None,
                })),
            }
        }
        out
    }

    /// The text with its advice, every hint spelled by `speller`.
    pub fn spell(&self, speller: Speller) -> String {
        self.render(Some(speller))
    }

    /// [`Text::spell`] with a speller, else the text as it is.
    pub(crate) fn spell_or_plain(&self, speller: Option<Speller>) -> String {
        self.render(speller)
    }

    fn render(&self, speller: Option<Speller>) -> String {
        let mut out = String::new();
        for p in &self.0 {
            match (p, speller) {
                (Piece::Plain(s), _) => out.push_str(s),
                (Piece::Named(_, fallback), None) => out.push_str(fallback),
                (Piece::Named(h, _), Some(s)) => out.push_str(&s(h)),
                (Piece::Advice(_), None) => {}
                (Piece::Advice(words), Some(s)) => {
                    for w in words {
                        match w {
                            Word::Text(t) => out.push_str(t),
                            Word::Hint(h) => out.push_str(&s(h)),
                        }
                    }
                }
            }
        }
        out
    }
}

impl std::fmt::Display for Text {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.render(None))
    }
}

impl From<String> for Text {
    fn from(s: String) -> Self {
        Text::new(s)
    }
}

impl From<&str> for Text {
    fn from(s: &str) -> Self {
        Text::new(s)
    }
}

/// A report (or part of one) whose text holds advice: the program calls
/// [`Spell::spell`] with its speller before it prints or serialises it, which
/// fills in the advice of every message (and a finding's `fix`).
pub trait Spell {
    /// Spells the advice of every message with `speller`.
    fn spell(&mut self, speller: Speller);
}

impl<T: Spell> Spell for Vec<T> {
    fn spell(&mut self, speller: Speller) {
        for t in self {
            t.spell(speller);
        }
    }
}

impl<T: Spell> Spell for Option<T> {
    fn spell(&mut self, speller: Speller) {
        if let Some(t) = self {
            t.spell(speller);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flags(h: &Hint) -> String {
        match h {
            Hint::Force => "--force".into(),
            Hint::Upscale => "--upscale".into(),
            other => format!("<{other:?}>"),
        }
    }

    #[test]
    fn advice_is_left_out_as_it_is_and_spelled_on_request() {
        let t =
            Text::new("exists; not overwritten").clause(" (pass ", Hint::Force, " to overwrite)");
        assert_eq!(t.to_string(), "exists; not overwritten");
        assert_eq!(
            t.spell(flags),
            "exists; not overwritten (pass --force to overwrite)"
        );
        assert_eq!(t.hints(), vec![&Hint::Force]);
        let n = Text::default()
            .named(Hint::Upscale, "the upscaled side")
            .plain(" takes 1 to 4096 pixels");
        assert_eq!(n.to_string(), "the upscaled side takes 1 to 4096 pixels");
        assert_eq!(n.spell(flags), "--upscale takes 1 to 4096 pixels");
        let empty = Text::new("x").advice(Vec::<Word>::new());
        assert_eq!(empty.spell(flags), "x");
    }
}
