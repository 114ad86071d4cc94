//! The controller registry: every control law the simulator runs, its file keys, its
//! validation and what it commands on each plant.

use crate::control::timing::Timing;
use crate::fields::{
    MatrixSpec, Problem, diagonal, finite, from_config, non_negative, positive, problem, spd,
    vector3,
};
use crate::model::plant::{CommandKind, Plant};
use hybrid_core::nalgebra::Vector3;
use hybrid_core::tracking::{AntxHybridPidConfig, HybridPidLikeConfig};
use hybrid_core::{
    AttitudeConfig, CascadeConfig, HybridTorqueConfig, LogicVar, RatePidConfig, SignRule,
};

use serde::{Deserialize, Serialize};

/// Which controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// PX4's cascade, sign of `canonical()` (1.34).
    Baseline,
    /// The hybrid kinematic cascade (2.33), hysteresis `delta`.
    Hybrid,
    /// The continuous cascade (sign fixed at `h0`).
    Continuous,
    /// Mayhew's hybrid torque law (2.23).
    Mayhew,
    /// Su's hybrid PID-like tracking law (2.30).
    HybridPidLike,
    /// The ANT-X hybrid PID (2.34).
    AntxHybridPid,
}

impl ControllerKind {
    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Hybrid => "hybrid",
            Self::Continuous => "continuous",
            Self::Mayhew => "mayhew",
            Self::HybridPidLike => "hybrid_pid_like",
            Self::AntxHybridPid => "antx_hybrid_pid",
        }
    }

    /// Whether the law has a hysteresis half-width `delta` (every hybrid law; not the
    /// baseline, not the continuous cascade).
    pub fn has_delta(&self) -> bool {
        !matches!(self, Self::Baseline | Self::Continuous)
    }

    fn is_cascade(&self) -> bool {
        matches!(self, Self::Baseline | Self::Hybrid | Self::Continuous)
    }
}

/// `[[controllers]]`: one controller to run on the scenario; every parameter is optional
/// and defaults to the thesis' value for that law:
/// - cascades: `kp = [10, 10, 2.8]`, `yaw_weight = 1`, `rate_limit_rad_s = [10, 10, 10]`,
///   rate PID of Table 3.2 (`rate_p`, `rate_i`, `rate_d`, `rate_ff`,
///   `rate_integrator_limit`); `hybrid` has `delta = 0.11`;
/// - `mayhew`: `c = 1`, `k_omega = 2` (times I), `delta = 0.11`;
/// - `hybrid_pid_like`: `c_i = 0.1`, `c_d = 15`, `c_p = 25`, `delta = 0.11`, `inertia_kg_m2`
///   the plant's;
/// - `antx_hybrid_pid`: `c_i = [18, 18, 0.003]`, `c_d = [0.1, 0.1, 0.2]`, `c_p = 0.008`,
///   `delta = 0.11`, `inertia_kg_m2` ANT-X's.
///
/// `h0` (+1 or -1, default +1) is the initial logic variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Which law.
    pub kind: ControllerKind,
    /// Name in tables and logs; defaults to the kind (made unique with `-2`, `-3`, ...).
    pub label: Option<String>,
    /// Initial logic variable, +1 or -1.
    pub h0: Option<i8>,
    /// Hysteresis half-width (`hybrid`, `mayhew`, `hybrid_pid_like`, `antx_hybrid_pid`).
    pub delta: Option<f64>,
    /// Cascades: attitude gains [1/s].
    pub kp: Option<[f64; 3]>,
    /// Cascades: yaw weight in [0, 1].
    pub yaw_weight: Option<f64>,
    /// Cascades: rate setpoint limits [rad/s].
    pub rate_limit_rad_s: Option<[f64; 3]>,
    /// Cascades: rate PID P.
    pub rate_p: Option<[f64; 3]>,
    /// Cascades: rate PID I.
    pub rate_i: Option<[f64; 3]>,
    /// Cascades: rate PID D.
    pub rate_d: Option<[f64; 3]>,
    /// Cascades: rate PID feed-forward.
    pub rate_ff: Option<[f64; 3]>,
    /// Cascades: rate PID integrator limit.
    pub rate_integrator_limit: Option<[f64; 3]>,
    /// `mayhew`: attitude gain `c` [N m].
    pub c: Option<f64>,
    /// `mayhew`: damping `K_omega` [N m s/rad].
    pub k_omega: Option<MatrixSpec>,
    /// Tracking laws: `C_i`.
    pub c_i: Option<MatrixSpec>,
    /// Tracking laws: `C_d`.
    pub c_d: Option<MatrixSpec>,
    /// Tracking laws: `c_p`.
    pub c_p: Option<f64>,
    /// Tracking laws: the controller's model of the inertia [kg m^2] (diagonal for
    /// `antx_hybrid_pid`).
    pub inertia_kg_m2: Option<MatrixSpec>,
    /// `antx_hybrid_pid`: conditional integration while saturated (default true).
    pub anti_windup: Option<bool>,
}

