//! The summary behind `bengal-hp rederive`: stored angles against the angles the paper's
//! Stage 1 pipeline ([`crate::pnp::derive_pose`]) re-derives from the stored landmarks.
//!
//! [`rederive_report`] reads the samples, runs the pipeline and hands one
//! [`RederiveRow`] per sample to [`summarize`] (or [`best_convention`] for
//! `--convention auto`), the plausibility findings in the report. Errors are the wrapped angular distance
//! ([`crate::vocab::pose::angular_distance`]) per axis. `within_tolerance` is the fraction of the
//! compared samples (solved and carrying a stored pose) whose three axes are all within the
//! tolerance; failed samples and samples without a stored pose are counted but not compared.

mod options;
mod report;
mod run;
mod summary;
mod table;

pub use crate::pnp::Convention;
pub use options::{parse_model, RederiveOptions};
pub use run::{
    rederive_one, rederive_release, rederive_report, rederive_rows, rederive_samples, schema_needs,
    CompareOptions, Rederived,
};
pub use table::{csv_document, csv_header, csv_record, out_table, CSV_HEADER, CSV_ROBUST_HEADER};

use std::collections::BTreeMap;

use serde::Serialize;

use crate::pnp::{Derivation, DeriveStatus};
use crate::render::{Report, TableData};
use crate::sample::{SampleError, Split};
use crate::vocab::pose::{angular_distance, Axis, EulerAngles};

/// One sample handed to [`summarize`].
#[derive(Debug, Clone, PartialEq)]
pub struct RederiveRow {
    /// The split the sample belongs to.
    pub split: Split,
    /// The image file name.
    pub image: String,
    /// The stored (released) pose, when the annotation has one.
    pub stored: Option<EulerAngles>,
    /// The pipeline's result, or why it failed (degenerate points, missing landmarks,
    /// unreadable image, ...).
    pub result: Result<Derivation, SampleError>,
    /// The robust solver's result beside it, when `--solver robust` asked for one.
    pub robust: Option<Result<Derivation, SampleError>>,
}

pub use summary::{
    best_convention, summarize, AxesStats, AxisStats, RederiveReport, RobustSummary, Summary,
    WorstEntry,
};

#[cfg(test)]
mod tests {
    use super::summary::*;
    use super::*;
    use crate::pnp::{apply_fix, Fix};

    #[test]
    fn medians_and_p95_agree_with_stats_to_the_bit() {
        // One percentile rule (crate::vocab::numeric) behind both reports.
        let v = vec![0.3, 5.0, 1.2, 7.7, 2.0, 9.9, 0.05];
        let r = axis_stats(v.clone());
        let s = crate::commands::stats::Summary::of(&v);
        assert_eq!(r.median.to_bits(), s.median.unwrap().to_bits());
        assert_eq!(r.p95.to_bits(), s.p95.unwrap().to_bits());
        assert_eq!(r.max, s.max.unwrap());
        assert!((r.mae - s.mean.unwrap()).abs() < 1e-15);
    }
    use nalgebra::Vector3;

    fn derivation(raw: EulerAngles, status: DeriveStatus) -> Derivation {
        Derivation {
            rvec: Vector3::zeros(),
            tvec: Vector3::new(0.0, 0.0, 1.0),
            raw,
            angles: apply_fix(raw, Fix::Mirror),
            reproj_rmse_px: 0.5,
            status,
            iterations: 3,
        }
    }

    fn row(
        split: Split,
        image: &str,
        stored: Option<(f64, f64, f64)>,
        raw: Option<(f64, f64, f64)>,
    ) -> RederiveRow {
        RederiveRow {
            split,
            image: image.into(),
            stored: stored.map(|s| EulerAngles::new(s.0, s.1, s.2)),
            result: raw
                .map(|r| derivation(EulerAngles::new(r.0, r.1, r.2), DeriveStatus::Ok))
                .ok_or_else(|| {
                    SampleError::Pnp(crate::pnp::PnpError::Degenerate("collinear".into()))
                }),
            robust: None,
        }
    }

    fn rows() -> Vec<RederiveRow> {
        vec![
            // raw pitch 170 -> mirror 10: errors (0, 0, 0).
            row(
                Split::Train,
                "a.jpg",
                Some((10.0, 20.0, 5.0)),
                Some((170.0, 20.0, 5.0)),
            ),
            // errors (2, 0.5, 0): pitch wraps across ±180 -> mirror gives -10 vs stored -8.
            row(
                Split::Train,
                "b.jpg",
                Some((-8.0, -30.5, 0.0)),
                Some((-170.0, -30.0, 0.0)),
            ),
            // errors (0, 4, 1).
            row(
                Split::Test,
                "c.jpg",
                Some((0.0, 179.0, 1.0)),
                Some((180.0, -177.0, 0.0)),
            ),
            row(Split::Test, "d.jpg", Some((0.0, 0.0, 0.0)), None),
            row(Split::Test, "e.jpg", None, Some((180.0, 0.0, 0.0))),
        ]
    }

