//! Issue 12, part 1: the source and listing layer reads every layout a real
//! download may have. Each case is built at run time from the mini fixture and
//! must read exactly like the clean copy (same checks, same figures), or fail
//! with exit 2 and a message that says what to pass.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::support::*;
use bengal_hp::release::limits::Limits;
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::Split;
use serde_json::Value;

/// `verify PATH --expect mini --format json`: the exit code and the report.
fn verify(path: &Path, extra: &[&str]) -> (i32, Value, String) {
    let profile = mini_profile();
    let mut args = vec![
        "verify",
        s(path),
        "--expect",
        s(&profile),
        "--format",
        "json",
    ];
    args.extend(extra);
    let (code, out, err) = run(&args);
    let v = serde_json::from_str(&out).unwrap_or(Value::Null);
    (code, v, err)
}

/// Every check but `layout` as (id, status, actual); layout as (status).
fn summary(report: &Value) -> Vec<(String, String, Value)> {
    report["checks"]
        .as_array()
        .expect("checks")
        .iter()
        .map(|c| {
            let id = c["id"].as_str().unwrap().to_string();
            let actual = if id == "layout" {
                Value::Null
            } else {
                c["actual"].clone()
            };
            (id, c["status"].as_str().unwrap().to_string(), actual)
        })
        .collect()
}

fn layout_message(report: &Value) -> String {
    report["checks"][0]["message"].as_str().unwrap().to_string()
}

/// The clean mini release's verify summary (exit 0 against its profile).
fn clean_summary() -> Vec<(String, String, Value)> {
    let (code, v, err) = verify(&mini(), &[]);
    assert_eq!(code, 0, "{err}");
    summary(&v)
}

/// Asserts `path` verifies exactly like the clean mini release, exit 0.
fn reads_like_mini(path: &Path) -> Value {
    let (code, v, err) = verify(path, &[]);
    assert_eq!(code, 0, "{}: {err}\n{v:#}", path.display());
    assert_eq!(summary(&v), clean_summary(), "{}", path.display());
    v
}

/// `stats` and `rederive` as JSON, which hold no path.
fn stats_and_rederive(path: &Path) -> (String, String) {
    let (c1, stats, e1) = run(&["stats", s(path), "--format", "json"]);
    assert_eq!(c1, 0, "{e1}");
    let (c2, rederive, e2) = run(&["rederive", s(path), "--format", "json"]);
    assert_eq!(c2, 0, "{e2}");
    (stats, rederive)
}

/// A zip of `root` with every entry under `prefix`, each written with the
/// method `method_for` gives its name.
fn zip_with(
    root: &Path,
    zip_path: &Path,
    prefix: &str,
    method_for: impl Fn(&str) -> zip::CompressionMethod,
) {
    let mut files = Vec::new();
    for e in walkdir::WalkDir::new(root).sort_by_file_name() {
        let e = e.unwrap();
        if e.file_type().is_file() {
            let rel = e.path().strip_prefix(root).unwrap().to_str().unwrap();
            files.push((format!("{prefix}{rel}"), std::fs::read(e.path()).unwrap()));
        }
    }
    let mut z = zip::ZipWriter::new(std::fs::File::create(zip_path).unwrap());
    for (name, bytes) in files {
        let method = method_for(&name);
        // PPMd's default level models in 64 MiB per entry, slow to set up each
        // time an entry is read; level 1 (1 MiB) keeps the test fast.
        let level = (method == zip::CompressionMethod::Ppmd).then_some(1);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .compression_level(level);
        z.start_file(name, opts).unwrap();
        z.write_all(&bytes).unwrap();
    }
    z.finish().unwrap();
}

/// One entry of a hand-written zip: its name, method number, flags, the
/// compressed bytes, and the CRC-32 and size of the content.
struct RawEntry {
    name: String,
    method: u16,
    flags: u16,
    data: Vec<u8>,
    crc: u32,
    size: u32,
}

