//! The `rederive --out` table: one CSV row per sample.

use super::*;

/// The header of `--out FILE.csv`.
pub const CSV_HEADER: [&str; 10] = [
    "split",
    "image",
    "stored_pitch",
    "stored_yaw",
    "stored_roll",
    "derived_pitch",
    "derived_yaw",
    "derived_roll",
    "reproj_rmse_px",
    "status",
];

/// The `--out` header as one comma-separated line (no newline).
pub fn csv_header() -> String {
    CSV_HEADER.join(",")
}

/// One `--out` record for a row: empty fields where there is no value; status `ok`,
/// `behind_camera` or `failed: REASON`.
pub fn csv_record(row: &RederiveRow, convention: &Convention) -> Vec<String> {
    let f = |v: f64| format!("{v:.6}");
    let mut rec = vec![row.split.name().to_string(), row.image.clone()];
    match row.stored {
        Some(s) => rec.extend([f(s.pitch), f(s.yaw), f(s.roll)]),
        None => rec.extend([String::new(), String::new(), String::new()]),
    }
    rec.extend(derivation_fields(&row.result, convention));
    rec
}

/// The extra `--out` columns with `--solver robust`, after [`CSV_HEADER`].
pub const CSV_ROBUST_HEADER: [&str; 5] = [
    "robust_pitch",
    "robust_yaw",
    "robust_roll",
    "robust_reproj_rmse_px",
    "robust_status",
];

pub(super) fn derivation_fields(
    result: &Result<Derivation, SampleError>,
    convention: &Convention,
) -> [String; 5] {
    let f = |v: f64| format!("{v:.6}");
    match result {
        Ok(d) => {
            let a = convention.apply(d.raw);
            [
                f(a.pitch),
                f(a.yaw),
                f(a.roll),
                f(d.reproj_rmse_px),
                d.status.name().to_string(),
            ]
        }
        Err(e) => [
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            format!("failed: {e}"),
        ],
    }
}

/// The `--out` table: [`CSV_HEADER`] and one [`csv_record`] per row; when any row
/// carries a robust result, the [`CSV_ROBUST_HEADER`] columns follow.
pub fn out_table(rows: &[RederiveRow], convention: &Convention) -> TableData {
    let with_robust = rows.iter().any(|r| r.robust.is_some());
    let mut header: Vec<&str> = CSV_HEADER.to_vec();
    if with_robust {
        header.extend(CSV_ROBUST_HEADER);
    }
    let mut t = TableData::new(None, header).named("rows");
    for row in rows {
        let mut rec = csv_record(row, convention);
        if with_robust {
            match &row.robust {
                Some(r) => rec.extend(derivation_fields(r, convention)),
                None => rec.extend(std::iter::repeat_n(String::new(), 5)),
            }
        }
        t.push(rec);
    }
    t
}

/// The whole `--out` file: [`out_table`] as CSV through the render layer (quoted
/// where needed).
pub fn csv_document(rows: &[RederiveRow], convention: &Convention) -> crate::Result<Vec<u8>> {
    let opts = crate::render::RenderOptions {
        format: crate::render::Format::Csv,
        ..Default::default()
    };
    Ok(crate::render::render_table(&out_table(rows, convention), &opts).into_bytes())
}
