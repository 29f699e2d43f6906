//! Code generation refuses invalid input: out-of-range registers, operations the machine lacks,
//! constant indices past the table, a machine of the wrong kind or too many registers, and
//! group counts out of range all come back as errors from every safe entry point (both tiers),
//! before any code exists that could touch memory outside its frame.

use evojit_engine::isa::{Instr, Op, Operand};
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_jit::linear::validate::InstrProblem;
use evojit_jit::linear::{InvalidCode, JitError, x86};
use evojit_jit::{Compiler, Entry, JitEvaluator, JitSettings};

fn machine(kind: Kind) -> MachineSpec {
    let inputs = vec!["x0".into(), "x1".into()];
    match kind {
        // 5 calculation registers + y: r0..r5 writable, x0 = r6, x1 = r7.
        Kind::F32 => MachineSpec::float(inputs, vec!["y".into()], vec![1.0, 2.0, 3.0]),
        Kind::I32 => MachineSpec::nordin(inputs, vec!["y".into()]),
    }
}

/// Instructions each wrong in one field, with what the error must say.
fn bad_instrs(kind: Kind) -> Vec<(Instr, InstrProblem)> {
    let ok = Instr { op: Op::Add, dst: 5, src1: 6, src2: Operand::Reg(7) };
    let mut v = vec![
        (Instr { dst: 6, ..ok }, InstrProblem::Destination(6, 5)),
        (Instr { dst: 31, ..ok }, InstrProblem::Destination(31, 5)),
        (Instr { dst: 200, ..ok }, InstrProblem::Destination(200, 5)),
        (Instr { src1: 8, ..ok }, InstrProblem::Source(8, 7)),
        (Instr { src1: 255, ..ok }, InstrProblem::Source(255, 7)),
        (Instr { src2: Operand::Reg(31), ..ok }, InstrProblem::Source(31, 7)),
        (Instr { src2: Operand::Imm(8192), ..ok }, InstrProblem::Immediate(8192)),
    ];
    match kind {
        Kind::F32 => {
            v.push((Instr { src2: Operand::Imm(3), ..ok }, InstrProblem::Constant(3, 3)));
            v.push((Instr { op: Op::Sin, ..ok }, InstrProblem::Op("sin")));
        }
        Kind::I32 => v.push((Instr { op: Op::Div, ..ok }, InstrProblem::Op("div"))),
    }
    v
}

fn settings() -> Vec<JitSettings> {
    let d = JitSettings::default();
    vec![
        d.clone(),
        JitSettings { x86: false, ..d.clone() },
        JitSettings { x86_groups: 4, x86_evex: false, ..d.clone() },
        JitSettings::tuned(),
    ]
}

fn refused<T: evojit_jit::JitValue>(kind: Kind) {
    let m = machine(kind);
    let good = [Instr { op: Op::Mul, dst: 5, src1: 6, src2: Operand::Reg(7) }];
    for s in settings() {
        let c = Compiler::new(s.clone()).expect("host ISA");
        for entry in [Entry::Predict, Entry::Fused(evojit_engine::fitness::Terms::Moments)] {
            assert!(c.compile_batch::<T>(&m, &[&good], entry).is_ok(), "valid code compiles");
            for (bad, problem) in bad_instrs(kind) {
                // The bad instruction second, in the second program: the error locates it.
                let code = [good[0], bad];
                let r = c.compile_batch::<T>(&m, &[&good, &code], entry);
                let Err(JitError::Invalid(e)) = r else {
                    panic!("{bad:?} accepted ({s:?})");
                };
                let want = InvalidCode::Instr { program: 1, index: 1, problem: problem.clone() };
                assert_eq!(e, want, "{bad:?}");
                assert!(e.to_string().starts_with("program 1, instruction 1: "), "{e}");
                assert!(matches!(
                    x86::compile::<T>(&code, &m, entry, s.x86_groups, s.x86_wide, s.x86_evex),
                    Err(InvalidCode::Instr { index: 1, .. })
                ));
                assert!(!x86::supports::<T>(&code, &m, entry));
            }
        }
    }
    // The evaluator's batch path returns no code (callers then interpret, which validated).
    let jit = JitEvaluator::new();
    let bad = [Instr { dst: 30, ..good[0] }];
    assert!(jit.compile::<T>(&m, &[&bad], Entry::Predict).is_none());
}

#[test]
fn out_of_range_instructions_are_refused_f32() {
    refused::<f32>(Kind::F32);
}

#[test]
fn out_of_range_instructions_are_refused_i32() {
    refused::<i32>(Kind::I32);
}

#[test]
fn bad_machines_kinds_and_settings_are_refused() {
    let good = [Instr { op: Op::Add, dst: 0, src1: 6, src2: Operand::Reg(6) }];
    let c = Compiler::new(JitSettings::default()).expect("host ISA");
    // Code for f32 values on an i32 machine.
    let r = c.compile_batch::<f32>(&machine(Kind::I32), &[&good], Entry::Predict);
    assert!(matches!(r, Err(JitError::Invalid(InvalidCode::Kind { .. }))), "{:?}", r.err());
    // More registers than the 5-bit fields (and the tier's frame) allow.
    let mut wide = machine(Kind::F32);
    wide.calc_registers = 31;
    let r = c.compile_batch::<f32>(&wide, &[&good], Entry::Predict);
    assert!(matches!(r, Err(JitError::Invalid(InvalidCode::Machine(_)))), "{:?}", r.err());
    // Group counts outside 1..=4, in either tier.
    for s in [
        JitSettings { groups: 0, ..JitSettings::default() },
        JitSettings { x86_groups: 5, ..JitSettings::default() },
    ] {
        let c = Compiler::new(s).expect("host ISA");
        let r = c.compile_batch::<f32>(&machine(Kind::F32), &[&good], Entry::Predict);
        assert!(matches!(r, Err(JitError::Invalid(InvalidCode::Setting { .. }))));
    }
    let m = machine(Kind::F32);
    assert!(matches!(
        x86::compile::<f32>(&good, &m, Entry::Predict, 0, true, true),
        Err(InvalidCode::Setting { field: "x86_groups", value: 0, max: 4 })
    ));
}
