//! What can be wrong with a scenario file, and the TOML parse that names the key path and
//! the line of every problem.

use super::ScenarioFile;
use crate::fields::KEY_MARK;

// ------------------------------------------------------------------ errors

/// A scenario that cannot be used: where (file, field) and why.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Neither a file nor a bundled scenario.
    #[error("{name}: {reason}")]
    NotFound {
        /// What the user gave.
        name: String,
        /// Why it was not found.
        reason: String,
    },
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not valid TOML, or a key unknown, missing or of the wrong type.
    #[error("{file}: {message}")]
    Parse {
        /// The file (or `<string>`).
        file: String,
        /// What the parser says, with the key path.
        message: String,
    },
    /// A value out of range, inconsistent or unusable.
    #[error("{file}: {field}: {reason}")]
    Invalid {
        /// The file (or `<string>`).
        file: String,
        /// The key path, e.g. `controllers[1].delta`.
        field: String,
        /// Why.
        reason: String,
    },
}

pub(super) fn parse_file(text: &str) -> Result<ScenarioFile, String> {
    parse_toml(text)
}

/// Deserialize TOML text into a file model; the error is one line with the key path and
/// `line L, column C`.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    let de = toml::Deserializer::parse(text).map_err(|e| {
        // One line: "line L, column C: reason" (the parser's own text spans several).
        let at = e
            .span()
            .map(|s| format!(" at {}", line_column(text, s.start)))
            .unwrap_or_default();
        format!("TOML syntax error{at}: {}", e.message().trim())
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let mut path = e.path().to_string();
        let inner = e.into_inner();
        let mut msg = inner.message().trim().to_string();
        let mut span = inner.span();
        // An error raised inside a controller entry names its key: join it to the path and
        // point at the key where it is written.
        if let Some((key, reason)) = msg
            .strip_prefix(KEY_MARK)
            .and_then(|rest| rest.split_once(KEY_MARK))
        {
            path = if key.is_empty() {
                path
            } else {
                format!("{path}.{key}")
            };
            span = key_span(text, &path).or(span);
            msg = reason.trim().to_string();
        }
        let at = span
            .map(|s| format!(" ({})", line_column(text, s.start)))
            .unwrap_or_default();
        if path.is_empty() || path == "." {
            format!("{msg}{at}")
        } else {
            format!("{path}: {msg}{at}")
        }
    })
}

/// Where the key at `path` (`controllers[0].kp[1]`) is written in `text`: the span of its
/// deepest table key found.
fn key_span(text: &str, path: &str) -> Option<std::ops::Range<usize>> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut table = root.get_ref();
    let mut found = None;
    for part in path.split('.') {
        let (name, indices) = part.split_once('[').unwrap_or((part, ""));
        let (key, mut value) = table.iter().find(|(k, _)| k.get_ref() == name)?;
        found = Some(key.span());
        for index in indices.split('[').filter(|i| !i.is_empty()) {
            let i: usize = index.trim_end_matches(']').parse().ok()?;
            value = value.get_ref().as_array()?.get(i)?;
        }
        match value.get_ref().as_table() {
            Some(t) => table = t,
            None => break,
        }
    }
    found
}

/// `"line L, column C"` of byte offset `at` (both 1-based, columns in characters).
fn line_column(text: &str, at: usize) -> String {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!("line {line}, column {column}")
}
