//! The stats report as tables (for table, CSV and Markdown output).

use super::histogram::label;
use super::summary::{CountSummary, Summary};
use super::{SplitStats, StatsReport};
use crate::render::{fmt_opt, num_opt, Report, TableData};

/// Decimals for angles (degrees).
const DEG: usize = 3;
/// Decimals for pixel sizes.
const PX: usize = 2;
/// Decimals for ratios and shares.
const RATIO: usize = 4;
/// What a missing label prints as.
const NOT_GIVEN: &str = "(not given)";

impl StatsReport {
    pub(crate) fn person_v0(&self) -> Vec<TableData> {
        let mut out = vec![self.counts_table(), self.distributions_table()];
        out.push(self.histogram_table());
        for (name, s) in self.splits.named() {
            out.push(joint_table(name, s));
        }
        out.push(self.uploaders_table());
        out.push(self.licenses_table());
        out.push(self.years_table());
        out
    }

    fn data_v0(&self) -> Vec<TableData> {
        self.data()
    }

    fn notes_v0(&self) -> Vec<String> {
        let c = &self.splits.all.coverage;
        let a = &self.splits.all;
        let mut n = Vec::new();
        if c.heads_with_pose < a.head_images {
            n.push(format!(
                "{} of {} head images have no usable pose and are left out of the angle statistics",
                a.head_images - c.heads_with_pose,
                a.head_images
            ));
        }
        if c.heads_linked < a.head_images {
            n.push(format!(
                "{} of {} head images are not linked to a listed source image",
                a.head_images - c.heads_linked,
                a.head_images
            ));
        }
        if c.duplicate_source_rows > 0 {
            n.push(format!(
                "{} repeated metadata rows were counted once",
                c.duplicate_source_rows
            ));
        }
        n
    }
}

