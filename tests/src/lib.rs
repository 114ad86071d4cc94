//! Helpers shared by the closed-loop tests in this crate's `tests/` folder (a virtual
//! workspace root cannot own test targets, so they live in this member crate).

#![allow(clippy::unwrap_used, clippy::panic)] // test helpers: a failure is a failed test

use quad_sim::{RunResult, Scenario};
use std::path::PathBuf;

/// The bundled scenario `scenarios/{name}.toml`, loaded and validated.
pub fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(format!("{name}.toml"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The run of the controller labelled `label`.
pub fn by_label<'a>(runs: &'a [RunResult], label: &str) -> &'a RunResult {
    runs.iter()
        .find(|r| r.label == label)
        .unwrap_or_else(|| panic!("no run labelled {label}"))
}

/// The median of `xs`.
pub fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

/// Euclidean distance between two recorded 3-vectors.
pub fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

pub mod synthetic_ulog;
