//! Named regression tests: every mismatch the differential suites found, plus the edge cases
//! of each protected operation, checked with `evojit_jit::diff::check` (all backends, all
//! reductions, bitwise with canonical NaN equality).

use std::sync::LazyLock;

use evojit_engine::edge::f32_edges_and;
use evojit_engine::isa::{self, Instr, Op, Operand};
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_engine::{Cases, Program};
use evojit_jit::{JitEvaluator, JitValue, diff};

static JIT: LazyLock<JitEvaluator> = LazyLock::new(JitEvaluator::new);

fn machine(kind: Kind, ops: &[Op]) -> MachineSpec {
    MachineSpec {
        kind,
        calc_registers: 2,
        inputs: vec!["x0".into(), "x1".into()],
        outputs: vec!["y".into()],
        ops: ops.to_vec(),
        constants: if kind == Kind::F32 {
            vec![0.0, -0.0, 1.0, f32::NAN, -2.5]
        } else {
            Vec::new()
        },
    }
}

/// y = x0 op x1 (registers: a b | y | x0 x1).
fn binary(op: Op, src2: Operand) -> Vec<Instr> {
    vec![Instr { op, dst: 2, src1: 3, src2 }]
}

fn run<T: JitValue>(m: &MachineSpec, code: &[Instr], pairs: &[(T, T)], target: &[T]) {
    let program = Program::load(code.iter().map(isa::encode).collect(), m).expect("valid");
    for n in [pairs.len(), 1, 5, 17, 37] {
        let take = |k: usize| pairs[k % pairs.len()];
        let cols = vec![(0..n).map(|k| take(k).0).collect(), (0..n).map(|k| take(k).1).collect()];
        let t = (0..n).map(|k| target[k % target.len()]).collect();
        let cases = Cases::new(cols, t).expect("equal columns");
        if let Err(e) = diff::check(&JIT, m, &program, &cases) {
            panic!("{e}");
        }
    }
}

const INTS: [i32; 10] = [0, 1, -1, i32::MIN, i32::MAX, 31, 32, 33, -32, 7];

fn int_pairs() -> Vec<(i32, i32)> {
    INTS.iter().flat_map(|&a| INTS.iter().map(move |&b| (a, b))).collect()
}

#[test]
fn int_division_protected_per_lane() {
    let m = machine(Kind::I32, &[Op::Div]);
    run(&m, &binary(Op::Div, Operand::Reg(4)), &int_pairs(), &[0, 5, i32::MIN]);
}

#[test]
fn int_division_by_constants() {
    let m = machine(Kind::I32, &[Op::Div, Op::Sub]);
    for c in [0u16, 1, 2, 3, 8191] {
        run(&m, &binary(Op::Div, Operand::Imm(c)), &int_pairs(), &[1]);
    }
    // Divisor -1 as a folded constant: b = 0 - 1, then x0 / b (INT_MIN / -1 = INT_MIN).
    let code = vec![
        Instr { op: Op::Sub, dst: 0, src1: 0, src2: Operand::Imm(1) },
        Instr { op: Op::Div, dst: 2, src1: 3, src2: Operand::Reg(0) },
    ];
    run(&m, &code, &int_pairs(), &[1]);
}

#[test]
fn int_shifts_mask_amount_per_lane() {
    let m = machine(Kind::I32, &[Op::Shl, Op::Shr]);
    for op in [Op::Shl, Op::Shr] {
        run(&m, &binary(op, Operand::Reg(4)), &int_pairs(), &[3]);
        for c in [0u16, 1, 31, 32, 33, 8191] {
            run(&m, &binary(op, Operand::Imm(c)), &int_pairs(), &[3]);
        }
    }
}

const FLOATS: [f32; 12] = f32_edges_and([-f32::NAN, f32::MAX, 0.5, -3.0]);

fn float_pairs() -> Vec<(f32, f32)> {
    FLOATS.iter().flat_map(|&a| FLOATS.iter().map(move |&b| (a, b))).collect()
}

#[test]
fn float_division_signed_zero_and_nan_divisors() {
    let m = machine(Kind::F32, &[Op::Div]);
    run(&m, &binary(Op::Div, Operand::Reg(4)), &float_pairs(), &[0.0, -0.0, 1.0]);
    for c in 0..5 {
        run(&m, &binary(Op::Div, Operand::Imm(c)), &float_pairs(), &[2.0]);
    }
}

#[test]
fn float_unary_functions() {
    let ops = [Op::Sin, Op::Cos, Op::Exp, Op::Log, Op::Sqrt, Op::Abs];
    let m = machine(Kind::F32, &ops);
    for op in ops {
        run(&m, &binary(op, Operand::Reg(0)), &float_pairs(), &[1.0, f32::NAN]);
    }
}

/// Found by the differential proptest: in the fused linear-scaling reduction both `f` and `y`
/// were NaN with different signs; the interpreter's `f * y` (commuted by LLVM) propagated the
/// other operand's NaN than Cranelift's `mulpd`. Rust leaves NaN payloads unspecified, so the
/// suites use canonical NaN equality; this pins the case down.
#[test]
fn fused_moments_nan_times_nan_payload() {
    let m = machine(Kind::F32, &[Op::Add, Op::Mul]);
    let code = binary(Op::Add, Operand::Reg(4));
    let pairs = [(f32::NAN, 0.0), (-f32::NAN, 1.0), (1.0, f32::NAN), (2.0, 3.0)];
    run(&m, &code, &pairs, &[f32::NAN, -f32::NAN, 1.0]);
}

#[test]
fn empty_program_and_zero_cases() {
    for kind in [Kind::I32, Kind::F32] {
        let m = machine(kind, &[Op::Add]);
        let p = Program::default();
        if kind == Kind::I32 {
            let cases = Cases::<i32>::new(vec![vec![], vec![]], vec![]).unwrap();
            diff::check(&JIT, &m, &p, &cases).unwrap();
        } else {
            let cases = Cases::<f32>::new(vec![vec![1.0; 9], vec![2.0; 9]], vec![0.5; 9]).unwrap();
            diff::check(&JIT, &m, &p, &cases).unwrap();
        }
    }
}

/// Reads of outputs/calculation registers before any write see zero; constant chains fold.
#[test]
fn reads_before_writes_and_constant_chains() {
    let m = machine(Kind::F32, &[Op::Add, Op::Mul, Op::Div, Op::Exp, Op::Log]);
    let code = vec![
        Instr { op: Op::Add, dst: 0, src1: 2, src2: Operand::Imm(2) },
        Instr { op: Op::Exp, dst: 1, src1: 0, src2: Operand::Reg(0) },
        Instr { op: Op::Div, dst: 0, src1: 1, src2: Operand::Imm(1) },
        Instr { op: Op::Log, dst: 1, src1: 1, src2: Operand::Reg(0) },
        Instr { op: Op::Mul, dst: 2, src1: 3, src2: Operand::Reg(1) },
        Instr { op: Op::Add, dst: 2, src1: 2, src2: Operand::Reg(0) },
    ];
    run(&m, &code, &float_pairs(), &[1.0]);
}
