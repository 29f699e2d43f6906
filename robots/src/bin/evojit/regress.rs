//! `evojit regress | list | eval` and the no-argument demo: flags and printing over
//! `evojit_engine::regress` (the driver) and `evojit_robots::regress` (the results folder).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use clap::Args;
use evojit_engine::regress::{ProblemSource, RegressOptions, Representation, Stop, TARGET_R2};
use evojit_engine::{BackendKind, Kind, Metric, data};
use evojit_robots::error::{self, Error};
use evojit_robots::lifecycle::Progress;
use evojit_robots::regress::{self, RegressRun};

use crate::{Out, parse_backend, parse_positive, progress};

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
    /// Genome: linear (register-machine programs) or tree (expression trees, generational
    /// Operon-like defaults: population 1000, at most 50 nodes, depth 10; docs/trees.md).
    /// Default, chosen on the Feynman benchmark (docs/feynman.md): tree for real-valued data;
    /// linear for integer data (the i32 machine solves it exactly), with --machine i32, or
    /// with a linear-only flag (--max-len, --batch).
    #[arg(long, value_parser = parse_representation)]
    pub representation: Option<Representation>,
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
    #[arg(long, value_parser = parse_positive)]
    pub time_limit: Option<f64>,
    /// Disjoint steady-state tournaments scored together: 1 is Nordin's sequential
    /// algorithm; default: automatic (population / 8, at most 512), for throughput.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub batch: Option<u64>,
    /// Maximum program length in instructions (1..=1024).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub max_len: Option<u64>,
    /// Trees: most nodes per tree (1..=4096; default 50).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
    pub max_size: Option<u64>,
    /// Trees: largest depth, the root at depth 0 (0..=256; default 10).
    #[arg(long, value_parser = clap::value_parser!(u64).range(0..=256))]
    pub max_depth: Option<u64>,
    /// Error measure: sae (sum of absolute errors) or mse. Default: sae on i32, mse on f32.
    #[arg(long, value_parser = parse_metric)]
    pub metric: Option<Metric>,
    /// Stop when the training R² reaches this (float machine; the i32 machine stops at zero
    /// error).
    #[arg(long, default_value_t = TARGET_R2, value_parser = parse_r2)]
    pub target_r2: f64,
    /// Turn off linear scaling (on by default for f32 with mse).
    #[arg(long)]
    pub no_scaling: bool,
    /// Trees: Levenberg-Marquardt steps on each optimised tree's coefficients (0..=1000;
    /// 0 turns constant optimisation off: table constants; default 10).
    #[arg(long)]
    pub optimize_iterations: Option<u64>,
    /// Trees: probability that a new tree's coefficients are optimised (0..=1; default 0.1).
    #[arg(long)]
    pub optimize_probability: Option<f64>,
    /// Trees: training rows the optimiser fits, evenly spread (0: all; default 250).
    #[arg(long)]
    pub optimize_rows: Option<u64>,
    /// Trees: training rows the search scores trees on, evenly spread (0: all; default 2000);
    /// the target R², the front and the model are judged on all training rows.
    #[arg(long)]
    pub score_rows: Option<u64>,
    /// Trees: the next generation is the best members and children together (Operon's
    /// keep-best reinsertion): true or false (default true).
    #[arg(long)]
    pub keep_best: Option<bool>,
    /// Trees, with keep-best: distinct trees first, copies only to fill the population:
    /// true or false (default false).
    #[arg(long)]
    pub distinct: Option<bool>,
    /// Trees: the model is the smallest tree of the error/size front within this fraction of
    /// the target's variance of the best training error (i.e. of its R²; 0..=1; default
    /// 1e-4; `--json` lists the front).
    #[arg(long)]
    pub front_tolerance: Option<f64>,
    /// Trees: parsimony pressure per node, a fraction of the target's variance added to the
    /// error that selection ranks by (0..=1; default 0: off).
    #[arg(long)]
    pub parsimony: Option<f64>,
    /// Function set, comma separated (e.g. add,sub,mul,div,sin,cos).
    #[arg(long, value_delimiter = ',')]
    pub ops: Option<Vec<String>>,
    /// Results folder (model.json, fit.svg, log.ndjson, header.json).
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

fn parse_representation(s: &str) -> Result<Representation, String> {
    s.parse()
}

