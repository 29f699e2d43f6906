//! Control programs flattened into a table: the control-program JIT's resumable state
//! machine (`jit::tree::control`) as data instead of native code. Every node knows its
//! children's start indices and every action leaf its one static successor, so a step is a
//! walk from the successor of the last action down the branches the sensors choose, with no
//! subtree scans; building the table is linear in the tree, so it pays even for programs that
//! run a few thousand steps (where compiling to native code does not).
//!
//! Semantics are the reference interpreter's ([`super::control::run_trial`]); the tests
//! compare the two on random trees.

use super::control::{self, ControlError, World};
use super::genome::{Node, Tree};
use super::primitives::{FunctionKind, PrimitiveSet};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    /// Action number (1-based) of this leaf.
    Act(u32),
    /// Sensor, arity, offset of the children in `children`.
    Branch(u32, u32, u32),
    /// A sequence: its first child is the next node.
    Seq,
}

/// A control program as a table-driven state machine.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FlatControl {
    ops: Vec<Op>,
    children: Vec<u32>,
    /// `(action, node)` of action number `k + 1`.
    actions: Vec<(usize, usize)>,
    /// The node that runs after action number `k + 1` (0: the head again).
    succ: Vec<u32>,
}

impl FlatControl {
    pub fn new(tree: &Tree, set: &PrimitiveSet) -> Result<FlatControl, ControlError> {
        control::check(tree, set)?;
        let n = tree.len();
        let mut f = FlatControl {
            ops: vec![Op::Seq; n],
            children: Vec::new(),
            actions: Vec::new(),
            succ: Vec::new(),
        };
        // (node, continuation) pairs still to lay out; the continuation of the head is the
        // head.
        let mut todo = vec![(0usize, 0u32)];
        let mut action_of = vec![0u32; n];
        let mut succ_of = vec![0u32; n];
        while let Some((i, cont)) = todo.pop() {
            match tree.nodes[i] {
                Node::Term(_) => succ_of[i] = cont,
                Node::Const(_) | Node::Coef(_) => unreachable!("checked control tree"),
                Node::Func(g) => {
                    let kids = tree.children(i, set);
                    match set.functions[g as usize].kind {
                        FunctionKind::Branch => {
                            let sensor = set.sensor_of(g as usize).expect("branch has a sensor");
                            f.ops[i] = Op::Branch(
                                sensor as u32,
                                kids.len() as u32,
                                f.children.len() as u32,
                            );
                            f.children.extend(kids.iter().map(|&c| c as u32));
                            todo.extend(kids.iter().map(|&c| (c, cont)));
                        }
                        _ => {
                            for (k, &c) in kids.iter().enumerate() {
                                let next = kids.get(k + 1).map_or(cont, |&s| s as u32);
                                todo.push((c, next));
                            }
                        }
                    }
                }
            }
        }
        for (i, node) in tree.nodes.iter().enumerate() {
            if let Node::Term(a) = *node {
                f.actions.push((a as usize, i));
                f.succ.push(succ_of[i]);
                action_of[i] = f.actions.len() as u32;
                f.ops[i] = Op::Act(action_of[i]);
            }
        }
        Ok(f)
    }

    /// Runs from `state` (`0`: the start, else the number of the last action) to the next
    /// action and returns its number; `sense(s)` is sensor `s`'s outcome now.
    #[inline]
    pub fn step(&self, state: u32, mut sense: impl FnMut(usize) -> usize) -> u32 {
        let mut n = if state == 0 { 0 } else { self.succ[state as usize - 1] as usize };
        loop {
            match self.ops[n] {
                Op::Act(k) => return k,
                Op::Branch(sensor, arity, off) => {
                    let o = sense(sensor as usize).min(arity as usize - 1);
                    n = self.children[off as usize + o] as usize;
                }
                Op::Seq => n += 1,
            }
        }
    }

    /// Number of action leaves: the action numbers are `1..=actions()`.
    pub fn actions(&self) -> usize {
        self.actions.len()
    }

    /// `(action, node)` of action number `state`.
    #[inline]
    pub fn action(&self, state: u32) -> (usize, usize) {
        self.actions[state as usize - 1]
    }

    /// One trial, with the semantics of [`control::run_trial`]; returns the actions taken.
    pub fn run_trial<W: World + ?Sized>(&self, world: &mut W, max_steps: usize) -> usize {
        if max_steps == 0 || world.done() {
            return 0;
        }
        let (mut state, mut steps) = (0, 0);
        loop {
            state = self.step(state, |s| world.sense(s));
            let (a, node) = self.action(state);
            world.act(a, node);
            steps += 1;
            if steps >= max_steps || world.done() {
                return steps;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    use super::*;
    use crate::tree::create::ramped_half_and_half;
    use crate::tree::genome::Limits;

    /// A world whose sensor outcomes are a hash of the steps so far and whose log is every
    /// (action, node).
    struct Hashy {
        t: u64,
        log: Vec<(usize, usize)>,
        end: u64,
    }
    impl World for Hashy {
        fn sense(&self, s: usize) -> usize {
            let z = (self.t + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (s as u64 * 0xBF58_476D);
            ((z >> 29) % 7) as usize
        }
        fn act(&mut self, a: usize, node: usize) {
            self.log.push((a, node));
            self.t = self.t.wrapping_mul(31).wrapping_add(a as u64 * 7 + node as u64 + 1);
        }
        fn done(&self) -> bool {
            self.t % 97 == self.end
        }
    }

    #[test]
    fn agrees_with_the_reference_interpreter_on_random_trees() {
        let set = PrimitiveSet::box_pushing();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let trees = ramped_half_and_half(&set, &Limits::default(), 300, 1, 6, &mut rng);
        let mut sizes = 0;
        for (k, t) in trees.iter().enumerate() {
            let flat = FlatControl::new(t, &set).unwrap();
            let mut a = Hashy { t: k as u64, log: Vec::new(), end: 13 };
            let mut b = Hashy { t: k as u64, log: Vec::new(), end: 13 };
            let sa = control::run_trial(t, &set, &mut a, 200).unwrap();
            let sb = flat.run_trial(&mut b, 200);
            assert_eq!((sa, &a.log), (sb, &b.log), "tree {k}: {}", t.to_sexpr(&set));
            sizes += t.len();
        }
        assert!(sizes > 300 * 5, "the trees are not trivial");
    }
}
