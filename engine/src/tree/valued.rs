//! Valued control programs: control trees in which every node also yields a value, so that
//! a program can compare what it reads (Koza's IFLTE) and compute with it (seed 001 §3.4:
//! level 2 of evolutionary subsumption compares level 1's assessed distances).
//!
//! Semantics (the reference; no compiled form exists, the control JIT refuses such sets):
//! * a terminal the world reads ([`ValuedWorld::read`] is `Some`) yields that value and is
//!   not a step; any other terminal is an action: it is carried out (one step of the trial)
//!   and yields 0;
//! * IFLTE evaluates arguments 0 and 1 in order (their actions happen), then runs argument 2
//!   if the first value is ≤ the second and argument 3 otherwise (a NaN compares false),
//!   yielding the value of the argument it ran;
//! * a branch asks for its sensor's outcome and runs that argument (a larger outcome runs
//!   the last), yielding its value; a sequence runs its arguments in order, yielding the
//!   last one's; an effect function first asks the world for its effect, then runs as a
//!   sequence; an operation applies the f32 machine's operation to its arguments' values;
//! * when the head's subtree has run to its end, execution restarts at the head, until the
//!   trial ends: after `max_steps` actions, when the world reports it is done, or after a
//!   pass from the head that performed no action (it would repeat for ever: readings and
//!   effects do not move anything).

use super::control::{ControlError, World};
use super::genome::{Node, Tree};
use super::primitives::{FunctionKind, PrimitiveSet, Representation};
use crate::machine::Value;

/// A world with readings and effects besides the sensors and actions of [`World`].
pub trait ValuedWorld: World {
    /// The value of terminal `terminal` if it is a reading (`None`: it is an action).
    fn read(&self, terminal: usize) -> Option<f32>;

    /// Carries out effect `effect` (effect function number `effect` of the set); an effect
    /// is not a step of the trial.
    fn effect(&mut self, effect: usize);
}

/// Checks that `tree` is a control program of `set` (valued or not).
pub fn check(tree: &Tree, set: &PrimitiveSet) -> Result<(), ControlError> {
    if set.representation != Representation::Control {
        return Err(ControlError::NotControl(set.representation.name()));
    }
    tree.check(set)?;
    Ok(())
}

struct Run<'a, W: ?Sized> {
    tree: &'a Tree,
    set: &'a PrimitiveSet,
    sensors: Vec<Option<usize>>,
    effects: Vec<Option<usize>>,
    world: &'a mut W,
    steps: usize,
    max_steps: usize,
}

/// What evaluating a subtree gave: go on?, its value, one past its last node.
type Eval = (bool, f32, usize);

impl<W: ValuedWorld + ?Sized> Run<'_, W> {
    fn args_from(&mut self, mut c: usize, n: usize) -> Eval {
        let mut value = 0.0;
        for _ in 0..n {
            let (go, v, next) = self.exec(c);
            if !go {
                return (false, v, next);
            }
            value = v;
            c = next;
        }
        (true, value, c)
    }

    fn exec(&mut self, i: usize) -> Eval {
        let (tree, set) = (self.tree, self.set);
        match tree.nodes[i] {
            Node::Term(t) => match self.world.read(t as usize) {
                Some(v) => (true, v, i + 1),
                None => {
                    self.world.act(t as usize, i);
                    self.steps += 1;
                    (self.steps < self.max_steps && !self.world.done(), 0.0, i + 1)
                }
            },
            Node::Const(_) | Node::Coef(_) => unreachable!("checked control tree"),
            Node::Func(f) => {
                let func = &set.functions[f as usize];
                let end = tree.subtree_end(i, set);
                match func.kind {
                    FunctionKind::Branch => {
                        let sensor = self.sensors[f as usize].expect("branch has a sensor");
                        let outcome = self.world.sense(sensor).min(func.arity - 1);
                        let mut c = i + 1;
                        for _ in 0..outcome {
                            c = tree.subtree_end(c, set);
                        }
                        let (go, v, _) = self.exec(c);
                        (go, v, end)
                    }
                    FunctionKind::Seq => self.args_from(i + 1, func.arity),
                    FunctionKind::Effect => {
                        let effect = self.effects[f as usize].expect("effect function");
                        self.world.effect(effect);
                        self.args_from(i + 1, func.arity)
                    }
                    FunctionKind::IfLte => {
                        let (go, a, c) = self.exec(i + 1);
                        if !go {
                            return (false, a, end);
                        }
                        let (go, b, c) = self.exec(c);
                        if !go {
                            return (false, b, end);
                        }
                        let c = if a <= b { c } else { tree.subtree_end(c, set) };
                        let (go, v, _) = self.exec(c);
                        (go, v, end)
                    }
                    FunctionKind::Op(op) => {
                        let (go, a, c) = self.exec(i + 1);
                        if !go || op.is_unary() {
                            return (go, f32::apply(op, a, 0.0), end);
                        }
                        let (go, b, _) = self.exec(c);
                        (go, f32::apply(op, a, b), end)
                    }
                }
            }
        }
    }
}

