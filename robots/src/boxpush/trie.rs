//! One start's trajectories, shared by every program of a generation.
//!
//! The ideal simulator is deterministic, so the world after a sequence of actions from a
//! given start is a function of that sequence alone. Every member of a generation runs from
//! the same 100 starts, and members descend from few ancestors, so most of them repeat
//! action sequences others have already simulated. A [`TrialTrie`] keeps, for one start,
//! every world state reached so far, keyed by the action sequence (a trie with one child per
//! action); a program runs against it through [`TrieWalk`], a control-program [`World`]
//! that simulates a move only when no program took it from that state before, or, with its
//! transitions memoised, through [`run_block`], which runs one program from a block of
//! starts at once. What a program senses, when its trial ends and how far the box ends from
//! the goal are exactly what the plain simulator gives (the same code computed the stored
//! states), so fitness and logs do not change; only the repeated simulation goes.

use evojit_engine::tree::control::World;
use evojit_sim::boxpush::{IdealParams, IdealSim, IdealState, Scene};

use super::config::GpSection;
use super::gp::{IDEAL_ACTIONS, IdealWorld};
use super::memo::{Transitions, situation};

/// What a program may ask of a state (the three sensors' outcomes, their situation number
/// and whether the trial is over there) and the states after each action: 16 bytes, one
/// load per step of a walk.
#[derive(Clone, Copy, Debug)]
struct Node {
    sensors: [u8; 3],
    /// The situation number (`memo::situation`), plus 128 when the trial is over here.
    tag: u8,
    kids: [u32; 3],
}

impl Node {
    #[inline]
    fn done(&self) -> bool {
        self.tag >= 128
    }
    #[inline]
    fn situation(&self) -> usize {
        usize::from(self.tag & 127)
    }
}

/// The states reached from one start (see the module doc). Node 0 is the start; a child
/// index of 0 means "not simulated yet" (the start is nobody's child).
pub struct TrialTrie {
    world: IdealWorld,
    /// The parameters `world` was built from.
    params: IdealParams,
    nodes: Vec<Node>,
    states: Vec<IdealState>,
}

impl TrialTrie {
    /// The trie of `start`, holding the start only.
    pub fn new(section: &GpSection, start: Scene) -> TrialTrie {
        let world = IdealWorld {
            sim: IdealSim::new(&section.world, start),
            idle_limit: section.idle_limit,
        };
        let mut t = TrialTrie {
            world,
            params: section.world.clone(),
            nodes: Vec::new(),
            states: Vec::new(),
        };
        t.push();
        t
    }

    /// Records the world's current state as a new node; returns its index.
    fn push(&mut self) -> u32 {
        let w = &self.world;
        let sensors = [w.sense(0) as u8, w.sense(1) as u8, w.sense(2) as u8];
        let tag = situation(sensors) as u8 | if w.done() { 128 } else { 0 };
        self.nodes.push(Node { sensors, tag, kids: [0; 3] });
        self.states.push(w.sim.state());
        (self.nodes.len() - 1) as u32
    }

    /// The node after `action` from `node`, simulated if it is new.
    #[inline]
    fn child(&mut self, node: u32, action: usize) -> u32 {
        let k = self.nodes[node as usize].kids[action];
        if k != 0 { k } else { self.grow(node, action) }
    }

    /// Simulates `action` from `node` and records the new state as its child.
    #[inline(never)]
    fn grow(&mut self, node: u32, action: usize) -> u32 {
        self.world.sim.set_state(self.states[node as usize]);
        self.world.sim.act(IDEAL_ACTIONS[action]);
        let k = self.push();
        self.nodes[node as usize].kids[action] = k;
        k
    }

    /// The trie of another start of the same world, reusing the allocations (a
    /// generation's tries hold 10^5-10^6 states: allocating them afresh every generation
    /// cost more system time in page faults than the trials' user time saved).
    /// A trie built for another world is rebuilt.
    pub fn restart(&mut self, section: &GpSection, start: Scene) {
        self.nodes.clear();
        self.states.clear();
        if self.params != section.world || self.world.idle_limit != section.idle_limit {
            *self = TrialTrie::new(section, start);
            return;
        }
        self.world.sim.reset(start);
        self.push();
    }

    /// A program's walk from the start.
    pub fn walk(&mut self) -> TrieWalk<'_> {
        TrieWalk { trie: self, node: 0 }
    }

    /// Nodes (distinct states) so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: the start is a node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// (reached the goal, box-goal centre distance) at `node`.
    pub fn outcome(&mut self, node: u32) -> (bool, f64) {
        self.world.sim.set_state(self.states[node as usize]);
        (self.world.sim.reached(), self.world.sim.box_goal_distance())
    }
}

/// One trial in flight in [`run_block`].
#[derive(Clone, Copy)]
struct Lane {
    trie: usize,
    node: u32,
    state: u32,
    steps: usize,
}

/// One trial of a program from the start of each of `tries`, with the semantics of
/// `FlatControl::run_trial`: from state `start`, each step goes to the state and action
/// `program.next` gives. `ends[k]` becomes (actions taken, node where trial `k` ended).
///
/// The trials run interleaved, one step of each in turn: a step is a chain of dependent
/// loads (node → transition → child → node), and the chains of different trials are
/// independent, so the processor overlaps them instead of waiting on each in turn. Each
/// trie is walked by one trial only, and a program's transitions do not depend on the
/// order they are asked for, so the states and steps are those of the trials one after
/// another.
pub fn run_block(
    tries: &mut [TrialTrie],
    mut program: impl Transitions,
    start: u32,
    max_steps: usize,
    ends: &mut [(usize, u32)],
) {
    debug_assert_eq!(tries.len(), ends.len());
    let mut lanes: Vec<Lane> = Vec::with_capacity(tries.len());
    for (k, (t, end)) in tries.iter().zip(ends.iter_mut()).enumerate() {
        *end = (0, 0);
        if max_steps > 0 && !t.nodes[0].done() {
            lanes.push(Lane { trie: k, node: 0, state: start, steps: 0 });
        }
    }
    while !lanes.is_empty() {
        let mut i = 0;
        while i < lanes.len() {
            let l = &mut lanes[i];
            let t = &mut tries[l.trie];
            let here = t.nodes[l.node as usize];
            let (next, a) = program.next(l.state, here.sensors, here.situation());
            l.state = next;
            l.node = t.child(l.node, a);
            l.steps += 1;
            if l.steps >= max_steps || t.nodes[l.node as usize].done() {
                ends[l.trie] = (l.steps, l.node);
                lanes.swap_remove(i);
            } else {
                i += 1;
            }
        }
    }
}

/// A program's position in a [`TrialTrie`]: a [`World`] with the ideal world's sensors and
/// actions.
pub struct TrieWalk<'a> {
    trie: &'a mut TrialTrie,
    /// The node (world state) the walk is at.
    pub node: u32,
}

impl World for TrieWalk<'_> {
    #[inline]
    fn sense(&self, sensor: usize) -> usize {
        usize::from(self.trie.nodes[self.node as usize].sensors[sensor.min(2)])
    }
    #[inline]
    fn act(&mut self, action: usize, _node: usize) {
        self.node = self.trie.child(self.node, action);
    }
    #[inline]
    fn done(&self) -> bool {
        self.trie.nodes[self.node as usize].done()
    }
}
