//! Synthetic workloads for measuring and testing the backends: a benchmark machine,
//! programs whose every instruction is effective, random fitness cases, and a wall-clock
//! timer. The criterion benches, the differential tests, the examples and `evojit bench`
//! (whose measurement routines live with the command, in `robots/src/bin/evojit/bench/`)
//! draw their programs from here, so that they all measure the same kind of code.

use std::time::{Duration, Instant};

use evojit_engine::cases::Cases;
use evojit_engine::isa::{Instr, Operand};
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_engine::tree::create;
use evojit_engine::tree::genome::{Limits, Tree};
use evojit_engine::tree::primitives::PrimitiveSet;
use rand::{RngExt, SeedableRng};
pub use rand_xoshiro::Xoshiro256PlusPlus;

use crate::linear::JitValue;

/// A machine with every operation of `kind` ([`Kind::ops`]), `calc` calculation registers,
/// inputs `x0..` and outputs `y0..`, and `constants` as the constant table of a float
/// machine (an integer machine has none): the machine of the differential tests and fuzz
/// targets.
pub fn full_machine(
    kind: Kind,
    calc: usize,
    inputs: usize,
    outputs: usize,
    constants: &[f32],
) -> MachineSpec {
    MachineSpec {
        kind,
        calc_registers: calc,
        inputs: (0..inputs).map(|k| format!("x{k}")).collect(),
        outputs: (0..outputs).map(|k| format!("y{k}")).collect(),
        ops: kind.ops(),
        constants: match kind {
            Kind::I32 => Vec::new(),
            Kind::F32 => constants.to_vec(),
        },
    }
}

/// A machine as benchmarked: the engine's default op sets (`nordin` / `float`), 4 inputs.
pub fn bench_machine(kind: Kind) -> MachineSpec {
    let inputs: Vec<String> = (0..4).map(|k| format!("x{k}")).collect();
    match kind {
        Kind::I32 => MachineSpec::nordin(inputs, vec!["y".into()]),
        Kind::F32 => {
            MachineSpec::float(inputs, vec!["y".into()], vec![0.5, 1.0, 2.0, 3.0, -1.0, 0.25])
        }
    }
}

/// A program of exactly `len` instructions, all effective: built backwards from output 0,
/// each instruction writing a register that is live below it.
pub fn effective_program(
    machine: &MachineSpec,
    len: usize,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<Instr> {
    let calc = machine.calc_registers;
    let total = machine.register_count();
    let mut live: Vec<u8> = vec![machine.first_output() as u8];
    let mut code = Vec::with_capacity(len);
    for _ in 0..len {
        let dst = live.swap_remove(rng.random_range(0..live.len()));
        let op = machine.ops[rng.random_range(0..machine.ops.len())];
        // Mostly calculation registers as sources, so that chains stay long; inputs often enough.
        let pick = |rng: &mut Xoshiro256PlusPlus| -> u8 {
            if rng.random_bool(0.6) {
                rng.random_range(0..calc) as u8
            } else {
                rng.random_range(machine.first_input()..total) as u8
            }
        };
        let mut src1 = pick(rng);
        let src2 = if rng.random_bool(0.25) {
            let n = if machine.kind.is_float() { machine.constants.len() } else { 32 };
            Operand::Imm(rng.random_range(0..n) as u16)
        } else {
            Operand::Reg(pick(rng))
        };
        if live.is_empty()
            && (src1 as usize) >= machine.first_input()
            && !matches!(src2, Operand::Reg(r) if (r as usize) < calc)
        {
            src1 = rng.random_range(0..calc) as u8;
        }
        for r in [Some(src1), if let Operand::Reg(r) = src2 { Some(r) } else { None }]
            .into_iter()
            .flatten()
        {
            if (r as usize) < machine.first_input() && !live.contains(&r) {
                live.push(r);
            }
        }
        code.push(Instr { op, dst, src1, src2 });
        if live.is_empty() {
            live.push(rng.random_range(0..calc) as u8);
        }
    }
    code.reverse();
    code
}

/// Random cases (moderate magnitudes so float programs do not all end in inf/NaN).
pub fn random_cases<T: JitValue>(
    machine: &MachineSpec,
    n: usize,
    rng: &mut Xoshiro256PlusPlus,
) -> Cases<T> {
    let mut col = || (0..n).map(|_| T::from_f64(rng.random_range(-4.0..4.0))).collect::<Vec<T>>();
    let inputs = (0..machine.inputs.len()).map(|_| col()).collect();
    Cases::new(inputs, col()).expect("equal columns")
}

/// The expression-tree workload of the `tree` bench and the Operon comparison: `count`
/// random trees (ramped half-and-half, depths 3..=9, at most 150 nodes, every f32
/// operation: `+ − × ÷ sin cos exp log sqrt abs aq`, variables `x0`, `x1`, four constants)
/// and `cases` cases uniform in [−4, 4), all drawn from `seed`.
pub fn expression_trees(
    count: usize,
    cases: usize,
    seed: u64,
) -> (PrimitiveSet, Vec<Tree>, Cases<f32>) {
    let ops = Kind::F32.ops();
    let set =
        PrimitiveSet::expression(&ops, vec!["x0".into(), "x1".into()], vec![0.5, 1.0, 2.0, -3.0]);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let trees = create::ramped_half_and_half(&set, &Limits::default(), count, 3, 9, &mut rng);
    let mut col = || (0..cases).map(|_| rng.random_range(-4.0f32..4.0)).collect::<Vec<f32>>();
    let inputs = vec![col(), col()];
    let data = Cases::new(inputs, col()).expect("equal columns");
    (set, trees, data)
}

/// Mean seconds per call of `f`, running it for about `budget` (at least twice).
pub fn time_per_call(budget: Duration, mut f: impl FnMut()) -> f64 {
    f();
    let start = Instant::now();
    let mut calls = 0u64;
    while calls < 2 || start.elapsed() < budget {
        f();
        calls += 1;
    }
    start.elapsed().as_secs_f64() / calls as f64
}
