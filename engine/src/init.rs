//! Random initialisation: random valid instruction words and random programs.
//!
//! Words are built field by field (not as random 32-bit patterns that are then repaired), so
//! that every operation, register and constant is equally likely whatever the machine's
//! sizes; a repaired random word would favour low register numbers through the modulo.

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::isa::{self, IMM_MAX, Instr, Operand};
use crate::machine::MachineSpec;
use crate::program::Program;

/// Default range of initial program lengths (inclusive).
pub const DEFAULT_INIT_LEN: (usize, usize) = (1, 16);

/// One random instruction, valid for `machine` (which must pass `MachineSpec::validate`).
pub fn random_instr(machine: &MachineSpec, rng: &mut Xoshiro256PlusPlus) -> Instr {
    let op = machine.ops[rng.random_range(0..machine.ops.len())];
    let dst = rng.random_range(0..machine.writable()) as u8;
    let src1 = rng.random_range(0..machine.register_count()) as u8;
    let src2 = if op.is_unary() {
        Operand::Reg(0)
    } else if rng.random_bool(0.5) {
        Operand::Imm(random_immediate(machine, rng))
    } else {
        Operand::Reg(rng.random_range(0..machine.register_count()) as u8)
    };
    Instr { op, dst, src1, src2 }
}

/// A random immediate: a value 0..=8191 on the integer machine, a constant-table index on
/// the float machine.
pub fn random_immediate(machine: &MachineSpec, rng: &mut Xoshiro256PlusPlus) -> u16 {
    if machine.kind.is_float() {
        rng.random_range(0..machine.constants.len().max(1)) as u16
    } else {
        rng.random_range(0..=IMM_MAX)
    }
}

/// One random valid word.
pub fn random_word(machine: &MachineSpec, rng: &mut Xoshiro256PlusPlus) -> u32 {
    isa::encode(&random_instr(machine, rng))
}

/// A random program whose length is uniform in `min_len..=max_len` (a reversed or empty
/// range is clamped to at least one instruction).
pub fn random_program(
    machine: &MachineSpec,
    min_len: usize,
    max_len: usize,
    rng: &mut Xoshiro256PlusPlus,
) -> Program {
    let lo = min_len.max(1);
    let hi = max_len.max(lo);
    let len = rng.random_range(lo..=hi);
    Program::new((0..len).map(|_| random_word(machine, rng)).collect())
}

/// `size` random programs.
pub fn random_population(
    machine: &MachineSpec,
    size: usize,
    min_len: usize,
    max_len: usize,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<Program> {
    (0..size).map(|_| random_program(machine, min_len, max_len, rng)).collect()
}

/// The generator type of every random choice in evojit.
pub type Rng = Xoshiro256PlusPlus;

/// The generator every random choice of evojit uses, seeded the one way evojit seeds it
/// (for crates that do not depend on `rand_xoshiro` themselves).
pub fn rng(seed: u64) -> Xoshiro256PlusPlus {
    <Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(seed)
}
