//! Wikimedia-like metadata: uploader names, source file names, and the CSV rows
//! of `train.csv` / `test.csv` in a few realistic column namings.

use std::collections::BTreeSet;

use rand::seq::IndexedRandom;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Which header (and file encoding details) the CSVs use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, strum::EnumString)]
#[serde(rename_all = "lowercase")]
#[strum(serialize_all = "lowercase", ascii_case_insensitive)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum CsvVariant {
    /// The scraper's own names, in the paper's order:
    /// `filename,title,image_url,page_url,uploader,upload_date,date_taken,description,artist,license,categories`.
    #[default]
    Default,
    /// Wikimedia Commons API field names:
    /// `title,url,descriptionurl,user,timestamp,DateTimeOriginal,ImageDescription,Artist,LicenseShortName,Categories`
    /// (the file name only inside `title`, as `File:…`).
    Commons,
    /// Mixed-case names written by a spreadsheet: a UTF-8 BOM, CRLF line ends,
    /// `File Name,Title,Image URL,Page URL,Uploader,Upload Date,Date Taken,Description,Author,License,Categories`.
    Spreadsheet,
}

impl CsvVariant {
    /// All variants.
    pub const ALL: [CsvVariant; 3] = [
        CsvVariant::Default,
        CsvVariant::Commons,
        CsvVariant::Spreadsheet,
    ];

    /// The variant's name as used on the command line and in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            CsvVariant::Default => "default",
            CsvVariant::Commons => "commons",
            CsvVariant::Spreadsheet => "spreadsheet",
        }
    }

    /// The header row.
    pub fn header(self) -> &'static [&'static str] {
        match self {
            CsvVariant::Default => &[
                "filename",
                "title",
                "image_url",
                "page_url",
                "uploader",
                "upload_date",
                "date_taken",
                "description",
                "artist",
                "license",
                "categories",
            ],
            CsvVariant::Commons => &[
                "title",
                "url",
                "descriptionurl",
                "user",
                "timestamp",
                "DateTimeOriginal",
                "ImageDescription",
                "Artist",
                "LicenseShortName",
                "Categories",
            ],
            CsvVariant::Spreadsheet => &[
                "File Name",
                "Title",
                "Image URL",
                "Page URL",
                "Uploader",
                "Upload Date",
                "Date Taken",
                "Description",
                "Author",
                "License",
                "Categories",
            ],
        }
    }
}

/// The free licences used, with their share (weights).
pub(crate) const LICENSES: [(&str, u32); 8] = [
    ("CC BY-SA 4.0", 45),
    ("CC BY 4.0", 15),
    ("CC BY-SA 3.0", 12),
    ("CC BY 2.0", 8),
    ("CC0", 6),
    ("Public domain", 5),
    ("CC BY-SA 2.0", 5),
    ("CC BY 3.0", 4),
];

const FIRST: [&str; 40] = [
    "Rahul", "Tanvir", "Nahid", "Sumon", "Arif", "Moheen", "Farhana", "Nusrat", "Shahriar",
    "Rafiq", "Jahid", "Mahmud", "Sabrina", "Tasnim", "Imran", "Ashik", "Mushfiq", "Anisur",
    "Sharmin", "Kamrul", "Ripon", "Mithun", "Debashis", "Subrata", "Anupam", "Partha", "Rumana",
    "Sadia", "Tahmid", "Zahid", "Biplob", "Shuvo", "Niloy", "Pritam", "Sourav", "Abir", "Mehedi",
    "Rezaul", "Salma", "Ayesha",
];
const LAST: [&str; 30] = [
    "Hasan",
    "Ahmed",
    "Rahman",
    "Islam",
    "Hossain",
    "Chowdhury",
    "Khan",
    "Sarkar",
    "Das",
    "Roy",
    "Biswas",
    "Mondal",
    "Sultana",
    "Akter",
    "Reeyad",
    "Kabir",
    "Uddin",
    "Alam",
    "Saha",
    "Paul",
    "Bhuiyan",
    "Talukder",
    "Mia",
    "Sheikh",
    "Karim",
    "Haque",
    "Banerjee",
    "Ghosh",
    "Dey",
    "Majumder",
];
const BENGALI_NAMES: [&str; 12] = [
    "সুমন",
    "রাহুল",
    "তানভীর",
    "নাহিদ",
    "ফারহানা",
    "আরিফ",
    "মেহেদী",
    "সাদিয়া",
    "অনুপম",
    "প্রীতম",
    "শুভ",
    "নিলয়",
];

