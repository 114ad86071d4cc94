//! The controller registry: every control law the simulator runs, declared once. A law is a
//! variant of [`ControllerSpec`] (its `kind` and its file keys), one arm of
//! [`ControllerSpec::config`] (its validation into a core config, defaults the thesis'),
//! one arm of [`ControllerConfig::command_on`] (what it commands on which plant) and one arm
//! of [`super::controllers::SimController`] (its core constructor and its tick). The scenario
//! files, the CLI, Python's controller classes, the no-allocation test and the benches all
//! go through here.
//!
//! Adding a law: see ARCHITECTURE.md, *Adding a control law*.

use std::fmt;

use crate::control::timing::Timing;
use crate::fields::{
    CoreFields, EntryVariant, MatrixSpec, Problem, check_keys, core_error, diagonal, finite,
    non_negative, positive, problem, read_keys, read_tag, spd, vector3,
};
use crate::model::plant::{CommandKind, Plant};
use hybrid_core::nalgebra::{Matrix3, Vector3};
use hybrid_core::tracking::{AntxHybridPidConfig, HybridPidLikeConfig};
use hybrid_core::{AttitudeConfig, CascadeConfig, LogicVar, MayhewConfig, RatePidConfig, SignRule};
use serde::{Deserialize, Deserializer, Serialize};

/// The hysteresis half-width of every hybrid law unless a file says otherwise (thesis 3.3).
pub const THESIS_DELTA: f64 = 0.11;

/// Which law (the `kind` key of a `[[controllers]]` entry).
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
    /// A controller outside the engine (a Rust trait object or a Python object bound when
    /// the scenario is run), commanding at its `level` ([`ExternalLevel`]).
    External,
}

impl ControllerKind {
    /// Every built-in law, in the order of the docs (not [`Self::External`], which has no
    /// law of its own to step).
    pub const ALL: [Self; 6] = [
        Self::Baseline,
        Self::Hybrid,
        Self::Continuous,
        Self::Mayhew,
        Self::HybridPidLike,
        Self::AntxHybridPid,
    ];

    /// Every kind a file may name: the built-in laws and `external`.
    pub const FILE_KINDS: [Self; 7] = [
        Self::Baseline,
        Self::Hybrid,
        Self::Continuous,
        Self::Mayhew,
        Self::HybridPidLike,
        Self::AntxHybridPid,
        Self::External,
    ];

    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Hybrid => "hybrid",
            Self::Continuous => "continuous",
            Self::Mayhew => "mayhew",
            Self::HybridPidLike => "hybrid_pid_like",
            Self::AntxHybridPid => "antx_hybrid_pid",
            Self::External => "external",
        }
    }

    /// Whether the law has a hysteresis half-width `delta` (every hybrid law; not the
    /// baseline, not the continuous cascade, not an external controller, whose `delta` is
    /// only its inner cascade's at level `attitude`).
    pub fn has_delta(&self) -> bool {
        !matches!(self, Self::Baseline | Self::Continuous | Self::External)
    }

    /// The file keys of this law's entry, `kind` first.
    pub fn keys(&self) -> &'static [&'static str] {
        match self {
            Self::Baseline | Self::Hybrid | Self::Continuous => CascadeKeys::KEYS,
            Self::Mayhew => MayhewKeys::KEYS,
            Self::HybridPidLike => PidLikeKeys::KEYS,
            Self::AntxHybridPid => AntxPidKeys::KEYS,
            Self::External => ExternalKeys::KEYS,
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

// ------------------------------------------------------------------ file keys, per law

/// The keys of the cascades (`baseline`, `hybrid`, `continuous`); defaults the thesis':
/// `kp = [10, 10, 2.8]`, `yaw_weight = 1`, `rate_limit_rad_s = [10, 10, 10]`, the rate PID
/// of Table 3.2; `hybrid` has `delta = 0.11` (the others refuse a `delta`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CascadeKeys {
    /// Name in tables and logs; defaults to the kind (made unique with `-2`, `-3`, ...).
    pub label: Option<String>,
    /// Initial logic variable, +1 or -1.
    pub h0: Option<i8>,
    /// Hysteresis half-width (`hybrid` only).
    pub delta: Option<f64>,
    /// Attitude gains [1/s].
    pub kp: Option<[f64; 3]>,
    /// Yaw weight in [0, 1] (PX4 `MC_YAW_WEIGHT`).
    pub yaw_weight: Option<f64>,
    /// Rate setpoint limits [rad/s].
    pub rate_limit_rad_s: Option<[f64; 3]>,
    /// Rate PID P [1/(rad/s)].
    pub rate_p: Option<[f64; 3]>,
    /// Rate PID I [1/rad].
    pub rate_i: Option<[f64; 3]>,
    /// Rate PID D [1/(rad/s^2)].
    pub rate_d: Option<[f64; 3]>,
    /// Rate PID feed-forward [1/(rad/s)].
    pub rate_ff: Option<[f64; 3]>,
    /// Rate PID integrator limit.
    pub rate_integrator_limit: Option<[f64; 3]>,
}

/// The keys of Mayhew's law (`mayhew`); defaults `c = 1`, `k_omega = 2` (times I),
/// `delta = 0.11`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MayhewKeys {
    /// Name in tables and logs.
    pub label: Option<String>,
    /// Initial logic variable, +1 or -1.
    pub h0: Option<i8>,
    /// Hysteresis half-width.
    pub delta: Option<f64>,
    /// Attitude gain `c` [N m].
    pub c: Option<f64>,
    /// Damping `K_omega` [N m s/rad], symmetric positive-definite.
    pub k_omega: Option<MatrixSpec>,
}