/// A controller ready to build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerConfig {
    /// Baseline, hybrid or continuous cascade.
    Cascade(CascadeConfig<f64>),
    /// Mayhew's law.
    Mayhew(HybridTorqueConfig<f64>),
    /// Su's law.
    HybridPidLike(HybridPidLikeConfig<f64>),
    /// The ANT-X hybrid PID.
    AntxHybridPid(AntxHybridPidConfig<f64>),
}

impl ControllerConfig {
    /// What the controller outputs on this plant.
    pub fn output(&self, plant: &Plant) -> CommandKind {
        match self {
            Self::Cascade(_) if matches!(plant, Plant::Kinematic) => CommandKind::Rate,
            Self::Cascade(_) | Self::AntxHybridPid(_) => CommandKind::Moments,
            Self::Mayhew(_) | Self::HybridPidLike(_) => CommandKind::Torque,
        }
    }
}

/// One validated controller entry.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSetup {
    /// Unique label.
    pub label: String,
    /// The law.
    pub kind: ControllerKind,
    /// Initial `h`.
    pub h0: LogicVar,
    /// Its config.
    pub config: ControllerConfig,
}

impl ControllerSetup {
    /// The hysteresis half-width in force, for the laws that have one.
    pub fn delta(&self) -> Option<f64> {
        if !self.kind.has_delta() {
            return None;
        }
        let rule = match &self.config {
            ControllerConfig::Cascade(c) => c.attitude.sign_rule,
            ControllerConfig::Mayhew(c) => c.sign_rule,
            ControllerConfig::HybridPidLike(c) => c.sign_rule,
            ControllerConfig::AntxHybridPid(c) => c.sign_rule,
        };
        match rule {
            SignRule::Hysteresis { delta } => Some(delta),
            SignRule::Px4Canonical => None,
        }
    }
}

