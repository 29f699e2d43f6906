//! The GA's parameters with the thesis' names (Table 1), their defaults and their validation.

use serde::{Deserialize, Serialize};

/// Parameters of Tuci's GA. Field names are the thesis' (Table 1); `mutation_sigma` is the
/// standard deviation the thesis gives in the text below the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaParams {
    /// Number of genomes in the population.
    pub population_size: usize,
    /// Number of genes per genome.
    pub num_genes: usize,
    /// Proportion of the population purged every generation without reproducing (0.2).
    #[serde(default = "defaults::prop_sel_out")]
    pub prop_sel_out: f64,
    /// Number of best genomes copied unchanged into the next generation (3).
    #[serde(default = "defaults::num_elite")]
    pub num_elite: usize,
    /// Probability that a child is made by crossover of two parents rather than copied from
    /// one (0.3).
    #[serde(default = "defaults::prob_crossover")]
    pub prob_crossover: f64,
    /// Probability, per gene of a non-elite child, of a Gaussian mutation (0.15).
    #[serde(default = "defaults::prob_mutation")]
    pub prob_mutation: f64,
    /// Standard deviation of the Gaussian mutation (0.1).
    #[serde(default = "defaults::mutation_sigma")]
    pub mutation_sigma: f64,
    /// Lowest value a gene can take (0.0).
    #[serde(default = "defaults::lowest_gene_value")]
    pub lowest_gene_value: f64,
    /// Highest value a gene can take (1.0).
    #[serde(default = "defaults::highest_gene_value")]
    pub highest_gene_value: f64,
}

mod defaults {
    pub fn prop_sel_out() -> f64 {
        0.2
    }
    pub fn num_elite() -> usize {
        3
    }
    pub fn prob_crossover() -> f64 {
        0.3
    }
    pub fn prob_mutation() -> f64 {
        0.15
    }
    pub fn mutation_sigma() -> f64 {
        0.1
    }
    pub fn lowest_gene_value() -> f64 {
        0.0
    }
    pub fn highest_gene_value() -> f64 {
        1.0
    }
}

/// A parameter outside its allowed range: names the field, the value and what is allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("GA parameter `{field}` = {value}: allowed {allowed}")]
pub struct GaParamError {
    pub field: &'static str,
    pub value: String,
    pub allowed: String,
}

impl GaParams {
    /// Table 1's values for the two parameters the experimenter chooses.
    pub fn tuci(population_size: usize, num_genes: usize) -> GaParams {
        GaParams {
            population_size,
            num_genes,
            prop_sel_out: defaults::prop_sel_out(),
            num_elite: defaults::num_elite(),
            prob_crossover: defaults::prob_crossover(),
            prob_mutation: defaults::prob_mutation(),
            mutation_sigma: defaults::mutation_sigma(),
            lowest_gene_value: defaults::lowest_gene_value(),
            highest_gene_value: defaults::highest_gene_value(),
        }
    }

    /// Number of genomes purged each generation: `prop_sel_out × population_size`, rounded
    /// down.
    pub fn num_sel_out(&self) -> usize {
        (self.prop_sel_out * self.population_size as f64).floor() as usize
    }

    /// Number of genomes allowed to reproduce.
    pub fn num_survivors(&self) -> usize {
        self.population_size - self.num_sel_out()
    }

    /// Checks every field; the first violation is returned.
    pub fn validate(&self) -> Result<(), GaParamError> {
        let err =
            |field, value: String, allowed: String| Err(GaParamError { field, value, allowed });
        let unit = |field: &'static str, v: f64, upper_open: bool| {
            let ok = v.is_finite() && v >= 0.0 && if upper_open { v < 1.0 } else { v <= 1.0 };
            if ok {
                Ok(())
            } else {
                err(field, v.to_string(), if upper_open { "[0, 1[" } else { "[0, 1]" }.into())
            }
        };
        if self.population_size < 2 {
            return err("population_size", self.population_size.to_string(), "[2, ...[".into());
        }
        if self.num_genes < 1 {
            return err("num_genes", self.num_genes.to_string(), "[1, ...[".into());
        }
        unit("prop_sel_out", self.prop_sel_out, true)?;
        if self.num_survivors() < 1 {
            return err(
                "prop_sel_out",
                self.prop_sel_out.to_string(),
                format!("a value leaving at least one survivor of {}", self.population_size),
            );
        }
        if self.num_elite > self.num_survivors() {
            return err(
                "num_elite",
                self.num_elite.to_string(),
                format!(
                    "[0, {}] (the survivors of population_size {} after prop_sel_out {})",
                    self.num_survivors(),
                    self.population_size,
                    self.prop_sel_out
                ),
            );
        }
        unit("prob_crossover", self.prob_crossover, false)?;
        unit("prob_mutation", self.prob_mutation, false)?;
        if !(self.mutation_sigma.is_finite() && self.mutation_sigma >= 0.0) {
            return err("mutation_sigma", self.mutation_sigma.to_string(), "[0.0, ...[".into());
        }
        if !self.lowest_gene_value.is_finite() {
            return err(
                "lowest_gene_value",
                self.lowest_gene_value.to_string(),
                "a finite number".into(),
            );
        }
        if !(self.highest_gene_value.is_finite()
            && self.highest_gene_value > self.lowest_gene_value)
        {
            return err(
                "highest_gene_value",
                self.highest_gene_value.to_string(),
                format!("a finite number above lowest_gene_value {}", self.lowest_gene_value),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_1_defaults_validate_and_deserialize() {
        let p = GaParams::tuci(20, 10);
        assert_eq!(p.validate(), Ok(()));
        assert_eq!((p.num_sel_out(), p.num_survivors()), (4, 16));
        let q: GaParams = toml::from_str("population_size = 20\nnum_genes = 10").unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn errors_name_the_field_and_range() {
        let mut p = GaParams::tuci(20, 10);
        p.prob_mutation = 1.5;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "prob_mutation");
        assert_eq!(e.to_string(), "GA parameter `prob_mutation` = 1.5: allowed [0, 1]");
        let mut p = GaParams::tuci(4, 10);
        p.num_elite = 5;
        assert_eq!(p.validate().unwrap_err().field, "num_elite");
        let mut p = GaParams::tuci(20, 10);
        p.highest_gene_value = -1.0;
        assert_eq!(p.validate().unwrap_err().field, "highest_gene_value");
        let e = toml::from_str::<GaParams>("population_size = 2\nnum_genes = 1\nnum_elit = 1")
            .unwrap_err();
        assert!(e.to_string().contains("num_elit"), "{e}");
    }
}
