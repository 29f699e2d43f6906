//! `run`, `resume`, `view`, `plot` over any [`Setup`]: the results folder, the log, the
//! checkpoints (periodic, on interrupt, final) and the summary.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::Context;
use serde::{Deserialize, Serialize};
use serde_json::{Value as Json, json};

use super::registry::{Registry, Setup};
use super::{Experiment, Report, RunOptions, Summary};
use crate::error::{self, Error};
use crate::output;

/// Slack for comparing accumulated progress against schedule points.
const EPS: f64 = 1e-9;

/// What `run`/`resume` end with.
pub enum Outcome {
    Finished(Summary),
    /// Stopped by the interrupt flag (or `interrupt_at`); the checkpoint is written.
    Interrupted {
        dir: PathBuf,
        progress: f64,
        unit: &'static str,
    },
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    format: String,
    experiment: String,
    progress: f64,
    log_bytes: u64,
    log_records: u64,
    next_checkpoint: f64,
    next_snapshot: u64,
    wall_seconds: f64,
    finished: bool,
    state: Json,
}

/// Bookkeeping that a checkpoint carries besides the experiment's state.
struct Books {
    log_bytes: u64,
    log_records: u64,
    next_checkpoint: f64,
    next_snapshot: u64,
    wall_before: f64,
    started: Instant,
}

impl Books {
    fn wall(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }
}

/// `evojit run`: a new results folder, then the run. A folder that already holds something
/// the run would overwrite (another run, an unfinished run of this one, files that are no
/// run) is refused: nothing is lost. A finished run of the same experiment, seed and config
/// may be run again (it writes the same log).
pub fn launch(setup: &dyn Setup, opts: &RunOptions) -> error::Result<Outcome> {
    let dir = output::results_dir(opts.out.as_deref(), setup.key(), setup.schedule().seed)?;
    // Checked before the lock (a refused folder gets no lock file) and again under it (a
    // process that was running there may have ended in between).
    may_start(&dir, setup)?;
    let _lock = output::lock(&dir)?;
    may_start(&dir, setup)?;
    start(setup, &dir, opts)
}

/// Whether a new run of `setup` may start in `dir` (see [`launch`]).
fn may_start(dir: &Path, setup: &dyn Setup) -> error::Result<()> {
    match held(dir, setup) {
        Held::Nothing | Held::Same { checkpoint: None | Some(Stage::Finished) } => Ok(()),
        Held::Same { checkpoint: Some(Stage::At(progress)) } => Err(Error::user(format!(
            "{}: holds an unfinished run of this experiment (checkpoint at {progress:.2} {}); \
             continue it with `evojit resume {}`, or remove the folder to start again",
            dir.display(),
            setup.schedule().unit,
            dir.display()
        ))),
        Held::Other(what) => Err(Error::user(format!(
            "{}: {what}; a new run would overwrite it: choose another --out, or remove it",
            dir.display()
        ))),
    }
}

/// A run from its beginning in `dir` (already checked by [`launch`] or [`resume`]).
fn start(setup: &dyn Setup, dir: &Path, opts: &RunOptions) -> error::Result<Outcome> {
    let schedule = setup.schedule();
    let header = json!({
        "format": HEADER_FORMAT,
        "version": env!("CARGO_PKG_VERSION"),
        "experiment": setup.key(),
        "seed": schedule.seed,
        "config": setup.config_json(),
    });
    output::remove_scratch(dir);
    output::write_json(&dir.join("header.json"), &header)?;
    for stale in ["checkpoint.json", "summary.json"] {
        let _ = std::fs::remove_file(dir.join(stale));
    }
    std::fs::write(dir.join("log.ndjson"), b"").context("cannot create log.ndjson")?;
    let exp = setup.build()?;
    let books = Books {
        log_bytes: 0,
        log_records: 0,
        next_checkpoint: schedule.checkpoint_every,
        next_snapshot: 1,
        wall_before: 0.0,
        started: Instant::now(),
    };
    drive(exp, setup, dir, books, opts)
}

/// `header.json`'s `format`.
pub const HEADER_FORMAT: &str = "evojit-run";
const CHECKPOINT_FORMAT: &str = "evojit-checkpoint";

/// How far a checkpointed run is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    At(f64),
    Finished,
}

/// What a results folder already holds, for a run of `setup` about to start there.
#[derive(Debug, PartialEq)]
pub enum Held {
    /// Nothing (or only the scratch files of a killed process).
    Nothing,
    /// A run of the same experiment, seed and config; its checkpoint, if it wrote one.
    Same { checkpoint: Option<Stage> },
    /// Something else, described for the error message.
    Other(String),
}

