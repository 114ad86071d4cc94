//! `[disturbances]` as written (units in the key names, unknown keys refused) and its
//! validation into [`Disturbances`]; problems name `disturbances.KEY`.
//!
//! ```toml
//! [disturbances.wind]                  # quadrotor: acts through its drag (give one in [plant])
//! mean_ned_m_s = [3, 0, 0]             # steady wind, the air's velocity, NED
//! turbulence = "moderate"              # light | moderate | severe (MIL-F-8785C W20 = 15, 30, 45 kt)
//! # wind_speed_20ft_m_s = 10           # or W20 itself
//! # altitude_m = 1.5                   # default the start's height, -z (at least 10 ft in the model)
//! # turbulence_airspeed_m_s = 3        # frozen-turbulence speed V, default max(|mean|, 1)
//! [[disturbances.wind.gusts]]          # 1-cosine
//! start_s = 2.0
//! duration_s = 1.0
//! amplitude_ned_m_s = [0, 3, 0]
//!
//! [[disturbances.force_ned_n]]         # quadrotor; kind = step | impulse | sine
//! kind = "step"
//! start_s = 1.0
//! end_s = 2.0                          # default: to the end
//! value = [0, 0.5, 0]
//! [[disturbances.torque_body_n_m]]
//! kind = "impulse"
//! start_s = 1.0
//! impulse_s = [0.001, 0, 0]            # value x s (N m s here), within one plant step
//! [[disturbances.torque_body_n_m]]
//! kind = "sine"
//! start_s = 0.0
//! amplitude = [0.0, 0.005, 0]
//! frequency_hz = 2.0
//! phase_deg = 0
//!
//! [disturbances.actuator]
//! delay_s = 0.004                      # added, a whole number of plant steps
//! moment_gain = [1, 1, 0.5]            # what each channel delivers
//! [[disturbances.actuator.motor_faults]]   # quadrotor
//! motor = 1                            # PX4 numbering, 1 to 4
//! efficiency = 0.7                     # 0: stopped
//! start_s = 1.0
//!
//! [disturbances.sensor]
//! gyro_bias_step_rad_s = [0.05, 0, 0]
//! gyro_bias_step_s = 1.0
//! attitude_outlier_probability = 0.01
//! attitude_outlier_deg = 30
//! [[disturbances.sensor.attitude_dropouts]]
//! start_s = 1.0
//! duration_s = 0.2
//!
//! [disturbances.mismatch]              # the plant's, against what the controllers assume
//! mass_scale = 1.2                     # quadrotor
//! inertia_scale = 1.3                  # or per axis [x, y, z]
//! motor_constant_scale = 0.9
//! ```

use crate::fields::{
    EntryVariant, Problem, check_keys, finite, non_negative, positive, problem, read_keys,
    read_tag, vector3,
};
use crate::model::disturbance::{
    ActuatorFaults, BiasStep, Disturbances, Gust, Mismatch, MotorFault, Outliers, Profile,
    SensorFaults, Wind,
};
use crate::model::turbulence::{DrydenParams, TurbulenceLevel};
use hybrid_core::nalgebra::Vector3;
use serde::{Deserialize, Deserializer, Serialize};

/// The turbulence key of `[disturbances.wind]`: a level, or `none`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceSpec {
    /// No turbulence.
    None,
    /// MIL-F-8785C light (W20 = 15 kt).
    Light,
    /// Moderate (30 kt).
    Moderate,
    /// Severe (45 kt).
    Severe,
}

/// `[disturbances.wind]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Steady wind, NED \[m/s\], default zero.
    pub mean_ned_m_s: Option<[f64; 3]>,
    /// Turbulence level, default none.
    pub turbulence: Option<TurbulenceSpec>,
    /// Or the wind speed at 20 ft `W20` \[m/s\] that sets the Dryden intensities.
    pub wind_speed_20ft_m_s: Option<f64>,
    /// Height above ground for the Dryden scales \[m\], default the start's `-z`.
    pub altitude_m: Option<f64>,
    /// Frozen-turbulence speed `V` \[m/s\], default `max(|mean|, 1)`.
    pub turbulence_airspeed_m_s: Option<f64>,
    /// 1-cosine gusts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gusts: Vec<GustSpec>,
}

