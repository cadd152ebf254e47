//! One guard for every input: a predictions file is scored under every preset
//! convention and the simple variants of its own reading (sign flips, swapped axes,
//! a transpose, ±180° on an axis, the other layout, order or unit), and the reading
//! used is compared with the best of them on the same rows. The rule is in
//! `docs/metrics.md` ("Which convention").
//!
//! - No convention named (no `--frame`, no `--convention`): a clearly better reading
//!   refuses the file (exit 2), naming the setting and both figures.
//! - A convention named: it is scored as told, with a warning (exit 1) naming the
//!   better reading, unless `--convention-checked`.

use serde::Serialize;

use super::convention::Convention;
use super::predictions::Predictions;
use super::rotation::{Frame, InputForm, MatrixLayout, QuatOrder, Reading};
use super::EvalOptions;
use crate::error::hint::{Hint, Text, Word};
use crate::error::{Error, Result};
use crate::release::schema::AngleUnit;
use crate::vocab::pose::{Axis, EulerAngles};

/// Fewer matched rows than this and the reading is used unchecked (said in the notes).
pub(crate) const MIN_ROWS_TO_CHECK: usize = 10;

/// Another reading is "clearly better" when its mean MAE is lower by at least this many
/// degrees …
pub(crate) const MIN_GAIN_DEGREES: f64 = 0.5;
/// … and by at least this share of the reading's own MAE …
pub(crate) const MIN_GAIN_SHARE: f64 = 0.05;
/// … and the per-row gain is this many standard errors above zero (a paired test over
/// the rows: a bad model, whose readings are all alike, never reaches it).
pub(crate) const MIN_GAIN_Z: f64 = 4.0;
/// Rows whose label lies within this many degrees of either reading's gimbal lock are
/// left out of the comparison: there readings differ by their branch rules (3DDFA_V2's
/// 0.998, 6DRepNet's 1e-6), which are no evidence of another convention.
pub(crate) const LOCK_MARGIN_DEGREES: f64 = 10.0;

/// What the guard found for one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConventionCheck {
    /// The reading scored, in words.
    pub read_as: String,
    /// Its mean MAE on the checked rows.
    pub mae: f64,
    /// The better reading, in words.
    pub better: String,
    /// Its mean MAE on the same rows.
    pub better_mae: f64,
    /// The better reading's convention in full (save it as a `--convention` file).
    pub better_convention: Convention,
    /// The user accepted the named convention (`--convention-checked`).
    pub accepted: bool,
}

/// How one candidate differs from the reading checked.
#[derive(Debug, Clone)]
struct Candidate {
    reading: Reading,
    /// A preset names it.
    preset: Option<Frame>,
    /// The user's `--negate` is left out.
    drops_negate: bool,
    /// Words for the variant (sign flips, a swap …), when no flag names it.
    variant: Option<String>,
}

fn layouts(r: &Reading) -> Vec<Option<MatrixLayout>> {
    match r.layout {
        Some(_) if !r.given.layout => vec![Some(MatrixLayout::Rows), Some(MatrixLayout::Columns)],
        l => vec![l],
    }
}

fn orders(r: &Reading) -> Vec<Option<QuatOrder>> {
    match r.quaternion_order {
        Some(_) if !r.given.order => vec![Some(QuatOrder::Wxyz), Some(QuatOrder::Xyzw)],
        o => vec![o],
    }
}

/// The units tried: both for Euler angles and rotation vectors unless a flag named one
/// (a convention's own unit, OpenFace's radians say, is checked like any other part).
fn units(r: &Reading) -> Vec<Option<AngleUnit>> {
    let angles = matches!(
        r.form,
        InputForm::Rotvec | InputForm::Euler | InputForm::Auto
    );
    if angles && !r.given.unit_flag {
        vec![Some(AngleUnit::Rad), Some(AngleUnit::Deg)]
    } else {
        vec![r.unit]
    }
}

