//! Evolutionary subsumption (key `subsumption`) and its direct-GP baseline (key
//! `subsumption-direct`) as [`Family`]s of the experiment lifecycle. Progress is in
//! generations (level 1's, then level 2's); `view` replays the saved program on one of the
//! run's test maps; `batch` prints Fig. 12 and 13 as a table per generation beside the
//! paper's statements, and draws them — with both methods when the other method's batch
//! lies in a sibling folder of the same parent.

use std::path::{Path, PathBuf};

use evojit_engine::tree::Tree;
use serde_json::{Value as Json, json};

use super::config::{DIRECT, SUBSUMPTION, SubsumptionConfig};
use super::experiment::{Record, SubsumptionRun, test_maps};
use super::level1::{Assessor, Level1Model};
use super::level2;
use super::plot::{self, Curves};
use super::trial::Levels;
use crate::error::{self, Error};
use crate::lifecycle::{Experiment, Family, Report, Schedule, Summary};

/// Evolutionary subsumption.
pub struct SubsumptionFamily;
/// The direct-GP baseline.
pub struct DirectFamily;

/// What the paper reports (seed 001 §3.4.2; Fig. 12 and 13 give curves, no numbers).
pub const PAPER: [&str; 2] = [
    "paper (10 runs): subsumption succeeds on more than 60 % on average",
    "paper: direct GP takes almost 3x the generations and often converges prematurely; its success rate stays below subsumption's",
];

fn check(config: &SubsumptionConfig, key: &str) -> Result<(), String> {
    if config.experiment != key {
        return Err(format!("experiment = \"{}\": this family is \"{key}\"", config.experiment));
    }
    config.validate()
}

fn build(config: &SubsumptionConfig) -> anyhow::Result<Box<dyn Experiment>> {
    Ok(Box::new(SubsumptionRun::new(config.clone())?))
}

fn restore(config: &SubsumptionConfig, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
    Ok(Box::new(SubsumptionRun::restore(config.clone(), state)?))
}

fn read_json(path: &Path) -> error::Result<Json> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| Error::user(format!("{}: {e}", path.display())))
}

fn view(config: &SubsumptionConfig, dir: &Path, at: Option<f64>) -> error::Result<Report> {
    let path = dir.join("model.json");
    let model = read_json(&path)?;
    let bad = |what: &str| Error::user(format!("{}: {what}", path.display()));
    let tree: Tree = serde_json::from_value(model["program"].clone())
        .map_err(|e| bad(&format!("program: {e}")))?;
    let set = config.level2_set();
    tree.check(&set).map_err(|e| bad(&format!("program: {e}")))?;
    let assessor = if config.is_direct() {
        None
    } else {
        let m: Level1Model = serde_json::from_value(model["level1"].clone())
            .map_err(|e| bad(&format!("level1: {e}")))?;
        Some(Assessor::new(&m).map_err(|e| bad(&format!("level1: {e}")))?)
    };
    let levels = assessor.as_ref().map_or(Levels::Direct, Levels::Subsumption);
    let maps = test_maps(config.run.seed, config.test.maps);
    let k = at.unwrap_or(0.0);
    if !(k >= 0.0 && k.fract() == 0.0 && (k as usize) < maps.len()) {
        return Err(Error::user(format!(
            "--at {k}: a test map number in 0..{} (whole numbers)",
            maps.len()
        )));
    }
    let k = k as usize;
    let picture = dir.join(format!("view-map{k}.svg"));
    plot::trajectory(&tree, &set, levels, maps[k], config.rules(), &picture)?;
    let o = level2::run(&tree, &set, levels, maps[k], config.rules(), false);
    let lines = vec![
        format!(
            "test map {k}: {}, hand-cylinder distance at the end {:.1} cm",
            if o.delivered { "cylinder delivered to the goal" } else { "not delivered" },
            o.distance_cm
        ),
        format!("picture: {}", picture.display()),
    ];
    Ok(Report {
        json: json!({ "map": k, "delivered": o.delivered, "distance_cm": o.distance_cm,
                      "picture": picture }),
        lines,
    })
}

fn plot_dir(dir: &Path) -> error::Result<Vec<PathBuf>> {
    let path = dir.join("log.ndjson");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
    let history: Vec<Record> = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            serde_json::from_str(l)
                .map_err(|e| Error::user(format!("{}:{}: {e}", path.display(), k + 1)))
        })
        .collect::<error::Result<_>>()?;
    Ok(plot::run_pictures(&history, dir)?)
}

fn curve(run: &Summary, key: &str) -> Vec<f64> {
    run.details
        .get(key)
        .and_then(Json::as_array)
        .map(|a| a.iter().filter_map(Json::as_f64).collect())
        .unwrap_or_default()
}

/// Mean and standard deviation of the runs' values.
fn mean_sd(v: &[f64]) -> (f64, f64) {
    plot::mean_sd(&v.iter().map(|&x| vec![x]).collect::<Vec<_>>())
        .first()
        .copied()
        .unwrap_or((f64::NAN, f64::NAN))
}

/// The other method's batch, if it lies in a sibling folder of `out`.
fn sibling(out: &Path, other: &str) -> Option<Curves> {
    let parent = out.parent()?;
    for entry in std::fs::read_dir(parent).ok()?.flatten() {
        let p = entry.path().join("batch.json");
        if entry.path() == out || !p.exists() {
            continue;
        }
        let j: Json = serde_json::from_str(&std::fs::read_to_string(&p).ok()?).ok()?;
        if j["experiment"].as_str() != Some(other) {
            continue;
        }
        let pairs = |k: &str| -> Vec<(f64, f64)> {
            j[k].as_array()
                .map(|a| a.iter().filter_map(|x| Some((x[0].as_f64()?, x[1].as_f64()?))).collect())
                .unwrap_or_default()
        };
        return Some(Curves {
            name: other.to_string(),
            success: pairs("success_mean_sd"),
            fitness: pairs("fitness_mean_sd"),
        });
    }
    None
}

