//! No silent frame, layout, order or unit: a rotation input read with defaults is scored
//! only when no other reading fits the labels clearly better (verify's angle-order check,
//! applied to predictions). The rule is in `docs/metrics.md`.

use super::predictions::Predictions;
use super::rotation::{Frame, InputForm, MatrixLayout, QuatOrder, Reading};
use super::EvalOptions;
use crate::error::hint::{Hint, Text, Word};
use crate::error::{Error, Result};
use crate::release::schema::AngleUnit;
use crate::vocab::pose::{Axis, EulerAngles};

/// Fewer matched rows than this and the default reading is used unchecked (said in the notes).
pub(crate) const MIN_ROWS_TO_CHECK: usize = 10;

/// Another reading is "clearly better" when its mean MAE is at most this share of the
/// default's …
pub(crate) const CLEARLY_BETTER_RATIO: f64 = 0.5;
/// … and at least this many degrees lower.
pub(crate) const CLEARLY_BETTER_DEGREES: f64 = 1.0;

/// Every reading that differs from `r` only in what the options left to the defaults.
fn candidates(r: &Reading) -> Vec<Reading> {
    let frames: Vec<Frame> = if r.given.frame {
        vec![r.frame]
    } else {
        Frame::ALL.to_vec()
    };
    let layouts: Vec<Option<MatrixLayout>> = match r.layout {
        Some(_) if !r.given.layout => vec![Some(MatrixLayout::Rows), Some(MatrixLayout::Columns)],
        l => vec![l],
    };
    let orders: Vec<Option<QuatOrder>> = match r.quaternion_order {
        Some(_) if !r.given.order => vec![Some(QuatOrder::Wxyz), Some(QuatOrder::Xyzw)],
        o => vec![o],
    };
    let units: Vec<Option<AngleUnit>> = if r.form == InputForm::Rotvec && !r.given.unit {
        vec![Some(AngleUnit::Rad), Some(AngleUnit::Deg)]
    } else {
        vec![r.unit]
    };
    let mut out = Vec::new();
    for &frame in &frames {
        for &layout in &layouts {
            for &quaternion_order in &orders {
                for &unit in &units {
                    out.push(Reading {
                        frame,
                        layout,
                        quaternion_order,
                        unit,
                        ..*r
                    });
                }
            }
        }
    }
    out
}

/// The plain mean MAE of `pairs` (row, label) read with `r`, the `negate`d axes flipped;
/// `None` when a row does not convert.
fn mae_of(
    preds: &Predictions,
    pairs: &[(usize, &EulerAngles)],
    r: &Reading,
    negate: &[Axis],
) -> Option<f64> {
    let mut sum = 0.0;
    for &(row, label) in pairs {
        let mut p = r.convert(&preds.rows[row].values).ok()?.pose;
        for axis in negate {
            match axis {
                Axis::Pitch => p.pitch = -p.pitch,
                Axis::Yaw => p.yaw = -p.yaw,
                Axis::Roll => p.roll = -p.roll,
            }
        }
        sum += ((p.pitch - label.pitch).abs()
            + (p.yaw - label.yaw).abs()
            + (p.roll - label.roll).abs())
            / 3.0;
    }
    Some(sum / pairs.len() as f64)
}

/// The settings that turn `from` into `to`, as hints.
fn hints(from: &Reading, to: &Reading) -> Vec<Hint> {
    let mut h = Vec::new();
    if from.frame != to.frame {
        h.push(Hint::PredFrame(to.frame));
    }
    if let (Some(a), Some(b)) = (from.layout, to.layout) {
        if a != b {
            h.push(Hint::PredLayout(b));
        }
    }
    if let (Some(a), Some(b)) = (from.quaternion_order, to.quaternion_order) {
        if a != b {
            h.push(Hint::PredQuatOrder(b));
        }
    }
    if let (Some(a), Some(b)) = (from.unit, to.unit) {
        if a != b {
            h.push(Hint::PredUnit(b));
        }
    }
    h
}

/// Checks the default parts of a rotation input's reading against the labels of the
/// matched rows: an error naming the setting when another reading fits clearly better, a
/// note when there are too few rows to tell, `None` otherwise.
pub(crate) fn check_reading(
    preds: &Predictions,
    pairs: &[(usize, &EulerAngles)],
    opts: &EvalOptions,
) -> Result<Option<String>> {
    let r = preds.reading;
    if matches!(r.form, InputForm::Euler | InputForm::Auto) {
        return Ok(None);
    }
    // Each reading as negated, and, when axes are negated, as written: a sign flip must
    // not stand in for the right frame.
    let negations: Vec<&[Axis]> = if opts.negate.is_empty() {
        vec![&[]]
    } else {
        vec![&opts.negate, &[]]
    };
    let all: Vec<(Reading, &[Axis])> = candidates(&r)
        .into_iter()
        .flat_map(|c| negations.iter().map(move |n| (c, *n)))
        .collect();
    if all.len() < 2 {
        return Ok(None);
    }
    if pairs.len() < MIN_ROWS_TO_CHECK {
        return Ok(Some(format!(
            "only {} scored row(s), too few to check the reading against others \
             (at least {MIN_ROWS_TO_CHECK}); read with the defaults: {}.",
            pairs.len(),
            r.describe()
        )));
    }
    let Some(default) = mae_of(preds, pairs, &r, &opts.negate) else {
        return Ok(None);
    };
    let best = all
        .iter()
        .filter(|(c, n)| !(*c == r && *n == opts.negate.as_slice()))
        .filter_map(|(c, n)| mae_of(preds, pairs, c, n).map(|m| (c, *n, m)))
        .min_by(|a, b| a.2.total_cmp(&b.2));
    if let Some((c, n, m)) = best {
        if m <= CLEARLY_BETTER_RATIO * default && default - m >= CLEARLY_BETTER_DEGREES {
            let hs = hints(&r, c);
            let negated = |neg: &[Axis]| {
                if neg.is_empty() {
                    String::new()
                } else {
                    format!(
                        " with {} negated",
                        neg.iter().map(|a| a.name()).collect::<Vec<_>>().join(", ")
                    )
                }
            };
            let drop_negate = n.is_empty() && !opts.negate.is_empty();
            let msg = format!(
                "{}: these {} predictions fit the labels far better read as {}{} (MAE {m:.2}°) \
                 than as read by default, {}{} ({default:.2}°)",
                preds.path,
                r.form.name(),
                c.describe(),
                negated(n),
                r.describe(),
                negated(&opts.negate)
            );
            let mut words: Vec<Word> = Vec::new();
            for (i, h) in hs.iter().enumerate() {
                words.push(Word::from(if i == 0 { ": pass " } else { " " }));
                words.push(Word::Hint(h.clone()));
            }
            if drop_negate {
                let sep = if words.is_empty() { ": " } else { " and " };
                words.push(Word::from(format!("{sep}leave out ")));
                words.push(Word::Hint(Hint::Negate));
            }
            if !words.is_empty() {
                words.push(Word::from(" (or name the default to keep it)"));
            }
            let text = Text::new(msg).advice(words);
            let e = Error::Refused {
                kind: crate::error::Refusal::Convention,
                message: String::new(),
            };
            return Err(if let Some(h) = hs.into_iter().next() {
                e.advised(h, text)
            } else if drop_negate {
                e.advised(Hint::Negate, text)
            } else {
                e.with_text(text)
            });
        }
    }
    Ok(None)
}
