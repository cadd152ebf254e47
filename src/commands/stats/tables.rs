//! The stats report as tables (for table, CSV and Markdown output).

use super::histogram::label;
use super::summary::{CountSummary, Summary};
use super::{SplitStats, StatsReport};
use crate::render::{Cell, Column, Report, Table};

/// Decimals for angles (degrees).
const DEG: usize = 3;
/// Decimals for pixel sizes.
const PX: usize = 2;
/// Decimals for ratios and shares.
const RATIO: usize = 4;
/// What a missing label prints as.
const NOT_GIVEN: &str = "(not given)";

impl Report for StatsReport {
    fn tables(&self) -> Vec<Table> {
        let mut out = vec![
            self.counts_table(),
            self.distributions_table(),
            self.histogram_table(),
        ];
        out.extend(self.joint_tables());
        out.push(self.uploaders_table());
        out.push(self.licenses_table());
        out.push(self.years_table());
        out
    }

    fn notes(&self) -> Vec<String> {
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

/// The mean, min, median and max of a count, by the words of their rows.
fn count_cells(c: &CountSummary) -> [(&'static str, Cell); 4] {
    let int = |v: Option<u64>| v.map_or(Cell::Missing, Cell::Count);
    [
        ("mean", Cell::num_opt(c.mean, DEG)),
        ("min", int(c.min)),
        ("median", Cell::num_opt(c.median, 1)),
        ("max", int(c.max)),
    ]
}

/// The count of `key` among a split's `list` (0 when absent).
fn count_of<T, K: PartialEq>(list: &[T], key: &K, f: impl Fn(&T) -> (&K, u64)) -> Cell {
    Cell::count(
        list.iter()
            .map(&f)
            .find(|(k, _)| *k == key)
            .map_or(0, |(_, c)| c),
    )
}

impl StatsReport {
    fn counts_table(&self) -> Table {
        let sp = self.splits.named();
        let mut t = Table::new(
            "counts",
            Some("Counts"),
            ["quantity", "train", "test", "all"].map(Column::new),
        );
        let mut row = |person: &str, data: &str, f: &dyn Fn(&SplitStats) -> Cell| {
            let mut r = vec![Cell::label(person, data)];
            r.extend(sp.iter().map(|(_, s)| f(s)));
            t.push(r);
        };
        row("head images", "head_images", &|s| {
            Cell::count(s.head_images)
        });
        row("source images", "source_images", &|s| {
            Cell::count(s.source_images)
        });
        row("uploaders", "uploaders", &|s| Cell::count(s.uploaders));
        row("head images with a pose", "head_images_with_pose", &|s| {
            Cell::count(s.coverage.heads_with_pose)
        });
        row(
            "head images linked to a source",
            "head_images_linked",
            &|s| Cell::count(s.coverage.heads_linked),
        );
        row(
            "source images with an uploader",
            "source_images_with_uploader",
            &|s| Cell::count(s.coverage.sources_with_uploader),
        );
        type Of = fn(&SplitStats) -> &CountSummary;
        let summaries: [(&str, &str, Of); 3] = [
            (
                "head images per source image",
                "head_images_per_source",
                |s| &s.head_images_per_source,
            ),
            (
                "source images per uploader",
                "source_images_per_uploader",
                |s| &s.images_per_uploader.source_images,
            ),
            (
                "head images per uploader",
                "head_images_per_uploader",
                |s| &s.images_per_uploader.head_images,
            ),
        ];
        for (person, data, of) in summaries {
            for (i, (stat, _)) in count_cells(&CountSummary::default()).iter().enumerate() {
                row(
                    &format!("{person}, {stat}"),
                    &format!("{data}_{stat}"),
                    &|s| count_cells(of(s))[i].1.clone(),
                );
            }
        }
        row("|yaw| > 45, head images", "yaw_abs_gt_45_count", &|s| {
            Cell::count(s.yaw_abs_gt_45.count)
        });
        row("|yaw| > 45, share", "yaw_abs_gt_45_share", &|s| {
            Cell::num_opt(s.yaw_abs_gt_45.share, RATIO)
        });
        row("|yaw| > 60, head images", "yaw_abs_gt_60_count", &|s| {
            Cell::count(s.yaw_abs_gt_60.count)
        });
        row("|yaw| > 60, share", "yaw_abs_gt_60_share", &|s| {
            Cell::num_opt(s.yaw_abs_gt_60.share, RATIO)
        });
        t
    }

    fn distributions_table(&self) -> Table {
        let mut columns = vec![
            Column::new("split"),
            Column::new("quantity"),
            Column::new("n"),
        ];
        columns.extend(
            Summary::default()
                .named()
                .iter()
                .map(|(n, _)| Column::new(n)),
        );
        let mut t = Table::new("distributions", Some("Distributions"), columns);
        for (split, s) in self.splits.named() {
            let rows: [(&str, &str, &Summary, usize); 7] = [
                ("yaw", "yaw", &s.angles.yaw.summary, DEG),
                ("pitch", "pitch", &s.angles.pitch.summary, DEG),
                ("roll", "roll", &s.angles.roll.summary, DEG),
                ("image width (px)", "image_width_px", &s.image_width, PX),
                ("image height (px)", "image_height_px", &s.image_height, PX),
                (
                    "bbox width / image width",
                    "bbox_width_over_image_width",
                    &s.bbox_rel_width,
                    RATIO,
                ),
                (
                    "bbox height / image height",
                    "bbox_height_over_image_height",
                    &s.bbox_rel_height,
                    RATIO,
                ),
            ];
            for (person, data, sum, d) in rows {
                let mut r = vec![
                    Cell::text(split),
                    Cell::label(person, data),
                    Cell::count(sum.n),
                ];
                r.extend(sum.named().iter().map(|(_, v)| Cell::num_opt(*v, d)));
                t.push(r);
            }
        }
        t
    }

    fn histogram_table(&self) -> Table {
        let all = &self.splits.all.angles;
        let width = all
            .yaw
            .histogram
            .get(1)
            .and_then(|b| Some(b.hi? - b.lo?))
            .unwrap_or(f64::NAN);
        let mut columns = vec![
            Column::person_only("bin"),
            Column::new("lo"),
            Column::new("hi"),
        ];
        for (angle, _) in all.named() {
            for (split, _) in self.splits.named() {
                columns.push(Column::named(
                    &format!("{angle} {split}"),
                    &format!("{angle}_{split}"),
                ));
            }
        }
        let title = format!("Angle histograms (head images; bin width {width})");
        let mut t = Table::new("histograms", Some(&title), columns)
            .data_title(Some("Angle histograms (head images)"));
        for (i, b) in all.yaw.histogram.iter().enumerate() {
            let mut r = vec![
                Cell::text(label(b.lo, b.hi)),
                Cell::full_opt(b.lo),
                Cell::full_opt(b.hi),
            ];
            for (angle, _) in all.named() {
                for (_, s) in self.splits.named() {
                    let a = match angle {
                        "yaw" => &s.angles.yaw,
                        "pitch" => &s.angles.pitch,
                        _ => &s.angles.roll,
                    };
                    r.push(Cell::count(
                        a.histogram.get(i).map(|b| b.count).unwrap_or(0),
                    ));
                }
            }
            t.push(r);
        }
        t
    }

    /// Yaw × pitch: a matrix per split for people, one long table for machines.
    fn joint_tables(&self) -> Vec<Table> {
        let mut out = Vec::new();
        let mut long = Table::data(
            "yaw_pitch",
            Some("Yaw x pitch"),
            ["split", "yaw_lo", "yaw_hi", "pitch_lo", "pitch_hi", "count"].map(Column::new),
        );
        for (split, s) in self.splits.named() {
            let jt = &s.yaw_pitch;
            let mut columns = vec![Column::new("yaw \\ pitch")];
            columns.extend(jt.bins.iter().map(|b| Column::new(&label(b.lo, b.hi))));
            let title = format!("Yaw x pitch, {split} (rows yaw, columns pitch)");
            let mut t = Table::person(Some(&title), columns);
            for (y, row) in jt.bins.iter().zip(&jt.counts) {
                let mut r = vec![Cell::text(label(y.lo, y.hi))];
                r.extend(row.iter().map(|c| Cell::count(*c)));
                t.push(r);
                for (p, c) in jt.bins.iter().zip(row) {
                    long.push([
                        Cell::text(split),
                        Cell::full_opt(y.lo),
                        Cell::full_opt(y.hi),
                        Cell::full_opt(p.lo),
                        Cell::full_opt(p.hi),
                        Cell::count(*c),
                    ]);
                }
            }
            out.push(t);
        }
        out.push(long);
        out
    }

    fn uploaders_table(&self) -> Table {
        let mut t = Table::new(
            "uploaders",
            Some("Top uploaders"),
            [
                Column::new("split"),
                Column::new("rank"),
                Column::new("uploader"),
                Column::person_only("in splits"),
                Column::data_only("in_train"),
                Column::data_only("in_test"),
                Column::named("source images", "source_images"),
                Column::named("head images", "head_images"),
            ],
        );
        for (split, s) in self.splits.named() {
            for (i, u) in s.images_per_uploader.top.iter().enumerate() {
                let in_splits: Vec<&str> = u.splits.iter().map(|x| x.name()).collect();
                t.push([
                    Cell::text(split),
                    Cell::count(i + 1),
                    Cell::text(&u.uploader),
                    Cell::text(in_splits.join("+")),
                    Cell::text(u.splits.contains(&crate::Split::Train).to_string()),
                    Cell::text(u.splits.contains(&crate::Split::Test).to_string()),
                    Cell::count(u.source_images),
                    Cell::count(u.head_images),
                ]);
            }
        }
        t
    }

    fn licenses_table(&self) -> Table {
        let mut t = Table::new(
            "licenses",
            Some("Licences (source images)"),
            [
                Column::named("licence", "license"),
                Column::new("train"),
                Column::new("test"),
                Column::new("all"),
            ],
        );
        for l in &self.splits.all.licenses {
            let mut r = vec![l
                .license
                .as_ref()
                .map_or(Cell::label(NOT_GIVEN, ""), Cell::text)];
            for (_, s) in self.splits.named() {
                r.push(count_of(&s.licenses, &l.license, |x| (&x.license, x.count)));
            }
            t.push(r);
        }
        t
    }

    fn years_table(&self) -> Table {
        let mut t = Table::new(
            "capture_years",
            Some("Capture years (source images)"),
            ["year", "train", "test", "all"].map(Column::new),
        );
        for y in &self.splits.all.capture_years {
            let mut r = vec![y
                .year
                .map_or(Cell::label(NOT_GIVEN, ""), |v| Cell::text(v.to_string()))];
            for (_, s) in self.splits.named() {
                r.push(count_of(&s.capture_years, &y.year, |x| (&x.year, x.count)));
            }
            t.push(r);
        }
        t
    }
}
