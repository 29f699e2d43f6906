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
    refused(name, &with(text, &[(key, value)]), field);
}

/// `text` is refused with exit 2, naming the file and `field`.
fn refused(name: &str, text: &str, field: &str) {
    let dir = tmp(name);
    let file = write(&dir, "bad.toml", text);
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
    // The three runners have one semantics, and sharing the simulated moves (tries of
    // states, memoised transitions) changes nothing: same seed, same log.
    let dir = tmp("gp-backends");
    let runs: Vec<(String, String)> = ["interp", "jit", "auto"]
        .iter()
        .flat_map(|b| [(b, "true"), (b, "false")])
        .map(|(b, share)| {
            let name = format!("{b}-{share}");
            let f = write(
                &dir,
                &format!("{name}.toml"),
                &with(&small_gp(), &[("backend", &format!("\"{b}\"")), ("share_trials", share)]),
            );
            ok(&run(&f, &dir.join(&name), &[]));
            (name.clone(), read(&dir.join(&name).join("log.ndjson")))
        })
        .collect();
    for (name, log) in &runs[1..] {
        assert_eq!(&runs[0].1, log, "{} vs {name}", runs[0].0);
    }
}

#[test]
fn gp_stage_malformed_file() {
    malformed("gp-bad", &small_gp(), "population", "1", "gp.tree.population");
    malformed("gp-bad2", &small_gp(), "max_size", "0", "gp.tree.operators.limits.max_size");
    malformed("gp-bad3", &small_gp(), "turn_deg", "-3.0", "gp.world.turn_deg");
    // A tournament larger than the population never ended (10^11 draws per child).
    let huge = "99999999999";
    malformed("gp-bad4", &small_gp(), "tournament_size", huge, "gp.tree.tournament_size");
    malformed("gp-bad5", &small_gp(), "tournament_size", "61", "gp.tree.tournament_size");
    malformed("gp-bad6", &small_gp(), "robot_radius", "1e30", "gp.world.robot_radius");
    malformed("gp-bad7", &small_gp(), "step", "1e30", "gp.world.step");
    malformed("gp-bad8", &small_gp(), "box_distance", "[0.5, 1e30]", "gp.start.box_distance");
}

const AIBO: &str = include_str!("../experiments/aibo-gprl.toml");
const HOAP: &str = include_str!("../experiments/hoap-gprl.toml");

/// A GP+RL experiment small enough for a test.
fn small_real(text: &str) -> String {
    let text = with(
        text,
        &[
            ("population", "40"),
            ("generations", "2"),
            ("trials", "8"),
            ("chunk_steps", "100"),
            ("learn_steps", "250"),
            ("count", "3"),
            ("candidates", "8"),
            ("screen_repeats", "2"),
            ("test_repeats", "2"),
        ],
    );
    let text = if text.contains("straight_candidates") {
        with(&text, &[("straight_situations", "1"), ("straight_candidates", "4")])
    } else {
        text
    };
    if text.contains("sim_steps") { with(&text, &[("sim_steps", "3000")]) } else { text }
}

#[test]
fn aibo_exploration_schedule_and_failure_backups_are_reproducible() {
    // ε decaying 0.5 -> 0 over the learning steps and failed episodes backed up as
    // terminal: the same log whatever the thread count and across interrupt + resume, and
    // a different learning from the constant-ε run.
    let constant = with(&small_real(AIBO), &[("epsilon", "0.5"), ("fail_terminal", "false")]);
    let schedule =
        with(&constant, &[("fail_terminal", "true")]).replace("[rl]", "[rl]\nepsilon_end = 0.0");
    let s = lifecycle("aibo-schedule", &schedule, "6", &["tables.json"]);
    assert_eq!(s["situations"], 3);
    let dir = tmp("aibo-constant");
    let file = write(&dir, "c.toml", &constant);
    ok(&run(&file, &dir.join("res"), &[]));
    assert_ne!(
        read(&dir.join("res/tables.json")),
        read(
            &Path::new(env!("CARGO_TARGET_TMPDIR"))
                .join("khepera/aibo-schedule/straight/tables.json")
        ),
        "the schedule changes the learning"
    );
}

#[test]
fn aibo_lifecycle_and_table() {
    // Units: 2 generations, situations, RL+RL's simulator, 3 + 3 learning chunks, tests.
    let s = lifecycle("aibo", &small_real(AIBO), "5", &["model.json", "tables.json"]);
    assert_eq!(s["experiment"], "aibo");
    assert_eq!(s["progress"], 11.0);
    assert_eq!(s["situations"], 3);
    let (g, r) = (s["gprl_better"].as_u64().unwrap(), s["rlrl_better"].as_u64().unwrap());
    assert!(g + r <= 3, "{s}");
    let row = &s["table"][0];
    for m in ["gprl", "rlrl"] {
        let steps = row[m]["after"]["steps"].as_f64().unwrap();
        assert!((1.0..=60.0).contains(&steps), "{m}: {row}");
    }
    let dq = s["dq"].as_array().unwrap();
    assert_eq!(dq.len(), 2);
    for m in dq {
        assert!(m["steps"].as_u64().unwrap() >= 250, "learnt the configured steps: {m}");
        let updates: u64 = m["bins"].as_array().unwrap().iter().map(|b| b.as_u64().unwrap()).sum();
        assert!(updates > 0, "Fig. 6 has updates: {m}");
    }
}

