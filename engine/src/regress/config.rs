//! A regression run's configuration: the caller's choices, resolved against the data.
//!
//! [`RegressOptions`] holds what a user may choose (every field optional where a default
//! exists); [`RegressConfig::resolve`] fills in the defaults that depend on the data (the
//! machine follows the data's integrality, the metric and scaling follow the machine) and
//! validates the result. The resolved config is what a results header echoes.

use serde::Serialize;

use crate::data::Dataset;
use crate::evaluator::BackendKind;
use crate::evolve::GpParams;
use crate::fitness::{FitnessSpec, Metric};
use crate::isa::Op;
use crate::machine::{ConstantTable, Kind, MachineSpec};
use crate::optimize::LmOptions;
use crate::tree::{Limits, PrimitiveSet, TreeOperators, TreeParams};

use super::RegressError;
use super::problem::Problem;

/// Default: training stops when R² reaches this (float machine) or the error is zero (i32).
pub const TARGET_R2: f64 = 0.9999;
/// Generation budget when no generation, evaluation or time budget is given.
pub const DEFAULT_GENERATIONS: u64 = 200;
/// Default population of a regression run. Measured over seeds: smaller populations converge
/// prematurely (the i32 machine sticks at x*x on nordin-square-plus; koza-1 stalls below R²
/// 0.9999).
pub const DEFAULT_POPULATION: usize = 2000;
/// The float machine's default function set. Plain protected division lets small training
/// sets be fitted through its poles, which generalises badly (koza-1: test R² < 0), so it is
/// left out; `ops` brings it back.
pub const DEFAULT_FLOAT_OPS: [Op; 4] = [Op::Add, Op::Sub, Op::Mul, Op::Aq];
/// The default function set of tree runs, chosen on the Feynman benchmark (docs/feynman.md):
/// most of its equations need a division, a square root or a transcendental function.
pub const DEFAULT_TREE_OPS: [Op; 9] =
    [Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Sin, Op::Cos, Op::Exp, Op::Log, Op::Sqrt];
/// Constant-table size and range of the float machine.
pub const CONSTANTS: usize = 64;
pub const CONSTANT_RANGE: f32 = 10.0;

/// Tree GP defaults, Operon-like (see `docs/trees.md`): a generational population of 1000
/// under tournaments of 5 with one elite, trees of at most 50 nodes and depth 10, a ramped
/// half-and-half start of depths 2..=5, crossover 0.9 with Koza's 90/10 point choice, and a
/// mutation (point or subtree, half each) on a quarter of the children.
pub const TREE_POPULATION: usize = 1000;
pub const TREE_TOURNAMENT: usize = 5;
pub const TREE_MAX_SIZE: usize = 50;
pub const TREE_MAX_DEPTH: usize = 10;
/// Chunks a generation's new trees are optimised and scored in, in parallel
/// ([`TreeParams::score_chunks`]): the evaluator's serial work per call (translation,
/// de-duplication, loading compiled code) overlaps across threads. A constant, not the
/// thread count, and the errors are per tree, so results do not depend on either.
pub const TREE_SCORE_CHUNKS: usize = 4;

/// Which genome a regression run evolves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Representation {
    /// Linear GP on the register machine (Nordin's steady state).
    #[default]
    Linear,
    /// Tree GP on expression trees of the f32 machine's operations (generational).
    Tree,
}

impl Representation {
    pub const fn name(self) -> &'static str {
        match self {
            Representation::Linear => "linear",
            Representation::Tree => "tree",
        }
    }
}

impl std::str::FromStr for Representation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "linear" => Ok(Representation::Linear),
            "tree" => Ok(Representation::Tree),
            other => Err(format!("unknown representation '{other}' (allowed: linear, tree)")),
        }
    }
}