/// The keys of Su's law (`hybrid_pid_like`); defaults `c_i = 0.1`, `c_d = 15`, `c_p = 25`,
/// `delta = 0.11`, `inertia_kg_m2` the plant's.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidLikeKeys {
    /// Name in tables and logs.
    pub label: Option<String>,
    /// Initial logic variable, +1 or -1.
    pub h0: Option<i8>,
    /// Hysteresis half-width.
    pub delta: Option<f64>,
    /// `C_i` [1/s], symmetric positive-definite.
    pub c_i: Option<MatrixSpec>,
    /// `C_d` [N m s/rad], symmetric positive-definite.
    pub c_d: Option<MatrixSpec>,
    /// `c_p` [N m].
    pub c_p: Option<f64>,
    /// The controller's model of the inertia [kg m^2].
    pub inertia_kg_m2: Option<MatrixSpec>,
}

/// The keys of the ANT-X hybrid PID (`antx_hybrid_pid`), every gain diagonal; defaults
/// `c_i = [18, 18, 0.003]`, `c_d = [0.1, 0.1, 0.2]`, `c_p = 0.008`, `delta = 0.11`,
/// `inertia_kg_m2` ANT-X's (3.7), `anti_windup = true`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AntxPidKeys {
    /// Name in tables and logs.
    pub label: Option<String>,
    /// Initial logic variable, +1 or -1.
    pub h0: Option<i8>,
    /// Hysteresis half-width.
    pub delta: Option<f64>,
    /// `C_i` (diagonal).
    pub c_i: Option<MatrixSpec>,
    /// `C_d` (diagonal).
    pub c_d: Option<MatrixSpec>,
    /// `c_p`.
    pub c_p: Option<f64>,
    /// The controller's model of the inertia [kg m^2] (diagonal).
    pub inertia_kg_m2: Option<MatrixSpec>,
    /// Conditional integration while saturated.
    pub anti_windup: Option<bool>,
}

/// Where an external controller plugs in: what it commands each rate-loop tick, and what
/// of ours runs inside. Widths and units in [`ExternalLevel::width`] and the module docs of
/// [`crate::sim::external`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExternalLevel {
    /// Normalized moments `[u_L, u_M, u_N]` in `[-1, 1]`: replaces the attitude law and the
    /// rate loop (on the quadrotor, mixed with the position loop's collective thrust).
    Moments,
    /// Body-rate setpoint `[p, q, r]` \[rad/s\] (FRD) and collective thrust (normalized,
    /// `[0, 1]` of `4 T_max`, PX4's convention): our PX4
    /// rate PID inside; the thrust replaces the position loop's on the quadrotor and is
    /// ignored by the attitude plants; a kinematic plant takes the rates directly.
    Rates,
    /// Attitude setpoint `[w, x, y, z]` (body -> NED) and normalized collective thrust: our
    /// cascade inside (PX4's baseline, or the hybrid with `delta`); on the quadrotor it
    /// replaces the position loop.
    Attitude,
    /// Motor thrusts `[T1, T2, T3, T4]` \[N\] (PX4 numbering) in `[0, T_max]`: the full
    /// quadrotor only, replacing everything of ours.
    Motors,
}

