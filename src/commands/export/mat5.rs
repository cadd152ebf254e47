//! MAT-files, level 5 (The MathWorks, "MAT-File Format", the Level 5 chapter): the
//! format SciPy's `loadmat` and MATLAB's `load` read, written here element by
//! element for what `--to 300w-lp` needs, real double matrices. A file is a
//! 128-byte header (116 bytes of text, an unused subsystem offset, version 0x0100,
//! the endian mark `IM`: little-endian) and one `miMATRIX` element per variable:
//! array flags (class `mxDOUBLE_CLASS`), dimensions, name and the real part, each
//! sub-element padded to 8 bytes, names and dimensions of at most 4 bytes in the
//! small data element form. No time, machine or path goes in: the bytes depend on
//! the values only.

/// Data types of the format's data elements.
const MI_INT8: u32 = 1;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
/// The array class of a double matrix.
const MX_DOUBLE_CLASS: u32 = 6;

/// One real double matrix: its name, `rows` × `cols`, values column-major.
#[derive(Debug, Clone, Copy)]
pub struct Matrix<'a> {
    /// The variable's name (ASCII).
    pub name: &'a str,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// `rows * cols` values, column by column.
    pub values: &'a [f64],
}

/// One data element: its tag and `data`, padded to a multiple of 8 bytes; data of
/// at most 4 bytes in the small form (type and size in one 4-byte tag).
fn element(out: &mut Vec<u8>, kind: u32, data: &[u8]) {
    if data.len() <= 4 && kind != MI_MATRIX {
        out.extend_from_slice(&(kind as u16).to_le_bytes());
        out.extend_from_slice(&(data.len() as u16).to_le_bytes());
        out.extend_from_slice(data);
        out.resize(out.len() + 4 - data.len(), 0);
        return;
    }
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out.resize(out.len() + (8 - data.len() % 8) % 8, 0);
}

/// The bytes of a MAT-file holding `vars`, its header text `text` (cut to 116
/// bytes, padded with spaces as MATLAB pads its own).
///
/// # Panics
/// When a matrix's values are not `rows * cols` many, or a size exceeds the
/// format's 32-bit fields (callers build them from fixed shapes).
pub fn file(text: &str, vars: &[Matrix<'_>]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut header = [b' '; 116];
    let t = &text.as_bytes()[..text.len().min(116)];
    header[..t.len()].copy_from_slice(t);
    out.extend_from_slice(&header);
    out.extend_from_slice(&[0; 8]);
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM");
    for m in vars {
        assert_eq!(m.values.len(), m.rows * m.cols, "{}: values", m.name);
        let mut body = Vec::new();
        let flags: Vec<u8> = [MX_DOUBLE_CLASS, 0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        element(&mut body, MI_UINT32, &flags);
        let dims: Vec<u8> = [m.rows, m.cols]
            .iter()
            .flat_map(|&d| i32::try_from(d).expect("dimension fits i32").to_le_bytes())
            .collect();
        element(&mut body, MI_INT32, &dims);
        element(&mut body, MI_INT8, m.name.as_bytes());
        let real: Vec<u8> = m.values.iter().flat_map(|v| v.to_le_bytes()).collect();
        element(&mut body, MI_DOUBLE, &real);
        out.extend_from_slice(&MI_MATRIX.to_le_bytes());
        out.extend_from_slice(&u32::try_from(body.len()).expect("fits u32").to_le_bytes());
        out.extend_from_slice(&body);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_are_padded_and_small_ones_packed() {
        let mut v = Vec::new();
        element(&mut v, MI_INT8, b"pt2d");
        assert_eq!(v, [1, 0, 4, 0, b'p', b't', b'2', b'd']);
        v.clear();
        element(&mut v, MI_INT8, b"Pose_Para");
        assert_eq!(v.len(), 8 + 16);
        assert_eq!(&v[..8], &[1, 0, 0, 0, 9, 0, 0, 0]);
        assert_eq!(&v[8..17], b"Pose_Para");
        assert!(v[17..].iter().all(|&b| b == 0));
    }

    #[test]
    fn a_file_reads_back_with_matrw() {
        let pose = [0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 0.0];
        let pts: Vec<f64> = (0..136).map(|i| i as f64 * 1.5 - 7.0).collect();
        let b = file(
            "MATLAB 5.0 MAT-file, test",
            &[
                Matrix {
                    name: "Pose_Para",
                    rows: 1,
                    cols: 7,
                    values: &pose,
                },
                Matrix {
                    name: "pt2d",
                    rows: 2,
                    cols: 68,
                    values: &pts,
                },
            ],
        );
        assert_eq!(
            b.len(),
            128 + (8 + 8 + 16 + 8 + 8 + 16 + 8 + 56) + (8 + 16 + 16 + 8 + 8 + 1088)
        );
        let m = matrw::load_matfile_from_u8(&b).unwrap();
        assert_eq!(m["Pose_Para"].dim(), [1, 7]);
        assert_eq!(m["Pose_Para"].to_vec::<f64>().unwrap(), pose);
        assert_eq!(m["pt2d"].dim(), [2, 68]);
        assert_eq!(m["pt2d"].to_vec::<f64>().unwrap(), pts);
    }
}
