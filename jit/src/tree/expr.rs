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
use evojit_engine::effective;
use evojit_engine::evaluator::{EvalStats, Evaluator};
use evojit_engine::fitness::{FitnessSpec, Score, TargetStats};
use evojit_engine::isa::{self, Instr, MAX_REGISTERS, Op, Operand};
use evojit_engine::machine::{Kind, MachineSpec};
use evojit_engine::program::{HARD_MAX_LEN, Program};
use evojit_engine::tree::expr::{TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::{Node, Tree};
use evojit_engine::tree::primitives::{FunctionKind, PrimitiveSet, Representation};

use crate::linear::{DEFAULT_MODEL_F32, Entry, JitEvaluator, Tier};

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

/// The free registers left while `l` holds a value: all but the first if `l` is it.
fn rest(l: Loc, free: &[u8]) -> &[u8] {
    match l {
        Loc::Reg(r) if r == free[0] => &free[1..],
        _ => free,
    }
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
                let (la, lb) = if self.need[b] > self.need[a] {
                    let lb = self.emit(b, free)?;
                    let la = self.emit(a, rest(lb, free))?;
                    (la, lb)
                } else {
                    let la = self.emit(a, free)?;
                    let lb = self.emit(b, rest(la, free))?;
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
    let ends = subtree_ends(tree, set);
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
    // Every value computed is an operand of a later instruction or the output: the
    // evaluators take the code as effective code without the linear analysis.
    debug_assert!(effective::mark(&g.code, machine).iter().all(|&live| live));
    Ok(g.code)
}

/// Where each node's subtree ends, in one backward pass: a node's subtree is the node and
/// then its arguments' subtrees, one after the other (`Tree::subtree_end` per node would
/// walk every subtree again: quadratic in the depth).
fn subtree_ends(tree: &Tree, set: &PrimitiveSet) -> Vec<usize> {
    let mut ends = vec![0; tree.len()];
    for i in (0..tree.len()).rev() {
        let mut j = i + 1;
        for _ in 0..tree.nodes[i].arity(set) {
            j = ends[j];
        }
        ends[i] = j;
    }
    ends
}

/// [`translate_instrs`] as a genome of instruction words.
pub fn translate(
    tree: &Tree,
    set: &PrimitiveSet,
    machine: &MachineSpec,
) -> Result<Program, TranslateError> {
    Ok(Program::new(translate_instrs(tree, set, machine)?.iter().map(isa::encode).collect()))
}

/// Scores trees through the JIT: translates each tree, scores the translations in batches
/// (as many trees as their coefficients fit one constant table), and interprets (counting
/// into `fallback`) the trees without a translation and those `cranelift` (a break-even
/// model, see [`TreeAuto`]) declines to compile with Cranelift.
#[allow(clippy::too_many_arguments)]
fn score_through(
    jit: &JitEvaluator,
    cranelift: Option<(u64, u64)>,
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
    let batch =
        |trees: &[&Tree]| score_batch(jit, cranelift, fallback, set, trees, cases, target, spec);
    for (k, t) in trees.iter().enumerate() {
        // Distinct values per tree over-count shared ones: a batch may end early, never
        // overflow.
        let n = distinct_coefficients(t);
        if used + n > room && k > start {
            out.extend(batch(&trees[start..k]));
            (start, used) = (k, 0);
        }
        used += n;
    }
    out.extend(batch(&trees[start..]));
    out
}

/// [`score_through`] of trees whose coefficients fit one table. The translations go to
/// the JIT as effective code (they are, see [`translate_with`]), not as encoded programs
/// for it to decode and analyse again.
#[allow(clippy::too_many_arguments)]
fn score_batch(
    jit: &JitEvaluator,
    cranelift: Option<(u64, u64)>,
    fallback: &AtomicU64,
    set: &PrimitiveSet,
    trees: &[&Tree],
    cases: &Cases<f32>,
    target: &TargetStats,
    spec: &FitnessSpec,
) -> Vec<Score> {
    let interp = TreeInterpreter::default();
    if trees.is_empty() {
        return Vec::new();
    }
    let Ok(Some((machine, coefs))) = machine_with_coefficients(set, trees) else {
        fallback.fetch_add(trees.len() as u64, Ordering::Relaxed);
        return interp.score(set, trees, cases, target, spec);
    };
    let entry = Entry::Fused(spec.terms());
    let codes: Vec<Option<Vec<Instr>>> = trees
        .iter()
        .map(|t| {
            let code = translate_with(t, set, &machine, &coefs).ok()?;
            let declined = cranelift.is_some_and(|(min_cases, min_work)| {
                jit.tier::<f32>(&machine, &code, entry) == Tier::Cranelift
                    && !pays(min_cases, min_work, code.len(), cases.len())
            });
            (!declined).then_some(code)
        })
        .collect();
    let compile = vec![true; codes.len()];
    let scores = jit.score_codes::<f32>(&machine, &codes, &compile, cases, target, spec);
    trees
        .iter()
        .zip(&codes)
        .zip(scores)
        .map(|((t, c), s)| match c {
            Some(_) => s,
            None => {
                fallback.fetch_add(1, Ordering::Relaxed);
                interp.score(set, &[*t], cases, target, spec)[0]
            }
        })
        .collect()
}

/// The break-even rule of [`TreeAuto`] and the linear `AutoEvaluator`: compiling `size`
/// units of code pays on `cases` cases when `size × (cases − min_cases) ≥ min_work`.
fn pays(min_cases: u64, min_work: u64, size: usize, cases: usize) -> bool {
    let extra = (cases as u64).saturating_sub(min_cases);
    size > 0 && extra > 0 && (size as u64).saturating_mul(extra) >= min_work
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
        score_through(&self.jit, None, &self.fallback, set, trees, cases, target, spec)
    }

    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32> {
        predict_through(&self.jit, &self.fallback, set, tree, cases)
    }

    fn stats(&self) -> EvalStats {
        with_fallback(Evaluator::<f32>::stats(&self.jit), &self.fallback)
    }
}

/// Break-even model of [`TreeAuto`], `(min_rows, min_work)`: a tree of `nodes` nodes is
/// compiled on `rows` rows iff `nodes × (rows − min_rows) ≥ min_work`. It weighs what
/// compiling adds per tree (translation, x86-tier code generation, loading: about `a` per
/// node plus `b` per tree) against what the compiled code saves per node and row over the
/// batched tree interpreter (`g`): `min_rows = a/g`, `min_work = b/g`. Fitted to
/// `cargo run --release -p evojit-jit --example tree_generation` on a real generation
/// (the data and the fit: `docs/tree-jit.md`).
pub const TREE_AUTO_MODEL: (u64, u64) = (300, 900);

/// Expression trees, each compiled or interpreted (`--backend auto`) by the break-even
/// model [`TREE_AUTO_MODEL`] of its node count and the row count: small trees and few rows
/// go to the tree interpreter, the rest to [`TreeJit`]'s path, where a translation that
/// only Cranelift compiles (slow to compile) must also pass the linear model
/// [`DEFAULT_MODEL_F32`]. The decision depends only on the tree and the row count, and
/// every path computes the same bits, so a run is the same whatever is compiled.
pub struct TreeAuto {
    pub jit: JitEvaluator,
    model: (u64, u64),
    fallback: AtomicU64,
}

impl TreeAuto {
    pub fn new() -> TreeAuto {
        TreeAuto::with_model(JitEvaluator::new(), TREE_AUTO_MODEL.0, TREE_AUTO_MODEL.1)
    }

    /// Another tree model `(min_rows, min_work)` (`(0, 0)` compiles every tree, `(u64::MAX,
    /// _)` none).
    pub fn with_model(jit: JitEvaluator, min_rows: u64, min_work: u64) -> TreeAuto {
        TreeAuto { jit, model: (min_rows, min_work), fallback: AtomicU64::new(0) }
    }

    /// Whether a tree of `nodes` nodes is compiled on `rows` rows.
    pub fn should_compile(&self, nodes: usize, rows: usize) -> bool {
        let (min_rows, min_work) = self.model;
        pays(min_rows, min_work, nodes, rows)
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
        let compile: Vec<bool> =
            trees.iter().map(|t| self.should_compile(t.len(), cases.len())).collect();
        let pick = |jit: bool| -> Vec<&Tree> {
            trees.iter().zip(&compile).filter(|&(_, &c)| c == jit).map(|(t, _)| *t).collect()
        };
        let (compiled, interpreted) = (pick(true), pick(false));
        let mut compiled = if compiled.is_empty() {
            Vec::new()
        } else {
            let model = Some(DEFAULT_MODEL_F32);
            score_through(&self.jit, model, &self.fallback, set, &compiled, cases, target, spec)
        }
        .into_iter();
        self.fallback.fetch_add(interpreted.len() as u64, Ordering::Relaxed);
        let mut interpreted =
            TreeInterpreter::default().score(set, &interpreted, cases, target, spec).into_iter();
        compile
            .iter()
            .map(|&c| if c { compiled.next() } else { interpreted.next() })
            .map(|s| s.expect("one score per tree"))
            .collect()
    }

    fn predict(&self, set: &PrimitiveSet, tree: &Tree, cases: &Cases<f32>) -> Vec<f32> {
        if !self.should_compile(tree.len(), cases.len()) {
            self.fallback.fetch_add(1, Ordering::Relaxed);
            return TreeInterpreter::default().predict(set, tree, cases);
        }
        predict_through(&self.jit, &self.fallback, set, tree, cases)
    }

    fn stats(&self) -> EvalStats {
        with_fallback(Evaluator::<f32>::stats(&self.jit), &self.fallback)
    }
}
