//! Raw genome bytes → words → repair → JIT (predict + fused sums) vs interpreter, f32 machine.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    common::run::<f32>(data, evojit_engine::Kind::F32, f32::from_bits);
});
