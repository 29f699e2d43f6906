//! The generation loop: parallel evaluation, ranking, purge, elitism and breeding.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use super::operators::{mutate, one_point_crossover, rank_select};
use super::params::{GaParamError, GaParams};
use super::population::{Population, PopulationError};

/// Scores a genome; higher is better. Called from several threads at once: all randomness
/// must come from `seed` (the individual's own, see [`individual_seed`]).
pub trait Evaluator: Sync {
    fn evaluate(&self, genome: &[f64], seed: u64) -> f64;
}

impl<F: Fn(&[f64], u64) -> f64 + Sync> Evaluator for F {
    fn evaluate(&self, genome: &[f64], seed: u64) -> f64 {
        self(genome, seed)
    }
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed individual `index` of `generation` is evaluated with in a run seeded `seed`.
pub fn individual_seed(seed: u64, generation: u64, index: u64) -> u64 {
    splitmix(splitmix(splitmix(seed) ^ generation) ^ index)
}

// Streams that never collide with an individual's (whose index is below 2^63).
const BREED_STREAM: u64 = u64::MAX;
const INIT_STREAM: u64 = u64::MAX - 1;

/// What one generation's evaluation found.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationReport {
    pub generation: u64,
    /// Fitness of each genome, in population order.
    pub fitness: Vec<f64>,
    /// Index of the best genome (the lowest index among equals).
    pub best_index: usize,
    pub best_genome: Vec<f64>,
}

impl GenerationReport {
    pub fn best_fitness(&self) -> f64 {
        self.fitness[self.best_index]
    }
    pub fn mean_fitness(&self) -> f64 {
        self.fitness.iter().sum::<f64>() / self.fitness.len() as f64
    }
    pub fn min_fitness(&self) -> f64 {
        self.fitness.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// A run of the GA: parameters, seed, and the current (not yet evaluated) population.
#[derive(Clone, Debug)]
pub struct Ga {
    params: GaParams,
    seed: u64,
    population: Population,
}

/// Why a run cannot start or resume.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GaError {
    #[error(transparent)]
    Param(#[from] GaParamError),
    #[error("cannot resume: {0}")]
    Population(#[from] PopulationError),
}

impl Ga {
    /// A fresh run: genes drawn uniformly in the gene range.
    pub fn new(params: GaParams, seed: u64) -> Result<Ga, GaParamError> {
        params.validate()?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(individual_seed(seed, 0, INIT_STREAM));
        let (lo, hi) = (params.lowest_gene_value, params.highest_gene_value);
        let genomes = (0..params.population_size)
            .map(|_| (0..params.num_genes).map(|_| rng.random_range(lo..=hi)).collect())
            .collect();
        Ok(Ga { params, seed, population: Population { generation: 0, genomes } })
    }

    /// Continues a run from a saved population (same parameters and seed ⇒ same future).
    pub fn resume(params: GaParams, seed: u64, population: Population) -> Result<Ga, GaError> {
        params.validate()?;
        population.check(&params)?;
        Ok(Ga { params, seed, population })
    }

    pub fn params(&self) -> &GaParams {
        &self.params
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The population about to be evaluated (save this to checkpoint).
    pub fn population(&self) -> &Population {
        &self.population
    }

    /// Evaluates the current population in parallel, then replaces it by the next one.
    pub fn step(&mut self, evaluator: &impl Evaluator) -> GenerationReport {
        let generation = self.population.generation;
        let fitness: Vec<f64> = self
            .population
            .genomes
            .par_iter()
            .enumerate()
            .map(|(i, g)| evaluator.evaluate(g, individual_seed(self.seed, generation, i as u64)))
            .collect();
        let ranked = rank(&fitness);
        let report = GenerationReport {
            generation,
            best_index: ranked[0],
            best_genome: self.population.genomes[ranked[0]].clone(),
            fitness,
        };
        self.population = Population { generation: generation + 1, genomes: self.breed(&ranked) };
        report
    }

    fn breed(&self, ranked: &[usize]) -> Vec<Vec<f64>> {
        let p = &self.params;
        let genomes = &self.population.genomes;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(individual_seed(
            self.seed,
            self.population.generation,
            BREED_STREAM,
        ));
        let survivors = &ranked[..p.num_survivors()];
        let mut next: Vec<Vec<f64>> =
            survivors[..p.num_elite].iter().map(|&i| genomes[i].clone()).collect();
        while next.len() < p.population_size {
            let a = &genomes[survivors[rank_select(&mut rng, survivors.len())]];
            let mut child = if rng.random_bool(p.prob_crossover) {
                let b = &genomes[survivors[rank_select(&mut rng, survivors.len())]];
                one_point_crossover(&mut rng, a, b)
            } else {
                a.clone()
            };
            mutate(
                &mut rng,
                &mut child,
                p.prob_mutation,
                p.mutation_sigma,
                p.lowest_gene_value,
                p.highest_gene_value,
            );
            next.push(child);
        }
        next
    }
}

/// Indices by fitness, best first; NaN ranks last, ties keep population order.
fn rank(fitness: &[f64]) -> Vec<usize> {
    let key = |i: usize| if fitness[i].is_nan() { f64::NEG_INFINITY } else { fitness[i] };
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| key(b).total_cmp(&key(a)));
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranking_puts_nan_last_and_keeps_ties_in_order() {
        assert_eq!(rank(&[1.0, f64::NAN, 3.0, 1.0]), vec![2, 0, 3, 1]);
    }
}