/// `[[disturbances.wind.gusts]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustSpec {
    /// Start \[s\].
    pub start_s: f64,
    /// Duration \[s\].
    pub duration_s: f64,
    /// Peak velocity, NED \[m/s\].
    pub amplitude_ned_m_s: [f64; 3],
}

/// Which profile (the `kind` of a force or torque entry).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProfileKind {
    /// A step.
    Step,
    /// An impulse.
    Impulse,
    /// A sinusoid.
    Sine,
}

impl ProfileKind {
    /// Every kind.
    pub const ALL: [Self; 3] = [Self::Step, Self::Impulse, Self::Sine];

    /// The file name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Step => "step",
            Self::Impulse => "impulse",
            Self::Sine => "sine",
        }
    }
}

impl EntryVariant for ProfileKind {
    fn all() -> &'static [Self] {
        &Self::ALL
    }

    fn keys(&self) -> &'static [&'static str] {
        match self {
            Self::Step => &["kind", "start_s", "end_s", "value"],
            Self::Impulse => &["kind", "start_s", "impulse_s"],
            Self::Sine => &[
                "kind",
                "start_s",
                "end_s",
                "amplitude",
                "frequency_hz",
                "phase_deg",
            ],
        }
    }

    fn refusal(&self, key: &str) -> String {
        let holders: Vec<String> = Self::ALL
            .into_iter()
            .filter(|k| k.keys().contains(&key))
            .map(|k| format!("\"{}\"", k.name()))
            .collect();
        let verb = if holders.len() == 1 { "takes" } else { "take" };
        format!(
            "not a parameter of kind = \"{}\" (only {} {verb} it)",
            self.name(),
            holders.join(" or ")
        )
    }
}

/// `kind = "step"`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepKeys {
    /// Start \[s\].
    pub start_s: Option<f64>,
    /// End \[s\], default the end of the run.
    pub end_s: Option<f64>,
    /// The value (force \[N\] or torque \[N m\]).
    pub value: Option<[f64; 3]>,
}

/// `kind = "impulse"`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpulseKeys {
    /// When \[s\].
    pub start_s: Option<f64>,
    /// The impulse (value x s: \[N s\] or \[N m s\]).
    pub impulse_s: Option<[f64; 3]>,
}

/// `kind = "sine"`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineKeys {
    /// Start \[s\], default 0.
    pub start_s: Option<f64>,
    /// End \[s\], default the end of the run.
    pub end_s: Option<f64>,
    /// Amplitude (force \[N\] or torque \[N m\]).
    pub amplitude: Option<[f64; 3]>,
    /// Frequency \[Hz\].
    pub frequency_hz: Option<f64>,
    /// Phase \[deg\], default 0.
    pub phase_deg: Option<f64>,
}

/// A force or torque entry, tagged by `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ProfileSpec {
    /// A step.
    Step(StepKeys),
    /// An impulse.
    Impulse(ImpulseKeys),
    /// A sinusoid.
    Sine(SineKeys),
}

impl<'de> Deserialize<'de> for ProfileSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let mut entry = toml::Table::deserialize(deserializer)?;
        let kind: ProfileKind = read_tag(&entry, "kind")?;
        check_keys(&entry, kind)?;
        entry.remove("kind");
        Ok(match kind {
            ProfileKind::Step => Self::Step(read_keys(entry)?),
            ProfileKind::Impulse => Self::Impulse(read_keys(entry)?),
            ProfileKind::Sine => Self::Sine(read_keys(entry)?),
        })
    }
}

