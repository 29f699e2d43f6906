//! The direct tier: linear programs → x86-64 AVX2 machine code in one pass, without an IR.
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
//! It covers the vector operations (`+ − × ÷ √ |x| aq` on f32, `+ − × ∧ ∨ ⊕ << >>` on i32),
//! which are the default function sets of both machines. Programs with transcendental calls
//! or integer division, too many input columns, or a host without AVX2 return `None` and go
//! to Cranelift.
//!
//! Exactness: the same IEEE operations in the same order as the interpreter (no FMA; MXCSR is
//! the process default, as for the interpreter). `x/0 = 1` is a `vcmpps eq` on the divisor
//! (true for ±0, false for NaN, like `b == 0.0`) and a blend; shifts mask their amount to 5
//! bits like `wrapping_shl`. Commutative operations may swap their operands to use a memory
//! operand, which can only change which NaN propagates (see `diff`'s canonical NaN rule).
//!
//! [`Args`]: super::codegen::Args

pub mod asm;

use asm::{Asm, Gpr, Mem, Rm, Xmm};
use evojit_engine::fitness::Terms;
use evojit_engine::isa::{Instr, Op, Operand};
use evojit_engine::machine::{Kind, MachineSpec};

use super::analysis;
use super::codegen::{
    A_INPUTS, A_LANE_BASE, A_N, A_OUTPUTS, A_SUMS, A_TARGET, Entry, JitValue, MAX_GROUPS,
};
use crate::arena::CodeBytes;

/// Whether the host can run direct-tier code (x86-64 with AVX2, System V calls).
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
        Kind::F32 => &[Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Sqrt, Op::Abs, Op::Aq],
        Kind::I32 => &[Op::Add, Op::Sub, Op::Mul, Op::And, Op::Or, Op::Xor, Op::Shl, Op::Shr],
    }
}

