//! The JIT behind the `Evaluator` interface: scores equal to the interpreter's, independent of
//! the thread count, and `AutoEvaluator` decisions counted deterministically.

use evojit_engine::evaluator::{BackendKind, Evaluator, InterpPath, Interpreter};
use evojit_engine::fitness::{FitnessSpec, Score, TargetStats};
use evojit_engine::machine::Kind;
use evojit_engine::{Cases, Program, isa};
use evojit_jit::linear::Tier;
use evojit_jit::workload::{Xoshiro256PlusPlus, bench_machine, effective_program, random_cases};
use evojit_jit::{AutoEvaluator, JitEvaluator, evaluator};
use rand::{RngExt, SeedableRng};

fn population(kind: Kind, n: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<Program> {
    let m = bench_machine(kind);
    (0..n)
        .map(|k| {
            if k % 3 == 0 {
                Program::new(
                    (0..rng.random_range(0..60)).map(|_| isa::repair(rng.random(), &m)).collect(),
                )
            } else {
                let len = rng.random_range(1..80);
                Program::new(effective_program(&m, len, rng).iter().map(isa::encode).collect())
            }
        })
        .collect()
}

fn same_scores(a: &[Score], b: &[Score]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.error.to_bits() == y.error.to_bits()
                && x.scale.map(|(p, q)| (p.to_bits(), q.to_bits()))
                    == y.scale.map(|(p, q)| (p.to_bits(), q.to_bits()))
        })
}

fn check_kind<T: evojit_jit::JitValue>(kind: Kind) {
    let m = bench_machine(kind);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let pop = population(kind, 48, &mut rng);
    let refs: Vec<&Program> = pop.iter().collect();
    let interp = Interpreter::new(InterpPath::Batched);
    let jit = JitEvaluator::new();
    for n in [1usize, 13, 64, 301] {
        let cases: Cases<T> = random_cases(&m, n, &mut rng);
        let stats = TargetStats::of(&cases);
        for spec in [
            FitnessSpec::sae(),
            FitnessSpec::scaled_mse(),
            FitnessSpec { metric: evojit_engine::Metric::Mse, linear_scaling: false },
        ] {
            let want = interp.score(&m, &refs, &cases, &stats, &spec);
            let got = jit.score(&m, &refs, &cases, &stats, &spec);
            assert!(same_scores(&want, &got), "{kind:?} n={n} {spec:?}");
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let again = pool.install(|| jit.score(&m, &refs, &cases, &stats, &spec));
                assert!(same_scores(&want, &again), "thread count {threads} changed scores");
            }
        }
        for p in &refs[..8] {
            let want = interp.predict(&m, p, &cases);
            let got = Evaluator::<T>::predict(&jit, &m, p, &cases);
            assert_eq!(format!("{want:?}"), format!("{got:?}"));
        }
    }
}

#[test]
fn jit_scores_match_interpreter_any_thread_count_f32() {
    check_kind::<f32>(Kind::F32);
}

#[test]
fn jit_scores_match_interpreter_any_thread_count_i32() {
    check_kind::<i32>(Kind::I32);
}

#[test]
fn auto_counts_deterministic_decisions() {
    let m = bench_machine(Kind::F32);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let long = Program::new(effective_program(&m, 100, &mut rng).iter().map(isa::encode).collect());
    let short = Program::new(effective_program(&m, 2, &mut rng).iter().map(isa::encode).collect());
    let auto = AutoEvaluator::with_model(JitEvaluator::new(), 0, 100 * 50);
    let cases: Cases<f32> = random_cases(&m, 50, &mut rng);
    let stats = TargetStats::of(&cases);
    let scores =
        auto.score(&m, &[&long, &short, &long], &cases, &stats, &FitnessSpec::scaled_mse());
    let want = Interpreter::default().score(
        &m,
        &[&long, &short, &long],
        &cases,
        &stats,
        &FitnessSpec::scaled_mse(),
    );
    assert!(same_scores(&scores, &want));
    let s = Evaluator::<f32>::stats(&auto);
    // The two copies of `long` are compiled once.
    assert_eq!((s.interpreted, s.compiled), (1, 1));
    assert!(s.compile_ns > 0);
    let cl = Tier::Cranelift;
    assert!(
        auto.should_compile(Kind::F32, cl, 100, 50) && !auto.should_compile(Kind::F32, cl, 2, 50)
    );
    let default = AutoEvaluator::new();
    assert!(
        !default.should_compile(Kind::F32, cl, 256, 1000)
            && default.should_compile(Kind::F32, cl, 256, 20_000)
    );
    assert!(
        !default.should_compile(Kind::I32, cl, 256, 10_000)
            && default.should_compile(Kind::I32, cl, 256, 20_000)
    );
    // The x86 tier compiles so much faster that it pays from a few dozen cases on.
    let d = Tier::X86;
    assert!(
        !default.should_compile(Kind::F32, d, 256, 50)
            && default.should_compile(Kind::F32, d, 256, 100)
    );
    assert!(
        !default.should_compile(Kind::I32, d, 256, 60)
            && default.should_compile(Kind::I32, d, 256, 100)
    );
    assert!(
        !default.should_compile(Kind::F32, d, 16, 60)
            && default.should_compile(Kind::F32, d, 16, 100)
    );
}

