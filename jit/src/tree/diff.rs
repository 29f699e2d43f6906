//! Differential checking of the tree backends against the engine's reference interpreters,
//! driven by raw bytes: shared by the cargo-fuzz targets `tree_expr` and `tree_control` and
//! by the test suite. Values compare with canonical NaN equality (see [`crate::diff`]).
//!
//! Bytes become trees through [`tree_from_bytes`] (each byte picks the next node, within the
//! size and depth limits and the head rule; when the bytes run out, leaves close the tree),
//! so every input is a valid batch of trees and the fuzzer explores shapes, primitives and
//! (for expressions) input values, including every NaN, infinity and subnormal pattern.

use std::sync::OnceLock;

use evojit_engine::cases::Cases;
use evojit_engine::fitness::{Score, TargetStats};
use evojit_engine::machine::Kind;
use evojit_engine::tree::control::{self as reference, World};
use evojit_engine::tree::expr::{Postfix, TreeEvaluator, TreeInterpreter};
use evojit_engine::tree::genome::{Limits, Node, Tree};
use evojit_engine::tree::primitives::{
    Function, FunctionKind, HeadPrimitive, PrimitiveSet, Representation,
};

use super::{ControlCompiler, TreeAuto, TreeJit};
use crate::diff::{same, same_f64};
use crate::linear::JitEvaluator;

/// Trees per input, at most.
pub const MAX_TREES: usize = 16;

fn take(data: &mut &[u8]) -> Option<u8> {
    let (&b, rest) = data.split_first()?;
    *data = rest;
    Some(b)
}

/// The next tree encoded in `data` (consumed), within `limits` and the set's head rule.
pub fn tree_from_bytes(set: &PrimitiveSet, data: &mut &[u8], limits: &Limits) -> Tree {
    let mut out: Vec<Node> = Vec::new();
    let mut open: Vec<usize> = vec![0];
    let leaf = |b: Option<u8>, c: Option<u8>| -> Node {
        let k = b.unwrap_or(0) as usize % set.leaf_choices();
        if k < set.terminals.len() {
            Node::Term(k as u16)
        } else {
            Node::Const((c.unwrap_or(0) as usize % set.constants.len()) as u16)
        }
    };
    while let Some(d) = open.pop() {
        let budget = limits.max_size - out.len() - open.len();
        let fits = |f: usize| d < limits.max_depth && set.functions[f].arity < budget;
        let byte = take(data);
        let node = match (out.is_empty(), set.head_primitives()) {
            (true, Some(heads)) => {
                let ok: Vec<Node> = heads
                    .iter()
                    .filter_map(|h| match *h {
                        HeadPrimitive::Function(f) => fits(f as usize).then_some(Node::Func(f)),
                        HeadPrimitive::Terminal(t) => Some(Node::Term(t)),
                    })
                    .collect();
                ok[byte.unwrap_or(0) as usize % ok.len()]
            }
            _ => {
                let funcs: Vec<usize> = (0..set.functions.len()).filter(|&f| fits(f)).collect();
                match byte {
                    Some(b) if (b as usize % (funcs.len() + set.leaf_choices())) < funcs.len() => {
                        Node::Func(funcs[b as usize % (funcs.len() + set.leaf_choices())] as u16)
                    }
                    Some(b) => {
                        let k = b as usize % (funcs.len() + set.leaf_choices()) - funcs.len();
                        let c = if k >= set.terminals.len() { take(data) } else { None };
                        leaf(Some(k as u8), c)
                    }
                    None => leaf(None, None),
                }
            }
        };
        out.push(node);
        for _ in 0..node.arity(set) {
            open.push(d + 1);
        }
    }
    Tree::new(out)
}

/// Canonical NaN equality of scores: the error and the scaling coefficients.
pub fn same_score(a: &Score, b: &Score) -> bool {
    same_f64(a.error, b.error)
        && match (a.scale, b.scale) {
            (None, None) => true,
            (Some((a1, b1)), Some((a2, b2))) => same_f64(a1, a2) && same_f64(b1, b2),
            _ => false,
        }
}

