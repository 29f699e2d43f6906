//! The x86 tier: linear programs → x86-64 AVX2 machine code in one pass, without an IR.
//!
//! Cranelift spends ≈0.6 µs per IR instruction, so a 256-instruction program costs ≈1 ms to
//! compile and only pays from thousands of cases on. A linear GP program is straight-line
//! code over a tiny register file, which needs none of an optimising compiler's machinery:
//! this tier walks the effective code once and emits VEX instructions directly. When every
//! group's writable registers fit in the vector registers (the machines' defaults), each
//! gets a register of its own and there is nothing to allocate; otherwise vector registers
//! are allocated with Belady's furthest-next-use rule (optimal for straight-line code). It
//! produces the same function as [`super::codegen`] (same [`Args`] block, same fused
//! reduction order), so it plugs into the same code memory and the same evaluators; the
//! differential tests run both tiers.
//!
//! Cranelift's x86 backend stops at 128-bit vectors; this tier is not bound by that. Its
//! vectors are xmm (4 cases) or, by default, ymm (8 cases): the same instruction count for
//! twice the cases, which doubles throughput wherever latency binds (one or two groups).
//! Wide code with more than two groups (24 or 32 cases per iteration) masks the cases
//! missing from a partial last block in its reduction ([`masked_tail`]), so that the caller's
//! padded tail is one call whatever the block.
//!
//! On a host with AVX-512VL the tier also uses vector registers 16..31 (EVEX encodings,
//! [`asm`]): the writable registers of 3 or 4 groups of the default machines then each get
//! a register of their own too.
//!
//! Compile time is what decides whether compiling pays at small case counts, so the emitter
//! avoids work per program as much as per instruction: the fused epilogue (the same for every
//! program of a run) is recorded once per shape and replayed, the working vectors are kept
//! per thread, and the fixed-register path is monomorphised per group count so that its
//! per-group loops unroll.
//!
//! It covers every f32 operation (`+ − × ÷ √ |x| aq sin cos exp log`) and the vector i32
//! ones (`+ − × ∧ ∨ ⊕ << >>`). `sin cos exp log` are the engine's own approximations
//! (`evojit_engine::approx`), emitted as the same IEEE operation sequences in vector form
//! (`transc`). Programs with integer division, too many input columns, or a host without
//! AVX2 return `None` and go to Cranelift.
//!
//! Exactness: the same IEEE operations in the same order as the interpreter (no FMA; MXCSR is
//! the process default, as for the interpreter). `x/0 = 1` is a `vcmpps eq` on the divisor
//! (true for ±0, false for NaN, like `b == 0.0`) and a blend; shifts mask their amount to 5
//! bits like `wrapping_shl`. Commutative operations may swap their operands to use a memory
//! operand, which can only change which NaN propagates (see `diff`'s canonical NaN rule).
//!
//! Validation comes first ([`compile`] and the batch compiler check every instruction
//! against its machine, `super::validate`): the code trusts register indices to address its
//! spill slots and column pointers.
//!
//! The tier is called "x86" (rather than "direct", which names the Khepera Experiment-1
//! controller elsewhere in the project). Its parts, one concept per file:
//! * [`asm`]: the assembler (VEX/EVEX vector and integer encodings, the constant pool's
//!   RIP-relative fixups);
//! * `decode`: instructions into the compact form the passes read, and next-use links;
//! * `lower`: each operation as the vector instructions that compute it;
//! * `transc`: `sin cos exp log` as vector sequences;
//! * `pool`: the constant pool (splat table);
//! * `fixed` / `alloc`: register assignment when every writable register fits in a vector
//!   register of its own, and Belady allocation when not;
//! * `epilogue`: outputs stored or the fused reduction, recorded once per shape and replayed;
//! * `driver`: prologue, loop and the [`compile`] entry point.
//!
//! [`Args`]: super::codegen::Args

mod alloc;
pub mod asm;
mod decode;
mod driver;
mod epilogue;
mod fixed;
mod lower;
mod pool;
mod transc;

use asm::{Asm, Gpr, Mem, Rm, Xmm};
use evojit_engine::isa::{Instr, Op};
use evojit_engine::machine::{Kind, MachineSpec};

use super::analysis;
use super::codegen::{Entry, JitValue, MAX_GROUPS};

pub use driver::compile;
pub(crate) use driver::compile_unchecked;

/// Whether the host can run x86-tier code (x86-64 with AVX2, System V calls).
pub fn host_supported() -> bool {
    #[cfg(all(target_arch = "x86_64", unix))]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(all(target_arch = "x86_64", unix)))]
    {
        false
    }
}

