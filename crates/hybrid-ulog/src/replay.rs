//! Replay a PX4 flight log's attitude loop, open loop: the logged attitude and attitude
//! setpoint, paired the way the firmware's `mc_att_control` saw them, through the law that
//! firmware ran (with the log's own gains, changes in flight included), compared with the
//! rate setpoints PX4 logged; then the same inputs through hybrid-core's baseline and its
//! hybrid law (hysteresis `delta`), to show where and how much the hybrid would have acted
//! differently.
//!
//! Which law and which pairing each PX4 version follows is worked out in
//! `docs/design/px4-attitude-versions.md`; [`Semantics`] names the three cases and
//! [`detect`] picks one from the log. The laws run in `f32`, PX4's arithmetic.
//!
//! Pairing, for each logged `vehicle_rates_setpoint` sample at `t` (its publication time):
//! - the attitude is the last `vehicle_attitude` logged at or before `t` (the one that
//!   woke the loop when it was logged: the logger subsamples, so it can be older; every
//!   sample carries that age);
//! - the setpoint is the last `vehicle_attitude_setpoint` at or before `t`, except for
//!   [`Semantics::QuaternionV1_11`] in Stabilized (manual attitude control), where it is the
//!   last one strictly before the attitude (that firmware copies the setpoint before it
//!   generates its own, so it uses each generated setpoint one tick late);
//! - with the quaternion law, an estimator reset between the setpoint and the attitude
//!   (`quat_reset_counter` changed) rotates the setpoint by the attitude's `delta_q_reset`,
//!   as PX4 does;
//! - samples where the attitude law did not run, or not alone, are left out:
//!   `vehicle_control_mode`'s attitude flag off, rattitude or the yaw-rate override on, or
//!   `vehicle_status` not a hovering rotary wing (quaternion law); `nav_state` ACRO,
//!   TERMINATION, OFFBOARD or RATTITUDE (legacy law, whose logs lack the flags);
//! - samples with an attitude, setpoint or logged rate that is not finite, or a quaternion
//!   of zero norm, are left out and counted.

use crate::legacy::{LegacyConfig, legacy_rate_setpoint};
use crate::{Px4Version, Topic, Ulog};
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{
    AttitudeConfig, AttitudeLaw, AttitudeLawState, AttitudeSetpoint, LogicVar, SamplePeriod,
    SignRule,
};
use std::collections::BTreeMap;

/// The topics a replay reads (instance 0 of each).
pub const REPLAY_TOPICS: &[&str] = &[
    "vehicle_attitude",
    "vehicle_attitude_setpoint",
    "vehicle_rates_setpoint",
    "vehicle_control_mode",
    "vehicle_status",
];

/// A rate setpoint within this of PX4's counts as agreeing [rad/s].
pub const AGREEMENT_TOLERANCE_RAD_S: f64 = 1e-3;

/// Which semantics of `mc_att_control` a log's firmware followed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Semantics {
    /// PX4 v1.13 on (v1.15 cited; the timing of v1.13-v1.14 not checked): the quaternion
    /// law with `MC_YAW_WEIGHT`, hybrid-core's baseline; the setpoint used as soon as it is
    /// published.
    Quaternion,
    /// PX4 v1.11 and v1.12 (v1.11.2 cited): the same law; the setpoint copied at the start
    /// of each tick, one tick late when the controller generates it (Stabilized).
    QuaternionV1_11,
    /// PX4 up to v1.7 (v1.6.2 and late-2016 master cited): the rotation-matrix law
    /// ([`crate::legacy`]); no hybrid-core law reproduces it.
    LegacyDcm,
}

impl Semantics {
    /// Every semantics, for option parsing.
    pub const ALL: [Semantics; 3] = [Self::Quaternion, Self::QuaternionV1_11, Self::LegacyDcm];

    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Quaternion => "quaternion",
            Self::QuaternionV1_11 => "quaternion-v1.11",
            Self::LegacyDcm => "legacy-dcm",
        }
    }

    /// The semantics called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// What it means, in a line.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Quaternion => "quaternion law (PX4 v1.13+), setpoint used when published",
            Self::QuaternionV1_11 => {
                "quaternion law (PX4 v1.11-v1.12), setpoint used one tick late in Stabilized"
            }
            Self::LegacyDcm => "rotation-matrix law (PX4 <= v1.7), not hybrid-core's baseline",
        }
    }

    fn is_legacy(self) -> bool {
        self == Self::LegacyDcm
    }
}

impl serde::Serialize for Semantics {
    /// As its [`Semantics::name`].
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The semantics [`detect`] chose and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Detection {
    /// The semantics (the nearest one when `unsupported`).
    pub semantics: Semantics,
    /// Why, in a sentence.
    pub reason: String,
    /// Set when the log's firmware ran a law none of the semantics reproduces: what differs.
    pub unsupported: Option<String>,
}

/// The semantics of a log's firmware: from `ver_sw_release` when the log has one (up to
/// v1.7 legacy; v1.8-v1.10 unsupported: their quaternion law took its yaw weight from
/// `MC_YAW_P / mean(MC_ROLL_P, MC_PITCH_P)`, had no `MC_YAW_WEIGHT` and, in v1.8, a gained
/// feed-forward; v1.11-v1.12 [`Semantics::QuaternionV1_11`]; later
/// [`Semantics::Quaternion`]), otherwise from its parameters (`MC_YAW_WEIGHT` came with the
/// v1.11 law).
pub fn detect(log: &Ulog) -> Detection {
    let has_weight = log.parameters.contains_key("MC_YAW_WEIGHT");
    match log.px4_version() {
        Some(
            v @ Px4Version {
                major: 1, minor, ..
            },
        ) => {
            let semantics = match minor {
                0..=7 => Semantics::LegacyDcm,
                8..=12 => Semantics::QuaternionV1_11,
                _ => Semantics::Quaternion,
            };
            let unsupported = (8..=10).contains(&minor).then(|| {
                format!(
                    "PX4 {v} ran a quaternion law with the yaw weight MC_YAW_P / mean(MC_ROLL_P, \
                     MC_PITCH_P) instead of MC_YAW_WEIGHT, which no replay semantics reproduces"
                )
            });
            Detection {
                semantics,
                reason: format!("ver_sw_release is {v}"),
                unsupported,
            }
        }
        other => {
            let semantics = if has_weight {
                Semantics::Quaternion
            } else {
                Semantics::LegacyDcm
            };
            let what = other.map_or_else(
                || "no ver_sw_release".to_string(),
                |v| format!("ver_sw_release {v} is not a 1.x release"),
            );
            Detection {
                semantics,
                reason: format!(
                    "{what}; {} MC_YAW_WEIGHT",
                    if has_weight { "has" } else { "no" }
                ),
                unsupported: None,
            }
        }
    }
}

/// How to replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayOptions {
    /// Hysteresis half-width of the hybrid law (dimensionless, `>= 0`).
    pub delta: f64,
    /// The semantics to replay with (`None`: [`detect`]ed).
    pub semantics: Option<Semantics>,
    /// A sample's inputs count as *fresh* when both the attitude and the setpoint are at
    /// most this much older than its rate setpoint \[s\] (default 5 ms, about a tick of a
    /// 200-250 Hz loop): then they are most likely the inputs PX4 used, and the replay
    /// should match (at 250 Hz an unlogged attitude can still come between).
    pub fresh_age_s: f64,
    /// Replay a truncated log (one that ends partway through a record) up to its last
    /// whole record; refused otherwise.
    pub allow_truncated: bool,
}

