//! Raw genome bytes → words → repair → JIT (predict + fused sums) vs interpreter, i32 machine.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    common::run::<i32>(data, evojit_engine::Kind::I32, |b| b as i32);
});
