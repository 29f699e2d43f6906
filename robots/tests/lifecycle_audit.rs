//! What the audit (`scripts/audit/audit.py`) found in the experiment lifecycle, kept fixed:
//! `--out` never overwrites what is not a finished run of the same file, a run killed
//! before its first checkpoint resumes, damaged results folders are refused with exit 2
//! naming the file and field, an unwritable `--out` is the user's error, and the same batch
//! command continues an interrupted batch. Small s-bot and Khepera runs (well under a second).

#[path = "khepera_common/mod.rs"]
mod common;
use common::{DIRECT, evojit, ok, read, run, tmp_in, with, write};

use std::path::Path;
use std::process::Output;

const LIGHT: &str = include_str!("../experiments/sbot-light.toml");

fn small_light() -> String {
    with(
        LIGHT,
        &[
            ("num_generations", "4"),
            ("population_size", "6"),
            ("num_evaluations", "4"),
            ("num_iterations", "40"),
            ("fresh_trials", "8"),
        ],
    )
}

/// Exit 2 with one `error:` line that contains every one of `says`.
fn user_error(out: &Output, says: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: ") && !err.contains("panicked"), "{err}");
    for s in says {
        assert!(err.contains(s), "`{s}` in {err}");
    }
}

fn resume(dir: &Path) -> Output {
    evojit(&["resume", dir.to_str().unwrap(), "--json"])
}

#[test]
fn out_never_overwrites_what_a_rerun_would_not_reproduce() {
    let dir = tmp_in("audit", "out");
    let light = write(&dir, "l.toml", &small_light());
    let khepera = write(&dir, "k.toml", &with(DIRECT, &[("duration_min", "0.5")]));
    let finished = dir.join("finished");
    ok(&run(&light, &finished, &[]));
    let log = read(&finished.join("log.ndjson"));
    // Another experiment's run: refused, its files as they were.
    user_error(&run(&khepera, &finished, &[]), &["finished", "holds another run", "--out"]);
    assert_eq!(read(&finished.join("log.ndjson")), log);
    // The same file with another seed is another run too.
    user_error(&run(&light, &finished, &["--seed", "2"]), &["holds another run"]);
    // A finished run of the same file, seed and config may run again: the same log.
    ok(&run(&light, &finished, &[]));
    assert_eq!(read(&finished.join("log.ndjson")), log);
    // An unfinished run: refused, pointing at resume, which then gives the straight log.
    let broken = dir.join("broken");
    assert_eq!(run(&light, &broken, &["--interrupt-at", "2"]).status.code(), Some(130));
    let ck = read(&broken.join("checkpoint.json"));
    user_error(&run(&light, &broken, &[]), &["unfinished run", "evojit resume"]);
    assert_eq!(read(&broken.join("checkpoint.json")), ck);
    ok(&resume(&broken));
    assert_eq!(read(&broken.join("log.ndjson")), log);
    // A folder of other files, a file, a path under a file.
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "mine").unwrap();
    user_error(&run(&light, &mine, &[]), &["mine", "holds no evojit run"]);
    assert_eq!(std::fs::read_dir(&mine).unwrap().count(), 1, "nothing written");
    user_error(&run(&light, &light, &[]), &["l.toml", "is a file"]);
    user_error(&run(&light, &light.join("sub"), &[]), &["cannot create the results folder"]);
    let out = evojit(&["batch", light.to_str().unwrap(), "--seeds", "1", "--out"]);
    assert_eq!(out.status.code(), Some(2), "a flag without its value");
}

#[test]
fn a_run_killed_before_its_first_checkpoint_resumes_to_the_same_log() {
    let dir = tmp_in("audit", "early-kill");
    let light = write(&dir, "l.toml", &small_light());
    let straight = dir.join("straight");
    ok(&run(&light, &straight, &[]));
    // What `kill -9` leaves before the first checkpoint: the header, part of the log and the
    // temporary file of a checkpoint being written.
    let killed = dir.join("killed");
    std::fs::create_dir_all(&killed).unwrap();
    std::fs::copy(straight.join("header.json"), killed.join("header.json")).unwrap();
    let log = read(&straight.join("log.ndjson"));
    std::fs::write(killed.join("log.ndjson"), &log[..log.len() / 3]).unwrap();
    std::fs::write(killed.join(".checkpoint.json.tmp4242"), "{\"format\":").unwrap();
    ok(&resume(&killed));
    assert_eq!(read(&killed.join("log.ndjson")), log);
    assert_eq!(read(&killed.join("best.json")), read(&straight.join("best.json")));
    assert!(!killed.join(".checkpoint.json.tmp4242").exists(), "the scratch file is removed");
}

