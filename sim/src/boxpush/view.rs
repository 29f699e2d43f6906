//! The camera's state classes (seed 001 Figs. 2-3, seed 004 Figs. 3-4): an object in view is
//! in one of three direction sectors (left, centre, right) and one of a few distance bands;
//! one band may split its left and right sectors into "straight left/right" (the box in
//! front of a front leg rather than between the legs); an object out of view is "lost", or
//! "lost into left/right" for a few steps after it was last seen on that side.
//!
//! Class numbering of a [`ViewSpec`] with `B` bands: `3b + d` for band `b` and direction `d`
//! (left 0, centre 1, right 2); then straight left, straight right (if the spec has them);
//! then lost, lost into left, lost into right. With one band and no straight states that is
//! the GP simulator's six classes.

use serde::{Deserialize, Serialize};

use super::geom::{MAX_LENGTH, Scene, check_length};

/// A direction sector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Dir {
    Left = 0,
    Center = 1,
    Right = 2,
}

/// "Straight left/right" states within one band (seed 001's "near straight", seed 004's
/// "proximate straight"): an object outside the centre sector but at most `lateral` metres
/// to the side of the robot's axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Straight {
    pub band: usize,
    pub lateral: f64,
}

/// How a camera divides what it sees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewSpec {
    /// Half the horizontal field of view, degrees (below 90).
    pub fov_half_deg: f64,
    /// Half the width of the centre sector, degrees.
    pub center_half_deg: f64,
    /// Upper distance limits (m, from the robot's centre) of every band but the last, which
    /// is unbounded; empty: one band, direction only.
    #[serde(default)]
    pub bands: Vec<f64>,
    #[serde(default)]
    pub straight: Option<Straight>,
    /// Steps during which an object that left the view is "lost into" the side it left by.
    pub lost_memory: u32,
}

/// What the camera reports about one object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Seen {
    In {
        band: usize,
        dir: Dir,
    },
    Straight {
        left: bool,
    },
    /// Out of view; `Some(true)`: lost into left, `Some(false)`: into right.
    Lost {
        into_left: Option<bool>,
    },
}

impl ViewSpec {
    /// `field.name = value: rule` for a spec that is not a camera.
    pub fn validate(&self, field: &str) -> Result<(), String> {
        if !(self.fov_half_deg > 0.0 && self.fov_half_deg < 90.0) {
            return Err(format!(
                "{field}.fov_half_deg = {}: must be in (0, 90) degrees",
                self.fov_half_deg
            ));
        }
        if !(self.center_half_deg > 0.0 && self.center_half_deg < self.fov_half_deg) {
            return Err(format!(
                "{field}.center_half_deg = {}: must be in (0, fov_half_deg)",
                self.center_half_deg
            ));
        }
        for (k, w) in self.bands.windows(2).enumerate() {
            if w[0] >= w[1] || w[0].is_nan() || w[1].is_nan() {
                return Err(format!("{field}.bands[{}] = {}: bands must ascend", k + 1, w[1]));
            }
        }
        if let Some(b) = self.bands.iter().position(|b| !(*b > 0.0 && *b <= MAX_LENGTH)) {
            return Err(format!(
                "{field}.bands[{b}] = {}: must be in (0, {MAX_LENGTH}] metres",
                self.bands[b]
            ));
        }
        if let Some(s) = &self.straight {
            if s.band > self.bands.len() {
                return Err(format!(
                    "{field}.straight.band = {}: there are {} bands (0..={})",
                    s.band,
                    self.bands.len() + 1,
                    self.bands.len()
                ));
            }
            check_length(&format!("{field}.straight"), "lateral", s.lateral, false)?;
        }
        Ok(())
    }

    /// Number of bands.
    pub fn band_count(&self) -> usize {
        self.bands.len() + 1
    }

    /// Number of classes.
    pub fn classes(&self) -> usize {
        3 * self.band_count() + 2 * usize::from(self.straight.is_some()) + 3
    }

    /// The class number of `seen`.
    pub fn index(&self, seen: Seen) -> usize {
        let dirs = 3 * self.band_count();
        let lost = dirs + 2 * usize::from(self.straight.is_some());
        match seen {
            Seen::In { band, dir } => 3 * band + dir as usize,
            Seen::Straight { left } => dirs + usize::from(!left),
            Seen::Lost { into_left: None } => lost,
            Seen::Lost { into_left: Some(true) } => lost + 1,
            Seen::Lost { into_left: Some(false) } => lost + 2,
        }
    }

