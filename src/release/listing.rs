//! The files of a source, sorted by path: one compact vector instead of a tree,
//! since a release's listing is held for as long as it is open (about 100,000
//! entries at four times the paper's scale).

/// One file of a source; a [`Listing`] keys it by its path relative to the
/// source's top (`/`-separated).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// Uncompressed size in bytes (as declared, for a zip entry).
    pub size: u64,
    /// CRC-32 from the zip central directory; `None` for a directory source.
    pub crc32: Option<u32>,
    /// Position in the zip archive's central directory; `None` for a directory source.
    pub index: Option<usize>,
    /// The name as stored on disk or in the archive, when it differs from the
    /// listing's key (which is in Unicode NFC); reads go through this name.
    pub raw: Option<Box<str>>,
}

/// Paths and their entries, sorted by path, each path once.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Listing {
    items: Vec<(Box<str>, Entry)>,
}

impl Listing {
    /// Sorts `items` by path. Of several items under one path the first given is
    /// kept; the paths of the others are returned, in the order given.
    pub fn new(mut items: Vec<(Box<str>, Entry)>) -> (Self, Vec<String>) {
        // Stable: equal paths keep the order they were given in.
        items.sort_by(|a, b| a.0.cmp(&b.0));
        let mut dropped = Vec::new();
        items.dedup_by(|later, first| {
            let same = later.0 == first.0;
            if same {
                dropped.push((later.1.index, later.0.to_string()));
            }
            same
        });
        dropped.sort();
        items.shrink_to_fit();
        (
            Listing { items },
            dropped.into_iter().map(|(_, p)| p).collect(),
        )
    }

    fn position(&self, path: &str) -> Result<usize, usize> {
        self.items.binary_search_by(|(p, _)| (**p).cmp(path))
    }

    /// The entry at `path`.
    pub fn get(&self, path: &str) -> Option<&Entry> {
        self.position(path).ok().map(|i| &self.items[i].1)
    }

    /// Whether `path` is listed.
    pub fn contains_key(&self, path: &str) -> bool {
        self.position(path).is_ok()
    }

    /// Whether some listed path starts with `prefix`.
    pub(crate) fn has_prefix(&self, prefix: &str) -> bool {
        let i = self.position(prefix).unwrap_or_else(|i| i);
        self.items
            .get(i)
            .is_some_and(|(p, _)| p.starts_with(prefix))
    }

    /// The paths starting with `prefix`, sorted (one contiguous run of the listing).
    pub(crate) fn with_prefix<'a>(&'a self, prefix: &'a str) -> impl Iterator<Item = &'a str> + 'a {
        let i = self.position(prefix).unwrap_or_else(|i| i);
        self.items[i..]
            .iter()
            .map(|(p, _)| &**p)
            .take_while(move |p| p.starts_with(prefix))
    }

    /// The names directly under the folder `prefix` ("" for the top, else ending
    /// in `/`), sorted, each once, with whether it is a folder (has paths below it).
    pub(crate) fn children<'a>(&'a self, prefix: &'a str) -> Vec<(&'a str, bool)> {
        let mut out: Vec<(&str, bool)> = Vec::new();
        for p in self.with_prefix(prefix) {
            let rest = &p[prefix.len()..];
            let child = match rest.split_once('/') {
                Some((dir, _)) => (dir, true),
                None => (rest, false),
            };
            if out.last() != Some(&child) {
                out.push(child);
            }
        }
        out
    }

    /// The paths, sorted.
    pub fn keys(&self) -> impl Iterator<Item = &str> + '_ {
        self.items.iter().map(|(p, _)| &**p)
    }

    /// Paths and entries, sorted by path.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Entry)> + '_ {
        self.items.iter().map(|(p, e)| (&**p, e))
    }

    /// How many paths.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when nothing is listed.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(index: usize) -> Entry {
        Entry {
            size: index as u64,
            crc32: None,
            index: Some(index),
            raw: None,
        }
    }

    #[test]
    fn sorted_lookups_and_prefixes() {
        let (l, dropped) = Listing::new(vec![
            ("b/2.jpg".into(), e(0)),
            ("a.csv".into(), e(1)),
            ("b/1.jpg".into(), e(2)),
        ]);
        assert!(dropped.is_empty());
        assert_eq!(
            l.keys().collect::<Vec<_>>(),
            ["a.csv", "b/1.jpg", "b/2.jpg"]
        );
        assert_eq!(l.get("b/1.jpg").map(|x| x.size), Some(2));
        assert!(l.get("b/3.jpg").is_none());
        assert!(l.contains_key("a.csv") && !l.contains_key("a"));
        assert!(l.has_prefix("b/") && l.has_prefix("a.c") && !l.has_prefix("c"));
        assert!(!l.has_prefix("b/3"));
        assert_eq!(l.len(), 3);
        assert_eq!(
            l.with_prefix("b/").collect::<Vec<_>>(),
            ["b/1.jpg", "b/2.jpg"]
        );
        assert_eq!(l.children(""), [("a.csv", false), ("b", true)]);
        assert_eq!(l.children("b/"), [("1.jpg", false), ("2.jpg", false)]);
        assert!(l.children("c/").is_empty());
    }

    #[test]
    fn the_first_of_a_repeated_path_is_kept() {
        let (l, dropped) = Listing::new(vec![
            ("x".into(), e(0)),
            ("y".into(), e(1)),
            ("x".into(), e(2)),
            ("x".into(), e(3)),
        ]);
        assert_eq!(l.len(), 2);
        assert_eq!(l.get("x").and_then(|x| x.index), Some(0));
        assert_eq!(dropped, ["x", "x"]);
    }
}
