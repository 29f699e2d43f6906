//! In-memory datasets: column-major inputs plus one target column, loaded from and written to CSV.

use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

use rand::RngExt;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::error::DataError;

/// A symbolic-regression dataset.
///
/// Invariants (checked by [`Dataset::new`] / [`Dataset::validate`]): `names.len() ==
/// columns.len()`, every column has `target.len()` rows, names are non-empty and distinct, and the
/// target name differs from every input name.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Input variable names, in column order.
    pub names: Vec<String>,
    /// Column-major inputs: `columns[var][row]`.
    pub columns: Vec<Vec<f64>>,
    /// Target values, one per row.
    pub target: Vec<f64>,
    /// Name of the target column.
    pub target_name: String,
    /// True if the data is meant for the integer machine (all values exact integers).
    pub integer: bool,
}

impl Dataset {
    /// Builds a dataset, checking the invariants.
    pub fn new(
        names: Vec<String>,
        columns: Vec<Vec<f64>>,
        target: Vec<f64>,
        target_name: impl Into<String>,
        integer: bool,
    ) -> Result<Dataset, DataError> {
        let d = Dataset { names, columns, target, target_name: target_name.into(), integer };
        d.validate()?;
        Ok(d)
    }

    /// Checks the invariants listed on [`Dataset`].
    pub fn validate(&self) -> Result<(), DataError> {
        if self.names.len() != self.columns.len() {
            return Err(DataError::Shape(format!(
                "{} names for {} input columns",
                self.names.len(),
                self.columns.len()
            )));
        }
        if self.target_name.is_empty() {
            return Err(DataError::Shape("empty target name".into()));
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (i, (name, col)) in self.names.iter().zip(&self.columns).enumerate() {
            if name.is_empty() {
                return Err(DataError::Shape(format!("input {} has an empty name", i + 1)));
            }
            if name == &self.target_name {
                return Err(DataError::Shape(format!("input '{name}' has the target's name")));
            }
            if let Some(j) = seen.insert(name, i) {
                return Err(DataError::Shape(format!(
                    "duplicate input name '{name}' (inputs {} and {})",
                    j + 1,
                    i + 1
                )));
            }
            if col.len() != self.target.len() {
                return Err(DataError::Shape(format!(
                    "column '{name}' has {} rows, target '{}' has {}",
                    col.len(),
                    self.target_name,
                    self.target.len()
                )));
            }
        }
        if self.integer
            && let Some(v) =
                self.columns.iter().flatten().chain(&self.target).find(|v| v.fract() != 0.0)
        {
            return Err(DataError::Shape(format!("integer dataset holds non-integer value {v}")));
        }
        Ok(())
    }

    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.target.len()
    }

    /// Number of input variables.
    pub fn n_inputs(&self) -> usize {
        self.columns.len()
    }

    /// The inputs of row `i`, in variable order.
    ///
    /// # Panics
    /// If `i >= self.rows()`.
    pub fn row(&self, i: usize) -> Vec<f64> {
        self.columns.iter().map(|c| c[i]).collect()
    }

    /// True if every input and target value is a finite exact integer.
    pub fn is_integer_valued(&self) -> bool {
        self.columns.iter().flatten().chain(&self.target).all(|v| v.is_finite() && v.fract() == 0.0)
    }

    /// The dataset restricted to the given rows, in the given order.
    ///
    /// # Panics
    /// If an index is out of range.
    pub fn select_rows(&self, rows: &[usize]) -> Dataset {
        Dataset {
            names: self.names.clone(),
            columns: self.columns.iter().map(|c| rows.iter().map(|&r| c[r]).collect()).collect(),
            target: rows.iter().map(|&r| self.target[r]).collect(),
            target_name: self.target_name.clone(),
            integer: self.integer,
        }
    }

    /// Randomly splits the rows into `(train, test)`, with `round(rows * test_fraction)` test
    /// rows. Deterministic for a given seed; each part keeps the original row order.
    pub fn split(&self, test_fraction: f64, seed: u64) -> Result<(Dataset, Dataset), DataError> {
        if !(0.0..=1.0).contains(&test_fraction) {
            return Err(DataError::InvalidArgument(format!(
                "test fraction {test_fraction} is not in [0, 1]"
            )));
        }
        let n = self.rows();
        let n_test = ((n as f64) * test_fraction).round() as usize;
        let mut idx: Vec<usize> = (0..n).collect();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for i in (1..n).rev() {
            let j = rng.random_range(0..=i);
            idx.swap(i, j);
        }
        let (test, train) = idx.split_at_mut(n_test.min(n));
        train.sort_unstable();
        test.sort_unstable();
        Ok((self.select_rows(train), self.select_rows(test)))
    }

