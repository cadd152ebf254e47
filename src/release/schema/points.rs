//! How a points array's shape reads as `count` rows of 2 or 3 coordinates.

use serde::Serialize;

/// How a stored points array maps to `count` rows of `cols` coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum PointLayout {
    /// `(count, cols)`: as stored.
    Rows,
    /// `(cols, count)`: one row per coordinate, read transposed.
    Transposed,
    /// `(count * cols,)`: read as numpy's `reshape(count, cols)`, i.e.
    /// x0, y0, x1, y1, … (x0, y0, z0, x1, … for three columns).
    Flat,
}

/// The point count, the columns and the layout of a points array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct PointShape {
    /// Rows (68, 478 or 468).
    pub count: usize,
    /// Coordinates per point (2 or 3).
    pub cols: usize,
    /// How the stored shape maps to rows.
    pub layout: PointLayout,
}

/// Reads a squeezed shape as `count` points of 2 or 3 coordinates, `count` one of
/// `counts`: `(n, c)` as stored, `(c, n)` transposed, `(n * c,)` as numpy's
/// `reshape(n, c)`. The flat lengths of the counts used (68: 136, 204; 478: 956,
/// 1434; 468: 936, 1404) are all distinct and none is a bbox (4) or an angle
/// vector (3), so a flat vector is never read as two things.
pub(crate) fn point_shape(squeezed: &[usize], counts: &[usize]) -> Option<PointShape> {
    let shape = |count, cols, layout| {
        Some(PointShape {
            count,
            cols,
            layout,
        })
    };
    match *squeezed {
        [n, c] if counts.contains(&n) && (c == 2 || c == 3) => shape(n, c, PointLayout::Rows),
        [c, n] if counts.contains(&n) && (c == 2 || c == 3) => shape(n, c, PointLayout::Transposed),
        [len] => counts.iter().find_map(|&n| {
            [2, 3]
                .into_iter()
                .find(|&c| n * c == len)
                .and_then(|c| shape(n, c, PointLayout::Flat))
        }),
        _ => None,
    }
}

/// The landmark count.
pub(crate) const LANDMARK_COUNTS: &[usize] = &[68];
/// The mesh point counts (MediaPipe with and without the iris points).
pub(crate) const MESH_COUNTS: &[usize] = &[478, 468];

impl PointShape {
    /// How a stored `shape` was read, when not as stored: `"(2, 68) read
    /// transposed as (68, 2)"`, `"(136,) read as reshape(68, 2): x0, y0, x1, y1, …"`.
    pub fn reading(&self, shape: &[usize]) -> Option<String> {
        let stored = shape_text(shape);
        let rows = format!("({}, {})", self.count, self.cols);
        match self.layout {
            PointLayout::Rows => None,
            PointLayout::Transposed => Some(format!("{stored} read transposed as {rows}")),
            PointLayout::Flat => Some(format!(
                "{stored} read as numpy's reshape{rows}: x0, y0, {}x1, …",
                if self.cols == 3 { "z0, " } else { "" }
            )),
        }
    }
}

/// `(68, 2)`, `(136,)`, `()`: a shape as numpy prints it.
pub(crate) fn shape_text(shape: &[usize]) -> String {
    match shape {
        [] => "()".into(),
        [d] => format!("({d},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
