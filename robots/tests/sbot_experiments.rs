//! The s-bot experiments end to end through the `evojit` binary, on small configs: the
//! results folder and the §3.5 log, identical logs for both backends and thread counts,
//! interrupt + resume equals an uninterrupted run, a truncated log refuses to resume and is
//! left as it was, `view -g N` and `plot`, levels raised on the success rate, every shipped
//! file runs, and bad files exit 2 naming the field and its range.

#[path = "khepera_common/mod.rs"]
mod common;
use common::{evojit, ok, read, run, summary, tmp_in, with, write};

use std::path::Path;

const LIGHT: &str = include_str!("../experiments/sbot-light.toml");
const FILES: [(&str, &str); 7] = [
    ("light", LIGHT),
    ("chase", include_str!("../experiments/sbot-light-chase.toml")),
    ("obstacle", include_str!("../experiments/sbot-obstacle.toml")),
    ("same-side", include_str!("../experiments/sbot-same-side.toml")),
    ("directed-minimal", include_str!("../experiments/sbot-directed-minimal.toml")),
    ("directed-designed", include_str!("../experiments/sbot-directed-designed.toml")),
    ("incremental", include_str!("../experiments/sbot-incremental.toml")),
];

/// `text` made small: few individuals, evaluations, iterations and fresh trials.
fn small(text: &str, generations: &str) -> String {
    with(
        text,
        &[
            ("num_generations", generations),
            ("population_size", "6"),
            ("num_evaluations", "4"),
            ("num_iterations", "40"),
            ("fresh_trials", "8"),
            ("dump_pop_genome_frequency", "2"),
        ],
    )
}

fn records(dir: &Path) -> Vec<serde_json::Value> {
    read(&dir.join("log.ndjson")).lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

#[test]
fn light_run_logs_per_generation_and_backends_and_threads_agree() {
    let dir = tmp_in("sbot", "light");
    // Explicitly `jit`: `auto` runs evaluations this short on the reference.
    let file = write(&dir, "l.toml", &with(&small(LIGHT, "5"), &[("backend", "\"jit\"")]));
    let s = summary(&ok(&run(&file, &dir.join("jit"), &[])));
    for key in [
        "experiment",
        "seed",
        "generations",
        "best_fitness",
        "success_rate",
        "wall_seconds",
        "results",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}: {s}");
    }
    assert!(s.get("level").is_none(), "no levels in light finding: {s}");
    assert_eq!((s["experiment"].as_str(), s["generations"].as_u64()), (Some("sbot"), Some(5)));
    let rate = s["success_rate"].as_f64().unwrap();
    assert!(
        (0.0..=1.0).contains(&rate) && (rate * 8.0).fract() == 0.0,
        "rate over 8 trials: {rate}"
    );
    let header: serde_json::Value =
        serde_json::from_str(&read(&dir.join("jit/header.json"))).unwrap();
    assert_eq!(header["config"]["robot_controller_type"], "Perceptron");
    assert_eq!(header["config"]["sbot"]["camera_num_sectors"], 4, "all parameters in the header");
    let recs = records(&dir.join("jit"));
    assert_eq!(recs.len(), 5);
    for (g, r) in recs.iter().enumerate() {
        assert_eq!(r["generation"].as_u64(), Some(g as u64));
        let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k} in {r}"));
        assert!(f("min_fitness") <= f("lower_quartile_fitness"));
        assert!(f("lower_quartile_fitness") <= f("upper_quartile_fitness"));
        assert!(f("upper_quartile_fitness") <= f("max_fitness"));
        assert!(f("min_fitness") <= f("mean_fitness") && f("mean_fitness") <= f("max_fitness"));
        assert!((0.0..=1.0).contains(&f("success_rate")));
        assert_eq!(r["elite_genome"].as_array().unwrap().len(), 21, "elite every generation");
        assert_eq!(r["population_genomes"].is_array(), g % 2 == 0, "population every 2: {g}");
    }
    let log = read(&dir.join("jit/log.ndjson"));
    let interp = write(&dir, "i.toml", &with(&small(LIGHT, "5"), &[("backend", "\"interp\"")]));
    ok(&run(&interp, &dir.join("interp"), &["--threads", "1"]));
    assert_eq!(log, read(&dir.join("interp/log.ndjson")), "interp on 1 thread = jit on all");
    let other = write(&dir, "o.toml", &with(&small(LIGHT, "5"), &[("seed", "2")]));
    ok(&run(&other, &dir.join("other"), &[]));
    assert_ne!(log, read(&dir.join("other/log.ndjson")), "another seed, another run");
}

