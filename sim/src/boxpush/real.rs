//! The "real" robots (seed 001 §2.2.1 for AIBO, seed 004 §3.1 for HOAP-1): the same plane
//! as the ideal simulator, but every action is a noisy arc (a turn that also moves the robot
//! forward or back, a forward move that drifts), and the box interacts with the body:
//!
//! * a box in the *hold* zone (between the front legs, "near centre") is carried: it keeps
//!   its place in front of the robot while it walks forward, sliding sideways by a random
//!   amount per move, and turns with the robot, except that with probability
//!   `1 - hold_keep_turn` a turn leaves it behind;
//! * a box anywhere else that the body runs into is pushed out along the line between the
//!   centres (so a box hit off centre, e.g. in front of one leg, deviates to that side), plus
//!   a random slide along the contact tangent.
//!
//! The actions, their drifts and noise, the body and both cameras are parameters
//! ([`RealParams`]); the AIBO-like and HOAP-1-like robots are two parameter sets.

use rand::RngExt;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::geom::{MAX_LENGTH, Scene, check_length};
use super::view::{Camera, Dir, LostMemory, Seen, ViewSpec};

/// One real action: a mean arc and its noise (σ), per execution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealAction {
    pub name: String,
    /// Metres along the heading (negative: backwards).
    pub forward: f64,
    pub forward_sd: f64,
    /// Metres to the left (a sidestep; negative: right).
    pub lateral: f64,
    pub lateral_sd: f64,
    /// Degrees, positive to the left.
    pub turn_deg: f64,
    pub turn_sd_deg: f64,
}

/// The body and the box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealBody {
    /// Collision radius of the body.
    pub robot_radius: f64,
    pub box_radius: f64,
    pub goal_radius: f64,
    /// The hold zone: the box centre at most this far beyond touching distance ...
    pub hold_reach: f64,
    /// ... and at most this far to the side of the robot's axis (half the leg gap).
    pub hold_half_width: f64,
    /// Probability that a held box stays held through a turn.
    pub hold_keep_turn: f64,
    /// σ of the sideways slide of a held box per forward move (m).
    pub slide_sd: f64,
    /// σ of the tangential slide of a box pushed by the body (m).
    pub push_noise_sd: f64,
    /// The legs confine a held box: its sideways slide while carried stops at the edge of
    /// the hold zone (`hold_half_width`) instead of carrying it out (seed 001 §2.2.1: the
    /// box "fits into the two front legs"; §2.3: a box near the centre always reached the
    /// goal). Off (the default) the slide is a free random walk.
    #[serde(default)]
    pub legs_confine: bool,
    /// How walking pushes a box in front of one leg (outside the hold zone); `None` (the
    /// default): like any other box the body runs into, out along the line between centres.
    #[serde(default)]
    pub leg_push: Option<LegPush>,
    /// The box is held exactly when the box camera sees it "near center" (the first band's
    /// centre sector, memory aside) instead of in the `hold_reach` x `hold_half_width`
    /// rectangle: seed 001 §2.2.1 defines "near center" as "where the box fits into the two
    /// front legs" and says the box stays there when the robot turns. Off (the default) the
    /// rectangle decides, and a box in the class but outside it is not held.
    #[serde(default)]
    pub hold_near_center: bool,
}

/// A box in front of one leg of a walking body (seed 004 §2: "if the box is in front of one
/// leg, the box may be pushed forward or sometimes moved outside of the leg area"; HOAP-1
/// pushes with its knees, a flat front rather than a circle).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegPush {
    /// The legs' outer edge: a box centre at most this far to the side of the axis (and
    /// outside the hold zone) is in front of a leg.
    pub half_width: f64,
    /// Probability that a forward move pushes such a box forward, along the motion and
    /// keeping its side offset (the ideal simulator's rule 1, plus the tangential slide);
    /// otherwise it is moved outside the leg area (out along the line between the centres).
    pub forward: f64,
}

/// A real robot: body, actions, cameras.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealParams {
    pub body: RealBody,
    pub actions: Vec<RealAction>,
    pub box_view: ViewSpec,
    pub goal_view: ViewSpec,
}

/// A turn (or its σ) beyond a full revolution means nothing more than a smaller one.
const MAX_TURN_DEG: f64 = 360.0;

