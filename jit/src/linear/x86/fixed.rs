//! Fixed registers: every writable register of every group in a vector register of its own.

use evojit_engine::isa::Op;
use evojit_engine::machine::{Kind, MachineSpec};

use super::asm::{self, Rm, Xmm};
use super::lower::{SIMPLE_F32, SIMPLE_I32, commutes};
use super::{ALLOCATABLE, Compiler, Dec, Loc, NEVER, REGS, SCRATCH2, Sources, Val};
use crate::linear::codegen::JitValue;

/// How an iteration's vector registers are assigned.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Fixed {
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
pub(super) const FIXED_EVEX: usize = 13 + 16;
/// The third scratch register of EVEX code.
pub(super) const SCRATCH3: Xmm = Xmm(13);

/// Fixed register number `k`: xmm`k`, except from 13 on in [`Fixed::Evex`] code (`HIGH`),
/// xmm16.. (in VEX code `k` stays below 14).
#[inline(always)]
pub(super) fn fixed_reg<const HIGH: bool>(k: usize) -> Xmm {
    Xmm(if HIGH && k >= 13 { k + 3 } else { k } as u8)
}

pub(super) fn fixed(machine: &MachineSpec, groups: usize, evex: bool) -> Fixed {
    let n = machine.first_input() * groups;
    if n <= ALLOCATABLE as usize {
        Fixed::Vex
    } else if evex && n <= FIXED_EVEX {
        Fixed::Evex
    } else {
        Fixed::No
    }
}

impl<T: JitValue> Compiler<'_, T> {
    /// [`Self::iteration`] when the writable registers fit: writable register `r` of group
    /// `g` lives in fixed register number `g·w + r` (`w` writable registers;
    /// [`fixed_reg`]) whenever it is computed, inputs stay memory operands, constants
    /// stay folded or pool operands. No allocation, no spills, no next-use links: the
    /// cheapest compile, and no slower code, since the register allocator would keep these
    /// values in registers anyway.
    pub(super) fn iteration_fixed<const G: usize, const HIGH: bool>(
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
            // Of the multi-instruction operations f32 division (a compare and a blend) and
            // the transcendentals (compares, blends, conversions, min/max, vroundps) need
            // registers below 16; shifts, |x|, √ and aq have EVEX forms throughout.
            let vex_only = T::KIND == Kind::F32
                && matches!(ins.op, Op::Div | Op::Sin | Op::Cos | Op::Exp | Op::Log);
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

    /// Where register `r` of group `g` is read in [`Self::iteration_fixed`].
    #[inline(always)]
    pub(super) fn fixed_operand<const HIGH: bool>(&mut self, r: u8, g: usize, w: usize) -> Rm {
        match self.loc(r) {
            Loc::Dyn => Rm::Reg(fixed_reg::<HIGH>(g * w + r as usize)),
            _ => self.operand(r, g),
        }
    }
}
