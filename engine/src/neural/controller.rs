//! The `Controller` trait: what a robot's brain is to the simulator.

/// Maps sensor readings to motor commands once per simulation step (§3.3.7), possibly
/// keeping state between steps (CTRNNs do).
pub trait Controller: Send {
    /// Number of sensor values `step` expects.
    fn num_inputs(&self) -> usize;
    /// Number of motor values `step` writes.
    fn num_outputs(&self) -> usize;
    /// Forgets the state of earlier steps (start of a new trial).
    fn reset(&mut self);
    /// One step: reads `sensors` (length `num_inputs`), writes `motors` (length
    /// `num_outputs`).
    fn step(&mut self, sensors: &[f32], motors: &mut [f32]);
}
