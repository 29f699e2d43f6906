//! Tuci's real-valued genetic algorithm, as Van Lierde's thesis uses it (§2.3, §3.4.2, Table 1).
//!
//! A genome is a fixed-length vector of genes in [`lowest_gene_value`, `highest_gene_value`]
//! (the thesis: [0, 1]); what the genes mean is up to the [`Evaluator`] (for robot
//! controllers: [`crate::neural`]'s direct genome-to-network mapping). One generation
//! ([`Ga::step`]):
//!
//! 1. every genome is evaluated, in parallel (rayon), each with its own seed derived from
//!    the run's seed, the generation and its index, so results do not depend on the thread
//!    count;
//! 2. genomes are ranked by fitness (higher is better); the worst `prop_sel_out` of the
//!    population are purged and may not reproduce;
//! 3. the best `num_elite` are copied unchanged into the next generation (and stay eligible
//!    as parents);
//! 4. every other place is filled by a child of rank-selected survivors: with probability
//!    `prob_crossover` a one-point crossover of two parents, otherwise a copy of one; each of
//!    its genes is then mutated with probability `prob_mutation` by adding a Gaussian variate
//!    (mean 0, σ `mutation_sigma` = 0.1) and clamped to the gene range.
//!
//! The breeding randomness comes from one generator seeded from (seed, generation), so a run
//! resumed from a saved [`Population`] continues exactly as the uninterrupted run would.
//!
//! [`lowest_gene_value`]: GaParams::lowest_gene_value
//! [`highest_gene_value`]: GaParams::highest_gene_value

mod operators;
mod params;
mod population;
mod run;

pub use operators::{Gaussian, mutate, one_point_crossover, rank_select};
pub use params::{GaParamError, GaParams};
pub use population::{Population, PopulationError};
pub use run::{Evaluator, Ga, GaError, GenerationReport, individual_seed};
