//! The RL stage on the real robot (seed 001 §2.2.3, seed 004 §3.3) and the RL+RL baseline
//! (seed 001 §2.4).
//!
//! GP+RL: the evolved program runs on the real robot, its branches reading the real classes
//! translated to the simulator's (straight left/right read as centre; `if_box_ahead` is the
//! band-0 centre class, the box between the legs); every action node has a Q-table over the
//! real states (box class × goal class) whose columns are the node's selectable real actions.
//! The state-action deviation rule: while the executed node and the state stay the same the
//! chosen real action is repeated and nothing is updated; when either changes, the previous
//! pair is backed up toward `γ max Q(next node's table, new state)` and a new action is
//! chosen (ε-greedy while learning, greedy in tests). Reward 1 when the box reaches the goal.
//!
//! RL+RL: one table over the real states and all real actions, first learnt in the ideal
//! simulator with distance bands (Q-learning, same rule), copied to the real states (straight
//! classes from their side's class, bands clamped), then learnt on the real robot.

use evojit_engine::rl::{Pair, QLearner, QTable, epsilon_greedy};
use evojit_engine::tree::control::{self, World};
use evojit_engine::tree::{Node, PrimitiveSet, Tree};
use evojit_sim::boxpush::view::coarse;
use evojit_sim::boxpush::{Dir, IdealParams, IdealSim, Move, RealRobot, Scene, Seen, ViewSpec};
use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::real_config::{RealConfig, RlRlSection};

/// What one episode did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    pub steps: usize,
    pub reached: bool,
    /// Times the box (goal) went out of view.
    pub lost_box: usize,
    pub lost_goal: usize,
    /// Decisions taken: state changes under the deviation rule (seed 004 Table 4).
    pub transitions: usize,
}

/// Bins of log10 |ΔQ| for Fig. 6: `< 1e-6`, then decades up to `>= 0.1`.
pub const DQ_BINS: usize = 7;

pub fn dq_bin(dq: f64) -> usize {
    let a = dq.abs();
    if a < 1e-6 { 0 } else { ((a.log10() + 6.0).floor() as usize + 1).min(DQ_BINS - 1) }
}

/// How the real robot is driven: a program with per-node tables, or one table.
pub struct Driver<'a> {
    pub tree: Option<(&'a Tree, &'a PrimitiveSet)>,
    /// Table of each node (by node index); for the table driver, `[0]`.
    pub node_table: Vec<usize>,
    /// Real action of each column of each table.
    pub columns: Vec<Vec<usize>>,
}

impl<'a> Driver<'a> {
    /// GP+RL: one table per action node of `tree`, with `columns[terminal]` as its actions.
    pub fn gprl(tree: &'a Tree, set: &'a PrimitiveSet, by_terminal: &[Vec<usize>]) -> Driver<'a> {
        let mut node_table = vec![usize::MAX; tree.len()];
        let mut columns = Vec::new();
        for (i, n) in tree.nodes.iter().enumerate() {
            if let Node::Term(t) = *n {
                node_table[i] = columns.len();
                columns.push(by_terminal[t as usize].clone());
            }
        }
        Driver { tree: Some((tree, set)), node_table, columns }
    }

    /// RL+RL: one table over all `actions` real actions.
    pub fn table(actions: usize) -> Driver<'a> {
        Driver { tree: None, node_table: vec![0], columns: vec![(0..actions).collect()] }
    }

    /// The terminal of each table (GP+RL), for initial values.
    pub fn terminals(&self) -> Vec<usize> {
        match self.tree {
            Some((t, _)) => t
                .nodes
                .iter()
                .filter_map(|n| if let Node::Term(a) = *n { Some(a as usize) } else { None })
                .collect(),
            None => vec![0],
        }
    }
}

/// Number of the real state of a robot.
pub fn real_state(cfg: &RealConfig, r: &RealRobot) -> usize {
    let p = &cfg.robot.params;
    p.box_view.index(r.box_seen()) * p.goal_view.classes() + p.goal_view.index(r.goal_seen())
}

struct RealWorld<'a, 'b> {
    cfg: &'a RealConfig,
    driver: &'a Driver<'b>,
    robot: RealRobot,
    rng: &'a mut Xoshiro256PlusPlus,
    learner: &'a mut QLearner,
    learn: bool,
    pending: Option<(Pair, usize)>,
    ep: Episode,
    dq: &'a mut [u64; DQ_BINS],
    track: Vec<Scene>,
}