    /// Loads a CSV file with a header row; the column named `target` is the target and every
    /// other column is an input, in file order.
    pub fn from_csv(path: &Path, target: &str) -> Result<Dataset, DataError> {
        Self::from_csv_select(path, target, None)
    }

    /// Like [`Dataset::from_csv`], but with `inputs: Some(names)` only those columns are inputs
    /// (in the given order); other columns are ignored (need not be numeric).
    pub fn from_csv_select(
        path: &Path,
        target: &str,
        inputs: Option<&[String]>,
    ) -> Result<Dataset, DataError> {
        let file = File::open(path).map_err(|source| DataError::Io {
            path: path.to_path_buf(),
            action: "read",
            source,
        })?;
        Self::from_csv_reader_select(file, &path.display().to_string(), target, inputs)
    }

    /// Loads CSV from any reader; `source_name` names it in error messages.
    pub fn from_csv_reader<R: Read>(
        reader: R,
        source_name: &str,
        target: &str,
    ) -> Result<Dataset, DataError> {
        Self::from_csv_reader_select(reader, source_name, target, None)
    }

    /// [`Dataset::from_csv_reader`] with an optional input selection (see
    /// [`Dataset::from_csv_select`]).
    pub fn from_csv_reader_select<R: Read>(
        reader: R,
        source_name: &str,
        target: &str,
        inputs: Option<&[String]>,
    ) -> Result<Dataset, DataError> {
        let (names, columns, target_values) = read_csv(reader, source_name, Some(target), inputs)?;
        Ok(Dataset {
            names,
            columns,
            target: target_values,
            target_name: target.to_string(),
            integer: false,
        })
    }

    /// Reads just the named input columns of a CSV file (no target needed): what applying a
    /// saved model to new data takes. Other columns are ignored.
    pub fn read_columns(path: &Path, inputs: &[String]) -> Result<Vec<Vec<f64>>, DataError> {
        let file = File::open(path).map_err(|source| DataError::Io {
            path: path.to_path_buf(),
            action: "read",
            source,
        })?;
        let (_, columns, _) = read_csv(file, &path.display().to_string(), None, Some(inputs))?;
        Ok(columns)
    }
}

/// Input names, input columns and the target column of a parsed CSV source.
type Parsed = (Vec<String>, Vec<Vec<f64>>, Vec<f64>);

/// Reads a CSV source: (input names, input columns, target column — empty without target).
fn read_csv<R: Read>(
    reader: R,
    source_name: &str,
    target: Option<&str>,
    inputs: Option<&[String]>,
) -> Result<Parsed, DataError> {
    let src = source_name.to_string();
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(reader);
    let header = rdr.headers().map_err(|e| csv_error(&src, e))?.clone();
    if header.is_empty() || (header.len() == 1 && header[0].is_empty()) {
        return Err(DataError::EmptyFile { source_name: src });
    }
    let header: Vec<String> = header.iter().map(str::to_string).collect();
    let mut position: HashMap<&str, usize> = HashMap::new();
    for (i, name) in header.iter().enumerate() {
        if name.is_empty() {
            return Err(DataError::EmptyColumnName { source_name: src, position: i + 1 });
        }
        if let Some(j) = position.insert(name, i) {
            return Err(DataError::DuplicateColumn {
                source_name: src,
                column: name.clone(),
                first: j + 1,
                second: i + 1,
            });
        }
    }
    let available = || header.iter().map(|h| format!("'{h}'")).collect::<Vec<_>>().join(", ");
    let target_col = match target {
        Some(target) => match position.get(target) {
            Some(&c) => Some(c),
            None => {
                return Err(DataError::MissingColumn {
                    source_name: src.clone(),
                    role: "target",
                    column: target.to_string(),
                    available: available(),
                });
            }
        },
        None => None,
    };
    let input_cols: Vec<usize> = match inputs {
        None => (0..header.len()).filter(|&i| Some(i) != target_col).collect(),
        Some(sel) => {
            let mut cols = Vec::with_capacity(sel.len());
            for name in sel {
                let Some(&c) = position.get(name.as_str()) else {
                    return Err(DataError::MissingColumn {
                        source_name: src.clone(),
                        role: "input",
                        column: name.clone(),
                        available: available(),
                    });
                };
                if Some(c) == target_col {
                    return Err(DataError::BadSelection {
                        source_name: src,
                        message: format!("input selection includes the target column '{name}'"),
                    });
                }
                if cols.contains(&c) {
                    return Err(DataError::BadSelection {
                        source_name: src,
                        message: format!("input column '{name}' is selected twice"),
                    });
                }
                cols.push(c);
            }
            cols
        }
    };
    if input_cols.is_empty() {
        return Err(DataError::BadSelection {
            source_name: src,
            message: format!("no input columns (only the target '{}')", target.unwrap_or("")),
        });
    }

    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); input_cols.len()];
    let mut target_values = Vec::new();
    let mut rows = 0usize;
    let mut record = csv::StringRecord::new();
    loop {
        match rdr.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(&src, e)),
        }
        let line = record.position().map_or(0, |p| p.line());
        if record.len() != header.len() {
            return Err(DataError::RaggedRow {
                source_name: src,
                line,
                found: record.len(),
                expected: header.len(),
            });
        }
        let cell = |c: usize| parse_cell(&src, line, &header[c], &record[c]);
        for (k, &c) in input_cols.iter().enumerate() {
            columns[k].push(cell(c)?);
        }
        if let Some(t) = target_col {
            target_values.push(cell(t)?);
        }
        rows += 1;
    }
    if rows == 0 {
        return Err(DataError::NoData { source_name: src });
    }
    Ok((input_cols.iter().map(|&c| header[c].clone()).collect(), columns, target_values))
}