impl ExternalLevel {
    /// Every level.
    pub const ALL: [Self; 4] = [Self::Moments, Self::Rates, Self::Attitude, Self::Motors];

    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Moments => "moments",
            Self::Rates => "rates",
            Self::Attitude => "attitude",
            Self::Motors => "motors",
        }
    }

    /// Values per vehicle of a command at this level.
    pub fn width(&self) -> usize {
        match self {
            Self::Moments => 3,
            Self::Rates | Self::Motors => 4,
            Self::Attitude => 5,
        }
    }

    /// The name of each command value, in order (for errors and Python's docs).
    pub fn fields(&self) -> &'static [&'static str] {
        match self {
            Self::Moments => &["u_roll", "u_pitch", "u_yaw"],
            Self::Rates => &["p_rad_s", "q_rad_s", "r_rad_s", "thrust"],
            Self::Attitude => &["q_w", "q_x", "q_y", "q_z", "thrust"],
            Self::Motors => &["t1_n", "t2_n", "t3_n", "t4_n"],
        }
    }
}

impl fmt::Display for ExternalLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The keys of an external controller (`external`): `level` (required), and for the inner
/// loops of levels `rates` and `attitude` the cascades' keys with their defaults (a `delta`
/// makes the inner cascade of level `attitude` the hybrid one; without, PX4's baseline).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalKeys {
    /// Name in tables and logs; the name a binding is found by.
    pub label: Option<String>,
    /// Initial logic variable of the inner cascade, +1 or -1.
    pub h0: Option<i8>,
    /// Hysteresis half-width of the inner cascade (level `attitude` only).
    pub delta: Option<f64>,
    /// What the controller commands.
    pub level: Option<ExternalLevel>,
    /// Inner cascade: attitude gains [1/s].
    pub kp: Option<[f64; 3]>,
    /// Inner cascade: yaw weight in [0, 1].
    pub yaw_weight: Option<f64>,
    /// Inner cascade: rate setpoint limits [rad/s].
    pub rate_limit_rad_s: Option<[f64; 3]>,
    /// Inner rate PID P [1/(rad/s)].
    pub rate_p: Option<[f64; 3]>,
    /// Inner rate PID I [1/rad].
    pub rate_i: Option<[f64; 3]>,
    /// Inner rate PID D [1/(rad/s^2)].
    pub rate_d: Option<[f64; 3]>,
    /// Inner rate PID feed-forward [1/(rad/s)].
    pub rate_ff: Option<[f64; 3]>,
    /// Inner rate PID integrator limit.
    pub rate_integrator_limit: Option<[f64; 3]>,
}

impl ExternalKeys {
    const KEYS: &'static [&'static str] = &[
        "kind",
        "label",
        "h0",
        "delta",
        "level",
        "kp",
        "yaw_weight",
        "rate_limit_rad_s",
        "rate_p",
        "rate_i",
        "rate_d",
        "rate_ff",
        "rate_integrator_limit",
    ];

    /// The inner loops' keys as the cascades'.
    fn cascade_keys(&self) -> CascadeKeys {
        CascadeKeys {
            label: None,
            h0: self.h0,
            delta: self.delta,
            kp: self.kp,
            yaw_weight: self.yaw_weight,
            rate_limit_rad_s: self.rate_limit_rad_s,
            rate_p: self.rate_p,
            rate_i: self.rate_i,
            rate_d: self.rate_d,
            rate_ff: self.rate_ff,
            rate_integrator_limit: self.rate_integrator_limit,
        }
    }
}

impl CascadeKeys {
    const KEYS: &'static [&'static str] = &[
        "kind",
        "label",
        "h0",
        "delta",
        "kp",
        "yaw_weight",
        "rate_limit_rad_s",
        "rate_p",
        "rate_i",
        "rate_d",
        "rate_ff",
        "rate_integrator_limit",
    ];
}

