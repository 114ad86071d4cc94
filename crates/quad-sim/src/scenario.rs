//! Scenarios: the TOML file model (serde, unknown keys rejected) and its validation into a
//! [`Scenario`] the engine runs. Degrees appear only here, at the edge (`*_deg` keys); every
//! key carries its unit in its name.
//!
//! ```toml
//! name = "yaw180_noise"
//! duration_s = 3.0
//! seed = 1
//! [rates]                 # Hz; plant_hz must be a multiple of the loop rates
//! plant_hz = 1000         # default 1000
//! rate_loop_hz = 1000     # default 1000
//! attitude_loop_hz = 250  # default 250 (also the attitude sensor's rate)
//! [plant]
//! kind = "antx_attitude"  # kinematic | rigid_body | antx_attitude
//! [initial]
//! attitude_euler_deg = [0, 0, 0]   # roll, pitch, yaw (ZYX); or attitude_quat_wxyz
//! [reference]
//! kind = "hold"                    # hold | sinusoidal_rate
//! attitude_euler_deg = [0, 0, -180]
//! [noise.attitude]
//! kind = "uniform"                 # none | uniform | gaussian | adversarial
//! sigma = 0.0349
//! [[controllers]]
//! kind = "baseline"                # baseline | hybrid | continuous | mayhew | hybrid_pid_like | antx_hybrid_pid
//! [[controllers]]
//! kind = "hybrid"
//! delta = 0.11
//! ```
//!
//! Defaults are the values of SPEC section 4 (ANT-X parameters, rates) and, for controller
//! gains, the thesis' (see [`ControllerSpec`]).

use crate::plant::{
    ANTX_ACTUATOR_TIME_CONSTANT, ANTX_INERTIA_DIAG, ANTX_MOMENT_GAIN, ANTX_RATE_DAMPING,
    ANTX_TORQUE_MAX, CommandKind, IdentifiedAxes, Inertia, Plant, PlantState,
};
use crate::quadrotor::{ANTX_QUADROTOR_INERTIA_DIAG, Quadrotor, QuadrotorParams};
use crate::reference::Reference;
use crate::sensors::{AttitudeNoise, GyroNoise, SensorConfig};
use crate::trajectory::{CircleEntry, Trajectory};
use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::position::{GRAVITY, PositionConfig};
use hybrid_core::quat::{from_euler_zyx, safe_normalize};
use hybrid_core::reference::{FilterDiscretization, ReferenceFilterConfig};
use hybrid_core::tracking::{AntxHybridPidConfig, HybridPidLikeConfig};

/// The longest input delay a scenario may give the identified ANT-X model [rate-loop
/// samples] (1 s at 1 kHz: far past any loop's delay margin).
pub const MAX_INPUT_DELAY_SAMPLES: u32 = 1000;

use hybrid_core::{
    AttitudeConfig, CascadeConfig, ConfigError, HybridTorqueConfig, LogicVar, RatePidConfig,
    SignRule,
};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

// ------------------------------------------------------------------ errors

/// A scenario that cannot be used: where (file, field) and why.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Neither a file nor a bundled scenario.
    #[error("{name}: {reason}")]
    NotFound {
        /// What the user gave.
        name: String,
        /// Why it was not found.
        reason: String,
    },
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not valid TOML, or a key unknown, missing or of the wrong type.
    #[error("{file}: {message}")]
    Parse {
        /// The file (or `<string>`).
        file: String,
        /// What the parser says, with the key path.
        message: String,
    },
    /// A value out of range, inconsistent or unusable.
    #[error("{file}: {field}: {reason}")]
    Invalid {
        /// The file (or `<string>`).
        file: String,
        /// The key path, e.g. `controllers[1].delta`.
        field: String,
        /// Why.
        reason: String,
    },
}

/// A field-level problem before the file name is known.
#[derive(Debug, Clone, PartialEq)]
struct Problem {
    field: String,
    reason: String,
}

fn problem(field: impl Into<String>, reason: impl fmt::Display) -> Problem {
    Problem {
        field: field.into(),
        reason: reason.to_string(),
    }
}

fn from_config(prefix: &str, e: ConfigError) -> Problem {
    // The core names its fields by config path ("rate.gain_i"); keep the scenario prefix.
    let axis = e.axis.map(|a| format!("[{a}]")).unwrap_or_default();
    problem(
        format!("{prefix}{axis}"),
        format!("{} ({} in the core config)", e.problem, e.field),
    )
}

// ------------------------------------------------------------------ file model

/// Loop rates \[Hz\] (SPEC section 4 defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RatesSpec {
    /// Plant integration rate (RK4 steps per second).
    pub plant_hz: f64,
    /// Rate loop, gyro and torque laws.
    pub rate_loop_hz: f64,
    /// Attitude loop and attitude sensor.
    pub attitude_loop_hz: f64,
    /// Position loop and position sensor (quadrotor only).
    pub position_loop_hz: f64,
}

impl Default for RatesSpec {
    fn default() -> Self {
        Self {
            plant_hz: 1000.0,
            rate_loop_hz: 1000.0,
            attitude_loop_hz: 250.0,
            position_loop_hz: 100.0,
        }
    }
}

/// A 3x3 matrix as a scalar (times I), a diagonal, or rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MatrixSpec {
    /// `s I`.
    Scalar(f64),
    /// `diag(d)`.
    Diagonal([f64; 3]),
    /// Row by row.
    Rows([[f64; 3]; 3]),
}

impl MatrixSpec {
    /// As a matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        match self {
            Self::Scalar(s) => Matrix3::identity() * *s,
            Self::Diagonal(d) => Matrix3::from_diagonal(&Vector3::from(*d)),
            Self::Rows(r) => Matrix3::from_fn(|i, j| r[i][j]),
        }
    }
}

/// Which plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// Attitude kinematics driven by body rate.
    Kinematic,
    /// Rigid body driven by torque.
    RigidBody,
    /// ANT-X attitude plant driven by normalized moments (its `model` says which).
    AntxAttitude,
    /// The full 6-DOF quadrotor with motors, mixer and PX4's position loop.
    Quadrotor,
}

/// Which model of the ANT-X attitude plant (`[plant] model`, SPEC section 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AntxModel {
    /// The lab's identified axis model `omega_dot = M omega + B u(t - d)` (the default).
    #[default]
    Identified,
    /// Our earlier stand-in: actuator lag, `tau = diag(tau_max) u`, rigid body with `J` of
    /// (3.7).
    Physical,
}