/// Each kind is really that backend: named so, and the statistics say which path scored the
/// programs (the interpreter interprets, the JIT compiles, auto compiles only where it pays),
/// with the interpreter's scores everywhere.
#[test]
fn factory_builds_every_backend() {
    let m = bench_machine(Kind::F32);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let programs: Vec<Program> = (0..3)
        .map(|_| {
            Program::new(effective_program(&m, 64, &mut rng).iter().map(isa::encode).collect())
        })
        .collect();
    let refs: Vec<&Program> = programs.iter().collect();
    let spec = FitnessSpec::scaled_mse();
    let (few, many): (Cases<f32>, Cases<f32>) =
        (random_cases(&m, 3, &mut rng), random_cases(&m, 5000, &mut rng));
    let want =
        |c: &Cases<f32>| Interpreter::default().score(&m, &refs, c, &TargetStats::of(c), &spec);
    for kind in [BackendKind::Interp, BackendKind::Jit, BackendKind::Auto] {
        let e = evaluator::<f32>(kind);
        assert_eq!(e.name(), kind.name());
        assert_eq!(evaluator::<i32>(kind).name(), kind.name());
        for cases in [&few, &many] {
            let before = e.stats();
            let got = e.score(&m, &refs, cases, &TargetStats::of(cases), &spec);
            assert!(same_scores(&got, &want(cases)), "{kind:?} on {} cases", cases.len());
            let after = e.stats();
            let compiled = after.compiled - before.compiled;
            let interpreted = after.interpreted - before.interpreted;
            let expect_compiled = match kind {
                BackendKind::Interp => false,
                BackendKind::Jit => true,
                // 64 instructions pay for compiling on 5000 cases, not on 3.
                BackendKind::Auto => cases.len() > 3,
            };
            let n = refs.len() as u64;
            assert_eq!(
                (compiled, interpreted),
                if expect_compiled { (n, 0) } else { (0, n) },
                "{kind:?} on {} cases",
                cases.len()
            );
        }
    }
}

/// The ladder counts every case the code will evaluate: code for one call on 1000 f32 cases
/// gets fewer groups than code for many such calls, and no call count buys groups whose
/// block is larger than a call's cases.
#[test]
fn ladder_weighs_compile_time_against_all_calls() {
    let jit = JitEvaluator::new();
    let groups = |cases: usize, calls: usize| {
        jit.compiler_for(Kind::F32, cases, calls).settings().x86_groups
    };
    assert_eq!(groups(10, 1), 1);
    assert_eq!(groups(10, 1 << 20), 1, "a 10-case call runs one 8-case block and a tail");
    assert_eq!(groups(1000, 1), 2);
    assert!(groups(1000, 1000) > groups(1000, 1));
    assert_eq!(groups(1000, 1000), groups(1_000_000, 1), "the total is what counts");
    assert!(groups(100, 1 << 20) > 1);
    // One call is what `compile_for_cases` compiles for.
    let m = bench_machine(Kind::F32);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let code = effective_program(&m, 32, &mut rng);
    let entry = evojit_jit::Entry::Fused(FitnessSpec::scaled_mse().terms());
    let cases = random_cases::<f32>(&m, 1000, &mut rng);
    let once = jit.compile_for_cases::<f32>(&m, &[&code], entry, 1000).unwrap().pop().unwrap();
    let many =
        jit.compile_for_calls::<f32>(&m, &[&code], entry, 1000, 1000).unwrap().pop().unwrap();
    assert_eq!(once.sums(&cases), many.sums(&cases), "same sums, bit for bit");
}
