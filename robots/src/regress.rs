//! `evojit regress`, `evojit list`, `evojit eval`: symbolic regression from the command line.
//!
//! A run is described by a [`RegressConfig`] (built from the flags, echoed into the results
//! header), evolved with the engine's steady-state linear GP on the chosen backend, and ends
//! with a saved model, a per-generation NDJSON log and a report (or one JSON object).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use evojit_engine::data::{self, Dataset};
use evojit_engine::disasm;
use evojit_engine::evolve::{Evolution, GpParams, StepReport};
use evojit_engine::machine::ConstantTable;
use evojit_engine::model::Model;
use evojit_engine::objective::Regression;
use evojit_engine::{
    BackendKind, Cases, Evaluator, FitnessSpec, Kind, MachineSpec, Metric, Op, Program,
};
use serde::Serialize;

use crate::backend::MachineValue;
use crate::cli::{EvalArgs, RegressArgs};
use crate::error::{CliError, CliResult, UserErr};
use crate::output;

/// Default: training stops when R² reaches this (float machine) or the error is zero (i32).
pub const TARGET_R2: f64 = 0.9999;
/// Generation budget when neither --generations, --evaluations nor --time-limit is given.
pub const DEFAULT_GENERATIONS: u64 = 200;
/// Default population of a regression run.
pub const DEFAULT_POPULATION: usize = 2000;
/// The float machine's default function set.
pub const DEFAULT_FLOAT_OPS: [Op; 4] = [Op::Add, Op::Sub, Op::Mul, Op::Aq];
/// Constant-table size and range of the float machine.
pub const CONSTANTS: usize = 64;
pub const CONSTANT_RANGE: f32 = 10.0;

/// Everything that defines a regression run; written into `header.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RegressConfig {
    pub problem: String,
    pub train_source: String,
    pub test_source: Option<String>,
    pub machine: MachineSpec,
    pub fitness: FitnessSpec,
    pub gp: GpParams,
    pub backend: BackendKind,
    pub seed: u64,
    pub generations: Option<u64>,
    pub evaluations: Option<u64>,
    pub time_limit: Option<f64>,
    pub target_r2: f64,
    pub train_rows: usize,
    pub test_rows: usize,
}

/// The final result of a run (`--json` prints exactly this).
#[derive(Clone, Debug, Serialize)]
pub struct RegressResult {
    pub problem: String,
    pub seed: u64,
    pub machine: &'static str,
    pub backend: &'static str,
    pub r2_train: Option<f64>,
    pub r2_test: Option<f64>,
    /// Training error of the best program under the run's fitness.
    pub error: f64,
    pub solved: bool,
    pub generations: u64,
    pub evaluations: u64,
    pub seconds: f64,
    pub length: usize,
    pub effective_length: usize,
    pub program: String,
    pub expression: Option<String>,
    pub model: PathBuf,
    pub results: PathBuf,
    pub interpreted: u64,
    pub compiled: u64,
}

/// The data of a run, loaded and described.
struct Problem {
    name: String,
    train: Dataset,
    test: Option<Dataset>,
    train_source: String,
    test_source: Option<String>,
}

fn load_problem(args: &RegressArgs) -> CliResult<Problem> {
    if let Some(name) = &args.problem {
        let mut problem = data::find(name).user_err()?.clone();
        if let Some(rows) = args.train_rows {
            problem.train = problem.train.with_rows(rows as usize).ok_or_else(|| {
                CliError::user(format!(
                    "--train-rows: {name} trains on the grid {}, only U[...] sets can be resampled",
                    problem.train
                ))
            })?;
        }
        let (train, test) = problem.generate(args.seed).user_err()?;
        return Ok(Problem {
            name: problem.name.clone(),
            train,
            test: Some(test),
            train_source: format!("built-in {} train {}", problem.name, problem.train),
            test_source: Some(format!("built-in {} test {}", problem.name, problem.test)),
        });
    }
    let path =
        args.data.as_ref().ok_or_else(|| CliError::user("give --problem NAME or --data FILE"))?;
    let target = args
        .target
        .as_deref()
        .ok_or_else(|| CliError::user("--data needs --target COLUMN (the column to predict)"))?;
    let train = Dataset::from_csv(path, target).user_err()?;
    let test = match &args.test {
        Some(t) => {
            let test = Dataset::from_csv_select(t, target, Some(&train.names)).user_err()?;
            Some(test)
        }
        None => None,
    };
    let name =
        path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "data".into());
    Ok(Problem {
        name,
        train_source: path.display().to_string(),
        test_source: args.test.as_ref().map(|t| t.display().to_string()),
        train,
        test,
    })
}

