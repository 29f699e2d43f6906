//! The emission driver: prologue, the loop over blocks of cases, epilogue; the entry point.

use evojit_engine::isa::Instr;
use evojit_engine::machine::MachineSpec;

use super::asm::{self, Asm, Gpr, Mem};
use super::decode::{decode, next_uses};
use super::fixed::{Fixed, fixed};
use super::*;
use crate::arena::CodeBytes;
use crate::linear::codegen::{
    A_INPUTS, A_LANE_BASE, A_N, A_OUTPUTS, A_SUMS, A_TARGET, Entry, JitValue, MAX_GROUPS,
};
use crate::linear::validate::{self, InvalidCode};

/// [`compile`]'s working vectors between programs.
#[derive(Default)]
pub(super) struct Buffers {
    fixups: Vec<(usize, usize, u32)>,
    pool: Vec<[u32; 8]>,
    splats: Vec<(u32, u32)>,
}

thread_local! {
    static BUFFERS: std::cell::RefCell<Buffers> = std::cell::RefCell::new(Buffers::default());
}

/// Compiles `code` (the effective instructions of a program on `machine`) to a
/// relocation-free function with the [`crate::linear::codegen::Args`] signature, or
/// `Ok(None)` if this tier does not support it (see [`supports`]). `groups` (1..=4)
/// independent vectors of cases are interleaved per iteration; `wide` selects ymm vectors
/// (8 cases) over xmm (4); `evex` allows registers 16..31 where the host has them
/// ([`evex_supported`]). The function takes a multiple of [`block`]`(groups, wide)` cases, or
/// with [`masked_tail`] any count (reading whole blocks).
///
/// The machine, every instruction and `groups` are validated first
/// ([`crate::linear::validate`]): code for an out-of-range register would address memory
/// outside its frame.
pub fn compile<T: JitValue>(
    code: &[Instr],
    machine: &MachineSpec,
    entry: Entry,
    groups: usize,
    wide: bool,
    evex: bool,
) -> Result<Option<CodeBytes>, InvalidCode> {
    validate::check_groups("x86_groups", groups)?;
    validate::check_codes(&[code], machine, T::KIND)?;
    Ok(compile_unchecked::<T>(code, machine, entry, groups, wide, evex))
}

/// [`compile`] without validation, for callers that validated a whole batch already.
/// Safe to call (it returns bytes, it runs nothing), but on invalid input the bytes would
/// access memory out of bounds when run, and it may panic.
pub(crate) fn compile_unchecked<T: JitValue>(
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

impl<T: JitValue> Compiler<'_, T> {
    /// One loop iteration over `self.groups` vectors of cases at `OFF`: the body, then the
    /// outputs (stored, or reduced against the target). Register state starts afresh.
    /// `masked`: the last iteration may be partial ([`masked_tail`]).
    pub(super) fn iteration(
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

    /// Every register's initial location: writable ones hold 0, inputs their columns.
    pub(super) fn reset_locs(&mut self, machine: &MachineSpec) {
        let first_input = machine.first_input();
        for (r, loc) in self.locs[..machine.register_count()].iter_mut().enumerate() {
            *loc = if r < first_input {
                Loc::Const(T::default())
            } else {
                Loc::Input((r - first_input) as u8)
            };
        }
    }
}
