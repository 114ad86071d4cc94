//! The sweeps: the values each swept parameter takes, their Cartesian product (the
//! settings asked for) and the groups it makes, each (controller, setting in force) once.

use super::draws::AttitudeDraw;
use super::file::{
    CampaignFile, InitialAttitudeKind, InitialAttitudeSpec, InitialRateSpec, NoiseSweepSpec,
    OneOrMany, ValuesSpec,
};
use super::groups::Group;
use super::{MAX_GROUPS, Problem, problem};
use crate::model::noise_spec::{AttitudeNoiseKind, AttitudeNoiseSpec};
use crate::scenario::Scenario;
use serde::Serialize;
use std::collections::HashSet;

/// Which parameters a campaign sweeps (more than one value).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct SweptParameters {
    /// Noise kind.
    pub noise_kind: bool,
    /// Noise level.
    pub noise_level: bool,
    /// `delta`.
    pub delta: bool,
    /// Initial yaw error (yaw grid).
    pub yaw_error: bool,
    /// Initial rate norm.
    pub rate_norm: bool,
    /// The scenario paths of `[sweep]` that take more than one value, in sweep order.
    pub parameters: Vec<String>,
}

/// The values of every sweep, in sweep order; a parameter the file leaves to the scenario
/// takes the one value `None`.
#[derive(Debug, Clone)]
pub(super) struct Sweeps {
    kinds: Vec<AttitudeNoiseKind>,
    levels: Vec<Option<f64>>,
    deltas: Vec<Option<f64>>,
    yaws: Vec<Option<f64>>,
    rates: Vec<Option<f64>>,
    /// `[sweep]`: each scenario path and its values, in path order.
    parameters: Vec<(String, Vec<f64>)>,
    /// The scenario's `[noise.attitude]`, which a setting's noise starts from.
    base_noise: Option<AttitudeNoiseSpec>,
}

/// One point of the sweeps' product: the values asked for (a [`super::Setting`] has the
/// values in force).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Point {
    /// Attitude noise kind.
    pub kind: AttitudeNoiseKind,
    /// Its level (`None`: the scenario's).
    pub level: Option<f64>,
    /// `delta` (`None`: the scenario's).
    pub delta: Option<f64>,
    /// `yaw_grid`: the initial yaw error \[deg\].
    pub yaw: Option<f64>,
    /// `|omega(0)|` [rad/s].
    pub rate: Option<f64>,
    /// `[sweep]`: a value per path of [`Sweeps::parameters`], in order.
    pub parameters: Vec<f64>,
}

impl Sweeps {
    /// The sweeps of `model` on `base` for the selected `controllers`, and how the initial
    /// attitude is drawn; checked in the file's order, then the product's size.
    pub(super) fn from_file(
        model: &CampaignFile,
        base: &Scenario,
        controllers: &[usize],
    ) -> Result<(Self, AttitudeDraw), Problem> {
        let base_noise = base.file.noise.attitude;
        let kinds = noise_kinds(model.noise.as_ref(), base_noise)?;
        let levels = noise_levels(model.noise.as_ref(), &kinds)?;
        let deltas = deltas(model.delta.as_ref(), base, controllers)?;
        let (attitude, yaws) = initial_attitude(model.initial_attitude.as_ref())?;
        let rates = rate_norms(model.initial_rate.as_ref())?;
        let parameters = parameter_sweeps(&model.sweep)?;
        let sweeps = Self {
            kinds,
            levels,
            deltas,
            yaws,
            rates,
            parameters,
            base_noise,
        };
        sweeps.check(controllers.len())?;
        Ok((sweeps, attitude))
    }

    /// Which parameters take more than one value.
    pub(super) fn swept(&self) -> SweptParameters {
        SweptParameters {
            noise_kind: self.kinds.len() > 1,
            noise_level: self.levels.len() > 1,
            delta: self.deltas.len() > 1,
            yaw_error: self.yaws.len() > 1,
            rate_norm: self.rates.len() > 1,
            parameters: self
                .parameters
                .iter()
                .filter(|(_, v)| v.len() > 1)
                .map(|(p, _)| p.clone())
                .collect(),
        }
    }

