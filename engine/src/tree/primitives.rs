//! Primitive sets: which functions and terminals a tree may be built from, and the rules
//! (constraints) every tree of the set obeys.
//!
//! Two representations share one tree genome:
//! * **expression** sets: functions are the f32 machine's operations ([`Op`], with their
//!   arity), terminals are input variables, and constant leaves index the set's constant
//!   table (as the linear machine's immediates do), so the same value of a constant is the
//!   same bits in the interpreter, in a model file and in compiled code;
//! * **control** sets (Kamio & Iba's box pushing, seed 001 §2.2.2): functions branch on a
//!   sensed state (`if_box_ahead` 2 arguments, `box_where` / `goal_where` 6) or run their
//!   arguments in sequence (`prog2`); terminals are actions.
//!
//! A constraint such as "only `box_where` or `goal_where` may be the head node" is data of the
//! set ([`PrimitiveSet::head`]); [`PrimitiveSet::validate`] rejects a set that breaks its own
//! rules with an error naming the field, and every creation and variation operator keeps them.

use serde::{Deserialize, Serialize};

use crate::isa::Op;

/// Which kind of program the trees of a set are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Representation {
    /// A function of input variables, evaluated over fitness cases.
    Expression,
    /// A control program: branches on sensed state, actions as leaves.
    Control,
}

impl Representation {
    pub const fn name(self) -> &'static str {
        match self {
            Representation::Expression => "expression",
            Representation::Control => "control",
        }
    }
}

/// What a function node does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FunctionKind {
    /// Expression sets: an operation of the f32 machine, with exactly its semantics.
    Op(Op),
    /// Control sets: senses the state of sensor `k` (the `k`-th branch function of the set)
    /// and runs the argument of that outcome (`0..arity`; a larger outcome runs the last).
    Branch,
    /// Control sets: runs its arguments left to right (`prog2`, `prog3`).
    Seq,
    /// Valued control sets (Koza's IFLTE, seed 001 §3.4.1): evaluates arguments 0 and 1 for
    /// their values, then runs argument 2 if the first is ≤ the second, else argument 3.
    /// Arity 4. Run by [`super::valued`] only.
    IfLte,
    /// Valued control sets: asks the world for effect `k` (the `k`-th effect function of the
    /// set, e.g. `Data_req`: take a new picture), then runs its arguments in order. Run by
    /// [`super::valued`] only.
    Effect,
}

impl FunctionKind {
    /// Does a program with this function need the valued interpreter ([`super::valued`])?
    /// Values flow between nodes for comparisons and arithmetic; the plain control
    /// interpreter and the control JIT only branch on sensed classes.
    pub const fn is_valued(self) -> bool {
        matches!(self, FunctionKind::IfLte | FunctionKind::Effect | FunctionKind::Op(_))
    }
}

/// A function primitive.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Function {
    pub name: String,
    pub arity: usize,
    pub kind: FunctionKind,
}

/// Largest arity of any function (a node's children fit in a small fixed array).
pub const MAX_ARITY: usize = 16;
/// Largest constant table: constants are 13-bit indices, like the linear machine's
/// immediates, and the JIT appends one constant of its own.
pub const MAX_CONSTANTS: usize = 8191;
/// Most primitives of one kind (node indices are 16 bits).
pub const MAX_PRIMITIVES: usize = 1024;

/// The primitives of a run and its structural rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrimitiveSet {
    pub representation: Representation,
    pub functions: Vec<Function>,
    /// Input variables (expression sets, in input-column order) or actions (control sets).
    pub terminals: Vec<String>,
    /// Expression sets only: the values constant leaves index.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub constants: Vec<f32>,
    /// Names of the primitives allowed at the head (root) node; empty: any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub head: Vec<String>,
}

/// Why a primitive set is unusable: `primitive_set.<field>: <rule>`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("primitive_set.{field}: {rule}")]
pub struct SetError {
    pub field: String,
    pub rule: String,
}

fn err(field: impl Into<String>, rule: impl Into<String>) -> SetError {
    SetError { field: field.into(), rule: rule.into() }
}

/// A primitive a head name resolves to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeadPrimitive {
    Function(u16),
    Terminal(u16),
}

