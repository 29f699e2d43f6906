//! IR building: one linear program → one Cranelift function that loops over all cases.
//!
//! The function takes a pointer to [`Args`] and processes `args.n` cases (a multiple of
//! `4 × groups`; the caller runs the remainder through the same code on a zero-padded copy).
//! Each loop iteration handles `groups` independent vectors of 4 cases (i32x4 / f32x4): the
//! program is emitted instruction-major, so the groups' instructions interleave and hide each
//! other's latency.
//!
//! Registers are tracked at compile time as constants, untouched inputs, or SSA vectors.
//! Anything that does not depend on an input is folded with the engine's own
//! [`Value::apply`], so folding is bit-exact by construction (calculation registers start at
//! zero, so much of a random genome is constant).
//!
//! Exactness notes (the interpreter defines the semantics):
//! * i32 division has no vector form and `sdiv` traps on `/0` and `MIN/-1`, so it runs per
//!   lane on a divisor that is made safe first (`b ∈ {0, -1}` → 1), then fixed up with selects.
//! * Vector shifts take one scalar amount; per-lane amounts run per lane (amount `& 31`).
//! * f32 division: `bitselect(b == 0.0, 1.0, a / b)` — `fcmp eq` is true for ±0 and false
//!   for NaN, exactly like the interpreter's `b == 0.0`.
//! * Transcendentals call the engine's `extern "C"` functions through a pointer table in
//!   [`Args`], so the code has no relocations and its bytes can be copied anywhere.
//! * The fused reduction promotes each vector to two f64x2 (low half, then high half shuffled
//!   down) and adds case `i`'s term into lane `(lane_base + i) % 16` of `args.sums` — the
//!   engine's order.

use std::collections::HashMap;

use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::immediates::Ieee32;
use cranelift_codegen::ir::types::{self, Type};
use cranelift_codegen::ir::{
    AbiParam, BlockArg, ConstantData, Endianness, Function, InstBuilder, MemFlagsData, Signature,
    Value as V,
};
use cranelift_codegen::isa::CallConv;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use evojit_engine::fitness::Terms;
use evojit_engine::isa::{Instr, Op, Operand};
use evojit_engine::machine::{Kind, MachineSpec, Value};

/// Cases per vector.
pub const WIDTH: usize = 4;
/// Maximum number of interleaved groups.
pub const MAX_GROUPS: usize = 4;

/// What a compiled function computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Entry {
    /// Writes every output column.
    Predict,
    /// Accumulates the reduction terms of output 0 against the target into `args.sums`.
    Fused(Terms),
}

/// The argument block of a compiled function (`extern "C" fn(*const Args)`).
#[repr(C)]
#[derive(Debug)]
pub struct Args {
    /// One pointer per input column.
    pub inputs: *const *const u8,
    /// Predict: one pointer per output column.
    pub outputs: *const *mut u8,
    /// Fused: the target column.
    pub target: *const u8,
    /// Fused: `[term][16]` f64 lane sums, accumulated into.
    pub sums: *mut f64,
    /// Number of cases, a multiple of `4 × groups`.
    pub n: usize,
    /// Reduction lane of case 0 (a multiple of 4).
    pub lane_base: usize,
    /// `[f32_sin, f32_cos, f32_exp, f32_log]`.
    pub fns: *const usize,
}

// Field offsets of `Args`, for the code that loads them.
pub(super) const A_INPUTS: i32 = std::mem::offset_of!(Args, inputs) as i32;
pub(super) const A_OUTPUTS: i32 = std::mem::offset_of!(Args, outputs) as i32;
pub(super) const A_TARGET: i32 = std::mem::offset_of!(Args, target) as i32;
pub(super) const A_SUMS: i32 = std::mem::offset_of!(Args, sums) as i32;
pub(super) const A_N: i32 = std::mem::offset_of!(Args, n) as i32;
pub(super) const A_LANE_BASE: i32 = std::mem::offset_of!(Args, lane_base) as i32;
const A_FNS: i32 = std::mem::offset_of!(Args, fns) as i32;

/// The engine's transcendental functions, in the order of [`Args::fns`].
pub fn fn_table() -> [usize; 4] {
    use evojit_engine::machine::{f32_cos, f32_exp, f32_log, f32_sin};
    [
        f32_sin as extern "C" fn(f32) -> f32 as usize,
        f32_cos as extern "C" fn(f32) -> f32 as usize,
        f32_exp as extern "C" fn(f32) -> f32 as usize,
        f32_log as extern "C" fn(f32) -> f32 as usize,
    ]
}

