//! Built-in symbolic-regression benchmark problems and the data generator for them.
//!
//! The problems are defined in `sr-benchmarks.toml` and `feynman.toml` (16 equations of the AI
//! Feynman / SRBench ground-truth set; both embedded at compile time). Sampling
//! notation (McDermott et al. 2012):
//! - `U[a, b, n]`: n points drawn uniformly from [a, b], each variable independently. For
//!   `integer` problems the points are uniform integers in [a, b].
//! - `E[a, b, step]`: the grid a + i*step for i in 0..=floor((b-a)/step) (inclusive of b within
//!   rounding); with several variables on E, the full mesh grid (first variable varies slowest).
//! - A sampling table is either `{ all = "..." }` or one entry per variable (`{ x = "...", y = "..." }`).
//!   All variables of one set must use the same kind (U or E), and U ranges the same n.

use std::collections::{BTreeMap, HashSet};
use std::fmt;
use std::str::FromStr;
use std::sync::OnceLock;

use rand::RngExt;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Deserialize;

use super::dataset::Dataset;
use super::error::DataError;
use super::expr::{Expr, Func};

/// The embedded problem file of the classic GP benchmarks.
pub const BUILTIN_TOML: &str = include_str!("sr-benchmarks.toml");

/// The embedded problem file of the Feynman equations (AI Feynman / SRBench).
pub const FEYNMAN_TOML: &str = include_str!("feynman.toml");

/// Largest number of rows one generated set may have.
pub const MAX_GENERATED_ROWS: usize = 50_000_000;

/// How to sample one variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// `U[lo, hi, n]`: n uniform random points in [lo, hi].
    Uniform { lo: f64, hi: f64, n: usize },
    /// `E[lo, hi, step]`: evenly spaced points lo, lo+step, ..., hi.
    Grid { lo: f64, hi: f64, step: f64 },
}

impl Range {
    /// Number of points: `n` for U, the grid length for E.
    pub fn len(&self) -> usize {
        match *self {
            Range::Uniform { n, .. } => n,
            Range::Grid { lo, hi, step } => grid_len(lo, hi, step),
        }
    }

    /// True if the range has no points (never true for a parsed range).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid points of an E range (`None` for U).
    pub fn grid_points(&self) -> Option<Vec<f64>> {
        match *self {
            Range::Grid { lo, hi, step } => {
                Some((0..grid_len(lo, hi, step)).map(|i| lo + i as f64 * step).collect())
            }
            Range::Uniform { .. } => None,
        }
    }

    fn bounds_integral(&self) -> bool {
        match *self {
            Range::Uniform { lo, hi, .. } => lo.fract() == 0.0 && hi.fract() == 0.0,
            Range::Grid { lo, step, .. } => lo.fract() == 0.0 && step.fract() == 0.0,
        }
    }
}

fn grid_len(lo: f64, hi: f64, step: f64) -> usize {
    let k = ((hi - lo) / step + 1e-9).floor();
    if k.is_finite() && k >= 0.0 { k as usize + 1 } else { 0 }
}

impl FromStr for Range {
    type Err = String;

    fn from_str(s: &str) -> Result<Range, String> {
        let bad = |why: &str| {
            format!("invalid sampling '{s}': {why} (expected U[a, b, n] or E[a, b, step])")
        };
        let t = s.trim();
        let mut chars = t.chars();
        let kind = chars.next().ok_or_else(|| bad("empty"))?;
        let rest = chars.as_str().trim_start();
        let inner = rest
            .strip_prefix('[')
            .and_then(|r| r.strip_suffix(']'))
            .ok_or_else(|| bad("missing brackets"))?;
        let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad(&format!("{} values, expected 3", parts.len())));
        }
        let num = |p: &str, what: &str| -> Result<f64, String> {
            match p.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(bad(&format!("{what} '{p}' is not a finite number"))),
            }
        };
        let lo = num(parts[0], "lower bound")?;
        let hi = num(parts[1], "upper bound")?;
        if lo > hi {
            return Err(bad("lower bound exceeds upper bound"));
        }
        match kind {
            'U' | 'u' => {
                let n: usize = parts[2].parse().map_err(|_| {
                    bad(&format!("count '{}' is not a non-negative integer", parts[2]))
                })?;
                if n == 0 {
                    return Err(bad("count must be at least 1"));
                }
                Ok(Range::Uniform { lo, hi, n })
            }
            'E' | 'e' => {
                let step = num(parts[2], "step")?;
                if step <= 0.0 {
                    return Err(bad("step must be positive"));
                }
                if grid_len(lo, hi, step) > MAX_GENERATED_ROWS {
                    return Err(bad("grid too large"));
                }
                Ok(Range::Grid { lo, hi, step })
            }
            _ => Err(bad(&format!("unknown kind '{kind}'"))),
        }
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Range::Uniform { lo, hi, n } => write!(f, "U[{lo}, {hi}, {n}]"),
            Range::Grid { lo, hi, step } => write!(f, "E[{lo}, {hi}, {step}]"),
        }
    }
}

