//! Valued control programs: control trees in which every node also yields a value, so that
//! a program can compare what it reads (Koza's IFLTE) and compute with it (seed 001 §3.4:
//! level 2 of evolutionary subsumption compares level 1's assessed distances).
//!
//! Semantics (the reference; no compiled form exists, the control JIT refuses such sets;
//! [`Prepared`] only precomputes where subtrees end):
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

/// A checked valued program with what every run needs precomputed: one past the end of
/// each node's subtree, and each function's sensor or effect number. A trial jumps over
/// subtrees (branches, IFLTE) on every pass, and a program is run on many maps, so this is
/// built once per program and shared by its trials ([`Prepared::run`]).
pub struct Prepared<'a> {
    tree: &'a Tree,
    set: &'a PrimitiveSet,
    ends: Vec<u32>,
    sensors: Vec<Option<usize>>,
    effects: Vec<Option<usize>>,
}

impl<'a> Prepared<'a> {
    /// Checks `tree` against `set` ([`check`]) and precomputes its subtree ends.
    pub fn new(tree: &'a Tree, set: &'a PrimitiveSet) -> Result<Prepared<'a>, ControlError> {
        check(tree, set)?;
        // Backwards: a function's subtree ends where its last argument's does.
        let n = tree.len();
        let mut ends = vec![0u32; n];
        let mut open: Vec<u32> = Vec::new();
        for i in (0..n).rev() {
            let arity = tree.nodes[i].arity(set);
            ends[i] = if arity == 0 {
                i as u32 + 1
            } else {
                let mut end = 0;
                for _ in 0..arity {
                    end = open.pop().expect("checked tree");
                }
                end
            };
            open.push(ends[i]);
        }
        Ok(Prepared {
            tree,
            set,
            ends,
            sensors: (0..set.functions.len()).map(|f| set.sensor_of(f)).collect(),
            effects: (0..set.functions.len()).map(|f| set.effect_of(f)).collect(),
        })
    }

    /// Runs one trial; returns the number of actions performed.
    pub fn run<W: ValuedWorld + ?Sized>(&self, world: &mut W, max_steps: usize) -> usize {
        if max_steps == 0 || world.done() {
            return 0;
        }
        let mut run = Run { p: self, world, steps: 0, max_steps };
        loop {
            let before = run.steps;
            let (go, _, _) = run.exec(0);
            if !go || run.steps == before {
                return run.steps;
            }
        }
    }
}

struct Run<'a, W: ?Sized> {
    p: &'a Prepared<'a>,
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
        let p = self.p;
        let end_of = |c: usize| p.ends[c] as usize;
        match p.tree.nodes[i] {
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
                let func = &p.set.functions[f as usize];
                let end = end_of(i);
                match func.kind {
                    FunctionKind::Branch => {
                        let sensor = p.sensors[f as usize].expect("branch has a sensor");
                        let outcome = self.world.sense(sensor).min(func.arity - 1);
                        let mut c = i + 1;
                        for _ in 0..outcome {
                            c = end_of(c);
                        }
                        let (go, v, _) = self.exec(c);
                        (go, v, end)
                    }
                    FunctionKind::Seq => self.args_from(i + 1, func.arity),
                    FunctionKind::Effect => {
                        let effect = p.effects[f as usize].expect("effect function");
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
                        let c = if a <= b { c } else { end_of(c) };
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
/// (Many trials of one program: [`Prepared`] once, then [`Prepared::run`].)
pub fn run_trial<W: ValuedWorld + ?Sized>(
    tree: &Tree,
    set: &PrimitiveSet,
    world: &mut W,
    max_steps: usize,
) -> Result<usize, ControlError> {
    Ok(Prepared::new(tree, set)?.run(world, max_steps))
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
    fn prepared_ends_are_the_subtree_ends() {
        let s = set();
        for text in ["iflte x prog2 inc snap seen inc dec", "big add x seen prog2 inc dec", "inc"] {
            let t = parse(&s, text);
            let p = Prepared::new(&t, &s).unwrap();
            let want: Vec<u32> = (0..t.len()).map(|i| t.subtree_end(i, &s) as u32).collect();
            assert_eq!(p.ends, want, "{text}");
        }
        // One preparation serves many trials, each the same as a fresh run.
        let t = parse(&s, "iflte x prog2 inc snap seen inc dec");
        let p = Prepared::new(&t, &s).unwrap();
        for x in [-3, 0, 2] {
            let (mut a, mut b) =
                (Counter { x, ..Counter::default() }, Counter { x, ..Counter::default() });
            assert_eq!(p.run(&mut a, 50), run_trial(&t, &s, &mut b, 50).unwrap());
            assert_eq!(a.log, b.log);
        }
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
