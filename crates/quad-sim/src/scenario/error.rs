//! What can be wrong with a scenario file, and the TOML parse that names the key path and
//! the line of every problem.

use super::ScenarioFile;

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
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.message().trim().to_string();
        let at = inner
            .span()
            .map(|s| format!(" ({})", line_column(text, s.start)))
            .unwrap_or_default();
        if path.is_empty() || path == "." {
            format!("{msg}{at}")
        } else {
            format!("{path}: {msg}{at}")
        }
    })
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
