//! The GP stage's ideal simulator (seed 001 §2.2.2, Fig. 3): the robot a circle, a box, a
//! goal; moves go exactly straight, turns turn exactly on the spot. The seeds' two transfer
//! rules are the only box physics:
//!
//! 1. the box moves forward when the robot, going ahead, comes in contact with it: it is
//!    pushed along the direction of motion until it just touches the robot again;
//! 2. a box near the centre (in the `box_ahead` area) stays there when the robot turns: it
//!    turns with the robot about the robot's centre.
//!
//! The trial is done when the box overlaps the goal area. Besides the GP's three actions the
//! simulator has ideal retreats (the RL+RL baseline's simulator learns over the real robot's
//! six actions, seed 001 §2.4).

use serde::{Deserialize, Serialize};

use super::geom::{Scene, check_length};
use super::view::{Camera, LostMemory, Seen, ViewSpec, coarse};

/// The ideal world's dimensions, moves and camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdealParams {
    pub robot_radius: f64,
    pub box_radius: f64,
    pub goal_radius: f64,
    /// Metres per move.
    pub step: f64,
    /// Degrees per turn.
    pub turn_deg: f64,
    /// The `box_ahead` area: the box centre at most this far beyond touching distance ...
    pub ahead_reach: f64,
    /// ... and at most this far to the side of the robot's axis.
    pub ahead_half_width: f64,
    pub box_view: ViewSpec,
    pub goal_view: ViewSpec,
}

impl IdealParams {
    /// `field.name = value: rule` for parameters that are not a world.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, v) in [
            ("robot_radius", self.robot_radius),
            ("box_radius", self.box_radius),
            ("goal_radius", self.goal_radius),
            ("step", self.step),
            ("ahead_half_width", self.ahead_half_width),
        ] {
            check_length(field, name, v, false)?;
        }
        check_length(field, "ahead_reach", self.ahead_reach, true)?;
        // A turn of more than half a revolution is a smaller one the other way.
        if !(self.turn_deg > 0.0 && self.turn_deg <= 180.0) {
            return Err(format!(
                "{field}.turn_deg = {}: must be in (0, 180] degrees",
                self.turn_deg
            ));
        }
        self.box_view.validate(&format!("{field}.box_view"))?;
        self.goal_view.validate(&format!("{field}.goal_view"))
    }
}

/// An ideal move: `advance` steps along the heading (negative: back), then `turn` turns
/// (positive: left).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Move {
    pub advance: f64,
    pub turn: f64,
}

impl Move {
    pub const FORWARD: Move = Move { advance: 1.0, turn: 0.0 };
    pub const TURN_LEFT: Move = Move { advance: 0.0, turn: 1.0 };
    pub const TURN_RIGHT: Move = Move { advance: 0.0, turn: -1.0 };
    pub const RETREAT: Move = Move { advance: -1.0, turn: 0.0 };
    pub const RETREAT_LEFT: Move = Move { advance: -1.0, turn: 1.0 };
    pub const RETREAT_RIGHT: Move = Move { advance: -1.0, turn: -1.0 };
}

/// Everything of an ideal trial that changes: the scene, the cameras' memories and what
/// they report, the goal test and the idle count. It is `Copy` so that a search can keep
/// the states it reached and resume from any of them ([`IdealSim::set_state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdealState {
    pub scene: Scene,
    box_mem: LostMemory,
    goal_mem: LostMemory,
    box_seen: Seen,
    goal_seen: Seen,
    /// `coarse` of the two classes (the GP programs' sensors).
    box_coarse: u8,
    goal_coarse: u8,
    ahead: bool,
    reached: bool,
    idle: usize,
}

/// One trial of the ideal world. The camera's classes, the `box_ahead` flag and the goal
/// test are computed once per move, so sensing is a load: the GP stage runs this some 10^8
/// times, so the per-move work is kept to a few products (the heading is a unit vector
/// turned by a precomputed rotation, sectors are tangent comparisons, no trigonometry).
#[derive(Clone, Debug)]
pub struct IdealSim {
    st: IdealState,
    touch: f64,
    goal_touch2: f64,
    step: f64,
    turn: (f64, f64),
    /// Farthest centre distance along the axis of a box in the `box_ahead` area.
    ahead_max: f64,
    ahead_half_width: f64,
    box_cam: Camera,
    goal_cam: Camera,
}

impl IdealSim {
    pub fn new(p: &IdealParams, scene: Scene) -> IdealSim {
        let (s, c) = p.turn_deg.to_radians().sin_cos();
        let goal_touch = p.box_radius + p.goal_radius;
        let touch = p.robot_radius + p.box_radius;
        let mut sim = IdealSim {
            st: IdealState {
                scene,
                box_mem: LostMemory::default(),
                goal_mem: LostMemory::default(),
                box_seen: Seen::Lost { into_left: None },
                goal_seen: Seen::Lost { into_left: None },
                box_coarse: 3,
                goal_coarse: 3,
                ahead: false,
                reached: false,
                idle: 0,
            },
            touch,
            goal_touch2: goal_touch * goal_touch,
            step: p.step,
            turn: (c, s),
            ahead_max: touch + p.ahead_reach,
            ahead_half_width: p.ahead_half_width,
            box_cam: Camera::new(&p.box_view),
            goal_cam: Camera::new(&p.goal_view),
        };
        sim.reset(scene);
        sim
    }

