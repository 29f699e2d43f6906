//! Symbolic-regression runs into a results folder, and saved models applied to new data.
//!
//! The driver is `evojit_engine::regress`; this module picks the backend, writes the folder
//! (`header.json` with the resolved config, `train.csv`/`test.csv` with the exact data,
//! `log.ndjson` with one record per generation equivalent and its wall time, `model.json`, `fit.svg` with the
//! model against the data) and leaves printing to the caller.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use evojit_engine::data::Dataset;
use evojit_engine::model::Model;
use evojit_engine::regress::{
    Fitted, Problem, ProblemSource, RegressConfig, RegressOptions, RegressResult, Representation,
    run_linear, run_tree,
};
use evojit_engine::tree::TreeModel;
use evojit_engine::{BackendKind, Cases, Kind, Program, StepReport};
use serde::Serialize;

use crate::backend::{self, MachineValue};
use crate::error::{self, Error, UserErr};
use crate::khepera::render::{self, Series};
use crate::lifecycle::{Progress, run};
use crate::output;

/// A finished regression run and where its files are (`--json` prints this).
#[derive(Clone, Debug, Serialize)]
pub struct RegressRun {
    #[serde(flatten)]
    pub result: RegressResult,
    /// The model's formula simplified (`evojit_engine::simplify`), when it has one.
    pub simplified: Option<String>,
    pub model: PathBuf,
    pub picture: PathBuf,
    pub results: PathBuf,
}

/// Refuses a results folder that holds something a regression would overwrite without a
/// way back: an experiment run (`evojit run`, whose log and checkpoint `resume` needs) or
/// files of another kind. A folder holding an earlier regression is written over, as rerunning
/// the same command (e.g. the default job) does.
fn may_write_regress(dir: &Path) -> error::Result<()> {
    let refuse = |what: &str| {
        Err(Error::user(format!(
            "{}: {what}; a regression would overwrite it: choose another --out or an empty folder",
            dir.display()
        )))
    };
    match output::folder(dir) {
        output::Folder::Empty => Ok(()),
        output::Folder::Header(h)
            if h.get("problem").is_some() && h.get("representation").is_some() =>
        {
            Ok(())
        }
        output::Folder::Header(h)
            if h.get("format").and_then(|f| f.as_str()) == Some(run::HEADER_FORMAT) =>
        {
            refuse(&format!(
                "holds an experiment run ({})",
                h.get("experiment").and_then(|e| e.as_str()).unwrap_or("?")
            ))
        }
        output::Folder::Header(_) => refuse("holds a header.json that is not a regression's"),
        output::Folder::BadHeader => refuse("holds a header.json that cannot be read"),
        output::Folder::NoHeader => {
            refuse("is not empty and holds no evojit results (no header.json)")
        }
    }
}

/// Loads `source`, resolves `options` against it, evolves, and writes the results folder
/// (`out`, default `results/<problem>-seed<N>`).
pub fn run(
    source: &ProblemSource,
    options: &RegressOptions,
    out: Option<&Path>,
    interrupt: Option<&AtomicBool>,
    progress: Option<&dyn Progress>,
) -> error::Result<RegressRun> {
    let problem = Problem::load(source, options.seed)?;
    let config = RegressConfig::resolve(options, &problem)?;
    let dir = output::results_dir(out, &config.problem, config.seed)?;
    may_write_regress(&dir)?;
    // Held until the results are written: a second process writing here would mix two runs.
    let _lock = output::lock(&dir)?;
    output::write_json(&dir.join("header.json"), &config)?;
    // The exact data of the run, so that other tools can be compared on the same points.
    problem.train.to_csv(&dir.join("train.csv")).map_err(anyhow::Error::from)?;
    if let Some(t) = &problem.test {
        t.to_csv(&dir.join("test.csv")).map_err(anyhow::Error::from)?;
    }
    let log_path = dir.join("log.ndjson");
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(&log_path)
            .with_context(|| format!("{}: cannot create", log_path.display()))?,
    );
    if let Some(p) = progress {
        p.start(config.generations.unwrap_or(0) as f64, "generations");
    }
    // Each log record carries the wall time since the search started, so that a benchmark
    // can tell when the finally reported model was reached (its time to solution).
    #[derive(Serialize)]
    struct Timed<'a> {
        seconds: f64,
        #[serde(flatten)]
        report: &'a StepReport,
    }
    let started = std::time::Instant::now();
    let mut observe = |r: &StepReport| -> Result<(), evojit_engine::regress::RegressError> {
        let timed = Timed { seconds: started.elapsed().as_secs_f64(), report: r };
        let line = serde_json::to_string(&timed).unwrap_or_default();
        writeln!(log, "{line}")
            .map_err(|e| evojit_engine::regress::RegressError::Internal(e.to_string()))?;
        if let Some(p) = progress {
            p.update(r.step as f64, &format!("best error {:.6e}", r.best));
        }
        Ok(())
    };
    let (result, fitted) = match (config.representation, config.machine.kind) {
        (Representation::Tree, _) => run_tree(
            &config,
            &problem,
            backend::tree_evaluator(config.backend),
            interrupt,
            &mut observe,
        )?,
        (Representation::Linear, Kind::I32) => {
            linear::<i32>(&config, &problem, interrupt, &mut observe)?
        }
        (Representation::Linear, Kind::F32) => {
            linear::<f32>(&config, &problem, interrupt, &mut observe)?
        }
    };
    if let Some(p) = progress {
        p.finish();
    }
    log.flush()?;
    drop(log);
    let model = dir.join("model.json");
    output::write_json(&model, &fitted.model)?;
    let picture = dir.join("fit.svg");
    draw_fit(&picture, &problem, &fitted, &result)?;
    let simplified = fitted.model.get("simplified").and_then(|v| v.as_str()).map(String::from);
    Ok(RegressRun { result, simplified, model, picture, results: dir })
}

