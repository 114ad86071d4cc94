//! The file-field vocabulary every layer shares: [`MatrixSpec`] (a 3x3 matrix as written),
//! a [`Problem`] at a field (a key path such as `controllers[1].delta`) and the field checks
//! that produce one.

use hybrid_core::nalgebra::{Matrix3, Vector3};
use hybrid_core::{ConfigError, ConfigProblem};
use std::fmt;

use serde::{Deserialize, Serialize};

/// A 3x3 matrix as a scalar (times I), a diagonal, or rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MatrixSpec {
    /// `s I`.
    Scalar(f64),
    /// `diag(d)`.
    Diagonal([f64; 3]),
    /// Row by row.
    Rows([[f64; 3]; 3]),
}

impl MatrixSpec {
    /// As a matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        match self {
            Self::Scalar(s) => Matrix3::identity() * *s,
            Self::Diagonal(d) => Matrix3::from_diagonal(&Vector3::from(*d)),
            Self::Rows(r) => Matrix3::from_fn(|i, j| r[i][j]),
        }
    }
}

/// A problem at a field: the key path (`controllers[1].delta`, or a bare key such as `kp[2]`
/// inside one entry) and what is wrong with its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct Problem {
    /// The key path.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

/// A problem at `field`.
pub fn problem(field: impl Into<String>, reason: impl fmt::Display) -> Problem {
    Problem {
        field: field.into(),
        reason: reason.to_string(),
    }
}

/// How a core config's fields map to file keys (a law's, a filter's): `(core field, key, matrix)`; a matrix
/// key names its component `[row][column]`.
pub type CoreFields = [(&'static str, &'static str, bool)];

/// A core [`ConfigError`] as a problem at the key it came from, with the component, the
/// reason, the value and the core's own field name.
pub fn core_error(e: ConfigError, fields: &CoreFields) -> Problem {
    let (key, matrix) = fields
        .iter()
        .find(|(core, _, _)| *core == e.field)
        .map_or((e.field, false), |(_, key, matrix)| (*key, *matrix));
    let axis = match e.axis {
        Some(a) if matrix => format!("[{}][{}]", a / 3, a % 3),
        Some(a) => format!("[{a}]"),
        None => String::new(),
    };
    let got = if matches!(e.problem, ConfigProblem::NotSymmetricPositiveDefinite) {
        format!("smallest eigenvalue {}", e.value)
    } else {
        format!("got {}", e.value)
    };
    problem(
        format!("{key}{axis}"),
        format!("{} ({got}; `{}` in the core config)", e.problem, e.field),
    )
}

/// A core [`ConfigError`] of a config that is one file table: the problem at `prefix` (and
/// the component), in [`core_error`]'s words.
pub(crate) fn from_config(prefix: &str, e: ConfigError) -> Problem {
    let p = core_error(e, &[]);
    let axis = p.field.strip_prefix(e.field).unwrap_or_default();
    problem(format!("{prefix}{axis}"), p.reason)
}

/// Longest name that names a file or directory (`NAME.mcap` stays within the 255 bytes
/// file systems allow).
pub const MAX_NAME_LEN: usize = 200;

/// A name that becomes a path component (a scenario's default log `runs/NAME.mcap`, a
/// campaign's results directory): 1 to [`MAX_NAME_LEN`] letters, digits, `_`, `-` or `.`,
/// not starting with `.`. So no name from a file can climb out of its output directory
/// (`../`), be absolute, hide, or hold a NUL. `what` says what it names.
pub(crate) fn path_name(field: &str, name: &str, what: &str) -> Result<(), Problem> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        return Ok(());
    }
    let shown: String = name.chars().take(60).collect();
    let more = if name.chars().count() > 60 { "..." } else { "" };
    Err(problem(
        field,
        format!(
            "must be 1 to {MAX_NAME_LEN} letters, digits, `_`, `-` or `.`, not starting with `.` \
             (it names {what}; got {shown:?}{more}, {} characters)",
            name.chars().count()
        ),
    ))
}

pub(crate) fn finite(field: &str, x: f64) -> Result<f64, Problem> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(problem(field, format!("must be finite (got {x})")))
    }
}

pub(crate) fn positive(field: &str, x: f64) -> Result<f64, Problem> {
    finite(field, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(problem(field, format!("must be > 0 (got {x})")))
    }
}

pub(crate) fn non_negative(field: &str, x: f64) -> Result<f64, Problem> {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(problem(field, format!("must be >= 0 (got {x})")))
    }
}