/// `n` distinct Wikimedia-like user names.
pub(crate) fn uploader_names<R: Rng>(rng: &mut R, n: usize) -> Vec<String> {
    let mut seen = BTreeSet::new();
    let mut out = Vec::with_capacity(n);
    let mut tries = 0usize;
    while out.len() < n {
        tries += 1;
        let f = FIRST.choose(rng).copied().unwrap_or("User");
        let l = LAST.choose(rng).copied().unwrap_or("Name");
        let mut name = match rng.random_range(0..10u32) {
            0..=2 => format!("{f} {l}"),
            3 => format!("{f}{l}"),
            4 => format!("{}.{}", f.to_lowercase(), l.to_lowercase()),
            5 => format!("{f} {}", rng.random_range(1975..2005u32)),
            6 => BENGALI_NAMES
                .choose(rng)
                .map(|s| s.to_string())
                .unwrap_or_default(),
            7 => format!("{f}_{l}_{}", rng.random_range(1..100u32)),
            8 => format!("{l}{}", rng.random_range(10..1000u32)),
            _ => format!("{f} {l} (WMBD)"),
        };
        if tries > 50 * n + 100 {
            name = format!("{name} {}", out.len());
        }
        if seen.insert(name.clone()) {
            out.push(name);
        }
    }
    out
}

const SUBJECTS: [&str; 16] = [
    "Baul singer",
    "Fisherman",
    "Rickshaw puller",
    "Tea garden worker",
    "Student",
    "Farmer",
    "Boatman",
    "Street vendor",
    "Potter",
    "Weaver",
    "Dhaki drummer",
    "Woman in sari",
    "Old man",
    "Girl",
    "Boy",
    "Musician",
];
const PLACES: [&str; 16] = [
    "Kushtia",
    "Dhaka",
    "Rajshahi",
    "Sylhet",
    "Khulna",
    "Chittagong",
    "Barisal",
    "Sundarbans",
    "Kolkata",
    "Srimangal",
    "Bogra",
    "Rangpur",
    "Puthia",
    "Old Dhaka",
    "Cox's Bazar",
    "Shantiniketan",
];
const EVENTS: [&str; 8] = [
    "Pohela Boishakh",
    "Ekushey February",
    "Durga Puja",
    "Wiki Loves Monuments",
    "Boi Mela",
    "Nabanna Utsab",
    "Rath Yatra",
    "Eid ul-Fitr",
];
const BENGALI_PHRASES: [&str; 8] = [
    "বাউল গান",
    "গ্রামের মানুষ",
    "পহেলা বৈশাখ",
    "নৌকার মাঝি",
    "চা বাগান",
    "শিশু",
    "বইমেলা",
    "জেলে",
];

/// A Wikimedia-like source file name (with spaces, parentheses, commas, some
/// Bengali script), not yet checked for uniqueness.
fn source_name<R: Rng>(rng: &mut R, year: u32) -> String {
    let subject = SUBJECTS.choose(rng).copied().unwrap_or("Person");
    let place = PLACES.choose(rng).copied().unwrap_or("Dhaka");
    let n = rng.random_range(1..60u32);
    match rng.random_range(0..9u32) {
        0 | 1 => format!("{subject} at {place} ({year}).jpg"),
        2 => format!("{subject} in {place}, {year}.jpg"),
        3 => format!(
            "{} {n}.jpg",
            BENGALI_PHRASES.choose(rng).copied().unwrap_or("মানুষ")
        ),
        4 => {
            let f = FIRST.choose(rng).copied().unwrap_or("A");
            let l = LAST.choose(rng).copied().unwrap_or("B");
            if rng.random_bool(0.5) {
                format!("{f} {l} (cropped).jpg")
            } else {
                format!("{f} {l} {year}.jpg")
            }
        }
        5 => format!(
            "IMG_{year}{:02}{:02}_{:02}{:02}{:02}.jpg",
            rng.random_range(1..13u32),
            rng.random_range(1..29u32),
            rng.random_range(6..20u32),
            rng.random_range(0..60u32),
            rng.random_range(0..60u32)
        ),
        6 => format!("DSC_{:04}.JPG", rng.random_range(1..10000u32)),
        7 => format!(
            "{} {year} - {place} {n}.jpeg",
            EVENTS.choose(rng).copied().unwrap_or("Festival")
        ),
        _ => format!(
            "{subject} of {place} - {} ({n}).jpg",
            subject.to_lowercase()
        ),
    }
}

use crate::vocab::names::stem;

/// The head-image stem of a source file: its stem with spaces replaced by `_`.
pub(crate) fn head_stem(source: &str) -> String {
    stem(source).replace(' ', "_")
}

