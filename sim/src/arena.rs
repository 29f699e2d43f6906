//! Arena description as plain data: walls, movable obstacles, pushable boxes, lights and
//! physics constants. Other crates embed [`ArenaConfig`] in their TOML experiment files, so
//! every struct rejects unknown fields and [`ArenaConfig::validate`] names the bad field.
//!
//! Units: metres, kilograms, seconds; angles in config files are degrees (easier to edit).

use crate::error::{ConfigError, check};
use crate::geometry::{Bounds, DVec2, dv, polygon_hull};
use serde::{Deserialize, Serialize};

/// Complete description of a world without robots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArenaConfig {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub physics: PhysicsConfig,
    /// Static walls. At least one is needed so the world is bounded.
    pub walls: Vec<WallConfig>,
    /// Movable obstacles (the experimenter places them; a strong enough robot can push them).
    #[serde(default)]
    pub obstacles: Vec<BodyConfig>,
    /// Pushable boxes (same physics as obstacles; kept separate so tasks can tell them apart).
    #[serde(default)]
    pub boxes: Vec<BodyConfig>,
    #[serde(default)]
    pub lights: Vec<LightConfig>,
}

/// Integration and contact constants shared by all bodies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Physics substep in seconds. 10 ms keeps per-step motion (< 1 mm) far below any body size.
    pub time_step: f64,
    /// Coulomb coefficient between a robot's shell and walls/bodies/robots. It limits how fast
    /// the shell can slide tangentially and spin while pressed against something.
    pub wall_friction: f64,
    /// Fraction of the commanded angular velocity lost while touching a wall, an immovable body
    /// or a robot (the rubbing shell; the seed robot finds it "hard to turn" at walls). Applied
    /// on top of the Coulomb friction, which only acts while the robot presses into the contact.
    pub contact_spin_damping: f64,
    /// Position-correction passes per substep.
    pub solver_iterations: u32,
    /// Gravity (m/s²); only used to turn masses into floor-friction forces.
    pub gravity: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            time_step: 0.01,
            wall_friction: 0.6,
            contact_spin_damping: 0.5,
            solver_iterations: 4,
            gravity: 9.81,
        }
    }
}

/// A static wall: a polyline, or a polygon when `closed`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallConfig {
    pub points: Vec<[f64; 2]>,
    /// Connect the last point back to the first.
    #[serde(default)]
    pub closed: bool,
    /// This closed wall encloses the free space (robots are placed inside it). A closed wall that
    /// is not a boundary is a solid pillar (robots are placed outside it).
    #[serde(default)]
    pub boundary: bool,
}

/// Shape of an obstacle or box, in its local frame (origin = the body's position).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeConfig {
    Circle {
        radius: f64,
    },
    Rect {
        width: f64,
        height: f64,
    },
    /// Convex polygon; the convex hull of the points is used.
    Polygon {
        points: Vec<[f64; 2]>,
    },
}

/// A movable rigid body resting on the floor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyConfig {
    pub shape: ShapeConfig,
    pub position: [f64; 2],
    #[serde(default)]
    pub angle_deg: f64,
    /// kg
    pub mass: f64,
    /// Coulomb coefficient between the body and the floor.
    pub floor_friction: f64,
    /// Never moves (an obstacle glued to the floor).
    #[serde(default)]
    pub fixed: bool,
}

/// A point light on the floor plane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightConfig {
    pub position: [f64; 2],
    /// Relative brightness: 1.0 saturates a sensor facing it from 10 cm.
    pub intensity: f64,
}

