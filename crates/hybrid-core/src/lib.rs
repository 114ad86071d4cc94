//! # hybrid-core
//!
//! Robust hybrid attitude control for multirotors, `#![no_std]`, allocation-free, no clock,
//! no `unsafe`, generic over `f32` (flight controller) and `f64` (host). It implements the
//! laws of the thesis *UAV robust attitude hybrid controller* (Politecnico di Milano, ANT-X
//! quadrotor on PX4); equation numbers like (2.13) are the thesis'.
//!
//! | controller | type | thesis |
//! |---|---|---|
//! | baseline: PX4 attitude P (sign of `canonical()`) -> PX4 rate PID -> `+-1` | [`Cascade::baseline`] | 1.4.3, (1.34) |
//! | hybrid kinematic: the same with the hysteretic `h` | [`Cascade::hybrid`] | 2.4.1, (2.33) |
//! | continuous: the same with `+1` (unwinds) | [`Cascade::continuous`] | 1.4.2 |
//! | Mayhew's hybrid torque law `tau = -c h eps_e - K_omega omega` | [`MayhewLaw`] | 2.2, (2.23) |
//! | Su's hybrid PID-like tracking law `tau = -Xi - h (J C_i + c_p I) eps_e - C_d omega_e - C_d C_i I_e` | [`HybridPidLikeLaw`] | 2.3, (2.30) |
//! | ANT-X hybrid PID `u = -(C_d omega_e + (J C_i + c_p I) h eps_e + C_i C_d I_e)` -> `+-1` | [`AntxHybridPid`] | 2.4.2, (2.34) |
//!
//! Building blocks: [`quat`] (error quaternion, `R(q)`, `A(q)`, Euler ZYX, exponential map,
//! PX4's `canonical()`), [`logic`] (the logic variable and the one [`SignRule`]),
//! [`attitude`] (the P law with yaw weight), [`rate`] (PX4's `RateControl`).
//! For the full quadrotor: [`position`] (PX4's `PositionControl`: position and velocity
//! loops to a thrust vector and attitude setpoint) and [`mixer`] (the quad X mixer of
//! (1.20)-(1.24) with PX4's airmode-off priorities and saturation feedback).
//!
//! ## Conventions
//!
//! NED inertial frame, FRD body frame; `q = [w, x, y, z]` (Hamilton, (1.15)) rotates body
//! vectors into NED; attitude error `q_e = q_d^-1 (x) q` (1.28); SI units (rad, rad/s, N m).
//! Moments out of the cascades are normalized to `[-1, 1]`.
//!
//! ## A firmware-style loop
//!
//! Build once at start-up (configs are validated: a bad gain is an error, not a panic), then
//! step at the loop rate. Here a 1 kHz rate loop with the attitude law at 250 Hz:
//!
//! ```
//! use hybrid_core::{Cascade, CascadeConfig, Controller, Measurement, AttitudeSetpoint,
//!                   SamplePeriod, SignRule, quat};
//! use nalgebra::Vector3;
//!
//! let period = SamplePeriod::<f32>::from_hz(1000.0)?;
//! let config = CascadeConfig::thesis(SignRule::thesis_hybrid());
//! let mut ctrl = Cascade::new(config, period)?;
//!
//! // Hold a yaw of 90 deg from level.
//! let setpoint = AttitudeSetpoint::hold(quat::from_euler_zyx(0.0, 0.0, 90f32.to_radians()));
//! let mut q = quat::from_euler_zyx(0.0f32, 0.0, 0.0);
//! let mut omega = Vector3::zeros();
//! for _tick in 0..1000 {
//!     let out = ctrl.step(&Measurement::new(q, omega), &setpoint);
//!     assert!(out.moments.iter().all(|u| u.abs() <= 1.0));
//!     // (Firmware hands `out.moments` to the mixer and logs `out.h`, `out.jumps`.)
//!     // Here: a crude plant, rate follows the moment command.
//!     omega += out.moments * 50.0 * period.dt();
//!     q = quat::exp_map_step(&q, &omega, period.dt());
//! }
//! assert_eq!(ctrl.state().attitude.logic.jumps, 0);
//! # Ok::<(), hybrid_core::ConfigError>(())
//! ```
//!
//! ## Firmware guide
//!
//! The example `examples/firmware-m4f` of the repository is a complete bare-metal program
//! for a Cortex-M4F that does what follows; the README's *Firmware* section gives its cost
//! (instructions per step, flash, RAM) measured under QEMU.
//!
//! **Add the crate** with its default features: `hybrid-core = { path = "...",
//! version = "0.1" }` brings `libm`, pure-Rust math for targets without `std`; the core
//! needs no allocator, no `unsafe`, no global state and no clock. Do not enable `std` on the
//! firmware (it needs the platform's C math library). `serde` is only for configs and
//! telemetry sent over a link. Use the re-exported [`nalgebra`] (`hybrid_core::nalgebra`)
//! rather than a second copy of your own.
//!
//! **Pick `f32`.** The FPU of a Cortex-M4F (and of most flight controllers) is single
//! precision: `f32` arithmetic is one instruction, `f64` is emulated in software. Every type
//! is generic; write `Cascade<f32>`, `Measurement<f32>`, `SamplePeriod::<f32>::from_hz`.
//!
//! **Build the controller at start-up**, from a config (`CascadeConfig::thesis`,
//! `CascadeConfig::px4_default`, or your gains loaded from parameters) and the period you
//! will really step it at: [`Cascade::new`] validates both and returns a [`ConfigError`]
//! instead of panicking. Handle it before arming (refuse to arm, or fall back to defaults);
//! after that nothing can fail: `step` has no error path, allocates nothing and never
//! panics. Retune in flight with [`Cascade::set_config`] (validated, state kept). In a
//! firmware, print the error's `field` rather than the whole error: its `Display` formats
//! the offending value as `f64`, which links float formatting (about 14 KiB of flash).
//!
//! **Call it from the control interrupt or task**, at the rate-loop period: one context owns
//! the controller (a plain value, a couple of hundred bytes; `step` takes `&mut self`), so
//! it needs no lock. With RTIC it is a `#[local]` resource of the task bound to the gyro's
//! data-ready interrupt (or to a timer); the task reads the gyro and the latest attitude
//! estimate, steps, hands the moments to the mixer, and copies what telemetry needs into a
//! `#[shared]` resource or a channel for a lower-priority task. With Embassy it lives in the
//! task that awaits the gyro's data ready (or a `Ticker` at the rate-loop period) and sends
//! telemetry through a `Channel` or `Signal`. The attitude law runs on every
//! `attitude_divider`-th call by itself; call `step` on every gyro sample.
//!
//! **Feed it** a [`Measurement`]: the attitude estimate as a quaternion body (FRD) -> NED,
//! `[w, x, y, z]` (the core renormalizes it; a NaN or zero one is flagged in
//! [`InputFault`] and not used), the body rates in rad/s in the FRD body frame (convert from
//! the gyro's units and axes), and the angular acceleration if the estimator has one (else
//! zero). After mixing, report the mixer's saturation with
//! [`Cascade::set_mixer_saturation`] so the rate integrator does not wind up, and call
//! [`Cascade::set_landed`] on the ground to freeze it.
//!
//! **Read `h` and the jump counter for telemetry** from the [`CascadeOutput`]: `h` (a
//! [`LogicVar`], `as_i8()` for a log), `jumped` (this tick), `jumps` (since reset,
//! saturating), `q_e.w` (`eta_e`, what the hysteresis compares with `-delta`), `fault` and
//! `saturation`. Sampled at a telemetry rate, a change of `jumps` between two samples shows
//! that `h` jumped in between; a count that keeps rising in hover means attitude noise
//! larger than `delta`.
//!
//! ```
//! use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
//! use hybrid_core::{AttitudeSetpoint, Cascade, CascadeConfig, ConfigError, Controller,
//!                   Measurement, SamplePeriod, Saturation, SignRule};
//!
//! /// What the rate-loop interrupt (or task) owns.
//! struct RateLoop {
//!     ctrl: Cascade<f32>,
//! }
//!
//! /// What it hands the telemetry task each tick.
//! struct Telemetry {
//!     h: i8,
//!     jumps: u32,
//!     eta_e: f32,
//!     fault: bool,
//! }
//!
//! impl RateLoop {
//!     /// At start-up, before arming.
//!     fn new() -> Result<Self, ConfigError> {
//!         let period = SamplePeriod::from_hz(1000.0)?;
//!         let ctrl = Cascade::new(CascadeConfig::thesis(SignRule::thesis_hybrid()), period)?;
//!         Ok(Self { ctrl })
//!     }
//!
//!     /// On every gyro sample: rates in deg/s (already in FRD axes), the estimator's
//!     /// quaternion `[w, x, y, z]` body -> NED; gives the normalized moments.
//!     fn on_gyro(
//!         &mut self,
//!         gyro_dps: [f32; 3],
//!         q_est: [f32; 4],
//!         setpoint: &AttitudeSetpoint<f32>,
//!         mixer: Saturation,
//!     ) -> ([f32; 3], Telemetry) {
//!         let [w, x, y, z] = q_est;
//!         let meas = Measurement::new(
//!             UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
//!             Vector3::from(gyro_dps) * (core::f32::consts::PI / 180.0),
//!         );
//!         let out = self.ctrl.step(&meas, setpoint);
//!         self.ctrl.set_mixer_saturation(mixer); // the mixer's flags for the next step
//!         let telemetry = Telemetry {
//!             h: out.h.as_i8(),
//!             jumps: out.jumps,
//!             eta_e: out.q_e.w,
//!             fault: out.fault.any(),
//!         };
//!         (out.moments.into(), telemetry)
//!     }
//! }
//!
//! let mut rate_loop = RateLoop::new()?;
//! let level = AttitudeSetpoint::hold(UnitQuaternion::identity());
//! let (moments, telemetry) =
//!     rate_loop.on_gyro([0.0; 3], [1.0, 0.0, 0.0, 0.0], &level, Saturation::default());
//! assert_eq!(moments, [0.0; 3]);
//! assert_eq!((telemetry.h, telemetry.jumps, telemetry.fault), (1, 0, false));
//! assert_eq!(telemetry.eta_e, 1.0);
//! # Ok::<(), ConfigError>(())
//! ```
//!
//! Costs to know: the thesis config (yaw weight 1) needs only `sqrt` from the math library.
//! A yaw weight below 1 (PX4's default is 0.4) adds `atan2` and `sin_cos` to every attitude
//! tick, and `libm`'s `sinf` and `cosf` evaluate their polynomials in `f64`, in software on
//! an M4F.
//!
//! ## Bad input
//!
//! `step` never panics and never emits NaN. A NaN, infinite or zero quaternion (measured or
//! desired) makes the attitude law hold its previous rate setpoint and skip the logic update;
//! non-finite rates make the rate loop hold its previous moments with the integrator frozen;
//! a non-finite yaw-rate feed-forward is ignored (as PX4 does). Every such tick is flagged in
//! the output's [`InputFault`]. Slightly non-unit quaternions are renormalized.
//!
//! ## Decisions where PX4 or the thesis left a choice
//!
//! - **Yaw weight and the sign.** PX4 canonicalizes the yaw part of its reduced-attitude
//!   error, which makes the final error's scalar part non-negative by construction; a hybrid
//!   rule applied only to that final error would never act. Here every rule selects the
//!   setpoint representative `s q_d` first and the rest of PX4's path is sign-faithful; the
//!   baseline keeps PX4's `canonical()` calls and is PX4's law exactly (see [`attitude`]).
//!   With yaw weight 1 (the thesis' setting) all three cascades are the plain
//!   `-2 K s eps_e` law.
//! - **Baseline "jumps".** The baseline has no logic variable; it reports the sign PX4's
//!   `canonical()` picked as `h`, and each change of it as a jump: the chattering count.
//! - **Hysteresis at `delta = 0`** keeps `h` at `eta_e = 0` exactly, rather than taking
//!   `sgn(0) = +1`; the two differ on a set of measure zero.
//! - **Saturation flags** of the `+-1` clamp: positive where the PID output exceeds `+1`,
//!   negative where it is below `-1`, merged with a mixer's flags
//!   ([`Cascade::set_mixer_saturation`]); used at the next step, as PX4 does with the
//!   allocator's status.
//! - **The rate PID's missing thesis values** (feed-forward, integrator limit) are PX4's
//!   defaults (0 and 0.3).
//! - **`canonical()` threshold** is PX4's `FLT_EPSILON` for `f32` and `f64` alike.
//!
//! ## Features
//!
//! - `libm` (default): pure-Rust math, for `thumbv7em-none-eabihf` and other bare targets.
//! - `std`: the platform's math library (host builds).
//! - `serde`: derives on configs, states and outputs.