    /// A level needs a noise kind that takes one, and the product at most [`MAX_GROUPS`]
    /// groups.
    fn check(&self, controllers: usize) -> Result<(), Problem> {
        if self.levels.iter().any(Option::is_some)
            && self.kinds.iter().all(|k| *k == AttitudeNoiseKind::None)
        {
            return Err(problem("noise.level", "noise kind \"none\" takes no level"));
        }
        let lengths = self.parameters.iter().map(|(_, v)| v.len());
        let product = [
            self.kinds.len(),
            self.levels.len(),
            self.deltas.len(),
            self.yaws.len(),
            self.rates.len(),
            controllers,
        ]
        .into_iter()
        .chain(lengths)
        .try_fold(1_u64, |acc, n| acc.checked_mul(n as u64));
        match product {
            Some(n) if n <= MAX_GROUPS => Ok(()),
            _ => Err(problem(
                "noise, delta, initial_attitude, initial_rate, sweep",
                format!("the sweeps make more than {MAX_GROUPS} (controller, setting) groups"),
            )),
        }
    }

    /// The Cartesian product in sweep order: noise kind, noise level, delta, yaw error,
    /// rate norm, then the `[sweep]` paths in path order, the last varying fastest.
    fn points(&self) -> Vec<Point> {
        let mut combos: Vec<Vec<f64>> = vec![Vec::new()];
        for (_, values) in &self.parameters {
            combos = combos
                .iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        c.push(*v);
                        c
                    })
                })
                .collect();
        }
        let mut out = Vec::new();
        for &kind in &self.kinds {
            for &level in &self.levels {
                for &delta in &self.deltas {
                    for &yaw in &self.yaws {
                        for &rate in &self.rates {
                            for parameters in &combos {
                                out.push(Point {
                                    kind,
                                    level,
                                    delta,
                                    yaw,
                                    rate,
                                    parameters: parameters.clone(),
                                });
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// The groups: every point applied to every controller (in the given order within a
    /// point), each (controller, setting in force) once, in first-seen order. A point
    /// whose value does not apply to a controller (a `delta` for the baseline) gives the
    /// same setting as its neighbours and is run once.
    pub(super) fn groups(
        &self,
        base: &Scenario,
        controllers: &[usize],
    ) -> Result<Vec<Group>, Problem> {
        let mut groups: Vec<Group> = Vec::new();
        let mut seen = HashSet::new();
        let paths: Vec<&str> = self.parameters.iter().map(|(p, _)| p.as_str()).collect();
        for point in self.points() {
            let swept = Group::apply_sweep(base, &paths, &point.parameters)?;
            for &c in controllers {
                let group = Group::new(&swept, c, &point, &paths, self.base_noise)?;
                if seen.insert((c, group.setting.key())) {
                    groups.push(group);
                }
            }
        }
        Ok(groups)
    }
}

/// `[sweep]`: every leaf a sweep of a scenario path (a number, a list, or a
/// `{ from, to, count }` table: numbers only), nested tables joined with dots; at most 8
/// paths, none named like a column of the results table (`seed`, `delta`, ...).
fn parameter_sweeps(table: &toml::Table) -> Result<Vec<(String, Vec<f64>)>, Problem> {
    fn leaves(
        prefix: &str,
        table: &toml::Table,
        out: &mut Vec<(String, Vec<f64>)>,
    ) -> Result<(), Problem> {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            let field = format!("sweep.\"{path}\"");
            let is_range = value
                .as_table()
                .is_some_and(|t| t.contains_key("from") || t.contains_key("count"));
            match value {
                toml::Value::Table(t) if !is_range => leaves(&path, t, out)?,
                other => {
                    let spec: ValuesSpec = other
                        .clone()
                        .try_into()
                        .map_err(|e: toml::de::Error| problem(&field, e.message().trim()))?;
                    out.push((path, spec.values(&field)?));
                }
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    leaves("", table, &mut out)?;
    if out.len() > 8 {
        return Err(problem(
            "sweep",
            format!("at most 8 paths (got {})", out.len()),
        ));
    }
    // a path names a column of the runs table: not one the table already has
    let taken: Vec<String> = super::columns::columns(&[])
        .into_iter()
        .map(|c| c.name)
        .collect();
    for (path, _) in &out {
        let field = format!("sweep.\"{path}\"");
        if path == "seed" || path == "name" {
            return Err(problem(
                field,
                "the campaign sets each run's seed and name (give seeds and first_seed)",
            ));
        }
        if taken.contains(path) {
            return Err(problem(
                field,
                "names a column of the results table already: sweep it with its own \
                 section (noise, delta, initial_attitude, initial_rate)",
            ));
        }
    }
    Ok(out)
}

/// `noise.kind`: the listed kinds, default the scenario's (`none` without noise).
fn noise_kinds(
    noise: Option<&NoiseSweepSpec>,
    base_noise: Option<AttitudeNoiseSpec>,
) -> Result<Vec<AttitudeNoiseKind>, Problem> {
    match noise.and_then(|n| n.kind.clone()) {
        Some(OneOrMany::One(k)) => Ok(vec![k]),
        Some(OneOrMany::Many(v)) if v.is_empty() => Err(problem("noise.kind", "must not be empty")),
        Some(OneOrMany::Many(v)) => Ok(v),
        None => Ok(vec![
            base_noise.map_or(AttitudeNoiseKind::None, |a| a.kind()),
        ]),
    }
}

/// `noise.level`: values >= 0, at most 1 when a kind is adversarial (an alpha).
fn noise_levels(
    noise: Option<&NoiseSweepSpec>,
    kinds: &[AttitudeNoiseKind],
) -> Result<Vec<Option<f64>>, Problem> {
    let levels = optional_sweep(noise.and_then(|n| n.level.as_ref()), "noise.level")?;
    if levels.iter().any(|l| l.is_some_and(|x| x > 1.0))
        && kinds.contains(&AttitudeNoiseKind::Adversarial)
    {
        return Err(problem("noise.level", "an adversarial alpha must be <= 1"));
    }
    Ok(levels)
}

/// `delta`: values >= 0, for a campaign with at least one controller that has a delta.
fn deltas(
    delta: Option<&ValuesSpec>,
    base: &Scenario,
    controllers: &[usize],
) -> Result<Vec<Option<f64>>, Problem> {
    let deltas = optional_sweep(delta, "delta")?;
    if delta.is_some()
        && !controllers
            .iter()
            .any(|&c| base.controllers[c].kind.has_delta())
    {
        return Err(problem(
            "delta",
            "none of the campaign's controllers has a delta",
        ));
    }
    Ok(deltas)
}

/// `initial_rate.norm_rad_s`: values >= 0.
fn rate_norms(rate: Option<&InitialRateSpec>) -> Result<Vec<Option<f64>>, Problem> {
    optional_sweep(rate.map(|r| &r.norm_rad_s), "initial_rate.norm_rad_s")
}

/// The values of a sweep of non-negative numbers, `[None]` when it is not given.
fn optional_sweep(spec: Option<&ValuesSpec>, field: &str) -> Result<Vec<Option<f64>>, Problem> {
    let Some(spec) = spec else {
        return Ok(vec![None]);
    };
    let v = spec.values(field)?;
    for (i, x) in v.iter().enumerate() {
        if *x < 0.0 {
            return Err(problem(
                format!("{field}[{i}]"),
                format!("must be >= 0 (got {x})"),
            ));
        }
    }
    Ok(v.into_iter().map(Some).collect())
}

/// `[initial_attitude]`: how the initial attitude is drawn, and the yaw errors swept
/// (`[None]` unless `yaw_grid`); each kind takes only its own keys.
fn initial_attitude(
    spec: Option<&InitialAttitudeSpec>,
) -> Result<(AttitudeDraw, Vec<Option<f64>>), Problem> {
    let Some(a) = spec else {
        return Ok((AttitudeDraw::Scenario, vec![None]));
    };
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
            Ok((AttitudeDraw::Uniform, vec![None]))
        }
        InitialAttitudeKind::ErrorBand => {
            only(a.yaw_error_deg.is_some(), "yaw_error_deg")?;
            Ok((error_band(a)?, vec![None]))
        }
        InitialAttitudeKind::YawGrid => {
            only(a.min_error_deg.is_some(), "min_error_deg")?;
            only(a.max_error_deg.is_some(), "max_error_deg")?;
            let v = a
                .yaw_error_deg
                .as_ref()
                .ok_or_else(|| problem("initial_attitude.yaw_error_deg", "missing"))?
                .values("initial_attitude.yaw_error_deg")?;
            Ok((AttitudeDraw::YawGrid, v.into_iter().map(Some).collect()))
        }
    }
}

/// `error_band`: `min_error_deg <= max_error_deg`, both in [0, 360] deg.
fn error_band(a: &InitialAttitudeSpec) -> Result<AttitudeDraw, Problem> {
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
    Ok(AttitudeDraw::Band {
        min: min.to_radians(),
        max: max.to_radians(),
    })
}