fn tree_jit() -> &'static TreeJit {
    static JIT: OnceLock<TreeJit> = OnceLock::new();
    JIT.get_or_init(TreeJit::new)
}

/// `--backend auto` with a model that splits the fuzzer's batches (≤ 200 rows): trees of
/// `n` nodes compiled on `r` rows iff `n × r ≥ 300`, the others interpreted.
fn tree_auto() -> &'static TreeAuto {
    static AUTO: OnceLock<TreeAuto> = OnceLock::new();
    AUTO.get_or_init(|| TreeAuto::with_model(JitEvaluator::new(), 0, 300))
}

fn f32_from(data: &mut &[u8]) -> f32 {
    let mut b = [0u8; 4];
    for x in &mut b {
        *x = take(data).unwrap_or(0);
    }
    f32::from_bits(u32::from_le_bytes(b))
}

/// Turns every table constant into a coefficient: constant `c` at node `i` of tree `j`
/// becomes `c · (1 + (i + j mod 4) / 8)`, so that values repeat within and across trees
/// (one table entry each) and differ too, and `±0`, `1` and the raw constants stay.
pub fn lift_scaled(set: &PrimitiveSet, trees: &mut [Tree]) {
    for (j, t) in trees.iter_mut().enumerate() {
        for (i, n) in t.nodes.iter_mut().enumerate() {
            if let Node::Const(c) = *n {
                let v = set.constants[c as usize] * (1.0 + ((i + j) % 4) as f32 / 8.0);
                *n = Node::coef(v);
            }
        }
    }
}

/// Expression trees from `data`: compiled scores (all three reductions) and predictions
/// must equal the interpreter's, and so must those of a per-tree auto that compiles some
/// trees of the batch and interprets the others. `Err` describes the first disagreement.
pub fn check_expr_bytes(mut data: &[u8]) -> Result<(), String> {
    let d = &mut data;
    let first = take(d).unwrap_or(0) as usize;
    let vars = 1 + first % 3;
    // Half the inputs hold coefficient leaves instead of table constants.
    let with_coefficients = (first / 3) % 2 == 1;
    let n = 1 + (take(d).unwrap_or(0) as usize | (take(d).unwrap_or(0) as usize) << 8) % 200;
    let constants: Vec<f32> = (0..4)
        .map(|k| {
            let c = f32_from(d);
            if c.is_finite() { c } else { k as f32 - 1.5 }
        })
        .chain([0.0, -0.0, 1.0])
        .collect();
    let ops = Kind::F32.ops();
    let set =
        PrimitiveSet::expression(&ops, (0..vars).map(|k| format!("x{k}")).collect(), constants);
    let inputs: Vec<Vec<f32>> = (0..vars).map(|_| (0..n).map(|_| f32_from(d)).collect()).collect();
    let target: Vec<f32> = (0..n).map(|i| (i as f32 * 0.25).cos()).collect();
    let cases = Cases::new(inputs, target).map_err(|e| e.to_string())?;
    let limits = Limits::default();
    let mut trees = Vec::new();
    while trees.len() < MAX_TREES && (!d.is_empty() || trees.is_empty()) {
        trees.push(tree_from_bytes(&set, d, &limits));
    }
    if with_coefficients {
        lift_scaled(&set, &mut trees);
    }
    let refs: Vec<&Tree> = trees.iter().collect();
    let stats = TargetStats::of(&cases);
    let interp = TreeInterpreter::default();
    for spec in crate::diff::SPECS {
        let a = interp.score(&set, &refs, &cases, &stats, &spec);
        let b = tree_jit().score(&set, &refs, &cases, &stats, &spec);
        let c = tree_auto().score(&set, &refs, &cases, &stats, &spec);
        for (k, ((x, y), z)) in a.iter().zip(&b).zip(&c).enumerate() {
            if !same_score(x, y) || !same_score(x, z) {
                return Err(format!(
                    "{spec:?} {}: interp {x:?}, jit {y:?}, auto {z:?}",
                    trees[k].to_sexpr(&set)
                ));
            }
        }
    }
    for t in &trees {
        let want = Postfix::new(t, &set).map_err(|e| e.to_string())?.predict_scalar(&cases);
        let got = tree_jit().predict(&set, t, &cases);
        if let Some(c) = (0..n).find(|&c| !same(want[c], got[c])) {
            return Err(format!(
                "{} case {c}: interp {}, jit {}",
                t.to_sexpr(&set),
                want[c],
                got[c]
            ));
        }
    }
    Ok(())
}