impl Default for ReplayOptions {
    /// The thesis' `delta = 0.11`, the detected semantics.
    fn default() -> Self {
        Self {
            delta: 0.11,
            semantics: None,
            fresh_age_s: 0.005,
            allow_truncated: false,
        }
    }
}

/// Why a log cannot be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// Topics or fields the replay needs are not in the log.
    #[error("replaying {file}: the log lacks {}", missing.join(", "))]
    Missing {
        /// The file.
        file: String,
        /// `topic` or `topic.field`.
        missing: Vec<String>,
    },
    /// Parameters the law needs are not in the log.
    #[error("replaying {file}: the log lacks the parameters {} ({semantics} semantics)", missing.join(", "))]
    MissingParameters {
        /// The file.
        file: String,
        /// The semantics' name.
        semantics: &'static str,
        /// Their names.
        missing: Vec<String>,
    },
    /// A parameter the law needs is out of its range.
    #[error("replaying {file}: parameter {name} = {value} {problem}")]
    BadParameter {
        /// The file.
        file: String,
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// What is wrong.
        problem: &'static str,
    },
    /// No rate setpoint sample could be replayed.
    #[error("replaying {file}: no sample to replay ({reason})")]
    NoSamples {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// The log's firmware ran a law no semantics reproduces.
    #[error("replaying {file}: {reason}; pass a semantics to replay it anyway")]
    Unsupported {
        /// The file.
        file: String,
        /// What differs.
        reason: String,
    },
    /// The log ends partway through a record.
    #[error(
        "replaying {file}: the log is truncated (it ends partway through a record); allow \
         truncated logs to replay the part before it"
    )]
    Truncated {
        /// The file.
        file: String,
    },
    /// `delta` out of range.
    #[error("delta must be finite and >= 0, not {0}")]
    BadDelta(f64),
    /// The fresh-input age out of range.
    #[error("the fresh-input age must be finite and >= 0 s, not {0}")]
    BadFreshAge(f64),
}

/// One replayed sample (the time of a logged `vehicle_rates_setpoint`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReplaySample {
    /// Log time of the rate setpoint \[us\] (PX4's clock: since boot, or Unix time in SITL).
    pub t_us: u64,
    /// How much older the attitude used is \[us\].
    pub attitude_age_us: u64,
    /// How much older the setpoint used is \[us\].
    pub setpoint_age_us: u64,
    /// The attitude used, body -> NED (`w, x, y, z`).
    pub q: [f64; 4],
    /// The setpoint used (after any reset rotation), body -> NED.
    pub q_d: [f64; 4],
    /// Its yaw-rate feed-forward (`yaw_sp_move_rate`) \[rad/s\].
    pub yaw_rate: f64,
    /// PX4's logged rate setpoint (roll, pitch, yaw) \[rad/s\].
    pub logged: [f64; 3],
    /// The replay of the firmware's own law \[rad/s\].
    pub replayed: [f64; 3],
    /// hybrid-core's baseline with the same gains \[rad/s\] (= `replayed` for the quaternion
    /// semantics; the quaternion law with `w = 1` on a legacy log).
    pub baseline: [f64; 3],
    /// hybrid-core's hybrid law with the same gains \[rad/s\].
    pub hybrid: [f64; 3],
    /// The baseline's sign (`canonical()`'s, +1 or -1).
    pub baseline_sign: i8,
    /// The hybrid's logic variable `h` after this tick.
    pub hybrid_h: i8,
    /// Whether `h` jumped this tick.
    pub hybrid_jumped: bool,
    /// The scalar part `eta_e` of the error quaternion `q_d^-1 (x) q`.
    pub eta_e: f64,
}

/// Error statistics of one axis against a reference \[rad/s\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AxisStats {
    /// Median of the absolute error.
    pub median: f64,
    /// 95th percentile (linear interpolation, as numpy's default).
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Share of samples within [`AGREEMENT_TOLERANCE_RAD_S`] (0-1).
    pub within_tolerance: f64,
}

/// Per-axis statistics (roll, pitch, yaw).
pub type Agreement = [AxisStats; 3];

/// What the hybrid law did differently from the baseline on the same inputs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HybridDifference {
    /// Its `delta`.
    pub delta: f64,
    /// Samples where `h` differs from the baseline's sign.
    pub samples_sign_differs: usize,
    /// Log times of the first and last of them \[s\].
    pub sign_differs_span_s: Option<(f64, f64)>,
    /// Jumps of `h`.
    pub hybrid_jumps: u32,
    /// Sign changes of the baseline.
    pub baseline_sign_changes: u32,
    /// Samples where some axis differs by more than [`AGREEMENT_TOLERANCE_RAD_S`].
    pub samples_rate_differs: usize,
    /// `|hybrid - baseline|` per axis.
    pub rate_difference: Agreement,
    /// The hybrid against PX4's log.
    pub against_log: Agreement,
    /// Largest attitude error in the replay, `2 acos|eta_e|` \[deg\].
    pub max_error_deg: f64,
}

