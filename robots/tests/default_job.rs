//! `evojit` with no arguments (what `cargo run --release` shows a newcomer): a short
//! symbolic regression that succeeds, says so, and leaves its results folder and picture.

use std::process::Command;

#[test]
fn no_arguments_runs_a_successful_demo() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("default-job");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_evojit")).current_dir(&dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("success: training R²"), "{stdout}");
    assert!(stdout.contains("formula found:"), "{stdout}");
    assert!(stdout.contains("simplified:"), "the readable formula too: {stdout}");
    assert!(stdout.contains("evojit --help"), "says how to run the rest: {stdout}");
    let results = dir.join("results").join("koza-1-seed1");
    for f in ["header.json", "log.ndjson", "model.json", "fit.svg", "train.csv"] {
        assert!(results.join(f).exists(), "missing {f}: {stdout}");
    }
    let svg = std::fs::read_to_string(results.join("fit.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("model"), "a picture of the fit");
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("model.json")).unwrap())
            .unwrap();
    let r2 = model["meta"]["r2_train"].as_f64().unwrap();
    assert!(r2 >= 0.999, "R² {r2}");
}