/// What the caller chooses. `Default` gives the documented defaults.
///
/// Steady-state batching: regression runs use the engine's automatic batch (population / 8
/// disjoint tournaments scored together, see [`GpParams::batch`]) for throughput; `batch =
/// Some(1)` gives Nordin's sequential algorithm exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct RegressOptions {
    /// Linear programs (default) or trees.
    pub representation: Representation,
    /// Register machine; default i32 for integer-valued data, else f32.
    pub machine: Option<Kind>,
    /// Function set by name (e.g. `add`, `sin`); default [`DEFAULT_FLOAT_OPS`] on f32
    /// ([`DEFAULT_TREE_OPS`] for trees), the machine's own on i32.
    pub ops: Option<Vec<String>>,
    /// Default: sum of absolute errors on i32, mean squared error on f32.
    pub metric: Option<Metric>,
    /// Linear scaling (f32 with mse only); on by default.
    pub scaling: bool,
    pub population: Option<usize>,
    /// Linear programs: most instructions.
    pub max_len: Option<usize>,
    /// Trees: most nodes and largest depth (default [`TREE_MAX_SIZE`], [`TREE_MAX_DEPTH`]).
    pub max_size: Option<usize>,
    pub max_depth: Option<usize>,
    /// Disjoint steady-state tournaments scored together (`None`: automatic).
    pub batch: Option<usize>,
    pub backend: BackendKind,
    pub seed: u64,
    /// Budgets; with none of the three, [`DEFAULT_GENERATIONS`].
    pub generations: Option<u64>,
    pub evaluations: Option<u64>,
    pub time_limit: Option<f64>,
    /// Stop when the training R² reaches this (float machine with scaling).
    pub target_r2: f64,
    /// Trees: Levenberg-Marquardt steps per optimised tree (0: off, and trees use the
    /// constant table; default [`OPTIMIZE_ITERATIONS`]).
    pub optimize_iterations: Option<usize>,
    /// Trees: probability that a new tree is optimised (default [`OPTIMIZE_PROBABILITY`]).
    pub optimize_probability: Option<f64>,
    /// Trees: training rows the optimiser fits (evenly spread; default [`OPTIMIZE_ROWS`];
    /// 0: all).
    pub optimize_rows: Option<usize>,
    /// Trees: training rows the search scores its trees on (evenly spread; default
    /// [`SCORE_ROWS`]; 0: all). The stopping rule, the front the model is chosen from and
    /// pruning are judged on all training rows (see [`TreeRun::score_rows`]).
    pub score_rows: Option<usize>,
    /// Trees: Operon's keep-best reinsertion ([`TreeParams::keep_best`]); default
    /// [`KEEP_BEST`].
    pub keep_best: Option<bool>,
    /// Trees, with keep-best: distinct trees first ([`TreeParams::distinct`]); default
    /// [`DISTINCT`].
    pub distinct: Option<bool>,
    /// Trees: the model is the smallest tree of the error/size front whose training error
    /// is at most the best plus this fraction of the target's variance (under mse with
    /// scaling: training R² at most this below the best); default [`FRONT_TOLERANCE`].
    pub front_tolerance: Option<f64>,
    /// Trees: parsimony pressure, per node, as a fraction of the target's variance
    /// (selection ranks by error + parsimony × var(y) × nodes); default 0 (off).
    pub parsimony: Option<f64>,
}

/// Default [`RegressOptions::front_tolerance`].
pub const FRONT_TOLERANCE: f64 = 1e-4;

/// Constant optimisation defaults for trees (measured: `docs/trees.md`, "Constant
/// optimisation").
pub const OPTIMIZE_ITERATIONS: usize = 10;
pub const OPTIMIZE_PROBABILITY: f64 = 0.1;
pub const OPTIMIZE_ROWS: usize = 250;
/// Default [`RegressOptions::score_rows`] (measured: `docs/feynman.md`, "Scoring on a
/// subsample").
pub const SCORE_ROWS: usize = 2000;
/// Default [`RegressOptions::keep_best`] (measured: `docs/feynman.md`).
pub const KEEP_BEST: bool = true;
/// Default [`RegressOptions::distinct`] (measured: `docs/feynman.md`).
pub const DISTINCT: bool = false;
/// Largest `optimize_iterations` and `optimize_rows`.
pub const MAX_OPTIMIZE_ITERATIONS: usize = 1000;
pub const MAX_OPTIMIZE_ROWS: usize = 50_000_000;

