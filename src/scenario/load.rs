//! Loading a scenario: built-in name or file path, `--set key=value` overrides, strict
//! deserialization (unknown keys and wrong types are errors naming the file and key).

use super::builtin;
use super::schema::Scenario;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A loaded scenario and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    /// The parsed scenario.
    pub scenario: Scenario,
    /// File it was read from (None for a built-in).
    pub path: Option<PathBuf>,
    /// Label for messages: the built-in name or the file path.
    pub origin: String,
}

/// Load `name_or_path` (a built-in name, or a path to a TOML file) and apply `overrides`
/// (`key=value`, dotted keys for nested tables, values in TOML syntax or bare strings).
pub fn load(name_or_path: &str, overrides: &[String]) -> Result<LoadedScenario> {
    let (text, path, origin) = match builtin::text(name_or_path) {
        Some(t) => (
            t.to_string(),
            None,
            format!("built-in scenario '{name_or_path}'"),
        ),
        None => {
            let p = Path::new(name_or_path);
            if !p.exists() {
                let names: Vec<&str> = builtin::BUILTIN.iter().map(|(n, _)| *n).collect();
                return Err(Error::invalid(
                    "SCENARIO",
                    name_or_path,
                    format!(
                        "a built-in scenario ({}) or an existing TOML file",
                        names.join(", ")
                    ),
                ));
            }
            let t = std::fs::read_to_string(p).map_err(|e| Error::Io {
                path: p.to_path_buf(),
                source: e,
            })?;
            (t, Some(p.to_path_buf()), p.display().to_string())
        }
    };
    let file = PathBuf::from(&origin);
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| Error::Input {
        file: file.clone(),
        location: e
            .span()
            .map(|s| format!("line {}", line_of(&text, s.start)))
            .unwrap_or_default(),
        message: e.message().to_string(),
    })?;
    for o in overrides {
        apply_override(&mut table, o)?;
    }
    let scenario: Scenario =
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| Error::Input {
                file: file.clone(),
                location: if overrides.is_empty() {
                    "scenario".into()
                } else {
                    "scenario (after --set overrides)".into()
                },
                message: e.message().to_string(),
            })?;
    Ok(LoadedScenario {
        scenario,
        path,
        origin,
    })
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// Apply one `key=value` override to a TOML table.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<()> {
    let (key, value) = assignment.split_once('=').ok_or_else(|| {
        Error::invalid(
            "--set",
            assignment,
            "KEY=VALUE, e.g. mechanics=rigid or injection.rate_m3_per_s=1e-7",
        )
    })?;
    let key = key.trim();
    let value = value.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(Error::invalid(
            "--set",
            assignment,
            "a non-empty dotted key before '='",
        ));
    }
    // A value in TOML syntax (number, bool, array, quoted string, inline table); otherwise a bare string.
    let parsed: toml::Value = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for part in &parts[..parts.len() - 1] {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry.as_table_mut().ok_or_else(|| {
            Error::invalid(
                "--set",
                assignment,
                format!("'{part}' to be a table in the scenario"),
            )
        })?;
    }
    cur.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}
