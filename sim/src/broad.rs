//! Broad phase for the things that move: a BVH ([`LeafBvh`]) over the bounding circles of
//! all bodies (leaves `0..n_bodies`) and robots (leaves `n_bodies..`), kept across substeps.
//!
//! Each leaf box is the bounding circle's box at the position the tree was built with, grown by
//! [`DRIFT`]. The tree tracks how far any object has moved since (`drift`); while that stays
//! within [`DRIFT`], every leaf box still contains its object's circle, so a query returns a
//! superset of the objects it could touch and the exact test decides, as a scan over all
//! objects would. Once something drifts further the tree is rebuilt ([`BroadPhase::refresh`]);
//! robots cross 1 cm in about 15 substeps at a Khepera's top speed, bodies only when pushed.

use crate::body::Body;
use crate::bvh::{LeafBvh, square_aabb};
use crate::geometry::DVec2;
use crate::robot::Robot;
use parry2d::bounding_volume::{Aabb, BoundingVolume};
use parry2d::query::{Ray, RayCast};

/// How far (m) objects may move before the tree is rebuilt.
pub(crate) const DRIFT: f64 = 0.01;

#[derive(Clone, Debug, Default)]
pub(crate) struct BroadPhase {
    tree: LeafBvh,
    /// Leaf boxes; small worlds (see [`crate::bvh::LINEAR_MAX`]) scan these instead of building a tree.
    leaves: Vec<Aabb>,
    /// Half-size of each leaf's square before padding (bounding radius + [`DRIFT`]).
    half: Vec<f64>,
    /// Centre of each leaf when the tree was built.
    built_at: Vec<DVec2>,
    n_bodies: usize,
    /// Upper bound on any object's distance from its `built_at`.
    drift: f64,
    /// Body pairs (i < j, ascending) whose leaf boxes overlap: every pair that can be within
    /// reach of each other while `drift <= DRIFT`.
    body_pairs: Vec<(u32, u32)>,
}

impl BroadPhase {
    /// Rebuilds the tree from the current poses.
    pub fn rebuild(&mut self, bodies: &[Body], robots: &[Robot]) {
        let nb = bodies.len();
        self.n_bodies = nb;
        self.built_at.clear();
        self.leaves.clear();
        self.half.clear();
        let discs = bodies.iter().map(|b| (b.pose.position(), b.bound_r));
        for (p, r) in discs.chain(robots.iter().map(|r| (r.pose.position(), r.spec.radius))) {
            self.built_at.push(p);
            self.half.push(r + DRIFT);
            self.leaves.push(square_aabb(p, r + DRIFT));
        }
        self.tree = LeafBvh::new(&self.leaves);
        let small = self.tree.linear();
        self.drift = 0.0;
        self.body_pairs.clear();
        for i in 0..nb {
            let li = &self.leaves[i];
            let start = self.body_pairs.len();
            if small {
                let found = (i + 1..nb).filter(|&j| self.leaves[j].intersects(li));
                self.body_pairs.extend(found.map(|j| (i as u32, j as u32)));
            } else {
                let found =
                    self.tree.intersect_aabb(li).filter(|&j| (j as usize) > i && (j as usize) < nb);
                self.body_pairs.extend(found.map(|j| (i as u32, j)));
                self.body_pairs[start..].sort_unstable();
            }
        }
    }

    /// Records that leaf `leaf` is now at `pos`.
    #[inline]
    pub fn moved(&mut self, leaf: usize, pos: DVec2) {
        let d = pos.distance(self.built_at[leaf]);
        if d > self.drift {
            self.drift = d;
        }
    }

    /// True while every leaf box still contains its object (queries are exact).
    #[inline]
    pub fn valid(&self) -> bool {
        self.drift <= DRIFT
    }

    /// Rebuilds if the layout changed (objects added) or something drifted too far.
    pub fn refresh(&mut self, bodies: &[Body], robots: &[Robot]) {
        if !self.valid() || self.built_at.len() != bodies.len() + robots.len() {
            self.rebuild(bodies, robots);
        }
    }

    pub fn n_bodies(&self) -> usize {
        self.n_bodies
    }

    pub fn body_pairs(&self) -> &[(u32, u32)] {
        &self.body_pairs
    }

    /// Like [`Self::candidates`], but small worlds (see [`crate::bvh::LINEAR_MAX`]) get every index:
    /// for callers that run their own cheap distance test on each candidate anyway, as the
    /// contact loops do, so that filtering twice would only cost time.
    pub fn nearby(&self, c: DVec2, reach: f64, out: &mut Vec<u32>) {
        self.tree.nearby(c, reach, out, |i, r| self.near(i, c, r));
    }

    /// Leaves, ascending, whose object may lie within the square of half-size `reach` around
    /// `c` (while [`Self::valid`]).
    pub fn candidates(&self, c: DVec2, reach: f64, out: &mut Vec<u32>) {
        self.tree.candidates(c, reach, out, |i, r| self.near(i, c, r));
    }

    /// Whether leaf `i`'s box meets the square of half-size `r` around `c`, with `r` already
    /// grown by both boxes' pad: leaf `i` is the square of half-size `half[i]` around
    /// `built_at[i]`, grown by the pad.
    #[inline]
    fn near(&self, i: usize, c: DVec2, r: f64) -> bool {
        let (p, h) = (self.built_at[i], self.half[i] + r);
        (p.x - c.x).abs() <= h && (p.y - c.y).abs() <= h
    }

    /// Visits every leaf whose box the ray enters within `*best`, letting `hit` shorten it.
    pub fn cast_ray(&self, ray: &Ray, best: &mut f32, mut hit: impl FnMut(u32, &mut f32)) {
        if !self.tree.linear() {
            return self.tree.traverse_ray(ray, best, hit);
        }
        for (i, b) in self.leaves.iter().enumerate() {
            if b.cast_local_ray(ray, *best, true).is_some() {
                hit(i as u32, best);
            }
        }
    }
}

/// Walks a sorted candidate list in ascending order and, once [`Cursor::go_linear`] says the
/// list may have become incomplete (something moved further than the broad phase allows for),
/// continues with every index after the current one up to `end`. Either way the visited
/// sequence contains every index an exhaustive ascending scan would act on, in the same order.
pub(crate) struct Cursor {
    k: usize,
    linear_next: Option<usize>,
    end: usize,
}

impl Cursor {
    pub fn new(end: usize) -> Cursor {
        Cursor { k: 0, linear_next: None, end }
    }

    pub fn next(&mut self, list: &[u32]) -> Option<usize> {
        match &mut self.linear_next {
            Some(i) => (*i < self.end).then(|| {
                *i += 1;
                *i - 1
            }),
            None => {
                let v = *list.get(self.k)? as usize;
                self.k += 1;
                Some(v)
            }
        }
    }

    /// From now on visit every index after `current`.
    pub fn go_linear(&mut self, current: usize) {
        if self.linear_next.is_none() {
            self.linear_next = Some(current + 1);
        }
    }
}
