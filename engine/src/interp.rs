//! The reference interpreter: the semantics every backend must match bit for bit.
//!
//! Two paths over the same decoded program:
//! * **scalar**: one fitness case at a time through a register array, the textbook loop;
//! * **batched**: each instruction runs over a block of [`BLOCK`] cases held as structure of
//!   arrays, so the per-instruction dispatch is paid once per block and the inner loops
//!   vectorise. This is the fair baseline for the JIT. Below [`SCALAR_BELOW`] cases it
//!   runs the scalar loop, which is cheaper there.
//!
//! Both paths compute every case with the operations of [`Value::apply`], so they agree
//! exactly; both feed the same [`LaneSums`] reduction.

use crate::cases::Cases;
use crate::fitness::{FitnessSpec, LaneSums};
use crate::isa::{Instr, MAX_REGISTERS, Op, Operand};
use crate::machine::{MachineSpec, Value};

/// Cases per block of the batched path (a multiple of the reduction's lane count).
pub const BLOCK: usize = 64;

/// Below this many cases the batched path runs the scalar loop: a block costs its [`BLOCK`]
/// lanes whatever the case count, which made one case ≈10× slower than the scalar loop
/// (`evojit bench`: 0.02-0.04 against 0.1-0.3 GPops/s) and ten cases still ≈20 % slower;
/// the block wins from about 12 cases on. Both loops are the same semantics, so the result
/// does not change.
pub const SCALAR_BELOW: usize = 12;

/// An instruction with its immediate resolved to a machine value.
#[derive(Clone, Copy, Debug)]
pub struct Step<T> {
    pub op: Op,
    pub dst: u8,
    pub src1: u8,
    pub src2: Src<T>,
}

#[derive(Clone, Copy, Debug)]
pub enum Src<T> {
    Reg(u8),
    Const(T),
}

/// A program ready to interpret: effective instructions only, immediates resolved.
#[derive(Clone, Debug)]
pub struct Prepared<T> {
    pub steps: Vec<Step<T>>,
    pub first_output: usize,
    pub n_outputs: usize,
    pub first_input: usize,
    pub n_inputs: usize,
}

impl<T: Value> Prepared<T> {
    /// Prepares already-decoded effective instructions.
    pub fn new(effective: &[Instr], machine: &MachineSpec) -> Prepared<T> {
        let steps = effective
            .iter()
            .map(|i| Step {
                op: i.op,
                dst: i.dst,
                src1: i.src1,
                src2: match i.src2 {
                    Operand::Reg(r) => Src::Reg(r),
                    Operand::Imm(v) => Src::Const(T::immediate(v, &machine.constants)),
                },
            })
            .collect();
        Prepared {
            steps,
            first_output: machine.first_output(),
            n_outputs: machine.outputs.len(),
            first_input: machine.first_input(),
            n_inputs: machine.inputs.len(),
        }
    }

    /// Runs one case: `inputs` in register order, results written to `outputs`.
    #[inline]
    pub fn run(&self, inputs: &[T], outputs: &mut [T]) {
        let mut regs = [T::default(); MAX_REGISTERS];
        regs[self.first_input..self.first_input + self.n_inputs]
            .copy_from_slice(&inputs[..self.n_inputs]);
        for s in &self.steps {
            let a = regs[s.src1 as usize];
            let b = match s.src2 {
                Src::Reg(r) => regs[r as usize],
                Src::Const(c) => c,
            };
            regs[s.dst as usize] = T::apply(s.op, a, b);
        }
        outputs[..self.n_outputs]
            .copy_from_slice(&regs[self.first_output..self.first_output + self.n_outputs]);
    }

    /// Scalar path: runs the cases in order, handing `each` the case index and the outputs.
    #[inline]
    fn for_each_case(&self, cases: &Cases<T>, mut each: impl FnMut(usize, &[T])) {
        let mut inputs = vec![T::default(); self.n_inputs];
        let mut outputs = vec![T::default(); self.n_outputs];
        for case in 0..cases.len() {
            for (k, col) in cases.inputs.iter().enumerate() {
                inputs[k] = col[case];
            }
            self.run(&inputs, &mut outputs);
            each(case, &outputs);
        }
    }

    /// Scalar path: predictions for every case, `out[output][case]`.
    pub fn predict_scalar(&self, cases: &Cases<T>, out: &mut [Vec<T>]) {
        self.for_each_case(cases, |case, outputs| {
            for (o, v) in outputs.iter().enumerate() {
                out[o][case] = *v;
            }
        });
    }

