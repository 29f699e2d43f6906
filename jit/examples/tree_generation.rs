//! Cost per tree of scoring one generation of expression trees, split into its parts, at
//! the row counts a symbolic-regression search scores on (a subsample of 250-2000 rows, or
//! all 10 000): the batched tree interpreter against the tree JIT's translation, x86-tier
//! code generation, code loading (the batch path minus code generation) and the compiled
//! code's run, plus the whole `TreeJit` and `TreeAuto` calls. The trees are a real
//! generation: the children scored in generation `--generation` of a default `evojit
//! regress` run on Feynman II.11.3 (seed 2), bucketed by node count, so
//! that the cost model of `TreeAuto` (`docs/tree-jit.md`) can be fitted per size. One
//! thread. Prints a table (µs per tree).
//!
//! `cargo run --release -p evojit-jit --example tree_generation -- [--seconds 0.3]
//! [--generation 5] [--rows 250,500,1000,2000,10000]`

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use evojit_engine::cases::Cases;
use evojit_engine::evaluator::EvalStats;
use evojit_engine::fitness::{FitnessSpec, Score, TargetStats};
use evojit_engine::isa::Instr;
use evojit_engine::regress::{
    Problem, ProblemSource, RegressConfig, RegressOptions, Representation, run_tree,
};
use evojit_engine::tree::expr::{TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::Tree;
use evojit_engine::tree::primitives::PrimitiveSet;
use evojit_jit::linear::evaluator::fused_entry;
use evojit_jit::linear::x86;
use evojit_jit::tree::expr::{machine_with_coefficients, translate_with};
use evojit_jit::tree::{TreeAuto, TreeJit};

/// Keeps every batch of trees it is asked to score (interpreting them).
struct Recorder {
    calls: Mutex<Vec<Vec<Tree>>>,
}

impl TreeEvaluator for Recorder {
    fn name(&self) -> &'static str {
        "recorder"
    }

    fn score(
        &self,
        set: &PrimitiveSet,
        trees: &[&Tree],
        cases: &Cases<f32>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        let batch = trees.iter().map(|t| (*t).clone()).collect();
        self.calls.lock().expect("not poisoned").push(batch);
        TreeInterpreter::default().score(set, trees, cases, target, spec)
    }

    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32> {
        TreeInterpreter::default().predict(set, tree, cases)
    }

    fn stats(&self) -> EvalStats {
        EvalStats::default()
    }
}

fn flag<T: std::str::FromStr>(name: &str, default: T) -> T {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1))
        .map(|v| v.parse().unwrap_or_else(|_| panic!("{name} {v}: not a valid value")))
        .unwrap_or(default)
}

