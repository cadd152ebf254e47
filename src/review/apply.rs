//! `bengal-hp apply`: a corrected copy of a release, from a corrections file.
//!
//! The copy has the release's layout and files. A corrected head's annotation
//! file is the original zip with only its angle members rewritten (same keys,
//! dtype, shape, member order, compression and time stamp; the unit the schema
//! names); every other member is copied compressed bytes and all
//! (`ZipWriter::raw_copy_file`), and every other file of the release byte for
//! byte. An excluded head's image and annotation file are left out; the
//! metadata CSVs are kept whole (their source rows stay, as a source image
//! whose heads are all excluded is still a source of the release). The copy is
//! written in a temporary folder beside `out` and renamed into place (as
//! `export` does), so it appears whole or not at all.

use std::collections::HashMap;
use std::io::{Cursor, Read};
use std::path::Path;

use serde::Serialize;

use super::corrections::{Corrections, Status};
use crate::commands::verify::{PerSplit, Profile};
use crate::error::{Error, Result, ReviewError, RewriteError};
use crate::release::schema::{key_held, AngleSource, AngleUnit, KeyAlternate, KeyRole, Schema};
use crate::release::Release;
use crate::sample::Split;
use crate::vocab::pose::{Axis, EulerAngles};

/// What [`apply`] did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApplySummary {
    /// The corrected copy.
    pub out: String,
    /// Heads whose angles were replaced (`split/image`).
    pub corrected: Vec<String>,
    /// Heads left out.
    pub excluded: Vec<String>,
    /// Heads reviewed and kept as stored.
    pub kept: usize,
    /// Files copied unchanged.
    pub files_copied: usize,
    /// Head images in the copy, per split.
    pub heads: PerSplit,
    /// The figures the copy should verify with: the release's expected figures
    /// with the excluded heads taken off (sources and uploaders unchanged: the
    /// CSV rows are kept).
    pub profile: Profile,
}

/// A correction checked against the release: its npz's path and what to do.
#[derive(Debug, Clone)]
struct Planned {
    status: Status,
    angles: Option<EulerAngles>,
    label: String,
}

/// Checks every row against the release: the head must exist in the split named
/// (exactly, by file name), its values in range. All problems are listed in one
/// error (at most 20 shown).
pub(crate) fn check_corrections(release: &Release, corrections: &Corrections) -> Result<()> {
    let mut problems = Vec::new();
    for r in corrections.rows() {
        if let Err(m) = r.check() {
            problems.push(format!("{}/{}: {m}", r.split, r.image));
            continue;
        }
        let images = &release.files(r.split).images;
        if images
            .binary_search_by(|i| i.as_str().cmp(&r.image))
            .is_err()
        {
            problems.push(format!(
                "{}/{}: no such head image in the release",
                r.split,
                crate::render::escape(&r.image)
            ));
        } else if release.npz_for(r.split, &r.image).is_none() {
            problems.push(format!(
                "{}/{}: the head has no annotation file to correct",
                r.split, r.image
            ));
        }
    }
    if problems.is_empty() {
        return Ok(());
    }
    let n = problems.len();
    problems.truncate(20);
    Err(ReviewError::Refused { count: n, problems }.into())
}

/// How many left-out entries an apply refusal names.
const LEFT_OUT_SHOWN: usize = 10;

