//! Built-in benchmark problems and their data generation.

use evojit_engine::data::{self, DataError, Problem, Range, Sampling};

fn generate(name: &str, seed: u64) -> (data::Dataset, data::Dataset) {
    data::find(name).unwrap().generate(seed).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_builtin_problem_generates_with_notation_row_counts() {
    let all = data::builtin();
    assert_eq!(all.len(), 38, "22 classic benchmarks and 16 Feynman equations");
    assert!(data::try_builtin().is_ok());
    for p in all {
        let (train, test) = p.generate(7).unwrap_or_else(|e| panic!("{}: {e}", p.name));
        for (set, d, s) in [("train", &train, &p.train), ("test", &test, &p.test)] {
            d.validate().unwrap();
            assert_eq!(d.rows(), s.rows(&p.variables).unwrap(), "{} {set}", p.name);
            assert_eq!(d.names, p.variables);
            assert!(!p.variables.contains(&d.target_name));
            assert_eq!(d.integer, p.integer);
            assert!(d.target.iter().all(|v| v.is_finite()), "{} {set}", p.name);
            // Target really is the formula.
            let e = p.expr().unwrap();
            for r in (0..d.rows()).step_by(97) {
                let want = e.eval(&d.row(r));
                assert!(d.target[r] == want || p.integer, "{} {set} row {r}", p.name);
            }
        }
    }
}

#[test]
fn specific_row_counts() {
    let rows = |name: &str| {
        let (a, b) = generate(name, 1);
        (a.rows(), b.rows())
    };
    assert_eq!(rows("koza-1"), (20, 1000));
    assert_eq!(rows("nordin-square-plus"), (41, 401));
    assert_eq!(rows("keijzer-1"), (21, 2001));
    assert_eq!(rows("keijzer-4"), (201, 201));
    assert_eq!(rows("keijzer-6"), (50, 120));
    assert_eq!(rows("keijzer-7"), (100, 991));
    assert_eq!(rows("keijzer-12"), (20, 361_201));
    assert_eq!(rows("pagie-1"), (676, 1000));
    assert_eq!(rows("nguyen-9"), (100, 1000));
}

#[test]
fn nordin_is_exact_integers() {
    let (train, test) = generate("nordin-square-plus", 3);
    let xs: Vec<f64> = (-20..=20).map(f64::from).collect();
    assert_eq!(train.columns[0], xs);
    for (x, y) in train.columns[0].iter().zip(&train.target) {
        assert_eq!(*y, x * x + x);
    }
    assert!(train.integer && train.is_integer_valued() && test.is_integer_valued());
    assert_eq!(test.columns[0][0], -200.0);
    assert_eq!(*test.target.last().unwrap(), 200.0 * 200.0 + 200.0);
}

#[test]
fn grids_and_meshes() {
    let (train, test) = generate("keijzer-1", 0);
    assert_eq!(train.columns[0][0], -1.0);
    assert!((train.columns[0][20] - 1.0).abs() < 1e-12);
    assert!((test.columns[0][1000]).abs() < 1e-12);
    let (train, _) = generate("pagie-1", 0);
    // Mesh: first variable slowest.
    assert_eq!(train.columns[0][0], -5.0);
    assert_eq!(train.columns[1][0], -5.0);
    assert!((train.columns[1][1] - -4.6).abs() < 1e-12);
    assert_eq!(train.columns[0][1], -5.0);
    assert!((train.columns[0][26] - -4.6).abs() < 1e-12);
    let mut pairs: Vec<(u64, u64)> = (0..train.rows())
        .map(|r| (train.columns[0][r].to_bits(), train.columns[1][r].to_bits()))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    assert_eq!(pairs.len(), 676);
    let (_, test) = generate("keijzer-12", 0);
    assert!(
        (test.columns[0][361_200] - 3.0).abs() < 1e-9
            && (test.columns[1][361_200] - 3.0).abs() < 1e-9
    );
}

#[test]
fn keijzer_6_is_harmonic() {
    let (train, _) = generate("keijzer-6", 0);
    assert_eq!(train.columns[0][3], 4.0);
    assert_eq!(train.target[3], 1.0 + 0.5 + 1.0 / 3.0 + 0.25);
}

#[test]
fn uniform_samples_in_range_and_seeded() {
    for p in data::builtin() {
        for (s, set) in [(&p.train, 0), (&p.test, 1)] {
            let ranges = s.ranges(&p.variables).unwrap();
            let (a, b) = p.generate(11).unwrap();
            let d = if set == 0 { a } else { b };
            for (col, r) in d.columns.iter().zip(&ranges) {
                if let Range::Uniform { lo, hi, .. } = *r {
                    assert!(col.iter().all(|v| (lo..=hi).contains(v)), "{}", p.name);
                    let mean = col.iter().sum::<f64>() / col.len() as f64;
                    assert!((mean - (lo + hi) / 2.0).abs() < (hi - lo) * 0.25, "{}", p.name);
                }
            }
        }
    }
    let (a1, b1) = generate("koza-1", 42);
    let (a2, b2) = generate("koza-1", 42);
    let (a3, b3) = generate("koza-1", 43);
    assert_eq!((&a1, &b1), (&a2, &b2));
    assert_ne!(a1.columns, a3.columns);
    assert_ne!(b1.columns, b3.columns);
    // Train and test come from different streams.
    assert_ne!(a1.columns[0][..20], b1.columns[0][..20]);
    // Two variables are sampled independently.
    let (t, _) = generate("nguyen-9", 5);
    assert_ne!(t.columns[0], t.columns[1]);
    // Grid sets do not depend on the seed.
    assert_eq!(generate("keijzer-12", 1).1, generate("keijzer-12", 2).1);
}

#[test]
fn find_unknown_lists_names() {
    let e = data::find("koza-99").unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, DataError::UnknownProblem { .. }));
    assert!(m.contains("koza-99") && m.contains("koza-1") && m.contains("pagie-1"), "{m}");
}