/// A replayed log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Replay {
    /// The file.
    pub file: String,
    /// `ver_sw_release`, when the log has one.
    pub px4_version: Option<String>,
    /// `ver_sw` (the firmware's git hash).
    pub ver_sw: Option<String>,
    /// `SYS_AUTOSTART`.
    pub airframe: Option<f64>,
    /// False when the log was truncated (replayed up to its last whole record).
    pub complete: bool,
    /// The semantics detected.
    pub detected: Detection,
    /// The semantics replayed with (the detected one unless asked otherwise).
    pub semantics: Semantics,
    /// Rate setpoint samples in the log.
    pub rates_samples: usize,
    /// Those left out because the attitude law did not run, or did not alone (rattitude,
    /// the yaw-rate override, fixed-wing flight).
    pub skipped_inactive: usize,
    /// Those left out because no attitude or setpoint came before them.
    pub skipped_no_input: usize,
    /// Those left out because an input or the logged rate was not finite, or a quaternion
    /// had zero norm.
    pub skipped_bad_input: usize,
    /// Parameter changes in flight applied.
    pub parameter_changes: usize,
    /// Median and 95th percentile of the attitude's age \[ms\].
    pub attitude_age_ms: (f64, f64),
    /// Median and 95th percentile of the setpoint's age \[ms\].
    pub setpoint_age_ms: (f64, f64),
    /// The replay of the firmware's law against PX4's log, every sample.
    pub agreement: Agreement,
    /// The fresh-input age used \[s\] ([`ReplayOptions::fresh_age_s`]).
    pub fresh_age_s: f64,
    /// Samples whose inputs are fresh.
    pub fresh_samples: usize,
    /// The agreement on those (`None` when there is none).
    pub fresh_agreement: Option<Agreement>,
    /// The hybrid law against the baseline.
    pub hybrid: HybridDifference,
    /// Every replayed sample, in time order (not in the JSON summary).
    #[serde(skip)]
    pub samples: Vec<ReplaySample>,
}

/// Replay `log` (read with at least [`REPLAY_TOPICS`]).
pub fn replay(log: &Ulog, options: &ReplayOptions) -> Result<Replay, ReplayError> {
    if !(options.delta.is_finite() && options.delta >= 0.0) {
        return Err(ReplayError::BadDelta(options.delta));
    }
    if !(options.fresh_age_s.is_finite() && options.fresh_age_s >= 0.0) {
        return Err(ReplayError::BadFreshAge(options.fresh_age_s));
    }
    if !log.complete && !options.allow_truncated {
        return Err(ReplayError::Truncated {
            file: log.file.clone(),
        });
    }
    let detected = detect(log);
    if let (None, Some(reason)) = (options.semantics, &detected.unsupported) {
        return Err(ReplayError::Unsupported {
            file: log.file.clone(),
            reason: reason.clone(),
        });
    }
    let semantics = options.semantics.unwrap_or(detected.semantics);
    let inputs = Inputs::from_log(log, semantics)?;
    let mut params = ParameterTimeline::new(log, semantics)?;
    params.advance(0);
    let mut laws = Laws::new(&params.current, semantics, options.delta as f32, log)?;

    let rates = &inputs.rates;
    let (mut skipped_inactive, mut skipped_no_input, mut skipped_bad_input) = (0, 0, 0);
    let mut samples = Vec::with_capacity(rates.timestamp_us.len());
    let mut first = true;
    for (k, &t) in rates.timestamp_us.iter().enumerate() {
        let mode = inputs.mode_at(t, semantics);
        let Some(pair) = inputs.pair(t, semantics, &mode) else {
            skipped_no_input += 1;
            continue;
        };
        if !mode.attitude_law_runs {
            skipped_inactive += 1;
            continue;
        }
        let logged = [rates.roll[k], rates.pitch[k], rates.yaw[k]];
        // A NaN yaw rate is PX4's "none" (the feed-forward is dropped); anything else that
        // is not finite is a damaged sample.
        if !(usable(&pair.q) && usable(&pair.q_d))
            || pair.yaw_rate.is_infinite()
            || logged.iter().any(|v| !v.is_finite())
        {
            skipped_bad_input += 1;
            continue;
        }
        if params.advance(t) {
            laws.retune(&params.current, log)?;
        }
        if first {
            laws.start(&pair);
            first = false;
        }
        samples.push(laws.step(t, &pair, &mode, logged));
    }
    if samples.is_empty() {
        return Err(ReplayError::NoSamples {
            file: log.file.clone(),
            reason: format!(
                "{} rate setpoints: {skipped_inactive} while the attitude law was off, \
                 {skipped_no_input} before the first attitude and setpoint, \
                 {skipped_bad_input} with inputs that are not finite",
                rates.timestamp_us.len()
            ),
        });
    }
    let agreement = agreement(&samples, |s| (s.replayed, s.logged));
    let fresh_us = (options.fresh_age_s * 1e6).min(u64::MAX as f64) as u64;
    let fresh: Vec<ReplaySample> = samples
        .iter()
        .filter(|s| s.attitude_age_us <= fresh_us && s.setpoint_age_us <= fresh_us)
        .copied()
        .collect();
    let fresh_agreement =
        (!fresh.is_empty()).then(|| crate::replay::agreement(&fresh, |s| (s.replayed, s.logged)));
    let hybrid = hybrid_difference(&samples, options.delta);
    let ms = |f: fn(&ReplaySample) -> u64| {
        let v: Vec<f64> = samples.iter().map(|s| f(s) as f64 * 1e-3).collect();
        (percentile(&v, 0.5), percentile(&v, 0.95))
    };
    Ok(Replay {
        file: log.file.clone(),
        px4_version: log.px4_version().map(|v| v.to_string()),
        ver_sw: log.info.get("ver_sw").cloned(),
        airframe: log.parameter("SYS_AUTOSTART"),
        complete: log.complete,
        detected,
        semantics,
        rates_samples: rates.timestamp_us.len(),
        skipped_inactive,
        skipped_no_input,
        skipped_bad_input,
        parameter_changes: params.applied,
        attitude_age_ms: ms(|s| s.attitude_age_us),
        setpoint_age_ms: ms(|s| s.setpoint_age_us),
        agreement,
        fresh_age_s: options.fresh_age_s,
        fresh_samples: fresh.len(),
        fresh_agreement,
        hybrid,
        samples,
    })
}

// ---------------------------------------------------------------------------------------
// Inputs: the topics as sorted columns, and the pairing.

