//! The interpreter's semantics per opcode (wrap-around, shift masking, protected division,
//! NaN/inf, protected log and sqrt), scalar/batched agreement on random programs, and
//! effective-code analysis.

use evojit_engine::evaluator::{Evaluator, InterpPath, Interpreter};
use evojit_engine::init;
use evojit_engine::isa::{self, Instr, Op, Operand};
use evojit_engine::machine::{ConstantTable, Value};
use evojit_engine::{Cases, FitnessSpec, MachineSpec, Program, TargetStats};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn int_machine() -> MachineSpec {
    let mut m = MachineSpec::nordin(vec!["x".into(), "y".into()], vec!["out".into()]);
    m.ops.push(Op::Div);
    m
}

fn float_machine() -> MachineSpec {
    let mut m = MachineSpec::float(
        vec!["x".into(), "y".into()],
        vec!["out".into()],
        ConstantTable::draw(40, 5.0, 1),
    );
    m.ops.extend([Op::Sin, Op::Cos, Op::Exp, Op::Log, Op::Sqrt, Op::Abs, Op::Aq]);
    m
}

/// `out = x op y` on both interpreter paths (which must agree bit for bit).
fn run<T: Value>(m: &MachineSpec, op: Op, x: T, y: T, to_bits: impl Fn(T) -> u64) -> T {
    let instr = Instr {
        op,
        dst: m.first_output() as u8,
        src1: m.first_input() as u8,
        src2: Operand::Reg(m.first_input() as u8 + 1),
    };
    let p = Program::load(vec![isa::encode(&instr)], m).unwrap();
    let cases = Cases::new(vec![vec![x], vec![y]], vec![]).unwrap();
    let s = Interpreter::new(InterpPath::Scalar).predict(m, &p, &cases)[0][0];
    let b = Interpreter::new(InterpPath::Batched).predict(m, &p, &cases)[0][0];
    assert_eq!(to_bits(s), to_bits(b), "{op:?} scalar vs batched");
    s
}

fn i(op: Op, x: i32, y: i32) -> i32 {
    run(&int_machine(), op, x, y, |v| v as u32 as u64)
}

fn f(op: Op, x: f32, y: f32) -> f32 {
    run(&float_machine(), op, x, y, |v| v.to_bits() as u64)
}

#[test]
fn integer_wraps_around() {
    assert_eq!(i(Op::Add, i32::MAX, 1), i32::MIN);
    assert_eq!(i(Op::Sub, i32::MIN, 1), i32::MAX);
    assert_eq!(i(Op::Mul, i32::MAX, 2), -2);
    assert_eq!(i(Op::Mul, i32::MIN, -1), i32::MIN);
}

#[test]
fn shifts_mask_the_count_and_shr_is_logical() {
    assert_eq!(i(Op::Shl, 1, 33), 2);
    assert_eq!(i(Op::Shl, 1, 31), i32::MIN);
    assert_eq!(i(Op::Shr, 8, 33), 4);
    assert_eq!(i(Op::Shr, -1, 28), 0xF);
    assert_eq!(i(Op::Shr, -8, 1), ((-8i32 as u32) >> 1) as i32);
    assert_eq!(i(Op::Shl, 5, -1), 5 << 31);
}

#[test]
fn logic_ops() {
    assert_eq!(i(Op::And, 0b1100, 0b1010), 0b1000);
    assert_eq!(i(Op::Or, 0b1100, 0b1010), 0b1110);
    assert_eq!(i(Op::Xor, 0b1100, 0b1010), 0b0110);
}

#[test]
fn integer_division_is_protected() {
    assert_eq!(i(Op::Div, 7, 0), 0);
    assert_eq!(i(Op::Div, i32::MIN, -1), i32::MIN);
    assert_eq!(i(Op::Div, -7, 2), -3);
}

