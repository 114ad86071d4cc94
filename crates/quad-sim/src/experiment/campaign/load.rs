//! Loading and validating a campaign: the scenario and its overrides, the checks of the
//! file's own fields, then the sweeps expanded into groups ([`super::sweeps`]).

use super::file::{CampaignFile, ScenarioRef, SuccessSpec};
use super::margins::MarginFamily;
use super::sweeps::Sweeps;
use super::{Campaign, MAX_RUNS, Problem, SuccessCriterion, problem};
use crate::experiment::bundled;
use crate::scenario::{Scenario, ScenarioError};
use std::path::Path;

pub(super) fn invalid(file: &str) -> impl Fn(Problem) -> ScenarioError + '_ {
    move |p| ScenarioError::Invalid {
        file: file.to_string(),
        field: p.field,
        reason: p.reason,
    }
}

/// Flatten a table of overrides into `(dotted path, value)` leaves; with `whole_tagged`, a
/// table with a `kind` (a tagged entry, whose keys depend on its kind) is one leaf that
/// replaces the table there whole.
pub(super) fn leaves(
    prefix: &str,
    table: &toml::Table,
    whole_tagged: bool,
    out: &mut Vec<(String, toml::Value)>,
) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) if !(whole_tagged && t.contains_key("kind")) => {
                leaves(&path, t, whole_tagged, out)
            }
            other => out.push((path, other.clone())),
        }
    }
}

impl Campaign {
    /// Load a campaign file; a named scenario is looked up beside it, then among the
    /// bundled ones.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_named(&text, &file, path.parent())
    }

    /// Parse and validate campaign TOML, naming it `file` in errors; a named scenario is
    /// looked up in `dir` (if given), then among the bundled ones.
    pub fn from_toml_named(
        text: &str,
        file: &str,
        dir: Option<&Path>,
    ) -> Result<Self, ScenarioError> {
        let model: CampaignFile =
            crate::scenario::parse_toml(text).map_err(|message| ScenarioError::Parse {
                file: file.to_string(),
                message,
            })?;
        Self::from_model(model, file, dir)
    }

    /// Validate a parsed campaign file.
    pub fn from_model(
        model: CampaignFile,
        file: &str,
        dir: Option<&Path>,
    ) -> Result<Self, ScenarioError> {
        let (scenario, scenario_source) = resolve_scenario(&model.scenario, file, dir)?;
        let base = apply_overrides(scenario, &model.overrides, file)?;
        Self::build(model, base, scenario_source, file).map_err(invalid(file))
    }

    /// Validate `model` on its scenario `base` (overrides applied): the file's own fields,
    /// then the sweeps expanded into settings and groups (each group's scenario checked
    /// once), then the run count; the checks in this order, the first failing one reported.
    pub(super) fn build(
        model: CampaignFile,
        base: Scenario,
        scenario_source: String,
        file: &str,
    ) -> Result<Self, Problem> {
        check_name(&model.name)?;
        check_seeds(model.seeds, model.first_seed)?;
        let controllers = selected_controllers(model.controllers.as_deref(), &base)?;
        let success = success_criterion(&model.success, &base)?;
        let (sweeps, attitude) = Sweeps::from_file(&model, &base, &controllers)?;
        let groups = sweeps.groups(&base, &controllers)?;
        check_run_count(groups.len(), model.seeds)?;
        let text = self_contained_text(&model, &base)?;
        let margins = MarginFamily::all_of(&model.margins, &groups)?;
        Ok(Self {
            file: model,
            base,
            scenario_source,
            groups,
            swept: sweeps.swept(),
            success,
            margins,
            origin: file.to_string(),
            attitude,
            text,
        })
    }
}

/// The campaign's scenario and where it came from (`the/path.toml`, `bundled:NAME` or
/// `inline`): a named one is looked up in `dir`, then among the bundled ones.
fn resolve_scenario(
    scenario: &ScenarioRef,
    file: &str,
    dir: Option<&Path>,
) -> Result<(Scenario, String), ScenarioError> {
    match scenario {
        ScenarioRef::Inline(s) => Ok((
            Scenario::from_file_model((**s).clone()).map_err(|e| in_campaign(file, e))?,
            "inline".to_string(),
        )),
        ScenarioRef::Named(name) => {
            let local = dir.map(|d| d.join(name)).filter(|p| p.is_file());
            if let Some(p) = local {
                Ok((Scenario::load(&p)?, p.display().to_string()))
            } else if let Some(found) = bundled::scenario(name) {
                found
            } else {
                Err(invalid(file)(problem(
                    "scenario",
                    format!(
                        "`{name}`: no such file{} and no bundled scenario of that name",
                        dir.map(|d| match d.as_os_str().is_empty() {
                            true => " in the current directory".to_string(),
                            false => format!(" in {}", d.display()),
                        })
                        .unwrap_or_default()
                    ),
                )))
            }
        }
    }
}

