//! The tables of `bengal-hp inspect`: its [`InspectReport`] through the render layer,
//! as every other command's report.

use super::*;

impl InspectReport {
    fn person_v0(&self) -> Vec<TableData> {
        let mut out = Vec::new();
        for (i, set) in self.key_sets.iter().enumerate() {
            let title = format!(
                "Key set {} of {}: {} file(s), e.g. {}",
                i + 1,
                self.key_sets.len(),
                set.files,
                set.example
            );
            let mut t = TableData::new(
                Some(&title),
                ["key", "dtype", "shape", "detected as", "problem"],
            );
            for k in &set.keys {
                t.push([
                    k.name.clone(),
                    k.dtype.clone(),
                    shape_text(&k.shape),
                    serde_json::to_value(k.role)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    k.problem.clone().unwrap_or_default(),
                ]);
            }
            out.push(t);
        }
        let mut s = TableData::new(Some("Schema"), ["field", "key"]);
        match &self.schema {
            Some(sc) => {
                s.push(["landmarks".to_string(), sc.landmarks.clone()]);
                s.push([
                    "mesh".to_string(),
                    match (&sc.mesh, sc.mesh_files) {
                        (Some(m), Some(c)) => format!("{m} (in {} of {} files)", c.files, c.of),
                        (Some(m), None) => m.clone(),
                        (None, _) => "-".into(),
                    },
                ]);
                s.push([
                    "bbox".to_string(),
                    sc.bbox
                        .as_ref()
                        .map(|b| format!("{b} ({:?})", sc.bbox_format).to_lowercase())
                        .unwrap_or_else(|| "-".into()),
                ]);
                let angles = match &sc.angles {
                    None => "-".to_string(),
                    Some(crate::schema::AngleSource::Named { pitch, yaw, roll }) => {
                        format!("pitch={pitch}, yaw={yaw}, roll={roll}")
                    }
                    Some(crate::schema::AngleSource::Vector { key, order }) => format!(
                        "{key} as [{}]",
                        order
                            .iter()
                            .map(|a| a.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                };
                s.push(["angles".to_string(), angles]);
            }
            None => s.push([
                "error".to_string(),
                self.schema_error.clone().unwrap_or_default(),
            ]),
        }
        out.push(s);
        for c in &self.csv {
            let mut t = TableData::new(
                Some(&format!("{}.csv: {} rows", c.split, c.rows)),
                ["field", "column"],
            );
            for (f, col) in &c.columns {
                t.push([
                    f.clone(),
                    col.clone().unwrap_or_else(|| "(not found)".into()),
                ]);
            }
            out.push(t);
        }
        out
    }

    fn data_v0(&self) -> Vec<TableData> {
        let mut keys = TableData::new(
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
            ],
        )
        .named("keys");
        for (i, set) in self.key_sets.iter().enumerate() {
            for k in &set.keys {
                keys.push([
                    (i + 1).to_string(),
                    set.files.to_string(),
                    set.example.clone(),
                    k.name.clone(),
                    k.dtype.clone(),
                    shape_text(&k.shape),
                    serde_json::to_value(k.role)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    k.problem.clone().unwrap_or_default(),
                ]);
            }
        }
        let mut s = TableData::new(Some("Schema"), ["field", "value"]).named("schema");
        match &self.schema {
            Some(sc) => {
                s.push(["landmarks".to_string(), sc.landmarks.clone()]);
                s.push(["mesh".to_string(), sc.mesh.clone().unwrap_or_default()]);
                if let Some(c) = sc.mesh_files {
                    s.push(["mesh_files".to_string(), c.files.to_string()]);
                    s.push(["mesh_files_of".to_string(), c.of.to_string()]);
                }
                s.push(["bbox".to_string(), sc.bbox.clone().unwrap_or_default()]);
                s.push([
                    "bbox_format".to_string(),
                    format!("{:?}", sc.bbox_format).to_lowercase(),
                ]);
                match &sc.angles {
                    None => {}
                    Some(crate::schema::AngleSource::Named { pitch, yaw, roll }) => {
                        s.push(["pitch".to_string(), pitch.clone()]);
                        s.push(["yaw".to_string(), yaw.clone()]);
                        s.push(["roll".to_string(), roll.clone()]);
                    }
                    Some(crate::schema::AngleSource::Vector { key, order }) => {
                        s.push(["angles".to_string(), key.clone()]);
                        for (i, a) in order.iter().enumerate() {
                            s.push([format!("angles_{i}"), a.name().to_string()]);
                        }
                    }
                }
            }
            None => s.push([
                "error".to_string(),
                self.schema_error.clone().unwrap_or_default(),
            ]),
        }
        let mut cols = TableData::new(
            Some("Metadata columns"),
            ["split", "rows", "field", "column"],
        )
        .named("columns");
        for c in &self.csv {
            for (f, col) in &c.columns {
                cols.push([
                    c.split.name().to_string(),
                    c.rows.to_string(),
                    f.clone(),
                    col.clone().unwrap_or_default(),
                ]);
            }
        }
        let mut u = TableData::new(Some("Unreadable files"), ["file"]).named("unreadable");
        for f in &self.unreadable {
            u.push([f.clone()]);
        }
        vec![keys, s, cols, u]
    }

    fn notes_v0(&self) -> Vec<String> {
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

impl Report for InspectReport {
    fn tables(&self) -> Vec<crate::render::Table> {
        crate::render::table::twins(self.person_v0(), self.data_v0())
    }

    fn notes(&self) -> Vec<String> {
        self.notes_v0()
    }
}
