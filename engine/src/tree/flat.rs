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
    /// A sequence: never visited by a step (every pointer into the table skips sequences
    /// to the first node they run), kept so that node `i` of the tree is entry `i`.
    Seq,
}

/// A control program as a table-driven state machine.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FlatControl {
    ops: Vec<Op>,
    /// The children of every function node, in argument order, each already past the
    /// sequences it starts with.
    children: Vec<u32>,
    /// `(action, node)` of action number `k + 1`.
    actions: Vec<(usize, usize)>,
    /// The first node to run after action number `k` (`k = 0`: the start), past sequences.
    succ: Vec<u32>,
}

impl FlatControl {
    pub fn new(tree: &Tree, set: &PrimitiveSet) -> Result<FlatControl, ControlError> {
        control::check(tree, set)?;
        let n = tree.len();
        let arity = |i: usize| tree.nodes[i].arity(set);
        // Backwards over the prefix order, a stack of the subtrees seen so far gives every
        // node its children (the first child is on top) in one linear pass, and `first[i]`,
        // the first non-sequence node that running the subtree at `i` reaches (a sequence
        // runs its first child, the next node, first).
        let mut children = vec![0u32; n - 1];
        let mut offset = vec![0u32; n];
        let mut first = vec![0u32; n];
        let mut open: Vec<u32> = Vec::new();
        let mut free = n - 1;
        for i in (0..n).rev() {
            let a = arity(i);
            free -= a;
            offset[i] = free as u32;
            for slot in &mut children[free..free + a] {
                *slot = open.pop().expect("checked tree");
            }
            open.push(i as u32);
            let is_seq = matches!(tree.nodes[i], Node::Func(g)
                if set.functions[g as usize].kind != FunctionKind::Branch);
            first[i] = if is_seq { first[i + 1] } else { i as u32 };
        }
        // Forwards (parents before children), every node's continuation: what runs after
        // its subtree (the head again after the head's).
        let mut cont = vec![0u32; n];
        let mut ops = vec![Op::Seq; n];
        let mut actions = Vec::new();
        let mut succ = vec![first[0]];
        for i in 0..n {
            let kids = offset[i] as usize..offset[i] as usize + arity(i);
            match tree.nodes[i] {
                Node::Term(a) => {
                    actions.push((a as usize, i));
                    succ.push(first[cont[i] as usize]);
                    ops[i] = Op::Act(actions.len() as u32);
                }
                Node::Const(_) | Node::Coef(_) => unreachable!("checked control tree"),
                Node::Func(g) => match set.functions[g as usize].kind {
                    FunctionKind::Branch => {
                        let sensor = set.sensor_of(g as usize).expect("branch has a sensor");
                        ops[i] = Op::Branch(sensor as u32, kids.len() as u32, kids.start as u32);
                        for &c in &children[kids] {
                            cont[c as usize] = cont[i];
                        }
                    }
                    _ => {
                        for k in kids.clone() {
                            let next = if k + 1 < kids.end { children[k + 1] } else { cont[i] };
                            cont[children[k] as usize] = next;
                        }
                    }
                },
            }
        }
        for c in &mut children {
            *c = first[*c as usize];
        }
        Ok(FlatControl { ops, children, actions, succ })
    }

    /// Runs from `state` (`0`: the start, else the number of the last action) to the next
    /// action and returns its number; `sense(s)` is sensor `s`'s outcome now.
    #[inline]
    pub fn step(&self, state: u32, mut sense: impl FnMut(usize) -> usize) -> u32 {
        let mut n = self.succ[state as usize] as usize;
        loop {
            match self.ops[n] {
                Op::Act(k) => return k,
                Op::Branch(sensor, arity, off) => {
                    let o = sense(sensor as usize).min(arity as usize - 1);
                    n = self.children[off as usize + o] as usize;
                }
                Op::Seq => unreachable!("pointers skip sequences"),
            }
        }
    }

    /// The node a step from `state` starts at (`0`: the start, else the number of the last
    /// action); a row of [`FlatControl::fill_table`].
    #[inline]
    pub fn entry(&self, state: u32) -> u32 {
        self.succ[state as usize]
    }

