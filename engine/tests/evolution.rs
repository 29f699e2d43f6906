//! The evolutionary algorithm: parameter validation, determinism across thread counts,
//! resumption from a checkpoint, non-stationary re-scoring, and end-to-end regression runs
//! on built-in problems.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use evojit_engine::data;
use evojit_engine::objective::FnObjective;
use evojit_engine::{
    Cases, Evolution, FitnessSpec, GpParams, Interpreter, MachineSpec, Objective, Program,
    Regression, SelectionKind, StepReport,
};

fn regression_f32(problem: &str) -> (MachineSpec, Regression<f32>) {
    let p = data::find(problem).unwrap();
    let (train, _) = p.generate(1).unwrap();
    let consts = evojit_engine::machine::ConstantTable::draw(64, 5.0, 1);
    let m = MachineSpec::float(train.names.clone(), vec!["y".into()], consts);
    let cases = Cases::<f32>::from_f64(&train.columns, &train.target).unwrap();
    let r = Regression::new(
        m.clone(),
        Arc::new(Interpreter::default()),
        cases,
        FitnessSpec::scaled_mse(),
    )
    .unwrap();
    (m, r)
}

fn params(population: usize) -> GpParams {
    GpParams { population, ..GpParams::default() }
}

#[test]
fn defaults_are_the_papers() {
    let p = GpParams::default();
    assert_eq!((p.population, p.max_len, p.tournament_size), (1000, 256, 4));
    assert_eq!((p.crossover_rate, p.mutation_rate), (0.9, 0.05));
    assert_eq!(p.selection, SelectionKind::SteadyState);
    assert_eq!(p.effective_batch(), 125);
    assert_eq!(params(100_000).effective_batch(), 512);
    assert_eq!(params(4).effective_batch(), 1);
    p.validate().unwrap();
}

#[test]
fn params_parse_from_toml_and_reject_unknown_fields() {
    let p: GpParams =
        toml::from_str("population = 50\nselection = \"generational\"\nbatch = 3").unwrap();
    assert_eq!(
        (p.population, p.selection, p.batch, p.max_len),
        (50, SelectionKind::Generational, Some(3), 256)
    );
    let e = toml::from_str::<GpParams>("populaton = 50").unwrap_err().to_string();
    assert!(e.contains("populaton"), "{e}");
    let e = toml::from_str::<GpParams>("selection = \"roulette\"").unwrap_err().to_string();
    assert!(e.contains("steady-state"), "{e}");
}

#[test]
fn validation_messages_name_field_and_range() {
    let cases: Vec<(GpParams, &str)> = vec![
        (
            GpParams { crossover_rate: 1.5, ..GpParams::default() },
            "gp.crossover_rate = 1.5: must be in 0..=1",
        ),
        (
            GpParams { mutation_rate: -0.1, ..GpParams::default() },
            "gp.mutation_rate = -0.1: must be in 0..=1",
        ),
        (
            GpParams { immediate_rate: f64::NAN, ..GpParams::default() },
            "gp.immediate_rate = NaN: must be in 0..=1",
        ),
        (params(3), "gp.population = 3: must be in 4..=10000000"),
        (
            GpParams { max_len: 2000, ..GpParams::default() },
            "gp.max_len = 2000: must be in 1..=1024",
        ),
        (
            GpParams { init_len_max: 300, ..GpParams::default() },
            "gp.init_len_max = 300: must be in 1..=256",
        ),
        (
            GpParams { init_len_min: 0, ..GpParams::default() },
            "gp.init_len_min = 0: must be in 1..=256",
        ),
        (
            GpParams { tournament_size: 3, ..GpParams::default() },
            "gp.tournament_size = 3: must be in 4..=1000",
        ),
        (
            GpParams { batch: Some(251), ..GpParams::default() },
            "gp.batch = 251: must be in 1..=250",
        ),
        (
            GpParams {
                selection: SelectionKind::Generational,
                elitism: 1000,
                ..GpParams::default()
            },
            "gp.elitism = 1000: must be in 0..=999",
        ),
    ];
    for (p, want) in cases {
        let got = p.validate().unwrap_err().to_string();
        assert!(got.starts_with(want), "got {got:?}, want prefix {want:?}");
    }
}

fn run(seed: u64, steps: usize, threads: usize, p: GpParams) -> (Vec<StepReport>, Program, String) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let (m, r) = regression_f32("koza-1");
        let mut evo = Evolution::new(p, m, seed).unwrap();
        let reports = (0..steps).map(|_| evo.step(&r)).collect();
        (reports, evo.best().0.clone(), evo.to_json())
    })
}

#[test]
fn same_seed_same_run_with_one_or_two_threads() {
    for selection in [SelectionKind::SteadyState, SelectionKind::Generational] {
        let p = GpParams { population: 200, selection, ..GpParams::default() };
        let a = run(7, 4, 1, p.clone());
        let b = run(7, 4, 2, p.clone());
        assert_eq!(a.1, b.1);
        assert_eq!(a.2, b.2, "whole state identical");
        for (x, y) in a.0.iter().zip(&b.0) {
            assert_eq!(format!("{x:?}"), format!("{y:?}"));
        }
        let c = run(8, 4, 2, p);
        assert_ne!(a.2, c.2, "another seed gives another run");
    }
}

