//! Helpers shared by the experiment tests (Khepera, s-bot, box pushing): experiment files
//! with overrides, the binary and its JSON summary, temp dirs.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const DIRECT: &str = include_str!("../../experiments/khepera-direct.toml");
pub const MEMORY: &str = include_str!("../../experiments/khepera-memory.toml");

/// `text` with the value of each `key = ...` line replaced (keys are unique across tables).
pub fn with(text: &str, overrides: &[(&str, &str)]) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        match overrides.iter().find(|(k, _)| *k == key && line.contains('=')) {
            Some((k, v)) => out.push_str(&format!("{k} = {v}\n")),
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    for (k, _) in overrides {
        assert!(out.lines().any(|l| l.starts_with(&format!("{k} ="))), "no key {k}");
    }
    out
}

/// A small, fast memory experiment.
pub fn small_memory(duration: &str) -> String {
    with(
        MEMORY,
        &[
            ("duration_min", duration),
            ("population", "400"),
            ("tournaments_per_period", "40"),
            ("batch", "20"),
            ("checkpoint_every_min", "0.2"),
        ],
    )
}

/// A fresh, empty `khepera/<name>` directory under the target's temp dir.
pub fn tmp(name: &str) -> PathBuf {
    tmp_in("khepera", name)
}

/// A fresh, empty `<group>/<name>` directory under the target's temp dir: one group per test
/// binary, so that tests of different binaries never share a directory.
pub fn tmp_in(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(group).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

pub fn evojit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_evojit")).args(args).output().expect("run evojit")
}

/// `evojit run <file> --out <out> --json <extra…>`.
pub fn run(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    evojit(&args)
}

/// The JSON summary that `--json` prints as the last line of stdout.
pub fn summary(stdout: &str) -> serde_json::Value {
    let last = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(last).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "status {:?}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}
