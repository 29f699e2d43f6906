//! CSV loading and writing.

use std::path::PathBuf;

use evojit_engine::data::{DataError, Dataset};

/// A fresh, unique directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        use std::sync::atomic::{AtomicU64, Ordering};
        static N: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!(
            "evojit-data-{tag}-{}-{nanos}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn write(&self, name: &str, contents: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, contents).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn load_err(contents: &str, target: &str) -> String {
    let dir = TempDir::new("bad");
    let path = dir.write("data.csv", contents);
    let e = Dataset::from_csv(&path, target).expect_err(contents);
    let m = e.to_string();
    assert!(!m.contains('\n'), "multi-line message: {m}");
    assert!(m.contains("data.csv"), "no file name: {m}");
    m
}

#[test]
fn good_file_loads_and_round_trips() {
    let dir = TempDir::new("good");
    let path = dir.write("good.csv", "x1, x2 ,y\n1,2,3\n\n-0.5, 1e-3 ,0.1\n4,5,6\n");
    let d = Dataset::from_csv(&path, "y").unwrap();
    assert_eq!(d.names, ["x1", "x2"]);
    assert_eq!(d.columns, vec![vec![1.0, -0.5, 4.0], vec![2.0, 1e-3, 5.0]]);
    assert_eq!(d.target, [3.0, 0.1, 6.0]);
    assert_eq!(d.target_name, "y");
    assert_eq!((d.rows(), d.n_inputs()), (3, 2));
    assert_eq!(d.row(1), [-0.5, 1e-3]);
    assert!(!d.integer);

    // Target in the middle: remaining columns stay in file order.
    let path2 = dir.write("mid.csv", "a,t,b\n1,2,3\n");
    let d2 = Dataset::from_csv(&path2, "t").unwrap();
    assert_eq!(d2.names, ["a", "b"]);
    assert_eq!(d2.columns, vec![vec![1.0], vec![3.0]]);

    // Round trip, including awkward floats.
    let mut d3 = d.clone();
    d3.columns[0][0] = 0.1 + 0.2;
    d3.target[2] = std::f64::consts::PI * 1e-300;
    let out = dir.0.join("out.csv");
    d3.to_csv(&out).unwrap();
    let back = Dataset::from_csv(&out, "y").unwrap();
    assert_eq!(back, d3);
}

#[test]
fn generated_problem_round_trips() {
    let dir = TempDir::new("gen");
    let (train, _) = evojit_engine::data::find("nguyen-9").unwrap().generate(9).unwrap();
    let out = dir.0.join("n9.csv");
    train.to_csv(&out).unwrap();
    let mut back = Dataset::from_csv(&out, &train.target_name).unwrap();
    back.integer = train.integer;
    assert_eq!(back, train);
}

#[test]
fn input_selection() {
    let src = "id,x,y,z,label\n1,2,3,4,a\n5,6,7,8,b\n";
    let sel = ["z".to_string(), "x".to_string()];
    let d = Dataset::from_csv_reader_select(src.as_bytes(), "mem.csv", "y", Some(&sel)).unwrap();
    assert_eq!(d.names, ["z", "x"]);
    assert_eq!(d.columns, vec![vec![4.0, 8.0], vec![2.0, 6.0]]);
    let bad = ["w".to_string()];
    let m = Dataset::from_csv_reader_select(src.as_bytes(), "mem.csv", "y", Some(&bad))
        .unwrap_err()
        .to_string();
    assert!(m.contains("mem.csv") && m.contains("'w'") && m.contains("'label'"), "{m}");
    let tgt = ["y".to_string()];
    assert!(Dataset::from_csv_reader_select(src.as_bytes(), "mem.csv", "y", Some(&tgt)).is_err());
    // Without selection the text column is an error naming it.
    let m = Dataset::from_csv_reader(src.as_bytes(), "mem.csv", "y").unwrap_err().to_string();
    assert_eq!(m, "mem.csv line 2, column 'label': 'a' is not a number");
}

#[test]
fn ragged_row() {
    let m = load_err("a,b,c,y\n1,2,3,4\n1,2,3,4\n1,2,3,4\n1,2,3,4\n1,2,3,4\n1,2,3\n", "y");
    assert!(m.ends_with("data.csv line 7: 3 fields, expected 4"), "{m}");
    let m = load_err("a,y\n1,2\n1,2,3\n", "y");
    assert!(m.ends_with("data.csv line 3: 3 fields, expected 2"), "{m}");
}

#[test]
fn non_numeric_cell() {
    let m = load_err("x1,x2,y\n1,2,3\n1,2,3\n1,2,3\n1,abc,3\n", "y");
    assert!(m.ends_with("data.csv line 5, column 'x2': 'abc' is not a number"), "{m}");
    let m = load_err("x1,y\n1,\n", "y");
    assert!(m.ends_with("data.csv line 2, column 'y': empty cell, expected a number"), "{m}");
    for bad in ["nan", "inf", "-Infinity", "NaN"] {
        let m = load_err(&format!("x,y\n1,2\n{bad},3\n"), "y");
        assert!(
            m.ends_with(&format!("data.csv line 3, column 'x': '{bad}' is not a finite number")),
            "{m}"
        );
    }
}

