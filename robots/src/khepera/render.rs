//! Pictures: the trajectory of the robot in its arena, and line plots (fitness, collisions
//! per simulated minute), as SVG through plotters. Shapes are drawn with plotters; labels
//! are plain SVG `<text>` elements appended afterwards, so no font support is needed.

use std::path::Path;

use evojit_sim::World;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::track::Sample;
use crate::output;

/// The static picture of an arena: walls (points, closed) and body outlines.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub walls: Vec<(Vec<[f64; 2]>, bool)>,
    pub bodies: Vec<Vec<[f64; 2]>>,
}

impl Scene {
    pub fn of(world: &World) -> Scene {
        Scene {
            walls: world.walls().iter().map(|w| (w.points.clone(), w.closed)).collect(),
            bodies: world.bodies().map(|b| b.outline()).collect(),
        }
    }

    fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in self.walls.iter().flat_map(|w| w.0.iter()) {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if !lo[0].is_finite() {
            return ([0.0, 0.0], [1.0, 1.0]);
        }
        (lo, hi)
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Appends `<text>` labels (x, y, size, anchor, text) before `</svg>`.
fn with_labels(svg: String, labels: &[(i32, i32, u32, &str, String)]) -> String {
    let mut extra = String::new();
    for (x, y, size, anchor, text) in labels {
        extra.push_str(&format!(
            "<text x=\"{x}\" y=\"{y}\" font-family=\"sans-serif\" font-size=\"{size}\" text-anchor=\"{anchor}\">{}</text>\n",
            escape(text)
        ));
    }
    match svg.rfind("</svg>") {
        Some(i) => format!("{}{}{}", &svg[..i], extra, &svg[i..]),
        None => svg + &extra,
    }
}

/// The robot's path over the whole run (grey) and from `recent_from` seconds on (blue,
/// start green, end red), in its arena.
pub fn trajectory_svg(
    path: &Path,
    scene: &Scene,
    samples: &[Sample],
    recent_from: f64,
    title: &str,
) -> anyhow::Result<()> {
    let (lo, hi) = scene.bounds();
    let (w, h) = (720i32, (720.0 * (hi[1] - lo[1]) / (hi[0] - lo[0]).max(1e-9)) as i32 + 60);
    let scale = 680.0 / (hi[0] - lo[0]).max(1e-9);
    let px = |p: [f64; 2]| -> (i32, i32) {
        (20 + ((p[0] - lo[0]) * scale) as i32, h - 20 - ((p[1] - lo[1]) * scale) as i32)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w as u32, h as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
        let draw = |pts: Vec<(i32, i32)>, style: ShapeStyle| -> anyhow::Result<()> {
            root.draw(&PathElement::new(pts, style)).map_err(|e| anyhow::anyhow!("{e}"))
        };
        for (pts, closed) in &scene.walls {
            let mut v: Vec<(i32, i32)> = pts.iter().map(|&p| px(p)).collect();
            if *closed && !v.is_empty() {
                v.push(v[0]);
            }
            draw(v, BLACK.stroke_width(3))?;
        }
        for b in &scene.bodies {
            let v: Vec<(i32, i32)> = b.iter().map(|&p| px(p)).collect();
            root.draw(&Polygon::new(v, RGBColor(150, 150, 150).filled()))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        let old: Vec<(i32, i32)> =
            samples.iter().filter(|s| s.t <= recent_from).map(|s| px([s.x, s.y])).collect();
        if old.len() > 1 {
            draw(old, RGBColor(200, 200, 200).stroke_width(1))?;
        }
        let recent: Vec<&Sample> = samples.iter().filter(|s| s.t >= recent_from).collect();
        if recent.len() > 1 {
            draw(recent.iter().map(|s| px([s.x, s.y])).collect(), BLUE.stroke_width(2))?;
        }
        for s in samples
            .windows(2)
            .filter(|w| w[1].collisions > w[0].collisions && w[1].t >= recent_from)
        {
            let c = px([s[1].x, s[1].y]);
            root.draw(&Cross::new(c, 4, RED.stroke_width(1)))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        if let (Some(a), Some(b)) = (recent.first(), recent.last()) {
            let r = (evojit_sim::khepera::RADIUS * scale) as i32;
            root.draw(&Circle::new(px([a.x, a.y]), r, GREEN.stroke_width(2)))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            root.draw(&Circle::new(px([b.x, b.y]), r, RED.stroke_width(2)))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    let svg = with_labels(svg, &[(w / 2, 16, 14, "middle", title.to_string())]);
    output::write_atomic(path, svg.as_bytes())
}

/// A named line in a plot.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
}

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-9);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut v = Vec::new();
    while t <= hi + 1e-9 * span {
        v.push(t);
        t += step;
    }
    v
}

fn fmt_tick(v: f64) -> String {
    if v.abs() >= 10_000.0 {
        format!("{v:.0e}")
    } else if v.fract().abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

/// A line plot with axes, ticks and a legend.
pub fn plot_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> anyhow::Result<()> {
    let (w, h) = (800i32, 480i32);
    let (l, r, t, b) = (80i32, 20i32, 40i32, 50i32);
    let pts =
        series.iter().flat_map(|s| s.points.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if y1 - y0 < 1e-9 {
        y1 = y0 + 1.0;
    }
    if x1 - x0 < 1e-9 {
        x1 = x0 + 1.0;
    }
    let (pad, x0) = ((y1 - y0) * 0.05, x0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let px = |x: f64, y: f64| -> (i32, i32) {
        (
            l + ((x - x0) / (x1 - x0) * (w - l - r) as f64) as i32,
            h - b - ((y - y0) / (y1 - y0) * (h - t - b) as f64) as i32,
        )
    };
    let mut labels: Vec<(i32, i32, u32, &str, String)> = vec![
        (w / 2, 22, 15, "middle", title.to_string()),
        (w / 2 + l / 2, h - 10, 13, "middle", x_label.to_string()),
        (12, t - 10, 13, "start", y_label.to_string()),
    ];
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w as u32, h as u32)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| anyhow::anyhow!("{e}");
        root.fill(&WHITE).map_err(e)?;
        let axis = BLACK.stroke_width(1);
        root.draw(&PathElement::new(vec![(l, t), (l, h - b), (w - r, h - b)], axis)).map_err(e)?;
        for x in nice_ticks(x0, x1) {
            let p = px(x, y0);
            root.draw(&PathElement::new(vec![(p.0, h - b), (p.0, h - b + 5)], axis)).map_err(e)?;
            labels.push((p.0, h - b + 18, 11, "middle", fmt_tick(x)));
        }
        for y in nice_ticks(y0, y1) {
            let p = px(x0, y);
            root.draw(&PathElement::new(vec![(l - 5, p.1), (l, p.1)], axis)).map_err(e)?;
            root.draw(&PathElement::new(
                vec![(l, p.1), (w - r, p.1)],
                RGBColor(235, 235, 235).stroke_width(1),
            ))
            .map_err(e)?;
            labels.push((l - 8, p.1 + 4, 11, "end", fmt_tick(y)));
        }
        for (k, s) in series.iter().enumerate() {
            let v: Vec<(i32, i32)> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|&(x, y)| px(x, y))
                .collect();
            if v.len() > 1 {
                root.draw(&PathElement::new(v, s.color.stroke_width(2))).map_err(e)?;
            } else if let Some(&c) = v.first() {
                root.draw(&Circle::new(c, 3, s.color.filled())).map_err(e)?;
            }
            let ly = t + 8 + 18 * k as i32;
            root.draw(&PathElement::new(
                vec![(w - r - 160, ly), (w - r - 135, ly)],
                s.color.stroke_width(3),
            ))
            .map_err(e)?;
            labels.push((w - r - 128, ly + 4, 12, "start", s.name.clone()));
        }
        root.present().map_err(e)?;
    }
    let svg = with_labels(svg, &labels);
    output::write_atomic(path, svg.as_bytes())
}

/// Collision onsets in each simulated minute (the seed's Fig. 9), as (minute end, count).
pub fn collisions_per_minute(samples: &[Sample]) -> Vec<(f64, f64)> {
    let Some(last) = samples.last() else { return Vec::new() };
    let minutes = (last.t / 60.0).ceil() as usize;
    let mut out = Vec::with_capacity(minutes);
    let mut prev = 0u64;
    let mut i = 0;
    for m in 1..=minutes {
        while i + 1 < samples.len() && samples[i + 1].t <= m as f64 * 60.0 + 1e-9 {
            i += 1;
        }
        let c = samples[i].collisions;
        // A partial last minute is scaled to a rate.
        let span = (samples[i].t - (m - 1) as f64 * 60.0).clamp(1e-9, 60.0);
        out.push((m as f64, (c - prev) as f64 * 60.0 / span));
        prev = c;
    }
    out
}