impl MayhewKeys {
    const KEYS: &'static [&'static str] = &["kind", "label", "h0", "delta", "c", "k_omega"];
}

impl PidLikeKeys {
    const KEYS: &'static [&'static str] = &[
        "kind",
        "label",
        "h0",
        "delta",
        "c_i",
        "c_d",
        "c_p",
        "inertia_kg_m2",
    ];
}

impl AntxPidKeys {
    const KEYS: &'static [&'static str] = &[
        "kind",
        "label",
        "h0",
        "delta",
        "c_i",
        "c_d",
        "c_p",
        "inertia_kg_m2",
        "anti_windup",
    ];
}

/// `[[controllers]]`: one controller to run on the scenario, tagged by `kind`; each law has
/// its own keys (unknown ones rejected, naming the law), every one optional with the
/// thesis' value as default. `label`, `h0` (+1 or -1, default +1) and `delta` are common.
///
/// Deserializing reads the entry as a table, takes `kind` and reads the rest as that law's
/// keys; an error names the key inside the entry (see `fields.rs`) so that the scenario
/// parser reports its full path and line.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ControllerSpec {
    /// PX4's cascade.
    Baseline(CascadeKeys),
    /// The hybrid kinematic cascade.
    Hybrid(CascadeKeys),
    /// The continuous cascade.
    Continuous(CascadeKeys),
    /// Mayhew's hybrid torque law.
    Mayhew(MayhewKeys),
    /// Su's hybrid PID-like law.
    HybridPidLike(PidLikeKeys),
    /// The ANT-X hybrid PID.
    AntxHybridPid(AntxPidKeys),
    /// A controller outside the engine.
    External(ExternalKeys),
}

/// The common keys of an entry, whatever its law.
macro_rules! common {
    ($spec:expr, $k:ident => $e:expr) => {
        match $spec {
            ControllerSpec::Baseline($k)
            | ControllerSpec::Hybrid($k)
            | ControllerSpec::Continuous($k) => $e,
            ControllerSpec::Mayhew($k) => $e,
            ControllerSpec::HybridPidLike($k) => $e,
            ControllerSpec::AntxHybridPid($k) => $e,
            ControllerSpec::External($k) => $e,
        }
    };
}

impl ControllerSpec {
    /// An entry of this kind with every key at its default.
    pub fn of_kind(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::Baseline => Self::Baseline(CascadeKeys::default()),
            ControllerKind::Hybrid => Self::Hybrid(CascadeKeys::default()),
            ControllerKind::Continuous => Self::Continuous(CascadeKeys::default()),
            ControllerKind::Mayhew => Self::Mayhew(MayhewKeys::default()),
            ControllerKind::HybridPidLike => Self::HybridPidLike(PidLikeKeys::default()),
            ControllerKind::AntxHybridPid => Self::AntxHybridPid(AntxPidKeys::default()),
            ControllerKind::External => Self::External(ExternalKeys::default()),
        }
    }

    /// Which law.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Self::Baseline(_) => ControllerKind::Baseline,
            Self::Hybrid(_) => ControllerKind::Hybrid,
            Self::Continuous(_) => ControllerKind::Continuous,
            Self::Mayhew(_) => ControllerKind::Mayhew,
            Self::HybridPidLike(_) => ControllerKind::HybridPidLike,
            Self::AntxHybridPid(_) => ControllerKind::AntxHybridPid,
            Self::External(_) => ControllerKind::External,
        }
    }

    /// The label as written.
    pub fn label(&self) -> Option<&str> {
        common!(self, k => k.label.as_deref())
    }

    /// Set the label.
    pub fn set_label(&mut self, label: impl Into<String>) {
        let label = label.into();
        common!(self, k => k.label = Some(label));
    }

    /// The initial logic variable as written.
    pub fn h0(&self) -> Option<i8> {
        common!(self, k => k.h0)
    }

    /// The hysteresis half-width as written.
    pub fn delta(&self) -> Option<f64> {
        common!(self, k => k.delta)
    }

    /// Set the hysteresis half-width (refused later by the laws without one).
    pub fn set_delta(&mut self, delta: f64) {
        common!(self, k => k.delta = Some(delta));
    }

    /// The initial logic variable, checked (+1 by default).
    pub fn logic_var(&self) -> Result<LogicVar, Problem> {
        match self.h0().unwrap_or(1) {
            1 => Ok(LogicVar::Pos),
            -1 => Ok(LogicVar::Neg),
            other => Err(problem("h0", format!("must be 1 or -1 (got {other})"))),
        }
    }

    /// Validate into a core config: every key checked, defaults the thesis'. Field names in
    /// the error are the entry's keys (`kp[2]`), to be prefixed by the caller.
    pub fn config(&self, context: &LawContext) -> Result<ControllerConfig, Problem> {
        match self {
            Self::Baseline(k) | Self::Hybrid(k) | Self::Continuous(k) => {
                cascade(self.kind(), k, context)
            }
            Self::Mayhew(k) => mayhew(k),
            Self::HybridPidLike(k) => hybrid_pid_like(k, context),
            Self::AntxHybridPid(k) => antx_hybrid_pid(k),
            Self::External(k) => external(k, context),
        }
    }
}

