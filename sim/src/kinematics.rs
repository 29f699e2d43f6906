//! Exact differential-drive kinematics. With constant wheel speeds over a substep a robot's
//! centre moves on a circular arc (a straight line when the speeds are equal); the explicit
//! Euler update `p += heading(θ) · v · dt` instead leaves the circle outward by O(v ω dt²) per
//! step, so a robot driving in circles slowly spirals out.

use crate::geometry::DVec2;

/// Forward speed (m/s) and turn rate (rad/s, counter-clockwise) of a differential drive with
/// wheel speeds `left`, `right` (m/s) and wheel base `axle` (m).
pub fn wheel_twist(left: f64, right: f64, axle: f64) -> (f64, f64) {
    (0.5 * (left + right), (right - left) / axle)
}

/// The constant velocity that carries a robot at heading `theta`, moving with forward speed `v`
/// and turn rate `w`, from the start to the end of its arc in `dt` seconds: the arc's chord
/// divided by `dt`. Moving the centre by `chord_velocity · dt` and the heading by `w · dt` is
/// the exact pose update; the contact solver constrains this velocity like any other.
///
/// The chord of an arc of angle φ = w·dt is `v·dt · sinc(φ/2)` long and points along the mean
/// heading `θ + φ/2`, which is also the straight-line limit `v·dt·heading(θ)` at w = 0.
pub fn chord_velocity(theta: f64, v: f64, w: f64, dt: f64) -> DVec2 {
    let half = 0.5 * w * dt;
    // sin(x)/x; the series keeps full precision where the quotient would cancel.
    let sinc = if half.abs() < 1e-4 { 1.0 - half * half / 6.0 } else { half.sin() / half };
    let (s, c) = (theta + half).sin_cos();
    DVec2::new(c, s) * (v * sinc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chord_matches_the_circle_in_closed_form() {
        let (theta, v, w, dt) = (0.7, 0.05, 1.3, 0.37);
        let d = chord_velocity(theta, v, w, dt) * dt;
        let r = v / w;
        let ex = r * ((theta + w * dt).sin() - theta.sin());
        let ey = -r * ((theta + w * dt).cos() - theta.cos());
        assert!((d.x - ex).abs() < 1e-15 && (d.y - ey).abs() < 1e-15, "{d:?} vs {ex} {ey}");
    }

    #[test]
    fn straight_and_near_straight_agree() {
        let straight = chord_velocity(0.3, 0.1, 0.0, 0.01);
        assert_eq!(straight, DVec2::new(0.3f64.cos(), 0.3f64.sin()) * 0.1);
        // On both sides of the series/quotient switch (half-angle 1e-4) the chord is the
        // circle's to full precision.
        for half in [0.99e-4, 1.01e-4, 3e-7] {
            let (theta, v, dt) = (0.3, 0.1, 0.01);
            let w = 2.0 * half / dt;
            let d = chord_velocity(theta, v, w, dt) * dt;
            let r = v / w;
            let ex = r * ((theta + w * dt).sin() - theta.sin());
            let ey = -r * ((theta + w * dt).cos() - theta.cos());
            // The closed form itself cancels: its error is about ulp(r) = r · 2e-16.
            let tol = 4.0 * r * f64::EPSILON;
            assert!((d.x - ex).abs() < tol && (d.y - ey).abs() < tol, "{half}: {d:?} vs {ex} {ey}");
        }
    }

    #[test]
    fn spinning_in_place_does_not_translate() {
        let (v, w) = wheel_twist(-0.04, 0.04, 0.053);
        assert_eq!(v, 0.0);
        assert!((w - 0.08 / 0.053).abs() < 1e-15);
        assert_eq!(chord_velocity(1.0, v, w, 0.01), DVec2::ZERO);
    }
}
