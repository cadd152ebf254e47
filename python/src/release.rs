//! `Release`: a release opened read-only, its reports, labels and images.

use std::path::Path;
use std::sync::OnceLock;

use bengal_hp::commands::export::crops::{crop_batch, crop_image, CropItem, CropSpec, PixelLayout};
use bengal_hp::commands::export::Record;
use bengal_hp::release::{OpenOptions, Release};
use bengal_hp::render::{render_with, Format, RenderOptions, Report};
use bengal_hp::vocab::progress::Cancel;
use bengal_hp::{Error, Split};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::dataset::*;
use crate::errors::*;
use crate::options::*;
use crate::spell;

/// A report as the CLI's `--format json` prints it, its advice spelled as keyword
/// arguments.
pub(crate) fn json_of<R: Report + bengal_hp::error::hint::Spell + Clone>(
    report: &R,
) -> Res<String> {
    let mut report = report.clone();
    report.spell(spell::python);
    Ok(render_with(
        &report,
        &RenderOptions {
            format: Format::Json,
            ..RenderOptions::default()
        },
    )?)
}

/// A release opened read-only, with its labels read once on first use.
#[pyclass(frozen, module = "bengal_hp._native", name = "Release")]
pub(crate) struct PyRelease {
    pub(crate) release: Release,
    /// Every head image's labels, both splits (export's records, checked as export
    /// checks them).
    records: OnceLock<Vec<Record>>,
}

impl PyRelease {
    /// Stopped by `stop` (a run stopped keeps nothing).
    fn records(&self, stop: &Cancel) -> Res<&[Record]> {
        if let Some(r) = self.records.get() {
            return Ok(r);
        }
        let splits = Split::ALL.to_vec();
        bengal_hp::commands::export::complete_or_fail(&self.release, &splits)?;
        let (schema, records) =
            bengal_hp::commands::export::read_records(&self.release, &splits, stop)?;
        // The plausibility failures export refuses on: misread labels are wrong
        // training labels.
        if let Some(f) =
            bengal_hp::commands::verify::plausible::release_findings(&self.release, &schema)
                .into_iter()
                .find(|f| f.status == bengal_hp::commands::verify::Status::Fail)
        {
            return Err(Error::Refused {
                kind: bengal_hp::error::Refusal::Misread,
                message: String::new(),
            }
            .advised(
                f.hint,
                bengal_hp::error::hint::Text::new(format!(
                    "{}: the labels look misread: ",
                    self.release.location()
                ))
                .append(f.text),
            )
            .into());
        }
        Ok(self.records.get_or_init(|| records))
    }

    fn split_records(&self, split: Split, stop: &Cancel) -> Res<Vec<&Record>> {
        Ok(self
            .records(stop)?
            .iter()
            .filter(|r| r.split == split)
            .collect())
    }
}

#[pymethods]
impl PyRelease {
    /// Where the release was opened from.
    #[getter]
    fn location(&self) -> String {
        self.release.location().to_string()
    }

    /// True when read from a zip archive.
    #[getter]
    fn is_zip(&self) -> bool {
        self.release.is_zip()
    }

    /// The head image names of a split, in name order (the rows of `labels`).
    fn images(&self, split: &str) -> PyResult<Vec<String>> {
        Python::attach(|py| {
            guard(py, || {
                Ok(self.release.files(split_of(split)?).images.to_vec())
            })
        })
    }

    /// `verify`'s report as JSON, and whether it passed.
    #[pyo3(signature = (deep=false, expect=None, manifest=None))]
    fn verify(
        &self,
        py: Python<'_>,
        deep: bool,
        expect: Option<String>,
        manifest: Option<String>,
    ) -> PyResult<(String, bool)> {
        interruptible(py, |stop| {
            let limit = self.release.options().limits.max_entry_bytes;
            let profile = match &expect {
                Some(p) => bengal_hp::commands::verify::Profile::from_json(
                    p,
                    &read_text(Path::new(p), limit, "expect")?,
                )?,
                None => bengal_hp::commands::verify::Profile::paper(),
            };
            let manifest = match &manifest {
                Some(p) => Some(bengal_hp::commands::manifest::parse_expected(
                    p,
                    &read_text(Path::new(p), limit, "manifest")?,
                )?),
                None => None,
            };
            let report = bengal_hp::commands::verify::verify(
                &self.release,
                &bengal_hp::commands::verify::VerifyOptions {
                    profile,
                    deep,
                    manifest,
                },
                stop,
            );
            Ok((json_of(&report)?, report.ok))
        })
    }

    /// `stats`' report as JSON, and whether everything was read (and looks read right).
    #[pyo3(signature = (bin_width=15.0))]
    fn stats(&self, py: Python<'_>, bin_width: f64) -> PyResult<(String, bool)> {
        interruptible(py, |stop| {
            let opts = bengal_hp::commands::stats::StatsOptions { bin_width };
            bengal_hp::commands::stats::Bins::new(opts.bin_width)?;
            let schema = self.release.detect_schema()?;
            let report =
                bengal_hp::commands::stats::release_stats(&self.release, &schema, &opts, stop)?;
            let misread = report
                .warnings
                .iter()
                .any(|f| f.status == bengal_hp::commands::verify::Status::Fail);
            let ok = report.missing_data.is_empty() && !misread;
            Ok((json_of(&report)?, ok))
        })
    }