/// Reads what `dir` holds (see [`Held`]).
pub fn held(dir: &Path, setup: &dyn Setup) -> Held {
    let header = match output::folder(dir) {
        output::Folder::Empty => return Held::Nothing,
        output::Folder::NoHeader => {
            return Held::Other("is not empty and holds no evojit run (no header.json)".into());
        }
        output::Folder::BadHeader => {
            return Held::Other("holds a run whose header.json is unreadable".into());
        }
        output::Folder::Header(h) => h,
    };
    let same = header["format"] == HEADER_FORMAT
        && header["experiment"] == setup.key()
        && header["seed"] == setup.schedule().seed
        && header["config"] == setup.config_json();
    if !same {
        let what = |k: &str| header.get(k).map_or("?".into(), |v| v.to_string());
        return Held::Other(format!(
            "holds another run (experiment {}, seed {}{})",
            what("experiment"),
            what("seed"),
            if header["experiment"] == setup.key() && header["seed"] == setup.schedule().seed {
                ", another config"
            } else {
                ""
            }
        ));
    }
    let checkpoint = std::fs::read_to_string(dir.join("checkpoint.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<Checkpoint>(&t).ok())
        .map(|ck| if ck.finished { Stage::Finished } else { Stage::At(ck.progress) });
    Held::Same { checkpoint }
}

/// `evojit resume`: continue from `checkpoint.json`, the log cut back to its length.
pub fn resume(registry: &Registry, dir: &Path, opts: &RunOptions) -> error::Result<Outcome> {
    if !dir.is_dir() {
        let what = if dir.exists() { "is a file, not a results folder" } else { "no such folder" };
        return Err(Error::user(format!("{}: {what}", dir.display())));
    }
    let header = dir.join("header.json");
    if !header.exists() {
        // Killed before it wrote its header, the run has nothing to resume from (its file is
        // not named anywhere): the user starts it again.
        return Err(Error::user(format!(
            "{}: no header.json: no run started here (or it was stopped before it began); \
             start it with `evojit run FILE --out {}`",
            header.display(),
            dir.display()
        )));
    }
    let setup = registry.read_header(dir)?;
    let version = std::fs::read_to_string(&header)
        .ok()
        .and_then(|t| serde_json::from_str::<Json>(&t).ok())
        .and_then(|h| h.get("version").and_then(Json::as_str).map(str::to_string));
    if let Some(v) = version.filter(|v| v != env!("CARGO_PKG_VERSION")) {
        return Err(Error::user(format!(
            "{}: version = \"{v}\": the run was started by evojit {v}, this is {}; a run \
             resumes only under the version that started it (the same log is promised only \
             there): run it again with this version",
            header.display(),
            env!("CARGO_PKG_VERSION")
        )));
    }
    continue_run(setup.as_ref(), dir, opts)
}

/// Continues the run of `setup` in `dir` from its checkpoint; without one (killed before
/// its first), starts it again from the beginning, which writes the same log.
pub fn continue_run(setup: &dyn Setup, dir: &Path, opts: &RunOptions) -> error::Result<Outcome> {
    output::writable(dir)?;
    let _lock = output::lock(dir)?;
    let path = dir.join("checkpoint.json");
    if !path.exists() {
        return start(setup, dir, opts);
    }
    output::remove_scratch(dir);
    let bad = |e: &dyn std::fmt::Display| Error::user(format!("{}: {e}", path.display()));
    let text = std::fs::read_to_string(&path).map_err(|e| bad(&e))?;
    let ck: Checkpoint = serde_json::from_str(&text).map_err(|e| bad(&e))?;
    if ck.format != CHECKPOINT_FORMAT {
        return Err(bad(&format!("format = \"{}\": must be \"{CHECKPOINT_FORMAT}\"", ck.format)));
    }
    if ck.experiment != setup.key() {
        return Err(bad(&format!(
            "experiment = \"{}\", but header.json says \"{}\"",
            ck.experiment,
            setup.key()
        )));
    }
    let exp = setup.restore(&ck.state).map_err(|e| bad(&format!("{e:#}")))?;
    let (at, schedule) = (exp.progress(), setup.schedule());
    // A state beyond the run's end (or not a number) would "finish" without the work.
    if !(0.0..=schedule.total + EPS).contains(&at) {
        return Err(bad(&format!(
            "state: at {at} {}, outside the run's 0..={} (the state does not fit the config)",
            schedule.unit, schedule.total
        )));
    }
    let log = dir.join("log.ndjson");
    let file =
        std::fs::OpenOptions::new().write(true).create(ck.log_bytes == 0).open(&log).map_err(
            |e| {
                Error::user(format!(
                    "{}: {e} (the checkpoint continues a log of {} bytes)",
                    log.display(),
                    ck.log_bytes
                ))
            },
        )?;
    let len = file.metadata().context("log.ndjson")?.len();
    if len < ck.log_bytes {
        return Err(bad(&format!(
            "log_bytes = {}, but log.ndjson has only {len} bytes",
            ck.log_bytes
        )));
    }
    file.set_len(ck.log_bytes).context("cannot truncate log.ndjson")?;
    let books = Books {
        log_bytes: ck.log_bytes,
        log_records: ck.log_records,
        next_checkpoint: ck.next_checkpoint,
        next_snapshot: ck.next_snapshot,
        wall_before: ck.wall_seconds,
        started: Instant::now(),
    };
    drive(exp, setup, dir, books, opts)
}

fn checkpoint(
    exp: &mut dyn Experiment,
    setup: &dyn Setup,
    dir: &Path,
    b: &Books,
    finished: bool,
) -> anyhow::Result<()> {
    let ck = Checkpoint {
        format: CHECKPOINT_FORMAT.into(),
        experiment: setup.key().into(),
        progress: exp.progress(),
        log_bytes: b.log_bytes,
        log_records: b.log_records,
        next_checkpoint: b.next_checkpoint,
        next_snapshot: b.next_snapshot,
        wall_seconds: b.wall(),
        finished,
        state: exp.state()?,
    };
    output::write_atomic(&dir.join("checkpoint.json"), serde_json::to_string(&ck)?.as_bytes())
}

fn drive(
    mut exp: Box<dyn Experiment>,
    setup: &dyn Setup,
    dir: &Path,
    mut b: Books,
    opts: &RunOptions,
) -> error::Result<Outcome> {
    let schedule = setup.schedule();
    if let Some(p) = &opts.progress {
        p.start(schedule.total, schedule.unit);
        p.update(exp.progress(), "");
    }
    let log_path = dir.join("log.ndjson");
    let mut log = std::fs::OpenOptions::new()
        .append(true)
        .open(&log_path)
        .context("cannot open log.ndjson")?;
    if schedule.snapshot_every.is_some() {
        std::fs::create_dir_all(dir.join("models")).context("cannot create models/")?;
    }
    while exp.progress() < schedule.total - EPS {
        let rec = exp.advance()?;
        let mut line = serde_json::to_string(&rec).context("log record")?;
        line.push('\n');
        log.write_all(line.as_bytes()).context("cannot write log.ndjson")?;
        b.log_bytes += line.len() as u64;
        b.log_records += 1;
        let at = exp.progress();
        if let Some((every, prefix)) = schedule.snapshot_every {
            while at + EPS >= b.next_snapshot as f64 * every {
                let path = dir.join("models").join(format!("{prefix}-{:04}.json", b.next_snapshot));
                output::write_json(&path, &exp.snapshot()?)?;
                b.next_snapshot += 1;
            }
        }
        if let Some(p) = &opts.progress {
            p.update(at, &exp.status(&rec));
        }
        let interrupt = opts.interrupt.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
            || opts.interrupt_at.is_some_and(|m| at + EPS >= m);
        let due = at + EPS >= b.next_checkpoint;
        if interrupt || due {
            while b.next_checkpoint <= at + EPS {
                b.next_checkpoint += schedule.checkpoint_every;
            }
            // The log on disk first: a checkpoint must never count bytes a crash of the
            // machine (not only of the process) could lose, or the run could not resume.
            log.sync_data().context("cannot sync log.ndjson")?;
            checkpoint(exp.as_mut(), setup, dir, &b, false)?;
        }
        if interrupt {
            exp.on_interrupt(dir)?;
            if let Some(p) = &opts.progress {
                p.finish();
            }
            return Ok(Outcome::Interrupted {
                dir: dir.to_path_buf(),
                progress: at,
                unit: schedule.unit,
            });
        }
    }
    if let Some(p) = &opts.progress {
        p.finish();
    }
    log.sync_data().context("cannot sync log.ndjson")?;
    checkpoint(exp.as_mut(), setup, dir, &b, true)?;
    let finished = exp.finish(dir)?;
    let details = match finished.details {
        Json::Object(map) => map,
        other => {
            let mut map = serde_json::Map::new();
            map.insert("details".into(), other);
            map
        }
    };
    let summary = Summary {
        experiment: setup.key().into(),
        seed: schedule.seed,
        progress: exp.progress(),
        unit: schedule.unit.into(),
        wall_seconds: b.wall(),
        results: dir.to_path_buf(),
        pictures: finished.pictures,
        details,
        lines: finished.lines,
    };
    output::write_json(&dir.join("summary.json"), &summary)?;
    Ok(Outcome::Finished(summary))
}

/// `evojit view DIR [--at X]` (it draws into `dir`: checked writable first).
pub fn view(registry: &Registry, dir: &Path, at: Option<f64>) -> error::Result<Report> {
    let setup = registry.read_header(dir)?;
    output::writable(dir)?;
    setup.view(dir, at).map_err(|e| unfinished(dir, e))
}

/// `evojit plot DIR` (checked writable first: a read-only folder is the user's to fix).
pub fn plot(registry: &Registry, dir: &Path) -> error::Result<Vec<PathBuf>> {
    let setup = registry.read_header(dir)?;
    output::writable(dir)?;
    setup.plot(dir).map_err(|e| unfinished(dir, e))
}

/// A user error of `view` or `plot` in a run that has not finished (no `summary.json`) is
/// most likely a file only the end of the run writes: say so, and how to get it.
fn unfinished(dir: &Path, e: Error) -> Error {
    match e {
        Error::User(m) if !dir.join("summary.json").exists() && !m.contains("finished") => {
            Error::User(format!(
                "{m} (the run has not finished: `evojit resume {}` completes it)",
                dir.display()
            ))
        }
        other => other,
    }
}