/// Writes the corrected copy of `release` to `out` (see the module). `expected`
/// is what the release itself should verify with (its profile); the summary's
/// profile is that minus the excluded heads.
// The run's cancel token made it eight; the arguments are each one thing.
#[allow(clippy::too_many_arguments)]
pub fn apply(
    release: &Release,
    schema: &Schema,
    corrections: &Corrections,
    out: &Path,
    expected: &Profile,
    force: bool,
    progress: &dyn crate::vocab::progress::Progress,
    cancel: &crate::output::Cancel,
) -> Result<ApplySummary> {
    check_corrections(release, corrections)?;
    // An entry the listing left out is a file the copy would silently lack.
    let issues = release.listing_issues();
    if !issues.is_empty() {
        return Err(ReviewError::LeftOut {
            location: release.location().to_string(),
            count: issues.len(),
            entries: issues
                .iter()
                .take(LEFT_OUT_SHOWN)
                .map(|i| {
                    format!(
                        "{}: {}",
                        crate::vocab::untrusted::escape(&i.path),
                        crate::vocab::untrusted::escape(&i.problem)
                    )
                })
                .collect(),
        }
        .into());
    }
    let Some(angle_source) = schema.angles.clone() else {
        return Err(ReviewError::NoAngles {
            location: release.location().to_string(),
        }
        .into());
    };
    // Root-relative paths of the files a decision touches.
    let mut plan: HashMap<String, Planned> = HashMap::new();
    let mut skip: HashMap<String, ()> = HashMap::new();
    let (mut corrected, mut excluded, mut kept) = (Vec::new(), Vec::new(), 0usize);
    let mut gone = [0usize; 2];
    for r in corrections.rows() {
        let npz = release
            .npz_for(r.split, &r.image)
            .unwrap_or_else(|| unreachable!("checked"));
        let npz_rel = release.npz_path(r.split, npz);
        let label = format!("{}/{}", r.split, r.image);
        match r.status {
            Status::Kept => kept += 1,
            Status::Corrected => {
                plan.insert(
                    npz_rel,
                    Planned {
                        status: r.status,
                        angles: r.angles(),
                        label: label.clone(),
                    },
                );
                corrected.push(label);
            }
            Status::Excluded => {
                skip.insert(npz_rel, ());
                skip.insert(release.image_path(r.split, &r.image), ());
                gone[usize::from(r.split == Split::Test)] += 1;
                excluded.push(label);
            }
        }
    }
    let staging = crate::commands::export::Staging::new(release, out, force)?;
    let files: Vec<(String, u64)> = release
        .file_paths()
        .map(|(p, s)| (p.to_string(), s))
        .collect();
    progress.total(files.len() as u64);
    // A failed write names the file under `out`, not in the staging folder.
    let tmp = staging.path().to_path_buf();
    let copied = (|| -> Result<usize> {
        let mut copied = 0usize;
        for (rel, _) in &files {
            cancel.check(out)?;
            progress.inc(1);
            if skip.contains_key(rel) {
                continue;
            }
            let safe = !rel.is_empty()
                && Path::new(rel)
                    .components()
                    .all(|c| matches!(c, std::path::Component::Normal(_)));
            if !safe {
                return Err(ReviewError::UnsafeName {
                    location: release.location().to_string(),
                    name: crate::render::escape(rel),
                }
                .into());
            }
            let bytes = release.read(rel)?;
            let dst = staging.path().join(rel);
            if let Some(parent) = dst.parent() {
                std::fs::create_dir_all(parent).map_err(|e| Error::io(parent.display(), e))?;
            }
            let written = match plan.get(rel) {
                Some(p) if p.status == Status::Corrected => {
                    let angles = p.angles.unwrap_or_else(|| unreachable!("checked"));
                    rewrite_npz(
                        &bytes,
                        &angle_source,
                        schema.angle_unit,
                        &schema.alternates,
                        &angles,
                    )
                    .map_err(|m| Error::Npz {
                        path: release.display(rel),
                        message: format!("cannot write the correction of {}: {m}", p.label),
                    })?
                }
                _ => {
                    copied += 1;
                    bytes.into_vec()
                }
            };
            std::fs::write(&dst, &written).map_err(|e| Error::io(dst.display(), e))?;
        }
        Ok(copied)
    })()
    .map_err(|e| crate::output::name_target(&tmp, out, e))?;
    cancel.check(out)?;
    let shown = staging.finish()?;
    let heads = PerSplit {
        train: release.files(Split::Train).images.len() - gone[0],
        test: release.files(Split::Test).images.len() - gone[1],
    };
    let mut profile = expected.clone();
    profile.name = format!("{} after corrections", expected.name);
    profile.head_images = PerSplit {
        train: expected.head_images.train.saturating_sub(gone[0]),
        test: expected.head_images.test.saturating_sub(gone[1]),
    };
    Ok(ApplySummary {
        out: shown,
        corrected,
        excluded,
        kept,
        files_copied: copied,
        heads,
        profile,
    })
}