fn main() {
    let seconds: f64 = flag("--seconds", 0.3);
    let generation: usize = flag("--generation", 5);
    let rows: String = flag("--rows", "250,500,1000,2000,10000".to_string());
    let rows: Vec<usize> =
        rows.split(',').map(|r| r.parse().expect("--rows: comma-separated counts")).collect();
    let budget = Duration::from_secs_f64(seconds);

    // A real generation: the trees a default `evojit regress` run (coefficient leaves,
    // Levenberg-Marquardt on a tenth of them) scores in generation `generation`, in its
    // scoring chunks, on 10 000 rows.
    let source = ProblemSource::Builtin { name: "feynman-II.11.3".into(), train_rows: None };
    let problem = Problem::load(&source, 2).expect("built-in problem");
    let options = RegressOptions {
        representation: Representation::Tree,
        seed: 2,
        generations: Some(generation as u64),
        ..RegressOptions::default()
    };
    let config = RegressConfig::resolve(&options, &problem).expect("valid options");
    let recorder = Arc::new(Recorder { calls: Mutex::new(Vec::new()) });
    let mut observe = |_: &evojit_engine::StepReport| Ok(());
    run_tree(&config, &problem, recorder.clone(), None, &mut observe).expect("run");
    let calls = std::mem::take(&mut *recorder.calls.lock().unwrap());
    // The last generation's chunks (each generation scores its children in `score_chunks`
    // calls; the front and pruning score a few trees at a time after the run).
    let run = config.tree.as_ref().expect("a tree run");
    let chunks: Vec<Vec<Tree>> = calls.into_iter().filter(|c| c.len() >= 50).collect();
    let generation_trees: Vec<Tree> = chunks[chunks.len() - run.params.score_chunks..].concat();
    let set = run.primitive_set.clone();
    let all = problem_cases(&problem);
    let sizes: Vec<usize> = generation_trees.iter().map(Tree::len).collect();
    println!(
        "generation {generation}: {} trees, nodes min {} median {} max {}",
        sizes.len(),
        sizes.iter().min().unwrap(),
        median(&sizes),
        sizes.iter().max().unwrap()
    );

    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    // `--only jit|auto|interp`: that call alone on the whole generation at the first row
    // count, for `--seconds`, for profilers.
    let only: String = flag("--only", String::new());
    if !only.is_empty() {
        let cases = rows_of(&all, rows[0]);
        let target = TargetStats::of(&cases);
        let spec = FitnessSpec::scaled_mse();
        let trees: Vec<&Tree> = generation_trees.iter().collect();
        let eval: Box<dyn TreeEvaluator> = match only.as_str() {
            "jit" => Box::new(TreeJit::new()),
            "auto" => Box::new(TreeAuto::new()),
            _ => Box::new(TreeInterpreter::default()),
        };
        let start = Instant::now();
        let mut calls = 0;
        pool.install(|| {
            while start.elapsed() < budget {
                std::hint::black_box(eval.score(&set, &trees, &cases, &target, &spec));
                calls += 1;
            }
        });
        let per_tree = start.elapsed().as_secs_f64() / (calls * trees.len()) as f64;
        println!("{only}: {:.2} us per tree", per_tree * 1e6);
        return;
    }
    let buckets: [(usize, usize); 5] = [(1, 9), (10, 19), (20, 34), (35, 59), (60, usize::MAX)];
    println!(
        "{:>6} {:>9} {:>5} {:>6} | {:>8} {:>8} {:>8} {:>8} {:>8} | {:>8} {:>8} {:>8}",
        "rows",
        "nodes",
        "trees",
        "mean",
        "interp",
        "transl",
        "x86gen",
        "load",
        "run",
        "jit",
        "auto",
        "jit/int"
    );
    for &n in &rows {
        let cases = rows_of(&all, n);
        let target = TargetStats::of(&cases);
        let spec = FitnessSpec::scaled_mse();
        for &(lo, hi) in buckets.iter().chain(std::iter::once(&(0, usize::MAX))) {
            let trees: Vec<&Tree> =
                generation_trees.iter().filter(|t| (lo..=hi).contains(&t.len())).collect();
            if trees.is_empty() {
                continue;
            }
            let k = trees.len() as f64;
            let mean = trees.iter().map(|t| t.len()).sum::<usize>() as f64 / k;
            let us = |t: f64| t / k * 1e6;
            pool.install(|| {
                let interp = TreeInterpreter::default();
                let t_interp = time_per_call(budget, || {
                    std::hint::black_box(interp.score(&set, &trees, &cases, &target, &spec));
                });
                let (machine, coefs) = machine_with_coefficients(&set, &trees).unwrap().unwrap();
                let translate = || -> Vec<Vec<Instr>> {
                    trees.iter().map(|t| translate_with(t, &set, &machine, &coefs).unwrap()).collect()
                };
                let t_translate = time_per_call(budget, || drop(std::hint::black_box(translate())));
                let codes = translate();
                let slices: Vec<&[Instr]> = codes.iter().map(Vec::as_slice).collect();
                let entry = fused_entry(&spec);
                let jit = TreeJit::new();
                let compiler = jit.jit.compiler_for(evojit_engine::machine::Kind::F32, n, 1);
                let s = compiler.settings();
                let t_gen = time_per_call(budget, || {
                    for c in &slices {
                        std::hint::black_box(
                            x86::compile::<f32>(c, &machine, entry, s.x86_groups, s.x86_wide, s.x86_evex)
                                .unwrap(),
                        );
                    }
                });
                let t_batch = time_per_call(budget, || {
                    drop(std::hint::black_box(jit.jit.compile_for_cases::<f32>(&machine, &slices, entry, n)))
                });
                let compiled = jit.jit.compile_for_cases::<f32>(&machine, &slices, entry, n).unwrap();
                let t_run = time_per_call(budget, || {
                    for p in &compiled {
                        std::hint::black_box(p.sums(&cases));
                    }
                });
                let t_jit = time_per_call(budget, || {
                    std::hint::black_box(jit.score(&set, &trees, &cases, &target, &spec));
                });
                let auto = TreeAuto::new();
                let t_auto = time_per_call(budget, || {
                    std::hint::black_box(auto.score(&set, &trees, &cases, &target, &spec));
                });
                let label = if lo == 0 { "all".to_string() } else { format!("{lo}-{}", hi.min(999)) };
                println!(
                    "{n:>6} {label:>9} {:>5} {mean:>6.1} | {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} | {:>8.2} {:>8.2} {:>8.2}",
                    trees.len(),
                    us(t_interp),
                    us(t_translate),
                    us(t_gen),
                    us(t_batch - t_gen),
                    us(t_run),
                    us(t_jit),
                    us(t_auto),
                    t_jit / t_interp
                );
            });
        }
    }
}

/// A problem's training data as f32 cases.
fn problem_cases(problem: &Problem) -> Cases<f32> {
    let to_f32 = |c: &Vec<f64>| c.iter().map(|&v| v as f32).collect::<Vec<f32>>();
    let train = &problem.train;
    Cases::new(train.columns.iter().map(to_f32).collect(), to_f32(&train.target)).unwrap()
}

/// The first `n` rows.
fn rows_of(all: &Cases<f32>, n: usize) -> Cases<f32> {
    let n = n.min(all.len());
    Cases::new(all.inputs.iter().map(|c| c[..n].to_vec()).collect(), all.target[..n].to_vec())
        .unwrap()
}

/// This thread's CPU seconds: on a loaded machine, what a call costs without the time it
/// waited for a core.
fn thread_cpu() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec to write to.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// The cheapest of repeated calls of `f` over about `budget` (at least three), in thread
/// CPU seconds.
fn time_per_call(budget: Duration, mut f: impl FnMut()) -> f64 {
    f();
    let start = Instant::now();
    let mut best = f64::INFINITY;
    let mut calls = 0;
    while calls < 3 || start.elapsed() < budget {
        let t = thread_cpu();
        f();
        best = best.min(thread_cpu() - t);
        calls += 1;
    }
    best
}

fn median(v: &[usize]) -> usize {
    let mut s = v.to_vec();
    s.sort_unstable();
    s[s.len() / 2]
}
