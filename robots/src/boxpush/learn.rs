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

/// What the GP program's sensors read on the real robot (seed 004 §3.3's translation):
/// sensor 0 is `if_box_ahead` (0 when the box is in the first band's centre sector), 1 and 2
/// the box's and the goal's coarse classes, straight left/right read as centre, bands dropped.
pub fn program_sense(robot: &RealRobot, sensor: usize) -> usize {
    match sensor {
        0 => usize::from(robot.box_seen() != Seen::In { band: 0, dir: Dir::Center }),
        1 => coarse(robot.box_seen()),
        _ => coarse(robot.goal_seen()),
    }
}

/// Number of the real state of a robot.
pub fn real_state(cfg: &RealConfig, r: &RealRobot) -> usize {
    let p = &cfg.robot.params;
    p.box_view.index(r.box_seen()) * p.goal_view.classes() + p.goal_view.index(r.goal_seen())
}

/// One step of a real episode as an observer of [`episode_observed`] sees it: what was
/// chosen, and the robot before it acts.
pub struct StepView<'r> {
    /// The action node (0 for the table driver) and its terminal (`move_forward`,
    /// `turn_left`, `turn_right`: 0, 1, 2; 0 for the table driver).
    pub node: usize,
    pub terminal: usize,
    pub table: usize,
    pub state: usize,
    pub column: usize,
    /// The real action (`robot.actions` index).
    pub action: usize,
    /// A decision: the node or the state changed (else the deviation rule repeats `column`).
    pub fresh: bool,
    pub robot: &'r RealRobot,
}

struct RealWorld<'a, 'b> {
    cfg: &'a RealConfig,
    driver: &'a Driver<'b>,
    robot: RealRobot,
    rng: &'a mut Xoshiro256PlusPlus,
    learner: &'a mut QLearner,
    /// `Some(ε)`: learning, exploring with ε; `None`: a greedy test.
    learn: Option<f64>,
    /// `[robot.success]` flags per box class and goal class (`None`: the box overlaps the goal).
    success: Option<&'a (Vec<bool>, Vec<bool>)>,
    pending: Option<(Pair, usize)>,
    ep: Episode,
    dq: &'a mut [u64; DQ_BINS],
    track: Vec<Scene>,
    observe: &'a mut dyn FnMut(&StepView),
}

fn is_lost(s: Seen) -> bool {
    matches!(s, Seen::Lost { .. })
}

impl RealWorld<'_, '_> {
    /// The task is done: by `[robot.success]`'s camera classes if given, else the box
    /// overlaps the goal.
    fn reached(&self) -> bool {
        match self.success {
            Some((boxes, goals)) => {
                let p = &self.cfg.robot.params;
                boxes[p.box_view.index(self.robot.box_seen())]
                    && goals[p.goal_view.index(self.robot.goal_seen())]
            }
            None => self.robot.reached(),
        }
    }
}

impl World for RealWorld<'_, '_> {
    fn sense(&self, sensor: usize) -> usize {
        program_sense(&self.robot, sensor)
    }

    fn act(&mut self, terminal: usize, node: usize) {
        let s = real_state(self.cfg, &self.robot);
        let t = self.driver.node_table[node];
        let repeated = matches!(self.pending, Some((p, n)) if n == node && p.state == s);
        let col = match self.pending {
            Some((p, _)) if repeated => p.action,
            prev => {
                if let Some((p, _)) = prev
                    && self.learn.is_some()
                {
                    self.dq[dq_bin(self.learner.update(p, 0.0, Some((t, s))))] += 1;
                }
                let col = match self.learn {
                    Some(eps) => epsilon_greedy(self.learner, t, s, eps, self.rng),
                    None => self.learner.best(t, s).0,
                };
                self.ep.transitions += 1;
                self.pending = Some((Pair { table: t, state: s, action: col }, node));
                col
            }
        };
        let action = self.driver.columns[t][col];
        (self.observe)(&StepView {
            node,
            terminal,
            table: t,
            state: s,
            column: col,
            action,
            fresh: !repeated,
            robot: &self.robot,
        });
        let (box_lost, goal_lost) =
            (is_lost(self.robot.box_seen()), is_lost(self.robot.goal_seen()));
        self.robot.act(action, self.rng);
        self.ep.steps += 1;
        self.track.push(self.robot.scene);
        self.ep.lost_box += usize::from(!box_lost && is_lost(self.robot.box_seen()));
        self.ep.lost_goal += usize::from(!goal_lost && is_lost(self.robot.goal_seen()));
        if self.reached() {
            self.ep.reached = true;
            if let Some((p, _)) = self.pending.take()
                && self.learn.is_some()
            {
                self.dq[dq_bin(self.learner.update(p, 1.0, None))] += 1;
            }
        }
    }

