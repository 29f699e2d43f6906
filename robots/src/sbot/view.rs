//! `evojit view DIR -g N`: the elite genome of logged generation N (the next logged one if N
//! was not logged, the last one without `-g`, as §3.5's "View experiment") replayed in one
//! evaluation (with the remote-controlled light-carrier when the config has one), drawn as
//! a trajectory picture and as an animated replay.
//!
//! The replay is an SVG animation (SMIL `animateTransform`): a text file any browser plays,
//! written directly without a new dependency, small (one keyframe list per object rather
//! than one bitmap per frame, as a GIF would need) and identical for identical runs, so it
//! can be compared and tested like the logs.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use evojit_jit::ctrnn::CtrnnCompiler;
use serde::Serialize;
use serde_json::Value as Json;

use super::config::SbotExpConfig;
use super::evaluate::{Frame, VIEW_STREAM, run_trials};
use super::plot::records;
use super::scenario::TrialSpec;
use crate::error::{self, Error};
use crate::output;

#[derive(Clone, Debug, Serialize)]
pub struct ViewResult {
    pub generation: u64,
    pub level: u32,
    pub fitness: f64,
    pub success: bool,
    pub picture: PathBuf,
    pub animation: PathBuf,
}

/// The logged elite for `-g N` (see the module doc): (generation, level, genome).
pub fn elite(dir: &Path, at: Option<u64>) -> error::Result<(u64, u32, Vec<f64>)> {
    let recs = records(dir)?;
    let logged: Vec<&Json> = recs.iter().filter(|r| r["elite_genome"].is_array()).collect();
    let pick = match at {
        None => logged.last().copied(),
        Some(g) => logged.iter().copied().find(|r| r["generation"].as_u64() >= Some(g)),
    };
    let Some(r) = pick else {
        let last = logged.last().and_then(|r| r["generation"].as_u64());
        return Err(Error::user(format!(
            "{}: no elite genome logged at or after generation {} (last logged: {})",
            dir.join("log.ndjson").display(),
            at.unwrap_or(0),
            last.map_or("none".into(), |g| g.to_string())
        )));
    };
    let genome: Vec<f64> = serde_json::from_value(r["elite_genome"].clone())?;
    let g = r["generation"].as_u64().unwrap_or(0);
    Ok((g, r["level"].as_u64().unwrap_or(0) as u32, genome))
}

pub fn view(cfg: &SbotExpConfig, dir: &Path, at: Option<f64>) -> error::Result<ViewResult> {
    let (generation, level, genome) = elite(dir, at.map(|g| g.ceil() as u64))?;
    let compiler = super::run::compiler_for(cfg)?;
    let spec = TrialSpec {
        seed: evojit_engine::ga::individual_seed(cfg.seed, VIEW_STREAM, generation),
        index: 0,
        level,
    };
    let mut frames = Vec::new();
    let r = run_trials(
        cfg,
        &genome,
        &[spec],
        cfg.has_remote_controlled_robot,
        compiler.as_ref().map(|c: &CtrnnCompiler| c),
        Some(&mut frames),
    )?[0];
    let picture = dir.join(format!("view-g{generation:04}.svg"));
    let animation = dir.join(format!("view-g{generation:04}-replay.svg"));
    let title = format!(
        "{} generation {generation}{}: fitness {:.2}, {}",
        cfg.experiment_name,
        if cfg.levelled() { format!(" level {level}") } else { String::new() },
        r.fitness,
        if r.success { "success" } else { "no success" }
    );
    output::write_atomic(&picture, svg(cfg, &frames, &title, false).as_bytes())?;
    output::write_atomic(&animation, svg(cfg, &frames, &title, true).as_bytes())?;
    Ok(ViewResult { generation, level, fitness: r.fitness, success: r.success, picture, animation })
}

/// (x, y, heading) of an object at a keyframe.
type Keyframe = (f64, f64, f64);

/// Makes successive headings continuous (no jump at ±π), so the replay turns the short way.
fn unwrap_angles(track: &mut [Keyframe]) {
    for i in 1..track.len() {
        let d = evojit_sim::wrap_angle(track[i].2 - track[i - 1].2);
        track[i].2 = track[i - 1].2 + d;
    }
}

const ROBOT_COLOURS: [&str; 3] = ["#1f4fd0", "#c03030", "#7a2fb0"];