/// Machine word types the JIT can compile for.
pub trait JitValue: Value {
    const SCALAR: Type;
    const VECTOR: Type;
    fn bits(self) -> u32;
    fn is_nan(self) -> bool;
}

impl JitValue for i32 {
    const SCALAR: Type = types::I32;
    const VECTOR: Type = types::I32X4;
    fn bits(self) -> u32 {
        self as u32
    }
    fn is_nan(self) -> bool {
        false
    }
}

impl JitValue for f32 {
    const SCALAR: Type = types::F32;
    const VECTOR: Type = types::F32X4;
    fn bits(self) -> u32 {
        self.to_bits()
    }
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
}

/// The signature of every compiled linear function.
pub fn signature(call_conv: CallConv) -> Signature {
    let mut sig = Signature::new(call_conv);
    sig.params.push(AbiParam::new(types::I64));
    sig
}

type Vals = [V; MAX_GROUPS];

#[derive(Clone, Copy)]
enum Reg<T> {
    Const(T),
    Input(usize),
    Dyn(Vals),
}

fn flags() -> MemFlagsData {
    // Columns are only 4-byte aligned: never claim alignment. In bounds by construction.
    MemFlagsData::new().with_notrap()
}

fn le() -> MemFlagsData {
    MemFlagsData::new().with_endianness(Endianness::Little)
}

struct Gen<'a, 'b, T> {
    b: &'a mut FunctionBuilder<'b>,
    groups: usize,
    args: V,
    off: V,
    cols: Vec<V>,
    consts: HashMap<u32, V>,
    call_conv: CallConv,
    reload_inputs: bool,
    remat_consts: bool,
    _t: std::marker::PhantomData<T>,
}

impl<T: JitValue> Gen<'_, '_, T> {
    fn splat(&mut self, c: T) -> V {
        if !self.remat_consts
            && let Some(&v) = self.consts.get(&c.bits())
        {
            return v;
        }
        let s = match T::KIND {
            Kind::I32 => self.b.ins().iconst(types::I32, c.bits() as i32 as i64),
            Kind::F32 => self.b.ins().f32const(Ieee32::with_bits(c.bits())),
        };
        let v = self.b.ins().splat(T::VECTOR, s);
        self.consts.insert(c.bits(), v);
        v
    }

    fn vals(&mut self, regs: &mut [Reg<T>], r: u8) -> Vals {
        match regs[r as usize] {
            Reg::Const(c) => [self.splat(c); MAX_GROUPS],
            Reg::Dyn(v) => v,
            Reg::Input(k) => {
                let addr = self.b.ins().iadd(self.cols[k], self.off);
                let mut v = [addr; MAX_GROUPS];
                for (g, slot) in v.iter_mut().enumerate().take(self.groups) {
                    *slot = self.b.ins().load(T::VECTOR, flags(), addr, (16 * g) as i32);
                }
                if !self.reload_inputs {
                    regs[r as usize] = Reg::Dyn(v);
                }
                v
            }
        }
    }

    /// Applies a scalar operation lane by lane and reassembles the vector.
    fn per_lane(&mut self, a: V, b: V, f: impl Fn(&mut FunctionBuilder, V, V) -> V) -> V {
        let mut out = None;
        for lane in 0..WIDTH as u8 {
            let x = self.b.ins().extractlane(a, lane);
            let y = self.b.ins().extractlane(b, lane);
            let r = f(self.b, x, y);
            out = Some(match out {
                None => self.b.ins().scalar_to_vector(T::VECTOR, r),
                Some(v) => self.b.ins().insertlane(v, r, lane),
            });
        }
        out.expect("4 lanes")
    }

    fn call_lanes(&mut self, a: V, index: i32) -> V {
        let mut sig = Signature::new(self.call_conv);
        sig.params.push(AbiParam::new(types::F32));
        sig.returns.push(AbiParam::new(types::F32));
        let sig = self.b.import_signature(sig);
        let mut out = None;
        for lane in 0..WIDTH as u8 {
            let x = self.b.ins().extractlane(a, lane);
            // Reload the pointer at each call: it is cheaper than keeping it live across calls.
            let table = self.b.ins().load(types::I64, flags(), self.args, A_FNS);
            let f = self.b.ins().load(types::I64, flags(), table, 8 * index);
            let call = self.b.ins().call_indirect(sig, f, &[x]);
            let r = self.b.inst_results(call)[0];
            out = Some(match out {
                None => self.b.ins().scalar_to_vector(T::VECTOR, r),
                Some(v) => self.b.ins().insertlane(v, r, lane),
            });
        }
        out.expect("4 lanes")
    }

