//! Tuci's GA end to end: purge and elitism, reproducibility across thread counts, resuming
//! from a saved population, and optimisation of a simple function.

use evojit_engine::ga::{Ga, GaParams, Population};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Fitness with per-individual noise drawn from the individual's seed.
fn noisy_sphere(g: &[f64], seed: u64) -> f64 {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    -g.iter().map(|x| (x - 0.7).powi(2)).sum::<f64>() + 0.01 * rng.random::<f64>()
}

fn run(threads: usize, generations: usize) -> (Population, Vec<f64>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut ga = Ga::new(GaParams::tuci(20, 10), 42).unwrap();
        let best = (0..generations).map(|_| ga.step(&noisy_sphere).best_fitness()).collect();
        (ga.population().clone(), best)
    })
}

#[test]
fn same_seed_same_run_whatever_the_thread_count() {
    let (p1, b1) = run(1, 15);
    let (p4, b4) = run(4, 15);
    assert_eq!(p1, p4);
    assert_eq!(b1, b4);
    assert_ne!(run(1, 1).0, Ga::new(GaParams::tuci(20, 10), 43).unwrap().population().clone());
}

#[test]
fn resuming_from_a_saved_population_continues_the_same_run() {
    let params = GaParams::tuci(20, 10);
    let mut whole = Ga::new(params.clone(), 7).unwrap();
    let mut first = Ga::new(params.clone(), 7).unwrap();
    for _ in 0..6 {
        whole.step(&noisy_sphere);
        first.step(&noisy_sphere);
    }
    let saved = serde_json::to_string(first.population()).unwrap();
    let loaded: Population = serde_json::from_str(&saved).unwrap();
    let mut resumed = Ga::resume(params.clone(), 7, loaded).unwrap();
    for _ in 0..6 {
        assert_eq!(whole.step(&noisy_sphere), resumed.step(&noisy_sphere));
    }
    assert_eq!(whole.population(), resumed.population());
    let mut short = first.population().clone();
    short.genomes[3].pop();
    let e = Ga::resume(params, 7, short).unwrap_err();
    assert_eq!(e.to_string(), "cannot resume: genome 3 has 9 genes, num_genes is 10");
}

#[test]
fn the_worst_are_purged_and_the_elite_copied() {
    // One gene, fitness −g: genomes 0.8 and 0.9 are the worst 20 % of ten.
    let mut params = GaParams::tuci(10, 1);
    params.prob_mutation = 0.0;
    let genomes: Vec<Vec<f64>> = (0..10).rev().map(|i| vec![i as f64 / 10.0]).collect();
    let mut ga = Ga::resume(params, 1, Population { generation: 0, genomes }).unwrap();
    let report = ga.step(&|g: &[f64], _| -g[0]);
    assert_eq!(report.best_genome, vec![0.0]);
    assert_eq!(report.best_index, 9);
    let next = &ga.population().genomes;
    assert_eq!(&next[..3], &[vec![0.0], vec![0.1], vec![0.2]], "elite first, unchanged");
    assert!(next.iter().all(|g| g[0] < 0.75), "purged genomes reproduced: {next:?}");
    assert_eq!(ga.population().generation, 1);
}

#[test]
fn elitism_keeps_the_best_and_the_ga_optimises() {
    let mut ga = Ga::new(GaParams::tuci(20, 10), 3).unwrap();
    let f = |g: &[f64], _| -g.iter().map(|x| (x - 0.7).powi(2)).sum::<f64>();
    let first = ga.step(&f).best_fitness();
    let mut best = first;
    for _ in 0..80 {
        let r = ga.step(&f);
        assert!(r.best_fitness() >= best, "elitism lost the best");
        assert!(r.fitness.iter().all(|x| x.is_finite()));
        best = r.best_fitness();
        for g in &ga.population().genomes {
            assert!(g.iter().all(|x| (0.0..=1.0).contains(x)));
        }
    }
    // A random genome scores ≈ −1.2; a good one is near 0.
    assert!(best > -0.05 && best > first + 0.3, "first {first}, best {best}");
}
