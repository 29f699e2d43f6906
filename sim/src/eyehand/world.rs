//! The eye-hand world: the two robots' four actions (seed 001 §3.4.1), the gripper, and the
//! picture the eye takes. What to do when — when to grip, when to put down — is not the
//! world's business (level 3 of the controller decides); the world says what is possible.

use serde::{Deserialize, Serialize};

use super::camera::{Blob, Camera, Colour, Disc, Lens};
use super::map::Map;
use super::{
    ARENA, CYLINDER_RADIUS, GOAL_AREA, GOAL_RADIUS, GRIP_OFFSET, GRIP_RANGE, ROBOT_RADIUS, STEP,
    TURN,
};
use crate::geometry::{DVec2, Pose};

/// One of the two robots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Robot {
    /// The Khepera with the camera turret.
    Eye,
    /// The Khepera with the gripper turret.
    Hand,
}

/// §3.4.1's four actions: MF, MB, ML (turn left about 30° and move forward), MR.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Action {
    Forward,
    Backward,
    Left,
    Right,
}

/// Sub-steps of one move: a move stops at the first sub-step that would overlap something.
const SUBSTEPS: usize = 8;

/// The state of one trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EyeHand {
    pub camera: Camera,
    pub eye: Pose,
    pub hand: Pose,
    /// Where the cylinder stands (while it is held: where it was picked up).
    pub cylinder: DVec2,
    pub goal: DVec2,
    /// The hand holds the cylinder.
    pub holding: bool,
}

impl EyeHand {
    pub fn new(map: Map) -> EyeHand {
        EyeHand::with_camera(map, Camera::default())
    }

    pub fn with_camera(map: Map, camera: Camera) -> EyeHand {
        EyeHand {
            camera,
            eye: map.eye,
            hand: map.hand,
            cylinder: map.cylinder,
            goal: map.goal,
            holding: false,
        }
    }

    pub fn pose(&self, robot: Robot) -> Pose {
        match robot {
            Robot::Eye => self.eye,
            Robot::Hand => self.hand,
        }
    }

    /// The point between the gripper's fingers.
    pub fn gripper(&self) -> DVec2 {
        self.hand.position() + self.hand.heading() * GRIP_OFFSET
    }

    /// Where the cylinder is now (in the gripper while held).
    pub fn cylinder_position(&self) -> DVec2 {
        if self.holding { self.gripper() } else { self.cylinder }
    }

    /// Straight-line distance from the hand to the cylinder (0 while held).
    pub fn hand_to_cylinder(&self) -> f64 {
        if self.holding { 0.0 } else { self.hand.position().distance(self.cylinder) }
    }

    /// Straight-line distance from the hand to the goal.
    pub fn hand_to_goal(&self) -> f64 {
        self.hand.position().distance(self.goal)
    }

    /// The cylinder is between the gripper's fingers.
    pub fn can_grip(&self) -> bool {
        !self.holding && self.gripper().distance(self.cylinder) <= GRIP_RANGE
    }

    /// The held cylinder is over the goal area.
    pub fn over_goal(&self) -> bool {
        self.holding && self.gripper().distance(self.goal) <= GOAL_AREA
    }

    /// Closes the gripper on the cylinder; false (nothing happens) if it is not in reach.
    pub fn pick_up(&mut self) -> bool {
        if self.can_grip() {
            self.holding = true;
        }
        self.holding
    }

    /// Opens the gripper: the cylinder stands where the gripper was. Returns whether it now
    /// stands in the goal area.
    pub fn put_down(&mut self) -> bool {
        if self.holding {
            self.cylinder = self.gripper();
            self.holding = false;
        }
        self.cylinder.distance(self.goal) <= GOAL_AREA
    }

