//! Metadata CSVs as spreadsheets write them (issue 12): `;` and tab delimiters,
//! UTF-16 exports, appended blank rows, NFD text, repeated column names and names
//! damaged by a legacy code page. Each either reads exactly as the clean mini
//! release does, or fails naming the file, line, field and the fix.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::support::*;
use bengal_hp::release::metadata::{Encoding, Field};
use bengal_hp::release::Release;
use bengal_hp::Split;
use serde_json::Value;
use unicode_normalization::UnicodeNormalization;

/// `verify --expect mini --format json` on `root` with `extra` flags: (exit code, report).
fn verify_json(root: &Path, extra: &[&str]) -> (i32, Value) {
    let out = bin()
        .arg("verify")
        .arg(root)
        .arg("--expect")
        .arg(mini_profile())
        .args(["--format", "json"])
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!("not JSON ({e}): {stderr}");
    });
    (out.status.code().unwrap(), v)
}

/// Every check's status and actual figures, by id.
fn figures(v: &Value) -> BTreeMap<String, (Value, Value)> {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["id"].as_str().unwrap().to_string(),
                (c["status"].clone(), c["actual"].clone()),
            )
        })
        .collect()
}

/// Asserts `root` verifies exactly as the clean mini release: exit 0, every check
/// with the same status and figures (28 / 7 sources, 5 / 6 uploaders, 72 links).
/// Verify's figures equal the clean mini release's; returns the blank-row count
/// `counts.source_images` reports beside them (`null` when none were skipped).
fn assert_reads_like_clean(root: &Path, extra: &[&str]) -> Value {
    let (code, mut v) = verify_json(root, extra);
    let (clean_code, clean) = verify_json(&mini(), &[]);
    assert_eq!(clean_code, 0);
    assert_eq!(code, 0, "{v:#}");
    let mut blank = Value::Null;
    for c in v["checks"].as_array_mut().unwrap() {
        if c["id"] == "counts.source_images" {
            if let Some(b) = c["actual"]
                .as_object_mut()
                .unwrap()
                .remove("blank_rows_skipped")
            {
                blank = b;
            }
        }
    }
    assert_eq!(figures(&v), figures(&clean));
    let f = figures(&v);
    let actual = |id: &str| f[id].1.clone();
    assert_eq!(actual("counts.source_images")["train"], 28);
    assert_eq!(actual("counts.source_images")["test"], 7);
    assert_eq!(actual("counts.uploaders")["train"], 5);
    assert_eq!(actual("counts.uploaders")["test"], 6);
    assert_eq!(actual("links.head_to_source")["linked"], 72);
    blank
}

/// `stats --format json` split counts: [(sources, uploaders); train, test].
fn stats_counts(root: &Path, extra: &[&str]) -> [(u64, u64); 2] {
    let out = bin()
        .arg("stats")
        .arg(root)
        .args(["--format", "json"])
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["missing_data"]["metadata"], 0);
    ["train", "test"].map(|s| {
        let sp = &v["splits"][s];
        (
            sp["source_images"].as_u64().unwrap(),
            sp["uploaders"].as_u64().unwrap(),
        )
    })
}