impl RealParams {
    /// `field.name = value: rule` for parameters that are not a robot.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        let b = &self.body;
        let bf = format!("{field}.body");
        for (name, v, zero) in [
            ("robot_radius", b.robot_radius, false),
            ("box_radius", b.box_radius, false),
            ("goal_radius", b.goal_radius, false),
            ("hold_reach", b.hold_reach, true),
            ("hold_half_width", b.hold_half_width, false),
            ("slide_sd", b.slide_sd, true),
            ("push_noise_sd", b.push_noise_sd, true),
        ] {
            check_length(&bf, name, v, zero)?;
        }
        if !(0.0..=1.0).contains(&b.hold_keep_turn) {
            return Err(format!("{bf}.hold_keep_turn = {}: must be in 0..=1", b.hold_keep_turn));
        }
        if let Some(lp) = &b.leg_push {
            check_length(&format!("{bf}.leg_push"), "half_width", lp.half_width, false)?;
            if !(0.0..=1.0).contains(&lp.forward) {
                return Err(format!("{bf}.leg_push.forward = {}: must be in 0..=1", lp.forward));
            }
        }
        if self.actions.is_empty() {
            return Err(format!("{field}.actions: at least one action is needed"));
        }
        for (k, a) in self.actions.iter().enumerate() {
            let af = format!("{field}.actions[{k}]");
            for (name, v) in [("forward", a.forward), ("lateral", a.lateral)] {
                if !(-MAX_LENGTH..=MAX_LENGTH).contains(&v) {
                    return Err(format!(
                        "{af}.{name} = {v}: must be in -{MAX_LENGTH}..={MAX_LENGTH} metres"
                    ));
                }
            }
            check_length(&af, "forward_sd", a.forward_sd, true)?;
            check_length(&af, "lateral_sd", a.lateral_sd, true)?;
            if !(-MAX_TURN_DEG..=MAX_TURN_DEG).contains(&a.turn_deg) {
                return Err(format!(
                    "{af}.turn_deg = {}: must be in -{MAX_TURN_DEG}..={MAX_TURN_DEG} degrees",
                    a.turn_deg
                ));
            }
            if !(0.0..=MAX_TURN_DEG).contains(&a.turn_sd_deg) {
                return Err(format!(
                    "{af}.turn_sd_deg = {}: must be in 0..={MAX_TURN_DEG} degrees",
                    a.turn_sd_deg
                ));
            }
            if self.actions[..k].iter().any(|o| o.name == a.name) {
                return Err(format!("{af}.name = \"{}\": used twice", a.name));
            }
        }
        self.box_view.validate(&format!("{field}.box_view"))?;
        self.goal_view.validate(&format!("{field}.goal_view"))
    }

    /// The number of the action named `name`.
    pub fn action(&self, name: &str) -> Option<usize> {
        self.actions.iter().position(|a| a.name == name)
    }
}

/// One trial of a real robot.
#[derive(Clone, Debug)]
pub struct RealRobot {
    pub scene: Scene,
    params: RealParams,
    box_cam: Camera,
    goal_cam: Camera,
    box_mem: LostMemory,
    goal_mem: LostMemory,
    box_seen: Seen,
    goal_seen: Seen,
}

fn normal(rng: &mut Xoshiro256PlusPlus, sd: f64) -> f64 {
    if sd == 0.0 { 0.0 } else { sd * rng.sample::<f64, _>(StandardNormal) }
}

impl RealRobot {
    pub fn new(params: &RealParams, scene: Scene) -> RealRobot {
        let mut r = RealRobot {
            scene,
            params: params.clone(),
            box_cam: Camera::new(&params.box_view),
            goal_cam: Camera::new(&params.goal_view),
            box_mem: LostMemory::default(),
            goal_mem: LostMemory::default(),
            box_seen: Seen::Lost { into_left: None },
            goal_seen: Seen::Lost { into_left: None },
        };
        r.perceive();
        r
    }

    fn touch(&self) -> f64 {
        self.params.body.robot_radius + self.params.body.box_radius
    }

    /// The box sits in the hold zone (between the front legs).
    pub fn held(&self) -> bool {
        let b = &self.params.body;
        let (ahead, left) = self.scene.local(self.scene.box_at);
        if b.hold_near_center {
            return self.box_cam.look(ahead, left) == Some(Seen::In { band: 0, dir: Dir::Center });
        }
        ahead > 0.0 && ahead <= self.touch() + b.hold_reach && left.abs() <= b.hold_half_width
    }

    fn perceive(&mut self) {
        let sc = self.scene;
        self.box_seen = self.box_cam.see(&sc, sc.box_at, &mut self.box_mem);
        self.goal_seen = self.goal_cam.see(&sc, sc.goal, &mut self.goal_mem);
    }