    /// One instruction on one group. `b_const` is the second operand when it is a constant.
    fn emit(&mut self, op: Op, a: V, b: V, b_const: Option<T>) -> V {
        match (T::KIND, op) {
            (Kind::I32, Op::Add) => self.b.ins().iadd(a, b),
            (Kind::I32, Op::Sub) => self.b.ins().isub(a, b),
            (Kind::I32, Op::Mul) => self.b.ins().imul(a, b),
            (Kind::I32, Op::And) => self.b.ins().band(a, b),
            (Kind::I32, Op::Or) => self.b.ins().bor(a, b),
            (Kind::I32, Op::Xor) => self.b.ins().bxor(a, b),
            (Kind::I32, Op::Shl | Op::Shr) => {
                let left = op == Op::Shl;
                if let Some(c) = b_const {
                    let amt = self.b.ins().iconst(types::I32, (c.bits() & 31) as i64);
                    if left { self.b.ins().ishl(a, amt) } else { self.b.ins().ushr(a, amt) }
                } else {
                    self.per_lane(a, b, |b, x, y| {
                        let amt = b.ins().band_imm_u(y, 31);
                        if left { b.ins().ishl(x, amt) } else { b.ins().ushr(x, amt) }
                    })
                }
            }
            (Kind::I32, Op::Div) => match b_const.map(|c| c.bits() as i32) {
                // b == 0 and b == -1 are folded by the caller / handled here without division.
                Some(-1) => self.b.ins().ineg(a),
                Some(c) => self.per_lane(a, b, |b, x, _| {
                    let d = b.ins().iconst(types::I32, c as i64);
                    b.ins().sdiv(x, d)
                }),
                None => self.per_lane(a, b, |b, x, y| {
                    let zero = b.ins().icmp_imm_s(IntCC::Equal, y, 0);
                    let minus1 = b.ins().icmp_imm_s(IntCC::Equal, y, -1);
                    let bad = b.ins().bor(zero, minus1);
                    let one = b.ins().iconst(types::I32, 1);
                    let safe = b.ins().select(bad, one, y);
                    let q = b.ins().sdiv(x, safe);
                    let neg = b.ins().ineg(x);
                    let r = b.ins().select(minus1, neg, q);
                    let z = b.ins().iconst(types::I32, 0);
                    b.ins().select(zero, z, r)
                }),
            },
            (Kind::F32, Op::Add) => self.b.ins().fadd(a, b),
            (Kind::F32, Op::Sub) => self.b.ins().fsub(a, b),
            (Kind::F32, Op::Mul) => self.b.ins().fmul(a, b),
            (Kind::F32, Op::Div) => {
                let q = self.b.ins().fdiv(a, b);
                if b_const.is_some() {
                    // Non-zero constant divisor (zero is folded by the caller).
                    q
                } else {
                    let zero = self.splat(T::from_f64(0.0));
                    let one = self.splat(T::from_f64(1.0));
                    let m = self.b.ins().fcmp(FloatCC::Equal, b, zero);
                    let m = self.b.ins().bitcast(types::F32X4, le(), m);
                    self.b.ins().bitselect(m, one, q)
                }
            }
            (Kind::F32, Op::Sqrt) => {
                let x = self.b.ins().fabs(a);
                self.b.ins().sqrt(x)
            }
            (Kind::F32, Op::Abs) => self.b.ins().fabs(a),
            (Kind::F32, Op::Aq) => {
                // a / sqrt(1 + b*b), the interpreter's order of operations.
                let bb = self.b.ins().fmul(b, b);
                let one = self.splat(T::from_f64(1.0));
                let s = self.b.ins().fadd(one, bb);
                let r = self.b.ins().sqrt(s);
                self.b.ins().fdiv(a, r)
            }
            (Kind::F32, Op::Sin) => self.call_lanes(a, 0),
            (Kind::F32, Op::Cos) => self.call_lanes(a, 1),
            (Kind::F32, Op::Exp) => self.call_lanes(a, 2),
            (Kind::F32, Op::Log) => self.call_lanes(a, 3),
            // Never decodes on this machine.
            _ => self.splat(T::default()),
        }
    }

