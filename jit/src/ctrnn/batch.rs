//! The memory a compiled step function works on: states, inputs and outputs of many trials.

use evojit_engine::neural::NetSpec;

/// Trials per vector.
pub const LANES: usize = 4;

/// States, inputs and outputs of `trials` trials of one network shape, in groups of
/// [`LANES`] trials: value `k` of trial `t` is at `((t / 4) · K + k) · 4 + t % 4` (K values
/// per trial), so that a group's values are contiguous vectors. The number of groups is
/// padded to a multiple of the compiled function's interleave; padding lanes compute on zero
/// inputs and are never read back.
#[derive(Clone, Debug, PartialEq)]
pub struct CtrnnBatch {
    spec: NetSpec,
    trials: usize,
    groups: usize,
    /// `y` of every neuron (hidden, then outputs).
    pub(super) state: Vec<f32>,
    pub(super) inputs: Vec<f32>,
    pub(super) outputs: Vec<f32>,
}

fn at(group_size: usize, trial: usize, k: usize) -> usize {
    ((trial / LANES) * group_size + k) * LANES + trial % LANES
}

impl CtrnnBatch {
    /// A batch of `trials` trials in zero state, groups padded to a multiple of `interleave`.
    pub fn new(spec: &NetSpec, trials: usize, interleave: usize) -> CtrnnBatch {
        let groups = trials.div_ceil(LANES).next_multiple_of(interleave.max(1));
        let lanes = groups * LANES;
        CtrnnBatch {
            spec: *spec,
            trials,
            groups,
            state: vec![0.0; lanes * spec.num_neurons()],
            inputs: vec![0.0; lanes * spec.num_inputs],
            outputs: vec![0.0; lanes * spec.num_outputs],
        }
    }

    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }

    pub fn trials(&self) -> usize {
        self.trials
    }

    /// Groups of four lanes, padding included.
    pub fn groups(&self) -> usize {
        self.groups
    }

    /// Every state back to 0 (start of new trials).
    pub fn reset(&mut self) {
        self.state.fill(0.0);
    }

    /// Sets trial `trial`'s sensor values.
    pub fn set_inputs(&mut self, trial: usize, values: &[f32]) {
        assert!(trial < self.trials && values.len() == self.spec.num_inputs);
        for (k, &v) in values.iter().enumerate() {
            self.inputs[at(self.spec.num_inputs, trial, k)] = v;
        }
    }

    /// Trial `trial`'s motor values after the last step.
    pub fn outputs(&self, trial: usize) -> Vec<f32> {
        assert!(trial < self.trials);
        (0..self.spec.num_outputs)
            .map(|o| self.outputs[at(self.spec.num_outputs, trial, o)])
            .collect()
    }

    /// Trial `trial`'s neuron states.
    pub fn state(&self, trial: usize) -> Vec<f32> {
        assert!(trial < self.trials);
        let n = self.spec.num_neurons();
        (0..n).map(|k| self.state[at(n, trial, k)]).collect()
    }
}
