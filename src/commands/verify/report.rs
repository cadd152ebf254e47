//! The verification report: one result per check, stable ids.

use serde::Serialize;
use serde_json::Value;

use crate::error::hint::{Hint, Spell, Speller, Text};
use crate::render::{Cell, Column, Report, Table};

/// Most examples listed per check.
pub(crate) const MAX_EXAMPLES: usize = 10;

/// A check's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// All good.
    Pass,
    /// Worth a look, not a failure.
    Warn,
    /// The release differs from what it should be.
    Fail,
    /// Could not be checked (the message says why).
    Skip,
}

impl Status {
    /// Fail when `fail`, else warn when `warn`, else pass.
    pub(crate) fn from_flags(fail: bool, warn: bool) -> Status {
        if fail {
            Status::Fail
        } else if warn {
            Status::Warn
        } else {
            Status::Pass
        }
    }

    /// `pass`, `warn`, `fail`, `skip`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Warn => "warn",
            Status::Fail => "fail",
            Status::Skip => "skip",
        }
    }
}

/// One check's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    /// Stable id, e.g. `counts.head_images` (serialised as that name).
    pub id: super::CheckId,
    /// Outcome.
    pub status: Status,
    /// One line for people.
    pub message: String,
    /// What the profile or the rule expects.
    pub expected: Value,
    /// What was found.
    pub actual: Value,
    /// Up to [`MAX_EXAMPLES`] offending files or names.
    pub examples: Vec<String>,
    /// What the user can change about it, when the message advises something
    /// (the advice is in [`CheckResult::text`], spelled by [`Spell::spell`]; see
    /// [`crate::error::hint`]).
    #[serde(skip)]
    pub hints: Vec<Hint>,
    /// The message with its advice.
    #[serde(skip)]
    pub text: Text,
    /// The examples with their advice, when they have any (else empty).
    #[serde(skip)]
    pub example_texts: Vec<Text>,
    /// The settings `actual["fix"]` lists, spelled there by [`Spell::spell`].
    #[serde(skip)]
    pub fixes: Vec<Hint>,
}

impl Spell for CheckResult {
    fn spell(&mut self, speller: Speller) {
        self.message = self.text.spell(speller);
        if !self.example_texts.is_empty() {
            self.examples = self
                .example_texts
                .iter()
                .map(|t| t.spell(speller))
                .collect();
        }
        if !self.fixes.is_empty() {
            if let Some(a) = self.actual.as_object_mut() {
                let fixes = self.fixes.iter().map(|h| Value::from(speller(h))).collect();
                a.insert("fix".into(), Value::Array(fixes));
            }
        }
    }
}

impl Spell for VerifyReport {
    fn spell(&mut self, speller: Speller) {
        self.checks.spell(speller);
        self.warnings.spell(speller);
    }
}

impl CheckResult {
    /// A result with no expected/actual values and no examples.
    pub fn new(id: super::CheckId, status: Status, message: impl Into<Text>) -> Self {
        let text = message.into();
        CheckResult {
            id,
            status,
            message: text.to_string(),
            text,
            example_texts: Vec::new(),
            fixes: Vec::new(),
            expected: Value::Null,
            actual: Value::Null,
            examples: Vec::new(),
            hints: Vec::new(),
        }
    }

    /// Adds the hint of the message's advice.
    pub fn hint(mut self, hint: Hint) -> Self {
        self.hints.push(hint);
        self
    }

    /// Adds the hints of the message's advice.
    pub fn hints(mut self, hints: impl IntoIterator<Item = Hint>) -> Self {
        self.hints.extend(hints);
        self
    }

    /// Sets expected and actual.
    pub fn values(mut self, expected: Value, actual: Value) -> Self {
        self.expected = expected;
        self.actual = actual;
        self
    }

    /// Sets the examples (keeping the first [`MAX_EXAMPLES`]).
    pub fn examples<I, S>(mut self, ex: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.examples = ex.into_iter().take(MAX_EXAMPLES).map(Into::into).collect();
        self
    }