/// `[[disturbances.actuator.motor_faults]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorFaultSpec {
    /// The motor, PX4 numbering 1 to 4.
    pub motor: u32,
    /// Its thrust as a fraction of nominal, in `[0, 1]` (0: stopped).
    pub efficiency: f64,
    /// From \[s\], default 0.
    pub start_s: Option<f64>,
}

/// `[disturbances.actuator]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Added actuator delay \[s\], a whole number of plant steps.
    pub delay_s: Option<f64>,
    /// What each moment channel (roll, pitch, yaw) delivers, a scalar or per axis, default 1.
    pub moment_gain: Option<ScaleSpec>,
    /// Motor faults (quadrotor).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motor_faults: Vec<MotorFaultSpec>,
}

/// `[[disturbances.sensor.attitude_dropouts]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropoutSpec {
    /// Start \[s\].
    pub start_s: f64,
    /// Duration \[s\].
    pub duration_s: f64,
}

/// `[disturbances.sensor]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorFaultSpec {
    /// Gyro bias added at `gyro_bias_step_s`, body [rad/s].
    pub gyro_bias_step_rad_s: Option<[f64; 3]>,
    /// When the gyro bias step happens \[s\], default 0.
    pub gyro_bias_step_s: Option<f64>,
    /// Probability of an outlier per attitude sample, in `[0, 1]`.
    pub attitude_outlier_probability: Option<f64>,
    /// Size of an outlier: a rotation about a random axis \[deg\].
    pub attitude_outlier_deg: Option<f64>,
    /// Attitude dropouts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attitude_dropouts: Vec<DropoutSpec>,
}

/// A scale: one number, or one per body axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a number or three numbers")]
pub enum ScaleSpec {
    /// The same on every axis.
    All(f64),
    /// Per body axis (x, y, z).
    PerAxis([f64; 3]),
}

impl ScaleSpec {
    fn vector(&self) -> Vector3<f64> {
        match *self {
            Self::All(s) => Vector3::repeat(s),
            Self::PerAxis(v) => Vector3::from(v),
        }
    }
}

/// `[disturbances.mismatch]`: the plant's parameters against what the controllers assume.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MismatchSpec {
    /// Mass scale (quadrotor), default 1.
    pub mass_scale: Option<f64>,
    /// Inertia scale, a number or per body axis, default 1.
    pub inertia_scale: Option<ScaleSpec>,
    /// Motor constant scale (`K_T`, `K_Q`; on moment plants the moment effectiveness),
    /// default 1.
    pub motor_constant_scale: Option<f64>,
}

/// `[disturbances]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbancesSpec {
    /// Wind (quadrotor).
    pub wind: Option<WindSpec>,
    /// External forces, NED \[N\] (quadrotor).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub force_ned_n: Vec<ProfileSpec>,
    /// External torques, body FRD \[N m\].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub torque_body_n_m: Vec<ProfileSpec>,
    /// Actuator faults.
    pub actuator: Option<ActuatorSpec>,
    /// Sensor faults.
    pub sensor: Option<SensorFaultSpec>,
    /// Model mismatch.
    pub mismatch: Option<MismatchSpec>,
}

/// What the validation of `[disturbances]` needs to know of the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceContext {
    /// The plant is the quadrotor.
    pub quadrotor: bool,
    /// The plant has dynamics a torque acts on (not the kinematic plant).
    pub has_dynamics: bool,
    /// The plant has actuators with a motor constant (the ANT-X attitude plants and the
    /// quadrotor; not the torque-driven rigid body).
    pub has_motors: bool,
    /// The quadrotor has some drag for the wind to act through.
    pub has_drag: bool,
    /// The start's height above ground, `-z` \[m\].
    pub start_height_m: f64,
    /// Plant step \[s\].
    pub dt: f64,
}

const D: &str = "disturbances";