    /// The same world from another starting scene (memories cleared), without rebuilding
    /// the cameras.
    #[inline]
    pub fn reset(&mut self, scene: Scene) {
        self.st.scene = scene;
        self.st.box_mem = LostMemory::default();
        self.st.goal_mem = LostMemory::default();
        self.st.idle = 0;
        self.st.reached = self.box_reaches_goal();
        self.perceive();
    }

    #[inline]
    fn box_reaches_goal(&self) -> bool {
        self.st.scene.box_at.minus(self.st.scene.goal).norm2() < self.goal_touch2
    }

    #[inline]
    fn perceive(&mut self) {
        let sc = self.st.scene;
        let (ahead, left) = sc.local(sc.box_at);
        self.st.box_seen = self.box_cam.see_local(ahead, left, &mut self.st.box_mem);
        let (g_ahead, g_left) = sc.local(sc.goal);
        self.st.goal_seen = self.goal_cam.see_local(g_ahead, g_left, &mut self.st.goal_mem);
        self.st.box_coarse = coarse(self.st.box_seen) as u8;
        self.st.goal_coarse = coarse(self.st.goal_seen) as u8;
        self.st.ahead =
            ahead > 0.0 && ahead <= self.ahead_max && left.abs() <= self.ahead_half_width;
    }

    /// Carries out one ideal move.
    #[inline]
    pub fn act(&mut self, m: Move) {
        let box_before = self.st.scene.box_at;
        if m.advance != 0.0 {
            let u = if m.advance > 0.0 {
                self.st.scene.heading
            } else {
                self.st.scene.heading.scale(-1.0)
            };
            self.st.scene.robot =
                self.st.scene.robot.plus(self.st.scene.heading.scale(m.advance * self.step));
            // Rule 1 (and its mirror for a retreat into the box): pushed along the motion.
            let d = self.st.scene.box_at.minus(self.st.scene.robot);
            if d.norm2() < self.touch * self.touch {
                let (along, side) = (d.dot(u), u.cross(d));
                let t = -along + (self.touch * self.touch - side * side).max(0.0).sqrt();
                self.st.scene.box_at = self.st.scene.box_at.plus(u.scale(t));
            }
        }
        if m.turn != 0.0 {
            let (c, s) = (self.turn.0, self.turn.1 * m.turn.signum());
            // The actions turn once; `round` (a libm call) only for larger turns.
            let a = m.turn.abs();
            let turns = if a == 1.0 { 1 } else { a.round().max(1.0) as usize };
            for _ in 0..turns {
                // Rule 2: a box near the centre turns with the robot.
                if self.st.ahead {
                    let d = self.st.scene.box_at.minus(self.st.scene.robot);
                    self.st.scene.box_at = self.st.scene.robot.plus(d.rotate(c, s));
                }
                self.st.scene.heading = self.st.scene.heading.rotate(c, s);
            }
        }
        if self.st.scene.box_at == box_before {
            self.st.idle += 1;
        } else {
            self.st.idle = 0;
            self.st.reached = self.box_reaches_goal();
        }
        self.perceive();
    }

    /// The current scene.
    #[inline]
    pub fn scene(&self) -> &Scene {
        &self.st.scene
    }

    /// The trial's state now.
    #[inline]
    pub fn state(&self) -> IdealState {
        self.st
    }

    /// Continues from `state`, one taken from [`IdealSim::state`] of a simulator with the
    /// same parameters.
    #[inline]
    pub fn set_state(&mut self, state: IdealState) {
        self.st = state;
    }

    /// Moves since the box last moved.
    #[inline]
    pub fn idle(&self) -> usize {
        self.st.idle
    }

