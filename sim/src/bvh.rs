//! The leaf queries shared by the two broad phases, the static walls ([`crate::walls`]) and
//! the things that move ([`crate::broad`]): up to [`LINEAR_MAX`] leaves a linear pass, above
//! it parry2d's [`Bvh`] over the leaf boxes. Both paths give the same candidates; callers run
//! the exact narrow-phase test on each.

use crate::geometry::{DVec2, v32};
use parry2d::bounding_volume::Aabb;
use parry2d::partitioning::{Bvh, BvhBuildStrategy, TraversalAction};
use parry2d::query::{Ray, RayCast};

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

/// Leaves `0..len`, with the BVH over their boxes when there are more than [`LINEAR_MAX`].
#[derive(Clone, Debug, Default)]
pub(crate) struct LeafBvh {
    bvh: Bvh,
    len: usize,
}

impl LeafBvh {
    /// The tree over `leaves` (none for a linear world: its queries never walk one).
    pub fn new(leaves: &[Aabb]) -> LeafBvh {
        let bvh = if leaves.len() <= LINEAR_MAX {
            Bvh::new()
        } else {
            Bvh::from_leaves(BvhBuildStrategy::Binned, leaves)
        };
        LeafBvh { bvh, len: leaves.len() }
    }

    /// True if queries take the linear path.
    #[inline]
    pub fn linear(&self) -> bool {
        self.len <= LINEAR_MAX
    }

    /// Leaves whose boxes meet `q`, in the tree's order (not a linear world).
    pub fn intersect_aabb<'a>(&'a self, q: &'a Aabb) -> impl Iterator<Item = u32> + 'a {
        debug_assert!(!self.linear());
        self.bvh.intersect_aabb(q)
    }

    /// Like [`Self::candidates`], but linear worlds get every index: for callers that run
    /// their own cheap distance test on each candidate anyway, as the contact loops do, so that
    /// filtering twice would only cost time.
    pub fn nearby(
        &self,
        c: DVec2,
        reach: f64,
        out: &mut Vec<u32>,
        near: impl Fn(usize, f64) -> bool,
    ) {
        if self.linear() {
            out.clear();
            out.extend(0..self.len as u32);
        } else {
            self.candidates(c, reach, out, near);
        }
    }

    /// Leaves, ascending, whose box may meet the square of half-size `reach` around `c`.
    /// A linear world asks `near(i, r)` of each leaf `i`, with `r` = `reach` grown by the pad
    /// of both boxes; a tree is queried with [`square_aabb`]`(c, reach)`.
    pub fn candidates(
        &self,
        c: DVec2,
        reach: f64,
        out: &mut Vec<u32>,
        near: impl Fn(usize, f64) -> bool,
    ) {
        out.clear();
        if self.linear() {
            let r = reach + 2.0 * AABB_PAD;
            out.extend((0..self.len as u32).filter(|&i| near(i as usize, r)));
        } else {
            out.extend(self.bvh.intersect_aabb(&square_aabb(c, reach)));
            out.sort_unstable();
        }
    }

    /// Walks the tree (not a linear world) and calls `hit` on every leaf whose box the ray
    /// enters within `*best`; `hit` may shorten `*best`, which prunes the rest of the walk.
    pub fn traverse_ray(&self, ray: &Ray, best: &mut f32, mut hit: impl FnMut(u32, &mut f32)) {
        debug_assert!(!self.linear());
        self.bvh.traverse(|node| {
            if node.aabb().cast_local_ray(ray, *best, true).is_none() {
                return TraversalAction::Prune;
            }
            if let Some(i) = node.leaf_data() {
                hit(i, best);
            }
            TraversalAction::Continue
        });
    }
}