/// What a law's validation may need beyond its keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawContext {
    /// Rate-loop ticks per attitude-loop tick (the cascades' divider).
    pub attitude_divider: u32,
    /// The plant's inertia [kg m^2], the default model of Su's law.
    pub plant_inertia: Option<Matrix3<f64>>,
}

impl LawContext {
    /// The context of a scenario's plant and schedule.
    pub fn of(plant: &Plant, timing: &Timing) -> Self {
        Self {
            attitude_divider: timing.attitude_divider / timing.rate_divider,
            plant_inertia: plant.inertia().map(|j| *j.matrix()),
        }
    }
}

// ------------------------------------------------------------------ validation, per law

fn hysteresis(delta: Option<f64>) -> Result<SignRule<f64>, Problem> {
    Ok(SignRule::Hysteresis {
        delta: non_negative("delta", delta.unwrap_or(THESIS_DELTA))?,
    })
}

fn no_hysteresis(kind: ControllerKind, delta: Option<f64>) -> Result<(), Problem> {
    match delta {
        Some(_) => Err(problem("delta", format!("`{kind}` has no hysteresis"))),
        None => Ok(()),
    }
}

fn v3(key: &str, v: Option<[f64; 3]>, default: Vector3<f64>) -> Result<Vector3<f64>, Problem> {
    v.map_or(Ok(default), |v| vector3(key, v))
}

/// The cascades' core fields and their keys.
const CASCADE_FIELDS: &CoreFields = &[
    ("attitude.kp", "kp", false),
    ("attitude.yaw_weight", "yaw_weight", false),
    ("attitude.rate_limit", "rate_limit_rad_s", false),
    ("attitude.sign_rule.delta", "delta", false),
    ("rate.gain_p", "rate_p", false),
    ("rate.gain_i", "rate_i", false),
    ("rate.gain_d", "rate_d", false),
    ("rate.gain_ff", "rate_ff", false),
    ("rate.integrator_limit", "rate_integrator_limit", false),
    ("attitude_divider", "attitude_divider", false),
    ("divider", "attitude_divider", false),
];

fn cascade(
    kind: ControllerKind,
    k: &CascadeKeys,
    context: &LawContext,
) -> Result<ControllerConfig, Problem> {
    let rule = match kind {
        ControllerKind::Hybrid => hysteresis(k.delta)?,
        ControllerKind::Baseline => {
            no_hysteresis(kind, k.delta).map(|()| SignRule::Px4Canonical)?
        }
        _ => no_hysteresis(kind, k.delta).map(|()| SignRule::continuous())?,
    };
    let d = CascadeConfig::thesis(rule);
    let config = CascadeConfig {
        attitude: AttitudeConfig {
            kp: v3("kp", k.kp, d.attitude.kp)?,
            yaw_weight: finite("yaw_weight", k.yaw_weight.unwrap_or(d.attitude.yaw_weight))?,
            rate_limit: v3(
                "rate_limit_rad_s",
                k.rate_limit_rad_s,
                d.attitude.rate_limit,
            )?,
            sign_rule: rule,
        },
        rate: RatePidConfig {
            gain_p: v3("rate_p", k.rate_p, d.rate.gain_p)?,
            gain_i: v3("rate_i", k.rate_i, d.rate.gain_i)?,
            gain_d: v3("rate_d", k.rate_d, d.rate.gain_d)?,
            gain_ff: v3("rate_ff", k.rate_ff, d.rate.gain_ff)?,
            integrator_limit: v3(
                "rate_integrator_limit",
                k.rate_integrator_limit,
                d.rate.integrator_limit,
            )?,
        },
        attitude_divider: context.attitude_divider,
    };
    config
        .validate()
        .map_err(|e| core_error(e, CASCADE_FIELDS))?;
    Ok(ControllerConfig::Cascade(config))
}