/// `[plant]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Which plant.
    pub kind: PlantKind,
    /// `antx_attitude`: `identified` (default) or `physical`.
    pub model: Option<AntxModel>,
    /// `antx_attitude` (identified) and `quadrotor`: rate damping `d = -M >= 0` per body
    /// axis \[1/s\] (`omega_dot = -d omega + ...`; on the quadrotor the torque
    /// `-J (d (.) omega)`), default the identified 2.6478 on each axis (yaw: our assumption).
    pub rate_damping_1_s: Option<[f64; 3]>,
    /// `antx_attitude`, identified: moment effectiveness `B` per axis [rad/s^2 per unit
    /// normalized moment], default (450.71, 450.71, 163.9) (yaw: our assumption).
    pub moment_gain_rad_s2: Option<[f64; 3]>,
    /// `antx_attitude`, identified: input delay `d` [rate-loop samples], default 1.
    pub input_delay_samples: Option<u32>,
    /// Inertia [kg m^2]: required for `rigid_body`; ANT-X's (3.7) by default for
    /// `antx_attitude` with `model = "physical"`; for `quadrotor` the ANT-X airframe's
    /// `diag(3.58e-4, 3.76e-4, 7.25e-4)` ([`QuadrotorParams::antx`]).
    pub inertia_kg_m2: Option<MatrixSpec>,
    /// `antx_attitude`, physical: torque for a unit normalized moment [N m], default
    /// (0.166, 0.166, 0.047).
    pub torque_max_n_m: Option<[f64; 3]>,
    /// `antx_attitude`, physical: actuator time constant \[s\], default 0.02.
    pub actuator_time_constant_s: Option<f64>,
    /// `quadrotor`: mass \[kg\], default ANT-X's 0.24.
    pub mass_kg: Option<f64>,
    /// `quadrotor`: centre-to-rotor arm \[m\], default 0.08.
    pub arm_length_m: Option<f64>,
    /// `quadrotor`: thrust per motor at full speed \[N\], default 1.47.
    pub thrust_max_n: Option<f64>,
    /// `quadrotor`: `K_Q / K_T` \[m\], default 0.016.
    pub yaw_moment_ratio_m: Option<f64>,
    /// `quadrotor`: motor speed time constant \[s\], default 0.03.
    pub motor_time_constant_s: Option<f64>,
    /// `quadrotor`: largest rotor speed \[rad/s\], default 2000.
    pub rotor_speed_max_rad_s: Option<f64>,
    /// `quadrotor`: linear drag per NED axis \[kg/s\], default zero.
    pub linear_drag_kg_s: Option<[f64; 3]>,
}

/// An attitude given as ZYX Euler angles \[deg\] or as a quaternion `[w, x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Roll, pitch, yaw \[deg\].
    pub attitude_euler_deg: Option<[f64; 3]>,
    /// `[w, x, y, z]`, normalized on load.
    pub attitude_quat_wxyz: Option<[f64; 4]>,
    /// Body rate \[rad/s\], default zero.
    pub rate_rad_s: Option<[f64; 3]>,
    /// Quadrotor: position, NED \[m\]; default the trajectory's start.
    pub position_ned_m: Option<[f64; 3]>,
    /// Quadrotor: velocity, NED \[m/s\], default zero.
    pub velocity_ned_m_s: Option<[f64; 3]>,
}

/// Which reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    /// Hold one attitude.
    Hold,
    /// `omega_d = a sin(f t)`.
    SinusoidalRate,
}

/// `[reference.filter]`: the S^3 reference filter (2.35)-(2.38).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterSpec {
    /// `w_n` [rad/s], default 20.
    pub natural_frequency_rad_s: f64,
    /// `xi`, default 1.
    pub damping: f64,
    /// `forward_euler` (the thesis', default) or `exponential_map`.
    pub discretization: FilterDiscretization,
}

impl Default for FilterSpec {
    fn default() -> Self {
        Self {
            natural_frequency_rad_s: 20.0,
            damping: 1.0,
            discretization: FilterDiscretization::ForwardEuler,
        }
    }
}

/// `[reference]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Which reference.
    pub kind: ReferenceKind,
    /// The held attitude, or `q_d(0)` \[deg\].
    pub attitude_euler_deg: Option<[f64; 3]>,
    /// The same as a quaternion `[w, x, y, z]`.
    pub attitude_quat_wxyz: Option<[f64; 4]>,
    /// `sinusoidal_rate`: amplitude vector `a` [rad/s], desired frame.
    pub rate_amplitude_rad_s: Option<[f64; 3]>,
    /// `sinusoidal_rate`: angular frequency `f` \[rad/s\].
    pub rate_frequency_rad_s: Option<f64>,
}

/// Which trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrajectoryKind {
    /// Hover at `position_ned_m`.
    Hold,
    /// Hover, then step to `target_ned_m` at `step_time_s`.
    PositionStep,
    /// Hover, then step the yaw to `target_yaw_deg` at `step_time_s`.
    YawStep,
    /// The thesis' circle.
    Circle,
}

/// `[trajectory]` (quadrotor only).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// Which trajectory.
    pub kind: TrajectoryKind,
    /// Hover point, step start or circle centre, NED \[m\].
    pub position_ned_m: [f64; 3],
    /// Yaw \[deg\], default 0.
    pub yaw_deg: Option<f64>,
    /// `position_step`: target, NED \[m\].
    pub target_ned_m: Option<[f64; 3]>,
    /// `yaw_step`: target yaw \[deg\].
    pub target_yaw_deg: Option<f64>,
    /// Steps: time of the step \[s\], default 1.
    pub step_time_s: Option<f64>,
    /// `circle`: radius \[m\].
    pub radius_m: Option<f64>,
    /// `circle`: angular rate \[rad/s\].
    pub angular_rate_rad_s: Option<f64>,
    /// `circle`: number of turns.
    pub turns: Option<f64>,
    /// `circle`: hover at the start (see `entry`) before the trajectory moves \[s\], default 1.
    pub hold_s: Option<f64>,
    /// `circle`: where it starts: `on_circle` (default, the thesis' 4.2: at the centre +
    /// `(R, 0, 0)`, the vehicle there too) or `from_centre` (hover at the centre, fly out).
    pub entry: Option<CircleEntry>,
    /// Velocity and acceleration feed-forward to the position loop (default false, as on
    /// ANT-X).
    pub feed_forward: Option<bool>,
}

