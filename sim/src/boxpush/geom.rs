//! The plane of the box-pushing task: a 2-vector, a scene (robot pose, box, goal) and the
//! random starting scenes of the seeds' trials.

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// The largest length (metres) a box-pushing world may have: the seeds' fields are a lab
/// floor a few metres across (the shipped files: field radius 3-4 m, bodies 0.1-0.2 m), so
/// 100 m leaves room for other worlds while every length stays far above f64 resolution of
/// the others (a 1e30 m body made `touch + 1e-3 == touch`, an empty range to draw from).
pub const MAX_LENGTH: f64 = 100.0;

/// `field.name = v: must be in (0, 100] metres` (`zero`: `[0, 100]`) unless `v` is a length
/// of a box-pushing world.
pub fn check_length(field: &str, name: &str, v: f64, zero: bool) -> Result<(), String> {
    let low_ok = if zero { v >= 0.0 } else { v > 0.0 };
    if low_ok && v <= MAX_LENGTH {
        Ok(())
    } else {
        let open = if zero { '[' } else { '(' };
        Err(format!("{field}.{name} = {v}: must be in {open}0, {MAX_LENGTH}] metres"))
    }
}

/// A point or direction on the plane (metres).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct V2 {
    pub x: f64,
    pub y: f64,
}

impl V2 {
    #[inline]
    pub const fn new(x: f64, y: f64) -> V2 {
        V2 { x, y }
    }
    /// The unit vector at `angle` radians from the x axis.
    #[inline]
    pub fn unit(angle: f64) -> V2 {
        let (s, c) = angle.sin_cos();
        V2 { x: c, y: s }
    }
    #[inline]
    pub fn plus(self, o: V2) -> V2 {
        V2::new(self.x + o.x, self.y + o.y)
    }
    #[inline]
    pub fn minus(self, o: V2) -> V2 {
        V2::new(self.x - o.x, self.y - o.y)
    }
    #[inline]
    pub fn scale(self, k: f64) -> V2 {
        V2::new(self.x * k, self.y * k)
    }
    #[inline]
    pub fn dot(self, o: V2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// z of the 3-D cross product: positive when `o` is to the left of `self`.
    #[inline]
    pub fn cross(self, o: V2) -> f64 {
        self.x * o.y - self.y * o.x
    }
    #[inline]
    pub fn norm2(self) -> f64 {
        self.dot(self)
    }
    #[inline]
    pub fn norm(self) -> f64 {
        self.norm2().sqrt()
    }
    /// `self` rotated by the angle whose cosine and sine are `c`, `s`.
    #[inline]
    pub fn rotate(self, c: f64, s: f64) -> V2 {
        V2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
    /// The left normal (`self` turned 90° counter-clockwise).
    #[inline]
    pub fn left(self) -> V2 {
        V2::new(-self.y, self.x)
    }
}

/// Where everything is: the robot's centre and heading (a unit vector), the box's and the
/// goal's centres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub robot: V2,
    pub heading: V2,
    pub box_at: V2,
    pub goal: V2,
}

impl Scene {
    /// The robot at the origin facing +x, the goal at `(goal_x, 0)`: the scene of the
    /// simulators' unit tests.
    pub fn along_x(box_at: V2, goal_x: f64) -> Scene {
        Scene {
            robot: V2::new(0.0, 0.0),
            heading: V2::new(1.0, 0.0),
            box_at,
            goal: V2::new(goal_x, 0.0),
        }
    }

    /// `p` in the robot's frame: (ahead, to the left).
    #[inline]
    pub fn local(&self, p: V2) -> (f64, f64) {
        let d = p.minus(self.robot);
        (d.dot(self.heading), self.heading.cross(d))
    }
}

/// How trials start (seed 001 §2.2.2: "the robot and the box are randomly placed"): the goal
/// at the origin, the box at a uniform distance in `box_distance` from it in a uniform
/// direction, the robot at a uniform distance in `robot_distance` from the box in a uniform
/// direction, heading uniform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    pub box_distance: [f64; 2],
    pub robot_distance: [f64; 2],
}

impl StartSpec {
    /// `field = value: rule` for a spec no scene can be drawn from.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        for (name, r) in
            [("box_distance", self.box_distance), ("robot_distance", self.robot_distance)]
        {
            if !(0.0 <= r[0] && r[0] <= r[1] && r[1] <= MAX_LENGTH) {
                return Err(format!(
                    "{field}.{name} = [{}, {}]: need 0 <= min <= max <= {MAX_LENGTH} (metres)",
                    r[0], r[1]
                ));
            }
        }
        Ok(())
    }

    /// A random scene.
    pub fn draw(&self, rng: &mut Xoshiro256PlusPlus) -> Scene {
        let tau = std::f64::consts::TAU;
        let mut between = |r: [f64; 2]| r[0] + (r[1] - r[0]) * rng.random::<f64>();
        let db = between(self.box_distance);
        let dr = between(self.robot_distance);
        let box_at = V2::unit(rng.random::<f64>() * tau).scale(db);
        let robot = box_at.plus(V2::unit(rng.random::<f64>() * tau).scale(dr));
        let heading = V2::unit(rng.random::<f64>() * tau);
        Scene { robot, heading, box_at, goal: V2::new(0.0, 0.0) }
    }
}
