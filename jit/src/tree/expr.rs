//! Expression trees through the linear backends: a tree becomes a straight-line f32
//! register-machine program, which the existing [`JitEvaluator`] compiles (the direct x86
//! tier where its operations suffice, Cranelift otherwise) with the fused fitness.
//!
//! The translation keeps the tree's exact arithmetic: each function node is one instruction
//! of the same [`Op`] (so the very same `Value::apply` semantics), evaluated into a register
//! chosen by Sethi-Ullman numbering (the child needing more registers first; the operations
//! are pure, so the order does not change any value), and the root writes the output
//! register. Variables are the machine's input registers, constants its constant table (the
//! set's table, plus `-0.0`, then the distinct values of the coefficient leaves of the trees
//! compiled together: [`machine_with_coefficients`]; compiled code embeds the values, so
//! a coefficient is the very same f32 as in the interpreter). Calculation register 0 is never written and so
//! holds `+0.0`, from which a constant that must sit in a register is made exactly:
//! `0 + c` (`c ≠ 0`) or `0 × c` (`c = ±0`). A tree that is a single variable becomes
//! `x + (−0.0)`, which is `x` for every `x`.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

use evojit_engine::cases::Cases;
use evojit_engine::evaluator::{EvalStats, Evaluator};
use evojit_engine::fitness::{FitnessSpec, Score, TargetStats};
use evojit_engine::isa::{self, Instr, MAX_REGISTERS, Op, Operand};
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_engine::program::{HARD_MAX_LEN, Program};
use evojit_engine::tree::expr::{TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::{Node, Tree};
use evojit_engine::tree::primitives::{FunctionKind, PrimitiveSet, Representation};

use crate::linear::{AutoEvaluator, JitEvaluator, Tier};

/// Why a tree or set has no linear translation (the evaluator then interprets it).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TranslateError {
    #[error("not an expression set")]
    NotExpression,
    #[error("{0} variables: the 32-register machine leaves too few calculation registers")]
    TooManyInputs(usize),
    #[error("the tree needs more than {0} registers")]
    Registers(usize),
    #[error("the program would have more than {HARD_MAX_LEN} instructions")]
    TooLong,
    #[error("a coefficient's value is not in the machine's constant table")]
    Coefficient,
    #[error(transparent)]
    Tree(#[from] evojit_engine::tree::genome::TreeError),
}

/// Largest constant table of the f32 machine (13-bit immediates).
pub const MAX_TABLE: usize = 8192;

/// Where each coefficient value (by its bits) sits in a machine's constant table.
pub type CoefIndex = HashMap<u32, u16>;

/// [`machine_for`] with the distinct coefficient values of `trees` appended to the constant
/// table (in first-use order), and where each sits; `None` if they do not all fit (a caller
/// then compiles the trees in smaller groups).
pub fn machine_with_coefficients(
    set: &PrimitiveSet,
    trees: &[&Tree],
) -> Result<Option<(MachineSpec, CoefIndex)>, TranslateError> {
    let mut machine = machine_for(set)?;
    let mut index = CoefIndex::new();
    for n in trees.iter().flat_map(|t| &t.nodes) {
        if let Node::Coef(b) = *n
            && !index.contains_key(&b)
        {
            if machine.constants.len() >= MAX_TABLE {
                return Ok(None);
            }
            index.insert(b, machine.constants.len() as u16);
            machine.constants.push(f32::from_bits(b));
        }
    }
    Ok(Some((machine, index)))
}

/// The distinct coefficient values of a tree.
fn distinct_coefficients(tree: &Tree) -> usize {
    let mut bits: Vec<u32> = tree
        .nodes
        .iter()
        .filter_map(|n| if let Node::Coef(b) = *n { Some(b) } else { None })
        .collect();
    bits.sort_unstable();
    bits.dedup();
    bits.len()
}

/// The f32 machine a set's trees translate to.
pub fn machine_for(set: &PrimitiveSet) -> Result<MachineSpec, TranslateError> {
    if set.representation != Representation::Expression {
        return Err(TranslateError::NotExpression);
    }
    let n_in = set.terminals.len();
    if n_in + 1 + 2 > MAX_REGISTERS {
        return Err(TranslateError::TooManyInputs(n_in));
    }
    let mut ops: Vec<Op> = Vec::new();
    for f in &set.functions {
        if let FunctionKind::Op(op) = f.kind
            && !ops.contains(&op)
        {
            ops.push(op);
        }
    }
    for op in [Op::Add, Op::Mul] {
        if !ops.contains(&op) {
            ops.push(op);
        }
    }
    let mut out = String::from("y");
    while set.terminals.contains(&out) {
        out.insert(0, '_');
    }
    let mut constants = set.constants.clone();
    constants.push(-0.0);
    Ok(MachineSpec {
        kind: Kind::F32,
        calc_registers: (MAX_REGISTERS - 1 - n_in).min(26),
        inputs: set.terminals.clone(),
        outputs: vec![out],
        ops,
        constants,
    })
}

#[derive(Clone, Copy, PartialEq)]
enum Loc {
    Reg(u8),
    Const(u16),
}

struct Gen<'a> {
    tree: &'a Tree,
    set: &'a PrimitiveSet,
    machine: &'a MachineSpec,
    coefs: &'a CoefIndex,
    ends: Vec<usize>,
    need: Vec<usize>,
    code: Vec<Instr>,
}

