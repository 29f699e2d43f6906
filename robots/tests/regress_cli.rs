//! End-to-end tests of `evojit regress`, `list` and `eval`: the binary as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn evojit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_evojit")).args(args).output().expect("the evojit binary runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("evojit-regress-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}\nstderr: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim())
        .unwrap_or_else(|e| panic!("stdout is not one JSON object ({e}): {text}"))
}

/// Asserts a user error: exit code 2, one line on stderr containing every `needle`.
fn user_error(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks '{n}': {stderr}");
    }
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The run's simplified formula (printed, in `--json` and in the model file) evaluated on the
/// run's test data predicts what `evojit eval` computes with the exact model, within f32
/// rounding.
fn simplified_predicts_like_the_model(run: &serde_json::Value) {
    let formula = run["simplified"].as_str().expect("a simplified formula");
    let model = PathBuf::from(run["model"].as_str().unwrap());
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(saved["simplified"].as_str(), Some(formula));
    let test = PathBuf::from(run["results"].as_str().unwrap()).join("test.csv");
    let out = evojit(&["eval", model.to_str().unwrap(), test.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let predictions: Vec<f64> =
        String::from_utf8_lossy(&out.stdout).lines().skip(1).map(|l| l.parse().unwrap()).collect();
    let data = evojit_engine::data::Dataset::from_csv(&test, "target").unwrap();
    let expr = evojit_engine::data::Expr::parse(formula, &data.names).unwrap();
    assert_eq!(predictions.len(), data.rows());
    for (row, p) in predictions.iter().enumerate() {
        let values: Vec<f64> = data.columns.iter().map(|c| c[row]).collect();
        let f = expr.eval(&values);
        assert!((f - p).abs() <= 1e-4 * p.abs().max(1.0), "row {row}: {f} vs {p}: {formula}");
    }
}

#[test]
fn koza1_reaches_test_r2() {
    let dir = temp_dir("koza1");
    let out = evojit(&[
        "regress",
        "--problem",
        "koza-1",
        "--representation",
        "linear",
        "--seed",
        "1",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let v = json(&out);
    assert_eq!(v["problem"], "koza-1");
    assert_eq!(v["seed"], 1);
    let r2_test = v["r2_test"].as_f64().unwrap();
    assert!(r2_test >= 0.999, "test R² {r2_test}");
    for key in [
        "r2_train",
        "error",
        "evaluations",
        "seconds",
        "effective_length",
        "program",
        "expression",
        "model",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
    let model = PathBuf::from(v["model"].as_str().unwrap());
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert!(saved["code"].as_array().is_some_and(|c| !c.is_empty()));
    assert_eq!(saved["machine"]["kind"], "f32");
    assert!(dir.join("log.ndjson").exists() && dir.join("header.json").exists());
    simplified_predicts_like_the_model(&v);
}

#[test]
fn nordin_square_plus_is_solved_exactly_on_i32() {
    let dir = temp_dir("nordin");
    let v = json(&evojit(&[
        "regress",
        "--problem",
        "nordin-square-plus",
        "--seed",
        "1",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]));
    assert_eq!(v["machine"], "i32");
    assert_eq!(v["error"].as_f64(), Some(0.0));
    assert_eq!(v["r2_test"].as_f64(), Some(1.0), "an exact program is exact on the test range too");
}

/// A 5-variable CSV with 1000 rows, end to end: regress, then eval the saved model on it with
/// both backends; the predictions must agree exactly.
#[test]
fn user_csv_end_to_end_and_backends_agree() {
    let dir = temp_dir("csv");
    let mut text = String::from("a,b,c,d,e,y\n");
    let mut state: u64 = 12345;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..1000 {
        let x: Vec<f64> = (0..5).map(|_| next()).collect();
        let y = x[0] * x[1] + 2.0 * x[2] - x[3] * x[4] * x[4] + 0.5;
        text.push_str(&format!("{},{},{},{},{},{}\n", x[0], x[1], x[2], x[3], x[4], y));
    }
    let data = write(&dir, "train.csv", &text);
    let out_dir = dir.join("run");
    let v = json(&evojit(&[
        "regress",
        "--data",
        data.to_str().unwrap(),
        "--target",
        "y",
        "--representation",
        "linear",
        "--seed",
        "2",
        "--generations",
        "40",
        "--json",
        "--out",
        out_dir.to_str().unwrap(),
    ]));
    let r2 = v["r2_train"].as_f64().unwrap();
    assert!(r2 > 0.9, "train R² {r2}");
    let model = v["model"].as_str().unwrap();
    let interp = evojit(&["eval", model, data.to_str().unwrap(), "--backend", "interp"]);
    let jit = evojit(&["eval", model, data.to_str().unwrap(), "--backend", "jit"]);
    assert!(
        interp.status.success() && jit.status.success(),
        "{}",
        String::from_utf8_lossy(&jit.stderr)
    );
    let lines = String::from_utf8_lossy(&interp.stdout).lines().count();
    assert_eq!(lines, 1001, "a header and one prediction per row");
    assert_eq!(interp.stdout, jit.stdout, "interp and jit predictions differ");
}

#[test]
fn malformed_csv_files_are_user_errors() {
    let dir = temp_dir("bad");
    let cases: [(&str, &str, &[&str]); 5] = [
        ("ragged.csv", "x,y\n1,2\n3\n", &["ragged.csv", "line 3"]),
        ("text.csv", "x,y\n1,2\nfoo,3\n", &["text.csv", "line 3", "'x'", "foo"]),
        ("notarget.csv", "x,z\n1,2\n", &["notarget.csv", "'y'"]),
        ("empty.csv", "", &["empty.csv"]),
        ("header.csv", "x,y\n", &["header.csv", "no data rows"]),
    ];
    for (name, text, needles) in cases {
        let p = write(&dir, name, text);
        let out = evojit(&[
            "regress",
            "--data",
            p.to_str().unwrap(),
            "--target",
            "y",
            "--generations",
            "1",
        ]);
        user_error(&out, needles);
    }
    let missing = dir.join("missing.csv");
    user_error(
        &evojit(&["regress", "--data", missing.to_str().unwrap(), "--target", "y"]),
        &["missing.csv"],
    );
}

#[test]
fn bad_flags_are_user_errors() {
    user_error(
        &evojit(&["regress", "--problem", "no-such-problem"]),
        &["no-such-problem", "koza-1"],
    );
    user_error(
        &evojit(&["regress", "--problem", "koza-1", "--machine", "f64"]),
        &["f64", "i32, f32"],
    );
    user_error(&evojit(&["regress", "--problem", "koza-1", "--population", "2"]), &["population"]);
    user_error(
        &evojit(&["regress", "--problem", "koza-1", "--backend", "gpu"]),
        &["interp, jit, auto"],
    );
    user_error(&evojit(&["regress", "--problem", "koza-1", "--max-len", "5000"]), &["max-len"]);
    user_error(
        &evojit(&["regress", "--problem", "koza-1", "--ops", "add,frobnicate"]),
        &["frobnicate", "allowed"],
    );
    user_error(&evojit(&["regress", "--problem", "koza-1", "--time-limit=-3"]), &["time-limit"]);
    user_error(
        &evojit(&[
            "regress",
            "--problem",
            "koza-1",
            "--representation",
            "linear",
            "--machine",
            "i32",
        ]),
        &["non-integer"],
    );
}

#[test]
fn bad_model_files_are_user_errors() {
    let dir = temp_dir("model");
    let data = write(&dir, "d.csv", "x\n1\n2\n");
    let good = serde_json::json!({
        "format": "evojit-model", "version": 1,
        "machine": {"kind": "i32", "calc_registers": 5, "inputs": ["x"], "outputs": ["y"],
                    "ops": ["add", "mul"]},
        "code": [2321121286u32], "listing": "", "meta": null
    });
    let ok = write(&dir, "ok.json", &good.to_string());
    let out = evojit(&["eval", ok.to_str().unwrap(), data.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let not_json = write(&dir, "garbage.json", "{ not json");
    user_error(
        &evojit(&["eval", not_json.to_str().unwrap(), data.to_str().unwrap()]),
        &["garbage.json"],
    );
    let mut bad_word = good.clone();
    bad_word["code"] = serde_json::json!([2321121286u32, 0u32]);
    let p = write(&dir, "badword.json", &bad_word.to_string());
    user_error(
        &evojit(&["eval", p.to_str().unwrap(), data.to_str().unwrap()]),
        &["badword.json", "code[1]"],
    );
    let mut bad_machine = good.clone();
    bad_machine["machine"]["calc_registers"] = serde_json::json!(40);
    let p = write(&dir, "badmachine.json", &bad_machine.to_string());
    user_error(
        &evojit(&["eval", p.to_str().unwrap(), data.to_str().unwrap()]),
        &["badmachine.json", "calc_registers"],
    );
    let other_cols = write(&dir, "other.csv", "z\n1\n");
    user_error(
        &evojit(&["eval", ok.to_str().unwrap(), other_cols.to_str().unwrap()]),
        &["other.csv", "'x'"],
    );
}

#[test]
fn list_names_the_builtin_problems() {
    let out = evojit(&["list"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for name in
        ["nordin-square-plus", "koza-1", "nguyen-7", "keijzer-12", "pagie-1", "feynman-I.6.2"]
    {
        assert!(text.contains(name), "list lacks {name}");
    }
    assert_eq!(text.matches("feynman-").count(), 16, "the 16 Feynman equations");
}

/// Without --representation, real-valued problems get trees with the Feynman function set,
/// integer problems linear programs on the i32 machine.
#[test]
fn default_representation_follows_the_data() {
    let dir = temp_dir("default-repr");
    let run = |problem: &str| {
        json(&evojit(&[
            "regress",
            "--problem",
            problem,
            "--generations",
            "1",
            "--json",
            "--out",
            dir.join(problem).to_str().unwrap(),
        ]))
    };
    let f = run("feynman-I.12.2");
    assert_eq!(f["representation"], "tree");
    let header: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("feynman-I.12.2/header.json")).unwrap(),
    )
    .unwrap();
    let ops = header["machine"]["ops"].as_array().expect("the resolved ops").len();
    assert_eq!(ops, 9, "{header}");
    assert_eq!(run("nordin-square-plus")["representation"], "linear");
}

fn tree_run(dir: &Path, backend: &str, threads: &str) -> serde_json::Value {
    json(&evojit(&[
        "regress",
        "--problem",
        "koza-1",
        "--representation",
        "tree",
        // The function set this test was written for (the tree default is now the Feynman set).
        "--ops",
        "add,sub,mul,aq",
        "--seed",
        "1",
        "--backend",
        backend,
        "--threads",
        threads,
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]))
}

/// Tree GP on koza-1: test R² ≥ 0.999, and the same seed gives the same run on the
/// interpreter and the JIT, with one thread or two; the tree model file evaluates to the same
/// predictions on both backends.
#[test]
fn koza1_trees_reach_test_r2_on_every_backend_and_thread_count() {
    let dir = temp_dir("tree");
    let runs: Vec<serde_json::Value> = [("interp", "1"), ("jit", "2"), ("auto", "1")]
        .iter()
        .map(|(b, t)| tree_run(&dir.join(format!("{b}-{t}")), b, t))
        .collect();
    let first = &runs[0];
    assert_eq!(first["representation"], "tree");
    let r2_test = first["r2_test"].as_f64().unwrap();
    assert!(r2_test >= 0.999, "test R² {r2_test}");
    for r in &runs[1..] {
        for key in ["error", "r2_train", "r2_test", "generations", "evaluations", "program"] {
            assert_eq!(r[key], first[key], "{key} differs between {} and interp", r["backend"]);
        }
    }
    assert!(first["interpreted"].as_u64().unwrap() > 0);
    assert!(runs[1]["compiled"].as_u64().unwrap() > 0, "the jit backend compiles trees");
    let model = PathBuf::from(first["model"].as_str().unwrap());
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(saved["format"], "evojit-tree-model");
    assert_eq!(saved["representation"], "expression");
    simplified_predicts_like_the_model(first);
    assert_eq!(
        saved["nodes"].as_array().map(Vec::len),
        first["length"].as_u64().map(|n| n as usize)
    );
    let test_csv = dir.join("interp-1").join("test.csv");
    let eval = |backend| {
        evojit(&["eval", model.to_str().unwrap(), test_csv.to_str().unwrap(), "--backend", backend])
    };
    let (interp, jit) = (eval("interp"), eval("jit"));
    assert!(interp.status.success(), "{}", String::from_utf8_lossy(&interp.stderr));
    assert_eq!(interp.stdout, jit.stdout, "interp and jit tree predictions differ");
    assert!(String::from_utf8_lossy(&interp.stdout).starts_with("y_out\n"));
}

#[test]
fn bad_tree_flags_are_user_errors() {
    let k = ["regress", "--problem", "koza-1", "--representation"];
    let with = |extra: &[&str]| evojit(&[&k[..], extra].concat());
    user_error(&with(&["forest"]), &["forest", "linear, tree"]);
    user_error(&with(&["tree", "--machine", "i32"]), &["machine i32", "f32"]);
    user_error(&with(&["tree", "--max-len", "20"]), &["max_len", "max_size"]);
    user_error(&with(&["tree", "--batch", "4"]), &["batch"]);
    user_error(&with(&["linear", "--max-size", "20"]), &["max_size"]);
    user_error(&with(&["tree", "--max-size", "5000"]), &["max-size"]);
    user_error(&with(&["tree", "--ops", "add,add"]), &["ops", "'add'", "twice"]);
    user_error(&with(&["tree", "--optimize-probability", "2"]), &["optimize_probability", "0..=1"]);
    user_error(
        &with(&["tree", "--optimize-iterations", "5000"]),
        &["optimize_iterations", "0..=1000"],
    );
    user_error(&with(&["linear", "--optimize-rows", "10"]), &["optimize_rows", "tree"]);
    user_error(&with(&["linear", "--score-rows", "10"]), &["score_rows", "tree"]);
}

/// Malformed tree models and primitive sets that break their own rules: exit 2, naming the
/// file and the field.
#[test]
fn bad_tree_model_files_are_user_errors() {
    let dir = temp_dir("tree-model");
    let data = write(&dir, "d.csv", "x\n1\n2\n");
    let good = serde_json::json!({
        "format": "evojit-tree-model", "version": 1, "representation": "expression",
        "primitive_set": {
            "representation": "expression",
            "functions": [{"name": "add", "arity": 2, "kind": {"op": "add"}},
                          {"name": "sin", "arity": 1, "kind": {"op": "sin"}}],
            "terminals": ["x"], "constants": [0.5], "head": []
        },
        "nodes": ["add", "x", "sin", "#0"], "scale": [1.0, 2.0]
    });
    let ok = write(&dir, "ok.json", &good.to_string());
    let out = evojit(&["eval", ok.to_str().unwrap(), data.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The machine's own sin (engine::approx), exactly as the interpreter computes it.
    let sin = <f32 as evojit_engine::Value>::apply(evojit_engine::Op::Sin, 0.5, 0.0);
    let expect = |x: f32| 1.0 + 2.0 * f64::from(x + sin);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        format!("y_out\n{}\n{}\n", expect(1.0), expect(2.0))
    );

    let cases: [(&str, &str, serde_json::Value, &[&str]); 6] = [
        ("node.json", "/nodes/1", serde_json::json!("z"), &["nodes[1]", "'z'"]),
        ("const.json", "/nodes/3", serde_json::json!("#7"), &["nodes[3]", "#7"]),
        ("short.json", "/nodes", serde_json::json!(["add", "x"]), &["nodes", "missing"]),
        (
            "arity.json",
            "/primitive_set/functions/1/arity",
            serde_json::json!(2),
            &["primitive_set.functions[1].arity", "'sin' takes 1"],
        ),
        (
            "head.json",
            "/primitive_set/head",
            serde_json::json!(["cos"]),
            &["primitive_set.head[0]", "'cos'"],
        ),
        (
            "repr.json",
            "/representation",
            serde_json::json!("control"),
            &["representation", "expression"],
        ),
    ];
    for (name, pointer, value, needles) in cases {
        let mut bad = good.clone();
        *bad.pointer_mut(pointer).unwrap() = value;
        let p = write(&dir, name, &bad.to_string());
        let mut want = vec![name];
        want.extend_from_slice(needles);
        user_error(&evojit(&["eval", p.to_str().unwrap(), data.to_str().unwrap()]), &want);
    }
    let garbage = write(&dir, "garbage.json", r#"{"format": "evojit-tree-model", "version": "#);
    user_error(
        &evojit(&["eval", garbage.to_str().unwrap(), data.to_str().unwrap()]),
        &["garbage.json"],
    );
    let other_cols = write(&dir, "other.csv", "z\n1\n");
    user_error(
        &evojit(&["eval", ok.to_str().unwrap(), other_cols.to_str().unwrap()]),
        &["other.csv", "'x'"],
    );
}

#[test]
fn regress_writes_over_its_own_results_only() {
    let dir = temp_dir("out-folders");
    let quick = |out: &Path| {
        evojit(&[
            "regress",
            "--problem",
            "koza-1",
            "--generations",
            "1",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    // A rerun into its own results folder (what the default job does every time) is allowed.
    let own = dir.join("own");
    json(&quick(&own));
    json(&quick(&own));
    // An experiment run there would lose its log and checkpoint, which `resume` needs.
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    write(&run, "header.json", r#"{"format": "evojit-run", "experiment": "sbot", "seed": 1}"#);
    write(&run, "log.ndjson", "{}\n");
    user_error(&quick(&run), &["holds an experiment run (sbot)", "--out"]);
    assert_eq!(std::fs::read_to_string(run.join("log.ndjson")).unwrap(), "{}\n", "left untouched");
    // Nor a folder of somebody's other files.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    write(&other, "notes.txt", "mine");
    user_error(&quick(&other), &["holds no evojit results"]);
    assert!(!other.join("header.json").exists());
}

#[test]
fn linear_initial_lengths_follow_a_smaller_max_len() {
    // The initial length range is not a regress option: `--max-len 1` must not be refused
    // for a field the user never set.
    let dir = temp_dir("max-len-1");
    let out = evojit(&[
        "regress",
        "--problem",
        "koza-1",
        "--max-len",
        "1",
        "--generations",
        "1",
        "--json",
        "--out",
        dir.join("r").to_str().unwrap(),
    ]);
    json(&out);
}