/// Every candidate reading: the presets (as negated and, with `--negate`, as written)
/// in every layout, order and unit not given, then the simple variants of `r` itself.
fn candidates(r: &Reading, negate: &[Axis]) -> Vec<Candidate> {
    let euler = matches!(r.form, InputForm::Euler | InputForm::Auto);
    let mut out = Vec::new();
    let negations: Vec<(&[Axis], bool)> = if negate.is_empty() {
        vec![(&[], false)]
    } else {
        vec![(negate, false), (&[], true)]
    };
    for f in Frame::ALL {
        for &(neg, drops) in &negations {
            let conv = f.convention().negated(neg, euler);
            for layout in layouts(r) {
                for quaternion_order in orders(r) {
                    for unit in units(r) {
                        let mut c = Reading::of(r.form, conv.clone());
                        c.layout = layout;
                        c.quaternion_order = quaternion_order;
                        c.unit = unit;
                        c.given = r.given;
                        out.push(Candidate {
                            reading: c,
                            preset: Some(f),
                            drops_negate: drops,
                            variant: None,
                        });
                    }
                }
            }
        }
    }
    // The simple variants of the reading itself.
    let variant = |conv: Convention, words: String| {
        let mut c = r.clone();
        c.convention = conv;
        Candidate {
            reading: c,
            preset: None,
            drops_negate: false,
            variant: Some(words),
        }
    };
    let base = &r.convention;
    for mask in 1..8u8 {
        let axes: Vec<Axis> = Axis::ALL
            .into_iter()
            .enumerate()
            .filter(|(i, _)| mask & (1 << i) != 0)
            .map(|(_, a)| a)
            .collect();
        let names: Vec<&str> = axes.iter().map(|a| a.name()).collect();
        out.push(variant(
            base.negated(&axes, euler),
            format!("with {} negated", names.join(", ")),
        ));
    }
    for (a, b) in [
        (Axis::Pitch, Axis::Yaw),
        (Axis::Yaw, Axis::Roll),
        (Axis::Pitch, Axis::Roll),
    ] {
        let mut c = base.clone();
        let swap = |angles: &mut [Axis; 3]| {
            for x in angles.iter_mut() {
                *x = if *x == a {
                    b
                } else if *x == b {
                    a
                } else {
                    *x
                };
            }
        };
        if euler {
            let mut e = c.euler_input();
            swap(&mut e.angles);
            c.euler = Some(e);
        } else {
            let e = c.euler_input();
            swap(&mut c.angles);
            c.euler = Some(e);
        }
        out.push(variant(
            c,
            format!("with {} and {} swapped", a.name(), b.name()),
        ));
    }
    for a in Axis::ALL {
        let mut c = base.clone();
        if euler {
            let mut e = c.euler_input();
            e.offsets = shifted(e.offsets, a);
            c.euler = Some(e);
        } else {
            c.offsets = shifted(c.offsets, a);
        }
        out.push(variant(c, format!("with 180° added to {}", a.name())));
    }
    if r.form != InputForm::Matrix {
        // A matrix's transpose is its other layout, above.
        let mut c = base.clone();
        if euler {
            let mut e = c.euler_input();
            e.transpose = !e.transpose;
            c.euler = Some(e);
        } else {
            c.transpose = !c.transpose;
        }
        out.push(variant(c, "transposed".into()));
    }
    out
}

fn shifted(mut o: super::convention::PerAxis, a: Axis) -> super::convention::PerAxis {
    match a {
        Axis::Pitch => o.pitch += 180.0,
        Axis::Yaw => o.yaw += 180.0,
        Axis::Roll => o.roll += 180.0,
    }
    o
}

/// The per-row mean error over the axes of `pairs` (row, label) read with `r`, each
/// axis's difference under the report's `wrap` (plain `|d|` unless `--wrap` is given);
/// `None` when a row does not convert.
fn errors_of(
    preds: &Predictions,
    pairs: &[(usize, &EulerAngles)],
    r: &Reading,
    wrap: super::Wrap,
) -> Option<Vec<f64>> {
    let e = |d: f64| super::metrics::wrapped_error(d, wrap);
    pairs
        .iter()
        .map(|&(row, label)| {
            let p = r.convert(&preds.rows[row].values).ok()?.pose;
            Some((e(p.pitch - label.pitch) + e(p.yaw - label.yaw) + e(p.roll - label.roll)) / 3.0)
        })
        .collect()
}

