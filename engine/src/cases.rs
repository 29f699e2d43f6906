//! Fitness cases in a machine's own number type, laid out as structure of arrays.
//!
//! Every backend reads inputs column by column (`inputs[k][case]`), which is what the batched
//! interpreter and the JIT's SIMD loops want.

use crate::machine::Value;

/// Inputs (one column per input register) and, optionally, a target column.
#[derive(Clone, Debug, PartialEq)]
pub struct Cases<T> {
    pub inputs: Vec<Vec<T>>,
    pub target: Vec<T>,
    len: usize,
}

/// Columns of unequal length.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("column {column} has {got} values, expected {expected}")]
pub struct RaggedColumns {
    pub column: usize,
    pub got: usize,
    pub expected: usize,
}

impl<T: Value> Cases<T> {
    /// Builds cases from input columns and a target column (which may be empty when only
    /// predictions are wanted).
    pub fn new(inputs: Vec<Vec<T>>, target: Vec<T>) -> Result<Cases<T>, RaggedColumns> {
        let len = inputs.first().map_or(target.len(), Vec::len);
        for (column, col) in inputs.iter().enumerate() {
            if col.len() != len {
                return Err(RaggedColumns { column, got: col.len(), expected: len });
            }
        }
        if !target.is_empty() && target.len() != len {
            return Err(RaggedColumns { column: inputs.len(), got: target.len(), expected: len });
        }
        Ok(Cases { inputs, target, len })
    }

    /// Cases from row-major data (`rows[case][input]`).
    pub fn from_rows(
        rows: &[Vec<T>],
        n_inputs: usize,
        target: Vec<T>,
    ) -> Result<Cases<T>, RaggedColumns> {
        let mut inputs = vec![Vec::with_capacity(rows.len()); n_inputs];
        for (r, row) in rows.iter().enumerate() {
            if row.len() != n_inputs {
                return Err(RaggedColumns { column: r, got: row.len(), expected: n_inputs });
            }
            for (k, &v) in row.iter().enumerate() {
                inputs[k].push(v);
            }
        }
        Cases::new(inputs, target)
    }

    /// Cases converted from f64 columns (a [`crate::data::Dataset`]'s layout).
    pub fn from_f64(columns: &[Vec<f64>], target: &[f64]) -> Result<Cases<T>, RaggedColumns> {
        let conv = |c: &[f64]| c.iter().map(|&v| T::from_f64(v)).collect::<Vec<T>>();
        Cases::new(columns.iter().map(|c| conv(c)).collect(), conv(target))
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    pub fn has_target(&self) -> bool {
        !self.target.is_empty() || self.len == 0
    }

    /// The inputs of one case, in register order.
    pub fn row(&self, case: usize) -> Vec<T> {
        self.inputs.iter().map(|c| c[case]).collect()
    }
}