impl Default for RegressOptions {
    fn default() -> Self {
        RegressOptions {
            representation: Representation::Linear,
            machine: None,
            ops: None,
            metric: None,
            scaling: true,
            population: None,
            max_len: None,
            max_size: None,
            max_depth: None,
            batch: None,
            backend: BackendKind::Auto,
            seed: 1,
            generations: None,
            evaluations: None,
            time_limit: None,
            target_r2: TARGET_R2,
            optimize_iterations: None,
            optimize_probability: None,
            optimize_rows: None,
            score_rows: None,
            keep_best: None,
            distinct: None,
            front_tolerance: None,
            parsimony: None,
        }
    }
}

/// Everything that defines a regression run; written into `header.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RegressConfig {
    pub problem: String,
    pub representation: Representation,
    pub train_source: String,
    pub test_source: Option<String>,
    pub machine: MachineSpec,
    pub fitness: FitnessSpec,
    /// The linear run's parameters (for a tree run: unused, the defaults).
    pub gp: GpParams,
    /// Tree runs: the primitive set (the machine's inputs, operations and constant table)
    /// and the generational parameters.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tree: Option<TreeRun>,
    pub backend: BackendKind,
    pub seed: u64,
    pub generations: Option<u64>,
    pub evaluations: Option<u64>,
    pub time_limit: Option<f64>,
    pub target_r2: f64,
    pub train_rows: usize,
    pub test_rows: usize,
}

/// What a tree run evolves with.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TreeRun {
    pub primitive_set: PrimitiveSet,
    pub params: TreeParams,
    /// Constant optimisation of the trees' coefficients (`None`: off, table constants).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimize: Option<LmOptions>,
    /// [`RegressOptions::front_tolerance`].
    pub front_tolerance: f64,
    /// Training rows the search scores trees on (an evenly spread subsample, as the
    /// optimiser's; 0 or at least the training rows: all). With a subsample, selection
    /// reads subsample errors, while the best tree of every generation (and any that
    /// reaches the target R² on the subsample) is re-scored on all training rows: the
    /// stopping rule, the logged best error, the front the model is chosen from and pruning
    /// use all rows only.
    #[serde(skip_serializing_if = "is_zero")]
    pub score_rows: usize,
    /// Prune the chosen model within the same bound (`super::prune`; with constant
    /// optimisation only, which re-fits the pruned trees). On by default.
    pub prune: bool,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

/// The name of a model's output column: `y_out`, with `_` appended until no input has it.
pub fn output_name(inputs: &[String]) -> String {
    let mut name = "y_out".to_string();
    while inputs.contains(&name) {
        name.push('_');
    }
    name
}

/// Operation names → ops; an unknown name lists the ones allowed on `kind`.
pub fn parse_ops(names: &[String], kind: Kind) -> Result<Vec<Op>, RegressError> {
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
            RegressError::input(format!(
                "ops: unknown operation '{n}' (allowed on {}: {})",
                kind.name(),
                allowed.join(", ")
            ))
        })?;
        ops.push(op);
    }
    Ok(ops)
}

