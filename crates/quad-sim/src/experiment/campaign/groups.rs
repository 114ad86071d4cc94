//! The groups: one controller under one setting of the sweeps, its one-controller
//! scenario, the setting in force, its identity and its description.

use super::sweeps::{Point, SweptParameters};
use super::{Problem, problem};
use crate::control::registry::ControllerKind;
use crate::model::noise_spec::{
    AdversarialNoiseKeys, AttitudeNoiseKind, AttitudeNoiseSpec, NoNoiseKeys, SigmaNoiseKeys,
};
use crate::model::sensors::AttitudeNoise;
use crate::scenario::ScenarioError;
use crate::scenario::{Scenario, ScenarioFile};
use serde::{Deserialize, Serialize};

/// The parameters of one group as applied to its controller: the attitude noise kind and
/// level and the `delta` in force (swept or the scenario's; `None`: no noise level for this
/// kind, no `delta` for this law), and the swept yaw error and rate norm (`None`: not
/// swept).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Setting {
    /// Attitude noise kind in force.
    pub noise_kind: Option<AttitudeNoiseKind>,
    /// Its level: `sigma` (uniform, gaussian) or `alpha` (adversarial).
    pub noise_level: Option<f64>,
    /// The controller's `delta` in force (laws that have one).
    pub delta: Option<f64>,
    /// `yaw_grid`: the initial yaw error \[deg\].
    pub yaw_error_deg: Option<f64>,
    /// Swept `|omega(0)|` [rad/s].
    pub rate_norm_rad_s: Option<f64>,
    /// `[sweep]`: each scenario path and its value in this group, in path order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parameters: Vec<(String, f64)>,
}

/// One controller under one setting; every group runs every seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The controller's label.
    pub controller: String,
    /// Its law.
    pub kind: ControllerKind,
    /// The setting.
    pub setting: Setting,
    /// The one-controller scenario file of this group (seed and initial state per run).
    pub(super) template: ScenarioFile,
}

impl Setting {
    /// A hashable identity (bit patterns of the values).
    pub(super) fn key(&self) -> Vec<Option<u64>> {
        let mut key = vec![
            self.noise_kind.map(|k| k as u64),
            self.noise_level.map(f64::to_bits),
            self.delta.map(f64::to_bits),
            self.yaw_error_deg.map(f64::to_bits),
            self.rate_norm_rad_s.map(f64::to_bits),
        ];
        key.extend(self.parameters.iter().map(|(_, v)| Some(v.to_bits())));
        key
    }

    /// The value of `[sweep]` path `path` in this setting.
    pub fn parameter(&self, path: &str) -> Option<f64> {
        self.parameters
            .iter()
            .find(|(p, _)| p == path)
            .map(|(_, v)| *v)
    }
}

impl Group {
    /// `base` with the `[sweep]` values `values` written at `paths` (errors name
    /// `sweep."PATH"`); `base` itself when there are none.
    pub(super) fn apply_sweep(
        base: &Scenario,
        paths: &[&str],
        values: &[f64],
    ) -> Result<Scenario, Problem> {
        if paths.is_empty() {
            return Ok(base.clone());
        }
        base.with_overrides(
            paths
                .iter()
                .zip(values)
                .map(|(p, v)| (*p, super::margins::toml_number(*v))),
            "sweep",
        )
        .map_err(|e| match e {
            ScenarioError::Invalid { field, reason, .. } => {
                problem(format!("sweep.\"{field}\""), reason)
            }
            other => problem("sweep", other),
        })
    }

    /// Controller `c` of `base` at `point`: its one-controller scenario file (the point's
    /// `delta` and noise written in), validated, and the setting in force as the validated
    /// scenario has it.
    pub(super) fn new(
        base: &Scenario,
        c: usize,
        point: &Point,
        paths: &[&str],
        base_noise: Option<AttitudeNoiseSpec>,
    ) -> Result<Self, Problem> {
        let Point {
            kind,
            level,
            delta,
            yaw,
            rate,
            ref parameters,
        } = *point;
        let setup = &base.controllers[c];
        let mut spec = base.file.controllers[c].clone();
        spec.set_label(setup.label.clone());
        if setup.kind.has_delta()
            && let Some(d) = delta
        {
            spec.set_delta(d);
        }
        let mut template = base.file.clone();
        template.controllers = vec![spec];
        let noise = noise_spec(kind, level, base_noise)
            .map_err(|r| problem("noise.level", format!("{}: {r}", kind.name())))?;
        template.noise.attitude = noise;
        let validated = Scenario::from_file_model(template.clone())
            .map_err(|e| problem("scenario", format!("a setting is invalid: {}", e)))?;
        let (noise_kind, noise_level) = noise_in_force(&validated.sensors.attitude, noise);
        let setting = Setting {
            noise_kind,
            noise_level,
            delta: validated.controllers[0].delta(),
            yaw_error_deg: yaw,
            rate_norm_rad_s: rate,
            parameters: paths
                .iter()
                .zip(parameters)
                .map(|(p, v)| (p.to_string(), *v))
                .collect(),
        };
        Ok(Self {
            controller: setup.label.clone(),
            kind: setup.kind,
            setting,
            template,
        })
    }

