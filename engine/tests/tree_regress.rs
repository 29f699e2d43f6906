//! Tree symbolic regression as a library: the tree search through the regression driver
//! (thread-count independence, the model it writes), the infix formula of a tree, and the
//! machine-name check the JIT runs per program.

use evojit_engine::disasm;
use evojit_engine::isa::Op;
use evojit_engine::machine::{MachineError, MachineSpec};
use evojit_engine::regress::{
    Problem, ProblemSource, RegressConfig, RegressOptions, Representation, Stop, TreeSearch, drive,
};
use evojit_engine::tree::expr::{Postfix, Step};
use evojit_engine::tree::genome::{Node, Tree};
use evojit_engine::tree::primitives::PrimitiveSet;
use evojit_engine::tree::{CountingInterpreter, TreeModel};
use std::sync::Arc;

fn koza1_run(threads: usize, optimize: bool) -> (f64, String, u64, serde_json::Value) {
    let source = ProblemSource::Builtin {
        name: if optimize { "nguyen-7" } else { "koza-1" }.into(),
        train_rows: None,
    };
    let options = RegressOptions {
        representation: Representation::Tree,
        generations: Some(5),
        seed: 3,
        population: optimize.then_some(300),
        optimize_iterations: Some(if optimize { 10 } else { 0 }),
        ..RegressOptions::default()
    };
    let problem = Problem::load(&source, options.seed).unwrap();
    let config = RegressConfig::resolve(&options, &problem).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut search =
            TreeSearch::new(&config, &problem, Arc::new(CountingInterpreter::default())).unwrap();
        let (result, fitted) = drive(&mut search, &config, None, &mut |_| Ok(())).unwrap();
        assert_eq!(result.representation, "tree");
        // Every tree, plus the fit and the scaling of each front point; with constant
        // optimisation, pruning the model scores its candidates too.
        let scored = result.evaluations + 1 + result.front.len() as u64;
        if optimize {
            assert!(result.interpreted >= scored, "{} < {scored}", result.interpreted);
        } else {
            assert_eq!(result.interpreted, scored);
        }
        assert_eq!(search.evolution().params.operators.coefficients, optimize);
        (result.error, result.program, result.evaluations, fitted.model)
    })
}

#[test]
fn tree_search_is_the_same_on_one_thread_or_two() {
    let one = koza1_run(1, false);
    assert_eq!(one, koza1_run(2, false));
    // Five generations of 1000 less the elite, after the initial 1000, less the children
    // equal to a parent, which take its error unscored (`reuse_parent_errors`; the
    // interpreter's count above matches `evaluations` exactly).
    assert!(one.2 < 1000 + 5 * 999 && one.2 > 1000 + 5 * 999 / 2, "{}", one.2);
    let text = serde_json::to_string(&one.3).unwrap();
    let (model, tree) = TreeModel::from_json(&text, "model.json").unwrap();
    assert!(model.expression.is_some() && model.scale.is_some());
    assert_eq!(tree.to_sexpr(&model.primitive_set), one.1);
}

/// Constant optimisation (on by default) keeps runs thread-independent; the model file holds
/// the tuned coefficients and reads back as the same tree.
#[test]
fn optimised_tree_search_is_the_same_on_one_thread_or_two() {
    let one = koza1_run(1, true);
    assert_eq!(one, koza1_run(2, true));
    let text = serde_json::to_string(&one.3).unwrap();
    let (model, tree) = TreeModel::from_json(&text, "model.json").unwrap();
    assert_eq!(tree.to_sexpr(&model.primitive_set), one.1);
    assert!(tree.nodes.iter().all(|n| !matches!(n, Node::Const(_))));
    assert!(text.contains("\"#="), "the model has coefficients: {text}");
}

/// The model is the smallest tree of the error/size front within the tolerance of the
/// best error; the front's sizes grow as its errors fall.
#[test]
fn the_model_is_the_smallest_front_tree_within_the_tolerance() {
    let source = ProblemSource::Builtin { name: "koza-2".into(), train_rows: None };
    for tolerance in [0.0, 0.01] {
        let options = RegressOptions {
            representation: Representation::Tree,
            generations: Some(3),
            population: Some(200),
            front_tolerance: Some(tolerance),
            ..RegressOptions::default()
        };
        let problem = Problem::load(&source, options.seed).unwrap();
        let mut config = RegressConfig::resolve(&options, &problem).unwrap();
        // The front's own choice; pruning edits it afterwards (tested in `regress::prune`).
        config.tree.as_mut().unwrap().prune = false;
        let mut search =
            TreeSearch::new(&config, &problem, Arc::new(CountingInterpreter::default())).unwrap();
        let (result, _) = drive(&mut search, &config, None, &mut |_| Ok(())).unwrap();
        let front = &result.front;
        assert!(front.len() >= 2, "{front:?}");
        for w in front.windows(2) {
            assert!(w[0].size < w[1].size && w[0].error > w[1].error, "{w:?}");
        }
        let chosen: Vec<_> = front.iter().filter(|p| p.chosen).collect();
        assert_eq!(chosen.len(), 1);
        let (c, best) = (chosen[0], front.last().unwrap());
        assert_eq!((result.length, result.error), (c.size, c.error));
        let r2 = |p: &evojit_engine::regress::FrontPoint| p.r2_train.unwrap();
        assert!(r2(c) >= r2(best) - tolerance - 1e-12);
        let first_within = front.iter().position(|p| r2(p) >= r2(best) - tolerance + 1e-12);
        let k = front.iter().position(|p| p.chosen).unwrap();
        assert!(first_within.is_none_or(|f| k <= f), "a smaller tree was within the tolerance");
        if tolerance == 0.0 {
            assert_eq!(c.size, best.size);
        }
    }
}

