//! Decoding: instructions into the compact form the passes read, and their next-use links.

use evojit_engine::isa::{Instr, Operand};
use evojit_engine::machine::MachineSpec;

use super::{Dec, NEVER, NO_REG, REGS};
use crate::linear::codegen::JitValue;

/// The instructions decoded, and the bit set of registers they read.
pub(super) fn decode<T: JitValue>(code: &[Instr], machine: &MachineSpec) -> (Vec<Dec<T>>, u64) {
    let mut read = 0u64;
    let dec = code
        .iter()
        .map(|i| {
            // Selects, not a three-way branch on random data.
            let (is_reg, field) = match i.src2 {
                Operand::Reg(r) => (true, r as u16),
                Operand::Imm(v) => (false, v),
            };
            let unary = i.op.is_unary();
            let no_imm = is_reg | unary;
            let b = if is_reg && !unary { field as u8 } else { NO_REG };
            // Constant 0 exists on every machine (the f32 table is never empty).
            let imm = T::immediate(if no_imm { 0 } else { field }, &machine.constants);
            let b_const = if no_imm { T::default() } else { imm };
            read |= 1 << i.src1 | 1 << b;
            Dec { op: i.op, dst: i.dst, a: i.src1, b, b_const, link: [NEVER; 3] }
        })
        .collect();
    (dec, read & u32::MAX as u64)
}

/// Sets the next-use links of straight-line code: for instruction `i`, the next read of the
/// value it defines, and of each value it reads (`NEVER` when dead; undefined for a `NO_REG`
/// operand). Outputs are read at `code.len()`.
pub(super) fn next_uses<T>(code: &mut [Dec<T>], live_out: impl Iterator<Item = usize>) {
    // Slot `NO_REG` absorbs the reads of non-register operands without a branch.
    let mut last = [NEVER; REGS + 1];
    for r in live_out {
        last[r] = code.len() as u32;
    }
    for (i, ins) in code.iter_mut().enumerate().rev() {
        let (d, a, b) = (ins.dst as usize & 31, ins.a as usize & 31, (ins.b as usize).min(REGS));
        ins.link[0] = last[d];
        last[d] = NEVER;
        ins.link[1] = last[a];
        ins.link[2] = last[b];
        last[a] = i as u32;
        last[b] = i as u32;
    }
}