impl ArenaConfig {
    /// Checks every field; the error names the first offending one (prefix `arena.`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = &self.physics;
        check::range("arena.physics.time_step", p.time_step, 1e-4, 0.05)?;
        check::range("arena.physics.wall_friction", p.wall_friction, 0.0, 10.0)?;
        check::range("arena.physics.contact_spin_damping", p.contact_spin_damping, 0.0, 1.0)?;
        if !(1..=32).contains(&p.solver_iterations) {
            return Err(ConfigError::new(
                "arena.physics.solver_iterations",
                p.solver_iterations,
                "must be in [1, 32]",
            ));
        }
        check::positive("arena.physics.gravity", p.gravity)?;
        if self.walls.is_empty() {
            return Err(ConfigError::new("arena.walls", "[]", "at least one wall is required"));
        }
        for (i, w) in self.walls.iter().enumerate() {
            let f = format!("arena.walls[{i}]");
            let min = if w.closed { 3 } else { 2 };
            if w.points.len() < min {
                return Err(ConfigError::new(
                    format!("{f}.points"),
                    w.points.len(),
                    format!("needs at least {min} points"),
                ));
            }
            for (j, q) in w.points.iter().enumerate() {
                check::point(&format!("{f}.points[{j}]"), *q)?;
            }
            for j in 1..w.points.len() {
                if dv(w.points[j]).distance(dv(w.points[j - 1])) < 1e-6 {
                    return Err(ConfigError::new(
                        format!("{f}.points[{j}]"),
                        w.points[j],
                        "repeats the previous point",
                    ));
                }
            }
            if w.boundary && !w.closed {
                return Err(ConfigError::new(
                    format!("{f}.boundary"),
                    true,
                    "a boundary wall must have closed = true",
                ));
            }
        }
        for (kind, list) in [("obstacles", &self.obstacles), ("boxes", &self.boxes)] {
            for (i, b) in list.iter().enumerate() {
                b.validate(&format!("arena.{kind}[{i}]"))?;
            }
        }
        for (i, l) in self.lights.iter().enumerate() {
            check::point(&format!("arena.lights[{i}].position"), l.position)?;
            check::non_negative(&format!("arena.lights[{i}].intensity"), l.intensity)?;
        }
        Ok(())
    }

    /// Bounding box of all walls.
    pub fn bounds(&self) -> Bounds {
        let mut min = [f64::INFINITY; 2];
        let mut max = [f64::NEG_INFINITY; 2];
        for p in self.walls.iter().flat_map(|w| w.points.iter()) {
            for k in 0..2 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        Bounds { min, max }
    }

    /// The seed paper's training environment (Nordin & Banzhaf, §5 / Fig. 6): about 90 × 70 cm,
    /// an irregular border with edges at different angles, a narrow dead-end notch cut into each
    /// corner (7 cm wide for a 5.5 cm robot: the robot can drive in, but hardly turn), and three
    /// movable obstacles in the open middle. Exact coordinates are our reconstruction.
    pub fn seed_arena() -> Self {
        // Corners counter-clockwise, with per-corner (chamfer before, chamfer after, notch width,
        // notch depth) in cm, all different so no two corners look alike to the sensors.
        let corners = [
            ([0.0, 0.0], 16.0, 20.0, 7.0, 10.0),
            ([90.0, 0.0], 22.0, 15.0, 7.5, 9.0),
            ([90.0, 70.0], 18.0, 18.0, 6.8, 11.0),
            ([0.0, 70.0], 15.0, 21.0, 7.2, 10.0),
        ];
        // Each edge is bent inward at one point so the border has varied angles.
        let kinks = [[50.0, 4.0], [86.0, 38.0], [38.0, 66.0], [3.5, 30.0]];
        let mut pts: Vec<[f64; 2]> = Vec::new();
        for k in 0..4 {
            let (c, a, b, w, d) = corners[k];
            let prev = corners[(k + 3) % 4].0;
            let next = corners[(k + 1) % 4].0;
            let c = dv(c);
            let dir_in = (c - dv(prev)).normalize();
            let dir_out = (dv(next) - c).normalize();
            let p_in = c - dir_in * a;
            let p_out = c + dir_out * b;
            let mid = (p_in + p_out) * 0.5;
            let u = (c - mid).normalize();
            let side = (p_in - mid).normalize();
            let mouth_a = mid + side * (w / 2.0);
            let mouth_b = mid - side * (w / 2.0);
            for q in [p_in, mouth_a, mouth_a + u * d, mouth_b + u * d, mouth_b, p_out] {
                pts.push([q.x / 100.0, q.y / 100.0]);
            }
            pts.push([kinks[k][0] / 100.0, kinks[k][1] / 100.0]);
        }
        let rect = |w: f64, h: f64, x: f64, y: f64, ang: f64| BodyConfig {
            shape: ShapeConfig::Rect { width: w, height: h },
            position: [x, y],
            angle_deg: ang,
            mass: 0.15,
            floor_friction: 0.4,
            fixed: false,
        };
        ArenaConfig {
            name: "nordin-banzhaf-training".into(),
            physics: PhysicsConfig::default(),
            walls: vec![WallConfig { points: pts, closed: true, boundary: true }],
            obstacles: vec![
                BodyConfig {
                    shape: ShapeConfig::Circle { radius: 0.03 },
                    position: [0.30, 0.43],
                    angle_deg: 0.0,
                    mass: 0.15,
                    floor_friction: 0.4,
                    fixed: false,
                },
                rect(0.10, 0.05, 0.58, 0.24, 25.0),
                rect(0.06, 0.06, 0.62, 0.50, 10.0),
            ],
            boxes: vec![],
            lights: vec![],
        }
    }

    /// An empty axis-aligned rectangular arena `[0,w] × [0,h]` (handy for tests).
    pub fn rectangle(width: f64, height: f64) -> Self {
        ArenaConfig {
            name: "rectangle".into(),
            physics: PhysicsConfig::default(),
            walls: vec![WallConfig {
                points: vec![[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]],
                closed: true,
                boundary: true,
            }],
            obstacles: vec![],
            boxes: vec![],
            lights: vec![],
        }
    }
}

impl Default for ArenaConfig {
    /// The seed training environment, see [`ArenaConfig::seed_arena`].
    fn default() -> Self {
        Self::seed_arena()
    }
}

impl BodyConfig {
    pub fn validate(&self, field: &str) -> Result<(), ConfigError> {
        match &self.shape {
            ShapeConfig::Circle { radius } => {
                check::range(&format!("{field}.shape.radius"), *radius, 1e-3, 10.0)?
            }
            ShapeConfig::Rect { width, height } => {
                check::range(&format!("{field}.shape.width"), *width, 1e-3, 10.0)?;
                check::range(&format!("{field}.shape.height"), *height, 1e-3, 10.0)?;
            }
            ShapeConfig::Polygon { points } => {
                for (j, q) in points.iter().enumerate() {
                    check::point(&format!("{field}.shape.points[{j}]"), *q)?;
                }
                if polygon_hull(points).is_none() {
                    return Err(ConfigError::new(
                        format!("{field}.shape.points"),
                        points,
                        "needs at least 3 points spanning a non-zero area",
                    ));
                }
            }
        }
        check::point(&format!("{field}.position"), self.position)?;
        check::finite(&format!("{field}.angle_deg"), self.angle_deg)?;
        check::positive(&format!("{field}.mass"), self.mass)?;
        check::range(&format!("{field}.floor_friction"), self.floor_friction, 0.0, 10.0)?;
        Ok(())
    }
}

/// Vertices of a wall's segments as point pairs (closing segment included).
pub(crate) fn wall_segments(w: &WallConfig) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
    let n = w.points.len();
    let count = if w.closed { n } else { n - 1 };
    (0..count).map(move |i| (dv(w.points[i]), dv(w.points[(i + 1) % n])))
}
