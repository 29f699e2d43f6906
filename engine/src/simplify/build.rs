//! Programs and trees as [`Sym`]s: exact translations, not yet simplified.
//!
//! An operation whose operands are all constants is folded with the float machine's own
//! arithmetic ([`Value::apply`] on `f32`), so constant subterms keep the program's exact value
//! (its protected `x/0 = 1`, `log 0 = 0` and its transcendental approximations included).
//! Other operations become their algebraic form; the protected ones differ from it only at
//! their guard points (a divisor exactly 0, `log` of exactly 0): where an argument is 0 by
//! its structure (`x - x`) the guarded value is used, otherwise data does not hit them.

use crate::isa::{Op, Operand};
use crate::machine::{MachineSpec, Value};
use crate::program::Program;
use crate::tree::{FunctionKind, Node, PrimitiveSet, Tree};

use super::{Fun, MAX_SYM_NODES, Sym, simplify};

/// The [`Sym`] of `op` applied to `a` (and `b` for binary operations).
pub fn apply(op: Op, a: Sym, b: Sym) -> Sym {
    match (&a, &b) {
        (Sym::Num(x), Sym::Num(y)) => {
            return Sym::Num(f32::apply(op, *x as f32, *y as f32) as f64);
        }
        (Sym::Num(x), _) if op.is_unary() => return Sym::Num(f32::apply(op, *x as f32, 0.0) as f64),
        _ => {}
    }
    let inv = |s: Sym| Sym::Pow(Box::new(s), -1.0);
    let abs = |s: Sym| Sym::Call(Fun::Abs, Box::new(s));
    // A guard point the program hits by its structure (a divisor `x - x`, `log(x - x)`)
    // takes the guarded value, as in the program.
    match op {
        Op::Div if simplify(&b) == Sym::Num(0.0) => return Sym::Num(1.0),
        Op::Log if simplify(&a) == Sym::Num(0.0) => return Sym::Num(0.0),
        _ => {}
    }
    match op {
        Op::Add => Sym::Add(vec![a, b]),
        Op::Sub => Sym::Add(vec![a, Sym::Mul(vec![Sym::Num(-1.0), b])]),
        Op::Mul => Sym::Mul(vec![a, b]),
        Op::Div => Sym::Mul(vec![a, inv(b)]),
        Op::Aq => Sym::Mul(vec![
            a,
            Sym::Pow(Box::new(Sym::Add(vec![Sym::Num(1.0), Sym::Pow(Box::new(b), 2.0)])), -0.5),
        ]),
        Op::Sin => Sym::Call(Fun::Sin, Box::new(a)),
        Op::Cos => Sym::Call(Fun::Cos, Box::new(a)),
        Op::Exp => Sym::Call(Fun::Exp, Box::new(a)),
        Op::Log => Sym::Call(Fun::Log, Box::new(abs(a))),
        Op::Sqrt => Sym::Pow(Box::new(abs(a)), 0.5),
        Op::Abs => abs(a),
        // Integer-only operations never decode on the float machine.
        Op::Shl | Op::Shr | Op::And | Op::Or | Op::Xor => Sym::Num(f64::NAN),
    }
}

/// Output `output` of a float-machine program by forward substitution through its effective
/// code; `None` for an invalid program or output, another machine, or beyond
/// [`MAX_SYM_NODES`] nodes.
pub fn program_sym(program: &Program, machine: &MachineSpec, output: usize) -> Option<Sym> {
    if !machine.kind.is_float() || output >= machine.outputs.len() {
        return None;
    }
    let code = program.effective(machine).ok()?;
    let first_input = machine.first_input();
    let mut regs: Vec<Sym> = (0..machine.register_count())
        .map(|r| if r >= first_input { Sym::Var(r - first_input) } else { Sym::Num(0.0) })
        .collect();
    for i in &code {
        let a = regs[i.src1 as usize].clone();
        let b = match (i.op.is_unary(), i.src2) {
            (true, _) => Sym::Num(0.0),
            (false, Operand::Reg(r)) => regs[r as usize].clone(),
            (false, Operand::Imm(k)) => {
                Sym::Num(machine.constants.get(k as usize).copied().unwrap_or(f32::NAN) as f64)
            }
        };
        let v = apply(i.op, a, b);
        if v.nodes() > MAX_SYM_NODES {
            return None;
        }
        regs[i.dst as usize] = v;
    }
    Some(regs[machine.first_output() + output].clone())
}

/// A leaf of an expression tree (`None` for a function node).
fn leaf(node: Node, set: &PrimitiveSet) -> Option<Sym> {
    match node {
        Node::Term(t) => Some(Sym::Var(t as usize)),
        Node::Const(c) => set.constants.get(c as usize).map(|&v| Sym::Num(v as f64)),
        Node::Coef(bits) => Some(Sym::Num(f32::from_bits(bits) as f64)),
        Node::Func(_) => None,
    }
}

/// An expression tree of `set` (checked first); `None` for a tree that is not an expression
/// of the set or beyond [`MAX_SYM_NODES`] nodes.
pub fn tree_sym(tree: &Tree, set: &PrimitiveSet) -> Option<Sym> {
    tree.check(set).ok()?;
    if tree.len() > MAX_SYM_NODES {
        return None;
    }
    // Prefix order: a node's arguments follow it; evaluate from the back with a stack.
    let mut stack: Vec<Sym> = Vec::with_capacity(tree.len());
    for &node in tree.nodes.iter().rev() {
        let v = match node {
            Node::Func(f) => {
                let func = set.functions.get(f as usize)?;
                let FunctionKind::Op(op) = func.kind else { return None };
                let a = stack.pop()?;
                let b = if func.arity >= 2 { stack.pop()? } else { Sym::Num(0.0) };
                apply(op, a, b)
            }
            _ => leaf(node, set)?,
        };
        stack.push(v);
    }
    stack.pop().filter(|_| stack.is_empty())
}