/// `[position_control]`: PX4 position-loop overrides (quadrotor only); unset keys keep PX4's
/// defaults, and the hover thrust defaults to the vehicle's `m g / (4 T_max)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionControlSpec {
    /// Position P (x, y, z) \[1/s\] (`MPC_XY_P`, `MPC_Z_P`).
    pub pos_p: Option<[f64; 3]>,
    /// Velocity P (x, y, z) \[1/s\] (`MPC_XY_VEL_P_ACC`, `MPC_Z_VEL_P_ACC`).
    pub vel_p: Option<[f64; 3]>,
    /// Velocity I (x, y, z) \[1/s^2\].
    pub vel_i: Option<[f64; 3]>,
    /// Velocity D (x, y, z) \[-\].
    pub vel_d: Option<[f64; 3]>,
    /// Tilt limit \[deg\] (`MPC_TILTMAX_AIR`).
    pub tilt_max_deg: Option<f64>,
    /// Normalized hover thrust (`MPC_THR_HOVER`).
    pub hover_thrust: Option<f64>,
}

/// `[noise.position]`: a mocap-like position measurement at the position-loop rate, with the
/// velocity an estimator would give (truth plus white noise).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionNoiseSpec {
    /// Position noise per axis \[m\] (Gaussian).
    pub sigma_m: f64,
    /// Velocity noise per axis \[m/s\] (Gaussian).
    pub velocity_sigma_m_s: f64,
}

/// Which attitude noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeNoiseKind {
    /// None.
    None,
    /// Uniform, per quaternion component (the thesis').
    Uniform,
    /// Gaussian, per quaternion component.
    Gaussian,
    /// The adversarial flip near `eta_e = 0`.
    Adversarial,
}

/// `[noise.attitude]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttitudeNoiseSpec {
    /// Which noise.
    pub kind: AttitudeNoiseKind,
    /// `uniform`, `gaussian`: standard deviation per quaternion component.
    pub sigma: Option<f64>,
    /// `adversarial`: band of `|eta_e|`, default 0.1.
    pub alpha: Option<f64>,
    /// `adversarial`: look-ahead \[s\], default 0.1.
    pub lambda_s: Option<f64>,
    /// Measurement delay \[s\], default 0; a whole number of plant steps.
    pub delay_s: Option<f64>,
}

/// `[noise.gyro]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GyroNoiseSpec {
    /// White noise per sample [rad/s].
    pub sigma_rad_s: f64,
    /// Constant bias [rad/s].
    pub bias_rad_s: [f64; 3],
    /// Bias random walk [rad/s/sqrt(s)].
    pub bias_walk_rad_s_sqrt_s: f64,
}

/// `[noise]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Attitude noise, none by default.
    pub attitude: Option<AttitudeNoiseSpec>,
    /// Gyro noise, none by default.
    pub gyro: Option<GyroNoiseSpec>,
    /// Position measurement noise (quadrotor), none by default.
    pub position: Option<PositionNoiseSpec>,
    /// Angular-acceleration low-pass cut-off \[Hz\], default 30 (PX4 `IMU_DGYRO_CUTOFF`).
    pub angular_accel_cutoff_hz: Option<f64>,
}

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

impl AttitudeNoiseKind {
    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Uniform => "uniform",
            Self::Gaussian => "gaussian",
            Self::Adversarial => "adversarial",
        }
    }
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

/// A scenario file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name.
    pub name: String,
    /// One line for listings.
    #[serde(default)]
    pub description: String,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Seed of the run's RNG (every controller sees the same noise realization).
    #[serde(default)]
    pub seed: u64,
    /// Loop rates.
    #[serde(default)]
    pub rates: RatesSpec,
    /// The plant.
    pub plant: PlantSpec,
    /// Initial state.
    #[serde(default)]
    pub initial: InitialSpec,
    /// What the attitude plants follow.
    pub reference: Option<ReferenceSpec>,
    /// What the quadrotor follows.
    pub trajectory: Option<TrajectorySpec>,
    /// The quadrotor's position loop.
    pub position_control: Option<PositionControlSpec>,
    /// The S^3 reference filter between the attitude setpoint (reference or position loop)
    /// and the attitude controllers, off by default.
    pub attitude_filter: Option<FilterSpec>,
    /// Position metrics ignore the first `transient_s` seconds, default 0.
    pub transient_s: Option<f64>,
    /// Sensor noise.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// The controllers, each run on the same conditions.
    pub controllers: Vec<ControllerSpec>,
}

// ------------------------------------------------------------------ validated model

/// Integer schedule of a run: every loop is a whole divider of the plant rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timing {
    /// Plant steps per second.
    pub plant_hz: u32,
    /// Plant steps per rate-loop tick.
    pub rate_divider: u32,
    /// Plant steps per attitude-loop tick.
    pub attitude_divider: u32,
    /// Plant steps per position-loop tick (quadrotor).
    pub position_divider: u32,
    /// Plant steps in the run.
    pub steps: u64,
}

impl Timing {
    /// Plant step \[s\].
    pub fn dt(&self) -> f64 {
        1.0 / f64::from(self.plant_hz)
    }

    /// Rate-loop period \[s\].
    pub fn rate_dt(&self) -> f64 {
        f64::from(self.rate_divider) / f64::from(self.plant_hz)
    }

    /// Time of plant step `k` \[s\] (exact: an integer tick times the step).
    pub fn time(&self, k: u64) -> f64 {
        k as f64 / f64::from(self.plant_hz)
    }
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

/// Where the attitude controllers' setpoint comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SetpointSource {
    /// An attitude reference (attitude plants).
    Attitude(Reference),
    /// A trajectory through PX4's position loop (the quadrotor).
    Position {
        /// The position and yaw setpoints.
        trajectory: Trajectory,
        /// The position loop.
        control: PositionConfig<f64>,
    },
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it came from, as parsed (stored in logs so a log reproduces its run).
    pub file: ScenarioFile,
    /// Schedule.
    pub timing: Timing,
    /// The plant.
    pub plant: Plant,
    /// Initial plant state.
    pub initial: PlantState,
    /// Where the attitude setpoint comes from.
    pub source: SetpointSource,
    /// The S^3 reference filter on the attitude setpoint, if on.
    pub filter: Option<ReferenceFilterConfig<f64>>,
    /// Position metrics ignore the first this many seconds.
    pub transient_s: f64,
    /// Sensors.
    pub sensors: SensorConfig,
    /// The controllers.
    pub controllers: Vec<ControllerSetup>,
}

