//! The evolved controller of every robot of an individual's evaluations, on the configured
//! backend: the nalgebra reference (`interp`, one [`Network`] state per robot) or the JIT
//! (`jit`: one [`CompiledNet`] stepping a [`CtrnnBatch`] whose lanes are all those robots);
//! `auto` compiles when the evaluations are long enough for compiling to pay
//! ([`CtrnnCompiler::pays`]). Both compute the same bits (the JIT's differential tests), so
//! the choice changes speed, never results.

use evojit_engine::BackendKind;
use evojit_engine::neural::{NetParams, NetSpec, NetState, Network};
use evojit_jit::ctrnn::{CompiledNet, CtrnnBatch, CtrnnCompiler};

/// A genome's network over `lanes` robots.
pub enum Brain {
    Reference { net: Network, states: Vec<NetState>, inputs: Vec<Vec<f32>>, outputs: Vec<Vec<f32>> },
    Jit { net: CompiledNet, batch: CtrnnBatch, outputs: Vec<Vec<f32>> },
}

/// Whether `kind` compiles a network stepped `trial_steps` times (lanes × steps): `jit`, or
/// `auto` when a compiler for the host exists and compiling pays for that many.
pub fn compiles(kind: BackendKind, compiler: Option<&CtrnnCompiler>, trial_steps: u64) -> bool {
    match (kind, compiler) {
        (BackendKind::Interp, _) | (_, None) => false,
        (BackendKind::Jit, Some(_)) => true,
        (BackendKind::Auto, Some(c)) => c.pays(trial_steps),
    }
}

impl Brain {
    /// The network of `genome` over `lanes` robots, to be stepped `steps` times.
    pub fn new(
        spec: &NetSpec,
        genome: &[f64],
        lanes: usize,
        steps: u32,
        kind: BackendKind,
        compiler: Option<&CtrnnCompiler>,
    ) -> anyhow::Result<Brain> {
        let params = NetParams::from_genome(spec, genome)?;
        let outputs = vec![vec![0.0; spec.num_outputs]; lanes];
        if compiles(kind, compiler, lanes as u64 * steps as u64) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `auto` runs short evaluations on the reference and long ones compiled; `jit` and
    /// `interp` do as told.
    #[test]
    fn auto_compiles_only_where_it_pays() {
        let c = CtrnnCompiler::new().unwrap();
        let (short, long) = (1, 16 * 256 * 100);
        assert!(!c.pays(short) && c.pays(long));
        assert!(!compiles(BackendKind::Auto, Some(&c), short));
        assert!(compiles(BackendKind::Auto, Some(&c), long));
        assert!(compiles(BackendKind::Jit, Some(&c), short));
        assert!(!compiles(BackendKind::Interp, Some(&c), long));
        assert!(!compiles(BackendKind::Auto, None, long));
    }
}