/// Whether this tier compiles `code` (independent of the host).
pub fn supports<T: JitValue>(code: &[Instr], machine: &MachineSpec, entry: Entry) -> bool {
    let ops = ops(T::KIND);
    code.iter().all(|i| ops.contains(&i.op))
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

/// The instructions decoded, and the bit set of registers they read.
fn decode<T: JitValue>(code: &[Instr], machine: &MachineSpec) -> (Vec<Dec<T>>, u64) {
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

/// Whether `op` commutes (a memory first operand can be swapped to second place).
fn commutes(kind: Kind, op: Op) -> bool {
    let mask = match kind {
        Kind::F32 => 1 << Op::Add as u32 | 1 << Op::Mul as u32,
        Kind::I32 => {
            1 << Op::Add as u32
                | 1 << Op::Mul as u32
                | 1 << Op::And as u32
                | 1 << Op::Or as u32
                | 1 << Op::Xor as u32
        }
    };
    mask >> op as u32 & 1 != 0
}

/// The one VEX instruction of each operation that needs no more (`Div` only by a constant),
/// by `Op` discriminant: a table load where a `match` would be a mispredicted indirect jump.
const fn simple_ops(kind: Kind) -> [Option<asm::VOp>; Op::ALL.len()] {
    use asm::*;
    let mut t = [None; Op::ALL.len()];
    match kind {
        Kind::F32 => {
            t[Op::Add as usize] = Some(VADDPS);
            t[Op::Sub as usize] = Some(VSUBPS);
            t[Op::Mul as usize] = Some(VMULPS);
            t[Op::Div as usize] = Some(VDIVPS);
        }
        Kind::I32 => {
            t[Op::Add as usize] = Some(VPADDD);
            t[Op::Sub as usize] = Some(VPSUBD);
            t[Op::Mul as usize] = Some(VPMULLD);
            t[Op::And as usize] = Some(VPAND);
            t[Op::Or as usize] = Some(VPOR);
            t[Op::Xor as usize] = Some(VPXOR);
        }
    }
    t
}
const SIMPLE_F32: [Option<asm::VOp>; Op::ALL.len()] = simple_ops(Kind::F32);
const SIMPLE_I32: [Option<asm::VOp>; Op::ALL.len()] = simple_ops(Kind::I32);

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

/// The index of `entry` in `pool`, added if missing.
fn constant_index(pool: &mut Vec<[u32; 8]>, entry: [u32; 8]) -> usize {
    match pool.iter().position(|e| *e == entry) {
        Some(k) => k,
        None => {
            pool.push(entry);
            pool.len() - 1
        }
    }
}

/// Everything the fused epilogue's code depends on ([`Compiler::epilogue_key`]).
#[derive(Clone, Copy, PartialEq, Eq)]
struct EpilogueKey {
    kind: Kind,
    terms: Terms,
    groups: usize,
    vbytes: usize,
    masked: bool,
    frame_slots: usize,
    /// Where each group's output is.
    outs: [Option<Rm>; MAX_GROUPS],
}

/// A recorded epilogue: its bytes, constant-pool references and the entries they read.
struct Epilogue {
    bytes: Vec<u8>,
    fixups: Vec<(usize, usize, u32)>,
    entries: Vec<[u32; 8]>,
}

/// Recorded epilogues kept per thread: a run compiles for one machine, fitness and a case
/// count or two, so a few cover it.
const EPILOGUE_CACHE: usize = 8;

thread_local! {
    /// The fused epilogue (≈ 30 vector and integer instructions per group, the same for every
    /// program of a run) is emitted once per shape and then copied: at 16 instructions it was
    /// a fifth of the compile time.
    static EPILOGUES: std::cell::RefCell<Vec<(EpilogueKey, Epilogue)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// [`compile`]'s working vectors between programs.
#[derive(Default)]
struct Buffers {
    fixups: Vec<(usize, usize, u32)>,
    pool: Vec<[u32; 8]>,
    splats: Vec<(u32, u32)>,
}

thread_local! {
    static BUFFERS: std::cell::RefCell<Buffers> = std::cell::RefCell::new(Buffers::default());
}

fn splat(bits: u32) -> [u32; 8] {
    [bits; 8]
}

/// The slot of `bits` in an open-addressed splat table (power-of-two size, never full):
/// where it is, or the empty slot where it goes.
fn splat_slot(table: &[(u32, u32)], bits: u32) -> usize {
    let mask = table.len() - 1;
    // Fibonacci hashing keeps the product's top bits, which every bit of `bits` reaches (the
    // low ones are zero for the small integers and round floats programs use most).
    let mut h = (bits.wrapping_mul(0x9E37_79B1) >> (32 - table.len().trailing_zeros())) as usize;
    while table[h].1 != 0 && table[h].0 != bits {
        h = (h + 1) & mask;
    }
    h
}

impl<T: JitValue> Compiler<'_, T> {
    /// The pool entry holding `bits` in every lane.
    #[inline(always)]
    fn splat(&mut self, bits: u32) -> Mem {
        let h = splat_slot(&self.splats, bits);
        if self.splats[h].1 != 0 {
            return Mem::Const(self.splats[h].1 - 1);
        }
        self.pool.push(splat(bits));
        let k = self.pool.len() as u32;
        self.splats[h] = (bits, k);
        // Keep the table at most half full (it is sized for that; this is the safety net).
        if 2 * self.pool.len() > self.splats.len() {
            self.grow_splats();
        }
        Mem::Const(k - 1)
    }

    #[cold]
    fn grow_splats(&mut self) {
        let size = 2 * self.splats.len();
        let old = std::mem::replace(&mut self.splats, vec![(0, 0); size]);
        for (bits, k) in old.into_iter().filter(|&(_, k)| k != 0) {
            let h = splat_slot(&self.splats, bits);
            self.splats[h] = (bits, k);
        }
    }

    /// A pool entry holding `entry` (repeated in both halves of a 32-byte entry).
    fn constant(&mut self, entry: [u32; 4]) -> Mem {
        self.constant_words([entry, entry].concat().try_into().expect("8 words"))
    }

    /// A pool entry holding `entry` (its first 4 words in xmm code).
    fn constant_words(&mut self, entry: [u32; 8]) -> Mem {
        Mem::Const(constant_index(&mut self.pool, entry) as u32)
    }

    fn slot(&self, r: u8, g: usize) -> Mem {
        Mem::at(asm::RSP, (self.vbytes * (r as usize * self.groups + g)) as i32)
    }

    #[inline(always)]
    fn loc(&self, r: u8) -> Loc<T> {
        self.locs[r as usize & (REGS - 1)]
    }

    #[inline(always)]
    fn val(&mut self, r: u8, g: usize) -> &mut Val {
        &mut self.vals[r as usize & (REGS - 1)][g & (MAX_GROUPS - 1)]
    }

    /// Where the value of register `r` for group `g` can be read now.
    #[inline(always)]
    fn operand(&mut self, r: u8, g: usize) -> Rm {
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

    /// A free allocatable register not in `keep`, evicting the value read furthest ahead.
    fn alloc(&mut self, keep: &[Option<Xmm>; 2]) -> Xmm {
        let kept = keep.iter().flatten().fold(0u16, |m, x| m | 1 << x.0);
        let free = !(self.taken | kept) & ((1 << ALLOCATABLE) - 1);
        if free != 0 {
            return Xmm(free.trailing_zeros() as u8);
        }
        let victim = (0..ALLOCATABLE)
            .filter(|&x| kept & 1 << x == 0)
            .max_by_key(|&x| {
                let (r, g) = self.owner[x as usize].expect("all registers are taken");
                self.vals[r as usize][g as usize].next_use
            })
            .expect("at most two registers are kept");
        let (r, g) = self.owner[victim as usize].take().expect("taken");
        self.taken &= !(1 << victim);
        let v = &mut self.vals[r as usize][g as usize];
        v.reg = None;
        if !v.spilled {
            v.spilled = true;
            let slot = self.slot(r, g as usize);
            self.a.store(slot, Xmm(victim));
        }
        Xmm(victim)
    }

    /// Forgets every group's value of machine register `r`.
    fn kill(&mut self, r: u8) {
        if self.loc(r).is_dyn() {
            for g in 0..self.groups {
                if let Some(x) = self.val(r, g).reg {
                    self.free(Xmm(x));
                }
                *self.val(r, g) = Val::default();
            }
        }
    }

    #[inline(always)]
    fn free(&mut self, x: Xmm) {
        if let Some((r, g)) = self.owner[x.0 as usize & 15].take() {
            self.taken &= !(1 << x.0);
            self.val(r, g as usize).reg = None;
        }
    }

    /// Gives allocatable `x` to group `g` of machine register `r`.
    #[inline(always)]
    fn own(&mut self, x: Xmm, r: u8, g: usize) {
        self.owner[x.0 as usize & 15] = Some((r, g as u8));
        self.taken |= 1 << x.0;
    }

    /// `a` in a register: itself, or loaded into `d`.
    #[inline(always)]
    fn in_reg(&mut self, d: Xmm, a: Rm) -> Xmm {
        match a {
            Rm::Reg(x) => x,
            Rm::Mem(m) => {
                self.a.load(d, m);
                d
            }
        }
    }

    /// Emits `d = op(a, b)` for one group. `b_const` is the second operand if constant.
    fn emit(&mut self, op: Op, d: Xmm, a: Rm, b: Rm, b_const: Option<T>) {
        use asm::*;
        let table = match T::KIND {
            Kind::F32 => &SIMPLE_F32,
            Kind::I32 => &SIMPLE_I32,
        };
        let simple = table[op as usize].filter(|_| op != Op::Div || b_const.is_some());
        if let Some(vop) = simple {
            // A memory first operand would need a load; a commutative op takes it second.
            let (a, b) = match (a, b) {
                (Rm::Mem(_), Rm::Reg(_)) if commutes(T::KIND, op) => (b, a),
                _ => (a, b),
            };
            let ra = self.in_reg(d, a);
            self.a.v3(vop, d, ra, b);
            return;
        }
        match (T::KIND, op) {
            (Kind::F32, Op::Div) => {
                // d = (b == 0) ? 1 : a / b
                let rb = self.in_reg(SCRATCH2, b);
                let zero = self.splat(0);
                self.a.vcmpps(SCRATCH, rb, Rm::Mem(zero), 0);
                let ra = self.in_reg(d, a);
                self.a.v3(VDIVPS, d, ra, Rm::Reg(rb));
                let one = self.splat(1.0f32.to_bits());
                self.a.vblendvps(d, d, Rm::Mem(one), SCRATCH);
            }
            (Kind::F32, Op::Abs | Op::Sqrt) => {
                let mask = self.splat(0x7FFF_FFFF);
                match a {
                    Rm::Reg(x) => self.a.v3(VANDPS, d, x, Rm::Mem(mask)),
                    Rm::Mem(m) => {
                        self.a.load(d, mask);
                        self.a.v3(VANDPS, d, d, Rm::Mem(m));
                    }
                }
                if op == Op::Sqrt {
                    self.a.v2(VSQRTPS, d, Rm::Reg(d));
                }
            }
            (Kind::F32, Op::Aq) => {
                // d = a / sqrt(1 + b*b), in the interpreter's order.
                let rb = self.in_reg(SCRATCH, b);
                self.a.v3(VMULPS, SCRATCH, rb, Rm::Reg(rb));
                let one = self.splat(1.0f32.to_bits());
                self.a.v3(VADDPS, SCRATCH, SCRATCH, Rm::Mem(one));
                self.a.v2(VSQRTPS, SCRATCH, Rm::Reg(SCRATCH));
                let ra = self.in_reg(d, a);
                self.a.v3(VDIVPS, d, ra, Rm::Reg(SCRATCH));
            }
            (Kind::I32, Op::Shl | Op::Shr) => {
                let left = op == Op::Shl;
                if let Some(c) = b_const {
                    let ra = self.in_reg(d, a);
                    let ext = if left { SHIFT_LEFT } else { SHIFT_RIGHT_LOGICAL };
                    self.a.vpshiftd_imm(ext, d, ra, (c.bits() & 31) as u8);
                } else {
                    let mask = self.splat(31);
                    match b {
                        Rm::Reg(x) => self.a.v3(VPAND, SCRATCH, x, Rm::Mem(mask)),
                        Rm::Mem(m) => {
                            self.a.load(SCRATCH, mask);
                            self.a.v3(VPAND, SCRATCH, SCRATCH, Rm::Mem(m));
                        }
                    }
                    let ra = self.in_reg(d, a);
                    self.a.vpshiftvd(if left { VPSLLVD } else { VPSRLVD }, d, ra, Rm::Reg(SCRATCH));
                }
            }
            _ => unreachable!("checked by `supports`"),
        }
    }
}

/// Sets the next-use links of straight-line code: for instruction `i`, the next read of the
/// value it defines, and of each value it reads (`NEVER` when dead; undefined for a `NO_REG`
/// operand). Outputs are read at `code.len()`.
fn next_uses<T>(code: &mut [Dec<T>], live_out: impl Iterator<Item = usize>) {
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

/// Compiles `code` (the effective instructions of a program valid on `machine`) to a
/// relocation-free function with the [`super::codegen::Args`] signature, or `None` if this
/// tier does not support it (see [`supports`]). `groups` independent vectors of cases are
/// interleaved per iteration; `wide` selects ymm vectors (8 cases) over xmm (4); `evex`
/// allows registers 16..31 where the host has them ([`evex_supported`]). The function takes
/// a multiple of [`block`]`(groups, wide)` cases, or with [`masked_tail`] any count (reading
/// whole blocks).
pub fn compile<T: JitValue>(
    code: &[Instr],
    machine: &MachineSpec,
    entry: Entry,
    groups: usize,
    wide: bool,
    evex: bool,
) -> Option<CodeBytes> {
    assert!((1..=MAX_GROUPS).contains(&groups));
    let evex = evex && evex_supported();
    let ops = ops(T::KIND).iter().fold(0u32, |m, &op| m | 1 << op as u32);
    if code.iter().any(|i| ops >> i.op as u32 & 1 == 0) {
        return None;
    }
    let (mut dec, read) = decode::<T>(code, machine);
    let first_input = machine.first_input();
    let mut used = [false; REGS];
    let used = &mut used[..machine.inputs.len()];
    for (k, u) in used.iter_mut().enumerate() {
        *u = read >> (first_input + k) & 1 != 0;
    }
    if columns_needed(used, machine, entry) > COLUMN_REGS.len() {
        return None;
    }
    let first_output = machine.first_output();
    let registers = machine.register_count();
    debug_assert!(registers <= REGS, "machines have at most 32 registers");
    let vbytes = if wide { 32 } else { 16 };

    // Column registers: the inputs read, in column order, then the outputs.
    let mut regs = COLUMN_REGS.iter().copied();
    let mut columns = [None; REGS];
    for (col, &u) in columns.iter_mut().zip(used.iter()) {
        *col = if u { regs.next() } else { None };
    }
    let columns = &columns[..used.len()];
    let outputs: Vec<Gpr> = match entry {
        Entry::Predict => regs.take(machine.outputs.len()).collect(),
        Entry::Fused(_) => Vec::new(),
    };
    let mut saved = [asm::RAX; COLUMN_REGS.len()];
    let mut n_saved = 0;
    for &r in columns.iter().flatten().chain(&outputs) {
        if r.callee_saved() {
            saved[n_saved] = r;
            n_saved += 1;
        }
    }
    let saved = &saved[..n_saved];

    // One spill slot per (register, group), plus one per group for the fused epilogue. No
    // calls are made, so rsp needs no particular alignment.
    let frame_slots = registers * groups + groups;
    let frame = (vbytes * frame_slots) as i32;
    let masked = masked_tail(groups, wide) && matches!(entry, Entry::Fused(_));

    // The compiler's working vectors, kept per thread between programs (their allocations
    // were a tenth of the compile time at 16 instructions).
    let mut scratch = BUFFERS.with_borrow_mut(std::mem::take);
    scratch.pool.clear();
    scratch.splats.clear();
    scratch.splats.resize((code.len() / 4 + 32).next_power_of_two(), (0, 0));
    let mut c = Compiler::<T> {
        // Room for the usual case (≈ 6-12 bytes per instruction and group) without regrowth.
        a: Asm::reusing(256 + code.len() * groups * 24, scratch.fixups, wide),
        groups,
        vbytes,
        locs: [Loc::Dyn; REGS],
        vals: [[Val::default(); MAX_GROUPS]; REGS],
        owner: [None; 16],
        taken: 0,
        pool: scratch.pool,
        splats: scratch.splats,
        columns,
        frame_slots,
        evex,
        high: false,
    };

    // Prologue.
    for &r in saved {
        c.a.push(r);
    }
    c.a.sub_imm(asm::RSP, frame);
    c.a.mov_load(N_BYTES, Mem::at(ARGS, A_N));
    c.a.shl_imm(N_BYTES, 2);
    c.a.mov_load(TMP, Mem::at(ARGS, A_INPUTS));
    for (k, col) in columns.iter().enumerate() {
        if let Some(reg) = col {
            c.a.mov_load(*reg, Mem::at(TMP, 8 * k as i32));
        }
    }
    match entry {
        Entry::Predict => {
            c.a.mov_load(TMP, Mem::at(ARGS, A_OUTPUTS));
            for (o, reg) in outputs.iter().enumerate() {
                c.a.mov_load(*reg, Mem::at(TMP, 8 * o as i32));
            }
        }
        Entry::Fused(_) => {
            c.a.mov_load(TARGET, Mem::at(ARGS, A_TARGET));
            c.a.mov_load(SUMS, Mem::at(ARGS, A_SUMS));
            c.a.mov_load(BASE8, Mem::at(ARGS, A_LANE_BASE));
            c.a.shl_imm(BASE8, 3);
        }
    }

    let live_out = match entry {
        Entry::Predict => first_output..first_output + machine.outputs.len(),
        Entry::Fused(_) => first_output..first_output + 1,
    };
    // Fixed registers need no next-use links.
    if fixed(machine, groups, evex) == Fixed::No {
        next_uses(&mut dec, live_out);
    }
    let code = &dec[..];
    // while off < n: `groups` vectors of cases.
    c.a.test(N_BYTES);
    let skip = c.a.jz_forward();
    c.a.zero(OFF);
    let top = c.a.pos();
    c.iteration(code, machine, entry, &outputs, masked);
    c.a.add_imm(OFF, (vbytes * groups) as i32);
    c.a.cmp(OFF, N_BYTES);
    c.a.jb_back(top);
    c.a.bind(skip);
    c.a.add_imm(asm::RSP, frame);
    for &r in saved.iter().rev() {
        c.a.pop(r);
    }
    if wide {
        c.a.vzeroupper();
    }
    c.a.ret();
    let (bytes, fixups) = c.a.finish_parts(&c.pool);
    BUFFERS.with_borrow_mut(|s| *s = Buffers { fixups, pool: c.pool, splats: c.splats });
    Some(CodeBytes { bytes, alignment: vbytes as u64 })
}

/// How an iteration's vector registers are assigned.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Fixed {
    /// Every group's writable registers (calculation and outputs) fit in xmm0..13: each has
    /// its own, VEX-encoded ([`Compiler::iteration_fixed`]).
    Vex,
    /// They fit in xmm0..12 and xmm16..31 (AVX-512VL, EVEX-encoded where a register beyond
    /// 15 appears; xmm13 is a third scratch register).
    Evex,
    /// Belady allocation over xmm0..13 ([`Compiler::iteration_allocated`]).
    No,
}

/// Fixed registers with EVEX: xmm0..12 and xmm16..31.
const FIXED_EVEX: usize = 13 + 16;
/// The third scratch register of EVEX code.
const SCRATCH3: Xmm = Xmm(13);

/// Fixed register number `k`: xmm`k`, except from 13 on in [`Fixed::Evex`] code (`HIGH`),
/// xmm16.. (in VEX code `k` stays below 14).
#[inline(always)]
fn fixed_reg<const HIGH: bool>(k: usize) -> Xmm {
    Xmm(if HIGH && k >= 13 { k + 3 } else { k } as u8)
}

fn fixed(machine: &MachineSpec, groups: usize, evex: bool) -> Fixed {
    let n = machine.first_input() * groups;
    if n <= ALLOCATABLE as usize {
        Fixed::Vex
    } else if evex && n <= FIXED_EVEX {
        Fixed::Evex
    } else {
        Fixed::No
    }
}

/// Whether the host runs EVEX-encoded 128/256-bit code (AVX-512 F, VL and DQ, the last for
/// `vandps`), so that the direct tier may use vector registers 16..31.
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
    /// One loop iteration over `self.groups` vectors of cases at `OFF`: the body, then the
    /// outputs (stored, or reduced against the target). Register state starts afresh.
    /// `masked`: the last iteration may be partial ([`masked_tail`]).
    fn iteration(
        &mut self,
        code: &[Dec<T>],
        machine: &MachineSpec,
        entry: Entry,
        outputs: &[Gpr],
        masked: bool,
    ) {
        let mode = fixed(machine, self.groups, self.evex);
        self.high = mode == Fixed::Evex;
        // Monomorphised per group count and register file: the per-group loops unroll and
        // the register numbering folds (≈ a tenth of the compile time at one group).
        match (mode, self.groups) {
            (Fixed::No, _) => self.iteration_allocated(code, machine),
            (Fixed::Vex, 1) => self.iteration_fixed::<1, false>(code, machine),
            (Fixed::Vex, 2) => self.iteration_fixed::<2, false>(code, machine),
            (Fixed::Vex, 3) => self.iteration_fixed::<3, false>(code, machine),
            (Fixed::Vex, _) => self.iteration_fixed::<4, false>(code, machine),
            (Fixed::Evex, 1) => self.iteration_fixed::<1, true>(code, machine),
            (Fixed::Evex, 2) => self.iteration_fixed::<2, true>(code, machine),
            (Fixed::Evex, 3) => self.iteration_fixed::<3, true>(code, machine),
            (Fixed::Evex, _) => self.iteration_fixed::<4, true>(code, machine),
        }
        self.outputs(machine, entry, outputs, masked);
    }

    /// [`Self::iteration`] when the writable registers fit: writable register `r` of group
    /// `g` lives in fixed register number `g·w + r` (`w` writable registers;
    /// [`fixed_reg`]) whenever it is computed, inputs stay memory operands, constants
    /// stay folded or pool operands. No allocation, no spills, no next-use links: the
    /// cheapest compile, and no slower code, since the register allocator would keep these
    /// values in registers anyway.
    fn iteration_fixed<const G: usize, const HIGH: bool>(
        &mut self,
        code: &[Dec<T>],
        machine: &MachineSpec,
    ) {
        let c = self;
        debug_assert_eq!((G, HIGH), (c.groups, c.high));
        let groups = G;
        let w = machine.first_input();
        c.reset_locs(machine);
        let table = match T::KIND {
            Kind::F32 => &SIMPLE_F32,
            Kind::I32 => &SIMPLE_I32,
        };
        for ins in code {
            let Sources { b_reg, b_const, folded, .. } = c.sources(ins);
            let dst = ins.dst;
            if let Some(v) = folded {
                c.locs[dst as usize & (REGS - 1)] = Loc::Const(v);
                continue;
            }
            // `emit` may load a memory first operand into `d` before reading `b`: if `b` is
            // `d` itself, the load goes to the scratch register instead (a commutative
            // one-instruction op swaps its operands and needs no load).
            let simple = table[ins.op as usize].filter(|_| ins.op != Op::Div || b_const.is_some());
            let swaps = commutes(T::KIND, ins.op) && simple.is_some();
            if let Some(vop) = simple {
                // The common case, without `emit`'s dispatch: one instruction per group, the
                // sources' locations looked up once.
                let b_pool = b_reg.is_none().then(|| Rm::Mem(c.splat(ins.b_const.bits())));
                for g in 0..groups {
                    let d = fixed_reg::<HIGH>(g * w + dst as usize);
                    let a = c.fixed_operand::<HIGH>(ins.a, g, w);
                    let b = match (b_reg, b_pool) {
                        (Some(r), _) => c.fixed_operand::<HIGH>(r, g, w),
                        (None, Some(m)) => m,
                        (None, None) => unreachable!("a pool operand without a register"),
                    };
                    let (a, b) = match (a, b) {
                        (Rm::Mem(_), Rm::Reg(_)) if swaps => (b, a),
                        ab => ab,
                    };
                    let ra = match a {
                        Rm::Reg(x) => x,
                        // Not into `d` if `b` is `d`: its value is still to be read.
                        Rm::Mem(m) => {
                            let x = if b == Rm::Reg(d) { SCRATCH2 } else { d };
                            c.a.load(x, m);
                            x
                        }
                    };
                    c.a.v3(vop, d, ra, b);
                }
                c.locs[dst as usize & (REGS - 1)] = Loc::Dyn;
                continue;
            }
            // Of the multi-instruction operations only f32 division (a compare and a blend)
            // needs registers below 16; shifts, |x|, √ and aq have EVEX forms throughout.
            let vex_only = T::KIND == Kind::F32 && ins.op == Op::Div;
            for g in 0..groups {
                let d = fixed_reg::<HIGH>(g * w + dst as usize);
                let a = c.fixed_operand::<HIGH>(ins.a, g, w);
                let b = match b_reg {
                    Some(r) => c.fixed_operand::<HIGH>(r, g, w),
                    None => Rm::Mem(c.splat(ins.b_const.bits())),
                };
                let high = |rm: Rm| matches!(rm, Rm::Reg(x) if x.0 >= 16);
                if vex_only && (d.0 >= 16 || high(a) || high(b)) {
                    // The compare and blend of protected division have VEX forms only:
                    // compute in xmm13 from copies in registers below 16, then move.
                    let low = |c: &mut Self, rm: Rm, x: Xmm| match rm {
                        Rm::Reg(r) if r.0 >= 16 => {
                            c.a.v2(asm::VMOVUPS_LOAD, x, rm);
                            Rm::Reg(x)
                        }
                        rm => rm,
                    };
                    let a = low(c, a, SCRATCH3);
                    let b = low(c, b, SCRATCH2);
                    c.emit(ins.op, SCRATCH3, a, b, b_const);
                    c.a.v2(asm::VMOVUPS_LOAD, d, Rm::Reg(SCRATCH3));
                    continue;
                }
                let a = match a {
                    Rm::Mem(m) if b == Rm::Reg(d) && !swaps => {
                        c.a.load(SCRATCH2, m);
                        Rm::Reg(SCRATCH2)
                    }
                    a => a,
                };
                c.emit(ins.op, d, a, b, b_const);
            }
            c.locs[dst as usize & (REGS - 1)] = Loc::Dyn;
        }
        // The outputs are read through `operand`: point their values at their registers.
        for r in machine.first_output()..w {
            for g in 0..groups {
                let x = fixed_reg::<HIGH>(g * w + r);
                *c.val(r as u8, g) = Val { reg: Some(x.0), spilled: false, next_use: NEVER };
            }
        }
    }

    /// Where an instruction's sources are, and its value if both are constants.
    #[inline(always)]
    fn sources(&self, ins: &Dec<T>) -> Sources<T> {
        let a_loc = self.loc(ins.a);
        let b_reg = (ins.b != NO_REG).then_some(ins.b);
        let b_loc = match b_reg {
            Some(r) => self.loc(r),
            None => Loc::Const(ins.b_const),
        };
        let constant = |l: Loc<T>| match l {
            Loc::Const(c) => Some(c),
            _ => None,
        };
        let b_const = constant(b_loc);
        let folded = analysis::fold(ins.op, constant(a_loc), b_const);
        Sources { a_loc, b_loc, b_reg, b_const, folded }
    }

    /// Where register `r` of group `g` is read in [`Self::iteration_fixed`].
    #[inline(always)]
    fn fixed_operand<const HIGH: bool>(&mut self, r: u8, g: usize, w: usize) -> Rm {
        match self.loc(r) {
            Loc::Dyn => Rm::Reg(fixed_reg::<HIGH>(g * w + r as usize)),
            _ => self.operand(r, g),
        }
    }

    /// Every register's initial location: writable ones hold 0, inputs their columns.
    fn reset_locs(&mut self, machine: &MachineSpec) {
        let first_input = machine.first_input();
        for (r, loc) in self.locs[..machine.register_count()].iter_mut().enumerate() {
            *loc = if r < first_input {
                Loc::Const(T::default())
            } else {
                Loc::Input((r - first_input) as u8)
            };
        }
    }

    /// The end of an iteration: outputs stored, or reduced against the target (with `masked`,
    /// a partial last iteration takes a copy of the reduction that masks the missing cases).
    fn outputs(&mut self, machine: &MachineSpec, entry: Entry, outputs: &[Gpr], masked: bool) {
        let c = self;
        let first_output = machine.first_output();
        match entry {
            Entry::Predict => {
                for (o, &col) in outputs.iter().enumerate() {
                    for g in 0..c.groups {
                        let v = c.operand((first_output + o) as u8, g);
                        let x = c.in_reg(SCRATCH, v);
                        c.a.store(Mem::indexed(col, OFF, (c.vbytes * g) as i32), x);
                    }
                }
            }
            Entry::Fused(terms) => {
                let out = first_output as u8;
                let key = c.epilogue_key(out, terms, masked);
                if let Some(key) = key
                    && c.replay_epilogue(&key)
                {
                    return;
                }
                let mark = c.a.mark();
                if masked {
                    // TMP = bytes of cases left from this iteration on.
                    c.a.mov(TMP, N_BYTES);
                    c.a.sub(TMP, OFF);
                    c.a.cmp_imm(TMP, (c.vbytes * c.groups) as i32);
                    let partial = c.a.jcc_forward(asm::Cc::B);
                    fused_epilogue(c, out, terms, false);
                    let done = c.a.jmp_forward();
                    c.a.bind(partial);
                    fused_epilogue(c, out, terms, true);
                    c.a.bind(done);
                } else {
                    fused_epilogue(c, out, terms, false);
                }
                if let Some(key) = key {
                    c.record_epilogue(key, mark);
                }
            }
        }
    }

    /// What the fused epilogue's code depends on, if it can be replayed: not when the output
    /// is a constant (its pool entry's index is the program's own).
    fn epilogue_key(&mut self, out: u8, terms: Terms, masked: bool) -> Option<EpilogueKey> {
        let mut outs = [None; MAX_GROUPS];
        for (g, o) in outs.iter_mut().enumerate().take(self.groups) {
            let rm = self.operand(out, g);
            if matches!(rm, Rm::Mem(Mem::Const(_))) {
                return None;
            }
            *o = Some(rm);
        }
        Some(EpilogueKey {
            kind: T::KIND,
            terms,
            groups: self.groups,
            vbytes: self.vbytes,
            masked,
            frame_slots: self.frame_slots,
            outs,
        })
    }

    /// Appends the epilogue recorded under `key` on this thread, if there is one.
    fn replay_epilogue(&mut self, key: &EpilogueKey) -> bool {
        EPILOGUES.with_borrow(|cache| {
            let Some((_, e)) = cache.iter().find(|(k, _)| k == key) else { return false };
            let (a, pool) = (&mut self.a, &mut self.pool);
            a.replay(&e.bytes, &e.fixups, |i| constant_index(pool, e.entries[i]) as u32);
            true
        })
    }

    fn record_epilogue(&mut self, key: EpilogueKey, mark: (usize, usize)) {
        let (bytes, fixups) = self.a.recorded(mark);
        let entries = fixups.iter().map(|&(_, _, k)| self.pool[k as usize]).collect();
        EPILOGUES.with_borrow_mut(|cache| {
            if cache.len() == EPILOGUE_CACHE {
                cache.remove(0);
            }
            cache.push((key, Epilogue { bytes, fixups, entries }));
        });
    }

    /// [`Self::iteration`] with Belady register allocation over all groups' values.
    fn iteration_allocated(&mut self, code: &[Dec<T>], machine: &MachineSpec) {
        let c = self;
        let groups = c.groups;
        c.reset_locs(machine);
        let registers = machine.register_count();
        c.vals[..registers].iter_mut().for_each(|v| *v = [Val::default(); MAX_GROUPS]);
        c.owner = [None; 16];
        c.taken = 0;

        // Body: instruction-major, so the groups' independent chains interleave.
        for ins in code {
            let link = &ins.link;
            let Sources { a_loc, b_loc, b_reg, b_const, folded } = c.sources(ins);
            let dst = ins.dst;
            if let Some(v) = folded {
                c.kill(dst);
                c.locs[dst as usize & (REGS - 1)] = Loc::Const(v);
                continue;
            }
            let (a_dyn, b_dyn) = (a_loc.is_dyn(), b_loc.is_dyn());
            for g in 0..groups {
                let a = c.operand(ins.a, g);
                let b = match b_reg {
                    Some(r) => c.operand(r, g),
                    None => Rm::Mem(c.splat(ins.b_const.bits())),
                };
                // Sources whose value dies here give their register up after the op.
                let mut dying: [Option<Xmm>; 2] = [None; 2];
                if a_dyn {
                    c.val(ins.a, g).next_use = link[1];
                    if link[1] == NEVER
                        && let Rm::Reg(x) = a
                    {
                        dying[0] = Some(x);
                    }
                }
                if b_dyn && let Some(r) = b_reg {
                    c.val(r, g).next_use = link[2];
                    if link[2] == NEVER
                        && let Rm::Reg(x) = b
                    {
                        dying[1] = Some(x);
                    }
                }
                let reg_of = |rm: Rm| match rm {
                    Rm::Reg(x) => Some(x),
                    Rm::Mem(_) => None,
                };
                let keep = [reg_of(a), reg_of(b)];
                let d = match (dying, a) {
                    ([Some(x), _], _) => x,
                    // `d` may alias `b` only if `a` needs no load into it first.
                    ([None, Some(y)], Rm::Reg(_)) => y,
                    _ => c.alloc(&keep),
                };
                c.emit(ins.op, d, a, b, b_const);
                if let Some(x) = dying[0] {
                    c.free(x);
                }
                if let Some(x) = dying[1] {
                    c.free(x);
                }
                // The destination's old value (this group's) is dead now: its reads came first.
                if c.loc(dst).is_dyn()
                    && let Some(x) = c.val(dst, g).reg
                {
                    c.free(Xmm(x));
                }
                c.free(d);
                c.own(d, dst, g);
                // `locs[dst]` changes only after all groups, which may still read the old value.
                *c.val(dst, g) = Val { reg: Some(d.0), spilled: false, next_use: link[0] };
            }
            c.locs[dst as usize & (REGS - 1)] = Loc::Dyn;
        }
    }
}

/// Adds the reduction terms of output 0 against the target into the 16 f64 lanes, case `i`
/// of this iteration into lane `(lane_base + i) % 16`, exactly as `codegen` does (each lane
/// receives its terms in case order, so the sums are the same bit for bit). It works on
/// each 4-case quarter of memory: in wide code with one 256-bit f64 instruction per quarter
/// (wide code's blocks are multiples of 8 cases, so `lane_base` is a multiple of 8 and a
/// quarter's 4 lanes never wrap around the 16), in xmm code with two 128-bit ones. With
/// `masked` (a partial last block), the terms of the cases from the count on are `+0.0`.
fn fused_epilogue<T: JitValue>(c: &mut Compiler<'_, T>, out: u8, terms: Terms, masked: bool) {
    use asm::*;
    let groups = c.groups;

    // Every group's output in memory first, so that all vector registers are free below.
    let mut f_mem = [Mem::Const(0); MAX_GROUPS];
    for (g, slot) in f_mem.iter_mut().enumerate().take(groups) {
        *slot = match c.operand(out, g) {
            Rm::Mem(m) => m,
            Rm::Reg(x) => {
                let m = Mem::at(asm::RSP, (c.vbytes * (c.frame_slots - groups + g)) as i32);
                c.a.store(m, x);
                m
            }
        };
    }
    // Masked: xmm4 = the bytes of cases left (TMP) in every 64-bit lane; a term's lane is
    // kept where its case's byte offset in this iteration is below that.
    let left = Xmm(4);
    let keep = Xmm(5);
    if masked {
        c.a.vmovq_from_gpr(left, TMP);
        c.a.v2(VPBROADCASTQ, left, Rm::Reg(left));
    }
    let wide = c.vbytes == 32;
    let halves = if wide { 1 } else { 2 };
    let widen = match T::KIND {
        Kind::F32 => VCVTPS2PD,
        Kind::I32 => VCVTDQ2PD,
    };
    // Only where it is read: an unused entry would be 32 bytes of pool in every program.
    let abs64 = (terms == Terms::AbsError)
        .then(|| c.constant([u32::MAX, 0x7FFF_FFFF, u32::MAX, 0x7FFF_FFFF]));
    let quarters_per_group = c.vbytes / 16;
    for q in 0..groups * quarters_per_group {
        // Quarter `q` holds cases 4q..4q+4 of this iteration.
        let fm = match f_mem[q / quarters_per_group] {
            // Constant pool entries are splats: every quarter reads the same bytes.
            m @ Mem::Const(_) => m,
            m => m.offset((16 * (q % quarters_per_group)) as i32),
        };
        // Lane address: sums + ((lane_base·8 + off·2 + 32q) & 127).
        c.a.lea(TMP, Mem::Base { base: BASE8, index: Some(OFF), disp: 32 * q as i32 });
        c.a.add(TMP, OFF);
        c.a.and_imm(TMP, 127);
        c.a.add(TMP, SUMS);
        let y = Mem::indexed(TARGET, OFF, (16 * q) as i32);
        for half in 0..halves {
            let (f, yv) = (Xmm(0), Xmm(1));
            let fh = match fm {
                Mem::Const(_) => fm,
                m => m.offset(8 * half),
            };
            c.a.v2(widen, f, Rm::Mem(fh));
            c.a.v2(widen, yv, Rm::Mem(y.offset(8 * half)));
            let t: &[Xmm] = match terms {
                Terms::AbsError => {
                    c.a.v3(VSUBPD, Xmm(2), f, Rm::Reg(yv));
                    c.a.v3(VANDPD, Xmm(2), Xmm(2), Rm::Mem(abs64.expect("made for AbsError")));
                    &[Xmm(2)]
                }
                Terms::SquaredError => {
                    c.a.v3(VSUBPD, Xmm(2), f, Rm::Reg(yv));
                    c.a.v3(VMULPD, Xmm(2), Xmm(2), Rm::Reg(Xmm(2)));
                    &[Xmm(2)]
                }
                Terms::Moments => {
                    c.a.v3(VMULPD, Xmm(2), f, Rm::Reg(f));
                    c.a.v3(VMULPD, Xmm(3), f, Rm::Reg(yv));
                    &[Xmm(0), Xmm(2), Xmm(3)]
                }
            };
            if masked {
                // The byte offsets of this half's cases, one per 64-bit lane.
                let first = 4 * q + 2 * half as usize;
                let mut offsets = [0u32; 8];
                for (j, lane) in offsets.chunks_mut(2).enumerate() {
                    lane[0] = 4 * (first + j % (4 / halves as usize)) as u32;
                }
                let offsets = c.constant_words(offsets);
                c.a.v3(VPCMPGTQ, keep, left, Rm::Mem(offsets));
                for &x in t {
                    c.a.v3(VANDPD, x, x, Rm::Reg(keep));
                }
            }
            for (term, &x) in t.iter().enumerate() {
                let acc = Mem::at(TMP, (term * 128) as i32 + 16 * half);
                c.a.v3(VADDPD, x, x, Rm::Mem(acc));
                c.a.store(acc, x);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splat_table_finds_every_constant_again_and_grows() {
        let columns = [None; 1];
        let mut c = Compiler::<i32> {
            a: Asm::with_capacity(16, true),
            groups: 1,
            vbytes: 32,
            locs: [Loc::Dyn; REGS],
            vals: [[Val::default(); MAX_GROUPS]; REGS],
            owner: [None; 16],
            taken: 0,
            pool: Vec::new(),
            // Far too small: the table must grow instead of filling up.
            splats: vec![(0, 0); 4],
            columns: &columns,
            frame_slots: 0,
            evex: false,
            high: false,
        };
        let values: Vec<u32> = (0..500u32).map(|i| i.wrapping_mul(2_654_435_761) ^ 7).collect();
        let first: Vec<Mem> = values.iter().map(|&v| c.splat(v)).collect();
        assert_eq!(c.pool.len(), 500);
        assert!(c.splats.len() >= 1000, "table of {} for 500 entries", c.splats.len());
        for (&v, &m) in values.iter().zip(&first) {
            assert_eq!(c.splat(v), m, "{v:#x} found again at the same entry");
            let Mem::Const(k) = m else { panic!("a pool operand") };
            assert_eq!(c.pool[k as usize], [v; 8]);
        }
        assert_eq!(c.pool.len(), 500, "no duplicates added");
    }

    /// A replayed epilogue is the code a fresh one would be, whatever ran before on the
    /// thread: each shape compiled with an empty cache, then again after other shapes filled
    /// it (and evicted some), gives the same bytes.
    #[test]
    fn replayed_epilogues_are_the_code_emitted_afresh() {
        use crate::bench::{Xoshiro256PlusPlus, bench_machine, effective_program};
        use rand::SeedableRng;
        fn shapes<T: JitValue>(kind: Kind, out: &mut Vec<(Vec<u8>, Box<dyn Fn() -> Vec<u8>>)>) {
            let m = bench_machine(kind);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
            for len in [1, 5, 40] {
                let code = effective_program(&m, len, &mut rng);
                for terms in [Terms::Moments, Terms::AbsError, Terms::SquaredError] {
                    for groups in 1..=MAX_GROUPS {
                        for (wide, evex) in [(true, true), (false, true), (true, false)] {
                            let (code, m) = (code.clone(), m.clone());
                            let entry = Entry::Fused(terms);
                            let emit = move || {
                                compile::<T>(&code, &m, entry, groups, wide, evex)
                                    .expect("supported")
                                    .bytes
                            };
                            EPILOGUES.with_borrow_mut(Vec::clear);
                            out.push((emit(), Box::new(emit)));
                        }
                    }
                }
            }
        }
        let mut all = Vec::new();
        shapes::<f32>(Kind::F32, &mut all);
        shapes::<i32>(Kind::I32, &mut all);
        assert!(all.len() > 2 * EPILOGUE_CACHE);
        for round in 0..2 {
            for (k, (fresh, emit)) in all.iter().enumerate() {
                assert_eq!(&emit(), fresh, "shape {k}, round {round}");
            }
        }
    }
}