impl Scenario {
    /// Load and validate a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_named(&text, &file)
    }

    /// Parse and validate TOML text (errors name the file as `<string>`).
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_named(text, "<string>")
    }

    /// Parse and validate TOML text, naming it `file` in errors.
    pub fn from_toml_named(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let parsed = parse_file(text).map_err(|message| ScenarioError::Parse {
            file: file.to_string(),
            message,
        })?;
        Self::from_file(parsed).map_err(|p| ScenarioError::Invalid {
            file: file.to_string(),
            field: p.field,
            reason: p.reason,
        })
    }

    /// Validate an already-parsed file model.
    pub fn from_file_model(file: ScenarioFile) -> Result<Self, ScenarioError> {
        Self::from_file(file).map_err(|p| ScenarioError::Invalid {
            file: "<model>".to_string(),
            field: p.field,
            reason: p.reason,
        })
    }

    /// The same scenario with another seed.
    pub fn with_seed(&self, seed: u64) -> Self {
        let mut s = self.clone();
        s.file.seed = seed;
        s
    }

    /// The scenario with `overrides` applied: each a dotted path into its TOML structure
    /// (`duration_s`, `noise.attitude.sigma`, `controllers[1].delta`) and a value; the
    /// result is validated like a file, errors naming `file` and the path.
    pub fn with_overrides<'a>(
        &self,
        overrides: impl IntoIterator<Item = (&'a str, toml::Value)>,
        file: &str,
    ) -> Result<Self, ScenarioError> {
        let internal = |message: String| ScenarioError::Parse {
            file: file.to_string(),
            message,
        };
        let mut tree = toml::Value::try_from(&self.file).map_err(|e| internal(e.to_string()))?;
        for (path, value) in overrides {
            set_path(&mut tree, path, value).map_err(|reason| ScenarioError::Invalid {
                file: file.to_string(),
                field: path.to_string(),
                reason,
            })?;
        }
        let text = toml::to_string(&tree).map_err(|e| internal(e.to_string()))?;
        Self::from_toml_named(&text, file).map_err(|e| match e {
            // positions in the generated text would point nowhere the user wrote
            ScenarioError::Parse { file, message } => ScenarioError::Parse {
                file,
                message: match message.find(" (line ") {
                    Some(at) => message[..at].to_string(),
                    None => message,
                },
            },
            other => other,
        })
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.file.seed
    }

    /// The scenario as TOML (what was loaded, normalized).
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.file).unwrap_or_default()
    }

    fn from_file(file: ScenarioFile) -> Result<Self, Problem> {
        let timing = timing(&file)?;
        let plant = plant(&file.plant)?;
        let mut initial = PlantState::new(
            attitude(
                "initial",
                file.initial.attitude_euler_deg,
                file.initial.attitude_quat_wxyz,
                true,
            )?,
            vector3(
                "initial.rate_rad_s",
                file.initial.rate_rad_s.unwrap_or([0.0; 3]),
            )?,
        );
        let source = match (&plant, file.reference, file.trajectory) {
            (Plant::Quadrotor(quad), None, Some(t)) => {
                let trajectory = trajectory(&t)?;
                if file.initial.attitude_euler_deg.is_none()
                    && file.initial.attitude_quat_wxyz.is_none()
                {
                    // Level, heading as the trajectory starts.
                    initial.q = from_euler_zyx(0.0, 0.0, trajectory.start().yaw);
                }
                initial.position = match file.initial.position_ned_m {
                    Some(p) => vector3("initial.position_ned_m", p)?,
                    None => trajectory.start().position,
                };
                initial.velocity = vector3(
                    "initial.velocity_ned_m_s",
                    file.initial.velocity_ned_m_s.unwrap_or([0.0; 3]),
                )?;
                // Rotors start at the hover speed, so hovering is an equilibrium from t = 0.
                let hover = quad
                    .params
                    .rotor_speed_for(quad.params.mass * GRAVITY / 4.0);
                initial.rotor_speed = [hover; 4];
                SetpointSource::Position {
                    trajectory,
                    control: position_control(file.position_control.unwrap_or_default(), quad)?,
                }
            }
            (Plant::Quadrotor(_), _, None) => {
                return Err(problem(
                    "trajectory",
                    "missing: a quadrotor follows a [trajectory]",
                ));
            }
            (Plant::Quadrotor(_), Some(_), _) => {
                return Err(problem(
                    "reference",
                    "a quadrotor follows a [trajectory], not a [reference]",
                ));
            }
            (_, Some(r), None) => {
                for (key, present) in [
                    (
                        "initial.position_ned_m",
                        file.initial.position_ned_m.is_some(),
                    ),
                    (
                        "initial.velocity_ned_m_s",
                        file.initial.velocity_ned_m_s.is_some(),
                    ),
                    ("position_control", file.position_control.is_some()),
                    ("noise.position", file.noise.position.is_some()),
                ] {
                    if present {
                        return Err(problem(key, "only for plant kind = \"quadrotor\""));
                    }
                }
                SetpointSource::Attitude(reference(&r)?)
            }
            (_, _, Some(_)) => {
                return Err(problem(
                    "trajectory",
                    "only for plant kind = \"quadrotor\"; attitude plants follow a [reference]",
                ));
            }
            (_, None, None) => return Err(problem("reference", "missing: give a [reference]")),
        };
        let filter = file
            .attitude_filter
            .map(|f| filter_config(&f))
            .transpose()?;
        let transient_s = non_negative("transient_s", file.transient_s.unwrap_or(0.0))?;
        let sensors = sensors(&file.noise, &timing)?;
        if file.controllers.is_empty() {
            return Err(problem("controllers", "at least one controller is needed"));
        }
        let mut controllers = Vec::with_capacity(file.controllers.len());
        for (i, spec) in file.controllers.iter().enumerate() {
            let setup = controller(i, spec, &plant, &timing)?;
            controllers.push(setup);
        }
        unique_labels(&mut controllers);
        Ok(Self {
            file,
            timing,
            plant,
            initial,
            source,
            filter,
            transient_s,
            sensors,
            controllers,
        })
    }
}

