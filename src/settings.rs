//! Typed settings from TOML tables, with errors that name the offending key.
//!
//! Environments and planners own their settings structs (`deny_unknown_fields`); this module
//! turns a manifest table into one of them and reports what went wrong as a key path and a
//! reason. The manifest loader adds the file name and the line.

use serde::de::DeserializeOwned;
use std::fmt;

/// A setting that could not be accepted: which key (dotted path inside its table) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct SettingError {
    /// Dotted path of the offending key, `""` when the table as a whole is at fault.
    pub key: String,
    pub message: String,
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "key `{}`: {}", self.key, self.message)
        }
    }
}

impl SettingError {
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { key: key.into(), message: readable(&message.into()) }
    }

    pub fn unknown_variant(key: &str, value: &str, expected: &[&str]) -> Self {
        Self::new(key, format!("unknown value \"{value}\", expected one of {}", quoted_list(expected)))
    }
}

/// A deserializer's message in a manifest writer's words: Rust's type names become what to write
/// (`expected usize` → `expected a whole number ≥ 0`), and an unknown field gets the nearest
/// accepted one as "did you mean" when it is a likely misspelling.
pub fn readable(message: &str) -> String {
    let mut out = message.to_string();
    for (rust, words) in [
        ("usize", "a whole number ≥ 0"),
        ("u64", "a whole number ≥ 0"),
        ("u32", "a whole number ≥ 0"),
        ("u16", "a whole number ≥ 0"),
        ("u8", "a whole number ≥ 0"),
        ("i64", "a whole number"),
        ("i32", "a whole number"),
        ("f64", "a number"),
        ("f32", "a number"),
    ] {
        for lead in ["expected ", "expected an ", "expected a "] {
            out = out.replace(&format!("{lead}{rust}"), &format!("expected {words}"));
        }
    }
    if let Some(field) = unknown_field_name(&out) {
        let accepted: Vec<&str> = out.split('`').skip(3).step_by(2).collect();
        if let Some(nearest) = accepted.iter().map(|a| (edit_distance(&field, a), *a)).filter(|(d, a)| *d <= (a.len() / 3).max(1)).min() {
            out.push_str(&format!("; did you mean `{}`?", nearest.1));
        }
    }
    out
}

/// Levenshtein distance over characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1).min(row[j] + 1).min(diagonal + usize::from(ca != *cb));
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// `"a", "b", "c"` — for messages that list what would have been accepted.
pub fn quoted_list(items: &[&str]) -> String {
    items.iter().map(|s| format!("\"{s}\"")).collect::<Vec<_>>().join(", ")
}

/// Deserialize `table` into `T`, reporting the path of the first key that fails.
pub fn deserialize_table<T: DeserializeOwned>(table: toml::Table) -> Result<T, SettingError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|err| {
        let path = key_path(&err.path().to_string());
        let message = err.into_inner().message().to_string();
        // serde names an unknown field in the message, not always in the path.
        let key = match unknown_field_name(&message) {
            Some(field) if path.is_empty() => field,
            _ => path,
        };
        SettingError::new(key, message)
    })
}

/// A serde_path_to_error path as the manifest's dotted key (`.` for the root becomes `""`;
/// toml's private wrapper of spanned values is not a key anyone wrote).
pub fn key_path(path: &str) -> String {
    let parts: Vec<&str> = path.split('.').filter(|p| !p.is_empty() && !p.starts_with("$__")).collect();
    parts.join(".")
}

fn unknown_field_name(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    Some(rest[..rest.find('`')?].to_string())
}

/// `key` must be at least `min`.
pub fn at_least(key: &str, value: usize, min: usize) -> Result<(), SettingError> {
    if value < min {
        return Err(SettingError::new(key, format!("= {value} must be at least {min}")));
    }
    Ok(())
}

/// The label suffix of a sweep variant, `__<key>-<value>` (the value's characters outside
/// `[A-Za-z0-9._-]` as `_`): what the runner appends to a planner's label, and how the report
/// finds a variant's trials.
pub fn sweep_suffix(key: &str, value: &toml::Value) -> String {
    let text = match value {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    let safe: String = text.chars().map(|c| if c.is_ascii_alphanumeric() || matches!(c, '-' | '.' | '_') { c } else { '_' }).collect();
    format!("__{key}-{safe}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_what_to_write_and_suggest_the_nearest_key() {
        assert_eq!(readable("invalid type: string \"a\", expected usize"), "invalid type: string \"a\", expected a whole number ≥ 0");
        assert_eq!(readable("invalid type: string \"x\", expected f64"), "invalid type: string \"x\", expected a number");
        let unknown = readable("unknown field `horizn`, expected one of `horizon`, `iterations`, `candidates`");
        assert!(unknown.ends_with("; did you mean `horizon`?"), "{unknown}");
        let far = readable("unknown field `zzz`, expected one of `horizon`, `iterations`");
        assert!(!far.contains("did you mean"), "{far}");
        let two = readable("unknown field `lamda`, expected `lambda` or `estimator`");
        assert!(two.ends_with("did you mean `lambda`?"), "{two}");
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
