//! Validation of what code generation is given: the machine, every instruction against it,
//! and the settings.
//!
//! Generated code trusts its input: a register index selects a spill slot on the stack and an
//! input index a column pointer, so an out-of-range field would make the code read or write
//! outside its frame or the caller's columns. Every safe entry point into code generation
//! ([`super::Compiler::compile_batch`], [`super::x86::compile`], [`super::codegen::build`])
//! therefore checks its input here first and returns [`InvalidCode`] instead of emitting
//! code. The checks are the ones `isa::decode` applies to a word, on an already-decoded
//! [`Instr`] (which a caller may have built by hand); they cost a pass over the code, a few
//! nanoseconds per instruction.

use evojit_engine::isa::{IMM_MAX, Instr, Operand};
use evojit_engine::machine::{Kind, MachineError, MachineSpec};

use super::codegen::MAX_GROUPS;
use crate::settings::JitSettings;

/// Why code generation refused its input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InvalidCode {
    #[error("invalid machine: {0}")]
    Machine(#[from] MachineError),
    #[error("code compiled for {compiled} values on a {machine} machine")]
    Kind { compiled: &'static str, machine: &'static str },
    #[error("program {program}, instruction {index}: {problem}")]
    Instr { program: usize, index: usize, problem: InstrProblem },
    #[error("JitSettings.{field} = {value}: allowed 1..={max}")]
    Setting { field: &'static str, value: usize, max: usize },
}

/// What is wrong with one instruction.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum InstrProblem {
    #[error("operation '{0}' is not in the machine's function set")]
    Op(&'static str),
    #[error("destination r{0} is not writable (allowed r0..r{1})")]
    Destination(u8, usize),
    #[error("source r{0} does not exist (allowed r0..r{1})")]
    Source(u8, usize),
    #[error("immediate {0} exceeds the 13-bit field (allowed 0..={max})", max = IMM_MAX)]
    Immediate(u16),
    #[error("immediate {0} indexes no constant (allowed 0..{1})")]
    Constant(u16, usize),
}

/// Checks one instruction against `machine` (which must itself be valid).
pub fn check_instr(i: &Instr, machine: &MachineSpec) -> Result<(), InstrProblem> {
    if !machine.ops.contains(&i.op) {
        return Err(InstrProblem::Op(i.op.name()));
    }
    let (writable, total) = (machine.writable(), machine.register_count());
    if i.dst as usize >= writable {
        return Err(InstrProblem::Destination(i.dst, writable - 1));
    }
    if i.src1 as usize >= total {
        return Err(InstrProblem::Source(i.src1, total - 1));
    }
    // A unary operation's second operand is never read, so any value is harmless.
    if !i.op.is_unary() {
        match i.src2 {
            Operand::Reg(r) if r as usize >= total => {
                return Err(InstrProblem::Source(r, total - 1));
            }
            Operand::Imm(v) if v > IMM_MAX => return Err(InstrProblem::Immediate(v)),
            Operand::Imm(v)
                if machine.kind == Kind::F32 && v as usize >= machine.constants.len() =>
            {
                return Err(InstrProblem::Constant(v, machine.constants.len()));
            }
            _ => {}
        }
    }
    Ok(())
}

/// Checks the machine, that it holds values of `kind`, and every instruction of every program.
pub fn check_codes(
    codes: &[&[Instr]],
    machine: &MachineSpec,
    kind: Kind,
) -> Result<(), InvalidCode> {
    machine.validate()?;
    if machine.kind != kind {
        return Err(InvalidCode::Kind { compiled: kind.name(), machine: machine.kind.name() });
    }
    for (program, code) in codes.iter().enumerate() {
        for (index, i) in code.iter().enumerate() {
            check_instr(i, machine).map_err(|problem| InvalidCode::Instr {
                program,
                index,
                problem,
            })?;
        }
    }
    Ok(())
}

/// Checks a group count (`field` names the setting in the error).
pub fn check_groups(field: &'static str, value: usize) -> Result<(), InvalidCode> {
    if (1..=MAX_GROUPS).contains(&value) {
        Ok(())
    } else {
        Err(InvalidCode::Setting { field, value, max: MAX_GROUPS })
    }
}

/// Checks the settings code generation reads.
pub fn check_settings(s: &JitSettings) -> Result<(), InvalidCode> {
    check_groups("groups", s.groups)?;
    check_groups("x86_groups", s.x86_groups)
}

#[cfg(test)]
mod tests {
    use super::*;
    use evojit_engine::isa::Op;

    fn machine() -> MachineSpec {
        MachineSpec::float(vec!["x".into()], vec!["y".into()], vec![1.0, 2.0])
    }

    #[test]
    fn every_out_of_range_field_is_named() {
        let m = machine(); // 5 calc + 1 output writable (r0..r5), x is r6
        let ok = Instr { op: Op::Add, dst: 5, src1: 6, src2: Operand::Imm(1) };
        assert_eq!(check_instr(&ok, &m), Ok(()));
        let cases = [
            (Instr { dst: 6, ..ok }, InstrProblem::Destination(6, 5)),
            (Instr { src1: 7, ..ok }, InstrProblem::Source(7, 6)),
            (Instr { src2: Operand::Reg(31), ..ok }, InstrProblem::Source(31, 6)),
            (Instr { src2: Operand::Imm(2), ..ok }, InstrProblem::Constant(2, 2)),
            (Instr { src2: Operand::Imm(9000), ..ok }, InstrProblem::Immediate(9000)),
            (Instr { op: Op::Sin, ..ok }, InstrProblem::Op("sin")),
        ];
        for (i, want) in cases {
            assert_eq!(check_instr(&i, &m), Err(want), "{i:?}");
        }
        // A unary op's second operand is never read.
        let mut m = m;
        m.ops.push(Op::Sqrt);
        let sqrt = Instr { op: Op::Sqrt, dst: 0, src1: 6, src2: Operand::Reg(200) };
        assert_eq!(check_instr(&sqrt, &m), Ok(()));
    }

    #[test]
    fn codes_report_the_program_and_instruction() {
        let m = machine();
        let good = Instr { op: Op::Add, dst: 0, src1: 6, src2: Operand::Reg(6) };
        let bad = Instr { dst: 30, ..good };
        let (a, b) = ([good, good], [good, bad]);
        let err = check_codes(&[&a, &b], &m, Kind::F32).unwrap_err();
        assert_eq!(
            err,
            InvalidCode::Instr { program: 1, index: 1, problem: InstrProblem::Destination(30, 5) }
        );
        assert!(err.to_string().contains("program 1, instruction 1: destination r30"), "{err}");
        assert!(matches!(
            check_codes(&[&a], &m, Kind::I32),
            Err(InvalidCode::Kind { compiled: "i32", .. })
        ));
        let mut wide = m.clone();
        wide.calc_registers = 40;
        assert!(matches!(check_codes(&[&a], &wide, Kind::F32), Err(InvalidCode::Machine(_))));
        assert!(check_groups("x86_groups", 0).is_err() && check_groups("groups", 5).is_err());
        assert!(check_groups("groups", 4).is_ok());
    }
}
