//! Variation operators: how offspring are made from parents.
//!
//! Everything works on raw instruction words and keeps every word valid for the machine
//! (syntactic closure, as in Nordin's system): crossover only cuts at instruction boundaries,
//! mutation flips one meaningful bit and repairs the word.
//!
//! * [`TwoPointCrossover`]: swap one segment of each parent; independent cut points, so
//!   lengths change; material is conserved.
//! * [`BitFlipMutation`]: one bit of one word.
//! * [`ImmediateMutation`]: one immediate (an integer nudged or redrawn, or a new constant).
//! * [`LinearVariation`]: the paper's composition (crossover 90 %, mutation 5 %).

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::init;
use crate::isa::{self, Fields, IMM_MAX, Operand};
use crate::machine::MachineSpec;
use crate::program::{DEFAULT_MAX_LEN, Program};

/// Makes two children from two parents.
pub trait Variation: Send + Sync {
    fn vary(
        &self,
        a: &Program,
        b: &Program,
        machine: &MachineSpec,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Program, Program);
}

/// How often crossover redraws cut points that would make a child too long or empty,
/// before giving up and returning copies of the parents.
pub const CROSSOVER_RETRIES: usize = 16;

/// Two-point string crossover at instruction boundaries: segment `[i1, j1)` of `a` is
/// exchanged with segment `[i2, j2)` of `b`, cut points drawn independently in each parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPointCrossover {
    /// Children longer than this (or empty) are rejected and the cut points redrawn.
    pub max_len: usize,
}

impl Default for TwoPointCrossover {
    fn default() -> Self {
        TwoPointCrossover { max_len: DEFAULT_MAX_LEN }
    }
}

