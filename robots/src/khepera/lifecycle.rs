//! The experiment lifecycle (launch, interrupt, resume; seed 003 §3.5): results folder,
//! NDJSON log, periodic and Ctrl-C checkpoints, per-minute model files, final pictures.
//!
//! Results folder: `header.json` (config echo, version, seed), `log.ndjson` (one record per
//! generation equivalent or `log_every_s`), `checkpoint.json` (the full state: evolution or
//! learner, world snapshot, buffer, RNGs, counters, and the log's byte length), `models/
//! min-NNNN.json` (the best program at each simulated minute, for `view --at`), `model.json`,
//! `track.json` (per-period samples and the arena scene), `fitness.svg`, `collisions.svg`,
//! `trajectory.svg`, `summary.json`.
//!
//! Resuming truncates the log to the checkpoint's length, so a killed run continues from its
//! last checkpoint and, in accelerated mode, writes exactly the log of an uninterrupted run.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Context;
use evojit_engine::model::Model;
use evojit_sim::World;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::config::ExperimentConfig;
use super::direct::DirectExperiment;
use super::emergence::time_to_avoidance;
use super::memory::MemoryExperiment;
use super::render::{self, Scene, Series};
use super::strategy::{self, Measures};
use super::track::{self, Sample};
use crate::error::{CliError, CliResult};
use crate::output;

/// A running experiment, advanced one log record at a time.
pub trait Experiment {
    fn sim_seconds(&self) -> f64;
    /// Runs until the next log record and returns it.
    fn advance(&mut self) -> anyhow::Result<Json>;
    /// The full state for a checkpoint.
    fn state(&mut self) -> anyhow::Result<Json>;
    /// The current best program as a model file.
    fn model(&self) -> Model;
    fn track(&self) -> &[Sample];
    fn world(&self) -> &World;
    /// Simulated seconds from which the behaviour is the learned one (after the memory
    /// experiment's childhood; infinite while it lasts). Avoidance is only looked for there.
    fn learning_from(&self) -> f64 {
        0.0
    }
}

/// Set by Ctrl-C: finish the current step, checkpoint, exit.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

fn install_ctrlc() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    pub out: Option<PathBuf>,
    pub json: bool,
    /// No progress bar, no report.
    pub quiet: bool,
    /// Behave as if Ctrl-C came at this simulated minute (for tests and scripts).
    pub interrupt_at_min: Option<f64>,
}

/// What `run`/`resume` end with.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub experiment: String,
    pub seed: u64,
    pub strategy: String,
    /// When the final strategy first appeared for good (the log's strategy column; Table 3's
    /// "time").
    pub strategy_since_min: Option<f64>,
    pub time_to_avoidance_min: Option<f64>,
    pub collisions_per_min_last: f64,
    pub collisions: u64,
    pub sim_minutes: f64,
    pub wall_seconds: f64,
    pub results: PathBuf,
    pub model: PathBuf,
    pub pictures: Vec<PathBuf>,
    pub measures: Measures,
}

pub enum Outcome {
    Finished(Summary),
    Interrupted(PathBuf),
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    format: String,
    experiment: String,
    sim_minutes: f64,
    log_bytes: u64,
    log_records: u64,
    next_checkpoint_min: f64,
    next_model_min: u64,
    wall_seconds: f64,
    finished: bool,
    state: Json,
}

struct Books {
    log_bytes: u64,
    log_records: u64,
    next_checkpoint_min: f64,
    next_model_min: u64,
    wall_before: f64,
    started: Instant,
}

fn build(config: &ExperimentConfig) -> anyhow::Result<Box<dyn Experiment>> {
    Ok(match config {
        ExperimentConfig::Direct(c) => Box::new(DirectExperiment::new(c.clone())?),
        ExperimentConfig::Memory(c) => Box::new(MemoryExperiment::new(c.clone())?),
    })
}

