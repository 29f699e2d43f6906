//! Saved models: a program together with everything needed to run and read it again.
//!
//! A model file is JSON: `{ "format": "evojit-model", "version": 1, "machine": {...},
//! "code": [words...], "scale": [a, b] | null, "expression": "...", "simplified": "...",
//! "listing": "...", "meta": {...} }`. `code` is the authority; `expression` (the exact
//! formula), `simplified` (the same, made readable by [`crate::simplify`]) and `listing` are
//! for people.
//! Saving is atomic (temp file in the same directory, then rename), so a crash never leaves a
//! half-written model. Loading checks everything and reports one line naming the file and the
//! offending field.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::cases::Cases;
use crate::disasm;
use crate::evaluator::{Evaluator, Interpreter};
use crate::isa::DecodeError;
use crate::machine::{Kind, MachineSpec, Value};
use crate::program::Program;

pub const FORMAT: &str = "evojit-model";
pub const VERSION: u32 = 1;

/// A saved program.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    pub format: String,
    pub version: u32,
    pub machine: MachineSpec,
    pub code: Vec<u32>,
    /// Linear scaling: the model's prediction is `a + b·output0`.
    #[serde(default)]
    pub scale: Option<(f64, f64)>,
    /// Float machine: the infix formula (sympy syntax).
    #[serde(default)]
    pub expression: Option<String>,
    /// Float machine: the formula simplified ([`crate::simplify`]: constants folded, like
    /// terms collected, identities removed) in [`crate::data::Expr`] syntax; it predicts what
    /// `code` does within float rounding, away from the guard points of protected operations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simplified: Option<String>,
    /// The effective code, one C-like line per instruction.
    #[serde(default)]
    pub listing: String,
    /// Free-form provenance: problem, seed, r2, ...
    #[serde(default)]
    pub meta: serde_json::Value,
}

/// Why a model cannot be saved, loaded or used; always one line naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}:{line}:{column}: invalid JSON: {message}")]
    Json { path: PathBuf, line: usize, column: usize, message: String },
    #[error("{path}: format is {found}, expected \"evojit-model\"")]
    Format { path: PathBuf, found: String },
    #[error("{path}: version {found} is not supported (this build reads version 1)")]
    Version { path: PathBuf, found: String },
    #[error("{path}: {message}")]
    Field { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Machine { path: PathBuf, message: String },
    #[error("{path}: code[{index}] ({word:#010x}): {reason}")]
    Code { path: PathBuf, index: usize, word: u32, reason: DecodeError },
    #[error("{0}")]
    Data(String),
}

impl Model {
    /// A model of `program`, with its listing and (float machine) expression filled in.
    pub fn new(
        machine: MachineSpec,
        program: &Program,
        scale: Option<(f64, f64)>,
        meta: serde_json::Value,
    ) -> Model {
        let expression =
            machine.kind.is_float().then(|| disasm::expression(program, &machine, 0, scale));
        let simplified = crate::simplify::program_formula(program, &machine, 0, scale);
        Model {
            format: FORMAT.into(),
            version: VERSION,
            listing: disasm::listing(program, &machine, true),
            expression,
            simplified,
            machine,
            code: program.code.clone(),
            scale,
            meta,
        }
    }

    pub fn program(&self) -> Program {
        Program::new(self.code.clone())
    }

    /// Writes the model atomically.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let io =
            |e: std::io::Error| ModelError::Io { path: path.to_path_buf(), message: e.to_string() };
        let json = serde_json::to_string_pretty(self)
            .map_err(|e| ModelError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "model".into());
        let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
        let result = (|| {
            use std::io::Write;
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(json.as_bytes())?;
            f.write_all(b"\n")?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result.map_err(io)
    }

    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ModelError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        Model::from_json(&text, path)
    }

    /// Parses and checks model JSON; `path` is only used in messages.
    pub fn from_json(text: &str, path: &Path) -> Result<Model, ModelError> {
        let p = || path.to_path_buf();
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| ModelError::Json {
                path: p(),
                line: e.line(),
                column: e.column(),
                message: strip_position(&e.to_string()),
            })?;
        let obj = value.as_object().ok_or_else(|| ModelError::Field {
            path: p(),
            message: "the top level must be a JSON object".into(),
        })?;
        match obj.get("format") {
            Some(serde_json::Value::String(s)) if s == FORMAT => {}
            Some(other) => {
                return Err(ModelError::Format { path: p(), found: other.to_string() });
            }
            None => {
                return Err(ModelError::Field {
                    path: p(),
                    message: "missing field `format`".into(),
                });
            }
        }
        match obj.get("version") {
            Some(v) if v.as_u64() == Some(VERSION as u64) => {}
            Some(other) => {
                return Err(ModelError::Version { path: p(), found: other.to_string() });
            }
            None => {
                return Err(ModelError::Field {
                    path: p(),
                    message: "missing field `version`".into(),
                });
            }
        }
        if let Some(m) = obj.get("machine") {
            serde_json::from_value::<MachineSpec>(m.clone())
                .map_err(|e| ModelError::Field { path: p(), message: format!("machine: {e}") })?;
        }
        let model: Model = serde_json::from_value(value.clone())
            .map_err(|e| ModelError::Field { path: p(), message: e.to_string() })?;
        model
            .machine
            .validate()
            .map_err(|e| ModelError::Machine { path: p(), message: e.to_string() })?;
        if model.code.is_empty() {
            return Err(ModelError::Field { path: p(), message: "code: empty program".into() });
        }
        Program::load(model.code.clone(), &model.machine).map_err(|e| ModelError::Code {
            path: p(),
            index: e.index,
            word: e.word,
            reason: e.reason,
        })?;
        Ok(model)
    }

    /// Predictions (output 0, scaled if the model has a scale) for input columns
    /// (`columns[input][case]`, in the machine's input order).
    pub fn predict_f64(&self, columns: &[Vec<f64>]) -> Result<Vec<f64>, ModelError> {
        if columns.len() != self.machine.inputs.len() {
            return Err(ModelError::Data(format!(
                "the model needs {} input columns ({}), got {}",
                self.machine.inputs.len(),
                self.machine.inputs.join(", "),
                columns.len()
            )));
        }
        let raw = match self.machine.kind {
            Kind::I32 => self.run::<i32>(columns)?,
            Kind::F32 => self.run::<f32>(columns)?,
        };
        Ok(match self.scale {
            Some((a, b)) => raw.into_iter().map(|v| a + b * v).collect(),
            None => raw,
        })
    }

    fn run<T: Value>(&self, columns: &[Vec<f64>]) -> Result<Vec<f64>, ModelError> {
        let cases =
            Cases::<T>::from_f64(columns, &[]).map_err(|e| ModelError::Data(e.to_string()))?;
        let out = Interpreter::default().predict(&self.machine, &self.program(), &cases);
        Ok(out.into_iter().next().unwrap_or_default().into_iter().map(Value::to_f64).collect())
    }
}

/// serde_json appends " at line L column C"; the position is reported separately.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(k) => msg[..k].to_string(),
        None => msg.to_string(),
    }
}