/// The npz `bytes` with the angle members rewritten to `angles` (degrees; in
/// radians when the schema says they are stored so), every other member copied
/// as it is stored. An angle vector stored under another alias in this file
/// (one of `alternates`, [`crate::release::schema::KeyAlternate`]) is rewritten under the
/// key the file holds.
pub fn rewrite_npz(
    bytes: &[u8],
    source: &AngleSource,
    unit: Option<AngleUnit>,
    alternates: &[KeyAlternate],
    angles: &EulerAngles,
) -> std::result::Result<Vec<u8>, RewriteError> {
    let conv = |v: f64| match unit {
        Some(AngleUnit::Rad) => v.to_radians(),
        _ => v,
    };
    let mut zin = zip::ZipArchive::new(Cursor::new(bytes))?;
    // member name (key) → the values to put at each position.
    let mut targets: HashMap<String, Vec<f64>> = HashMap::new();
    match source {
        AngleSource::Named { pitch, yaw, roll } => {
            targets.insert(pitch.clone(), vec![conv(angles.pitch)]);
            targets.insert(yaw.clone(), vec![conv(angles.yaw)]);
            targets.insert(roll.clone(), vec![conv(angles.roll)]);
        }
        AngleSource::Vector { key, order } => {
            let members: std::collections::HashSet<String> = zin
                .file_names()
                .filter_map(|n| n.ok())
                .map(|n| n.strip_suffix(".npy").unwrap_or(&n).to_string())
                .collect();
            let held = key_held(
                alternates,
                |k| members.contains(k),
                KeyRole::AngleVector,
                key,
            );
            targets.insert(
                held.to_string(),
                order.iter().map(|a: &Axis| conv(angles.get(*a))).collect(),
            );
        }
    }
    let mut zout = zip::ZipWriter::new(Cursor::new(Vec::with_capacity(bytes.len() + 256)));
    let mut done = 0usize;
    for i in 0..zin.len() {
        let name = {
            let f = zin.by_index_raw(i)?;
            f.name()?.into_owned()
        };
        let key = name.strip_suffix(".npy").unwrap_or(&name);
        let Some(values) = targets.get(key) else {
            let f = zin.by_index_raw(i)?;
            zout.raw_copy_file(f)?;
            continue;
        };
        let mut f = zin.by_index(i)?;
        let method = f.compression();
        let mtime = f.last_modified();
        let large = f.size() >= 0xFFFF_FFFF;
        // One head's angle array holds a few values: a member declaring more than
        // the bound (deflated zeros, a lying size) is refused before it is inflated.
        if f.size() > ANGLE_MEMBER_BYTES {
            return Err(RewriteError::Declares {
                member: name.clone(),
                declared: f.size(),
                max: ANGLE_MEMBER_BYTES,
            });
        }
        let mut npy = Vec::new();
        (&mut f)
            .take(ANGLE_MEMBER_BYTES + 1)
            .read_to_end(&mut npy)?;
        if npy.len() as u64 > ANGLE_MEMBER_BYTES {
            return Err(RewriteError::Inflates {
                member: name.clone(),
                max: ANGLE_MEMBER_BYTES,
            });
        }
        drop(f);
        let new = rewrite_npy(&npy, values).map_err(|problem| RewriteError::Member {
            member: name.clone(),
            problem: Box::new(problem),
        })?;
        let mut opts = zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .large_file(large);
        if let Some(t) = mtime {
            opts = opts.last_modified_time(t);
        }
        zout.start_file(name.clone(), opts)?;
        std::io::Write::write_all(&mut zout, &new)?;
        done += 1;
    }
    if done != targets.len() {
        return Err(RewriteError::MissingKeys {
            missing: targets.len() - done,
            keys: targets.keys().cloned().collect::<Vec<_>>().join(", "),
        });
    }
    Ok(zout.finish()?.into_inner())
}

/// The most bytes an angle member of one head's npz may inflate to when `apply`
/// rewrites it: NumPy's largest version-1 header (64 KiB) and a few values, with room.
pub(crate) const ANGLE_MEMBER_BYTES: u64 = 1 << 20;