pub(crate) fn controller(
    i: usize,
    spec: &ControllerSpec,
    plant: &Plant,
    timing: &Timing,
) -> Result<ControllerSetup, Problem> {
    let at = |key: &str| format!("controllers[{i}].{key}");
    let kind = spec.kind;
    // Parameters each kind accepts.
    let cascade_keys = [
        ("kp", spec.kp.is_some()),
        ("yaw_weight", spec.yaw_weight.is_some()),
        ("rate_limit_rad_s", spec.rate_limit_rad_s.is_some()),
        ("rate_p", spec.rate_p.is_some()),
        ("rate_i", spec.rate_i.is_some()),
        ("rate_d", spec.rate_d.is_some()),
        ("rate_ff", spec.rate_ff.is_some()),
        (
            "rate_integrator_limit",
            spec.rate_integrator_limit.is_some(),
        ),
    ];
    let mayhew_keys = [("c", spec.c.is_some()), ("k_omega", spec.k_omega.is_some())];
    let tracking_keys = [
        ("c_i", spec.c_i.is_some()),
        ("c_d", spec.c_d.is_some()),
        ("c_p", spec.c_p.is_some()),
        ("inertia_kg_m2", spec.inertia_kg_m2.is_some()),
        ("anti_windup", spec.anti_windup.is_some()),
    ];
    let allowed: &[&str] = match kind {
        ControllerKind::Baseline | ControllerKind::Continuous | ControllerKind::Hybrid => &[
            "kp",
            "yaw_weight",
            "rate_limit_rad_s",
            "rate_p",
            "rate_i",
            "rate_d",
            "rate_ff",
            "rate_integrator_limit",
        ],
        ControllerKind::Mayhew => &["c", "k_omega"],
        ControllerKind::HybridPidLike => &["c_i", "c_d", "c_p", "inertia_kg_m2"],
        ControllerKind::AntxHybridPid => &["c_i", "c_d", "c_p", "inertia_kg_m2", "anti_windup"],
    };
    for (key, present) in cascade_keys
        .iter()
        .chain(&mayhew_keys)
        .chain(&tracking_keys)
    {
        if *present && !allowed.contains(key) {
            return Err(problem(
                at(key),
                format!("not a parameter of `{}`", kind.name()),
            ));
        }
    }
    if spec.delta.is_some() && !kind.has_delta() {
        return Err(problem(
            at("delta"),
            format!("`{}` has no hysteresis", kind.name()),
        ));
    }
    let h0 = match spec.h0.unwrap_or(1) {
        1 => LogicVar::Pos,
        -1 => LogicVar::Neg,
        other => return Err(problem(at("h0"), format!("must be 1 or -1 (got {other})"))),
    };
    let delta =
        || -> Result<f64, Problem> { non_negative(&at("delta"), spec.delta.unwrap_or(0.11)) };
    let v3 =
        |key: &str, v: Option<[f64; 3]>, default: Vector3<f64>| -> Result<Vector3<f64>, Problem> {
            v.map(|v| vector3(&at(key), v))
                .transpose()
                .map(|o| o.unwrap_or(default))
        };
    let config = if kind.is_cascade() {
        let rule = match kind {
            ControllerKind::Baseline => SignRule::Px4Canonical,
            ControllerKind::Hybrid => SignRule::Hysteresis { delta: delta()? },
            _ => SignRule::continuous(),
        };
        let d = CascadeConfig::thesis(rule);
        let config = CascadeConfig {
            attitude: AttitudeConfig {
                kp: v3("kp", spec.kp, d.attitude.kp)?,
                yaw_weight: finite(
                    &at("yaw_weight"),
                    spec.yaw_weight.unwrap_or(d.attitude.yaw_weight),
                )?,
                rate_limit: v3(
                    "rate_limit_rad_s",
                    spec.rate_limit_rad_s,
                    d.attitude.rate_limit,
                )?,
                sign_rule: rule,
            },
            rate: RatePidConfig {
                gain_p: v3("rate_p", spec.rate_p, d.rate.gain_p)?,
                gain_i: v3("rate_i", spec.rate_i, d.rate.gain_i)?,
                gain_d: v3("rate_d", spec.rate_d, d.rate.gain_d)?,
                gain_ff: v3("rate_ff", spec.rate_ff, d.rate.gain_ff)?,
                integrator_limit: v3(
                    "rate_integrator_limit",
                    spec.rate_integrator_limit,
                    d.rate.integrator_limit,
                )?,
            },
            attitude_divider: timing.attitude_divider / timing.rate_divider,
        };
        config
            .validate()
            .map_err(|e| from_config(&at(cascade_field(e.field)), e))?;
        ControllerConfig::Cascade(config)
    } else {
        match kind {
            ControllerKind::Mayhew => {
                let d = HybridTorqueConfig::thesis();
                let config = HybridTorqueConfig {
                    c: positive(&at("c"), spec.c.unwrap_or(d.c))?,
                    k_omega: spec
                        .k_omega
                        .map(|m| spd(&at("k_omega"), &m))
                        .transpose()?
                        .unwrap_or(d.k_omega),
                    sign_rule: SignRule::Hysteresis { delta: delta()? },
                };
                config
                    .validate()
                    .map_err(|e| from_config(&at("k_omega"), e))?;
                ControllerConfig::Mayhew(config)
            }
            ControllerKind::HybridPidLike => {
                let d = HybridPidLikeConfig::thesis();
                let inertia = match spec.inertia_kg_m2 {
                    Some(m) => spd(&at("inertia_kg_m2"), &m)?,
                    None => plant.inertia().map(|j| *j.matrix()).ok_or_else(|| {
                        problem(
                            at("inertia_kg_m2"),
                            "missing: the plant has no inertia to default to",
                        )
                    })?,
                };
                let config = HybridPidLikeConfig {
                    inertia,
                    c_i: spec
                        .c_i
                        .map(|m| spd(&at("c_i"), &m))
                        .transpose()?
                        .unwrap_or(d.c_i),
                    c_d: spec
                        .c_d
                        .map(|m| spd(&at("c_d"), &m))
                        .transpose()?
                        .unwrap_or(d.c_d),
                    c_p: positive(&at("c_p"), spec.c_p.unwrap_or(d.c_p))?,
                    sign_rule: SignRule::Hysteresis { delta: delta()? },
                };
                config.validate().map_err(|e| from_config(&at("c_p"), e))?;
                ControllerConfig::HybridPidLike(config)
            }
            _ => {
                let d = AntxHybridPidConfig::antx();
                let diag = |key: &str, m: Option<MatrixSpec>, default: Vector3<f64>| {
                    m.map(|m| diagonal(&at(key), &m))
                        .transpose()
                        .map(|o| o.unwrap_or(default))
                };
                let config = AntxHybridPidConfig {
                    inertia: diag("inertia_kg_m2", spec.inertia_kg_m2, d.inertia)?,
                    c_i: diag("c_i", spec.c_i, d.c_i)?,
                    c_d: diag("c_d", spec.c_d, d.c_d)?,
                    c_p: positive(&at("c_p"), spec.c_p.unwrap_or(d.c_p))?,
                    sign_rule: SignRule::Hysteresis { delta: delta()? },
                    anti_windup: spec.anti_windup.unwrap_or(d.anti_windup),
                };
                config.validate().map_err(|e| from_config(&at("c_p"), e))?;
                ControllerConfig::AntxHybridPid(config)
            }
        }
    };
    let out = config.output(plant);
    // A torque law drives a moment plant through its torque per unit moment; the identified
    // ANT-X model has none (it maps moments to angular acceleration directly).
    let torque_on_moments = out == CommandKind::Torque
        && plant.input() == CommandKind::Moments
        && !matches!(plant, Plant::AntxIdentified(_));
    if out != plant.input() && !torque_on_moments {
        let hint = if matches!(plant, Plant::AntxIdentified(_)) {
            " (the identified ANT-X model has no torque scale: use model = \"physical\" or a rigid_body plant)"
        } else {
            ""
        };
        return Err(problem(
            format!("controllers[{i}].kind"),
            format!(
                "`{}` gives {out}, but the plant takes {}{hint}",
                kind.name(),
                plant.input()
            ),
        ));
    }
    Ok(ControllerSetup {
        label: spec
            .label
            .clone()
            .unwrap_or_else(|| kind.name().to_string()),
        kind,
        h0,
        config,
    })
}

/// The scenario key of a core cascade field.
fn cascade_field(core: &str) -> &'static str {
    match core {
        "attitude.kp" => "kp",
        "attitude.yaw_weight" => "yaw_weight",
        "attitude.rate_limit" => "rate_limit_rad_s",
        "attitude.sign_rule.delta" => "delta",
        "rate.gain_p" => "rate_p",
        "rate.gain_i" => "rate_i",
        "rate.gain_d" => "rate_d",
        "rate.gain_ff" => "rate_ff",
        "rate.integrator_limit" => "rate_integrator_limit",
        _ => "kind",
    }
}

pub(crate) fn unique_labels(controllers: &mut [ControllerSetup]) {
    for i in 1..controllers.len() {
        let base = controllers[i].label.clone();
        let mut n = 2;
        while controllers[..i]
            .iter()
            .any(|c| c.label == controllers[i].label)
        {
            controllers[i].label = format!("{base}-{n}");
            n += 1;
        }
    }
}