    /// Every step of the program at once, for a world of `m` joint sensor situations in
    /// which sensor `s` shows `outcomes[s][j]` in situation `j`: entry `node * m + j` of
    /// `table` (grown as needed) becomes `pack(k)`, `k` the number of the action that a
    /// step starting at `node` takes in situation `j`, for every branch node (the rows of
    /// other nodes are left as they were but for their first entry: a step that starts at
    /// an action node, [`FlatControl::entry`], takes that action in every situation).
    /// Linear in the tree times `m`: children before parents, so a branch's row takes,
    /// situation by situation, the row of the child its outcome runs. A caller that steps a
    /// program many times in few situations trades the walks' unpredictable jumps for one
    /// load.
    pub fn fill_table(
        &self,
        m: usize,
        outcomes: &[&[u8]],
        pack: impl Fn(u32) -> u32,
        table: &mut Vec<u32>,
    ) {
        let n = self.ops.len();
        if table.len() < n * m {
            table.resize(n * m, 0);
        }
        for i in (0..n).rev() {
            let (head, tail) = table.split_at_mut((i + 1) * m);
            let row = &mut head[i * m..];
            match self.ops[i] {
                Op::Act(k) => row[0] = pack(k),
                Op::Branch(sensor, arity, off) => {
                    // Where each outcome's child row starts in `tail`, and a mask that keeps
                    // the situation for a branch child and drops it for an action child
                    // (whose one entry holds for every situation).
                    let kids = &self.children[off as usize..(off + arity) as usize];
                    let (mut small, mut large) = ([(0, 0); 8], Vec::new());
                    let from: &mut [(usize, usize)] = if kids.len() <= small.len() {
                        &mut small[..kids.len()]
                    } else {
                        large.resize(kids.len(), (0, 0));
                        &mut large
                    };
                    for (f, &c) in from.iter_mut().zip(kids) {
                        let keep = matches!(self.ops[c as usize], Op::Branch(..));
                        *f = ((c as usize - i - 1) * m, if keep { usize::MAX } else { 0 });
                    }
                    let last = from.len() - 1;
                    for (j, (r, &o)) in
                        row.iter_mut().zip(&outcomes[sensor as usize][..m]).enumerate()
                    {
                        let (base, mask) = from[usize::from(o).min(last)];
                        *r = tail[base + (j & mask)];
                    }
                }
                Op::Seq => {}
            }
        }
    }

    /// Whether `node` is a branch (its row of [`FlatControl::fill_table`] depends on the
    /// situation; an action node's is its first entry).
    #[inline]
    pub fn is_branch(&self, node: u32) -> bool {
        matches!(self.ops[node as usize], Op::Branch(..))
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

    #[test]
    fn filled_table_is_every_step() {
        // Two sensors of 3 and 4 outcomes (beyond every arity: the last argument runs).
        let set = PrimitiveSet::box_pushing();
        let m = 12;
        let outcomes: [Vec<u8>; 3] = [
            (0..m).map(|j| (j / 6) as u8).collect(),
            (0..m).map(|j| (j % 6 + 1) as u8).collect(),
            (0..m).map(|j| (j * 7 % 9) as u8).collect(),
        ];
        let views: Vec<&[u8]> = outcomes.iter().map(|o| o.as_slice()).collect();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let mut table = Vec::new();
        for t in ramped_half_and_half(&set, &Limits::default(), 100, 1, 7, &mut rng) {
            let f = FlatControl::new(&t, &set).unwrap();
            f.fill_table(m, &views, |k| k * 10, &mut table);
            for state in 0..=f.actions() as u32 {
                for j in 0..m {
                    let want = f.step(state, |s| usize::from(outcomes[s][j]));
                    let row = f.entry(state) as usize * m;
                    let got = if f.is_branch(f.entry(state)) { table[row + j] } else { table[row] };
                    assert_eq!(got, want * 10, "{}", t.to_sexpr(&set));
                }
            }
        }
    }
}
