//! The direct genome-to-network mapping (§3.4.1): one gene per network value.
//!
//! Genes are in [0, 1] (the GA's default gene range; values outside are clamped) and are
//! scaled linearly, in f64 then rounded to f32, into:
//!
//! | value | range | genes |
//! |---|---|---|
//! | connection weight | [−4, 4] ([`WEIGHT_RANGE`]) | first, block by block in [`NetSpec::blocks`] order, each block row-major (target neuron, then source neuron) |
//! | bias θ | [−4, 4] ([`BIAS_RANGE`]) | then one per neuron, hidden then outputs |
//! | gain g (CTRNNs) | [1, 5] ([`GAIN_RANGE`]) | then one per neuron |
//! | time constant τ (CTRNNs) | [dt, 100·dt], logarithmic | then one per neuron, stored as the Euler factor r = dt/τ = 10^(−2·gene) ∈ [0.01, 1] |
//!
//! Keeping τ ≥ dt keeps the Euler step stable (r ≤ 1: a state moves at most all the way to
//! its target), and the logarithmic scale gives slow and fast neurons equal room.

use super::topology::NetSpec;

pub const WEIGHT_RANGE: (f64, f64) = (-4.0, 4.0);
pub const BIAS_RANGE: (f64, f64) = (-4.0, 4.0);
pub const GAIN_RANGE: (f64, f64) = (1.0, 5.0);
/// τ/dt spans 10^0 ..= 10^`TAU_DECADES`.
pub const TAU_DECADES: f64 = 2.0;

/// A network's evolved numbers, decoded from a genome.
#[derive(Clone, Debug, PartialEq)]
pub struct NetParams {
    pub spec: NetSpec,
    /// One row-major (target × source) matrix per block, in `spec.blocks()` order.
    pub weights: Vec<Vec<f32>>,
    /// Per neuron (hidden, then outputs).
    pub bias: Vec<f32>,
    /// Per neuron; all 1 for `Perceptron` (unused there).
    pub gain: Vec<f32>,
    /// Per neuron, dt/τ; all 1 for `Perceptron` (unused there).
    pub rate: Vec<f32>,
}

/// A genome that does not fit a network.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NetParamsError {
    #[error(transparent)]
    Spec(#[from] super::topology::NetSpecError),
    #[error("genome has {found} genes, the {kind} network needs {expected}")]
    Length { found: usize, expected: usize, kind: &'static str },
    #[error("gene {index} is NaN")]
    NotANumber { index: usize },
}

fn scale(g: f64, (lo, hi): (f64, f64)) -> f32 {
    (lo + (hi - lo) * g) as f32
}

impl NetParams {
    /// Decodes `genes` (length `spec.num_genes()`).
    pub fn from_genome(spec: &NetSpec, genes: &[f64]) -> Result<NetParams, NetParamsError> {
        spec.validate()?;
        if genes.len() != spec.num_genes() {
            return Err(NetParamsError::Length {
                found: genes.len(),
                expected: spec.num_genes(),
                kind: spec.robot_controller_type.name(),
            });
        }
        if let Some(index) = genes.iter().position(|g| g.is_nan()) {
            return Err(NetParamsError::NotANumber { index });
        }
        let mut it = genes.iter().map(|g| g.clamp(0.0, 1.0));
        let mut take = |n: usize, f: &dyn Fn(f64) -> f32| -> Vec<f32> {
            (0..n).map(|_| f(it.next().expect("length checked"))).collect()
        };
        let weights = spec
            .blocks()
            .iter()
            .map(|b| {
                let n = spec.layer_size(b.target) * spec.source_size(b.source);
                take(n, &|g| scale(g, WEIGHT_RANGE))
            })
            .collect();
        let n = spec.num_neurons();
        let bias = take(n, &|g| scale(g, BIAS_RANGE));
        let (gain, rate) = if spec.robot_controller_type.is_ctrnn() {
            (take(n, &|g| scale(g, GAIN_RANGE)), take(n, &|g| 10f64.powf(-TAU_DECADES * g) as f32))
        } else {
            (vec![1.0; n], vec![1.0; n])
        };
        Ok(NetParams { spec: *spec, weights, bias, gain, rate })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neural::topology::ControllerType;

    #[test]
    fn genes_map_to_the_documented_ranges() {
        let spec = NetSpec::new(ControllerType::CtrnnML, 1, 0, 1);
        // One weight, then bias, gain, τ.
        let p = NetParams::from_genome(&spec, &[0.0, 1.0, 0.5, 1.0]).unwrap();
        assert_eq!(p.weights, vec![vec![-4.0]]);
        assert_eq!((p.bias[0], p.gain[0], p.rate[0]), (4.0, 3.0, 0.01));
        let p = NetParams::from_genome(&spec, &[2.0, -1.0, 0.0, 0.0]).unwrap();
        assert_eq!((p.weights[0][0], p.bias[0], p.gain[0], p.rate[0]), (4.0, -4.0, 1.0, 1.0));
        let e = NetParams::from_genome(&spec, &[0.0; 3]).unwrap_err();
        assert_eq!(e.to_string(), "genome has 3 genes, the CtrnnML network needs 4");
        assert!(NetParams::from_genome(&spec, &[0.0, f64::NAN, 0.0, 0.0]).is_err());
    }
}