    /// Scalar path: the reduction of output 0 against the target.
    pub fn sums_scalar(&self, cases: &Cases<T>, spec: &FitnessSpec) -> LaneSums {
        let mut sums = LaneSums::new(spec.terms());
        self.for_each_case(cases, |case, outputs| sums.add(case, outputs[0], cases.target[case]));
        sums
    }

    /// Runs one block of up to [`BLOCK`] cases starting at `start`; `regs` holds the
    /// calculation and output registers, one block each.
    #[inline]
    fn run_block(&self, cases: &Cases<T>, start: usize, regs: &mut [[T; BLOCK]]) {
        let n = (cases.len() - start).min(BLOCK);
        for r in regs.iter_mut() {
            *r = [T::default(); BLOCK];
        }
        let writable = self.first_input;
        let load = |regs: &[[T; BLOCK]], r: u8| -> [T; BLOCK] {
            let r = r as usize;
            if r < writable {
                regs[r]
            } else {
                let mut v = [T::default(); BLOCK];
                v[..n].copy_from_slice(&cases.inputs[r - writable][start..start + n]);
                v
            }
        };
        for s in &self.steps {
            let a = load(regs, s.src1);
            let out = &mut [T::default(); BLOCK];
            match s.src2 {
                Src::Reg(r) => {
                    let b = load(regs, r);
                    apply_block(s.op, &a, &b, out);
                }
                Src::Const(c) => apply_block(s.op, &a, &[c; BLOCK], out),
            }
            regs[s.dst as usize] = *out;
        }
    }

    /// Batched path: predictions for every case, `out[output][case]`.
    pub fn predict_batched(&self, cases: &Cases<T>, out: &mut [Vec<T>]) {
        if cases.len() < SCALAR_BELOW {
            return self.predict_scalar(cases, out);
        }
        let mut regs = vec![[T::default(); BLOCK]; self.first_input];
        let mut start = 0;
        while start < cases.len() {
            let n = (cases.len() - start).min(BLOCK);
            self.run_block(cases, start, &mut regs);
            for (o, col) in out.iter_mut().enumerate().take(self.n_outputs) {
                col[start..start + n].copy_from_slice(&regs[self.first_output + o][..n]);
            }
            start += BLOCK;
        }
    }

    /// Batched path: the reduction of output 0 against the target.
    pub fn sums_batched(&self, cases: &Cases<T>, spec: &FitnessSpec) -> LaneSums {
        if cases.len() < SCALAR_BELOW {
            return self.sums_scalar(cases, spec);
        }
        let mut sums = LaneSums::new(spec.terms());
        let mut regs = vec![[T::default(); BLOCK]; self.first_input];
        let mut start = 0;
        while start < cases.len() {
            let n = (cases.len() - start).min(BLOCK);
            self.run_block(cases, start, &mut regs);
            let f = &regs[self.first_output];
            for (k, &fk) in f[..n].iter().enumerate() {
                sums.add(start + k, fk, cases.target[start + k]);
            }
            start += BLOCK;
        }
        sums
    }
}

#[inline(always)]
fn apply_block<T: Value>(op: Op, a: &[T; BLOCK], b: &[T; BLOCK], out: &mut [T; BLOCK]) {
    // One loop per operation so that each is a tight, vectorisable loop.
    macro_rules! each {
        ($op:expr) => {
            for k in 0..BLOCK {
                out[k] = T::apply($op, a[k], b[k]);
            }
        };
    }
    match op {
        Op::Add => each!(Op::Add),
        Op::Sub => each!(Op::Sub),
        Op::Mul => each!(Op::Mul),
        Op::Div => each!(Op::Div),
        Op::Shl => each!(Op::Shl),
        Op::Shr => each!(Op::Shr),
        Op::And => each!(Op::And),
        Op::Or => each!(Op::Or),
        Op::Xor => each!(Op::Xor),
        Op::Sin => each!(Op::Sin),
        Op::Cos => each!(Op::Cos),
        Op::Exp => each!(Op::Exp),
        Op::Log => each!(Op::Log),
        Op::Sqrt => each!(Op::Sqrt),
        Op::Abs => each!(Op::Abs),
        Op::Aq => each!(Op::Aq),
    }
}
