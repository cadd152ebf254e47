//! The tables of `rederive` (the [`Report`] rendering of [`RederiveReport`]).

use super::*;

impl RederiveReport {
    fn person_v0(&self) -> Vec<TableData> {
        let mut counts = TableData::new(
            Some("Re-derived samples"),
            [
                "scope",
                "n",
                "solved",
                "failed",
                "behind camera",
                "compared",
                "within tolerance",
            ],
        );
        let mut axes = TableData::new(
            Some(&format!(
                "Stored vs derived, degrees (convention: {})",
                self.convention
            ) as &str),
            ["scope", "axis", "MAE", "median", "p95", "max"],
        );
        let mut scopes: Vec<(&str, &Summary)> = vec![("all", &self.overall)];
        scopes.extend(self.splits.iter().map(|(k, v)| (k.as_str(), v)));
        for (name, s) in scopes {
            counts.push([
                name.to_string(),
                s.n.to_string(),
                s.solved.to_string(),
                s.failed.to_string(),
                s.behind_camera.to_string(),
                s.compared.to_string(),
                fmt_pct(s.within_tolerance, 2),
            ]);
            for a in Axis::ALL {
                let st = s.axes.get(a);
                axes.push([
                    name.to_string(),
                    a.name().to_string(),
                    fmt_f(st.mae, 3),
                    fmt_f(st.median, 3),
                    fmt_f(st.p95, 3),
                    fmt_f(st.max, 3),
                ]);
            }
        }
        let mut worst = TableData::new(
            Some("Worst agreement"),
            [
                "image",
                "split",
                "stored p/y/r",
                "derived p/y/r",
                "max error",
            ],
        );
        let pyr = |e: &EulerAngles| format!("{:.1} / {:.1} / {:.1}", e.pitch, e.yaw, e.roll);
        for w in &self.worst {
            worst.push([
                w.image.clone(),
                w.split.name().to_string(),
                pyr(&w.stored),
                pyr(&w.derived),
                fmt_f(w.error, 2),
            ]);
        }
        let mut tables = vec![counts, axes, worst];
        if let Some(r) = &self.robust {
            let mut t = TableData::new(
                Some("Robust solver beside the faithful one"),
                ["figure", "value"],
            );
            t.push(["solved".to_string(), r.solved.to_string()]);
            t.push(["failed".to_string(), r.failed.to_string()]);
            t.push([
                "faithful behind camera".to_string(),
                r.faithful_behind_camera.to_string(),
            ]);
            t.push([
                "robust behind camera".to_string(),
                r.behind_camera.to_string(),
            ]);
            t.push([
                "robust differs from faithful".to_string(),
                r.differs_from_faithful.to_string(),
            ]);
            t.push([
                "within tolerance".to_string(),
                fmt_pct(r.within_tolerance, 2),
            ]);
            for a in Axis::ALL {
                let st = r.axes.get(a);
                t.push([
                    format!("{} MAE / p95 / max", a.name()),
                    format!(
                        "{} / {} / {}",
                        fmt_f(st.mae, 3),
                        fmt_f(st.p95, 3),
                        fmt_f(st.max, 3)
                    ),
                ]);
            }
            tables.push(t);
        }
        tables
    }

    fn data_v0(&self) -> Vec<TableData> {
        use crate::render::num;
        let mut counts = TableData::new(
            Some("Re-derived samples"),
            [
                "scope",
                "n",
                "solved",
                "failed",
                "behind_camera",
                "compared",
                "within_tolerance",
            ],
        )
        .named("samples");
        let mut axes = TableData::new(
            Some("Stored vs derived, degrees"),
            ["scope", "axis", "mae", "median", "p95", "max"],
        )
        .named("axes");
        let mut scopes: Vec<(&str, &Summary)> = vec![("all", &self.overall)];
        scopes.extend(self.splits.iter().map(|(k, v)| (k.as_str(), v)));
        for (name, s) in scopes {
            counts.push([
                name.to_string(),
                s.n.to_string(),
                s.solved.to_string(),
                s.failed.to_string(),
                s.behind_camera.to_string(),
                s.compared.to_string(),
                num(s.within_tolerance),
            ]);
            for a in Axis::ALL {
                let st = s.axes.get(a);
                axes.push([
                    name.to_string(),
                    a.name().to_string(),
                    num(st.mae),
                    num(st.median),
                    num(st.p95),
                    num(st.max),
                ]);
            }
        }
        let mut worst = TableData::new(
            Some("Worst agreement"),
            [
                "image",
                "split",
                "stored_pitch",
                "stored_yaw",
                "stored_roll",
                "derived_pitch",
                "derived_yaw",
                "derived_roll",
                "max_error",
            ],
        )
        .named("worst");
        for w in &self.worst {
            worst.push([
                w.image.clone(),
                w.split.name().to_string(),
                num(w.stored.pitch),
                num(w.stored.yaw),
                num(w.stored.roll),
                num(w.derived.pitch),
                num(w.derived.yaw),
                num(w.derived.roll),
                num(w.error),
            ]);
        }
        let mut robust = TableData::new(
            Some("Robust solver beside the faithful one"),
            ["figure", "value"],
        )
        .named("robust");
        if let Some(r) = &self.robust {
            for (k, v) in [
                ("solved", r.solved),
                ("failed", r.failed),
                ("faithful_behind_camera", r.faithful_behind_camera),
                ("robust_behind_camera", r.behind_camera),
                ("robust_differs_from_faithful", r.differs_from_faithful),
            ] {
                robust.push([k.to_string(), v.to_string()]);
            }
            robust.push(["within_tolerance".to_string(), num(r.within_tolerance)]);
            for a in Axis::ALL {
                let st = r.axes.get(a);
                for (stat, v) in [("mae", st.mae), ("p95", st.p95), ("max", st.max)] {
                    robust.push([format!("{}_{stat}", a.name()), num(v)]);
                }
            }
        }
        vec![counts, axes, worst, robust]
    }

    fn notes_v0(&self) -> Vec<String> {
        vec![format!(
            "tolerance {} deg; within tolerance = all three axes within it, over compared samples",
            self.tolerance_deg
        )]
    }
}

impl Report for RederiveReport {
    fn tables(&self) -> Vec<crate::render::Table> {
        crate::render::table::twins(self.person_v0(), self.data_v0())
    }

    fn notes(&self) -> Vec<String> {
        self.notes_v0()
    }
}
