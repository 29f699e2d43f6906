//! `evojit batch FILE --seeds A..B`: the seed's Table 3 — one run per seed, each reported
//! as (run, result, time in simulated minutes), printed beside the paper's ten runs.

use std::path::Path;

use serde::Serialize;

use super::config::ExperimentConfig;
use super::lifecycle::{self, Outcome, RunOptions, Summary};
use crate::error::{CliError, CliResult};

/// Nordin & Banzhaf's Table 3: (result, time in minutes).
pub const PAPER: [(&str, f64); 10] = [
    ("perfect", 1.5),
    ("perfect", 1.5),
    ("backing", 0.5),
    ("perfect", 3.0),
    ("perfect", 2.0),
    ("perfect", 2.0),
    ("perfect", 1.5),
    ("perfect", 2.0),
    ("perfect", 1.0),
    ("dancing", 0.5),
];

/// `A..B` (inclusive) or a comma list.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    if let Some((a, b)) = s.split_once("..") {
        let a: u64 = a.trim().parse().map_err(|_| format!("'{s}': expected A..B"))?;
        let b: u64 = b
            .trim_start_matches('=')
            .trim()
            .parse()
            .map_err(|_| format!("'{s}': expected A..B"))?;
        if a > b || b - a >= 10_000 {
            return Err(format!("'{s}': need A <= B and at most 10000 seeds"));
        }
        return Ok((a..=b).collect());
    }
    s.split(',')
        .map(|x| x.trim().parse::<u64>().map_err(|_| format!("'{s}': not a seed list")))
        .collect()
}

#[derive(Serialize)]
pub struct BatchResult {
    pub runs: Vec<Summary>,
    pub avoided_within_1_5_min: usize,
    pub mean_time_to_avoidance_min: Option<f64>,
    pub mean_wall_seconds: f64,
}

pub fn batch(file: &Path, seeds: &[u64], out: &Path, json: bool) -> CliResult<()> {
    let base = ExperimentConfig::load(file)?;
    let mut runs = Vec::new();
    for &seed in seeds {
        let mut config = base.clone();
        config.run_mut().seed = seed;
        let opts = RunOptions {
            out: Some(out.join(format!("seed{seed}"))),
            json: true,
            quiet: true,
            interrupt_at_min: None,
        };
        match lifecycle::launch(config, &opts)? {
            Outcome::Finished(s) => {
                if !json {
                    eprintln!(
                        "seed {seed}: {} avoidance at {} min, {:.1} wall s",
                        s.strategy,
                        s.time_to_avoidance_min.map_or("-".into(), |t| format!("{t:.2}")),
                        s.wall_seconds
                    );
                }
                runs.push(s)
            }
            Outcome::Interrupted(dir) => {
                return Err(CliError::user(format!(
                    "batch interrupted; finished runs are in {}",
                    dir.display()
                )));
            }
        }
    }
    let times: Vec<f64> = runs.iter().filter_map(|r| r.time_to_avoidance_min).collect();
    let result = BatchResult {
        avoided_within_1_5_min: times.iter().filter(|&&t| t <= 1.5).count(),
        mean_time_to_avoidance_min: (!times.is_empty())
            .then(|| times.iter().sum::<f64>() / times.len() as f64),
        mean_wall_seconds: runs.iter().map(|r| r.wall_seconds).sum::<f64>()
            / runs.len().max(1) as f64,
        runs,
    };
    crate::output::write_json(&out.join("batch.json"), &result)?;
    if json {
        println!("{}", serde_json::to_string(&result).map_err(anyhow::Error::from)?);
        return Ok(());
    }
    println!("Table 3: {} runs of {}", result.runs.len(), file.display());
    println!(
        "{:>5}  {:<18} {:>10} {:>10} {:>8}   | paper: {:>3} {:<8} {:>5}",
        "seed", "result", "since/min", "avoid/min", "wall/s", "run", "result", "time"
    );
    for (k, r) in result.runs.iter().enumerate() {
        let paper = PAPER.get(k).map_or(String::new(), |(s, t)| format!("{s:<8} {t:>5.1}"));
        println!(
            "{:>5}  {:<18} {:>10} {:>10} {:>8.2}   | {:>10} {paper}",
            r.seed,
            r.strategy,
            r.strategy_since_min.map_or("-".into(), |t| format!("{t:.2}")),
            r.time_to_avoidance_min.map_or("-".into(), |t| format!("{t:.2}")),
            r.wall_seconds,
            k + 1,
        );
    }
    println!(
        "avoidance within 1.5 simulated min: {}/{} runs; mean time to avoidance {}; mean wall {:.2} s (paper: 8/10 perfect, ~1.75 min)",
        result.avoided_within_1_5_min,
        result.runs.len(),
        result.mean_time_to_avoidance_min.map_or("-".into(), |t| format!("{t:.2} min")),
        result.mean_wall_seconds
    );
    println!("results: {}", out.display());
    Ok(())
}