    /// Lanes 2, 3 moved down to lanes 0, 1.
    fn high_half(&mut self, v: V) -> V {
        let bytes = self.b.ins().bitcast(types::I8X16, le(), v);
        let mask: Vec<u8> = (8..16).chain(8..16).collect();
        let imm = self.b.func.dfg.immediates.push(ConstantData::from(mask));
        let s = self.b.ins().shuffle(bytes, bytes, imm);
        self.b.ins().bitcast(T::VECTOR, le(), s)
    }

    /// The four lanes of `v` as exact f64: (lanes 0-1, lanes 2-3).
    fn widen(&mut self, v: V) -> (V, V) {
        let hi = self.high_half(v);
        let cvt = |g: &mut Self, x: V| match T::KIND {
            Kind::F32 => g.b.ins().fvpromote_low(x),
            Kind::I32 => {
                // Matched by the x64 backend to a single cvtdq2pd.
                let w = g.b.ins().swiden_low(x);
                g.b.ins().fcvt_from_sint(types::F64X2, w)
            }
        };
        (cvt(self, v), cvt(self, hi))
    }
}

/// Builds the function for `code` (effective instructions of a program on `machine`), after
/// validating the machine, the code and `settings.groups` ([`super::validate`]).
#[allow(clippy::too_many_arguments)]
pub fn build<T: JitValue>(
    func: &mut Function,
    fctx: &mut FunctionBuilderContext,
    code: &[Instr],
    machine: &MachineSpec,
    entry: Entry,
    settings: &crate::settings::JitSettings,
    call_conv: CallConv,
    frontend: cranelift_codegen::isa::TargetFrontendConfig,
) -> Result<(), super::validate::InvalidCode> {
    super::validate::check_groups("groups", settings.groups)?;
    super::validate::check_codes(&[code], machine, T::KIND)?;
    build_unchecked::<T>(func, fctx, code, machine, entry, settings, call_conv, frontend);
    Ok(())
}

