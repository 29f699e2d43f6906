//! Tree GP: one tree genome for two uses, expressions evaluated over many cases (symbolic
//! regression) and control programs that act in a world (seed 001 §2.2.2 and §3.3-3.4).
//!
//! * [`primitives`]: primitive sets (functions with arity, terminals, constants) and their
//!   structural rules, such as the head-node constraint;
//! * [`genome`]: the tree as a flat prefix-order node array, size and depth limits;
//! * [`create`]: grow, full, ramped half-and-half;
//! * [`variation`]: subtree crossover, subtree and point mutation;
//! * [`evolve`]: the generational algorithm (tournament selection with elitism);
//! * [`expr`]: the reference expression interpreter and the [`TreeEvaluator`] seam;
//! * [`control`]: the reference control-program interpreter and the [`World`] trait;
//! * [`valued`]: the valued control interpreter (IFLTE comparisons, effects, arithmetic:
//!   every node yields a value), for seed 001 §3.4's path planning;
//! * [`front`]: the Pareto front of error against size over a run;
//! * [`model`]: the model file of a tree.

pub mod control;
pub mod create;
pub mod evolve;
pub mod expr;
pub mod flat;
pub mod front;
pub mod genome;
pub mod model;
pub mod primitives;
pub mod valued;
pub mod variation;

pub use control::World;
pub use evolve::{
    ExprObjective, TreeEvolution, TreeObjective, TreeParams, TreeRunError, TreeState,
};
pub use expr::{CountingInterpreter, Postfix, TreeEvaluator, TreeInterpreter};
pub use genome::{Limits, Node, Tree, TreeError};
pub use model::{TreeModel, TreeModelError};
pub use primitives::{Function, FunctionKind, PrimitiveSet, Representation, SetError};
pub use variation::{
    PointMutation, SubtreeCrossover, SubtreeMutation, TreeOperators, TreeVariation,
};