    fn done(&self) -> bool {
        self.ep.reached || off_field(self.cfg, &self.robot.scene)
    }
}

/// Robot or box farther from the goal than `robot.field_radius`: an episode ends there,
/// failed (seed 004 §4: "until the robot protruded from the field").
pub fn off_field(cfg: &RealConfig, sc: &Scene) -> bool {
    let r2 = cfg.robot.field_radius * cfg.robot.field_radius;
    sc.robot.minus(sc.goal).norm2() > r2 || sc.box_at.minus(sc.goal).norm2() > r2
}

/// One real episode from `scene`; learns with exploration ε if `learn` is `Some(ε)`, else
/// runs greedily. Returns what it did and the scene after every step (the start first).
pub fn episode(
    cfg: &RealConfig,
    driver: &Driver,
    learner: &mut QLearner,
    scene: Scene,
    rng: &mut Xoshiro256PlusPlus,
    learn: Option<f64>,
    dq: &mut [u64; DQ_BINS],
) -> (Episode, Vec<Scene>) {
    let (ep, track, _) = episode_observed(cfg, driver, learner, scene, rng, learn, dq, &mut |_| {});
    (ep, track)
}

/// [`episode`], calling `observe` at every step before the robot acts, and returning the
/// robot as it ends too: the diagnoses (`examples/aibo_gap.rs`, `hoap_trace.rs`) replay the
/// experiment's own episodes through it.
#[allow(clippy::too_many_arguments)]
pub fn episode_observed(
    cfg: &RealConfig,
    driver: &Driver,
    learner: &mut QLearner,
    scene: Scene,
    rng: &mut Xoshiro256PlusPlus,
    learn: Option<f64>,
    dq: &mut [u64; DQ_BINS],
    observe: &mut dyn FnMut(&StepView),
) -> (Episode, Vec<Scene>, RealRobot) {
    let max = cfg.robot.max_steps;
    let success = cfg.success_classes();
    let mut w = RealWorld {
        cfg,
        driver,
        robot: RealRobot::new(&cfg.robot.params, scene),
        rng,
        learner,
        learn,
        success: success.as_ref(),
        pending: None,
        ep: Episode::default(),
        dq,
        track: vec![scene],
        observe,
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
    if !w.ep.reached
        && w.learn.is_some()
        && cfg.rl.fail_terminal
        && let Some((p, _)) = w.pending.take()
    {
        w.dq[dq_bin(w.learner.update(p, 0.0, None))] += 1;
    }
    w.learner.end_episode();
    (w.ep, w.track, w.robot)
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

/// The simulator move of each real action (`None`: the simulator does not have it):
/// `rlrl.sim_moves` by name, else [`ideal_move`].
pub fn sim_moves(cfg: &RealConfig, rl: &RlRlSection) -> Vec<Option<Move>> {
    let n = cfg.robot.params.actions.len();
    match &rl.sim_moves {
        None => (0..n).map(|a| Some(ideal_move(cfg, a))).collect(),
        Some(names) => names
            .iter()
            .map(|m| match m.as_str() {
                "forward" => Some(Move::FORWARD),
                "turn_left" => Some(Move::TURN_LEFT),
                "turn_right" => Some(Move::TURN_RIGHT),
                "retreat" => Some(Move::RETREAT),
                "retreat_left" => Some(Move::RETREAT_LEFT),
                "retreat_right" => Some(Move::RETREAT_RIGHT),
                _ => None,
            })
            .collect(),
    }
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
    // The simulator's table has a column per real action the simulator has.
    let all = sim_moves(cfg, rl);
    let real_of: Vec<usize> = (0..n_act).filter(|&a| all[a].is_some()).collect();
    let moves: Vec<Move> = all.into_iter().flatten().collect();
    let goals = rl.goal_view.classes();
    let states = rl.box_view.classes() * goals;
    let mut learner = QLearner::new(
        cfg.rl.params,
        vec![QTable::new(states, moves.len(), |_, a| {
            if real_of[a] == 0 { cfg.nodes.preferred_value } else { 0.0 }
        })],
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
        let mut reached = false;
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
                reached = true;
                break;
            }
        }
        if rl.sim_fail_terminal
            && !reached
            && let Some(p) = pending
        {
            learner.update(p, 0.0, None);
        }
    }
    let p = &cfg.robot.params;
    let rgoals = p.goal_view.classes();
    let sim_q = &learner.tables[0];
    let real = QTable::new(p.box_view.classes() * rgoals, n_act, |s, a| {
        let b = to_sim(&p.box_view, &rl.box_view, s / rgoals);
        let g = to_sim(&p.goal_view, &rl.goal_view, s % rgoals);
        real_of.iter().position(|&r| r == a).map_or(0.0, |col| sim_q.get(b * goals + g, col))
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

/// A start whose box is in one of the straight classes ("in front of a leg", seed 004
/// §5.1), both objects in view: a random start with the robot moved to a random spot
/// behind the box, at most band 0's distance and the straight lateral offset from it.
pub fn draw_straight_start(cfg: &RealConfig, rng: &mut Xoshiro256PlusPlus) -> Option<Scene> {
    let p = &cfg.robot.params;
    let st = p.box_view.straight.as_ref()?;
    let reach = p.box_view.bands.get(st.band).copied().unwrap_or(1.0);
    let touch = p.body.robot_radius + p.body.box_radius;
    for _ in 0..10_000 {
        let mut s = cfg.robot.start.draw(rng);
        // Validated files keep `touch` far below 100 m, where `+ 1e-3` is not lost; the
        // check keeps an empty range (which `random_range` panics on) from ever being drawn.
        let far = reach.max(touch + 1e-3);
        let ahead = if touch < far { rng.random_range(touch..far) } else { touch };
        let left = rng.random_range(-st.lateral..st.lateral);
        s.robot = s.box_at.minus(s.heading.scale(ahead)).minus(s.heading.left().scale(left));
        let r = RealRobot::new(p, s);
        if matches!(r.box_seen(), Seen::Straight { .. }) && !is_lost(r.goal_seen()) {
            return Some(s);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use evojit_sim::boxpush::V2;
    use rand::SeedableRng;

    use super::super::real_config::SuccessSection;
    use super::*;

    fn hoap() -> RealConfig {
        toml::from_str(include_str!("../../experiments/hoap-gprl.toml")).unwrap()
    }

    #[test]
    fn turn_and_sidestep_keep_a_centred_box_in_its_state_a_plain_turn_does_not() {
        // Seed 004 §3.3: with the box in a centre state, "when the robot takes an action of
        // the combination of turn and sidestep ..., then the next state remains to be the
        // same"; turns drift backward, so a plain turn leaves the box off centre.
        let mut c = hoap();
        for a in &mut c.robot.params.actions {
            (a.forward_sd, a.lateral_sd, a.turn_sd_deg) = (0.0, 0.0, 0.0);
        }
        let p = &c.robot.params;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let start = Scene::along_x(V2::new(0.22, 0.0), 2.5);
        let centre = Seen::In { band: 0, dir: Dir::Center };
        for (combined, plain) in
            [("left_turn_right_sidestep", "left_turn"), ("right_turn_left_sidestep", "right_turn")]
        {
            let mut r = RealRobot::new(p, start);
            assert_eq!(r.box_seen(), centre);
            r.act(p.action(combined).unwrap(), &mut rng);
            assert_eq!(r.box_seen(), centre, "{combined}: {:?}", r.scene);
            let mut r = RealRobot::new(p, start);
            r.act(p.action(plain).unwrap(), &mut rng);
            assert_ne!(r.box_seen(), centre, "{plain}: {:?}", r.scene);
        }
    }

    #[test]
    fn straight_starts_put_the_box_in_front_of_a_leg() {
        let c = hoap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for _ in 0..50 {
            let s = draw_straight_start(&c, &mut rng).expect("a straight start");
            let r = RealRobot::new(&c.robot.params, s);
            assert!(matches!(r.box_seen(), Seen::Straight { .. }), "{s:?}");
            assert!(!is_lost(r.goal_seen()), "goal in view: {s:?}");
        }
    }

    #[test]
    fn straight_starts_of_a_body_too_big_to_validate_do_not_panic() {
        // Validation refuses it (robot.body.robot_radius <= 100 m); the sampler must still
        // not panic on the empty range `touch..touch + 1e-3` that 1e30 m gives.
        let mut c = hoap();
        c.robot.params.body.robot_radius = 1e30;
        assert!(c.validate().unwrap_err().contains("robot.body.robot_radius"));
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        assert_eq!(draw_straight_start(&c, &mut rng), None, "no straight start at 1e30 m");
    }

    #[test]
    fn success_by_camera_classes_ends_an_episode_where_the_robot_recognises_it() {
        let mut c = hoap();
        c.robot.success = Some(SuccessSection {
            box_classes: vec!["proximate center".into()],
            goal_classes: vec!["near center".into()],
        });
        c.validate().unwrap();
        let (boxes, goals) = c.success_classes().unwrap();
        assert_eq!((boxes.iter().filter(|&&b| b).count(), boxes.len()), (1, 17));
        assert_eq!((goals.iter().filter(|&&g| g).count(), goals.len()), (1, 14));
        // The box between the knees, the goal 1.58 m ahead, "near" below 0.6 m: pushed
        // forward until the goal marker is near (0.53 m), the box then short of the area.
        c.robot.params.goal_view.bands = vec![0.6, 1.2];
        let d = Driver::table(c.robot.params.actions.len());
        let mut l = QLearner::new(c.rl.params, initial_tables(&c, &d));
        let scene = Scene::along_x(V2::new(0.22, 0.0), 1.58);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        for p in &mut c.robot.params.actions {
            (p.forward_sd, p.lateral_sd, p.turn_sd_deg) = (0.0, 0.0, 0.0);
        }
        c.robot.params.body.slide_sd = 0.0;
        let (e, track) = episode(&c, &d, &mut l, scene, &mut rng, None, &mut [0; DQ_BINS]);
        assert!(e.reached, "{e:?}");
        let end = RealRobot::new(&c.robot.params, *track.last().unwrap());
        assert_eq!(c.robot.params.goal_view.index(end.goal_seen()), 1, "near center");
        assert!(!end.reached(), "recognised before the box overlaps the goal area");
        c.robot.success.as_mut().unwrap().goal_classes = vec!["near middle".into()];
        let err = c.validate().unwrap_err();
        assert!(err.contains("robot.success.goal_classes[0]") && err.contains("near center"));
    }

    #[test]
    fn rlrl_simulator_failures_are_terminal_only_if_asked() {
        let mut c: RealConfig =
            toml::from_str(include_str!("../../experiments/aibo-gprl.toml")).unwrap();
        let rl = c.rlrl.as_mut().unwrap();
        (rl.sim_steps, rl.sim_max_steps, rl.sim_fail_terminal) = (3000, 8, false);
        let run = |c: &RealConfig| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
            rlrl_sim_table(c, c.rlrl.as_ref().unwrap(), &mut rng).0
        };
        let plain = run(&c);
        assert_eq!(run(&c), plain, "the same stream, the same table");
        c.rlrl.as_mut().unwrap().sim_fail_terminal = true;
        assert_ne!(run(&c), plain, "8-step episodes mostly fail: their backups change the table");
    }

    #[test]
    fn rlrl_simulator_learns_only_the_moves_it_has() {
        // `rlrl.sim_moves`: the simulator's three ideal actions (001 §2.2.2); the retreats
        // are not learnt there and reach the robot at 0; without the field, every action
        // has its mean arc's move and every column is learnt.
        let mut c: RealConfig =
            toml::from_str(include_str!("../../experiments/aibo-gprl.toml")).unwrap();
        let rl = c.rlrl.as_mut().unwrap();
        (rl.sim_steps, rl.sim_max_steps) = (4000, 30);
        let names = ["forward", "none", "turn_left", "turn_right", "none", "none"];
        rl.sim_moves = Some(names.iter().map(|s| s.to_string()).collect());
        c.validate().unwrap();
        let run = |c: &RealConfig| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
            rlrl_sim_table(c, c.rlrl.as_ref().unwrap(), &mut rng).0
        };
        let t = run(&c);
        assert_eq!(run(&c), t, "the same stream, the same table");
        let col = |t: &QTable, a: usize| (0..t.states).map(|s| t.get(s, a)).collect::<Vec<_>>();
        for (a, name) in names.iter().enumerate() {
            let nonzero = col(&t, a).iter().filter(|v| **v != 0.0).count();
            if *name == "none" {
                assert_eq!(nonzero, 0, "action {a} is not in the simulator");
            } else {
                assert!(nonzero > 0, "action {a} ({name}) learnt");
            }
        }
        let mut arcs = c.clone();
        arcs.rlrl.as_mut().unwrap().sim_moves = None;
        let t = run(&arcs);
        assert!((0..6).all(|a| col(&t, a).iter().any(|v| *v != 0.0)), "every column learnt");
        let rl = c.rlrl.as_mut().unwrap();
        rl.sim_moves.as_mut().unwrap()[1] = "jump".into();
        let err = c.validate().unwrap_err();
        assert!(err.contains("rlrl.sim_moves[1]") && err.contains("retreat_left"), "{err}");
        c.rlrl.as_mut().unwrap().sim_moves.as_mut().unwrap().pop();
        assert!(c.validate().unwrap_err().contains("rlrl.sim_moves: 5 entries"));
    }

    #[test]
    fn a_failed_learning_episode_backs_its_last_pair_up_to_zero_only_if_asked() {
        let mut c = hoap();
        c.robot.max_steps = 3;
        let d = Driver::table(c.robot.params.actions.len());
        let scene = Scene::along_x(V2::new(0.22, 0.0), 2.5);
        let run = |fail_terminal| {
            let mut c = c.clone();
            c.rl.fail_terminal = fail_terminal;
            let mut l = QLearner::new(c.rl.params, initial_tables(&c, &d));
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            let mut dq = [0; DQ_BINS];
            let (e, _) = episode(&c, &d, &mut l, scene, &mut rng, Some(0.0), &mut dq);
            assert!(!e.reached);
            (dq.iter().sum::<u64>(), l.tables[0].q.iter().sum::<f64>())
        };
        let ((n0, sum0), (n1, sum1)) = (run(false), run(true));
        assert_eq!(n1, n0 + 1, "one more backup: the last pair, as terminal");
        assert!(sum1 < sum0, "the terminal backup lowers the preferred value: {sum1} {sum0}");
    }
}