impl PrimitiveSet {
    /// An expression set over `variables` with the given operations and constant table.
    pub fn expression(ops: &[Op], variables: Vec<String>, constants: Vec<f32>) -> PrimitiveSet {
        PrimitiveSet {
            representation: Representation::Expression,
            functions: ops
                .iter()
                .map(|&op| Function {
                    name: op.name().to_string(),
                    arity: if op.is_unary() { 1 } else { 2 },
                    kind: FunctionKind::Op(op),
                })
                .collect(),
            terminals: variables,
            constants,
            head: Vec::new(),
        }
    }

    /// Kamio & Iba's box-pushing set (seed 001 §2.2.2): actions `move_forward`, `turn_left`,
    /// `turn_right`; functions `if_box_ahead` (2), `box_where` (6), `goal_where` (6),
    /// `prog2`; only `box_where` or `goal_where` at the head.
    pub fn box_pushing() -> PrimitiveSet {
        let f = |name: &str, arity, kind| Function { name: name.into(), arity, kind };
        PrimitiveSet {
            representation: Representation::Control,
            functions: vec![
                f("if_box_ahead", 2, FunctionKind::Branch),
                f("box_where", 6, FunctionKind::Branch),
                f("goal_where", 6, FunctionKind::Branch),
                f("prog2", 2, FunctionKind::Seq),
            ],
            terminals: vec!["move_forward".into(), "turn_left".into(), "turn_right".into()],
            constants: Vec::new(),
            head: vec!["box_where".into(), "goal_where".into()],
        }
    }

