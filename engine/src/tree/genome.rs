//! The tree genome: a flat array of nodes in prefix order (as Operon stores its trees), with
//! no pointers per node. A node's subtree is the contiguous run that starts at it; its extent
//! follows from the arities of the primitive set, so variation is slicing and splicing.

use serde::{Deserialize, Serialize};

use super::primitives::{HeadPrimitive, PrimitiveSet, Representation};

/// One node: an index into the set's functions, terminals or constants, or a real-valued
/// coefficient of this tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Node {
    Func(u16),
    Term(u16),
    Const(u16),
    /// A coefficient leaf that belongs to the tree (expression sets only), held as the bits
    /// of its f32 value: stored in the node itself (as Operon does), so crossover and
    /// mutation carry it with the subtree that holds it, and trees stay `Eq` and `Hash` by
    /// exact bits. Local optimisation ([`crate::optimize`]) tunes these values.
    Coef(u32),
}

impl Node {
    /// A coefficient leaf of value `v`.
    #[inline]
    pub fn coef(v: f32) -> Node {
        Node::Coef(v.to_bits())
    }

    /// The value of a coefficient leaf.
    #[inline]
    pub fn coef_value(self) -> Option<f32> {
        match self {
            Node::Coef(b) => Some(f32::from_bits(b)),
            _ => None,
        }
    }

    /// A leaf with a fixed value: a table constant or a coefficient.
    #[inline]
    pub fn is_constant(self) -> bool {
        matches!(self, Node::Const(_) | Node::Coef(_))
    }

    /// Number of arguments under `set`.
    #[inline]
    pub fn arity(self, set: &PrimitiveSet) -> usize {
        match self {
            Node::Func(f) => set.functions[f as usize].arity,
            _ => 0,
        }
    }

    pub fn is_function(self) -> bool {
        matches!(self, Node::Func(_))
    }

    /// May this node be the head under the set's head rule?
    pub fn allowed_at_head(self, set: &PrimitiveSet) -> bool {
        match set.head_primitives() {
            None => true,
            Some(heads) => heads.iter().any(|h| match (h, self) {
                (HeadPrimitive::Function(a), Node::Func(b)) => *a == b,
                (HeadPrimitive::Terminal(a), Node::Term(b)) => *a == b,
                _ => false,
            }),
        }
    }
}

/// Size and depth limits of trees (seed 001: 150 nodes; level 2 of §3.4: depth 15).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Most nodes in a tree.
    pub max_size: usize,
    /// Largest depth; the head node is at depth 0 (Koza's convention).
    pub max_depth: usize,
}

/// Hard ceilings of [`Limits`].
pub const HARD_MAX_SIZE: usize = 4096;
pub const HARD_MAX_DEPTH: usize = 256;

impl Default for Limits {
    fn default() -> Self {
        Limits { max_size: 150, max_depth: 15 }
    }
}

/// Limits that no tree of a set can meet, or out of range: `limits.<field>: <rule>`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("limits.{field}: {rule}")]
pub struct LimitError {
    pub field: &'static str,
    pub rule: String,
}

impl Limits {
    /// Checks the ranges, and that the set's head rule admits a tree within the limits.
    pub fn validate(&self, set: &PrimitiveSet) -> Result<(), LimitError> {
        if !(1..=HARD_MAX_SIZE).contains(&self.max_size) {
            return Err(LimitError {
                field: "max_size",
                rule: format!("{}: must be in 1..={HARD_MAX_SIZE}", self.max_size),
            });
        }
        if self.max_depth > HARD_MAX_DEPTH {
            return Err(LimitError {
                field: "max_depth",
                rule: format!("{}: must be in 0..={HARD_MAX_DEPTH}", self.max_depth),
            });
        }
        if let Some(heads) = set.head_primitives() {
            let fits = heads.iter().any(|h| match *h {
                HeadPrimitive::Terminal(_) => true,
                HeadPrimitive::Function(f) => {
                    self.max_depth >= 1 && set.functions[f as usize].arity < self.max_size
                }
            });
            if !fits {
                return Err(LimitError {
                    field: "max_size",
                    rule: format!(
                        "{} nodes, depth {}: no tree with a head in primitive_set.head ({}) fits",
                        self.max_size,
                        self.max_depth,
                        set.head.join(", ")
                    ),
                });
            }
        } else if set.leaf_choices() == 0 && self.max_depth == 0 {
            return Err(LimitError { field: "max_depth", rule: "0: the set has no leaves".into() });
        }
        Ok(())
    }
}

/// A tree in prefix order.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Tree {
    pub nodes: Vec<Node>,
}

/// Why a node sequence is not a tree of a set.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TreeError {
    #[error("the tree is empty")]
    Empty,
    #[error("node {index}: {what} index {value} is out of range (the set has {count})")]
    Index { index: usize, what: &'static str, value: u16, count: usize },
    #[error("node {index}: constants exist only in expression sets")]
    ConstInControl { index: usize },
    #[error("the tree ends with {missing} argument(s) missing")]
    Incomplete { missing: usize },
    #[error("nodes from index {index} on are not part of the tree")]
    Trailing { index: usize },
    #[error("the head node is not allowed by primitive_set.head ({allowed})")]
    Head { allowed: String },
    #[error("{size} nodes: more than limits.max_size = {max}")]
    Size { size: usize, max: usize },
    #[error("depth {depth}: more than limits.max_depth = {max}")]
    Depth { depth: usize, max: usize },
}