#[test]
fn missing_target_lists_columns() {
    let m = load_err("x1,x2,out\n1,2,3\n", "y");
    assert!(
        m.ends_with("data.csv: no target column 'y'; available columns: 'x1', 'x2', 'out'"),
        "{m}"
    );
}

#[test]
fn empty_and_header_only() {
    let m = load_err("", "y");
    assert!(m.contains("data.csv: empty file"), "{m}");
    let m = load_err("\n\n", "y");
    assert!(m.contains("data.csv: empty file"), "{m}");
    let m = load_err("x,y\n", "y");
    assert!(m.ends_with("data.csv: no data rows"), "{m}");
    let m = load_err("x,y", "y");
    assert!(m.ends_with("data.csv: no data rows"), "{m}");
}

#[test]
fn duplicate_and_empty_header() {
    let m = load_err("x,y,x\n1,2,3\n", "y");
    assert!(m.ends_with("data.csv line 1: duplicate column name 'x' (columns 1 and 3)"), "{m}");
    let m = load_err("x,,y\n1,2,3\n", "y");
    assert!(m.ends_with("data.csv line 1: column 2 has an empty name"), "{m}");
    let m = load_err("y\n1\n", "y");
    assert!(m.contains("no input columns"), "{m}");
}

#[test]
fn unreadable_file_names_path() {
    let dir = TempDir::new("missing");
    let path = dir.0.join("nope.csv");
    let e = Dataset::from_csv(&path, "y").unwrap_err();
    assert!(matches!(e, DataError::Io { .. }));
    let m = e.to_string();
    assert!(m.contains("nope.csv") && m.contains("cannot read") && !m.contains('\n'), "{m}");
    // A directory is not a readable CSV either, and must not panic.
    assert!(Dataset::from_csv(&dir.0, "y").is_err());
}

#[test]
fn invalid_utf8_is_an_error() {
    let bytes: &[u8] = b"x,y\n1,\xff\xfe\n";
    let m = Dataset::from_csv_reader(bytes, "bin.csv", "y").unwrap_err().to_string();
    assert!(m.starts_with("bin.csv line 2") && !m.contains('\n'), "{m}");
}

#[test]
fn five_variables_thousand_rows() {
    let dir = TempDir::new("big");
    let mut s = String::from("a,b,c,d,e,target\n");
    for r in 0..1000 {
        let v: Vec<f64> = (0..5).map(|k| (r * 5 + k) as f64 * 0.25 - 300.0).collect();
        let t: f64 = v.iter().sum();
        for x in &v {
            s.push_str(&format!("{x},"));
        }
        s.push_str(&format!("{t}\n"));
    }
    let path = dir.write("big.csv", &s);
    let d = Dataset::from_csv(&path, "target").unwrap();
    assert_eq!((d.rows(), d.n_inputs()), (1000, 5));
    assert_eq!(d.names, ["a", "b", "c", "d", "e"]);
    assert_eq!(d.columns[4][999], (999 * 5 + 4) as f64 * 0.25 - 300.0);
    assert_eq!(d.target[10], d.row(10).iter().sum::<f64>());
}

#[test]
fn split_is_deterministic_partition() {
    let n = 100;
    let d = Dataset::new(
        vec!["x".into()],
        vec![(0..n).map(f64::from).collect()],
        (0..n).map(|i| f64::from(i) * 2.0).collect(),
        "y",
        false,
    )
    .unwrap();
    let (tr, te) = d.split(0.25, 3).unwrap();
    assert_eq!((tr.rows(), te.rows()), (75, 25));
    let mut all: Vec<f64> = tr.columns[0].iter().chain(&te.columns[0]).copied().collect();
    all.sort_by(f64::total_cmp);
    assert_eq!(all, d.columns[0]);
    assert!(te.columns[0].iter().zip(&te.target).all(|(x, y)| *y == 2.0 * x));
    assert_eq!(d.split(0.25, 3).unwrap(), (tr.clone(), te.clone()));
    assert_ne!(d.split(0.25, 4).unwrap().1, te);
    assert!(d.split(1.5, 0).is_err() && d.split(f64::NAN, 0).is_err());
    assert_eq!(d.split(0.0, 0).unwrap().1.rows(), 0);
}

#[test]
fn dataset_new_checks_shape() {
    let e =
        Dataset::new(vec!["x".into()], vec![vec![1.0, 2.0]], vec![1.0], "y", false).unwrap_err();
    assert!(e.to_string().contains("column 'x' has 2 rows"), "{e}");
    assert!(Dataset::new(vec!["y".into()], vec![vec![1.0]], vec![1.0], "y", false).is_err());
    assert!(
        Dataset::new(
            vec!["x".into(), "x".into()],
            vec![vec![1.0], vec![1.0]],
            vec![1.0],
            "y",
            false
        )
        .is_err()
    );
    assert!(Dataset::new(vec!["x".into()], vec![vec![1.5]], vec![1.0], "y", true).is_err());
}