impl Gen<'_> {
    fn children(&self, i: usize) -> (usize, usize) {
        (i + 1, self.ends[i + 1])
    }

    /// Registers the subtree at `i` needs (Sethi-Ullman), filled bottom-up.
    fn number(&mut self) {
        let n = self.tree.len();
        self.need = vec![0; n];
        for i in (0..n).rev() {
            self.need[i] = match self.tree.nodes[i] {
                Node::Term(_) | Node::Const(_) | Node::Coef(_) => 0,
                Node::Func(_) if self.tree.nodes[i].arity(self.set) == 1 => self.need[i + 1].max(1),
                Node::Func(_) => {
                    let (a, b) = self.children(i);
                    // A constant first operand must be put in a register.
                    let na = if self.tree.nodes[a].is_constant() { 1 } else { self.need[a] };
                    let nb = self.need[b];
                    (if na == nb { na + 1 } else { na.max(nb) }).max(1)
                }
            };
        }
    }

    /// `dst = exactly the constant c`.
    fn materialize(&mut self, c: u16, dst: u8) {
        let zero = self.machine.constants[c as usize] == 0.0;
        self.code.push(Instr {
            op: if zero { Op::Mul } else { Op::Add },
            dst,
            src1: 0,
            src2: Operand::Imm(c),
        });
    }

    fn emit(&mut self, i: usize, free: &[u8]) -> Result<Loc, TranslateError> {
        let first_input = self.machine.first_input() as u8;
        let regs_err = || TranslateError::Registers(self.machine.calc_registers);
        match self.tree.nodes[i] {
            Node::Term(k) => Ok(Loc::Reg(first_input + k as u8)),
            Node::Const(c) => Ok(Loc::Const(c)),
            Node::Coef(b) => {
                self.coefs.get(&b).map(|&c| Loc::Const(c)).ok_or(TranslateError::Coefficient)
            }
            Node::Func(f) => {
                let FunctionKind::Op(op) = self.set.functions[f as usize].kind else {
                    return Err(TranslateError::NotExpression);
                };
                let dst = *free.first().ok_or_else(regs_err)?;
                if op.is_unary() {
                    let src1 = match self.emit(i + 1, free)? {
                        Loc::Reg(r) => r,
                        Loc::Const(c) => {
                            self.materialize(c, dst);
                            dst
                        }
                    };
                    self.code.push(Instr { op, dst, src1, src2: Operand::Reg(0) });
                    return Ok(Loc::Reg(dst));
                }
                let (a, b) = self.children(i);
                let rest = |l: Loc, free: &[u8]| -> Vec<u8> {
                    match l {
                        Loc::Reg(r) if r == free[0] => free[1..].to_vec(),
                        _ => free.to_vec(),
                    }
                };
                let (la, lb) = if self.need[b] > self.need[a] {
                    let lb = self.emit(b, free)?;
                    let la = self.emit(a, &rest(lb, free))?;
                    (la, lb)
                } else {
                    let la = self.emit(a, free)?;
                    let lb = self.emit(b, &rest(la, free))?;
                    (la, lb)
                };
                let src1 = match la {
                    Loc::Reg(r) => r,
                    Loc::Const(c) => {
                        let t = *free.iter().find(|&&r| Loc::Reg(r) != lb).ok_or_else(regs_err)?;
                        self.materialize(c, t);
                        t
                    }
                };
                let src2 = match lb {
                    Loc::Reg(r) => Operand::Reg(r),
                    Loc::Const(c) => Operand::Imm(c),
                };
                self.code.push(Instr { op, dst, src1, src2 });
                Ok(Loc::Reg(dst))
            }
        }
    }
}