impl TryFrom<String> for Range {
    type Error = String;
    fn try_from(s: String) -> Result<Range, String> {
        s.parse()
    }
}

/// How to sample a set (train or test): one range for all variables, or one per variable.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "BTreeMap<String, String>")]
pub enum Sampling {
    /// `{ all = "..." }`.
    All(Range),
    /// `{ x = "...", y = "..." }`: keys are variable names.
    PerVariable(BTreeMap<String, Range>),
}

impl TryFrom<BTreeMap<String, String>> for Sampling {
    type Error = String;
    fn try_from(map: BTreeMap<String, String>) -> Result<Sampling, String> {
        if map.is_empty() {
            return Err(
                "empty sampling table; give `all = \"...\"` or one range per variable".into()
            );
        }
        if let Some(all) = map.get("all") {
            if map.len() > 1 {
                return Err("`all` cannot be combined with per-variable ranges".into());
            }
            return Ok(Sampling::All(all.parse()?));
        }
        map.into_iter()
            .map(|(k, v)| Ok((k, v.parse()?)))
            .collect::<Result<BTreeMap<_, _>, String>>()
            .map(Sampling::PerVariable)
    }
}

impl fmt::Display for Sampling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Sampling::All(r) => write!(f, "{r}"),
            Sampling::PerVariable(m) => {
                for (i, (k, r)) in m.iter().enumerate() {
                    if i > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{k}: {r}")?;
                }
                Ok(())
            }
        }
    }
}

impl Sampling {
    /// The same sampling with `rows` uniform points per variable: a bigger (or smaller)
    /// version of a `U[...]` set. Grids have no row count to change: `None`.
    pub fn with_rows(&self, rows: usize) -> Option<Sampling> {
        let resize = |r: &Range| match *r {
            Range::Uniform { lo, hi, .. } => Some(Range::Uniform { lo, hi, n: rows }),
            Range::Grid { .. } => None,
        };
        Some(match self {
            Sampling::All(r) => Sampling::All(resize(r)?),
            Sampling::PerVariable(m) => Sampling::PerVariable(
                m.iter().map(|(k, r)| Some((k.clone(), resize(r)?))).collect::<Option<_>>()?,
            ),
        })
    }

    /// The range for each of `variables`, in order, checked for consistency.
    pub fn ranges(&self, variables: &[String]) -> Result<Vec<Range>, String> {
        let ranges: Vec<Range> = match self {
            Sampling::All(r) => vec![*r; variables.len()],
            Sampling::PerVariable(m) => {
                if let Some(extra) = m.keys().find(|k| !variables.contains(k)) {
                    return Err(format!(
                        "sampling names '{extra}', which is not a variable (variables: {})",
                        variables.join(", ")
                    ));
                }
                variables
                    .iter()
                    .map(|v| {
                        m.get(v)
                            .copied()
                            .ok_or_else(|| format!("no sampling range for variable '{v}'"))
                    })
                    .collect::<Result<_, _>>()?
            }
        };
        let uniform = ranges.iter().filter(|r| matches!(r, Range::Uniform { .. })).count();
        if uniform != 0 && uniform != ranges.len() {
            return Err("cannot mix U and E ranges in one set".into());
        }
        if let Some(Range::Uniform { n: n0, .. }) = ranges.first()
            && ranges.iter().any(|r| r.len() != *n0)
        {
            return Err("U ranges of one set must all have the same count".into());
        }
        let rows = rows_of(&ranges);
        match rows {
            Some(r) if r <= MAX_GENERATED_ROWS => Ok(ranges),
            _ => Err(format!("more than {MAX_GENERATED_ROWS} rows")),
        }
    }

    /// Number of rows this sampling yields for `variables`.
    pub fn rows(&self, variables: &[String]) -> Result<usize, String> {
        self.ranges(variables).map(|r| rows_of(&r).unwrap_or(usize::MAX))
    }
}

