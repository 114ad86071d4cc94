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
//!
//! **Code.** In reading order: the semantics and their detection (`semantics`), the logged
//! topics as time-sorted columns and the pairing of each rate setpoint with its inputs
//! (`inputs`), the law's gains over time (`parameters`), the laws stepped on each tick
//! (`laws`), the replay itself: its options, errors, loop and result (`run`), the
//! statistics (`stats`), the hybrid against the baseline (`hybrid`) and the report
//! (`table`). Everything public is re-exported here.

mod hybrid;
mod inputs;
mod laws;
mod parameters;
mod run;
mod semantics;
mod stats;
mod table;

pub use hybrid::HybridDifference;
pub use laws::ReplaySample;
pub use run::{Replay, ReplayError, ReplayOptions, replay};
pub use semantics::{Detection, Semantics, detect};
pub use stats::{Agreement, AxisStats, percentile};
pub use table::table;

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