    /// The class of number `k` (inverse of [`ViewSpec::index`]).
    pub fn class(&self, k: usize) -> Seen {
        let dirs = 3 * self.band_count();
        let lost = dirs + 2 * usize::from(self.straight.is_some());
        if k < dirs {
            let dir = [Dir::Left, Dir::Center, Dir::Right][k % 3];
            Seen::In { band: k / 3, dir }
        } else if k < lost {
            Seen::Straight { left: k == dirs }
        } else {
            Seen::Lost { into_left: [None, Some(true), Some(false)][(k - lost).min(2)] }
        }
    }

    /// A readable name of class `k`, with band names such as `["near", "middle", "far"]`.
    pub fn name(&self, k: usize, band_names: &[&str]) -> String {
        let band = |b: usize| band_names.get(b).map_or(format!("band{b}"), |s| s.to_string());
        match self.class(k) {
            Seen::In { band: b, dir } => {
                let d = ["left", "center", "right"][dir as usize];
                if self.band_count() == 1 { d.to_string() } else { format!("{} {d}", band(b)) }
            }
            Seen::Straight { left } => {
                let b = self.straight.as_ref().map_or(0, |s| s.band);
                format!("{} straight {}", band(b), if left { "left" } else { "right" })
            }
            Seen::Lost { into_left: None } => "lost".into(),
            Seen::Lost { into_left: Some(true) } => "lost into left".into(),
            Seen::Lost { into_left: Some(false) } => "lost into right".into(),
        }
    }
}

/// The GP programs' six classes of a finer class (seed 004 §3.3's translation): direction
/// kept, band dropped, straight left/right read as centre, lost kept.
#[inline]
pub fn coarse(seen: Seen) -> usize {
    match seen {
        Seen::In { dir, .. } => dir as usize,
        Seen::Straight { .. } => Dir::Center as usize,
        Seen::Lost { into_left: None } => 3,
        Seen::Lost { into_left: Some(true) } => 4,
        Seen::Lost { into_left: Some(false) } => 5,
    }
}

/// A [`ViewSpec`] prepared for fast classification (tangents, squared band limits).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    tan_fov: f64,
    tan_center: f64,
    bands2: Vec<f64>,
    straight: Option<(usize, f64)>,
    lost_memory: u32,
}

impl Camera {
    pub fn new(spec: &ViewSpec) -> Camera {
        Camera {
            tan_fov: spec.fov_half_deg.to_radians().tan(),
            tan_center: spec.center_half_deg.to_radians().tan(),
            bands2: spec.bands.iter().map(|b| b * b).collect(),
            straight: spec.straight.as_ref().map(|s| (s.band, s.lateral)),
            lost_memory: spec.lost_memory,
        }
    }

    /// Where the object at `ahead`, `left` (robot frame) is, ignoring memory.
    #[inline]
    pub fn look(&self, ahead: f64, left: f64) -> Option<Seen> {
        if ahead <= 0.0 || left.abs() > ahead * self.tan_fov {
            return None;
        }
        let d2 = ahead * ahead + left * left;
        let band = self.bands2.iter().position(|&b| d2 < b).unwrap_or(self.bands2.len());
        if left.abs() <= ahead * self.tan_center {
            return Some(Seen::In { band, dir: Dir::Center });
        }
        if let Some((b, lateral)) = self.straight
            && b == band
            && left.abs() <= lateral
        {
            return Some(Seen::Straight { left: left > 0.0 });
        }
        Some(Seen::In { band, dir: if left > 0.0 { Dir::Left } else { Dir::Right } })
    }

    /// Classifies the object at world point `p` of `scene`, updating `memory`.
    pub fn see(&self, scene: &Scene, p: super::geom::V2, memory: &mut LostMemory) -> Seen {
        let (ahead, left) = scene.local(p);
        self.see_local(ahead, left, memory)
    }

    /// [`Camera::see`] of an object already in the robot's frame (`ahead`, `left`).
    #[inline]
    pub fn see_local(&self, ahead: f64, left: f64, memory: &mut LostMemory) -> Seen {
        match self.look(ahead, left) {
            Some(seen) => {
                memory.side = match seen {
                    Seen::In { dir: Dir::Left, .. } | Seen::Straight { left: true } => Some(true),
                    Seen::In { dir: Dir::Right, .. } | Seen::Straight { left: false } => {
                        Some(false)
                    }
                    _ => None,
                };
                memory.since = 0;
                seen
            }
            None => {
                memory.since = memory.since.saturating_add(1);
                let into_left = if memory.since <= self.lost_memory { memory.side } else { None };
                Seen::Lost { into_left }
            }
        }
    }
}

/// The side where an object was last seen and how many steps ago it left the view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LostMemory {
    side: Option<bool>,
    since: u32,
}