fn parse_file(text: &str) -> Result<ScenarioFile, String> {
    parse_toml(text)
}

/// Deserialize TOML text into a file model; the error is one line with the key path and
/// `line L, column C`.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    let de = toml::Deserializer::parse(text).map_err(|e| {
        // One line: "line L, column C: reason" (the parser's own text spans several).
        let at = e
            .span()
            .map(|s| format!(" at {}", line_column(text, s.start)))
            .unwrap_or_default();
        format!("TOML syntax error{at}: {}", e.message().trim())
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.message().trim().to_string();
        let at = inner
            .span()
            .map(|s| format!(" ({})", line_column(text, s.start)))
            .unwrap_or_default();
        if path.is_empty() || path == "." {
            format!("{msg}{at}")
        } else {
            format!("{path}: {msg}{at}")
        }
    })
}

/// `"line L, column C"` of byte offset `at` (both 1-based, columns in characters).
fn line_column(text: &str, at: usize) -> String {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    format!("line {line}, column {column}")
}

fn finite(field: &str, x: f64) -> Result<f64, Problem> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(problem(field, format!("must be finite (got {x})")))
    }
}

fn positive(field: &str, x: f64) -> Result<f64, Problem> {
    finite(field, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(problem(field, format!("must be > 0 (got {x})")))
    }
}

fn non_negative(field: &str, x: f64) -> Result<f64, Problem> {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(problem(field, format!("must be >= 0 (got {x})")))
    }
}

fn vector3(field: &str, v: [f64; 3]) -> Result<Vector3<f64>, Problem> {
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    Ok(Vector3::from(v))
}

fn spd(field: &str, m: &MatrixSpec) -> Result<Matrix3<f64>, Problem> {
    let mat = m.matrix();
    if mat.iter().any(|x| !x.is_finite()) {
        return Err(problem(field, "must be finite"));
    }
    if !hybrid_core::mayhew::is_symmetric_positive_definite(&mat) {
        return Err(problem(
            field,
            format!("must be symmetric positive-definite (got {mat:?})"),
        ));
    }
    Ok(mat)
}

/// A diagonal matrix's diagonal, each entry > 0.
fn diagonal(field: &str, m: &MatrixSpec) -> Result<Vector3<f64>, Problem> {
    let mat = m.matrix();
    let d = mat.diagonal();
    if (mat - Matrix3::from_diagonal(&d)).amax() != 0.0 {
        return Err(problem(
            field,
            "must be diagonal (a scalar or three numbers)",
        ));
    }
    for i in 0..3 {
        positive(&format!("{field}[{i}]"), d[i])?;
    }
    Ok(d)
}

fn attitude(
    prefix: &str,
    euler_deg: Option<[f64; 3]>,
    quat: Option<[f64; 4]>,
    optional: bool,
) -> Result<UnitQuaternion<f64>, Problem> {
    match (euler_deg, quat) {
        (Some(_), Some(_)) => Err(problem(
            format!("{prefix}.attitude_euler_deg"),
            "give either attitude_euler_deg or attitude_quat_wxyz, not both",
        )),
        (Some(e), None) => {
            let e = vector3(&format!("{prefix}.attitude_euler_deg"), e)?;
            if e.y.abs() > 90.0 {
                return Err(problem(
                    format!("{prefix}.attitude_euler_deg[1]"),
                    format!("pitch must be in [-90, 90] deg (got {})", e.y),
                ));
            }
            Ok(from_euler_zyx(
                e.x.to_radians(),
                e.y.to_radians(),
                e.z.to_radians(),
            ))
        }
        (None, Some(q)) => {
            let field = format!("{prefix}.attitude_quat_wxyz");
            for (i, x) in q.iter().enumerate() {
                finite(&format!("{field}[{i}]"), *x)?;
            }
            safe_normalize(&Quaternion::new(q[0], q[1], q[2], q[3]))
                .ok_or_else(|| problem(field, "must not be zero"))
        }
        (None, None) if optional => Ok(UnitQuaternion::identity()),
        (None, None) => Err(problem(
            format!("{prefix}.attitude_euler_deg"),
            "missing: give attitude_euler_deg or attitude_quat_wxyz",
        )),
    }
}

fn divider(field: &str, plant_hz: f64, loop_hz: f64) -> Result<u32, Problem> {
    positive(field, loop_hz)?;
    let ratio = plant_hz / loop_hz;
    let n = ratio.round();
    if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
        return Err(problem(
            field,
            format!(
                "must divide rates.plant_hz = {plant_hz} into a whole number of steps (got {loop_hz})"
            ),
        ));
    }
    Ok(n as u32)
}

fn timing(file: &ScenarioFile) -> Result<Timing, Problem> {
    let r = &file.rates;
    positive("rates.plant_hz", r.plant_hz)?;
    if r.plant_hz.fract() != 0.0 || r.plant_hz > 1e6 {
        return Err(problem(
            "rates.plant_hz",
            format!(
                "must be a whole number of Hz up to 1e6 (got {})",
                r.plant_hz
            ),
        ));
    }
    let rate_divider = divider("rates.rate_loop_hz", r.plant_hz, r.rate_loop_hz)?;
    let attitude_divider = divider("rates.attitude_loop_hz", r.plant_hz, r.attitude_loop_hz)?;
    if attitude_divider % rate_divider != 0 {
        return Err(problem(
            "rates.attitude_loop_hz",
            format!(
                "must divide rates.rate_loop_hz = {} evenly (got {})",
                r.rate_loop_hz, r.attitude_loop_hz
            ),
        ));
    }
    let position_divider = divider("rates.position_loop_hz", r.plant_hz, r.position_loop_hz)?;
    let duration = positive("duration_s", file.duration_s)?;
    let steps = (duration * r.plant_hz).round();
    if steps > 1e10 {
        return Err(problem(
            "duration_s",
            format!("too long: {steps} plant steps"),
        ));
    }
    Ok(Timing {
        plant_hz: r.plant_hz as u32,
        rate_divider,
        attitude_divider,
        position_divider,
        steps: steps as u64,
    })
}