fn output_name(inputs: &[String]) -> String {
    let mut name = "y_out".to_string();
    while inputs.contains(&name) {
        name.push('_');
    }
    name
}

fn parse_ops(names: &[String], kind: Kind) -> CliResult<Vec<Op>> {
    let mut ops = Vec::new();
    for n in names {
        let op = Op::ALL.into_iter().find(|op| op.name() == n.trim()).ok_or_else(|| {
            let allowed: Vec<&str> =
                Op::ALL
                    .into_iter()
                    .filter(|op| {
                        if kind.is_float() { !op.is_integer_only() } else { !op.is_float_only() }
                    })
                    .map(Op::name)
                    .collect();
            CliError::user(format!(
                "--ops: unknown operation '{n}' (allowed on {}: {})",
                kind.name(),
                allowed.join(", ")
            ))
        })?;
        ops.push(op);
    }
    Ok(ops)
}

fn build_config(args: &RegressArgs, problem: &Problem) -> CliResult<RegressConfig> {
    let kind = args.machine.unwrap_or(if problem.train.integer { Kind::I32 } else { Kind::F32 });
    if kind == Kind::I32 && !problem.train.is_integer_valued() {
        return Err(CliError::user(format!(
            "--machine i32: {} has non-integer values; use --machine f32",
            problem.train_source
        )));
    }
    let inputs = problem.train.names.clone();
    let outputs = vec![output_name(&inputs)];
    let mut machine = match kind {
        Kind::I32 => MachineSpec::nordin(inputs, outputs),
        Kind::F32 => MachineSpec::float(
            inputs,
            outputs,
            ConstantTable::draw(CONSTANTS, CONSTANT_RANGE, args.seed),
        ),
    };
    match &args.ops {
        Some(names) => machine.ops = parse_ops(names, kind)?,
        // Plain protected division lets small training sets be fitted through its poles,
        // which generalises badly (koza-1: test R² < 0); it is one flag away.
        None if kind.is_float() => machine.ops = DEFAULT_FLOAT_OPS.to_vec(),
        None => {}
    }
    machine.validate().map_err(|e| {
        CliError::user(format!("{e} (the data has {} inputs)", problem.train.names.len()))
    })?;
    let metric = args.metric.unwrap_or(if kind.is_float() { Metric::Mse } else { Metric::Sae });
    let fitness = FitnessSpec {
        metric,
        linear_scaling: kind.is_float() && metric == Metric::Mse && !args.no_scaling,
    };
    // Measured over seeds: smaller populations converge prematurely (the i32 machine sticks
    // at x*x on nordin-square-plus; koza-1 stalls below R² 0.9999).
    let mut gp = GpParams { population: DEFAULT_POPULATION, ..GpParams::default() };
    if let Some(p) = args.population {
        gp.population = p as usize;
    }
    if let Some(m) = args.max_len {
        gp.max_len = m as usize;
    }
    gp.validate().user_err()?;
    let no_budget =
        args.generations.is_none() && args.evaluations.is_none() && args.time_limit.is_none();
    Ok(RegressConfig {
        problem: problem.name.clone(),
        train_source: problem.train_source.clone(),
        test_source: problem.test_source.clone(),
        machine,
        fitness,
        gp,
        backend: args.backend,
        seed: args.seed,
        generations: if no_budget { Some(DEFAULT_GENERATIONS) } else { args.generations },
        evaluations: args.evaluations,
        time_limit: args.time_limit,
        target_r2: args.target_r2,
        train_rows: problem.train.rows(),
        test_rows: problem.test.as_ref().map_or(0, Dataset::rows),
    })
}

/// `evojit regress`.
pub fn run(args: &RegressArgs) -> CliResult<()> {
    let problem = load_problem(args)?;
    let config = build_config(args, &problem)?;
    let dir = output::results_dir(args.out.as_deref(), &config.problem, config.seed)?;
    let result = match config.machine.kind {
        Kind::I32 => evolve::<i32>(&config, &problem, &dir, args.json)?,
        Kind::F32 => evolve::<f32>(&config, &problem, &dir, args.json)?,
    };
    if args.json {
        use std::io::Write as _;
        let text = serde_json::to_string(&result).context("serialising the result")?;
        writeln!(std::io::stdout().lock(), "{text}")?;
    } else {
        print_report(&result)?;
    }
    Ok(())
}

