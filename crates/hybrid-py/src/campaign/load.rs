//! Building a `Campaign` from what a user passes: a path, a bundled campaign name, TOML
//! text, a dict or a `Campaign`, with the seed count replaced or not.

use super::Campaign;
use crate::ScenarioError;
use crate::convert::{type_name, whole};
use crate::sim::{scenario_error, toml_value};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use quad_sim::experiment::campaign as qc;
use std::path::{Path, PathBuf};
use std::sync::Arc;

impl Campaign {
    pub(super) fn wrap(inner: qc::Campaign, source: String) -> Self {
        let toml = inner.to_toml();
        Self {
            inner: Arc::new(inner),
            source,
            toml: toml.into(),
        }
    }

    pub(super) fn from_text(
        text: &str,
        file: String,
        dir: Option<PathBuf>,
        source: String,
        seeds: Option<u64>,
    ) -> PyResult<Self> {
        let inner =
            qc::Campaign::from_toml_named(text, &file, dir.as_deref()).map_err(scenario_error)?;
        Self::wrap(inner, source).with_seed_count(seeds)
    }

    pub(super) fn load_path(path: &Path, source: String, seeds: Option<u64>) -> PyResult<Self> {
        let inner = qc::Campaign::load(path).map_err(scenario_error)?;
        Self::wrap(inner, source).with_seed_count(seeds)
    }

    /// The same campaign with `seeds` seeds per group (validated again, as the file would
    /// be).
    pub(super) fn with_seed_count(self, seeds: Option<u64>) -> PyResult<Self> {
        let Some(seeds) = seeds else {
            return Ok(self);
        };
        if seeds == self.inner.seeds() {
            return Ok(self);
        }
        let inner = self.inner.with_seeds(seeds).map_err(scenario_error)?;
        Ok(Self::wrap(inner, self.source))
    }

    /// A campaign rebuilt from `to_toml()` text (shards, pickles).
    pub(crate) fn from_self_contained(text: &str, source: &str) -> PyResult<Self> {
        let inner = qc::Campaign::from_toml_named(text, source, None).map_err(scenario_error)?;
        Ok(Self::wrap(inner, source.to_string()))
    }

    /// Anything a user may pass as a campaign.
    pub(crate) fn from_any(obj: &Bound<'_, PyAny>, seeds: Option<u64>) -> PyResult<Self> {
        if let Ok(c) = obj.extract::<Campaign>() {
            return c.with_seed_count(seeds);
        }
        if let Ok(d) = obj.cast::<PyDict>() {
            return Self::from_mapping(d, seeds);
        }
        if obj.is_instance_of::<PyString>() {
            let text: String = obj.extract()?;
            if text.contains('\n') || text.contains('=') {
                return Self::from_text(&text, "<string>".into(), None, "<string>".into(), seeds);
            }
            let (inner, source) = qc::Campaign::resolve(&text).map_err(scenario_error)?;
            return Self::wrap(inner, source).with_seed_count(seeds);
        }
        if let Ok(path) = obj.extract::<PathBuf>() {
            return Self::load_path(&path, path.display().to_string(), seeds);
        }
        Err(PyTypeError::new_err(format!(
            "campaign: expected a path, a bundled campaign name, a TOML string, a dict or a \
             Campaign, got {}",
            type_name(obj)
        )))
    }

    pub(super) fn from_mapping(d: &Bound<'_, PyDict>, seeds: Option<u64>) -> PyResult<Self> {
        let value = toml_value(d.as_any(), "")?;
        let text =
            toml::to_string(&value).map_err(|e| ScenarioError::new_err(format!("<dict>: {e}")))?;
        Self::from_text(&text, "<dict>".into(), None, "<dict>".into(), seeds)
    }

    pub(super) fn check_run(&self, run: &Bound<'_, PyAny>) -> PyResult<u64> {
        let id = whole(run, "run", 0)?;
        if id >= self.inner.len() {
            return Err(PyValueError::new_err(format!(
                "run: no run {id} (the campaign has {} runs, 0 to {})",
                self.inner.len(),
                self.inner.len() - 1
            )));
        }
        Ok(id)
    }
}
