//! Opening a release: the root, a parent folder, zips with and without a top
//! folder, a zip wrapping a zip, and folders that are no release.

use crate::support::*;
use bengal_hp::release::Release;
use bengal_hp::Split;

fn check_mini(r: &Release) {
    assert_eq!(r.files(Split::Train).images.len(), 56);
    assert_eq!(r.files(Split::Test).npz.len(), 16);
    assert!(r.missing().is_empty(), "{:?}", r.missing());
    let schema = r.detect_schema().unwrap();
    let samples: Vec<_> = r
        .samples(Split::Test, &schema)
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(samples.len(), 16);
    assert!(samples
        .iter()
        .all(|s| s.annotation.landmarks.len() == 68 && s.annotation.pose.is_some()));
    let (w, h) = r.image_size(Split::Test, &samples[0].image).unwrap();
    assert!((64..=160).contains(&w) && h > 0, "{w}x{h}");
    assert_eq!(r.metadata(Split::Train).unwrap().records.len(), 28);
    assert_eq!(r.metadata(Split::Test).unwrap().records.len(), 7);
}

#[test]
fn opens_root_parent_and_both_zip_shapes() {
    let tmp = tempfile::tempdir().unwrap();
    let flat = tmp.path().join("flat.zip");
    zip_dir(&mini(), &flat, "");
    let nested = tmp.path().join("nested.zip");
    zip_dir(&mini(), &nested, "Bengal-HP_RU/");
    for p in [mini(), mini().parent().unwrap().to_path_buf(), flat, nested] {
        let r = Release::open(&p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        check_mini(&r);
    }
}

#[test]
fn zip_entries_are_named_with_the_archive() {
    let tmp = tempfile::tempdir().unwrap();
    let z = tmp.path().join("r.zip");
    zip_dir(&mini(), &z, "Bengal-HP_RU/");
    let r = Release::open(&z).unwrap();
    assert!(r.is_zip());
    assert_eq!(r.root_prefix(), "Bengal-HP_RU/");
    assert_eq!(
        r.display("train.csv"),
        format!("{}!/Bengal-HP_RU/train.csv", z.display())
    );
}

#[test]
fn a_zip_wrapping_a_zip_is_read_through_and_one_more_level_says_what_to_pass() {
    // Issue 12: a repository's "download all" zip around the release zip is read
    // in place; a third level of wrapping is still refused with what to do.
    let tmp = tempfile::tempdir().unwrap();
    let inner_dir = tmp.path().join("wrap");
    std::fs::create_dir(&inner_dir).unwrap();
    zip_dir(
        &mini(),
        &inner_dir.join("Bengal-HP_RU.zip"),
        "Bengal-HP_RU/",
    );
    let outer = tmp.path().join("download.zip");
    zip_dir(&inner_dir, &outer, "");
    let r = Release::open(&outer).unwrap();
    assert_eq!(
        r.display("train.csv"),
        format!(
            "{}!/Bengal-HP_RU.zip!/Bengal-HP_RU/train.csv",
            outer.display()
        )
    );
    let twice = tmp.path().join("twice");
    std::fs::create_dir(&twice).unwrap();
    std::fs::rename(&outer, twice.join("download.zip")).unwrap();
    let outer2 = tmp.path().join("again.zip");
    zip_dir(&twice, &outer2, "");
    let e = Release::open(&outer2).unwrap_err().to_string();
    assert!(
        e.contains("only wraps another archive") && e.contains("Bengal-HP_RU.zip"),
        "{e}"
    );
}

#[test]
fn not_a_release_empty_and_two_releases() {
    let tmp = tempfile::tempdir().unwrap();
    let e = Release::open(tmp.path()).unwrap_err().to_string();
    assert!(
        e.contains("not a Bengal-HP_RU release") && e.contains("empty"),
        "{e}"
    );
    std::fs::write(tmp.path().join("notes.txt"), "hi").unwrap();
    let e = Release::open(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("notes.txt"), "{e}");
    let two = tempfile::tempdir().unwrap();
    copy_tree(&mini(), &two.path().join("a"));
    copy_tree(&mini(), &two.path().join("b"));
    let e = Release::open(two.path()).unwrap_err().to_string();
    assert!(e.contains("several releases (a, b)"), "{e}");
}

#[test]
fn missing_pieces_are_listed_not_panicked_on() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    std::fs::remove_dir_all(root.join("test")).unwrap();
    std::fs::remove_file(root.join("train.csv")).unwrap();
    let r = Release::open(&root).unwrap();
    assert_eq!(
        r.missing(),
        ["train.csv", "test/images_test/", "test/npz_test/"]
    );
    assert!(r
        .metadata(Split::Train)
        .unwrap_err()
        .to_string()
        .contains("train.csv"));
}

