//! The GP+RL tables printed beside the papers': seed 001 Table 2 (AIBO, GP+RL vs RL+RL after
//! learning, greedy) and seeds 004 Tables 3 and 4 (HOAP-1, steps and state transitions
//! before and after learning), for one run and over a batch of seeds (mean ± sd).

use serde_json::{Value as Json, json};

use super::stats::mean_sd;
use crate::lifecycle::Summary;

/// Seed 001 Table 2: (avg steps, lost box, lost goal) for GP+RL, then RL+RL.
pub const PAPER_AIBO: [[f64; 6]; 10] = [
    [19.6, 0.0, 1.0, 20.0, 0.0, 1.0],
    [14.7, 0.0, 0.0, 53.0, 2.0, 2.0],
    [24.0, 0.0, 1.0, 26.7, 0.0, 1.0],
    [10.3, 0.0, 0.0, 11.0, 0.0, 0.0],
    [21.6, 0.0, 0.0, 88.0, 3.0, 3.0],
    [13.5, 0.0, 0.0, 10.5, 0.0, 0.0],
    [26.7, 0.0, 1.0, 26.0, 0.0, 1.0],
    [23.0, 0.0, 1.0, 13.0, 0.0, 0.0],
    [21.5, 0.0, 0.0, 10.5, 0.0, 0.0],
    [13.5, 0.0, 0.0, 29.0, 0.0, 1.0],
];

/// Seed 004 Tables 3 and 4: steps before, after; transitions before, after.
pub const PAPER_HOAP: [[f64; 4]; 6] = [
    [7.3, 8.5, 7.0, 8.0],
    [10.7, 5.6, 10.3, 4.0],
    [16.3, 12.8, 16.0, 12.5],
    [14.0, 15.3, 14.0, 13.5],
    [14.7, 12.3, 14.7, 8.3],
    [11.3, 10.9, 10.3, 9.9],
];

fn f(v: &Json, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64().unwrap_or(f64::NAN)
}

/// One run's table (from its summary details).
pub fn lines(experiment: &str, d: &Json) -> Vec<String> {
    let rows = d["table"].as_array().cloned().unwrap_or_default();
    let mut out = Vec::new();
    if experiment == "aibo" {
        out.push(
            "Table 2 (greedy, after learning): avg steps / lost box / lost goal / success".into(),
        );
        out.push(format!(
            "{:>3} | {:>22} | {:>22} | {:>6} | paper GP+RL        RL+RL",
            "#", "GP+RL", "RL+RL", "before"
        ));
        for (i, r) in rows.iter().enumerate() {
            let cell = |m: &str| {
                format!(
                    "{:5.1} {:4.1} {:4.1} {:4.2}",
                    f(r, &[m, "after", "steps"]),
                    f(r, &[m, "after", "lost_box"]),
                    f(r, &[m, "after", "lost_goal"]),
                    f(r, &[m, "after", "success"])
                )
            };
            let p = PAPER_AIBO.get(i).map_or(String::new(), |p| {
                format!(
                    "{:5.1} {:.0} {:.0}  {:5.1} {:.0} {:.0}",
                    p[0], p[1], p[2], p[3], p[4], p[5]
                )
            });
            out.push(format!(
                "{:>3} | {:>22} | {:>22} | {:6.1} | {p}",
                i + 1,
                cell("gprl"),
                cell("rlrl"),
                f(r, &["gprl", "before", "steps"])
            ));
        }
        out.push(format!(
            "GP+RL better in {} of {} situations, RL+RL in {} (target: GP+RL >= 7; the paper: 6 of 10)",
            d["gprl_better"], rows.len(), d["rlrl_better"]
        ));
    } else {
        out.push(
            "Tables 3/4 (greedy): steps before / after, transitions before / after, success after"
                .into(),
        );
        for (i, r) in rows.iter().enumerate() {
            let p = PAPER_HOAP.get(i).map_or(String::new(), |p| {
                format!("| paper {:5.1} {:5.1}  {:5.1} {:5.1}", p[0], p[1], p[2], p[3])
            });
            out.push(format!(
                "{:>3} | {:5.1} {:5.1} | {:5.1} {:5.1} | {:4.2} {p}",
                i + 1,
                f(r, &["gprl", "before", "steps"]),
                f(r, &["gprl", "after", "steps"]),
                f(r, &["gprl", "before", "transitions"]),
                f(r, &["gprl", "after", "transitions"]),
                f(r, &["gprl", "after", "success"])
            ));
        }
        out.push(format!(
            "after learning better in {} of {} situations by steps, {} by transitions (target >= 5; the paper: 4 of 6 and 5 of 6)",
            d["after_better"], rows.len(), d["after_better_transitions"]
        ));
    }
    out.push(format!(
        "GP stage: {:.1} % fresh success, {:.2} s",
        100.0 * f(d, &["gp_success_rate"]),
        f(d, &["gp_seconds"])
    ));
    out
}