fn plant(spec: &PlantSpec) -> Result<Plant, Problem> {
    let antx = spec.kind == PlantKind::AntxAttitude;
    let model = spec.model.unwrap_or_default();
    let only_model = |present: bool, key: &str, wanted: AntxModel| {
        if !present {
            Ok(())
        } else if !antx {
            Err(problem(
                format!("plant.{key}"),
                "only for kind = \"antx_attitude\"",
            ))
        } else if model != wanted {
            let name = |m: AntxModel| match m {
                AntxModel::Identified => "identified",
                AntxModel::Physical => "physical",
            };
            Err(problem(
                format!("plant.{key}"),
                format!(
                    "only for model = \"{}\" (this plant's model is \"{}\")",
                    name(wanted),
                    name(model)
                ),
            ))
        } else {
            Ok(())
        }
    };
    if spec.model.is_some() && !antx {
        return Err(problem("plant.model", "only for kind = \"antx_attitude\""));
    }
    if spec.rate_damping_1_s.is_some() && !antx && spec.kind != PlantKind::Quadrotor {
        return Err(problem(
            "plant.rate_damping_1_s",
            "only for kind = \"antx_attitude\" (model = \"identified\") or \"quadrotor\"",
        ));
    }
    if spec.kind != PlantKind::Quadrotor {
        only_model(
            spec.rate_damping_1_s.is_some(),
            "rate_damping_1_s",
            AntxModel::Identified,
        )?;
    }
    only_model(
        spec.moment_gain_rad_s2.is_some(),
        "moment_gain_rad_s2",
        AntxModel::Identified,
    )?;
    only_model(
        spec.input_delay_samples.is_some(),
        "input_delay_samples",
        AntxModel::Identified,
    )?;
    only_model(
        spec.torque_max_n_m.is_some(),
        "torque_max_n_m",
        AntxModel::Physical,
    )?;
    if antx && model == AntxModel::Identified && spec.inertia_kg_m2.is_some() {
        return Err(problem(
            "plant.inertia_kg_m2",
            "the identified ANT-X model has no inertia (only model = \"physical\" has one)",
        ));
    }
    for (key, present) in [
        ("mass_kg", spec.mass_kg.is_some()),
        ("arm_length_m", spec.arm_length_m.is_some()),
        ("thrust_max_n", spec.thrust_max_n.is_some()),
        ("yaw_moment_ratio_m", spec.yaw_moment_ratio_m.is_some()),
        (
            "motor_time_constant_s",
            spec.motor_time_constant_s.is_some(),
        ),
        (
            "rotor_speed_max_rad_s",
            spec.rotor_speed_max_rad_s.is_some(),
        ),
        ("linear_drag_kg_s", spec.linear_drag_kg_s.is_some()),
    ] {
        if present && spec.kind != PlantKind::Quadrotor {
            return Err(problem(
                format!("plant.{key}"),
                "only for kind = \"quadrotor\"",
            ));
        }
    }
    only_model(
        spec.actuator_time_constant_s.is_some(),
        "actuator_time_constant_s",
        AntxModel::Physical,
    )?;
    let inertia = |default: Option<[f64; 3]>| -> Result<Inertia, Problem> {
        let m = match (spec.inertia_kg_m2, default) {
            (Some(m), _) => spd("plant.inertia_kg_m2", &m)?,
            (None, Some(d)) => Matrix3::from_diagonal(&Vector3::from(d)),
            (None, None) => {
                return Err(problem(
                    "plant.inertia_kg_m2",
                    "missing (required for this plant)",
                ));
            }
        };
        Inertia::new(m)
            .ok_or_else(|| problem("plant.inertia_kg_m2", "must be symmetric positive-definite"))
    };
    Ok(match spec.kind {
        PlantKind::Kinematic => {
            if spec.inertia_kg_m2.is_some() {
                return Err(problem(
                    "plant.inertia_kg_m2",
                    "a kinematic plant has no inertia",
                ));
            }
            Plant::Kinematic
        }
        PlantKind::RigidBody => Plant::RigidBody {
            inertia: inertia(None)?,
        },
        PlantKind::Quadrotor => {
            let d = QuadrotorParams::antx();
            let mut params = QuadrotorParams {
                mass: positive("plant.mass_kg", spec.mass_kg.unwrap_or(d.mass))?,
                inertia: inertia(Some(ANTX_QUADROTOR_INERTIA_DIAG))?,
                mixer: d.mixer,
                motor_time_constant: positive(
                    "plant.motor_time_constant_s",
                    spec.motor_time_constant_s.unwrap_or(d.motor_time_constant),
                )?,
                rotor_speed_max: positive(
                    "plant.rotor_speed_max_rad_s",
                    spec.rotor_speed_max_rad_s.unwrap_or(d.rotor_speed_max),
                )?,
                linear_drag: vector3(
                    "plant.linear_drag_kg_s",
                    spec.linear_drag_kg_s.unwrap_or([0.0; 3]),
                )?,
                angular_damping: vector3(
                    "plant.rate_damping_1_s",
                    spec.rate_damping_1_s.unwrap_or(ANTX_RATE_DAMPING),
                )?,
            };
            for i in 0..3 {
                non_negative(
                    &format!("plant.linear_drag_kg_s[{i}]"),
                    params.linear_drag[i],
                )?;
                non_negative(
                    &format!("plant.rate_damping_1_s[{i}]"),
                    params.angular_damping[i],
                )?;
            }
            params.mixer.arm_length_m = positive(
                "plant.arm_length_m",
                spec.arm_length_m.unwrap_or(d.mixer.arm_length_m),
            )?;
            params.mixer.thrust_max_n = positive(
                "plant.thrust_max_n",
                spec.thrust_max_n.unwrap_or(d.mixer.thrust_max_n),
            )?;
            params.mixer.yaw_moment_ratio_m = positive(
                "plant.yaw_moment_ratio_m",
                spec.yaw_moment_ratio_m
                    .unwrap_or(d.mixer.yaw_moment_ratio_m),
            )?;
            if params.hover_thrust() >= 1.0 {
                return Err(problem(
                    "plant.thrust_max_n",
                    format!(
                        "4 motors of {} N cannot lift {} kg",
                        params.mixer.thrust_max_n, params.mass
                    ),
                ));
            }
            Plant::Quadrotor(
                Quadrotor::new(params).ok_or_else(|| {
                    problem("plant.arm_length_m", "the mixer rejects this geometry")
                })?,
            )
        }
        PlantKind::AntxAttitude if model == AntxModel::Identified => {
            let d = IdentifiedAxes::antx();
            let damping = vector3(
                "plant.rate_damping_1_s",
                spec.rate_damping_1_s.unwrap_or(ANTX_RATE_DAMPING),
            )?;
            for i in 0..3 {
                non_negative(&format!("plant.rate_damping_1_s[{i}]"), damping[i])?;
            }
            let moment_gain = vector3(
                "plant.moment_gain_rad_s2",
                spec.moment_gain_rad_s2.unwrap_or(ANTX_MOMENT_GAIN),
            )?;
            for i in 0..3 {
                positive(&format!("plant.moment_gain_rad_s2[{i}]"), moment_gain[i])?;
            }
            let input_delay_samples = spec.input_delay_samples.unwrap_or(d.input_delay_samples);
            if input_delay_samples > MAX_INPUT_DELAY_SAMPLES {
                return Err(problem(
                    "plant.input_delay_samples",
                    format!(
                        "at most {MAX_INPUT_DELAY_SAMPLES} rate-loop samples (got {input_delay_samples})"
                    ),
                ));
            }
            Plant::AntxIdentified(IdentifiedAxes {
                damping,
                moment_gain,
                input_delay_samples,
            })
        }
        PlantKind::AntxAttitude => {
            let torque_max = vector3(
                "plant.torque_max_n_m",
                spec.torque_max_n_m.unwrap_or(ANTX_TORQUE_MAX),
            )?;
            for i in 0..3 {
                positive(&format!("plant.torque_max_n_m[{i}]"), torque_max[i])?;
            }
            Plant::AntxPhysical {
                inertia: inertia(Some(ANTX_INERTIA_DIAG))?,
                torque_max,
                actuator_time_constant: positive(
                    "plant.actuator_time_constant_s",
                    spec.actuator_time_constant_s
                        .unwrap_or(ANTX_ACTUATOR_TIME_CONSTANT),
                )?,
            }
        }
    })
}

