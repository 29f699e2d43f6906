//! One evaluation's set-up and score, per experiment type: where the robots, the box and the
//! light start (random, the §4.2 fixed combinations, or the §4.5.2.1 levels), what the fitness
//! adds up each iteration, and whether the evaluation succeeded.

use std::f64::consts::{PI, TAU};

use evojit_sim::sbot::SbotWorld;
use evojit_sim::{DVec2, Pose, RobotId};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::config::{ExperimentType, FitnessFunction, SbotExpConfig};

const ROBOT0: RobotId = RobotId(0);
/// Gap (m) left between a robot placed "touching" the box and the box.
const TOUCH_GAP: f64 = 0.002;
/// §4.2's straightness: the box's heading may turn at most this much (rad) for success.
const STRAIGHT_TOLERANCE: f64 = 15.0 * PI / 180.0;

/// Our stand-in for Figure 11 (not in our copy of the thesis): the two robots' bearings
/// (degrees, from the box's thin axis) in the nine evaluations of §4.2, at 0.5 m from the box.
pub const SAME_SIDE_STARTS: [(f64, f64); 9] = [
    (165.0, 195.0),
    (15.0, 345.0),
    (180.0, 0.0),
    (90.0, 270.0),
    (135.0, 225.0),
    (45.0, 315.0),
    (180.0, 90.0),
    (0.0, 270.0),
    (120.0, 60.0),
];

/// How one evaluation starts: its world seed, its index among the individual's evaluations
/// and (incremental box pushing) its level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialSpec {
    pub seed: u64,
    pub index: u32,
    pub level: u32,
}

/// Builds the world of one evaluation. `remote`: one robot more, the light-carrier.
pub fn setup(cfg: &SbotExpConfig, t: TrialSpec, remote: bool) -> anyhow::Result<SbotWorld> {
    let mut sc = cfg.sbot.clone();
    if remote {
        sc.num_robots += 1;
    }
    let mut w = SbotWorld::new(&sc, t.seed)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(t.seed ^ 0x1e7e_15e7_1e7e_15e7);
    match cfg.experiment_type {
        ExperimentType::SameSideFacingBox => same_side(cfg, &mut w, t.index)?,
        ExperimentType::IncrementalBoxPushing => level(cfg, &mut w, &mut rng, t.level)?,
        _ => {}
    }
    Ok(w)
}

fn unit(a: f64) -> DVec2 {
    DVec2::new(a.cos(), a.sin())
}

fn centre(cfg: &SbotExpConfig) -> DVec2 {
    DVec2::new(cfg.sbot.arena_width / 2.0, cfg.sbot.arena_length / 2.0)
}

fn same_side(cfg: &SbotExpConfig, w: &mut SbotWorld, index: u32) -> anyhow::Result<()> {
    let c = centre(cfg);
    w.set_lightbox_pose(0, Pose::new(c.x, c.y, 0.0))?;
    let (a, b) = SAME_SIDE_STARTS[index as usize % SAME_SIDE_STARTS.len()];
    for (k, deg) in [a, b].into_iter().enumerate() {
        let p = c + unit(deg.to_radians()) * 0.5;
        // Facing the box.
        w.set_robot_pose(RobotId(k as u32), Pose::new(p.x, p.y, deg.to_radians() + PI));
    }
    Ok(())
}

