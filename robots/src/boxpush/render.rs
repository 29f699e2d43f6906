//! Pictures of the box-pushing experiments: a trial's paths (robot, box, goal) as SVG, and the
//! fitness curve of the GP stage from its log.

use std::path::Path;

use evojit_sim::boxpush::{Scene, V2};
use plotters::style::RGBColor;

use crate::khepera::render::{Series, plot_svg};
use crate::output;

/// The paths of one trial (one scene per step, the start first) as an SVG file.
pub fn trial_svg(
    path: &Path,
    title: &str,
    scenes: &[Scene],
    radii: (f64, f64, f64),
) -> anyhow::Result<()> {
    let (rr, br, gr) = radii;
    let pts = scenes.iter().flat_map(|s| [s.robot, s.box_at, s.goal]);
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in pts {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    let m = rr.max(gr) * 1.5;
    let (x0, y0, w, h) =
        (x0 - m, y0 - m, (x1 - x0 + 2.0 * m).max(0.1), (y1 - y0 + 2.0 * m).max(0.1));
    let px = 600.0 / w.max(h);
    let tx = |p: V2| ((p.x - x0) * px, (y0 + h - p.y) * px);
    let poly = |f: &dyn Fn(&Scene) -> V2, color: &str| {
        let pts: Vec<String> = scenes
            .iter()
            .map(|s| {
                let (x, y) = tx(f(s));
                format!("{x:.1},{y:.1}")
            })
            .collect();
        format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\"/>",
            pts.join(" ")
        )
    };
    let circle = |c: V2, r: f64, style: &str| {
        let (x, y) = tx(c);
        format!("<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{:.1}\" {style}/>", r * px)
    };
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0}\" height=\"{:.0}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"8\" y=\"18\" font-size=\"14\">{title}</text>\n",
        w * px,
        h * px + 10.0
    );
    if let (Some(first), Some(last)) = (scenes.first(), scenes.last()) {
        svg += &circle(first.goal, gr, "fill=\"#c8f0c8\" stroke=\"green\"");
        svg += &poly(&|s| s.robot, "#4060d0");
        svg += &poly(&|s| s.box_at, "#c06000");
        svg += &circle(first.robot, rr, "fill=\"none\" stroke=\"#4060d0\" stroke-dasharray=\"3\"");
        svg += &circle(first.box_at, br, "fill=\"none\" stroke=\"#c06000\" stroke-dasharray=\"3\"");
        svg += &circle(last.robot, rr, "fill=\"none\" stroke=\"#4060d0\"");
        svg += &circle(last.box_at, br, "fill=\"#f0c080\" stroke=\"#c06000\"");
        let (x, y) = tx(last.robot);
        let (hx, hy) = (last.heading.x * rr * px, -last.heading.y * rr * px);
        svg += &format!(
            "<line x1=\"{x:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#4060d0\"/>",
            x + hx,
            y + hy
        );
    }
    svg += "\n</svg>\n";
    output::write_atomic(path, svg.as_bytes())
}

/// Best and mean error per generation, from the GP log's records.
pub fn fitness_svg(path: &Path, records: &[serde_json::Value]) -> anyhow::Result<()> {
    let series = |key: &str, name: &str, color| Series {
        name: name.into(),
        points: records
            .iter()
            .filter_map(|r| Some((r["generation"].as_f64()?, r[key].as_f64()?)))
            .collect(),
        color,
    };
    plot_svg(
        path,
        "box pushing, GP stage",
        "generation",
        "error (mean over trials)",
        &[
            series("best", "best", RGBColor(40, 90, 200)),
            series("mean", "mean", RGBColor(200, 90, 40)),
        ],
    )
}

/// The records of a results folder's `log.ndjson`.
pub fn read_log(dir: &Path) -> crate::error::Result<Vec<serde_json::Value>> {
    let path = dir.join("log.ndjson");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| crate::error::Error::user(format!("{}: {e}", path.display())))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            serde_json::from_str(l)
                .map_err(|e| crate::error::Error::user(format!("{}: {e}", path.display())))
        })
        .collect()
}