    /// Carries out one of §3.4.1's actions. A move advances in sub-steps and stops before
    /// the first that would collide; the hand also stops as soon as the cylinder comes
    /// between its fingers, or the held cylinder over the goal (the gripper's own sensor),
    /// so that level 3 can act there.
    pub fn act(&mut self, robot: Robot, action: Action) {
        let (turn, dist) = match action {
            Action::Forward => (0.0, STEP),
            Action::Backward => (0.0, -STEP),
            Action::Left => (TURN, STEP),
            Action::Right => (-TURN, STEP),
        };
        self.turn(robot, turn);
        // The heading is the same in every sub-step: one sine and cosine per move (the
        // values `Pose::heading` gives, so the gripper's point is the same too).
        let (sin, cos) = self.pose(robot).theta.sin_cos();
        let heading = DVec2::new(cos, sin);
        // The other bodies stand still while this one moves (the held cylinder moves with
        // the hand, which tests its own gripper point).
        let cylinder = if robot == Robot::Hand && self.holding {
            self.cylinder
        } else {
            self.cylinder_position()
        };
        for _ in 0..SUBSTEPS {
            let p = self.pose(robot);
            let next = Pose::new(
                p.x + cos * dist / SUBSTEPS as f64,
                p.y + sin * dist / SUBSTEPS as f64,
                p.theta,
            );
            if self.blocked(robot, next.position(), heading, cylinder) {
                break;
            }
            self.set_pose(robot, next);
            if robot == Robot::Hand {
                let grip = next.position() + heading * GRIP_OFFSET;
                let can_grip = !self.holding && grip.distance(self.cylinder) <= GRIP_RANGE;
                let over_goal = self.holding && grip.distance(self.goal) <= GOAL_AREA;
                if can_grip || over_goal {
                    break;
                }
            }
        }
    }

    /// Turns `robot` on the spot by `angle` (counter-clockwise): the camera's scan.
    pub fn turn(&mut self, robot: Robot, angle: f64) {
        let mut p = self.pose(robot);
        p.theta = super::wrap(p.theta + angle);
        self.set_pose(robot, p);
    }

    fn set_pose(&mut self, robot: Robot, p: Pose) {
        match robot {
            Robot::Eye => self.eye = p,
            Robot::Hand => self.hand = p,
        }
    }

    /// Would `robot` at `at` overlap a wall, the other robot or the standing cylinder? A
    /// held cylinder must also stay inside the walls.
    /// `heading`: the robot's ([`Pose::heading`]); `cylinder`: [`EyeHand::cylinder_position`].
    fn blocked(&self, robot: Robot, at: DVec2, heading: DVec2, cylinder: DVec2) -> bool {
        let inside =
            |p: DVec2, r: f64| p.x >= r && p.y >= r && p.x <= ARENA - r && p.y <= ARENA - r;
        if !inside(at, ROBOT_RADIUS) {
            return true;
        }
        let other = match robot {
            Robot::Eye => self.hand.position(),
            Robot::Hand => self.eye.position(),
        };
        if at.distance(other) < 2.0 * ROBOT_RADIUS {
            return true;
        }
        if self.holding && robot == Robot::Hand {
            let grip = at + heading * GRIP_OFFSET;
            return !inside(grip, CYLINDER_RADIUS)
                || grip.distance(self.eye.position()) < ROBOT_RADIUS + CYLINDER_RADIUS;
        }
        at.distance(cylinder) < ROBOT_RADIUS + CYLINDER_RADIUS
    }

    /// The eye's picture: the scan line over the hand, the cylinder and the goal post.
    pub fn scan(&self) -> Vec<Colour> {
        let mut out = Vec::with_capacity(self.camera.pixels);
        self.scan_into(&mut out);
        out
    }

    /// [`EyeHand::scan`] into a reused buffer.
    pub fn scan_into(&self, out: &mut Vec<Colour>) {
        self.camera.render(&self.eye, &self.discs(self.hand.heading()), out);
    }

    /// The hand's, the cylinder's and the goal post's pixels in the scan line (the same
    /// pixels [`EyeHand::scan`] draws, found without drawing the line).
    pub fn blobs(&self) -> [Blob; 3] {
        self.camera.blobs(&self.eye, &self.discs(self.hand.heading()))
    }

    /// [`EyeHand::blobs`] with a [`Camera::lens`] kept from earlier pictures.
    pub fn blobs_with(&self, lens: &mut Lens) -> [Blob; 3] {
        let heading = lens.direction(self.hand.theta);
        self.camera.blobs_with(lens, &self.eye, &self.discs(heading))
    }

