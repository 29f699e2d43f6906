//! Level 1's evolved formulas in the form level 2 runs them in: once level 1 is done, its two
//! trees are fixed, and a level-2 run evaluates them on every picture the eye takes (tens of
//! millions of times), one case at a time. [`Formula`] is the engine's postfix program
//! ([`Postfix`]) with constant subtrees folded, then turned into register form: each
//! operation reads two value slots (inputs, constants, earlier results) and writes its own,
//! so a picture costs one arithmetic operation and two loads per remaining operation,
//! with no pushes of inputs or constants and no stack pointer.
//!
//! Folding evaluates a constant subtree with the same f32 operation the interpreter applies
//! at run time ([`Value::apply`]), in the same order, so a formula's value equals the
//! tree's bit for bit (test `formulas_equal_the_interpreter_bit_for_bit`).

use evojit_engine::isa::Op;
use evojit_engine::machine::Value;
use evojit_engine::tree::expr::Step;
use evojit_engine::tree::{Postfix, PrimitiveSet, Tree};

/// Stack slots of a [`Formula`]; deeper programs keep the interpreter's growing stack.
const SLOTS: usize = 32;

/// Value slots of the register form (a power of two: indices are masked, never out of
/// range); longer programs keep the stack form.
const VALUES: usize = 128;

/// One operation of the register form: `code` (an operation) on slots `a` and `b` (a unary
/// operation reads `a`), written to the next result slot.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ins {
    code: Code,
    a: u8,
    b: u8,
}

/// The register form: slots `0..inputs` hold the case's inputs, then `constants`, then
/// one slot per operation in order; the value is slot `result`.
#[derive(Clone, Debug, PartialEq)]
struct Registers {
    inputs: usize,
    constants: Vec<f32>,
    ins: Vec<Ins>,
    result: u8,
}

impl Registers {
    /// The register form of folded stack code, if its slots fit [`VALUES`].
    fn of(code: &[Code]) -> Option<Registers> {
        let inputs = code
            .iter()
            .filter_map(|c| if let Code::Var(k) = c { Some(*k as usize + 1) } else { None })
            .max()
            .unwrap_or(0);
        let constants: Vec<f32> = code
            .iter()
            .filter_map(|c| if let Code::Const(v) = c { Some(*v) } else { None })
            .collect();
        let first = inputs + constants.len();
        if first + code.len() > VALUES {
            return None;
        }
        let (mut at, mut next_const, mut ins) = (Vec::new(), inputs, Vec::new());
        for c in code {
            match *c {
                Code::Var(k) => at.push(k),
                Code::Const(_) => {
                    at.push(next_const as u8);
                    next_const += 1;
                }
                Code::Other(op) if op.is_unary() => {
                    let a = at.pop()?;
                    ins.push(Ins { code: *c, a, b: a });
                    at.push((first + ins.len() - 1) as u8);
                }
                _ => {
                    let b = at.pop()?;
                    let a = at.pop()?;
                    ins.push(Ins { code: *c, a, b });
                    at.push((first + ins.len() - 1) as u8);
                }
            }
        }
        let result = at.pop()?;
        Some(Registers { inputs, constants, ins, result })
    }

