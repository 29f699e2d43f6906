//! Raw bytes → a batch of control programs → compiled step functions vs the control
//! interpreter, action by action (see `evojit_jit::tree::diff`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Err(e) = evojit_jit::tree::diff::check_control_bytes(data) {
        panic!("control JIT disagrees with the interpreter: {e}");
    }
});