impl RegressConfig {
    /// Resolves `options` against `problem`'s data and validates the result.
    pub fn resolve(
        options: &RegressOptions,
        problem: &Problem,
    ) -> Result<RegressConfig, RegressError> {
        let train: &Dataset = &problem.train;
        let tree = options.representation == Representation::Tree;
        if tree {
            if options.machine == Some(Kind::I32) {
                return Err(RegressError::input(
                    "machine i32: trees are expressions of the f32 machine's operations; use machine f32",
                ));
            }
            for (given, field) in [
                (options.max_len.is_some(), "max_len: linear programs only (trees: max_size)"),
                (options.batch.is_some(), "batch: linear programs only (trees are generational)"),
            ] {
                if given {
                    return Err(RegressError::input(format!("representation tree: {field}")));
                }
            }
        } else if options.max_size.is_some() || options.max_depth.is_some() {
            return Err(RegressError::input(
                "representation linear: max_size and max_depth are tree limits (linear programs: max_len)",
            ));
        } else if options.optimize_iterations.is_some()
            || options.optimize_probability.is_some()
            || options.optimize_rows.is_some()
            || options.score_rows.is_some()
            || options.keep_best.is_some()
            || options.distinct.is_some()
            || options.front_tolerance.is_some()
            || options.parsimony.is_some()
        {
            return Err(RegressError::input(
                "representation linear: optimize_iterations, optimize_probability, optimize_rows, score_rows, keep_best, distinct, front_tolerance and parsimony are tree options (use representation tree)",
            ));
        }
        let kind =
            options.machine.unwrap_or(if train.integer && !tree { Kind::I32 } else { Kind::F32 });
        if kind == Kind::I32 && !train.is_integer_valued() {
            return Err(RegressError::input(format!(
                "machine i32: {} has non-integer values; use machine f32",
                problem.train_source
            )));
        }
        let inputs = train.names.clone();
        let outputs = vec![output_name(&inputs)];
        let mut machine = match kind {
            Kind::I32 => MachineSpec::nordin(inputs, outputs),
            Kind::F32 => MachineSpec::float(
                inputs,
                outputs,
                ConstantTable::draw(CONSTANTS, CONSTANT_RANGE, options.seed),
            ),
        };
        match &options.ops {
            Some(names) => machine.ops = parse_ops(names, kind)?,
            None if kind.is_float() && options.representation == Representation::Tree => {
                machine.ops = DEFAULT_TREE_OPS.to_vec()
            }
            None if kind.is_float() => machine.ops = DEFAULT_FLOAT_OPS.to_vec(),
            None => {}
        }
        machine.validate().map_err(|e| {
            RegressError::input(format!("{e} (the data has {} inputs)", train.names.len()))
        })?;
        let metric =
            options.metric.unwrap_or(if kind.is_float() { Metric::Mse } else { Metric::Sae });
        let fitness = FitnessSpec {
            metric,
            linear_scaling: kind.is_float() && metric == Metric::Mse && options.scaling,
        };
        let mut gp = GpParams { population: DEFAULT_POPULATION, ..GpParams::default() };
        if !tree {
            if let Some(p) = options.population {
                gp.population = p;
            }
            if let Some(m) = options.max_len {
                gp.max_len = m;
                // The initial lengths are not options of a regression: they follow a
                // smaller limit, so `--max-len 4` starts with programs of at most 4.
                gp.init_len_max = gp.init_len_max.min(m.max(1));
                gp.init_len_min = gp.init_len_min.min(gp.init_len_max);
            }
            gp.batch = options.batch;
            gp.validate().map_err(RegressError::input)?;
        }
        let tree =
            tree.then(|| tree_run(options, &machine, variance(&train.target))).transpose()?;
        if !(options.target_r2.is_finite() && options.target_r2 <= 1.0) {
            return Err(RegressError::input(format!(
                "target_r2 = {}: must be a number up to 1",
                options.target_r2
            )));
        }
        if let Some(t) = options.time_limit
            && !(t.is_finite() && t > 0.0)
        {
            return Err(RegressError::input(format!(
                "time_limit = {t}: must be a positive number of seconds"
            )));
        }
        let no_budget = options.generations.is_none()
            && options.evaluations.is_none()
            && options.time_limit.is_none();
        Ok(RegressConfig {
            problem: problem.name.clone(),
            representation: options.representation,
            train_source: problem.train_source.clone(),
            test_source: problem.test_source.clone(),
            machine,
            fitness,
            gp,
            tree,
            backend: options.backend,
            seed: options.seed,
            generations: if no_budget { Some(DEFAULT_GENERATIONS) } else { options.generations },
            evaluations: options.evaluations,
            time_limit: options.time_limit,
            target_r2: options.target_r2,
            train_rows: train.rows(),
            test_rows: problem.test.as_ref().map_or(0, Dataset::rows),
        })
    }
}

