//! The experiment subcommands (`run`, `resume`, `view`, `plot`, `batch`) and the no-argument
//! demo: argument handling and reports; the work is in [`lifecycle`](super::lifecycle).

use std::path::PathBuf;

use crate::cli::{BatchArgs, PlotArgs, ResumeArgs, RunArgs, ViewArgs};
use crate::error::{CliError, CliResult};

use super::config::{ExperimentConfig, MEMORY_TOML};
use super::lifecycle::{self, Outcome, RunOptions, Summary};

/// Exit status after a checkpointed interruption (as a shell reports SIGINT).
pub const INTERRUPTED_EXIT: u8 = 130;

fn report(outcome: Outcome, json: bool) -> CliResult<()> {
    match outcome {
        Outcome::Finished(s) => {
            if json {
                println!("{}", serde_json::to_string(&s).map_err(anyhow::Error::from)?);
            } else {
                print_summary(&s);
            }
            Ok(())
        }
        Outcome::Interrupted(_) => Err(CliError::Interrupted),
    }
}

fn print_summary(s: &Summary) {
    println!(
        "{} seed {}: {:.2} simulated minutes in {:.2} s wall",
        s.experiment, s.seed, s.sim_minutes, s.wall_seconds
    );
    println!("strategy (last minute): {}", s.strategy);
    match s.time_to_avoidance_min {
        Some(t) => println!("obstacle avoidance emerged at {t:.2} simulated minutes"),
        None => {
            println!("obstacle avoidance did not emerge (no collision-free minute at speed)");
            if s.experiment == super::config::MEMORY {
                println!(
                    "(why this reproduction falls short of the paper: docs/khepera-memory.md)"
                );
            }
        }
    }
    println!(
        "collisions: {} in all, {:.1} per minute over the last minute",
        s.collisions, s.collisions_per_min_last
    );
    println!("model: {}", s.model.display());
    for p in &s.pictures {
        println!("picture: {}", p.display());
    }
    println!("results: {}", s.results.display());
}

pub fn run(args: &RunArgs) -> CliResult<()> {
    let mut config = ExperimentConfig::load(&args.experiment)?;
    if let Some(seed) = args.seed {
        config.run_mut().seed = seed;
    }
    let opts = RunOptions {
        out: args.out.clone(),
        json: args.json,
        quiet: false,
        interrupt_at_min: args.interrupt_at,
    };
    report(lifecycle::launch(config, &opts)?, args.json)
}

pub fn resume(args: &ResumeArgs) -> CliResult<()> {
    let opts = RunOptions {
        out: None,
        json: args.json,
        quiet: false,
        interrupt_at_min: args.interrupt_at,
    };
    report(lifecycle::resume(&args.dir, &opts)?, args.json)
}

pub fn view(args: &ViewArgs) -> CliResult<()> {
    let v = super::view::view(&args.dir, args.at)?;
    if args.json {
        println!("{}", serde_json::to_string(&v).map_err(anyhow::Error::from)?);
    } else {
        println!(
            "replayed {}: {} , {:.1} collisions/min",
            v.model.display(),
            v.strategy,
            v.collisions_per_min
        );
        println!("picture: {}", v.picture.display());
    }
    Ok(())
}

pub fn plot(args: &PlotArgs) -> CliResult<()> {
    for p in lifecycle::plot(&args.dir)? {
        println!("{}", p.display());
    }
    Ok(())
}

pub fn batch(args: &BatchArgs) -> CliResult<()> {
    let stem =
        args.experiment.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let out =
        args.out.clone().unwrap_or_else(|| PathBuf::from("results").join(format!("batch-{stem}")));
    super::batch::batch(&args.experiment, &args.seeds, &out, args.json)
}

/// Simulated minutes of the no-argument demo.
pub const DEMO_MINUTES: f64 = 3.0;

/// `evojit` with no arguments: the memory-based experiment, accelerated, a few minutes.
pub fn demo() -> CliResult<()> {
    let mut config = ExperimentConfig::parse(MEMORY_TOML, "khepera-memory.toml (embedded)")?;
    config.run_mut().duration_min = DEMO_MINUTES;
    println!(
        "evojit: Nordin & Banzhaf's memory-based Khepera experiment, {DEMO_MINUTES} simulated minutes (accelerated)\n\
         (see `evojit --help`; `evojit run robots/experiments/khepera-memory.toml` for the full run)"
    );
    report(lifecycle::launch(config, &RunOptions::default())?, false)
}