/// A topic's columns in time order.
struct Columns {
    timestamp_us: Vec<u64>,
    values: BTreeMap<&'static str, Vec<f64>>,
}

impl Columns {
    /// The fields `required` (all or an error listing those missing, as `topic.field`) and
    /// `optional` of `topic`, sorted by time (appended sections may be out of order).
    fn take(
        topic: &Topic,
        required: &[&'static str],
        optional: &[&'static str],
        missing: &mut Vec<String>,
    ) -> Option<Self> {
        let absent: Vec<String> = required
            .iter()
            .filter(|f| topic.field(f).is_none())
            .map(|f| format!("{}.{f}", topic.name))
            .collect();
        if !absent.is_empty() {
            missing.extend(absent);
            return None;
        }
        let mut order: Vec<usize> = (0..topic.len()).collect();
        order.sort_by_key(|&i| topic.timestamp_us[i]);
        let mut values = BTreeMap::new();
        for &f in required.iter().chain(optional) {
            if let Some(col) = topic.field(f) {
                values.insert(f, order.iter().map(|&i| col[i]).collect());
            }
        }
        Some(Self {
            timestamp_us: order.iter().map(|&i| topic.timestamp_us[i]).collect(),
            values,
        })
    }

    fn get(&self, field: &str, i: usize) -> Option<f64> {
        self.values.get(field).map(|c| c[i])
    }

    /// The last sample at or before `t` (`strict`: before).
    fn last_before(&self, t: u64, strict: bool) -> Option<usize> {
        let n = self
            .timestamp_us
            .partition_point(|&s| if strict { s < t } else { s <= t });
        n.checked_sub(1)
    }

    fn quaternion(&self, prefix: &str, i: usize) -> Option<[f64; 4]> {
        let mut q = [0.0; 4];
        for (j, v) in q.iter_mut().enumerate() {
            *v = self.get(&format!("{prefix}[{j}]"), i)?;
        }
        Some(q)
    }
}

struct Rates {
    timestamp_us: Vec<u64>,
    roll: Vec<f64>,
    pitch: Vec<f64>,
    yaw: Vec<f64>,
}

struct Inputs {
    attitude: Columns,
    setpoint: Columns,
    rates: Rates,
    control_mode: Option<Columns>,
    status: Option<Columns>,
}

/// The inputs of one tick.
struct Pair {
    t_attitude: u64,
    t_setpoint: u64,
    q: [f64; 4],
    q_d: [f64; 4],
    yaw_rate: f64,
}

/// The mode flags that matter at one tick.
struct Mode {
    attitude_law_runs: bool,
    /// Quaternion law: the controller makes its own setpoint (Stabilized: manual attitude
    /// control without altitude, velocity or position control).
    generates_setpoint: bool,
    /// Legacy law: the auto limits apply (velocity or auto control without manual).
    auto_limits: bool,
}

impl Inputs {
    fn from_log(log: &Ulog, semantics: Semantics) -> Result<Self, ReplayError> {
        let mut missing = Vec::new();
        let mut topic = |name: &str| {
            let t = log.topic(name, 0);
            if t.is_none() {
                missing.push(name.to_string());
            }
            t
        };
        let (att, sp, rates) = (
            topic("vehicle_attitude"),
            topic("vehicle_attitude_setpoint"),
            topic("vehicle_rates_setpoint"),
        );
        let q = &["q[0]", "q[1]", "q[2]", "q[3]"];
        let reset = &[
            "quat_reset_counter",
            "delta_q_reset[0]",
            "delta_q_reset[1]",
            "delta_q_reset[2]",
            "delta_q_reset[3]",
        ];
        let attitude = att.and_then(|t| Columns::take(t, q, reset, &mut missing));
        let setpoint = sp.and_then(|t| {
            Columns::take(
                t,
                &["q_d[0]", "q_d[1]", "q_d[2]", "q_d[3]"],
                &["yaw_sp_move_rate"],
                &mut missing,
            )
        });
        let rates =
            rates.and_then(|t| Columns::take(t, &["roll", "pitch", "yaw"], &[], &mut missing));
        let control_mode = match semantics {
            Semantics::LegacyDcm => None,
            _ => log.topic("vehicle_control_mode", 0).and_then(|t| {
                Columns::take(
                    t,
                    &["flag_control_attitude_enabled"],
                    &[
                        "flag_control_yawrate_override_enabled",
                        "flag_control_rattitude_enabled",
                        "flag_control_manual_enabled",
                        "flag_control_altitude_enabled",
                        "flag_control_velocity_enabled",
                        "flag_control_position_enabled",
                    ],
                    &mut missing,
                )
            }),
        };
        let status = log.topic("vehicle_status", 0).and_then(|t| {
            Columns::take(
                t,
                &[],
                &[
                    "nav_state",
                    "vehicle_type",
                    "is_rotary_wing",
                    "in_transition_mode",
                ],
                &mut Vec::new(),
            )
        });
        match (attitude, setpoint, rates) {
            (Some(attitude), Some(setpoint), Some(rates)) if missing.is_empty() => {
                let col = |f: &str| rates.values.get(f).cloned().unwrap_or_default();
                Ok(Self {
                    rates: Rates {
                        roll: col("roll"),
                        pitch: col("pitch"),
                        yaw: col("yaw"),
                        timestamp_us: rates.timestamp_us,
                    },
                    attitude,
                    setpoint,
                    control_mode,
                    status,
                })
            }
            _ => Err(ReplayError::Missing {
                file: log.file.clone(),
                missing,
            }),
        }
    }

    /// The attitude and setpoint the law used for the rate setpoint published at `t`.
    fn pair(&self, t: u64, semantics: Semantics, mode: &Mode) -> Option<Pair> {
        let a = self.attitude.last_before(t, false)?;
        let t_attitude = self.attitude.timestamp_us[a];
        let s = match semantics {
            Semantics::QuaternionV1_11 if mode.generates_setpoint => {
                self.setpoint.last_before(t_attitude, true)?
            }
            _ => self.setpoint.last_before(t, false)?,
        };
        let t_setpoint = self.setpoint.timestamp_us[s];
        let q = self.attitude.quaternion("q", a)?;
        let mut q_d = self.setpoint.quaternion("q_d", s)?;
        if !semantics.is_legacy() {
            // An estimator reset after the setpoint: PX4 turns the held setpoint with it.
            let counter = |i: usize| self.attitude.get("quat_reset_counter", i);
            // The attitude the setpoint met first (the first one when it came before any).
            let before = self.attitude.last_before(t_setpoint, false).or(Some(0));
            if let (Some(now), Some(then)) = (counter(a), before.and_then(counter))
                && now != then
                && let Some(dq) = self.attitude.quaternion("delta_q_reset", a)
            {
                q_d = quat_mul(dq, q_d);
            }
        }
        let yaw_rate = self.setpoint.get("yaw_sp_move_rate", s).unwrap_or(0.0);
        Some(Pair {
            t_attitude,
            t_setpoint,
            q,
            q_d,
            yaw_rate,
        })
    }

    fn mode_at(&self, t: u64, semantics: Semantics) -> Mode {
        let status = |field: &str| {
            self.status
                .as_ref()
                .and_then(|s| s.last_before(t, false).and_then(|i| s.get(field, i)))
        };
        if semantics.is_legacy() {
            // PX4 v1.6's commander: the attitude law is off in ACRO (10) and TERMINATION
            // (13); OFFBOARD (14) may be rates only and RATTITUDE (16) skips it above its
            // threshold. The auto rate limits apply with auto control and no manual one.
            let nav = status("nav_state");
            let runs = !matches!(nav, Some(n) if [10.0, 13.0, 14.0, 16.0].contains(&n));
            let auto = matches!(nav, Some(n)
                if [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 12.0, 17.0, 18.0, 19.0, 20.0].contains(&n));
            return Mode {
                attitude_law_runs: runs,
                generates_setpoint: false,
                auto_limits: auto,
            };
        }
        let flag = |field: &str| {
            self.control_mode
                .as_ref()
                .and_then(|m| m.last_before(t, false).and_then(|i| m.get(field, i)))
                .map(|v| v != 0.0)
        };
        // Only a hovering rotary wing runs the multicopter law (v1.11.2 `:297-303`).
        let rotary = match (status("vehicle_type"), status("is_rotary_wing")) {
            (Some(kind), _) => kind == 1.0,
            (None, Some(r)) => r != 0.0,
            (None, None) => true,
        };
        let hovering = rotary && status("in_transition_mode").is_none_or(|v| v == 0.0);
        let runs = flag("flag_control_attitude_enabled") != Some(false)
            && flag("flag_control_rattitude_enabled") != Some(true)
            && flag("flag_control_yawrate_override_enabled") != Some(true)
            && hovering;
        let generates_setpoint = flag("flag_control_manual_enabled").unwrap_or(true)
            && !flag("flag_control_altitude_enabled").unwrap_or(false)
            && !flag("flag_control_velocity_enabled").unwrap_or(false)
            && !flag("flag_control_position_enabled").unwrap_or(false);
        Mode {
            attitude_law_runs: runs,
            generates_setpoint,
            auto_limits: false,
        }
    }
}

/// A quaternion the laws can take: finite, of norm well above zero.
fn usable(q: &[f64; 4]) -> bool {
    q.iter().all(|v| v.is_finite()) && q.iter().map(|v| v * v).sum::<f64>() > 1e-12
}

/// `a (x) b` for `w, x, y, z` arrays.
fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let p = Quaternion::new(a[0], a[1], a[2], a[3]) * Quaternion::new(b[0], b[1], b[2], b[3]);
    [p.w, p.i, p.j, p.k]
}

// ---------------------------------------------------------------------------------------
// Parameters over time.

/// The law's parameters, in SI units.
#[derive(Debug, Clone, Copy)]
struct Gains {
    kp: [f64; 3],
    yaw_weight: f64,
    rate_limit: [f64; 3],
    /// Legacy only: `MC_YAWRAUTO_MAX` \[rad/s\] and `MC_YAW_FF`.
    yaw_auto_limit: f64,
    yaw_ff: f64,
}

/// The parameters at the current tick: the log's start values with the changes before it
/// applied, one pass over the changes for the whole replay.
struct ParameterTimeline<'a> {
    /// The values now.
    current: BTreeMap<&'a str, f64>,
    /// Changes of the parameters the law reads, in log order (`after_us` nondecreasing).
    changes: Vec<(u64, &'a str, f64)>,
    /// Changes applied so far.
    applied: usize,
}

const AXES: [&str; 3] = ["ROLL", "PITCH", "YAW"];

impl<'a> ParameterTimeline<'a> {
    fn names(semantics: Semantics) -> Vec<String> {
        let mut names: Vec<String> = AXES.iter().map(|a| format!("MC_{a}_P")).collect();
        names.extend(AXES.iter().map(|a| format!("MC_{a}RATE_MAX")));
        match semantics {
            Semantics::LegacyDcm => {
                names.extend(["MC_ROLL_TC", "MC_PITCH_TC", "MC_YAW_FF"].map(String::from));
            }
            _ => names.push("MC_YAW_WEIGHT".into()),
        }
        names
    }

