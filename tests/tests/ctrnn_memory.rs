//! Compiled CTRNN code is freed with the last network of its batch, on both backends (alone
//! in this binary: the count of live batches is process-wide).

use evojit_engine::neural::{ControllerType, NetParams, NetSpec};
use evojit_jit::arena::live_batches;
use evojit_jit::ctrnn::CtrnnCompiler;
use evojit_jit::settings::JitSettings;

#[test]
fn code_memory_is_freed_with_the_last_network() {
    for x86 in [true, false] {
        let settings = JitSettings { x86, ..JitSettings::default() };
        freed_with_the_last(&CtrnnCompiler::with(&settings, 4).unwrap());
    }
}

fn freed_with_the_last(compiler: &CtrnnCompiler) {
    let spec = NetSpec::new(ControllerType::CtrnnMLIrho, 4, 3, 2);
    let nets: Vec<NetParams> = (0..8)
        .map(|k| NetParams::from_genome(&spec, &vec![k as f64 / 8.0; spec.num_genes()]).unwrap())
        .collect();
    let before = live_batches();
    for _ in 0..20 {
        let mut compiled = compiler.compile_batch(&nets).unwrap();
        assert_eq!(live_batches(), before + 1);
        let last = compiled.pop().unwrap();
        drop(compiled);
        let mut b = last.batch(3);
        last.step(&mut b);
        assert_eq!(live_batches(), before + 1, "freed while a network is alive");
        drop(last);
        assert_eq!(live_batches(), before);
    }
}
