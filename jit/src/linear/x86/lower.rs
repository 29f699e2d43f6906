//! Operation lowering: each linear-GP operation as the vector instructions that compute it.

use evojit_engine::isa::Op;
use evojit_engine::machine::Kind;

use super::asm::{self, Rm, Xmm};
use super::{Compiler, Dec, Loc, NO_REG, SCRATCH, SCRATCH2, Sources, analysis};
use crate::linear::codegen::JitValue;

/// Whether `op` commutes (a memory first operand can be swapped to second place).
pub(super) fn commutes(kind: Kind, op: Op) -> bool {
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
pub(super) const fn simple_ops(kind: Kind) -> [Option<asm::VOp>; Op::ALL.len()] {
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
pub(super) const SIMPLE_F32: [Option<asm::VOp>; Op::ALL.len()] = simple_ops(Kind::F32);
pub(super) const SIMPLE_I32: [Option<asm::VOp>; Op::ALL.len()] = simple_ops(Kind::I32);

impl<T: JitValue> Compiler<'_, T> {
    /// Emits `d = op(a, b)` for one group. `b_const` is the second operand if constant.
    pub(super) fn emit(&mut self, op: Op, d: Xmm, a: Rm, b: Rm, b_const: Option<T>) {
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
                self.and_const(VANDPS, d, a, mask);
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
            (Kind::F32, Op::Sin | Op::Cos | Op::Exp | Op::Log) => {
                self.emit_transcendental(op, d, a);
            }
            (Kind::I32, Op::Shl | Op::Shr) => {
                let left = op == Op::Shl;
                if let Some(c) = b_const {
                    let ra = self.in_reg(d, a);
                    let ext = if left { SHIFT_LEFT } else { SHIFT_RIGHT_LOGICAL };
                    self.a.vpshiftd_imm(ext, d, ra, (c.bits() & 31) as u8);
                } else {
                    let mask = self.splat(31);
                    self.and_const(VPAND, SCRATCH, b, mask);
                    let ra = self.in_reg(d, a);
                    self.a.vpshiftvd(if left { VPSLLVD } else { VPSRLVD }, d, ra, Rm::Reg(SCRATCH));
                }
            }
            _ => unreachable!("checked by `supports`"),
        }
    }

    /// Where an instruction's sources are, and its value if both are constants.
    #[inline(always)]
    pub(super) fn sources(&self, ins: &Dec<T>) -> Sources<T> {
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
}