#[test]
fn opening_never_writes() {
    let tmp = tempfile::tempdir().unwrap();
    let root = mini_copy(tmp.path());
    let before = walk(&root);
    let r = Release::open(&root).unwrap();
    check_mini(&r);
    assert_eq!(walk(&root), before);
}

fn walk(root: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for e in walkdir::WalkDir::new(root).sort_by_file_name() {
        let e = e.unwrap();
        if e.file_type().is_file() {
            out.push((
                e.path().display().to_string(),
                std::fs::read(e.path()).unwrap(),
            ));
        }
    }
    out
}

#[test]
fn the_one_root_within_four_levels_is_read_whatever_lies_beside_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dl = tmp.path().join("dl");
    // A download folder: notes, a checksum file and the zip at the top; the root
    // two folders down beside a readme and an unrelated folder.
    copy_tree(&mini(), &dl.join("xbw9kr37jb-2/Bengal-HP_RU"));
    std::fs::write(dl.join("notes.txt"), "downloaded 2026-12-01").unwrap();
    std::fs::write(dl.join("SHA256SUMS"), "0  Bengal-HP_RU.zip\n").unwrap();
    std::fs::write(dl.join("Bengal-HP_RU.zip"), b"PK\x05\x06").unwrap();
    std::fs::write(dl.join("xbw9kr37jb-2/readme.md"), "# data").unwrap();
    std::fs::create_dir_all(dl.join("other/thumbs")).unwrap();
    std::fs::write(dl.join("other/thumbs/a.jpg"), b"x").unwrap();
    let r = Release::open(&dl).unwrap();
    assert_eq!(r.root_prefix(), "xbw9kr37jb-2/Bengal-HP_RU/");
    check_mini(&r);
    // The same download as a zip.
    let z = tmp.path().join("dl.zip");
    zip_dir(&dl, &z, "");
    let r = Release::open(&z).unwrap();
    assert_eq!(r.root_prefix(), "xbw9kr37jb-2/Bengal-HP_RU/");
    check_mini(&r);
    // Verify reads it as the release itself.
    let (code, out, err) = run(&["verify", s(&dl), "--expect", s(&mini_profile()), "--quiet"]);
    assert_eq!(code, 0, "{out}{err}");
}

#[test]
fn two_roots_at_different_depths_are_refused_naming_both() {
    let tmp = tempfile::tempdir().unwrap();
    copy_tree(&mini(), &tmp.path().join("a/Bengal-HP_RU"));
    copy_tree(&mini(), &tmp.path().join("b/c/Bengal-HP_RU"));
    std::fs::write(tmp.path().join("notes.txt"), "two copies").unwrap();
    let e = Release::open(tmp.path()).unwrap_err().to_string();
    assert!(
        e.contains("several releases (a/Bengal-HP_RU, b/c/Bengal-HP_RU)"),
        "{e}"
    );
    let (code, _, err) = run(&["verify", s(tmp.path())]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("a/Bengal-HP_RU, b/c/Bengal-HP_RU"), "{err}");
}

#[test]
fn a_root_five_levels_down_is_not_searched() {
    let tmp = tempfile::tempdir().unwrap();
    copy_tree(&mini(), &tmp.path().join("1/2/3/4/Bengal-HP_RU"));
    std::fs::write(tmp.path().join("1/notes.txt"), "deep").unwrap();
    assert!(Release::open(tmp.path().join("1/2")).is_ok());
    let e = Release::open(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("not a Bengal-HP_RU release"), "{e}");
}