    /// Checks the set against its own rules; the error names the offending field.
    pub fn validate(&self) -> Result<(), SetError> {
        let expr = self.representation == Representation::Expression;
        if self.functions.is_empty() {
            return Err(err("functions", "at least one function is needed"));
        }
        if self.functions.len() > MAX_PRIMITIVES {
            return Err(err("functions", format!("at most {MAX_PRIMITIVES} functions")));
        }
        if self.terminals.len() > MAX_PRIMITIVES {
            return Err(err("terminals", format!("at most {MAX_PRIMITIVES} terminals")));
        }
        if self.terminals.is_empty() && (!expr || self.constants.is_empty()) {
            return Err(err(
                "terminals",
                if expr {
                    "an expression set needs a variable or a constant"
                } else {
                    "a control set needs at least one action"
                },
            ));
        }
        let mut names: Vec<&str> = Vec::new();
        fn check_name<'a>(
            names: &mut Vec<&'a str>,
            field: String,
            name: &'a str,
        ) -> Result<(), SetError> {
            if name.is_empty() || name.starts_with('#') || name.chars().any(char::is_whitespace) {
                return Err(err(
                    field,
                    format!(
                        "'{name}': a name is non-empty, has no spaces, and does not start with '#' (constants are written #k)"
                    ),
                ));
            }
            if names.contains(&name) {
                return Err(err(field, format!("'{name}' is used twice")));
            }
            names.push(name);
            Ok(())
        }
        for (k, f) in self.functions.iter().enumerate() {
            check_name(&mut names, format!("functions[{k}].name"), &f.name)?;
        }
        for (k, t) in self.terminals.iter().enumerate() {
            check_name(&mut names, format!("terminals[{k}]"), t)?;
        }
        for (k, f) in self.functions.iter().enumerate() {
            let field = |what: &str| format!("functions[{k}].{what}");
            match (self.representation, f.kind) {
                (Representation::Expression, FunctionKind::Op(op)) => {
                    if op.is_integer_only() {
                        return Err(err(
                            field("kind"),
                            format!(
                                "'{}' is not an operation of the f32 machine (allowed: add, sub, mul, div, sin, cos, exp, log, sqrt, abs, aq)",
                                op.name()
                            ),
                        ));
                    }
                    let arity = if op.is_unary() { 1 } else { 2 };
                    if f.arity != arity {
                        return Err(err(
                            field("arity"),
                            format!("{}: '{}' takes {arity} argument(s)", f.arity, op.name()),
                        ));
                    }
                }
                (Representation::Control, FunctionKind::IfLte) => {
                    if f.arity != 4 {
                        return Err(err(
                            field("arity"),
                            format!("{}: 'iflte' takes 4 arguments", f.arity),
                        ));
                    }
                }
                (Representation::Control, FunctionKind::Op(op)) => {
                    let arity = if op.is_unary() { 1 } else { 2 };
                    if op.is_integer_only() || f.arity != arity {
                        return Err(err(
                            field("arity"),
                            format!(
                                "{}: '{}' in a valued control set is an f32 operation of arity {arity}",
                                f.arity,
                                op.name()
                            ),
                        ));
                    }
                }
                (
                    Representation::Control,
                    FunctionKind::Branch | FunctionKind::Seq | FunctionKind::Effect,
                ) => {
                    if !(1..=MAX_ARITY).contains(&f.arity) {
                        return Err(err(
                            field("arity"),
                            format!("{}: must be in 1..={MAX_ARITY}", f.arity),
                        ));
                    }
                }
                (Representation::Expression, _) => {
                    return Err(err(
                        field("kind"),
                        "an expression set takes operations only (kind: {\"op\": ...})",
                    ));
                }
            }
        }
        if !expr && !self.constants.is_empty() {
            return Err(err("constants", "a control set has no constants"));
        }
        if self.constants.len() > MAX_CONSTANTS {
            return Err(err(
                "constants",
                format!("{} constants: at most {MAX_CONSTANTS}", self.constants.len()),
            ));
        }
        if let Some(k) = self.constants.iter().position(|c| !c.is_finite()) {
            return Err(err(
                format!("constants[{k}]"),
                format!("{}: constants must be finite", self.constants[k]),
            ));
        }
        for (k, h) in self.head.iter().enumerate() {
            if self.resolve(h).is_none() {
                return Err(err(
                    format!("head[{k}]"),
                    format!("'{h}' is not a primitive of this set (allowed: {})", names.join(", ")),
                ));
            }
            if self.head[..k].contains(h) {
                return Err(err(format!("head[{k}]"), format!("'{h}' is listed twice")));
            }
        }
        Ok(())
    }

    /// The function or terminal named `name`.
    pub fn resolve(&self, name: &str) -> Option<HeadPrimitive> {
        if let Some(k) = self.functions.iter().position(|f| f.name == name) {
            return Some(HeadPrimitive::Function(k as u16));
        }
        self.terminals.iter().position(|t| t == name).map(|k| HeadPrimitive::Terminal(k as u16))
    }

    /// The head rule resolved to primitives (`None`: any primitive may be the head).
    pub fn head_primitives(&self) -> Option<Vec<HeadPrimitive>> {
        if self.head.is_empty() {
            return None;
        }
        Some(self.head.iter().filter_map(|h| self.resolve(h)).collect())
    }

    /// Number of leaf choices: every terminal, plus one for "a constant" if there are any
    /// (Koza's ephemeral random constant counts as one terminal).
    pub fn leaf_choices(&self) -> usize {
        self.terminals.len() + usize::from(!self.constants.is_empty())
    }

    /// Indices of the branch functions in order: branch `k` reads sensor `k`.
    pub fn sensor_of(&self, function: usize) -> Option<usize> {
        match self.functions.get(function)?.kind {
            FunctionKind::Branch => Some(
                self.functions[..function]
                    .iter()
                    .filter(|f| f.kind == FunctionKind::Branch)
                    .count(),
            ),
            _ => None,
        }
    }

    /// Indices of the effect functions in order: effect function `k` asks for effect `k`.
    pub fn effect_of(&self, function: usize) -> Option<usize> {
        match self.functions.get(function)?.kind {
            FunctionKind::Effect => Some(
                self.functions[..function]
                    .iter()
                    .filter(|f| f.kind == FunctionKind::Effect)
                    .count(),
            ),
            _ => None,
        }
    }

    /// Does the set need the valued interpreter (IFLTE, effects or arithmetic in a control
    /// set)?
    pub fn is_valued(&self) -> bool {
        self.representation == Representation::Control
            && self.functions.iter().any(|f| f.kind.is_valued())
    }

    /// Number of sensors (branch functions) of a control set.
    pub fn sensors(&self) -> usize {
        self.functions.iter().filter(|f| f.kind == FunctionKind::Branch).count()
    }
}
