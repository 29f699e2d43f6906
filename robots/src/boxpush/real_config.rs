//! The GP+RL experiment files (`aibo`, `hoap`): the GP stage (`[gp]`, as in `boxpush-gp`),
//! the real robot (`[robot]`: body, actions, cameras, starts), which real actions each action
//! node's Q-table may select (`[nodes]`, seed 001 Table 1 / seed 004 Table 2), the learning
//! (`[rl]`), the test situations (`[situations]`) and, for AIBO, the RL+RL baseline
//! (`[rlrl]`, seed 001 §2.4).

use evojit_engine::rl::RlParams;
use evojit_sim::boxpush::{RealParams, StartSpec, ViewSpec, check_length};
use serde::{Deserialize, Serialize};

use super::config::GpSection;
use crate::config_check::{within, within_because};

pub const AIBO_KEY: &str = "aibo";
pub const HOAP_KEY: &str = "hoap";

/// `[run]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealRun {
    pub seed: u64,
    /// Learning steps per log record (and checkpoint).
    pub chunk_steps: usize,
    /// `gprl`, `rlrl` (AIBO only): which methods learn and are tested.
    pub methods: Vec<String>,
}

/// `[robot]`: the real robot, where its trials start and when they end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    #[serde(flatten)]
    pub params: RealParams,
    pub start: StartSpec,
    /// Actions per episode at most.
    pub max_steps: usize,
    /// An episode also ends (failed) when the robot or the box is farther than this from
    /// the goal (seed 004: "until the robot protruded from the field").
    pub field_radius: f64,
    /// Names of the box bands, for tables (e.g. `["near", "middle", "far"]`).
    pub box_bands: Vec<String>,
    pub goal_bands: Vec<String>,
    /// When the task counts as done: absent, the box overlaps the goal area (seed 001); set,
    /// the robot's own recognition by its camera classes (seed 004 §3.1.2: goal marker "near
    /// center" and the box in one of the classes in front of the robot).
    #[serde(default)]
    pub success: Option<SuccessSection>,
}

/// `[robot.success]`: the camera classes (by name, e.g. `"proximate center"`) in which the
/// robot recognises that the task is complete; both must hold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessSection {
    pub box_classes: Vec<String>,
    pub goal_classes: Vec<String>,
}

/// `[nodes]`: the real actions each action node's Q-table selects from, the preferred one
/// first (it gets the biased initial value).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodesSection {
    pub move_forward: Vec<String>,
    pub turn_left: Vec<String>,
    pub turn_right: Vec<String>,
    /// Seed 004 Table 2 (*2): in the box's centre classes the preferred column of each node
    /// (in `move_forward, turn_left, turn_right` order) is this one instead.
    #[serde(default)]
    pub center_preferred: Option<[usize; 3]>,
    /// The biased initial value of the preferred action (seed 001: 0.0001; others 0).
    pub preferred_value: f64,
}

/// `[rl]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RlSection {
    #[serde(flatten)]
    pub params: RlParams,
    /// Exploration: ε-greedy with this ε while learning (tests are greedy) ...
    pub epsilon: f64,
    /// ... decaying linearly to this value over `learn_steps` (absent: constant `epsilon`).
    #[serde(default)]
    pub epsilon_end: Option<f64>,
    /// A failed episode (the step limit, or robot or box out of the field) backs its last
    /// pair up to 0 as a terminal state: without it, an action that keeps the state unchanged
    /// until the limit (the deviation rule repeats it) is never updated, so never unlearnt.
    #[serde(default)]
    pub fail_terminal: bool,
    /// Real learning steps (seed 001: ~4000 in ten hours; seed 004: ~1800 in six).
    pub learn_steps: usize,
    /// `learn_steps` counts state transitions (decisions under the deviation rule) rather
    /// than actions (seed 004 §5.1: "the step is the state transition because of the
    /// treatment of state-action deviation"). Off (the default): actions.
    #[serde(default)]
    pub count_transitions: bool,
}

