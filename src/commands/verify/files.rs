//! Checks on the layout and on the files themselves: `layout`, `pairing`,
//! `annotations.*`, `images.*`.

use super::check_id::CheckId;
use std::collections::{BTreeMap, HashMap};

use serde_json::json;

use super::plausible::{findings, FileSigns, Finding};
use super::report::{CheckResult, Status};
use super::scan::{ImageFacts, NpzFacts, ScanFacts};
use crate::error::hint::{Hint, Text, Word};
use crate::release::schema::Schema;
use crate::release::Release;
use crate::sample::Split;
use crate::vocab::names::stem;

/// `layout`: the required files and folders exist; extra files and skipped entries are listed.
/// Archive litter left out of the listing is mentioned once, without failing or warning.
pub fn layout(release: &Release) -> CheckResult {
    let missing = release.missing();
    let ignored = release.ignored_files();
    let issues = release.listing_issues();
    let mut extra: Vec<String> = release.extra_files().to_vec();
    for split in Split::ALL {
        extra.extend(release.files(split).other.iter().cloned());
    }
    let bad: Vec<String> = issues
        .iter()
        .map(|i| format!("{}: {}", i.path, i.problem))
        .collect();
    let (status, message) = if !missing.is_empty() {
        (Status::Fail, format!("missing: {}", missing.join(", ")))
    } else if !bad.is_empty() {
        (
            Status::Fail,
            format!("{} entries could not be read safely", bad.len()),
        )
    } else if !extra.is_empty() {
        (
            Status::Warn,
            format!(
                "all required parts present; {} unexpected file(s)",
                extra.len()
            ),
        )
    } else {
        (
            Status::Pass,
            "train.csv, test.csv and the four folders are present".to_string(),
        )
    };
    let message = match ignored.first() {
        Some(first) => format!(
            "{message}; {} archive litter file(s) ignored (e.g. {first})",
            ignored.len()
        ),
        None => message,
    };
    let examples = missing
        .iter()
        .map(|m| format!("missing: {m}"))
        .chain(bad)
        .chain(extra.iter().map(|e| format!("extra: {e}")));
    CheckResult::new(CheckId::Layout, status, message)
        .values(
            json!([
                "train.csv",
                "test.csv",
                "train/images_train/",
                "train/npz_train/",
                "test/images_test/",
                "test/npz_test/"
            ]),
            json!({"missing": missing, "extra": extra.len(), "unreadable_entries": issues.len(), "litter_ignored": ignored.len()}),
        )
        .examples(examples)
}

/// The names of `names` whose stem another of them has too, in name order.
fn sharing_a_stem(names: &[String]) -> impl Iterator<Item = &str> {
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for n in names {
        *seen.entry(stem(n)).or_default() += 1;
    }
    let mut out: Vec<&str> = names
        .iter()
        .map(String::as_str)
        .filter(|n| seen.get(stem(n)).is_some_and(|&c| c > 1))
        .collect();
    out.sort_unstable();
    out.into_iter()
}

/// `pairing`: every image has its `.npz` and every `.npz` its image, by stem.
pub fn pairing(release: &Release) -> CheckResult {
    let mut orphans = Vec::new();
    let mut counts = BTreeMap::new();
    for split in Split::ALL {
        let f = release.files(split);
        let imgs: HashMap<&str, &str> = f.images.iter().map(|i| (stem(i), i.as_str())).collect();
        let npz: HashMap<&str, &str> = f.npz.iter().map(|n| (stem(n), n.as_str())).collect();
        let mut no_npz: Vec<&str> = imgs
            .iter()
            .filter(|(s, _)| !npz.contains_key(*s))
            .map(|(_, i)| *i)
            .collect();
        let mut no_img: Vec<&str> = npz
            .iter()
            .filter(|(s, _)| !imgs.contains_key(*s))
            .map(|(_, n)| *n)
            .collect();
        no_npz.sort_unstable();
        no_img.sort_unstable();
        let dup_stems = f.images.len() - imgs.len();
        let dup_npz_stems = f.npz.len() - npz.len();
        counts.insert(
            split.name(),
            json!({"images_without_npz": no_npz.len(), "npz_without_image": no_img.len(), "images_sharing_a_stem": dup_stems, "npz_sharing_a_stem": dup_npz_stems}),
        );
        orphans.extend(
            no_npz
                .iter()
                .map(|i| format!("{}: no annotation", release.image_path(split, i))),
        );
        orphans.extend(
            no_img
                .iter()
                .map(|n| format!("{}: no image", release.npz_path(split, n))),
        );
        if dup_stems > 0 {
            orphans.push(format!(
                "{split}: {dup_stems} image(s) share a stem with another image"
            ));
            orphans.extend(
                sharing_a_stem(&f.images)
                    .map(|i| format!("{}: shares its stem", release.image_path(split, i))),
            );
        }
        if dup_npz_stems > 0 {
            orphans.push(format!(
                "{split}: {dup_npz_stems} annotation file(s) share a stem with another (e.g. Foo.npz and Foo.NPZ)"
            ));
            orphans.extend(
                sharing_a_stem(&f.npz)
                    .map(|n| format!("{}: shares its stem", release.npz_path(split, n))),
            );
        }
    }
    let status = if orphans.is_empty() {
        Status::Pass
    } else {
        Status::Fail
    };
    let message = if orphans.is_empty() {
        "every image has its annotation and every annotation its image".to_string()
    } else {
        format!("{} orphan(s)", orphans.len())
    };
    CheckResult::new(CheckId::Pairing, status, message)
        .values(json!({"train": {"images_without_npz": 0, "npz_without_image": 0}, "test": {"images_without_npz": 0, "npz_without_image": 0}}), json!(counts))
        .examples(orphans)
}