/// Writes a zip (no zip64, no extra fields) holding `entries` as given: the
/// zip writer cannot write LZMA or Deflate64, nor an unknown method number.
fn write_raw_zip(path: &Path, entries: &[RawEntry]) {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for e in entries {
        let offset = out.len() as u32;
        let common = |b: &mut Vec<u8>| {
            b.extend(63u16.to_le_bytes()); // version needed (6.3: LZMA)
            b.extend(e.flags.to_le_bytes());
            b.extend(e.method.to_le_bytes());
            b.extend(0u16.to_le_bytes()); // time
            b.extend(0x21u16.to_le_bytes()); // date 1980-01-01
            b.extend(e.crc.to_le_bytes());
            b.extend((e.data.len() as u32).to_le_bytes());
            b.extend(e.size.to_le_bytes());
            b.extend((e.name.len() as u16).to_le_bytes());
            b.extend(0u16.to_le_bytes()); // extra length
        };
        out.extend(b"PK\x03\x04");
        common(&mut out);
        out.extend(e.name.as_bytes());
        out.extend(&e.data);
        central.extend(b"PK\x01\x02");
        central.extend(63u16.to_le_bytes()); // version made by
        common(&mut central);
        central.extend([0u8; 8]); // comment length, disk, internal and external attributes (low)
        central.extend([0u8; 2]); // external attributes (high)
        central.extend(offset.to_le_bytes());
        central.extend(e.name.as_bytes());
    }
    let cd_offset = out.len() as u32;
    out.extend(&central);
    out.extend(b"PK\x05\x06");
    out.extend([0u8; 4]);
    out.extend((entries.len() as u16).to_le_bytes());
    out.extend((entries.len() as u16).to_le_bytes());
    out.extend((central.len() as u32).to_le_bytes());
    out.extend(cd_offset.to_le_bytes());
    out.extend([0u8; 2]);
    std::fs::write(path, out).unwrap();
}

/// The entries of a zip as written by the zip crate, compressed bytes as stored.
fn raw_entries_of(zip_path: &Path) -> Vec<RawEntry> {
    let mut a = zip::ZipArchive::new(std::fs::File::open(zip_path).unwrap()).unwrap();
    (0..a.len())
        .map(|i| {
            let mut f = a.by_index_raw(i).unwrap();
            let mut data = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut data).unwrap();
            RawEntry {
                name: String::from_utf8(f.name_raw().to_vec()).unwrap(),
                method: if f.compression() == zip::CompressionMethod::Stored {
                    0
                } else {
                    8
                },
                flags: 0,
                data,
                crc: f.crc32(),
                size: f.size() as u32,
            }
        })
        .collect()
}

/// The mini release as raw entries under `Bengal-HP_RU/`, every one deflated.
fn mini_deflated_raw(dir: &Path) -> Vec<RawEntry> {
    let z = dir.join("deflated.zip");
    zip_with(&mini(), &z, "Bengal-HP_RU/", |_| {
        zip::CompressionMethod::Deflated
    });
    raw_entries_of(&z)
}

// ---- 1. NFC names ----

/// "Café_কো" in NFC (é = U+00E9, ো = U+09CB) and in NFD (e + U+0301, U+09C7 + U+09BE).
const NFC_NAME: &str = "Caf\u{e9}_\u{995}\u{9cb}_4190";
const NFD_NAME: &str = "Cafe\u{301}_\u{995}\u{9c7}\u{9be}_4190";

