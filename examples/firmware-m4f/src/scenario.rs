//! The closed loop the firmware runs, shared with the host: `tests/tests/firmware_qemu.rs`
//! compiles this same file (`#[path]`) and compares its records with the firmware's, bit
//! for bit.
//!
//! Only `core` and `hybrid_core`. On purpose the loop calls no transcendental function
//! (no `sin`, `atan2`, ...): the plant, the noise and the thesis cascade (yaw weight 1) use
//! `+ - * /`, comparisons and `sqrt`, which IEEE 754 rounds exactly, so the Cortex-M4F FPU
//! and an x86-64 host give the same bits whichever math library (`libm` on the firmware,
//! `std` on the host) backs the core. Setpoints are literal quaternions for that reason.
//!
//! Frames and units as everywhere in the project: `q = [w, x, y, z]` rotates FRD body vectors
//! into NED; rates in rad/s, body frame; moments normalized to `[-1, 1]`.

use core::fmt;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{
    AttitudeSetpoint, Cascade, CascadeConfig, CascadeOutput, ConfigError, Measurement,
    SamplePeriod, SignRule, quat,
};

/// Rate-loop frequency \[Hz\]: one [`Scenario::tick`] per period. The cascade runs its
/// attitude law on every 4th tick (250 Hz), its rate PID on every tick.
pub const RATE_HZ: u32 = 1000;

/// Ticks in a run (3 s): two setpoints of 1.5 s each.
pub const STEPS: u32 = 3000;

/// Plant step \[s\], equal to the rate-loop period.
const DT: f32 = 1.0 / RATE_HZ as f32;

/// Angular acceleration per unit of normalized moment \[rad/s^2\], roll, pitch, yaw: the
/// ANT-X quadrotor's `tau_max / J` (thesis (3.7): 0.166 / 0.00307, 0.047 / 0.00239).
const ACCEL_PER_MOMENT: [f32; 3] = [54.07, 54.07, 19.67];

/// Attitude noise: each quaternion component plus uniform `[-0.02, 0.02)` (the core
/// renormalizes). Gyro noise: uniform `[-0.05, 0.05)` rad/s per axis.
const Q_NOISE: f32 = 0.02;
const GYRO_NOISE: f32 = 0.05;

/// Setpoint attitudes `[w, x, y, z]`, each held for half of the run:
/// - yaw 180 deg from level, the thesis' manoeuvre (3.1.2): `eta_e` starts at 0 and noise
///   moves it both ways, but never past `-delta`: `h` holds at `+1`, no jump (a sign
///   switch would chatter here);
/// - yaw 50 deg, roll 20 deg (ZYX), handed over as the negative of its usual quaternion, as
///   a setpoint source may: `eta_e = -0.42 < -delta`, so `h` jumps to `-1` and the vehicle
///   turns the short way, 131 deg, to `q = -q_d`.
const SETPOINTS: [[f32; 4]; 2] = [
    [0.0, 0.0, 0.0, 1.0],
    [-0.892_538_94, -0.157_378_7, -0.073_386_89, -0.416_197_74],
];

/// The controller, as firmware builds it at start-up: the thesis' hybrid kinematic cascade
/// (3.1.2: attitude gains `(10, 10, 2.8)`, rate PID of Table 3.2, hysteresis `delta =
/// 0.11`), stepped at [`RATE_HZ`]. A bad config is an error here, never in `step`.
pub fn controller() -> Result<Cascade<f32>, ConfigError> {
    let period = SamplePeriod::from_hz(RATE_HZ as f32)?;
    Cascade::new(CascadeConfig::thesis(SignRule::thesis_hybrid()), period)
}

/// A xorshift32 generator: the same sequence on every machine.
struct Noise(u32);

impl Noise {
    /// Uniform in `[-1, 1)`, multiples of `2^-23` (exact in `f32`).
    fn next(&mut self) -> f32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        (x >> 8) as f32 * (2.0 / 16_777_216.0) - 1.0
    }

    fn vector(&mut self, amplitude: f32) -> Vector3<f32> {
        Vector3::new(self.next(), self.next(), self.next()) * amplitude
    }
}