    /// `rederive`'s report as JSON, and whether every sample was read (and looks read right).
    #[pyo3(signature = (options="{}"))]
    fn rederive(&self, py: Python<'_>, options: &str) -> PyResult<(String, bool)> {
        use bengal_hp::commands::rederive::{
            parse_model, rederive_report, schema_needs, CompareOptions, RederiveOptions, Rederived,
        };
        use bengal_hp::pnp::{canonical_model, DeriveOptions};
        interruptible(py, |stop| {
            let a: RederiveArgs = from_json("rederive()", options)?;
            let mut opts = RederiveOptions {
                points: a.points.unwrap_or_default(),
                derive: DeriveOptions {
                    model: canonical_model(),
                    ..DeriveOptions::default()
                },
            };
            if let Some(fix) = a.fix {
                opts.derive.fix = fix;
            }
            if let Some(solver) = a.solver {
                opts.derive.solver = solver;
            }
            if let Some(p) = &a.model {
                let limit = self.release.options().limits.max_entry_bytes;
                opts.derive.model = parse_model(p, &read_text(Path::new(p), limit, "model")?)?;
            }
            let (tolerance, worst) = (a.tolerance.unwrap_or(1.0), a.worst.unwrap_or(10));
            let auto = match a.convention.as_deref() {
                None | Some("paper") => false,
                Some("auto") => true,
                Some(o) => {
                    return Err(invalid(format!(
                        "convention {o:?}: expected \"paper\" or \"auto\""
                    )))
                }
            };
            if !tolerance.is_finite() || tolerance < 0.0 {
                return Err(invalid("tolerance must be a finite number of degrees >= 0"));
            }
            let schema = self.release.detect_schema_for(schema_needs(opts.points))?;
            let compare = CompareOptions {
                tolerance_deg: tolerance,
                worst,
                auto_convention: auto,
            };
            let Rederived { rows, report, .. } =
                rederive_report(&self.release, &schema, &opts, &compare, stop);
            let misread = report
                .warnings
                .iter()
                .any(|f| f.status == bengal_hp::commands::verify::Status::Fail);
            let unread = rows
                .iter()
                .filter(|r| matches!(&r.result, Err(why) if why.is_annotation_failure()))
                .count();
            Ok((json_of(&report)?, unread == 0 && !misread))
        })
    }