/// `text` with `hard_gap = value` as the first key of `[situations]` (any other removed).
fn with_gap(text: &str, value: &str) -> String {
    let text: String =
        text.lines().filter(|l| !l.starts_with("hard_gap")).map(|l| format!("{l}\n")).collect();
    text.replace("[situations]", &format!("[situations]\nhard_gap = {value}"))
}

#[test]
fn aibo_gap_screening_is_reproducible_and_logged() {
    // Situations screened by the real steps' excess over the ideal simulator's
    // (`situations.hard_gap`): the same log whatever the thread count and across interrupt +
    // resume, and the chosen situations' ideal steps recorded in the log.
    let s = lifecycle("aibo-gap", &with_gap(&small_real(AIBO), "5.0"), "4", &["tables.json"]);
    assert_eq!(s["situations"], 3);
    let log =
        read(&Path::new(env!("CARGO_TARGET_TMPDIR")).join("khepera/aibo-gap/straight/log.ndjson"));
    let rec = log.lines().find(|l| l.contains("\"phase\":\"situations\"")).expect("situations");
    let v: serde_json::Value = serde_json::from_str(rec).unwrap();
    let ideal = v["ideal_steps"].as_array().unwrap_or_else(|| panic!("ideal_steps in {rec}"));
    assert_eq!(ideal.len(), 3);
    for i in ideal {
        assert!((0.0..=60.0).contains(&i.as_f64().unwrap()), "{rec}");
    }
}

#[test]
fn aibo_screening_by_both_methods_is_reproducible_and_logged() {
    // `situations.screen_both` (shipped): candidates screened with RL+RL's simulator table
    // too, hard for both: the same log whatever the thread count and across interrupt +
    // resume, each chosen situation's screened steps the smaller of the two methods'; the
    // program's screening alone logs no RL+RL steps.
    let text = small_real(AIBO);
    assert!(text.contains("screen_both = true"), "the shipped file screens by both");
    let s = lifecycle("aibo-both", &text, "4", &["tables.json"]);
    assert_eq!(s["situations"], 3);
    let log =
        read(&Path::new(env!("CARGO_TARGET_TMPDIR")).join("khepera/aibo-both/straight/log.ndjson"));
    let rec = log.lines().find(|l| l.contains("\"phase\":\"situations\"")).expect("situations");
    let v: serde_json::Value = serde_json::from_str(rec).unwrap();
    let rlrl = v["screen_steps_rlrl"].as_array().unwrap_or_else(|| panic!("rlrl steps: {rec}"));
    let both = v["screen_steps"].as_array().unwrap();
    assert_eq!((rlrl.len(), both.len()), (3, 3));
    for (b, r) in both.iter().zip(rlrl) {
        assert!(b.as_f64().unwrap() <= r.as_f64().unwrap(), "{rec}");
    }
    let dir = tmp("aibo-program-screen");
    let file = write(&dir, "p.toml", &with(&text, &[("screen_both", "false")]));
    ok(&run(&file, &dir.join("res"), &[]));
    let alone = read(&dir.join("res/log.ndjson"));
    let rec2 = alone.lines().find(|l| l.contains("\"phase\":\"situations\"")).unwrap();
    assert!(!rec2.contains("screen_steps_rlrl"), "{rec2}");
}

#[test]
fn hoap_lifecycle_and_table() {
    let s = lifecycle("hoap", &small_real(HOAP), "4", &["model.json", "tables.json"]);
    assert_eq!(s["experiment"], "hoap");
    assert_eq!(s["situations"], 3);
    assert!(s["after_better"].as_u64().unwrap() <= 3);
    let row = &s["table"][0]["gprl"];
    assert!(
        row["before"]["transitions"].as_f64().unwrap() <= row["before"]["steps"].as_f64().unwrap()
    );
}

#[test]
fn hoap_learning_steps_count_transitions_or_actions() {
    // The shipped file counts the learning steps as state transitions: the same number of
    // them takes more actions, hence more episodes, than counting actions.
    let episodes = |text: &str, name: &str| {
        let dir = tmp(name);
        let s = summary(&ok(&run(&write(&dir, "x.toml", text), &dir.join("res"), &[])));
        let m = &s["dq"][0];
        assert!(m["steps"].as_u64().unwrap() >= 250, "{m}");
        m["episodes"].as_u64().unwrap()
    };
    let transitions = small_real(HOAP);
    assert!(transitions.contains("count_transitions = true"));
    let actions = with(&transitions, &[("count_transitions", "false")]);
    let (t, a) = (episodes(&transitions, "hoap-transitions"), episodes(&actions, "hoap-actions"));
    assert!(t > a, "transitions {t} episodes, actions {a}");
}