fn col(runs: &[Summary], i: usize, path: &[&str]) -> (f64, f64) {
    let v: Vec<f64> = runs
        .iter()
        .map(|r| r.details.get("table").and_then(|t| t.get(i)).map_or(f64::NAN, |row| f(row, path)))
        .collect();
    mean_sd(&v)
}

fn pm(x: (f64, f64)) -> String {
    format!("{:5.1}±{:<4.1}", x.0, x.1)
}

/// The table over seeds: every cell mean ± sd across the runs (situation `i` of each run).
pub fn batch(experiment: &str, runs: &[Summary]) -> (Json, Vec<String>) {
    let n = runs.iter().filter_map(|r| r.details.get("situations")?.as_u64()).max().unwrap_or(0)
        as usize;
    let count = |k: &str| {
        mean_sd(
            &runs
                .iter()
                .map(|r| r.details.get(k).and_then(Json::as_f64).unwrap_or(f64::NAN))
                .collect::<Vec<_>>(),
        )
    };
    let mut lines = vec![format!(
        "{experiment}: {} seeds, situation k of every seed (its k-th hard start), mean ± sd",
        runs.len()
    )];
    let mut rows = Vec::new();
    if experiment == "aibo" {
        lines.push(format!(
            "{:>3} | {:>11} {:>11} {:>11} | {:>11} {:>11} {:>11} | paper",
            "#", "GP+RL", "lost box", "lost goal", "RL+RL", "lost box", "lost goal"
        ));
        for i in 0..n {
            let g = [
                col(runs, i, &["gprl", "after", "steps"]),
                col(runs, i, &["gprl", "after", "lost_box"]),
                col(runs, i, &["gprl", "after", "lost_goal"]),
            ];
            let r = [
                col(runs, i, &["rlrl", "after", "steps"]),
                col(runs, i, &["rlrl", "after", "lost_box"]),
                col(runs, i, &["rlrl", "after", "lost_goal"]),
            ];
            let p = PAPER_AIBO.get(i).map_or(String::new(), |p| {
                format!("{:.1} {:.0} {:.0} | {:.1} {:.0} {:.0}", p[0], p[1], p[2], p[3], p[4], p[5])
            });
            lines.push(format!(
                "{:>3} | {} {} {} | {} {} {} | {p}",
                i + 1,
                pm(g[0]),
                pm(g[1]),
                pm(g[2]),
                pm(r[0]),
                pm(r[1]),
                pm(r[2])
            ));
            rows.push(json!({"gprl": g, "rlrl": r}));
        }
        let (gb, rb) = (count("gprl_better"), count("rlrl_better"));
        let hit = runs
            .iter()
            .filter(|r| r.details.get("gprl_better").and_then(Json::as_u64).is_some_and(|v| v >= 7))
            .count();
        lines.push(format!("GP+RL better in {:.1} ± {:.1} situations, RL+RL in {:.1} ± {:.1}; GP+RL >= 7 of 10 in {hit} of {} seeds (paper: 6 of 10)", gb.0, gb.1, rb.0, rb.1, runs.len()));
        (
            json!({"situations": n, "rows": rows, "gprl_better": gb, "rlrl_better": rb, "seeds_at_target": hit}),
            lines,
        )
    } else {
        lines.push(format!(
            "{:>3} | {:>11} {:>11} | {:>11} {:>11} | paper",
            "#", "steps bef.", "after", "trans bef.", "after"
        ));
        for i in 0..n {
            let c = [
                col(runs, i, &["gprl", "before", "steps"]),
                col(runs, i, &["gprl", "after", "steps"]),
                col(runs, i, &["gprl", "before", "transitions"]),
                col(runs, i, &["gprl", "after", "transitions"]),
            ];
            let p = PAPER_HOAP.get(i).map_or(String::new(), |p| {
                format!("{:.1} {:.1} | {:.1} {:.1}", p[0], p[1], p[2], p[3])
            });
            lines.push(format!(
                "{:>3} | {} {} | {} {} | {p}",
                i + 1,
                pm(c[0]),
                pm(c[1]),
                pm(c[2]),
                pm(c[3])
            ));
            rows.push(json!(c));
        }
        let ab = count("after_better");
        let hit = runs
            .iter()
            .filter(|r| {
                r.details.get("after_better").and_then(Json::as_u64).is_some_and(|v| v >= 5)
            })
            .count();
        lines.push(format!("after better in {:.1} ± {:.1} of {n} situations; >= 5 in {hit} of {} seeds (paper: 4 of 6)", ab.0, ab.1, runs.len()));
        (json!({"situations": n, "rows": rows, "after_better": ab, "seeds_at_target": hit}), lines)
    }
}