fn rows_of(ranges: &[Range]) -> Option<usize> {
    match ranges.first() {
        None => Some(0),
        Some(Range::Uniform { n, .. }) => Some(*n),
        Some(Range::Grid { .. }) => {
            ranges.iter().try_fold(1usize, |acc, r| acc.checked_mul(r.len()))
        }
    }
}

/// A benchmark problem: a formula and how to sample its training and test data.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Problem {
    pub name: String,
    pub formula: String,
    /// Input variable names, in column order.
    pub variables: Vec<String>,
    /// True for problems on the 32-bit integer machine: all values are exact integers.
    #[serde(default)]
    pub integer: bool,
    pub train: Sampling,
    pub test: Sampling,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProblemFile {
    problem: Vec<Problem>,
}

/// One row of the `evojit list` table.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemSummary {
    pub name: String,
    pub formula: String,
    /// Variables joined with ", ".
    pub variables: String,
    pub integer: bool,
    /// Sampling notation, e.g. `U[-1, 1, 20]`.
    pub train: String,
    pub test: String,
    pub train_rows: usize,
    pub test_rows: usize,
}

impl Problem {
    fn invalid(&self, message: impl Into<String>) -> DataError {
        DataError::InvalidProblem { problem: self.name.clone(), message: message.into() }
    }

    /// Checks names, formula and samplings.
    pub fn validate(&self) -> Result<(), DataError> {
        if self.name.trim().is_empty() {
            return Err(DataError::InvalidProblem {
                problem: self.name.clone(),
                message: "empty name".into(),
            });
        }
        if self.variables.is_empty() {
            return Err(self.invalid("no variables"));
        }
        let mut seen = HashSet::new();
        for v in &self.variables {
            let ident = v.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
                && v.chars().all(|c| c.is_alphanumeric() || c == '_');
            if !ident {
                return Err(self.invalid(format!("variable '{v}' is not a valid name")));
            }
            if v == "all" || Func::from_name(v).is_some() {
                return Err(self.invalid(format!("variable name '{v}' is reserved")));
            }
            if !seen.insert(v) {
                return Err(self.invalid(format!("variable '{v}' listed twice")));
            }
        }
        self.expr()?;
        for (set, s) in [("train", &self.train), ("test", &self.test)] {
            let ranges =
                s.ranges(&self.variables).map_err(|m| self.invalid(format!("{set}: {m}")))?;
            if self.integer && !ranges.iter().all(Range::bounds_integral) {
                return Err(
                    self.invalid(format!("{set}: integer problem needs integer bounds and steps"))
                );
            }
        }
        Ok(())
    }

    /// The parsed formula, variables bound in `self.variables` order.
    pub fn expr(&self) -> Result<Expr, DataError> {
        Ok(Expr::parse(&self.formula, &self.variables)?)
    }

    /// Generates `(train, test)`; deterministic for a given seed (train and test use different
    /// random streams; E sets do not depend on the seed).
    pub fn generate(&self, seed: u64) -> Result<(Dataset, Dataset), DataError> {
        let expr = self.expr()?;
        let train = self.generate_set(&expr, &self.train, "train", stream_seed(seed, 1))?;
        let test = self.generate_set(&expr, &self.test, "test", stream_seed(seed, 2))?;
        Ok((train, test))
    }

    /// Summary for listings.
    pub fn summary(&self) -> ProblemSummary {
        ProblemSummary {
            name: self.name.clone(),
            formula: self.formula.clone(),
            variables: self.variables.join(", "),
            integer: self.integer,
            train: self.train.to_string(),
            test: self.test.to_string(),
            train_rows: self.train.rows(&self.variables).unwrap_or(0),
            test_rows: self.test.rows(&self.variables).unwrap_or(0),
        }
    }