/// The operations this tier compiles, per machine kind: the vector ones.
pub fn ops(kind: Kind) -> &'static [Op] {
    match kind {
        Kind::F32 => &[
            Op::Add,
            Op::Sub,
            Op::Mul,
            Op::Div,
            Op::Sqrt,
            Op::Abs,
            Op::Aq,
            Op::Sin,
            Op::Cos,
            Op::Exp,
            Op::Log,
        ],
        Kind::I32 => &[Op::Add, Op::Sub, Op::Mul, Op::And, Op::Or, Op::Xor, Op::Shl, Op::Shr],
    }
}

/// Whether this tier compiles `code` (independent of the host).
pub fn supports<T: JitValue>(code: &[Instr], machine: &MachineSpec, entry: Entry) -> bool {
    let ops = ops(T::KIND);
    super::validate::check_codes(&[code], machine, T::KIND).is_ok()
        && code.iter().all(|i| ops.contains(&i.op))
        && columns_needed(&analysis::used_inputs(code, machine), machine, entry)
            <= COLUMN_REGS.len()
}

/// Column registers needed: input columns read, plus output columns for `Predict`.
fn columns_needed(used: &[bool], machine: &MachineSpec, entry: Entry) -> usize {
    let outputs = match entry {
        Entry::Predict => machine.outputs.len(),
        Entry::Fused(_) => 0,
    };
    used.iter().filter(|&&u| u).count() + outputs
}

/// Cases per loop iteration of code compiled with `groups` groups, `wide` or not. The caller
/// runs the function on a multiple of this and the rest on a zero-padded block: with
/// [`masked_tail`] by one call on the real sums, otherwise with one reduction lane per padded
/// case (so at most 16).
pub fn block(groups: usize, wide: bool) -> usize {
    4 * groups * (1 + wide as usize)
}

/// Whether fused code of this shape takes a case count that is no multiple of [`block`]
/// (blocks of 24 or 32 cases: wide code with more than two groups). It then reads whole
/// blocks (the caller pads the last) and adds `+0.0` for each case from the count on; the
/// reduction lanes wrap within a block, each still receiving its terms in case order. A
/// one-group remainder loop did this job before and cost a quarter of the compile time.
pub fn masked_tail(groups: usize, wide: bool) -> bool {
    block(groups, wide) > 16
}

// Fixed integer registers. rdi holds `&Args` on entry (System V).
const ARGS: Gpr = asm::RDI;
const N_BYTES: Gpr = asm::RSI;
const OFF: Gpr = asm::RDX;
// Fused only.
const TARGET: Gpr = asm::R8;
const SUMS: Gpr = asm::R9;
const BASE8: Gpr = asm::R10;
const TMP: Gpr = asm::R11;
/// Column pointers (inputs read, then outputs for `Predict`).
const COLUMN_REGS: [Gpr; 8] =
    [asm::RAX, asm::RCX, asm::RBX, asm::RBP, asm::R12, asm::R13, asm::R14, asm::R15];

/// xmm0..13 hold machine-register values; xmm14/15 are scratch within one instruction.
const ALLOCATABLE: u8 = 14;
const SCRATCH: Xmm = Xmm(15);
const SCRATCH2: Xmm = Xmm(14);

const NEVER: u32 = u32::MAX;

/// Register fields are 5 bits: arrays of this size index without bounds checks (`& 31`).
const REGS: usize = 32;
/// [`Dec::b`] when the second operand is not a register (an immediate, or a unary op's).
const NO_REG: u8 = REGS as u8;

#[derive(Clone, Copy)]
enum Loc<T> {
    Const(T),
    /// The untouched input column `k`.
    Input(u8),
    /// Computed: per group in an xmm register and/or its spill slot.
    Dyn,
}

impl<T> Loc<T> {
    #[inline(always)]
    fn is_dyn(&self) -> bool {
        matches!(self, Loc::Dyn)
    }
}

/// An instruction decoded once for the passes below: the operand-kind matches are
/// data-dependent branches (often mispredicted on random programs), so each is taken once
/// per instruction rather than once per pass.
#[derive(Clone, Copy)]
struct Dec<T> {
    op: Op,
    dst: u8,
    a: u8,
    /// The second source register, or [`NO_REG`].
    b: u8,
    /// The second operand's value when it is not a register (0 for unary ops).
    b_const: T,
    /// Next reads of the value defined, and of the values read ([`next_uses`]).
    link: [u32; 3],
}