#[test]
fn describe_rows() {
    let d = data::describe();
    assert_eq!(d.len(), data::builtin().len());
    let k12 = d.iter().find(|s| s.name == "keijzer-12").unwrap();
    assert_eq!(k12.variables, "x, y");
    assert_eq!(k12.train, "U[-3, 3, 20]");
    assert_eq!(k12.test, "E[-3, 3, 0.01]");
    assert_eq!((k12.train_rows, k12.test_rows), (20, 361_201));
    assert!(d.iter().find(|s| s.name == "nordin-square-plus").unwrap().integer);
}

fn one(toml: &str) -> Result<Vec<Problem>, DataError> {
    data::parse_problems(toml, "mine.toml")
}

#[test]
fn custom_problem_files() {
    let ok = one(
        "[[problem]]\nname = \"p\"\nformula = \"x * y\"\nvariables = [\"x\", \"y\"]\n\
         train = { x = \"U[0, 1, 10]\", y = \"U[5, 6, 10]\" }\ntest = { x = \"E[0, 1, 0.5]\", y = \"E[0, 2, 1]\" }\n",
    )
    .unwrap();
    assert!(matches!(ok[0].train, Sampling::PerVariable(_)));
    let (train, test) = ok[0].generate(0).unwrap();
    assert!(train.columns[1].iter().all(|v| (5.0..=6.0).contains(v)));
    assert_eq!(test.rows(), 9);

    let head = "[[problem]]\nname = \"p\"\nformula = \"x\"\nvariables = [\"x\"]\n";
    let cases: [(String, &str); 8] = [
        (format!("{head}train = {{ all = \"U[0, 1, 5]\" }}\ntest = {{ all = \"U[0, 1]\" }}\n"), "mine.toml line 6"),
        (format!("{head}train = {{ all = \"U[0, 1, 5]\" }}\ntest = {{ all = \"U[0, 1, 5]\" }}\ncolour = 1\n"), "colour"),
        (format!("{head}train = {{ z = \"U[0, 1, 5]\" }}\ntest = {{ all = \"U[0, 1, 5]\" }}\n"), "'z'"),
        (format!("{head}train = {{ all = \"U[0, 1, 5]\", x = \"U[0, 1, 5]\" }}\ntest = {{ all = \"U[0, 1, 5]\" }}\n"), "`all`"),
        (format!("{head}train = {{ all = \"E[0, 1, -1]\" }}\ntest = {{ all = \"U[0, 1, 5]\" }}\n"), "step must be positive"),
        (
            "[[problem]]\nname = \"p\"\nformula = \"x + q\"\nvariables = [\"x\"]\ntrain = { all = \"U[0, 1, 5]\" }\ntest = { all = \"U[0, 1, 5]\" }\n"
                .to_string(),
            "unknown variable 'q'",
        ),
        (
            "[[problem]]\nname = \"p\"\nformula = \"x\"\nvariables = [\"x\", \"y\"]\ntrain = { x = \"U[0, 1, 5]\", y = \"E[0, 1, 1]\" }\ntest = { all = \"U[0, 1, 5]\" }\n"
                .to_string(),
            "mix",
        ),
        (
            "[[problem]]\nname = \"p\"\nformula = \"x\"\nvariables = [\"x\"]\ninteger = true\ntrain = { all = \"E[0, 1, 0.5]\" }\ntest = { all = \"U[0, 1, 5]\" }\n"
                .to_string(),
            "integer",
        ),
    ];
    for (src, want) in &cases {
        let m = one(src).unwrap_err().to_string();
        assert!(m.contains(want) && !m.contains('\n'), "want {want:?} in: {m}");
    }
    // A formula that is not finite on the sampled points is reported with the point.
    let bad = one(&format!(
        "{head}train = {{ all = \"E[0, 1, 1]\" }}\ntest = {{ all = \"U[0, 1, 5]\" }}\n"
    ))
    .unwrap();
    let mut p = bad[0].clone();
    p.formula = "log(x)".into();
    let m = p.generate(0).unwrap_err().to_string();
    assert!(m.contains("train") && m.contains("x = 0") && m.contains("-inf"), "{m}");
}