    #[test]
    fn figures_by_hand() {
        let rep = summarize(&rows(), 1.0, 2, &Convention::paper());
        assert_eq!((rep.n, rep.solved, rep.failed), (5, 4, 1));
        assert_eq!(rep.overall.compared, 3);
        // pitch errors {0, 2, 0}; yaw {0, 0.5, 4}; roll {0, 0, 1}.
        assert!((rep.axes.pitch.mae - 2.0 / 3.0).abs() < 1e-12);
        assert!((rep.axes.yaw.mae - 1.5).abs() < 1e-12);
        assert!((rep.axes.yaw.median - 0.5).abs() < 1e-12);
        // numpy: percentile([0, 0.5, 4], 95) = 0.5 + 0.9 * 3.5 = 3.65.
        assert!((rep.axes.yaw.p95 - 3.65).abs() < 1e-12);
        assert!((rep.axes.roll.max - 1.0).abs() < 1e-12);
        // Only a.jpg has all three axes within 1 deg.
        assert!((rep.within_tolerance - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(rep.worst.len(), 2);
        assert_eq!(rep.worst[0].image, "c.jpg");
        assert_eq!(rep.worst[1].image, "b.jpg");
        let test = &rep.splits["test"];
        assert_eq!(
            (test.n, test.solved, test.failed, test.compared),
            (3, 2, 1, 1)
        );
        assert!((test.axes.yaw.mae - 4.0).abs() < 1e-12);
    }

    #[test]
    fn json_has_the_issue_keys() {
        let rep = summarize(&rows(), 1.0, 5, &Convention::paper());
        let v: serde_json::Value =
            serde_json::from_str(&crate::render::render(&rep, crate::render::Format::Json))
                .unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut want = vec![
            "n",
            "solved",
            "failed",
            "tolerance_deg",
            "within_tolerance",
            "convention",
            "axes",
            "splits",
            "worst",
            // The notes under the tables, added to every report's JSON (issue 15).
            "notes",
        ];
        want.sort();
        let mut got = keys.clone();
        got.sort();
        assert_eq!(got, want);
        assert_eq!(v["convention"], "paper");
        assert!(v["axes"]["yaw"]["p95"].is_number());
        assert!(v["splits"]["train"]["axes"]["roll"]["mae"].is_number());
        let w = &v["worst"][0];
        assert_eq!(w["image"], "c.jpg");
        assert_eq!(w["derived"]["yaw"], -177.0);
        assert_eq!(w.as_object().unwrap().len(), 3);
    }

    #[test]
    fn auto_finds_a_sign_flip_and_a_swap() {
        // Stored labels are the paper's angles with yaw negated and pitch/yaw swapped.
        let raws = [
            (170.0, 20.0, 5.0),
            (-160.0, -40.0, 12.0),
            (150.0, 60.0, -20.0),
        ];
        let target = Convention {
            signs: [1, -1, 1],
            fix: Fix::Mirror,
            swap_pitch_yaw: true,
        };
        let rows: Vec<RederiveRow> = raws
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let raw = EulerAngles::new(r.0, r.1, r.2);
                let s = target.apply(raw);
                RederiveRow {
                    split: Split::Train,
                    image: format!("{i}.jpg"),
                    stored: Some(s),
                    result: Ok(derivation(raw, DeriveStatus::Ok)),
                    robust: None,
                }
            })
            .collect();
        // Hand check of one: raw (170, 20, 5) -> mirror (10, 20, 5) -> yaw negated (10, -20, 5)
        // -> swapped (-20, 10, 5).
        assert_eq!(rows[0].stored, Some(EulerAngles::new(-20.0, 10.0, 5.0)));
        let (best, rep) = best_convention(&rows, 1.0, 3, &Convention::candidates());
        assert_eq!(best, target);
        assert!(rep.axes.mean_mae() < 1e-12);
        assert_eq!(rep.within_tolerance, 1.0);
        assert_eq!(
            rep.convention,
            "pitch+ yaw- roll+ fix=mirror swap=pitch-yaw"
        );
        let paper = summarize(&rows, 1.0, 3, &Convention::paper());
        assert!(paper.axes.mean_mae() > 5.0);
    }

    #[test]
    fn candidates_are_distinct_and_paper_first() {
        let c = Convention::candidates();
        assert_eq!(c.len(), 32);
        assert_eq!(c[0], Convention::paper());
        for i in 0..c.len() {
            for j in 0..i {
                assert_ne!(c[i], c[j]);
            }
        }
    }

    #[test]
    fn csv_rows() {
        assert_eq!(
            csv_header(),
            "split,image,stored_pitch,stored_yaw,stored_roll,derived_pitch,derived_yaw,derived_roll,reproj_rmse_px,status"
        );
        let r = rows();
        let rec = csv_record(&r[0], &Convention::paper());
        assert_eq!(rec[0], "train");
        assert_eq!(rec[5], "10.000000");
        assert_eq!(rec[9], "ok");
        let rec = csv_record(&r[3], &Convention::paper());
        assert_eq!(rec[9], "failed: degenerate points: collinear");
        assert_eq!(rec[5], "");
        assert_eq!(rec.len(), 10);
        let table = crate::render::render(
            &summarize(&r, 1.0, 2, &Convention::paper()),
            crate::render::Format::Table,
        );
        assert!(table.contains("c.jpg"));
    }
}
