//! When obstacle avoidance *emerges*: the start of the first window of `window_s` simulated
//! seconds (60 s by default: one minute, the seed's collisions-per-minute unit) in which the
//! robot has no collision onset at all while its mean forward speed (displacement along its
//! heading) is at least `min_speed` × top speed (30 % by default). The speed condition
//! excludes spinning in place and standing still, which also avoid collisions. Windows start
//! no earlier than `from` (the end of the memory experiment's childhood), so what counts is
//! the learned behaviour, not a lucky stretch of childhood's random actions.

use super::strategy::{forward_speed, top_speed};
use super::track::Sample;

/// Seconds from the start of the track to the first avoidance window starting at or after
/// `from` seconds, if there is one.
pub fn time_to_avoidance(
    samples: &[Sample],
    window_s: f64,
    min_speed: f64,
    from: f64,
) -> Option<f64> {
    let need = min_speed * top_speed();
    let mut end = 0;
    for start in samples.partition_point(|s| s.t < from)..samples.len() {
        let t0 = samples[start].t;
        // The window never ends before it starts (restored tracks are checked sorted; this
        // keeps the slice below in bounds whatever the times).
        end = end.max(start);
        while end < samples.len() && samples[end].t < t0 + window_s - 1e-9 {
            end += 1;
        }
        if end >= samples.len() {
            return None; // the window runs past the end of the track
        }
        let window = &samples[start..=end];
        if window[window.len() - 1].collisions != window[0].collisions {
            continue;
        }
        let speed: f64 =
            window.windows(2).map(|w| forward_speed(&w[0], &w[1]) * (w[1].t - w[0].t)).sum::<f64>()
                / (window[window.len() - 1].t - t0).max(1e-9);
        if speed >= need {
            return Some(t0);
        }
    }
    None
}