    /// [`CheckResult::examples`] of texts with advice (see [`crate::error::hint`]).
    pub(crate) fn example_texts(mut self, ex: impl IntoIterator<Item = Text>) -> Self {
        self.example_texts = ex.into_iter().take(MAX_EXAMPLES).collect();
        self.examples = self.example_texts.iter().map(|t| t.to_string()).collect();
        self
    }

    /// The settings `actual["fix"]` lists (spelled there by [`Spell::spell`]).
    pub fn fixes(mut self, fixes: impl IntoIterator<Item = Hint>) -> Self {
        self.fixes = fixes.into_iter().collect();
        self
    }

    /// A skipped check.
    pub fn skip(id: super::CheckId, why: impl Into<Text>) -> Self {
        Self::new(id, Status::Skip, why)
    }
}

/// The whole report (the JSON of `verify --format json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyReport {
    /// No check failed.
    pub ok: bool,
    /// What was verified.
    pub path: String,
    /// The profile's name.
    pub profile: String,
    /// Every check, in a fixed order.
    pub checks: Vec<CheckResult>,
    /// What `annotations.plausible` found: each with the setting that fixes it.
    pub warnings: Vec<super::plausible::Finding>,
}

impl VerifyReport {
    /// Builds the report; `ok` is derived from the checks.
    pub fn new(path: String, profile: String, checks: Vec<CheckResult>) -> Self {
        let ok = checks.iter().all(|c| c.status != Status::Fail);
        VerifyReport {
            ok,
            path,
            profile,
            checks,
            warnings: Vec::new(),
        }
    }

    /// The result of one check by id.
    pub fn check(&self, id: &str) -> Option<&CheckResult> {
        self.checks.iter().find(|c| c.id == id)
    }
}

fn short(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl Report for VerifyReport {
    fn tables(&self) -> Vec<Table> {
        let mut checks = Table::new(
            "checks",
            Some(&format!("{} against profile {:?}", self.path, self.profile)),
            [
                Column::new("check"),
                Column::new("status"),
                Column::new("message").wrapping(),
                Column::data_only("expected"),
                Column::data_only("actual"),
                Column::data_only("examples"),
            ],
        )
        .data_title(Some("Checks"));
        let mut examples = Table::data(
            "examples",
            Some("Examples"),
            [
                Column::new("check"),
                Column::new("status"),
                Column::new("example"),
            ],
        );
        for c in &self.checks {
            checks.push([
                Cell::text(c.id.name()),
                Cell::status(c.status.name()),
                Cell::text(&c.message),
                Cell::text(short(&c.expected)),
                Cell::text(short(&c.actual)),
                Cell::count(c.examples.len()),
            ]);
            for e in &c.examples {
                examples.push([
                    Cell::text(c.id.name()),
                    Cell::text(c.status.name()),
                    Cell::text(e),
                ]);
            }
        }
        // For people, the expected and actual values of what failed or warned.
        let mut details = Table::person(
            Some("Details"),
            ["check", "status", "expected", "actual", "examples"].map(Column::new),
        )
        .person_when_rows();
        for c in self
            .checks
            .iter()
            .filter(|c| matches!(c.status, Status::Fail | Status::Warn))
        {
            details.push([
                Cell::text(c.id.name()),
                Cell::text(c.status.name()),
                Cell::text(short(&c.expected)),
                Cell::text(short(&c.actual)),
                Cell::text(c.examples.join("\n")),
            ]);
        }
        let mut warnings = Table::data(
            "warnings",
            Some("Plausibility findings"),
            ["finding", "status", "message", "fix"].map(Column::new),
        );
        for f in &self.warnings {
            warnings.push([
                Cell::text(f.id),
                Cell::text(f.status.name()),
                Cell::text(&f.message),
                Cell::text(&f.fix),
            ]);
        }
        vec![checks, details, examples, warnings]
    }

    fn notes(&self) -> Vec<String> {
        let count = |s| self.checks.iter().filter(|c| c.status == s).count();
        vec![format!(
            "{}: {} passed, {} warned, {} failed, {} skipped",
            if self.ok { "OK" } else { "FAILED" },
            count(Status::Pass),
            count(Status::Warn),
            count(Status::Fail),
            count(Status::Skip)
        )]
    }
}
