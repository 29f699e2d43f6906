//! Node evaluations per second of expression trees, one thread: the batched tree
//! interpreter, the tree JIT including translation and compilation (`TreeJit::score`), and
//! the compiled code alone, on the workload of the `tree` bench
//! ([`evojit_jit::workload::expression_trees`]). Prints one JSON object.
//!
//! With `--export DIR` it also writes the workload for another tool to evaluate the very
//! same trees on the very same rows (`scripts/operon/eval_rate.py` does, with Operon):
//! `DIR/trees.json` (the primitive set and every tree as prefix tokens, constant `k` written
//! `#k`), `DIR/data.csv` (columns `x0,x1,y`, shortest round-trip decimals of the f32 values)
//! and `DIR/predictions.f32` (the interpreter's predictions, little-endian f32, tree-major).
//!
//! `cargo run --release -p evojit-jit --example tree_rate -- [--trees 32] [--cases 10000]
//! [--seed 11] [--seconds 1] [--export DIR] [--only interp|jit_with_compile|jit_run]`

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

use evojit_engine::fitness::{FitnessSpec, TargetStats};
use evojit_engine::tree::expr::{TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::Tree;
use evojit_jit::linear::evaluator::fused_entry;
use evojit_jit::tree::TreeJit;
use evojit_jit::tree::expr::{machine_for, translate_instrs};
use evojit_jit::workload::expression_trees;

struct Args {
    trees: usize,
    cases: usize,
    seed: u64,
    seconds: f64,
    export: Option<PathBuf>,
    /// Measure only this one (`interp`, `jit_with_compile`, `jit_run`), for profilers.
    only: Option<String>,
}

fn args() -> Result<Args, String> {
    let mut a = Args { trees: 32, cases: 10_000, seed: 11, seconds: 1.0, export: None, only: None };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let bad = |v: &str| format!("{flag} {v}: not a valid value");
        match flag.as_str() {
            "--trees" => a.trees = value()?.parse().map_err(|_| bad("?"))?,
            "--cases" => a.cases = value()?.parse().map_err(|_| bad("?"))?,
            "--seed" => a.seed = value()?.parse().map_err(|_| bad("?"))?,
            "--seconds" => a.seconds = value()?.parse().map_err(|_| bad("?"))?,
            "--export" => a.export = Some(PathBuf::from(value()?)),
            "--only" => a.only = Some(value()?),
            other => return Err(format!("unknown flag {other}")),
        }
    }
    if a.trees == 0 || a.cases == 0 || !a.seconds.is_finite() || a.seconds <= 0.0 {
        return Err("--trees, --cases and --seconds must be positive".into());
    }
    Ok(a)
}

fn main() {
    let a = args().unwrap_or_else(|e| {
        eprintln!("tree_rate: {e}");
        std::process::exit(2)
    });
    let (set, trees, cases) = expression_trees(a.trees, a.cases, a.seed);
    let refs: Vec<&Tree> = trees.iter().collect();
    let nodes: usize = trees.iter().map(Tree::len).sum();
    let target = TargetStats::of(&cases);
    let spec = FitnessSpec::scaled_mse();
    let interp = TreeInterpreter::default();
    let jit = TreeJit::new();
    let machine = machine_for(&set).expect("an expression set");
    let codes: Vec<_> =
        trees.iter().map(|t| translate_instrs(t, &set, &machine).expect("translates")).collect();
    let code_refs: Vec<&[_]> = codes.iter().map(Vec::as_slice).collect();
    let compiled = jit
        .jit
        .compile_for_cases::<f32>(&machine, &code_refs, fused_entry(&spec), a.cases)
        .expect("compiles");
    if let Some(dir) = &a.export {
        export(dir, &set, &trees, &cases, &interp).unwrap_or_else(|e| {
            eprintln!("tree_rate: {}: {e}", dir.display());
            std::process::exit(1)
        });
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
    let budget = Duration::from_secs_f64(a.seconds);
    let work = (nodes * a.cases) as f64;
    let mut out = format!(
        "{{\"trees\": {}, \"nodes\": {nodes}, \"cases\": {}, \"threads\": 1",
        a.trees, a.cases
    );
    let mut measure = |name: &str, f: &mut (dyn FnMut() + Send)| {
        if a.only.as_deref().is_some_and(|o| o != name) {
            return;
        }
        let s = pool.install(|| median_pass(budget, f));
        let _ = write!(
            out,
            ", \"{name}\": {{\"median_seconds_per_pass\": {s:e}, \"node_evals_per_second\": {:e}}}",
            work / s
        );
    };
    measure("interp", &mut || {
        std::hint::black_box(interp.score(&set, &refs, &cases, &target, &spec));
    });
    measure("jit_with_compile", &mut || {
        std::hint::black_box(jit.score(&set, &refs, &cases, &target, &spec));
    });
    measure("jit_run", &mut || {
        for p in &compiled {
            std::hint::black_box(p.sums(&cases));
        }
    });
    out.push('}');
    println!("{out}");
}

/// The median seconds of one call of `f` over calls for about `budget` (at least five):
/// robust to the preemptions of a shared machine, and what `eval_rate.py` takes for Operon.
fn median_pass(budget: Duration, f: &mut (dyn FnMut() + Send)) -> f64 {
    f();
    let start = std::time::Instant::now();
    let mut times = Vec::new();
    while times.len() < 5 || start.elapsed() < budget {
        let t = std::time::Instant::now();
        f();
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn export(
    dir: &std::path::Path,
    set: &evojit_engine::tree::PrimitiveSet,
    trees: &[Tree],
    cases: &evojit_engine::Cases<f32>,
    interp: &TreeInterpreter,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tokens: Vec<Vec<String>> =
        trees.iter().map(|t| (0..t.len()).map(|i| t.token(i, set)).collect()).collect();
    let doc = serde_json::json!({ "primitive_set": set, "trees": tokens });
    std::fs::write(dir.join("trees.json"), doc.to_string())?;
    let mut csv = String::from("x0,x1,y\n");
    for c in 0..cases.len() {
        let _ = writeln!(
            csv,
            "{:?},{:?},{:?}",
            cases.inputs[0][c], cases.inputs[1][c], cases.target[c]
        );
    }
    std::fs::write(dir.join("data.csv"), csv)?;
    let mut bytes = Vec::with_capacity(trees.len() * cases.len() * 4);
    for t in trees {
        for v in interp.predict(set, t, cases) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(dir.join("predictions.f32"), bytes)
}
