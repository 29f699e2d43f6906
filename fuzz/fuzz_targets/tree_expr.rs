//! Raw bytes → a batch of expression trees and cases → tree JIT (fused scores, predictions)
//! vs the tree interpreter (see `evojit_jit::tree::diff`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Err(e) = evojit_jit::tree::diff::check_expr_bytes(data) {
        panic!("tree JIT disagrees with the interpreter: {e}");
    }
});