fn external(k: &ExternalKeys, context: &LawContext) -> Result<ControllerConfig, Problem> {
    let level = k.level.ok_or_else(|| {
        problem(
            "level",
            "missing: say what the controller commands (moments, rates, attitude or motors)",
        )
    })?;
    if k.delta.is_some() && level != ExternalLevel::Attitude {
        return Err(problem(
            "delta",
            format!(
                "only level `attitude` has an inner cascade with a sign rule (this is `{level}`)"
            ),
        ));
    }
    let inner_kind = match k.delta {
        Some(_) => ControllerKind::Hybrid,
        None => ControllerKind::Baseline,
    };
    let ControllerConfig::Cascade(inner) = cascade(inner_kind, &k.cascade_keys(), context)? else {
        unreachable!("cascade() gives a cascade")
    };
    Ok(ControllerConfig::External(ExternalConfig { level, inner }))
}

const MAYHEW_FIELDS: &CoreFields = &[
    ("torque.c", "c", false),
    ("torque.k_omega", "k_omega", true),
    ("torque.sign_rule.delta", "delta", false),
];

fn mayhew(k: &MayhewKeys) -> Result<ControllerConfig, Problem> {
    let d = MayhewConfig::thesis();
    let config = MayhewConfig {
        c: positive("c", k.c.unwrap_or(d.c))?,
        k_omega: k
            .k_omega
            .map(|m| spd("k_omega", &m))
            .transpose()?
            .unwrap_or(d.k_omega),
        sign_rule: hysteresis(k.delta)?,
    };
    config
        .validate()
        .map_err(|e| core_error(e, MAYHEW_FIELDS))?;
    Ok(ControllerConfig::Mayhew(config))
}

const PID_LIKE_FIELDS: &CoreFields = &[
    ("su.inertia", "inertia_kg_m2", true),
    ("su.c_i", "c_i", true),
    ("su.c_d", "c_d", true),
    ("su.c_p", "c_p", false),
    ("su.sign_rule.delta", "delta", false),
];

fn hybrid_pid_like(k: &PidLikeKeys, context: &LawContext) -> Result<ControllerConfig, Problem> {
    let d = HybridPidLikeConfig::thesis();
    let inertia = match k.inertia_kg_m2 {
        Some(m) => spd("inertia_kg_m2", &m)?,
        None => context.plant_inertia.ok_or_else(|| {
            problem(
                "inertia_kg_m2",
                "missing: the plant has no inertia to default to",
            )
        })?,
    };
    let matrix = |key: &str, m: Option<MatrixSpec>, default: Matrix3<f64>| {
        m.map(|m| spd(key, &m))
            .transpose()
            .map(|o| o.unwrap_or(default))
    };
    let config = HybridPidLikeConfig {
        inertia,
        c_i: matrix("c_i", k.c_i, d.c_i)?,
        c_d: matrix("c_d", k.c_d, d.c_d)?,
        c_p: positive("c_p", k.c_p.unwrap_or(d.c_p))?,
        sign_rule: hysteresis(k.delta)?,
    };
    config
        .validate()
        .map_err(|e| core_error(e, PID_LIKE_FIELDS))?;
    Ok(ControllerConfig::HybridPidLike(config))
}

const ANTX_PID_FIELDS: &CoreFields = &[
    ("antx.inertia", "inertia_kg_m2", false),
    ("antx.c_i", "c_i", false),
    ("antx.c_d", "c_d", false),
    ("antx.c_p", "c_p", false),
    ("antx.sign_rule.delta", "delta", false),
];

