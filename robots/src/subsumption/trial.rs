//! One trial of a level-2 (or direct) program: the eye-hand world seen through level 0 and
//! level 1, scheduled by level 3, as a [`ValuedWorld`] for the engine's valued interpreter.
//!
//! Terminals, in set order: the readings (subsumption: `D_hand`, `D_obj`, `D_ho`; direct:
//! level 0's `W_hand`, `D_hand`, `W_obj`, `D_obj`, and with [`Rules::heading`] also
//! `W_grip`, `D_grip`), then `Scan`, then the eye's `MFe`, `MBe`, `MLe`, `MRe` and the
//! hand's `MFh`, `MBh`, `MLh`, `MRh`. Sensors: `IFV_hand` (0) and `IFV_obj` (1), outcome 0
//! (the first argument) when valid; with [`Rules::heading`] (subsumption) `IFL_ho` (2) and
//! `IFR_ho` (3), outcome 0 when the object lies more than half a turn (15°) to the left
//! (right) of the hand's heading as the eye assesses it. Effect 0: `Data_req`.
//!
//! Readings come from the last picture: the eye takes one at the start, on `Data_req`, during
//! `Scan` and when level 3 switches the object (the paper's "observation – action –
//! observation" rhythm: acting does not refresh what the eye saw).
//!
//! `Scan`: the eye takes a picture (one eye action), then turns on the spot by 30° (each
//! turn an eye action) taking a picture each time, until the hand and the object are both
//! valid or it has turned a full circle.

use evojit_engine::tree::World;
use evojit_engine::tree::valued::ValuedWorld;
use evojit_sim::eyehand::{Action, Colour, EyeHand, Lens, Map, Robot, TURN};
use evojit_sim::geometry::wrap_angle;
use evojit_sim::{DVec2, Pose};

use super::level0::Percept;
use super::level1::{Assessed, Assessor, Recall};
use super::level3::{Phase, Scheduler, full_scan};

/// A value standing for "unknown": farther than anything in the arena (cm).
pub const UNKNOWN_CM: f32 = 1000.0;

/// The rules of a trial that the experiment file chooses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rules {
    /// The eye may act this many times the hand's step limit (plus one full scan).
    pub eye_factor: usize,
    /// The hand's step limit, in multiples of its straight-line distance to the cylinder
    /// (then to the goal) as path length (§3.4.1: 2).
    pub limit: f64,
    /// Level 0 reports the gripper (the hand's front half), and level 2 gets `IFL_ho` and
    /// `IFR_ho` (direct: the readings `W_grip`, `D_grip`).
    pub heading: bool,
}

impl Default for Rules {
    /// The first build's rules: limit 2, eye 3 times the hand, no heading.
    fn default() -> Self {
        Rules { eye_factor: 3, limit: 2.0, heading: false }
    }
}

/// Which controller the program is the top of.
#[derive(Clone, Copy)]
pub enum Levels<'a> {
    /// Evolutionary subsumption: level 2 over level 1's assessments.
    Subsumption(&'a Assessor),
    /// The direct baseline: one program over level 0's outputs.
    Direct,
}

/// Readings before `Scan` among the terminals.
fn readings(levels: Levels, rules: Rules) -> usize {
    match levels {
        Levels::Subsumption(_) => 3,
        Levels::Direct if rules.heading => 6,
        Levels::Direct => 4,
    }
}

/// One recorded moment: eye pose, hand pose, cylinder position.
pub type Frame = (Pose, Pose, DVec2);

/// A trial in progress.
pub struct Trial<'a> {
    pub world: EyeHand,
    pub levels: Levels<'a>,
    pub rules: Rules,
    pub schedule: Scheduler,
    readings: usize,
    percept: Percept,
    assessed: Assessed,
    /// Hand-object distance the eye derives from level 1's two distances and the bearings
    /// (law of cosines), cm.
    d_ho: f32,
    /// Bearing of the object from the hand's heading the eye derives (radians, left
    /// positive; `None` unless the hand and the object are valid and `rules.heading`).
    a_ho: Option<f32>,
    /// What the last picture was taken of (eye, hand, cylinder, object looked for): a
    /// picture of an unchanged scene gives the same percept, so [`Trial::observe`] skips it.
    seen: Option<Seen>,
    lens: Lens,
    recall: Recall,
    pub track: Option<Vec<Frame>>,
}