fn reference(spec: &ReferenceSpec) -> Result<Reference, Problem> {
    let q = attitude(
        "reference",
        spec.attitude_euler_deg,
        spec.attitude_quat_wxyz,
        false,
    )?;
    match spec.kind {
        ReferenceKind::Hold => {
            if spec.rate_amplitude_rad_s.is_some() || spec.rate_frequency_rad_s.is_some() {
                return Err(problem(
                    "reference.rate_amplitude_rad_s",
                    "only for kind = \"sinusoidal_rate\"",
                ));
            }
            Ok(Reference::Hold { q_d: q })
        }
        ReferenceKind::SinusoidalRate => {
            let a = spec
                .rate_amplitude_rad_s
                .ok_or_else(|| problem("reference.rate_amplitude_rad_s", "missing"))?;
            let f = spec
                .rate_frequency_rad_s
                .ok_or_else(|| problem("reference.rate_frequency_rad_s", "missing"))?;
            Ok(Reference::SinusoidalRate {
                q0: q,
                amplitude: vector3("reference.rate_amplitude_rad_s", a)?,
                frequency: positive("reference.rate_frequency_rad_s", f)?,
            })
        }
    }
}

fn trajectory(t: &TrajectorySpec) -> Result<Trajectory, Problem> {
    let position = vector3("trajectory.position_ned_m", t.position_ned_m)?;
    let yaw = finite("trajectory.yaw_deg", t.yaw_deg.unwrap_or(0.0))?.to_radians();
    let at = non_negative("trajectory.step_time_s", t.step_time_s.unwrap_or(1.0))?;
    let only = |present: bool, key: &str, kinds: &[TrajectoryKind]| {
        if present && !kinds.contains(&t.kind) {
            Err(problem(
                format!("trajectory.{key}"),
                "not a parameter of this trajectory kind",
            ))
        } else {
            Ok(())
        }
    };
    use TrajectoryKind as K;
    only(t.target_ned_m.is_some(), "target_ned_m", &[K::PositionStep])?;
    only(t.target_yaw_deg.is_some(), "target_yaw_deg", &[K::YawStep])?;
    only(
        t.step_time_s.is_some(),
        "step_time_s",
        &[K::PositionStep, K::YawStep],
    )?;
    for (key, present) in [
        ("radius_m", t.radius_m.is_some()),
        ("angular_rate_rad_s", t.angular_rate_rad_s.is_some()),
        ("turns", t.turns.is_some()),
        ("hold_s", t.hold_s.is_some()),
        ("entry", t.entry.is_some()),
        ("feed_forward", t.feed_forward.is_some()),
    ] {
        only(present, key, &[K::Circle])?;
    }
    Ok(match t.kind {
        K::Hold => Trajectory::Hold { position, yaw },
        K::PositionStep => Trajectory::PositionStep {
            from: position,
            to: vector3(
                "trajectory.target_ned_m",
                t.target_ned_m
                    .ok_or_else(|| problem("trajectory.target_ned_m", "missing"))?,
            )?,
            yaw,
            at,
        },
        K::YawStep => Trajectory::YawStep {
            position,
            from: yaw,
            to: finite(
                "trajectory.target_yaw_deg",
                t.target_yaw_deg
                    .ok_or_else(|| problem("trajectory.target_yaw_deg", "missing"))?,
            )?
            .to_radians(),
            at,
        },
        K::Circle => Trajectory::Circle {
            centre: position,
            radius: positive(
                "trajectory.radius_m",
                t.radius_m
                    .ok_or_else(|| problem("trajectory.radius_m", "missing"))?,
            )?,
            rate: positive(
                "trajectory.angular_rate_rad_s",
                t.angular_rate_rad_s
                    .ok_or_else(|| problem("trajectory.angular_rate_rad_s", "missing"))?,
            )?,
            turns: positive("trajectory.turns", t.turns.unwrap_or(1.0))?,
            hold: non_negative("trajectory.hold_s", t.hold_s.unwrap_or(1.0))?,
            entry: t.entry.unwrap_or_default(),
            yaw,
            feed_forward: t.feed_forward.unwrap_or(false),
        },
    })
}

