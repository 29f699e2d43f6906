//! What the robot did, one [`Sample`] per control period (or every few): pose, commanded
//! motors, the sensors it read afterwards, contact and cumulative collisions. Strategy
//! classification, emergence detection, collision plots and trajectory pictures all read it.

use evojit_sim::{RobotId, World};
use serde::{Deserialize, Serialize};

/// The state after one control period.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Simulated seconds.
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    /// Levels commanded during the period.
    pub m: [i8; 2],
    /// Sensors read at the end of the period.
    pub ir: [u16; 8],
    pub contact: bool,
    /// Cumulative collision onsets.
    pub collisions: u64,
}

impl Sample {
    pub fn of(world: &World, id: RobotId, m: (i8, i8), ir: [u16; 8]) -> Sample {
        let r = world.robot(id);
        let p = r.pose();
        Sample {
            t: world.time(),
            x: p.x,
            y: p.y,
            theta: p.theta,
            m: [m.0, m.1],
            ir,
            contact: r.in_contact(),
            collisions: r.collisions(),
        }
    }

    /// The strongest of the front-facing sensors (1..=4).
    pub fn front(&self) -> u16 {
        self.ir[1..=4].iter().copied().max().unwrap_or(0)
    }

    pub fn ir_max(&self) -> u16 {
        self.ir.iter().copied().max().unwrap_or(0)
    }
}

/// Checks a restored track: finite poses and times that never go back (the window searches
/// of [`last`] and emergence detection rely on sorted times), collisions never decreasing.
pub fn check(samples: &[Sample], field: &str) -> Result<(), String> {
    let mut before: Option<&Sample> = None;
    for (i, s) in samples.iter().enumerate() {
        if ![s.t, s.x, s.y, s.theta].iter().all(|v| v.is_finite()) || s.t < 0.0 {
            return Err(format!("{field}[{i}]: t, x, y and theta must be finite (t >= 0)"));
        }
        if let Some(b) = before
            && (s.t < b.t || s.collisions < b.collisions)
        {
            return Err(format!(
                "{field}[{i}]: t = {} and collisions = {} go back from sample {} (t = {}, \
                 collisions = {})",
                s.t,
                s.collisions,
                i - 1,
                b.t,
                b.collisions
            ));
        }
        before = Some(s);
    }
    Ok(())
}

/// Samples of the last `seconds` (all of them if the track is shorter).
pub fn last(samples: &[Sample], seconds: f64) -> &[Sample] {
    let Some(end) = samples.last() else { return samples };
    let from = samples.partition_point(|s| s.t < end.t - seconds);
    &samples[from..]
}

#[cfg(test)]
mod tests {
    use super::*;

    pub fn sample(t: f64, x: f64, collisions: u64) -> Sample {
        Sample { t, x, y: 0.0, theta: 0.0, m: [8, 8], ir: [0; 8], contact: false, collisions }
    }

    #[test]
    fn check_refuses_tracks_that_go_back_or_are_not_finite() {
        let good: Vec<Sample> =
            (0..5).map(|i| sample(0.3 * i as f64, 0.01 * i as f64, i)).collect();
        check(&good, "track").unwrap();
        let mut late = good.clone();
        late[0].t = 1e300;
        assert!(check(&late, "track").unwrap_err().starts_with("track[1]: t = 0.3"));
        let mut fewer = good.clone();
        fewer[3].collisions = 0;
        assert!(check(&fewer, "track").unwrap_err().starts_with("track[3]"));
        let mut nan = good;
        nan[2].x = f64::NAN;
        assert!(check(&nan, "track").unwrap_err().starts_with("track[2]: t, x, y and theta"));
    }

    #[test]
    fn emergence_does_not_panic_on_unsorted_times() {
        // Such a track is refused on restore; the search itself still stays in bounds.
        let mut track: Vec<Sample> = (0..400).map(|i| sample(0.3 * i as f64, 0.0, 0)).collect();
        track[0].t = 1e300;
        let _ = super::super::emergence::time_to_avoidance(&track, 60.0, 0.3, 0.0);
    }
}