/// The header and rows of one of the mini release's CSVs.
fn rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// CSV text with `delimiter` and CRLF line ends, quoting only where needed.
fn csv_text(header: &[String], rows: &[Vec<String>], delimiter: u8) -> String {
    let mut w = csv::WriterBuilder::new()
        .delimiter(delimiter)
        .terminator(csv::Terminator::CRLF)
        .from_writer(Vec::new());
    w.write_record(header).unwrap();
    for r in rows {
        w.write_record(r).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

fn utf16(text: &str, le: bool) -> Vec<u8> {
    let mut out: Vec<u8> = if le {
        vec![0xFF, 0xFE]
    } else {
        vec![0xFE, 0xFF]
    };
    for u in text.encode_utf16() {
        out.extend_from_slice(&if le { u.to_le_bytes() } else { u.to_be_bytes() });
    }
    out
}

/// A copy of the mini release in a fresh temporary folder.
fn copy() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    (tmp, root)
}

/// Rewrites both CSVs with `write(header, rows) -> bytes`.
fn rewrite_both(root: &Path, write: impl Fn(&[String], &[Vec<String>]) -> Vec<u8>) {
    for f in ["train.csv", "test.csv"] {
        let (h, r) = rows(&root.join(f));
        std::fs::write(root.join(f), write(&h, &r)).unwrap();
    }
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

/// The message of the first check whose examples or message name `needle`.
fn csv_message(v: &Value, needle: &str) -> String {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|c| {
            let mut m = vec![c["message"].as_str().unwrap().to_string()];
            m.extend(
                c["examples"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| e.as_str().unwrap_or_default().to_string()),
            );
            m
        })
        .find(|m| m.contains(needle))
        .unwrap_or_else(|| panic!("no check message holds {needle:?}: {v:#}"))
}

#[test]
fn semicolon_and_tab_delimited_csvs_read_like_the_clean_release() {
    for (d, name) in [(b';', ';'), (b'\t', '\t')] {
        let (_tmp, root) = copy();
        rewrite_both(&root, |h, r| csv_text(h, r, d).into_bytes());
        let text = std::fs::read_to_string(root.join("train.csv")).unwrap();
        // The descriptions hold commas: a comma-only reader would see ragged rows.
        assert!(text.lines().nth(1).unwrap().contains(','));
        assert_reads_like_clean(&root, &[]);
        assert_eq!(stats_counts(&root, &[]), [(28, 5), (7, 6)]);
        let m = Release::open(&root)
            .unwrap()
            .metadata(Split::Train)
            .unwrap();
        assert_eq!(m.dialect.delimiter, name);
    }
}

#[test]
fn excel_unicode_text_utf16_with_bom_reads_like_the_clean_release() {
    let (tmp, root) = copy();
    // train.csv: UTF-16LE, tab-separated (Excel's "Unicode text"); test.csv:
    // UTF-16BE, comma-separated.
    let (h, r) = rows(&root.join("train.csv"));
    std::fs::write(
        root.join("train.csv"),
        utf16(&csv_text(&h, &r, b'\t'), true),
    )
    .unwrap();
    let (h, r) = rows(&root.join("test.csv"));
    std::fs::write(root.join("test.csv"), utf16(&csv_text(&h, &r, b','), false)).unwrap();
    assert_reads_like_clean(&root, &[]);
    let release = Release::open(&root).unwrap();
    let tr = release.metadata(Split::Train).unwrap();
    let te = release.metadata(Split::Test).unwrap();
    assert_eq!(
        (tr.dialect.encoding, tr.dialect.delimiter),
        (Encoding::Utf16Le, '\t')
    );
    assert_eq!(
        (te.dialect.encoding, te.dialect.delimiter),
        (Encoding::Utf16Be, ',')
    );
    // The same inside a zip.
    let zip = tmp.path().join("r.zip");
    zip_dir(&root, &zip, "Bengal-HP_RU/");
    assert_reads_like_clean(&zip, &[]);
}

/// One CSV record as text with its CRLF.
fn row_text(row: &[String], delimiter: u8) -> String {
    let mut w = csv::WriterBuilder::new()
        .delimiter(delimiter)
        .terminator(csv::Terminator::CRLF)
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(row).unwrap();
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// The 1-based line at byte `at` of `text`.
fn line_at(text: &str, at: usize) -> u64 {
    1 + text[..at].matches('\n').count() as u64
}

#[test]
fn blank_rows_are_skipped_counted_and_keep_line_numbers() {
    let (_tmp, root) = copy();
    let (h, mut r) = rows(&root.join("train.csv"));
    let blank = format!("{}\r\n", ",".repeat(h.len() - 1));
    // A file name damaged in row 11, after the blank rows: its line must be right.
    let damaged = "Mehedi ??? 27.jpg";
    let clean_name = r[10][col(&h, "filename")].clone();
    let build = |r: &[Vec<String>]| {
        // Two blank rows after the fifth row, three at the end (one short, one of spaces).
        let mut text = row_text(&h, b',');
        let mut lines = Vec::new();
        for (i, row) in r.iter().enumerate() {
            if i == 5 {
                text += &blank;
                text += &blank;
            }
            lines.push(line_at(&text, text.len()));
            text += &row_text(row, b',');
        }
        text += &blank;
        text += ",,,\r\n";
        text += &format!("{}\r\n", " ,".repeat(h.len() - 1));
        (text, lines)
    };
    let (text, lines) = build(&r);
    // The fixture has rows spanning lines: line numbers are not row numbers.
    assert!(lines[27] > 31, "{lines:?}");
    std::fs::write(root.join("train.csv"), &text).unwrap();
    let blank = assert_reads_like_clean(&root, &[]);
    assert_eq!(blank, serde_json::json!({"train": 5, "test": 0}));
    let m = Release::open(&root)
        .unwrap()
        .metadata(Split::Train)
        .unwrap();
    assert_eq!((m.records.len(), m.blank_rows), (28, 5));
    assert_eq!(m.records.iter().map(|x| x.line).collect::<Vec<_>>(), lines);

    let fcol = col(&h, "filename");
    assert_eq!(r[10][fcol], clean_name);
    r[10][fcol] = damaged.into();
    let (text, lines) = build(&r);
    std::fs::write(root.join("train.csv"), &text).unwrap();
    let (code, v) = verify_json(&root, &[]);
    assert_eq!(code, 1);
    let m = csv_message(&v, "looks damaged");
    assert!(
        m.ends_with(&format!(
            "train.csv:{}: file name '{damaged}' looks damaged by a legacy code page \
             (runs of '?' / U+FFFD): re-export the CSV as UTF-8",
            lines[10]
        )),
        "{m}"
    );
}

/// A name with characters NFD writes differently: "শোভা" (ো is U+09CB, NFD
/// U+09C7 U+09BE) and "é".
const NFC_NAME: &str = "\u{09b6}\u{09cb}\u{09ad}\u{09be} Caf\u{e9}";

#[test]
fn nfd_csv_matches_nfc_file_names_and_merges_uploader_forms() {
    let (_tmp, root) = copy();
    // One train source gets a name with such characters, NFC on disk (its head
    // images and npz files); one uploader gets an accent.
    let (h, mut r) = rows(&root.join("train.csv"));
    let (fcol, ucol) = (col(&h, "filename"), col(&h, "uploader"));
    let old = r[1][fcol].strip_suffix(".jpg").unwrap().to_string();
    let new = format!("{NFC_NAME} {old}");
    let (old_stem, new_stem) = (old.replace(' ', "_"), new.replace(' ', "_"));
    let mut renamed = 0;
    for (dir, ext) in [("train/images_train", ".jpg"), ("train/npz_train", ".npz")] {
        for name in names(&root.join(dir)) {
            let k = name
                .strip_prefix(&format!("{old_stem}_"))
                .and_then(|k| k.strip_suffix(ext));
            if let Some(k) = k {
                let to = format!("{new_stem}_{k}{ext}");
                std::fs::rename(root.join(dir).join(&name), root.join(dir).join(to)).unwrap();
                renamed += 1;
            }
        }
    }
    assert!(renamed >= 2 && renamed % 2 == 0, "{old_stem}: {renamed}");
    for c in r.iter_mut().flatten() {
        *c = c.replace(&old, &new);
    }
    let uploader = r[1][ucol].clone();
    let composed = format!("{uploader} Jos\u{e9}");
    let mut of_uploader = 0;
    for row in r.iter_mut().filter(|x| x[ucol] == uploader) {
        row[ucol] = composed.clone();
        of_uploader += 1;
    }
    assert!(of_uploader >= 2);
    let nfc_text = csv_text(&h, &r, b',');
    // The NFC text reads clean (the renaming itself changes no figure).
    std::fs::write(root.join("train.csv"), &nfc_text).unwrap();
    assert_reads_like_clean(&root, &[]);

    // Now the whole CSV decomposed, but for the first row of that uploader: the
    // same account in both forms.
    let decomposed: String = composed.nfd().collect();
    let nfd_text: String = nfc_text
        .nfd()
        .collect::<String>()
        .replacen(&decomposed, &composed, 1);
    assert!(!nfd_text.contains(NFC_NAME), "the file name is decomposed");
    assert!(nfd_text.contains(&NFC_NAME.nfd().collect::<String>()));
    assert!(nfd_text.contains(&composed) && nfd_text.contains(&decomposed));
    std::fs::write(root.join("train.csv"), &nfd_text).unwrap();
    assert_reads_like_clean(&root, &[]);
    assert_eq!(stats_counts(&root, &[]), [(28, 5), (7, 6)]);
    let m = Release::open(&root)
        .unwrap()
        .metadata(Split::Train)
        .unwrap();
    assert_eq!(m.records[1].file(), format!("{new}.jpg"));
}

#[test]
fn repeated_uploader_columns_fail_until_one_is_named() {
    let (_tmp, root) = copy();
    let p = root.join("train.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let (head, rest) = text.split_once('\n').unwrap();
    assert!(head.starts_with("filename,title,image_url,page_url,uploader,"));
    // The title column renamed `Uploader`: two columns normalise to `uploader`.
    std::fs::write(
        &p,
        format!("{}\n{rest}", head.replacen("title", "Uploader", 1)),
    )
    .unwrap();
    let (code, v) = verify_json(&root, &[]);
    assert_eq!(code, 1);
    let m = csv_message(&v, "same name");
    assert!(
        m.ends_with(
            "train.csv:1: columns 2 \"Uploader\" and 5 \"uploader\" are the same name after \
             normalisation, so either could be the uploader field; name the one to use: \
             --column uploader=Uploader or --column uploader=uploader"
        ),
        "{m}"
    );
    let out = bin().arg("stats").arg(&root).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_reads_like_clean(&root, &["--column", "uploader=uploader"]);
    assert_reads_like_clean(&root, &["--column", "uploader=#5"]);
    // Naming the other one reads File: titles as uploaders: every train row its own.
    let (code, v) = verify_json(&root, &["--column", "uploader=Uploader"]);
    assert_eq!(code, 1);
    assert_eq!(figures(&v)["counts.uploaders"].1["train"], 28);
}

#[test]
fn repeated_file_name_columns_fail_until_one_is_named() {
    let (_tmp, root) = copy();
    for f in ["train.csv", "test.csv"] {
        let p = root.join(f);
        let text = std::fs::read_to_string(&p).unwrap();
        let (head, rest) = text.split_once('\n').unwrap();
        let head = head.replacen("filename,title,", "file name,file_name,", 1);
        std::fs::write(&p, format!("{head}\n{rest}")).unwrap();
    }
    let (code, v) = verify_json(&root, &[]);
    assert_eq!(code, 1);
    let m = csv_message(&v, "same name");
    assert!(
        m.ends_with(
            "columns 1 \"file name\" and 2 \"file_name\" are the same name after normalisation, \
             so either could be the file field; name the one to use: \
             --column 'file=file name' or --column file=file_name"
        ),
        "{m}"
    );
    // Either resolves it: the second holds `File:` titles, read as the same names.
    assert_reads_like_clean(&root, &["--column", "file=file name"]);
    assert_reads_like_clean(&root, &["--column", "file=file_name"]);
}

#[test]
fn repeated_columns_the_tool_does_not_use_are_fine() {
    let (_tmp, root) = copy();
    rewrite_both(&root, |h, r| {
        let mut h = h.to_vec();
        let c = col(&h, "categories");
        h[c] = "Description".into();
        csv_text(&h, r, b',').into_bytes()
    });
    assert_reads_like_clean(&root, &[]);
    let m = Release::open(&root).unwrap().metadata(Split::Test).unwrap();
    assert_eq!(m.columns.name(Field::File), Some("filename"));
}

#[test]
fn names_damaged_by_a_code_page_fail_naming_line_and_fix() {
    for (bad, shown) in [
        ("Mehedi ??? 27.jpg", "'Mehedi ??? 27.jpg'"),
        (
            "Mehedi \u{fffd}\u{fffd} 27.jpg",
            "'Mehedi \u{fffd}\u{fffd} 27.jpg'",
        ),
    ] {
        let (_tmp, root) = copy();
        let (h, mut r) = rows(&root.join("train.csv"));
        r[15][col(&h, "filename")] = bad.into();
        let text = csv_text(&h, &r, b',');
        let line = line_at(&text, text.find(bad).unwrap());
        assert!(line > 17, "rows before it span lines");
        std::fs::write(root.join("train.csv"), &text).unwrap();
        let (code, v) = verify_json(&root, &[]);
        assert_eq!(code, 1);
        let m = csv_message(&v, "looks damaged");
        assert!(
            m.ends_with(&format!(
                "train.csv:{line}: file name {shown} looks damaged by a legacy code page \
                 (runs of '?' / U+FFFD): re-export the CSV as UTF-8"
            )),
            "{m}"
        );
        assert_eq!(
            bin()
                .arg("stats")
                .arg(&root)
                .output()
                .unwrap()
                .status
                .code(),
            Some(1)
        );
    }
}

#[test]
fn latin1_bytes_name_line_field_and_probable_encoding() {
    let (_tmp, root) = copy();
    let (h, mut r) = rows(&root.join("test.csv"));
    r[2][col(&h, "filename")] = "Caf\u{e9} 1.jpg".into();
    let text = csv_text(&h, &r, b',');
    let line = line_at(&text, text.find("Caf\u{e9} 1.jpg").unwrap());
    // Re-encode that one name as Latin-1: é is the single byte 0xE9.
    let bytes = text
        .replace("Caf\u{e9} 1.jpg", "Caf\u{1} 1.jpg")
        .into_bytes();
    let bytes: Vec<u8> = bytes
        .into_iter()
        .map(|b| if b == 1 { 0xE9 } else { b })
        .collect();
    std::fs::write(root.join("test.csv"), bytes).unwrap();
    let (code, v) = verify_json(&root, &[]);
    assert_eq!(code, 1);
    let m = csv_message(&v, "invalid UTF-8");
    assert!(
        m.ends_with(&format!(
            "test.csv:{line}: field \"filename\" (column 1): invalid UTF-8 (byte 0xE9 at offset 3): \
             probably Windows-1252 / Latin-1 (it reads \"Café 1.jpg\" in that encoding); \
             re-export the CSV as UTF-8"
        )),
        "{m}"
    );
}
