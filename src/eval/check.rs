//! No silent frame, layout, order or unit: a rotation input read with defaults is scored
//! only when no other reading fits the labels clearly better (verify's angle-order check,
//! applied to predictions). The rule is in `docs/metrics.md`.

use super::predictions::Predictions;
use super::rotation::{Frame, InputForm, MatrixLayout, QuatOrder, Reading};
use super::EvalOptions;
use crate::error::{Error, Result};
use crate::hint::{advice, Hint};
use crate::pose::EulerAngles;
use crate::schema::AngleUnit;

/// Fewer matched rows than this and the default reading is used unchecked (said in the notes).
pub const MIN_ROWS_TO_CHECK: usize = 10;

/// Another reading is "clearly better" when its mean MAE is at most this share of the
/// default's …
pub const CLEARLY_BETTER_RATIO: f64 = 0.5;
/// … and at least this many degrees lower.
pub const CLEARLY_BETTER_DEGREES: f64 = 1.0;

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

/// The plain mean MAE of `pairs` (row, label) read with `r`; `None` when a row does not
/// convert.
fn mae_of(preds: &Predictions, pairs: &[(usize, &EulerAngles)], r: &Reading) -> Option<f64> {
    let mut sum = 0.0;
    for &(row, label) in pairs {
        let p = r.convert(&preds.rows[row].values).ok()?.pose;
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
    if matches!(r.form, InputForm::Euler | InputForm::Auto) || !opts.negate.is_empty() {
        return Ok(None);
    }
    let all = candidates(&r);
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
    let Some(default) = mae_of(preds, pairs, &r) else {
        return Ok(None);
    };
    let best = all
        .iter()
        .filter(|c| **c != r)
        .filter_map(|c| mae_of(preds, pairs, c).map(|m| (c, m)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((c, m)) = best {
        if m <= CLEARLY_BETTER_RATIO * default && default - m >= CLEARLY_BETTER_DEGREES {
            let hs = hints(&r, c);
            let msg = format!(
                "{}: these {} predictions fit the labels far better read as {} (MAE {m:.2}°) \
                 than as read by default, {} ({default:.2}°){}",
                preds.path,
                r.form.name(),
                c.describe(),
                r.describe(),
                advice(|s| format!(
                    ": pass {} (or name the default to keep it)",
                    hs.iter().map(s).collect::<Vec<_>>().join(" ")
                ))
            );
            let mut e = Error::Invalid(msg);
            if let Some(h) = hs.into_iter().next() {
                e = e.with_hint(h);
            }
            return Err(e);
        }
    }
    Ok(None)
}