/// The mean gain of `cand` over `base` (per row, `base − cand`) when it is clearly
/// better ([`MIN_GAIN_DEGREES`], [`MIN_GAIN_SHARE`], [`MIN_GAIN_Z`]).
pub(crate) fn clear_gain(base: &[f64], cand: &[f64]) -> Option<f64> {
    let n = base.len();
    if n < 2 || cand.len() != n {
        return None;
    }
    let d: Vec<f64> = base.iter().zip(cand).map(|(a, b)| a - b).collect();
    let mean = d.iter().sum::<f64>() / n as f64;
    let mean_base = base.iter().sum::<f64>() / n as f64;
    let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    let se = (var / n as f64).sqrt();
    let z_ok = se == 0.0 || mean / se >= MIN_GAIN_Z;
    (mean >= MIN_GAIN_DEGREES && mean >= MIN_GAIN_SHARE * mean_base && z_ok).then_some(mean)
}

/// The settings that turn `from` into the candidate, as hints.
fn hints(from: &Reading, to: &Candidate) -> Vec<Hint> {
    let mut h = Vec::new();
    if let Some(f) = to.preset {
        if from.frame != f.name() || from.given.frame {
            h.push(Hint::PredFrame(f));
        }
    }
    if let (Some(a), Some(b)) = (from.layout, to.reading.layout) {
        if a != b {
            h.push(Hint::PredLayout(b));
        }
    }
    if let (Some(a), Some(b)) = (from.quaternion_order, to.reading.quaternion_order) {
        if a != b {
            h.push(Hint::PredQuatOrder(b));
        }
    }
    if let (Some(a), Some(b)) = (from.unit, to.reading.unit) {
        if a != b {
            h.push(Hint::PredUnit(b));
        }
    }
    if to.variant.is_some() {
        h.push(Hint::ConventionFile);
    }
    h
}

/// What [`check_reading`] concluded for one model.
#[derive(Debug, Clone, Default)]
pub(crate) struct Checked {
    /// A note for the report (too few rows to check).
    pub note: Option<String>,
    /// A better reading of a named convention (a warning, or a note once accepted).
    pub found: Option<ConventionCheck>,
}