/// Runs one trial with the reference interpreter; returns the number of actions performed.
pub fn run_trial<W: ValuedWorld + ?Sized>(
    tree: &Tree,
    set: &PrimitiveSet,
    world: &mut W,
    max_steps: usize,
) -> Result<usize, ControlError> {
    check(tree, set)?;
    if max_steps == 0 || world.done() {
        return Ok(0);
    }
    let mut run = Run {
        tree,
        set,
        sensors: (0..set.functions.len()).map(|f| set.sensor_of(f)).collect(),
        effects: (0..set.functions.len()).map(|f| set.effect_of(f)).collect(),
        world,
        steps: 0,
        max_steps,
    };
    loop {
        let before = run.steps;
        let (go, _, _) = run.exec(0);
        if !go || run.steps == before {
            return Ok(run.steps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::isa::Op;
    use crate::tree::primitives::Function;

    /// A counter world: `x` is a reading, `inc` adds one, `dec` subtracts one, `snap`
    /// (effect 0) copies `x` into the reading `seen`; done at `x == 5`.
    #[derive(Default)]
    struct Counter {
        x: i32,
        seen: i32,
        log: Vec<usize>,
    }

    impl World for Counter {
        fn sense(&self, _: usize) -> usize {
            usize::from(self.x > 2)
        }
        fn act(&mut self, action: usize, _: usize) {
            self.log.push(action);
            self.x += if action == 0 { 1 } else { -1 };
        }
        fn done(&self) -> bool {
            self.x == 5
        }
    }

    impl ValuedWorld for Counter {
        fn read(&self, terminal: usize) -> Option<f32> {
            match terminal {
                2 => Some(self.x as f32),
                3 => Some(self.seen as f32),
                _ => None,
            }
        }
        fn effect(&mut self, _: usize) {
            self.seen = self.x;
        }
    }

    fn set() -> PrimitiveSet {
        let f = |name: &str, arity, kind| Function { name: name.into(), arity, kind };
        PrimitiveSet {
            representation: Representation::Control,
            functions: vec![
                f("iflte", 4, FunctionKind::IfLte),
                f("prog2", 2, FunctionKind::Seq),
                f("snap", 1, FunctionKind::Effect),
                f("big", 2, FunctionKind::Branch),
                f("add", 2, FunctionKind::Op(Op::Add)),
            ],
            terminals: vec!["inc".into(), "dec".into(), "x".into(), "seen".into()],
            constants: Vec::new(),
            head: Vec::new(),
        }
    }

    fn parse(s: &PrimitiveSet, tokens: &str) -> Tree {
        let nodes = tokens
            .split_whitespace()
            .map(|t| match s.resolve(t).expect("known token") {
                crate::tree::primitives::HeadPrimitive::Function(f) => Node::Func(f),
                crate::tree::primitives::HeadPrimitive::Terminal(k) => Node::Term(k),
            })
            .collect();
        let t = Tree::new(nodes);
        t.check(s).expect("a tree");
        t
    }

    #[test]
    fn iflte_compares_values_and_runs_one_branch() {
        let s = set();
        s.validate().unwrap();
        assert!(s.is_valued());
        // x <= seen (0 <= 0): inc; the next pass compares 1 <= 0: dec; and so on.
        let t = parse(&s, "iflte x seen inc dec");
        let mut w = Counter::default();
        assert_eq!(run_trial(&t, &s, &mut w, 6).unwrap(), 6);
        assert_eq!(w.log, vec![0, 1, 0, 1, 0, 1]);
    }

    #[test]
    fn arguments_of_iflte_act_before_the_comparison() {
        let s = set();
        // Before: x = 0; the second argument increments, snaps, then reads seen = 1:
        // 0 <= 1, so inc again. Two actions per pass until done at x = 5 (odd step 5 wins).
        let t = parse(&s, "iflte x prog2 inc snap seen inc dec");
        let mut w = Counter::default();
        let steps = run_trial(&t, &s, &mut w, 100).unwrap();
        assert_eq!(w.x, 5);
        assert_eq!(steps, 5);
        assert_eq!(w.log, vec![0, 0, 0, 0, 0]);
    }

    #[test]
    fn a_pass_without_actions_ends_the_trial() {
        let s = set();
        let t = parse(&s, "add x seen");
        let mut w = Counter::default();
        assert_eq!(run_trial(&t, &s, &mut w, 100).unwrap(), 0);
        // A branch that reaches an action only when x > 2 stops once it does not.
        let t = parse(&s, "big x dec");
        let mut w = Counter { x: 4, ..Counter::default() };
        assert_eq!(run_trial(&t, &s, &mut w, 100).unwrap(), 2);
        assert_eq!(w.x, 2);
    }

    #[test]
    fn arithmetic_values_feed_comparisons() {
        let s = set();
        // x + x <= seen: only at x = 0; afterwards dec drives x negative, 2x stays <= 0.
        let t = parse(&s, "iflte add x x seen dec inc");
        let mut w = Counter::default();
        run_trial(&t, &s, &mut w, 4).unwrap();
        assert_eq!(w.log, vec![1, 1, 1, 1]);
    }

    #[test]
    fn plain_interpreter_and_jit_seam_refuse_valued_sets() {
        let s = set();
        let t = parse(&s, "iflte x seen inc dec");
        let e = crate::tree::control::check(&t, &s).unwrap_err();
        assert!(e.to_string().contains("'iflte'"), "{e}");
        let mut bad = set();
        bad.functions[0].arity = 3;
        assert_eq!(bad.validate().unwrap_err().field, "functions[0].arity");
    }
}
