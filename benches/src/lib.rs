//! Criterion benchmarks of hybrid-attitude (`cargo bench -p hybrid-benches`); the figures
//! live in this crate's `benches/` folder, one target per kind of figure:
//!
//! | target | criterion group | what one iteration is |
//! |---|---|---|
//! | `controllers` | `step/<controller>/<f64\|f32>` | one controller step (cascade attitude tick, rate-only tick, Mayhew, Su, ANT-X hybrid PID, reference filter, position loop, mixer) |
//! | `plants` | `plant/<plant>` | one plant step (exact exponential map or RK4) |
//! | `runs` | `run/<scenario>/<controller>/<record\|no_record>` | one whole scenario run |
//! | `batch` | `batch/yaw180_noise_1000_seeds` | 1,000 seeds x 2 controllers on every core (runs/s) |
//! | `mcap` | `mcap/antx_circle_60s/<zstd\|uncompressed>` | the MCAP log of a 60 s quadrotor run, 3 controllers, into memory (messages/s; bytes per simulated second printed) |
//!
//! `cargo bench -p hybrid-benches -- --quick` gives rough figures in a fraction of the time;
//! `cargo bench -p hybrid-benches --bench runs -- run/yaw180` picks a target and a filter.
//!
//! This library holds only the inputs the targets share.

use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use hybrid_core::{AttitudeSetpoint, Measurement, Real, ReferenceSample, quat};
use quad_sim::{Scenario, ScenarioError};

/// An `f64` literal as `T`.
pub fn lit<T: Real>(x: f64) -> T {
    hybrid_core::nalgebra::convert(x)
}

/// A measurement off the setpoint on every axis, turning, with an angular-acceleration
/// estimate, so every term of every law is exercised.
pub fn measurement<T: Real>() -> Measurement<T> {
    let q = quat::from_euler_zyx(lit(0.1), lit(-0.2), lit(0.3));
    let mut meas = Measurement::new(q, Vector3::new(lit(0.5), lit(-0.4), lit(0.3)));
    meas.alpha_b = Vector3::new(lit(1.0), lit(2.0), lit(-1.0));
    meas
}

/// The desired attitude of the step benchmarks: 2.5 rad of yaw (an error near the far side,
/// where the sign rules matter).
pub fn desired<T: Real>() -> UnitQuaternion<T> {
    quat::from_euler_zyx(lit(0.0), lit(0.0), lit(2.5))
}

/// [`measurement`] and a cascade setpoint holding [`desired`].
pub fn attitude_inputs<T: Real>() -> (Measurement<T>, AttitudeSetpoint<T>) {
    (measurement(), AttitudeSetpoint::hold(desired()))
}

/// A tracking reference at [`desired`], turning and accelerating (the tracking laws'
/// setpoint).
pub fn reference_sample<T: Real>() -> ReferenceSample<T> {
    ReferenceSample::new(
        desired(),
        Vector3::new(lit(0.2), lit(-0.1), lit(0.4)),
        Vector3::new(lit(-0.3), lit(0.1), lit(0.2)),
    )
}

/// Why a bundled scenario could not be prepared.
#[derive(Debug)]
pub enum SetupError {
    /// No bundled scenario of that name.
    Unknown(String),
    /// The text to replace is not in the scenario.
    Edit(String),
    /// The scenario did not validate.
    Scenario(ScenarioError),
}

impl core::fmt::Display for SetupError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Unknown(name) => write!(f, "no bundled scenario {name}"),
            Self::Edit(what) => write!(f, "scenario text has no {what:?}"),
            Self::Scenario(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SetupError {}

/// The bundled scenario `name` (`quad_sim::experiment::bundled`), parsed.
pub fn bundled(name: &str) -> Result<Scenario, SetupError> {
    bundled_edited(name, &[])
}

/// The bundled scenario `name` with each `(from, to)` text replacement applied (each `from`
/// must occur), parsed.
pub fn bundled_edited(name: &str, edits: &[(&str, &str)]) -> Result<Scenario, SetupError> {
    let mut text = quad_sim::experiment::bundled::find(name)
        .ok_or_else(|| SetupError::Unknown(name.to_string()))?
        .to_string();
    for (from, to) in edits {
        if !text.contains(from) {
            return Err(SetupError::Edit((*from).to_string()));
        }
        text = text.replace(from, to);
    }
    Scenario::from_toml(&text).map_err(SetupError::Scenario)
}

/// The bundled `antx_circle` (full quadrotor, three controllers, 20 s) cut or stretched to
/// `duration` (written as a TOML float, e.g. `"60.0"`).
pub fn antx_circle(duration: &str) -> Result<Scenario, SetupError> {
    let to = format!("duration_s = {duration}");
    bundled_edited("antx_circle", &[("duration_s = 20.0", &to)])
}