    fn new(log: &'a Ulog, semantics: Semantics) -> Result<Self, ReplayError> {
        let names = Self::names(semantics);
        let missing: Vec<String> = names
            .iter()
            .filter(|n| log.parameter(n).is_none())
            .cloned()
            .collect();
        if !missing.is_empty() {
            return Err(ReplayError::MissingParameters {
                file: log.file.clone(),
                semantics: semantics.name(),
                missing,
            });
        }
        let read = |n: &str| {
            names.iter().any(|m| m == n) || (semantics.is_legacy() && n == "MC_YAWRAUTO_MAX")
        };
        let current = log
            .parameters
            .iter()
            .filter(|(k, _)| read(k))
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let changes = log
            .parameter_changes
            .iter()
            .filter(|c| read(&c.name))
            .map(|c| (c.after_us, c.name.as_str(), c.value))
            .collect();
        Ok(Self {
            current,
            changes,
            applied: 0,
        })
    }

    /// Apply the changes that precede a tick at `t` (a change logged after the sample at
    /// `after_us` applies to later ticks); whether any was.
    fn advance(&mut self, t: u64) -> bool {
        let before = self.applied;
        while let Some(&(after, name, value)) = self.changes.get(self.applied) {
            if after >= t {
                break;
            }
            self.current.insert(name, value);
            self.applied += 1;
        }
        self.applied != before
    }
}

fn gains(p: &BTreeMap<&str, f64>, semantics: Semantics, file: &str) -> Result<Gains, ReplayError> {
    let get = |n: &str| p.get(n).copied().unwrap_or(f64::NAN);
    let bad = |name: &str, value: f64, problem| ReplayError::BadParameter {
        file: file.into(),
        name: name.into(),
        value,
        problem,
    };
    let mut kp = AXES.map(|a| get(&format!("MC_{a}_P")));
    for (a, k) in AXES.iter().zip(&kp) {
        if !(k.is_finite() && *k >= 0.0) {
            return Err(bad(&format!("MC_{a}_P"), *k, "is not a finite gain >= 0"));
        }
    }
    let mut rate_limit = [0.0; 3];
    for (i, a) in AXES.iter().enumerate() {
        let name = format!("MC_{a}RATE_MAX");
        let v = get(&name);
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(&name, v, "is not a rate limit > 0 [deg/s]"));
        }
        rate_limit[i] = (v as f32).to_radians() as f64;
    }
    let mut g = Gains {
        kp,
        yaw_weight: 1.0,
        rate_limit,
        yaw_auto_limit: rate_limit[2],
        yaw_ff: 0.0,
    };
    match semantics {
        Semantics::LegacyDcm => {
            for (i, a) in ["ROLL", "PITCH"].iter().enumerate() {
                let name = format!("MC_{a}_TC");
                let tc = get(&name);
                if !(tc.is_finite() && tc > 0.0) {
                    return Err(bad(&name, tc, "is not a time constant > 0 [s]"));
                }
                kp[i] = (kp[i] as f32 * (0.2f32 / tc as f32)) as f64;
            }
            g.kp = kp;
            g.yaw_ff = get("MC_YAW_FF");
            if !g.yaw_ff.is_finite() {
                return Err(bad("MC_YAW_FF", g.yaw_ff, "is not finite"));
            }
            let auto = get("MC_YAWRAUTO_MAX");
            if auto.is_finite() && auto > 0.0 {
                g.yaw_auto_limit = (auto as f32).to_radians() as f64;
            }
        }
        _ => {
            let w = get("MC_YAW_WEIGHT");
            if !w.is_finite() {
                return Err(bad("MC_YAW_WEIGHT", w, "is not finite"));
            }
            // PX4 clamps it to [0, 1].
            g.yaw_weight = w.clamp(0.0, 1.0);
        }
    }
    Ok(g)
}

