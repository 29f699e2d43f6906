//! The `evojit` command-line tool: flags, printing, progress bars, Ctrl-C and exit codes over
//! the `evojit_robots` and `evojit_engine` libraries. Exit codes: 0 success, 2 a user error
//! (bad file, flag or value), 130 interrupted (after writing a checkpoint), 1 otherwise.
//!
//! One module per subcommand group: [`regress`] (`regress`, `list`, `eval`, the no-argument
//! demo), [`experiment`] (`run`, `resume`, `view`, `plot`, `batch`), [`bench`].

#![forbid(unsafe_code)]

mod bench;
mod experiment;
mod progress;
mod regress;

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand};
use evojit_engine::BackendKind;
use evojit_robots::error::{self, Error};

#[derive(Parser, Debug)]
#[command(
    name = "evojit",
    version,
    about = "JIT-compiling linear GP and evolutionary robotics",
    long_about = "JIT-compiling linear genetic programming and evolutionary robotics.\n\n\
                  Without a subcommand, runs a short symbolic regression (koza-1) with the JIT\n\
                  and writes its results folder and a picture of the fit.\n\n\
                  Symbolic regression: `evojit list`, `evojit regress --problem NAME` or\n\
                  `--data FILE.csv --target COLUMN`, `evojit eval MODEL DATA`.\n\
                  Experiments: `evojit run robots/experiments/sbot-light.toml` (every file of\n\
                  robots/experiments/), then `resume`, `view`, `plot` on its results folder;\n\
                  `evojit batch FILE --seeds 1..10` for the table over seeds."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Symbolic regression on a built-in problem or a CSV file.
    Regress(Box<regress::RegressArgs>),
    /// List the built-in symbolic-regression problems.
    List,
    /// Measure interpreter and JIT throughput, compile cost, break-even and thread scaling.
    Bench(bench::BenchArgs),
    /// Apply a saved model to a CSV file: one prediction per row on stdout.
    Eval(regress::EvalArgs),
    /// Launch an experiment from its file (robots/experiments/*.toml); its `experiment` key
    /// picks the family.
    Run(experiment::RunArgs),
    /// Continue an interrupted or killed experiment from its last checkpoint.
    Resume(experiment::ResumeArgs),
    /// Replay what a results folder saved (a controller or world model) and draw it.
    View(experiment::ViewArgs),
    /// Redraw the pictures of a results folder.
    Plot(experiment::PlotArgs),
    /// Run an experiment over several seeds and print the table beside the paper's.
    Batch(experiment::BatchArgs),
}

/// Lines on stdout.
pub struct Out(std::io::StdoutLock<'static>);

impl Out {
    pub fn line(&mut self, text: &str) -> error::Result<()> {
        writeln!(self.0, "{text}")?;
        Ok(())
    }
}

pub fn parse_backend(s: &str) -> Result<BackendKind, String> {
    s.parse()
}

pub fn parse_non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a non-negative number")),
    }
}

pub fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C sets the flag; experiments finish their current record, checkpoint and return.
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // Without a handler Ctrl-C still ends the process, only without a checkpoint.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let mut out = Out(std::io::stdout().lock());
    let result = dispatch(cli, &interrupt, &mut out);
    let _ = out.0.flush();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // `evojit ... | head` closing the pipe is not an error.
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        // The run already said where its checkpoint is and how to resume.
        Err(Error::Interrupted) => ExitCode::from(130),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(match e {
                Error::User(_) => 2,
                _ => 1,
            })
        }
    }
}

fn dispatch(cli: Cli, interrupt: &Arc<AtomicBool>, out: &mut Out) -> error::Result<()> {
    match cli.command {
        None => regress::demo(interrupt, out),
        Some(Command::Regress(args)) => {
            init_threads(args.threads)?;
            regress::run(&args, interrupt, out)
        }
        Some(Command::List) => regress::list(out),
        Some(Command::Bench(args)) => bench::run(&args, out),
        Some(Command::Eval(args)) => regress::eval(&args, out),
        Some(Command::Run(args)) => {
            init_threads(args.threads)?;
            experiment::run(&args, interrupt, out)
        }
        Some(Command::Resume(args)) => {
            init_threads(args.threads)?;
            experiment::resume(&args, interrupt, out)
        }
        Some(Command::View(args)) => experiment::view(&args, out),
        Some(Command::Plot(args)) => experiment::plot(&args, out),
        Some(Command::Batch(args)) => {
            init_threads(args.threads)?;
            experiment::batch(&args, interrupt, out)
        }
    }
}

/// Sizes rayon's global pool. Results never depend on it; only speed does.
fn init_threads(threads: Option<u16>) -> error::Result<()> {
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
            .map_err(|e| Error::Internal(anyhow::anyhow!("cannot start {n} threads: {e}")))?;
    }
    Ok(())
}
