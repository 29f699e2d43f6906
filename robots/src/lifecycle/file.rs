//! Experiment files: TOML text → a family's config struct, with one-line errors.
//!
//! Syntax errors and unknown keys: `FILE:LINE: [section] message`; values out of range:
//! `FILE: section.field = value: allowed range` (from [`Family::validate`](super::Family)).

use crate::error::{self, Error};

/// The `experiment` key of an experiment file's text.
pub fn experiment_key(text: &str, origin: &str, allowed: &[&str]) -> error::Result<String> {
    let table: toml::Table = toml::from_str(text).map_err(|e| toml_error(text, origin, &e))?;
    let list = allowed.iter().map(|k| format!("\"{k}\"")).collect::<Vec<_>>().join(", ");
    match table.get("experiment") {
        Some(toml::Value::String(s)) => Ok(s.clone()),
        Some(v) => {
            Err(Error::user(format!("{origin}: experiment = {v}: must be a string ({list})")))
        }
        None => Err(Error::user(format!("{origin}: missing `experiment = ...` (allowed: {list})"))),
    }
}

/// Parses `text` as `C` (unknown keys rejected by `C`'s serde attributes).
pub fn parse_toml<C: serde::de::DeserializeOwned>(text: &str, origin: &str) -> error::Result<C> {
    toml::from_str(text).map_err(|e| toml_error(text, origin, &e))
}

/// One line: `FILE:LINE: [section] message` (toml's own messages span several lines).
pub fn toml_error(text: &str, origin: &str, e: &toml::de::Error) -> Error {
    let message = e.message().trim().replace('\n', " ");
    let Some(span) = e.span() else { return Error::user(format!("{origin}: {message}")) };
    let before = &text[..span.start.min(text.len())];
    let line = before.matches('\n').count() + 1;
    // The enclosing [table] header names the section the key belongs to (without the
    // comment that may follow it on its line: the message is one short line).
    let section = before
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| format!("{} ", l.split('#').next().unwrap_or(l).trim_end()))
        .unwrap_or_default();
    Error::user(format!("{origin}:{line}: {section}{message}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_line_and_section_without_its_comment() {
        let text = "experiment = \"x\"\n[gp]                 # Table 1\nmax_len = [1,\n";
        let err = parse_toml::<toml::Table>(text, "f.toml").unwrap_err().to_string();
        assert!(err.starts_with("f.toml:3: [gp] "), "{err}");
        assert!(!err.contains("Table 1") && !err.contains('\n'), "one short line: {err}");
    }
}