/// Checks a predictions file's reading against every other on the matched rows: an
/// error naming the setting when no convention was named and another reading fits
/// clearly better; a finding when one was named; a note when there are too few rows.
pub(crate) fn check_reading(
    preds: &Predictions,
    pairs: &[(usize, &EulerAngles)],
    opts: &EvalOptions,
) -> Result<Checked> {
    let r = &preds.reading;
    if pairs.len() < MIN_ROWS_TO_CHECK {
        let euler = matches!(r.form, InputForm::Euler | InputForm::Auto);
        // Euler files read with the defaults are the common case: say nothing.
        if euler && !r.given.frame {
            return Ok(Checked::default());
        }
        return Ok(Checked {
            note: Some(format!(
                "only {} scored row(s), too few to check the reading against others \
                 (at least {MIN_ROWS_TO_CHECK}); read as {}.",
                pairs.len(),
                r.describe()
            )),
            found: None,
        });
    }
    let Some(base) = errors_of(preds, pairs, r, opts.wrap) else {
        return Ok(Checked::default());
    };
    let mut best: Option<(Candidate, f64, f64)> = None;
    for c in candidates(r, &opts.negate) {
        if c.reading.convention == r.convention
            && c.reading.layout == r.layout
            && c.reading.quaternion_order == r.quaternion_order
            && c.reading.unit == r.unit
        {
            continue;
        }
        let Some(errs) = errors_of(preds, pairs, &c.reading, opts.wrap) else {
            continue;
        };
        // The rows away from both readings' gimbal lock.
        let (mut b, mut e) = (
            Vec::with_capacity(base.len()),
            Vec::with_capacity(base.len()),
        );
        for (k, &(_, label)) in pairs.iter().enumerate() {
            if !r.convention.near_lock(label, LOCK_MARGIN_DEGREES)
                && !c.reading.convention.near_lock(label, LOCK_MARGIN_DEGREES)
            {
                b.push(base[k]);
                e.push(errs[k]);
            }
        }
        if b.len() < MIN_ROWS_TO_CHECK {
            continue;
        }
        if let Some(gain) = clear_gain(&b, &e) {
            // Readings that fit alike (a transpose of another composition order, say):
            // the one that changes fewer settings.
            let better = best.as_ref().is_none_or(|(bc, g, _)| {
                gain > *g + 1e-9 * g.max(1.0)
                    || (gain >= *g - 1e-9 * g.max(1.0) && hints(r, &c).len() < hints(r, bc).len())
            });
            if better {
                let mean_b = b.iter().sum::<f64>() / b.len() as f64;
                best = Some((c, gain, mean_b));
            }
        }
    }
    let Some((c, gain, mean_base)) = best else {
        return Ok(Checked::default());
    };
    let m = mean_base - gain;
    let describe = |c: &Candidate| match &c.variant {
        Some(v) => format!("{} {v}", c.reading.describe()),
        None if c.drops_negate => format!("{} without --negate", c.reading.describe()),
        None => c.reading.describe(),
    };
    let found = ConventionCheck {
        read_as: r.describe(),
        mae: mean_base,
        better: describe(&c),
        better_mae: m,
        better_convention: c.reading.convention.clone(),
        accepted: opts.convention_checked,
    };
    if r.given.frame {
        return Ok(Checked {
            note: None,
            found: Some(found),
        });
    }
    let hs = hints(r, &c);
    let msg = format!(
        "{}: these {} predictions fit the labels far better read as {} (MAE {m:.2}°) \
         than as read by default, {} ({mean_base:.2}°)",
        preds.path,
        r.form.name(),
        found.better,
        found.read_as,
    );
    let mut words: Vec<Word> = Vec::new();
    for (i, h) in hs.iter().enumerate() {
        words.push(Word::from(if i == 0 { ": pass " } else { " " }));
        words.push(Word::Hint(h.clone()));
    }
    if c.drops_negate {
        let sep = if words.is_empty() { ": " } else { " and " };
        words.push(Word::from(format!("{sep}leave out ")));
        words.push(Word::Hint(Hint::Negate));
    }
    if c.variant.is_some() {
        words.push(Word::from(format!(
            " holding this convention:\n{}",
            c.reading.convention.to_toml()
        )));
    }
    if !words.is_empty() {
        words.push(Word::from(
            "(or name the convention you mean with --frame or --convention to keep it)",
        ));
    }
    let text = Text::new(msg).advice(words);
    let e = Error::Refused {
        kind: crate::error::Refusal::Convention,
        message: String::new(),
    };
    Err(if let Some(h) = hs.into_iter().next() {
        e.advised(h, text)
    } else if c.drops_negate {
        e.advised(Hint::Negate, text)
    } else {
        e.with_text(text)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (no dependency on the bootstrap's).
    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    #[test]
    fn clearly_better_is_a_real_gain_and_never_a_coin_toss() {
        // Readings alike (a bad model): the per-row differences are noise around 0.
        let a: Vec<f64> = noise(2400, 1).iter().map(|x| 30.0 + 20.0 * x).collect();
        let b: Vec<f64> = noise(2400, 2).iter().map(|x| 30.0 + 20.0 * x).collect();
        assert_eq!(clear_gain(&a, &b), None);
        // A mean predictor whose sign flip gains 0.5° of 20°: under the 5% share.
        let base = vec![20.0; 100];
        let flip = vec![19.5; 100];
        assert_eq!(clear_gain(&base, &flip), None);
        // A reading 0.68° better on every row of a 6° model (the SynergyNet case):
        // 11% of the MAE, far beyond noise.
        let base: Vec<f64> = noise(16, 3).iter().map(|x| 6.84 + x).collect();
        let better: Vec<f64> = base.iter().map(|x| x - 0.68).collect();
        assert!((clear_gain(&base, &better).unwrap() - 0.68).abs() < 1e-9);
        // Under half a degree is never enough, however consistent.
        let better: Vec<f64> = base.iter().map(|x| x - 0.4).collect();
        assert_eq!(clear_gain(&base, &better), None);
        // A large gain on average that is not consistent across rows (z < 4).
        let wild: Vec<f64> = noise(16, 4).iter().map(|x| 6.0 + 40.0 * x).collect();
        let mixed: Vec<f64> = base.iter().zip(&wild).map(|(_, w)| *w).collect();
        let g = clear_gain(&base, &mixed);
        assert!(g.is_none(), "{g:?}");
    }
}
