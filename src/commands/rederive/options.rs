//! What `bengal-hp rederive` is asked to do: which stored points, which 3D model, which
//! fix and which solver; and reading a model file.

use nalgebra::Vector3;

use crate::error::{ConfigError, Error, ModelProblem, Result};
use crate::pnp::{canonical_model, DeriveOptions, Fix, PointSet, Solver};

/// Options of [`super::rederive_release`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RederiveOptions {
    /// The six 2D points: from the 68 landmarks or from the mesh.
    pub points: PointSet,
    /// Model, fix and solver. With [`Solver::Robust`] every sample is solved twice: the
    /// faithful OpenCV result stays the main one ([`super::RederiveRow::result`]) and the
    /// robust one is reported beside it ([`super::RederiveRow::robust`]).
    pub derive: DeriveOptions,
}

impl RederiveOptions {
    /// The options of the faithful solve (the main result).
    pub fn faithful(&self) -> DeriveOptions {
        DeriveOptions {
            solver: Solver::Faithful,
            ..self.derive
        }
    }

    /// The options of the robust solve, when one is asked for.
    pub fn robust(&self) -> Option<DeriveOptions> {
        (self.derive.solver == Solver::Robust).then_some(DeriveOptions {
            solver: Solver::Robust,
            ..self.derive
        })
    }

    /// The fix the derived angles are reported under.
    pub fn fix(&self) -> Fix {
        self.derive.fix
    }
}

/// Reads a 3D model from JSON text: six `[x, y, z]` points in the order nose tip, chin,
/// left eye corner, right eye corner, left mouth corner, right mouth corner (the order of
/// [`crate::pnp::CANONICAL_MODEL`]), either as a bare array or as `{"points": [...]}`.
/// `path` names the file in errors.
pub fn parse_model(path: &str, text: &str) -> Result<[Vector3<f64>; 6]> {
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum ModelFile {
        Bare(Vec<Vec<f64>>),
        Object { points: Vec<Vec<f64>> },
    }
    let bad = |problem: ModelProblem| -> Error {
        ConfigError::Model {
            path: path.to_string(),
            problem,
        }
        .into()
    };
    let pts = match serde_json::from_str::<ModelFile>(text) {
        Ok(ModelFile::Bare(p)) | Ok(ModelFile::Object { points: p }) => p,
        Err(_) => return Err(bad(ModelProblem::NotPoints)),
    };
    if pts.len() != 6 {
        return Err(bad(ModelProblem::Count { given: pts.len() }));
    }
    let mut model = canonical_model();
    for (i, (m, p)) in model.iter_mut().zip(&pts).enumerate() {
        match p.as_slice() {
            [x, y, z] if [x, y, z].iter().all(|v| v.is_finite()) => *m = Vector3::new(*x, *y, *z),
            _ => {
                return Err(bad(ModelProblem::Point {
                    index: i,
                    value: p.clone(),
                }))
            }
        }
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_files() {
        let m = parse_model("m.json", "[[0,0,0],[0,-330,-65],[-225,170,-135],[225,170,-135],[-150,-150,-125],[150,-150,-125]]").unwrap();
        assert_eq!(m, canonical_model());
        let m = parse_model(
            "m.json",
            r#"{"points": [[1,2,3],[0,-1,0],[2,0,0],[-2,0,0],[1,1,1],[0.5,0.25,-7]]}"#,
        )
        .unwrap();
        assert_eq!(m[5], Vector3::new(0.5, 0.25, -7.0));
        for (bad, problem) in [
            ("", ModelProblem::NotPoints),
            ("[[0,0,0]]", ModelProblem::Count { given: 1 }),
            (
                "[[0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]",
                ModelProblem::Point {
                    index: 0,
                    value: vec![0.0, 0.0],
                },
            ),
            ("{\"model\": []}", ModelProblem::NotPoints),
        ] {
            let e = parse_model("m.json", bad).unwrap_err();
            assert!(
                matches!(&e, Error::Config(ConfigError::Model { path, problem: p }) if path == "m.json" && *p == problem),
                "{e:?}"
            );
        }
    }

    #[test]
    fn robust_keeps_faithful_main() {
        let mut o = RederiveOptions::default();
        assert!(o.robust().is_none());
        o.derive.solver = Solver::Robust;
        assert_eq!(o.faithful().solver, Solver::Faithful);
        assert_eq!(o.robust().map(|d| d.solver), Some(Solver::Robust));
    }
}