/// The straight-line program computing `tree` on `machine` (= [`machine_for`] of `set`, or
/// [`machine_with_coefficients`] of trees that include this one).
pub fn translate_instrs(
    tree: &Tree,
    set: &PrimitiveSet,
    machine: &MachineSpec,
) -> Result<Vec<Instr>, TranslateError> {
    let base = set.constants.len() + 1;
    let coefs: CoefIndex = if tree.nodes.iter().any(|n| matches!(n, Node::Coef(_))) {
        (base..machine.constants.len().min(MAX_TABLE))
            .rev()
            .map(|k| (machine.constants[k].to_bits(), k as u16))
            .collect()
    } else {
        CoefIndex::new()
    };
    translate_with(tree, set, machine, &coefs)
}

/// [`translate_instrs`] with the table positions of the coefficients given.
pub fn translate_with(
    tree: &Tree,
    set: &PrimitiveSet,
    machine: &MachineSpec,
    coefs: &CoefIndex,
) -> Result<Vec<Instr>, TranslateError> {
    tree.check(set)?;
    let ends = (0..tree.len()).map(|i| tree.subtree_end(i, set)).collect();
    let mut g = Gen { tree, set, machine, coefs, ends, need: Vec::new(), code: Vec::new() };
    g.number();
    let free: Vec<u8> = (1..machine.calc_registers as u8).collect();
    let out = machine.first_output() as u8;
    let negzero = set.constants.len() as u16;
    match g.emit(0, &free)? {
        Loc::Reg(_) if tree.nodes[0].is_function() => {
            g.code.last_mut().expect("a function emits").dst = out;
        }
        Loc::Reg(r) => {
            g.code.push(Instr { op: Op::Add, dst: out, src1: r, src2: Operand::Imm(negzero) })
        }
        Loc::Const(c) => g.materialize(c, out),
    }
    if g.code.len() > HARD_MAX_LEN {
        return Err(TranslateError::TooLong);
    }
    Ok(g.code)
}

/// [`translate_instrs`] as a genome of instruction words.
pub fn translate(
    tree: &Tree,
    set: &PrimitiveSet,
    machine: &MachineSpec,
) -> Result<Program, TranslateError> {
    Ok(Program::new(translate_instrs(tree, set, machine)?.iter().map(isa::encode).collect()))
}

/// Scores trees through a linear evaluator: translates each tree, scores the translations
/// in batches (as many trees as their coefficients fit one constant table), and interprets
/// (counting into `fallback`) the trees without a translation.
fn score_through(
    linear: &dyn Evaluator<f32>,
    fallback: &AtomicU64,
    set: &PrimitiveSet,
    trees: &[&Tree],
    cases: &Cases<f32>,
    target: &TargetStats,
    spec: &FitnessSpec,
) -> Vec<Score> {
    let room = MAX_TABLE.saturating_sub(set.constants.len() + 1);
    let mut out = Vec::with_capacity(trees.len());
    let (mut start, mut used) = (0, 0);
    for (k, t) in trees.iter().enumerate() {
        // Distinct values per tree over-count shared ones: a batch may end early, never
        // overflow.
        let n = distinct_coefficients(t);
        if used + n > room && k > start {
            out.extend(score_batch(linear, fallback, set, &trees[start..k], cases, target, spec));
            (start, used) = (k, 0);
        }
        used += n;
    }
    out.extend(score_batch(linear, fallback, set, &trees[start..], cases, target, spec));
    out
}

/// [`score_through`] of trees whose coefficients fit one table.
fn score_batch(
    linear: &dyn Evaluator<f32>,
    fallback: &AtomicU64,
    set: &PrimitiveSet,
    trees: &[&Tree],
    cases: &Cases<f32>,
    target: &TargetStats,
    spec: &FitnessSpec,
) -> Vec<Score> {
    let interp = TreeInterpreter::default();
    let Ok(Some((machine, coefs))) = machine_with_coefficients(set, trees) else {
        fallback.fetch_add(trees.len() as u64, Ordering::Relaxed);
        return interp.score(set, trees, cases, target, spec);
    };
    let programs: Vec<Option<Program>> = trees
        .iter()
        .map(|t| {
            translate_with(t, set, &machine, &coefs)
                .ok()
                .map(|c| Program::new(c.iter().map(isa::encode).collect()))
        })
        .collect();
    let ok: Vec<&Program> = programs.iter().flatten().collect();
    let mut compiled = linear.score(&machine, &ok, cases, target, spec).into_iter();
    trees
        .iter()
        .zip(&programs)
        .map(|(t, p)| match p {
            Some(_) => compiled.next().expect("one score per program"),
            None => {
                fallback.fetch_add(1, Ordering::Relaxed);
                interp.score(set, &[*t], cases, target, spec)[0]
            }
        })
        .collect()
}