    fn generate_set(
        &self,
        expr: &Expr,
        sampling: &Sampling,
        set: &'static str,
        seed: u64,
    ) -> Result<Dataset, DataError> {
        let gen_err =
            |message: String| DataError::Generation { problem: self.name.clone(), set, message };
        let ranges =
            sampling.ranges(&self.variables).map_err(|m| self.invalid(format!("{set}: {m}")))?;
        let nv = ranges.len();
        let rows = rows_of(&ranges).unwrap_or(0);
        let mut columns: Vec<Vec<f64>> = vec![Vec::with_capacity(rows); nv];
        match ranges.first() {
            Some(Range::Uniform { .. }) => {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
                for _ in 0..rows {
                    for (col, r) in columns.iter_mut().zip(&ranges) {
                        let Range::Uniform { lo, hi, .. } = *r else {
                            unreachable!("checked by ranges()")
                        };
                        let v = if self.integer {
                            rng.random_range(lo as i64..=hi as i64) as f64
                        } else {
                            rng.random_range(lo..=hi)
                        };
                        col.push(v);
                    }
                }
            }
            Some(Range::Grid { .. }) => {
                let points: Vec<Vec<f64>> =
                    ranges.iter().map(|r| r.grid_points().unwrap_or_default()).collect();
                // Last variable varies fastest.
                let mut stride = 1usize;
                for (col, pts) in columns.iter_mut().zip(&points).rev() {
                    col.extend((0..rows).map(|r| pts[(r / stride) % pts.len()]));
                    stride *= pts.len();
                }
            }
            None => {}
        }
        if self.integer {
            for (col, name) in columns.iter_mut().zip(&self.variables) {
                for v in col.iter_mut() {
                    *v = exact_integer(*v).ok_or_else(|| {
                        gen_err(format!("input '{name}' value {v} is not an integer"))
                    })?;
                }
            }
        }
        let mut target = Vec::with_capacity(rows);
        let mut row = vec![0.0; nv];
        for r in 0..rows {
            for (slot, col) in row.iter_mut().zip(&columns) {
                *slot = col[r];
            }
            let mut y = expr.eval(&row);
            let at = || {
                self.variables
                    .iter()
                    .zip(&row)
                    .map(|(n, v)| format!("{n} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            if !y.is_finite() {
                return Err(gen_err(format!("formula gives {y} at {}", at())));
            }
            if self.integer {
                y = exact_integer(y)
                    .ok_or_else(|| gen_err(format!("formula gives non-integer {y} at {}", at())))?;
            }
            target.push(y);
        }
        let mut target_name = "target".to_string();
        while self.variables.contains(&target_name) {
            target_name.push('_');
        }
        Dataset::new(self.variables.clone(), columns, target, target_name, self.integer)
    }
}

/// Rounds `v` if it is within rounding error of an integer that fits the 32-bit machine.
fn exact_integer(v: f64) -> Option<f64> {
    let r = v.round();
    let ok = (v - r).abs() <= 1e-9 * r.abs().max(1.0) && r.abs() <= i32::MAX as f64;
    ok.then_some(r)
}

fn stream_seed(seed: u64, stream: u64) -> u64 {
    // SplitMix64 finaliser of seed combined with the stream number.
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Parses and validates a problem file (`[[problem]]` tables); `source_name` names it in errors.
pub fn parse_problems(src: &str, source_name: &str) -> Result<Vec<Problem>, DataError> {
    let file: ProblemFile = toml::from_str(src).map_err(|e| DataError::ProblemFile {
        source_name: source_name.to_string(),
        line: e.span().map(|s| src[..s.start.min(src.len())].matches('\n').count() as u64 + 1),
        message: e.message().replace('\n', " ").trim().to_string(),
    })?;
    let mut names = HashSet::new();
    for p in &file.problem {
        p.validate().map_err(|e| DataError::ProblemFile {
            source_name: source_name.to_string(),
            line: None,
            message: e.to_string(),
        })?;
        if !names.insert(p.name.as_str()) {
            return Err(DataError::ProblemFile {
                source_name: source_name.to_string(),
                line: None,
                message: format!("problem '{}' defined twice", p.name),
            });
        }
    }
    Ok(file.problem)
}

static BUILTIN: OnceLock<Result<Vec<Problem>, String>> = OnceLock::new();

fn load_builtin() -> &'static Result<Vec<Problem>, String> {
    BUILTIN.get_or_init(|| {
        let mut all =
            parse_problems(BUILTIN_TOML, "sr-benchmarks.toml").map_err(|e| e.to_string())?;
        let feynman = parse_problems(FEYNMAN_TOML, "feynman.toml").map_err(|e| e.to_string())?;
        if let Some(dup) = feynman.iter().find(|f| all.iter().any(|p| p.name == f.name)) {
            return Err(format!("problem '{}' defined in both built-in files", dup.name));
        }
        all.extend(feynman);
        Ok(all)
    })
}

/// The built-in problems, parsed once. Empty only if the embedded file were broken, which
/// [`try_builtin`] reports (and a unit test rules out).
pub fn builtin() -> &'static [Problem] {
    try_builtin().unwrap_or(&[])
}

/// The built-in problems, or the error from parsing the embedded file.
pub fn try_builtin() -> Result<&'static [Problem], DataError> {
    match load_builtin() {
        Ok(p) => Ok(p),
        Err(e) => Err(DataError::ProblemFile {
            source_name: "built-in problems".into(),
            line: None,
            message: e.clone(),
        }),
    }
}