/// §4.5.2.1's levels. The box's thin axis points at the light, which is at a random
/// distance in [1, 2] m; the robot touches the face away from the light.
fn level(
    cfg: &SbotExpConfig,
    w: &mut SbotWorld,
    rng: &mut Xoshiro256PlusPlus,
    level: u32,
) -> anyhow::Result<()> {
    let s = &cfg.sbot;
    let (r, half_l, half_w) = (s.robot_radius, s.lightbox_length / 2.0, s.lightbox_width / 2.0);
    let c = centre(cfg);
    if level >= 6 {
        // Random box pose; the light at [1, 2] m in a random direction inside the arena; the
        // robot anywhere clear of the box.
        let margin = half_w + 2.0 * r + 0.05;
        let inside = |p: DVec2, m: f64| {
            p.x > m && p.x < s.arena_width - m && p.y > m && p.y < s.arena_length - m
        };
        let (b, light) = loop {
            let b = DVec2::new(
                rng.random_range(margin..s.arena_width - margin),
                rng.random_range(margin..s.arena_length - margin),
            );
            let l = b + unit(rng.random_range(0.0..TAU)) * rng.random_range(1.0..2.0);
            if inside(l, 0.1) {
                break (b, l);
            }
        };
        w.set_lightbox_pose(0, Pose::new(b.x, b.y, rng.random_range(0.0..PI)))?;
        w.set_light_position(0, light)?;
        let p = loop {
            let p = DVec2::new(
                rng.random_range(r + 0.02..s.arena_width - r - 0.02),
                rng.random_range(r + 0.02..s.arena_length - r - 0.02),
            );
            if p.distance(b) > half_w + r + 0.1 {
                break p;
            }
        };
        w.set_robot_pose(ROBOT0, Pose::new(p.x, p.y, rng.random_range(-PI..PI)));
        return Ok(());
    }
    let a = rng.random_range(0.0..TAU);
    let (u, v) = (unit(a), unit(a + PI / 2.0));
    let dl = rng.random_range(1.0..2.0);
    let b = c - u * (dl / 2.0);
    w.set_lightbox_pose(0, Pose::new(b.x, b.y, a))?;
    w.set_light_position(0, c + u * (dl / 2.0))?;
    let heading = if level == 0 { a } else { rng.random_range(-PI..PI) };
    let p = if level == 5 {
        // Anywhere on the back face or the two short sides, touching.
        let back = 2.0 * half_w;
        let side = 2.0 * half_l;
        let t = rng.random_range(0.0..back + 2.0 * side);
        if t < back {
            b - u * (half_l + r + TOUCH_GAP) + v * (t - half_w)
        } else {
            let t = t - back;
            let sign = if t < side { 1.0 } else { -1.0 };
            let along = t % side - half_l;
            b + v * (sign * (half_w + r + TOUCH_GAP)) + u * along
        }
    } else {
        let reach = match level {
            0 | 1 => 0.0,
            2 => 2.0 * r,
            3 => 4.0 * r,
            _ => half_w,
        };
        let d = if reach > 0.0 { rng.random_range(-reach..=reach) } else { 0.0 };
        b - u * (half_l + r + TOUCH_GAP) + v * d
    };
    w.set_robot_pose(ROBOT0, Pose::new(p.x, p.y, heading));
    Ok(())
}

/// Proximity in [0, 1]: 1 at distance 0, 0 at the arena's diagonal.
fn proximity(cfg: &SbotExpConfig, d: f64) -> f64 {
    let diag = cfg.sbot.arena_width.hypot(cfg.sbot.arena_length);
    (1.0 - d / diag).max(0.0)
}

/// The running score of one evaluation.
#[derive(Clone, Debug)]
pub struct Score {
    pub fitness: f64,
    box_start: Option<Pose>,
    box_prev: Option<f64>,
    /// The box's distance to the light at the start (for the `progress` fitness).
    box_light_start: f64,
    collisions_start: u64,
    path: f64,
    last: DVec2,
}

fn light(w: &SbotWorld) -> DVec2 {
    w.lights().first().map_or(DVec2::new(0.0, 0.0), |l| l.position)
}

impl Score {
    pub fn new(w: &SbotWorld) -> Score {
        let b = w.lightbox_pose(0);
        Score {
            fitness: 0.0,
            box_start: b,
            box_prev: b.map(|p| p.theta),
            box_light_start: b.map_or(1.0, |p| p.position().distance(light(w))).max(1e-3),
            collisions_start: w.collisions(ROBOT0),
            path: 0.0,
            last: w.robot_pose(ROBOT0).position(),
        }
    }