// ---------------------------------------------------------------------------------------
// The laws.

struct Laws {
    semantics: Semantics,
    file: String,
    gains: Gains,
    baseline: AttitudeLaw<f32>,
    hybrid: AttitudeLaw<f32>,
    delta: f32,
}

fn unit(q: [f64; 4]) -> UnitQuaternion<f32> {
    UnitQuaternion::new_unchecked(Quaternion::new(
        q[0] as f32,
        q[1] as f32,
        q[2] as f32,
        q[3] as f32,
    ))
}

fn widen(v: Vector3<f32>) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

impl Laws {
    fn configs(gains: &Gains, delta: f32) -> (AttitudeConfig<f32>, AttitudeConfig<f32>) {
        let v = |a: [f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
        let baseline = AttitudeConfig {
            kp: v(gains.kp),
            yaw_weight: gains.yaw_weight as f32,
            rate_limit: v(gains.rate_limit),
            sign_rule: SignRule::Px4Canonical,
        };
        let hybrid = AttitudeConfig {
            sign_rule: SignRule::Hysteresis { delta },
            ..baseline
        };
        (baseline, hybrid)
    }

    fn new(
        params: &BTreeMap<&str, f64>,
        semantics: Semantics,
        delta: f32,
        log: &Ulog,
    ) -> Result<Self, ReplayError> {
        let gains = gains(params, semantics, &log.file)?;
        let (b, h) = Self::configs(&gains, delta);
        // The period only matters to the core's own bookkeeping, not to this P law.
        let period = SamplePeriod::new(0.004f32).map_err(|_| ReplayError::BadDelta(0.0))?;
        let law = |c| {
            AttitudeLaw::new(c, period).map_err(|e| ReplayError::BadParameter {
                file: log.file.clone(),
                name: e.to_string(),
                value: f64::NAN,
                problem: "is out of range for the attitude law",
            })
        };
        Ok(Self {
            semantics,
            file: log.file.clone(),
            gains,
            baseline: law(b)?,
            hybrid: law(h)?,
            delta,
        })
    }

    fn retune(&mut self, params: &BTreeMap<&str, f64>, log: &Ulog) -> Result<(), ReplayError> {
        self.gains = gains(params, self.semantics, &log.file)?;
        let (b, h) = Self::configs(&self.gains, self.delta);
        let bad = |e: hybrid_core::ConfigError| ReplayError::BadParameter {
            file: self.file.clone(),
            name: e.to_string(),
            value: f64::NAN,
            problem: "is out of range for the attitude law",
        };
        self.baseline.set_config(b).map_err(bad)?;
        self.hybrid.set_config(h).map_err(bad)
    }

    /// Start the hybrid with `h` the sign of the first error's scalar part (no jump at the
    /// first sample).
    fn start(&mut self, pair: &Pair) {
        let e = unit(pair.q).inverse().quaternion() * unit(pair.q_d).quaternion();
        let h = if e.w < 0.0 {
            LogicVar::Neg
        } else {
            LogicVar::Pos
        };
        self.hybrid.reset(AttitudeLawState::new(h));
    }

    fn step(&mut self, t: u64, pair: &Pair, mode: &Mode, logged: [f64; 3]) -> ReplaySample {
        let q = unit(pair.q);
        let setpoint = AttitudeSetpoint {
            q_wb: unit(pair.q_d),
            yaw_rate: pair.yaw_rate as f32,
        };
        let legacy_setpoint = AttitudeSetpoint {
            yaw_rate: 0.0,
            ..setpoint
        };
        // On a legacy log our laws get no feed-forward (that law's is weighted and gained
        // differently): the comparison is of the sign rule alone.
        let ours = if self.semantics.is_legacy() {
            &legacy_setpoint
        } else {
            &setpoint
        };
        let b = self.baseline.step(&q, ours);
        let h = self.hybrid.step(&q, ours);
        let replayed = if self.semantics.is_legacy() {
            let mut rate_limit = self.gains.rate_limit;
            if mode.auto_limits {
                rate_limit[2] = self.gains.yaw_auto_limit;
            }
            let v = |a: [f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
            let config = LegacyConfig {
                att_p: v(self.gains.kp),
                rate_limit: v(rate_limit),
                yaw_ff: self.gains.yaw_ff as f32,
            };
            legacy_rate_setpoint(&q, &setpoint.q_wb, setpoint.yaw_rate, &config)
                .map_or([f64::NAN; 3], |o| widen(o.rate_sp_b))
        } else {
            widen(b.rate_sp_b)
        };
        let sign = |v: LogicVar| if v == LogicVar::Pos { 1 } else { -1 };
        ReplaySample {
            t_us: t,
            attitude_age_us: t.saturating_sub(pair.t_attitude),
            setpoint_age_us: t.saturating_sub(pair.t_setpoint),
            q: pair.q,
            q_d: pair.q_d,
            yaw_rate: pair.yaw_rate,
            logged,
            replayed,
            baseline: widen(b.rate_sp_b),
            hybrid: widen(h.rate_sp_b),
            baseline_sign: sign(b.h),
            hybrid_h: sign(h.h),
            hybrid_jumped: h.jumped,
            eta_e: f64::from(h.q_e.w),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Statistics.

/// The `p` quantile (0-1) of `values` by linear interpolation between order statistics
/// (numpy's default); NaN for none. NaNs sort last.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let x = p.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

fn axis_stats(errors: &[f64]) -> AxisStats {
    let within = errors
        .iter()
        .filter(|e| **e <= AGREEMENT_TOLERANCE_RAD_S)
        .count();
    AxisStats {
        median: percentile(errors, 0.5),
        p95: percentile(errors, 0.95),
        max: errors.iter().copied().fold(0.0, f64::max),
        within_tolerance: within as f64 / errors.len().max(1) as f64,
    }
}

/// Per-axis statistics of `|a - b|` over `samples`, with `(a, b) = pick(sample)`; a
/// non-finite difference counts as an infinite error.
fn agreement(
    samples: &[ReplaySample],
    pick: impl Fn(&ReplaySample) -> ([f64; 3], [f64; 3]),
) -> Agreement {
    std::array::from_fn(|axis| {
        let errors: Vec<f64> = samples
            .iter()
            .map(|s| {
                let (a, b) = pick(s);
                let e = (a[axis] - b[axis]).abs();
                if e.is_nan() { f64::INFINITY } else { e }
            })
            .collect();
        axis_stats(&errors)
    })
}

fn hybrid_difference(samples: &[ReplaySample], delta: f64) -> HybridDifference {
    let differs: Vec<&ReplaySample> = samples
        .iter()
        .filter(|s| s.hybrid_h != s.baseline_sign)
        .collect();
    let secs = |s: &ReplaySample| s.t_us as f64 * 1e-6;
    let baseline_sign_changes = samples
        .windows(2)
        .filter(|w| w[0].baseline_sign != w[1].baseline_sign)
        .count();
    let max_error_deg = samples
        .iter()
        .map(|s| (2.0 * s.eta_e.abs().min(1.0).acos()).to_degrees())
        .fold(0.0, f64::max);
    HybridDifference {
        delta,
        samples_sign_differs: differs.len(),
        sign_differs_span_s: differs
            .first()
            .zip(differs.last())
            .map(|(a, b)| (secs(a), secs(b))),
        hybrid_jumps: samples.iter().filter(|s| s.hybrid_jumped).count() as u32,
        baseline_sign_changes: baseline_sign_changes as u32,
        samples_rate_differs: samples
            .iter()
            .filter(|s| {
                (0..3).any(|i| (s.hybrid[i] - s.baseline[i]).abs() > AGREEMENT_TOLERANCE_RAD_S)
            })
            .count(),
        rate_difference: agreement(samples, |s| (s.hybrid, s.baseline)),
        against_log: agreement(samples, |s| (s.hybrid, s.logged)),
        max_error_deg,
    }
}

// ---------------------------------------------------------------------------------------
// The report.

/// An error in rad/s, compactly (`1.5e-8`, `0.0152`).
fn rad_s(x: f64) -> String {
    if !x.is_finite() {
        "inf".into()
    } else if x == 0.0 {
        "0".into()
    } else if x < 1e-3 {
        format!("{x:.1e}")
    } else {
        format!("{x:.4}")
    }
}

fn percent(share: f64) -> String {
    format!("{:.1} %", share * 100.0)
}

/// The report `hybrid replay` prints and `ha.replay(...).table` holds: a heading, the
/// agreement table (per axis, every sample and the fresh ones) and the hybrid's differences.
pub fn table(r: &Replay) -> String {
    use comfy_table::{CellAlignment, Table, presets};
    use std::fmt::Write;
    let mut out = String::new();
    let version = r.px4_version.as_deref().unwrap_or("no ver_sw_release");
    let sw = r.ver_sw.as_deref().unwrap_or("?");
    let airframe = r.airframe.map_or_else(|| "?".into(), |a| format!("{a}"));
    let _ = writeln!(
        out,
        "{}: PX4 {version} (ver_sw {sw}), SYS_AUTOSTART {airframe}{}",
        r.file,
        if r.complete {
            ""
        } else {
            " (truncated: replayed up to its last whole record)"
        }
    );
    let chosen = if r.semantics == r.detected.semantics {
        format!("detected: {}", r.detected.reason)
    } else {
        format!(
            "asked for; detected {} ({})",
            r.detected.semantics.name(),
            r.detected.reason
        )
    };
    let _ = writeln!(
        out,
        "semantics {} ({chosen}): {}",
        r.semantics.name(),
        r.semantics.describe()
    );
    let _ = writeln!(
        out,
        "{} rate setpoints, {} replayed ({} with the attitude law off or overridden, {} before \
         the first inputs, {} with inputs not finite; {} parameter changes applied); input age \
         median / p95: attitude {:.2} / {:.2} ms, setpoint {:.2} / {:.2} ms",
        r.rates_samples,
        r.samples.len(),
        r.skipped_inactive,
        r.skipped_no_input,
        r.skipped_bad_input,
        r.parameter_changes,
        r.attitude_age_ms.0,
        r.attitude_age_ms.1,
        r.setpoint_age_ms.0,
        r.setpoint_age_ms.1,
    );
    let _ = writeln!(out);
    let fresh_ms = r.fresh_age_s * 1e3;
    let _ = writeln!(
        out,
        "Replay of the firmware's law against PX4's logged rate setpoint, |replay - log| [rad/s]; \
         fresh: attitude and setpoint at most {fresh_ms} ms old ({} samples)",
        r.fresh_samples
    );
    let mut t = Table::new();
    t.load_preset(presets::ASCII_MARKDOWN);
    t.set_header([
        "axis",
        "median",
        "p95",
        "max",
        "within 1e-3",
        "fresh median",
        "fresh p95",
        "fresh within 1e-3",
    ]);
    for (i, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let a = &r.agreement[i];
        let mut row = vec![
            axis.to_string(),
            rad_s(a.median),
            rad_s(a.p95),
            rad_s(a.max),
            percent(a.within_tolerance),
        ];
        match &r.fresh_agreement {
            Some(f) => row.extend([
                rad_s(f[i].median),
                rad_s(f[i].p95),
                percent(f[i].within_tolerance),
            ]),
            None => row.extend(["-".to_string(), "-".into(), "-".into()]),
        }
        t.add_row(row);
    }
    for c in 1..8 {
        if let Some(col) = t.column_mut(c) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
    let _ = writeln!(out, "{t}");
    let h = &r.hybrid;
    let _ = writeln!(out);
    let span = h.sign_differs_span_s.map_or_else(String::new, |(a, b)| {
        format!(" (log time {a:.3} to {b:.3} s)")
    });
    let _ = writeln!(
        out,
        "Hybrid law (delta {}) on the same inputs, against hybrid-core's baseline{}: h differs from \
         the baseline's sign on {} of {} samples{span}; {} jumps of h, {} sign changes of the \
         baseline; rate setpoints differ by more than 1e-3 rad/s on {} samples; largest attitude \
         error {:.1} deg",
        h.delta,
        if r.semantics.is_legacy() {
            " (the quaternion law with this log's gains, w = 1, no feed-forward)"
        } else {
            ""
        },
        h.samples_sign_differs,
        r.samples.len(),
        h.hybrid_jumps,
        h.baseline_sign_changes,
        h.samples_rate_differs,
        h.max_error_deg,
    );
    let mut t = Table::new();
    t.load_preset(presets::ASCII_MARKDOWN);
    t.set_header([
        "axis",
        "|hybrid - baseline| median",
        "p95",
        "max",
        "hybrid vs log within 1e-3",
    ]);
    for (i, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let d = &h.rate_difference[i];
        t.add_row([
            axis.to_string(),
            rad_s(d.median),
            rad_s(d.p95),
            rad_s(d.max),
            percent(h.against_log[i].within_tolerance),
        ]);
    }
    for c in 1..5 {
        if let Some(col) = t.column_mut(c) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
    let _ = write!(out, "{t}");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(release: Option<u32>, parameters: &[&str]) -> Ulog {
        Ulog {
            file: "x.ulg".into(),
            complete: true,
            info: release
                .map(|r| ("ver_sw_release".to_string(), r.to_string()))
                .into_iter()
                .collect(),
            multi_info: BTreeMap::new(),
            parameters: parameters.iter().map(|p| (p.to_string(), 1.0)).collect(),
            parameter_changes: Vec::new(),
            topics: Vec::new(),
            available: BTreeMap::new(),
        }
    }

    #[test]
    fn the_semantics_follow_the_version_then_the_parameters() {
        let cases = [
            (
                Some(0x0106_0000),
                Semantics::LegacyDcm,
                "ver_sw_release is v1.6.0",
            ),
            (
                Some(0x0107_04FF),
                Semantics::LegacyDcm,
                "ver_sw_release is v1.7.4",
            ),
            (
                Some(0x010B_0200),
                Semantics::QuaternionV1_11,
                "ver_sw_release is v1.11.2",
            ),
            (
                Some(0x010C_03FF),
                Semantics::QuaternionV1_11,
                "ver_sw_release is v1.12.3",
            ),
            (
                Some(0x010D_00FF),
                Semantics::Quaternion,
                "ver_sw_release is v1.13.0",
            ),
            (
                Some(0x010F_0000),
                Semantics::Quaternion,
                "ver_sw_release is v1.15.0",
            ),
        ];
        for (release, semantics, reason) in cases {
            // The version wins over the parameters.
            let d = detect(&log(release, &["MC_YAW_WEIGHT"]));
            assert_eq!((d.semantics, d.reason.as_str()), (semantics, reason));
            assert!(d.unsupported.is_none());
        }
        // v1.8-v1.10: a law none of the semantics reproduces; refused unless one is asked for.
        for release in [0x0108_00FF, 0x0109_0200, 0x010A_01FF] {
            let d = detect(&log(Some(release), &[]));
            let why = d.unsupported.expect("unsupported");
            assert!(
                why.contains("MC_YAW_P / mean(MC_ROLL_P, MC_PITCH_P)"),
                "{why}"
            );
            let e = replay(&log(Some(release), &[]), &ReplayOptions::default()).unwrap_err();
            assert!(matches!(e, ReplayError::Unsupported { .. }), "{e}");
            assert!(
                e.to_string()
                    .ends_with("pass a semantics to replay it anyway"),
                "{e}"
            );
        }
        let d = detect(&log(None, &["MC_ROLL_TC"]));
        assert_eq!(d.semantics, Semantics::LegacyDcm);
        assert_eq!(d.reason, "no ver_sw_release; no MC_YAW_WEIGHT");
        let d = detect(&log(None, &["MC_YAW_WEIGHT"]));
        assert_eq!(d.semantics, Semantics::Quaternion);
        // A release that is not 1.x (a fork's numbering) falls back to the parameters.
        let d = detect(&log(Some(0x0200_0000), &[]));
        assert_eq!(d.semantics, Semantics::LegacyDcm);
        assert!(
            d.reason
                .starts_with("ver_sw_release v2.0.0 is not a 1.x release")
        );
        for s in Semantics::ALL {
            assert_eq!(Semantics::from_name(s.name()), Some(s));
        }
    }

    #[test]
    fn percentiles_interpolate_like_numpy() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(percentile(&v, 0.5), 2.5);
        assert!((percentile(&v, 0.95) - 3.85).abs() < 1e-12);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 1.0), 4.0);
        assert!(percentile(&[], 0.5).is_nan());
    }
}