fn restore(config: &ExperimentConfig, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
    Ok(match config {
        ExperimentConfig::Direct(c) => Box::new(DirectExperiment::restore(c.clone(), state)?),
        ExperimentConfig::Memory(c) => Box::new(MemoryExperiment::restore(c.clone(), state)?),
    })
}

/// Reads a results folder's experiment config from `header.json`.
pub fn read_header(dir: &Path) -> CliResult<ExperimentConfig> {
    let path = dir.join("header.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::user(format!("{}: {e}", path.display())))?;
    let header: Json = serde_json::from_str(&text)
        .map_err(|e| CliError::user(format!("{}: {e}", path.display())))?;
    ExperimentConfig::from_json(&header["config"])
        .map_err(|e| CliError::user(format!("{}: {e}", path.display())))
}

/// `evojit run`: a new results folder, then the run.
pub fn launch(config: ExperimentConfig, opts: &RunOptions) -> CliResult<Outcome> {
    let run = config.run().clone();
    let dir = output::results_dir(opts.out.as_deref(), config.name(), run.seed)?;
    let header = json!({
        "format": "evojit-run",
        "version": env!("CARGO_PKG_VERSION"),
        "experiment": config.name(),
        "seed": run.seed,
        "config": config,
    });
    output::write_json(&dir.join("header.json"), &header)?;
    for stale in ["checkpoint.json", "summary.json"] {
        let _ = std::fs::remove_file(dir.join(stale));
    }
    std::fs::write(dir.join("log.ndjson"), b"").context("cannot create log.ndjson")?;
    let exp = build(&config)?;
    let books = Books {
        log_bytes: 0,
        log_records: 0,
        next_checkpoint_min: run.checkpoint_every_min,
        next_model_min: 1,
        wall_before: 0.0,
        started: Instant::now(),
    };
    drive(exp, &config, &dir, books, opts)
}

/// `evojit resume`: continue from `checkpoint.json`.
pub fn resume(dir: &Path, opts: &RunOptions) -> CliResult<Outcome> {
    let config = read_header(dir)?;
    let path = dir.join("checkpoint.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::user(format!("{}: {e}", path.display())))?;
    let ck: Checkpoint = serde_json::from_str(&text)
        .map_err(|e| CliError::user(format!("{}: {e}", path.display())))?;
    let log = dir.join("log.ndjson");
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(&log)
        .with_context(|| format!("{}", log.display()))?;
    file.set_len(ck.log_bytes).context("cannot truncate log.ndjson")?;
    let exp = restore(&config, &ck.state)
        .map_err(|e| CliError::user(format!("{}: {e:#}", path.display())))?;
    let books = Books {
        log_bytes: ck.log_bytes,
        log_records: ck.log_records,
        next_checkpoint_min: ck.next_checkpoint_min,
        next_model_min: ck.next_model_min,
        wall_before: ck.wall_seconds,
        started: Instant::now(),
    };
    drive(exp, &config, dir, books, opts)
}

fn checkpoint(
    exp: &mut dyn Experiment,
    config: &ExperimentConfig,
    dir: &Path,
    b: &Books,
    finished: bool,
) -> anyhow::Result<()> {
    let ck = Checkpoint {
        format: "evojit-checkpoint".into(),
        experiment: config.name().into(),
        sim_minutes: exp.sim_seconds() / 60.0,
        log_bytes: b.log_bytes,
        log_records: b.log_records,
        next_checkpoint_min: b.next_checkpoint_min,
        next_model_min: b.next_model_min,
        wall_seconds: b.wall_before + b.started.elapsed().as_secs_f64(),
        finished,
        state: exp.state()?,
    };
    output::write_atomic(&dir.join("checkpoint.json"), serde_json::to_string(&ck)?.as_bytes())
}

fn drive(
    mut exp: Box<dyn Experiment>,
    config: &ExperimentConfig,
    dir: &Path,
    mut b: Books,
    opts: &RunOptions,
) -> CliResult<Outcome> {
    install_ctrlc();
    let run = config.run().clone();
    let bar = output::progress(
        (run.duration_min * 60.0).round() as u64,
        "sim s",
        opts.quiet || opts.json,
    );
    bar.set_position(exp.sim_seconds() as u64);
    let log_path = dir.join("log.ndjson");
    let mut log = std::fs::OpenOptions::new()
        .append(true)
        .open(&log_path)
        .context("cannot open log.ndjson")?;
    std::fs::create_dir_all(dir.join("models")).context("cannot create models/")?;
    while exp.sim_seconds() / 60.0 < run.duration_min - 1e-9 {
        let rec = exp.advance()?;
        let mut line = serde_json::to_string(&rec).context("log record")?;
        line.push('\n');
        log.write_all(line.as_bytes()).context("cannot write log.ndjson")?;
        b.log_bytes += line.len() as u64;
        b.log_records += 1;
        let minutes = exp.sim_seconds() / 60.0;
        while minutes + 1e-9 >= b.next_model_min as f64 {
            let path = dir.join("models").join(format!("min-{:04}.json", b.next_model_min));
            exp.model().save(&path).map_err(anyhow::Error::from)?;
            b.next_model_min += 1;
        }
        bar.set_position(exp.sim_seconds() as u64);
        bar.set_message(rec["strategy"].as_str().unwrap_or_default().to_string());
        let interrupt = INTERRUPTED.load(Ordering::SeqCst)
            || opts.interrupt_at_min.is_some_and(|m| minutes + 1e-9 >= m);
        if interrupt {
            while b.next_checkpoint_min <= minutes + 1e-9 {
                b.next_checkpoint_min += run.checkpoint_every_min;
            }
            checkpoint(exp.as_mut(), config, dir, &b, false)?;
            let tf = TrackFile { scene: Scene::of(exp.world()), samples: exp.track().to_vec() };
            output::write_json(&dir.join("track.json"), &tf)?;
            bar.finish_and_clear();
            eprintln!(
                "interrupted at {minutes:.2} simulated minutes; checkpoint written to {}\nresume with: evojit resume {}",
                dir.join("checkpoint.json").display(),
                dir.display()
            );
            return Ok(Outcome::Interrupted(dir.to_path_buf()));
        }
        if minutes + 1e-9 >= b.next_checkpoint_min {
            while b.next_checkpoint_min <= minutes + 1e-9 {
                b.next_checkpoint_min += run.checkpoint_every_min;
            }
            checkpoint(exp.as_mut(), config, dir, &b, false)?;
        }
    }
    bar.finish_and_clear();
    checkpoint(exp.as_mut(), config, dir, &b, true)?;
    let summary =
        finish(exp.as_ref(), config, dir, b.wall_before + b.started.elapsed().as_secs_f64())?;
    Ok(Outcome::Finished(summary))
}

/// The stored track and the arena it ran in.
#[derive(Serialize, Deserialize)]
pub struct TrackFile {
    pub scene: Scene,
    pub samples: Vec<Sample>,
}

fn finish(
    exp: &dyn Experiment,
    config: &ExperimentConfig,
    dir: &Path,
    wall: f64,
) -> anyhow::Result<Summary> {
    let run = config.run();
    let model_path = dir.join("model.json");
    exp.model().save(&model_path)?;
    let tf = TrackFile { scene: Scene::of(exp.world()), samples: exp.track().to_vec() };
    output::write_json(&dir.join("track.json"), &tf)?;
    let pictures = draw_plots(dir, config, &tf)?;
    let last = track::last(&tf.samples, 60.0);
    let (strategy, measures) = strategy::classify(last);
    let summary = Summary {
        experiment: config.name().into(),
        seed: run.seed,
        strategy: strategy.name().into(),
        strategy_since_min: strategy_since(dir, strategy.name()),
        time_to_avoidance_min: time_to_avoidance(
            &tf.samples,
            run.avoidance_window_s,
            run.avoidance_min_speed,
            exp.learning_from(),
        )
        .map(|t| t / 60.0),
        collisions_per_min_last: measures.collisions_per_min,
        collisions: exp.world().collisions(evojit_sim::RobotId(0)),
        sim_minutes: exp.sim_seconds() / 60.0,
        wall_seconds: wall,
        results: dir.to_path_buf(),
        model: model_path,
        pictures,
        measures,
    };
    output::write_json(&dir.join("summary.json"), &summary)?;
    Ok(summary)
}

/// The start of the final unbroken stretch of log records showing `name`.
fn strategy_since(dir: &Path, name: &str) -> Option<f64> {
    let log = std::fs::read_to_string(dir.join("log.ndjson")).ok()?;
    let recs: Vec<Json> = log.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    let mut since = None;
    for r in &recs {
        let t = r["t_min"].as_f64().unwrap_or(0.0);
        if r["strategy"].as_str() == Some(name) {
            since.get_or_insert(t);
        } else {
            since = None;
        }
    }
    since
}

/// Draws fitness.svg, collisions.svg and trajectory.svg from the log and the track.
pub fn draw_plots(
    dir: &Path,
    config: &ExperimentConfig,
    tf: &TrackFile,
) -> anyhow::Result<Vec<PathBuf>> {
    let log = std::fs::read_to_string(dir.join("log.ndjson")).unwrap_or_default();
    let recs: Vec<Json> = log.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    let col = |f: &dyn Fn(&Json) -> Option<f64>| -> Vec<(f64, f64)> {
        recs.iter().filter_map(|r| Some((r["t_min"].as_f64()?, f(r)?))).collect()
    };
    let direct = matches!(config, ExperimentConfig::Direct(_));
    let (what, ylab) = if direct {
        ("population fitness (eq. 3)", "fitness")
    } else {
        ("world-model error over the memory buffer", "SAE")
    };
    let fitness = dir.join("fitness.svg");
    render::plot_svg(
        &fitness,
        &format!("{}: {what}", config.name()),
        "simulated minutes",
        ylab,
        &[
            Series {
                name: "best".into(),
                points: col(&|r| r["best"].as_f64()),
                color: plotters::style::RGBColor(200, 30, 30),
            },
            Series {
                name: "median".into(),
                points: col(&|r| r["quartiles"][1].as_f64()),
                color: plotters::style::RGBColor(30, 30, 200),
            },
        ],
    )?;
    let collisions = dir.join("collisions.svg");
    render::plot_svg(
        &collisions,
        &format!("{}: collisions per simulated minute", config.name()),
        "simulated minutes",
        "collisions / min",
        &[Series {
            name: "collisions/min".into(),
            points: render::collisions_per_minute(&tf.samples),
            color: plotters::style::RGBColor(30, 140, 30),
        }],
    )?;
    let trajectory = dir.join("trajectory.svg");
    let end = tf.samples.last().map_or(0.0, |s| s.t);
    let from = end - config.run().view_min * 60.0;
    let (s, _) = strategy::classify(track::last(&tf.samples, 60.0));
    render::trajectory_svg(
        &trajectory,
        &tf.scene,
        &tf.samples,
        from,
        &format!(
            "{} seed {}: last {:.1} min ({})",
            config.name(),
            config.run().seed,
            config.run().view_min,
            s.name()
        ),
    )?;
    Ok(vec![fitness, collisions, trajectory])
}

/// `evojit plot DIR`: redraws the plots from the log and the track.
pub fn plot(dir: &Path) -> CliResult<Vec<PathBuf>> {
    let config = read_header(dir)?;
    let path = dir.join("track.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::user(format!("{}: {e} (has the run finished?)", path.display())))?;
    let tf: TrackFile = serde_json::from_str(&text)
        .map_err(|e| CliError::user(format!("{}: {e}", path.display())))?;
    Ok(draw_plots(dir, &config, &tf)?)
}
