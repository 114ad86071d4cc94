//! The scenario file as written: serde types, unknown keys rejected, units in key names.

use crate::control::registry::ControllerSpec;
use crate::model::disturbance_spec::DisturbancesSpec;
use crate::model::noise_spec::AttitudeNoiseSpec;
use crate::model::registry::PlantSpec;
use crate::setpoint::trajectory::CircleEntry;
use hybrid_core::reference::FilterDiscretization;

use serde::{Deserialize, Serialize};

/// Loop rates \[Hz\] (the ANT-X defaults).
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

/// `[attitude_filter]`: the S^3 reference filter (2.35)-(2.38) on the attitude setpoint.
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
    /// Disturbances, faults and model mismatch, none by default.
    pub disturbances: Option<DisturbancesSpec>,
    /// The controllers, each run on the same conditions.
    pub controllers: Vec<ControllerSpec>,
}