/// At most this many entries in each list of `[disturbances]` (gusts, forces, torques,
/// motor faults, dropouts): each is evaluated at every plant step.
pub const MAX_ENTRIES: usize = 1000;
/// The Dryden low-altitude model's upper limit, 1000 ft \[m\].
pub const MAX_TURBULENCE_ALTITUDE_M: f64 = 304.8;
/// The largest `W20` and frozen-turbulence speed accepted \[m/s\].
pub const MAX_TURBULENCE_SPEED_M_S: f64 = 200.0;
/// The longest added actuator delay \[plant steps\] (its delay line holds one command per
/// step).
pub const MAX_ACTUATOR_DELAY_STEPS: f64 = 100_000.0;

fn at_most(field: String, len: usize) -> Result<(), Problem> {
    if len > MAX_ENTRIES {
        return Err(problem(
            field,
            format!("at most {MAX_ENTRIES} entries (got {len})"),
        ));
    }
    Ok(())
}

fn at_most_value(field: &str, x: f64, max: f64, what: &str) -> Result<f64, Problem> {
    if x > max {
        return Err(problem(field, format!("must be <= {max} {what} (got {x})")));
    }
    Ok(x)
}

fn only_quadrotor(ctx: &DisturbanceContext, key: &str) -> Result<(), Problem> {
    if ctx.quadrotor {
        Ok(())
    } else {
        Err(problem(
            format!("{D}.{key}"),
            "only for plant kind = \"quadrotor\" (attitude plants have no translation or motors)",
        ))
    }
}

fn time(field: String, x: Option<f64>, default: f64) -> Result<f64, Problem> {
    non_negative(&field, x.unwrap_or(default))
}

fn scale(field: &str, v: Vector3<f64>, allow_zero: bool) -> Result<Vector3<f64>, Problem> {
    for i in 0..3 {
        let x = finite(&format!("{field}[{i}]"), v[i])?;
        if x < 0.0 || (!allow_zero && x == 0.0) {
            let bound = if allow_zero { ">= 0" } else { "> 0" };
            return Err(problem(
                format!("{field}[{i}]"),
                format!("must be {bound} (got {x})"),
            ));
        }
    }
    Ok(v)
}

impl DisturbancesSpec {
    /// Validate into [`Disturbances`]; problems name `disturbances.KEY`.
    pub fn disturbances(&self, ctx: &DisturbanceContext) -> Result<Disturbances, Problem> {
        at_most(format!("{D}.force_ned_n"), self.force_ned_n.len())?;
        at_most(format!("{D}.torque_body_n_m"), self.torque_body_n_m.len())?;
        let wind = self.wind.as_ref().map(|w| wind(w, ctx)).transpose()?;
        if !self.force_ned_n.is_empty() {
            only_quadrotor(ctx, "force_ned_n")?;
        }
        if !self.torque_body_n_m.is_empty() && !ctx.has_dynamics {
            return Err(problem(
                format!("{D}.torque_body_n_m"),
                "the kinematic plant has no dynamics for a torque to act on",
            ));
        }
        let profiles = |key: &str, list: &[ProfileSpec]| {
            list.iter()
                .enumerate()
                .map(|(i, p)| profile(&format!("{D}.{key}[{i}]"), p))
                .collect::<Result<Vec<_>, _>>()
        };
        Ok(Disturbances {
            wind,
            force_ned: profiles("force_ned_n", &self.force_ned_n)?,
            torque_body: profiles("torque_body_n_m", &self.torque_body_n_m)?,
            actuator: self
                .actuator
                .as_ref()
                .map(|a| actuator(a, ctx))
                .transpose()?
                .unwrap_or_default(),
            sensor: self
                .sensor
                .as_ref()
                .map(sensor)
                .transpose()?
                .unwrap_or_default(),
            mismatch: self
                .mismatch
                .map(|m| mismatch(&m, ctx))
                .transpose()?
                .unwrap_or_default(),
        })
    }
}