    fn eval(&self, inputs: &[f32]) -> f32 {
        let mut v = [0.0f32; VALUES];
        v[..self.inputs].copy_from_slice(&inputs[..self.inputs]);
        let first = self.inputs + self.constants.len();
        v[self.inputs..first].copy_from_slice(&self.constants);
        let slot = |k: u8| k as usize & (VALUES - 1);
        for (i, ins) in self.ins.iter().enumerate() {
            let (a, b) = (v[slot(ins.a)], v[slot(ins.b)]);
            v[(first + i) & (VALUES - 1)] = match ins.code {
                Code::Add => a + b,
                Code::Sub => a - b,
                Code::Mul => a * b,
                Code::Div => f32::apply(Op::Div, a, b),
                Code::Other(op) if op.is_unary() => f32::apply(op, a, 0.0),
                Code::Other(op) => f32::apply(op, a, b),
                Code::Var(_) | Code::Const(_) => unreachable!("operations only"),
            };
        }
        v[slot(self.result)]
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Code {
    Var(u8),
    Const(f32),
    Add,
    Sub,
    Mul,
    Div,
    /// Any other operation, through [`Value::apply`].
    Other(Op),
}

/// A fixed expression tree ready to evaluate on one case at a time.
#[derive(Clone, Debug)]
pub struct Formula {
    code: Vec<Code>,
    /// The interpreter's program, for a stack deeper than [`SLOTS`].
    deep: Option<Postfix>,
    /// The register form of `code`, when it fits.
    registers: Option<Registers>,
    /// Bit `k`: the formula reads input `k` (all bits if an input number is 64 or more).
    reads: u64,
}

impl Formula {
    /// Translates `tree` (checked against `set`) and folds its constant subtrees.
    pub fn new(tree: &Tree, set: &PrimitiveSet) -> anyhow::Result<Formula> {
        let postfix = Postfix::new(tree, set)?;
        let reads = postfix.steps.iter().fold(0u64, |bits, step| match *step {
            Step::Var(k) if k < 64 => bits | 1 << k,
            Step::Var(_) => u64::MAX,
            _ => bits,
        });
        if postfix.stack > SLOTS {
            return Ok(Formula { code: Vec::new(), deep: Some(postfix), registers: None, reads });
        }
        let mut code: Vec<Code> = Vec::with_capacity(postfix.steps.len());
        for step in &postfix.steps {
            match *step {
                Step::Var(k) => code.push(Code::Var(u8::try_from(k)?)),
                Step::Const(c) => code.push(Code::Const(c)),
                Step::Op(op) => {
                    // In postfix, constant operands are the last codes emitted.
                    let n = code.len();
                    let folded = match (op.is_unary(), &code[n.saturating_sub(2)..]) {
                        (true, [.., Code::Const(a)]) => Some((1, f32::apply(op, *a, 0.0))),
                        (false, [Code::Const(a), Code::Const(b)]) => {
                            Some((2, f32::apply(op, *a, *b)))
                        }
                        _ => None,
                    };
                    match folded {
                        Some((k, v)) => {
                            code.truncate(n - k);
                            code.push(Code::Const(v));
                        }
                        None => code.push(match op {
                            Op::Add => Code::Add,
                            Op::Sub => Code::Sub,
                            Op::Mul => Code::Mul,
                            Op::Div => Code::Div,
                            _ => Code::Other(op),
                        }),
                    }
                }
            }
        }
        let registers = Registers::of(&code);
        Ok(Formula { code, deep: None, registers, reads })
    }

    /// Which inputs the value depends on: bit `k` set if the tree reads input `k` (a folded
    /// constant subtree reads nothing). Two cases that agree on these inputs have the same
    /// value, which is what lets a caller remember the last one.
    pub fn reads(&self) -> u64 {
        self.reads
    }

    /// The value on one case (`inputs` in the set's variable order).
    pub fn eval(&self, inputs: &[f32]) -> f32 {
        if let Some(r) = &self.registers {
            return r.eval(inputs);
        }
        if let Some(p) = &self.deep {
            return p.run(inputs, &mut Vec::with_capacity(p.stack));
        }
        let mut stack = [0.0f32; SLOTS];
        // `sp` is the number of values on the stack; a checked tree never underflows.
        let mut sp = 0usize;
        for c in &self.code {
            match *c {
                Code::Var(k) => {
                    stack[sp] = inputs[k as usize];
                    sp += 1;
                }
                Code::Const(v) => {
                    stack[sp] = v;
                    sp += 1;
                }
                Code::Other(op) if op.is_unary() => {
                    stack[sp - 1] = f32::apply(op, stack[sp - 1], 0.0);
                }
                binary => {
                    sp -= 1;
                    let (a, b) = (stack[sp - 1], stack[sp]);
                    stack[sp - 1] = match binary {
                        Code::Add => a + b,
                        Code::Sub => a - b,
                        Code::Mul => a * b,
                        Code::Div => f32::apply(Op::Div, a, b),
                        Code::Other(op) => f32::apply(op, a, b),
                        Code::Var(_) | Code::Const(_) => unreachable!("pushes matched above"),
                    };
                }
            }
        }
        stack[0]
    }

    /// Number of codes after folding (for tests and docs).
    pub fn len(&self) -> usize {
        self.deep.as_ref().map_or(self.code.len(), |p| p.steps.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subsumption::level1::{handwritten_model, primitive_set};

    #[test]
    fn the_handwritten_model_folds_to_a_division() {
        let set = primitive_set();
        let m = handwritten_model();
        let f = Formula::new(&m.hand, &set).unwrap();
        // (div (add 1000 (mul 5 10)) W_hand) -> 1050 W_hand div.
        assert_eq!(f.code, vec![Code::Const(1050.0), Code::Var(0), Code::Div]);
        // Register form: input W_hand in slot 0, the constant in slot 1, the division in 2.
        let r = f.registers.as_ref().unwrap();
        assert_eq!((r.inputs, r.constants.as_slice(), r.result), (1, &[1050.0][..], 2));
        assert_eq!(r.ins, vec![Ins { code: Code::Div, a: 1, b: 0 }]);
        assert_eq!(f.eval(&[21.0, 0.0, 0.0, 0.0, 1.0, 0.0]), 50.0);
        assert_eq!(f.reads(), 0b1, "W_hand only");
        assert_eq!(Formula::new(&m.obj, &set).unwrap().reads(), 0b100, "W_obj only");
        assert_eq!(Formula::new(&m.obj, &set).unwrap().len(), 3);
    }

    #[test]
    fn formulas_equal_the_interpreter_bit_for_bit() {
        use evojit_engine::tree::create::{Method, generate};
        use rand::{RngExt, SeedableRng};
        let set = primitive_set();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(16);
        let (mut folded, mut registers, mut stack) = (0, 0, Vec::new());
        for k in 0..3000 {
            let method = if k % 2 == 0 { Method::Grow } else { Method::Full };
            let depth = 1 + k % 8;
            let t = Tree::new(generate(&set, method, depth, 60, true, &mut rng).unwrap());
            let p = Postfix::new(&t, &set).unwrap();
            let f = Formula::new(&t, &set).unwrap();
            folded += usize::from(f.len() < p.steps.len());
            registers += usize::from(f.registers.is_some());
            for _ in 0..20 {
                let x: Vec<f32> = (0..6)
                    .map(|_| match rng.random_range(0..4) {
                        0 => 0.0,
                        1 => 1.0,
                        _ => rng.random_range(-500.0f32..500.0),
                    })
                    .collect();
                let want = p.run(&x, &mut stack);
                assert_eq!(f.eval(&x).to_bits(), want.to_bits(), "{} at {x:?}", t.to_sexpr(&set));
            }
        }
        assert!(folded > 100, "{folded} of 3000 trees had constant subtrees");
        assert_eq!(registers, 3000, "every tree of 60 nodes at most has a register form");
    }
}
