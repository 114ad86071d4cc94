//! Loading and validating a campaign: the scenario, the overrides, the checks, the sweeps
//! expanded into groups.

use super::draws::AttitudeDraw;
use super::file::{CampaignFile, InitialAttitudeKind, OneOrMany, ScenarioRef};
use super::sweeps::{Axes, Group, Setting, noise_spec};
use super::{Campaign, MAX_GROUPS, MAX_RUNS, Problem, SuccessCriterion, problem};
use crate::experiment::bundled;
use crate::model::sensors::AttitudeNoise;
use crate::scenario::{AttitudeNoiseKind, Scenario, ScenarioError};
use std::path::Path;

pub(super) fn invalid(file: &str) -> impl Fn(Problem) -> ScenarioError + '_ {
    move |p| ScenarioError::Invalid {
        file: file.to_string(),
        field: p.field,
        reason: p.reason,
    }
}

/// Flatten a table of overrides into `(dotted path, value)` leaves.
fn leaves(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => leaves(&path, t, out),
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
        let err = invalid(file);
        let (scenario, scenario_source) = match &model.scenario {
            ScenarioRef::Inline(s) => (
                Scenario::from_file_model((**s).clone()).map_err(|e| in_campaign(file, e))?,
                "inline".to_string(),
            ),
            ScenarioRef::Named(name) => {
                let local = dir.map(|d| d.join(name)).filter(|p| p.is_file());
                if let Some(p) = local {
                    (Scenario::load(&p)?, p.display().to_string())
                } else if let Some(found) = bundled::scenario(name) {
                    found?
                } else {
                    return Err(err(problem(
                        "scenario",
                        format!(
                            "`{name}`: no such file{} and no bundled scenario of that name",
                            dir.map(|d| format!(" in {}", d.display()))
                                .unwrap_or_default()
                        ),
                    )));
                }
            }
        };
        let mut pairs = Vec::new();
        leaves("", &model.overrides, &mut pairs);
        let base = if pairs.is_empty() {
            scenario
        } else {
            scenario
                .with_overrides(
                    pairs.iter().map(|(k, v)| (k.as_str(), v.clone())),
                    &format!("{file}: overrides"),
                )
                .map_err(|e| match e {
                    ScenarioError::Invalid { field, reason, .. } => {
                        err(problem(format!("overrides.{field}"), reason))
                    }
                    other => other,
                })?
        };
        Self::build(model, base, scenario_source, file).map_err(err)
    }

    pub(super) fn build(
        model: CampaignFile,
        base: Scenario,
        scenario_source: String,
        file: &str,
    ) -> Result<Self, Problem> {
        let name_ok = !model.name.is_empty()
            && !model.name.starts_with('.')
            && model
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if !name_ok {
            return Err(problem(
                "name",
                format!(
                    "must be letters, digits, `_`, `-` or `.`, not starting with `.` (it names \
                     the results directory; got {:?})",
                    model.name
                ),
            ));
        }
        if model.seeds == 0 {
            return Err(problem("seeds", "must be >= 1"));
        }
        if model.seeds > 10_000_000 {
            return Err(problem("seeds", "must be <= 10000000"));
        }
        if model.first_seed.checked_add(model.seeds - 1).is_none() {
            return Err(problem(
                "first_seed",
                "the last seed, first_seed + seeds - 1, does not fit in 64 bits",
            ));
        }
        let listed: &[String] = model.controllers.as_deref().unwrap_or(&[]);
        if model.controllers.as_ref().is_some_and(Vec::is_empty) {
            return Err(problem(
                "controllers",
                "must not be empty (leave it out to run every controller)",
            ));
        }
        for (i, name) in listed.iter().enumerate() {
            if listed[..i].contains(name) {
                return Err(problem(
                    format!("controllers[{i}]"),
                    format!("`{name}` is listed twice"),
                ));
            }
        }
        let controllers = crate::sim::engine::select_controllers(&base, listed).map_err(|e| {
            problem(
                "controllers",
                e.replace("--controller ", "")
                    .replace(&format!("{}: ", base.file.name), ""),
            )
        })?;
        let duration = base.timing.time(base.timing.steps);
        let within = model.success.within_deg.unwrap_or(10.0);
        if within != 5.0 && within != 10.0 {
            return Err(problem(
                "success.within_deg",
                format!("must be 5 or 10 (the bands the metrics keep; got {within})"),
            ));
        }
        let by_s = model.success.by_s.unwrap_or(duration);
        if !(0.0..=duration).contains(&by_s) {
            return Err(problem(
                "success.by_s",
                format!("must be in [0, duration_s = {duration}] (got {by_s})"),
            ));
        }
        let success = SuccessCriterion {
            within_deg: within,
            by_s,
        };

        // The sweeps.
        let base_noise = base.file.noise.attitude;
        let kinds: Vec<AttitudeNoiseKind> = match model.noise.as_ref().and_then(|n| n.kind.clone())
        {
            Some(OneOrMany::One(k)) => vec![k],
            Some(OneOrMany::Many(v)) if v.is_empty() => {
                return Err(problem("noise.kind", "must not be empty"));
            }
            Some(OneOrMany::Many(v)) => v,
            None => vec![base_noise.map_or(AttitudeNoiseKind::None, |a| a.kind)],
        };
        let levels: Vec<Option<f64>> = match model.noise.as_ref().and_then(|n| n.level.as_ref()) {
            Some(v) => {
                let v = v.values("noise.level")?;
                for (i, x) in v.iter().enumerate() {
                    if *x < 0.0 {
                        return Err(problem(
                            format!("noise.level[{i}]"),
                            format!("must be >= 0 (got {x})"),
                        ));
                    }
                }
                v.into_iter().map(Some).collect()
            }
            None => vec![None],
        };
        if levels.iter().any(|l| l.is_some_and(|x| x > 1.0))
            && kinds.contains(&AttitudeNoiseKind::Adversarial)
        {
            return Err(problem("noise.level", "an adversarial alpha must be <= 1"));
        }
        let deltas: Vec<Option<f64>> = match &model.delta {
            Some(v) => {
                let v = v.values("delta")?;
                for (i, x) in v.iter().enumerate() {
                    if *x < 0.0 {
                        return Err(problem(
                            format!("delta[{i}]"),
                            format!("must be >= 0 (got {x})"),
                        ));
                    }
                }
                if !controllers
                    .iter()
                    .any(|&c| base.controllers[c].kind.has_delta())
                {
                    return Err(problem(
                        "delta",
                        "none of the campaign's controllers has a delta",
                    ));
                }
                v.into_iter().map(Some).collect()
            }
            None => vec![None],
        };
        let (attitude, yaws) = match &model.initial_attitude {
            None => (AttitudeDraw::Scenario, vec![None]),
            Some(a) => {
                let only = |present: bool, key: &str| {
                    if present {
                        Err(problem(
                            format!("initial_attitude.{key}"),
                            "not a parameter of this kind",
                        ))
                    } else {
                        Ok(())
                    }
                };
                match a.kind {
                    InitialAttitudeKind::Uniform => {
                        only(a.min_error_deg.is_some(), "min_error_deg")?;
                        only(a.max_error_deg.is_some(), "max_error_deg")?;
                        only(a.yaw_error_deg.is_some(), "yaw_error_deg")?;
                        (AttitudeDraw::Uniform, vec![None])
                    }
                    InitialAttitudeKind::ErrorBand => {
                        only(a.yaw_error_deg.is_some(), "yaw_error_deg")?;
                        let get = |key: &str, v: Option<f64>| -> Result<f64, Problem> {
                            let field = format!("initial_attitude.{key}");
                            let x = v.ok_or_else(|| problem(&field, "missing"))?;
                            if !(0.0..=360.0).contains(&x) {
                                return Err(problem(
                                    &field,
                                    format!("must be in [0, 360] deg (got {x})"),
                                ));
                            }
                            Ok(x)
                        };
                        let min = get("min_error_deg", a.min_error_deg)?;
                        let max = get("max_error_deg", a.max_error_deg)?;
                        if min > max {
                            return Err(problem(
                                "initial_attitude.max_error_deg",
                                format!("must be >= min_error_deg = {min} (got {max})"),
                            ));
                        }
                        (
                            AttitudeDraw::Band {
                                min: min.to_radians(),
                                max: max.to_radians(),
                            },
                            vec![None],
                        )
                    }
                    InitialAttitudeKind::YawGrid => {
                        only(a.min_error_deg.is_some(), "min_error_deg")?;
                        only(a.max_error_deg.is_some(), "max_error_deg")?;
                        let v = a
                            .yaw_error_deg
                            .as_ref()
                            .ok_or_else(|| problem("initial_attitude.yaw_error_deg", "missing"))?
                            .values("initial_attitude.yaw_error_deg")?;
                        (AttitudeDraw::YawGrid, v.into_iter().map(Some).collect())
                    }
                }
            }
        };
        let rates: Vec<Option<f64>> = match &model.initial_rate {
            Some(r) => {
                let v = r.norm_rad_s.values("initial_rate.norm_rad_s")?;
                for (i, x) in v.iter().enumerate() {
                    if *x < 0.0 {
                        return Err(problem(
                            format!("initial_rate.norm_rad_s[{i}]"),
                            format!("must be >= 0 (got {x})"),
                        ));
                    }
                }
                v.into_iter().map(Some).collect()
            }
            None => vec![None],
        };
        let axes = Axes {
            noise_kind: kinds.len() > 1,
            noise_level: levels.len() > 1,
            delta: deltas.len() > 1,
            yaw_error: yaws.len() > 1,
            rate_norm: rates.len() > 1,
        };

        if levels.iter().any(Option::is_some) && kinds.iter().all(|k| *k == AttitudeNoiseKind::None)
        {
            return Err(problem("noise.level", "noise kind \"none\" takes no level"));
        }
        let product = [
            kinds.len(),
            levels.len(),
            deltas.len(),
            yaws.len(),
            rates.len(),
            controllers.len(),
        ]
        .iter()
        .try_fold(1_u64, |acc, &n| acc.checked_mul(n as u64));
        match product {
            Some(n) if n <= MAX_GROUPS => {}
            _ => {
                return Err(problem(
                    "noise, delta, initial_attitude, initial_rate",
                    format!("the sweeps make more than {MAX_GROUPS} (controller, setting) groups"),
                ));
            }
        }

        // Groups: the product, applied per controller, each (controller, setting) once.
        let mut groups: Vec<Group> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for &kind in &kinds {
            for &level in &levels {
                for &delta in &deltas {
                    for &yaw in &yaws {
                        for &rate in &rates {
                            for &c in &controllers {
                                let setup = &base.controllers[c];
                                let mut spec = base.file.controllers[c].clone();
                                spec.label = Some(setup.label.clone());
                                if setup.kind.has_delta()
                                    && let Some(d) = delta
                                {
                                    spec.delta = Some(d);
                                }
                                let mut template = base.file.clone();
                                template.controllers = vec![spec];
                                let noise = noise_spec(kind, level, base_noise).map_err(|r| {
                                    problem("noise.level", format!("{}: {r}", kind.name()))
                                })?;
                                template.noise.attitude = noise;
                                let validated = Scenario::from_file_model(template.clone())
                                    .map_err(|e| {
                                        problem("scenario", format!("a setting is invalid: {}", e))
                                    })?;
                                // the values in force, as the validated scenario has them
                                let (noise_kind, noise_level) = match validated.sensors.attitude {
                                    AttitudeNoise::None => (noise.map(|n| n.kind), None),
                                    AttitudeNoise::Uniform { sigma } => {
                                        (Some(AttitudeNoiseKind::Uniform), Some(sigma))
                                    }
                                    AttitudeNoise::Gaussian { sigma } => {
                                        (Some(AttitudeNoiseKind::Gaussian), Some(sigma))
                                    }
                                    AttitudeNoise::Adversarial { alpha, .. } => {
                                        (Some(AttitudeNoiseKind::Adversarial), Some(alpha))
                                    }
                                };
                                let applied = Setting {
                                    noise_kind,
                                    noise_level,
                                    delta: validated.controllers[0].delta(),
                                    yaw_error_deg: yaw,
                                    rate_norm_rad_s: rate,
                                };
                                if seen.insert((c, applied.key())) {
                                    groups.push(Group {
                                        controller: setup.label.clone(),
                                        kind: setup.kind,
                                        setting: applied,
                                        template,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        let runs = (groups.len() as u64).saturating_mul(model.seeds);
        if runs > MAX_RUNS {
            return Err(problem(
                "seeds",
                format!(
                    "{} groups x {} seeds = {runs} runs: at most {MAX_RUNS} per campaign (their \
                     rows are kept in memory, about 0.5 kB each); split it with first_seed",
                    groups.len(),
                    model.seeds
                ),
            ));
        }
        let mut inline = model.clone();
        inline.scenario = ScenarioRef::Inline(Box::new(base.file.clone()));
        inline.overrides = toml::Table::new();
        let text = toml::to_string(&inline)
            .map_err(|e| problem("scenario", format!("cannot be written back as TOML: {e}")))?;
        Ok(Self {
            file: model,
            base,
            scenario_source,
            groups,
            axes,
            success,
            origin: file.to_string(),
            attitude,
            text,
        })
    }
}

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