#[test]
fn resumed_run_equals_uninterrupted_run() {
    let (m, r) = regression_f32("koza-1");
    let p = params(120);
    let mut whole = Evolution::new(p.clone(), m.clone(), 3).unwrap();
    for _ in 0..6 {
        whole.step(&r);
    }
    let mut first = Evolution::new(p, m, 3).unwrap();
    for _ in 0..3 {
        first.step(&r);
    }
    let json = first.to_json();
    drop(first);
    let mut resumed = Evolution::from_json(&json).unwrap();
    for _ in 0..3 {
        resumed.step(&r);
    }
    assert_eq!(resumed.to_json(), whole.to_json());
    assert_eq!(resumed.evaluations(), whole.evaluations());
    assert_eq!(resumed.best().1.to_bits(), whole.best().1.to_bits());
}

#[test]
fn corrupt_checkpoints_are_rejected() {
    let (m, _) = common::regression_i32("nordin-square-plus");
    let evo = Evolution::new(params(8), m, 1).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&evo.to_json()).unwrap();
    v["population"][2]["code"][0] = serde_json::json!(0u32);
    let e = Evolution::from_json(&v.to_string()).unwrap_err().to_string();
    assert!(e.contains("population[2]") && e.contains("word 0"), "{e}");
    let e = Evolution::from_json("{").unwrap_err().to_string();
    assert!(e.starts_with("checkpoint:"), "{e}");
}

#[test]
fn steady_state_counts_and_never_loses_the_best() {
    let (m, r) = common::regression_i32("nordin-square-plus");
    let mut evo = Evolution::new(params(100), m, 5).unwrap();
    let mut last = f64::INFINITY;
    for s in 1..=5u64 {
        let rep = evo.step(&r);
        assert_eq!(rep.step, s);
        // Initial population once, then population-many offspring per step.
        assert_eq!(rep.evaluations, 100 + 100 * s);
        assert!(rep.best <= last);
        last = rep.best;
        assert!(rep.quartiles[0] <= rep.quartiles[1] && rep.quartiles[1] <= rep.quartiles[2]);
        assert!(rep.best <= rep.quartiles[0]);
        assert!(rep.mean_effective_len <= rep.mean_len);
        assert!(evo.population().iter().all(|p| (1..=256).contains(&p.len())));
    }
}

#[test]
fn generational_with_elitism_keeps_the_best() {
    let (m, r) = common::regression_i32("nordin-square-plus");
    let p = GpParams {
        population: 60,
        selection: SelectionKind::Generational,
        elitism: 2,
        tournament_size: 3,
        ..GpParams::default()
    };
    let mut evo = Evolution::new(p, m, 5).unwrap();
    let mut last = f64::INFINITY;
    for s in 1..=5u64 {
        let rep = evo.step(&r);
        assert_eq!(rep.evaluations, 60 + 58 * s);
        assert!(rep.best <= last);
        last = rep.best;
    }
}

#[test]
fn non_stationary_objective_rescores_competitors() {
    let (m, _) = common::regression_i32("nordin-square-plus");
    let calls = AtomicU64::new(0);
    // The error drifts with every call: only fresh scores are meaningful.
    let obj = FnObjective {
        f: |ps: &[&Program]| {
            let t = calls.fetch_add(1, Ordering::Relaxed) as f64;
            ps.iter().map(|p| p.len() as f64 + t).collect()
        },
        stationary: false,
    };
    assert!(!obj.stationary());
    let mut evo = Evolution::new(params(40), m, 1).unwrap();
    evo.step(&obj);
    // 40 initial + 40 offspring + 4 competitors for each of the 20 tournaments.
    assert_eq!(evo.evaluations(), 40 + 40 + 80);
}

#[test]
fn solves_nordin_square_plus_exactly() {
    let (m, r) = common::regression_i32("nordin-square-plus");
    // Deterministic: this seed solves it in a few steps; most seeds do within 40.
    let mut evo = Evolution::new(params(4000), m.clone(), 3).unwrap();
    let mut steps = 0;
    while evo.best().1 > 0.0 && steps < 100 {
        evo.step(&r);
        steps += 1;
    }
    let (best, err) = evo.best();
    assert_eq!(
        err,
        0.0,
        "not solved in {steps} steps:\n{}",
        evojit_engine::disasm::listing(best, &m, true)
    );
}

#[test]
fn koza_1_reaches_r2_0999() {
    let (m, r) = regression_f32("koza-1");
    let mut evo = Evolution::new(params(1000), m, 2).unwrap();
    let mut r2 = f64::NEG_INFINITY;
    for _ in 0..40 {
        evo.step(&r);
        r2 = r.r_squared(evo.best().0).unwrap();
        if r2 >= 0.999 {
            break;
        }
    }
    assert!(r2 >= 0.999, "R² = {r2}");
    let score = r.score_one(evo.best().0);
    assert!(score.scale.is_some());
}
