//! Command-line definition and dispatch. Each subcommand's work lives in its own module; this
//! file only parses flags, sets up the thread pool and turns errors into exit codes.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use evojit_engine::{BackendKind, Kind, Metric};

use crate::error::{CliError, CliResult};

#[derive(Parser, Debug)]
#[command(
    name = "evojit",
    version,
    about = "JIT-compiling linear GP and evolutionary robotics",
    long_about = "JIT-compiling linear genetic programming and evolutionary robotics.\n\n\
                  Without a subcommand, runs the memory-based Khepera experiment (Nordin & Banzhaf)\n\
                  for a few simulated minutes and shows the strategy it found.\n\
                  `evojit regress --problem koza-1` is the symbolic-regression example."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Symbolic regression on a built-in problem or a CSV file.
    Regress(RegressArgs),
    /// List the built-in symbolic-regression problems.
    List,
    /// Measure interpreter and JIT throughput, compile cost, break-even and thread scaling.
    Bench(crate::bench::BenchArgs),
    /// Apply a saved model to a CSV file: one prediction per row on stdout.
    Eval(EvalArgs),
    /// Launch an experiment from its file (robots/experiments/*.toml).
    Run(RunArgs),
    /// Continue an interrupted or killed experiment from its last checkpoint.
    Resume(ResumeArgs),
    /// Replay a saved controller or world model in the simulator and draw its trajectory.
    View(ViewArgs),
    /// Redraw the plots of a results folder.
    Plot(PlotArgs),
    /// Run an experiment over several seeds and print the seed's Table 3 beside ours.
    Batch(BatchArgs),
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// The experiment file.
    pub experiment: PathBuf,
    /// Overrides run.seed.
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
    /// Act as if Ctrl-C were pressed at this simulated minute (checkpoint, then exit 130).
    #[arg(long, value_parser = parse_seconds)]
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
    /// Act as if Ctrl-C were pressed at this simulated minute.
    #[arg(long, value_parser = parse_seconds)]
    pub interrupt_at: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    pub dir: PathBuf,
    /// Replay the model saved at this simulated minute (default: the final one).
    #[arg(long, value_parser = parse_seconds)]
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
    #[arg(long, default_value = "1..10", value_parser = crate::khepera::batch::parse_seeds)]
    pub seeds: std::vec::Vec<u64>,
    /// Folder for the runs (default: results/batch-<experiment>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

#[derive(Args, Debug, Clone)]
pub struct RegressArgs {
    /// A built-in problem (see `evojit list`).
    #[arg(long, conflicts_with = "data", required_unless_present = "data")]
    pub problem: Option<String>,
    /// Resample a built-in problem's uniform training set with this many rows.
    #[arg(long, requires = "problem", value_parser = clap::value_parser!(u64).range(1..=50_000_000))]
    pub train_rows: Option<u64>,
    /// Training data: a CSV file with a header row.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Name of the target column in --data.
    #[arg(long, requires = "data")]
    pub target: Option<String>,
    /// Test data (same columns as --data).
    #[arg(long, requires = "data")]
    pub test: Option<PathBuf>,
    /// Register machine: i32 (the paper's) or f32. Default: i32 for integer problems, else f32.
    #[arg(long, value_parser = parse_kind)]
    pub machine: Option<Kind>,
    /// Evaluation backend.
    #[arg(long, default_value = "auto", value_parser = parse_backend)]
    pub backend: BackendKind,
    /// Random seed: the same seed gives the same run, whatever the thread count.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Population size.
    #[arg(long, value_parser = clap::value_parser!(u64).range(4..=10_000_000))]
    pub population: Option<u64>,
    /// Stop after this many generation equivalents (population-many evaluations each).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub generations: Option<u64>,
    /// Stop after this many program evaluations.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub evaluations: Option<u64>,
    /// Stop after this many seconds of wall time.
    #[arg(long, value_parser = parse_seconds)]
    pub time_limit: Option<f64>,
    /// Maximum program length in instructions (1..=1024).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub max_len: Option<u64>,
    /// Error measure: sae (sum of absolute errors) or mse. Default: sae on i32, mse on f32.
    #[arg(long, value_parser = parse_metric)]
    pub metric: Option<Metric>,
    /// Stop when the training R² reaches this (float machine; the i32 machine stops at zero
    /// error).
    #[arg(long, default_value_t = crate::regress::TARGET_R2, value_parser = parse_r2)]
    pub target_r2: f64,
    /// Turn off linear scaling (on by default for f32 with mse).
    #[arg(long)]
    pub no_scaling: bool,
    /// Function set, comma separated (e.g. add,sub,mul,div,sin,cos).
    #[arg(long, value_delimiter = ',')]
    pub ops: Option<Vec<String>>,
    /// Results folder (model.json, log.ndjson, header.json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout at the end instead of the report.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// A model file written by `evojit regress`.
    pub model: PathBuf,
    /// A CSV file with a header row holding (at least) the model's input columns.
    pub data: PathBuf,
    /// Evaluation backend.
    #[arg(long, default_value = "interp", value_parser = parse_backend)]
    pub backend: BackendKind,
}

fn parse_kind(s: &str) -> Result<Kind, String> {
    s.parse()
}

fn parse_backend(s: &str) -> Result<BackendKind, String> {
    s.parse()
}

fn parse_metric(s: &str) -> Result<Metric, String> {
    s.parse()
}

fn parse_r2(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v <= 1.0 => Ok(v),
        _ => Err(format!("'{s}' is not an R² target (a number up to 1)")),
    }
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number of seconds")),
    }
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // `evojit ... | head` closing the pipe is not an error.
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        // The run already said where its checkpoint is and how to resume.
        Err(CliError::Interrupted) => ExitCode::from(CliError::Interrupted.exit_code()),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn dispatch(cli: Cli) -> CliResult<()> {
    match cli.command {
        None => crate::khepera::cli::demo(),
        Some(Command::Regress(args)) => {
            init_threads(args.threads)?;
            crate::regress::run(&args)
        }
        Some(Command::List) => crate::regress::list(),
        Some(Command::Bench(args)) => crate::bench::run(&args),
        Some(Command::Eval(args)) => crate::regress::eval(&args),
        Some(Command::Run(args)) => {
            init_threads(args.threads)?;
            crate::khepera::cli::run(&args)
        }
        Some(Command::Resume(args)) => {
            init_threads(args.threads)?;
            crate::khepera::cli::resume(&args)
        }
        Some(Command::View(args)) => crate::khepera::cli::view(&args),
        Some(Command::Plot(args)) => crate::khepera::cli::plot(&args),
        Some(Command::Batch(args)) => {
            init_threads(args.threads)?;
            crate::khepera::cli::batch(&args)
        }
    }
}

/// Sizes rayon's global pool. Results never depend on it; only speed does.
pub fn init_threads(threads: Option<u16>) -> CliResult<()> {
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
            .map_err(|e| CliError::Internal(anyhow::anyhow!("cannot start {n} threads: {e}")))?;
    }
    Ok(())
}
