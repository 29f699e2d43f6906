//! The arena's static wall segments and the bounding-volume hierarchy (parry2d's [`Bvh`]) over
//! them, so that ray casts and contact queries visit only the segments near the query instead
//! of every segment of every wall.
//!
//! Exactness: each leaf box is the segment's bounding box grown by [`AABB_PAD`], so any segment
//! a query could touch is among the candidates; callers then run the same exact narrow-phase
//! test, in ascending segment order, as a scan over all segments would. Ray hits are the minimum
//! over candidates, which does not depend on the visiting order.

use crate::arena::{WallConfig, wall_segments};
use crate::geometry::{DVec2, v32};
use parry2d::bounding_volume::Aabb;
use parry2d::partitioning::{Bvh, BvhBuildStrategy, TraversalAction};
use parry2d::query::{Ray, RayCast};
use parry2d::shape::Segment;

/// Growth of every leaf and query box (m). It absorbs the rounding of f64 coordinates to f32
/// (coordinates are validated to ±1000 m, where an f32 step is 6e-5 m), so that the broad phase
/// never drops a candidate the exact test would accept.
pub(crate) const AABB_PAD: f64 = 2e-4;

/// Up to this many leaves a linear pass over their boxes is faster than walking a tree (the
/// Khepera arenas have ~30 wall segments and a handful of bodies); above it the BVH is used.
/// Both give the same candidates.
pub(crate) const LINEAR_MAX: usize = 32;

/// Box with centre `c` and half-size `half` in both axes, grown by [`AABB_PAD`].
pub(crate) fn square_aabb(c: DVec2, half: f64) -> Aabb {
    let h = half + AABB_PAD;
    Aabb::new(v32(DVec2::new(c.x - h, c.y - h)), v32(DVec2::new(c.x + h, c.y + h)))
}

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
    bvh: Bvh,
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
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
        Walls { segs, bvh }
    }

    /// Like [`Self::candidates`], but small worlds (see [`LINEAR_MAX`]) get every index:
    /// for callers that run their own cheap distance test on each candidate anyway, as the
    /// contact loops do, so that filtering twice would only cost time.
    pub fn nearby(&self, c: DVec2, reach: f64, out: &mut Vec<u32>) {
        let n = self.segs.len();
        if n <= LINEAR_MAX {
            out.clear();
            out.extend(0..n as u32);
        } else {
            self.candidates(c, reach, out);
        }
    }

    /// Indices, ascending, of every segment whose bounding box may meet the square of
    /// half-size `reach` around `c` (a superset of those with `near(c, reach)`).
    pub fn candidates(&self, c: DVec2, reach: f64, out: &mut Vec<u32>) {
        out.clear();
        let q = square_aabb(c, reach);
        if self.segs.len() <= LINEAR_MAX {
            // The segment's box grown by the pad meets the query square grown by the pad.
            let r = reach + 2.0 * AABB_PAD;
            let n = self.segs.len() as u32;
            for i in 0..n {
                if self.segs[i as usize].near(c, r) {
                    out.push(i);
                }
            }
        } else {
            out.extend(self.bvh.intersect_aabb(&q));
            out.sort_unstable();
        }
    }

    /// Shortens `best` to the nearest wall hit of `ray` within `best`; true if there was one.
    /// Same result as testing every segment with `cast_local_ray(ray, best, true)`.
    pub fn cast_ray(&self, ray: &Ray, best: &mut f32) -> bool {
        let mut hit = false;
        if self.segs.len() <= LINEAR_MAX {
            for s in &self.segs {
                if let Some(t) = s.seg.cast_local_ray(ray, *best, true) {
                    *best = t;
                    hit = true;
                }
            }
            return hit;
        }
        self.bvh.traverse(|node| {
            if node.aabb().cast_local_ray(ray, *best, true).is_none() {
                return TraversalAction::Prune;
            }
            if let Some(i) = node.leaf_data()
                && let Some(t) = self.segs[i as usize].seg.cast_local_ray(ray, *best, true)
            {
                *best = t;
                hit = true;
            }
            TraversalAction::Continue
        });
        hit
    }
}