/// `[situations]`: the test situations and the learning episodes' starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SituationsSection {
    pub count: usize,
    /// Random starts screened for hard ones.
    pub candidates: usize,
    /// Noisy runs of the initial program per candidate.
    pub screen_repeats: usize,
    /// A candidate is hard if the initial program's mean steps exceed this (failures count
    /// `max_steps`); the hardest are taken if fewer qualify.
    pub hard_steps: f64,
    /// ... and (if set) exceed the program's steps in the ideal simulator from the same start
    /// by more than this (an ideal failure counts `robot.max_steps`): seed 001 §2.4's
    /// situations are "difficult to complete at the beginning of Q-learning because of the
    /// gap between the simulation and the real robot", not merely long. Absent: steps only.
    #[serde(default)]
    pub hard_gap: Option<f64>,
    /// ... and it reaches the goal in at least this share of the screening runs (hard, not
    /// hopeless: the papers' situations were completed before learning).
    pub min_success: f64,
    /// Screen with both methods' initial policies (GP+RL's program with its initial tables,
    /// RL+RL's simulator-learnt table): a candidate is hard when it is hard, and reached,
    /// for each of them (seed 001 §2.4: "difficult to complete at the beginning of
    /// Q-learning", said of the situations, not of one method). Off (the default): the
    /// program alone.
    #[serde(default)]
    pub screen_both: bool,
    /// Greedy test runs per situation before/after learning.
    pub test_repeats: usize,
    /// Share of learning episodes that start from one of the situations (the rest start at
    /// random).
    pub situation_share: f64,
    /// Only starts where both box and goal are in view (seed 004 §4).
    #[serde(default)]
    pub both_visible: bool,
    /// The first this many situations start with the box in one of the straight classes
    /// (seed 004 §5.1: four of the six situations in the states added for the real robot);
    /// `straight_candidates` such starts are screened like the others.
    #[serde(default)]
    pub straight_situations: usize,
    #[serde(default)]
    pub straight_candidates: usize,
}

/// `[rlrl]`: Q-learning in the ideal simulator with distance bands (144 states), then on the
/// real robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RlRlSection {
    pub sim_steps: usize,
    pub sim_max_steps: usize,
    pub sim_epsilon: f64,
    /// The simulator stage also backs a failed episode's last pair up to 0 as terminal (as
    /// `rl.fail_terminal` does on the robot), so both stages learn under the same rule.
    #[serde(default)]
    pub sim_fail_terminal: bool,
    /// The simulator move of each real action (in `robot.actions` order): one of
    /// [`SIM_MOVES`], `"none"` for an action the simulator does not have (its column is not
    /// learnt there and starts on the robot at 0, as a GP+RL node's non-preferred actions).
    /// Absent: the signs of each action's mean arc (a turn that walks at least half a
    /// simulator step forward is a step and a turn).
    #[serde(default)]
    pub sim_moves: Option<Vec<String>>,
    pub box_view: ViewSpec,
    pub goal_view: ViewSpec,
}

/// The names `rlrl.sim_moves` allows: the ideal simulator's moves (seed 001 §2.2.2: ideal
/// actions, a turn on the spot), or `none`.
pub const SIM_MOVES: [&str; 7] =
    ["forward", "turn_left", "turn_right", "retreat", "retreat_left", "retreat_right", "none"];

/// An `aibo` or `hoap` experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealConfig {
    pub experiment: String,
    pub run: RealRun,
    pub gp: GpSection,
    pub robot: RobotSection,
    pub nodes: NodesSection,
    pub rl: RlSection,
    pub situations: SituationsSection,
    #[serde(default)]
    pub rlrl: Option<RlRlSection>,
}

/// The names of a camera's classes, in class order.
fn class_names(view: &ViewSpec, bands: &[String]) -> Vec<String> {
    let bands: Vec<&str> = bands.iter().map(String::as_str).collect();
    (0..view.classes()).map(|k| view.name(k, &bands)).collect()
}