    /// Carries out action `a` (an index of `params.actions`) with noise from `rng`.
    pub fn act(&mut self, a: usize, rng: &mut Xoshiro256PlusPlus) {
        let act = &self.params.actions[a];
        let body = &self.params.body;
        let fwd = act.forward + normal(rng, act.forward_sd);
        let lat = act.lateral + normal(rng, act.lateral_sd);
        let turn = (act.turn_deg + normal(rng, act.turn_sd_deg)).to_radians();
        let held = self.held();
        let (box_ahead, box_left) = self.scene.local(self.scene.box_at);
        let slide = normal(rng, body.slide_sd);
        let drop = turn.abs() > 1e-9 && rng.random::<f64>() >= body.hold_keep_turn;
        let tangent = normal(rng, body.push_noise_sd);
        // Drawn only when asked for, so that files without `leg_push` see the same streams.
        let leg_forward = body.leg_push.as_ref().is_some_and(|lp| {
            let in_front = box_ahead > 0.0 && box_left.abs() <= lp.half_width;
            rng.random::<f64>() < lp.forward && in_front && !held && fwd > 0.0
        });
        // The arc: half the turn, the translation, the other half.
        let (s, c) = (turn / 2.0).sin_cos();
        let mid = self.scene.heading.rotate(c, s);
        self.scene.robot = self.scene.robot.plus(mid.scale(fwd)).plus(mid.left().scale(lat));
        self.scene.heading = mid.rotate(c, s);
        if held && fwd >= 0.0 && !drop {
            let h = self.scene.heading;
            let mut left = box_left + if fwd > 0.0 { slide } else { 0.0 };
            if body.legs_confine {
                left = left.clamp(-body.hold_half_width, body.hold_half_width);
            }
            self.scene.box_at =
                self.scene.robot.plus(h.scale(box_ahead)).plus(h.left().scale(left));
        }
        let touch = self.touch();
        let d = self.scene.box_at.minus(self.scene.robot);
        let n2 = d.norm2();
        if n2 < touch * touch {
            let h = self.scene.heading;
            let (ahead, left) = self.scene.local(self.scene.box_at);
            if leg_forward && ahead > 0.0 {
                // Pushed along the motion until it just touches again, as by a flat front.
                let ahead = (touch * touch - left * left).max(0.0).sqrt();
                self.scene.box_at =
                    self.scene.robot.plus(h.scale(ahead)).plus(h.left().scale(left + tangent));
            } else {
                let n = if n2 > 1e-18 { d.scale(1.0 / n2.sqrt()) } else { h };
                self.scene.box_at =
                    self.scene.robot.plus(n.scale(touch)).plus(n.left().scale(tangent));
            }
        }
        self.perceive();
    }

    pub fn box_seen(&self) -> Seen {
        self.box_seen
    }
    pub fn goal_seen(&self) -> Seen {
        self.goal_seen
    }
    /// The box overlaps the goal area.
    pub fn reached(&self) -> bool {
        let t = self.params.body.box_radius + self.params.body.goal_radius;
        self.scene.box_at.minus(self.scene.goal).norm2() < t * t
    }
    pub fn box_goal_distance(&self) -> f64 {
        self.scene.box_at.minus(self.scene.goal).norm()
    }
    pub fn params(&self) -> &RealParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::super::geom::V2;
    use rand::SeedableRng;

    use super::*;

    fn params() -> RealParams {
        let view = |straight| ViewSpec {
            fov_half_deg: 60.0,
            center_half_deg: 15.0,
            bands: vec![0.35, 0.8],
            straight,
            lost_memory: 2,
        };
        let act = |name: &str, forward, turn_deg| RealAction {
            name: name.into(),
            forward,
            forward_sd: 0.0,
            lateral: 0.0,
            lateral_sd: 0.0,
            turn_deg,
            turn_sd_deg: 0.0,
        };
        RealParams {
            body: RealBody {
                robot_radius: 0.15,
                box_radius: 0.08,
                goal_radius: 0.2,
                hold_reach: 0.05,
                hold_half_width: 0.05,
                hold_keep_turn: 1.0,
                slide_sd: 0.0,
                push_noise_sd: 0.0,
                legs_confine: false,
                leg_push: None,
                hold_near_center: false,
            },
            actions: vec![act("forward", 0.1, 0.0), act("turn_left", 0.05, 30.0)],
            box_view: view(Some(super::super::view::Straight { band: 0, lateral: 0.15 })),
            goal_view: view(None),
        }
    }