/// A copy of the mini release whose source `DSC_4190.JPG` is renamed to
/// `NFC_NAME.JPG` in train.csv and whose two heads and their npz are named
/// with `disk_name` on disk.
fn renamed_copy(dir: &Path, disk_name: &str) -> PathBuf {
    let root = mini_copy(dir);
    let csv = root.join("train.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.contains("DSC_4190.JPG,"));
    std::fs::write(&csv, text.replace("DSC_4190", NFC_NAME)).unwrap();
    for k in 0..2 {
        for (folder, ext) in [("train/images_train", "jpg"), ("train/npz_train", "npz")] {
            std::fs::rename(
                root.join(format!("{folder}/DSC_4190_{k}.{ext}")),
                root.join(format!("{folder}/{disk_name}_{k}.{ext}")),
            )
            .unwrap();
        }
    }
    root
}

#[test]
fn nfd_file_names_read_like_their_nfc_form_in_a_folder_and_a_zip() {
    let tmp = tempfile::tempdir().unwrap();
    let nfc = renamed_copy(&tmp.path().join("nfc"), NFC_NAME);
    let nfd = renamed_copy(&tmp.path().join("nfd"), NFD_NAME);
    // The file system keeps the decomposed names as written.
    let on_disk = names(&nfd.join("train/images_train"));
    assert!(
        on_disk.contains(&format!("{NFD_NAME}_0.jpg")),
        "{on_disk:?}"
    );
    let (code, clean, err) = verify(&nfc, &[]);
    assert_eq!(code, 0, "{err}");
    let zipped = tmp.path().join("nfd.zip");
    zip_dir(&nfd, &zipped, "Bengal-HP_RU/");
    for path in [nfd.clone(), zipped] {
        let (code, v, err) = verify(&path, &[]);
        assert_eq!(code, 0, "{}: {err}", path.display());
        assert_eq!(summary(&v), summary(&clean), "{}", path.display());
        assert_eq!(summary(&v), clean_summary());
        // The listing holds the NFC name; the annotation is read through the raw one.
        let r = Release::open(&path).unwrap();
        let img = format!("{NFC_NAME}_1.jpg");
        assert!(r.files(Split::Train).images.contains(&img));
        assert!(!r
            .files(Split::Train)
            .images
            .iter()
            .any(|i| i.contains('\u{301}')));
        let schema = r.detect_schema().unwrap();
        let sample = r.sample(Split::Train, &img, &schema).unwrap();
        assert_eq!(sample.npz, format!("{NFC_NAME}_1.npz"));
        assert!(r.load_image(Split::Train, &img).is_ok());
        assert!(r.image_size(Split::Train, &img).is_ok());
    }
}

#[test]
fn two_names_equal_after_nfc_are_refused_in_a_folder_and_a_zip() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let img = root.join("train/images_train");
    std::fs::copy(
        img.join("DSC_4190_0.jpg"),
        img.join(format!("{NFC_NAME}.jpg")),
    )
    .unwrap();
    std::fs::copy(
        img.join("DSC_4190_0.jpg"),
        img.join(format!("{NFD_NAME}.jpg")),
    )
    .unwrap();
    let zipped = tmp.path().join("r.zip");
    zip_dir(&root, &zipped, "Bengal-HP_RU/");
    for path in [&root, &zipped] {
        let (code, _, err) = verify(path, &[]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("are one name once Unicode-normalised (NFC)")
                && err.contains("Cafe\\u{301}")
                && err.contains("Caf\u{e9}_"),
            "{err}"
        );
    }
}

// ---- 2. archive litter ----

/// A release folder `dir/unzipped/Bengal-HP_RU` with macOS and Windows litter:
/// an AppleDouble `._X.npz` beside every npz, `.DS_Store`s, `Thumbs.db`, and a
/// `__MACOSX/` tree beside the root.
fn littered(dir: &Path) -> PathBuf {
    let top = dir.join("unzipped");
    let root = mini_copy(&top);
    let apple_double = b"\x00\x05\x16\x07\x00\x02\x00\x00Mac OS X        ";
    let mut n = 0;
    for split in ["train/npz_train", "test/npz_test"] {
        for name in names(&root.join(split)) {
            std::fs::write(root.join(split).join(format!("._{name}")), apple_double).unwrap();
            n += 1;
        }
    }
    assert_eq!(n, 72);
    std::fs::write(root.join(".DS_Store"), b"\x00\x00\x00\x01Bud1").unwrap();
    std::fs::write(root.join("train/images_train/.DS_Store"), b"Bud1").unwrap();
    std::fs::write(root.join("test/images_test/Thumbs.db"), b"\xd0\xcf\x11\xe0").unwrap();
    let mac = top.join("__MACOSX/Bengal-HP_RU/train/npz_train");
    std::fs::create_dir_all(&mac).unwrap();
    std::fs::write(mac.join("._DSC_4190_0.npz"), apple_double).unwrap();
    std::fs::write(top.join("__MACOSX/._Bengal-HP_RU"), apple_double).unwrap();
    top
}