fn wind(w: &WindSpec, ctx: &DisturbanceContext) -> Result<Wind, Problem> {
    only_quadrotor(ctx, "wind")?;
    if !ctx.has_drag {
        return Err(problem(
            format!("{D}.wind"),
            "the quadrotor has no drag for the wind to act through: give plant.rotor_drag_kg_s, \
             plant.body_drag_kg_m or plant.linear_drag_kg_s",
        ));
    }
    let f = |k: &str| format!("{D}.wind.{k}");
    let mean = vector3(&f("mean_ned_m_s"), w.mean_ned_m_s.unwrap_or([0.0; 3]))?;
    let level = match (w.turbulence, w.wind_speed_20ft_m_s) {
        (Some(t), Some(_)) if t != TurbulenceSpec::None => {
            return Err(problem(
                f("wind_speed_20ft_m_s"),
                "give either turbulence or wind_speed_20ft_m_s, not both",
            ));
        }
        (_, Some(w20)) => Some(at_most_value(
            &f("wind_speed_20ft_m_s"),
            non_negative(&f("wind_speed_20ft_m_s"), w20)?,
            MAX_TURBULENCE_SPEED_M_S,
            "m/s",
        )?),
        (Some(TurbulenceSpec::Light), None) => Some(TurbulenceLevel::Light.wind_speed_20ft_m_s()),
        (Some(TurbulenceSpec::Moderate), None) => {
            Some(TurbulenceLevel::Moderate.wind_speed_20ft_m_s())
        }
        (Some(TurbulenceSpec::Severe), None) => Some(TurbulenceLevel::Severe.wind_speed_20ft_m_s()),
        (Some(TurbulenceSpec::None) | None, None) => None,
    };
    if level.is_none() {
        for (key, present) in [
            ("altitude_m", w.altitude_m.is_some()),
            (
                "turbulence_airspeed_m_s",
                w.turbulence_airspeed_m_s.is_some(),
            ),
        ] {
            if present {
                return Err(problem(
                    f(key),
                    "only with turbulence (give turbulence or wind_speed_20ft_m_s)",
                ));
            }
        }
    }
    let turbulence = level
        .map(|w20| -> Result<DrydenParams, Problem> {
            let altitude = positive(
                &f("altitude_m"),
                w.altitude_m
                    .unwrap_or(ctx.start_height_m.max(0.0))
                    .max(1e-3),
            )?;
            let altitude = at_most_value(
                &f("altitude_m"),
                altitude,
                MAX_TURBULENCE_ALTITUDE_M,
                "m (1000 ft: the low-altitude Dryden model's limit)",
            )?;
            let airspeed = positive(
                &f("turbulence_airspeed_m_s"),
                w.turbulence_airspeed_m_s.unwrap_or(mean.norm().max(1.0)),
            )?;
            let airspeed = at_most_value(
                &f("turbulence_airspeed_m_s"),
                airspeed,
                MAX_TURBULENCE_SPEED_M_S,
                "m/s",
            )?;
            let heading = if mean.xy().norm() > 0.0 {
                mean.y.atan2(mean.x)
            } else {
                0.0
            };
            Ok(DrydenParams::low_altitude(altitude, w20, airspeed, heading))
        })
        .transpose()?;
    at_most(f("gusts"), w.gusts.len())?;
    let gusts = w
        .gusts
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let f = |k: &str| format!("{D}.wind.gusts[{i}].{k}");
            Ok(Gust {
                start: non_negative(&f("start_s"), g.start_s)?,
                duration: positive(&f("duration_s"), g.duration_s)?,
                amplitude_ned: vector3(&f("amplitude_ned_m_s"), g.amplitude_ned_m_s)?,
            })
        })
        .collect::<Result<Vec<_>, Problem>>()?;
    Ok(Wind {
        mean_ned: mean,
        turbulence,
        gusts,
    })
}