    /// `controller` or `controller, swept values` (what tables, legends and plots call the
    /// group).
    pub fn label(&self, axes: &SweptParameters) -> String {
        let d = self.describe(axes);
        if d.is_empty() {
            self.controller.clone()
        } else {
            format!("{}, {d}", self.controller)
        }
    }

    /// The swept values of this group, e.g. `sigma 0.05, delta 0.3` (`axes` says which are
    /// swept; empty when nothing is).
    pub fn describe(&self, axes: &SweptParameters) -> String {
        let s = &self.setting;
        let mut parts = Vec::new();
        if axes.noise_kind {
            parts.push(
                s.noise_kind
                    .map_or("none".to_string(), |k| k.name().to_string()),
            );
        }
        if axes.noise_level
            && let (Some(k), Some(x)) = (s.noise_kind, s.noise_level)
        {
            let name = if k == AttitudeNoiseKind::Adversarial {
                "alpha"
            } else {
                "sigma"
            };
            parts.push(format!("{name} {x}"));
        }
        if axes.delta
            && let Some(d) = s.delta
        {
            parts.push(format!("delta {d}"));
        }
        if axes.yaw_error
            && let Some(y) = s.yaw_error_deg
        {
            parts.push(format!("yaw error {y} deg"));
        }
        if axes.rate_norm
            && let Some(r) = s.rate_norm_rad_s
        {
            parts.push(format!("|omega0| {r} rad/s"));
        }
        for path in &axes.parameters {
            if let Some(v) = s.parameter(path) {
                parts.push(format!("{path} {v}"));
            }
        }
        parts.join(", ")
    }
}

/// The noise kind and level in force, as the validated scenario has them (`spec`: the
/// one written in, whose kind `none` keeps).
fn noise_in_force(
    noise: &AttitudeNoise,
    spec: Option<AttitudeNoiseSpec>,
) -> (Option<AttitudeNoiseKind>, Option<f64>) {
    match *noise {
        AttitudeNoise::None => (spec.map(|n| n.kind()), None),
        AttitudeNoise::Uniform { sigma } => (Some(AttitudeNoiseKind::Uniform), Some(sigma)),
        AttitudeNoise::Gaussian { sigma } => (Some(AttitudeNoiseKind::Gaussian), Some(sigma)),
        AttitudeNoise::Adversarial { alpha, .. } => {
            (Some(AttitudeNoiseKind::Adversarial), Some(alpha))
        }
    }
}

/// The `[noise.attitude]` of a setting: `kind` at `level`, the rest (sigma, alpha,
/// lambda) from the scenario's noise `base` when it is of the same kind, its delay kept;
/// `None` for no noise in a scenario without any. `Err`: a sigma is needed and missing.
fn noise_spec(
    kind: AttitudeNoiseKind,
    level: Option<f64>,
    base: Option<AttitudeNoiseSpec>,
) -> Result<Option<AttitudeNoiseSpec>, String> {
    let delay_s = base.and_then(|b| b.delay_s());
    Ok(Some(match kind {
        AttitudeNoiseKind::None => {
            if base.is_none() && level.is_none() {
                return Ok(None);
            }
            AttitudeNoiseSpec::None(NoNoiseKeys { delay_s })
        }
        AttitudeNoiseKind::Uniform | AttitudeNoiseKind::Gaussian => {
            let same = base.filter(|b| b.kind() == kind);
            let keys = SigmaNoiseKeys {
                sigma: Some(
                    level
                        .or(same.and_then(|b| b.sigma()))
                        .ok_or("give noise.level (the sigma)")?,
                ),
                delay_s,
            };
            if kind == AttitudeNoiseKind::Uniform {
                AttitudeNoiseSpec::Uniform(keys)
            } else {
                AttitudeNoiseSpec::Gaussian(keys)
            }
        }
        AttitudeNoiseKind::Adversarial => {
            let same = match base {
                Some(AttitudeNoiseSpec::Adversarial(k)) => k,
                _ => AdversarialNoiseKeys::default(),
            };
            AttitudeNoiseSpec::Adversarial(AdversarialNoiseKeys {
                alpha: level.or(same.alpha),
                lambda_s: same.lambda_s,
                delay_s,
            })
        }
    }))
}
