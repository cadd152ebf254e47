//! File names: one home for the rules every module matches names by.
//!
//! - Names are compared in Unicode **NFC** ([`nfc`]): macOS and some zip tools write
//!   file names decomposed (NFD), and a Bengali name's two forms differ byte for byte.
//! - Extensions are matched **case-insensitively** ([`has_extension`]): `.NPZ`, `.Jpg`.
//! - [`stem`] drops the last extension; [`basename`] the folders.
//! - Archive litter (`__MACOSX/`, AppleDouble `._*`, `.DS_Store`, `Thumbs.db`,
//!   `desktop.ini`) is recognised by [`is_litter`].

use std::borrow::Cow;

use unicode_normalization::{is_nfc_quick, IsNormalized, UnicodeNormalization};

/// The NFC form of `s`; borrowed when `s` is already in NFC (the common case).
pub fn nfc(s: &str) -> Cow<'_, str> {
    match is_nfc_quick(s.chars()) {
        IsNormalized::Yes => Cow::Borrowed(s),
        _ => {
            let n: String = s.nfc().collect();
            if n == s {
                Cow::Borrowed(s)
            } else {
                Cow::Owned(n)
            }
        }
    }
}

/// The file name of a path: the part after the last `/` or `\`.
pub fn basename(path: &str) -> &str {
    path.rsplit(['/', '\\']).next().unwrap_or(path)
}

/// A file name without its last extension (`a.b.jpg` → `a.b`); a name without a
/// dot, or with its only dot in front (`.hidden`), or ending in a dot, is its own stem.
pub fn stem(name: &str) -> &str {
    match name.rsplit_once('.') {
        Some((s, ext)) if !s.is_empty() && !ext.is_empty() => s,
        _ => name,
    }
}

/// The last extension of a file name, as written (`Foo.NPZ` → `NPZ`), if it has one
/// (by the rule of [`stem`]).
pub fn extension(name: &str) -> Option<&str> {
    let s = stem(name);
    (s.len() < name.len()).then(|| &name[s.len() + 1..])
}

/// Whether `name`'s extension is one of `exts` (given in lower case), compared
/// without regard to ASCII case.
pub fn has_extension(name: &str, exts: &[&str]) -> bool {
    extension(name).is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)))
}

/// File names archivers and operating systems leave beside the real files, by
/// lower-case basename.
const LITTER_NAMES: [&str; 3] = [".ds_store", "thumbs.db", "desktop.ini"];

/// Whether a `/`-separated relative path is archive or desktop litter: anything
/// under a `__MACOSX` folder, an AppleDouble file (`._Foo.jpg`), `.DS_Store`,
/// `Thumbs.db` or `desktop.ini`. These are ignored everywhere.
pub(crate) fn is_litter(path: &str) -> bool {
    if path.split('/').any(|c| c == "__MACOSX") {
        return true;
    }
    let base = basename(path);
    base.starts_with("._") || LITTER_NAMES.iter().any(|l| base.eq_ignore_ascii_case(l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nfc_composes_decomposed_names() {
        // "é" as e + U+0301, and the Bengali "ো" (U+09CB) as U+09C7 + U+09BE.
        assert_eq!(nfc("Cafe\u{301}.jpg"), "Caf\u{e9}.jpg");
        assert_eq!(nfc("\u{995}\u{9c7}\u{9be}"), "\u{995}\u{9cb}");
        assert!(matches!(nfc("plain_0.jpg"), Cow::Borrowed(_)));
        assert!(matches!(nfc("\u{995}\u{9cb}"), Cow::Borrowed(_)));
    }

    #[test]
    fn stems_basenames_and_extensions() {
        assert_eq!(stem("a.b.jpg"), "a.b");
        assert_eq!(stem("noext"), "noext");
        assert_eq!(stem(".hidden"), ".hidden");
        assert_eq!(stem("trailing."), "trailing.");
        assert_eq!(basename("x/y\\z.jpg"), "z.jpg");
        assert_eq!(basename("z.jpg"), "z.jpg");
        assert_eq!(extension("Foo_0.NPZ"), Some("NPZ"));
        assert_eq!(extension(".hidden"), None);
        assert!(has_extension("Foo_0.NPZ", &["npz"]));
        assert!(has_extension("Foo_0.Jpeg", &["jpg", "jpeg"]));
        assert!(!has_extension("Foo_0.npz.txt", &["npz"]));
        assert!(!has_extension("npz", &["npz"]));
    }

    #[test]
    fn litter() {
        for p in [
            "__MACOSX/train/._a.jpg",
            "Bengal-HP_RU/__MACOSX/x",
            "train/images_train/._Foo_0.jpg",
            ".DS_Store",
            "train/.ds_store",
            "test/Thumbs.db",
            "Desktop.ini",
        ] {
            assert!(is_litter(p), "{p}");
        }
        for p in [
            "train/images_train/Foo_0.jpg",
            "train.csv",
            "a_MACOSX/b",
            "x._y",
        ] {
            assert!(!is_litter(p), "{p}");
        }
    }
}