#[test]
fn float_division_is_protected() {
    assert_eq!(f(Op::Div, 3.0, 0.0), 1.0);
    assert_eq!(f(Op::Div, 3.0, -0.0), 1.0);
    assert_eq!(f(Op::Div, -3.0, 2.0), -1.5);
    assert_eq!(f(Op::Div, 1.0, f32::INFINITY), 0.0);
}

#[test]
fn nan_and_inf_propagate() {
    assert!(f(Op::Add, f32::NAN, 1.0).is_nan());
    assert!(f(Op::Mul, f32::INFINITY, 0.0).is_nan());
    assert_eq!(f(Op::Add, f32::INFINITY, 1.0), f32::INFINITY);
    assert!(f(Op::Sub, f32::INFINITY, f32::INFINITY).is_nan());
    assert_eq!(f(Op::Exp, 1000.0, 0.0), f32::INFINITY);
    assert!(f(Op::Sin, f32::INFINITY, 0.0).is_nan());
    assert_eq!(f(Op::Mul, f32::MAX, 2.0), f32::INFINITY);
}

#[test]
fn protected_log_and_sqrt() {
    assert_eq!(f(Op::Log, 0.0, 0.0), 0.0);
    assert_eq!(f(Op::Log, -0.0, 0.0), 0.0);
    // log|x| (the engine's approximation, within 1 ulp: docs/transcendentals.md).
    let e = std::f32::consts::E;
    assert_eq!(f(Op::Log, -e, 0.0), f(Op::Log, e, 0.0));
    assert!((f(Op::Log, -e, 0.0) - 1.0).abs() <= f32::EPSILON);
    assert_eq!(f(Op::Sqrt, -4.0, 0.0), 2.0);
    assert_eq!(f(Op::Abs, -4.5, 0.0), 4.5);
    // Analytic quotient: a / sqrt(1 + b^2), no pole at b = 0.
    assert_eq!(f(Op::Aq, 3.0, 0.0), 3.0);
    assert_eq!(f(Op::Aq, 5.0, 2.0), 5.0 / 5.0f32.sqrt());
    assert_eq!(f(Op::Aq, 1.0, f32::INFINITY), 0.0);
    assert!(f(Op::Aq, 1.0, f32::NAN).is_nan());
    assert_eq!(f(Op::Cos, 0.0, 0.0), 1.0);
}

#[test]
fn float_immediates_are_constants() {
    let m = float_machine();
    let k = 6; // pi in the fixed part of the table
    let instr = Instr {
        op: Op::Mul,
        dst: m.first_output() as u8,
        src1: m.first_input() as u8,
        src2: Operand::Imm(k),
    };
    let p = Program::load(vec![isa::encode(&instr)], &m).unwrap();
    let cases = Cases::new(vec![vec![2.0f32], vec![0.0]], vec![]).unwrap();
    assert_eq!(Interpreter::default().predict(&m, &p, &cases)[0][0], 2.0 * std::f32::consts::PI);
}

fn random_cases_i32(n: usize, rng: &mut Xoshiro256PlusPlus) -> Cases<i32> {
    let col = |rng: &mut Xoshiro256PlusPlus| {
        (0..n).map(|_| rng.random_range(-1000..1000)).collect::<Vec<i32>>()
    };
    let (x, y, t) = (col(rng), col(rng), col(rng));
    Cases::new(vec![x, y], t).unwrap()
}

fn random_cases_f32(n: usize, rng: &mut Xoshiro256PlusPlus) -> Cases<f32> {
    let col = |rng: &mut Xoshiro256PlusPlus| {
        (0..n).map(|_| rng.random_range(-3.0f32..3.0)).collect::<Vec<f32>>()
    };
    let (x, y, t) = (col(rng), col(rng), col(rng));
    Cases::new(vec![x, y], t).unwrap()
}

