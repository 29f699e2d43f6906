//! Control programs: trees whose leaves are actions on a world and whose functions branch on
//! its sensed state or sequence their arguments (seed 001 §2.2.2).
//!
//! Semantics (the reference, which compiled control programs must match): execution starts
//! at the head node; a branch function asks the world for its sensor's outcome and runs that
//! argument (an outcome beyond the last argument runs the last); a sequence function runs its
//! arguments in order; an action leaf carries out its action, which is one step of the trial.
//! When the head's subtree has run to its end, execution restarts at the head, until the
//! trial ends: after `max_steps` actions, or earlier when the world reports it is done.
//!
//! Because every leaf is an action, every pass from the head performs at least one, so a
//! trial always advances.

use super::genome::{Node, Tree};
use super::primitives::{FunctionKind, PrimitiveSet, Representation};

/// A world a control program acts in: it supplies sensed states and carries out actions
/// (the box-pushing simulator, the Khepera eye and hand).
pub trait World {
    /// The outcome of sensor `sensor` (branch function number `sensor` of the set) in the
    /// current state. Sensing does not change the world.
    fn sense(&self, sensor: usize) -> usize;

    /// Carries out `action` (a terminal index of the set). `node` is the index of the action
    /// node in the tree, so that a learner can keep state per action node (seed 001's
    /// GP+RL gives each action node its own Q-table).
    fn act(&mut self, action: usize, node: usize);

    /// The trial is over before its step limit (e.g. the box reached the goal).
    fn done(&self) -> bool {
        false
    }
}

/// Why a tree cannot run as a control program.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ControlError {
    #[error(transparent)]
    Tree(#[from] super::genome::TreeError),
    #[error("the primitive set is an {0} set, not a control set")]
    NotControl(&'static str),
    #[error(
        "function '{0}' passes values between nodes: run the set with tree::valued (the plain control interpreter and the control JIT branch on sensed classes only)"
    )]
    Valued(String),
}

/// Checks that `tree` is a control program of `set`.
pub fn check(tree: &Tree, set: &PrimitiveSet) -> Result<(), ControlError> {
    if set.representation != Representation::Control {
        return Err(ControlError::NotControl(set.representation.name()));
    }
    if let Some(f) = set.functions.iter().find(|f| f.kind.is_valued()) {
        return Err(ControlError::Valued(f.name.clone()));
    }
    tree.check(set)?;
    Ok(())
}

/// Runs one trial with the reference interpreter; returns the number of actions performed.
pub fn run_trial<W: World + ?Sized>(
    tree: &Tree,
    set: &PrimitiveSet,
    world: &mut W,
    max_steps: usize,
) -> Result<usize, ControlError> {
    check(tree, set)?;
    let sensors: Vec<Option<usize>> = (0..set.functions.len()).map(|f| set.sensor_of(f)).collect();
    let mut steps = 0;
    if max_steps == 0 || world.done() {
        return Ok(0);
    }
    // `exec` returns false once the trial has ended, which unwinds the walk.
    fn exec<W: World + ?Sized>(
        t: &Tree,
        i: usize,
        set: &PrimitiveSet,
        sensors: &[Option<usize>],
        world: &mut W,
        steps: &mut usize,
        max_steps: usize,
    ) -> (bool, usize) {
        match t.nodes[i] {
            Node::Term(a) => {
                world.act(a as usize, i);
                *steps += 1;
                (*steps < max_steps && !world.done(), i + 1)
            }
            Node::Const(_) | Node::Coef(_) => unreachable!("checked control tree"),
            Node::Func(f) => {
                let arity = set.functions[f as usize].arity;
                match set.functions[f as usize].kind {
                    FunctionKind::Branch => {
                        let sensor = sensors[f as usize].expect("branch has a sensor");
                        let outcome = world.sense(sensor).min(arity - 1);
                        let mut c = i + 1;
                        for _ in 0..outcome {
                            c = t.subtree_end(c, set);
                        }
                        let (go, _) = exec(t, c, set, sensors, world, steps, max_steps);
                        (go, t.subtree_end(i, set))
                    }
                    _ => {
                        let mut c = i + 1;
                        for _ in 0..arity {
                            let (go, next) = exec(t, c, set, sensors, world, steps, max_steps);
                            if !go {
                                return (false, next);
                            }
                            c = next;
                        }
                        (true, c)
                    }
                }
            }
        }
    }
    while exec(tree, 0, set, &sensors, world, &mut steps, max_steps).0 {}
    Ok(steps)
}
