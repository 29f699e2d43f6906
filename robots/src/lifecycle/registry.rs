//! A [`Registry`] of families by their files' `experiment` key, and the type-erased
//! [`Setup`] (a loaded, validated config of some family) the lifecycle works with. The
//! registry of the shipped families is `crate::families::registry`; this module knows none.

use std::path::{Path, PathBuf};

use serde_json::Value as Json;

use super::{Experiment, Family, Report, Schedule, Summary, file};
use crate::error::{self, Error};

/// A loaded and validated experiment config of one family.
pub trait Setup: Send + Sync {
    fn key(&self) -> &'static str;
    /// The config as echoed into `header.json`.
    fn config_json(&self) -> Json;
    fn schedule(&self) -> Schedule;
    fn set_seed(&mut self, seed: u64);
    fn build(&self) -> anyhow::Result<Box<dyn Experiment>>;
    fn restore(&self, state: &Json) -> anyhow::Result<Box<dyn Experiment>>;
    fn view(&self, dir: &Path, at: Option<f64>) -> error::Result<Report>;
    fn plot(&self, dir: &Path) -> error::Result<Vec<PathBuf>>;
    fn batch(&self, runs: &[Summary], out: &Path) -> Report;
    fn clone_box(&self) -> Box<dyn Setup>;
}

/// A family's config behind [`Setup`].
pub struct Typed<F: Family>(pub F::Config);

impl<F: Family> Setup for Typed<F> {
    fn key(&self) -> &'static str {
        F::KEY
    }
    fn config_json(&self) -> Json {
        // Configs are plain data; serialising them cannot fail.
        serde_json::to_value(&self.0).unwrap_or_default()
    }
    fn schedule(&self) -> Schedule {
        F::schedule(&self.0)
    }
    fn set_seed(&mut self, seed: u64) {
        F::set_seed(&mut self.0, seed)
    }
    fn build(&self) -> anyhow::Result<Box<dyn Experiment>> {
        F::build(&self.0)
    }
    fn restore(&self, state: &Json) -> anyhow::Result<Box<dyn Experiment>> {
        F::restore(&self.0, state)
    }
    fn view(&self, dir: &Path, at: Option<f64>) -> error::Result<Report> {
        F::view(&self.0, dir, at)
    }
    fn plot(&self, dir: &Path) -> error::Result<Vec<PathBuf>> {
        F::plot(&self.0, dir)
    }
    fn batch(&self, runs: &[Summary], out: &Path) -> Report {
        F::batch(&self.0, runs, out)
    }
    fn clone_box(&self) -> Box<dyn Setup> {
        Box::new(Typed::<F>(self.0.clone()))
    }
}

/// One registered family: how to read its files and its results headers.
pub struct Entry {
    pub key: &'static str,
    parse: fn(&str, &str) -> error::Result<Box<dyn Setup>>,
    from_json: fn(&Json) -> anyhow::Result<Box<dyn Setup>>,
}

fn parse_typed<F: Family>(text: &str, origin: &str) -> error::Result<Box<dyn Setup>> {
    let config: F::Config = file::parse_toml(text, origin)?;
    F::validate(&config).map_err(|m| Error::user(format!("{origin}: {m}")))?;
    Ok(Box::new(Typed::<F>(config)))
}

fn from_json_typed<F: Family>(value: &Json) -> anyhow::Result<Box<dyn Setup>> {
    let config: F::Config = serde_json::from_value(value.clone())?;
    F::validate(&config).map_err(|m| anyhow::anyhow!("{m}"))?;
    Ok(Box::new(Typed::<F>(config)))
}

fn entry<F: Family>() -> Entry {
    Entry { key: F::KEY, parse: parse_typed::<F>, from_json: from_json_typed::<F> }
}

/// The families a command can dispatch to.
#[derive(Default)]
pub struct Registry {
    entries: Vec<Entry>,
}

impl Registry {
    pub fn new() -> Registry {
        Registry::default()
    }

    /// Adds family `F` (its key must be new).
    pub fn with<F: Family>(mut self) -> Registry {
        assert!(self.find(F::KEY).is_none(), "experiment key {} registered twice", F::KEY);
        self.entries.push(entry::<F>());
        self
    }

    /// The registered keys, for error messages and `--help`.
    pub fn keys(&self) -> Vec<&'static str> {
        self.entries.iter().map(|e| e.key).collect()
    }

    pub fn find(&self, key: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.key == key)
    }

    /// Parses and validates an experiment file's text; `origin` names it in errors.
    pub fn parse(&self, text: &str, origin: &str) -> error::Result<Box<dyn Setup>> {
        let keys = self.keys();
        let key = file::experiment_key(text, origin, &keys)?;
        let entry = self.find(&key).ok_or_else(|| {
            Error::user(format!(
                "{origin}: experiment = \"{key}\": unknown experiment (allowed: {})",
                keys.join(", ")
            ))
        })?;
        (entry.parse)(text, origin)
    }

    /// Reads an experiment file.
    pub fn load(&self, path: &Path) -> error::Result<Box<dyn Setup>> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
        self.parse(&text, &path.display().to_string())
    }

    /// The config a results folder's `header.json` echoes.
    pub fn read_header(&self, dir: &Path) -> error::Result<Box<dyn Setup>> {
        let path = dir.join("header.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
        let header: Json = serde_json::from_str(&text)
            .map_err(|e| Error::user(format!("{}: {e}", path.display())))?;
        let format = header.get("format").and_then(Json::as_str).unwrap_or_default();
        if format != super::run::HEADER_FORMAT {
            return Err(Error::user(format!(
                "{}: format = \"{format}\": not an experiment's results folder (expected \"{}\"; \
                 an `evojit regress` folder holds model.json, for `evojit eval`)",
                path.display(),
                super::run::HEADER_FORMAT
            )));
        }
        let config = &header["config"];
        let key = config.get("experiment").and_then(Json::as_str).unwrap_or_default();
        let entry = self.find(key).ok_or_else(|| {
            Error::user(format!(
                "{}: config.experiment = \"{key}\": unknown experiment (allowed: {})",
                path.display(),
                self.keys().join(", ")
            ))
        })?;
        (entry.from_json)(config).map_err(|e| Error::user(format!("{}: {e:#}", path.display())))
    }
}
