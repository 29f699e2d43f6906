//! `evojit run | resume | view | plot | batch`: flags and printing over the library's
//! experiment lifecycle.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use clap::Args;
use evojit_robots::error::{self, Error};
use evojit_robots::families;
use evojit_robots::lifecycle::{self, Outcome, Progress, RunOptions, Summary};

use crate::{Out, progress};

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// The experiment file (its `experiment` key picks the family).
    pub experiment: PathBuf,
    /// Overrides the file's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Results folder (default: results/<experiment>-seed<N>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout at the end instead of the report.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Act as if Ctrl-C were pressed once the run reaches this point, in its progress unit
    /// (simulated minutes for the Khepera experiments): checkpoint, then exit 130.
    #[arg(long, value_parser = crate::parse_positive)]
    pub interrupt_at: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct ResumeArgs {
    /// A results folder with a checkpoint.json.
    pub dir: PathBuf,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Act as if Ctrl-C were pressed at this point (progress unit of the experiment).
    #[arg(long, value_parser = crate::parse_positive)]
    pub interrupt_at: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    pub dir: PathBuf,
    /// Replay the snapshot saved at this point (Khepera: simulated minute; default: the
    /// final model; s-bot: `-g N`, the elite of generation N or the next logged one).
    #[arg(long, short = 'g', value_parser = crate::parse_non_negative)]
    pub at: Option<f64>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug, Clone)]
pub struct PlotArgs {
    pub dir: PathBuf,
}

#[derive(Args, Debug, Clone)]
pub struct BatchArgs {
    pub experiment: PathBuf,
    /// Seeds: A..B (inclusive) or a comma list.
    #[arg(long, default_value = "1..10", value_parser = lifecycle::parse_seeds)]
    pub seeds: std::vec::Vec<u64>,
    /// Folder for the runs (default: results/batch-<experiment>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

fn options(
    out: Option<PathBuf>,
    interrupt: &Arc<AtomicBool>,
    interrupt_at: Option<f64>,
    json: bool,
) -> RunOptions {
    RunOptions {
        out,
        interrupt: Some(interrupt.clone()),
        interrupt_at,
        progress: progress::bar(json).map(|b| b as Arc<dyn Progress>),
    }
}

fn report(outcome: Outcome, json: bool, out: &mut Out) -> error::Result<()> {
    match outcome {
        Outcome::Finished(s) => {
            if json {
                out.line(&serde_json::to_string(&s)?)?;
            } else {
                print_summary(&s, out)?;
            }
            Ok(())
        }
        Outcome::Interrupted { dir, progress, unit } => {
            eprintln!(
                "interrupted at {progress:.2} {unit}; checkpoint written to {}\nresume with: evojit resume {}",
                dir.join("checkpoint.json").display(),
                dir.display()
            );
            Err(Error::Interrupted)
        }
    }
}

fn print_summary(s: &Summary, out: &mut Out) -> error::Result<()> {
    for line in &s.lines {
        out.line(line)?;
    }
    out.line(&format!("wall time: {:.2} s", s.wall_seconds))?;
    for p in &s.pictures {
        out.line(&format!("picture: {}", p.display()))?;
    }
    out.line(&format!("results: {}", s.results.display()))
}

pub fn run(args: &RunArgs, interrupt: &Arc<AtomicBool>, out: &mut Out) -> error::Result<()> {
    let mut setup = families::registry().load(&args.experiment)?;
    if let Some(seed) = args.seed {
        setup.set_seed(seed);
    }
    let opts = options(args.out.clone(), interrupt, args.interrupt_at, args.json);
    report(lifecycle::launch(setup.as_ref(), &opts)?, args.json, out)
}

pub fn resume(args: &ResumeArgs, interrupt: &Arc<AtomicBool>, out: &mut Out) -> error::Result<()> {
    let opts = options(None, interrupt, args.interrupt_at, args.json);
    report(lifecycle::resume(&families::registry(), &args.dir, &opts)?, args.json, out)
}

pub fn view(args: &ViewArgs, out: &mut Out) -> error::Result<()> {
    let r = lifecycle::view(&families::registry(), &args.dir, args.at)?;
    if args.json {
        return out.line(&serde_json::to_string(&r.json)?);
    }
    for line in &r.lines {
        out.line(line)?;
    }
    Ok(())
}

pub fn plot(args: &PlotArgs, out: &mut Out) -> error::Result<()> {
    for p in lifecycle::plot(&families::registry(), &args.dir)? {
        out.line(&p.display().to_string())?;
    }
    Ok(())
}

pub fn batch(args: &BatchArgs, interrupt: &Arc<AtomicBool>, out: &mut Out) -> error::Result<()> {
    let setup = families::registry().load(&args.experiment)?;
    let stem =
        args.experiment.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let dir =
        args.out.clone().unwrap_or_else(|| PathBuf::from("results").join(format!("batch-{stem}")));
    let opts = options(None, interrupt, None, true);
    let json = args.json;
    let mut each = |s: &Summary| {
        if !json {
            let first = s.lines.get(1).cloned().unwrap_or_default();
            eprintln!("seed {}: {first}, {:.1} wall s", s.seed, s.wall_seconds);
        }
    };
    let b = match lifecycle::batch(setup.as_ref(), &args.seeds, &dir, &opts, &mut each) {
        Err(Error::Interrupted) => {
            eprintln!(
                "batch interrupted (checkpoint written); finished runs are in {}\n\
                 continue with the same command: evojit batch {} --seeds ... --out {}",
                dir.display(),
                args.experiment.display(),
                dir.display()
            );
            return Err(Error::Interrupted);
        }
        other => other?,
    };
    if json {
        return out.line(&serde_json::to_string(&b.report.json)?);
    }
    out.line(&format!("{} ({})", args.experiment.display(), setup.key()))?;
    for line in &b.report.lines {
        out.line(line)?;
    }
    Ok(())
}
