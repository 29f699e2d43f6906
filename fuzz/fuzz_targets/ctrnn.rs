//! Raw bytes → several networks (type, sizes, genes) and edge inputs → JIT step functions,
//! compiled as one batch by every backend (Cranelift; on an AVX2 host also the AVX2 emitter
//! with 16 and with 8 trials per iteration), against the nalgebra reference, bit for bit,
//! state and outputs.
//!
//! Layout, repeated until the bytes run out (at most 8 networks per input, so compilation
//! is batched as in a generation): 5 header bytes (type, inputs, hidden, outputs, trials ×
//! steps), then one byte per gene (÷ 255), then 4 bytes per input value (raw f32 bits: every
//! NaN payload, infinity, subnormal).
#![no_main]
use evojit_engine::neural::{ControllerType, NetParams, NetSpec, Network};
use evojit_jit::ctrnn::{CtrnnBackend, CtrnnCompiler};
use evojit_jit::settings::JitSettings;
use libfuzzer_sys::fuzz_target;

struct Net {
    params: NetParams,
    trials: usize,
    /// `[step][trial][input]`.
    inputs: Vec<Vec<Vec<f32>>>,
}

fn parse(mut data: &[u8]) -> Vec<Net> {
    let mut nets = Vec::new();
    while data.len() >= 5 && nets.len() < 8 {
        let t = ControllerType::NETWORKS[data[0] as usize % 5];
        let i = 1 + data[1] as usize % 16;
        let h = data[2] as usize % 21;
        let o = 1 + data[3] as usize % (30 - h).min(10);
        let trials = 1 + (data[4] & 0x0f) as usize;
        let steps = 1 + (data[4] >> 4) as usize;
        data = &data[5..];
        let spec = NetSpec::new(t, i, h, o);
        let n = spec.num_genes();
        let genes: Vec<f64> =
            (0..n).map(|k| data.get(k).map_or(0.5, |&b| b as f64 / 255.0)).collect();
        data = &data[n.min(data.len())..];
        let mut word = || {
            let v = if data.len() >= 4 {
                f32::from_le_bytes([data[0], data[1], data[2], data[3]])
            } else {
                0.25
            };
            data = &data[4.min(data.len())..];
            v
        };
        let inputs = (0..steps)
            .map(|_| (0..trials).map(|_| (0..i).map(|_| word()).collect()).collect())
            .collect();
        let params = NetParams::from_genome(&spec, &genes).expect("genes are in [0, 1]");
        nets.push(Net { params, trials, inputs });
    }
    nets
}

fuzz_target!(|data: &[u8]| {
    thread_local! {
        static COMPILERS: Vec<CtrnnCompiler> = {
            let cranelift = JitSettings { single_pass: false, x86: false, ..JitSettings::default() };
            let mut c = vec![CtrnnCompiler::with(&cranelift, 4).expect("host supported")];
            for interleave in [4, 1] {
                let x86 = CtrnnCompiler::with(&JitSettings::default(), interleave).unwrap();
                if x86.backend() == CtrnnBackend::Avx2 {
                    c.push(x86);
                }
            }
            c
        };
    }
    let nets = parse(data);
    if nets.is_empty() {
        return;
    }
    let params: Vec<NetParams> = nets.iter().map(|n| n.params.clone()).collect();
    COMPILERS.with(|compilers| {
        for c in compilers {
            run(&nets, c.compile_batch(&params).expect("compiles"));
        }
    });
});

fn run(nets: &[Net], compiled: Vec<evojit_jit::ctrnn::CompiledNet>) {
    for (net, jit) in nets.iter().zip(&compiled) {
        let reference = Network::new(net.params.clone());
        let mut batch = jit.batch(net.trials);
        let mut states: Vec<_> = (0..net.trials).map(|_| reference.state()).collect();
        let mut out = vec![0.0; net.params.spec.num_outputs];
        for step in &net.inputs {
            for (t, x) in step.iter().enumerate() {
                batch.set_inputs(t, x);
            }
            jit.step(&mut batch);
            for (t, x) in step.iter().enumerate() {
                reference.step(&mut states[t], x, &mut out);
                let same = |a: &[f32], b: &[f32]| {
                    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
                };
                assert!(same(&batch.state(t), states[t].y.as_slice()), "state differs");
                assert!(same(&batch.outputs(t), &out), "outputs differ");
            }
        }
    }
}