/// Parsimony pressure makes the population's trees smaller (the same seed, budget and
/// data otherwise).
#[test]
fn parsimony_pressure_shrinks_the_population() {
    let source = ProblemSource::Builtin { name: "keijzer-4".into(), train_rows: None };
    let mean_size = |parsimony: f64| {
        let options = RegressOptions {
            representation: Representation::Tree,
            generations: Some(8),
            population: Some(300),
            optimize_iterations: Some(0),
            target_r2: 1.0,
            parsimony: Some(parsimony),
            ..RegressOptions::default()
        };
        let problem = Problem::load(&source, options.seed).unwrap();
        let config = RegressConfig::resolve(&options, &problem).unwrap();
        let mut search =
            TreeSearch::new(&config, &problem, Arc::new(CountingInterpreter::default())).unwrap();
        drive(&mut search, &config, None, &mut |_| Ok(())).unwrap();
        let pop = &search.evolution().population;
        pop.iter().map(Tree::len).sum::<usize>() as f64 / pop.len() as f64
    };
    let (plain, pressed) = (mean_size(0.0), mean_size(0.01));
    assert!(pressed < 0.7 * plain, "mean size {pressed} with parsimony, {plain} without");
}

/// A search scored on a subsample of the training rows stays thread-independent, and what it
/// reports is judged on all rows: the model's error is its error on the whole training set
/// (its R² follows from it), the front's errors too, and a run that stops at the target
/// reached it on all rows.
#[test]
fn a_subsample_search_reports_all_row_errors() {
    // feynman-I.12.2 has 10 000 training rows; the search scores on 300 of them.
    let source = ProblemSource::Builtin { name: "feynman-I.12.2".into(), train_rows: None };
    let run = |threads: usize| {
        let options = RegressOptions {
            representation: Representation::Tree,
            generations: Some(6),
            population: Some(200),
            seed: 2,
            score_rows: Some(300),
            target_r2: 0.99,
            ..RegressOptions::default()
        };
        let problem = Problem::load(&source, options.seed).unwrap();
        let config = RegressConfig::resolve(&options, &problem).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (result, fitted) = pool.install(|| {
            let mut search =
                TreeSearch::new(&config, &problem, Arc::new(CountingInterpreter::default()))
                    .unwrap();
            drive(&mut search, &config, None, &mut |_| Ok(())).unwrap()
        });
        (problem, config, result, fitted)
    };
    let (problem, config, result, fitted) = run(1);
    let (_, _, two, two_fitted) = run(2);
    assert_eq!((result.error, &result.program), (two.error, &two.program));
    assert_eq!(fitted.model, two_fitted.model);
    // The model's predictions on all training rows give the reported error and R².
    let y = &problem.train.target;
    let n = y.len() as f64;
    let mse =
        fitted.train_predictions.iter().zip(y).map(|(p, t)| (p - t) * (p - t)).sum::<f64>() / n;
    assert!((mse - result.error).abs() <= 1e-6 * mse.max(1e-12), "{mse} vs {}", result.error);
    let mean = y.iter().sum::<f64>() / n;
    let sst = y.iter().map(|t| (t - mean) * (t - mean)).sum::<f64>();
    let r2 = result.r2_train.unwrap();
    assert!((r2 - (1.0 - result.error * n / sst)).abs() < 1e-9, "{r2}");
    for p in &result.front {
        let d = p.r2_train.unwrap() - (1.0 - p.error * n / sst);
        assert!(d.abs() < 1e-9, "{d} {p:?}");
    }
    // The model (the chosen point, pruned) is within the front tolerance of the best.
    assert_eq!(result.front.iter().filter(|p| p.chosen).count(), 1);
    let best = result.front.last().unwrap().error;
    assert!(result.error <= best + 1e-4 * sst / n + 1e-15, "{} vs {best}", result.error);
    assert_eq!(result.solved, r2 >= config.target_r2 || result.stop == Stop::Solved);
    if result.stop == Stop::Solved {
        assert!(r2 >= config.target_r2 - 1e-4, "stopped at training R² {r2}");
    }
}

