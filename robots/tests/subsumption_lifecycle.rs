//! Evolutionary subsumption and its direct baseline through the `evojit` binary, on small
//! configs: the JSON summary's fields, the results folder, interrupt + resume equals an
//! uninterrupted run (also across level 1 → level 2), same log with 1 and 2 threads, view
//! and plot, batch with both methods, and malformed files → exit 2 naming the field.

mod khepera_common;
use khepera_common::{evojit, ok, read, run, summary, tmp_in, with, write};

use std::path::{Path, PathBuf};

const SUBSUMPTION: &str = include_str!("../experiments/subsumption.toml");
const DIRECT: &str = include_str!("../experiments/subsumption-direct.toml");

/// A small run: both populations tiny, a few generations of each level.
fn small(text: &str) -> String {
    with(
        text,
        &[
            ("checkpoint_every", "2"),
            ("population", "60"),
            ("generations", "4"),
            ("ramp", "2"),
            ("maps", "20"),
        ],
    )
}

fn tmp(name: &str) -> PathBuf {
    tmp_in("subsumption", name)
}

#[test]
fn run_reports_the_fields_and_view_and_plot_work() {
    let dir = tmp("e2e");
    let file = write(&dir, "x.toml", &small(SUBSUMPTION));
    let res = dir.join("res");
    let s = summary(&ok(&run(&file, &res, &[])));
    for key in [
        "experiment",
        "seed",
        "generations",
        "success_rate",
        "best_fitness",
        "wall_seconds",
        "results",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}: {s}");
    }
    assert_eq!(s["experiment"], "subsumption");
    assert_eq!(s["generations"], 4);
    let rate = s["success_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate) && (rate * 20.0).fract() == 0.0, "{rate} of 20 maps");
    let log = read(&res.join("log.ndjson"));
    let records: Vec<serde_json::Value> =
        log.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(records.len(), 8, "4 generations of level 1, then 4 of level 2");
    assert!(records[..4].iter().all(|r| r["level"] == 1 && r["level1_errors"].is_array()));
    let cases: Vec<u64> = records[4..].iter().map(|r| r["cases"].as_u64().unwrap()).collect();
    assert_eq!(cases, vec![1, 5, 10, 10], "fitness cases rise from 1 to 10");
    for f in ["model.json", "level1.svg", "level2.svg", "trajectory.svg", "summary.json"] {
        assert!(res.join(f).exists(), "missing {f}");
    }
    std::fs::remove_file(res.join("level2.svg")).unwrap();
    ok(&evojit(&["plot", res.to_str().unwrap()]));
    assert!(res.join("level2.svg").exists(), "plot redraws");
    let v = summary(&ok(&evojit(&["view", res.to_str().unwrap(), "--at", "3", "--json"])));
    assert_eq!(v["map"], 3);
    assert!(Path::new(v["picture"].as_str().unwrap()).exists());
    let bad = evojit(&["view", res.to_str().unwrap(), "--at", "999"]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn resume_equals_uninterrupted_across_the_levels() {
    let dir = tmp("resume");
    let file = write(&dir, "x.toml", &small(SUBSUMPTION));
    ok(&run(&file, &dir.join("straight"), &["--threads", "2"]));
    ok(&run(&file, &dir.join("one"), &["--threads", "1"]));
    assert_eq!(
        read(&dir.join("straight/log.ndjson")),
        read(&dir.join("one/log.ndjson")),
        "1 vs 2 threads"
    );
    // Interrupted in level 1 and again in level 2.
    let broken = dir.join("broken");
    let out = run(&file, &broken, &["--interrupt-at", "3"]);
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let mut log = read(&broken.join("log.ndjson"));
    log.push_str("{\"level\":9}\n");
    std::fs::write(broken.join("log.ndjson"), log).unwrap();
    let out = evojit(&["resume", broken.to_str().unwrap(), "--interrupt-at", "6", "--json"]);
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    ok(&evojit(&["resume", broken.to_str().unwrap(), "--json"]));
    for f in ["log.ndjson", "model.json"] {
        assert_eq!(read(&dir.join("straight").join(f)), read(&broken.join(f)), "{f}");
    }
}

#[test]
fn direct_baseline_runs_and_batch_draws_both_methods() {
    let dir = tmp("batch");
    let sub = write(&dir, "x.toml", &small(SUBSUMPTION));
    let sub_out = dir.join("sub");
    ok(&evojit(&[
        "batch",
        sub.to_str().unwrap(),
        "--seeds",
        "1..2",
        "--out",
        sub_out.to_str().unwrap(),
    ]));
    let direct_dir = dir.join("d");
    std::fs::create_dir_all(&direct_dir).unwrap();
    let direct = write(&direct_dir, "x.toml", &small(DIRECT));
    let out = dir.join("direct");
    let text = ok(&evojit(&[
        "batch",
        direct.to_str().unwrap(),
        "--seeds",
        "1..2",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(text.contains("subsumption-direct succ %") && text.contains("| "), "{text}");
    assert!(text.contains("paper"), "beside the paper: {text}");
    let b: serde_json::Value = serde_json::from_str(&read(&out.join("batch.json"))).unwrap();
    assert_eq!(b["experiment"], "subsumption-direct");
    assert_eq!(b["success_mean_sd"].as_array().unwrap().len(), 4);
    let fig = read(&out.join("fig12.svg"));
    assert!(fig.contains("subsumption-direct") && fig.contains(">subsumption<"), "both methods");
    let log = read(&out.join("seed1/log.ndjson"));
    assert!(log.lines().all(|l| l.contains("\"level\":2")), "no level 1 in the baseline");
}

#[test]
fn malformed_files_exit_2_naming_the_field() {
    let dir = tmp("bad");
    for (text, needle) in [
        (with(SUBSUMPTION, &[("elite", "0.9")]), "level2.elite = 0.9"),
        (with(SUBSUMPTION, &[("backend", "\"gpu\"")]), "run.backend"),
        (with(DIRECT, &[("max_depth", "99")]), "level2.max_depth = 99"),
        (with(SUBSUMPTION, &[("fitness", "\"median\"")]), "level2.fitness = \"median\""),
        (with(DIRECT, &[("trial", "\"carry\"")]), "level2.trial = \"carry\""),
        (with(SUBSUMPTION, &[("step_limit", "0.5")]), "level2.step_limit = 0.5"),
        (with(SUBSUMPTION, &[("heading", "1")]), "invalid type"),
        (SUBSUMPTION.replace("[test]", "[test]\nsize = 3"), "unknown field `size`"),
        (with(SUBSUMPTION, &[("population", "\"many\"")]), "[level1] invalid type"),
    ] {
        let file = write(&dir, "x.toml", &text);
        let out = run(&file, &dir.join("res"), &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{needle}: {err}");
        assert!(err.contains(needle) && err.contains("x.toml"), "{needle}: {err}");
    }
}
