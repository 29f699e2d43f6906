//! The eye's camera turret: one horizontal scan line of a colour image (seed 001 §3.3.2,
//! Fig. 9), rendered by casting one ray per pixel from the eye's centre and taking the
//! colour of the nearest surface: a white wall, the hand, the cylinder or the goal post.
//! The hand's front half — its gripper turret — has a colour of its own, so that the eye
//! can tell which way the hand faces (a camera on a real Khepera sees the turret too).

use serde::{Deserialize, Serialize};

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

/// The rotation by one pixel's angle (sine, cosine) of a [`Camera`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    rotation: (f64, f64),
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
        self.front_pixels += 1;
        self.front_sum += k;
    }
}

impl Camera {
    /// The pixels of each disc in the scan line, as [`Camera::render`] would draw them, in
    /// time proportional to the pixels the discs cover rather than to the line: each disc
    /// covers the pixels whose bearing is within `asin(r / d)` of its centre's (a range
    /// found by arithmetic), and only pixels that two discs cover need a ray to decide which
    /// is nearer. Needs a field of view of at most 180°.
    pub fn blobs<const N: usize>(&self, eye: &Pose, discs: &[Disc; N]) -> [Blob; N] {
        self.blobs_with(&self.lens(), eye, discs)
    }

    /// What [`Camera::blobs`] needs of the camera beyond its fields, computed once: a trial
    /// takes millions of pictures with one camera.
    pub fn lens(&self) -> Lens {
        Lens { rotation: (-self.pixel_angle()).sin_cos() }
    }

    /// [`Camera::blobs`] with this camera's [`Camera::lens`], computed beforehand.
    pub fn blobs_with<const N: usize>(
        &self,
        lens: &Lens,
        eye: &Pose,
        discs: &[Disc; N],
    ) -> [Blob; N] {
        let o = eye.position();
        let pa = self.pixel_angle();
        let n = self.pixels as i64;
        // Pixel index range of each disc (empty: lo > hi).
        let ranges: [(i64, i64); N] = std::array::from_fn(|i| {
            let v = discs[i].centre - o;
            let dist = v.length();
            if dist <= discs[i].radius {
                return (0, n - 1);
            }
            let beta = crate::geometry::wrap_angle(v.y.atan2(v.x) - eye.theta);
            let alpha = (discs[i].radius / dist).asin();
            // Pixel k's bearing is fov/2 − (k + 0.5)·pa.
            let lo = ((self.fov / 2.0 - beta - alpha) / pa - 0.5).ceil() as i64;
            let hi = ((self.fov / 2.0 - beta + alpha) / pa - 0.5).floor() as i64;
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
        // its segment whole; where several overlap, a ray per pixel decides.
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
        let (s, c) = lens.rotation;
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1] - 1);
            let covers = |r: &(i64, i64)| r.0 <= a && b <= r.1;
            match ranges.iter().filter(|r| covers(r)).count() {
                0 => {}
                1 => {
                    let i = ranges.iter().position(covers).expect("one covers");
                    out[i].add_range(a as usize, b as usize);
                    if discs[i].front.is_some() {
                        let a0 = eye.theta + self.bearing(a as usize);
                        let d = DVec2::new(a0.cos(), a0.sin());
                        front_pixels(o, d, (s, c), &discs[i], a as usize, b as usize, &mut out[i]);
                    }
                }
                _ => {
                    let a0 = eye.theta + self.bearing(a as usize);
                    let mut d = DVec2::new(a0.cos(), a0.sin());
                    for k in a..=b {
                        let mut owner = None;
                        let mut best = f64::INFINITY;
                        for (i, r) in ranges.iter().enumerate() {
                            if covers(r)
                                && let Some(t) = ray_disc(o, d, discs[i].centre, discs[i].radius)
                                && t < best
                            {
                                best = t;
                                owner = Some(i);
                            }
                        }
                        if let Some(i) = owner {
                            out[i].add(k as usize);
                            if discs[i].colour_at(o + d * best) == Colour::Gripper {
                                out[i].add_front(k as usize);
                            }
                        }
                        d = DVec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
                    }
                }
            }
        }
        out
    }
}

