//! The Khepera batch table: the seed's Table 3 — one run per seed, each reported as (run,
//! result, time in simulated minutes), beside the paper's ten runs. The 8-of-10 figure is a
//! benchmark reported here, not a gate (docs/khepera-memory.md).

use std::path::Path;

use serde_json::json;

use crate::lifecycle::{Report, Summary};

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

fn minutes(v: Option<f64>) -> String {
    v.map_or("-".into(), |t| format!("{t:.2}"))
}

/// The table over `runs` (their summaries' Khepera fields).
pub fn table(runs: &[Summary], out: &Path) -> Report {
    let get = |r: &Summary, k: &str| r.details.get(k).and_then(|v| v.as_f64());
    let times: Vec<f64> = runs.iter().filter_map(|r| get(r, "time_to_avoidance_min")).collect();
    let within = times.iter().filter(|&&t| t <= 1.5).count();
    let mean_time = (!times.is_empty()).then(|| times.iter().sum::<f64>() / times.len() as f64);
    let mean_wall = runs.iter().map(|r| r.wall_seconds).sum::<f64>() / runs.len().max(1) as f64;
    let mut lines = vec![
        format!("Table 3: {} runs", runs.len()),
        format!(
            "{:>5}  {:<18} {:>10} {:>10} {:>8}   | paper: {:>3} {:<8} {:>5}",
            "seed", "result", "since/min", "avoid/min", "wall/s", "run", "result", "time"
        ),
    ];
    for (k, r) in runs.iter().enumerate() {
        let paper = PAPER.get(k).map_or(String::new(), |(s, t)| format!("{s:<8} {t:>5.1}"));
        lines.push(format!(
            "{:>5}  {:<18} {:>10} {:>10} {:>8.2}   | {:>10} {paper}",
            r.seed,
            r.details.get("strategy").and_then(|v| v.as_str()).unwrap_or("-"),
            minutes(get(r, "strategy_since_min")),
            minutes(get(r, "time_to_avoidance_min")),
            r.wall_seconds,
            k + 1,
        ));
    }
    lines.push(format!(
        "avoidance within 1.5 simulated min: {within}/{} runs; mean time to avoidance {}; mean wall {mean_wall:.2} s (paper: 8/10 perfect, ~1.75 min)",
        runs.len(),
        mean_time.map_or("-".into(), |t| format!("{t:.2} min")),
    ));
    lines.push(format!("results: {}", out.display()));
    Report {
        json: json!({
            "runs": runs,
            "avoided_within_1_5_min": within,
            "mean_time_to_avoidance_min": mean_time,
            "mean_wall_seconds": mean_wall,
            "paper": PAPER.iter().map(|(s, t)| json!({"result": s, "time_min": t})).collect::<Vec<_>>(),
        }),
        lines,
    }
}
