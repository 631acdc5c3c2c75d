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
    // Deserialize from text (the original file, or the table after overrides written back
    // as TOML) so that an error carries a position, from which the key is recovered.
    let (doc, after) = if overrides.is_empty() {
        (text.clone(), "")
    } else {
        let t = toml::to_string(&table).map_err(|e| Error::Input {
            file: file.clone(),
            location: "scenario (after --set overrides)".into(),
            message: e.to_string(),
        })?;
        (t, " (after --set overrides)")
    };
    let scenario: Scenario = toml::from_str(&doc).map_err(|e: toml::de::Error| {
        let location = match e.span() {
            Some(span) => {
                let line = line_of(&doc, span.start);
                match key_at(&doc, span.start) {
                    Some(k) if after.is_empty() => format!("line {line}, key {k}"),
                    Some(k) => format!("key {k}{after}"),
                    None if after.is_empty() => format!("line {line}"),
                    None => format!("scenario{after}"),
                }
            }
            None => format!("scenario{after}"),
        };
        Error::Input {
            file: file.clone(),
            location,
            message: e.message().trim().to_string(),
        }
    })?;
    Ok(LoadedScenario {
        scenario,
        path,
        origin,
    })
}

/// Attach the scenario's origin (file path or built-in name) to an error about its values:
/// an invalid parameter or mesh problem becomes an [`Error::Input`] naming the file and the
/// key. Other errors are returned unchanged.
pub fn in_file(e: Error, origin: &str) -> Error {
    match e {
        Error::InvalidParameter {
            name,
            value,
            expected,
        } => Error::Input {
            file: PathBuf::from(origin),
            location: format!("key {name}"),
            message: format!("invalid value {value} (expected {expected})"),
        },
        Error::Mesh { message } => Error::Input {
            file: PathBuf::from(origin),
            location: "mesh".into(),
            message,
        },
        other => other,
    }
}

/// Dotted key of the `key = value` line holding byte `offset` of a TOML text: the nearest
/// `key =` at or above the offset, prefixed with the enclosing `[table]` header.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = char_boundary(text, offset);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let mut key = None;
    let mut table = String::new();
    // Walk lines from the offset's line upwards.
    let lines: Vec<&str> = text[..line_end].lines().collect();
    for l in lines.iter().rev() {
        let t = l.trim();
        if t.starts_with('[') {
            table = t
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            break;
        }
        if key.is_none() {
            if let Some((k, _)) = t.split_once('=') {
                let k = k.trim();
                if !k.is_empty() && !k.starts_with('#') && !k.contains(['"', '{', ',']) {
                    key = Some(k.to_string());
                }
            }
        }
    }
    match (key, table.is_empty()) {
        (Some(k), true) => Some(k),
        (Some(k), false) => Some(format!("{table}.{k}")),
        (None, false) => Some(table),
        (None, true) => None,
    }
}

/// The largest char boundary of `text` at or before byte `offset`.
fn char_boundary(text: &str, offset: usize) -> usize {
    let mut o = offset.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..char_boundary(text, offset)].matches('\n').count() + 1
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
