//! `bengal-hp eval`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use bengal_hp::commands::eval::{
    default_model_names, evaluate, labels_from_release, pred_field, read_predictions_bounded,
    Cluster, EvalOptions, Frame, InputForm, Label, MatrixLayout, QuatOrder, SplitSel, Triple,
    Vectors, Wrap, DEFAULT_THRESHOLDS, PRED_FIELDS,
};
use bengal_hp::release::schema::AngleUnit;
use bengal_hp::vocab::pose::Negate;
use bengal_hp::Split;
use clap::Args;

use super::{emit, OutputArgs, ReleaseArgs};

/// Score models' predictions on the release's labels: a leaderboard with 95% intervals.
///
/// Scores one or more models' predictions on the release's labels, as a leaderboard
/// sorted by mean MAE: MAE per axis (plain |pred − label|, as Hopenet and FSA-Net
/// report it) and their mean with bootstrap 95% intervals, the geodesic error
/// (mean, median), MAEV, a breakdown by label |yaw| (0–30, 30–60, 60–90, beyond),
/// and with several models a paired bootstrap of each pair's difference in mean MAE.
/// docs/metrics.md defines every metric.
///
/// A predictions file is a CSV with a header: an image column (image, img, file,
/// filename, file_name, name, image_path, path…; matched on the file name, with or
/// without directories and extension) and yaw, pitch, roll columns in degrees, found
/// by alias (Yaw, yaw_pred, pred_yaw, yaw_deg, yaw_hat…; --pred-column yaw=NAME for
/// the rest). Fields may be separated by `,`, `;`, tabs or runs of spaces (numpy's
/// savetxt, `#` header included). A file whose values all lie within ±π is refused
/// unless --radians or --degrees says which it is. Every problem is an error naming
/// the file, line and value, all bad lines at once (20 per kind, then a count): a
/// labelled image without a prediction (unless --allow-missing), an unknown image, a
/// duplicate row, a value that is not a finite number, a missing column.
///
/// Also per model: the per-axis median and standard deviation of |pred − label|,
/// MAEV per vector (the three columns, or rows with --vectors rows), and accuracy
/// within thresholds (--thresholds, default 5,10,15,20): the share of images whose
/// largest axis error, and whose geodesic error, is within each. The JSON lists the
/// models best first with their rank, and the settings the notes state.
///
/// Ground truth other than a release: --labels FILE.csv (image, yaw, pitch, roll in
/// degrees, found by the same column rules as the predictions) scores the predictions
/// against that file; then no release PATH is given, every positional argument is a
/// predictions file, and --cluster uploader is refused (the file names no uploaders).
/// --labels-unit is its unit; --radians, --degrees, --negate and --pred-column apply
/// only to the predictions.
///
/// Rotations (r11 … r33, qw qx qy qz, rx ry rz, TriNet's v1x … v3z) and Euler angles
/// are read by a convention: a repository's (--frame NAME) or one written in a file
/// (--convention FILE.toml). Every input is also scored under every preset and the
/// simple variants of its reading (signs, swapped axes, transpose, ±180° on an axis,
/// layout, quaternion order, unit). With no convention named, eval exits 2 when one of
/// them fits the labels clearly better, naming the flag and both MAEs; with one named,
/// it scores as told and exits 1 with a warning (--convention-checked accepts it).
/// docs/metrics.md defines "clearly better". A file with both yaw and yaw_pred columns
/// is refused until --pred-column names one.
///
/// --plot DIR writes the figures papers show, each as PNG and SVG, one line per model:
/// eval_ced_mae and eval_ced_geodesic (cumulative error distributions: the share of
/// images within each error) and eval_error_vs_yaw (mean MAE per 10° of label |yaw|).
///
/// Exit codes: 0 scored; 1 scored, but the named convention fits the labels clearly
/// worse than another reading (a warning says which); 2 bad input (the message says
/// what and where).
///
/// Examples:
///   bengal-hp eval Bengal-HP_RU.zip 6drepnet.csv
///   bengal-hp eval Bengal-HP_RU A=a.csv B=b.csv --format markdown
///   bengal-hp eval Bengal-HP_RU runs/*/preds.csv --negate pitch
///   bengal-hp eval Bengal-HP_RU preds.csv --wrap 6drepnet --vectors rows --max-abs-angle 99
///   bengal-hp eval Bengal-HP_RU a.csv b.csv --cluster uploader --bootstrap 5000 --seed 7
///   bengal-hp eval Bengal-HP_RU a.csv b.csv --thresholds 5,10,30 --plot figures/
///   bengal-hp eval --labels aflw2000_labels.csv hopenet.csv 6drepnet.csv --max-abs-angle 99
///   bengal-hp eval --labels aflw2000.csv img2pose_rotvecs.csv --frame img2pose
///   bengal-hp eval --labels aflw2000.csv trinet.csv --frame trinet --wrap 6drepnet
///   bengal-hp eval Bengal-HP_RU openface.csv --frame openface --pred-column yaw=pose_Ry \
///       --pred-column pitch=pose_Rx --pred-column roll=pose_Rz
///   bengal-hp eval Bengal-HP_RU mine.csv --convention mine.toml
#[derive(Debug, Args)]
#[command(
    after_help = concat!("Tables (--table NAME; csv writes the first; --table all -o DIR writes each): ", "leaderboard, spread, accuracy, yaw_bins, pairs"),
    verbatim_doc_comment,
    override_usage = "bengal-hp eval [OPTIONS] <PATH> <[NAME=]PRED.csv>...\n       \
                      bengal-hp eval [OPTIONS] --labels <FILE.csv> <[NAME=]PRED.csv>..."
)]
pub struct EvalArgs {
    /// The release (its folder or the .zip), then the predictions CSV files, one per
    /// model; NAME=PATH names the model (default: the shortest path suffix that tells
    /// the files apart, e.g. a/preds, b/preds). With --labels, no release: every
    /// argument is a predictions file.
    #[arg(required = true, value_name = "PATH [NAME=]PRED.csv")]
    pub inputs: Vec<String>,
    /// Score against this labels CSV (image, yaw, pitch, roll, degrees) instead of a
    /// release; then PATH is left out.
    #[arg(long, value_name = "FILE.csv")]
    pub labels: Option<PathBuf>,
    /// Accuracy thresholds in degrees: the share of images whose largest axis error
    /// (and whose geodesic error) is within each.
    #[arg(long, value_name = "DEG,…", value_delimiter = ',', default_values_t = DEFAULT_THRESHOLDS)]
    pub thresholds: Vec<f64>,
    /// Write cumulative error curves and error against |yaw| into DIR (PNG and SVG).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub dpi: super::DpiArg,
    /// Which labels to score: test, train or all.
    #[arg(long, default_value = "test", value_name = "SPLIT")]
    pub split: SplitSel,
    /// A model's name (repeat once per file, in order; default: the file stem).
    #[arg(long = "name", value_name = "NAME")]
    pub names: Vec<String>,
    /// The predictions are in radians (Euler angles; rotation vectors are radians by
    /// default). Predictions only: a --labels file has --labels-unit.
    #[arg(long, conflicts_with = "degrees")]
    pub radians: bool,
    /// The predictions are in degrees, even though every value lies within ±π (without
    /// either flag such a file is refused: radians are far more likely); for rotation
    /// vectors, axis × angle in degrees.
    #[arg(long)]
    pub degrees: bool,
    /// The unit of a --labels file's angles: deg or rad (without it, a file whose values
    /// all lie within ±π is refused).
    #[arg(long, value_name = "UNIT", requires = "labels")]
    pub labels_unit: Option<AngleUnit>,
    /// The repository whose reading of a pose to use (docs/conventions.md names each
    /// one's repository, file and function): release (the paper's RQDecomp3x3),
    /// 6drepnet (also 6DRepNet360, TokenHPE), 6drepnet-full (DirectMHP's and HPE_5D's
    /// full_range=True), img2pose, trinet, synergynet, 3ddfa (3DDFA's matrix2angle and
    /// parse_pose, as DirectMHP's compare_3ddfa.py scores them), 3ddfa-v2, opal23,
    /// openface (pose_Rx, pose_Ry, pose_Rz), vggheads, dad3dheads (also a raw solvePnP
    /// rotation of this release's pipeline). It applies to Euler angles as well as to
    /// rotations. Without it (and without --convention), eval refuses a file that fits
    /// the labels clearly better in another reading, naming both figures.
    #[arg(long, value_name = "NAME", conflicts_with = "convention")]
    pub frame: Option<Frame>,
    /// A repository's convention written in a file (TOML, or JSON): its Euler sequence
    /// in SciPy's notation, which angle is yaw, pitch and roll, signs, offsets, transpose,
    /// gimbal rule (docs/conventions.md, "Writing a convention"). Recorded in the JSON's
    /// settings.
    #[arg(long, value_name = "FILE.toml")]
    pub convention: Option<PathBuf>,
    /// Keep the named convention (--frame or --convention) even where another reading
    /// fits the labels clearly better; without it eval scores as told but exits 1 with a
    /// warning naming the better reading and both figures.
    #[arg(long)]
    pub convention_checked: bool,
    /// The layout of predicted matrices under r11 … r33: rows (row-major, the default)
    /// or columns (column-major, e.g. a Fortran-order flatten).
    #[arg(long, value_name = "LAYOUT")]
    pub layout: Option<MatrixLayout>,
    /// The order of predicted quaternions under qw qx qy qz: wxyz (the default) or xyzw
    /// (SciPy's as_quat()).
    #[arg(long, value_name = "ORDER")]
    pub quat_order: Option<QuatOrder>,
    /// Which Euler triple of a predicted rotation is scored: converted (the frame's,
    /// as its code does) or nearest (the nearer of the two; docs/metrics.md).
    #[arg(long, default_value = "converted", value_name = "TRIPLE")]
    pub triple: Triple,
    /// Flip the sign of these predicted axes when reading (a peer's convention:
    /// Hopenet's BIWI loader negates pitch, the AFLW loaders of Hopenet and 6DRepNet
    /// negate roll), e.g. --negate pitch,roll. Said in the report's notes.
    #[arg(long, value_name = "AXES")]
    pub negate: Vec<Negate>,
    /// The rotation form of the predictions: euler (yaw, pitch, roll), matrix (r11 … r33),
    /// quaternion (qw qx qy qz), rotvec (rx ry rz, radians) or trinet-vectors (v1x … v3z,
    /// TriNet's raw network outputs); auto decides from the columns present. A rotation
    /// becomes angles through --frame (docs/conventions.md).
    #[arg(long, default_value = "auto", value_name = "FORM")]
    pub input: InputForm,
    /// Name a predictions column: FIELD=NAME, FIELD one of image, yaw, pitch, roll
    /// (when the aliases do not find it). Repeatable.
    #[arg(long = "pred-column", value_name = "FIELD=NAME")]
    pub pred_columns: Vec<String>,
    /// Score the images that have a prediction and report coverage, instead of failing.
    #[arg(long)]
    pub allow_missing: bool,
    /// Also report a wrapped MAE: 360 is min(|d|, 360 − |d|); 6drepnet is 6DRepNet's
    /// test.py, min(|d|, |d±360|, |d±180|), at most 90° per axis.
    #[arg(long, default_value = "none", value_name = "WRAP")]
    pub wrap: Wrap,
    /// MAEV over the columns of the convention's matrices (TriNet's computeMAE.py, in its
    /// convention) or their rows (6DRepNet's test.py VMAE).
    #[arg(long, default_value = "columns", value_name = "VECTORS")]
    pub vectors: Vectors,
    /// Drop samples whose label exceeds this on any axis (the AFLW2000 protocol uses 99).
    #[arg(long, value_name = "DEG")]
    pub max_abs_angle: Option<f64>,
    /// Bootstrap resamples for the intervals (0 turns them off).
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Resample images, or uploaders (all images of each drawn uploader together).
    #[arg(long, default_value = "image", value_name = "CLUSTER")]
    pub cluster: Cluster,
    #[command(flatten)]
    pub release: ReleaseArgs,
    #[command(flatten)]
    pub out: OutputArgs,
}

