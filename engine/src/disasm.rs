//! Disassembly: programs as the paper prints them, and as one infix formula.
//!
//! * [`listing`]: one C-like line per instruction (`a=s3 + 4;`, `motor1=c * 9;`,
//!   `a=sin(x);`), float immediates shown as their constant value.
//! * [`expression`] (float machine): forward substitution through the effective code into one
//!   infix expression over the input names, simplified, in a syntax sympy's `sympify` reads.
//!   The protected operations are written out faithfully where sympy has a form for them:
//!   `log(Abs(e))`, `sqrt(Abs(e))`; protected division is printed as plain `/` (it differs
//!   from the program only where the divisor is exactly 0, where the program gives 1), and the
//!   protected log's `log 0 = 0` is likewise not expressed.
//!
//! Simplification is conservative about non-finite values: `x*0 → 0`, `x - x → 0` and
//! `x/x → 1` are applied only when `x` is finite for finite inputs (built from `+ - *`,
//! `sin cos log sqrt abs`, inputs and finite constants; f32 overflow is ignored). Constant
//! subterms are folded with the machine's own f32 arithmetic.
//!
//! Sharing: a register read twice duplicates its expression, which can grow exponentially;
//! printing is capped at [`MAX_EXPRESSION_NODES`] nodes, beyond which [`expression`] falls
//! back to a let-style listing (and [`try_expression`] returns `None`).

use std::fmt::Write as _;
use std::rc::Rc;

use crate::isa::{self, Op, Operand};
use crate::machine::{MachineSpec, Value};
use crate::program::Program;

/// Expression size limit (nodes after expansion of shared subterms).
pub const MAX_EXPRESSION_NODES: usize = 5000;

fn fmt_f32(v: f32) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "oo".into() } else { "-oo".into() }
    } else {
        format!("{v}")
    }
}

fn fmt_f64(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "oo".into() } else { "-oo".into() }
    } else {
        format!("{v}")
    }
}

/// The program as C-like lines, optionally only the effective instructions. Invalid words
/// are listed as comments rather than rejected, so that a listing never fails.
pub fn listing(program: &Program, machine: &MachineSpec, effective_only: bool) -> String {
    let decoded: Vec<Result<isa::Instr, isa::DecodeError>> =
        program.code.iter().map(|&w| isa::decode(w, machine)).collect();
    let flags = if effective_only {
        match program.decode(machine) {
            Ok(all) => crate::effective::mark(&all, machine),
            Err(_) => vec![true; decoded.len()],
        }
    } else {
        vec![true; decoded.len()]
    };
    let mut out = String::new();
    for ((k, d), keep) in decoded.iter().enumerate().zip(flags) {
        if !keep {
            continue;
        }
        match d {
            Ok(i) => {
                let dst = machine.register_name(i.dst);
                let a = machine.register_name(i.src1);
                if i.op.is_unary() {
                    let _ = writeln!(out, "{dst}={}({a});", i.op.symbol());
                } else if i.op == Op::Aq {
                    let b = match i.src2 {
                        Operand::Reg(r) => machine.register_name(r),
                        Operand::Imm(v) => {
                            fmt_f32(machine.constants.get(v as usize).copied().unwrap_or(f32::NAN))
                        }
                    };
                    let _ = writeln!(out, "{dst}=aq({a}, {b});");
                } else {
                    let b = match i.src2 {
                        Operand::Reg(r) => machine.register_name(r),
                        Operand::Imm(v) if machine.kind.is_float() => {
                            let c = machine.constants.get(v as usize).copied().unwrap_or(f32::NAN);
                            let s = fmt_f32(c);
                            if s.starts_with('-') { format!("({s})") } else { s }
                        }
                        Operand::Imm(v) => v.to_string(),
                    };
                    let _ = writeln!(out, "{dst}={a} {} {b};", i.op.symbol());
                }
            }
            Err(e) => {
                let _ = writeln!(out, "/* word {k} ({:#010x}): {e} */", program.code[k]);
            }
        }
    }
    out
}

/// A symbolic term.
#[derive(Debug, PartialEq)]
enum E {
    Const(f32),
    Var(usize),
    Neg(Rc<E>),
    Unary(Op, Rc<E>),
    Bin(Op, Rc<E>, Rc<E>),
}

fn is_const(e: &E, v: f32) -> bool {
    matches!(e, E::Const(c) if *c == v)
}

/// Finite for finite inputs (see the module docs).
fn finite(e: &E, budget: &mut usize) -> bool {
    if *budget == 0 {
        return false;
    }
    *budget -= 1;
    match e {
        E::Const(c) => c.is_finite(),
        E::Var(_) => true,
        E::Neg(x) => finite(x, budget),
        E::Unary(op, x) => {
            matches!(op, Op::Sin | Op::Cos | Op::Log | Op::Sqrt | Op::Abs) && finite(x, budget)
        }
        E::Bin(op, a, b) => {
            matches!(op, Op::Add | Op::Sub | Op::Mul | Op::Aq)
                && finite(a, budget)
                && finite(b, budget)
        }
    }
}