/// `annotations.schema`, `annotations.finite`, `annotations.ranges`,
/// `annotations.plausible`, and the findings behind the last (the report's `warnings`).
pub fn annotations(
    release: &Release,
    facts: &ScanFacts,
    schema_found: Option<&Schema>,
    schema_error: Option<&str>,
) -> (Vec<CheckResult>, Vec<Finding>) {
    let n = facts.npz().count();
    let disp = |f: &NpzFacts| release.npz_path(f.split, f.name(release));
    let errors: Vec<String> = facts
        .npz()
        .filter_map(|f| f.error.as_deref().map(str::to_string))
        .collect();
    let schema = if let Some(e) = schema_error {
        let key = Hint::NameKey(crate::release::schema::KeyRole::Landmarks);
        CheckResult::new(
            CheckId::Schema,
            Status::Fail,
            Text::new("no schema detected").advice([
                Word::from(": pass "),
                Word::Hint(key.clone()),
                Word::from(" / "),
                Word::Hint(Hint::SchemaFile),
            ]),
        )
        .hint(key)
        .values(json!("landmarks (68, 2|3), bbox (4), angles"), json!(e))
        .examples([e.to_string()])
    } else if n == 0 {
        CheckResult::new(
            CheckId::Schema,
            Status::Fail,
            "no annotation files found: nothing was read",
        )
        .values(json!("at least one .npz per head image"), json!(0))
    } else if let Some(no_pose) = no_angles(release, facts, schema_found) {
        no_pose
    } else if let (true, Some(alts)) = (
        errors.is_empty(),
        schema_found
            .map(|s| s.alternates.as_slice())
            .filter(|a| !a.is_empty()),
    ) {
        CheckResult::new(
            CheckId::Schema,
            Status::Warn,
            format!(
                "all {n} annotation files readable with a valid schema, but not every file names a role alike: {}",
                alternates_text(alts)
            ),
        )
        .values(json!(n), json!(n))
        .examples(alts.iter().map(|alt| {
            format!(
                "{}: {} key {:?} (the other files: {:?})",
                alt.example,
                alt.role.noun(),
                alt.key,
                alt.instead_of
            )
        }))
    } else if errors.is_empty() {
        CheckResult::new(
            CheckId::Schema,
            Status::Pass,
            format!("all {n} annotation files readable with a valid schema"),
        )
        .values(json!(n), json!(n))
    } else {
        CheckResult::new(
            CheckId::Schema,
            Status::Fail,
            format!(
                "{} of {n} annotation files unreadable or malformed",
                errors.len()
            ),
        )
        .values(json!(n), json!(n - errors.len()))
        .examples(errors)
    };
    let ok: Vec<&NpzFacts> = facts.npz().filter(|f| f.error.is_none()).collect();
    let (Some(schema_found), false) = (
        schema_found.filter(|_| schema_error.is_none()),
        ok.is_empty(),
    ) else {
        return (
            vec![
                schema,
                CheckResult::skip(CheckId::Finite, "no readable annotation files"),
                CheckResult::skip(CheckId::Ranges, "no readable annotation files"),
                CheckResult::skip(CheckId::Plausible, "no readable annotation files"),
            ],
            Vec::new(),
        );
    };
    let nonfinite: Vec<String> = ok
        .iter()
        .filter(|f| f.nonfinite != 0)
        .map(|f| {
            format!(
                "{}: non-finite {}",
                disp(f),
                f.nonfinite_fields().join(", ")
            )
        })
        .collect();
    let finite = CheckResult::new(
        CheckId::Finite,
        if nonfinite.is_empty() {
            Status::Pass
        } else {
            Status::Fail
        },
        if nonfinite.is_empty() {
            "no NaN or infinite values".to_string()
        } else {
            format!("{} file(s) hold NaN or infinite values", nonfinite.len())
        },
    )
    .values(json!(0), json!(nonfinite.len()))
    .examples(nonfinite);

    let out_of_range: Vec<String> = ok
        .iter()
        .filter(|f| f.angle_out_of_range)
        .map(|f| format!("{}: angle outside [-180, 180]", disp(f)))
        .collect();
    let empty_box: Vec<String> = ok
        .iter()
        .filter(|f| f.bbox_empty)
        .map(|f| format!("{}: empty or missing bbox", disp(f)))
        .collect();
    let beyond90_files: Vec<String> = ok
        .iter()
        .filter(|f| f.angle_beyond_90)
        .map(|f| format!("{}: an angle beyond ±90", disp(f)))
        .collect();
    let beyond90 = beyond90_files.len();
    let box_out: Vec<String> = ok
        .iter()
        .filter(|f| f.bbox_outside)
        .map(|f| format!("{}: bbox outside the image", disp(f)))
        .collect();
    let lm_out: u64 = ok.iter().map(|f| u64::from(f.landmarks_outside)).sum();
    let lm_checked: u64 = ok.iter().map(|f| u64::from(f.landmarks_checked)).sum();
    let lm_files: Vec<String> = ok
        .iter()
        .filter(|f| f.landmarks_outside > 0)
        .map(|f| {
            format!(
                "{}: {} landmark(s) outside the image",
                disp(f),
                f.landmarks_outside
            )
        })
        .collect();
    let fraction_out = if lm_checked > 0 {
        lm_out as f64 / lm_checked as f64
    } else {
        0.0
    };
    let fails = out_of_range.len() + empty_box.len();
    let warns = beyond90 + box_out.len() + lm_files.len();
    let status = Status::from_flags(fails > 0, warns > 0);
    let message = format!(
        "{} angle(s) outside ±180, {} empty box(es) (fail); {} file(s) with an angle beyond ±90, {} box(es) outside the image, {:.3}% of landmarks outside (warn)",
        out_of_range.len(),
        empty_box.len(),
        beyond90,
        box_out.len(),
        100.0 * fraction_out
    );
    let ranges = CheckResult::new(CheckId::Ranges, status, message)
        .values(
            json!({"angles_deg": [-180, 180], "bbox": "non-empty, inside the image", "landmark_tolerance_px": super::scan::LANDMARK_TOLERANCE_PX}),
            json!({"angles_outside_180": out_of_range.len(), "angles_beyond_90": beyond90, "empty_bbox": empty_box.len(), "bbox_outside": box_out.len(), "landmarks_outside_fraction": fraction_out}),
        )
        .examples(
            out_of_range
                .into_iter()
                .chain(empty_box)
                .chain(beyond90_files)
                .chain(box_out)
                .chain(lm_files),
        );
    let (plausible, found) = plausible(release, &ok, schema_found);
    (vec![schema, finite, ranges, plausible], found)
}