#[test]
fn archive_litter_is_ignored_and_named_once_in_a_folder_and_a_zip() {
    let tmp = tempfile::tempdir().unwrap();
    let top = littered(tmp.path());
    let zipped = tmp.path().join("littered.zip");
    zip_dir(&top, &zipped, "");
    let clean = stats_and_rederive(&mini());
    for path in [top.clone(), top.join("Bengal-HP_RU"), zipped] {
        let v = reads_like_mini(&path);
        assert_eq!(v["checks"][0]["status"], "pass");
        let msg = layout_message(&v);
        let want = if path.ends_with("Bengal-HP_RU") {
            75
        } else {
            77
        };
        assert!(
            msg.starts_with(&format!(
                "train.csv, test.csv and the four folders are present; {want} archive litter file(s) ignored (e.g. "
            )),
            "{}: {msg}",
            path.display()
        );
        assert_eq!(msg.matches("litter").count(), 1, "{msg}");
        assert_eq!(v["checks"][0]["actual"]["litter_ignored"], want);
        assert_eq!(v["checks"][0]["actual"]["extra"], 0);
        assert_eq!(stats_and_rederive(&path), clean, "{}", path.display());
        let r = Release::open(&path).unwrap();
        assert_eq!(r.files(Split::Train).npz.len(), 56);
        assert!(r.files(Split::Train).other.is_empty());
        assert!(r.extra_files().is_empty());
    }
}

#[test]
fn a_folder_of_nothing_but_litter_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join(".DS_Store"), b"Bud1").unwrap();
    let (code, _, err) = verify(tmp.path(), &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("not a Bengal-HP_RU release: it holds only archive litter (1 file(s) such as .DS_Store)"),
        "{err}"
    );
}

// ---- 3. the root under single folders ----

#[test]
fn the_root_is_found_under_up_to_four_single_folders_in_a_folder_and_a_zip() {
    let tmp = tempfile::tempdir().unwrap();
    // The repository's own wrapping, then four levels, litter beside each.
    for (i, chain) in ["xbw9kr37jb-2", "downloads/xbw9kr37jb-2/data", "a/b/c"]
        .iter()
        .enumerate()
    {
        let top = tmp.path().join(format!("case{i}"));
        let holder = top.join(chain);
        mini_copy(&holder);
        std::fs::write(top.join(".DS_Store"), b"Bud1").unwrap();
        std::fs::create_dir_all(top.join("__MACOSX")).unwrap();
        std::fs::write(top.join("__MACOSX/._x"), b"x").unwrap();
        std::fs::write(holder.join("Thumbs.db"), b"x").unwrap();
        let zipped = tmp.path().join(format!("case{i}.zip"));
        zip_dir(&top, &zipped, "");
        for path in [&top, &zipped] {
            reads_like_mini(path);
            let r = Release::open(path).unwrap();
            assert_eq!(r.root_prefix(), format!("{chain}/Bengal-HP_RU/"));
        }
    }
}

#[test]
fn a_root_five_single_folders_down_is_not_searched_for() {
    let tmp = tempfile::tempdir().unwrap();
    mini_copy(&tmp.path().join("a/b/c/d"));
    let elsewhere = tempfile::tempdir().unwrap();
    let zipped = elsewhere.path().join("deep.zip");
    zip_dir(&tmp.path().join("a"), &zipped, "a/");
    for path in [&tmp.path().to_path_buf(), &zipped] {
        let e = Release::open(path).unwrap_err().to_string();
        assert!(
            e.contains("not a Bengal-HP_RU release: no train.csv, test.csv, train/ or test/ at the top or in the folders below it")
                && e.contains("the search stops 4 folders down, at ")
                && e.contains("a/b/c/d: pass the release root folder itself"),
            "{e}"
        );
    }
    let (code, _, err) = verify(&zipped, &[]);
    assert_eq!(code, 2, "{err}");
}

// ---- 4. a zip holding the release zip ----