fn same(a: &Rc<E>, b: &Rc<E>) -> bool {
    Rc::ptr_eq(a, b) || (size(a, 64) <= 64 && size(b, 64) <= 64 && a == b)
}

fn safe(e: &E) -> bool {
    finite(e, &mut 256)
}

/// Expanded size, stopping once it exceeds `cap`.
fn size(e: &E, cap: usize) -> usize {
    fn go(e: &E, n: &mut usize, cap: usize) {
        if *n > cap {
            return;
        }
        *n += 1;
        match e {
            E::Const(_) | E::Var(_) => {}
            E::Neg(x) | E::Unary(_, x) => go(x, n, cap),
            E::Bin(_, a, b) => {
                go(a, n, cap);
                go(b, n, cap);
            }
        }
    }
    let mut n = 0;
    go(e, &mut n, cap);
    n
}

fn neg(x: Rc<E>) -> Rc<E> {
    match &*x {
        E::Neg(inner) => inner.clone(),
        E::Const(c) => Rc::new(E::Const(-c)),
        _ => Rc::new(E::Neg(x)),
    }
}

fn unary(op: Op, x: Rc<E>) -> Rc<E> {
    if let E::Const(c) = *x {
        return Rc::new(E::Const(f32::apply(op, c, 0.0)));
    }
    if op == Op::Abs {
        match &*x {
            E::Unary(Op::Abs, _) => return x,
            E::Neg(inner) => return unary(Op::Abs, inner.clone()),
            _ => {}
        }
    }
    Rc::new(E::Unary(op, x))
}

fn binary(op: Op, a: Rc<E>, b: Rc<E>) -> Rc<E> {
    if let (E::Const(x), E::Const(y)) = (&*a, &*b) {
        return Rc::new(E::Const(f32::apply(op, *x, *y)));
    }
    match op {
        Op::Add => {
            if is_const(&a, 0.0) {
                return b;
            }
            if is_const(&b, 0.0) {
                return a;
            }
            if let E::Neg(nb) = &*b {
                return binary(Op::Sub, a, nb.clone());
            }
        }
        Op::Sub => {
            if is_const(&b, 0.0) {
                return a;
            }
            if is_const(&a, 0.0) {
                return neg(b);
            }
            if same(&a, &b) && safe(&a) {
                return Rc::new(E::Const(0.0));
            }
            if let E::Neg(nb) = &*b {
                return binary(Op::Add, a, nb.clone());
            }
        }
        Op::Mul => {
            if is_const(&a, 1.0) {
                return b;
            }
            if is_const(&b, 1.0) {
                return a;
            }
            if is_const(&a, -1.0) {
                return neg(b);
            }
            if is_const(&b, -1.0) {
                return neg(a);
            }
            if (is_const(&a, 0.0) && safe(&b)) || (is_const(&b, 0.0) && safe(&a)) {
                return Rc::new(E::Const(0.0));
            }
        }
        Op::Div => {
            if is_const(&b, 1.0) {
                return a;
            }
            if is_const(&b, -1.0) {
                return neg(a);
            }
            // Protected: x/x is 1 also at x = 0.
            if same(&a, &b) && safe(&a) {
                return Rc::new(E::Const(1.0));
            }
        }
        _ => {}
    }
    Rc::new(E::Bin(op, a, b))
}

/// Precedence for printing: 1 sums, 2 products and negation, 3 atoms and calls.
fn prec(e: &E) -> u8 {
    match e {
        E::Bin(Op::Add | Op::Sub, _, _) => 1,
        E::Bin(_, _, _) | E::Neg(_) => 2,
        E::Const(c) if *c < 0.0 || c.is_nan() => 2,
        _ => 3,
    }
}

fn print(e: &E, names: &[String], out: &mut String) {
    match e {
        E::Const(c) => out.push_str(&fmt_f32(*c)),
        E::Var(k) => out.push_str(names.get(*k).map_or("?", String::as_str)),
        E::Neg(x) => {
            out.push('-');
            wrap(x, prec(x) < 3, names, out);
        }
        E::Unary(op, x) => {
            let (pre, post) = match op {
                Op::Sin => ("sin(", ")"),
                Op::Cos => ("cos(", ")"),
                Op::Exp => ("exp(", ")"),
                Op::Log => ("log(Abs(", "))"),
                Op::Sqrt => ("sqrt(Abs(", "))"),
                _ => ("Abs(", ")"),
            };
            out.push_str(pre);
            print(x, names, out);
            out.push_str(post);
        }
        E::Bin(Op::Aq, a, b) => {
            // sympy: a/sqrt(1 + b**2)
            wrap(a, prec(a) < 2, names, out);
            out.push_str(" / sqrt(1 + (");
            print(b, names, out);
            out.push_str(")**2)");
        }
        E::Bin(op, a, b) => {
            let p = prec(e);
            wrap(a, prec(a) < p, names, out);
            let _ = write!(out, " {} ", op.symbol());
            let right_paren = match op {
                Op::Sub | Op::Div => prec(b) <= p,
                _ => prec(b) < p,
            };
            wrap(b, right_paren, names, out);
        }
    }
}