    #[inline]
    pub fn box_seen(&self) -> Seen {
        self.st.box_seen
    }
    #[inline]
    pub fn goal_seen(&self) -> Seen {
        self.st.goal_seen
    }
    /// [`coarse`] of [`IdealSim::box_seen`]: the GP's six classes.
    #[inline]
    pub fn box_coarse(&self) -> usize {
        self.st.box_coarse as usize
    }
    /// [`coarse`] of [`IdealSim::goal_seen`].
    #[inline]
    pub fn goal_coarse(&self) -> usize {
        self.st.goal_coarse as usize
    }
    /// The box is in the `box_ahead` area.
    #[inline]
    pub fn box_ahead(&self) -> bool {
        self.st.ahead
    }
    /// The box overlaps the goal area.
    #[inline]
    pub fn reached(&self) -> bool {
        self.st.reached
    }
    /// Centre distance from the box to the goal.
    pub fn box_goal_distance(&self) -> f64 {
        self.st.scene.box_at.minus(self.st.scene.goal).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::super::geom::V2;
    use super::*;

    fn params() -> IdealParams {
        let view = ViewSpec {
            fov_half_deg: 60.0,
            center_half_deg: 15.0,
            bands: vec![],
            straight: None,
            lost_memory: 3,
        };
        IdealParams {
            robot_radius: 0.15,
            box_radius: 0.08,
            goal_radius: 0.2,
            step: 0.1,
            turn_deg: 30.0,
            ahead_reach: 0.1,
            ahead_half_width: 0.08,
            box_view: view.clone(),
            goal_view: view,
        }
    }

    fn scene(box_at: V2) -> Scene {
        Scene::along_x(box_at, 2.0)
    }

    #[test]
    fn forward_into_the_box_pushes_it_forward() {
        let mut sim = IdealSim::new(&params(), scene(V2::new(0.3, 0.0)));
        assert!(sim.box_ahead());
        sim.act(Move::FORWARD);
        // Touching after the push: robot at 0.1, box at 0.1 + 0.23.
        assert!((sim.scene().box_at.x - 0.33).abs() < 1e-12, "{:?}", sim.scene());
        assert_eq!(sim.scene().box_at.y, 0.0);
        for _ in 0..14 {
            sim.act(Move::FORWARD);
        }
        assert!(sim.reached(), "{}", sim.box_goal_distance());
    }

    #[test]
    fn a_box_ahead_turns_with_the_robot_and_others_stay() {
        let mut sim = IdealSim::new(&params(), scene(V2::new(0.3, 0.0)));
        sim.act(Move::TURN_LEFT);
        let (ahead, left) = sim.scene().local(sim.scene().box_at);
        assert!((ahead - 0.3).abs() < 1e-12 && left.abs() < 1e-12);
        let mut far = IdealSim::new(&params(), scene(V2::new(1.0, 0.0)));
        assert!(!far.box_ahead());
        far.act(Move::TURN_LEFT);
        assert_eq!(far.scene().box_at, V2::new(1.0, 0.0));
    }

    #[test]
    fn turning_away_loses_the_box_into_its_side() {
        let mut sim = IdealSim::new(&params(), scene(V2::new(1.0, 0.3)));
        assert!(matches!(sim.box_seen(), Seen::In { dir: super::super::Dir::Left, .. }));
        for _ in 0..3 {
            sim.act(Move::TURN_RIGHT);
        }
        assert_eq!(sim.box_seen(), Seen::Lost { into_left: Some(true) });
        let mut sim2 = IdealSim::new(&params(), scene(V2::new(1.0, 0.3)));
        for _ in 0..5 {
            sim2.act(Move::TURN_RIGHT);
        }
        assert_eq!(sim2.box_seen(), Seen::Lost { into_left: None }, "memory expired");
    }

    #[test]
    fn cached_classes_and_goal_test_equal_their_formulas_and_states_resume() {
        // The per-move caches (coarse classes, goal test only after the box moved) against
        // the formulas, along a long pseudo-random walk that pushes the box about; and a
        // run resumed from a saved state equals the uninterrupted one.
        let p = params();
        let mut sim = IdealSim::new(&p, scene(V2::new(0.3, 0.05)));
        let moves = [Move::FORWARD, Move::TURN_LEFT, Move::TURN_RIGHT, Move::RETREAT_LEFT];
        let (mut z, mut pushed, mut saved) = (7u64, 0, None);
        for k in 0..2000 {
            z = z.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let before = sim.scene().box_at;
            sim.act(moves[if z >> 62 == 0 { 0 } else { ((z >> 40) % 4) as usize }]);
            pushed += usize::from(sim.scene().box_at != before);
            let sc = *sim.scene();
            let goal = (p.box_radius + p.goal_radius).powi(2);
            assert_eq!(sim.reached(), sc.box_at.minus(sc.goal).norm2() < goal, "move {k}");
            assert_eq!(sim.box_coarse(), coarse(sim.box_seen()));
            assert_eq!(sim.goal_coarse(), coarse(sim.goal_seen()));
            if k == 1000 {
                saved = Some(sim.state());
            }
        }
        assert!(pushed > 50, "the walk pushes the box ({pushed} moves)");
        let end = sim.state();
        let mut again = IdealSim::new(&p, scene(V2::new(0.3, 0.05)));
        let mut z = 7u64;
        for k in 0..2000 {
            z = z.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            if k > 1000 {
                again.act(moves[if z >> 62 == 0 { 0 } else { ((z >> 40) % 4) as usize }]);
            } else if k == 1000 {
                again.set_state(saved.expect("saved"));
            }
        }
        assert_eq!(again.state(), end, "resumed from a saved state");
    }
}