    /// After each iteration: `ir` is robot 0's IR reading of this iteration.
    pub fn update(&mut self, cfg: &SbotExpConfig, w: &SbotWorld, ir: &[f64]) {
        let p = w.robot_pose(ROBOT0).position();
        self.path += p.distance(self.last);
        self.last = p;
        let box_p = w.lightbox_pose(0).map(|b| b.position());
        self.fitness += match cfg.experiment_type {
            ExperimentType::LightFinding => {
                // Bounded: the light is overhead, the robot cannot come closer than its radius.
                let d = p.distance(light(w)).max(cfg.sbot.robot_radius);
                1.0 / (d * d)
            }
            ExperimentType::ObstacleAvoiding => {
                // Floreano & Mondada's V (1 − √Δv)(1 − i).
                let (l, r) = w.wheel_speeds(ROBOT0);
                let max = cfg.sbot.wheel_max_speed;
                let v = ((l + r) / (2.0 * max)).clamp(0.0, 1.0);
                let dv = ((l - r).abs() / (2.0 * max)).min(1.0);
                let i = ir.iter().copied().fold(0.0, f64::max);
                v * (1.0 - dv.sqrt()) * (1.0 - i)
            }
            ExperimentType::SameSideFacingBox => self.same_side(w),
            ExperimentType::DirectedBoxPushing | ExperimentType::IncrementalBoxPushing => {
                let b = box_p.unwrap_or(p);
                let bl = proximity(cfg, b.distance(light(w)));
                match cfg.fitness_function {
                    FitnessFunction::Minimal => bl,
                    FitnessFunction::Progress => {
                        (self.box_light_start - b.distance(light(w))) / self.box_light_start
                    }
                    FitnessFunction::Designed => {
                        proximity(cfg, p.distance(b))
                            + proximity(cfg, p.distance(light(w)))
                            + bl * bl
                    }
                }
            }
        };
    }

    /// §4.2's three subcomponents for this time step.
    fn same_side(&mut self, w: &SbotWorld) -> f64 {
        let Some(b) = w.lightbox_pose(0) else { return 0.0 };
        let half_w = w.config().lightbox_width / 2.0;
        let half_l = w.config().lightbox_length / 2.0;
        let (u, v) = (unit(b.theta), unit(b.theta + PI / 2.0));
        // Areas: a, b on the −u long face, d, e on the +u face, c, f at the short ends.
        let area = |q: DVec2| -> u8 {
            let d = q - b.position();
            let (du, dv) = (d.dot(u), d.dot(v));
            match (dv.abs() > half_w, du < 0.0, dv < 0.0) {
                (true, _, false) => b'c',
                (true, _, true) => b'f',
                (false, true, true) => b'a',
                (false, true, false) => b'b',
                (false, false, false) => b'd',
                (false, false, true) => b'e',
            }
        };
        let poses: Vec<Pose> = w.robot_ids().take(2).map(|id| w.robot_pose(id)).collect();
        let (a0, a1) = (area(poses[0].position()), area(poses[1].position()));
        let pos = match (a0, a1) {
            (b'a', b'b') | (b'b', b'a') | (b'd', b'e') | (b'e', b'd') => 2.0,
            _ if a0 == a1 => 1.0,
            _ => 0.0,
        };
        // Facing the nearest face: the angle between heading and the inward normal.
        let facing: f64 = poses
            .iter()
            .map(|p| {
                let d = p.position() - b.position();
                let (du, dv) = (d.dot(u), d.dot(v));
                let normal = if du.abs() - half_l > dv.abs() - half_w {
                    u * -du.signum()
                } else {
                    v * -dv.signum()
                };
                let angle = (p.theta - normal.y.atan2(normal.x)).rem_euclid(TAU);
                let angle = angle.min(TAU - angle);
                (PI - angle) / PI
            })
            .sum();
        let turn = self.box_prev.map_or(0.0, |prev| evojit_sim::wrap_angle(b.theta - prev).abs());
        self.box_prev = Some(b.theta);
        pos + facing - turn
    }

    /// Whether the evaluation reached its goal (see `success_distance`).
    pub fn success(&self, cfg: &SbotExpConfig, w: &SbotWorld, light_at: Option<DVec2>) -> bool {
        let p = w.robot_pose(ROBOT0).position();
        let goal = light_at.unwrap_or_else(|| light(w));
        match cfg.experiment_type {
            ExperimentType::LightFinding => p.distance(goal) <= cfg.success_distance,
            ExperimentType::ObstacleAvoiding => {
                w.collisions(ROBOT0) == self.collisions_start && self.path >= cfg.success_distance
            }
            ExperimentType::SameSideFacingBox => match (self.box_start, w.lightbox_pose(0)) {
                (Some(a), Some(b)) => {
                    a.position().distance(b.position()) >= cfg.success_distance
                        && evojit_sim::wrap_angle(b.theta - a.theta).abs() <= STRAIGHT_TOLERANCE
                }
                _ => false,
            },
            ExperimentType::DirectedBoxPushing | ExperimentType::IncrementalBoxPushing => w
                .lightbox_pose(0)
                .is_some_and(|b| b.position().distance(goal) <= cfg.success_distance),
        }
    }
}