/// [`Compiler::sources`]: the operands of one instruction.
struct Sources<T> {
    a_loc: Loc<T>,
    b_loc: Loc<T>,
    /// The second source register, if it is one.
    b_reg: Option<u8>,
    /// The second operand's value if it is constant.
    b_const: Option<T>,
    /// The result if both operands are constant.
    folded: Option<T>,
}

#[derive(Clone, Copy, Default)]
struct Val {
    reg: Option<u8>,
    /// The spill slot holds the value.
    spilled: bool,
    /// Instruction index of the next read (`NEVER` if dead).
    next_use: u32,
}

struct Compiler<'a, T> {
    a: Asm,
    groups: usize,
    /// Bytes per vector: 16 (xmm) or 32 (ymm).
    vbytes: usize,
    locs: [Loc<T>; REGS],
    vals: [[Val; MAX_GROUPS]; REGS],
    /// Owner (machine register, group) of each allocatable xmm.
    owner: [Option<(u8, u8)>; 16],
    /// Bit `x` set: allocatable xmm `x` has an owner.
    taken: u16,
    pool: Vec<[u32; 8]>,
    /// Open-addressed table of the splat entries: `(bits, pool index + 1)`, 0 when empty,
    /// kept at most half full (it starts at one slot per four instructions and grows: most
    /// programs have few constants, and zeroing a larger table cost more than growing). A
    /// table, because the integer machine's immediates are mostly distinct and a linear
    /// search over them grew quadratically.
    splats: Vec<(u32, u32)>,
    columns: &'a [Option<Gpr>],
    frame_slots: usize,
    /// Registers 16..31 may be used (the host has AVX-512VL and the caller allows it).
    evex: bool,
    /// The current iteration uses them ([`Fixed::Evex`]).
    high: bool,
}

/// Whether the host runs EVEX-encoded 128/256-bit code (AVX-512 F, VL and DQ, the last for
/// `vandps`), so that the x86 tier may use vector registers 16..31.
pub fn evex_supported() -> bool {
    #[cfg(all(target_arch = "x86_64", unix))]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq")
    }
    #[cfg(not(all(target_arch = "x86_64", unix)))]
    {
        false
    }
}

impl<T: JitValue> Compiler<'_, T> {
    pub(super) fn slot(&self, r: u8, g: usize) -> Mem {
        Mem::at(asm::RSP, (self.vbytes * (r as usize * self.groups + g)) as i32)
    }

    #[inline(always)]
    pub(super) fn loc(&self, r: u8) -> Loc<T> {
        self.locs[r as usize & (REGS - 1)]
    }

    #[inline(always)]
    pub(super) fn val(&mut self, r: u8, g: usize) -> &mut Val {
        &mut self.vals[r as usize & (REGS - 1)][g & (MAX_GROUPS - 1)]
    }

    /// Where the value of register `r` for group `g` can be read now.
    #[inline(always)]
    pub(super) fn operand(&mut self, r: u8, g: usize) -> Rm {
        match self.loc(r) {
            Loc::Const(c) => Rm::Mem(self.splat(c.bits())),
            Loc::Input(k) => Rm::Mem(Mem::indexed(
                self.columns[k as usize].expect("column register of a read input"),
                OFF,
                (self.vbytes * g) as i32,
            )),
            Loc::Dyn => {
                let v = *self.val(r, g);
                match v.reg {
                    Some(x) => Rm::Reg(Xmm(x)),
                    None => {
                        debug_assert!(v.spilled, "a live value is in a register or spilled");
                        Rm::Mem(self.slot(r, g))
                    }
                }
            }
        }
    }

    /// `a` in a register: itself, or loaded into `d`.
    #[inline(always)]
    pub(super) fn in_reg(&mut self, d: Xmm, a: Rm) -> Xmm {
        match a {
            Rm::Reg(x) => x,
            Rm::Mem(m) => {
                self.a.load(d, m);
                d
            }
        }
    }

    /// `d = a & mask` by `and` (`VANDPS` or `VPAND`), `mask` a constant in memory: with `a`
    /// in memory too, the mask is loaded into `d` and `a` is the memory operand.
    #[inline]
    pub(super) fn and_const(&mut self, and: asm::VOp, d: Xmm, a: Rm, mask: Mem) {
        match a {
            Rm::Reg(x) => self.a.v3(and, d, x, Rm::Mem(mask)),
            Rm::Mem(m) => {
                self.a.load(d, mask);
                self.a.v3(and, d, d, Rm::Mem(m));
            }
        }
    }
}
