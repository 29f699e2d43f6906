//! The evolved controller of every robot of an individual's evaluations, on the configured
//! backend: the nalgebra reference (`interp`, one [`Network`] state per robot) or the JIT
//! (`jit`: one [`CompiledNet`] stepping a [`CtrnnBatch`] whose lanes are all those robots).
//! Both compute the same bits (the JIT's differential tests), so the choice changes speed,
//! never results.

use evojit_engine::BackendKind;
use evojit_engine::neural::{NetParams, NetSpec, NetState, Network};
use evojit_jit::ctrnn::{CompiledNet, CtrnnBatch, CtrnnCompiler};

/// A genome's network over `lanes` robots.
pub enum Brain {
    Reference { net: Network, states: Vec<NetState>, inputs: Vec<Vec<f32>>, outputs: Vec<Vec<f32>> },
    Jit { net: CompiledNet, batch: CtrnnBatch, outputs: Vec<Vec<f32>> },
}

/// Whether `kind` compiles: `jit`, or `auto` when a compiler for the host exists.
pub fn compiles(kind: BackendKind, compiler: Option<&CtrnnCompiler>) -> bool {
    match kind {
        BackendKind::Interp => false,
        BackendKind::Jit | BackendKind::Auto => compiler.is_some(),
    }
}

impl Brain {
    pub fn new(
        spec: &NetSpec,
        genome: &[f64],
        lanes: usize,
        kind: BackendKind,
        compiler: Option<&CtrnnCompiler>,
    ) -> anyhow::Result<Brain> {
        let params = NetParams::from_genome(spec, genome)?;
        let outputs = vec![vec![0.0; spec.num_outputs]; lanes];
        if compiles(kind, compiler) {
            let compiler = compiler.expect("checked by compiles");
            let net = compiler.compile(&params)?;
            let batch = net.batch(lanes);
            return Ok(Brain::Jit { net, batch, outputs });
        }
        if kind == BackendKind::Jit {
            anyhow::bail!(
                "backend = \"jit\": no CTRNN compiler for this host (use interp or auto)"
            );
        }
        let net = Network::new(params);
        let states = (0..lanes).map(|_| net.state()).collect();
        let inputs = vec![vec![0.0; spec.num_inputs]; lanes];
        Ok(Brain::Reference { net, states, inputs, outputs })
    }

    pub fn set_inputs(&mut self, lane: usize, values: &[f32]) {
        match self {
            Brain::Reference { inputs, .. } => inputs[lane].copy_from_slice(values),
            Brain::Jit { batch, .. } => batch.set_inputs(lane, values),
        }
    }

    /// One step of every lane.
    pub fn step(&mut self) {
        match self {
            Brain::Reference { net, states, inputs, outputs } => {
                for ((st, i), o) in states.iter_mut().zip(inputs.iter()).zip(outputs.iter_mut()) {
                    net.step(st, i, o);
                }
            }
            Brain::Jit { net, batch, outputs } => {
                net.step(batch);
                for (lane, o) in outputs.iter_mut().enumerate() {
                    o.copy_from_slice(&batch.outputs(lane));
                }
            }
        }
    }

    /// Lane `lane`'s motor values after the last step.
    pub fn outputs(&self, lane: usize) -> &[f32] {
        match self {
            Brain::Reference { outputs, .. } | Brain::Jit { outputs, .. } => &outputs[lane],
        }
    }
}