/// [`build`] without validation, for callers that validated a whole batch already (it may
/// panic on invalid input, and the IR would address columns that do not exist).
#[allow(clippy::too_many_arguments)]
pub(crate) fn build_unchecked<T: JitValue>(
    func: &mut Function,
    fctx: &mut FunctionBuilderContext,
    code: &[Instr],
    machine: &MachineSpec,
    entry: Entry,
    settings: &crate::settings::JitSettings,
    call_conv: CallConv,
    frontend: cranelift_codegen::isa::TargetFrontendConfig,
) {
    let groups = settings.groups;
    assert!((1..=MAX_GROUPS).contains(&groups));
    func.signature = signature(call_conv);
    let mut b = FunctionBuilder::new(func, fctx);
    let start = b.create_block();
    let body = b.create_block();
    let exit = b.create_block();
    b.append_block_params_for_function_params(start);
    b.append_block_param(body, types::I64);
    b.switch_to_block(start);
    b.seal_block(start);

    let args = b.block_params(start)[0];
    let n = b.ins().load(types::I64, flags(), args, A_N);
    let n_bytes = b.ins().ishl_imm_u(n, 2);

    // Column pointers of the inputs the program reads, loaded once.
    let first_input = machine.first_input();
    let used = super::analysis::used_inputs(code, machine);
    let inputs = b.ins().load(types::I64, flags(), args, A_INPUTS);
    let cols: Vec<V> = used
        .iter()
        .enumerate()
        .map(
            |(k, &u)| {
                if u { b.ins().load(types::I64, flags(), inputs, 8 * k as i32) } else { inputs }
            },
        )
        .collect();
    let (outs, target, sums, base8) = match entry {
        Entry::Predict => {
            let outputs = b.ins().load(types::I64, flags(), args, A_OUTPUTS);
            let outs: Vec<V> = (0..machine.outputs.len())
                .map(|o| b.ins().load(types::I64, flags(), outputs, 8 * o as i32))
                .collect();
            (outs, args, args, args)
        }
        Entry::Fused(_) => {
            let target = b.ins().load(types::I64, flags(), args, A_TARGET);
            let sums = b.ins().load(types::I64, flags(), args, A_SUMS);
            let base = b.ins().load(types::I64, flags(), args, A_LANE_BASE);
            let base8 = b.ins().ishl_imm_u(base, 3);
            (Vec::new(), target, sums, base8)
        }
    };
    let zero = b.ins().iconst(types::I64, 0);
    b.ins().brif(n_bytes, body, &[BlockArg::Value(zero)], exit, &[]);

    b.switch_to_block(body);
    let off = b.block_params(body)[0];
    let mut regs: Vec<Reg<T>> =
        (0..machine.register_count())
            .map(|r| {
                if r < first_input { Reg::Const(T::default()) } else { Reg::Input(r - first_input) }
            })
            .collect();
    let mut g = Gen::<T> {
        b: &mut b,
        groups,
        args,
        off,
        cols,
        consts: HashMap::new(),
        call_conv,
        reload_inputs: settings.reload_inputs,
        remat_consts: settings.rematerialize_constants,
        _t: std::marker::PhantomData,
    };

    for i in code {
        let a_reg = regs[i.src1 as usize];
        let b_reg = match (i.op.is_unary(), i.src2) {
            (true, _) => Reg::Const(T::default()),
            (false, Operand::Imm(v)) => Reg::Const(T::immediate(v, &machine.constants)),
            (false, Operand::Reg(r)) => regs[r as usize],
        };
        let constant = |r: Reg<T>| match r {
            Reg::Const(c) => Some(c),
            _ => None,
        };
        let result = match super::analysis::fold(i.op, constant(a_reg), constant(b_reg)) {
            Some(c) => Reg::Const(c),
            None => {
                let b_const = match b_reg {
                    Reg::Const(c) => Some(c),
                    _ => None,
                };
                let av = g.vals(&mut regs, i.src1);
                let bv = if i.op.is_unary() {
                    av
                } else {
                    match i.src2 {
                        Operand::Imm(_) => [g.splat(b_const.expect("immediate")); MAX_GROUPS],
                        Operand::Reg(r) => g.vals(&mut regs, r),
                    }
                };
                let mut out = av;
                for k in 0..groups {
                    out[k] = g.emit(i.op, av[k], bv[k], b_const);
                }
                Reg::Dyn(out)
            }
        };
        regs[i.dst as usize] = result;
    }

    let first_output = machine.first_output();
    match entry {
        Entry::Predict => {
            for (o, &col) in outs.iter().enumerate() {
                let v = g.vals(&mut regs, (first_output + o) as u8);
                let addr = g.b.ins().iadd(col, off);
                for (k, &x) in v.iter().enumerate().take(groups) {
                    g.b.ins().store(flags(), x, addr, (16 * k) as i32);
                }
            }
        }
        Entry::Fused(terms) => {
            let f = g.vals(&mut regs, first_output as u8);
            let taddr = g.b.ins().iadd(target, off);
            let off2 = g.b.ins().ishl_imm_u(off, 1);
            let lane0 = g.b.ins().iadd(base8, off2);
            for (k, &fk) in f.iter().enumerate().take(groups) {
                let y = g.b.ins().load(T::VECTOR, flags(), taddr, (16 * k) as i32);
                let (f_lo, f_hi) = g.widen(fk);
                let (y_lo, y_hi) = g.widen(y);
                let lane = g.b.ins().iadd_imm_u(lane0, 32 * k as i64);
                let lane = g.b.ins().band_imm_u(lane, 127);
                let acc = g.b.ins().iadd(sums, lane);
                for (half, (fv, yv)) in [(f_lo, y_lo), (f_hi, y_hi)].into_iter().enumerate() {
                    let t: Vec<V> = match terms {
                        Terms::AbsError => {
                            let d = g.b.ins().fsub(fv, yv);
                            vec![g.b.ins().fabs(d)]
                        }
                        Terms::SquaredError => {
                            let d = g.b.ins().fsub(fv, yv);
                            vec![g.b.ins().fmul(d, d)]
                        }
                        Terms::Moments => {
                            let ff = g.b.ins().fmul(fv, fv);
                            let fy = g.b.ins().fmul(fv, yv);
                            vec![fv, ff, fy]
                        }
                    };
                    for (term, tv) in t.into_iter().enumerate() {
                        let offset = (term * 128 + half * 16) as i32;
                        let old = g.b.ins().load(types::F64X2, flags(), acc, offset);
                        let new = g.b.ins().fadd(old, tv);
                        g.b.ins().store(flags(), new, acc, offset);
                    }
                }
            }
        }
    }

    drop(g);
    let next = b.ins().iadd_imm_u(off, (16 * groups) as i64);
    let more = b.ins().icmp(IntCC::UnsignedLessThan, next, n_bytes);
    b.ins().brif(more, body, &[BlockArg::Value(next)], exit, &[]);
    b.seal_block(body);
    b.switch_to_block(exit);
    b.seal_block(exit);
    b.ins().return_(&[]);
    b.finalize(frontend);
}