/// `evojit` without arguments: a real, short regression run with a progress bar.
pub fn demo() -> CliResult<()> {
    eprintln!(
        "evojit demo: symbolic regression of koza-1 (x^4 + x^3 + x^2 + x) on the f32 machine."
    );
    eprintln!("Try `evojit --help`, `evojit list`, `evojit regress --problem NAME`.\n");
    let args = RegressArgs {
        problem: Some("koza-1".into()),
        train_rows: None,
        data: None,
        target: None,
        test: None,
        machine: None,
        backend: BackendKind::Auto,
        seed: 1,
        threads: None,
        population: None,
        generations: Some(100),
        evaluations: None,
        time_limit: Some(60.0),
        max_len: None,
        target_r2: TARGET_R2,
        metric: None,
        no_scaling: false,
        ops: None,
        out: None,
        json: false,
    };
    run(&args)
}

fn cases<T: MachineValue>(d: &Dataset) -> CliResult<Cases<T>> {
    Cases::from_f64(&d.columns, &d.target).map_err(|e| CliError::Internal(anyhow::anyhow!("{e}")))
}

fn evolve<T: MachineValue>(
    config: &RegressConfig,
    problem: &Problem,
    dir: &Path,
    quiet: bool,
) -> CliResult<RegressResult> {
    let evaluator: Arc<dyn Evaluator<T>> = crate::backend::evaluator::<T>(config.backend);
    let train = Regression::new(
        config.machine.clone(),
        evaluator.clone(),
        cases::<T>(&problem.train)?,
        config.fitness,
    )
    .user_err()?;
    let test = match &problem.test {
        Some(t) => Some(
            Regression::new(
                config.machine.clone(),
                evaluator.clone(),
                cases::<T>(t)?,
                config.fitness,
            )
            .user_err()?,
        ),
        None => None,
    };
    output::write_json(&dir.join("header.json"), config)?;
    // The exact data of the run, so that other tools can be compared on the same points.
    problem.train.to_csv(&dir.join("train.csv")).map_err(|e| CliError::Internal(e.into()))?;
    if let Some(t) = &problem.test {
        t.to_csv(&dir.join("test.csv")).map_err(|e| CliError::Internal(e.into()))?;
    }
    let log_path = dir.join("log.ndjson");
    let mut log = std::io::BufWriter::new(
        std::fs::File::create(&log_path)
            .with_context(|| format!("{}: cannot create", log_path.display()))?,
    );

    let mut evolution =
        Evolution::new(config.gp.clone(), config.machine.clone(), config.seed).user_err()?;
    let started = Instant::now();
    let budget = config.generations.unwrap_or(u64::MAX);
    let bar = output::progress(config.generations.unwrap_or(0), "generations", quiet);
    let sst = train.target.sst();
    let solved = |error: f64| -> bool {
        match (config.machine.kind, config.fitness.linear_scaling) {
            (Kind::I32, _) => error == 0.0,
            (_, true) => sst > 0.0 && 1.0 - error * train.target.n as f64 / sst >= config.target_r2,
            _ => false,
        }
    };
    let mut report: StepReport = evolution.report();
    let mut generation = 0;
    while generation < budget && !solved(report.best) {
        if config.evaluations.is_some_and(|e| evolution.evaluations() >= e) {
            break;
        }
        if config.time_limit.is_some_and(|t| started.elapsed().as_secs_f64() >= t) {
            break;
        }
        report = evolution.step(&train);
        generation += 1;
        writeln!(log, "{}", serde_json::to_string(&report).context("serialising a log record")?)?;
        bar.set_position(generation);
        bar.set_message(format!("best error {:.6e}", report.best));
    }
    bar.finish_and_clear();
    use std::io::Write as _;
    log.flush()?;
    let seconds = started.elapsed().as_secs_f64();

    let (best, error) = evolution.best();
    let best = best.clone();
    let score = train.score_one(&best);
    let scale = score.scale;
    let r2 = |set: &Regression<T>| -> Option<f64> {
        let pred = set.predict(&best, scale);
        let y: Vec<f64> = set.cases.target.iter().map(|v| v.to_f64()).collect();
        evojit_engine::fitness::r_squared(&pred, &y)
    };
    let r2_train = r2(&train);
    let r2_test = test.as_ref().and_then(r2);
    let effective = best.effective(&config.machine).map(|c| c.len()).unwrap_or(0);
    let listing = disasm::listing(&best, &config.machine, true);
    let expression = config
        .machine
        .kind
        .is_float()
        .then(|| disasm::expression(&best, &config.machine, 0, scale));
    let model_path = dir.join("model.json");
    let model = Model::new(
        config.machine.clone(),
        &best,
        scale,
        serde_json::json!({
            "problem": config.problem,
            "seed": config.seed,
            "fitness": config.fitness,
            "error": error,
            "r2_train": r2_train,
            "r2_test": r2_test,
        }),
    );
    model.save(&model_path).map_err(|e| CliError::Internal(anyhow::anyhow!("{e}")))?;
    let stats = evaluator.stats();
    Ok(RegressResult {
        problem: config.problem.clone(),
        seed: config.seed,
        machine: config.machine.kind.name(),
        backend: config.backend.name(),
        r2_train,
        r2_test,
        error,
        solved: solved(error),
        generations: generation,
        evaluations: evolution.evaluations(),
        seconds,
        length: best.len(),
        effective_length: effective,
        program: listing,
        expression,
        model: model_path,
        results: dir.to_path_buf(),
        interpreted: stats.interpreted,
        compiled: stats.compiled,
    })
}