/// Does pixel ray `d` from `o` meet `disc` on its front half?
fn shows_front(o: DVec2, d: DVec2, disc: &Disc) -> bool {
    ray_disc(o, d, disc.centre, disc.radius)
        .is_some_and(|t| disc.colour_at(o + d * t) == Colour::Gripper)
}

/// Adds to `blob` the pixels `a..=b` (all the disc's; the first ray `d`, each next one
/// rotated by `rotation`) whose ray meets the disc's front half.
///
/// The rays of a segment meet the visible arc of the disc in order, and the front and
/// back halves split that arc (less than half the circle) at one point at most, so the
/// front pixels are one run at an end of the segment. Hence only every 4th pixel, and the
/// segment's first and last two (where a ray grazing the disc's edge may miss it), is
/// tested; a pixel between two tested ones of the same kind is of that kind (the split
/// lies between them otherwise), and between tested ones of different kinds every pixel
/// is tested. Each tested pixel is the same ray with the same test as in an exhaustive
/// loop, so the result is that loop's (test `sampled_front_equals_every_pixel_tested`).
fn front_pixels(
    o: DVec2,
    mut d: DVec2,
    (s, c): (f64, f64),
    disc: &Disc,
    a: usize,
    b: usize,
    blob: &mut Blob,
) {
    const STRIDE: usize = 4;
    let mut pending = [(0usize, DVec2::ZERO); STRIDE];
    let (mut waiting, mut last) = (0usize, None::<bool>);
    for k in a..=b {
        let tested = k < a + 2 || k + 2 > b || (k - a).is_multiple_of(STRIDE);
        if tested {
            let front = shows_front(o, d, disc);
            for &(j, dj) in &pending[..waiting] {
                let between = if last == Some(front) { front } else { shows_front(o, dj, disc) };
                if between {
                    blob.add_front(j);
                }
            }
            waiting = 0;
            last = Some(front);
            if front {
                blob.add_front(k);
            }
        } else {
            pending[waiting] = (k, d);
            waiting += 1;
        }
        d = DVec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
    }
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
        let (mut seen, mut fronts) = (0, 0);
        for _ in 0..3000 {
            let mut p = || DVec2::new(rng.random_range(0.05..0.95), rng.random_range(0.05..0.95));
            let (a, b, c) = (p(), p(), p());
            let eye = Pose::new(
                rng.random_range(0.05..0.95),
                rng.random_range(0.05..0.95),
                rng.random_range(-3.2..3.2),
            );
            let facing = rng.random_range(-3.2..3.2f64);
            let front = Some(DVec2::new(facing.cos(), facing.sin()));
            let discs = [
                Disc { centre: a, radius: 0.0275, colour: colours[0], front },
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
        }
        assert!(seen > 1000, "{seen} discs in view");
        assert!(fronts > 100, "{fronts} hands seen with front and back");
    }

    #[test]
    fn sampled_front_equals_every_pixel_tested() {
        use rand::{RngExt, SeedableRng};
        let cam = Camera::default();
        let (s, c) = cam.lens().rotation;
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
                let a0 = eye.theta + cam.bearing(a);
                let d0 = DVec2::new(a0.cos(), a0.sin());
                let mut sampled = Blob::default();
                front_pixels(eye.position(), d0, (s, c), &disc, a, b, &mut sampled);
                let mut every = Blob::default();
                let mut d = d0;
                for k in a..=b {
                    if shows_front(eye.position(), d, &disc) {
                        every.add_front(k);
                    }
                    d = DVec2::new(c * d.x - s * d.y, s * d.x + c * d.y);
                }
                assert_eq!(sampled, every, "eye {eye:?} disc {disc:?} pixels {a}..={b}");
                checked += 1;
                split += usize::from(every.front_pixels > 0 && every.front_pixels <= b - a);
            }
        }
        assert!(checked > 10_000 && split > 2000, "{checked} segments, {split} split");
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