fn parse_kind(s: &str) -> Result<Kind, String> {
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

impl RegressArgs {
    fn source(&self) -> error::Result<ProblemSource> {
        if let Some(name) = &self.problem {
            return Ok(ProblemSource::Builtin {
                name: name.clone(),
                train_rows: self.train_rows.map(|r| r as usize),
            });
        }
        let train =
            self.data.clone().ok_or_else(|| Error::user("give --problem NAME or --data FILE"))?;
        let target = self
            .target
            .clone()
            .ok_or_else(|| Error::user("--data needs --target COLUMN (the column to predict)"))?;
        Ok(ProblemSource::Csv { train, target, test: self.test.clone() })
    }

    /// The representation asked for, or the default for this data (see `--representation`).
    fn representation(&self) -> Representation {
        if let Some(r) = self.representation {
            return r;
        }
        let linear_only =
            self.machine == Some(Kind::I32) || self.max_len.is_some() || self.batch.is_some();
        // Only built-in problems are integer data (CSV files load as real-valued).
        let integer_data =
            self.problem.as_deref().is_some_and(|n| data::find(n).is_ok_and(|p| p.integer));
        if linear_only || integer_data { Representation::Linear } else { Representation::Tree }
    }

    fn options(&self) -> RegressOptions {
        RegressOptions {
            representation: self.representation(),
            machine: self.machine,
            ops: self.ops.clone(),
            metric: self.metric,
            scaling: !self.no_scaling,
            population: self.population.map(|p| p as usize),
            max_len: self.max_len.map(|m| m as usize),
            max_size: self.max_size.map(|m| m as usize),
            max_depth: self.max_depth.map(|m| m as usize),
            batch: self.batch.map(|b| b as usize),
            backend: self.backend,
            seed: self.seed,
            generations: self.generations,
            evaluations: self.evaluations,
            time_limit: self.time_limit,
            target_r2: self.target_r2,
            optimize_iterations: self.optimize_iterations.map(|v| v as usize),
            optimize_probability: self.optimize_probability,
            optimize_rows: self.optimize_rows.map(|v| v as usize),
            score_rows: self.score_rows.map(|v| v as usize),
            keep_best: self.keep_best,
            distinct: self.distinct,
            front_tolerance: self.front_tolerance,
            parsimony: self.parsimony,
        }
    }
}

fn execute(
    source: &ProblemSource,
    options: &RegressOptions,
    out_dir: Option<&std::path::Path>,
    interrupt: &Arc<AtomicBool>,
    quiet: bool,
) -> error::Result<RegressRun> {
    let bar = progress::bar(quiet);
    let progress = bar.as_ref().map(|b| b.as_ref() as &dyn Progress);
    regress::run(source, options, out_dir, Some(interrupt), progress)
}

/// `evojit regress`.
pub fn run(args: &RegressArgs, interrupt: &Arc<AtomicBool>, out: &mut Out) -> error::Result<()> {
    let run = execute(&args.source()?, &args.options(), args.out.as_deref(), interrupt, args.json)?;
    if args.json {
        out.line(&serde_json::to_string(&run)?)?;
    } else {
        print_report(&run, out)?;
    }
    if run.result.stop == Stop::Interrupted {
        eprintln!("interrupted; the best model so far is in {}", run.model.display());
        return Err(Error::Interrupted);
    }
    Ok(())
}

/// The no-argument demo's problem: Koza's quartic x⁴+x³+x²+x, its uniform training set
/// resampled to [`DEMO_ROWS`] points so that the automatic backend compiles (on the
/// problem's own 20 points interpreting is cheaper than compiling, and `auto` interprets).
pub const DEMO_PROBLEM: &str = "koza-1";
pub const DEMO_ROWS: usize = 1000;
/// The demo's success criterion: training R² at least this.
pub const DEMO_R2: f64 = 0.999;
/// The demo's budget, far above what it needs: it stops as soon as R² reaches [`DEMO_R2`].
pub const DEMO_GENERATIONS: u64 = 100;
pub const DEMO_SECONDS: f64 = 50.0;

/// `evojit` without arguments: a short symbolic-regression run that shows the JIT working.
pub fn demo(interrupt: &Arc<AtomicBool>, out: &mut Out) -> error::Result<()> {
    let problem = data::find(DEMO_PROBLEM).map_err(Error::user)?;
    out.line(&format!(
        "evojit: symbolic regression of {DEMO_PROBLEM} (y = {}, {DEMO_ROWS} points) with linear GP, JIT-compiled",
        problem.formula
    ))?;
    let options = RegressOptions {
        backend: BackendKind::Auto,
        generations: Some(DEMO_GENERATIONS),
        time_limit: Some(DEMO_SECONDS),
        target_r2: DEMO_R2,
        ..RegressOptions::default()
    };
    let source = ProblemSource::Builtin { name: DEMO_PROBLEM.into(), train_rows: Some(DEMO_ROWS) };
    let run = execute(&source, &options, None, interrupt, false)?;
    let r = &run.result;
    let ok = r.r2_train.is_some_and(|v| v >= DEMO_R2);
    out.line(&format!(
        "{}: training R² {} (test R² {}) after {} generations, {:.2} s",
        if ok { "success" } else { "no success" },
        fmt_r2(r.r2_train),
        fmt_r2(r.r2_test),
        r.generations,
        r.seconds
    ))?;
    if let Some(e) = &r.expression {
        out.line(&format!("formula found: {e}"))?;
    }
    if let Some(s) = &run.simplified {
        out.line(&format!("simplified: {s}"))?;
    }
    out.line(&format!(
        "{} evaluations, {:.0} evaluations/s, backend {} ({} programs compiled, {} interpreted)",
        r.evaluations, r.evaluations_per_second, r.backend, r.compiled, r.interpreted
    ))?;
    out.line(&format!("results: {}", run.results.display()))?;
    out.line(&format!("picture: {}", run.picture.display()))?;
    out.line(
        "next: `evojit --help`; `evojit list` and `evojit regress --problem NAME`; \
         a robot experiment: `evojit run robots/experiments/sbot-light.toml` \
         (the others: robots/experiments/)",
    )?;
    if r.stop == Stop::Interrupted {
        return Err(Error::Interrupted);
    }
    if !ok {
        return Err(Error::Internal(anyhow::anyhow!(
            "the demo did not reach R² {DEMO_R2} on {DEMO_PROBLEM}"
        )));
    }
    Ok(())
}

fn fmt_r2(r: Option<f64>) -> String {
    r.map_or("n/a".into(), |r| format!("{r:.6}"))
}

fn print_report(run: &RegressRun, w: &mut Out) -> error::Result<()> {
    let r = &run.result;
    w.line(&format!(
        "problem      {} (seed {}, {} representation, {} machine, {} backend)",
        r.problem, r.seed, r.representation, r.machine, r.backend
    ))?;
    w.line(&format!(
        "result       {} after {} generations, {} evaluations, {:.2} s ({:.0} evaluations/s)",
        if r.solved { "solved" } else { "budget reached" },
        r.generations,
        r.evaluations,
        r.seconds,
        r.evaluations_per_second
    ))?;
    w.line(&format!(
        "error        {:.6e}   R² train {}   R² test {}",
        r.error,
        fmt_r2(r.r2_train),
        fmt_r2(r.r2_test)
    ))?;
    let tree = r.representation == Representation::Tree.name();
    if tree {
        w.line(&format!("size         {} nodes", r.length))?;
    } else {
        w.line(&format!(
            "length       {} instructions, {} effective",
            r.length, r.effective_length
        ))?;
    }
    w.line(&format!(
        "backend      {} programs interpreted, {} compiled",
        r.interpreted, r.compiled
    ))?;
    w.line(if tree { "tree (prefix s-expression):" } else { "program (effective instructions):" })?;
    for line in r.program.lines() {
        w.line(&format!("    {line}"))?;
    }
    if let Some(e) = &r.expression {
        w.line(&format!("expression   {e}"))?;
    }
    if let Some(s) = &run.simplified {
        w.line(&format!("simplified   {s}"))?;
    }
    w.line(&format!("model        {}", run.model.display()))?;
    w.line(&format!("picture      {}", run.picture.display()))
}

/// `evojit list`.
pub fn list(w: &mut Out) -> error::Result<()> {
    let rows = data::describe();
    let width = rows.iter().map(|r| r.name.len()).max().unwrap_or(4);
    w.line(&format!("{:width$}  {:7}  {:>6}  {:>6}  formula", "name", "machine", "train", "test"))?;
    for r in rows {
        w.line(&format!(
            "{:width$}  {:7}  {:>6}  {:>6}  {}",
            r.name,
            if r.integer { "i32" } else { "f32" },
            r.train_rows,
            r.test_rows,
            r.formula
        ))?;
    }
    Ok(())
}

/// `evojit eval MODEL DATA`: one prediction per row, as CSV on stdout.
pub fn eval(args: &EvalArgs, w: &mut Out) -> error::Result<()> {
    let (name, predictions) = regress::predict(&args.model, &args.data, args.backend)?;
    w.line(&name)?;
    for p in predictions {
        w.line(&p.to_string())?;
    }
    Ok(())
}
