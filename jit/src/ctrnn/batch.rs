//! The memory a compiled step function works on: states, inputs and outputs of many trials.

use evojit_engine::neural::NetSpec;

/// Trials per vector of the Cranelift backend (f32x4).
pub const LANES: usize = 4;

/// States, inputs and outputs of `trials` trials of one network shape, in groups of `L`
/// trials ([`Self::lanes`]: [`LANES`] for Cranelift code, 8 or 16 for the AVX2 backend):
/// value `k` of trial `t` is at `((t / L) · K + k) · L + t % L` (K values per trial), so that
/// a group's values are contiguous vectors. The number of groups is padded to a multiple of
/// the compiled function's interleave; padding lanes compute on zero inputs and are never
/// read back.
#[derive(Clone, Debug, PartialEq)]
pub struct CtrnnBatch {
    spec: NetSpec,
    trials: usize,
    lanes: usize,
    groups: usize,
    /// `y` of every neuron (hidden, then outputs).
    pub(super) state: Vec<f32>,
    pub(super) inputs: Vec<f32>,
    pub(super) outputs: Vec<f32>,
    /// Working memory of AVX2 code (one group's source values); empty for Cranelift code.
    pub(super) scratch: Vec<f32>,
}

impl CtrnnBatch {
    /// A batch of `trials` trials in zero state, groups of [`LANES`] padded to a multiple of
    /// `interleave` (the Cranelift backend's layout).
    pub fn new(spec: &NetSpec, trials: usize, interleave: usize) -> CtrnnBatch {
        CtrnnBatch::with_lanes(spec, trials, LANES, interleave, false)
    }

    /// The same with groups of `lanes` trials, and the scratch memory AVX2 code needs if
    /// `scratch`.
    pub(super) fn with_lanes(
        spec: &NetSpec,
        trials: usize,
        lanes: usize,
        interleave: usize,
        scratch: bool,
    ) -> CtrnnBatch {
        let groups = trials.div_ceil(lanes).next_multiple_of(interleave.max(1));
        let total = groups * lanes;
        let sources = spec.num_inputs + spec.num_neurons();
        CtrnnBatch {
            spec: *spec,
            trials,
            lanes,
            groups,
            state: vec![0.0; total * spec.num_neurons()],
            inputs: vec![0.0; total * spec.num_inputs],
            outputs: vec![0.0; total * spec.num_outputs],
            scratch: if scratch { vec![0.0; lanes * sources] } else { Vec::new() },
        }
    }

    fn at(&self, group_size: usize, trial: usize, k: usize) -> usize {
        let l = self.lanes;
        ((trial / l) * group_size + k) * l + trial % l
    }

    pub fn spec(&self) -> &NetSpec {
        &self.spec
    }

    pub fn trials(&self) -> usize {
        self.trials
    }

    /// Groups of [`Self::lanes`] trials, padding included.
    pub fn groups(&self) -> usize {
        self.groups
    }

    /// Trials per group.
    pub fn lanes(&self) -> usize {
        self.lanes
    }

    /// Every state back to 0 (start of new trials).
    pub fn reset(&mut self) {
        self.state.fill(0.0);
    }

    /// Sets trial `trial`'s sensor values.
    pub fn set_inputs(&mut self, trial: usize, values: &[f32]) {
        assert!(trial < self.trials && values.len() == self.spec.num_inputs);
        for (k, &v) in values.iter().enumerate() {
            let i = self.at(self.spec.num_inputs, trial, k);
            self.inputs[i] = v;
        }
    }

    /// Trial `trial`'s motor values after the last step.
    pub fn outputs(&self, trial: usize) -> Vec<f32> {
        assert!(trial < self.trials);
        (0..self.spec.num_outputs)
            .map(|o| self.outputs[self.at(self.spec.num_outputs, trial, o)])
            .collect()
    }

    /// Trial `trial`'s neuron states.
    pub fn state(&self, trial: usize) -> Vec<f32> {
        assert!(trial < self.trials);
        let n = self.spec.num_neurons();
        (0..n).map(|k| self.state[self.at(n, trial, k)]).collect()
    }
}