fn end(field: String, end: Option<f64>, start: f64) -> Result<f64, Problem> {
    match end {
        None => Ok(f64::INFINITY),
        Some(e) => {
            let e = non_negative(&field, e)?;
            if e < start {
                return Err(problem(
                    field,
                    format!("must be >= start_s = {start} (got {e})"),
                ));
            }
            Ok(e)
        }
    }
}

fn profile(prefix: &str, p: &ProfileSpec) -> Result<Profile, Problem> {
    let f = |k: &str| format!("{prefix}.{k}");
    let required = |k: &str, v: Option<[f64; 3]>| -> Result<Vector3<f64>, Problem> {
        vector3(&f(k), v.ok_or_else(|| problem(f(k), "missing"))?)
    };
    Ok(match p {
        ProfileSpec::Step(k) => {
            let start = time(f("start_s"), k.start_s, 0.0)?;
            Profile::Step {
                start,
                end: end(f("end_s"), k.end_s, start)?,
                value: required("value", k.value)?,
            }
        }
        ProfileSpec::Impulse(k) => Profile::Impulse {
            at: non_negative(
                &f("start_s"),
                k.start_s.ok_or_else(|| problem(f("start_s"), "missing"))?,
            )?,
            impulse: required("impulse_s", k.impulse_s)?,
        },
        ProfileSpec::Sine(k) => {
            let start = time(f("start_s"), k.start_s, 0.0)?;
            Profile::Sine {
                start,
                end: end(f("end_s"), k.end_s, start)?,
                amplitude: required("amplitude", k.amplitude)?,
                frequency_hz: positive(
                    &f("frequency_hz"),
                    k.frequency_hz
                        .ok_or_else(|| problem(f("frequency_hz"), "missing"))?,
                )?,
                phase: finite(&f("phase_deg"), k.phase_deg.unwrap_or(0.0))?.to_radians(),
            }
        }
    })
}

/// The longest added actuator delay \[s\].
pub const MAX_ACTUATOR_DELAY_S: f64 = 10.0;