fn count_cells(c: &CountSummary) -> [(&'static str, String); 4] {
    [
        ("mean", fmt_opt(c.mean, DEG)),
        (
            "min",
            c.min.map(|v| v.to_string()).unwrap_or_else(|| "-".into()),
        ),
        ("median", fmt_opt(c.median, 1)),
        (
            "max",
            c.max.map(|v| v.to_string()).unwrap_or_else(|| "-".into()),
        ),
    ]
}

impl StatsReport {
    fn counts_table(&self) -> TableData {
        let sp = self.splits.named();
        let mut t = TableData::new(Some("Counts"), ["quantity", "train", "test", "all"]);
        let mut row = |name: &str, f: &dyn Fn(&SplitStats) -> String| {
            let mut r = vec![name.to_string()];
            r.extend(sp.iter().map(|(_, s)| f(s)));
            t.push(r);
        };
        row("head images", &|s| s.head_images.to_string());
        row("source images", &|s| s.source_images.to_string());
        row("uploaders", &|s| s.uploaders.to_string());
        row("head images with a pose", &|s| {
            s.coverage.heads_with_pose.to_string()
        });
        row("head images linked to a source", &|s| {
            s.coverage.heads_linked.to_string()
        });
        row("source images with an uploader", &|s| {
            s.coverage.sources_with_uploader.to_string()
        });
        for (i, stat) in ["mean", "min", "median", "max"].iter().enumerate() {
            row(&format!("head images per source image, {stat}"), &|s| {
                count_cells(&s.head_images_per_source)[i].1.clone()
            });
        }
        for (i, stat) in ["mean", "min", "median", "max"].iter().enumerate() {
            row(&format!("source images per uploader, {stat}"), &|s| {
                count_cells(&s.images_per_uploader.source_images)[i]
                    .1
                    .clone()
            });
        }
        for (i, stat) in ["mean", "min", "median", "max"].iter().enumerate() {
            row(&format!("head images per uploader, {stat}"), &|s| {
                count_cells(&s.images_per_uploader.head_images)[i].1.clone()
            });
        }
        row("|yaw| > 45, head images", &|s| {
            s.yaw_abs_gt_45.count.to_string()
        });
        row("|yaw| > 45, share", &|s| {
            fmt_opt(s.yaw_abs_gt_45.share, RATIO)
        });
        row("|yaw| > 60, head images", &|s| {
            s.yaw_abs_gt_60.count.to_string()
        });
        row("|yaw| > 60, share", &|s| {
            fmt_opt(s.yaw_abs_gt_60.share, RATIO)
        });
        t
    }

    fn distributions_table(&self) -> TableData {
        let mut header = vec!["split".to_string(), "quantity".into(), "n".into()];
        header.extend(
            Summary::default()
                .named()
                .iter()
                .map(|(n, _)| n.to_string()),
        );
        let mut t = TableData::new(Some("Distributions"), header);
        for (split, s) in self.splits.named() {
            let rows: [(&str, &Summary, usize); 7] = [
                ("yaw", &s.angles.yaw.summary, DEG),
                ("pitch", &s.angles.pitch.summary, DEG),
                ("roll", &s.angles.roll.summary, DEG),
                ("image width (px)", &s.image_width, PX),
                ("image height (px)", &s.image_height, PX),
                ("bbox width / image width", &s.bbox_rel_width, RATIO),
                ("bbox height / image height", &s.bbox_rel_height, RATIO),
            ];
            for (name, sum, d) in rows {
                let mut r = vec![split.to_string(), name.to_string(), sum.n.to_string()];
                r.extend(sum.named().iter().map(|(_, v)| fmt_opt(*v, d)));
                t.push(r);
            }
        }
        t
    }

    fn histogram_table(&self) -> TableData {
        let all = &self.splits.all.angles;
        let width = all
            .yaw
            .histogram
            .get(1)
            .and_then(|b| Some(b.hi? - b.lo?))
            .unwrap_or(f64::NAN);
        let mut header: Vec<String> = vec!["bin".into(), "lo".into(), "hi".into()];
        for (angle, _) in all.named() {
            for (split, _) in self.splits.named() {
                header.push(format!("{angle} {split}"));
            }
        }
        let title = format!("Angle histograms (head images; bin width {width})");
        let mut t = TableData::new(Some(&title), header);
        for (i, b) in all.yaw.histogram.iter().enumerate() {
            let mut r = vec![label(b.lo, b.hi), edge(b.lo), edge(b.hi)];
            for (angle, _) in all.named() {
                for (_, s) in self.splits.named() {
                    let a = match angle {
                        "yaw" => &s.angles.yaw,
                        "pitch" => &s.angles.pitch,
                        _ => &s.angles.roll,
                    };
                    r.push(a.histogram.get(i).map(|b| b.count).unwrap_or(0).to_string());
                }
            }
            t.push(r);
        }
        t
    }

    fn uploaders_table(&self) -> TableData {
        let mut t = TableData::new(
            Some("Top uploaders"),
            [
                "split",
                "rank",
                "uploader",
                "in splits",
                "source images",
                "head images",
            ],
        );
        for (split, s) in self.splits.named() {
            for (i, u) in s.images_per_uploader.top.iter().enumerate() {
                let in_splits: Vec<&str> = u.splits.iter().map(|x| x.name()).collect();
                t.push([
                    split.to_string(),
                    (i + 1).to_string(),
                    u.uploader.clone(),
                    in_splits.join("+"),
                    u.source_images.to_string(),
                    u.head_images.to_string(),
                ]);
            }
        }
        t
    }

    fn licenses_table(&self) -> TableData {
        let mut t = TableData::new(
            Some("Licences (source images)"),
            ["licence", "train", "test", "all"],
        );
        for l in &self.splits.all.licenses {
            let mut r = vec![l.license.clone().unwrap_or_else(|| NOT_GIVEN.into())];
            for (_, s) in self.splits.named() {
                let c = s
                    .licenses
                    .iter()
                    .find(|x| x.license == l.license)
                    .map(|x| x.count)
                    .unwrap_or(0);
                r.push(c.to_string());
            }
            t.push(r);
        }
        t
    }

    fn years_table(&self) -> TableData {
        let mut t = TableData::new(
            Some("Capture years (source images)"),
            ["year", "train", "test", "all"],
        );
        for y in &self.splits.all.capture_years {
            let mut r = vec![y
                .year
                .map(|v| v.to_string())
                .unwrap_or_else(|| NOT_GIVEN.into())];
            for (_, s) in self.splits.named() {
                let c = s
                    .capture_years
                    .iter()
                    .find(|x| x.year == y.year)
                    .map(|x| x.count)
                    .unwrap_or(0);
                r.push(c.to_string());
            }
            t.push(r);
        }
        t
    }
}

fn edge(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_else(|| "-".into())
}

fn joint_table(split: &str, s: &SplitStats) -> TableData {
    let jt = &s.yaw_pitch;
    let mut header = vec!["yaw \\ pitch".to_string()];
    header.extend(jt.bins.iter().map(|b| label(b.lo, b.hi)));
    let title = format!("Yaw x pitch, {split} (rows yaw, columns pitch)");
    let mut t = TableData::new(Some(&title), header);
    for (b, row) in jt.bins.iter().zip(&jt.counts) {
        let mut r = vec![label(b.lo, b.hi)];
        r.extend(row.iter().map(|c| c.to_string()));
        t.push(r);
    }
    t
}

impl StatsReport {
    /// The report's data tables: tidy, full precision (see [`Report::data_tables`]).
    pub fn data(&self) -> Vec<TableData> {
        let sp = self.splits.named();
        let cnt = |c: &CountSummary| {
            [
                ("mean", num_opt(c.mean)),
                ("min", c.min.map(|v| v.to_string()).unwrap_or_default()),
                ("median", num_opt(c.median)),
                ("max", c.max.map(|v| v.to_string()).unwrap_or_default()),
            ]
        };
        let mut counts =
            TableData::new(Some("Counts"), ["quantity", "train", "test", "all"]).named("counts");
        let mut row = |name: &str, f: &dyn Fn(&SplitStats) -> String| {
            let mut r = vec![name.to_string()];
            r.extend(sp.iter().map(|(_, s)| f(s)));
            counts.push(r);
        };
        row("head_images", &|s| s.head_images.to_string());
        row("source_images", &|s| s.source_images.to_string());
        row("uploaders", &|s| s.uploaders.to_string());
        row("head_images_with_pose", &|s| {
            s.coverage.heads_with_pose.to_string()
        });
        row("head_images_linked", &|s| {
            s.coverage.heads_linked.to_string()
        });
        row("source_images_with_uploader", &|s| {
            s.coverage.sources_with_uploader.to_string()
        });
        for i in 0..4 {
            let stat = cnt(&CountSummary::default())[i].0;
            row(&format!("head_images_per_source_{stat}"), &|s| {
                cnt(&s.head_images_per_source)[i].1.clone()
            });
        }
        for i in 0..4 {
            let stat = cnt(&CountSummary::default())[i].0;
            row(&format!("source_images_per_uploader_{stat}"), &|s| {
                cnt(&s.images_per_uploader.source_images)[i].1.clone()
            });
        }
        for i in 0..4 {
            let stat = cnt(&CountSummary::default())[i].0;
            row(&format!("head_images_per_uploader_{stat}"), &|s| {
                cnt(&s.images_per_uploader.head_images)[i].1.clone()
            });
        }
        row("yaw_abs_gt_45_count", &|s| {
            s.yaw_abs_gt_45.count.to_string()
        });
        row("yaw_abs_gt_45_share", &|s| num_opt(s.yaw_abs_gt_45.share));
        row("yaw_abs_gt_60_count", &|s| {
            s.yaw_abs_gt_60.count.to_string()
        });
        row("yaw_abs_gt_60_share", &|s| num_opt(s.yaw_abs_gt_60.share));

        let mut header = vec!["split".to_string(), "quantity".into(), "n".into()];
        header.extend(
            Summary::default()
                .named()
                .iter()
                .map(|(n, _)| n.to_string()),
        );
        let mut dist = TableData::new(Some("Distributions"), header).named("distributions");
        for (split, s) in sp {
            let rows: [(&str, &Summary); 7] = [
                ("yaw", &s.angles.yaw.summary),
                ("pitch", &s.angles.pitch.summary),
                ("roll", &s.angles.roll.summary),
                ("image_width_px", &s.image_width),
                ("image_height_px", &s.image_height),
                ("bbox_width_over_image_width", &s.bbox_rel_width),
                ("bbox_height_over_image_height", &s.bbox_rel_height),
            ];
            for (name, sum) in rows {
                let mut r = vec![split.to_string(), name.to_string(), sum.n.to_string()];
                r.extend(sum.named().iter().map(|(_, v)| num_opt(*v)));
                dist.push(r);
            }
        }

        let all = &self.splits.all.angles;
        let mut header: Vec<String> = vec!["lo".into(), "hi".into()];
        for (angle, _) in all.named() {
            for (split, _) in sp {
                header.push(format!("{angle}_{split}"));
            }
        }
        let mut hist =
            TableData::new(Some("Angle histograms (head images)"), header).named("histograms");
        for (i, b) in all.yaw.histogram.iter().enumerate() {
            let mut r = vec![num_opt(b.lo), num_opt(b.hi)];
            for (angle, _) in all.named() {
                for (_, s) in sp {
                    let a = match angle {
                        "yaw" => &s.angles.yaw,
                        "pitch" => &s.angles.pitch,
                        _ => &s.angles.roll,
                    };
                    r.push(a.histogram.get(i).map(|b| b.count).unwrap_or(0).to_string());
                }
            }
            hist.push(r);
        }

        let mut joint = TableData::new(
            Some("Yaw x pitch"),
            ["split", "yaw_lo", "yaw_hi", "pitch_lo", "pitch_hi", "count"],
        )
        .named("yaw_pitch");
        for (split, s) in sp {
            let jt = &s.yaw_pitch;
            for (y, row) in jt.bins.iter().zip(&jt.counts) {
                for (p, c) in jt.bins.iter().zip(row) {
                    joint.push([
                        split.to_string(),
                        num_opt(y.lo),
                        num_opt(y.hi),
                        num_opt(p.lo),
                        num_opt(p.hi),
                        c.to_string(),
                    ]);
                }
            }
        }

        let mut up = TableData::new(
            Some("Top uploaders"),
            [
                "split",
                "rank",
                "uploader",
                "in_train",
                "in_test",
                "source_images",
                "head_images",
            ],
        )
        .named("uploaders");
        for (split, s) in sp {
            for (i, u) in s.images_per_uploader.top.iter().enumerate() {
                up.push([
                    split.to_string(),
                    (i + 1).to_string(),
                    u.uploader.clone(),
                    u.splits.contains(&crate::Split::Train).to_string(),
                    u.splits.contains(&crate::Split::Test).to_string(),
                    u.source_images.to_string(),
                    u.head_images.to_string(),
                ]);
            }
        }

        let mut lic = TableData::new(
            Some("Licences (source images)"),
            ["license", "train", "test", "all"],
        )
        .named("licenses");
        for l in &self.splits.all.licenses {
            let mut r = vec![l.license.clone().unwrap_or_default()];
            for (_, s) in sp {
                let c = s
                    .licenses
                    .iter()
                    .find(|x| x.license == l.license)
                    .map(|x| x.count)
                    .unwrap_or(0);
                r.push(c.to_string());
            }
            lic.push(r);
        }

        let mut years = TableData::new(
            Some("Capture years (source images)"),
            ["year", "train", "test", "all"],
        )
        .named("capture_years");
        for y in &self.splits.all.capture_years {
            let mut r = vec![y.year.map(|v| v.to_string()).unwrap_or_default()];
            for (_, s) in sp {
                let c = s
                    .capture_years
                    .iter()
                    .find(|x| x.year == y.year)
                    .map(|x| x.count)
                    .unwrap_or(0);
                r.push(c.to_string());
            }
            years.push(r);
        }
        vec![counts, dist, hist, joint, up, lic, years]
    }
}

impl Report for StatsReport {
    fn tables(&self) -> Vec<crate::render::Table> {
        crate::render::table::twins(self.person_v0(), self.data_v0())
    }

    fn notes(&self) -> Vec<String> {
        self.notes_v0()
    }
}
