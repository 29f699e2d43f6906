//! Pieces of the memory-based experiment: buffer replacement policies, the planner's search
//! over 256 actions and its tie-breaking, eq. (3).

use std::sync::Arc;

use evojit_engine::{InterpPath, Interpreter, Program, isa};
use evojit_robots::khepera::buffer::{Buffer, Event, motor_input};
use evojit_robots::khepera::config::{FitnessConfig, Policy, Protect};
use evojit_robots::khepera::planner::{Planner, TieBreak};
use evojit_robots::khepera::{fitness, level_of, memory};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn ev(k: i32, pain: u16) -> Event {
    Event { s: [pain, 0, 0, 0, 0, 0, 0, 0], m: [0, 0], fitness: k, state: 0 }
}

#[test]
fn fifo_forgets_childhood_protect_keeps_it() {
    let mut fifo = Buffer::new(10, Policy::Fifo, 4, Protect::First);
    let mut keep = Buffer::new(10, Policy::ProtectChildhood, 4, Protect::First);
    let mut pain = Buffer::new(10, Policy::ProtectChildhood, 3, Protect::Painful);
    for k in 0..30 {
        let e = ev(k, if k == 2 || k == 5 || k == 7 { 900 } else { 0 });
        fifo.push(e);
        keep.push(e);
        pain.push(e);
        assert_eq!(fifo.in_childhood(), k < 9);
    }
    let ids = |b: &Buffer| b.events.iter().map(|e| e.fitness).collect::<Vec<_>>();
    assert_eq!(ids(&fifo), (20..30).collect::<Vec<_>>());
    assert_eq!(ids(&keep), vec![0, 1, 2, 3, 24, 25, 26, 27, 28, 29]);
    assert_eq!(
        ids(&pain),
        vec![2, 5, 7, 23, 24, 25, 26, 27, 28, 29],
        "the painful childhood events stay"
    );
    assert_eq!(keep.cases().len(), 10);
    assert_eq!(keep.cases().inputs[8][0], motor_input(0));
    assert_eq!(motor_input(-7), 0);
    assert_eq!(motor_input(8), 15);
}

#[test]
fn eq3_with_signed_levels() {
    let f = FitnessConfig { alpha: 16, beta: 1 };
    assert_eq!(fitness(&f, 8, 8, &[0; 8]), 256);
    assert_eq!(fitness(&f, -7, -7, &[0; 8]), -224, "backing up is no pleasure");
    assert_eq!(fitness(&f, 8, -7, &[10; 8]), 16 * (1 - 15) - 80);
    assert_eq!(level_of(0), -7);
    assert_eq!(level_of(15), 8);
    assert_eq!(level_of(-1), 8);
}

fn planner() -> Planner {
    Planner {
        machine: memory::machine(),
        evaluator: Arc::new(Interpreter::new(InterpPath::Batched)),
    }
}

/// `fitness = m1 * m2` in the machine's registers.
fn m1_times_m2() -> Program {
    let m = memory::machine();
    let reg = |name: &str| m.inputs.iter().position(|n| n == name).unwrap() + m.first_input();
    let text = isa::Instr {
        op: evojit_engine::Op::Mul,
        dst: m.first_output() as u8,
        src1: reg("m1") as u8,
        src2: evojit_engine::Operand::Reg(reg("m2") as u8),
    };
    Program::new(vec![isa::encode(&text)])
}

#[test]
fn planner_searches_all_256_actions() {
    let c = planner().choose(&m1_times_m2(), &[0; 8], 0, TieBreak::Pleasure);
    assert_eq!(c.m, (8, 8), "15 × 15 is the largest product of motor inputs");
    assert_eq!(c.predicted, 225);
    assert_eq!(c.tied, 1, "a single best action");
}

#[test]
fn ties_are_broken_by_pleasure_first_index_or_at_random() {
    let constant = Program::new(Vec::new());
    let p = planner();
    let c = p.choose(&constant, &[0; 8], 0, TieBreak::Pleasure);
    assert_eq!(c.m, (8, 8), "pleasure tie-break");
    assert_eq!(c.tied, 256, "a constant model ties every action");
    let c = p.choose(&constant, &[0; 8], 0, TieBreak::First);
    assert_eq!((c.action, c.m), (0, (-7, -7)), "first in action-index order");
    let c = p.choose(&m1_times_m2(), &[0; 8], 0, TieBreak::First);
    assert_eq!(c.m, (8, 8), "a unique best is chosen whatever the rule");
    let mut a = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut b = Xoshiro256PlusPlus::seed_from_u64(3);
    let pa: Vec<_> =
        (0..20).map(|_| p.choose(&constant, &[0; 8], 0, TieBreak::Random(&mut a)).action).collect();
    let pb: Vec<_> =
        (0..20).map(|_| p.choose(&constant, &[0; 8], 0, TieBreak::Random(&mut b)).action).collect();
    assert_eq!(pa, pb, "seeded");
    assert!(pa.iter().collect::<std::collections::HashSet<_>>().len() > 10, "explores: {pa:?}");
}
