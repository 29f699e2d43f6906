//! The experiment lifecycle end to end through the `evojit` binary: run, outputs, JSON
//! summary, determinism (same seed; 1 vs 2 threads), interrupt + resume equals an
//! uninterrupted run byte for byte (also after a "kill" left log lines past the checkpoint),
//! plot and view.

mod khepera_common;
use khepera_common::*;

use std::path::Path;

#[test]
fn memory_run_writes_everything_and_plot_and_view_work() {
    let dir = tmp("memory-e2e");
    let file = write(&dir, "m.toml", &small_memory("0.6"));
    let res = dir.join("res");
    let s = summary(&ok(&run(&file, &res, &[])));
    for key in [
        "experiment",
        "seed",
        "strategy",
        "time_to_avoidance_min",
        "collisions_per_min_last",
        "sim_minutes",
        "wall_seconds",
        "results",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}: {s}");
    }
    assert_eq!(s["experiment"], "khepera-memory");
    assert!(s["sim_minutes"].as_f64().unwrap() >= 0.6 - 1e-9);
    for f in [
        "header.json",
        "log.ndjson",
        "model.json",
        "checkpoint.json",
        "track.json",
        "fitness.svg",
        "collisions.svg",
        "trajectory.svg",
        "summary.json",
    ] {
        assert!(res.join(f).exists(), "missing {f}");
    }
    let header: serde_json::Value = serde_json::from_str(&read(&res.join("header.json"))).unwrap();
    assert_eq!(header["config"]["memory"]["size"], 50);
    assert!(header["config"]["arena"]["walls"].is_array(), "the arena is echoed in full");
    let ck: serde_json::Value =
        serde_json::from_str(&read(&res.join("checkpoint.json"))).expect("checkpoint is JSON");
    assert!(ck["state"]["plan"]["buffer"]["events"].as_array().unwrap().len() == 50);
    let log = read(&res.join("log.ndjson"));
    assert_eq!(log.lines().count(), 6, "one record per 6 s");
    for line in log.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        for key in
            ["t_min", "best", "mean", "quartiles", "collisions", "collisions_per_min", "strategy"]
        {
            assert!(r.get(key).is_some(), "record lacks {key}: {line}");
        }
        let tied = r["tied_actions"].as_f64().unwrap();
        assert!((1.0..=256.0).contains(&tied), "tied_actions {tied}: {line}");
    }
    assert!(read(&res.join("trajectory.svg")).contains("<svg"));
    std::fs::remove_file(res.join("fitness.svg")).unwrap();
    ok(&evojit(&["plot", res.to_str().unwrap()]));
    assert!(res.join("fitness.svg").exists(), "plot redraws");
    let v: serde_json::Value =
        serde_json::from_str(ok(&evojit(&["view", res.to_str().unwrap(), "--json"])).trim())
            .unwrap();
    assert!(Path::new(v["picture"].as_str().unwrap()).exists());
    assert!(v["strategy"].is_string());
    let early = evojit(&["view", res.to_str().unwrap(), "--at", "0.5"]);
    assert_eq!(early.status.code(), Some(2), "no model saved before minute 1");
}

#[test]
fn direct_run_and_view() {
    let dir = tmp("direct-e2e");
    let file = write(&dir, "d.toml", &with(DIRECT, &[("duration_min", "1.5")]));
    let res = dir.join("res");
    let s = summary(&ok(&run(&file, &res, &[])));
    assert_eq!(s["experiment"], "khepera-direct");
    let log = read(&res.join("log.ndjson"));
    // 25 tournaments × 4 driving competitors × 0.3 s = 30 s per generation equivalent.
    assert_eq!(log.lines().count(), 3, "{log}");
    let first: serde_json::Value = serde_json::from_str(log.lines().next().unwrap()).unwrap();
    assert!((first["t_min"].as_f64().unwrap() - 0.5).abs() < 1e-6, "{first}");
    assert_eq!(first["generation"], 1);
    let model: serde_json::Value = serde_json::from_str(&read(&res.join("model.json"))).unwrap();
    assert_eq!(model["machine"]["outputs"][0], "motor1");
    ok(&evojit(&["view", res.to_str().unwrap()]));
    assert!(ok(&evojit(&["view", res.to_str().unwrap(), "--at", "1.2"])).contains("min-0001"));
    assert!(res.join("view-min-0001.svg").exists());
    ok(&evojit(&["plot", res.to_str().unwrap()]));
}

#[test]
fn same_seed_same_log_whatever_the_thread_count() {
    let dir = tmp("determinism");
    let file = write(&dir, "m.toml", &small_memory("0.4"));
    ok(&run(&file, &dir.join("a"), &["--threads", "1"]));
    ok(&run(&file, &dir.join("b"), &["--threads", "2"]));
    ok(&run(&file, &dir.join("c"), &["--threads", "2", "--seed", "2"]));
    let (a, b, c) = (
        read(&dir.join("a/log.ndjson")),
        read(&dir.join("b/log.ndjson")),
        read(&dir.join("c/log.ndjson")),
    );
    assert_eq!(a, b, "1 vs 2 threads");
    assert_ne!(a, c, "another seed, another run");
    assert_eq!(read(&dir.join("a/model.json")), read(&dir.join("b/model.json")));
}