impl RealConfig {
    /// `[robot.success]` as flags per box class and per goal class (validated names).
    pub fn success_classes(&self) -> Option<(Vec<bool>, Vec<bool>)> {
        let r = &self.robot;
        let sc = r.success.as_ref()?;
        let flags = |view: &ViewSpec, bands: &[String], names: &[String]| {
            class_names(view, bands).iter().map(|n| names.contains(n)).collect()
        };
        Some((
            flags(&r.params.box_view, &r.box_bands, &sc.box_classes),
            flags(&r.params.goal_view, &r.goal_bands, &sc.goal_classes),
        ))
    }

    pub fn validate(&self) -> Result<(), String> {
        self.gp.validate()?;
        let r = &self.robot;
        r.params.validate("robot")?;
        r.start.validate("robot.start")?;
        within("robot.max_steps", r.max_steps, 1, 10_000)?;
        check_length("robot", "field_radius", r.field_radius, false)?;
        // The robot must be able to touch the box, and reach the goal, inside the field.
        let b = &r.params.body;
        if b.robot_radius + b.box_radius >= r.field_radius {
            return Err(format!(
                "robot.body.robot_radius + box_radius = {}: must be below robot.field_radius = {}",
                b.robot_radius + b.box_radius,
                r.field_radius
            ));
        }
        if b.goal_radius >= r.field_radius {
            return Err(format!(
                "robot.body.goal_radius = {}: must be below robot.field_radius = {}",
                b.goal_radius, r.field_radius
            ));
        }
        let n = &self.nodes;
        for (name, list) in [
            ("move_forward", &n.move_forward),
            ("turn_left", &n.turn_left),
            ("turn_right", &n.turn_right),
        ] {
            if list.is_empty() {
                return Err(format!("nodes.{name}: at least one real action"));
            }
            for (k, a) in list.iter().enumerate() {
                if r.params.action(a).is_none() {
                    let names: Vec<&str> =
                        r.params.actions.iter().map(|a| a.name.as_str()).collect();
                    return Err(format!(
                        "nodes.{name}[{k}] = \"{a}\": not an action of robot.actions (allowed: {})",
                        names.join(", ")
                    ));
                }
            }
        }
        if let Some(c) = n.center_preferred {
            let lens = [n.move_forward.len(), n.turn_left.len(), n.turn_right.len()];
            if let Some(k) = (0..3).find(|&k| c[k] >= lens[k]) {
                return Err(format!(
                    "nodes.center_preferred[{k}] = {}: the node has {} actions",
                    c[k], lens[k]
                ));
            }
        }
        if !(n.preferred_value.is_finite()) {
            return Err(format!("nodes.preferred_value = {}: must be finite", n.preferred_value));
        }
        self.rl.params.validate("rl")?;
        within("rl.epsilon", self.rl.epsilon, 0.0, 1.0)?;
        if let Some(e) = self.rl.epsilon_end {
            within("rl.epsilon_end", e, 0.0, 1.0)?;
        }
        if let Some(sc) = &r.success {
            let p = &r.params;
            for (field, view, bands, names) in [
                ("box_classes", &p.box_view, &r.box_bands, &sc.box_classes),
                ("goal_classes", &p.goal_view, &r.goal_bands, &sc.goal_classes),
            ] {
                let all = class_names(view, bands);
                if names.is_empty() {
                    return Err(format!("robot.success.{field}: at least one class"));
                }
                for (k, n) in names.iter().enumerate() {
                    if !all.contains(n) {
                        return Err(format!(
                            "robot.success.{field}[{k}] = \"{n}\": not a class (allowed: {})",
                            all.join(", ")
                        ));
                    }
                }
            }
        }
        within("rl.learn_steps", self.rl.learn_steps, 1, 10_000_000)?;
        if self.run.chunk_steps == 0 {
            return Err("run.chunk_steps = 0: must be at least 1".into());
        }
        let s = &self.situations;
        for (name, v) in [
            ("count", s.count),
            ("candidates", s.candidates),
            ("screen_repeats", s.screen_repeats),
            ("test_repeats", s.test_repeats),
        ] {
            within(&format!("situations.{name}"), v, 1, 100_000)?;
        }
        // Each straight candidate is searched for among up to 10^4 random starts.
        within("situations.straight_candidates", s.straight_candidates, 0, 100_000)?;
        // Mean steps of a screening run lie in 0..=robot.max_steps (failures count
        // max_steps): a threshold outside it is "every candidate" or "none", NaN neither.
        within_because(
            "situations.hard_steps",
            s.hard_steps,
            0.0,
            r.max_steps as f64,
            "robot.max_steps",
        )?;
        if s.straight_situations > s.count {
            return Err(format!(
                "situations.straight_situations = {}: more than situations.count = {}",
                s.straight_situations, s.count
            ));
        }
        if s.straight_situations > 0 {
            if s.straight_candidates < s.straight_situations {
                return Err(format!(
                    "situations.straight_candidates = {}: must be at least situations.straight_situations = {}",
                    s.straight_candidates, s.straight_situations
                ));
            }
            if r.params.box_view.straight.is_none() {
                return Err(format!(
                    "situations.straight_situations = {}: robot.box_view has no straight classes",
                    s.straight_situations
                ));
            }
        }
        if s.count > s.candidates {
            return Err(format!(
                "situations.count = {}: more than situations.candidates = {}",
                s.count, s.candidates
            ));
        }
        // A gap of two step counts, each in 0..=robot.max_steps.
        let m = r.max_steps as f64;
        if let Some(g) = s.hard_gap {
            within_because("situations.hard_gap", g, -m, m, "± robot.max_steps")?;
        }
        within("situations.min_success", s.min_success, 0.0, 1.0)?;
        within("situations.situation_share", s.situation_share, 0.0, 1.0)?;
        if self.run.methods.is_empty() {
            return Err("run.methods: at least one of \"gprl\", \"rlrl\"".into());
        }
        for (k, m) in self.run.methods.iter().enumerate() {
            let ok = m == "gprl" || (m == "rlrl" && self.experiment == AIBO_KEY);
            if !ok {
                let allowed = if self.experiment == AIBO_KEY { "gprl, rlrl" } else { "gprl" };
                return Err(format!("run.methods[{k}] = \"{m}\": allowed: {allowed}"));
            }
        }
        if self.run.methods.iter().any(|m| m == "rlrl") {
            let Some(rl) = &self.rlrl else {
                return Err(
                    "rlrl: run.methods has \"rlrl\" but the file has no [rlrl] table".into()
                );
            };
            rl.box_view.validate("rlrl.box_view")?;
            rl.goal_view.validate("rlrl.goal_view")?;
            // As rl.learn_steps and gp.max_steps: what a run can do in minutes.
            within("rlrl.sim_steps", rl.sim_steps, 1, 10_000_000)?;
            within("rlrl.sim_max_steps", rl.sim_max_steps, 1, 100_000)?;
            within("rlrl.sim_epsilon", rl.sim_epsilon, 0.0, 1.0)?;
            if let Some(moves) = &rl.sim_moves {
                let n = r.params.actions.len();
                if moves.len() != n {
                    return Err(format!(
                        "rlrl.sim_moves: {} entries, robot.actions has {n} (one per action, in order)",
                        moves.len()
                    ));
                }
                for (k, m) in moves.iter().enumerate() {
                    if !SIM_MOVES.contains(&m.as_str()) {
                        return Err(format!(
                            "rlrl.sim_moves[{k}] = \"{m}\": allowed: {}",
                            SIM_MOVES.join(", ")
                        ));
                    }
                }
                if moves.iter().all(|m| m == "none") {
                    return Err("rlrl.sim_moves: at least one action the simulator has".into());
                }
            }
        }
        Ok(())
    }
}
