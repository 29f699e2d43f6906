//! The x86 tier alone: machines with its operations only, f32 or i32 (bit 7 of the first
//! byte), compiled with one of its code shapes (bits 5..6 and the case count pick groups,
//! width and registers 16..31), many programs per input, against the interpreter.
#![no_main]
use evojit_engine::Kind;
use evojit_jit::linear::x86;
use evojit_jit::{JitEvaluator, JitSettings};
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

/// The x86 tier's code shapes: 1-4 interleaved groups, xmm or ymm vectors, with and
/// without registers 16..31 (the last only differs on AVX-512VL hosts).
fn shapes() -> Vec<JitEvaluator> {
    let mut v = Vec::new();
    for x86_groups in 1..=4 {
        for (x86_wide, x86_evex) in [(true, true), (false, true), (true, false), (false, false)] {
            let s = JitSettings { x86_groups, x86_wide, x86_evex, ..JitSettings::default() };
            v.push(JitEvaluator::with_settings(s).expect("host ISA"));
        }
    }
    v
}

thread_local! {
    static SHAPES: Vec<JitEvaluator> = shapes();
}

fuzz_target!(|data: &[u8]| {
    assert!(x86::host_supported(), "the x86 tier needs x86-64 with AVX2");
    let Some(input) = common::Input::parse(data) else { return };
    let kind = if input.flags & 0x80 != 0 { Kind::I32 } else { Kind::F32 };
    let mut m = common::machine(kind, input.calc, input.inputs, input.outputs);
    m.ops = x86::ops(kind).to_vec();
    let shape = (input.flags >> 5 & 3) as usize * 4 + input.n % 4;
    SHAPES.with(|s| match kind {
        Kind::F32 => common::check::<f32>(&s[shape], &input, &m, f32::from_bits),
        Kind::I32 => common::check::<i32>(&s[shape], &input, &m, |b| b as i32),
    });
});
