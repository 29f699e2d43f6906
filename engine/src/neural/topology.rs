//! Network types and their connections: which neuron layers feed which (§3.3.7.1, Table 2).
//!
//! Neurons are inputs (the sensor values), `num_net_hidden` hidden neurons and the outputs
//! (the motor values). The thesis names the types but not their wiring; ours, in the order
//! the weighted sums fold their source blocks:
//!
//! | `robot_controller_type` | hidden ← | outputs ← |
//! |---|---|---|
//! | `Perceptron` (feed-forward, no state) | inputs | hidden |
//! | `CtrnnML` (multi-layer) | inputs | hidden |
//! | `CtrnnML_iho` (also input → output) | inputs | inputs, hidden |
//! | `CtrnnML_irho` (recurrent hidden layer) | inputs, hidden | hidden |
//! | `CtrnnFR` (fully recurrent) | inputs, hidden, outputs | inputs, hidden, outputs |
//!
//! With `num_net_hidden` = 0 the hidden layer and every block from it disappear; outputs
//! of `Perceptron`, `CtrnnML` and `CtrnnML_irho` then read the inputs directly.
//! `num_net_hidden` is the number of hidden neurons: the thesis' table calls it the number
//! of hidden layers, but its experiments set it to 2 and 4 for single-layer networks.

use serde::{Deserialize, Serialize};

/// Table 2's `robot_controller_type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ControllerType {
    Perceptron,
    CtrnnML,
    #[serde(rename = "CtrnnML_iho")]
    CtrnnMLIho,
    #[serde(rename = "CtrnnML_irho")]
    CtrnnMLIrho,
    CtrnnFR,
    /// Driven by a person from the keyboard (§3.3.7.2); has no genome.
    RemoteController,
}

impl ControllerType {
    /// The evolvable network types.
    pub const NETWORKS: [ControllerType; 5] = [
        ControllerType::Perceptron,
        ControllerType::CtrnnML,
        ControllerType::CtrnnMLIho,
        ControllerType::CtrnnMLIrho,
        ControllerType::CtrnnFR,
    ];

    /// The name in parameter files.
    pub fn name(self) -> &'static str {
        match self {
            ControllerType::Perceptron => "Perceptron",
            ControllerType::CtrnnML => "CtrnnML",
            ControllerType::CtrnnMLIho => "CtrnnML_iho",
            ControllerType::CtrnnMLIrho => "CtrnnML_irho",
            ControllerType::CtrnnFR => "CtrnnFR",
            ControllerType::RemoteController => "RemoteController",
        }
    }

    /// Whether neurons have CTRNN dynamics (gain, time constant, state carried over).
    pub fn is_ctrnn(self) -> bool {
        !matches!(self, ControllerType::Perceptron | ControllerType::RemoteController)
    }
}

/// A layer of non-input neurons.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layer {
    Hidden,
    Output,
}

/// Where a block of connections comes from: sensor values, or the firing rates of a layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    Input,
    Hidden,
    Output,
}

/// A dense block of connections from every neuron of `source` to every neuron of `target`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Block {
    pub target: Layer,
    pub source: Source,
}

/// A network's shape: type and layer sizes. Evolution fixes it (§3.3.7.1); the genome
/// fills in its numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetSpec {
    pub robot_controller_type: ControllerType,
    pub num_inputs: usize,
    pub num_net_hidden: usize,
    pub num_outputs: usize,
}

/// A network shape that cannot be built: names the field and what is allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("network `{field}` = {value}: allowed {allowed}")]
pub struct NetSpecError {
    pub field: &'static str,
    pub value: String,
    pub allowed: &'static str,
}

/// Largest layer we accept: keeps JIT code size and genome length reasonable.
pub const MAX_LAYER: usize = 1024;

impl NetSpec {
    pub fn new(
        robot_controller_type: ControllerType,
        num_inputs: usize,
        num_net_hidden: usize,
        num_outputs: usize,
    ) -> NetSpec {
        NetSpec { robot_controller_type, num_inputs, num_net_hidden, num_outputs }
    }

    pub fn validate(&self) -> Result<(), NetSpecError> {
        if !self.robot_controller_type.is_ctrnn()
            && self.robot_controller_type != ControllerType::Perceptron
        {
            return Err(NetSpecError {
                field: "robot_controller_type",
                value: self.robot_controller_type.name().into(),
                allowed: "Perceptron, CtrnnML, CtrnnML_iho, CtrnnML_irho, CtrnnFR (a network)",
            });
        }
        for (field, v, min) in [
            ("num_inputs", self.num_inputs, 1),
            ("num_net_hidden", self.num_net_hidden, 0),
            ("num_outputs", self.num_outputs, 1),
        ] {
            if v < min || v > MAX_LAYER {
                let allowed = if min == 0 { "[0, 1024]" } else { "[1, 1024]" };
                return Err(NetSpecError { field, value: v.to_string(), allowed });
            }
        }
        Ok(())
    }