/// A world for differential tests of control programs: sensor outcomes in 0..9 hashed from
/// everything done so far (so they run past every branch's arity), ending after `stop`
/// actions or when the hash says so; logs every (action, node).
pub struct HashedStream {
    state: u64,
    stop: usize,
    /// Every (action, node) taken, in order.
    pub log: Vec<(usize, usize)>,
}

impl HashedStream {
    pub fn new(seed: u64, stop: usize) -> Self {
        HashedStream { state: seed, stop, log: Vec::new() }
    }
}

impl World for HashedStream {
    fn sense(&self, sensor: usize) -> usize {
        let h = (self.state ^ (sensor as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .wrapping_mul(0xBF58_476D_1CE4_E5B9);
        (h >> 43) as usize % 9
    }
    fn act(&mut self, action: usize, node: usize) {
        self.log.push((action, node));
        self.state = (self.state ^ (action as u64 * 31 + node as u64 + 7))
            .wrapping_mul(0x94D0_49BB_1331_11EB);
    }
    fn done(&self) -> bool {
        self.log.len() >= self.stop || self.state.is_multiple_of(61)
    }
}

/// A control set beside the box-pushing one: sequences and branches of arity 1-3, no head rule.
pub fn mixed_control_set() -> PrimitiveSet {
    let f = |name: &str, arity, kind| Function { name: name.into(), arity, kind };
    PrimitiveSet {
        representation: Representation::Control,
        functions: vec![
            f("prog3", 3, FunctionKind::Seq),
            f("if_a", 3, FunctionKind::Branch),
            f("prog1", 1, FunctionKind::Seq),
            f("if_b", 2, FunctionKind::Branch),
            f("if_c", 1, FunctionKind::Branch),
        ],
        terminals: vec!["mf".into(), "mb".into(), "ml".into(), "mr".into()],
        constants: vec![],
        head: vec![],
    }
}

/// Control programs from `data`: the compiled step functions must take the interpreter's
/// actions at the same nodes, trial after trial.
pub fn check_control_bytes(mut data: &[u8]) -> Result<(), String> {
    let d = &mut data;
    let set = if take(d).unwrap_or(0).is_multiple_of(2) {
        PrimitiveSet::box_pushing()
    } else {
        mixed_control_set()
    };
    let steps = take(d).unwrap_or(0) as usize % 160;
    let stop = take(d).unwrap_or(255) as usize;
    let seed = u64::from(take(d).unwrap_or(0)) | u64::from(take(d).unwrap_or(0)) << 8;
    let limits = Limits::default();
    let mut trees = Vec::new();
    while trees.len() < MAX_TREES && (!d.is_empty() || trees.is_empty()) {
        trees.push(tree_from_bytes(&set, d, &limits));
    }
    let refs: Vec<&Tree> = trees.iter().collect();
    static COMPILER: OnceLock<ControlCompiler> = OnceLock::new();
    let compiler = COMPILER.get_or_init(|| ControlCompiler::new().expect("host supported"));
    let compiled = compiler.compile_batch(&set, &refs).map_err(|e| e.to_string())?;
    for (t, c) in trees.iter().zip(&compiled) {
        let mut w1 = HashedStream::new(seed, stop);
        let mut w2 = HashedStream::new(seed, stop);
        let n1 = reference::run_trial(t, &set, &mut w1, steps).map_err(|e| e.to_string())?;
        let n2 = c.run_trial(&mut w2, steps);
        if n1 != n2 || w1.log != w2.log {
            return Err(format!("{}: interp {:?}, jit {:?}", t.to_sexpr(&set), w1.log, w2.log));
        }
    }
    Ok(())
}