/// The closed loop: a rigid body with normalized moments as input (no gyroscopic coupling),
/// noisy attitude and gyro sensors, and the setpoint table.
pub struct Scenario {
    /// True attitude, body -> NED.
    q: UnitQuaternion<f32>,
    /// True body rate \[rad/s\], FRD.
    omega: Vector3<f32>,
    noise: Noise,
    k: u32,
}

impl Default for Scenario {
    fn default() -> Self {
        Self::new()
    }
}

impl Scenario {
    /// Level, at rest, at tick 0.
    pub fn new() -> Self {
        Self {
            q: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
            noise: Noise(0x2545_f491),
            k: 0,
        }
    }

    /// One rate-loop tick: measure, let `step` (the controller) compute the moments, advance
    /// the plant by one period. Returns what the firmware prints for this tick.
    pub fn tick(
        &mut self,
        step: impl FnOnce(&Measurement<f32>, &AttitudeSetpoint<f32>) -> CascadeOutput<f32>,
    ) -> Record {
        let [w, x, y, z] = SETPOINTS[(self.k * 2 / STEPS).min(1) as usize];
        let setpoint =
            AttitudeSetpoint::hold(UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)));
        let dq = self.noise.vector(Q_NOISE);
        let dw = self.noise.next() * Q_NOISE;
        let q = self.q.quaternion();
        let q_meas = Quaternion::new(q.w + dw, q.i + dq.x, q.j + dq.y, q.k + dq.z);
        let meas = Measurement::new(
            UnitQuaternion::new_unchecked(q_meas),
            self.omega + self.noise.vector(GYRO_NOISE),
        );

        let out = step(&meas, &setpoint);

        // Semi-implicit Euler: rate first, then q <- normalize(q + dt/2 q (x) [0, omega]).
        let accel = Vector3::from(ACCEL_PER_MOMENT).component_mul(&out.moments);
        self.omega += accel * DT;
        let q_dot = q * Quaternion::from_parts(0.0, self.omega) * 0.5;
        self.q = quat::safe_normalize(&(q + q_dot * DT)).unwrap_or(self.q);

        let record = Record {
            k: self.k,
            attitude_tick: out.attitude_tick,
            h: out.h.as_i8(),
            jumps: out.jumps,
            moments: [
                out.moments.x.to_bits(),
                out.moments.y.to_bits(),
                out.moments.z.to_bits(),
            ],
            eta_e: out.q_e.w.to_bits(),
            fault: out.fault.any(),
        };
        self.k += 1;
        record
    }
}

/// What the firmware prints for one tick: `f32` values as their bit patterns, so a text
/// comparison is a bit comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Record {
    /// Tick number.
    pub k: u32,
    /// Whether the attitude law ran (else: rate PID only).
    pub attitude_tick: bool,
    /// The logic variable `h`, `+1` or `-1`.
    pub h: i8,
    /// Jumps of `h` since start.
    pub jumps: u32,
    /// Normalized moments roll, pitch, yaw (`f32::to_bits`).
    pub moments: [u32; 3],
    /// `eta_e`, the scalar part of the error quaternion of the last attitude tick (bits).
    pub eta_e: u32,
    /// Whether the controller flagged an input fault.
    pub fault: bool,
}

impl fmt::Display for Record {
    /// `step K A|R H JUMPS M_ROLL M_PITCH M_YAW ETA_E FAULT`, hex bits for the floats.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [m0, m1, m2] = self.moments;
        write!(
            f,
            "step {} {} {:+} {} {m0:08x} {m1:08x} {m2:08x} {:08x} {}",
            self.k,
            if self.attitude_tick { 'A' } else { 'R' },
            self.h,
            self.jumps,
            self.eta_e,
            u8::from(self.fault),
        )
    }
}