/// One source image's metadata.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SourceMeta {
    /// File name on Commons, e.g. `Baul singer at Kushtia (2019).jpg`.
    pub filename: String,
    /// The uploader's user name.
    pub uploader: String,
    /// Upload timestamp, ISO 8601 (`2019-04-12T15:30:12Z`).
    pub upload_date: String,
    /// Capture date as EXIF gives it (`2019:04:10 14:22:05`), a date, or empty.
    pub date_taken: String,
    /// Free-text description (commas, quotes, newlines, HTML, Bengali script).
    pub description: String,
    /// Attribution (often an HTML link to the uploader, sometimes someone else).
    pub artist: String,
    /// Licence short name.
    pub license: String,
    /// Categories, `|`-separated.
    pub categories: String,
}

/// Makes `n` distinct source file names; their head stems are distinct too.
pub(crate) fn source_names<R: Rng>(rng: &mut R, n: usize) -> Vec<String> {
    let mut stems = BTreeSet::new();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let year = rng.random_range(2008..2025u32);
        let mut name = source_name(rng, year);
        let mut k = 2;
        while stems.contains(&head_stem(&name).to_lowercase()) {
            let (s, ext) = name.rsplit_once('.').unwrap_or((name.as_str(), "jpg"));
            name = format!("{s} ({k}).{ext}");
            k += 1;
        }
        stems.insert(head_stem(&name).to_lowercase());
        out.push(name);
    }
    out
}

/// Samples the rest of a source's metadata.
pub(crate) fn source_meta<R: Rng>(rng: &mut R, filename: &str, uploader: &str) -> SourceMeta {
    let year = rng.random_range(2010..2025u32);
    let (mo, d) = (rng.random_range(1..13u32), rng.random_range(1..29u32));
    let (hh, mm, ss) = (
        rng.random_range(0..24u32),
        rng.random_range(0..60u32),
        rng.random_range(0..60u32),
    );
    let upload_date = format!("{year}-{mo:02}-{d:02}T{hh:02}:{mm:02}:{ss:02}Z");
    let date_taken = match rng.random_range(0..6u32) {
        0 => String::new(),
        1 => format!("{year}-{mo:02}-{:02}", d.saturating_sub(1).max(1)),
        2 => format!("circa {}", year - rng.random_range(0..30u32)),
        _ => format!(
            "{year}:{mo:02}:{:02} {:02}:{:02}:{:02}",
            d.saturating_sub(rng.random_range(0..3u32)).max(1),
            rng.random_range(6..20u32),
            rng.random_range(0..60u32),
            rng.random_range(0..60u32)
        ),
    };
    let place = PLACES.choose(rng).copied().unwrap_or("Dhaka");
    let subject = SUBJECTS
        .choose(rng)
        .copied()
        .unwrap_or("Person")
        .to_lowercase();
    let bn = BENGALI_PHRASES.choose(rng).copied().unwrap_or("মানুষ");
    let description = match rng.random_range(0..6u32) {
        0 => format!("A {subject} in {place}, Bangladesh, during the morning market."),
        1 => format!("{bn}, {place}। ছবিটি {year} সালে তোলা।"),
        2 => format!(
            "<p>A {subject} photographed at <a href=\"https://en.wikipedia.org/wiki/{}\">{place}</a>.</p>",
            place.replace(' ', "_")
        ),
        3 => format!("\"{bn}\" ({subject}), {place}\nTaken during a photo walk, {year}."),
        4 => format!(
            "English: A {subject} near {place}.\nবাংলা: {bn}, {place}।\n<i>Wiki Loves Folklore {year}</i>"
        ),
        _ => format!("{subject}, {place}, \"smiling\", {year}"),
    };
    let artist = match rng.random_range(0..10u32) {
        0..=5 => format!(
            "<a href=\"//commons.wikimedia.org/wiki/User:{u}\" title=\"User:{u}\">{uploader}</a>",
            u = uploader.replace(' ', "_")
        ),
        6 => uploader.to_string(),
        7 => format!("{uploader} / Wiki Loves Folklore"),
        _ => {
            let f = FIRST.choose(rng).copied().unwrap_or("A");
            let l = LAST.choose(rng).copied().unwrap_or("B");
            format!("{f} {l}")
        }
    };
    let total: u32 = LICENSES.iter().map(|l| l.1).sum();
    let mut pick = rng.random_range(0..total);
    let mut license = LICENSES[0].0;
    for (name, w) in LICENSES {
        if pick < w {
            license = name;
            break;
        }
        pick -= w;
    }
    let mut cats = vec![
        format!("People of {place}"),
        "People of Bangladesh".to_string(),
    ];
    if rng.random_bool(0.5) {
        cats.push(format!(
            "{} in Bangladesh",
            SUBJECTS.choose(rng).copied().unwrap_or("People")
        ));
    }
    if rng.random_bool(0.3) {
        cats.push(format!("Images from Wiki Loves Folklore {year}"));
    }
    SourceMeta {
        filename: filename.to_string(),
        uploader: uploader.to_string(),
        upload_date,
        date_taken,
        description,
        artist,
        license: license.to_string(),
        categories: cats.join("|"),
    }
}