/// An outer zip holding `inner` under `xbw9kr37jb-2/` with `method`, plus litter.
fn download_all(dir: &Path, method: zip::CompressionMethod) -> PathBuf {
    let inner = dir.join("inner.zip");
    zip_dir(&mini(), &inner, "Bengal-HP_RU/");
    let outer = dir.join(format!("download-all-{method:?}.zip"));
    let mut z = zip::ZipWriter::new(std::fs::File::create(&outer).unwrap());
    let stored =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    z.start_file("__MACOSX/xbw9kr37jb-2/._Bengal-HP_RU.zip", stored)
        .unwrap();
    z.write_all(b"\x00\x05\x16\x07").unwrap();
    z.start_file(
        "xbw9kr37jb-2/Bengal-HP_RU.zip",
        zip::write::SimpleFileOptions::default().compression_method(method),
    )
    .unwrap();
    z.write_all(&std::fs::read(&inner).unwrap()).unwrap();
    z.start_file("xbw9kr37jb-2/.DS_Store", stored).unwrap();
    z.write_all(b"Bud1").unwrap();
    z.finish().unwrap();
    std::fs::remove_file(inner).unwrap();
    outer
}

#[test]
fn a_zip_holding_the_release_zip_stored_or_deflated_is_read_without_extracting() {
    let tmp = tempfile::tempdir().unwrap();
    let clean = stats_and_rederive(&mini());
    for method in [
        zip::CompressionMethod::Stored,
        zip::CompressionMethod::Deflated,
    ] {
        let outer = download_all(tmp.path(), method);
        let v = reads_like_mini(&outer);
        let msg = layout_message(&v);
        assert!(
            msg.ends_with(&format!(
                "; 2 archive litter file(s) ignored (e.g. {}!/__MACOSX/xbw9kr37jb-2/._Bengal-HP_RU.zip)",
                outer.display()
            )),
            "{msg}"
        );
        assert_eq!(stats_and_rederive(&outer), clean);
        let r = Release::open(&outer).unwrap();
        assert_eq!(
            r.display("train.csv"),
            format!(
                "{}!/xbw9kr37jb-2/Bengal-HP_RU.zip!/Bengal-HP_RU/train.csv",
                outer.display()
            )
        );
        assert!(r.is_zip());
        // Nothing was written beside the release.
        let mut beside = names(tmp.path());
        beside.retain(|n| !n.starts_with("download-all-"));
        assert!(beside.is_empty(), "{beside:?}");
    }
}

#[test]
fn a_stored_inner_zip_needs_no_memory_and_a_deflated_one_obeys_its_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let none = OpenOptions {
        limits: Limits {
            max_inner_zip_bytes: 0,
            ..Limits::default()
        },
        ..OpenOptions::default()
    };
    // Read in place: a limit of 0 bytes for inflated copies does not matter.
    let stored = download_all(tmp.path(), zip::CompressionMethod::Stored);
    let r = Release::open_with(&stored, none.clone()).unwrap();
    assert_eq!(r.files(Split::Train).images.len(), 56);
    assert!(r.metadata(Split::Test).is_ok());
    let deflated = download_all(tmp.path(), zip::CompressionMethod::Deflated);
    let e = Release::open_with(&deflated, none).unwrap_err();
    // The library says what to raise as a hint; the CLI names the flag (below).
    assert_eq!(
        e.hint(),
        Some(&bengal_hp::error::hint::Hint::RaiseLimit(
            bengal_hp::error::hint::Limit::InnerZipBytes
        ))
    );
    let e = e.to_string();
    assert!(
        e.starts_with(&format!(
            "{}!/xbw9kr37jb-2/Bengal-HP_RU.zip: this release zip is compressed inside the outer one and declares ",
            deflated.display()
        )) && e.contains("bytes, more than the limit of 0 inflated to a temporary file (or extract xbw9kr37jb-2/Bengal-HP_RU.zip from the outer zip and pass it)"),
        "{e}"
    );
    let (code, _, err) = verify(&deflated, &["--max-inner-zip-bytes", "1000"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("more than the limit of 1000 inflated to a temporary file (or extract xbw9kr37jb-2/Bengal-HP_RU.zip from the outer zip and pass it) (raise it with --max-inner-zip-bytes)"),
        "{err}"
    );
    let (code, _, err) = verify(&deflated, &["--max-inner-zip-bytes", "100000000"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_damaged_inner_zip_is_named_by_its_full_path() {
    let tmp = tempfile::tempdir().unwrap();
    let outer = tmp.path().join("outer.zip");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&outer).unwrap());
    z.start_file("Bengal-HP_RU.zip", zip::write::SimpleFileOptions::default())
        .unwrap();
    z.write_all(b"PK\x03\x04 this is not a whole zip").unwrap();
    z.finish().unwrap();
    let (code, _, err) = verify(&outer, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!(
            "{}!/Bengal-HP_RU.zip: bad zip archive: ",
            outer.display()
        )),
        "{err}"
    );
}