    /// The bodies the camera sees; `heading`: the hand's ([`Pose::heading`]).
    fn discs(&self, heading: DVec2) -> [Disc; 3] {
        let cylinder =
            if self.holding { self.hand.position() + heading * GRIP_OFFSET } else { self.cylinder };
        [
            Disc {
                centre: self.hand.position(),
                radius: ROBOT_RADIUS,
                colour: Colour::Hand,
                front: Some(heading),
            },
            Disc {
                centre: cylinder,
                radius: CYLINDER_RADIUS,
                colour: Colour::Cylinder,
                front: None,
            },
            Disc { centre: self.goal, radius: GOAL_RADIUS, colour: Colour::Goal, front: None },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> Map {
        Map {
            eye: Pose::new(0.2, 0.2, 0.0),
            hand: Pose::new(0.5, 0.5, 0.0),
            cylinder: DVec2::new(0.7, 0.5),
            goal: DVec2::new(0.5, 0.9),
        }
    }

    #[test]
    fn actions_move_and_turn_as_the_paper_says() {
        let mut w = EyeHand::new(map());
        w.act(Robot::Hand, Action::Forward);
        assert!((w.hand.x - 0.54).abs() < 1e-12 && w.hand.y == 0.5);
        w.act(Robot::Hand, Action::Backward);
        assert!((w.hand.x - 0.5).abs() < 1e-12);
        w.act(Robot::Hand, Action::Left);
        assert!((w.hand.theta - TURN).abs() < 1e-12);
        assert!((w.hand.position().distance(DVec2::new(0.5, 0.5)) - STEP).abs() < 1e-12);
        w.act(Robot::Eye, Action::Right);
        assert!((w.eye.theta + TURN).abs() < 1e-12);
    }

    #[test]
    fn walls_and_robots_block_moves() {
        let mut w = EyeHand::new(map());
        w.eye = Pose::new(0.04, 0.5, std::f64::consts::PI);
        w.act(Robot::Eye, Action::Forward);
        assert!(w.eye.x >= ROBOT_RADIUS && w.eye.x < 0.04);
        w.eye = Pose::new(0.5 + 2.0 * ROBOT_RADIUS + 0.01, 0.5, 0.0);
        w.act(Robot::Hand, Action::Forward);
        assert!(w.hand.position().distance(w.eye.position()) >= 2.0 * ROBOT_RADIUS);
        assert!(w.hand.x < 0.5 + 0.011);
    }

    #[test]
    fn the_hand_grips_the_cylinder_ahead_and_delivers_it() {
        let mut w = EyeHand::new(map());
        assert!(!w.pick_up());
        let mut moves = 0;
        while !w.can_grip() && moves < 10 {
            w.act(Robot::Hand, Action::Forward);
            moves += 1;
        }
        assert!(w.can_grip(), "after {moves} moves the hand is at {:?}", w.hand);
        // It stopped on reaching the cylinder, not against it.
        assert!(w.hand.position().distance(w.cylinder) > ROBOT_RADIUS + CYLINDER_RADIUS);
        assert!(w.pick_up());
        assert_eq!(w.hand_to_cylinder(), 0.0);
        // Carry it: turn towards a goal due north and drive until the gripper is over it.
        w.goal = DVec2::new(w.hand.x, 0.9);
        w.turn(Robot::Hand, std::f64::consts::FRAC_PI_2);
        let mut moves = 0;
        while !w.over_goal() && moves < 20 {
            w.act(Robot::Hand, Action::Forward);
            moves += 1;
        }
        assert!(w.over_goal());
        assert!(w.put_down());
        assert!(!w.holding);
    }

    #[test]
    fn a_kept_lens_sees_what_a_fresh_one_does_through_a_trial() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(31);
        let actions = [Action::Forward, Action::Backward, Action::Left, Action::Right];
        let mut held = 0;
        for _ in 0..50 {
            let mut w = EyeHand::new(Map::random(&mut rng));
            let mut lens = w.camera.lens();
            for _ in 0..200 {
                let robot = if rng.random_range(0..2) == 0 { Robot::Eye } else { Robot::Hand };
                w.act(robot, actions[rng.random_range(0..4)]);
                if w.can_grip() {
                    w.pick_up();
                }
                held += usize::from(w.holding);
                assert_eq!(w.blobs_with(&mut lens), w.blobs(), "{w:?}");
            }
        }
        assert!(held > 0, "no picture of the held cylinder");
    }

    #[test]
    fn the_eye_sees_the_held_cylinder_in_the_gripper() {
        let mut w = EyeHand::new(map());
        w.eye = Pose::new(0.5, 0.2, std::f64::consts::FRAC_PI_2);
        w.cylinder = w.gripper();
        assert!(w.pick_up());
        w.act(Robot::Hand, Action::Left);
        let line = w.scan();
        assert!(line.contains(&Colour::Hand) || line.contains(&Colour::Gripper));
        assert!(line.contains(&Colour::Cylinder));
        assert!(line.contains(&Colour::Goal));
    }
}