impl Tree {
    pub fn new(nodes: Vec<Node>) -> Tree {
        Tree { nodes }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// One past the last node of the subtree at `i`.
    pub fn subtree_end(&self, i: usize, set: &PrimitiveSet) -> usize {
        subtree_end(&self.nodes, i, set)
    }

    /// The depth of every node (head 0).
    pub fn depths(&self, set: &PrimitiveSet) -> Vec<usize> {
        let mut depths = Vec::with_capacity(self.nodes.len());
        // Open argument slots, each with the depth of the node that fills it.
        let mut open: Vec<usize> = vec![0];
        for n in &self.nodes {
            let d = open.pop().unwrap_or(0);
            depths.push(d);
            for _ in 0..n.arity(set) {
                open.push(d + 1);
            }
        }
        depths
    }

    /// The depth of the tree: the largest node depth.
    pub fn depth(&self, set: &PrimitiveSet) -> usize {
        self.depths(set).into_iter().max().unwrap_or(0)
    }

    /// The start indices of the children of the node at `i`, in argument order.
    pub fn children(&self, i: usize, set: &PrimitiveSet) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.nodes[i].arity(set));
        let mut c = i + 1;
        for _ in 0..self.nodes[i].arity(set) {
            out.push(c);
            c = self.subtree_end(c, set);
        }
        out
    }

    /// Checks that the nodes form exactly one tree of `set` that obeys its head rule.
    pub fn check(&self, set: &PrimitiveSet) -> Result<(), TreeError> {
        if self.nodes.is_empty() {
            return Err(TreeError::Empty);
        }
        let mut open = 1usize;
        for (index, n) in self.nodes.iter().enumerate() {
            if open == 0 {
                return Err(TreeError::Trailing { index });
            }
            let (what, value, count) = match *n {
                Node::Func(f) => ("function", f, set.functions.len()),
                Node::Term(t) => ("terminal", t, set.terminals.len()),
                Node::Const(c) => ("constant", c, set.constants.len()),
                Node::Coef(_) => ("coefficient", 0, 1),
            };
            if value as usize >= count {
                return Err(TreeError::Index { index, what, value, count });
            }
            if n.is_constant() && set.representation == Representation::Control {
                return Err(TreeError::ConstInControl { index });
            }
            open = open - 1 + n.arity(set);
        }
        if open > 0 {
            return Err(TreeError::Incomplete { missing: open });
        }
        if !self.nodes[0].allowed_at_head(set) {
            return Err(TreeError::Head { allowed: set.head.join(", ") });
        }
        Ok(())
    }

    /// [`Tree::check`] plus the size and depth limits.
    pub fn check_limits(&self, set: &PrimitiveSet, limits: &Limits) -> Result<(), TreeError> {
        self.check(set)?;
        if self.len() > limits.max_size {
            return Err(TreeError::Size { size: self.len(), max: limits.max_size });
        }
        let depth = self.depth(set);
        if depth > limits.max_depth {
            return Err(TreeError::Depth { depth, max: limits.max_depth });
        }
        Ok(())
    }

    /// The primitive name of node `i` (`#k` for constant `k`, `#=v` for a coefficient of
    /// value `v`, written so that it reads back as the same bits; names never start with `#`).
    pub fn token(&self, i: usize, set: &PrimitiveSet) -> String {
        match self.nodes[i] {
            Node::Func(f) => set.functions[f as usize].name.clone(),
            Node::Term(t) => set.terminals[t as usize].clone(),
            Node::Const(c) => format!("#{c}"),
            Node::Coef(b) => format!("#={:?}", f32::from_bits(b)),
        }
    }

    /// The values of the coefficient leaves, in prefix order.
    pub fn coefficients(&self) -> Vec<f32> {
        self.nodes.iter().filter_map(|n| n.coef_value()).collect()
    }

    /// Replaces the coefficient values in prefix order (`values` has one per coefficient).
    pub fn set_coefficients(&mut self, values: &[f32]) {
        let mut v = values.iter();
        for n in self.nodes.iter_mut().filter(|n| matches!(n, Node::Coef(_))) {
            *n = Node::coef(*v.next().expect("one value per coefficient"));
        }
    }

    /// Every table constant becomes a coefficient of the same value (so that creation and
    /// variation, which draw table constants, make coefficient leaves in a run with
    /// coefficients: the first values are the same bits as the table's).
    pub fn lift_constants(&mut self, set: &PrimitiveSet) {
        for n in &mut self.nodes {
            if let Node::Const(c) = *n {
                *n = Node::coef(set.constants[c as usize]);
            }
        }
    }

    /// S-expression text, e.g. `(add x (mul x 2))`; constants print as their value.
    pub fn to_sexpr(&self, set: &PrimitiveSet) -> String {
        fn go(t: &Tree, i: usize, set: &PrimitiveSet, out: &mut String) -> usize {
            match t.nodes[i] {
                Node::Const(c) => {
                    out.push_str(&format!("{:?}", set.constants[c as usize]));
                    i + 1
                }
                Node::Coef(b) => {
                    out.push_str(&format!("{:?}", f32::from_bits(b)));
                    i + 1
                }
                Node::Term(_) => {
                    out.push_str(&t.token(i, set));
                    i + 1
                }
                Node::Func(_) => {
                    out.push('(');
                    out.push_str(&t.token(i, set));
                    let mut c = i + 1;
                    for _ in 0..t.nodes[i].arity(set) {
                        out.push(' ');
                        c = go(t, c, set, out);
                    }
                    out.push(')');
                    c
                }
            }
        }
        let mut s = String::new();
        if !self.nodes.is_empty() {
            go(self, 0, set, &mut s);
        }
        s
    }
}

/// One past the last node of the subtree at `i` of prefix-ordered `nodes`.
#[inline]
pub fn subtree_end(nodes: &[Node], i: usize, set: &PrimitiveSet) -> usize {
    let mut open = 1usize;
    let mut j = i;
    while open > 0 && j < nodes.len() {
        open = open - 1 + nodes[j].arity(set);
        j += 1;
    }
    j
}