fn fmt_r2(r: Option<f64>) -> String {
    r.map_or("n/a".into(), |r| format!("{r:.6}"))
}

fn print_report(r: &RegressResult) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut w = std::io::stdout().lock();
    writeln!(
        w,
        "problem      {} (seed {}, {} machine, {} backend)",
        r.problem, r.seed, r.machine, r.backend
    )?;
    writeln!(
        w,
        "result       {} after {} generations, {} evaluations, {:.2} s",
        if r.solved { "solved" } else { "budget reached" },
        r.generations,
        r.evaluations,
        r.seconds
    )?;
    writeln!(
        w,
        "error        {:.6e}   R² train {}   R² test {}",
        r.error,
        fmt_r2(r.r2_train),
        fmt_r2(r.r2_test)
    )?;
    writeln!(w, "length       {} instructions, {} effective", r.length, r.effective_length)?;
    writeln!(w, "backend      {} programs interpreted, {} compiled", r.interpreted, r.compiled)?;
    writeln!(w, "program (effective instructions):")?;
    for line in r.program.lines() {
        writeln!(w, "    {line}")?;
    }
    if let Some(e) = &r.expression {
        writeln!(w, "expression   {e}")?;
    }
    writeln!(w, "model        {}", r.model.display())?;
    Ok(())
}

/// `evojit list`.
pub fn list() -> CliResult<()> {
    use std::io::Write as _;
    let mut w = std::io::stdout().lock();
    let rows = data::describe();
    let width = rows.iter().map(|r| r.name.len()).max().unwrap_or(4);
    writeln!(w, "{:width$}  {:7}  {:>6}  {:>6}  formula", "name", "machine", "train", "test")?;
    for r in rows {
        writeln!(
            w,
            "{:width$}  {:7}  {:>6}  {:>6}  {}",
            r.name,
            if r.integer { "i32" } else { "f32" },
            r.train_rows,
            r.test_rows,
            r.formula
        )?;
    }
    Ok(())
}

/// `evojit eval MODEL DATA`: one prediction per row, as CSV on stdout.
pub fn eval(args: &EvalArgs) -> CliResult<()> {
    let model = Model::load(&args.model).user_err()?;
    let inputs = model.machine.inputs.clone();
    let data = read_inputs(&args.data, &inputs)?;
    let out_name = model.machine.outputs.first().cloned().unwrap_or_else(|| "y".into());
    let predictions: Vec<f64> = match model.machine.kind {
        Kind::I32 => predict::<i32>(&model, &data, args.backend)?,
        Kind::F32 => predict::<f32>(&model, &data, args.backend)?,
    };
    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::new(stdout.lock());
    use std::io::Write as _;
    writeln!(w, "{out_name}")?;
    for p in predictions {
        writeln!(w, "{p}")?;
    }
    w.flush()?;
    Ok(())
}

/// Reads the model's input columns (by name) from a CSV file; other columns are ignored.
fn read_inputs(path: &Path, inputs: &[String]) -> CliResult<Vec<Vec<f64>>> {
    data::Dataset::read_columns(path, inputs).user_err()
}

fn predict<T: MachineValue>(
    model: &Model,
    columns: &[Vec<f64>],
    backend: BackendKind,
) -> CliResult<Vec<f64>> {
    let evaluator = crate::backend::evaluator::<T>(backend);
    let cases = Cases::<T>::from_f64(columns, &[])
        .map_err(|e| CliError::Internal(anyhow::anyhow!("{e}")))?;
    let program = Program::new(model.code.clone());
    let raw = evaluator.predict(&model.machine, &program, &cases);
    let col = raw.into_iter().next().unwrap_or_default();
    Ok(col
        .into_iter()
        .map(|v| match model.scale {
            Some((a, b)) => a + b * v.to_f64(),
            None => v.to_f64(),
        })
        .collect())
}