/// `annotations.schema` failing when annotation files read under the schema hold no
/// angles (`None` when every readable one has them).
/// "3 files name the landmarks `points`, the rest `landmarks` (read as the landmarks)".
pub(crate) fn alternates_text(alts: &[crate::release::schema::KeyAlternate]) -> String {
    alts.iter()
        .map(|alt| {
            format!(
                "{} file(s) name the {} {:?} where the rest say {:?} (read as the {})",
                alt.files,
                alt.role.noun(),
                alt.key,
                alt.instead_of,
                alt.role.noun()
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn no_angles(release: &Release, facts: &ScanFacts, schema: Option<&Schema>) -> Option<CheckResult> {
    let schema = schema?;
    let ok: Vec<&NpzFacts> = facts.npz().filter(|f| f.error.is_none()).collect();
    let without: Vec<String> = ok
        .iter()
        .filter(|f| !f.has_pose)
        .map(|f| format!("{}: no angles", release.npz_path(f.split, f.name(release))))
        .collect();
    if without.is_empty() {
        return None;
    }
    let why = if schema.angles.is_none() {
        format!(
            "no angles under the detected schema (landmarks {:?}; no pitch/yaw/roll scalars or 3-vector found)",
            schema.landmarks
        )
    } else {
        "angles missing".to_string()
    };
    Some(
        CheckResult::new(
            CheckId::Schema,
            Status::Fail,
            Text::new(format!(
                "{} of {} annotation files hold {why}",
                without.len(),
                facts.npz().count()
            ))
            .angle_keys(": name them with ", ""),
        )
        .hint(Hint::NameKey(crate::release::schema::KeyRole::AngleVector))
        .values(
            json!("landmarks and angles in every file"),
            json!({"without_angles": without.len()}),
        )
        .examples(without),
    )
}

/// `annotations.plausible`: radians, normalised landmarks, the other box layout, another
/// axis order (see [`super::plausible::findings`]).
fn plausible(release: &Release, ok: &[&NpzFacts], schema: &Schema) -> (CheckResult, Vec<Finding>) {
    let signs: Vec<FileSigns> = ok.iter().map(|f| f.signs).collect();
    let name = |i: usize| release.npz_path(ok[i].split, ok[i].name(release));
    let found = findings(&signs, &name, schema);
    let derived = signs.iter().filter(|s| s.derived_raw.is_some()).count();
    let status = Status::from_flags(
        found.iter().any(|f| f.status == Status::Fail),
        found.iter().any(|f| f.status == Status::Warn),
    );
    let order = if derived >= super::plausible::MIN_ORDER_HEADS {
        format!("the axis order fits the poses re-derived for {derived} sampled heads")
    } else {
        format!(
            "axis order not compared ({derived} heads re-derived, fewer than {})",
            super::plausible::MIN_ORDER_HEADS
        )
    };
    let message = if found.is_empty() {
        Text::new(format!(
            "angles read as degrees, landmarks as pixels, boxes as {}; {order}",
            match schema.bbox_format {
                crate::release::schema::BBoxFormat::Xyxy => "xyxy",
                crate::release::schema::BBoxFormat::Xywh => "xywh",
            }
        ))
    } else {
        let mut t = Text::default();
        for (i, f) in found.iter().enumerate() {
            t = t
                .plain(if i > 0 { " | " } else { "" })
                .append(f.text.clone());
        }
        t
    };
    let check = CheckResult::new(CheckId::Plausible, status, message)
        .values(
            json!({"angles": "degrees, not all within ±π", "landmarks": "pixels, not all inside [0, 1]²", "bbox": "non-empty under the layout read", "angle_order": "fits the re-derived poses"}),
            json!({"findings": found.iter().map(|f| f.id).collect::<Vec<_>>(), "fix": found.iter().map(|f| f.fix.as_str()).collect::<Vec<_>>(), "heads_rederived": derived}),
        )
        .example_texts(found.iter().map(|f| f.text.clone()))
        .fixes(found.iter().map(|f| f.hint.clone()))
        .hints(found.iter().map(|f| f.hint.clone()));
    (check, found)
}

/// `images.decode`: headers (or full decodes with `deep`) of every image.
pub fn decode(release: &Release, facts: &ScanFacts, deep: bool) -> CheckResult {
    let path = |f: &ImageFacts| release.image_path(f.split, f.name(release));
    let mut fails: Vec<Text> = Vec::new();
    for f in facts.images() {
        if let Some(e) = f.error() {
            fails.push(e.clone());
        } else if let Some(e) = f.decode_error() {
            fails.push(Text::new(format!("{}: ", path(f))).append(e.clone()));
        }
    }
    let no_eoi: Vec<String> = facts
        .images()
        .filter(|f| f.error().is_none() && f.missing_eoi)
        .map(|f| format!("{}: no end-of-image marker (truncated?)", path(f)))
        .collect();
    let mismatched: Vec<String> = facts
        .images()
        .filter_map(|f| f.format_mismatch().map(str::to_string))
        .collect();
    let n = facts.images().count();
    // A file whose content is not what its name says (a PNG named .jpg) fails:
    // the release is JPEGs, and tools that trust the extension misread it.
    let status = Status::from_flags(
        !fails.is_empty() || !mismatched.is_empty(),
        !no_eoi.is_empty(),
    );
    let mode = if deep {
        Text::new("fully decoded (strict)")
    } else {
        Text::new("headers read").clause(" (pass ", Hint::Deep, " to decode every pixel)")
    };
    let message = Text::new(format!("{n} images "))
        .append(mode)
        .plain(format!(
            ": {} unreadable, {} without an end marker, {} with a misleading extension",
            fails.len(),
            no_eoi.len(),
            mismatched.len()
        ));
    let hints = if deep { Vec::new() } else { vec![Hint::Deep] };
    CheckResult::new(CheckId::Decode, status, message)
        .hints(hints)
        .values(json!({"unreadable": 0, "format_mismatch": 0}), json!({"unreadable": fails.len(), "missing_end_marker": no_eoi.len(), "format_mismatch": mismatched.len(), "deep": deep}))
        .example_texts(
            fails
                .into_iter()
                .chain(no_eoi.into_iter().map(Text::new))
                .chain(mismatched.into_iter().map(Text::new)),
        )
}

/// Perceptual hashes this close (Hamming distance, of 64 bits) count as near-duplicates.
pub(crate) const NEAR_DUPLICATE_BITS: u32 = 2;

/// `images.duplicates`: byte-identical images anywhere fail; with `deep`,
/// near-identical pixels across splits warn.
pub fn duplicates(release: &Release, facts: &ScanFacts, deep: bool) -> CheckResult {
    // Sorted by content hash, so byte-identical images sit next to each other.
    let mut hashed: Vec<(&[u8; 32], &ImageFacts)> = facts
        .images()
        .filter_map(|f| f.hash.as_ref().map(|h| (h, f)))
        .collect();
    hashed.sort_unstable_by_key(|(h, _)| *h);
    let same: Vec<&[(&[u8; 32], &ImageFacts)]> = hashed
        .chunk_by(|a, b| a.0 == b.0)
        .filter(|g| g.len() > 1)
        .collect();
    let mut groups: Vec<Vec<String>> = same
        .iter()
        .map(|g| {
            let mut g: Vec<String> = g
                .iter()
                .map(|(_, f)| release.image_path(f.split, f.name(release)))
                .collect();
            g.sort();
            g
        })
        .collect();
    groups.sort();
    let cross_exact = same
        .iter()
        .filter(|g| g.iter().any(|(_, f)| f.split != g[0].1.split))
        .count();
    let mut near = Vec::new();
    if deep {
        let hashes = |split: Split| -> Vec<(u64, &str)> {
            facts
                .images()
                .filter(|f| f.split == split)
                .filter_map(|f| f.phash.map(|h| (h, f.name(release))))
                .collect()
        };
        let (train, test) = (hashes(Split::Train), hashes(Split::Test));
        let bits = |v: &[(u64, &str)]| v.iter().map(|x| x.0).collect::<Vec<u64>>();
        for (i, j) in super::near::near_pairs(&bits(&train), &bits(&test), NEAR_DUPLICATE_BITS) {
            near.push(format!(
                "{} ≈ {}",
                release.image_path(Split::Train, train[i].1),
                release.image_path(Split::Test, test[j].1)
            ));
        }
        near.sort();
        // Byte-identical pairs are already reported.
        near.retain(|pair| {
            !groups
                .iter()
                .any(|g| pair.split(" ≈ ").all(|p| g.iter().any(|x| x == p)))
        });
    }
    let status = Status::from_flags(!groups.is_empty(), !near.is_empty());
    let message = Text::new(format!(
        "{} group(s) of byte-identical images ({} across splits)",
        groups.len(),
        cross_exact
    ));
    let message = if deep {
        message.plain(format!(
            "; {} near-identical train/test pair(s) by perceptual hash",
            near.len()
        ))
    } else {
        message.clause("; perceptual near-duplicates need ", Hint::Deep, "")
    };
    let hints = if deep { Vec::new() } else { vec![Hint::Deep] };
    CheckResult::new(CheckId::Duplicates, status, message)
        .hints(hints)
        .values(json!({"identical_groups": 0}), json!({"identical_groups": groups.len(), "identical_across_splits": cross_exact, "near_duplicates_across_splits": if deep { json!(near.len()) } else { json!(null) }}))
        .examples(groups.iter().map(|g| format!("identical: {}", g.join(" = "))).chain(near))
}