/// Looks a built-in problem up by name.
pub fn find(name: &str) -> Result<&'static Problem, DataError> {
    let all = try_builtin()?;
    all.iter().find(|p| p.name == name).ok_or_else(|| DataError::UnknownProblem {
        name: name.to_string(),
        available: all.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", "),
    })
}

/// One summary per built-in problem, in file order.
pub fn describe() -> Vec<ProblemSummary> {
    builtin().iter().map(Problem::summary).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_file_parses() {
        let p = parse_problems(BUILTIN_TOML, "sr-benchmarks.toml").unwrap();
        assert_eq!(p.len(), 22);
        let f = parse_problems(FEYNMAN_TOML, "feynman.toml").unwrap();
        assert_eq!(f.len(), 16);
        assert!(f.iter().all(|p| p.name.starts_with("feynman-")));
        assert_eq!(builtin().len(), 38);
    }

    /// A few Feynman formulas checked against values worked out by hand, so the embedded text
    /// (pi written out, `^`, `sqrt`, `exp`) means what the physics says.
    #[test]
    fn feynman_formulas_evaluate_to_the_physics() {
        let at = |name: &str, values: &[f64]| find(name).unwrap().expr().unwrap().eval(values);
        let pi = std::f64::consts::PI;
        // Gaussian density at sigma = 1, theta = 0: 1/sqrt(2 pi).
        let g = at("feynman-I.6.2", &[1.0, 0.0]);
        assert!((g - 1.0 / (2.0 * pi).sqrt()).abs() < 1e-15, "{g}");
        // Distance between (1, 1) and (4, 5): 5.
        assert!((at("feynman-I.8.14", &[1.0, 4.0, 1.0, 5.0]) - 5.0).abs() < 1e-15);
        // Relativistic mass with v/c = 3/5: m0 / 0.8.
        assert!((at("feynman-I.10.7", &[2.0, 3.0, 5.0]) - 2.5).abs() < 1e-14);
        // Law of cosines at theta1 - theta2 = pi/2 is Pythagoras.
        let c = at("feynman-I.29.16", &[3.0, 4.0, 1.0 + pi / 2.0, 1.0]);
        assert!((c - 5.0).abs() < 1e-12, "{c}");
        // n kb t log(v2/v1) with v2 = e v1.
        let w = at("feynman-I.44.4", &[2.0, 3.0, 0.5, 1.5, 1.5 * std::f64::consts::E]);
        assert!((w - 3.0).abs() < 1e-14, "{w}");
    }

    #[test]
    fn feynman_problems_generate_finite_data() {
        for p in builtin().iter().filter(|p| p.name.starts_with("feynman-")) {
            assert_eq!(p.train.rows(&p.variables).unwrap(), 10_000, "{}", p.name);
            assert_eq!(p.test.rows(&p.variables).unwrap(), 2_000, "{}", p.name);
            let (train, test) = p.generate(1).unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert!(train.target.iter().chain(&test.target).all(|y| y.is_finite()), "{}", p.name);
        }
    }

    #[test]
    fn grid_len_inclusive() {
        assert_eq!(grid_len(-1.0, 1.0, 0.001), 2001);
        assert_eq!(grid_len(0.05, 10.05, 0.05), 201);
        assert_eq!(grid_len(0.0, 1.0, 0.4), 3);
        assert_eq!(grid_len(-5.0, 5.0, 0.4), 26);
    }

    #[test]
    fn range_parse_errors() {
        for bad in [
            "U[1, 0, 5]",
            "E[0, 1, 0]",
            "U[0, 1]",
            "X[0, 1, 2]",
            "U[0, 1, 2.5]",
            "E 0,1,1",
            "U[0, 1, 0]",
        ] {
            assert!(bad.parse::<Range>().is_err(), "{bad}");
        }
        assert_eq!(
            "U[-1, 1, 20]".parse::<Range>().unwrap(),
            Range::Uniform { lo: -1.0, hi: 1.0, n: 20 }
        );
    }
}
