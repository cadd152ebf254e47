//! The tables of `bengal-hp inspect`: its [`InspectReport`] through the render layer,
//! as every other command's report.

use super::*;
use crate::render::{Cell, Column, Table};

impl Report for InspectReport {
    fn tables(&self) -> Vec<Table> {
        // For people a table per key set, its files in the title; for machines one
        // table of every key, its set in columns of its own.
        let mut out = Vec::new();
        let mut keys = Table::data(
            "keys",
            Some("Keys"),
            [
                "key_set",
                "files",
                "example",
                "key",
                "dtype",
                "shape",
                "detected_as",
                "problem",
            ]
            .map(Column::new),
        );
        for (i, set) in self.key_sets.iter().enumerate() {
            let title = format!(
                "Key set {} of {}: {} file(s), e.g. {}",
                i + 1,
                self.key_sets.len(),
                set.files,
                set.example
            );
            let mut t = Table::person(
                Some(&title),
                ["key", "dtype", "shape", "detected as", "problem"].map(Column::new),
            );
            for k in &set.keys {
                let cells = [
                    Cell::text(&k.name),
                    Cell::text(&k.dtype),
                    Cell::text(shape_text(&k.shape)),
                    Cell::text(
                        serde_json::to_value(k.role)
                            .ok()
                            .and_then(|v| v.as_str().map(str::to_string))
                            .unwrap_or_default(),
                    ),
                    Cell::text(k.problem.clone().unwrap_or_default()),
                ];
                let mut row = vec![
                    Cell::count(i + 1),
                    Cell::count(set.files),
                    Cell::text(&set.example),
                ];
                row.extend(cells.iter().cloned());
                keys.push(row);
                t.push(cells);
            }
            out.push(t);
        }
        out.push(keys);
        out.push(self.schema_table());
        let mut cols = Table::data(
            "columns",
            Some("Metadata columns"),
            ["split", "rows", "field", "column"].map(Column::new),
        );
        for c in &self.csv {
            let mut t = Table::person(
                Some(&format!("{}.csv: {} rows", c.split, c.rows)),
                ["field", "column"].map(Column::new),
            );
            for (f, col) in &c.columns {
                let column = col
                    .as_ref()
                    .map_or(Cell::label("(not found)", ""), Cell::text);
                t.push([Cell::text(f), column.clone()]);
                cols.push([
                    Cell::text(c.split.name()),
                    Cell::count(c.rows),
                    Cell::text(f),
                    column,
                ]);
            }
            out.push(t);
        }
        out.push(cols);
        let mut u = Table::data(
            "unreadable",
            Some("Unreadable files"),
            [Column::new("file")],
        );
        for f in &self.unreadable {
            u.push([Cell::text(f)]);
        }
        out.push(u);
        out
    }

    fn notes(&self) -> Vec<String> {
        let mut n = self.readings.clone();
        if let Some(keys) = &self.demo_reads {
            n.push(if keys.is_empty() {
                "demo.py reads no npz key by name".to_string()
            } else {
                format!("demo.py reads: {}", keys.join(", "))
            });
        }
        for set in &self.key_sets {
            for k in set.keys.iter().filter(|k| k.problem.is_some()) {
                n.push(format!(
                    "{} file(s) hold key {:?} that cannot be read, e.g. {}",
                    set.files, k.name, set.example
                ));
            }
        }
        if self.unreadable_count > 0 {
            n.push(format!(
                "{} file(s) could not be read:",
                self.unreadable_count
            ));
            n.extend(self.unreadable.iter().map(|u| format!("  {u}")));
        }
        n
    }
}

impl InspectReport {
    /// The schema detected: one row per key for machines; for people the
    /// angles, the mesh's coverage and the box's format beside their keys.
    fn schema_table(&self) -> Table {
        let mut s = Table::new(
            "schema",
            Some("Schema"),
            [Column::new("field"), Column::named("key", "value")],
        );
        let Some(sc) = &self.schema else {
            s.push([
                Cell::text("error"),
                Cell::text(self.schema_error.clone().unwrap_or_default()),
            ]);
            return s;
        };
        s.push([Cell::text("landmarks"), Cell::text(&sc.landmarks)]);
        s.push([
            Cell::text("mesh"),
            match (&sc.mesh, sc.mesh_files) {
                (Some(m), Some(c)) => {
                    Cell::label(format!("{m} (in {} of {} files)", c.files, c.of), m)
                }
                (Some(m), None) => Cell::text(m),
                (None, _) => Cell::Missing,
            },
        ]);
        if let Some(c) = sc.mesh_files {
            s.push_data([Cell::text("mesh_files"), Cell::count(c.files)]);
            s.push_data([Cell::text("mesh_files_of"), Cell::count(c.of)]);
        }
        let bbox_format = format!("{:?}", sc.bbox_format).to_lowercase();
        s.push([
            Cell::text("bbox"),
            sc.bbox.as_ref().map_or(Cell::Missing, |b| {
                Cell::label(format!("{b} ({bbox_format})").to_lowercase(), b)
            }),
        ]);
        s.push_data([Cell::text("bbox_format"), Cell::text(bbox_format)]);
        match &sc.angles {
            None => s.push_person([Cell::text("angles"), Cell::Missing]),
            Some(crate::release::schema::AngleSource::Named { pitch, yaw, roll }) => {
                s.push_person([
                    Cell::text("angles"),
                    Cell::text(format!("pitch={pitch}, yaw={yaw}, roll={roll}")),
                ]);
                s.push_data([Cell::text("pitch"), Cell::text(pitch)]);
                s.push_data([Cell::text("yaw"), Cell::text(yaw)]);
                s.push_data([Cell::text("roll"), Cell::text(roll)]);
            }
            Some(crate::release::schema::AngleSource::Vector { key, order }) => {
                let names: Vec<&str> = order.iter().map(|a| a.name()).collect();
                s.push([
                    Cell::text("angles"),
                    Cell::label(format!("{key} as [{}]", names.join(", ")), key),
                ]);
                for (i, a) in names.iter().enumerate() {
                    s.push_data([Cell::text(format!("angles_{i}")), Cell::text(*a)]);
                }
            }
        }
        s
    }
}
