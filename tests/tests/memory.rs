//! Code memory stays bounded: compiling and dropping 10 000 batches must not grow RSS
//! (a dropped `JITModule` leaks; the arena frees each batch when its last program dies, into
//! a bounded pool of mappings that the next batches reuse).
//! This is a memory-bound check, not a timing test.

use evojit_engine::isa::{Instr, Op, Operand};
use evojit_engine::machine::MachineSpec;
use evojit_jit::{Entry, JitEvaluator, arena, recycle};

fn rss_bytes() -> usize {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("linux /proc");
    let pages: usize = statm.split_whitespace().nth(1).expect("rss field").parse().expect("number");
    pages * 4096
}

#[test]
fn rss_flat_over_10k_batches() {
    let jit = JitEvaluator::new();
    let m = MachineSpec::float(vec!["x".into()], vec!["y".into()], vec![1.0, 2.0]);
    let code: Vec<Instr> = (0..16)
        .map(|k| Instr {
            op: [Op::Add, Op::Mul][k % 2],
            dst: 5,
            src1: if k == 0 { 6 } else { 5 },
            src2: Operand::Imm(1),
        })
        .collect();
    let x: Vec<f32> = (0..8).map(|k| k as f32).collect();
    let cases = evojit_engine::Cases::new(vec![x], vec![0.0; 8]).unwrap();
    let live0 = arena::live_batches();
    let mut baseline = 0;
    for batch in 0..10_000 {
        let progs = jit.compile::<f32>(&m, &[&code, &code[..8]], Entry::Predict).expect("compiles");
        assert_eq!(progs[0].predict(&cases)[0].len(), 8);
        drop(progs);
        if batch == 1_000 {
            baseline = rss_bytes();
        }
    }
    let end = rss_bytes();
    assert!(arena::live_batches() <= live0, "batches leaked");
    // Each batch reuses the mapping the previous one gave back (x86-64), so the pool of free
    // code mappings stays tiny instead of filling up to its bound.
    #[cfg(target_arch = "x86_64")]
    assert!(recycle::pooled_mappings() <= 4, "{} pooled", recycle::pooled_mappings());
    assert!(
        end <= baseline + 16 * 1024 * 1024,
        "RSS grew from {baseline} to {end} bytes over 9000 batches"
    );
}
