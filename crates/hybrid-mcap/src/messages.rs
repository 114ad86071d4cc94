//! The messages of a log, as JSON (one struct per schema). Field names carry their units;
//! angles in degrees where the name says `_deg`, otherwise SI (rad, rad/s, m, N).

use schemars::JsonSchema;
use serde::Serialize;

/// A timestamp as Foxglove's JSON schemas spell it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, `[0, 1e9)`.
    pub nsec: u32,
}

impl Time {
    /// From nanoseconds since the start of the run.
    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A unit quaternion `[w, x, y, z]`, body -> NED (Hamilton).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct Quat {
    /// Scalar part.
    pub w: f64,
    /// x (N / roll axis).
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl From<[f64; 4]> for Quat {
    fn from(q: [f64; 4]) -> Self {
        Self {
            w: q[0],
            x: q[1],
            y: q[2],
            z: q[3],
        }
    }
}

/// A 3-vector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct Vec3 {
    /// x (N in NED, forward in FRD).
    pub x: f64,
    /// y (E in NED, right in FRD).
    pub y: f64,
    /// z (D in NED, down in FRD).
    pub z: f64,
}

impl From<[f64; 3]> for Vec3 {
    fn from(v: [f64; 3]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

/// Roll, pitch, yaw components (ZYX Euler angles, or a per-axis command).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct Axes {
    /// Roll (about body x).
    pub roll: f64,
    /// Pitch (about body y).
    pub pitch: f64,
    /// Yaw (about body z).
    pub yaw: f64,
}

impl Axes {
    /// From `[roll, pitch, yaw]`.
    pub fn from_array(v: [f64; 3]) -> Self {
        Self {
            roll: v[0],
            pitch: v[1],
            yaw: v[2],
        }
    }

    /// From radians, in degrees.
    pub fn degrees(v: [f64; 3]) -> Self {
        Self::from_array(v.map(f64::to_degrees))
    }
}

/// `hybrid_attitude.Truth`: the plant's true state and its error from the setpoints in
/// force, at the log's truth rate.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Truth {
    /// Simulated time.
    pub timestamp: Time,
    /// Simulated time \[s\].
    pub t: f64,
    /// True attitude.
    pub q: Quat,
    /// True ZYX Euler angles \[deg\].
    pub euler_deg: Axes,
    /// True body rate, FRD \[rad/s\].
    pub omega: Vec3,
    /// True attitude error `q_d^-1 q` (thesis 1.28), `q_d` the setpoint in force.
    pub q_e: Quat,
    /// True attitude error angle `2 atan2(|eps_e|, |eta_e|)` \[deg\], in \[0, 180\].
    pub att_err_deg: f64,
    /// Quadrotor: position, NED \[m\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position: Option<Vec3>,
    /// Quadrotor: velocity, NED \[m/s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec3>,
    /// Quadrotor: the position setpoint in force, NED \[m\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_sp: Option<Vec3>,
    /// Quadrotor: `|position - position_sp|` \[m\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pos_err_m: Option<f64>,
}

/// `hybrid_attitude.AttitudeSample`: the attitude sensor's sample, at the attitude rate.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct AttitudeSample {
    /// Simulated time.
    pub timestamp: Time,
    /// Simulated time \[s\].
    pub t: f64,
    /// The sample (noisy, delayed, flipped or held as the scenario says).
    pub q_meas: Quat,
}

/// `hybrid_attitude.Control`: one rate-loop tick of the controller, what it was given and
/// what it commanded.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Control {
    /// Simulated time.
    pub timestamp: Time,
    /// Simulated time \[s\].
    pub t: f64,
    /// Gyro sample of this tick, FRD \[rad/s\].
    pub omega_meas: Vec3,
    /// Attitude setpoint (after the reference filter, if any).
    pub q_d: Quat,
    /// Its ZYX Euler angles \[deg\].
    pub euler_d_deg: Axes,
    /// Desired rate `omega_d`, desired frame \[rad/s\].
    pub omega_d: Vec3,
    /// The controller's attitude error (from the attitude sample).
    pub q_e_meas: Quat,
    /// `h eta_meas` (`eta_meas = q_e_meas.w`): the logic jumps when it falls below `-delta`.
    pub h_eta_meas: f64,
    /// The cascade's body-rate setpoint \[rad/s\] (zero for torque laws).
    pub rate_sp: Vec3,
    /// The command per body axis (the channel's metadata `u_kind` says what it holds:
    /// `moments`, normalized +-1; `torque` \[N m\]; `rate` \[rad/s\]).
    pub u: Axes,
    /// Quadrotor: the collective thrust the mixer used (normalized, 0..1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thrust_sp: Option<f64>,
    /// Quadrotor: motor thrust commands after the mixer \[N\], PX4 motor numbering 1-4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_thrust_n: Option<[f64; 4]>,
}

/// `hybrid_attitude.Logic`: a point of the logic variable's hybrid arc (at the start, on
/// both sides of every jump, at the end).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Logic {
    /// Simulated time.
    pub timestamp: Time,
    /// Simulated time \[s\].
    pub t: f64,
    /// Logic variable, +1 or -1 (baseline: the sign PX4's `canonical()` picked).
    pub h: i8,
    /// Jumps so far (the `j` of hybrid time `(t, j)`).
    pub j: u32,
}

/// The discrete part of the hybrid state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
pub struct Discrete {
    /// Logic variable, +1 or -1.
    pub h: i8,
    /// Jump counter.
    pub j: u32,
}

/// `hybrid_attitude.Jump`: one jump of `h`, at hybrid time `(t, j)` (`j` after the jump).
/// Attitude and rate do not jump: `q` and `omega` are the state on both sides.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Jump {
    /// Simulated time of the jump.
    pub timestamp: Time,
    /// Simulated time \[s\].
    pub t: f64,
    /// Jump count after this jump.
    pub j: u32,
    /// `(h, j)` just before.
    pub before: Discrete,
    /// `(h, j)` just after.
    pub after: Discrete,
    /// Measured `eta_e` that triggered it.
    pub eta_meas: f64,
    /// True `eta_e` at the jump.
    pub eta: f64,
    /// Attitude at the jump (true).
    pub q: Quat,
    /// Body rate at the jump (true) \[rad/s\].
    pub omega: Vec3,
}

/// A quaternion in Foxglove's field order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FoxgloveQuaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl From<[f64; 4]> for FoxgloveQuaternion {
    fn from(q: [f64; 4]) -> Self {
        Self {
            x: q[1],
            y: q[2],
            z: q[3],
            w: q[0],
        }
    }
}

/// `foxglove.FrameTransform`.
#[derive(Debug, Clone, Serialize)]
pub struct FrameTransform<'a> {
    /// Time of the transform.
    pub timestamp: Time,
    /// Parent frame.
    pub parent_frame_id: &'a str,
    /// Child frame.
    pub child_frame_id: &'a str,
    /// Child origin in the parent frame.
    pub translation: Vec3,
    /// Child orientation in the parent frame.
    pub rotation: FoxgloveQuaternion,
}

/// `foxglove.Pose`.
#[derive(Debug, Clone, Serialize)]
pub struct Pose {
    /// Position.
    pub position: Vec3,
    /// Orientation.
    pub orientation: FoxgloveQuaternion,
}

/// `foxglove.PoseInFrame`.
#[derive(Debug, Clone, Serialize)]
pub struct PoseInFrame<'a> {
    /// Time of the pose.
    pub timestamp: Time,
    /// Frame of the pose.
    pub frame_id: &'a str,
    /// The pose.
    pub pose: Pose,
}
