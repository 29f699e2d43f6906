//! Pictures: level 1's best error per generation (Fig. 10), level 2's best fitness and
//! success rate per generation (one run; Fig. 12 and 13 over a batch), and the robots'
//! trajectories on one map (Fig. 11), as SVG.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use evojit_engine::tree::{PrimitiveSet, Tree, valued};
use evojit_sim::eyehand::{ARENA, GOAL_AREA, Map};
use plotters::style::RGBColor;

use super::experiment::Record;
use super::trial::{Levels, Rules, Trial};
use crate::khepera::render::{Series, plot_svg};

pub const BLUE: RGBColor = RGBColor(31, 119, 180);
pub const ORANGE: RGBColor = RGBColor(230, 120, 20);
pub const GREEN: RGBColor = RGBColor(40, 150, 60);

/// `level1.svg` (subsumption) and `level2.svg` of one run.
pub fn run_pictures(history: &[Record], dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let l1: Vec<&Record> = history.iter().filter(|r| r.level == 1).collect();
    if !l1.is_empty() {
        let curve = |k: usize| -> Vec<(f64, f64)> {
            l1.iter().map(|r| (r.generation as f64, r.level1_errors[k])).collect()
        };
        let path = dir.join("level1.svg");
        plot_svg(
            &path,
            "Level 1: best mean error of distance assessing (Fig. 10)",
            "generation",
            "error (cm)",
            &[
                Series { name: "eye-hand".into(), points: curve(0), color: BLUE },
                Series { name: "eye-object".into(), points: curve(1), color: ORANGE },
            ],
        )?;
        out.push(path);
    }
    let l2: Vec<&Record> = history.iter().filter(|r| r.level == 2).collect();
    let path = dir.join("level2.svg");
    plot_svg(
        &path,
        "Best program: fitness (cm, max over maps) and success rate (%)",
        "generation",
        "cm / %",
        &[
            Series {
                name: "fitness (cm)".into(),
                points: l2.iter().map(|r| (r.generation as f64, r.best_fitness)).collect(),
                color: BLUE,
            },
            Series {
                name: "success (%)".into(),
                points: l2.iter().map(|r| (r.generation as f64, 100.0 * r.success_rate)).collect(),
                color: GREEN,
            },
        ],
    )?;
    out.push(path);
    Ok(out)
}

/// Replays `tree` on `map` (the whole task) and draws the arena, the eye's and the hand's
/// paths, the cylinder's start and end and the goal area (Fig. 11).
pub fn trajectory(
    tree: &Tree,
    set: &PrimitiveSet,
    levels: Levels,
    map: Map,
    rules: Rules,
    path: &Path,
) -> anyhow::Result<PathBuf> {
    let mut trial = Trial::new(map, levels, rules, false);
    trial.track = Some(vec![(map.eye, map.hand, map.cylinder)]);
    let _ = valued::run_trial(tree, set, &mut trial, 100_000);
    let track = trial.track.take().unwrap_or_default();
    let s = 500.0 / ARENA;
    let p = |x: f64, y: f64| (20.0 + x * s, 20.0 + (ARENA - y) * s);
    let mut svg = String::from(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"540\" height=\"580\">\n<rect x=\"20\" y=\"20\" width=\"500\" height=\"500\" fill=\"white\" stroke=\"black\"/>\n",
    );
    let (gx, gy) = p(map.goal.x, map.goal.y);
    let _ = writeln!(
        svg,
        "<circle cx=\"{gx:.1}\" cy=\"{gy:.1}\" r=\"{:.1}\" fill=\"#cce0ff\" stroke=\"blue\"/>",
        GOAL_AREA * s
    );
    for (k, colour) in [(0usize, "#888888"), (1, "#d62728")] {
        let pts: Vec<String> = track
            .iter()
            .map(|f| {
                let pose = if k == 0 { f.0 } else { f.1 };
                let (x, y) = p(pose.x, pose.y);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let _ = writeln!(
            svg,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>",
            pts.join(" ")
        );
    }
    let (cx, cy) = p(map.cylinder.x, map.cylinder.y);
    let _ = writeln!(
        svg,
        "<circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"6\" fill=\"none\" stroke=\"green\"/>"
    );
    if let Some(last) = track.last() {
        let (x, y) = p(last.2.x, last.2.y);
        let _ = writeln!(svg, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"green\"/>");
    }
    let _ = writeln!(
        svg,
        "<text x=\"20\" y=\"545\" font-size=\"13\">grey: eye, red: hand, green ring: cylinder at the start, green: at the end, blue: goal area — {}</text>\n<text x=\"20\" y=\"565\" font-size=\"13\">{} actions, delivered: {}</text>\n</svg>",
        if trial.delivered() { "delivered" } else { "not delivered" },
        track.len() - 1,
        trial.delivered()
    );
    crate::output::write_atomic(path, svg.as_bytes())?;
    Ok(path.to_path_buf())
}

/// Mean and standard deviation of equally long curves, generation by generation (shorter
/// curves are left out where they end).
pub fn mean_sd(curves: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let n = curves.iter().map(Vec::len).max().unwrap_or(0);
    (0..n)
        .map(|g| {
            let v: Vec<f64> = curves.iter().filter_map(|c| c.get(g).copied()).collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64;
            (m, var.sqrt())
        })
        .collect()
}

/// One method's mean curves over a batch.
pub struct Curves {
    pub name: String,
    pub success: Vec<(f64, f64)>,
    pub fitness: Vec<(f64, f64)>,
}

/// Fig. 12 (`fig12.svg`, success rate) and Fig. 13 (`fig13.svg`, best fitness) over the
/// methods given, means over seeds.
pub fn batch_figures(methods: &[Curves], out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let colours = [BLUE, ORANGE, GREEN];
    let series = |f: &dyn Fn(&Curves) -> Vec<(f64, f64)>, scale: f64| -> Vec<Series> {
        methods
            .iter()
            .zip(colours.iter().cycle())
            .map(|(m, &color)| Series {
                name: m.name.clone(),
                points: f(m).iter().enumerate().map(|(g, v)| (g as f64, scale * v.0)).collect(),
                color,
            })
            .collect()
    };
    let f12 = out.join("fig12.svg");
    plot_svg(
        &f12,
        "Fig. 12: averaged success rate (fresh maps)",
        "generation",
        "success (%)",
        &series(&|m| m.success.clone(), 100.0),
    )?;
    let f13 = out.join("fig13.svg");
    plot_svg(
        &f13,
        "Fig. 13: best individual's averaged fitness",
        "generation",
        "fitness (cm)",
        &series(&|m| m.fitness.clone(), 1.0),
    )?;
    Ok(vec![f12, f13])
}
