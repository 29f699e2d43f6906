//! JIT CTRNN / perceptron step functions against the nalgebra reference, bit for bit: random
//! genomes of every controller type, 1..=40 neurons, random trial counts (partial last groups
//! of 4, 8 and 16 trials) and edge inputs (NaN, infinities, signed zeros, subnormals, huge
//! values), on both backends: Cranelift (f32x4) and, on an AVX2 host, the AVX2 emitter with
//! one and with two ymm vectors per value.

use std::sync::Arc;

use evojit_engine::edge::F32_EDGES;
use evojit_engine::neural::{
    Controller, ControllerType, NetParams, NetSpec, Network, NetworkController,
};
use evojit_jit::ctrnn::{CtrnnBackend, CtrnnCompiler, JitController};
use evojit_jit::settings::JitSettings;
use proptest::prelude::*;

fn edge_input() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => 0.0f32..1.0,
        2 => -50.0f32..50.0,
        1 => prop::sample::select(
            F32_EDGES
                .iter()
                .copied()
                .chain([-1.0e-40, 1.0e7, -1.0e7, f32::MAX, f32::MIN, 1.0e6, -1.0e6, 0.5])
                .collect::<Vec<_>>()
        ),
        1 => any::<f32>(),
    ]
}

fn gene() -> impl Strategy<Value = f64> {
    prop_oneof![8 => 0.0f64..=1.0, 1 => prop::sample::select(vec![0.0, 1.0, 0.5])]
}

#[derive(Debug, Clone)]
struct Case {
    spec: NetSpec,
    genes: Vec<f64>,
    trials: usize,
    /// `[step][trial][input]`.
    inputs: Vec<Vec<Vec<f32>>>,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::sample::select(ControllerType::NETWORKS.to_vec()),
        1usize..=16,
        0usize..=30,
        1usize..=10,
        1usize..=20,
        1usize..=12,
    )
        .prop_filter("1..=40 neurons", |(_, _, h, o, _, _)| h + o <= 40)
        .prop_flat_map(|(t, i, h, o, trials, steps)| {
            let spec = NetSpec::new(t, i, h, o);
            (
                Just(spec),
                prop::collection::vec(gene(), spec.num_genes()),
                Just(trials),
                prop::collection::vec(
                    prop::collection::vec(prop::collection::vec(edge_input(), i), trials),
                    steps,
                ),
            )
        })
        .prop_map(|(spec, genes, trials, inputs)| Case { spec, genes, trials, inputs })
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn check(compiler: &CtrnnCompiler, c: &Case) -> Result<(), TestCaseError> {
    let params = NetParams::from_genome(&c.spec, &c.genes).unwrap();
    let net = Network::new(params.clone());
    let jit = compiler.compile(&params).unwrap();
    let mut batch = jit.batch(c.trials);
    let mut states: Vec<_> = (0..c.trials).map(|_| net.state()).collect();
    let mut out = vec![0.0; c.spec.num_outputs];
    for (s, step) in c.inputs.iter().enumerate() {
        for (t, x) in step.iter().enumerate() {
            batch.set_inputs(t, x);
        }
        jit.step(&mut batch);
        for (t, x) in step.iter().enumerate() {
            net.step(&mut states[t], x, &mut out);
            prop_assert_eq!(
                bits(&batch.state(t)),
                bits(states[t].y.as_slice()),
                "state, step {} trial {}",
                s,
                t
            );
            prop_assert_eq!(bits(&batch.outputs(t)), bits(&out), "outputs, step {} trial {}", s, t);
            prop_assert!(out.iter().all(|o| (0.0..=1.0).contains(o)));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jit_matches_reference(c in case()) {
        thread_local! {
            static DEFAULT: CtrnnCompiler = CtrnnCompiler::new().unwrap();
        }
        DEFAULT.with(|compiler| check(compiler, &c))?;
    }

}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Backend, interleave (for AVX2 code: 8 or 16 trials per iteration) and register
    /// allocator change the code, never the results.
    #[test]
    fn other_settings_match_too(
        c in case(),
        interleave in 1usize..=3,
        single_pass: bool,
        x86: bool,
    ) {
        let settings = JitSettings { single_pass, x86, ..JitSettings::default() };
        let compiler = CtrnnCompiler::with(&settings, interleave).unwrap();
        check(&compiler, &c)?;
    }
}

/// The default compiler is the AVX2 emitter wherever the host has AVX2 (so the property
/// tests above test it), and Cranelift when asked or without AVX2.
#[test]
fn backends_are_chosen_by_host_and_settings() {
    let avx2 = cfg!(target_arch = "x86_64") && {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx2")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    };
    let default = CtrnnCompiler::new().unwrap().backend();
    if avx2 {
        assert_eq!(default, CtrnnBackend::Avx2);
    } else {
        println!("host without AVX2: only the Cranelift backend is tested");
        assert_eq!(default, CtrnnBackend::Cranelift);
    }
    let settings = JitSettings { x86: false, ..JitSettings::default() };
    assert_eq!(CtrnnCompiler::with(&settings, 4).unwrap().backend(), CtrnnBackend::Cranelift);
}

#[test]
fn jit_controller_drives_like_the_reference_controller() {
    let spec = NetSpec::new(ControllerType::CtrnnFR, 5, 4, 2);
    let genes: Vec<f64> = (0..spec.num_genes()).map(|i| (i as f64 * 0.618).fract()).collect();
    let params = NetParams::from_genome(&spec, &genes).unwrap();
    let compiled = Arc::new(CtrnnCompiler::new().unwrap().compile(&params).unwrap());
    let mut jit = JitController::new(compiled);
    let mut reference = NetworkController::new(Network::new(params));
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    let mut moved = false;
    for step in 0..50 {
        if step == 25 {
            jit.reset();
            reference.reset();
        }
        let sensors: Vec<f32> = (0..5).map(|k| ((step * 7 + k) % 11) as f32 / 10.0).collect();
        jit.step(&sensors, &mut a);
        reference.step(&sensors, &mut b);
        assert_eq!(bits(&a), bits(&b), "step {step}");
        assert_eq!(bits(&jit.state()), bits(reference.state().y.as_slice()));
        moved |= a != [0.5, 0.5];
    }
    assert!(moved, "outputs never left 0.5: the test would not see a wrong network");
}