fn actuator(a: &ActuatorSpec, ctx: &DisturbanceContext) -> Result<ActuatorFaults, Problem> {
    let f = |k: &str| format!("{D}.actuator.{k}");
    let delay = non_negative(&f("delay_s"), a.delay_s.unwrap_or(0.0))?;
    let steps = delay / ctx.dt;
    if delay > MAX_ACTUATOR_DELAY_S
        || steps > MAX_ACTUATOR_DELAY_STEPS
        || (steps - steps.round()).abs() > 1e-6 * steps.max(1.0)
    {
        return Err(problem(
            f("delay_s"),
            format!(
                "must be a whole number of plant steps of {} s, at most {MAX_ACTUATOR_DELAY_S} s \
                 and {MAX_ACTUATOR_DELAY_STEPS} steps (got {delay})",
                ctx.dt
            ),
        ));
    }
    let moment_gain = match a.moment_gain {
        Some(g) => {
            if !ctx.has_dynamics {
                return Err(problem(
                    f("moment_gain"),
                    "the kinematic plant takes body rates, not moments",
                ));
            }
            scale(&f("moment_gain"), g.vector(), true)?
        }
        None => Vector3::repeat(1.0),
    };
    if !a.motor_faults.is_empty() {
        only_quadrotor(ctx, "actuator.motor_faults")?;
    }
    at_most(f("motor_faults"), a.motor_faults.len())?;
    let motors = a
        .motor_faults
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let f = |k: &str| format!("{D}.actuator.motor_faults[{i}].{k}");
            if !(1..=4).contains(&m.motor) {
                return Err(problem(
                    f("motor"),
                    format!("must be 1 to 4 (PX4 numbering; got {})", m.motor),
                ));
            }
            let e = finite(&f("efficiency"), m.efficiency)?;
            if !(0.0..=1.0).contains(&e) {
                return Err(problem(
                    f("efficiency"),
                    format!("must be in [0, 1] (0: stopped; got {e})"),
                ));
            }
            Ok(MotorFault {
                motor: m.motor as usize - 1,
                efficiency: e,
                start: time(f("start_s"), m.start_s, 0.0)?,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ActuatorFaults {
        motors,
        moment_gain,
        delay_steps: steps.round() as usize,
    })
}

fn sensor(s: &SensorFaultSpec) -> Result<SensorFaults, Problem> {
    let f = |k: &str| format!("{D}.sensor.{k}");
    let mut out = SensorFaults::default();
    match (s.gyro_bias_step_rad_s, s.gyro_bias_step_s) {
        (Some(b), t) => out.gyro_bias_steps.push(BiasStep {
            start: time(f("gyro_bias_step_s"), t, 0.0)?,
            bias: vector3(&f("gyro_bias_step_rad_s"), b)?,
        }),
        (None, Some(_)) => {
            return Err(problem(
                f("gyro_bias_step_s"),
                "needs gyro_bias_step_rad_s (the step's size)",
            ));
        }
        (None, None) => {}
    }
    match (s.attitude_outlier_probability, s.attitude_outlier_deg) {
        (Some(p), Some(size)) => {
            let p = finite(&f("attitude_outlier_probability"), p)?;
            if !(0.0..=1.0).contains(&p) {
                return Err(problem(
                    f("attitude_outlier_probability"),
                    format!("must be in [0, 1] (got {p})"),
                ));
            }
            let size = non_negative(&f("attitude_outlier_deg"), size)?;
            if size > 180.0 {
                return Err(problem(
                    f("attitude_outlier_deg"),
                    format!("must be in [0, 180] deg (got {size})"),
                ));
            }
            out.outliers = Some(Outliers {
                probability: p,
                size: size.to_radians(),
            });
        }
        (Some(_), None) => {
            return Err(problem(
                f("attitude_outlier_deg"),
                "missing: the outliers' size",
            ));
        }
        (None, Some(_)) => {
            return Err(problem(
                f("attitude_outlier_probability"),
                "missing: how often an outlier occurs",
            ));
        }
        (None, None) => {}
    }
    at_most(f("attitude_dropouts"), s.attitude_dropouts.len())?;
    for (i, d) in s.attitude_dropouts.iter().enumerate() {
        let f = |k: &str| format!("{D}.sensor.attitude_dropouts[{i}].{k}");
        let start = non_negative(&f("start_s"), d.start_s)?;
        let duration = non_negative(&f("duration_s"), d.duration_s)?;
        out.dropouts.push((start, start + duration));
    }
    Ok(out)
}

/// The range of every mismatch scale.
pub const MISMATCH_SCALE_RANGE: (f64, f64) = (1e-3, 1e3);

fn mismatch(m: &MismatchSpec, ctx: &DisturbanceContext) -> Result<Mismatch, Problem> {
    let f = |k: &str| format!("{D}.mismatch.{k}");
    if m.mass_scale.is_some() {
        only_quadrotor(ctx, "mismatch.mass_scale")?;
    }
    for (key, given) in [
        ("inertia_scale", m.inertia_scale.is_some()),
        ("motor_constant_scale", m.motor_constant_scale.is_some()),
    ] {
        if given && !ctx.has_dynamics {
            return Err(problem(
                f(key),
                "the kinematic plant has no inertia or motors",
            ));
        }
    }
    if m.motor_constant_scale.is_some() && !ctx.has_motors {
        return Err(problem(
            f("motor_constant_scale"),
            "the rigid body takes torques, it has no motors (scale its inertia instead)",
        ));
    }
    let (lo, hi) = MISMATCH_SCALE_RANGE;
    let in_range = |field: String, x: f64| -> Result<f64, Problem> {
        if !(lo..=hi).contains(&x) {
            return Err(problem(field, format!("must be in [{lo}, {hi}] (got {x})")));
        }
        Ok(x)
    };
    let inertia = scale(
        &f("inertia_scale"),
        m.inertia_scale.map_or(Vector3::repeat(1.0), |s| s.vector()),
        false,
    )?;
    for i in 0..3 {
        in_range(format!("{}[{i}]", f("inertia_scale")), inertia[i])?;
    }
    Ok(Mismatch {
        mass: in_range(
            f("mass_scale"),
            positive(&f("mass_scale"), m.mass_scale.unwrap_or(1.0))?,
        )?,
        inertia,
        motor_constant: in_range(
            f("motor_constant_scale"),
            positive(
                &f("motor_constant_scale"),
                m.motor_constant_scale.unwrap_or(1.0),
            )?,
        )?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx() -> DisturbanceContext {
        DisturbanceContext {
            quadrotor: true,
            has_dynamics: true,
            has_motors: true,
            has_drag: true,
            start_height_m: 1.5,
            dt: 0.001,
        }
    }

    fn parse(text: &str) -> Result<Disturbances, String> {
        let spec: DisturbancesSpec = toml::from_str(text).map_err(|e| e.to_string())?;
        spec.disturbances(&ctx()).map_err(|p| p.to_string())
    }

    #[test]
    fn the_module_example_parses_and_writes_back() {
        let doc = include_str!("disturbance_spec.rs");
        let start = doc.find("//! [disturbances.wind]").unwrap();
        let stop = doc.find("//! ```\n\nuse").unwrap();
        let text: String = doc[start..stop]
            .lines()
            .map(|l| l.trim_start_matches("//!").trim_start())
            .map(|l| {
                l.replace("[disturbances.", "[")
                    .replace("[[disturbances.", "[[")
            })
            .collect::<Vec<_>>()
            .join("\n");
        let d = parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(d.torque_body.len(), 2);
        assert_eq!(d.actuator.delay_steps, 4);
        assert_eq!(d.actuator.motors[0].motor, 0);
        assert_eq!(d.sensor.dropouts, vec![(1.0, 1.2)]);
        assert!(d.wind.as_ref().unwrap().turbulence.is_some());
        let spec: DisturbancesSpec = toml::from_str(&text).unwrap();
        let back: DisturbancesSpec = toml::from_str(&toml::to_string(&spec).unwrap()).unwrap();
        assert_eq!(back, spec);
    }

    #[test]
    fn bad_entries_name_their_key() {
        let e = parse("[[torque_body_n_m]]\nkind = \"impulse\"\nstart_s = 1\nvalue = [1, 0, 0]")
            .unwrap_err();
        assert!(e.contains("value") && e.contains("\"step\""), "{e}");
        let e = parse("[actuator]\ndelay_s = 0.0025").unwrap_err();
        assert!(e.contains("disturbances.actuator.delay_s"), "{e}");
        let e = parse("[[actuator.motor_faults]]\nmotor = 5\nefficiency = 0.5").unwrap_err();
        assert!(e.contains("motor_faults[0].motor: must be 1 to 4"), "{e}");
        let e = parse("[sensor]\nattitude_outlier_probability = 0.1").unwrap_err();
        assert!(e.contains("attitude_outlier_deg: missing"), "{e}");
    }

    #[test]
    fn attitude_plants_refuse_what_only_a_quadrotor_has() {
        let spec: DisturbancesSpec = toml::from_str("[wind]\nmean_ned_m_s = [1, 0, 0]").unwrap();
        let attitude = DisturbanceContext {
            quadrotor: false,
            has_drag: false,
            ..ctx()
        };
        let e = spec.disturbances(&attitude).unwrap_err();
        assert_eq!(e.field, "disturbances.wind");
        let no_drag = DisturbanceContext {
            has_drag: false,
            ..ctx()
        };
        let e = spec.disturbances(&no_drag).unwrap_err();
        assert!(e.reason.contains("no drag"), "{e}");
    }
}
