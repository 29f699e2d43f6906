//! CTRNN and perceptron step functions compiled to native code (Cranelift or AVX2).
//!
//! A network's evolved numbers (weights, biases, gains, Euler factors) become constants of
//! one function that advances every trial of a [`CtrnnBatch`] by one step. Trials are lanes
//! of vectors (f32x4 for Cranelift): a vector instruction steps four trials running the same network (the
//! thesis evaluates each genome over many trials and robots, §4), and `interleave` groups of
//! four are computed side by side in one loop iteration so that independent sums hide each
//! other's latency.
//!
//! The code performs exactly the operations of `evojit_engine::neural::Network::step`, in the
//! same order (the sums fold left in nalgebra's order; the sigmoid is the engine's basic-ops
//! approximation; clamps are `fcmp` + `bitselect` like the reference's compare-and-select),
//! and none of them is fused, so results are bit-identical lane by lane; the differential
//! tests in `tests/tests/ctrnn_*.rs` and the fuzz target `ctrnn` check it.
//!
//! Two backends ([`CtrnnBackend`]) emit such functions: Cranelift IR (f32x4, any host
//! Cranelift supports) and, on x86-64 hosts with AVX2, machine code written directly with the
//! x86 tier's assembler (`x86`: 256-bit vectors, 8 or 16 trials per iteration, the sums tiled
//! over neurons so that each source vector is loaded once per tile). The AVX2 one is the
//! default where the host has it ([`crate::settings::JitSettings::x86`] chooses); both
//! compute the same bits.
//!
//! Compiled functions live in the shared [`crate::arena`]: a batch of networks compiled
//! together shares one code module, freed when the last of its [`CompiledNet`]s is dropped.

mod batch;
mod codegen;
mod compiler;
mod controller;
mod x86;

pub use batch::{CtrnnBatch, LANES};
pub use compiler::{
    BREAK_EVEN_AVX2, BREAK_EVEN_CRANELIFT, CompiledNet, CtrnnBackend, CtrnnCompiler, CtrnnJitError,
};
pub use controller::JitController;

/// Steps `trials` trials of a fixed-genome network of `spec` `steps`
/// times on `compiler`'s code and on the reference, asserting the same bits each step.
#[cfg(test)]
fn assert_matches_reference(
    compiler: &CtrnnCompiler,
    spec: evojit_engine::neural::NetSpec,
    trials: usize,
    steps: usize,
) {
    use evojit_engine::neural::{NetParams, Network};
    let genes: Vec<f64> = (0..spec.num_genes()).map(|i| (i as f64 * 0.618).fract()).collect();
    let p = NetParams::from_genome(&spec, &genes).unwrap();
    let jit = compiler.compile(&p).unwrap();
    let net = Network::new(p);
    let mut batch = jit.batch(trials);
    let mut states: Vec<_> = (0..trials).map(|_| net.state()).collect();
    let mut want = vec![vec![0.0; spec.num_outputs]; trials];
    let t = spec.robot_controller_type;
    for step in 0..steps {
        for (trial, st) in states.iter_mut().enumerate() {
            let x: Vec<f32> = (0..spec.num_inputs)
                .map(|k| ((step * 7 + k * 3 + trial) % 11) as f32 / 5.0 - 1.0)
                .collect();
            batch.set_inputs(trial, &x);
            net.step(st, &x, &mut want[trial]);
        }
        jit.step(&mut batch);
        for (trial, st) in states.iter().enumerate() {
            assert_eq!(batch.outputs(trial), want[trial], "{t:?} step {step}");
            assert_eq!(batch.state(trial), st.y.as_slice(), "{t:?} step {step}");
        }
    }
}
