//! The end of an iteration: outputs stored, or the fused fitness reduction, recorded once per shape and replayed.

use evojit_engine::fitness::Terms;
use evojit_engine::machine::{Kind, MachineSpec};

use super::asm::{self, Gpr, Mem, Rm};
use super::pool::constant_index;
use super::{BASE8, Compiler, N_BYTES, OFF, SCRATCH, SUMS, TARGET, TMP};
use crate::linear::codegen::{Entry, JitValue, MAX_GROUPS};

/// Everything the fused epilogue's code depends on ([`Compiler::epilogue_key`]).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) struct EpilogueKey {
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
pub(super) struct Epilogue {
    bytes: Vec<u8>,
    fixups: Vec<(usize, usize, u32)>,
    entries: Vec<[u32; 8]>,
}

/// Recorded epilogues kept per thread: a run compiles for one machine, fitness and a case
/// count or two, so a few cover it.
pub(super) const EPILOGUE_CACHE: usize = 8;

thread_local! {
    /// The fused epilogue (≈ 30 vector and integer instructions per group, the same for every
    /// program of a run) is emitted once per shape and then copied: at 16 instructions it was
    /// a fifth of the compile time.
    static EPILOGUES: std::cell::RefCell<Vec<(EpilogueKey, Epilogue)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

impl<T: JitValue> Compiler<'_, T> {
    /// The end of an iteration: outputs stored, or reduced against the target (with `masked`,
    /// a partial last iteration takes a copy of the reduction that masks the missing cases).
    pub(super) fn outputs(
        &mut self,
        machine: &MachineSpec,
        entry: Entry,
        outputs: &[Gpr],
        masked: bool,
    ) {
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
    pub(super) fn epilogue_key(
        &mut self,
        out: u8,
        terms: Terms,
        masked: bool,
    ) -> Option<EpilogueKey> {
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
    pub(super) fn replay_epilogue(&mut self, key: &EpilogueKey) -> bool {
        EPILOGUES.with_borrow(|cache| {
            let Some((_, e)) = cache.iter().find(|(k, _)| k == key) else { return false };
            let (a, pool) = (&mut self.a, &mut self.pool);
            a.replay(&e.bytes, &e.fixups, |i| constant_index(pool, e.entries[i]) as u32);
            true
        })
    }

    pub(super) fn record_epilogue(&mut self, key: EpilogueKey, mark: (usize, usize)) {
        let (bytes, fixups) = self.a.recorded(mark);
        let entries = fixups.iter().map(|&(_, _, k)| self.pool[k as usize]).collect();
        EPILOGUES.with_borrow_mut(|cache| {
            if cache.len() == EPILOGUE_CACHE {
                cache.remove(0);
            }
            cache.push((key, Epilogue { bytes, fixups, entries }));
        });
    }
}

/// Adds the reduction terms of output 0 against the target into the 16 f64 lanes, case `i`
/// of this iteration into lane `(lane_base + i) % 16`, exactly as `codegen` does (each lane
/// receives its terms in case order, so the sums are the same bit for bit). It works on
/// each 4-case quarter of memory: in wide code with one 256-bit f64 instruction per quarter
/// (wide code's blocks are multiples of 8 cases, so `lane_base` is a multiple of 8 and a
/// quarter's 4 lanes never wrap around the 16), in xmm code with two 128-bit ones. With
/// `masked` (a partial last block), the terms of the cases from the count on are `+0.0`.
pub(super) fn fused_epilogue<T: JitValue>(
    c: &mut Compiler<'_, T>,
    out: u8,
    terms: Terms,
    masked: bool,
) {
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

    /// A replayed epilogue is the code a fresh one would be, whatever ran before on the
    /// thread: each shape compiled with an empty cache, then again after other shapes filled
    /// it (and evicted some), gives the same bytes.
    #[test]
    fn replayed_epilogues_are_the_code_emitted_afresh() {
        use evojit_engine::isa::{self, Instr, Operand};
        use evojit_engine::program::Program;
        use rand::{RngExt, SeedableRng};
        use rand_xoshiro::Xoshiro256PlusPlus;
        /// The effective part of `len` random instructions on the tier's operations.
        fn program(m: &MachineSpec, len: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<Instr> {
            let words = (0..len)
                .map(|_| {
                    let op = m.ops[rng.random_range(0..m.ops.len())];
                    let src2 = if rng.random_bool(0.25) {
                        {
                            // The float machine's immediates index its constant table.
                            let n = if m.constants.is_empty() { 32 } else { m.constants.len() };
                            Operand::Imm(rng.random_range(0..n) as u16)
                        }
                    } else {
                        Operand::Reg(rng.random_range(0..m.register_count()) as u8)
                    };
                    isa::encode(&Instr {
                        op,
                        dst: rng.random_range(0..m.writable()) as u8,
                        src1: rng.random_range(0..m.register_count()) as u8,
                        src2: if op.is_unary() { Operand::Reg(0) } else { src2 },
                    })
                })
                .collect();
            Program::new(words).effective(m).expect("valid words")
        }
        fn shapes<T: JitValue>(kind: Kind, out: &mut Vec<(Vec<u8>, Box<dyn Fn() -> Vec<u8>>)>) {
            let inputs: Vec<String> = (0..4).map(|k| format!("x{k}")).collect();
            let mut m = match kind {
                Kind::I32 => MachineSpec::nordin(inputs, vec!["y".into()]),
                Kind::F32 => MachineSpec::float(inputs, vec!["y".into()], vec![0.5, 1.0, -1.0]),
            };
            m.ops = super::super::ops(kind).to_vec();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
            for len in [1, 8, 80] {
                let code = program(&m, len, &mut rng);
                for terms in [Terms::Moments, Terms::AbsError, Terms::SquaredError] {
                    for groups in 1..=MAX_GROUPS {
                        for (wide, evex) in [(true, true), (false, true), (true, false)] {
                            let (code, m) = (code.clone(), m.clone());
                            let entry = Entry::Fused(terms);
                            let emit = move || {
                                super::super::compile::<T>(&code, &m, entry, groups, wide, evex)
                                    .expect("valid")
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
