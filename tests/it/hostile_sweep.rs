//! Hostile and broken inputs, generated at test time from the mini release:
//! every subcommand in `crate::support::SUBCOMMANDS` is run over every case, on the
//! folder and (where the case allows) on a zip of it. Each run must end by
//! itself within `RUN_TIMEOUT`, inside an `ADDRESS_SPACE_KIB` address space,
//! with exit code 0, 1 or 2 and no panic; a subcommand that checks the broken
//! aspect must exit 1 or 2 and name the broken file. See docs/robustness.md.

// Runs the binary under `sh -c 'ulimit -v …'` (and makes symbolic links): Unix only.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::support::*;
use bengal_hp::release::limits::Limits;
use bengal_hp::release::npz::read_npz;
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::Split;

/// The annotation file most cases break (not the first one, so that schema
/// detection succeeds on the others and the break must be found per file).
const NPZ: &str = "train/npz_train/Boy_at_Rajshahi_(2010)_0.npz";
/// Its image.
const IMG: &str = "train/images_train/Boy_at_Rajshahi_(2010)_0.jpg";
/// The name that must be reported for either.
const STEM: &str = "Boy_at_Rajshahi_(2010)_0";

/// How a case is built.
enum Build {
    /// Break a copy of the release tree; run on the folder and on a zip of it.
    Tree(fn(&Path)),
    /// A folder only (links, emptiness): given a scratch folder, returns the path to pass.
    Dir(fn(&Path) -> PathBuf),
    /// The bytes of a zip archive.
    Zip(fn() -> Vec<u8>),
}

/// What a case must get.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Expect {
    /// Subcommands that check the aspect exit 1 or 2 naming the file.
    Fails,
    /// Every subcommand reads it correctly and exits 0.
    Reads,
}

struct Case {
    name: &'static str,
    aspect: Aspect,
    expect: Expect,
    /// Text that names the broken file in the output.
    names: &'static str,
    build: Build,
}

fn write(root: &Path, rel: &str, bytes: &[u8]) {
    std::fs::write(root.join(rel), bytes).unwrap();
}

fn header(descr: &str, fortran: bool, shape: &str) -> String {
    let f = if fortran { "True" } else { "False" };
    format!("{{'descr': '{descr}', 'fortran_order': {f}, 'shape': {shape}, }}")
}

/// Hand-made landmarks: point i is (i + 0.25, 1000 + 2i).
fn landmarks() -> Vec<[f64; 2]> {
    (0..68)
        .map(|i| [i as f64 + 0.25, 1000.0 + 2.0 * i as f64])
        .collect()
}

/// A complete annotation whose landmarks are given as one `.npy` payload.
fn annotation_with(landmarks_npy: Vec<u8>) -> Vec<u8> {
    npz(&[
        ("landmarks_68", landmarks_npy),
        (
            "mesh_478",
            npy(&header("<f8", false, "(478, 3)"), &vec![0; 478 * 3 * 8]),
        ),
        (
            "bbox",
            npy(
                &header("<f8", false, "(4,)"),
                &f64s(&[1.0, 2.0, 90.0, 95.0]),
            ),
        ),
        ("pitch", npy(&header("<f8", false, "()"), &f64s(&[-10.0]))),
        ("yaw", npy(&header("<f8", false, "()"), &f64s(&[20.0]))),
        ("roll", npy(&header("<f8", false, "()"), &f64s(&[3.5]))),
    ])
}

/// The landmarks in Fortran (column-major) order: every x, then every y.
fn fortran_landmarks_npz() -> Vec<u8> {
    let lm = landmarks();
    let data: Vec<f64> = (0..2).flat_map(|c| lm.iter().map(move |p| p[c])).collect();
    annotation_with(npy(&header("<f8", true, "(68, 2)"), &f64s(&data)))
}