// ---- 5. compression methods ----

#[test]
fn every_method_the_zip_writer_has_reads_like_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    for method in [
        zip::CompressionMethod::Deflated,
        zip::CompressionMethod::Bzip2,
        zip::CompressionMethod::Zstd,
        zip::CompressionMethod::Xz,
    ] {
        let z = tmp.path().join(format!("{method:?}.zip"));
        zip_with(&mini(), &z, "Bengal-HP_RU/", |_| method);
        let mut a = zip::ZipArchive::new(std::fs::File::open(&z).unwrap()).unwrap();
        assert_eq!(a.by_index_raw(0).unwrap().compression(), method);
        reads_like_mini(&z);
    }
}

#[test]
fn ppmd_entries_read_like_the_folder() {
    // PPMd decodes slowly (a model set up per read): the CSVs and the test
    // split's annotations only, the rest stored.
    let tmp = tempfile::tempdir().unwrap();
    let z = tmp.path().join("ppmd.zip");
    let ppmd = |name: &str| name.ends_with(".csv") || name.contains("/npz_test/");
    zip_with(&mini(), &z, "Bengal-HP_RU/", |name| {
        if ppmd(name) {
            zip::CompressionMethod::Ppmd
        } else {
            zip::CompressionMethod::Stored
        }
    });
    let mut a = zip::ZipArchive::new(std::fs::File::open(&z).unwrap()).unwrap();
    let n = (0..a.len())
        .filter(|i| a.by_index_raw(*i).unwrap().compression() == zip::CompressionMethod::Ppmd)
        .count();
    assert_eq!(n, 18);
    reads_like_mini(&z);
    let r = Release::open(&z).unwrap();
    assert_eq!(
        *r.read("test.csv").unwrap(),
        std::fs::read(mini().join("test.csv")).unwrap()
    );
}

#[test]
fn lzma_and_deflate64_entries_read_like_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    // Deflate64 extends Deflate: a stream without length code 285 decodes the
    // same under both, so the deflated bytes are relabelled method 9. (The mini
    // files hold no match of length 258, or the CRCs would fail here.)
    let mut entries = mini_deflated_raw(tmp.path());
    for e in &mut entries {
        if e.method == 8 {
            e.method = 9;
        }
    }
    let z64 = tmp.path().join("deflate64.zip");
    write_raw_zip(&z64, &entries);
    reads_like_mini(&z64);
    // LZMA (method 14): version, properties size 5, properties, then the raw stream.
    let mut lzma = Vec::new();
    for (name, bytes) in common_files() {
        let opts = lzma_rust2::LzmaOptions::with_preset(6);
        let mut data = vec![10, 2, 5, 0];
        let mut w = lzma_rust2::LzmaWriter::new_no_header(Vec::new(), &opts, false).unwrap();
        data.push(w.props());
        data.extend(opts.dict_size.to_le_bytes());
        w.write_all(&bytes).unwrap();
        data.extend(w.finish().unwrap());
        lzma.push(RawEntry {
            name,
            method: 14,
            flags: 0,
            data,
            crc: crc32fast::hash(&bytes),
            size: bytes.len() as u32,
        });
    }
    let zl = tmp.path().join("lzma.zip");
    write_raw_zip(&zl, &lzma);
    reads_like_mini(&zl);
}

/// The mini release's files as (`Bengal-HP_RU/…` name, bytes).
fn common_files() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for e in walkdir::WalkDir::new(mini()).sort_by_file_name() {
        let e = e.unwrap();
        if e.file_type().is_file() {
            let rel = e.path().strip_prefix(mini()).unwrap().to_str().unwrap();
            out.push((
                format!("Bengal-HP_RU/{rel}"),
                std::fs::read(e.path()).unwrap(),
            ));
        }
    }
    out
}

