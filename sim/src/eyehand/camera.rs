//! The eye's camera turret: one horizontal scan line of a colour image (seed 001 §3.3.2,
//! Fig. 9), rendered by casting one ray per pixel from the eye's centre and taking the
//! colour of the nearest surface: a white wall, the hand, the cylinder or the goal post.
//! The hand's front half — its gripper turret — has a colour of its own, so that the eye
//! can tell which way the hand faces (a camera on a real Khepera sees the turret too).

use serde::{Deserialize, Serialize};

use crate::geometry::{DVec2, Pose, cross, perp};

/// What a pixel shows. The paper uses "particular colors" so that recognising the hand and
/// the objects is trivial; the classes stand for those colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Colour {
    /// The arena's white walls.
    Wall,
    Hand,
    Cylinder,
    Goal,
    /// The hand's front half (the gripper turret).
    Gripper,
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
    /// A unit vector: the half of the disc facing it is drawn in [`Colour::Gripper`].
    pub front: Option<DVec2>,
}

impl Disc {
    /// The colour of the disc's surface point `p`.
    fn colour_at(&self, p: DVec2) -> Colour {
        match self.front {
            Some(h) if (p - self.centre).dot(h) > 0.0 => Colour::Gripper,
            _ => self.colour,
        }
    }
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
        // Ray directions by repeated rotation by one pixel's angle: one sin/cos per picture
        // instead of one per pixel (400 steps keep the error near 1e-13 rad).
        let a0 = eye.theta + self.bearing(0);
        let mut d = DVec2::new(a0.cos(), a0.sin());
        let (s, c) = (-self.pixel_angle()).sin_cos();
        for _ in 0..self.pixels {
            // Walls are behind everything in the arena: a ray that hits no disc sees a wall.
            let mut best = f64::INFINITY;
            let mut colour = Colour::Wall;
            for disc in discs {
                if let Some(t) = ray_disc(o, d, disc.centre, disc.radius)
                    && t < best
                {
                    best = t;
                    colour = disc.colour_at(o + d * t);
                }
            }
            out.push(colour);
            d = DVec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
        }
    }
}

/// What [`Camera::blobs_with`] keeps from one picture to the next: the rotation by one
/// pixel's angle (sine, cosine), and for each of the first [`REMEMBERED`] discs where it
/// lies seen from the eye's position. A trial takes millions of pictures, and between two
/// of them usually only one body moved or the eye only turned on the spot: the direction
/// (`atan2`) and half-width (`asin`) of a disc depend on the eye's position and the disc's
/// centre alone, so they are computed again only when one of those changed (the same
/// values, so the same pixels).
#[derive(Clone, Debug, PartialEq)]
pub struct Lens {
    rotation: (f64, f64),
    sight: [Option<Sight>; REMEMBERED],
    /// The last angle [`Lens::direction`] was asked for and its unit vector.
    direction: Option<(f64, DVec2)>,
}

impl Lens {
    /// The unit vector `(cos a, sin a)` of angle `a` ([`Pose::heading`]'s values),
    /// remembered for the last angle asked: a trial's pictures mostly show a hand that did
    /// not turn since the last one.
    pub fn direction(&mut self, a: f64) -> DVec2 {
        match self.direction {
            Some((seen, d)) if seen.to_bits() == a.to_bits() => d,
            _ => {
                let d = DVec2::new(a.cos(), a.sin());
                self.direction = Some((a, d));
                d
            }
        }
    }
}

/// Discs whose [`Sight`] a [`Lens`] remembers (the eye-hand world has three).
pub const REMEMBERED: usize = 4;

/// Where one disc lies seen from one eye position.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sight {
    eye: DVec2,
    centre: DVec2,
    radius: f64,
    dist: f64,
    /// Direction of the centre from the eye (`atan2`, world frame).
    direction: f64,
    /// `asin(radius / dist)`.
    half: f64,
}

