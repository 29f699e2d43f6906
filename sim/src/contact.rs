//! Contacts between a robot and what it touches: the contact record the solver works on, the
//! touch/release tolerances that define a collision, and the exact narrow-phase distance tests
//! (robot disc against a wall segment or a body) built on parry2d point projections.

use crate::body::Body;
use crate::geometry::{DVec2, perp, v32, v64};
use crate::ids::Target;
use crate::walls::WallSeg;
use parry2d::query::PointQuery;

/// A robot's contact (or near-contact) with something, `n` pointing from the robot to it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RContact {
    pub target: Target,
    /// Segment index for wall contacts (a wall has many segments).
    pub seg: u32,
    pub n: DVec2,
    /// Signed gap, negative when penetrating.
    pub dist: f64,
    /// Point on the robot's rim.
    pub point: DVec2,
}

/// Gap below which a robot counts as touching (m).
pub(crate) const TOUCH_TOL: f64 = 0.3e-3;
/// Gap above which a touching robot counts as released; the hysteresis stops a robot
/// grinding along a wall from registering a fresh collision every few steps.
pub(crate) const RELEASE_TOL: f64 = 1.5e-3;

/// Penetration (m) below which another correction pass is not worth it; f32 queries leave
/// residues of ~1e-8 m that would otherwise force every pass to run.
pub(crate) const SLOP: f64 = 1e-6;

/// Unit normal from a disc at `c` with radius `r` towards segment `s`, and the signed gap.
#[inline]
pub(crate) fn robot_seg(c: DVec2, r: f64, s: &WallSeg) -> (DVec2, f64) {
    let p = v64(s.seg.project_local_point(v32(c), true).point);
    let d = p - c;
    let len = d.length();
    if len > 1e-12 {
        (d / len, len - r)
    } else {
        // Centre exactly on the wall line: push along the segment normal.
        let t = v64(s.seg.b - s.seg.a).normalize_or(DVec2::X);
        (perp(t), -r)
    }
}

/// Unit normal from a disc at `c` with radius `r` towards body `b`, and the signed gap.
#[inline]
pub(crate) fn robot_body(c: DVec2, r: f64, b: &Body) -> (DVec2, f64) {
    let proj = b.geom.shape().project_point(&b.pose.to_parry(), v32(c), false);
    let d = v64(proj.point) - c;
    let len = d.length();
    let n = if len > 1e-12 { d / len } else { (b.pose.position() - c).normalize_or(DVec2::X) };
    if proj.is_inside { (-n, -(len + r)) } else { (n, len - r) }
}
