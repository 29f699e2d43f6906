//! The data of a regression run: a built-in benchmark (generated from the seed) or CSV files.

use std::path::PathBuf;

use crate::data::{self, Dataset};

use super::RegressError;

/// Where a run's data comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum ProblemSource {
    /// A built-in problem by name (`evojit list`); `train_rows` resamples a uniform training
    /// set with that many rows.
    Builtin { name: String, train_rows: Option<usize> },
    /// A CSV file with a header row, the column to predict, and optional test data with the
    /// same columns.
    Csv { train: PathBuf, target: String, test: Option<PathBuf> },
}

/// The data of a run, loaded and described.
#[derive(Clone, Debug)]
pub struct Problem {
    pub name: String,
    pub train: Dataset,
    pub test: Option<Dataset>,
    /// Where the data came from, for the results header.
    pub train_source: String,
    pub test_source: Option<String>,
}

impl Problem {
    /// Loads `source`; built-in problems draw their samples from `seed`.
    pub fn load(source: &ProblemSource, seed: u64) -> Result<Problem, RegressError> {
        match source {
            ProblemSource::Builtin { name, train_rows } => {
                let mut problem = data::find(name).map_err(RegressError::input)?.clone();
                if let Some(rows) = *train_rows {
                    problem.train = problem.train.with_rows(rows).ok_or_else(|| {
                        RegressError::input(format!(
                            "train_rows: {name} trains on the grid {}, only U[...] sets can be resampled",
                            problem.train
                        ))
                    })?;
                }
                let (train, test) = problem.generate(seed).map_err(RegressError::input)?;
                Ok(Problem {
                    name: problem.name.clone(),
                    train,
                    test: Some(test),
                    train_source: format!("built-in {} train {}", problem.name, problem.train),
                    test_source: Some(format!("built-in {} test {}", problem.name, problem.test)),
                })
            }
            ProblemSource::Csv { train: path, target, test } => {
                let train = Dataset::from_csv(path, target).map_err(RegressError::input)?;
                let test = match test {
                    Some(t) => Some(
                        Dataset::from_csv_select(t, target, Some(&train.names))
                            .map_err(RegressError::input)?,
                    ),
                    None => None,
                };
                let name = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "data".into());
                Ok(Problem {
                    name,
                    train_source: path.display().to_string(),
                    test_source: test.as_ref().and(test_path(source)),
                    train,
                    test,
                })
            }
        }
    }
}

fn test_path(source: &ProblemSource) -> Option<String> {
    match source {
        ProblemSource::Csv { test: Some(t), .. } => Some(t.display().to_string()),
        _ => None,
    }
}