impl Dataset {
    /// Writes the dataset as CSV (inputs in order, then the target) to a file.
    pub fn to_csv(&self, path: &Path) -> Result<(), DataError> {
        let file = File::create(path).map_err(|source| DataError::Io {
            path: path.to_path_buf(),
            action: "create",
            source,
        })?;
        self.write_csv(std::io::BufWriter::new(file), &path.display().to_string())
    }

    /// Writes the dataset as CSV to any writer; `sink_name` names it in error messages.
    /// Numbers are written in Rust's shortest round-trip form, so reading back is exact.
    pub fn write_csv<W: Write>(&self, writer: W, sink_name: &str) -> Result<(), DataError> {
        self.validate()?;
        let io_err = |e: csv::Error| {
            let source = match e.into_kind() {
                csv::ErrorKind::Io(io) => io,
                other => std::io::Error::other(format!("{other:?}")),
            };
            DataError::Io { path: sink_name.into(), action: "write", source }
        };
        let mut w = csv::WriterBuilder::new().from_writer(writer);
        w.write_record(self.names.iter().chain(std::iter::once(&self.target_name)))
            .map_err(io_err)?;
        let mut buf: Vec<String> = Vec::with_capacity(self.n_inputs() + 1);
        for r in 0..self.rows() {
            buf.clear();
            buf.extend(self.columns.iter().map(|c| c[r].to_string()));
            buf.push(self.target[r].to_string());
            w.write_record(&buf).map_err(io_err)?;
        }
        w.flush().map_err(|source| DataError::Io {
            path: sink_name.into(),
            action: "write",
            source,
        })
    }
}

fn parse_cell(src: &str, line: u64, column: &str, text: &str) -> Result<f64, DataError> {
    if text.is_empty() {
        return Err(DataError::EmptyCell {
            source_name: src.to_string(),
            line,
            column: column.to_string(),
        });
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(DataError::NonFinite {
            source_name: src.to_string(),
            line,
            column: column.to_string(),
            value: text.to_string(),
        }),
        Err(_) => Err(DataError::NotANumber {
            source_name: src.to_string(),
            line,
            column: column.to_string(),
            value: text.to_string(),
        }),
    }
}

fn csv_error(src: &str, e: csv::Error) -> DataError {
    let line = e.position().map(|p| p.line());
    match e.into_kind() {
        csv::ErrorKind::Io(source) => DataError::Io { path: src.into(), action: "read", source },
        csv::ErrorKind::Utf8 { err, .. } => DataError::Csv {
            source_name: src.to_string(),
            line,
            message: format!("invalid UTF-8 in field {}", err.field() + 1),
        },
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => DataError::RaggedRow {
            source_name: src.to_string(),
            line: line.unwrap_or(0),
            found: len as usize,
            expected: expected_len as usize,
        },
        other => DataError::Csv {
            source_name: src.to_string(),
            line,
            message: format!("{other:?}").replace('\n', " "),
        },
    }
}