fn is_lost(s: Seen) -> bool {
    matches!(s, Seen::Lost { .. })
}

impl World for RealWorld<'_, '_> {
    fn sense(&self, sensor: usize) -> usize {
        match sensor {
            0 => usize::from(self.robot.box_seen() != Seen::In { band: 0, dir: Dir::Center }),
            1 => coarse(self.robot.box_seen()),
            _ => coarse(self.robot.goal_seen()),
        }
    }

    fn act(&mut self, _action: usize, node: usize) {
        let s = real_state(self.cfg, &self.robot);
        let t = self.driver.node_table[node];
        let col = match self.pending {
            Some((p, n)) if n == node && p.state == s => p.action,
            prev => {
                if let Some((p, _)) = prev
                    && self.learn
                {
                    self.dq[dq_bin(self.learner.update(p, 0.0, Some((t, s))))] += 1;
                }
                let col = if self.learn {
                    epsilon_greedy(self.learner, t, s, self.cfg.rl.epsilon, self.rng)
                } else {
                    self.learner.best(t, s).0
                };
                self.ep.transitions += 1;
                self.pending = Some((Pair { table: t, state: s, action: col }, node));
                col
            }
        };
        let (box_lost, goal_lost) =
            (is_lost(self.robot.box_seen()), is_lost(self.robot.goal_seen()));
        self.robot.act(self.driver.columns[t][col], self.rng);
        self.ep.steps += 1;
        self.track.push(self.robot.scene);
        self.ep.lost_box += usize::from(!box_lost && is_lost(self.robot.box_seen()));
        self.ep.lost_goal += usize::from(!goal_lost && is_lost(self.robot.goal_seen()));
        if self.robot.reached() {
            self.ep.reached = true;
            if let Some((p, _)) = self.pending.take()
                && self.learn
            {
                self.dq[dq_bin(self.learner.update(p, 1.0, None))] += 1;
            }
        }
    }

    fn done(&self) -> bool {
        let r2 = self.cfg.robot.field_radius * self.cfg.robot.field_radius;
        let sc = &self.robot.scene;
        self.robot.reached()
            || sc.robot.minus(sc.goal).norm2() > r2
            || sc.box_at.minus(sc.goal).norm2() > r2
    }
}

/// One real episode from `scene`; learns if `learn`. Returns what it did and the scene
/// after every step (the start first).
#[allow(clippy::too_many_arguments)]
pub fn episode(
    cfg: &RealConfig,
    driver: &Driver,
    learner: &mut QLearner,
    scene: Scene,
    rng: &mut Xoshiro256PlusPlus,
    learn: bool,
    dq: &mut [u64; DQ_BINS],
) -> (Episode, Vec<Scene>) {
    let max = cfg.robot.max_steps;
    let mut w = RealWorld {
        cfg,
        driver,
        robot: RealRobot::new(&cfg.robot.params, scene),
        rng,
        learner,
        learn,
        pending: None,
        ep: Episode::default(),
        dq,
        track: vec![scene],
    };
    match driver.tree {
        Some((tree, set)) => {
            let _ = control::run_trial(tree, set, &mut w, max);
        }
        None => {
            while w.ep.steps < max && !w.done() {
                w.act(0, 0);
            }
        }
    }
    w.learner.end_episode();
    (w.ep, w.track)
}

/// The initial tables of a driver: the preferred column of each table's node (or the
/// centre-preferred one in the box's centre classes) gets `preferred_value`.
pub fn initial_tables(cfg: &RealConfig, driver: &Driver) -> Vec<QTable> {
    let p = &cfg.robot.params;
    let goals = p.goal_view.classes();
    let states = p.box_view.classes() * goals;
    driver
        .terminals()
        .into_iter()
        .zip(&driver.columns)
        .map(|(term, cols)| {
            QTable::new(states, cols.len(), |s, a| {
                let center =
                    matches!(p.box_view.class(s / goals), Seen::In { dir: Dir::Center, .. });
                let pref = match cfg.nodes.center_preferred {
                    Some(c) if center && driver.tree.is_some() => c[term],
                    _ => 0,
                };
                if a == pref { cfg.nodes.preferred_value } else { 0.0 }
            })
        })
        .collect()
}