#[test]
fn interrupted_run_resumes_to_the_same_log_and_a_truncated_log_refuses() {
    let dir = tmp_in("sbot", "resume");
    let file = write(&dir, "l.toml", &small(LIGHT, "6"));
    ok(&run(&file, &dir.join("straight"), &[]));
    let broken = dir.join("broken");
    let out = run(&file, &broken, &["--interrupt-at", "3"]);
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(records(&broken).len(), 3, "the generation in progress finished");
    // A truncated log: resume refuses, says why, and changes nothing.
    let log = read(&broken.join("log.ndjson"));
    let ck = read(&broken.join("checkpoint.json"));
    let cut = &log[..log.len() - 10];
    std::fs::write(broken.join("log.ndjson"), cut).unwrap();
    let out = evojit(&["resume", broken.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("log_bytes") && err.contains("log.ndjson"), "the reason: {err}");
    assert_eq!(read(&broken.join("log.ndjson")), cut, "the log is kept");
    assert_eq!(read(&broken.join("checkpoint.json")), ck, "the checkpoint is kept");
    // Restored (and with a stray line past the checkpoint), it resumes to the straight log.
    std::fs::write(broken.join("log.ndjson"), format!("{log}{{\"generation\":99}}\n")).unwrap();
    ok(&evojit(&["resume", broken.to_str().unwrap(), "--json"]));
    assert_eq!(read(&dir.join("straight/log.ndjson")), read(&broken.join("log.ndjson")));
    assert_eq!(read(&dir.join("straight/best.json")), read(&broken.join("best.json")));
}

#[test]
fn view_replays_a_logged_elite_and_plot_redraws() {
    let dir = tmp_in("sbot", "view");
    let text = with(&small(LIGHT, "4"), &[("dump_elite_genome_frequency", "2")]);
    let file = write(&dir, "l.toml", &text);
    let res = dir.join("res");
    ok(&run(&file, &res, &[]));
    let d = res.to_str().unwrap();
    let v: serde_json::Value =
        serde_json::from_str(ok(&evojit(&["view", d, "-g", "1", "--json"])).trim()).unwrap();
    assert_eq!(v["generation"], 2, "generation 1 was not logged: the next logged one");
    let anim = read(Path::new(v["animation"].as_str().unwrap()));
    assert!(anim.contains("<svg") && anim.contains("animateTransform"), "animated replay");
    let pic = read(Path::new(v["picture"].as_str().unwrap()));
    assert!(pic.contains("<path") && !pic.contains("animateTransform"), "static trajectory");
    let again: serde_json::Value =
        serde_json::from_str(ok(&evojit(&["view", d, "-g", "2", "--json"])).trim()).unwrap();
    assert_eq!(v, again, "a replay is deterministic");
    let last: serde_json::Value =
        serde_json::from_str(ok(&evojit(&["view", d, "--json"])).trim()).unwrap();
    assert_eq!(last["generation"], 2, "without -g: the last logged generation");
    let out = evojit(&["view", d, "-g", "3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("last logged: 2"));
    for f in ["fitness.svg", "success.svg"] {
        std::fs::remove_file(res.join(f)).unwrap();
    }
    ok(&evojit(&["plot", d]));
    let fit = read(&res.join("fitness.svg"));
    for series in ["max", "upper quartile", "mean", "lower quartile", "min"] {
        assert!(fit.contains(&format!(">{series}<")), "fitness plot shows {series}");
    }
    assert!(read(&res.join("success.svg")).contains("success rate"));
}

#[test]
fn levels_rise_when_the_success_rate_crosses_the_threshold() {
    let dir = tmp_in("sbot", "levels");
    let base = small(FILES[6].1, "5");
    // A threshold of 0 is always crossed: one level per generation, capped at max_level.
    let up =
        write(&dir, "up.toml", &with(&base, &[("level_success_rate", "0.0"), ("max_level", "3")]));
    let s = summary(&ok(&run(&up, &dir.join("up"), &[])));
    let levels: Vec<u64> =
        records(&dir.join("up")).iter().map(|r| r["level"].as_u64().unwrap()).collect();
    assert_eq!(levels, [0, 1, 2, 3, 3]);
    assert_eq!(s["level"], 3);
    assert_eq!(s["success_rate_by_level"].as_array().unwrap().len(), 7, "judged on levels 0..6");
    // A threshold above every possible rate is never crossed.
    let stay = write(
        &dir,
        "stay.toml",
        &with(&base, &[("level_success_rate", "1.0"), ("start_level", "2")]),
    );
    let s = summary(&ok(&run(&stay, &dir.join("stay"), &[])));
    assert_eq!(s["level"], 2);
    let rates: Vec<f64> =
        records(&dir.join("stay")).iter().map(|r| r["success_rate"].as_f64().unwrap()).collect();
    assert!(rates.iter().all(|&r| r < 1.0), "{rates:?}");
}

#[test]
fn every_shipped_file_runs() {
    let dir = tmp_in("sbot", "files");
    for (name, text) in FILES {
        let file = write(&dir, &format!("{name}.toml"), &small(text, "2"));
        let s = summary(&ok(&run(&file, &dir.join(name), &[])));
        assert_eq!(s["generations"], 2, "{name}");
        assert!(s["best_fitness"].as_f64().unwrap().is_finite(), "{name}: {s}");
    }
}

#[test]
fn bad_files_exit_2_naming_the_field_and_range() {
    let dir = tmp_in("sbot", "bad");
    let cases: [(&str, String, &[&str]); 5] = [
        (
            "unknown",
            LIGHT.replace("num_iterations = 256", "num_iteration = 256"),
            &["num_iteration", "num_iterations"],
        ),
        ("ir15", with(LIGHT, &[("ir_position", "[15]")]), &["sbot.ir_position[0]", "[0, 14]"]),
        ("pop", with(LIGHT, &[("population_size", "1")]), &["population_size = 1", "[2, 10000]"]),
        (
            "remote",
            with(LIGHT, &[("robot_controller_type", "\"RemoteController\"")]),
            &["robot_controller_type", "Perceptron"],
        ),
        (
            "lights",
            with(LIGHT, &[("arena_num_lights", "0")]),
            &["sbot.arena_num_lights = 0", "LightFinding"],
        ),
    ];
    for (name, text, wants) in cases {
        let file = write(&dir, &format!("{name}.toml"), &text);
        let out = run(&file, &dir.join(name), &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        for w in wants {
            assert!(err.contains(w), "{name}: {err} lacks {w}");
        }
        assert!(err.contains(&format!("{name}.toml")), "{name}: names the file: {err}");
    }
}