    /// Number of non-input neurons (hidden, then outputs: the order of state vectors).
    pub fn num_neurons(&self) -> usize {
        self.num_net_hidden + self.num_outputs
    }

    /// Number of neurons in a layer.
    pub fn layer_size(&self, l: Layer) -> usize {
        match l {
            Layer::Hidden => self.num_net_hidden,
            Layer::Output => self.num_outputs,
        }
    }

    /// Number of values a source provides.
    pub fn source_size(&self, s: Source) -> usize {
        match s {
            Source::Input => self.num_inputs,
            Source::Hidden => self.num_net_hidden,
            Source::Output => self.num_outputs,
        }
    }

    /// Index of a layer's first neuron in state vectors.
    pub fn layer_offset(&self, l: Layer) -> usize {
        match l {
            Layer::Hidden => 0,
            Layer::Output => self.num_net_hidden,
        }
    }

    /// The blocks feeding `target`, in fold order (see the module table). Empty for an
    /// empty layer; never contains a block from an empty source.
    pub fn blocks_into(&self, target: Layer) -> Vec<Block> {
        use ControllerType as T;
        use Source::{Hidden as H, Input as I, Output as O};
        let hidden = self.num_net_hidden > 0;
        if self.layer_size(target) == 0 {
            return Vec::new();
        }
        let sources: &[Source] = match (self.robot_controller_type, target) {
            (T::Perceptron | T::CtrnnML | T::CtrnnMLIho, Layer::Hidden) => &[I],
            (T::CtrnnMLIrho, Layer::Hidden) => &[I, H],
            (T::CtrnnFR, _) => &[I, H, O],
            (T::Perceptron | T::CtrnnML | T::CtrnnMLIrho, Layer::Output) => {
                if hidden {
                    &[H]
                } else {
                    &[I]
                }
            }
            (T::CtrnnMLIho, Layer::Output) => &[I, H],
            (T::RemoteController, _) => &[],
        };
        sources
            .iter()
            .filter(|&&s| self.source_size(s) > 0)
            .map(|&source| Block { target, source })
            .collect()
    }

    /// Every block: those into the hidden layer, then those into the outputs.
    pub fn blocks(&self) -> Vec<Block> {
        let mut b = self.blocks_into(Layer::Hidden);
        b.extend(self.blocks_into(Layer::Output));
        b
    }

    /// Number of connection weights.
    pub fn num_weights(&self) -> usize {
        self.blocks().iter().map(|b| self.layer_size(b.target) * self.source_size(b.source)).sum()
    }

    /// Genome length: weights, then a bias per neuron, and for CTRNNs a gain and a time
    /// constant per neuron (see [`super::genome`]).
    pub fn num_genes(&self) -> usize {
        let per_neuron = if self.robot_controller_type.is_ctrnn() { 3 } else { 1 };
        self.num_weights() + per_neuron * self.num_neurons()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gene_counts_follow_the_wiring() {
        let s = |t| NetSpec::new(t, 3, 2, 2);
        // Perceptron: 3·2 + 2·2 weights, 4 biases.
        assert_eq!(s(ControllerType::Perceptron).num_genes(), 6 + 4 + 4);
        assert_eq!(s(ControllerType::CtrnnML).num_genes(), 10 + 12);
        assert_eq!(s(ControllerType::CtrnnMLIho).num_genes(), 16 + 12);
        assert_eq!(s(ControllerType::CtrnnMLIrho).num_genes(), 14 + 12);
        // FR: every one of 4 neurons reads 3 inputs and 4 neurons.
        assert_eq!(s(ControllerType::CtrnnFR).num_genes(), 4 * 7 + 12);
        let flat = NetSpec::new(ControllerType::CtrnnML, 3, 0, 2);
        assert_eq!(flat.blocks(), vec![Block { target: Layer::Output, source: Source::Input }]);
    }

    #[test]
    fn bad_shapes_are_named() {
        let e = NetSpec::new(ControllerType::RemoteController, 1, 0, 1).validate().unwrap_err();
        assert_eq!(e.field, "robot_controller_type");
        let e = NetSpec::new(ControllerType::CtrnnFR, 0, 0, 1).validate().unwrap_err();
        assert_eq!(e.to_string(), "network `num_inputs` = 0: allowed [1, 1024]");
        let t: ControllerType = serde_json::from_str("\"CtrnnML_irho\"").unwrap();
        assert_eq!(t, ControllerType::CtrnnMLIrho);
    }
}
