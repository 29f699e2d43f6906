//! The eye's camera turret: one horizontal scan line of a colour image (seed 001 §3.3.2,
//! Fig. 9), rendered by casting one ray per pixel from the eye's centre and taking the
//! colour of the nearest surface: a white wall, the hand, the cylinder or the goal post.

use serde::{Deserialize, Serialize};

use super::ARENA;
use crate::geometry::{DVec2, Pose};

/// What a pixel shows. The paper uses "particular colors" so that recognising the hand and
/// the objects is trivial; the classes stand for those colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Colour {
    /// The arena's white walls.
    Wall,
    Hand,
    Cylinder,
    Goal,
}

/// The scan line's geometry.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Pixels of the scan line, left to right.
    pub pixels: usize,
    /// Horizontal field of view (radians).
    pub fov: f64,
}

impl Default for Camera {
    /// 400 pixels over 120°: a wide lens, so that the eye can keep the hand and the
    /// cylinder in one picture from a few decimetres away, with enough pixels that a
    /// cylinder 1 m away is still 5 pixels wide (width is what distances are assessed from).
    fn default() -> Self {
        Camera { pixels: 400, fov: 2.0 * std::f64::consts::FRAC_PI_3 }
    }
}

/// A round object the camera can see.
#[derive(Clone, Copy, Debug)]
pub struct Disc {
    pub centre: DVec2,
    pub radius: f64,
    pub colour: Colour,
}

impl Camera {
    /// The bearing of pixel `k`'s ray relative to the heading (positive: to the left).
    pub fn bearing(&self, k: usize) -> f64 {
        self.fov / 2.0 - (k as f64 + 0.5) * self.fov / self.pixels as f64
    }

    /// Angle covered by one pixel.
    pub fn pixel_angle(&self) -> f64 {
        self.fov / self.pixels as f64
    }

    /// Renders the scan line seen from `eye` among `discs`.
    pub fn render(&self, eye: &Pose, discs: &[Disc], out: &mut Vec<Colour>) {
        out.clear();
        let o = eye.position();
        for k in 0..self.pixels {
            let a = eye.theta + self.bearing(k);
            let d = DVec2::new(a.cos(), a.sin());
            let mut best = wall_distance(o, d);
            let mut colour = Colour::Wall;
            for disc in discs {
                if let Some(t) = ray_disc(o, d, disc.centre, disc.radius)
                    && t < best
                {
                    best = t;
                    colour = disc.colour;
                }
            }
            out.push(colour);
        }
    }
}

/// Distance along the unit ray `o + t·d` to the square arena's wall.
fn wall_distance(o: DVec2, d: DVec2) -> f64 {
    let exit = |p: f64, v: f64| {
        if v > 1e-12 {
            (ARENA - p) / v
        } else if v < -1e-12 {
            -p / v
        } else {
            f64::INFINITY
        }
    };
    exit(o.x, d.x).min(exit(o.y, d.y)).max(0.0)
}

/// First hit of the unit ray `o + t·d` (t > 0) on the circle around `c`.
fn ray_disc(o: DVec2, d: DVec2, c: DVec2, r: f64) -> Option<f64> {
    let oc = c - o;
    let along = oc.dot(d);
    let miss = oc.length_squared() - along * along;
    if along <= 0.0 || miss > r * r {
        return None;
    }
    let half = (r * r - miss).sqrt();
    let t = along - half;
    Some(if t > 0.0 { t } else { along + half })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_disc_ahead_fills_the_centre_pixels_with_the_right_width() {
        let cam = Camera::default();
        let eye = Pose::new(0.2, 0.5, 0.0);
        let disc = |x: f64| Disc { centre: DVec2::new(x, 0.5), radius: 0.03, colour: Colour::Hand };
        let mut line = Vec::new();
        let width = |x: f64, line: &mut Vec<Colour>| {
            cam.render(&eye, &[disc(x)], line);
            line.iter().filter(|&&c| c == Colour::Hand).count()
        };
        let (near, far) = (width(0.35, &mut line), width(0.8, &mut line));
        // Angular width 2·asin(r/d): 23.1° near (≈ 77 px), 5.7° far (≈ 19 px).
        assert!((75..=79).contains(&near), "{near}");
        assert!((18..=20).contains(&far), "{far}");
        cam.render(&eye, &[disc(0.8)], &mut line);
        assert_eq!(line[cam.pixels / 2], Colour::Hand);
        assert_eq!(line[0], Colour::Wall);
    }

    #[test]
    fn nearer_objects_occlude_and_objects_behind_are_unseen() {
        let cam = Camera::default();
        let eye = Pose::new(0.5, 0.5, std::f64::consts::FRAC_PI_2);
        let near = Disc { centre: DVec2::new(0.5, 0.6), radius: 0.02, colour: Colour::Cylinder };
        let far = Disc { centre: DVec2::new(0.5, 0.8), radius: 0.02, colour: Colour::Goal };
        let behind = Disc { centre: DVec2::new(0.5, 0.3), radius: 0.05, colour: Colour::Hand };
        let mut line = Vec::new();
        cam.render(&eye, &[far, behind, near], &mut line);
        assert_eq!(line[cam.pixels / 2], Colour::Cylinder);
        assert!(!line.contains(&Colour::Hand));
        // The far post peeks out on neither side of the nearer, wider-looking cylinder.
        assert!(!line.contains(&Colour::Goal));
    }
}