/// One `.npy` with its data replaced by `values` in its own dtype, the header
/// (and so the shape and order) unchanged.
pub(crate) fn rewrite_npy(
    npy: &[u8],
    values: &[f64],
) -> std::result::Result<Vec<u8>, RewriteError> {
    if npy.len() < 10 || &npy[..6] != b"\x93NUMPY" {
        return Err(RewriteError::NotNpy);
    }
    let (hlen, start) = match npy[6] {
        1 => (usize::from(u16::from_le_bytes([npy[8], npy[9]])), 10),
        2 | 3 if npy.len() >= 12 => (
            u32::from_le_bytes([npy[8], npy[9], npy[10], npy[11]]) as usize,
            12,
        ),
        v => return Err(RewriteError::Version(v)),
    };
    let data_at = start + hlen;
    if npy.len() < data_at {
        return Err(RewriteError::HeaderPastEnd);
    }
    let header =
        std::str::from_utf8(&npy[start..data_at]).map_err(|_| RewriteError::HeaderNotText)?;
    let descr = header
        .split("'descr':")
        .nth(1)
        .and_then(|r| r.split('\'').nth(1))
        .ok_or(RewriteError::NoDescr)?;
    let parsed = crate::release::npz::read_npy("angles", npy);
    if parsed.len() != values.len() {
        return Err(RewriteError::Count {
            held: parsed.len(),
            written: values.len(),
        });
    }
    let (order, kind) = descr.split_at(1);
    let little = match order {
        "<" | "=" | "|" => true,
        ">" => false,
        _ => return Err(RewriteError::Dtype(descr.to_string())),
    };
    let mut data = Vec::new();
    for &v in values {
        let bytes: Vec<u8> = match kind {
            "f8" => {
                if little {
                    v.to_le_bytes().to_vec()
                } else {
                    v.to_be_bytes().to_vec()
                }
            }
            "f4" => {
                let x = v as f32;
                if little {
                    x.to_le_bytes().to_vec()
                } else {
                    x.to_be_bytes().to_vec()
                }
            }
            "f2" => {
                let x = half::f16::from_f64(v);
                if little {
                    x.to_le_bytes().to_vec()
                } else {
                    x.to_be_bytes().to_vec()
                }
            }
            _ => return Err(RewriteError::NotFloat(descr.to_string())),
        };
        data.extend(bytes);
    }
    let end = data_at + data.len();
    if npy.len() < end {
        return Err(RewriteError::DataShort);
    }
    let mut out = npy[..data_at].to_vec();
    out.extend(data);
    out.extend_from_slice(&npy[end..]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + h.len() + 1) % 64 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((h.len() as u16).to_le_bytes());
        out.extend(h.as_bytes());
        out.extend(data);
        out
    }

    #[test]
    fn an_angle_member_declaring_more_than_one_heads_values_is_refused_uninflated() {
        use std::io::Write;
        // 64 MiB of zeros after a valid header: a few kB deflated.
        let mut z = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let deflated = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(false);
        z.start_file("yaw.npy", deflated).unwrap();
        z.write_all(&npy("<f8", "(8388608,)", &[])).unwrap();
        let zeros = vec![0u8; 1 << 20];
        for _ in 0..64 {
            z.write_all(&zeros).unwrap();
        }
        let bytes = z.finish().unwrap().into_inner();
        assert!(bytes.len() < 1 << 20, "{} bytes", bytes.len());
        let source = AngleSource::Named {
            pitch: "pitch".into(),
            yaw: "yaw".into(),
            roll: "roll".into(),
        };
        let e =
            rewrite_npz(&bytes, &source, None, &[], &EulerAngles::new(1.0, 2.0, 3.0)).unwrap_err();
        match &e {
            RewriteError::Declares {
                member,
                declared,
                max,
            } => {
                assert_eq!(member, "yaw.npy");
                assert!(*declared > 64 << 20, "{declared}");
                assert_eq!(*max, ANGLE_MEMBER_BYTES);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn npy_data_is_replaced_in_its_dtype() {
        let a = npy("<f8", "()", &1.0f64.to_le_bytes());
        let b = rewrite_npy(&a, &[-12.25]).unwrap();
        assert_eq!(b.len(), a.len());
        assert_eq!(b[..b.len() - 8], a[..a.len() - 8]);
        assert_eq!(b[b.len() - 8..], (-12.25f64).to_le_bytes());
        let mut be = Vec::new();
        for v in [1.0f32, 2.0, 3.0] {
            be.extend(v.to_be_bytes());
        }
        let c = npy(">f4", "(3,)", &be);
        let d = rewrite_npy(&c, &[4.5, 5.5, 6.5]).unwrap();
        assert_eq!(d[d.len() - 4..], 6.5f32.to_be_bytes());
        let arr = crate::release::npz::read_npy("x", &d);
        assert_eq!(arr.values, Some(vec![4.5, 5.5, 6.5]));
        // Integer angles are refused, as is a count mismatch.
        assert!(rewrite_npy(&npy("<i4", "()", &[0; 4]), &[1.0]).is_err());
        assert!(rewrite_npy(&c, &[1.0]).is_err());
    }

    #[test]
    fn an_angle_vector_in_radians_is_rewritten_in_its_order_and_the_rest_kept_raw() {
        use std::io::Write;
        let mut lm = Vec::new();
        for i in 0..136 {
            lm.extend((i as f32).to_le_bytes());
        }
        let mut ang = Vec::new();
        for v in [0.1f32, 0.2, 0.3] {
            ang.extend(v.to_le_bytes());
        }
        let mut z = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let deflated = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        z.start_file("landmarks.npy", deflated).unwrap();
        z.write_all(&npy("<f4", "(68, 2)", &lm)).unwrap();
        z.start_file("angles.npy", deflated).unwrap();
        z.write_all(&npy("<f4", "(3,)", &ang)).unwrap();
        let bytes = z.finish().unwrap().into_inner();
        let source = AngleSource::Vector {
            key: "angles".into(),
            order: [Axis::Yaw, Axis::Pitch, Axis::Roll],
        };
        let pose = EulerAngles::new(10.0, -30.0, 45.0);
        let out = rewrite_npz(&bytes, &source, Some(AngleUnit::Rad), &[], &pose).unwrap();
        let mut a = zip::ZipArchive::new(Cursor::new(&bytes[..])).unwrap();
        let mut b = zip::ZipArchive::new(Cursor::new(&out[..])).unwrap();
        assert_eq!(b.len(), 2);
        let raw = |z: &mut zip::ZipArchive<Cursor<&[u8]>>, i: usize| {
            let mut f = z.by_index_raw(i).unwrap();
            let name = f.name().unwrap().into_owned();
            let method = f.compression();
            let mut v = Vec::new();
            f.read_to_end(&mut v).unwrap();
            (name, method, v)
        };
        assert_eq!(
            raw(&mut a, 0),
            raw(&mut b, 0),
            "landmarks copied compressed as they were"
        );
        let (name, method, _) = raw(&mut b, 1);
        assert_eq!(
            (name.as_str(), method),
            ("angles.npy", zip::CompressionMethod::Deflated)
        );
        let mut f = b.by_index(1).unwrap();
        let mut v = Vec::new();
        f.read_to_end(&mut v).unwrap();
        let arr = crate::release::npz::read_npy("angles", &v);
        assert_eq!(arr.dtype, "<f4");
        assert_eq!(arr.shape, vec![3]);
        let got = arr.values.unwrap();
        let want = [
            (-30.0f64).to_radians(),
            10.0f64.to_radians(),
            45.0f64.to_radians(),
        ];
        for (g, w) in got.iter().zip(want) {
            assert_eq!(*g, f64::from(w as f32));
        }
        // A missing key is an error, not a silent copy.
        let named = AngleSource::Named {
            pitch: "pitch".into(),
            yaw: "yaw".into(),
            roll: "roll".into(),
        };
        assert!(rewrite_npz(&bytes, &named, None, &[], &pose).is_err());
    }
}