/// A subsample at least as large as the training set is the whole set: the very same run.
#[test]
fn score_rows_of_the_whole_set_is_the_plain_run() {
    let source = ProblemSource::Builtin { name: "koza-1".into(), train_rows: None };
    let run = |score_rows: Option<usize>| {
        let options = RegressOptions {
            representation: Representation::Tree,
            generations: Some(3),
            population: Some(100),
            score_rows,
            ..RegressOptions::default()
        };
        let problem = Problem::load(&source, options.seed).unwrap();
        let config = RegressConfig::resolve(&options, &problem).unwrap();
        let mut search =
            TreeSearch::new(&config, &problem, Arc::new(CountingInterpreter::default())).unwrap();
        let (result, fitted) = drive(&mut search, &config, None, &mut |_| Ok(())).unwrap();
        (result.error, result.program, result.evaluations, fitted.model)
    };
    assert_eq!(run(Some(0)), run(Some(1_000_000)));
}

#[test]
fn tree_config_rejects_linear_only_choices() {
    let source = ProblemSource::Builtin { name: "koza-1".into(), train_rows: None };
    let problem = Problem::load(&source, 1).unwrap();
    let tree = RegressOptions { representation: Representation::Tree, ..Default::default() };
    let err = |o: &RegressOptions| RegressConfig::resolve(o, &problem).unwrap_err().to_string();
    assert!(err(&RegressOptions { max_len: Some(9), ..tree.clone() }).contains("max_len"));
    assert!(err(&RegressOptions { population: Some(1), ..tree.clone() }).contains("population"));
    assert!(err(&RegressOptions { max_size: Some(0), ..tree.clone() }).contains("limits.max_size"));
    assert!(err(&RegressOptions { max_depth: Some(3), ..Default::default() }).contains("tree"));
    let opt = |o: RegressOptions| err(&o);
    for (o, want) in [
        (
            RegressOptions { optimize_iterations: Some(1001), ..tree.clone() },
            "optimize_iterations = 1001: must be in 0..=1000",
        ),
        (
            RegressOptions { optimize_probability: Some(1.5), ..tree.clone() },
            "optimize_probability = 1.5: must be in 0..=1",
        ),
        (
            RegressOptions { optimize_probability: Some(f64::NAN), ..tree.clone() },
            "optimize_probability = NaN",
        ),
        (RegressOptions { optimize_rows: Some(usize::MAX), ..tree.clone() }, "optimize_rows"),
        (
            RegressOptions { score_rows: Some(usize::MAX), ..tree.clone() },
            "score_rows = 18446744073709551615: must be in",
        ),
        (
            RegressOptions { score_rows: Some(100), ..Default::default() },
            "score_rows, keep_best, distinct, front_tolerance",
        ),
        (
            RegressOptions { front_tolerance: Some(-1.0), ..tree.clone() },
            "front_tolerance = -1: must be in 0..=1",
        ),
        (
            RegressOptions { parsimony: Some(2.0), ..tree.clone() },
            "parsimony = 2: must be in 0..=1",
        ),
        (
            RegressOptions { parsimony: Some(0.1), ..Default::default() },
            "parsimony are tree options",
        ),
        (
            RegressOptions { optimize_iterations: Some(3), ..Default::default() },
            "representation linear: optimize_iterations",
        ),
    ] {
        assert!(opt(o).contains(want), "{want}");
    }
    let ok = RegressConfig::resolve(&tree, &problem).unwrap();
    let run = ok.tree.unwrap();
    assert_eq!(run.params.population, 1000);
    assert_eq!(run.primitive_set.terminals, vec!["x".to_string()]);
}

#[test]
fn postfix_expression_prints_the_tree() {
    let set = PrimitiveSet::expression(
        &[Op::Add, Op::Mul, Op::Sin, Op::Aq],
        vec!["x".into(), "y".into()],
        vec![2.0],
    );
    // (add (mul x #0) (sin (aq y x)))
    let tree = Tree::new(vec![
        Node::Func(0),
        Node::Func(1),
        Node::Term(0),
        Node::Const(0),
        Node::Func(2),
        Node::Func(3),
        Node::Term(1),
        Node::Term(0),
    ]);
    let p = Postfix::new(&tree, &set).unwrap();
    let names = set.terminals.clone();
    assert_eq!(
        disasm::postfix_expression(&p.steps, &names, None).unwrap(),
        "x * 2 + sin(y / sqrt(1 + (x)**2))"
    );
    assert_eq!(
        disasm::postfix_expression(&p.steps, &names, Some((1.5, -2.0))).unwrap(),
        "1.5 + (-2)*(x * 2 + sin(y / sqrt(1 + (x)**2)))"
    );
    assert_eq!(disasm::postfix_expression(&[Step::Op(Op::Add)], &names, None), None);
    assert_eq!(disasm::postfix_expression(&[Step::Var(2)], &names, None), None);
}

#[test]
fn machine_names_must_differ() {
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let m = MachineSpec::float(names(&["a", "b"]), names(&["y"]), vec![1.0]);
    assert!(m.validate().is_ok(), "inputs named like calculation registers are renamed around");
    let dup = MachineSpec::float(names(&["x", "y", "x"]), names(&["out"]), vec![1.0]);
    assert!(matches!(dup.validate(), Err(MachineError::DuplicateName(n)) if n == "x"));
    let clash = MachineSpec::float(names(&["y"]), names(&["y"]), vec![1.0]);
    assert!(matches!(clash.validate(), Err(MachineError::DuplicateName(n)) if n == "y"));
}
