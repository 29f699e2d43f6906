//! The box-pushing families through the `evojit` binary, on small configs: the JSON summary,
//! the same log whatever the thread count, interrupt + resume equals an uninterrupted run,
//! view and plot, and a malformed file (exit 2 naming the field).

#[path = "khepera_common/mod.rs"]
mod common;
use common::*;

use std::path::Path;

const GP: &str = include_str!("../experiments/boxpush-gp.toml");

/// A GP stage small enough for a test.
fn small_gp() -> String {
    with(
        GP,
        &[
            ("population", "60"),
            ("generations", "4"),
            ("trials", "12"),
            ("fresh_trials", "20"),
            ("checkpoint_every", "1"),
        ],
    )
}

fn run(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    evojit(&args)
}

fn summary(stdout: &str) -> serde_json::Value {
    let last = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(last).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

/// Threads 1 vs 2 give the same log; interrupting and resuming gives the same log and
/// `compare` files as a straight run; returns the straight run's summary.
fn lifecycle(name: &str, text: &str, at: &str, compare: &[&str]) -> serde_json::Value {
    let dir = tmp(name);
    let file = write(&dir, "x.toml", text);
    let s = summary(&ok(&run(&file, &dir.join("straight"), &["--threads", "2"])));
    ok(&run(&file, &dir.join("one"), &["--threads", "1"]));
    assert_eq!(
        read(&dir.join("straight/log.ndjson")),
        read(&dir.join("one/log.ndjson")),
        "1 vs 2 threads"
    );
    let broken = dir.join("broken");
    let out = run(&file, &broken, &["--interrupt-at", at]);
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    ok(&evojit(&["resume", broken.to_str().unwrap(), "--json"]));
    for f in std::iter::once("log.ndjson").chain(compare.iter().copied()) {
        assert_eq!(read(&dir.join("straight").join(f)), read(&broken.join(f)), "{f} after resume");
    }
    ok(&evojit(&["plot", dir.join("straight").to_str().unwrap()]));
    ok(&evojit(&["view", dir.join("straight").to_str().unwrap()]));
    s
}

fn malformed(name: &str, text: &str, key: &str, value: &str, field: &str) {
    let dir = tmp(name);
    let file = write(&dir, "bad.toml", &with(text, &[(key, value)]));
    let out = run(&file, &dir.join("res"), &[]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(field) && err.contains("bad.toml"), "names file and field: {err}");
}

#[test]
fn gp_stage_lifecycle() {
    let s = lifecycle("gp", &small_gp(), "2", &["model.json", "best.txt"]);
    assert_eq!(s["experiment"], "boxpush-gp");
    let rate = s["gp_success_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate), "{s}");
    assert!(s["gp_seconds"].as_f64().unwrap() > 0.0);
    assert!(
        s["best_program"].as_str().unwrap().starts_with("(box_where")
            || s["best_program"].as_str().unwrap().starts_with("(goal_where"),
        "head rule: {s}"
    );
}

#[test]
fn gp_stage_backends_agree() {
    // The three runners have one semantics: same seed, same log.
    let dir = tmp("gp-backends");
    let logs: Vec<String> = ["interp", "jit", "auto"]
        .iter()
        .map(|b| {
            let f = write(
                &dir,
                &format!("{b}.toml"),
                &with(&small_gp(), &[("backend", &format!("\"{b}\""))]),
            );
            ok(&run(&f, &dir.join(b), &[]));
            read(&dir.join(b).join("log.ndjson"))
        })
        .collect();
    assert_eq!(logs[0], logs[1], "interp vs jit");
    assert_eq!(logs[0], logs[2], "interp vs auto");
}

#[test]
fn gp_stage_malformed_file() {
    malformed("gp-bad", &small_gp(), "population", "1", "gp.tree.population");
    malformed("gp-bad2", &small_gp(), "max_size", "0", "gp.tree.operators.limits.max_size");
    malformed("gp-bad3", &small_gp(), "turn_deg", "-3.0", "gp.world.turn_deg");
}
