//! The arena's static wall segments and the bounding-volume hierarchy ([`LeafBvh`]) over
//! them, so that ray casts and contact queries visit only the segments near the query instead
//! of every segment of every wall.
//!
//! Exactness: each leaf box is the segment's bounding box grown by [`AABB_PAD`], so any segment
//! a query could touch is among the candidates; callers then run the same exact narrow-phase
//! test, in ascending segment order, as a scan over all segments would. Ray hits are the minimum
//! over candidates, which does not depend on the visiting order.

use crate::arena::{WallConfig, wall_segments};
use crate::bvh::{AABB_PAD, LeafBvh};
use crate::geometry::{DVec2, v32};
use parry2d::bounding_volume::Aabb;
use parry2d::query::{Ray, RayCast};
use parry2d::shape::Segment;

#[derive(Clone, Debug)]
pub(crate) struct WallSeg {
    pub seg: Segment,
    pub min: DVec2,
    pub max: DVec2,
    pub wall: u32,
}

impl WallSeg {
    #[inline]
    pub fn near(&self, c: DVec2, reach: f64) -> bool {
        c.x + reach >= self.min.x
            && c.x - reach <= self.max.x
            && c.y + reach >= self.min.y
            && c.y - reach <= self.max.y
    }
}

/// All wall segments (in arena order: wall by wall, point by point) and their BVH.
#[derive(Clone, Debug)]
pub(crate) struct Walls {
    pub segs: Vec<WallSeg>,
    tree: LeafBvh,
}

impl Walls {
    pub fn new(walls: &[WallConfig]) -> Walls {
        let mut segs = Vec::new();
        for (wi, w) in walls.iter().enumerate() {
            for (a, b) in wall_segments(w) {
                segs.push(WallSeg {
                    seg: Segment::new(v32(a), v32(b)),
                    min: a.min(b),
                    max: a.max(b),
                    wall: wi as u32,
                });
            }
        }
        let leaves: Vec<Aabb> = segs
            .iter()
            .map(|s| {
                let p = DVec2::new(AABB_PAD, AABB_PAD);
                Aabb::new(v32(s.min - p), v32(s.max + p))
            })
            .collect();
        Walls { segs, tree: LeafBvh::new(&leaves) }
    }

    /// Like [`Self::candidates`], but small worlds (see [`crate::bvh::LINEAR_MAX`]) get every
    /// index: for callers that run their own cheap distance test on each candidate anyway, as
    /// the contact loops do, so that filtering twice would only cost time.
    pub fn nearby(&self, c: DVec2, reach: f64, out: &mut Vec<u32>) {
        self.tree.nearby(c, reach, out, |i, r| self.segs[i].near(c, r));
    }

    /// Indices, ascending, of every segment whose bounding box may meet the square of
    /// half-size `reach` around `c` (a superset of those with `near(c, reach)`). On the linear
    /// path: the segment's box grown by the pad meets the query square grown by the pad.
    pub fn candidates(&self, c: DVec2, reach: f64, out: &mut Vec<u32>) {
        self.tree.candidates(c, reach, out, |i, r| self.segs[i].near(c, r));
    }

    /// Shortens `best` to the nearest wall hit of `ray` within `best`; true if there was one.
    /// Same result as testing every segment with `cast_local_ray(ray, best, true)`.
    pub fn cast_ray(&self, ray: &Ray, best: &mut f32) -> bool {
        let mut hit = false;
        let mut exact = |i: usize, best: &mut f32| {
            if let Some(t) = self.segs[i].seg.cast_local_ray(ray, *best, true) {
                *best = t;
                hit = true;
            }
        };
        if self.tree.linear() {
            (0..self.segs.len()).for_each(|i| exact(i, best));
        } else {
            self.tree.traverse_ray(ray, best, |i, best| exact(i as usize, best));
        }
        hit
    }
}
