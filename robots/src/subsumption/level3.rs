//! Level 3, scheduling (seed 001 §3.3.2; fixed code): when the hand picks the cylinder up
//! and when it puts it down, and the step limits that follow. The hand grips as soon as the
//! cylinder is between its fingers; from then on level 0 looks for the goal instead of the
//! cylinder (the same level-2 program now steers the hand to the goal), and the hand gets a
//! fresh limit of twice its straight-line distance to the goal; it puts the cylinder down as
//! soon as it holds it over the goal area.
//!
//! The step limit (§3.4.1): "2 times the linear distance between hand and cylinder", read
//! as path length: the hand may move `ceil(limit·d / STEP)` times (`limit` 2 in the paper;
//! its unit is unstated, so the factor is a parameter); the eye may act `eye_steps` times
//! as often, plus one full scan, so that a program cannot look around for ever.

use evojit_sim::eyehand::{Colour, EyeHand, STEP, TURN};

/// Where a trial is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The hand has to reach the cylinder.
    Reach,
    /// The hand holds the cylinder and has to reach the goal.
    Carry,
    /// The cylinder stands in the goal area.
    Delivered,
}

/// Level 3's state over one trial.
#[derive(Clone, Debug)]
pub struct Scheduler {
    pub phase: Phase,
    pub hand_steps: usize,
    pub hand_budget: usize,
    pub eye_steps: usize,
    pub eye_budget: usize,
    eye_factor: usize,
    limit: f64,
    /// End the trial when the hand grips (level 2's fitness only needs the reach).
    stop_at_grip: bool,
}

/// Eye actions of one full scan (12 × 30°).
pub fn full_scan() -> usize {
    (std::f64::consts::TAU / TURN).round() as usize
}

/// Moves of the hand for `limit` times the straight-line distance `d` (m).
pub fn budget(d: f64, limit: f64) -> usize {
    // The epsilon keeps an exact multiple (0.4 / 0.04) from rounding up.
    ((limit * d / STEP - 1e-9).ceil() as usize).max(1)
}

impl Scheduler {
    pub fn new(world: &EyeHand, eye_factor: usize, limit: f64, stop_at_grip: bool) -> Scheduler {
        let hand_budget = budget(world.hand_to_cylinder(), limit);
        Scheduler {
            phase: Phase::Reach,
            hand_steps: 0,
            hand_budget,
            eye_steps: 0,
            eye_budget: eye_factor * hand_budget + full_scan(),
            eye_factor,
            limit,
            stop_at_grip,
        }
    }

    /// What level 0 looks for besides the hand.
    pub fn object(&self) -> Colour {
        match self.phase {
            Phase::Reach => Colour::Cylinder,
            _ => Colour::Goal,
        }
    }

    /// After every move of the hand: grip or put down when possible. Returns whether the
    /// phase changed (level 0 then looks for the other object).
    pub fn after_hand_move(&mut self, world: &mut EyeHand) -> bool {
        self.hand_steps += 1;
        match self.phase {
            Phase::Reach if world.pick_up() => {
                self.phase = Phase::Carry;
                let more = budget(world.hand_to_goal(), self.limit);
                self.hand_budget = self.hand_steps + more;
                self.eye_budget = self.eye_steps + self.eye_factor * more + full_scan();
                true
            }
            Phase::Carry if world.over_goal() => {
                if world.put_down() {
                    self.phase = Phase::Delivered;
                }
                true
            }
            _ => false,
        }
    }

    /// The trial is over: delivered, out of steps, or (for fitness) gripped.
    pub fn done(&self) -> bool {
        self.phase == Phase::Delivered
            || (self.stop_at_grip && self.phase == Phase::Carry)
            || self.hand_steps >= self.hand_budget
            || self.eye_steps >= self.eye_budget
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use evojit_sim::eyehand::{Action, Map, Robot};
    use evojit_sim::{DVec2, Pose};

    #[test]
    fn grips_then_carries_then_delivers_with_fresh_limits() {
        let map = Map {
            eye: Pose::new(0.2, 0.2, 0.0),
            hand: Pose::new(0.3, 0.5, 0.0),
            cylinder: DVec2::new(0.5, 0.5),
            goal: DVec2::new(0.8, 0.5),
        };
        let mut w = EyeHand::new(map);
        let mut s = Scheduler::new(&w, 3, 2.0, false);
        assert_eq!(s.hand_budget, 10);
        assert_eq!(Scheduler::new(&w, 3, 3.0, false).hand_budget, 15);
        assert_eq!(s.object(), Colour::Cylinder);
        while s.phase == Phase::Reach && !s.done() {
            w.act(Robot::Hand, Action::Forward);
            s.after_hand_move(&mut w);
        }
        assert_eq!(s.phase, Phase::Carry);
        assert_eq!(s.object(), Colour::Goal);
        assert!(s.hand_budget > s.hand_steps + 10);
        while !s.done() {
            w.act(Robot::Hand, Action::Forward);
            s.after_hand_move(&mut w);
        }
        assert_eq!(s.phase, Phase::Delivered);
        assert!(w.cylinder.distance(w.goal) < 0.06);
    }

    #[test]
    fn the_limit_ends_a_wandering_hand() {
        let map = Map {
            eye: Pose::new(0.2, 0.2, 0.0),
            hand: Pose::new(0.3, 0.5, std::f64::consts::PI),
            cylinder: DVec2::new(0.5, 0.5),
            goal: DVec2::new(0.8, 0.5),
        };
        let mut w = EyeHand::new(map);
        let mut s = Scheduler::new(&w, 3, 2.0, false);
        let mut moves = 0;
        while !s.done() {
            w.act(Robot::Hand, Action::Left);
            s.after_hand_move(&mut w);
            moves += 1;
        }
        assert_eq!(moves, 10);
        assert_eq!(s.phase, Phase::Reach);
    }
}