#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[cfg(not(any(feature = "libm", feature = "std")))]
compile_error!("hybrid-core needs the `libm` feature (bare targets) or `std` (hosts) for its math");

pub mod attitude;
pub mod cascade;
pub mod controller;
pub mod error;
pub mod logic;
pub mod mayhew;
pub mod mixer;
pub mod position;
pub mod quat;
pub mod rate;
pub mod real;
pub mod reference;
pub mod time;
pub mod tracking;
pub mod types;

pub use attitude::{AttitudeConfig, AttitudeLaw, AttitudeLawOutput, AttitudeLawState};
pub use cascade::{Cascade, CascadeConfig, CascadeOutput, CascadeState};
pub use controller::Controller;
pub use error::{ConfigError, ConfigProblem};
pub use logic::{LogicState, LogicVar, SignRule};
pub use mayhew::{MayhewConfig, MayhewLaw, MayhewOutput, MayhewState};
pub use mixer::{MixerOutput, QuadXMixer, QuadXMixerConfig};
pub use position::{
    PositionConfig, PositionController, PositionMeasurement, PositionOutput, PositionSetpoint,
    PositionState,
};
pub use rate::{RatePid, RatePidConfig, RatePidOutput, RatePidState};
pub use real::Real;
pub use reference::{
    FilterDiscretization, ReferenceFilter, ReferenceFilterConfig, ReferenceFilterState,
    ReferenceSample,
};
pub use time::SamplePeriod;
pub use tracking::{
    AntxHybridPid, AntxHybridPidConfig, AntxHybridPidOutput, AntxHybridPidState,
    HybridPidLikeConfig, HybridPidLikeLaw, HybridPidLikeOutput, HybridPidLikeState,
};
pub use types::{AttitudeSetpoint, InputFault, Measurement, Saturation};

/// nalgebra, re-exported so users name the same types the core uses.
pub use nalgebra;