fn antx_hybrid_pid(k: &AntxPidKeys) -> Result<ControllerConfig, Problem> {
    let d = AntxHybridPidConfig::antx();
    let diag = |key: &str, m: Option<MatrixSpec>, default: Vector3<f64>| {
        m.map(|m| diagonal(key, &m))
            .transpose()
            .map(|o| o.unwrap_or(default))
    };
    let config = AntxHybridPidConfig {
        inertia: diag("inertia_kg_m2", k.inertia_kg_m2, d.inertia)?,
        c_i: diag("c_i", k.c_i, d.c_i)?,
        c_d: diag("c_d", k.c_d, d.c_d)?,
        c_p: positive("c_p", k.c_p.unwrap_or(d.c_p))?,
        sign_rule: hysteresis(k.delta)?,
        anti_windup: k.anti_windup.unwrap_or(d.anti_windup),
    };
    config
        .validate()
        .map_err(|e| core_error(e, ANTX_PID_FIELDS))?;
    Ok(ControllerConfig::AntxHybridPid(config))
}

// ------------------------------------------------------------------ validated entry

/// A controller ready to build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerConfig {
    /// Baseline, hybrid or continuous cascade.
    Cascade(CascadeConfig<f64>),
    /// Mayhew's law.
    Mayhew(MayhewConfig<f64>),
    /// Su's law.
    HybridPidLike(HybridPidLikeConfig<f64>),
    /// The ANT-X hybrid PID.
    AntxHybridPid(AntxHybridPidConfig<f64>),
    /// A controller outside the engine.
    External(ExternalConfig),
}

/// A validated external controller entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalConfig {
    /// What it commands.
    pub level: ExternalLevel,
    /// The inner loops of levels `rates` (its rate PID) and `attitude` (the whole cascade).
    pub inner: CascadeConfig<f64>,
}

impl ControllerConfig {
    /// What the controller commands on this plant: the one place this is decided. A
    /// cascade drives a kinematic plant with its rate setpoint (its attitude law alone) and
    /// any other plant with normalized moments.
    pub fn command_on(&self, plant: &Plant) -> CommandKind {
        match self {
            Self::Cascade(_) if matches!(plant, Plant::Kinematic) => CommandKind::Rate,
            Self::Cascade(_) | Self::AntxHybridPid(_) => CommandKind::Moments,
            Self::Mayhew(_) | Self::HybridPidLike(_) => CommandKind::Torque,
            Self::External(e) => match (e.level, plant) {
                (ExternalLevel::Motors, _) => CommandKind::MotorThrusts,
                (ExternalLevel::Rates | ExternalLevel::Attitude, Plant::Kinematic) => {
                    CommandKind::Rate
                }
                _ => CommandKind::Moments,
            },
        }
    }

    /// The sign rule in force.
    pub fn sign_rule(&self) -> SignRule<f64> {
        match self {
            Self::Cascade(c) => c.attitude.sign_rule,
            Self::Mayhew(c) => c.sign_rule,
            Self::HybridPidLike(c) => c.sign_rule,
            Self::AntxHybridPid(c) => c.sign_rule,
            Self::External(e) => e.inner.attitude.sign_rule,
        }
    }
}

/// Whether `plant` takes what a law commands: the same kind, or torques on a moment plant
/// with a torque scale (the engine divides by it). The error says why not.
pub fn check_command(kind: ControllerKind, out: CommandKind, plant: &Plant) -> Result<(), String> {
    if out == CommandKind::MotorThrusts {
        return match plant {
            Plant::Quadrotor(_) => Ok(()),
            _ => Err(format!(
                "`{kind}` at level `motors` needs the full quadrotor, but the plant takes {}",
                plant.input()
            )),
        };
    }
    let identified = matches!(plant, Plant::AntxIdentified(_));
    let torque_on_moments =
        out == CommandKind::Torque && plant.input() == CommandKind::Moments && !identified;
    if out == plant.input() || torque_on_moments {
        return Ok(());
    }
    // The identified ANT-X model maps moments to angular acceleration directly: it has no
    // torque per unit moment.
    let hint = if identified {
        " (the identified ANT-X model has no torque scale: use model = \"physical\" or a rigid_body plant)"
    } else {
        ""
    };
    Err(format!(
        "`{kind}` gives {out}, but the plant takes {}{hint}",
        plant.input()
    ))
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
        match self.config.sign_rule() {
            SignRule::Hysteresis { delta }
                if self.kind.has_delta() || self.kind == ControllerKind::External =>
            {
                Some(delta)
            }
            _ => None,
        }
    }
}