pub(crate) fn vector3(field: &str, v: [f64; 3]) -> Result<Vector3<f64>, Problem> {
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    Ok(Vector3::from(v))
}

pub(crate) fn spd(field: &str, m: &MatrixSpec) -> Result<Matrix3<f64>, Problem> {
    let mat = m.matrix();
    if let Some((i, j)) = (0..9)
        .map(|k| (k / 3, k % 3))
        .find(|&ij| !mat[ij].is_finite())
    {
        return Err(problem(
            format!("{field}[{i}][{j}]"),
            format!("must be finite (got {})", mat[(i, j)]),
        ));
    }
    if !hybrid_core::mayhew::is_symmetric_positive_definite(&mat) {
        return Err(problem(
            field,
            format!("must be symmetric positive-definite (got {mat:?})"),
        ));
    }
    Ok(mat)
}

/// A diagonal matrix's diagonal (its signs are the core config's to check, with the core's
/// field names).
pub(crate) fn diagonal(field: &str, m: &MatrixSpec) -> Result<Vector3<f64>, Problem> {
    let mat = m.matrix();
    let d = mat.diagonal();
    if (mat - Matrix3::from_diagonal(&d)).amax() != 0.0 {
        return Err(problem(
            field,
            "must be diagonal (a scalar or three numbers)",
        ));
    }
    Ok(d)
}

// ------------------------------------------------------------------ tagged file entries

/// The separator that marks an error raised inside a tagged entry (a controller, the
/// plant) with the key it concerns: the message is `MARK key MARK reason`, and the scenario
/// parser joins `key` to the entry's path and finds its line (`crate::scenario`'s
/// `parse_toml`).
pub(crate) const KEY_MARK: char = '\u{1f}';

/// An error about `key` (a path inside the entry, such as `kp[1]`).
pub(crate) fn keyed_error<E: serde::de::Error>(key: &str, reason: impl fmt::Display) -> E {
    E::custom(format!("{KEY_MARK}{key}{KEY_MARK}{reason}"))
}

/// The error for a key no variant of the entry has: serde's wording, listing `expected`
/// (the variant's keys, its tags first).
pub(crate) fn unknown_key<E: serde::de::Error>(key: &str, expected: &'static [&'static str]) -> E {
    let serde_says = <serde::de::value::Error as serde::de::Error>::unknown_field(key, expected);
    keyed_error(key, serde_says)
}

/// Read the rest of an entry (its keys already checked) as `T`; an error names the key.
pub(crate) fn read_keys<T: serde::de::DeserializeOwned, E: serde::de::Error>(
    entry: toml::Table,
) -> Result<T, E> {
    serde_path_to_error::deserialize(toml::Value::Table(entry)).map_err(|e| {
        let key = e.path().to_string();
        keyed_error(&key, e.into_inner().message().trim())
    })
}

/// One variant of a tagged entry (a law, a plant, a noise kind): its keys, and why a key of
/// another variant is refused on it.
pub(crate) trait EntryVariant: Copy + 'static {
    /// Every variant.
    fn all() -> &'static [Self];
    /// This variant's keys, its tags first.
    fn keys(&self) -> &'static [&'static str];
    /// Why `key`, a key of other variants, is refused on this one.
    fn refusal(&self, key: &str) -> String;
}

/// The tag `tag` of an entry, read as `T`; an error names it.
pub(crate) fn read_tag<T: serde::de::DeserializeOwned, E: serde::de::Error>(
    entry: &toml::Table,
    tag: &'static str,
) -> Result<T, E> {
    let value = entry
        .get(tag)
        .cloned()
        .ok_or_else(|| E::missing_field(tag))?;
    T::deserialize(value).map_err(|e| keyed_error(tag, e))
}

/// Every key of `entry` is one of `variant`'s: a key of another variant is refused with the
/// variant's reason, any other with serde's unknown-field wording listing the variant's keys.
pub(crate) fn check_keys<V: EntryVariant, E: serde::de::Error>(
    entry: &toml::Table,
    variant: V,
) -> Result<(), E> {
    let own = variant.keys();
    match entry.keys().find(|key| !own.contains(&key.as_str())) {
        None => Ok(()),
        Some(key) if V::all().iter().any(|v| v.keys().contains(&key.as_str())) => {
            Err(keyed_error(key, variant.refusal(key)))
        }
        Some(key) => Err(unknown_key(key, own)),
    }
}