/// The ideal move closest to a real action (its mean arc's signs).
pub fn ideal_move(cfg: &RealConfig, a: usize) -> Move {
    let act = &cfg.robot.params.actions[a];
    let half = cfg.gp.world.step / 2.0;
    let advance = if act.forward.abs() >= half { act.forward.signum() } else { 0.0 };
    let turn = if act.turn_deg.abs() >= 1.0 { act.turn_deg.signum() } else { 0.0 };
    Move { advance, turn }
}

/// The sim class of a real class under the RL+RL simulator's view.
fn to_sim(real: &ViewSpec, sim: &ViewSpec, k: usize) -> usize {
    let last = sim.band_count() - 1;
    let seen = match real.class(k) {
        Seen::In { band, dir } => Seen::In { band: band.min(last), dir },
        Seen::Straight { left } => Seen::In {
            band: real.straight.as_ref().map_or(0, |s| s.band).min(last),
            dir: if left { Dir::Left } else { Dir::Right },
        },
        lost => lost,
    };
    sim.index(seen)
}

/// RL+RL's first stage: Q-learning in the ideal simulator over the banded sim states and
/// the real actions' ideal moves; then the table copied onto the real states.
pub fn rlrl_sim_table(
    cfg: &RealConfig,
    rl: &RlRlSection,
    rng: &mut Xoshiro256PlusPlus,
) -> (QTable, usize) {
    let mut world: IdealParams = cfg.gp.world.clone();
    world.box_view = rl.box_view.clone();
    world.goal_view = rl.goal_view.clone();
    let n_act = cfg.robot.params.actions.len();
    let moves: Vec<Move> = (0..n_act).map(|a| ideal_move(cfg, a)).collect();
    let goals = rl.goal_view.classes();
    let states = rl.box_view.classes() * goals;
    let mut learner = QLearner::new(
        cfg.rl.params,
        vec![QTable::new(
            states,
            n_act,
            |_, a| if a == 0 { cfg.nodes.preferred_value } else { 0.0 },
        )],
    );
    learner.params.lambda = 0.0;
    let state = |sim: &IdealSim| {
        rl.box_view.index(sim.box_seen()) * goals + rl.goal_view.index(sim.goal_seen())
    };
    let (mut steps, mut successes) = (0, 0);
    let mut sim = IdealSim::new(&world, cfg.robot.start.draw(rng));
    while steps < rl.sim_steps {
        sim.reset(cfg.robot.start.draw(rng));
        let mut pending: Option<Pair> = None;
        for _ in 0..rl.sim_max_steps {
            let s = state(&sim);
            let a = match pending {
                Some(p) if p.state == s => p.action,
                prev => {
                    if let Some(p) = prev {
                        learner.update(p, 0.0, Some((0, s)));
                    }
                    let a = epsilon_greedy(&learner, 0, s, rl.sim_epsilon, rng);
                    pending = Some(Pair { table: 0, state: s, action: a });
                    a
                }
            };
            sim.act(moves[a]);
            steps += 1;
            if sim.reached() {
                if let Some(p) = pending.take() {
                    learner.update(p, 1.0, None);
                }
                successes += 1;
                break;
            }
        }
    }
    let p = &cfg.robot.params;
    let rgoals = p.goal_view.classes();
    let sim_q = &learner.tables[0];
    let real = QTable::new(p.box_view.classes() * rgoals, n_act, |s, a| {
        let b = to_sim(&p.box_view, &rl.box_view, s / rgoals);
        let g = to_sim(&p.goal_view, &rl.goal_view, s % rgoals);
        sim_q.get(b * goals + g, a)
    });
    (real, successes)
}

/// A random real start (both objects in view if the file asks for it).
pub fn draw_start(cfg: &RealConfig, rng: &mut Xoshiro256PlusPlus) -> Scene {
    for _ in 0..1000 {
        let s = cfg.robot.start.draw(rng);
        if !cfg.situations.both_visible {
            return s;
        }
        let r = RealRobot::new(&cfg.robot.params, s);
        if !is_lost(r.box_seen()) && !is_lost(r.goal_seen()) {
            return s;
        }
    }
    cfg.robot.start.draw(rng)
}

/// A learning episode's start: one of the situations with probability `situation_share`.
pub fn learning_start(
    cfg: &RealConfig,
    situations: &[Scene],
    rng: &mut Xoshiro256PlusPlus,
) -> Scene {
    if !situations.is_empty() && rng.random::<f64>() < cfg.situations.situation_share {
        situations[rng.random_range(0..situations.len())]
    } else {
        draw_start(cfg, rng)
    }
}