#[test]
fn an_unreadable_method_is_named_once_with_what_to_do() {
    let tmp = tempfile::tempdir().unwrap();
    for (method, flags, name) in [
        (19u16, 0u16, "IBM LZ77 (method 19)"),
        (99, 1, "AES encryption (method 99)"),
        (200, 0, "number 200"),
    ] {
        let mut entries = mini_deflated_raw(tmp.path());
        let mut n = 0;
        for e in entries.iter_mut().filter(|e| e.name.ends_with(".npz")) {
            e.method = method;
            e.flags = flags;
            n += 1;
        }
        assert_eq!(n, 72);
        let z = tmp.path().join(format!("m{method}.zip"));
        write_raw_zip(&z, &entries);
        let (code, out, err) = verify(&z, &[]);
        assert_eq!(code, 2, "{method}: {out}");
        assert_eq!(
            err.trim_end(),
            format!(
                "bengal-hp: error: {}: bad zip archive: 72 entries (e.g. Bengal-HP_RU/test/npz_test/DSC_9050_0.npz) use compression method {name}, which this build cannot read: re-zip with Deflate, or extract the archive with a tool that reads it and pass the folder",
                z.display()
            )
        );
    }
}

// ---- 6. a wrong kind of argument ----

#[test]
fn a_single_file_of_the_release_says_what_to_pass() {
    let root = mini();
    let cases = [
        ("train/images_train/DSC_4190_0.jpg", "it is one head image"),
        (
            "train/npz_train/DSC_4190_0.npz",
            "it is one annotation file (`bengal-hp inspect FILE.npz` reads it alone)",
        ),
        ("train.csv", "it is one metadata CSV"),
    ];
    for (rel, what) in cases {
        let p = root.join(rel);
        let (code, _, err) = verify(&p, &[]);
        assert_eq!(code, 2, "{rel}");
        assert_eq!(
            err.trim_end(),
            format!(
                "bengal-hp: error: {}: not a Bengal-HP_RU release: {what}; pass the release root folder, {}",
                p.display(),
                root.display()
            ),
            "{rel}"
        );
    }
    // Outside a release: the general advice.
    let tmp = tempfile::tempdir().unwrap();
    let lone = tmp.path().join("x.jpg");
    std::fs::copy(root.join("train/images_train/DSC_4190_0.jpg"), &lone).unwrap();
    let (code, _, err) = verify(&lone, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("it is one head image; pass the release root folder (the one holding train.csv, test.csv, train/ and test/) or the release .zip"),
        "{err}"
    );
}

#[test]
fn a_folder_holding_the_release_zip_says_to_pass_the_zip() {
    let tmp = tempfile::tempdir().unwrap();
    let dl = tmp.path().join("dl");
    std::fs::create_dir(&dl).unwrap();
    mini_zip(&dl);
    std::fs::write(dl.join(".DS_Store"), b"Bud1").unwrap();
    let (code, _, err) = verify(&dl, &[]);
    assert_eq!(code, 2);
    assert_eq!(
        err.trim_end(),
        format!(
            "bengal-hp: error: {}: not a Bengal-HP_RU release: it holds the release zip, not the release; pass {}",
            dl.display(),
            dl.join("Bengal-HP_RU.zip").display()
        )
    );
}

#[test]
fn a_split_folder_says_to_pass_its_parent() {
    let root = mini();
    let (code, _, err) = verify(&root.join("train"), &[]);
    assert_eq!(code, 2);
    assert_eq!(
        err.trim_end(),
        format!(
            "bengal-hp: error: {}: not a Bengal-HP_RU release: it is the train/ or test/ folder of a release (it holds images_train/, npz_train/); pass its parent folder, {}",
            root.join("train").display(),
            root.display()
        )
    );
    let (code, _, err) = verify(&root.join("test/npz_test"), &[]);
    assert_eq!(code, 2);
    assert_eq!(
        err.trim_end(),
        format!(
            "bengal-hp: error: {}: not a Bengal-HP_RU release: it is one of a release's image or annotation folders; pass the release root, {}",
            root.join("test/npz_test").display(),
            root.display()
        )
    );
}
