//! A compiled network as a single robot's [`Controller`].

use std::sync::Arc;

use evojit_engine::neural::Controller;

use super::batch::CtrnnBatch;
use super::compiler::CompiledNet;

/// One trial of a [`CompiledNet`] (lane 0 of its batch). For many robots or trials running
/// the same network, step a [`CtrnnBatch`] directly instead: that is what the vector lanes
/// are for.
pub struct JitController {
    net: Arc<CompiledNet>,
    batch: CtrnnBatch,
}

impl JitController {
    pub fn new(net: Arc<CompiledNet>) -> JitController {
        let batch = net.batch(1);
        JitController { net, batch }
    }

    /// The neuron states (hidden, then outputs).
    pub fn state(&self) -> Vec<f32> {
        self.batch.state(0)
    }
}

impl Controller for JitController {
    fn num_inputs(&self) -> usize {
        self.net.spec().num_inputs
    }
    fn num_outputs(&self) -> usize {
        self.net.spec().num_outputs
    }
    fn reset(&mut self) {
        self.batch.reset();
    }
    fn step(&mut self, sensors: &[f32], motors: &mut [f32]) {
        self.batch.set_inputs(0, sensors);
        self.net.step(&mut self.batch);
        motors.copy_from_slice(&self.batch.outputs(0));
    }
}