/// Percent-encodes a path segment the way MediaWiki URLs look (spaces already `_`).
fn url_encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'_' | b'-' | b'.' | b'~' => {
                out.push(b as char)
            }
            _ => out.push_str(&format!("%{b:02X}")),
        }
    }
    out
}

/// `(image_url, page_url)` of a Commons file.
pub(crate) fn urls(filename: &str) -> (String, String) {
    let under = filename.replace(' ', "_");
    let h = blake3::hash(under.as_bytes()).to_hex();
    let enc = url_encode(&under);
    (
        format!(
            "https://upload.wikimedia.org/wikipedia/commons/{}/{}/{enc}",
            &h[..1],
            &h[..2]
        ),
        format!("https://commons.wikimedia.org/wiki/File:{enc}"),
    )
}

fn row(v: CsvVariant, m: &SourceMeta) -> Vec<String> {
    let (image_url, page_url) = urls(&m.filename);
    let title = format!("File:{}", m.filename);
    match v {
        CsvVariant::Default | CsvVariant::Spreadsheet => vec![
            m.filename.clone(),
            title,
            image_url,
            page_url,
            m.uploader.clone(),
            m.upload_date.clone(),
            m.date_taken.clone(),
            m.description.clone(),
            m.artist.clone(),
            m.license.clone(),
            m.categories.clone(),
        ],
        CsvVariant::Commons => vec![
            title,
            image_url,
            page_url,
            m.uploader.clone(),
            m.upload_date.clone(),
            m.date_taken.clone(),
            m.description.clone(),
            m.artist.clone(),
            m.license.clone(),
            m.categories.clone(),
        ],
    }
}

/// The bytes of one split's CSV.
pub(crate) fn csv_bytes(v: CsvVariant, rows: &[SourceMeta], name: &str) -> Result<Vec<u8>> {
    let terminator = match v {
        CsvVariant::Spreadsheet => csv::Terminator::CRLF,
        _ => csv::Terminator::Any(b'\n'),
    };
    let mut buf = Vec::new();
    if v == CsvVariant::Spreadsheet {
        buf.extend_from_slice(b"\xEF\xBB\xBF");
    }
    let err = |e: csv::Error| Error::Csv {
        path: name.to_string(),
        line: None,
        message: format!("writing failed: {e}"),
    };
    {
        let mut w = csv::WriterBuilder::new()
            .terminator(terminator)
            .from_writer(&mut buf);
        w.write_record(v.header()).map_err(err)?;
        for m in rows {
            w.write_record(row(v, m)).map_err(err)?;
        }
        w.flush().map_err(|e| Error::io(name, e))?;
    }
    Ok(buf)
}

/// A short loader script, as the release's `demo.py` might read.
pub(crate) const DEMO_PY: &str = r#"""Load a Bengal-HP_RU annotation and draw it on its image.

Usage: python demo.py train/images_train/<name>.jpg
"""
import os
import sys

import cv2
import numpy as np


def npz_path(image_path):
    folder, name = os.path.split(image_path)
    split_dir = os.path.dirname(folder)
    split = "train" if folder.endswith("images_train") else "test"
    return os.path.join(split_dir, "npz_" + split, os.path.splitext(name)[0] + ".npz")


def main(image_path):
    image = cv2.imread(image_path)
    data = np.load(npz_path(image_path))
    for key in data.files:
        print(key, data[key].dtype, data[key].shape)
    landmarks = data["landmarks_68"]
    x1, y1, x2, y2 = data["bbox"].astype(int)
    cv2.rectangle(image, (x1, y1), (x2, y2), (0, 255, 0), 1)
    for x, y in landmarks[:, :2]:
        cv2.circle(image, (int(x), int(y)), 1, (0, 0, 255), -1)
    label = "P %.1f Y %.1f R %.1f" % (data["pitch"], data["yaw"], data["roll"])
    cv2.putText(image, label, (5, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1)
    cv2.imshow("Bengal-HP_RU", image)
    cv2.waitKey(0)


if __name__ == "__main__":
    main(sys.argv[1])
"#;
