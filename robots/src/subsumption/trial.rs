//! One trial of a level-2 (or direct) program: the eye-hand world seen through level 0 and
//! level 1, scheduled by level 3, as a [`ValuedWorld`] for the engine's valued interpreter.
//!
//! Terminals, in set order: the readings (subsumption: `D_hand`, `D_obj`, `D_ho`; direct:
//! level 0's `W_hand`, `D_hand`, `W_obj`, `D_obj`), then `Scan`, then the eye's `MFe`,
//! `MBe`, `MLe`, `MRe` and the hand's `MFh`, `MBh`, `MLh`, `MRh`. Sensors: `IFV_hand` (0) and
//! `IFV_obj` (1), outcome 0 (the first argument) when valid. Effect 0: `Data_req`.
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
use evojit_sim::eyehand::{Action, EyeHand, Map, Robot, TURN};
use evojit_sim::{DVec2, Pose};

use super::level0::Percept;
use super::level1::{Assessed, Assessor};
use super::level3::{Phase, Scheduler, full_scan};

/// A value standing for "unknown": farther than anything in the arena (cm).
pub const UNKNOWN_CM: f32 = 1000.0;

/// Which controller the program is the top of.
#[derive(Clone, Copy)]
pub enum Levels<'a> {
    /// Evolutionary subsumption: level 2 over level 1's assessments.
    Subsumption(&'a Assessor),
    /// The direct baseline: one program over level 0's outputs.
    Direct,
}

impl Levels<'_> {
    /// Readings before `Scan` among the terminals.
    pub fn readings(&self) -> usize {
        match self {
            Levels::Subsumption(_) => 3,
            Levels::Direct => 4,
        }
    }
}

/// One recorded moment: eye pose, hand pose, cylinder position.
pub type Frame = (Pose, Pose, DVec2);

/// A trial in progress.
pub struct Trial<'a> {
    pub world: EyeHand,
    pub levels: Levels<'a>,
    pub schedule: Scheduler,
    percept: Percept,
    assessed: Assessed,
    /// Hand-object distance the eye derives from level 1's two distances and the bearings
    /// (law of cosines), cm.
    d_ho: f32,
    pub track: Option<Vec<Frame>>,
}

const EYE_ACTIONS: [Action; 4] = [Action::Forward, Action::Backward, Action::Left, Action::Right];

impl<'a> Trial<'a> {
    pub fn new(map: Map, levels: Levels<'a>, eye_factor: usize, stop_at_grip: bool) -> Trial<'a> {
        let world = EyeHand::new(map);
        let schedule = Scheduler::new(&world, eye_factor, stop_at_grip);
        let mut t = Trial {
            world,
            levels,
            schedule,
            percept: Percept::default(),
            assessed: Assessed::default(),
            d_ho: UNKNOWN_CM,
            track: None,
        };
        t.observe();
        t
    }

    /// Takes a picture: levels 0 and 1 on it.
    pub fn observe(&mut self) {
        let blobs = self.world.blobs();
        self.percept = Percept::of_blobs(&blobs, self.schedule.object(), self.world.camera.pixels);
        if let Levels::Subsumption(a) = self.levels {
            self.assessed = a.assess(&self.percept);
            let s = &self.assessed;
            self.d_ho = if s.v_hand && s.v_obj {
                let angle = self.world.camera.pixel_angle() as f32;
                let dtheta = (self.percept.d_hand - self.percept.d_obj) * angle;
                let sq = s.dis_hand * s.dis_hand + s.dis_obj * s.dis_obj
                    - 2.0 * s.dis_hand * s.dis_obj * dtheta.cos();
                sq.max(0.0).sqrt()
            } else {
                UNKNOWN_CM
            };
        }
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

    pub fn delivered(&self) -> bool {
        self.schedule.phase == Phase::Delivered
    }
}

impl World for Trial<'_> {
    fn sense(&self, sensor: usize) -> usize {
        usize::from(!self.valid()[sensor.min(1)])
    }

    fn act(&mut self, action: usize, _node: usize) {
        let first = self.levels.readings();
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
        if terminal >= self.levels.readings() {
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
            Levels::Direct => [p.w_hand, p.d_hand, p.w_obj, p.d_obj][terminal],
        })
    }

    fn effect(&mut self, _effect: usize) {
        self.observe();
    }
}