/// One tree's predictions through a linear evaluator (interpreted without a translation).
fn predict_through(
    linear: &dyn Evaluator<f32>,
    fallback: &AtomicU64,
    set: &PrimitiveSet,
    tree: &Tree,
    cases: &Cases<f32>,
) -> Vec<f32> {
    let compiled = machine_with_coefficients(set, &[tree]).ok().flatten().and_then(|(m, c)| {
        let code = translate_with(tree, set, &m, &c).ok()?;
        Some((Program::new(code.iter().map(isa::encode).collect()), m))
    });
    match compiled {
        Some((p, m)) => linear.predict(&m, &p, cases).swap_remove(0),
        None => {
            fallback.fetch_add(1, Ordering::Relaxed);
            TreeInterpreter::default().predict(set, tree, cases)
        }
    }
}

fn with_fallback(mut stats: EvalStats, fallback: &AtomicU64) -> EvalStats {
    stats.interpreted += fallback.load(Ordering::Relaxed);
    stats
}

/// Expression trees compiled to native code: always compiles (through [`JitEvaluator`]),
/// interpreting only the trees that have no translation. Bit-identical to
/// [`TreeInterpreter`].
pub struct TreeJit {
    pub jit: JitEvaluator,
    fallback: AtomicU64,
}

impl TreeJit {
    pub fn new() -> TreeJit {
        TreeJit { jit: JitEvaluator::new(), fallback: AtomicU64::new(0) }
    }
}

impl Default for TreeJit {
    fn default() -> Self {
        TreeJit::new()
    }
}

impl TreeEvaluator for TreeJit {
    fn name(&self) -> &'static str {
        "tree-jit"
    }

    fn score(
        &self,
        set: &PrimitiveSet,
        trees: &[&Tree],
        cases: &Cases<f32>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        score_through(&self.jit, &self.fallback, set, trees, cases, target, spec)
    }

    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32> {
        predict_through(&self.jit, &self.fallback, set, tree, cases)
    }

    fn stats(&self) -> EvalStats {
        with_fallback(Evaluator::<f32>::stats(&self.jit), &self.fallback)
    }
}

/// Expression trees through [`AutoEvaluator`] (`--backend auto`): each translation is
/// compiled when its break-even model says compiling pays on these cases, and interpreted
/// by the linear interpreter otherwise; on case counts where nothing would compile, the
/// tree interpreter scores the trees directly (the same values every way).
pub struct TreeAuto {
    pub auto: AutoEvaluator,
    fallback: AtomicU64,
}

impl TreeAuto {
    pub fn new() -> TreeAuto {
        TreeAuto { auto: AutoEvaluator::new(), fallback: AtomicU64::new(0) }
    }

    /// Whether no tree can be compiled on `cases` cases: at or below both tiers' minimum
    /// case count the break-even model never compiles, so translating would only feed the
    /// linear interpreter what the tree interpreter computes directly (the same values).
    fn never_compiles(&self, cases: usize) -> bool {
        let min = |tier| self.auto.model(Kind::F32, tier).0;
        cases as u64 <= min(Tier::X86).min(min(Tier::Cranelift))
    }
}

impl Default for TreeAuto {
    fn default() -> Self {
        TreeAuto::new()
    }
}

impl TreeEvaluator for TreeAuto {
    fn name(&self) -> &'static str {
        "tree-auto"
    }

    fn score(
        &self,
        set: &PrimitiveSet,
        trees: &[&Tree],
        cases: &Cases<f32>,
        target: &TargetStats,
        spec: &FitnessSpec,
    ) -> Vec<Score> {
        if self.never_compiles(cases.len()) {
            self.fallback.fetch_add(trees.len() as u64, Ordering::Relaxed);
            return TreeInterpreter::default().score(set, trees, cases, target, spec);
        }
        score_through(&self.auto, &self.fallback, set, trees, cases, target, spec)
    }

    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32> {
        if self.never_compiles(cases.len()) {
            self.fallback.fetch_add(1, Ordering::Relaxed);
            return TreeInterpreter::default().predict(set, tree, cases);
        }
        predict_through(&self.auto, &self.fallback, set, tree, cases)
    }

    fn stats(&self) -> EvalStats {
        with_fallback(Evaluator::<f32>::stats(&self.auto), &self.fallback)
    }
}