/// The primitive set and parameters of a tree run on `machine` (f32): its inputs as
/// variables, its operations as functions, its constant table as constants.
/// The population variance of `y` (0 for fewer than two values).
fn variance(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    if y.len() < 2 {
        return 0.0;
    }
    let m = y.iter().sum::<f64>() / n;
    y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n
}

fn tree_run(
    options: &RegressOptions,
    machine: &MachineSpec,
    variance: f64,
) -> Result<TreeRun, RegressError> {
    let primitive_set =
        PrimitiveSet::expression(&machine.ops, machine.inputs.clone(), machine.constants.clone());
    let limits = Limits {
        max_size: options.max_size.unwrap_or(TREE_MAX_SIZE),
        max_depth: options.max_depth.unwrap_or(TREE_MAX_DEPTH),
    };
    let params = TreeParams {
        population: options.population.unwrap_or(TREE_POPULATION),
        tournament_size: TREE_TOURNAMENT,
        elitism: 1,
        init_min_depth: 2,
        init_max_depth: 5,
        operators: TreeOperators {
            limits,
            crossover_rate: 0.9,
            function_rate: 0.9,
            mutation_rate: 0.25,
            point_rate: 0.5,
            mutation_depth: 4,
            coefficients: false,
        },
        optimize_probability: 0.0,
        parsimony: 0.0,
        score_chunks: TREE_SCORE_CHUNKS,
        // A tree's error is a function of the tree: a copy of a parent need not be rescored.
        reuse_parent_errors: true,
        keep_best: options.keep_best.unwrap_or(KEEP_BEST),
        distinct: options.distinct.unwrap_or(DISTINCT),
    };
    let iterations = options.optimize_iterations.unwrap_or(OPTIMIZE_ITERATIONS);
    let probability = options.optimize_probability.unwrap_or(OPTIMIZE_PROBABILITY);
    let rows = options.optimize_rows.unwrap_or(OPTIMIZE_ROWS);
    if iterations > MAX_OPTIMIZE_ITERATIONS {
        return Err(RegressError::input(format!(
            "optimize_iterations = {iterations}: must be in 0..={MAX_OPTIMIZE_ITERATIONS} (0: off)"
        )));
    }
    if !(0.0..=1.0).contains(&probability) {
        return Err(RegressError::input(format!(
            "optimize_probability = {probability}: must be in 0..=1"
        )));
    }
    if rows > MAX_OPTIMIZE_ROWS {
        return Err(RegressError::input(format!(
            "optimize_rows = {rows}: must be in 0..={MAX_OPTIMIZE_ROWS} (0: all rows)"
        )));
    }
    let optimize = (iterations > 0 && probability > 0.0).then_some(LmOptions { iterations, rows });
    let score_rows = options.score_rows.unwrap_or(SCORE_ROWS);
    if score_rows > MAX_OPTIMIZE_ROWS {
        return Err(RegressError::input(format!(
            "score_rows = {score_rows}: must be in 0..={MAX_OPTIMIZE_ROWS} (0: all rows)"
        )));
    }
    let front_tolerance = options.front_tolerance.unwrap_or(FRONT_TOLERANCE);
    if !(0.0..=1.0).contains(&front_tolerance) {
        return Err(RegressError::input(format!(
            "front_tolerance = {front_tolerance}: must be in 0..=1 (a fraction of the target's variance)"
        )));
    }
    let parsimony = options.parsimony.unwrap_or(0.0);
    if !(0.0..=1.0).contains(&parsimony) {
        return Err(RegressError::input(format!(
            "parsimony = {parsimony}: must be in 0..=1 (per node, a fraction of the target's variance)"
        )));
    }
    let mut params = params;
    params.parsimony = parsimony * variance;
    if optimize.is_some() {
        params.operators.coefficients = true;
        params.optimize_probability = probability;
    }
    params.validate(&primitive_set).map_err(|e| RegressError::input(e.to_string()))?;
    let prune = optimize.is_some();
    Ok(TreeRun { primitive_set, params, optimize, front_tolerance, score_rows, prune })
}