impl Sight {
    fn of(eye: DVec2, disc: &Disc) -> Sight {
        let v = disc.centre - eye;
        let dist = v.length();
        let (direction, half) = if dist <= disc.radius {
            (0.0, 0.0)
        } else {
            (v.y.atan2(v.x), (disc.radius / dist).asin())
        };
        Sight { eye, centre: disc.centre, radius: disc.radius, dist, direction, half }
    }
}

/// What the scan line shows of one disc: its pixels (how many, the sum of their indices)
/// and the first and last of them; of those, the pixels of its front half (a disc with a
/// [`Disc::front`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Blob {
    pub pixels: usize,
    pub index_sum: usize,
    pub first: usize,
    pub last: usize,
    pub front_pixels: usize,
    pub front_sum: usize,
}

impl Blob {
    fn add(&mut self, k: usize) {
        self.add_range(k, k);
    }

    /// Adds pixels `a..=b`, which lie after every pixel already added.
    fn add_range(&mut self, a: usize, b: usize) {
        if self.pixels == 0 {
            self.first = a;
        }
        self.pixels += b - a + 1;
        self.index_sum += (a + b) * (b - a + 1) / 2;
        self.last = b;
    }

    /// First and last pixel, if any.
    pub fn range(&self) -> Option<(usize, usize)> {
        (self.pixels > 0).then_some((self.first, self.last))
    }

    /// Pixel `k`, one of the disc's, shows its front half.
    fn add_front(&mut self, k: usize) {
        self.add_front_range(k, k);
    }

    /// Pixels `a..=b` (none if `a > b`) show the disc's front half.
    fn add_front_range(&mut self, a: usize, b: usize) {
        if a <= b {
            self.front_pixels += b - a + 1;
            self.front_sum += (a + b) * (b - a + 1) / 2;
        }
    }
}

/// `x.ceil() as i64` for the pixel coordinates of a scan line (|x| far below 2^52), without
/// the library call (the build targets baseline x86-64, which has no rounding instruction).
fn ceil_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) < x { t + 1 } else { t }
}

/// `x.floor() as i64`, likewise.
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t - 1 } else { t }
}

impl Camera {
    /// The pixels of each disc in the scan line, as [`Camera::render`] would draw them, in
    /// time independent of the pixels the discs cover: each disc covers the pixels whose
    /// bearing is within `asin(r / d)` of its centre's (a range found by arithmetic), the
    /// front half of a disc is the pixels on one side of the ray through the visible end of
    /// its front-back diameter, and where two discs that do not intersect cover the same
    /// pixels, the nearer covers all of them (one ray decides which); where two intersect
    /// (the held cylinder in the gripper), the rays through their common points cut the
    /// shared pixels into pieces that one disc covers. Only where the eye stands inside a
    /// disc, or more than two discs share pixels, a ray per pixel decides. Equal to the drawn line up to rays within rounding of an edge (test
    /// `blobs_count_the_pixels_render_draws`). Needs a field of view of at most 180°.
    pub fn blobs<const N: usize>(&self, eye: &Pose, discs: &[Disc; N]) -> [Blob; N] {
        self.blobs_with(&mut self.lens(), eye, discs)
    }

    /// What [`Camera::blobs`] needs of the camera beyond its fields, to be kept for many
    /// pictures: a trial takes millions of pictures with one camera.
    pub fn lens(&self) -> Lens {
        Lens {
            rotation: (-self.pixel_angle()).sin_cos(),
            sight: [None; REMEMBERED],
            direction: None,
        }
    }

    /// Pixel coordinate of bearing `beta` (relative to the heading): pixel `k` lies left of
    /// it (a larger bearing) exactly when `k` is below it.
    fn coordinate(&self, beta: f64) -> f64 {
        (self.fov / 2.0 - beta) / self.pixel_angle() - 0.5
    }

