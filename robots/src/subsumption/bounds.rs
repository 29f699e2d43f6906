//! Upper bounds of the task under given rules, to tell a hard world from a weak search:
//! an **oracle** hand that knows the true positions and steers straight at the cylinder
//! (then the goal), under the same step limits, grip and actions as a level-2 program; and
//! hand-written level-2 programs over the sensed terminals with the hand-written level 1.
//! `cargo run --release -p evojit-robots --example subsumption_bounds` prints their
//! success on fresh maps (docs/subsumption.md).

use evojit_engine::tree::{PrimitiveSet, World};
use evojit_sim::eyehand::{Map, TURN};
use evojit_sim::wrap_angle;
use rayon::prelude::*;

use super::level2::{self, Outcome};
use super::level3::Phase;
use super::trial::{Levels, Rules, Trial};

/// Hand-written level-2 programs: name, needs the heading rule, text.
pub const PROGRAMS: [(&str, bool, &str); 3] = [
    // Look; move the hand and look again; if D_ho did not shrink, turn right.
    ("hill-climber", false, "PROG2 Scan IFLTE D_ho PROG2 MFh Data_req D_ho MRh Scan"),
    // Look; when both are valid steer by the bearing, else scan.
    ("steer", true, "Data_req IFV_hand (IFV_obj (IFL_ho MLh (IFR_ho MRh MFh)) Scan) Scan"),
    // The same; when a scan does not find both, the eye backs off first.
    (
        "steer+back",
        true,
        "Data_req IFV_hand (IFV_obj (IFL_ho MLh (IFR_ho MRh MFh)) (PROG2 MBe Scan)) (PROG2 MBe Scan)",
    ),
];

/// The oracle on one map: each hand action turns towards the true target when it lies
/// more than half a turn off the heading, else goes forward; the eye never moves.
pub fn oracle(map: Map, rules: Rules) -> Outcome {
    // The set only fixes the terminal numbering (readings, Scan, eye, hand actions).
    let mut trial = Trial::new(map, Levels::Direct, rules, false);
    let first_hand = if rules.heading { 6 } else { 4 } + 5;
    for _ in 0..100_000 {
        if trial.done() {
            break;
        }
        let w = &trial.world;
        let target = if trial.schedule.phase == Phase::Reach { w.cylinder } else { w.goal };
        let to = target - w.hand.position();
        let b = wrap_angle(to.y.atan2(to.x) - w.hand.theta);
        let action = if b > TURN / 2.0 {
            2
        } else if b < -TURN / 2.0 {
            3
        } else {
            0
        };
        trial.act(first_hand + action, 0);
    }
    Outcome {
        distance_cm: trial.distance_cm(),
        delivered: trial.delivered(),
        goal_cm: trial.goal_cm(),
    }
}

/// Share of maps gripped and delivered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    pub gripped: f64,
    pub delivered: f64,
}

/// Measures `play` (one map → its whole-task outcome, and whether it gripped) on `maps`.
pub fn measure(maps: &[Map], play: impl Fn(Map) -> (bool, bool) + Sync) -> Bound {
    let (g, d) = maps
        .par_iter()
        .map(|&m| {
            let (g, d) = play(m);
            (usize::from(g), usize::from(d))
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    let n = maps.len().max(1) as f64;
    Bound { gripped: g as f64 / n, delivered: d as f64 / n }
}

/// The oracle's bound on `maps`.
pub fn oracle_bound(maps: &[Map], rules: Rules) -> Bound {
    measure(maps, |m| {
        let o = oracle(m, rules);
        (o.delivered || o.distance_cm == 0.0, o.delivered)
    })
}

/// A level-2 program's bound on `maps` (gripped: reached the cylinder in the reach phase).
pub fn program_bound(
    tree: &evojit_engine::tree::Tree,
    set: &PrimitiveSet,
    levels: Levels,
    maps: &[Map],
    rules: Rules,
) -> Bound {
    measure(maps, |m| {
        let reach = level2::run(tree, set, levels, m, rules, true);
        let whole = level2::run(tree, set, levels, m, rules, false);
        (reach.distance_cm == 0.0, whole.delivered)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subsumption::experiment::test_maps;
    use crate::subsumption::level1::{Assessor, handwritten_model};

    #[test]
    fn the_oracle_beats_steering_by_sight_which_beats_hill_climbing() {
        let maps = test_maps(11, 60);
        let rules = Rules { heading: true, ..Rules::default() };
        let model = handwritten_model();
        let a = Assessor::new(&model).unwrap();
        let l = Levels::Subsumption(&a);
        let oracle = oracle_bound(&maps, rules);
        let set = level2::subsumption_set(true);
        let bound = |k: usize| {
            let t = level2::parse(&set, PROGRAMS[k].2).unwrap();
            program_bound(&t, &set, l, &maps, rules)
        };
        let (climb, steer) = (bound(0), bound(1));
        assert!(oracle.delivered >= steer.delivered, "{oracle:?} vs {steer:?}");
        assert!(steer.gripped > climb.gripped, "steer {steer:?} vs hill-climbing {climb:?}");
        assert!(oracle.gripped > 0.5, "{oracle:?}");
    }
}
