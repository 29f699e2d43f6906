//! Nordin's steady-state algorithm is sequential: one 4-tournament, its two offspring
//! scored and placed, then the next. `gp.batch = 1` must be exactly that loop.

mod common;

use evojit_engine::selection::{distinct, rank_key};
use evojit_engine::{Evolution, GpParams, Objective, Variation, init};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[test]
fn batch_one_is_the_hand_rolled_sequential_loop() {
    let (machine, objective) = common::regression_i32("nordin-square-plus");
    let params = GpParams { population: 60, batch: Some(1), ..GpParams::default() };
    let (seed, steps) = (11, 3);

    let mut evo = Evolution::new(params.clone(), machine.clone(), seed).unwrap();
    for _ in 0..steps {
        evo.step(&objective);
    }

    // The paper's loop, written out: one RNG stream; draw 4 distinct members, the best two
    // breed, their two children replace the worst two (the first child the worst).
    let score = |p: &evojit_engine::Program| {
        let e = objective.score(&[p])[0];
        if e.is_nan() { f64::INFINITY } else { e }
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let n = params.population;
    let mut pop =
        init::random_population(&machine, n, params.init_len_min, params.init_len_max, &mut rng);
    let mut errors: Vec<f64> = pop.iter().map(score).collect();
    let variation = params.variation();
    for _ in 0..steps * n / 2 {
        let mut group = distinct(n, 4, &mut rng);
        group.sort_by(|&a, &b| rank_key(errors[a]).total_cmp(&rank_key(errors[b])));
        let (a, b) = variation.vary(&pop[group[0]], &pop[group[1]], &machine, &mut rng);
        for (slot, child) in [(group[3], a), (group[2], b)] {
            errors[slot] = score(&child);
            pop[slot] = child;
        }
    }
    assert_eq!(evo.population(), &pop[..], "same programs in the same slots");
    let cached: Vec<u64> = evo.errors().iter().map(|e| e.to_bits()).collect();
    let ours: Vec<u64> = errors.iter().map(|e| e.to_bits()).collect();
    assert_eq!(cached, ours, "same cached errors");
    assert_eq!(evo.evaluations(), (n + steps * n) as u64);
}

#[test]
fn batching_is_a_different_but_reproducible_variant() {
    let (machine, objective) = common::regression_i32("nordin-square-plus");
    let run = |batch| {
        let params = GpParams { population: 60, batch: Some(batch), ..GpParams::default() };
        let mut evo = Evolution::new(params, machine.clone(), 11).unwrap();
        evo.step(&objective);
        evo.step(&objective);
        evo.population().to_vec()
    };
    assert_eq!(run(5), run(5), "same seed, same batched run");
    assert_ne!(run(1), run(5), "batches draw their tournaments differently");
}