fn resume_equals_straight(name: &str, text: &str, at: &str) {
    let dir = tmp(name);
    let file = write(&dir, "x.toml", text);
    ok(&run(&file, &dir.join("straight"), &[]));
    let broken = dir.join("broken");
    let out = run(&file, &broken, &["--interrupt-at", at]);
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("evojit resume"), "says how to resume: {err}");
    serde_json::from_str::<serde_json::Value>(&read(&broken.join("checkpoint.json")))
        .expect("valid checkpoint");
    // A run killed after its checkpoint leaves log lines the checkpoint does not cover.
    let mut log = read(&broken.join("log.ndjson"));
    log.push_str("{\"t_min\":99}\n");
    std::fs::write(broken.join("log.ndjson"), log).unwrap();
    ok(&evojit(&["resume", broken.to_str().unwrap(), "--json"]));
    assert_eq!(
        read(&dir.join("straight/log.ndjson")),
        read(&broken.join("log.ndjson")),
        "log after resume"
    );
    assert_eq!(
        read(&dir.join("straight/model.json")),
        read(&broken.join("model.json")),
        "model after resume"
    );
}

#[test]
fn memory_resume_equals_uninterrupted() {
    resume_equals_straight("resume-memory", &small_memory("0.6"), "0.3");
}

/// With `horizon` > 1 the checkpoint also carries the events still collecting fitness.
#[test]
fn memory_resume_with_horizon_equals_uninterrupted() {
    let text = with(&small_memory("0.6"), &[("horizon", "3")]);
    resume_equals_straight("resume-memory-horizon", &text, "0.3");
}

#[test]
fn direct_resume_equals_uninterrupted() {
    resume_equals_straight("resume-direct", &with(DIRECT, &[("duration_min", "2.5")]), "1.0");
}

#[test]
fn childhood_ends_when_the_buffer_first_fills() {
    use evojit_robots::khepera::config::ExperimentConfig;
    use evojit_robots::khepera::memory::MemoryExperiment;
    use evojit_robots::khepera::run::KheperaRun;
    for (horizon, periods) in [("1", 50.0), ("3", 52.0)] {
        let text = with(&small_memory("0.5"), &[("horizon", horizon)]);
        let ExperimentConfig::Memory(cfg) =
            ExperimentConfig::parse(&text, "m.toml").unwrap_or_else(|e| panic!("{e}"))
        else {
            panic!("not the memory experiment")
        };
        let mut exp = MemoryExperiment::new(cfg).unwrap();
        // 20 periods (6 s) per log record: still in childhood after two.
        exp.advance().unwrap();
        exp.advance().unwrap();
        assert_eq!(exp.learning_from(), f64::INFINITY, "horizon {horizon}");
        exp.advance().unwrap();
        // 50 events, the first completed after `horizon` periods of 0.3 s each.
        let end = exp.learning_from();
        assert!((end - periods * 0.3).abs() < 1e-6, "horizon {horizon}: {end}");
    }
}

/// A checkpoint whose population does not fit the experiment is a user error naming the
/// file and the field, not a run that continues from nonsense.
#[test]
fn memory_checkpoint_is_validated_on_resume() {
    let dir = tmp("resume-validated");
    let file = write(&dir, "m.toml", &small_memory("0.4"));
    let res = dir.join("res");
    let out = run(&file, &res, &["--interrupt-at", "0.2"]);
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let path = res.join("checkpoint.json");
    let good: serde_json::Value = serde_json::from_str(&read(&path)).unwrap();
    /// The field an error must name, and how to corrupt it.
    type Corruption = (&'static str, fn(&mut serde_json::Value));
    let cases: [Corruption; 3] = [
        ("population", |ck| {
            ck["state"]["learn"]["learner"]["evolution"]["population"]
                .as_array_mut()
                .unwrap()
                .pop();
        }),
        ("state.learn.best", |ck| {
            ck["state"]["learn"]["best"]["code"] = serde_json::json!([0u32, 0xFFFF_FFFFu32])
        }),
        ("state.plan.buffer", |ck| ck["state"]["plan"]["buffer"]["capacity"] = 7.into()),
    ];
    for (needle, corrupt) in cases {
        let mut ck = good.clone();
        corrupt(&mut ck);
        std::fs::write(&path, ck.to_string()).unwrap();
        let out = evojit(&["resume", res.to_str().unwrap(), "--json"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{needle}: {err}");
        assert!(err.contains("checkpoint.json") && err.contains(needle), "{needle}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    std::fs::write(&path, good.to_string()).unwrap();
    ok(&evojit(&["resume", res.to_str().unwrap(), "--json"]));
}
