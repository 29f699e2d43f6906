//! The f32 transcendental operations (`sin cos exp log`) as vector code: the very sequences
//! of IEEE operations that `evojit_engine::approx` defines, step for step, so that the x86
//! tier agrees with the interpreter bit for bit without leaving vector registers.
//!
//! Each sequence works in the destination and the two scratch registers only (no machine
//! register is disturbed), with constants as pool operands. It reads `a` before its first
//! write to `d`, or in that very instruction, so `d` may be `a`'s register. The compares,
//! blends, conversions, `min`/`max` and `vroundps` are VEX-only, so all four operations are
//! computed in registers below 16 (the fixed EVEX path moves operands there first).

use evojit_engine::approx::*;
use evojit_engine::isa::Op;

use super::asm::{self, Rm, Xmm};
use super::{Compiler, SCRATCH, SCRATCH2};
use crate::linear::codegen::JitValue;

const S1: Xmm = SCRATCH;
const S2: Xmm = SCRATCH2;
/// `vcmpps` predicates.
const EQ_OQ: u8 = 0;
const NLT_US: u8 = 5;
/// `vroundps` immediate: to nearest, ties to even (precision exception suppressed).
const NEAREST: u8 = 0b1000;

impl<T: JitValue> Compiler<'_, T> {
    fn c(&mut self, v: f32) -> Rm {
        Rm::Mem(self.splat(v.to_bits()))
    }

    fn ci(&mut self, v: i32) -> Rm {
        Rm::Mem(self.splat(v as u32))
    }

    /// `dst = src op c`.
    fn op_c(&mut self, op: asm::VOp, dst: Xmm, src: Xmm, c: f32) {
        let c = self.c(c);
        self.a.v3(op, dst, src, c);
    }

    /// `dst = a op b` with `a` an operand that may be in memory (loaded into `dst` first:
    /// callers pass a `dst` other than `b`).
    fn op_rm(&mut self, op: asm::VOp, dst: Xmm, a: Rm, b: Rm) {
        let ra = self.in_reg(dst, a);
        self.a.v3(op, dst, ra, b);
    }

    /// Emits `d = op(a)` for `op` one of `Sin Cos Exp Log`.
    pub(super) fn emit_transcendental(&mut self, op: Op, d: Xmm, a: Rm) {
        match op {
            Op::Sin | Op::Cos => self.sin_cos(op == Op::Cos, d, a),
            Op::Exp => self.exp(d, a),
            Op::Log => self.log(d, a),
            _ => unreachable!("not a transcendental operation"),
        }
    }

    /// [`evojit_engine::approx::sin`] / [`evojit_engine::approx::cos`].
    fn sin_cos(&mut self, cos: bool, d: Xmm, a: Rm) {
        use asm::*;
        let inv_pi = self.c(FRAC_1_PI);
        self.op_rm(VMULPS, S1, a, inv_pi);
        if cos {
            self.op_c(VSUBPS, S1, S1, 0.5);
        }
        self.a.vroundps(S1, Rm::Reg(S1), NEAREST);
        if cos {
            self.op_c(VADDPS, S1, S1, 0.5);
        }
        // S1 = k (or k + ½); d = x − k·π in three parts.
        self.op_c(VMULPS, S2, S1, PI_A);
        self.op_rm(VSUBPS, d, a, Rm::Reg(S2));
        self.op_c(VMULPS, S2, S1, PI_B);
        self.a.v3(VSUBPS, d, d, Rm::Reg(S2));
        self.op_c(VMULPS, S2, S1, PI_C);
        self.a.v3(VSUBPS, d, d, Rm::Reg(S2));
        // Clamp: max(−C, min(C, r)), the constants first so that NaN passes.
        self.load_c(S2, SIN_CLAMP);
        self.a.v3(VMINPS, S2, S2, Rm::Reg(d));
        self.load_c(d, -SIN_CLAMP);
        self.a.v3(VMAXPS, d, d, Rm::Reg(S2));
        if cos {
            self.op_c(VADDPS, S1, S1, 0.5);
        }
        // The parity of the multiple flips the sign of r.
        self.a.v2(VCVTPS2DQ, S1, Rm::Reg(S1));
        self.a.vpshiftd_imm(SHIFT_LEFT, S1, S1, 31);
        self.a.v3(VXORPS, d, d, Rm::Reg(S1));
        // r + r·z·(S3 + z·(S5 + …)), z = r².
        let [c11, c9, c7, c5, c3] = SIN_COEFFS;
        self.a.v3(VMULPS, S1, d, Rm::Reg(d));
        self.op_c(VMULPS, S2, S1, c11);
        for c in [c9, c7, c5, c3] {
            self.op_c(VADDPS, S2, S2, c);
            self.a.v3(VMULPS, S2, S2, Rm::Reg(S1));
        }
        self.a.v3(VMULPS, S2, S2, Rm::Reg(d));
        self.a.v3(VADDPS, d, d, Rm::Reg(S2));
    }

    /// [`evojit_engine::approx::exp`].
    fn exp(&mut self, d: Xmm, a: Rm) {
        use asm::*;
        self.load_c(S1, EXP_HI);
        self.a.v3(VMINPS, S1, S1, a);
        self.load_c(S2, EXP_LO);
        self.a.v3(VMAXPS, S1, S2, Rm::Reg(S1));
        // S1 = t; S2 = k; d = r.
        self.op_c(VMULPS, S2, S1, LOG2_E);
        self.a.vroundps(S2, Rm::Reg(S2), NEAREST);
        self.op_c(VMULPS, d, S2, LN2_A);
        self.a.v3(VSUBPS, d, S1, Rm::Reg(d));
        self.op_c(VMULPS, S1, S2, LN2_B);
        self.a.v3(VSUBPS, d, d, Rm::Reg(S1));
        self.op_c(VMULPS, S1, d, EXP_COEFFS[0]);
        for &c in &EXP_COEFFS[1..] {
            self.op_c(VADDPS, S1, S1, c);
            self.a.v3(VMULPS, S1, S1, Rm::Reg(d));
        }
        self.a.v3(VMULPS, S1, S1, Rm::Reg(d));
        self.a.v3(VADDPS, S1, S1, Rm::Reg(d));
        self.op_c(VADDPS, S1, S1, 1.0);
        // Scale by 2^(k>>1) · 2^(k − (k>>1)).
        self.a.v2(VCVTPS2DQ, S2, Rm::Reg(S2));
        self.a.vpshiftd_imm(SHIFT_RIGHT_ARITHMETIC, d, S2, 1);
        self.a.v3(VPSUBD, S2, S2, Rm::Reg(d));
        let bias = self.ci(127);
        self.a.v3(VPADDD, d, d, bias);
        self.a.vpshiftd_imm(SHIFT_LEFT, d, d, 23);
        self.a.v3(VMULPS, S1, S1, Rm::Reg(d));
        self.a.v3(VPADDD, S2, S2, bias);
        self.a.vpshiftd_imm(SHIFT_LEFT, S2, S2, 23);
        self.a.v3(VMULPS, d, S1, Rm::Reg(S2));
    }

    /// [`evojit_engine::approx::log`].
    fn log(&mut self, d: Xmm, a: Rm) {
        use asm::*;
        // d = |a|, then 0 → 1 and subnormals → the smallest normal.
        let abs = self.splat(0x7FFF_FFFF);
        self.and_const(VANDPS, d, a, abs);
        let zero = self.c(0.0);
        self.a.vcmpps(S1, d, zero, EQ_OQ);
        let one = self.c(1.0);
        self.a.vblendvps(d, d, one, S1);
        self.load_c(S1, f32::MIN_POSITIVE);
        self.a.v3(VMAXPS, d, S1, Rm::Reg(d));
        // S2 = k, or x itself where x is +inf or NaN (S1 marks those).
        let inf = self.c(f32::INFINITY);
        self.a.vcmpps(S1, d, inf, NLT_US);
        let split = self.ci(LOG_SPLIT);
        self.a.v3(VPSUBD, S2, d, split);
        self.a.vpshiftd_imm(SHIFT_RIGHT_ARITHMETIC, S2, S2, 23);
        self.a.v2(VCVTDQ2PS, S2, Rm::Reg(S2));
        self.a.vblendvps(S2, S2, Rm::Reg(d), S1);
        // S1 = f = m − 1.
        self.a.v3(VPSUBD, S1, d, split);
        let mantissa = self.ci(MANTISSA);
        self.a.v3(VPAND, S1, S1, mantissa);
        self.a.v3(VPADDD, S1, S1, split);
        self.a.v3(VSUBPS, S1, S1, one);
        // d = f + f²·(f·P(f) − ½) + k·ln 2.
        self.op_c(VMULPS, d, S1, LOG_COEFFS[0]);
        for &c in &LOG_COEFFS[1..] {
            self.op_c(VADDPS, d, d, c);
            self.a.v3(VMULPS, d, d, Rm::Reg(S1));
        }
        self.op_c(VSUBPS, d, d, 0.5);
        self.a.v3(VMULPS, d, d, Rm::Reg(S1));
        self.a.v3(VMULPS, d, d, Rm::Reg(S1));
        self.a.v3(VADDPS, d, d, Rm::Reg(S1));
        self.op_c(VMULPS, S1, S2, LOG_LN2_B);
        self.a.v3(VADDPS, d, d, Rm::Reg(S1));
        self.op_c(VMULPS, S1, S2, LOG_LN2_A);
        self.a.v3(VADDPS, d, d, Rm::Reg(S1));
    }

    /// `dst = splat(v)`.
    fn load_c(&mut self, dst: Xmm, v: f32) {
        let m = self.splat(v.to_bits());
        self.a.load(dst, m);
    }
}
