//! Small 2D geometry helpers: the public [`Pose`] type, conversions between the world's f64
//! state and parry2d's f32 query types, and polygon tests used by placement.

use parry2d::math::Vec2;
use parry2d::shape::{ConvexPolygon, Shape};
use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// Minimal f64 2D vector. The world keeps its state in f64 (parry2d's own vectors are f32) so
/// headings and positions do not drift over long runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DVec2 {
    pub x: f64,
    pub y: f64,
}

impl DVec2 {
    pub const ZERO: DVec2 = DVec2 { x: 0.0, y: 0.0 };
    pub const X: DVec2 = DVec2 { x: 1.0, y: 0.0 };
    pub const fn new(x: f64, y: f64) -> Self {
        DVec2 { x, y }
    }
    pub fn dot(self, o: DVec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    pub fn length(self) -> f64 {
        // Not hypot(): it is ~10x slower and the range here cannot overflow.
        self.dot(self).sqrt()
    }
    pub fn length_squared(self) -> f64 {
        self.dot(self)
    }
    pub fn distance(self, o: DVec2) -> f64 {
        (self - o).length()
    }
    pub fn normalize(self) -> DVec2 {
        self / self.length()
    }
    pub fn normalize_or(self, fallback: DVec2) -> DVec2 {
        let l = self.length();
        if l > 1e-15 && l.is_finite() { self / l } else { fallback }
    }
    pub fn min(self, o: DVec2) -> DVec2 {
        DVec2::new(self.x.min(o.x), self.y.min(o.y))
    }
    pub fn max(self, o: DVec2) -> DVec2 {
        DVec2::new(self.x.max(o.x), self.y.max(o.y))
    }
}

impl Add for DVec2 {
    type Output = DVec2;
    fn add(self, o: DVec2) -> DVec2 {
        DVec2::new(self.x + o.x, self.y + o.y)
    }
}
impl Sub for DVec2 {
    type Output = DVec2;
    fn sub(self, o: DVec2) -> DVec2 {
        DVec2::new(self.x - o.x, self.y - o.y)
    }
}
impl Mul<f64> for DVec2 {
    type Output = DVec2;
    fn mul(self, s: f64) -> DVec2 {
        DVec2::new(self.x * s, self.y * s)
    }
}
impl Div<f64> for DVec2 {
    type Output = DVec2;
    fn div(self, s: f64) -> DVec2 {
        DVec2::new(self.x / s, self.y / s)
    }
}
impl Neg for DVec2 {
    type Output = DVec2;
    fn neg(self) -> DVec2 {
        DVec2::new(-self.x, -self.y)
    }
}
impl AddAssign for DVec2 {
    fn add_assign(&mut self, o: DVec2) {
        *self = *self + o;
    }
}
impl SubAssign for DVec2 {
    fn sub_assign(&mut self, o: DVec2) {
        *self = *self - o;
    }
}

/// Position (metres) and heading (radians, counter-clockwise from +x) of a body.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose { x, y, theta }
    }
    pub fn position(&self) -> DVec2 {
        DVec2::new(self.x, self.y)
    }
    /// Unit vector along the heading.
    pub fn heading(&self) -> DVec2 {
        DVec2::new(self.theta.cos(), self.theta.sin())
    }
    /// Maps a point from this pose's local frame to the world frame.
    pub fn transform_point(&self, p: DVec2) -> DVec2 {
        rotate(p, self.theta) + self.position()
    }
    pub(crate) fn to_parry(self) -> parry2d::math::Pose {
        parry2d::math::Pose::new(Vec2::new(self.x as f32, self.y as f32), self.theta as f32)
    }
    pub(crate) fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

pub(crate) fn rotate(v: DVec2, a: f64) -> DVec2 {
    let (s, c) = a.sin_cos();
    DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// Counter-clockwise perpendicular.
pub(crate) fn perp(v: DVec2) -> DVec2 {
    DVec2::new(-v.y, v.x)
}

pub(crate) fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

pub(crate) fn v32(v: DVec2) -> Vec2 {
    Vec2::new(v.x as f32, v.y as f32)
}

pub(crate) fn v64(v: Vec2) -> DVec2 {
    DVec2::new(v.x as f64, v.y as f64)
}

pub(crate) fn dv(p: [f64; 2]) -> DVec2 {
    DVec2::new(p[0], p[1])
}

/// Wraps an angle into (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r <= -std::f64::consts::PI {
        r += two_pi;
    } else if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

/// Even-odd point-in-polygon test (the polygon is implicitly closed).
pub fn point_in_polygon(p: DVec2, poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = poly.len();
    if n < 3 {
        return false;
    }
    let mut j = n - 1;
    for i in 0..n {
        let (pi, pj) = (dv(poly[i]), dv(poly[j]));
        if (pi.y > p.y) != (pj.y > p.y) {
            let x = pj.x + (p.y - pj.y) * (pi.x - pj.x) / (pi.y - pj.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Convex hull of `points` as a parry2d polygon, or `None` when it has fewer than 3 vertices
/// or (numerically) no area.
pub(crate) fn polygon_hull(points: &[[f64; 2]]) -> Option<ConvexPolygon> {
    let pts: Vec<Vec2> = points.iter().map(|p| v32(dv(*p))).collect();
    let hull = ConvexPolygon::from_convex_hull(&pts)?;
    let area = hull.mass_properties(1.0).mass();
    (hull.points().len() >= 3 && area > 1e-10).then_some(hull)
}

/// Axis-aligned bounding box in world coordinates (metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

impl Bounds {
    pub fn width(&self) -> f64 {
        self.max[0] - self.min[0]
    }
    pub fn height(&self) -> f64 {
        self.max[1] - self.min[1]
    }
}