impl ControllerSpec {
    /// This entry validated for `plant` and the schedule: its config, its initial `h`, and
    /// whether the plant takes its command; problems name the entry's keys (`kp[2]`, or
    /// `kind` for a command the plant does not take).
    pub fn setup(&self, plant: &Plant, timing: &Timing) -> Result<ControllerSetup, Problem> {
        let kind = self.kind();
        let h0 = self.logic_var()?;
        let config = self.config(&LawContext::of(plant, timing))?;
        check_command(kind, config.command_on(plant), plant).map_err(|r| problem("kind", r))?;
        Ok(ControllerSetup {
            label: self.label().unwrap_or(kind.name()).to_string(),
            kind,
            h0,
            config,
        })
    }
}

/// Validate entry `i` of a scenario's controllers for its plant and schedule; problems name
/// `controllers[i].KEY`.
pub(crate) fn controller(
    i: usize,
    spec: &ControllerSpec,
    plant: &Plant,
    timing: &Timing,
) -> Result<ControllerSetup, Problem> {
    spec.setup(plant, timing)
        .map_err(|p| problem(format!("controllers[{i}].{}", p.field), p.reason))
}

/// Make labels unique: a repeated label gets `-2`, `-3`, ...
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

// ------------------------------------------------------------------ reading an entry

impl EntryVariant for ControllerKind {
    fn all() -> &'static [Self] {
        &Self::FILE_KINDS
    }

    fn keys(&self) -> &'static [&'static str] {
        ControllerKind::keys(self)
    }

    fn refusal(&self, _key: &str) -> String {
        format!("not a parameter of `{self}`")
    }
}

impl<'de> Deserialize<'de> for ControllerSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let mut entry = toml::Table::deserialize(deserializer)?;
        let kind: ControllerKind = read_tag(&entry, "kind")?;
        check_keys(&entry, kind)?;
        entry.remove("kind");
        Ok(match kind {
            ControllerKind::Baseline => Self::Baseline(read_keys(entry)?),
            ControllerKind::Hybrid => Self::Hybrid(read_keys(entry)?),
            ControllerKind::Continuous => Self::Continuous(read_keys(entry)?),
            ControllerKind::Mayhew => Self::Mayhew(read_keys(entry)?),
            ControllerKind::HybridPidLike => Self::HybridPidLike(read_keys(entry)?),
            ControllerKind::AntxHybridPid => Self::AntxHybridPid(read_keys(entry)?),
            ControllerKind::External => Self::External(read_keys(entry)?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The key lists the parser uses are the keys serde reads, law by law.
    #[test]
    fn every_law_lists_exactly_its_serde_keys() {
        for kind in ControllerKind::FILE_KINDS {
            let toml::Value::Table(all) =
                toml::Value::try_from(ControllerSpec::of_kind(kind)).expect("a spec serializes")
            else {
                panic!("not a table");
            };
            assert_eq!(
                all.keys().collect::<Vec<_>>(),
                ["kind"],
                "{kind}: defaults are empty"
            );
            for key in &kind.keys()[1..] {
                let mut entry = toml::Table::new();
                entry.insert("kind".into(), kind.name().into());
                let value: toml::Value = match *key {
                    "label" => "x".into(),
                    "level" => "moments".into(),
                    "h0" => 1.into(),
                    "anti_windup" => true.into(),
                    "delta" | "yaw_weight" | "c" | "c_p" | "c_i" | "c_d" | "k_omega"
                    | "inertia_kg_m2" => 0.5.into(),
                    _ => toml::Value::Array(vec![1.0.into(); 3]),
                };
                entry.insert((*key).into(), value);
                let spec: ControllerSpec = toml::Value::Table(entry)
                    .try_into()
                    .unwrap_or_else(|e| panic!("{kind}.{key}: {e}"));
                let back = toml::Value::try_from(&spec).unwrap();
                assert!(back.get(key).is_some(), "{kind}.{key} is read and written");
            }
        }
    }
}