/// The arena, the paths, and the final (static) or moving (animated) objects.
pub fn svg(cfg: &SbotExpConfig, frames: &[Frame], title: &str, animated: bool) -> String {
    let s = &cfg.sbot;
    let scale = 600.0 / s.arena_width.max(s.arena_length);
    let (w, h) = (s.arena_width * scale + 40.0, s.arena_length * scale + 60.0);
    let x = |v: f64| 20.0 + v * scale;
    let y = |v: f64| h - 20.0 - v * scale;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\">"
    );
    let _ = writeln!(o, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(
        o,
        "<text x=\"{:.0}\" y=\"18\" font-family=\"sans-serif\" font-size=\"14\" text-anchor=\"middle\">{}</text>",
        w / 2.0,
        title.replace('&', "&amp;").replace('<', "&lt;")
    );
    let _ = writeln!(
        o,
        "<rect x=\"20\" y=\"40\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"black\" stroke-width=\"3\"/>",
        s.arena_width * scale,
        s.arena_length * scale
    );
    let (kl, kw) = (s.brick_length * scale, s.brick_width * scale);
    for b in frames.first().map_or(&[][..], |f| &f.bricks[..]) {
        let _ = writeln!(
            o,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{kl:.1}\" height=\"{kw:.1}\" fill=\"#999\" transform=\"translate({:.1} {:.1}) rotate({:.1})\"/>",
            -kl / 2.0,
            -kw / 2.0,
            x(b.x),
            y(b.y),
            -b.theta.to_degrees()
        );
    }
    let n = frames.len();
    let dur = (n as f64 * cfg.iteration_seconds).max(0.1);
    // At most ~400 keyframes.
    let stride = n.div_ceil(400).max(1);
    let keys: Vec<&Frame> = frames.iter().step_by(stride).chain(frames.last()).collect();
    let path = |pts: Vec<(f64, f64)>| -> String {
        pts.iter()
            .enumerate()
            .map(|(i, p)| format!("{}{:.1},{:.1}", if i == 0 { "M" } else { " L" }, x(p.0), y(p.1)))
            .collect()
    };
    let mut objects: Vec<(String, Vec<Keyframe>)> = Vec::new();
    let robots = frames.first().map_or(0, |f| f.robots.len());
    let r = s.robot_radius * scale;
    for k in 0..robots {
        let c = ROBOT_COLOURS[k.min(ROBOT_COLOURS.len() - 1)];
        let pts: Vec<(f64, f64)> = frames.iter().map(|f| (f.robots[k].x, f.robots[k].y)).collect();
        let _ = writeln!(
            o,
            "<path d=\"{}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"1.5\" opacity=\"0.6\"/>",
            path(pts)
        );
        let shape = format!(
            "<circle r=\"{r:.1}\" fill=\"{c}\" fill-opacity=\"0.35\" stroke=\"{c}\"/><line x2=\"{r:.1}\" stroke=\"black\" stroke-width=\"2\"/>"
        );
        objects.push((
            shape,
            keys.iter().map(|f| (f.robots[k].x, f.robots[k].y, f.robots[k].theta)).collect(),
        ));
    }
    let boxes = frames.first().map_or(0, |f| f.boxes.len());
    let (bl, bw) = (s.lightbox_length * scale, s.lightbox_width * scale);
    for k in 0..boxes {
        let pts: Vec<(f64, f64)> = frames.iter().map(|f| (f.boxes[k].x, f.boxes[k].y)).collect();
        let _ = writeln!(
            o,
            "<path d=\"{}\" fill=\"none\" stroke=\"#2a9a2a\" stroke-dasharray=\"4 3\"/>",
            path(pts)
        );
        let shape = format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{bl:.1}\" height=\"{bw:.1}\" fill=\"#5fcf5f\" stroke=\"#206020\"/>",
            -bl / 2.0,
            -bw / 2.0
        );
        objects.push((
            shape,
            keys.iter().map(|f| (f.boxes[k].x, f.boxes[k].y, f.boxes[k].theta)).collect(),
        ));
    }
    let lights = frames.first().map_or(0, |f| f.lights.len());
    for k in 0..lights {
        let shape =
            "<circle r=\"7\" fill=\"#ffd700\" stroke=\"#a08000\" stroke-width=\"2\"/>".to_string();
        objects.push((shape, keys.iter().map(|f| (f.lights[k][0], f.lights[k][1], 0.0)).collect()));
    }
    for (shape, track) in &mut objects {
        unwrap_angles(track);
        let Some(last) = track.last() else { continue };
        // SVG's y axis points down: angles turn the other way.
        let deg = |t: f64| -t.to_degrees();
        if !animated {
            let _ = writeln!(
                o,
                "<g transform=\"translate({:.1} {:.1}) rotate({:.1})\">{shape}</g>",
                x(last.0),
                y(last.1),
                deg(last.2)
            );
            continue;
        }
        let tr: Vec<String> =
            track.iter().map(|p| format!("{:.1} {:.1}", x(p.0), y(p.1))).collect();
        let rot: Vec<String> = track.iter().map(|p| format!("{:.1}", deg(p.2))).collect();
        let _ = writeln!(
            o,
            "<g><animateTransform attributeName=\"transform\" type=\"translate\" dur=\"{dur:.2}s\" repeatCount=\"indefinite\" values=\"{}\"/>\
             <g><animateTransform attributeName=\"transform\" type=\"rotate\" dur=\"{dur:.2}s\" repeatCount=\"indefinite\" values=\"{}\"/>{shape}</g></g>",
            tr.join(";"),
            rot.join(";")
        );
    }
    o.push_str("</svg>\n");
    o
}