    fn scene(box_at: V2) -> Scene {
        Scene::along_x(box_at, 2.0)
    }

    #[test]
    fn a_held_box_is_carried_and_an_off_centre_box_deviates() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let p = params();
        let mut held = RealRobot::new(&p, scene(V2::new(0.25, 0.0)));
        assert!(held.held());
        held.act(0, &mut rng);
        assert!((held.scene.box_at.x - 0.35).abs() < 1e-12 && held.scene.box_at.y == 0.0);
        held.act(1, &mut rng);
        assert!(held.held(), "a held box turns with the robot");
        let mut off = RealRobot::new(&p, scene(V2::new(0.25, 0.09)));
        assert!(!off.held());
        assert_eq!(off.box_seen(), Seen::Straight { left: true });
        off.act(0, &mut rng);
        assert!(off.scene.box_at.y > 0.09 + 1e-6, "pushed out to its side: {:?}", off.scene);
        assert_eq!(p.box_view.classes(), 14);
        assert_eq!(p.goal_view.classes(), 12);
    }

    #[test]
    fn noise_comes_from_the_given_stream_only() {
        let mut p = params();
        p.actions[0].lateral_sd = 0.02;
        p.body.slide_sd = 0.01;
        let run = |seed| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut r = RealRobot::new(&p, scene(V2::new(0.25, 0.0)));
            for _ in 0..5 {
                r.act(0, &mut rng);
            }
            r.scene
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }

    #[test]
    fn confining_legs_keep_a_carried_box_between_them() {
        let mut p = params();
        p.body.slide_sd = 0.05;
        let carry = |confine| {
            let mut p = p.clone();
            p.body.legs_confine = confine;
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
            let mut r = RealRobot::new(&p, scene(V2::new(0.25, 0.0)));
            let mut held = 0;
            for _ in 0..20 {
                held += usize::from(r.held());
                r.act(0, &mut rng);
            }
            held
        };
        assert_eq!(carry(true), 20, "confined: held every step");
        assert!(carry(false) < 20, "free: a 5 cm slide per step carries it out");
    }

    #[test]
    fn a_box_in_front_of_a_leg_is_pushed_forward_or_out_as_asked() {
        let push = |forward: Option<f64>| {
            let mut p = params();
            p.body.leg_push = forward.map(|forward| LegPush { half_width: 0.15, forward });
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
            let mut r = RealRobot::new(&p, scene(V2::new(0.24, 0.09)));
            r.act(0, &mut rng);
            r.scene.box_at
        };
        let ahead = push(Some(1.0));
        let touch = 0.15 + 0.08;
        assert!((ahead.y - 0.09).abs() < 1e-12, "keeps its side: {ahead:?}");
        assert!((ahead.x - 0.1 - (touch * touch - 0.09f64 * 0.09).sqrt()).abs() < 1e-12);
        let out = push(Some(0.0));
        assert_eq!(out, push(None), "never forward: the radial push of a body without legs");
        assert!(out.y > 0.09 + 0.02, "moved outside the leg area: {out:?}");
        let mut p = params();
        p.body.leg_push = Some(LegPush { half_width: 0.1, forward: 1.5 });
        assert!(p.validate("robot").unwrap_err().contains("robot.body.leg_push.forward = 1.5"));
    }

    #[test]
    fn holding_by_the_near_center_class_turns_a_box_the_rectangle_leaves_behind() {
        // 0.31 m ahead (8 cm in front of the body): outside the 5 cm hold reach, inside
        // the first band (0.35 m) and its centre sector.
        let turn = |by_class| {
            let mut p = params();
            p.body.hold_near_center = by_class;
            let mut r = RealRobot::new(&p, scene(V2::new(0.31, 0.0)));
            assert_eq!(r.box_seen(), Seen::In { band: 0, dir: Dir::Center });
            let held = r.held();
            r.act(1, &mut Xoshiro256PlusPlus::seed_from_u64(1));
            (held, r.box_seen())
        };
        assert_eq!(
            turn(false),
            (false, Seen::Straight { left: false }),
            "left behind, to the right"
        );
        assert_eq!(turn(true), (true, Seen::In { band: 0, dir: Dir::Center }));
        let mut p = params();
        p.body.hold_near_center = true;
        let side = RealRobot::new(&p, scene(V2::new(0.25, 0.1)));
        assert!(!side.held(), "near straight left: in front of a leg, not held");
    }
}