/// A linear run on the machine value `T` with the backend of `config`.
fn linear<T: MachineValue>(
    config: &RegressConfig,
    problem: &Problem,
    interrupt: Option<&AtomicBool>,
    observe: &mut evojit_engine::regress::Observer<'_>,
) -> Result<(RegressResult, Fitted), evojit_engine::regress::RegressError> {
    run_linear::<T>(config, problem, backend::evaluator(config.backend), interrupt, observe)
}

/// The model against the data: over the input for one-input problems, else over the
/// training rows sorted by target.
fn draw_fit(
    path: &Path,
    problem: &Problem,
    fitted: &Fitted,
    result: &RegressResult,
) -> anyhow::Result<()> {
    let d: &Dataset = &problem.train;
    let (x_label, xs): (String, Vec<f64>) = if d.columns.len() == 1 {
        (d.names[0].clone(), d.columns[0].clone())
    } else {
        ("training rows, sorted by target".into(), Vec::new())
    };
    let mut order: Vec<usize> = (0..d.rows()).collect();
    let key = |i: usize| if xs.is_empty() { d.target[i] } else { xs[i] };
    order.sort_by(|&a, &b| key(a).total_cmp(&key(b)));
    let x = |k: usize, i: usize| if xs.is_empty() { k as f64 } else { xs[i] };
    let series = |name: &str, v: &[f64], color| Series {
        name: name.into(),
        points: order.iter().enumerate().map(|(k, &i)| (x(k, i), v[i])).collect(),
        color,
    };
    let r2 = result.r2_train.map_or("n/a".into(), |r| format!("{r:.6}"));
    render::plot_svg(
        path,
        &format!("{} seed {}: training R² {r2}", result.problem, result.seed),
        &x_label,
        "target",
        &[
            series("data", &d.target, plotters::style::RGBColor(30, 30, 200)),
            series("model", &fitted.train_predictions, plotters::style::RGBColor(200, 30, 30)),
        ],
    )
}

/// A saved model's predictions on a CSV file (the model's input columns, by name), with
/// the name of its output column. The model file's `format` says whether it is a linear
/// program (`evojit-model`) or a tree (`evojit-tree-model`).
pub fn predict(
    model_path: &Path,
    data: &Path,
    backend: BackendKind,
) -> error::Result<(String, Vec<f64>)> {
    if is_tree_model(model_path) {
        return predict_tree(model_path, data, backend);
    }
    let model = Model::load(model_path).user_err()?;
    let columns = Dataset::read_columns(data, &model.machine.inputs).user_err()?;
    let name = model.machine.outputs.first().cloned().unwrap_or_else(|| "y".into());
    let predictions = match model.machine.kind {
        Kind::I32 => predict_with::<i32>(&model, &columns, backend)?,
        Kind::F32 => predict_with::<f32>(&model, &columns, backend)?,
    };
    Ok((name, predictions))
}

/// Whether the file declares the tree format (anything else, unreadable files included,
/// is left to the linear loader and its errors).
fn is_tree_model(path: &Path) -> bool {
    #[derive(serde::Deserialize)]
    struct Format {
        format: Option<String>,
    }
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<Format>(&t).ok())
        .and_then(|f| f.format)
        .is_some_and(|f| f == evojit_engine::tree::model::FORMAT)
}

fn predict_tree(
    model_path: &Path,
    data: &Path,
    backend: BackendKind,
) -> error::Result<(String, Vec<f64>)> {
    let (model, tree) = TreeModel::load(model_path).user_err()?;
    let set = &model.primitive_set;
    if set.representation != evojit_engine::tree::Representation::Expression {
        return Err(Error::user(format!(
            "{}: representation: '{}' models act in a world; `evojit eval` applies expression models",
            model_path.display(),
            set.representation.name()
        )));
    }
    let columns = Dataset::read_columns(data, &set.terminals).user_err()?;
    let cases = Cases::<f32>::from_f64(&columns, &[])
        .map_err(|e| Error::Internal(anyhow::anyhow!("{e}")))?;
    let raw = backend::tree_evaluator(backend).predict(set, &tree, &cases);
    let name = evojit_engine::regress::config::output_name(&set.terminals);
    Ok((name, scaled(raw.into_iter().map(f64::from), model.scale)))
}

/// Applies a model's linear scaling `a + b·v`.
fn scaled(raw: impl Iterator<Item = f64>, scale: Option<(f64, f64)>) -> Vec<f64> {
    raw.map(|v| match scale {
        Some((a, b)) => a + b * v,
        None => v,
    })
    .collect()
}

fn predict_with<T: MachineValue>(
    model: &Model,
    columns: &[Vec<f64>],
    backend: BackendKind,
) -> error::Result<Vec<f64>> {
    let evaluator = backend::evaluator::<T>(backend);
    let cases =
        Cases::<T>::from_f64(columns, &[]).map_err(|e| Error::Internal(anyhow::anyhow!("{e}")))?;
    let program = Program::new(model.code.clone());
    let raw = evaluator.predict(&model.machine, &program, &cases);
    let col = raw.into_iter().next().unwrap_or_default();
    Ok(scaled(col.into_iter().map(|v| v.to_f64()), model.scale))
}
