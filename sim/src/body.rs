//! Movable rigid bodies (obstacles and boxes): their parry2d shape, pose and per-substep
//! scratch, built from an arena's [`BodyConfig`], and the read-only [`BodyView`] handed out for
//! rendering and task logic.

use crate::arena::{BodyConfig, ShapeConfig};
use crate::geometry::{DVec2, Pose, polygon_hull, rotate, v32, v64};
use crate::ids::BodyKind;
use parry2d::math::Vec2;
use parry2d::shape::{Ball, ConvexPolygon, Cuboid, Shape};

#[derive(Clone, Debug)]
pub(crate) enum Geom {
    Ball(Ball),
    Cuboid(Cuboid),
    Poly(ConvexPolygon),
}

impl Geom {
    pub(crate) fn shape(&self) -> &dyn Shape {
        match self {
            Geom::Ball(s) => s,
            Geom::Cuboid(s) => s,
            Geom::Poly(s) => s,
        }
    }
}

#[derive(Clone, Debug)]
pub(crate) struct Body {
    pub kind: BodyKind,
    pub index: usize,
    pub geom: Geom,
    pub pose: Pose,
    pub mass: f64,
    pub floor_friction: f64,
    pub fixed: bool,
    /// Squared radius of gyration about the centre of mass.
    pub rg2: f64,
    /// Radius of a circle around the pose origin containing the shape (broad phase).
    pub bound_r: f64,
    /// Outline in the local frame, for rendering.
    pub outline: Vec<DVec2>,
    // Per-substep scratch.
    pub push_force: f64,
    pub push_factor: f64,
    pub vel: DVec2,
    pub omega: f64,
    /// Moved during this substep (only moved bodies need wall/body overlap checks).
    pub moved: bool,
    /// Placed since the last substep (built or teleported): check its overlaps next substep.
    pub pending: bool,
}

/// A view of one obstacle or box, for rendering and task logic.
#[derive(Clone, Copy, Debug)]
pub struct BodyView<'a> {
    pub kind: BodyKind,
    /// Index within its kind's list in the arena config.
    pub index: usize,
    /// Pose of the body's centre of mass (for rects and circles: the configured centre).
    pub pose: Pose,
    pub config: &'a BodyConfig,
    pub(crate) outline: &'a [DVec2],
}

impl BodyView<'_> {
    /// Outline polygon in world coordinates (circles as 24-gons).
    pub fn outline(&self) -> Vec<[f64; 2]> {
        self.outline.iter().map(|p| self.pose.transform_point(*p)).map(|p| [p.x, p.y]).collect()
    }
}

impl Body {
    /// Builds a body from a validated config.
    pub(crate) fn new(kind: BodyKind, index: usize, cfg: &BodyConfig) -> Body {
        let angle = cfg.angle_deg.to_radians();
        let mut pose = Pose::new(cfg.position[0], cfg.position[1], angle);
        let (geom, rg2, outline) = match &cfg.shape {
            ShapeConfig::Circle { radius } => {
                let outline = (0..24)
                    .map(|i| {
                        rotate(DVec2::new(*radius, 0.0), i as f64 * std::f64::consts::TAU / 24.0)
                    })
                    .collect();
                (Geom::Ball(Ball::new(*radius as f32)), radius * radius / 2.0, outline)
            }
            ShapeConfig::Rect { width, height } => {
                let (hx, hy) = (width / 2.0, height / 2.0);
                let outline = vec![
                    DVec2::new(-hx, -hy),
                    DVec2::new(hx, -hy),
                    DVec2::new(hx, hy),
                    DVec2::new(-hx, hy),
                ];
                (
                    Geom::Cuboid(Cuboid::new(Vec2::new(hx as f32, hy as f32))),
                    (width * width + height * height) / 12.0,
                    outline,
                )
            }
            ShapeConfig::Polygon { points } => {
                // validate() guarantees a hull; re-centre it on its centre of mass so pushing
                // torques and rotations are about the right point.
                let hull = polygon_hull(points).expect("validated polygon");
                let mp = hull.mass_properties(1.0);
                let com = v64(mp.local_com);
                let local: Vec<DVec2> = hull.points().iter().map(|p| v64(*p) - com).collect();
                let centred =
                    ConvexPolygon::from_convex_polyline(local.iter().map(|p| v32(*p)).collect())
                        .unwrap_or(hull);
                let rg2 = (1.0 / mp.inv_principal_inertia as f64) * mp.inv_mass as f64;
                let p = pose.transform_point(com);
                pose.x = p.x;
                pose.y = p.y;
                (Geom::Poly(centred), rg2, local)
            }
        };
        let bound_r = outline.iter().map(|p: &DVec2| p.length()).fold(0.0, f64::max) + 1e-6;
        Body {
            kind,
            index,
            geom,
            pose,
            mass: cfg.mass,
            floor_friction: cfg.floor_friction,
            fixed: cfg.fixed,
            rg2,
            bound_r,
            outline,
            push_force: 0.0,
            push_factor: 0.0,
            vel: DVec2::ZERO,
            omega: 0.0,
            moved: false,
            // Configs may place bodies overlapping walls; let the first step resolve that.
            pending: true,
        }
    }
}