pub fn run(a: EvalArgs) -> Result<ExitCode> {
    #[cfg(not(feature = "plot"))]
    if a.plot.is_some() {
        anyhow::bail!(
            "--plot needs the `plot` feature; this bengal-hp was built without it \
             (rebuild with `cargo install bengal-hp --features plot`)"
        );
    }
    // With --labels every positional is a predictions file; without, the first is the release.
    let (path, predictions): (Option<PathBuf>, &[String]) = match &a.labels {
        Some(_) => (None, &a.inputs),
        None => {
            if a.inputs.len() < 2 {
                anyhow::bail!(
                    "give the release (folder or .zip) and at least one predictions file, \
                     or --labels FILE.csv to score against a labels file"
                );
            }
            (Some(PathBuf::from(&a.inputs[0])), &a.inputs[1..])
        }
    };
    if a.labels.is_some() {
        if let Some(r) = predictions.iter().find(|p| {
            let path = std::path::Path::new(p);
            path.is_dir() || bengal_hp::vocab::names::has_extension(p, &["zip"])
        }) {
            anyhow::bail!(
                "{r}: a release, but --labels replaces the release; give either the release \
                 (PATH) or --labels FILE.csv, then the predictions files"
            );
        }
    }
    if a.labels.is_some() && a.cluster == Cluster::Uploader {
        anyhow::bail!(
            "--cluster uploader needs a release's metadata; a --labels file names no uploaders \
             (use --cluster image)"
        );
    }
    if a.labels.is_some() && a.split == SplitSel::Train {
        anyhow::bail!(
            "--split train: a --labels file has no splits; its rows are scored as the test split \
             (leave --split out)"
        );
    }
    if !a.names.is_empty() && a.names.len() != predictions.len() {
        anyhow::bail!(
            "--name given {} time(s) for {} predictions file(s); give one per file, in order",
            a.names.len(),
            predictions.len()
        );
    }
    let negate = a
        .negate
        .iter()
        .fold(Negate::default(), |all, n| all.union(*n))
        .axes();
    let mut pred_columns = Vec::new();
    for c in &a.pred_columns {
        let (f, n) = c
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--pred-column {c:?}: expected FIELD=NAME"))?;
        let f = pred_field(f).ok_or_else(|| {
            anyhow::anyhow!(
                "--pred-column {c:?}: FIELD is one of {}",
                PRED_FIELDS.join(", ")
            )
        })?;
        pred_columns.push((f, n.to_string()));
    }
    let opts = EvalOptions {
        radians: a.radians,
        degrees: a.degrees,
        negate,
        pred_columns,
        input: a.input,
        allow_missing: a.allow_missing,
        wrap: a.wrap,
        vectors: a.vectors,
        max_abs_angle: a.max_abs_angle,
        bootstrap: a.bootstrap,
        seed: a.seed,
        cluster: a.cluster,
        thresholds: a.thresholds.clone(),
        labels_file: a.labels.as_ref().map(|p| p.display().to_string()),
        frame: a.frame,
        layout: a.layout,
        quaternion_order: a.quat_order,
        triple: a.triple,
        convention: a
            .convention
            .as_deref()
            .map(bengal_hp::commands::eval::Convention::read)
            .transpose()?,
        convention_checked: a.convention_checked,
    };
    let (labels, limits) = match (&path, &a.labels) {
        (Some(path), _) => {
            // The release first: its files are named before a predictions file over the same bound.
            let release = a.release.open(path)?;
            super::refuse_outputs_in(&release, path, &[a.out.file(), a.plot.as_deref()])?;
            let labels = labels_from_release(&release)?;
            (labels, release.options().limits)
        }
        (None, Some(file)) => {
            let limits = a.release.limits();
            (read_labels_file(file, a.labels_unit, &limits)?, limits)
        }
        (None, None) => unreachable!("a release path or --labels"),
    };
    // NAME=PATH, unless the whole argument is an existing file (a name may hold `=`).
    let given: Vec<(Option<String>, PathBuf)> = predictions
        .iter()
        .map(|arg| match arg.split_once('=') {
            Some((n, p)) if !n.is_empty() && !std::path::Path::new(arg).exists() => {
                (Some(n.to_string()), PathBuf::from(p))
            }
            _ => (None, PathBuf::from(arg)),
        })
        .collect();
    let paths: Vec<&std::path::Path> = given.iter().map(|(_, p)| p.as_path()).collect();
    let defaults = default_model_names(&paths);
    let mut models = Vec::with_capacity(given.len());
    for (i, (named, p)) in given.iter().enumerate() {
        let name = a
            .names
            .get(i)
            .cloned()
            .or_else(|| named.clone())
            .unwrap_or_else(|| defaults[i].clone());
        models.push((name, read_predictions_bounded(p, &opts, &limits)?));
    }
    let report = evaluate(&labels, a.split, &models, &opts)?;
    #[cfg(feature = "plot")]
    if let Some(dir) = &a.plot {
        let figures = bengal_hp::figures::plot::FigureOptions::new(a.dpi.dpi)?;
        let written = super::write_staged(dir, a.out.force, "plot", |d| {
            bengal_hp::figures::plot::write_eval_plots_with(&report, d, true, &figures)
        })?;
        if !a.out.quiet {
            eprintln!("wrote {} figures into {}", written.len(), dir.display());
        }
    }
    let report = super::hint::spelled(report);
    emit(&report, &a.out)?;
    if report.convention_warned() {
        if !a.out.quiet {
            for m in report.models.iter() {
                if let Some(c) = m.convention_check.as_ref().filter(|c| !c.accepted) {
                    eprintln!(
                        "warning: {}: read as {} (MAE {:.2}°), these predictions fit the labels \
                         far better read as {} (MAE {:.2}°); --convention-checked keeps the \
                         named convention",
                        m.name, c.read_as, c.mae, c.better, c.better_mae
                    );
                }
            }
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

/// The rows of a `--labels` file, read by the predictions parser (same column rules,
/// same checks), as test-split labels without uploaders. Only --labels-unit applies.
fn read_labels_file(
    file: &std::path::Path,
    unit: Option<AngleUnit>,
    limits: &bengal_hp::release::limits::Limits,
) -> Result<Vec<Label>> {
    let label_opts = EvalOptions {
        radians: unit == Some(AngleUnit::Rad),
        degrees: unit == Some(AngleUnit::Deg),
        ..Default::default()
    };
    // The parser speaks of predictions; say that this file holds the labels.
    let rows = read_predictions_bounded(file, &label_opts, limits).map_err(|e| {
        if let Some(bengal_hp::error::hint::Hint::PredUnit(_)) = e.hint() {
            // The predictions' unit flags do not apply here: say the labels' own.
            return anyhow::anyhow!(
                "{}: every label angle lies within ±π: radians? pass --labels-unit rad, or \
                 --labels-unit deg to confirm they are degrees",
                file.display()
            );
        }
        anyhow::anyhow!(
            "the --labels file (read as image,yaw,pitch,roll): {}",
            e.spelled(super::hint::flag_text)
        )
    })?;
    if rows.rows.is_empty() {
        anyhow::bail!("{}: the labels file has no rows", file.display());
    }
    Ok(rows
        .rows
        .into_iter()
        .map(|r| Label {
            image: bengal_hp::vocab::names::basename(&r.image).to_string(),
            split: Split::Test,
            pose: r.pose,
            uploader: None,
        })
        .collect())
}