/// The inputs of one picture and of levels 0 and 1 on it.
type Seen = (Pose, Pose, DVec2, Colour);

const EYE_ACTIONS: [Action; 4] = [Action::Forward, Action::Backward, Action::Left, Action::Right];

impl<'a> Trial<'a> {
    pub fn new(map: Map, levels: Levels<'a>, rules: Rules, stop_at_grip: bool) -> Trial<'a> {
        let world = EyeHand::new(map);
        let schedule = Scheduler::new(&world, rules.eye_factor, rules.limit, stop_at_grip);
        let mut t = Trial {
            lens: world.camera.lens(),
            recall: Recall::default(),
            world,
            levels,
            rules,
            schedule,
            readings: readings(levels, rules),
            percept: Percept::default(),
            assessed: Assessed::default(),
            d_ho: UNKNOWN_CM,
            a_ho: None,
            seen: None,
            track: None,
        };
        t.observe();
        t
    }

    /// Takes a picture: levels 0 and 1 on it. Level 0 and 1 are functions of the scene, so
    /// a picture of the scene the last one showed changes nothing and is skipped (programs
    /// often ask for pictures between which nothing moved, e.g. nested `Data_req`).
    pub fn observe(&mut self) {
        let w = &self.world;
        let scene = (w.eye, w.hand, w.cylinder_position(), self.schedule.object());
        if self.seen == Some(scene) {
            return;
        }
        self.seen = Some(scene);
        let blobs = self.world.blobs_with(&mut self.lens);
        self.percept = Percept::of_blobs(&blobs, self.schedule.object(), self.world.camera.pixels);
        if let Levels::Subsumption(a) = self.levels {
            self.assessed = a.assess_recalling(&self.percept, &mut self.recall);
            let s = &self.assessed;
            let angle = self.world.camera.pixel_angle() as f32;
            self.d_ho = if s.v_hand && s.v_obj {
                let dtheta = (self.percept.d_hand - self.percept.d_obj) * angle;
                let sq = s.dis_hand * s.dis_hand + s.dis_obj * s.dis_obj
                    - 2.0 * s.dis_hand * s.dis_obj * dtheta.cos();
                sq.max(0.0).sqrt()
            } else {
                UNKNOWN_CM
            };
            self.a_ho = match self.percept.facing() {
                Some(psi) if self.rules.heading && s.v_hand && s.v_obj => {
                    Some(bearing_from_hand(&self.percept, s, psi, angle))
                }
                _ => None,
            };
        }
    }

    /// The bearing of the object from the hand's heading as the eye assesses it (radians).
    pub fn a_ho(&self) -> Option<f32> {
        self.a_ho
    }

    fn valid(&self) -> [bool; 2] {
        match self.levels {
            Levels::Subsumption(_) => [self.assessed.v_hand, self.assessed.v_obj],
            Levels::Direct => [self.percept.b_hand, self.percept.b_obj],
        }
    }

    fn scan(&mut self) {
        self.schedule.eye_steps += 1;
        self.observe();
        for _ in 1..full_scan() {
            if self.valid() == [true, true] || self.schedule.eye_steps >= self.schedule.eye_budget {
                break;
            }
            self.world.turn(Robot::Eye, TURN);
            self.schedule.eye_steps += 1;
            self.observe();
        }
    }

    fn record(&mut self) {
        let frame = (self.world.eye, self.world.hand, self.world.cylinder_position());
        if let Some(t) = &mut self.track {
            t.push(frame);
        }
    }

    /// The final hand-cylinder distance (cm; 0 once gripped).
    pub fn distance_cm(&self) -> f64 {
        100.0 * self.world.hand_to_cylinder()
    }

    /// Distance (cm) from the cylinder to the edge of the goal area.
    pub fn goal_cm(&self) -> f64 {
        let d = self.world.cylinder_position().distance(self.world.goal);
        100.0 * (d - evojit_sim::eyehand::GOAL_AREA).max(0.0)
    }

    pub fn delivered(&self) -> bool {
        self.schedule.phase == Phase::Delivered
    }
}

/// Where the object lies seen from the hand, relative to its heading (radians, left
/// positive), from the eye's picture: the hand and the object at their bearings (`−D` ×
/// pixel angle) and assessed distances in the eye's frame, the hand facing `psi` from the
/// direction back to the eye ([`Percept::facing`]).
fn bearing_from_hand(p: &Percept, s: &Assessed, psi: f32, pixel_angle: f32) -> f32 {
    let at = |d: f32, offset: f32| {
        let b = -offset * pixel_angle;
        (d * b.cos(), d * b.sin(), b)
    };
    let (hx, hy, bh) = at(s.dis_hand, p.d_hand);
    let (ox, oy, _) = at(s.dis_obj, p.d_obj);
    let heading = bh + std::f32::consts::PI + psi;
    wrap_angle(f64::from((oy - hy).atan2(ox - hx) - heading)) as f32
}

impl World for Trial<'_> {
    fn sense(&self, sensor: usize) -> usize {
        let half = (TURN / 2.0) as f32;
        let yes = match sensor {
            0 | 1 => self.valid()[sensor],
            2 => self.a_ho.is_some_and(|a| a > half),
            _ => self.a_ho.is_some_and(|a| a < -half),
        };
        usize::from(!yes)
    }