fn position_control(
    spec: PositionControlSpec,
    quad: &Quadrotor,
) -> Result<PositionConfig<f64>, Problem> {
    let mut c = PositionConfig::px4_default();
    c.hover_thrust = quad.params.hover_thrust();
    let set = |field: &mut Vector3<f64>, key: &str, v: Option<[f64; 3]>| -> Result<(), Problem> {
        if let Some(v) = v {
            *field = vector3(&format!("position_control.{key}"), v)?;
        }
        Ok(())
    };
    set(&mut c.gain_pos_p, "pos_p", spec.pos_p)?;
    set(&mut c.gain_vel_p, "vel_p", spec.vel_p)?;
    set(&mut c.gain_vel_i, "vel_i", spec.vel_i)?;
    set(&mut c.gain_vel_d, "vel_d", spec.vel_d)?;
    if let Some(t) = spec.tilt_max_deg {
        c.tilt_max = finite("position_control.tilt_max_deg", t)?.to_radians();
    }
    if let Some(h) = spec.hover_thrust {
        c.hover_thrust = h;
    }
    c.validate()
        .map_err(|e| from_config("position_control", e))?;
    Ok(c)
}

fn filter_config(f: &FilterSpec) -> Result<ReferenceFilterConfig<f64>, Problem> {
    let mut c = ReferenceFilterConfig::thesis();
    c.natural_frequency = positive(
        "reference.filter.natural_frequency_rad_s",
        f.natural_frequency_rad_s,
    )?;
    c.damping = non_negative("reference.filter.damping", f.damping)?;
    c.discretization = f.discretization;
    Ok(c)
}

fn sensors(spec: &NoiseSpec, timing: &Timing) -> Result<SensorConfig, Problem> {
    let mut cfg = SensorConfig::default();
    if let Some(a) = spec.attitude {
        let sigma = || -> Result<f64, Problem> {
            non_negative(
                "noise.attitude.sigma",
                a.sigma
                    .ok_or_else(|| problem("noise.attitude.sigma", "missing"))?,
            )
        };
        let not_for = |present: bool, key: &str| {
            if present {
                Err(problem(
                    format!("noise.attitude.{key}"),
                    "not a parameter of this noise kind",
                ))
            } else {
                Ok(())
            }
        };
        cfg.attitude = match a.kind {
            AttitudeNoiseKind::None => {
                not_for(a.sigma.is_some(), "sigma")?;
                AttitudeNoise::None
            }
            AttitudeNoiseKind::Uniform => AttitudeNoise::Uniform { sigma: sigma()? },
            AttitudeNoiseKind::Gaussian => AttitudeNoise::Gaussian { sigma: sigma()? },
            AttitudeNoiseKind::Adversarial => {
                not_for(a.sigma.is_some(), "sigma")?;
                let alpha = non_negative("noise.attitude.alpha", a.alpha.unwrap_or(0.1))?;
                if alpha > 1.0 {
                    return Err(problem(
                        "noise.attitude.alpha",
                        format!("must be <= 1 (got {alpha})"),
                    ));
                }
                AttitudeNoise::Adversarial {
                    alpha,
                    lambda: non_negative("noise.attitude.lambda_s", a.lambda_s.unwrap_or(0.1))?,
                }
            }
        };
        if a.kind != AttitudeNoiseKind::Adversarial {
            not_for(a.alpha.is_some(), "alpha")?;
            not_for(a.lambda_s.is_some(), "lambda_s")?;
        }
        let delay = non_negative("noise.attitude.delay_s", a.delay_s.unwrap_or(0.0))?;
        let steps = delay * f64::from(timing.plant_hz);
        if (steps - steps.round()).abs() > 1e-6 || steps > 1e6 {
            return Err(problem(
                "noise.attitude.delay_s",
                format!(
                    "must be a whole number of plant steps of {} s (got {delay})",
                    timing.dt()
                ),
            ));
        }
        cfg.attitude_delay_steps = steps.round() as usize;
    }
    if let Some(g) = spec.gyro {
        cfg.gyro = GyroNoise {
            sigma: non_negative("noise.gyro.sigma_rad_s", g.sigma_rad_s)?,
            bias: vector3("noise.gyro.bias_rad_s", g.bias_rad_s)?,
            bias_walk: non_negative(
                "noise.gyro.bias_walk_rad_s_sqrt_s",
                g.bias_walk_rad_s_sqrt_s,
            )?,
        };
    }
    if let Some(p) = spec.position {
        cfg.position_sigma = (
            non_negative("noise.position.sigma_m", p.sigma_m)?,
            non_negative("noise.position.velocity_sigma_m_s", p.velocity_sigma_m_s)?,
        );
    }
    if let Some(fc) = spec.angular_accel_cutoff_hz {
        cfg.alpha_cutoff_hz = non_negative("noise.angular_accel_cutoff_hz", fc)?;
    }
    Ok(cfg)
}

fn controller(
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

fn unique_labels(controllers: &mut [ControllerSetup]) {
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

/// Set `path` (`a.b[1].c` or `a.b.1.c`) in a TOML tree.
pub fn set_path(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), String> {
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (name, rest) = part.split_once('[').unwrap_or((part, ""));
        if !name.is_empty() {
            segments.push(name.to_string());
        }
        for idx in rest.split('[') {
            let idx = idx.trim_end_matches(']');
            if !idx.is_empty() {
                segments.push(idx.to_string());
            }
        }
    }
    let Some((last, parents)) = segments.split_last() else {
        return Err("empty path".into());
    };
    let mut node = root;
    for seg in parents {
        node = match node {
            toml::Value::Table(t) => t
                .entry(seg.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            toml::Value::Array(a) => {
                let i: usize = seg
                    .parse()
                    .map_err(|_| format!("`{seg}` is not a list index"))?;
                let n = a.len();
                a.get_mut(i)
                    .ok_or_else(|| format!("index {i} out of range (the list has {n})"))?
            }
            _ => return Err(format!("`{seg}`: not a table or a list")),
        };
    }
    match node {
        toml::Value::Table(t) => {
            t.insert(last.clone(), value);
        }
        toml::Value::Array(a) => {
            let i: usize = last
                .parse()
                .map_err(|_| format!("`{last}` is not a list index"))?;
            let n = a.len();
            *a.get_mut(i)
                .ok_or_else(|| format!("index {i} out of range (the list has {n})"))? = value;
        }
        _ => return Err(format!("`{last}`: parent is not a table or a list")),
    }
    Ok(())
}
