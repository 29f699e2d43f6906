//! The model file of a tree: the representation, the primitive set and the nodes (prefix
//! order, as primitive names; constant `k` of the set's table is written `#k`, a coefficient
//! of the tree `#=v` with the shortest decimal that reads back as the same f32), plus an
//! optional linear scaling, and for people an optional formula and provenance. Loading checks everything and names the file and field of any
//! problem; it never panics on malformed input.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::genome::{Node, Tree};
use super::primitives::{PrimitiveSet, Representation};

/// The `format` field of every tree model file.
pub const FORMAT: &str = "evojit-tree-model";
pub const VERSION: u32 = 1;

/// A tree model as stored on disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TreeModel {
    pub format: String,
    pub version: u32,
    /// `expression` or `control`; must equal `primitive_set.representation`.
    pub representation: Representation,
    pub primitive_set: PrimitiveSet,
    pub nodes: Vec<String>,
    /// Expression models fitted with linear scaling: the prediction is `a + b·f`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<(f64, f64)>,
    /// For people: the infix formula (sympy syntax; `nodes` are the authority).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expression: Option<String>,
    /// For people: the formula simplified by [`crate::simplify`] ([`crate::data::Expr`] syntax).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simplified: Option<String>,
    /// Free-form provenance: problem, seed, R², ...
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub meta: serde_json::Value,
}

/// Why a model file was rejected: `<file>: <field>: <reason>`.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {field}: {reason}")]
pub struct TreeModelError {
    pub file: String,
    pub field: String,
    pub reason: String,
}

impl TreeModel {
    /// The model of `tree` under `set`.
    pub fn new(set: &PrimitiveSet, tree: &Tree, scale: Option<(f64, f64)>) -> TreeModel {
        TreeModel {
            format: FORMAT.into(),
            version: VERSION,
            representation: set.representation,
            primitive_set: set.clone(),
            nodes: (0..tree.len()).map(|i| tree.token(i, set)).collect(),
            scale,
            expression: None,
            simplified: crate::simplify::tree_formula(tree, set, scale),
            meta: serde_json::Value::Null,
        }
    }

    /// The same model with its formula and provenance filled in.
    pub fn with_meta(self, expression: Option<String>, meta: serde_json::Value) -> TreeModel {
        TreeModel { expression, meta, ..self }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a model serialises")
    }

    /// Parses and checks a model; `file` names the source in errors.
    pub fn from_json(text: &str, file: &str) -> Result<(TreeModel, Tree), TreeModelError> {
        let e = |field: &str, reason: String| TreeModelError {
            file: file.into(),
            field: field.into(),
            reason,
        };
        let model: TreeModel = serde_json::from_str(text)
            .map_err(|x| e("(json)", format!("{x} (line {}, column {})", x.line(), x.column())))?;
        if model.format != FORMAT {
            return Err(e("format", format!("'{}': must be '{FORMAT}'", model.format)));
        }
        if model.version != VERSION {
            return Err(e("version", format!("{}: only version {VERSION} exists", model.version)));
        }
        let set = &model.primitive_set;
        set.validate().map_err(|x| e(&format!("primitive_set.{}", x.field), x.rule))?;
        if model.representation != set.representation {
            return Err(e(
                "representation",
                format!(
                    "'{}' but primitive_set.representation is '{}'",
                    model.representation.name(),
                    set.representation.name()
                ),
            ));
        }
        let mut nodes = Vec::with_capacity(model.nodes.len());
        for (k, tok) in model.nodes.iter().enumerate() {
            let node = if let Some(v) = tok.strip_prefix("#=") {
                match v.parse::<f32>() {
                    Ok(v) if v.is_finite() && set.representation == Representation::Expression => {
                        Node::coef(v)
                    }
                    _ => {
                        return Err(e(
                            &format!("nodes[{k}]"),
                            format!(
                                "'{tok}': a coefficient is #= and a finite number, in expression sets only"
                            ),
                        ));
                    }
                }
            } else if let Some(c) = tok.strip_prefix('#') {
                match c.parse::<usize>() {
                    Ok(c) if c < set.constants.len() => Node::Const(c as u16),
                    _ => {
                        return Err(e(
                            &format!("nodes[{k}]"),
                            format!(
                                "'{tok}': no such constant (the table has {} entries: #0..#{})",
                                set.constants.len(),
                                set.constants.len().saturating_sub(1)
                            ),
                        ));
                    }
                }
            } else if let Some(f) = set.functions.iter().position(|f| &f.name == tok) {
                Node::Func(f as u16)
            } else if let Some(t) = set.terminals.iter().position(|t| t == tok) {
                Node::Term(t as u16)
            } else {
                let names: Vec<&str> = set
                    .functions
                    .iter()
                    .map(|f| f.name.as_str())
                    .chain(set.terminals.iter().map(String::as_str))
                    .collect();
                return Err(e(
                    &format!("nodes[{k}]"),
                    format!(
                        "'{tok}' is not a primitive of the set (allowed: {}, #k, #=v)",
                        names.join(", ")
                    ),
                ));
            };
            nodes.push(node);
        }
        let tree = Tree::new(nodes);
        tree.check(set).map_err(|x| e("nodes", x.to_string()))?;
        if let Some((a, b)) = model.scale
            && !(a.is_finite() && b.is_finite())
        {
            return Err(e("scale", format!("({a}, {b}): both coefficients must be finite")));
        }
        Ok((model, tree))
    }

    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<(TreeModel, Tree), TreeModelError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|x| TreeModelError {
            file: file.clone(),
            field: "(file)".into(),
            reason: x.to_string(),
        })?;
        TreeModel::from_json(&text, &file)
    }
}