fn wrap(e: &E, paren: bool, names: &[String], out: &mut String) {
    if paren {
        out.push('(');
    }
    print(e, names, out);
    if paren {
        out.push(')');
    }
}

/// The simplified term of `output` (`None` for an invalid program or output index).
fn build(program: &Program, machine: &MachineSpec, output: usize) -> Option<Rc<E>> {
    if output >= machine.outputs.len() {
        return None;
    }
    let code = program.effective(machine).ok()?;
    let zero = Rc::new(E::Const(0.0));
    let mut regs: Vec<Rc<E>> = (0..machine.register_count())
        .map(|r| {
            if r >= machine.first_input() {
                Rc::new(E::Var(r - machine.first_input()))
            } else {
                zero.clone()
            }
        })
        .collect();
    for i in &code {
        let a = regs[i.src1 as usize].clone();
        let v = if i.op.is_unary() {
            unary(i.op, a)
        } else {
            let b = match i.src2 {
                Operand::Reg(r) => regs[r as usize].clone(),
                Operand::Imm(k) => Rc::new(E::Const(
                    machine.constants.get(k as usize).copied().unwrap_or(f32::NAN),
                )),
            };
            binary(i.op, a, b)
        };
        regs[i.dst as usize] = v;
    }
    Some(regs[machine.first_output() + output].clone())
}

fn with_scale(body: String, body_prec: u8, scale: Option<(f64, f64)>) -> String {
    match scale {
        None | Some((0.0, 1.0)) => body,
        Some((a, b)) => {
            let inner = if body_prec < 3 { format!("({body})") } else { body };
            let b_part =
                if b == 1.0 { inner } else { format!("{}*{inner}", paren_neg(fmt_f64(b))) };
            if a == 0.0 { b_part } else { format!("{} + {b_part}", fmt_f64(a)) }
        }
    }
}

fn paren_neg(s: String) -> String {
    if s.starts_with('-') { format!("({s})") } else { s }
}

/// The infix expression of output `output` (float machine), with linear scaling `a + b*(…)`
/// if `scale` is given, or `None` if the program is invalid, the machine is not the float
/// machine, or the expression exceeds [`MAX_EXPRESSION_NODES`].
pub fn try_expression(
    program: &Program,
    machine: &MachineSpec,
    output: usize,
    scale: Option<(f64, f64)>,
) -> Option<String> {
    if !machine.kind.is_float() {
        return None;
    }
    let e = build(program, machine, output)?;
    if size(&e, MAX_EXPRESSION_NODES) > MAX_EXPRESSION_NODES {
        return None;
    }
    let mut body = String::new();
    print(&e, &machine.inputs, &mut body);
    Some(with_scale(body, prec(&e), scale))
}

/// The infix expression of a postfix expression (an expression tree's steps, see
/// [`crate::tree::expr::Postfix`]) over the variables `inputs`, simplified as programs
/// are, with linear scaling `a + b*(…)` if given; `None` for malformed steps or beyond
/// [`MAX_EXPRESSION_NODES`].
pub fn postfix_expression(
    steps: &[crate::tree::expr::Step],
    inputs: &[String],
    scale: Option<(f64, f64)>,
) -> Option<String> {
    use crate::tree::expr::Step;
    let mut stack: Vec<Rc<E>> = Vec::new();
    for s in steps {
        let v = match *s {
            Step::Var(k) if k < inputs.len() => Rc::new(E::Var(k)),
            Step::Var(_) => return None,
            Step::Const(c) => Rc::new(E::Const(c)),
            Step::Op(op) if op.is_unary() => unary(op, stack.pop()?),
            Step::Op(op) => {
                let b = stack.pop()?;
                binary(op, stack.pop()?, b)
            }
        };
        stack.push(v);
    }
    let e = stack.pop().filter(|_| stack.is_empty())?;
    if size(&e, MAX_EXPRESSION_NODES) > MAX_EXPRESSION_NODES {
        return None;
    }
    let mut body = String::new();
    print(&e, inputs, &mut body);
    Some(with_scale(body, prec(&e), scale))
}

/// Like [`try_expression`], but never fails: an expression too large for one formula is
/// given as a note followed by let-style lines over the effective code (`a = x*x` …), and a
/// non-float machine or invalid program gives a note.
pub fn expression(
    program: &Program,
    machine: &MachineSpec,
    output: usize,
    scale: Option<(f64, f64)>,
) -> String {
    if let Some(s) = try_expression(program, machine, output, scale) {
        return s;
    }
    if !machine.kind.is_float() {
        return "# expressions are only produced for the f32 machine".into();
    }
    if program.decode(machine).is_err() || output >= machine.outputs.len() {
        return "# invalid program or output".into();
    }
    let out = machine.outputs[output].clone();
    let mut s = format!("# expression exceeds {MAX_EXPRESSION_NODES} nodes; let-style form:\n");
    s.push_str(&listing(program, machine, true));
    let _ = write!(s, "{}", with_scale(out, 3, scale));
    s
}