/// The landmarks as big-endian float64 in C order.
fn big_endian_landmarks_npz() -> Vec<u8> {
    let data: Vec<u8> = landmarks()
        .iter()
        .flatten()
        .flat_map(|x| x.to_be_bytes())
        .collect();
    annotation_with(npy(&header(">f8", false, "(68, 2)"), &data))
}

fn png_bytes(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_pixel(w, h, image::Rgb([200, 100, 50]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// A 1×1 PNG whose header claims 100000 × 100000 pixels.
fn huge_png_header() -> Vec<u8> {
    let mut b = png_bytes(1, 1);
    b[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    b[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = crc32fast::hash(&b[12..29]);
    b[29..33].copy_from_slice(&crc.to_be_bytes());
    b
}

const BOMB_BYTES: usize = 300 << 20;

/// The mini release zipped with the annotation file replaced by 300 MiB of
/// zeros (about 300 KiB deflated): past the default 256 MiB entry limit.
fn bomb_zip() -> &'static [u8] {
    static BOMB: OnceLock<Vec<u8>> = OnceLock::new();
    BOMB.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bomb.zip");
        let name = format!("Bengal-HP_RU/{NPZ}");
        let entries: Vec<(String, Vec<u8>)> = mini_entries()
            .into_iter()
            .map(|(n, b)| {
                if n == name {
                    (n, vec![0u8; BOMB_BYTES])
                } else {
                    (n, b)
                }
            })
            .collect();
        write_zip(&p, &entries);
        std::fs::read(&p).unwrap()
    })
}

fn mini_zip_bytes(extra: &[(&str, &[u8])]) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.zip");
    let mut entries = mini_entries();
    entries.extend(extra.iter().map(|(n, b)| (n.to_string(), b.to_vec())));
    write_zip(&p, &entries);
    std::fs::read(&p).unwrap()
}

/// The mini zip plus an entry `entry` holding `bytes`, then `from` patched to `to`
/// (same length) in its local and central headers: the zip writer refuses the
/// names these cases need.
fn mini_zip_patched(entry: &str, bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    let mut b = mini_zip_bytes(&[(entry, bytes)]);
    assert_eq!(patch_bytes(&mut b, from.as_bytes(), to.as_bytes()), 2);
    b
}

fn cases() -> Vec<Case> {
    use Aspect::*;
    use Build::*;
    use Expect::*;
    vec![
        // ---- .npy / .npz ----
        Case {
            name: "npy_absurd_shape",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let a = npy(&header("<f8", false, "(100000000000, 68)"), &[0; 16]);
                write(r, NPZ, &npz(&[("landmarks_68", a)]))
            }),
        },
        Case {
            name: "npy_overflowing_shape",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let h = header(
                    "<f8",
                    false,
                    "(4611686018427387904, 4611686018427387904, 8)",
                );
                write(r, NPZ, &npz(&[("landmarks_68", npy(&h, &[0; 64]))]))
            }),
        },
        Case {
            name: "npy_negative_shape",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let a = npy(&header("<f8", false, "(-1, 2)"), &[0; 16]);
                write(r, NPZ, &annotation_with(a))
            }),
        },
        Case {
            name: "npy_wrong_dtype_complex",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let a = npy(&header("<c16", false, "(68, 2)"), &vec![0; 68 * 2 * 16]);
                write(r, NPZ, &annotation_with(a))
            }),
        },
        Case {
            name: "npy_wrong_dtype_string",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let a = npy(&header("<U3", false, "(68, 2)"), &vec![0; 68 * 2 * 12]);
                write(r, NPZ, &annotation_with(a))
            }),
        },
        Case {
            name: "npy_truncated_data",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let a = npy(&header("<f8", false, "(68, 2)"), &[0; 100]);
                write(r, NPZ, &annotation_with(a))
            }),
        },
        Case {
            name: "npy_bad_header",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let a = npy(
                    "{'descr': '<f8', 'fortran_order': False, 'shape': (68, 2",
                    &[],
                );
                write(r, NPZ, &annotation_with(a))
            }),
        },
        Case {
            name: "npy_fortran_order",
            aspect: Npz,
            expect: Reads,
            names: STEM,
            build: Tree(|r| write(r, NPZ, &fortran_landmarks_npz())),
        },
        Case {
            name: "npy_big_endian",
            aspect: Npz,
            expect: Reads,
            names: STEM,
            build: Tree(|r| write(r, NPZ, &big_endian_landmarks_npz())),
        },
        Case {
            name: "npz_pickled_object_array",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let fixture =
                    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/npz/e_object.npz");
                std::fs::copy(fixture, r.join(NPZ)).unwrap();
            }),
        },
        Case {
            name: "npz_truncated_file",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let b = std::fs::read(r.join(NPZ)).unwrap();
                write(r, NPZ, &b[..b.len() / 2])
            }),
        },
        Case {
            name: "npz_not_a_zip",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| write(r, NPZ, b"this is not a zip archive at all")),
        },
        Case {
            name: "npz_zero_bytes",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Tree(|r| write(r, NPZ, b"")),
        },
        Case {
            name: "npz_sparse_300MiB_file",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Dir(|tmp| {
                let root = tmp.join("Bengal-HP_RU");
                copy_tree(&mini(), &root);
                let f = std::fs::File::create(root.join(NPZ)).unwrap();
                f.set_len(BOMB_BYTES as u64).unwrap();
                root
            }),
        },
        // ---- zip archives ----
        Case {
            name: "zip_bomb_declared_300MiB",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Zip(|| bomb_zip().to_vec()),
        },
        Case {
            name: "zip_bomb_lying_size",
            aspect: Npz,
            expect: Fails,
            names: STEM,
            build: Zip(|| {
                let mut b = bomb_zip().to_vec();
                set_entry_size(&mut b, &format!("Bengal-HP_RU/{NPZ}"), 1000);
                b
            }),
        },
        Case {
            name: "zip_dotdot_entry",
            aspect: Listing,
            expect: Fails,
            names: "../evil.npz",
            build: Zip(|| {
                mini_zip_patched(
                    "Bengal-HP_RU/train/npz_train/QQQevil.npz",
                    b"x",
                    "QQQevil.npz",
                    "../evil.npz",
                )
            }),
        },
        Case {
            name: "zip_escaping_entry",
            aspect: Listing,
            expect: Fails,
            names: "../../evil.npz",
            build: Zip(|| {
                mini_zip_patched("QQQQQQevil.npz", b"x", "QQQQQQevil.npz", "../../evil.npz")
            }),
        },
        Case {
            name: "zip_absolute_entry",
            aspect: Listing,
            expect: Fails,
            names: "/etc/evil.npz",
            build: Zip(|| {
                mini_zip_patched("QQetc/evil.npz", b"x", "QQetc/evil.npz", "//etc/evil.npz")
            }),
        },
        Case {
            name: "zip_duplicate_names",
            aspect: Listing,
            expect: Fails,
            names: "release.zip: bad zip archive: it holds several entries under one name",
            build: Zip(|| {
                mini_zip_patched(
                    "Bengal-HP_RU/train.csQ",
                    b"a,b\n1,2\n",
                    "train.csQ",
                    "train.csv",
                )
            }),
        },
        Case {
            name: "zip_encrypted_entry",
            aspect: Listing,
            expect: Fails,
            names: STEM,
            build: Zip(|| {
                let mut b = mini_zip_bytes(&[]);
                set_entry_flags(&mut b, &format!("Bengal-HP_RU/{NPZ}"), 1);
                b
            }),
        },
        Case {
            name: "zip_truncated_central_directory",
            aspect: Listing,
            expect: Fails,
            names: "release.zip",
            build: Zip(|| {
                let b = mini_zip_bytes(&[]);
                let cd = central_directory_offset(&b);
                b[..cd + (b.len() - cd) / 2].to_vec()
            }),
        },
        Case {
            name: "zip_cut_in_half",
            aspect: Listing,
            expect: Fails,
            names: "release.zip",
            build: Zip(|| {
                let b = mini_zip_bytes(&[]);
                b[..b.len() / 2].to_vec()
            }),
        },
        Case {
            name: "zip_empty_archive",
            aspect: Listing,
            expect: Fails,
            names: "release.zip",
            build: Zip(|| {
                let z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
                z.finish().unwrap().into_inner()
            }),
        },
        // A repository's "download all" around the release zip: read through,
        // without extracting (issue 12; tests/quirks_source.rs has the rest).
        Case {
            name: "zip_wrapping_a_zip",
            aspect: Listing,
            expect: Reads,
            names: "Bengal-HP_RU.zip",
            build: Zip(|| {
                let dir = tempfile::tempdir().unwrap();
                let p = dir.path().join("outer.zip");
                write_zip(&p, &[("Bengal-HP_RU.zip".into(), mini_zip_bytes(&[]))]);
                std::fs::read(p).unwrap()
            }),
        },
        // ---- metadata CSVs ----
        Case {
            name: "csv_invalid_utf8",
            aspect: Csv,
            expect: Fails,
            names: "train.csv",
            build: Tree(|r| {
                let mut b = std::fs::read(r.join("train.csv")).unwrap();
                let at = b.iter().position(|&c| c == b'\n').unwrap() + 3;
                b.insert(at, 0xFF);
                write(r, "train.csv", &b)
            }),
        },
        Case {
            name: "csv_2MiB_field",
            aspect: Csv,
            expect: Fails,
            names: "train.csv",
            build: Tree(|r| write(r, "train.csv", &csv_with_long_field(2 << 20))),
        },
        Case {
            name: "csv_1MB_field",
            aspect: Csv,
            expect: Reads,
            names: "train.csv",
            build: Tree(|r| write(r, "train.csv", &csv_with_long_field(1_000_000))),
        },
        Case {
            name: "csv_ragged_rows",
            aspect: Csv,
            expect: Fails,
            names: "train.csv",
            build: Tree(|r| {
                let mut b = std::fs::read(r.join("train.csv")).unwrap();
                b.extend_from_slice(b"Short.jpg,only two\n");
                write(r, "train.csv", &b)
            }),
        },
        Case {
            name: "csv_zero_bytes",
            aspect: Csv,
            expect: Fails,
            names: "train.csv",
            build: Tree(|r| write(r, "train.csv", b"")),
        },
        Case {
            name: "csv_header_only",
            aspect: CsvRows,
            expect: Fails,
            names: "train.csv",
            build: Tree(|r| {
                let text = std::fs::read_to_string(r.join("train.csv")).unwrap();
                let header = text.lines().next().unwrap();
                write(r, "train.csv", format!("{header}\n").as_bytes())
            }),
        },
        // ---- images ----
        Case {
            name: "jpeg_truncated",
            aspect: Image,
            expect: Fails,
            names: STEM,
            build: Tree(|r| {
                let b = std::fs::read(r.join(IMG)).unwrap();
                write(r, IMG, &b[..b.len() / 2])
            }),
        },
        Case {
            name: "jpeg_zero_bytes",
            aspect: Image,
            expect: Fails,
            names: STEM,
            build: Tree(|r| write(r, IMG, b"")),
        },
        Case {
            name: "png_named_jpg",
            aspect: ImageName,
            expect: Fails,
            names: "Boy_at_Rajshahi_(2010)_0.jpg: content is Png, name says Jpeg",
            build: Tree(|r| write(r, IMG, &png_bytes(120, 90))),
        },
        Case {
            name: "image_header_10G_pixels",
            aspect: Image,
            expect: Fails,
            names: STEM,
            build: Tree(|r| write(r, IMG, &huge_png_header())),
        },
        // ---- folders ----
        Case {
            name: "symlink_loop_to_parent",
            aspect: Listing,
            expect: Fails,
            names: "loop",
            build: Dir(|tmp| {
                let root = tmp.join("Bengal-HP_RU");
                copy_tree(&mini(), &root);
                std::os::unix::fs::symlink("..", root.join("train/images_train/loop")).unwrap();
                root
            }),
        },
        Case {
            name: "symlink_to_itself",
            aspect: Listing,
            expect: Fails,
            names: "self.npz",
            build: Dir(|tmp| {
                let root = tmp.join("Bengal-HP_RU");
                copy_tree(&mini(), &root);
                let link = root.join("train/npz_train/self.npz");
                std::os::unix::fs::symlink(&link, &link).unwrap();
                root
            }),
        },
        Case {
            name: "empty_directory",
            aspect: Listing,
            expect: Fails,
            names: "empty",
            build: Dir(|tmp| {
                let p = tmp.join("empty");
                std::fs::create_dir(&p).unwrap();
                p
            }),
        },
    ]
}