/// The scenario with the campaign's `[overrides]` applied (errors name `overrides.PATH`).
fn apply_overrides(
    scenario: Scenario,
    overrides: &toml::Table,
    file: &str,
) -> Result<Scenario, ScenarioError> {
    let mut pairs = Vec::new();
    leaves("", overrides, false, &mut pairs);
    if pairs.is_empty() {
        return Ok(scenario);
    }
    scenario
        .with_overrides(
            pairs.iter().map(|(k, v)| (k.as_str(), v.clone())),
            &format!("{file}: overrides"),
        )
        .map_err(|e| match e {
            ScenarioError::Invalid { field, reason, .. } => {
                invalid(file)(problem(format!("overrides.{field}"), reason))
            }
            other => other,
        })
}

/// The name names the results directory.
fn check_name(name: &str) -> Result<(), Problem> {
    crate::fields::path_name("name", name, "the results directory")
        .map_err(|p| problem(p.field, p.reason))
}

/// 1 to 10 000 000 seeds, the last one within 64 bits.
fn check_seeds(seeds: u64, first_seed: u64) -> Result<(), Problem> {
    if seeds == 0 {
        return Err(problem("seeds", "must be >= 1"));
    }
    if seeds > 10_000_000 {
        return Err(problem("seeds", "must be <= 10000000"));
    }
    if first_seed.checked_add(seeds - 1).is_none() {
        return Err(problem(
            "first_seed",
            "the last seed, first_seed + seeds - 1, does not fit in 64 bits",
        ));
    }
    Ok(())
}

/// The indices of the controllers `listed` (all of the scenario's when `None`), each
/// listed once.
fn selected_controllers(listed: Option<&[String]>, base: &Scenario) -> Result<Vec<usize>, Problem> {
    if listed.is_some_and(<[String]>::is_empty) {
        return Err(problem(
            "controllers",
            "must not be empty (leave it out to run every controller)",
        ));
    }
    let listed = listed.unwrap_or(&[]);
    for (i, name) in listed.iter().enumerate() {
        if listed[..i].contains(name) {
            return Err(problem(
                format!("controllers[{i}]"),
                format!("`{name}` is listed twice"),
            ));
        }
    }
    crate::sim::engine::select_controllers(base, listed).map_err(|e| problem("controllers", e))
}

/// `[success]` with its defaults: the 10 deg band (or 5) from the end of the scenario (or
/// `by_s`, within it).
fn success_criterion(spec: &SuccessSpec, base: &Scenario) -> Result<SuccessCriterion, Problem> {
    let duration = base.timing.time(base.timing.steps);
    let within = spec.within_deg.unwrap_or(10.0);
    if within != 5.0 && within != 10.0 {
        return Err(problem(
            "success.within_deg",
            format!("must be 5 or 10 (the bands the metrics keep; got {within})"),
        ));
    }
    let by_s = spec.by_s.unwrap_or(duration);
    if !(0.0..=duration).contains(&by_s) {
        return Err(problem(
            "success.by_s",
            format!("must be in [0, duration_s = {duration}] (got {by_s})"),
        ));
    }
    let position_within_m = match spec.position_within_m {
        None => None,
        Some(_) if !crate::sim::engine::has_vehicle_rows(base) => {
            return Err(problem(
                "success.position_within_m",
                "only for a quadrotor following a [trajectory] (the only runs with a position)",
            ));
        }
        Some(x) if x.is_finite() && x > 0.0 => Some(x),
        Some(x) => {
            return Err(problem(
                "success.position_within_m",
                format!("must be > 0 (got {x})"),
            ));
        }
    };
    Ok(SuccessCriterion {
        within_deg: within,
        by_s,
        position_within_m,
    })
}

/// At most [`MAX_RUNS`] runs: groups times seeds.
fn check_run_count(groups: usize, seeds: u64) -> Result<(), Problem> {
    let runs = (groups as u64).saturating_mul(seeds);
    if runs > MAX_RUNS {
        return Err(problem(
            "seeds",
            format!(
                "{groups} groups x {seeds} seeds = {runs} runs: at most {MAX_RUNS} per campaign \
                 (their rows are kept in memory, about 0.5 kB each); split it with first_seed",
            ),
        ));
    }
    Ok(())
}

/// The campaign as a self-contained file ([`Campaign::to_toml`]): the scenario inline,
/// overrides applied.
fn self_contained_text(model: &CampaignFile, base: &Scenario) -> Result<String, Problem> {
    let mut inline = model.clone();
    inline.scenario = ScenarioRef::Inline(Box::new(base.file.clone()));
    inline.overrides = toml::Table::new();
    toml::to_string(&inline)
        .map_err(|e| problem("scenario", format!("cannot be written back as TOML: {e}")))
}

/// A scenario error inside an inline `[scenario]`: its field under `scenario.`.
fn in_campaign(file: &str, e: ScenarioError) -> ScenarioError {
    match e {
        ScenarioError::Invalid { field, reason, .. } => ScenarioError::Invalid {
            file: file.to_string(),
            field: format!("scenario.{field}"),
            reason,
        },
        other => other,
    }
}