    /// [`Camera::blobs`] with a [`Camera::lens`] kept from earlier pictures.
    pub fn blobs_with<const N: usize>(
        &self,
        lens: &mut Lens,
        eye: &Pose,
        discs: &[Disc; N],
    ) -> [Blob; N] {
        let o = eye.position();
        let pa = self.pixel_angle();
        let n = self.pixels as i64;
        // Pixel index range of each disc (empty: lo > hi).
        let ranges: [(i64, i64); N] = std::array::from_fn(|i| {
            let fresh = |s: &Sight| {
                s.eye == o && s.centre == discs[i].centre && s.radius == discs[i].radius
            };
            let sight = match lens.sight.get_mut(i) {
                Some(Some(s)) if fresh(s) => *s,
                Some(slot) => *slot.insert(Sight::of(o, &discs[i])),
                None => Sight::of(o, &discs[i]),
            };
            if sight.dist <= discs[i].radius {
                return (0, n - 1);
            }
            let beta = super::wrap(sight.direction - eye.theta);
            // Pixel k's bearing is fov/2 − (k + 0.5)·pa.
            let lo = ceil_i64((self.fov / 2.0 - beta - sight.half) / pa - 0.5);
            let hi = floor_i64((self.fov / 2.0 - beta + sight.half) / pa - 0.5);
            (lo.max(0), hi.min(n - 1))
        });
        let mut out = [Blob::default(); N];
        let (lo, hi) = ranges
            .iter()
            .filter(|r| r.0 <= r.1)
            .fold((n, -1), |(a, b), r| (a.min(r.0), b.max(r.1)));
        if lo > hi {
            return out;
        }
        // Segments between range ends are covered by a fixed set of discs: one disc takes
        // its segment whole; where several overlap, the nearer one does (discs apart) or a
        // ray per pixel decides (discs that intersect).
        // On the stack for a few discs (a trial takes millions of pictures).
        let (mut stack, mut heap) = ([0i64; 16], Vec::new());
        let cuts: &mut [i64] = if 2 * N <= stack.len() {
            &mut stack[..]
        } else {
            heap.resize(2 * N, 0);
            &mut heap[..]
        };
        let mut len = 0;
        for r in ranges.iter().filter(|r| r.0 <= r.1) {
            cuts[len] = r.0;
            cuts[len + 1] = r.1 + 1;
            len += 2;
        }
        cuts[..len].sort_unstable();
        let mut kept = 0;
        for i in 0..len {
            if kept == 0 || cuts[i] != cuts[kept - 1] {
                cuts[kept] = cuts[i];
                kept += 1;
            }
        }
        let cuts = &cuts[..kept];
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1] - 1);
            let covers = |r: &(i64, i64)| r.0 <= a && b <= r.1;
            let mut covering = (0..N).filter(|&i| covers(&ranges[i]));
            let (first, second) = (covering.next(), covering.next());
            // Pieces of the segment and the disc that covers each (none: a ray per pixel).
            let (mut pieces, mut count) = ([(0i64, 0i64, 0usize); 3], 0);
            match (first, second, covering.next()) {
                (None, ..) => continue,
                (Some(i), None, _) => (pieces[0], count) = ((a, b, i), 1),
                (Some(i), Some(j), None) => {
                    if let Some((ps, n)) = self.pair(eye, &discs[i], &discs[j], a, b) {
                        for (k, &(pa, pb, near)) in ps[..n].iter().enumerate() {
                            pieces[k] = (pa, pb, [i, j][near]);
                        }
                        count = n;
                    }
                }
                _ => {}
            }
            if count == 0 {
                self.ray_per_pixel(lens, eye, discs, &ranges, a as usize, b as usize, &mut out);
            }
            for &(pa, pb, i) in &pieces[..count] {
                let (ua, ub) = (pa as usize, pb as usize);
                out[i].add_range(ua, ub);
                if discs[i].front.is_some() {
                    self.front_pixels(lens, eye, &discs[i], ua, ub, &mut out[i]);
                }
            }
        }
        out
    }

    /// Pixels `a..=b`, which discs `p` and `q` both cover, as pieces each covered by the
    /// nearer of the two (0: `p`, 1: `q`), with one ray per piece; `None` when that cannot
    /// be told so (the eye inside a disc, one disc inside the other, a ray within rounding
    /// of an edge). Apart, one is nearer for all the pixels ([`Camera::nearer`]); where
    /// they intersect, which is nearer changes only at the rays through the two circles'
    /// common points (where the first hits on both coincide), so those rays cut the
    /// segment into at most three pieces.
    fn pair(&self, eye: &Pose, p: &Disc, q: &Disc, a: i64, b: i64) -> Option<(Pieces, usize)> {
        let o = eye.position();
        let outside = |d: &Disc| d.centre.distance(o) > d.radius;
        if !outside(p) || !outside(q) {
            return None;
        }
        let mut pieces = [(a, b, 0usize); 3];
        if apart(o, p, q) {
            pieces[0].2 = self.nearer(eye, p, q, (a + b) / 2)?;
            return Some((pieces, 1));
        }
        let v = q.centre - p.centre;
        let d = v.length();
        if d <= (p.radius - q.radius).abs() {
            return None;
        }
        // The common points: at `l` along the line of centres from p's, `h` off it.
        let l = (p.radius * p.radius - q.radius * q.radius + d * d) / (2.0 * d);
        let h = (p.radius * p.radius - l * l).max(0.0).sqrt();
        let (base, off) = (p.centre + v * (l / d), perp(v) * (h / d));
        let mut cuts = [base + off, base - off].map(|x| {
            let u = x - o;
            // The first pixel right of the ray through the point.
            ceil_i64(self.coordinate(super::wrap(u.y.atan2(u.x) - eye.theta)))
        });
        cuts.sort_unstable();
        let mut n = 0;
        let mut start = a;
        for cut in cuts.into_iter().chain([b + 1]) {
            if cut > start && cut <= b + 1 {
                pieces[n] = (start, cut - 1, self.nearer(eye, p, q, (start + cut - 1) / 2)?);
                n += 1;
                start = cut;
            }
        }
        Some((pieces, n))
    }

    /// Of two discs that do not intersect and whose ranges both cover pixel `k`, which one
    /// (0 or 1) its ray meets first: for all the pixels they both cover the same one (a
    /// line separates them, and a ray from the eye crosses it once). `None` when the ray
    /// misses one of them (an edge within rounding).
    fn nearer(&self, eye: &Pose, a: &Disc, b: &Disc, k: i64) -> Option<usize> {
        let a0 = eye.theta + self.bearing(k as usize);
        let d = DVec2::new(a0.cos(), a0.sin());
        let o = eye.position();
        let ta = ray_disc(o, d, a.centre, a.radius)?;
        let tb = ray_disc(o, d, b.centre, b.radius)?;
        Some(usize::from(tb < ta))
    }

    /// Pixels `a..=b`, covered by several discs of which some intersect: the nearest hit of
    /// each pixel's ray.
    #[allow(clippy::too_many_arguments)]
    fn ray_per_pixel<const N: usize>(
        &self,
        lens: &Lens,
        eye: &Pose,
        discs: &[Disc; N],
        ranges: &[(i64, i64); N],
        a: usize,
        b: usize,
        out: &mut [Blob; N],
    ) {
        let o = eye.position();
        let (s, c) = lens.rotation;
        let a0 = eye.theta + self.bearing(a);
        let mut d = DVec2::new(a0.cos(), a0.sin());
        for k in a..=b {
            let mut owner = None;
            let mut best = f64::INFINITY;
            for (i, r) in ranges.iter().enumerate() {
                if r.0 <= a as i64
                    && b as i64 <= r.1
                    && let Some(t) = ray_disc(o, d, discs[i].centre, discs[i].radius)
                    && t < best
                {
                    best = t;
                    owner = Some(i);
                }
            }
            if let Some(i) = owner {
                out[i].add(k);
                if discs[i].colour_at(o + d * best) == Colour::Gripper {
                    out[i].add_front(k);
                }
            }
            d = DVec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
        }
    }

    /// Adds to `blob` those of pixels `a..=b` (all the disc's) whose ray meets the disc's
    /// front half. The visible arc of a disc (seen from outside) holds at most one end of
    /// its front-back diameter, the points `centre ± radius·front⊥`; where it holds one,
    /// the front pixels are those on its side of that end's ray (the side the front
    /// direction, tangent there, points to), else all or none (as the point nearest the
    /// eye). An eye inside the disc tests every pixel's ray.
    fn front_pixels(
        &self,
        lens: &Lens,
        eye: &Pose,
        disc: &Disc,
        a: usize,
        b: usize,
        blob: &mut Blob,
    ) {
        let Some(h) = disc.front else { return };
        let o = eye.position();
        let w = o - disc.centre;
        if w.length_squared() <= disc.radius * disc.radius {
            let (s, c) = lens.rotation;
            let a0 = eye.theta + self.bearing(a);
            let mut d = DVec2::new(a0.cos(), a0.sin());
            for k in a..=b {
                if shows_front(o, d, disc) {
                    blob.add_front(k);
                }
                d = DVec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
            }
            return;
        }
        let across = perp(h);
        let side = across.dot(w);
        if side.abs() <= disc.radius {
            // No end of the diameter in view: the arc is all front or all back.
            if h.dot(w) > 0.0 {
                blob.add_front_range(a, b);
            }
            return;
        }
        let u = disc.centre + across * disc.radius.copysign(side) - o;
        let x = self.coordinate(super::wrap(u.y.atan2(u.x) - eye.theta));
        if cross(u, h) > 0.0 {
            // The front lies left of the end's ray: pixels below x.
            let last = (ceil_i64(x) - 1).min(b as i64);
            if last >= a as i64 {
                blob.add_front_range(a, last as usize);
            }
        } else {
            let first = (floor_i64(x) + 1).max(a as i64);
            if first <= b as i64 {
                blob.add_front_range(first as usize, b);
            }
        }
    }
}