fn agree<T: Value>(
    m: &MachineSpec,
    p: &Program,
    cases: &Cases<T>,
    bits: impl Fn(T) -> u32,
) -> Result<(), TestCaseError> {
    let s = Interpreter::new(InterpPath::Scalar);
    let b = Interpreter::new(InterpPath::Batched);
    let ps = s.predict(m, p, cases);
    let pb = b.predict(m, p, cases);
    for (cs, cb) in ps.iter().zip(&pb) {
        prop_assert_eq!(
            cs.iter().map(|&v| bits(v)).collect::<Vec<_>>(),
            cb.iter().map(|&v| bits(v)).collect::<Vec<_>>()
        );
    }
    let t = TargetStats::of(cases);
    for spec in [FitnessSpec::sae(), FitnessSpec::scaled_mse()] {
        let x = s.score(m, &[p], cases, &t, &spec)[0];
        let y = b.score(m, &[p], cases, &t, &spec)[0];
        prop_assert_eq!(x.error.to_bits(), y.error.to_bits());
    }
    Ok(())
}

/// A copy of `p` with every intron removed.
fn strip_introns(p: &Program, m: &MachineSpec) -> Program {
    let all = p.decode(m).unwrap();
    let flags = evojit_engine::effective::mark(&all, m);
    Program::new(p.code.iter().zip(flags).filter_map(|(&w, f)| f.then_some(w)).collect())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn scalar_and_batched_agree_bitwise(seed: u64, len in 1usize..80, n in 1usize..200) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mi = int_machine();
        let p = init::random_program(&mi, len, len, &mut rng);
        agree(&mi, &p, &random_cases_i32(n, &mut rng), |v| v as u32)?;
        let mf = float_machine();
        let p = init::random_program(&mf, len, len, &mut rng);
        agree(&mf, &p, &random_cases_f32(n, &mut rng), f32::to_bits)?;
    }

    #[test]
    fn removing_introns_keeps_outputs(seed: u64, len in 1usize..80) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mf = float_machine();
        let p = init::random_program(&mf, len, len, &mut rng);
        let q = strip_introns(&p, &mf);
        prop_assert!(q.len() <= p.len());
        let cases = random_cases_f32(70, &mut rng);
        // A scalar loop over *all* instructions, not the interpreter's effective code.
        let full = |prog: &Program| -> Vec<u32> {
            let code = prog.decode(&mf).unwrap();
            (0..cases.len()).map(|c| {
                let mut r = [0f32; 32];
                r[mf.first_input()] = cases.inputs[0][c];
                r[mf.first_input() + 1] = cases.inputs[1][c];
                for i in &code {
                    let b = match i.src2 { Operand::Reg(k) => r[k as usize], Operand::Imm(k) => mf.constants[k as usize] };
                    r[i.dst as usize] = f32::apply(i.op, r[i.src1 as usize], b);
                }
                r[mf.first_output()].to_bits()
            }).collect()
        };
        prop_assert_eq!(full(&p), full(&q));
        let interp: Vec<u32> = Interpreter::default().predict(&mf, &p, &cases)[0].iter().map(|v| v.to_bits()).collect();
        prop_assert_eq!(interp, full(&p));
    }
}

#[test]
fn effective_code_is_found() {
    let m = int_machine();
    let (a, b, out, x) = (0u8, 1u8, m.first_output() as u8, m.first_input() as u8);
    let w = |op, dst, src1, src2| isa::encode(&Instr { op, dst, src1, src2 });
    let p = Program::load(
        vec![
            w(Op::Add, a, x, Operand::Imm(1)),   // effective: a feeds out
            w(Op::Mul, b, x, Operand::Reg(x)),   // intron: b is never read
            w(Op::Add, out, a, Operand::Reg(x)), // effective
            w(Op::Sub, a, a, Operand::Imm(3)),   // intron: a is dead at the end
        ],
        &m,
    )
    .unwrap();
    let flags = evojit_engine::effective::mark(&p.decode(&m).unwrap(), &m);
    assert_eq!(flags, vec![true, false, true, false]);
    assert_eq!(p.effective(&m).unwrap().len(), 2);
}
