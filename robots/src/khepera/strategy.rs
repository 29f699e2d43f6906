//! Classifies a stretch of behaviour into the seed's strategy classes (§9, Fig. 15) from
//! trajectory measures, so runs and batches report "perfect", "spinning", ... automatically.
//!
//! Measures over the window (per sample pair, Δt apart):
//! * `speed`: mean forward speed (displacement along the heading) / top speed (64 mm/s);
//! * `command`: mean commanded forward level (m1 + m2)/2 / 8;
//! * `reverse`: fraction of periods commanding backward motion (m1 + m2 < 0);
//! * `turn_open`: mean |turn rate| (rad/s) while no sensor reads ≥ 100 (free space);
//! * `spread`: radius of gyration of the positions (m) — small when turning in place;
//! * `contact`: fraction of periods touching something; `collisions_per_min`;
//! * `spot_near`: among periods with a front sensor ≥ 200, the fraction commanding an
//!   on-the-spot turn (m1·m2 < 0, |m1 + m2| ≤ 2) — the "perfect" robot's 180° turn.
//!
//! Rules, first match wins:
//! 1. straight-and-fast: pressed against something (contact ≥ 50 %, or speed < 15 % of
//!    top) while commanding ≥ 40 % forward — "stands there spinning its wheels";
//! 2. spinning: spread < 4 cm and |turn| ≥ 1 rad/s — turns around its own axis;
//! 3. backing-up: ≥ 25 % of periods backing;
//! 4. dancing: curvy path in free space (turn_open ≥ 0.6 rad/s);
//! 5. crashing at speed (≥ 3 collisions/min) with ≥ 40 % forward command: straight-and-fast;
//! 6. perfect: ≤ 1 collision/min, speed ≥ 40 %, and spot turns near obstacles (spot_near ≥ 30 %);
//! 7. otherwise bouncing: gradual turns away from obstacles while moving on.

use serde::{Deserialize, Serialize};

use super::track::Sample;
use evojit_sim::{khepera, wrap_angle};

/// The seed's behavioural classes, in order of increasing success.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Strategy {
    StraightAndFast,
    Spinning,
    Dancing,
    BackingUp,
    Bouncing,
    Perfect,
}

impl Strategy {
    pub const fn name(self) -> &'static str {
        match self {
            Strategy::StraightAndFast => "straight-and-fast",
            Strategy::Spinning => "spinning",
            Strategy::Dancing => "dancing",
            Strategy::BackingUp => "backing-up",
            Strategy::Bouncing => "bouncing",
            Strategy::Perfect => "perfect",
        }
    }
}

/// The measures the rules read (logged with every classification).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    pub speed: f64,
    pub command: f64,
    pub reverse: f64,
    pub turn: f64,
    pub turn_open: f64,
    pub spread: f64,
    pub contact: f64,
    pub collisions_per_min: f64,
    pub spot_near: f64,
}

/// Top forward speed of a Khepera, m/s.
pub fn top_speed() -> f64 {
    khepera::SPEED_PER_LEVEL * khepera::MAX_LEVEL as f64
}

/// Forward speed (m/s) between two samples: displacement along the earlier heading.
pub fn forward_speed(a: &Sample, b: &Sample) -> f64 {
    let dt = b.t - a.t;
    if dt <= 0.0 {
        return 0.0;
    }
    ((b.x - a.x) * a.theta.cos() + (b.y - a.y) * a.theta.sin()) / dt
}

pub fn measure(samples: &[Sample]) -> Measures {
    let n = samples.len();
    if n < 2 {
        return Measures::default();
    }
    let pairs = (n - 1) as f64;
    let mut m = Measures::default();
    let (mut open_turn, mut open_n, mut near, mut spot) = (0.0, 0usize, 0usize, 0usize);
    for w in samples.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let dt = (b.t - a.t).max(1e-9);
        m.speed += forward_speed(a, b);
        let turn = wrap_angle(b.theta - a.theta).abs() / dt;
        m.turn += turn;
        if a.ir_max() < 100 {
            open_turn += turn;
            open_n += 1;
        }
        let (l, r) = (b.m[0] as i32, b.m[1] as i32);
        m.command += (l + r) as f64 / 2.0 / khepera::MAX_LEVEL as f64;
        if l + r < 0 {
            m.reverse += 1.0;
        }
        if b.contact {
            m.contact += 1.0;
        }
        if a.front() >= 200 {
            near += 1;
            if l * r < 0 && (l + r).abs() <= 2 {
                spot += 1;
            }
        }
    }
    m.speed /= pairs * top_speed();
    m.turn /= pairs;
    m.command /= pairs;
    m.reverse /= pairs;
    m.contact /= pairs;
    m.turn_open = if open_n > 0 { open_turn / open_n as f64 } else { 0.0 };
    m.spot_near = if near > 0 { spot as f64 / near as f64 } else { 0.0 };
    let (cx, cy) = samples.iter().fold((0.0, 0.0), |(x, y), s| (x + s.x, y + s.y));
    let (cx, cy) = (cx / n as f64, cy / n as f64);
    m.spread = (samples.iter().map(|s| (s.x - cx).powi(2) + (s.y - cy).powi(2)).sum::<f64>()
        / n as f64)
        .sqrt();
    let minutes = (samples[n - 1].t - samples[0].t) / 60.0;
    let hits = samples[n - 1].collisions.saturating_sub(samples[0].collisions) as f64;
    m.collisions_per_min = if minutes > 0.0 { hits / minutes } else { 0.0 };
    m
}

pub fn classify_measures(m: &Measures) -> Strategy {
    if m.command >= 0.4 && (m.contact >= 0.5 || m.speed < 0.15) {
        Strategy::StraightAndFast
    } else if m.spread < 0.04 && m.turn >= 1.0 {
        Strategy::Spinning
    } else if m.reverse >= 0.25 {
        Strategy::BackingUp
    } else if m.turn_open >= 0.6 {
        Strategy::Dancing
    } else if m.collisions_per_min >= 3.0 && m.command >= 0.4 {
        Strategy::StraightAndFast
    } else if m.collisions_per_min <= 1.0 && m.speed >= 0.4 && m.spot_near >= 0.3 {
        Strategy::Perfect
    } else {
        Strategy::Bouncing
    }
}

/// The strategy shown by `samples` and the measures behind the verdict.
pub fn classify(samples: &[Sample]) -> (Strategy, Measures) {
    let m = measure(samples);
    (classify_measures(&m), m)
}