#[test]
fn hoap_test_runs_do_not_change_the_learning() {
    // The greedy tests draw their own streams: more test runs per situation measure the same
    // learnt tables more precisely (docs/gprl.md compares 30 and 1000 on the same runs).
    let learnt = |repeats: &str, name: &str| {
        let dir = tmp(name);
        let text = with(&small_real(HOAP), &[("test_repeats", repeats)]);
        let s = summary(&ok(&run(&write(&dir, "x.toml", &text), &dir.join("res"), &[])));
        (read(&dir.join("res/tables.json")), s["table"][0]["gprl"]["before"].clone())
    };
    let ((t2, b2), (t7, b7)) = (learnt("2", "hoap-tests-2"), learnt("7", "hoap-tests-7"));
    assert_eq!(t2, t7, "the same learning");
    assert_ne!(b2, b7, "measured on more runs");
}

/// `small_real(text)` with the first line starting `from` (the `[robot]` tables come before
/// `[gp.world]`, which has keys of the same names) replaced by `to`.
fn small_real_first(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "no {from}");
    small_real(&text.replacen(from, to, 1))
}

#[test]
fn real_experiments_refuse_sizes_and_counts_out_of_range() {
    // A 1e30 m body panicked drawing HOAP's straight starts (`touch..touch + 1e-3` empty).
    let big_robot = small_real_first(HOAP, "robot_radius = 0.12", "robot_radius = 1e30");
    refused("hoap-size1", &big_robot, "robot.body.robot_radius");
    let big_box = small_real_first(HOAP, "box_radius = 0.08", "box_radius = 1e30");
    refused("hoap-size2", &big_box, "robot.body.box_radius");
    // Within 100 m but not inside HOAP's 3 m field.
    let no_room = small_real_first(HOAP, "robot_radius = 0.12", "robot_radius = 2.95");
    refused("hoap-size3", &no_room, "robot.body.robot_radius + box_radius");
    malformed("hoap-size4", &small_real(HOAP), "field_radius", "1e30", "robot.field_radius");
    let far = small_real_first(AIBO, "forward = 0.", "forward = 1e30 #");
    refused("aibo-size1", &far, "robot.actions[0].forward");
    let spin = small_real_first(AIBO, "turn_deg = ", "turn_deg = 1e30 #");
    refused("aibo-size2", &spin, "turn_deg");
    // Counts that made a run without end.
    let huge = "99999999999";
    malformed("aibo-count1", &small_real(AIBO), "tournament_size", huge, "gp.tree.tournament_size");
    malformed("aibo-count2", &small_real(AIBO), "sim_steps", huge, "rlrl.sim_steps");
    malformed("aibo-count3", &small_real(AIBO), "sim_max_steps", huge, "rlrl.sim_max_steps");
    let f = "situations.straight_candidates";
    malformed("hoap-count1", &small_real(HOAP), "straight_candidates", huge, f);
    // NaN compares false both ways: it passed, and screened every candidate as not hard.
    for (k, v) in ["nan", "-1", "61"].iter().enumerate() {
        let f = "situations.hard_steps";
        malformed(&format!("aibo-hard{k}"), &small_real(AIBO), "hard_steps", v, f);
    }
    malformed("hoap-hard", &small_real(HOAP), "hard_steps", "nan", "situations.hard_steps");
}

#[test]
fn real_experiments_malformed_files() {
    malformed("aibo-bad", &small_real(AIBO), "lambda", "1.5", "rl.lambda");
    malformed("aibo-bad2", &small_real(AIBO), "move_forward", "[\"fly\"]", "nodes.move_forward[0]");
    malformed("hoap-bad", &small_real(HOAP), "methods", "[\"rlrl\"]", "run.methods[0]");
    malformed("hoap-bad2", &small_real(HOAP), "hold_keep_turn", "2.0", "robot.body.hold_keep_turn");
    let leg = "{ half_width = 0.12, forward = 1.5 }";
    malformed("hoap-bad5", &small_real(HOAP), "leg_push", leg, "robot.body.leg_push.forward");
    let nowhere = "{ box_classes = [\"nowhere\"], goal_classes = [\"near center\"] }";
    malformed("hoap-bad3", &small_real(HOAP), "success", nowhere, "robot.success.box_classes[0]");
    malformed(
        "hoap-bad4",
        &small_real(HOAP),
        "straight_situations",
        "5",
        "situations.straight_situations",
    );
    malformed(
        "aibo-bad3",
        &small_real(AIBO),
        "epsilon",
        "0.1\nepsilon_end = 2.0",
        "rl.epsilon_end",
    );
    let moves = "[\"fly\"]";
    malformed("aibo-bad5", &small_real(AIBO), "sim_moves", moves, "rlrl.sim_moves");
    let nan_gap = with_gap(&small_real(AIBO), "nan");
    malformed("aibo-bad4", &nan_gap, "min_success", "0.3", "situations.hard_gap");
}