impl TwoPointCrossover {
    /// The children, or `None` if no admissible cut points were found.
    pub fn cross(
        &self,
        a: &Program,
        b: &Program,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Option<(Program, Program)> {
        let (la, lb) = (a.len(), b.len());
        if la == 0 || lb == 0 {
            return None;
        }
        for _ in 0..CROSSOVER_RETRIES {
            // Non-empty segments: an empty swap would just copy the parents.
            let i1 = rng.random_range(0..la);
            let j1 = rng.random_range(i1 + 1..=la);
            let i2 = rng.random_range(0..lb);
            let j2 = rng.random_range(i2 + 1..=lb);
            let len_a = la - (j1 - i1) + (j2 - i2);
            let len_b = lb - (j2 - i2) + (j1 - i1);
            if !(1..=self.max_len).contains(&len_a) || !(1..=self.max_len).contains(&len_b) {
                continue;
            }
            let mut ca = Vec::with_capacity(len_a);
            ca.extend_from_slice(&a.code[..i1]);
            ca.extend_from_slice(&b.code[i2..j2]);
            ca.extend_from_slice(&a.code[j1..]);
            let mut cb = Vec::with_capacity(len_b);
            cb.extend_from_slice(&b.code[..i2]);
            cb.extend_from_slice(&a.code[i1..j1]);
            cb.extend_from_slice(&b.code[j2..]);
            return Some((Program::new(ca), Program::new(cb)));
        }
        None
    }
}

impl Variation for TwoPointCrossover {
    fn vary(
        &self,
        a: &Program,
        b: &Program,
        _machine: &MachineSpec,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Program, Program) {
        self.cross(a, b, rng).unwrap_or_else(|| (a.clone(), b.clone()))
    }
}

/// Bits 31..30 are the fixed class; flipping them can only be undone by repair.
pub const MEANINGFUL_BITS: u32 = 30;
/// Random bit choices tried before falling back to a systematic scan.
const FLIP_RETRIES: usize = 32;

/// Flips one random meaningful bit (0..=29) of one random word and repairs the result. If
/// repair undoes the flip, another bit is tried, so the word changes unless no single-bit
/// change of it is valid.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BitFlipMutation;

impl BitFlipMutation {
    /// Mutates `p` in place; returns the index of the changed word, `None` if nothing changed.
    pub fn mutate(
        &self,
        p: &mut Program,
        machine: &MachineSpec,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Option<usize> {
        if p.is_empty() {
            return None;
        }
        let k = rng.random_range(0..p.len());
        let word = p.code[k];
        // Random bits first (drawn one at a time, only while needed), then a deterministic
        // scan, which guarantees a change whenever one exists.
        let random = (0..FLIP_RETRIES).map(|_| rng.random_range(0..MEANINGFUL_BITS));
        let new = random
            .chain(0..MEANINGFUL_BITS)
            .map(|bit| isa::repair(word ^ (1 << bit), machine))
            .find(|&new| new != word)?;
        p.code[k] = new;
        Some(k)
    }
}

impl Variation for BitFlipMutation {
    fn vary(
        &self,
        a: &Program,
        b: &Program,
        machine: &MachineSpec,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Program, Program) {
        let (mut a, mut b) = (a.clone(), b.clone());
        self.mutate(&mut a, machine, rng);
        self.mutate(&mut b, machine, rng);
        (a, b)
    }
}

/// Changes the immediate of one random instruction that has one: on the integer machine a
/// nudge by ±(1..=16) (clamped to 0..=8191) or, with probability `redraw`, a fresh uniform
/// value; on the float machine a new constant-table index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImmediateMutation {
    pub redraw: f64,
}

impl Default for ImmediateMutation {
    fn default() -> Self {
        ImmediateMutation { redraw: 0.5 }
    }
}

/// The immediate of a valid word, if it has one.
fn immediate_of(word: u32, machine: &MachineSpec) -> Option<u16> {
    match isa::decode(word, machine).ok()?.src2 {
        Operand::Imm(v) => Some(v),
        Operand::Reg(_) => None,
    }
}

impl ImmediateMutation {
    /// Mutates `p` in place; returns the index of the changed word, `None` if `p` has no
    /// immediate (or the draw happened to give the same value).
    pub fn mutate(
        &self,
        p: &mut Program,
        machine: &MachineSpec,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Option<usize> {
        let with_imm: Vec<usize> =
            (0..p.len()).filter(|&k| immediate_of(p.code[k], machine).is_some()).collect();
        if with_imm.is_empty() {
            return None;
        }
        let k = with_imm[rng.random_range(0..with_imm.len())];
        let word = p.code[k];
        let old = Fields::split(word).imm13 as i32;
        let new = if machine.kind.is_float() || rng.random_bool(self.redraw.clamp(0.0, 1.0)) {
            init::random_immediate(machine, rng) as i32
        } else {
            let d = rng.random_range(1..=16);
            let d = if rng.random_bool(0.5) { d } else { -d };
            (old + d).clamp(0, IMM_MAX as i32)
        };
        let new_word = (word & !0x1FFF) | new as u32;
        debug_assert!(isa::decode(new_word, machine).is_ok());
        p.code[k] = new_word;
        (new_word != word).then_some(k)
    }
}

/// The paper's variation: with probability `crossover_rate` two-point crossover, then
/// independently per child with probability `mutation_rate` one mutation (an immediate
/// mutation with probability `immediate_rate` if the child has an immediate, a bit flip
/// otherwise).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearVariation {
    pub crossover_rate: f64,
    pub mutation_rate: f64,
    pub immediate_rate: f64,
    pub max_len: usize,
}

impl Default for LinearVariation {
    /// Table 1 of the paper: crossover 90 %, mutation 5 %, 256 instructions.
    fn default() -> Self {
        LinearVariation {
            crossover_rate: 0.9,
            mutation_rate: 0.05,
            immediate_rate: 0.0,
            max_len: DEFAULT_MAX_LEN,
        }
    }
}

impl LinearVariation {
    fn mutate(&self, p: &mut Program, machine: &MachineSpec, rng: &mut Xoshiro256PlusPlus) {
        if !rng.random_bool(self.mutation_rate.clamp(0.0, 1.0)) {
            return;
        }
        if self.immediate_rate > 0.0
            && rng.random_bool(self.immediate_rate.clamp(0.0, 1.0))
            && ImmediateMutation::default().mutate(p, machine, rng).is_some()
        {
            return;
        }
        BitFlipMutation.mutate(p, machine, rng);
    }
}

impl Variation for LinearVariation {
    fn vary(
        &self,
        a: &Program,
        b: &Program,
        machine: &MachineSpec,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Program, Program) {
        let (mut ca, mut cb) = if rng.random_bool(self.crossover_rate.clamp(0.0, 1.0)) {
            TwoPointCrossover { max_len: self.max_len }.vary(a, b, machine, rng)
        } else {
            (a.clone(), b.clone())
        };
        self.mutate(&mut ca, machine, rng);
        self.mutate(&mut cb, machine, rng);
        (ca, cb)
    }
}