/// Pieces of a segment (first pixel, last pixel, which disc covers it), at most three.
type Pieces = [(i64, i64, usize); 3];

/// Two discs that do not intersect (or touch), both seen from outside: from inside a disc
/// (the eye can stand on the goal post) a ray meets it only ahead of its centre.
fn apart(o: DVec2, a: &Disc, b: &Disc) -> bool {
    let outside = |d: &Disc| d.centre.distance(o) > d.radius;
    a.centre.distance(b.centre) > a.radius + b.radius && outside(a) && outside(b)
}

/// Does pixel ray `d` from `o` meet `disc` on its front half?
fn shows_front(o: DVec2, d: DVec2, disc: &Disc) -> bool {
    ray_disc(o, d, disc.centre, disc.radius)
        .is_some_and(|t| disc.colour_at(o + d * t) == Colour::Gripper)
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
        let disc = |x: f64| Disc {
            centre: DVec2::new(x, 0.5),
            radius: 0.03,
            colour: Colour::Hand,
            front: None,
        };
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
    fn blobs_count_the_pixels_render_draws() {
        use rand::{RngExt, SeedableRng};
        let cam = Camera::default();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(12);
        let colours = [Colour::Hand, Colour::Cylinder, Colour::Goal];
        let mut line = Vec::new();
        // Discs in view, hands with front and back, pixels two discs both cover (apart,
        // intersecting).
        let (mut seen, mut fronts, mut shared) = (0, 0, [0, 0]);
        for k in 0..6000 {
            let mut p = || DVec2::new(rng.random_range(0.05..0.95), rng.random_range(0.05..0.95));
            let (a, mut b, c) = (p(), p(), p());
            let eye = Pose::new(
                rng.random_range(0.05..0.95),
                rng.random_range(0.05..0.95),
                rng.random_range(-3.2..3.2),
            );
            let facing = rng.random_range(-3.2..3.2f64);
            let h = DVec2::new(facing.cos(), facing.sin());
            if k % 2 == 1 {
                // The cylinder held in the gripper: it intersects the hand.
                b = a + h * 0.0375;
            }
            let discs = [
                Disc { centre: a, radius: 0.0275, colour: colours[0], front: Some(h) },
                Disc { centre: b, radius: 0.015, colour: colours[1], front: None },
                Disc { centre: c, radius: 0.015, colour: colours[2], front: None },
            ];
            if discs.iter().any(|d| d.centre.distance(eye.position()) <= d.radius) {
                continue;
            }
            cam.render(&eye, &discs, &mut line);
            let blobs = cam.blobs(&eye, &discs);
            let gripper: Vec<usize> =
                (0..line.len()).filter(|&k| line[k] == Colour::Gripper).collect();
            assert_eq!(blobs[0].front_pixels, gripper.len(), "eye {eye:?} {discs:?}");
            assert_eq!(blobs[0].front_sum, gripper.iter().sum::<usize>());
            fronts += usize::from(!gripper.is_empty() && gripper.len() < blobs[0].pixels);
            for (i, colour) in colours.iter().enumerate() {
                let ks: Vec<usize> = (0..line.len())
                    .filter(|&k| line[k] == *colour || (i == 0 && line[k] == Colour::Gripper))
                    .collect();
                let b = blobs[i];
                assert_eq!(b.pixels, ks.len(), "disc {i} eye {eye:?} {discs:?}");
                assert_eq!(b.index_sum, ks.iter().sum::<usize>());
                if let (Some(f), Some(l)) = (ks.first(), ks.last()) {
                    assert_eq!((b.first, b.last), (*f, *l));
                    seen += 1;
                }
            }
            let in_range = |d: &Disc, k: usize| {
                let v = d.centre - eye.position();
                let off = crate::geometry::wrap_angle(v.y.atan2(v.x) - eye.theta - cam.bearing(k));
                off.abs() < (d.radius / v.length()).asin()
            };
            for (i, j) in [(0, 1), (0, 2), (1, 2)] {
                if (0..cam.pixels).any(|k| in_range(&discs[i], k) && in_range(&discs[j], k)) {
                    shared[usize::from(!apart(eye.position(), &discs[i], &discs[j]))] += 1;
                }
            }
        }
        assert!(seen > 2000, "{seen} discs in view");
        assert!(fronts > 200, "{fronts} hands seen with front and back");
        assert!(shared[0] > 100 && shared[1] > 500, "{shared:?} pairs sharing pixels");
    }

    #[test]
    fn analytic_front_equals_every_pixel_tested() {
        use rand::{RngExt, SeedableRng};
        let cam = Camera::default();
        let lens = cam.lens();
        let (s, c) = lens.rotation;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(19);
        let (mut split, mut checked) = (0, 0);
        for _ in 0..20_000 {
            let eye = Pose::new(0.5, 0.5, rng.random_range(-3.2..3.2));
            let (dist, bearing) = (rng.random_range(0.03..1.0), rng.random_range(-1.0..1.0f64));
            let at = eye.theta + bearing;
            let facing = rng.random_range(-3.2..3.2f64);
            let disc = Disc {
                centre: eye.position() + DVec2::new(at.cos(), at.sin()) * dist,
                radius: 0.0275,
                colour: Colour::Hand,
                front: Some(DVec2::new(facing.cos(), facing.sin())),
            };
            // The disc's pixels as `blobs` finds them, and sub-segments of them (a segment
            // another disc cuts short).
            let Some((lo, hi)) = cam.blobs(&eye, &[disc])[0].range() else { continue };
            let a = rng.random_range(lo..=hi);
            let b = rng.random_range(a..=hi);
            for (a, b) in [(lo, hi), (a, b)] {
                let mut analytic = Blob::default();
                cam.front_pixels(&lens, &eye, &disc, a, b, &mut analytic);
                let mut every = Blob::default();
                let a0 = eye.theta + cam.bearing(a);
                let mut d = DVec2::new(a0.cos(), a0.sin());
                for k in a..=b {
                    if shows_front(eye.position(), d, &disc) {
                        every.add_front(k);
                    }
                    d = DVec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
                }
                assert_eq!(analytic, every, "eye {eye:?} disc {disc:?} pixels {a}..={b}");
                checked += 1;
                split += usize::from(every.front_pixels > 0 && every.front_pixels <= b - a);
            }
        }
        assert!(checked > 10_000 && split > 2000, "{checked} segments, {split} split");
    }

    #[test]
    fn a_kept_lens_gives_the_pictures_of_a_fresh_one() {
        use rand::{RngExt, SeedableRng};
        // A sequence of pictures in which one thing changes at a time (the eye turns or
        // moves, the hand moves, the cylinder moves): what a trial does.
        let cam = Camera::default();
        let mut lens = cam.lens();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(23);
        let mut p = || DVec2::new(rng.random_range(0.05..0.95), rng.random_range(0.05..0.95));
        let mut eye = Pose::new(0.5, 0.5, 0.3);
        let mut discs = [
            Disc { centre: p(), radius: 0.0275, colour: Colour::Hand, front: Some(DVec2::X) },
            Disc { centre: p(), radius: 0.015, colour: Colour::Cylinder, front: None },
            Disc { centre: p(), radius: 0.015, colour: Colour::Goal, front: None },
        ];
        let mut seen = 0;
        for k in 0..3000 {
            match k % 4 {
                0 => eye.theta = crate::geometry::wrap_angle(eye.theta + 0.52),
                1 => (eye.x, eye.y) = (0.2 + 0.6 * (k as f64 * 0.37).sin().abs(), 0.4),
                2 => discs[0].centre = p(),
                _ => discs[1].centre = p(),
            }
            let kept = cam.blobs_with(&mut lens, &eye, &discs);
            assert_eq!(kept, cam.blobs(&eye, &discs), "picture {k}");
            seen += kept.iter().filter(|b| b.pixels > 0).count();
        }
        assert!(seen > 1000, "{seen} discs in view");
    }

    #[test]
    fn nearer_objects_occlude_and_objects_behind_are_unseen() {
        let cam = Camera::default();
        let eye = Pose::new(0.5, 0.5, std::f64::consts::FRAC_PI_2);
        let disc = |y: f64, radius: f64, colour: Colour| Disc {
            centre: DVec2::new(0.5, y),
            radius,
            colour,
            front: None,
        };
        let near = disc(0.6, 0.02, Colour::Cylinder);
        let far = disc(0.8, 0.02, Colour::Goal);
        let behind = disc(0.3, 0.05, Colour::Hand);
        let mut line = Vec::new();
        cam.render(&eye, &[far, behind, near], &mut line);
        assert_eq!(line[cam.pixels / 2], Colour::Cylinder);
        assert!(!line.contains(&Colour::Hand));
        // The far post peeks out on neither side of the nearer, wider-looking cylinder.
        assert!(!line.contains(&Colour::Goal));
    }

    #[test]
    fn the_front_half_shows_which_way_the_hand_faces() {
        // Eye at the origin looking along +x, hand 40 cm ahead. Facing the eye: all front;
        // facing away: no front; facing +y (the eye's left): the front on the left half.
        let cam = Camera::default();
        let eye = Pose::new(0.1, 0.5, 0.0);
        let blob = |facing: f64| {
            let front = Some(DVec2::new(facing.cos(), facing.sin()));
            let hand =
                Disc { centre: DVec2::new(0.5, 0.5), radius: 0.0275, colour: Colour::Hand, front };
            cam.blobs(&eye, &[hand])[0]
        };
        let pi = std::f64::consts::PI;
        let towards = blob(pi);
        assert_eq!(towards.front_pixels, towards.pixels);
        assert_eq!(blob(0.0).front_pixels, 0);
        let left = blob(pi / 2.0);
        let centre = |sum: usize, n: usize| sum as f64 / n as f64;
        assert!(left.front_pixels * 3 > left.pixels && left.front_pixels * 3 < 2 * left.pixels);
        // Left in the image is the low pixel indices.
        assert!(centre(left.front_sum, left.front_pixels) < centre(left.index_sum, left.pixels));
    }
}
