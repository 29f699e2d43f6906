//! Effective-code analysis: which instructions can influence the outputs.
//!
//! A backward liveness pass: an instruction is effective if it writes a register that is
//! live at that point (read later by an effective instruction, or an output at the end).
//! Everything else is an intron: it is skipped by evaluation and never compiled.

use crate::isa::Instr;
use crate::machine::MachineSpec;

/// One flag per instruction: `true` if it is effective.
pub fn mark(code: &[Instr], machine: &MachineSpec) -> Vec<bool> {
    let mut live: u32 = 0;
    for r in machine.first_output()..machine.first_input() {
        live |= 1 << r;
    }
    let mut flags = vec![false; code.len()];
    for (k, instr) in code.iter().enumerate().rev() {
        let bit = 1u32 << instr.dst;
        if live & bit == 0 {
            continue;
        }
        flags[k] = true;
        live &= !bit;
        for r in instr.reads() {
            live |= 1 << r;
        }
    }
    flags
}

/// The number of effective instructions.
pub fn effective_length(code: &[Instr], machine: &MachineSpec) -> usize {
    mark(code, machine).into_iter().filter(|&f| f).count()
}
