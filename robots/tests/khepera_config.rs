//! Experiment files: the shipped ones load; unknown keys and out-of-range values are
//! rejected with exit code 2 and one line naming the file and the field.

mod khepera_common;
use khepera_common::*;

use evojit_robots::khepera::config::{DIRECT_TOML, ExperimentConfig, MEMORY_TOML};

#[test]
fn shipped_files_load() {
    let d = ExperimentConfig::parse(DIRECT_TOML, "direct").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(d.name(), "khepera-direct");
    let m = ExperimentConfig::parse(MEMORY_TOML, "memory").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.name(), "khepera-memory");
    match m {
        ExperimentConfig::Memory(c) => {
            assert_eq!(c.gp.population, 10_000);
            assert_eq!(c.memory.size, 50);
            assert_eq!(
                c.arena,
                evojit_sim::ArenaConfig::default(),
                "the file spells out the seed arena"
            );
        }
        _ => panic!("wrong kind"),
    }
}

fn rejected(name: &str, text: &str, needles: &[&str]) {
    let dir = tmp(name);
    let file = write(&dir, "bad.toml", text);
    let out = evojit(&["run", file.to_str().unwrap(), "--out", dir.join("res").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains("bad.toml"), "names the file: {err}");
    for n in needles {
        assert!(err.contains(n), "mentions {n}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn unknown_key_is_rejected() {
    let text = MEMORY
        .replace("policy = \"protect-childhood\"", "policy = \"protect-childhood\"\nsizee = 3");
    rejected("unknown-key", &text, &["sizee", "[memory]"]);
}

#[test]
fn out_of_range_values_are_rejected() {
    rejected(
        "range-duration",
        &with(MEMORY, &[("duration_min", "-1.0")]),
        &["run.duration_min", "must be in"],
    );
    rejected(
        "range-protected",
        &with(MEMORY, &[("protected", "50")]),
        &["memory.protected", "0..=49"],
    );
    rejected("range-population", &with(DIRECT, &[("population", "2")]), &["gp.population"]);
    rejected(
        "range-noise",
        &with(MEMORY, &[("childhood_noise", "1.5")]),
        &["memory.childhood_noise"],
    );
    rejected("range-ir", &with(MEMORY, &[("ir_range", "0.5")]), &["robot.ir_range", "0.01"]);
}

#[test]
fn ir_range_cuts_the_sensor_curve() {
    let spec = |range: &str| {
        let cfg = ExperimentConfig::parse(&with(MEMORY, &[("ir_range", range)]), "memory")
            .unwrap_or_else(|e| panic!("{e}"));
        evojit_robots::khepera::robot_spec(cfg.robot())
    };
    // A wall 4 cm away: seen within the shipped 5.5 cm range, unseen with a 3 cm one.
    assert!(spec("0.055").ir_model.response(Some(0.04)) > 50.0);
    assert_eq!(spec("0.03").ir_model.response(Some(0.04)), 0.0);
    assert!(spec("0.03").ir_model.response(Some(0.02)) > 0.0);
}

#[test]
fn unknown_experiment_and_bad_enum_are_rejected() {
    rejected(
        "kind",
        &MEMORY.replace("experiment = \"khepera-memory\"", "experiment = \"khepera-x\""),
        &["khepera-x", "allowed"],
    );
    rejected("enum", &with(MEMORY, &[("policy", "\"lifo\"")]), &["lifo"]);
}