#[test]
fn damaged_results_folders_are_refused_naming_the_file_and_field() {
    let dir = tmp_in("audit", "damaged");
    let light = write(&dir, "l.toml", &small_light());
    let base = dir.join("base");
    assert_eq!(run(&light, &base, &["--interrupt-at", "2"]).status.code(), Some(130));
    let ck: serde_json::Value = serde_json::from_str(&read(&base.join("checkpoint.json"))).unwrap();
    let header: serde_json::Value = serde_json::from_str(&read(&base.join("header.json"))).unwrap();
    let copy = |name: &str, file: &str, text: String| {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        for f in ["header.json", "checkpoint.json", "log.ndjson"] {
            std::fs::copy(base.join(f), d.join(f)).unwrap();
        }
        std::fs::write(d.join(file), text).unwrap();
        d
    };
    let mut c = ck.clone();
    c["format"] = "something".into();
    let d = copy("format", "checkpoint.json", c.to_string());
    user_error(&resume(&d), &["checkpoint.json", "format = \"something\""]);
    let mut c = ck.clone();
    c["state"]["population"]["generation"] = 1000.into();
    let d = copy("beyond", "checkpoint.json", c.to_string());
    user_error(&resume(&d), &["checkpoint.json", "outside the run's 0..=4"]);
    let mut c = ck.clone();
    c["state"]["best"] = serde_json::Value::Null;
    let d = copy("best", "checkpoint.json", c.to_string());
    user_error(&resume(&d), &["checkpoint.json", "state.best = null"]);
    let mut h = header.clone();
    h["version"] = "0.0.0".into();
    let d = copy("version", "header.json", h.to_string());
    user_error(&resume(&d), &["header.json", "version = \"0.0.0\""]);
    ok(&evojit(&["view", d.to_str().unwrap()]));
    let d = copy("nolog", "log.ndjson", String::new());
    std::fs::remove_file(d.join("log.ndjson")).unwrap();
    user_error(&resume(&d), &["log.ndjson", "No such file"]);
    // Killed before it wrote its header: nothing to resume, the message says what to do.
    let d = dir.join("no-header");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join(".evojit-lock"), "").unwrap();
    user_error(&resume(&d), &["header.json", "start it with `evojit run FILE --out"]);
    // A symbolic-regression folder is not an experiment's.
    let d = copy("regress", "header.json", "{\"problem\": \"koza-1\"}".into());
    for cmd in ["resume", "view", "plot"] {
        let out = evojit(&[cmd, d.to_str().unwrap()]);
        user_error(&out, &["header.json", "not an experiment's results folder"]);
    }
    // A Khepera track whose times go back (the emergence search panicked on it).
    let k = write(&dir, "k.toml", &with(DIRECT, &[("duration_min", "1.0")]));
    let kd = dir.join("khepera");
    assert_eq!(run(&k, &kd, &["--interrupt-at", "0.5"]).status.code(), Some(130));
    let mut c: serde_json::Value =
        serde_json::from_str(&read(&kd.join("checkpoint.json"))).unwrap();
    c["state"]["sim"]["track"][0]["t"] = 1e300.into();
    std::fs::write(kd.join("checkpoint.json"), c.to_string()).unwrap();
    user_error(&resume(&kd), &["checkpoint.json", "state.sim.track[1]"]);
}

#[test]
fn a_folder_in_use_by_another_process_is_refused() {
    let dir = tmp_in("audit", "locked");
    let light = write(&dir, "l.toml", &small_light());
    let res = dir.join("res");
    assert_eq!(run(&light, &res, &["--interrupt-at", "2"]).status.code(), Some(130));
    // This test process holds the locks as a running `evojit` would.
    let lock = |d: &Path| {
        std::fs::create_dir_all(d).unwrap();
        let f = std::fs::File::options()
            .write(true)
            .create(true)
            .truncate(false)
            .open(d.join(".evojit-lock"))
            .unwrap();
        f.try_lock().unwrap();
        f
    };
    let (held, fresh) = (lock(&res), dir.join("fresh"));
    let held_fresh = lock(&fresh);
    user_error(&resume(&res), &["res", "another evojit process is running"]);
    user_error(&run(&light, &fresh, &[]), &["fresh", "another evojit process is running"]);
    drop((held, held_fresh));
    ok(&resume(&res));
    ok(&run(&light, &fresh, &[]));
    // An unfinished run's view says how to get the files only its end writes.
    let part = dir.join("part");
    let k = write(&dir, "k.toml", &with(DIRECT, &[("duration_min", "1.0")]));
    assert_eq!(run(&k, &part, &["--interrupt-at", "0.5"]).status.code(), Some(130));
    user_error(&evojit(&["view", part.to_str().unwrap()]), &["model.json", "evojit resume"]);
}

#[test]
fn the_same_batch_command_continues_an_interrupted_batch() {
    let dir = tmp_in("audit", "batch");
    let light = write(&dir, "l.toml", &small_light());
    let out = dir.join("batch");
    let batch = |seeds: &str| {
        evojit(&[
            "batch",
            light.to_str().unwrap(),
            "--seeds",
            seeds,
            "--out",
            out.to_str().unwrap(),
            "--json",
        ])
    };
    ok(&batch("1"));
    // Seed 2 stopped half-way, as Ctrl-C leaves it.
    let seed2 = out.join("seed2");
    assert_eq!(
        run(&light, &seed2, &["--seed", "2", "--interrupt-at", "2"]).status.code(),
        Some(130)
    );
    // A mark in a record before the checkpoint (same length): a continued run keeps it, a
    // run started over would write the record afresh.
    let mark = |log: &str| log.replacen("\"max_fitness\"", "\"max_fitnesX\"", 1);
    let log = read(&seed2.join("log.ndjson"));
    std::fs::write(seed2.join("log.ndjson"), mark(&log)).unwrap();
    let json = ok(&batch("1..2"));
    let report: serde_json::Value = serde_json::from_str(json.lines().last().unwrap()).unwrap();
    assert_eq!(report["runs"].as_array().map(Vec::len), Some(2), "{report}");
    let straight = dir.join("straight2");
    ok(&run(&light, &straight, &["--seed", "2"]));
    assert_eq!(read(&seed2.join("log.ndjson")), mark(&read(&straight.join("log.ndjson"))));
}