    /// The labels of a split (or both: `None`) as columns: text columns as lists,
    /// numbers as NumPy arrays (`pose` N × 3 yaw, pitch, roll; `bbox` N × 4 x1, y1,
    /// x2, y2 with NaN where no box is stored; `landmarks` N × 68 × 2).
    #[pyo3(signature = (split=None))]
    fn labels(&self, py: Python<'_>, split: Option<&str>) -> PyResult<Py<PyDict>> {
        struct Columns {
            text: Vec<(&'static str, Vec<Option<String>>)>,
            pose: Array2<f64>,
            bbox: Array2<f64>,
            has_bbox: Array1<bool>,
            landmarks: Array3<f64>,
        }
        let cols = interruptible(py, |stop| {
            let records: Vec<&Record> = match split {
                Some(s) => self.split_records(split_of(s)?, stop)?,
                None => self.records(stop)?.iter().collect(),
            };
            let n = records.len();
            let text_of = |f: &dyn Fn(&Record) -> Option<String>| -> Vec<Option<String>> {
                records.iter().map(|r| f(r)).collect()
            };
            let text = vec![
                ("split", text_of(&|r| Some(r.split.name().to_string()))),
                ("image", text_of(&|r| Some(r.image_path.clone()))),
                ("name", text_of(&|r| Some(r.image.clone()))),
                ("source_file", text_of(&|r| r.source_file.clone())),
                ("uploader", text_of(&|r| r.uploader.clone())),
                ("license", text_of(&|r| r.license.clone())),
                ("attribution", text_of(&|r| r.attribution.clone())),
            ];
            let mut pose = Array2::<f64>::zeros((n, 3));
            let mut bbox = Array2::<f64>::from_elem((n, 4), f64::NAN);
            let mut has_bbox = Array1::<bool>::from_elem(n, false);
            let mut landmarks = Array3::<f64>::zeros((n, 68, 2));
            for (i, r) in records.iter().enumerate() {
                pose[[i, 0]] = r.yaw;
                pose[[i, 1]] = r.pitch;
                pose[[i, 2]] = r.roll;
                if let Some(b) = r.bbox {
                    for (j, v) in [b.x1, b.y1, b.x2, b.y2].into_iter().enumerate() {
                        bbox[[i, j]] = v;
                    }
                    has_bbox[i] = true;
                }
                for (j, p) in r.landmarks.iter().enumerate().take(68) {
                    landmarks[[i, j, 0]] = p[0];
                    landmarks[[i, j, 1]] = p[1];
                }
            }
            Ok(Columns {
                text,
                pose,
                bbox,
                has_bbox,
                landmarks,
            })
        })?;
        let d = PyDict::new(py);
        for (name, values) in cols.text {
            d.set_item(name, PyList::new(py, values)?)?;
        }
        d.set_item("pose", PyArray::from_owned_array(py, cols.pose))?;
        d.set_item("bbox", PyArray::from_owned_array(py, cols.bbox))?;
        d.set_item("has_bbox", PyArray::from_owned_array(py, cols.has_bbox))?;
        d.set_item("landmarks", PyArray::from_owned_array(py, cols.landmarks))?;
        Ok(d.unbind())
    }

    /// One head image decoded to RGB, `H × W × 3` uint8 (the export's decoder: a JPEG
    /// in strict mode, within the pixel limit).
    #[pyo3(signature = (name, split=None))]
    fn image(&self, py: Python<'_>, name: &str, split: Option<&str>) -> PyResult<Py<PyAny>> {
        let c = detached(py, || {
            let splits = match split {
                Some(s) => vec![split_of(s)?],
                None => Split::ALL.to_vec(),
            };
            let (s, image) = self.release.find_head(name, &splits)?;
            Ok(crop_image(
                &self.release,
                s,
                &item_of(image, None, false),
                &CropSpec::default(),
                &PixelLayout::Uint8,
            )?)
        })?;
        crop_array(py, c)
    }

    /// Head image `name` of `split`: the export's crop (the face box `bbox` = x1, y1,
    /// x2, y2 grown by `margin`, [`fsanet::crop`]) when `margin` is given, the whole
    /// image otherwise; resized to `size × size` as the export resizes when `size` is
    /// given; mirrored left to right when `flip`. `H × W × 3` uint8, decoded with the
    /// GIL released. The labels come from the caller (a Dataset holds them), so a
    /// worker process reads only the image.
    #[pyo3(signature = (split, name, bbox=None, margin=None, size=None, flip=false, mean=None, std=None))]
    #[allow(clippy::too_many_arguments)]
    fn crop(
        &self,
        py: Python<'_>,
        split: &str,
        name: &str,
        bbox: Option<[f64; 4]>,
        margin: Option<f64>,
        size: Option<u32>,
        flip: bool,
        mean: Option<[f32; 3]>,
        std: Option<[f32; 3]>,
    ) -> PyResult<Py<PyAny>> {
        let c = detached(py, || {
            Ok(crop_image(
                &self.release,
                split_of(split)?,
                &item_of(name, bbox, flip),
                &CropSpec { margin, size },
                &layout_of(mean, std)?,
            )?)
        })?;
        crop_array(py, c)
    }

    /// Several images at once ([`PyRelease::crop`] each), decoded in parallel on the
    /// library's thread pool with the GIL released, within the release's decode
    /// budget (`crop_batch`); Ctrl-C stops it. A list of arrays.
    #[pyo3(signature = (split, names, bboxes, margin=None, size=None, flips=None, mean=None, std=None))]
    #[allow(clippy::too_many_arguments)]
    fn crops(
        &self,
        py: Python<'_>,
        split: &str,
        names: Vec<String>,
        bboxes: Vec<Option<[f64; 4]>>,
        margin: Option<f64>,
        size: Option<u32>,
        flips: Option<Vec<bool>>,
        mean: Option<[f32; 3]>,
        std: Option<[f32; 3]>,
    ) -> PyResult<Vec<Py<PyAny>>> {
        let all = interruptible(py, |stop| {
            let split = split_of(split)?;
            if bboxes.len() != names.len() || flips.as_ref().is_some_and(|f| f.len() != names.len())
            {
                return Err(invalid("crops(): names, bboxes and flips differ in length"));
            }
            let items: Vec<CropItem> = names
                .iter()
                .enumerate()
                .map(|(i, n)| item_of(n, bboxes[i], flips.as_ref().is_some_and(|f| f[i])))
                .collect();
            Ok(crop_batch(
                &self.release,
                split,
                &items,
                &CropSpec { margin, size },
                &layout_of(mean, std)?,
                stop,
            )?)
        })?;
        all.into_iter().map(|c| crop_array(py, c)).collect()
    }

    /// The number of head images in `split`.
    fn count(&self, split: &str) -> PyResult<usize> {
        Python::attach(|py| guard(py, || Ok(self.release.files(split_of(split)?).images.len())))
    }
}

/// Opens a release (folder, parent folder or zip) with the options of
/// `bengal_hp.open` as JSON.
#[pyfunction]
#[pyo3(signature = (path, options="{}"))]
pub(crate) fn open(py: Python<'_>, path: &str, options: &str) -> PyResult<PyRelease> {
    interruptible(py, |stop| {
        let release = Release::open_with(
            path,
            OpenOptions {
                stop: stop.clone(),
                ..open_options(options)?
            },
        )?;
        Ok(PyRelease {
            release,
            records: OnceLock::new(),
        })
    })
}