/// The paths a case is run on: the folder and a zip of it, or the one it builds.
fn materialise(case: &Case, tmp: &Path) -> Vec<PathBuf> {
    match &case.build {
        Build::Tree(f) => {
            let root = tmp.join("Bengal-HP_RU");
            copy_tree(&mini(), &root);
            f(&root);
            let zip = tmp.join("release.zip");
            let entries: Vec<(String, Vec<u8>)> = files_of(&root)
                .into_iter()
                .map(|(k, v)| (format!("Bengal-HP_RU/{k}"), v))
                .collect();
            write_zip(&zip, &entries);
            vec![root, zip]
        }
        Build::Dir(f) => vec![f(tmp)],
        Build::Zip(f) => {
            let zip = tmp.join("release.zip");
            std::fs::write(&zip, f()).unwrap();
            vec![zip]
        }
    }
}

/// The first thing a run said about a problem (for the table printed with
/// `--nocapture` and copied into docs/robustness.md), scratch paths shortened.
fn what_it_said(run: &Run, tmp: &Path) -> String {
    let said = run.stderr.lines().next().map(str::to_string).or_else(|| {
        let v: serde_json::Value = serde_json::from_str(&run.stdout).ok()?;
        let text = |v: &serde_json::Value| v.as_str().map(str::to_string);
        v["unreadable"]
            .get(0)
            .and_then(text)
            .or_else(|| {
                v["key_sets"].as_array()?.iter().find_map(|set| {
                    set["keys"].as_array()?.iter().find_map(|k| {
                        let problem = text(&k["problem"])?;
                        Some(format!(
                            "{}: key {}: {problem}",
                            text(&set["example"])?,
                            text(&k["name"])?
                        ))
                    })
                })
            })
            .or_else(|| text(&v["schema_error"]))
    });
    said.unwrap_or_default()
        .replace(&format!("{}/", tmp.display()), "")
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

#[test]
fn every_subcommand_survives_every_hostile_case() {
    let mut failures = Vec::new();
    let mut table = Vec::new();
    for case in cases() {
        let tmp = tempfile::tempdir().unwrap();
        let cwd = tmp.path().join("cwd");
        std::fs::create_dir_all(&cwd).unwrap();
        for (i, path) in materialise(&case, tmp.path()).into_iter().enumerate() {
            for sub in SUBCOMMANDS {
                let out = tmp.path().join(format!("out-{i}-{}", sub.name));
                std::fs::create_dir_all(&out).unwrap();
                let run = run_cli(&fill(sub.args, &path, &out), &cwd);
                let checked = sub.checks.contains(&case.aspect);
                let outcome = std::panic::catch_unwind(|| {
                    match case.expect {
                        Expect::Reads => run.assert_sane(&[0]),
                        Expect::Fails if checked => {
                            run.assert_sane(&[1, 2]);
                            assert!(
                                run.all().contains(case.names),
                                "{}: output does not name {:?}\nstdout:\n{}\nstderr:\n{}",
                                run.line,
                                case.names,
                                run.stdout,
                                run.stderr
                            );
                        }
                        Expect::Fails => run.assert_sane(&[0, 1, 2]),
                    }
                    assert!(
                        std::fs::read_dir(&cwd).unwrap().next().is_none(),
                        "{}: wrote into the working directory",
                        run.line
                    );
                });
                let kind = if path.extension().is_some_and(|e| e == "zip") {
                    "zip"
                } else {
                    "dir"
                };
                table.push(format!(
                    "{:<32} {:<4} {:<8} exit {:?} {:>6.2}s  {}",
                    case.name,
                    kind,
                    sub.name,
                    run.code,
                    run.elapsed.as_secs_f64(),
                    what_it_said(&run, tmp.path())
                ));
                if let Err(e) = outcome {
                    let msg = e
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    failures.push(format!("[{} on {kind}] {msg}", case.name));
                }
            }
        }
    }
    println!("{}", table.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// Every hostile annotation on its own: `inspect FILE.npz`.
#[test]
fn inspect_a_single_hostile_npz_file() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/npz");
    let tmp = tempfile::tempdir().unwrap();
    let mut files: Vec<(PathBuf, bool)> = ["d_unknown", "e_object", "f_garbage", "g_absurd_shape"]
        .iter()
        .map(|n| (fixtures.join(format!("{n}.npz")), true))
        .collect();
    files.push((fixtures.join("a_named_scalars.npz"), false));
    let made: [(&str, Vec<u8>, bool); 4] = [
        (
            "overflow.npz",
            npz(&[(
                "landmarks",
                npy(&header("<f8", false, "(4611686018427387904, 4)"), &[]),
            )]),
            true,
        ),
        ("fortran.npz", fortran_landmarks_npz(), false),
        ("empty.npz", Vec::new(), true),
        ("no_arrays.npz", npz(&[]), true),
    ];
    for (name, bytes, fails) in made {
        let p = tmp.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        files.push((p, fails));
    }
    for (file, fails) in files {
        let run = run_cli(
            &[
                "inspect".to_string(),
                file.display().to_string(),
                "--format".into(),
                "json".into(),
            ],
            tmp.path(),
        );
        if fails {
            run.assert_sane(&[1, 2]);
            let name = file.file_name().unwrap().to_str().unwrap();
            assert!(
                run.all().contains(name),
                "{}: does not name the file\n{}",
                run.line,
                run.all()
            );
        } else {
            run.assert_sane(&[0]);
        }
    }
}

#[test]
fn fortran_and_big_endian_arrays_read_in_logical_order() {
    let expected: Vec<f64> = landmarks().iter().flatten().copied().collect();
    for bytes in [fortran_landmarks_npz(), big_endian_landmarks_npz()] {
        let arrays = read_npz("t.npz", &bytes, 1 << 20).unwrap();
        let lm = arrays.iter().find(|a| a.name == "landmarks_68").unwrap();
        assert_eq!(lm.shape, vec![68, 2]);
        assert_eq!(
            lm.values.as_deref(),
            Some(&expected[..]),
            "{:?}",
            lm.problem
        );
    }
    // And through a release, as a sample: point 67 is (67.25, 1134).
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("Bengal-HP_RU");
    copy_tree(&mini(), &root);
    write(&root, NPZ, &fortran_landmarks_npz());
    let r = Release::open(&root).unwrap();
    let schema = r.detect_schema().unwrap();
    let s = r
        .sample(Split::Train, &format!("{STEM}.jpg"), &schema)
        .unwrap();
    assert_eq!(s.annotation.landmarks[67], [67.25, 1134.0, 0.0]);
    assert_eq!(s.annotation.landmarks[0], [0.25, 1000.0, 0.0]);
}

#[test]
fn hostile_npy_headers_fail_fast_with_the_reason() {
    let cases = [
        (
            "(100000000000, 68)",
            "needs 54400000000000 data bytes but 16 are present (truncated?)",
        ),
        ("(4611686018427387904, 4611686018427387904, 8)", "overflows"),
    ];
    for (shape, want) in cases {
        let b = npz(&[("landmarks", npy(&header("<f8", false, shape), &[0; 16]))]);
        let arrays = read_npz("t.npz", &b, 1 << 20).unwrap();
        let p = arrays[0].problem.as_deref().unwrap_or("");
        assert!(p.contains(want), "{shape}: {p}");
        assert!(arrays[0].values.is_none());
    }
    let b = npz(&[("landmarks", npy(&header("<f8", false, "(-1, 2)"), &[0; 16]))]);
    let arrays = read_npz("t.npz", &b, 1 << 20).unwrap();
    assert!(
        arrays[0]
            .problem
            .as_deref()
            .unwrap_or("")
            .starts_with("bad .npy header"),
        "{:?}",
        arrays[0].problem
    );
}

fn release_with_image(bytes: &[u8], limits: Limits) -> (tempfile::TempDir, Release) {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("Bengal-HP_RU");
    copy_tree(&mini(), &root);
    write(&root, IMG, bytes);
    let r = Release::open_with(
        &root,
        OpenOptions {
            limits,
            ..OpenOptions::default()
        },
    )
    .unwrap();
    (tmp, r)
}

#[test]
fn broken_images_are_errors_naming_the_file() {
    let original = std::fs::read(mini().join(IMG)).unwrap();
    let image = format!("{STEM}.jpg");
    for (what, bytes) in [
        ("truncated", original[..original.len() / 2].to_vec()),
        ("zero bytes", Vec::new()),
        ("10G pixels", huge_png_header()),
    ] {
        let (_t, r) = release_with_image(&bytes, Limits::default());
        let e = r.load_image(Split::Train, &image).unwrap_err();
        if what == "10G pixels" {
            // A bound, refused from the header: its one kind.
            assert!(
                matches!(
                    e.unhinted(),
                    bengal_hp::Error::LimitExceeded(l)
                        if l.limit == bengal_hp::error::hint::Limit::ImagePixels
                            && l.path.ends_with(&image)
                ),
                "{what}: {e:?}"
            );
            continue;
        }
        let e = e.to_string();
        assert!(e.contains(&image) && e.contains(": image: "), "{what}: {e}");
    }
    // A PNG under a .jpg name decodes by content, at its real size.
    let (_t, r) = release_with_image(&png_bytes(120, 90), Limits::default());
    let img = r.load_image(Split::Train, &image).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (120, 90));
    assert_eq!(img.get_pixel(5, 5).0, [200, 100, 50]);
    assert_eq!(r.image_size(Split::Train, &image).unwrap(), (120, 90));
}

#[test]
fn the_pixel_bound_is_applied_from_the_header() {
    let (_t, r) = release_with_image(
        &png_bytes(120, 90),
        Limits {
            max_image_pixels: 120 * 90 - 1,
            ..Limits::default()
        },
    );
    let e = r
        .load_image(Split::Train, &format!("{STEM}.jpg"))
        .unwrap_err();
    // The library says what to raise as a hint; the CLI names the flag
    // (limits_flags.rs, and src/cli/hint.rs for this very message).
    assert!(
        e.to_string()
            .ends_with("declares 120×90 = 10800 pixels, more than the limit of 10799"),
        "{e}"
    );
    assert_eq!(
        e.hint(),
        Some(&bengal_hp::error::hint::Hint::RaiseLimit(
            bengal_hp::error::hint::Limit::ImagePixels
        ))
    );
    // The header of a 10^10-pixel claim is refused under the default bound too.
    let (_t, r) = release_with_image(&huge_png_header(), Limits::default());
    let e = r
        .load_image(Split::Train, &format!("{STEM}.jpg"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("100000×100000 = 10000000000 pixels"), "{e}");
}