    fn act(&mut self, action: usize, _node: usize) {
        let first = self.readings;
        if action == first {
            self.scan();
        } else {
            let k = action - first - 1;
            if k < 4 {
                self.world.act(Robot::Eye, EYE_ACTIONS[k]);
                self.schedule.eye_steps += 1;
            } else {
                self.world.act(Robot::Hand, EYE_ACTIONS[k - 4]);
                if self.schedule.after_hand_move(&mut self.world) {
                    self.observe();
                }
            }
        }
        self.record();
    }

    fn done(&self) -> bool {
        self.schedule.done()
    }
}

impl ValuedWorld for Trial<'_> {
    fn read(&self, terminal: usize) -> Option<f32> {
        if terminal >= self.readings {
            return None;
        }
        let p = &self.percept;
        Some(match self.levels {
            Levels::Subsumption(_) => {
                let s = &self.assessed;
                match terminal {
                    0 if s.v_hand => s.dis_hand,
                    1 if s.v_obj => s.dis_obj,
                    2 => self.d_ho,
                    _ => UNKNOWN_CM,
                }
            }
            Levels::Direct => [p.w_hand, p.d_hand, p.w_obj, p.d_obj, p.w_grip, p.d_grip][terminal],
        })
    }

    fn effect(&mut self, _effect: usize) {
        self.observe();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subsumption::level1::handwritten_model;
    use rand::SeedableRng;

    #[test]
    fn the_eye_tells_on_which_side_of_the_hand_the_object_lies() {
        let a = Assessor::new(&handwritten_model()).unwrap();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(21);
        let heading = Rules { heading: true, ..Rules::default() };
        let (mut known, mut clear, mut agree) = (0, 0, 0);
        for _ in 0..400 {
            let map = Map::random(&mut rng);
            let blind = Trial::new(map, Levels::Subsumption(&a), Rules::default(), true);
            assert_eq!(blind.a_ho(), None, "no bearing without the heading rule");
            let t = Trial::new(map, Levels::Subsumption(&a), heading, true);
            let Some(est) = t.a_ho() else { continue };
            known += 1;
            // IFL_ho / IFR_ho (sensors 2, 3) follow the estimate, outcome 0 = yes.
            let half = (TURN / 2.0) as f32;
            assert_eq!(t.sense(2) == 0, est > half);
            assert_eq!(t.sense(3) == 0, est < -half);
            let w = &t.world;
            let to = w.cylinder - w.hand.position();
            let truth = wrap_angle(to.y.atan2(to.x) - w.hand.theta);
            if truth.abs() > 0.8 && truth.abs() < 2.3 {
                clear += 1;
                agree += usize::from((f64::from(est) > 0.0) == (truth > 0.0));
            }
        }
        assert!(known > 20 && clear > 10, "{known} known, {clear} clearly to one side");
        assert!(agree * 10 >= clear * 9, "side right on {agree} of {clear}");
    }
}
