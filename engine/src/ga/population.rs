//! The population: what is saved to resume a run (checkpoint) and loaded back.

use serde::{Deserialize, Serialize};

use super::params::GaParams;

/// The genomes of one generation, not yet evaluated. With the run's seed and parameters this
/// is the whole state of the GA: breeding draws from a generator seeded by (seed,
/// `generation`), so no generator state needs saving.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Population {
    /// Index of the generation these genomes belong to (0 for the random initial one).
    pub generation: u64,
    pub genomes: Vec<Vec<f64>>,
}

/// Why a saved population does not fit the parameters it is resumed with.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PopulationError {
    #[error("population has {found} genomes, population_size is {expected}")]
    Size { found: usize, expected: usize },
    #[error("genome {index} has {found} genes, num_genes is {expected}")]
    Genes { index: usize, found: usize, expected: usize },
    #[error("genome {index}, gene {gene} = {value}: allowed [{lo}, {hi}]")]
    Range { index: usize, gene: usize, value: f64, lo: f64, hi: f64 },
}

impl Population {
    /// Checks that every genome has the right length and genes within range.
    pub fn check(&self, p: &GaParams) -> Result<(), PopulationError> {
        if self.genomes.len() != p.population_size {
            return Err(PopulationError::Size {
                found: self.genomes.len(),
                expected: p.population_size,
            });
        }
        for (index, g) in self.genomes.iter().enumerate() {
            if g.len() != p.num_genes {
                return Err(PopulationError::Genes {
                    index,
                    found: g.len(),
                    expected: p.num_genes,
                });
            }
            let (lo, hi) = (p.lowest_gene_value, p.highest_gene_value);
            if let Some((gene, &value)) =
                g.iter().enumerate().find(|(_, v)| !(lo..=hi).contains(*v))
            {
                return Err(PopulationError::Range { index, gene, value, lo, hi });
            }
        }
        Ok(())
    }
}
