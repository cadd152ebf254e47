//! The tables of `rederive` (the [`Report`] rendering of [`RederiveReport`]).

use super::*;
use crate::render::{Cell, Column, Table};

impl Report for RederiveReport {
    fn tables(&self) -> Vec<Table> {
        let mut counts = Table::new(
            "samples",
            Some("Re-derived samples"),
            [
                Column::new("scope"),
                Column::new("n"),
                Column::new("solved"),
                Column::new("failed"),
                Column::named("behind camera", "behind_camera"),
                Column::new("compared"),
                Column::named("within tolerance", "within_tolerance"),
            ],
        );
        let mut axes = Table::new(
            "axes",
            Some(&format!(
                "Stored vs derived, degrees (convention: {})",
                self.convention
            )),
            [
                Column::new("scope"),
                Column::new("axis"),
                Column::named("MAE", "mae"),
                Column::new("median"),
                Column::new("p95"),
                Column::new("max"),
            ],
        )
        .data_title(Some("Stored vs derived, degrees"));
        let mut scopes: Vec<(&str, &Summary)> = vec![("all", &self.overall)];
        scopes.extend(self.splits.iter().map(|(k, v)| (k.as_str(), v)));
        for (name, s) in scopes {
            counts.push([
                Cell::text(name),
                Cell::count(s.n),
                Cell::count(s.solved),
                Cell::count(s.failed),
                Cell::count(s.behind_camera),
                Cell::count(s.compared),
                Cell::pct(s.within_tolerance, 2),
            ]);
            for a in Axis::ALL {
                let st = s.axes.get(a);
                axes.push([
                    Cell::text(name),
                    Cell::text(a.name()),
                    Cell::num(st.mae, 3),
                    Cell::num(st.median, 3),
                    Cell::num(st.p95, 3),
                    Cell::num(st.max, 3),
                ]);
            }
        }
        let mut worst = Table::new(
            "worst",
            Some("Worst agreement"),
            [
                Column::new("image"),
                Column::new("split"),
                Column::split(
                    "stored p/y/r",
                    &["stored_pitch", "stored_yaw", "stored_roll"],
                ),
                Column::split(
                    "derived p/y/r",
                    &["derived_pitch", "derived_yaw", "derived_roll"],
                ),
                Column::named("max error", "max_error"),
            ],
        );
        let pyr = |e: &EulerAngles| Cell::triple([e.pitch, e.yaw, e.roll], 1);
        for w in &self.worst {
            worst.push([
                Cell::text(&w.image),
                Cell::text(w.split.name()),
                pyr(&w.stored),
                pyr(&w.derived),
                Cell::num(w.error, 2),
            ]);
        }
        let mut robust = Table::new(
            "robust",
            Some("Robust solver beside the faithful one"),
            [Column::new("figure"), Column::new("value")],
        )
        .person_when_rows();
        if let Some(r) = &self.robust {
            for (person, data, v) in [
                ("solved", "solved", r.solved),
                ("failed", "failed", r.failed),
                (
                    "faithful behind camera",
                    "faithful_behind_camera",
                    r.faithful_behind_camera,
                ),
                (
                    "robust behind camera",
                    "robust_behind_camera",
                    r.behind_camera,
                ),
                (
                    "robust differs from faithful",
                    "robust_differs_from_faithful",
                    r.differs_from_faithful,
                ),
            ] {
                robust.push([Cell::label(person, data), Cell::count(v)]);
            }
            robust.push([
                Cell::label("within tolerance", "within_tolerance"),
                Cell::pct(r.within_tolerance, 2),
            ]);
            for a in Axis::ALL {
                let st = r.axes.get(a);
                // One row for people, one per figure for machines.
                robust.push_person([
                    Cell::text(format!("{} MAE / p95 / max", a.name())),
                    Cell::triple([st.mae, st.p95, st.max], 3),
                ]);
                for (stat, v) in [("mae", st.mae), ("p95", st.p95), ("max", st.max)] {
                    robust.push_data([Cell::text(format!("{}_{stat}", a.name())), Cell::full(v)]);
                }
            }
        }
        vec![counts, axes, worst, robust]
    }

    fn notes(&self) -> Vec<String> {
        vec![format!(
            "tolerance {} deg; within tolerance = all three axes within it, over compared samples",
            self.tolerance_deg
        )]
    }
}