fn batch(config: &SubsumptionConfig, runs: &[Summary], out: &Path) -> Report {
    let key = config.experiment.clone();
    let other = if config.is_direct() { SUBSUMPTION } else { DIRECT };
    let success =
        plot::mean_sd(&runs.iter().map(|r| curve(r, "success_per_generation")).collect::<Vec<_>>());
    let fitness =
        plot::mean_sd(&runs.iter().map(|r| curve(r, "fitness_per_generation")).collect::<Vec<_>>());
    let finals: Vec<f64> =
        runs.iter().filter_map(|r| r.details.get("success_rate").and_then(Json::as_f64)).collect();
    let (m, sd) = mean_sd(&finals);
    let (lo, hi) =
        finals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let walls: Vec<f64> = runs.iter().map(|r| r.wall_seconds).collect();
    let (wm, wsd) = mean_sd(&walls);
    let mine = Curves { name: key.clone(), success: success.clone(), fitness: fitness.clone() };
    let theirs = sibling(out, other);
    let mut lines = vec![format!(
        "{key}: {} runs, Fig. 12 (success rate of the best program on fresh maps) and Fig. 13 (its fitness on the generation's maps, cm, as level2.fitness and level2.trial define it)",
        runs.len()
    )];
    let header = match &theirs {
        Some(t) => format!(
            "{:>4}  {:>18} {:>18}   | {:>18} {:>18}",
            "gen",
            format!("{key} succ %"),
            "fitness cm",
            format!("{} succ %", t.name),
            "fitness cm"
        ),
        None => format!("{:>4}  {:>18} {:>18}", "gen", "success %", "fitness cm"),
    };
    lines.push(header);
    for g in 0..success.len() {
        let cell =
            |v: (f64, f64), scale: f64| format!("{:>7.1} ± {:<8.1}", scale * v.0, scale * v.1);
        let mut line =
            format!("{g:>4}  {:>18} {:>18}", cell(success[g], 100.0), cell(fitness[g], 1.0));
        if let Some(t) = &theirs {
            let s = t.success.get(g).map_or("-".into(), |&v| cell(v, 100.0));
            let f = t.fitness.get(g).map_or("-".into(), |&v| cell(v, 1.0));
            line.push_str(&format!("   | {s:>18} {f:>18}"));
        }
        lines.push(line);
    }
    lines.push(format!(
        "final success on fresh maps: {:.1} % ± {:.1} (min {:.0} %, max {:.0} %) over seeds {}; wall {wm:.1} ± {wsd:.1} s per run",
        100.0 * m,
        100.0 * sd,
        100.0 * lo,
        100.0 * hi,
        runs.iter().map(|r| r.seed.to_string()).collect::<Vec<_>>().join(",")
    ));
    lines.extend(PAPER.iter().map(|s| s.to_string()));
    let mut methods = vec![mine];
    if let Some(t) = theirs {
        methods.push(t);
    }
    let pictures = match plot::batch_figures(&methods, out) {
        Ok(p) => p,
        Err(e) => {
            lines.push(format!("(pictures not drawn: {e:#})"));
            Vec::new()
        }
    };
    lines.extend(pictures.iter().map(|p| format!("picture: {}", p.display())));
    lines.push(format!("results: {}", out.display()));
    let pairs = |v: &[(f64, f64)]| v.iter().map(|&(a, b)| json!([a, b])).collect::<Vec<_>>();
    Report {
        json: json!({
            "experiment": key,
            "runs": runs,
            "success_mean": m,
            "success_sd": sd,
            "success_min": lo,
            "success_max": hi,
            "wall_seconds_mean": wm,
            "success_mean_sd": pairs(&success),
            "fitness_mean_sd": pairs(&fitness),
            "pictures": pictures,
            "paper": PAPER,
        }),
        lines,
    }
}

macro_rules! family {
    ($ty:ident, $key:expr) => {
        impl Family for $ty {
            type Config = SubsumptionConfig;
            const KEY: &'static str = $key;
            fn validate(config: &SubsumptionConfig) -> Result<(), String> {
                check(config, $key)
            }
            fn schedule(config: &SubsumptionConfig) -> Schedule {
                config.schedule()
            }
            fn set_seed(config: &mut SubsumptionConfig, seed: u64) {
                config.run.seed = seed;
            }
            fn build(config: &SubsumptionConfig) -> anyhow::Result<Box<dyn Experiment>> {
                build(config)
            }
            fn restore(
                config: &SubsumptionConfig,
                state: &Json,
            ) -> anyhow::Result<Box<dyn Experiment>> {
                restore(config, state)
            }
            fn view(
                config: &SubsumptionConfig,
                dir: &Path,
                at: Option<f64>,
            ) -> error::Result<Report> {
                view(config, dir, at)
            }
            fn plot(_: &SubsumptionConfig, dir: &Path) -> error::Result<Vec<PathBuf>> {
                plot_dir(dir)
            }
            fn batch(config: &SubsumptionConfig, runs: &[Summary], out: &Path) -> Report {
                batch(config, runs, out)
            }
        }
    };
}

family!(SubsumptionFamily, SUBSUMPTION);
family!(DirectFamily, DIRECT);
