//! Loop analysis (issue 14 part 4): each controller's loop linearized about its setpoint on
//! the scenario's plant, as the engine runs it (sample rates, zero-order holds, delays, the
//! attitude divider), and its margins, closed-loop poles and Bode data. Pure math, no I/O.
//!
//! # The linear model
//!
//! About the setpoint (`q_e = 1`, `omega = 0`, `omega_d = 0`), small angles: the error
//! quaternion is `q_e ~ [1, theta / 2]` with `theta` the rotation vector of the body from the
//! setpoint \[rad\] (body FRD axes), `theta_dot = omega` (1.18), the gyroscopic term
//! `(J omega) x omega` of (1.19) and `Xi` of (2.30) vanish (quadratic), `h = +1` and every sign
//! rule gives `+1` (baseline, hybrid and continuous cascades linearize alike), saturations
//! (rate limit, the +-1 moment clamp, the mixer, the plant's input clamp) are inactive and the
//! integrator fade of the rate PID is 1. The model is three-axis (roll, pitch, yaw); with
//! diagonal `J` and gains the axes decouple and each axis' poles are reported; with coupled
//! matrices (Su's `J` of Table 3.3) the poles are reported for the whole loop only
//! ([`ControllerLoops::coupled`]).
//!
//! Time is the engine's integer plant step `dt`. One step of the model does what one step of
//! [`crate::sim::engine::run`] does, in its order: the attitude sensor's delay line
//! (`attitude_delay_steps` plant steps) takes `theta`; on attitude ticks the held sample
//! `theta_s` is replaced by the delayed truth; on rate-loop ticks the gyro reads `omega` and
//! the sensors' angular-acceleration estimate is updated (the filtered difference of gyro
//! samples, cut-off `alpha_cutoff_hz`, [`crate::model::sensors`]); the controller steps; its
//! command, mapped as [`crate::sim::engine`] maps it (a torque law's torque divided by
//! `tau_max` on the ANT-X plant), is held and delayed by the plant's input delay; then the
//! plant advances one step, discretized exactly (zero-order hold, matrix exponential of the
//! continuous linear plant). The controllers, linearized (exactly what `hybrid-core` does):
//!
//! | law | linear per step |
//! |---|---|
//! | cascades (baseline, hybrid, continuous) | every `attitude_divider`-th rate tick `omega_sp = -K theta_s` (PX4's `2 K imag(q^-1 q_d)`; yaw: `K_z = kp_z / w` times the weighted yaw error `w theta_z` gives `kp_z` for any yaw weight `w > 1e-4`; at `w <= 1e-4` PX4 does not divide, so the yaw gain is `kp_z w`), held; rate PID `u = P e + i - D alpha + FF omega_sp`, `i <- i + I e T_rate`, `e = omega_sp - omega_gyro` (PX4's `RateControl`, the integrator from before the step) |
//! | cascade on the kinematic plant | the attitude law alone, on attitude ticks: commanded rate `-K theta_s`, held |
//! | Mayhew (2.23) | `tau = -c eps - K_omega omega`, `eps = theta_s / 2` |
//! | Su (2.30) | `tau = -(J C_i + c_p I) eps - C_d omega - C_d C_i I_e`, `I_e <- I_e + T_rate eps` |
//! | ANT-X hybrid PID (2.34) | `u = -((J C_i + c_p) eps + C_d omega + C_i C_d I_e)`, `I_e <- I_e + T_rate eps` |
//!
//! Plants (continuous, per axis unless `J` couples them): kinematic `theta_dot = u`; rigid
//! body `J omega_dot = tau`; ANT-X identified `omega_dot = M omega + B u(t - d T_rate)`,
//! `M = -D` the plant's `damping` (the delay as `d` shift registers of the held command,
//! as the engine's delay line); ANT-X physical `J omega_dot = diag(tau_max) a`,
//! `tau_m a_dot = u - a`; full quadrotor: the same with its own `J`, its angular damping
//! `-D omega` and the mixer's `tau_max`
//! ([`hybrid_core::mixer::QuadXMixer::torque_max`]) and the motor time constant (the motor
//! lag `T_i = K_T Omega_i^2`, `tau_motor Omega_dot = Omega_cmd - Omega` linearized about
//! hover is a first-order lag from commanded to actual thrust, and the mixer is linear: the
//! moments see the lag alone). The position loop is **not** analysed: its attitude setpoint
//! is held (the attitude loops are what the analysis is about).
//!
//! # The loops and their numbers
//!
//! Each loop is broken at one point on one axis (the other axes closed), and
//! `L(z) = -G(z)` is the return ratio (`G` from the injected signal to the signal that
//! would have been there; the closed loop is `1 + L = 0`):
//!
//! - **rate loop** ([`LoopKind::Rate`]): broken at the gyro measurement of the axis, every
//!   attitude path open (the attitude samples frozen), at the rate-loop rate. For the laws
//!   without a cascade (Mayhew, Su, ANT-X) this is the rate-feedback path (`K_omega`,
//!   `C_d`); the integral of the attitude error is then frozen too. The kinematic plant has
//!   none.
//! - **attitude loop** ([`LoopKind::Attitude`]): broken at the attitude sample of the axis
//!   (what the sensor hands the controller), the inner loop closed, at the attitude rate.
//!   Exact for the sampled system: the sample is held for a whole attitude period, so the
//!   loop is time-invariant at that rate; the model is lifted over the attitude period
//!   (the product of the one-step maps), which also handles the multirate schedule exactly.
//!
//! Per loop: gain crossover `omega_c` [rad/s] (`|L| = 1`; when it crosses more than once,
//! the one with the smallest phase margin), phase margin \[deg\], gain margin \[dB\] at the
//! phase crossover where it is smallest (`-180 deg`, the Nyquist frequency included), delay
//! margin `PM / omega_c` \[s\] (the smallest over the crossovers; also in rate-loop samples),
//! the open-loop poles outside the unit circle (margins read from a Bode plot mean what they
//! usually mean only when there are none), and Bode data up to the loop's Nyquist frequency.
//! The closed-loop poles are the eigenvalues `z` of the lifted closed loop over one attitude
//! period `T_a`, mapped `s = ln(z) / T_a`, with natural frequency `|s|` and damping
//! `-Re(s) / |s|`; eigenvalues at `z = 0` (pure delays and holds: deadbeat modes) are left
//! out. A loop is unstable when a pole has `|z| > 1`.
//!
//! All numbers are about the setpoint: a 180 deg manoeuvre saturates the rate limit and the
//! moments and goes through the hybrid logic, which none of this sees.
//!
//! # Choices and what the checks showed
//!
//! - The model is built by stepping unit vectors through one linear engine step
//!   (`Model::step`, written in the engine's order), so the matrices are exactly that code;
//!   the lifting is the product of the step matrices. Delay and hold states give
//!   eigenvalues at `z = 0`, left out of the pole lists.
//! - The rate loop opens the attitude path on **every** axis (the attitude samples are
//!   frozen), so it is time-invariant at the rate-loop rate even when the axes couple.
//! - The plant's input delay sits inside both loops. Swept in the simulator with the
//!   attitude gains at zero (the rate loop alone), the first unstable delay is the rate
//!   loop's delay margin (38 samples against `1 + 36.2` for the thesis' baseline on the
//!   identified plant); with the attitude loop closed the same cascade tolerates more (43
//!   samples, in the linear closed loop and in the simulator alike): the rate loop's margin
//!   is then a conservative estimate. A delay of the attitude sample is exactly what the
//!   attitude loop's delay margin measures (the simulator breaks at 136 ms against 133 ms
//!   predicted). See `tests/tests/loops.rs`.
//! - A loop broken at the plant input with every loop closed would be periodically
//!   time-varying (the attitude law runs on one rate tick in `attitude_divider`): it has no
//!   scalar frequency response, so it is not reported.
//! - Eigenvalues come from nalgebra's real Schur form with a bounded iteration count
//!   ([`Schur::try_new`]): with the matrix method `complex_eigenvalues()` (no bound) an
//!   analysis of the identified plant ran for minutes without returning; the bounded
//!   decomposition converges on the same matrices (and falls back to a fixed similarity
//!   transform if it ever does not).
//! - The CLI's JSON and Python's dicts carry the same numbers; the Bode arrays only in
//!   Python and in the plots.

use crate::control::registry::{ControllerConfig, ControllerKind, ControllerSetup};
use crate::model::plant::{Command, Plant};
use crate::scenario::Scenario;
use crate::sim::engine::adapt;
use hybrid_core::nalgebra::{Complex, DMatrix, DVector, Matrix3, Schur, Vector3};
use std::f64::consts::PI;

/// Why a loop cannot be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoopError {
    /// No controller with this index.
    #[error("no controller #{0} in this scenario")]
    NoController(usize),
    /// The linear model would have more states than [`MAX_LOOP_STATES`] (long delays: every
    /// input-delay sample and attitude-sensor delay step adds three).
    #[error(
        "the loop model would need {states} states, more than the {max} allowed: shorten \
         plant.input_delay_samples or noise.attitude.delay_s (3 states per sample)"
    )]
    TooLarge {
        /// States the model would need.
        states: usize,
        /// [`MAX_LOOP_STATES`].
        max: usize,
    },
    /// An added actuator delay (`disturbances.actuator.delay_s`) that is not a whole number
    /// of rate-loop periods: the model holds commands per rate tick.
    #[error(
        "disturbances.actuator.delay_s: {steps} plant steps is not a whole number of rate-loop \
         periods ({divider} plant steps each), which the loop model needs"
    )]
    ActuatorDelay {
        /// The delay [plant steps].
        steps: usize,
        /// Plant steps per rate-loop period.
        divider: u32,
    },
    /// A law and plant the engine does not pair (validation rules these out).
    #[error("controller `{label}`: a {kind} law on this plant is not supported")]
    Unsupported {
        /// The controller's label.
        label: String,
        /// Its law.
        kind: &'static str,
    },
    /// An external controller: its law is outside the engine, so there is no linear model
    /// of it to analyze.
    #[error(
        "controller `{label}` is external: the loop analysis needs a linear model of the law, \
         and an external controller's law is outside the engine (use margins by search: \
         `hybrid margins`, Python `margins`)"
    )]
    External {
        /// The controller's label.
        label: String,
    },
}

/// The largest linear model [`analyze`] builds (its matrices are dense: memory grows with the
/// square and time with the cube of the state count). 800 states is about 250 delay samples
/// in all, far past any loop's delay margin at 1 kHz.
pub const MAX_LOOP_STATES: usize = 800;

/// The linear attitude gain per axis of a cascade's P law about its setpoint: `kp`, with the
/// yaw weight `w` cancelling PX4's `kp_z / w` compensation only when `w > 1e-4` (below, PX4
/// does not divide and the yaw gain is `kp_z w`).
fn linear_attitude_gain(c: &hybrid_core::AttitudeConfig<f64>) -> Vector3<f64> {
    let mut k = c.kp;
    if c.yaw_weight <= 1e-4 {
        k.z *= c.yaw_weight;
    }
    k
}

/// Which loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopKind {
    /// Broken at the gyro measurement, outer loop open, at the rate-loop rate.
    Rate,
    /// Broken at the attitude sample, inner loop closed, at the attitude rate.
    Attitude,
}

impl LoopKind {
    /// `"rate"` or `"attitude"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Rate => "rate",
            Self::Attitude => "attitude",
        }
    }
}

/// The body axes.
pub const AXES: [&str; 3] = ["roll", "pitch", "yaw"];

/// Frequency response of a loop `L(e^{j omega T})`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Bode {
    /// Frequencies [rad/s], log-spaced up to just below the Nyquist frequency `pi / T`.
    pub frequency_rad_s: Vec<f64>,
    /// `20 log10 |L|` \[dB\].
    pub magnitude_db: Vec<f64>,
    /// `arg L` \[deg\], unwrapped along the frequency axis.
    pub phase_deg: Vec<f64>,
}

/// Stability margins of one loop (see the module docs); `None` where the loop has no such
/// crossing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Gain crossover `|L| = 1` [rad/s].
    pub crossover_rad_s: Option<f64>,
    /// Phase margin at that crossover \[deg\].
    pub phase_margin_deg: Option<f64>,
    /// Gain margin \[dB\] (positive: the gain may grow by this much).
    pub gain_margin_db: Option<f64>,
    /// Phase crossover of the gain margin [rad/s].
    pub gain_margin_frequency_rad_s: Option<f64>,
    /// Extra delay that makes the loop unstable, `PM / omega_c`, smallest over the
    /// crossovers \[s\] (0 when a phase margin is negative).
    pub delay_margin_s: Option<f64>,
    /// The delay margin in rate-loop samples.
    pub delay_margin_rate_samples: Option<f64>,
}

/// One broken loop.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopAnalysis {
    /// Which loop.
    pub kind: LoopKind,
    /// Its sample period `T` \[s\].
    pub sample_period_s: f64,
    /// Margins.
    pub margins: Margins,
    /// Open-loop poles outside the unit circle (0 for the loops of a stable design; when
    /// not, the margins are not the Nyquist margins).
    pub open_loop_unstable_poles: usize,
    /// Frequency response.
    pub bode: Bode,
}

/// A closed-loop pole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole {
    /// Eigenvalue of the lifted closed loop (one attitude period).
    pub z: Complex<f64>,
    /// `s = ln(z) / T_a` [rad/s].
    pub s: Complex<f64>,
    /// `|s|` [rad/s].
    pub natural_frequency_rad_s: f64,
    /// `-Re(s) / |s|` (0 for a pole at `s = 0`: marginal).
    pub damping: f64,
}

impl Pole {
    fn new(z: Complex<f64>, period: f64) -> Self {
        let s = z.ln() / period;
        let wn = s.norm();
        Self {
            z,
            s,
            natural_frequency_rad_s: wn,
            damping: if wn > 0.0 { -s.re / wn } else { 0.0 },
        }
    }

    /// `|z| > 1` (or not a number: an eigenvalue that could not be computed).
    pub fn is_unstable(&self) -> bool {
        let r = self.z.norm();
        r.is_nan() || r > 1.0 + 1e-9
    }
}

/// The loops of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisLoops {
    /// `"roll"`, `"pitch"` or `"yaw"`.
    pub axis: &'static str,
    /// The rate loop (none on the kinematic plant).
    pub rate: Option<LoopAnalysis>,
    /// The attitude loop.
    pub attitude: LoopAnalysis,
    /// This axis' closed-loop poles, slowest first (empty when the axes are coupled).
    pub poles: Vec<Pole>,
}

impl AxisLoops {
    /// The slowest poles (smallest `|s|`), up to `n`, one of each conjugate pair (`Im s >= 0`).
    pub fn dominant_poles(&self, n: usize) -> Vec<Pole> {
        dominant(&self.poles, n)
    }
}

/// Every loop of one controller.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerLoops {
    /// The controller's label.
    pub label: String,
    /// Its law.
    pub kind: ControllerKind,
    /// Roll, pitch, yaw.
    pub axes: Vec<AxisLoops>,
    /// Every closed-loop pole, slowest first.
    pub poles: Vec<Pole>,
    /// Whether every closed-loop pole is inside the unit circle.
    pub stable: bool,
    /// Whether the axes are coupled (then the per-axis poles are empty).
    pub coupled: bool,
    /// Rate-loop period \[s\].
    pub rate_period_s: f64,
    /// Attitude period \[s\].
    pub attitude_period_s: f64,
    /// What in the plant's model is our assumption rather than the lab's identification
    /// ([`Plant::assumption`]), to show beside the figures.
    pub plant_assumption: Option<String>,
}

/// The slowest poles, one of each conjugate pair.
pub fn dominant(poles: &[Pole], n: usize) -> Vec<Pole> {
    poles
        .iter()
        .filter(|p| p.s.im >= 0.0)
        .take(n)
        .copied()
        .collect()
}

/// A step response of the linear closed loop (plant-step resolution).
#[derive(Debug, Clone, PartialEq)]
pub struct StepResponse {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Rotation vector of the body from the setpoint, per step \[rad\] (roll, pitch, yaw).
    pub theta: Vec<Vector3<f64>>,
}

// ------------------------------------------------------------------------- the model

/// Linear controller of the model (see the module docs).
#[derive(Debug, Clone, PartialEq)]
enum Law {
    /// Attitude P -> rate PID.
    Cascade(CascadeLaw),
    /// The attitude law alone, a rate command on attitude ticks (kinematic plant).
    AttitudeOnly { kp: Vector3<f64> },
    /// `u = S (-(K_eps eps + K_omega omega + K_i I_e))`, `I_e <- I_e + T eps`.
    Torque(TorqueLaw),
}

/// Attitude P -> rate PID, per axis.
#[derive(Debug, Clone, PartialEq)]
struct CascadeLaw {
    kp: Vector3<f64>,
    p: Vector3<f64>,
    i: Vector3<f64>,
    d: Vector3<f64>,
    ff: Vector3<f64>,
    /// Attitude law every this many rate ticks.
    divider: u64,
}

/// `u = S (-(K_eps eps + K_omega omega + K_i I_e))`, `I_e <- I_e + T eps`.
#[derive(Debug, Clone, PartialEq)]
struct TorqueLaw {
    k_eps: Matrix3<f64>,
    k_omega: Matrix3<f64>,
    k_i: Option<Matrix3<f64>>,
    /// The engine's map from the law's output to the plant input.
    scale: Matrix3<f64>,
}

impl Law {
    /// The linearized law of `setup` on `plant` (on the kinematic plant, cascades only).
    fn of(setup: &ControllerSetup, plant: &Plant) -> Result<Self, LoopError> {
        let kinematic = matches!(plant, Plant::Kinematic);
        Ok(match &setup.config {
            ControllerConfig::External(_) => {
                return Err(LoopError::External {
                    label: setup.label.clone(),
                });
            }
            ControllerConfig::Cascade(c) if kinematic => Law::AttitudeOnly {
                kp: linear_attitude_gain(&c.attitude),
            },
            ControllerConfig::Cascade(c) => Law::Cascade(CascadeLaw {
                kp: linear_attitude_gain(&c.attitude),
                p: c.rate.gain_p,
                i: c.rate.gain_i,
                d: c.rate.gain_d,
                ff: c.rate.gain_ff,
                divider: u64::from(c.attitude_divider),
            }),
            _ if kinematic => {
                return Err(LoopError::Unsupported {
                    label: setup.label.clone(),
                    kind: setup.kind.name(),
                });
            }
            ControllerConfig::Mayhew(c) => Law::Torque(TorqueLaw {
                k_eps: Matrix3::identity() * c.c,
                k_omega: c.k_omega,
                k_i: None,
                scale: engine_scale(plant),
            }),
            ControllerConfig::HybridPidLike(c) => Law::Torque(TorqueLaw {
                k_eps: c.inertia * c.c_i + Matrix3::identity() * c.c_p,
                k_omega: c.c_d,
                k_i: Some(c.c_d * c.c_i),
                scale: engine_scale(plant),
            }),
            ControllerConfig::AntxHybridPid(c) => Law::Torque(TorqueLaw {
                k_eps: Matrix3::from_diagonal(&c.inertia.component_mul(&c.c_i).add_scalar(c.c_p)),
                k_omega: Matrix3::from_diagonal(&c.c_d),
                k_i: Some(Matrix3::from_diagonal(&c.c_i.component_mul(&c.c_d))),
                // The ANT-X law outputs normalized moments: the engine passes them through.
                scale: Matrix3::identity(),
            }),
        })
    }
}

/// Where the loop is broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Break {
    /// Nothing: the closed loop.
    None,
    /// At this axis' gyro sample, every attitude sample frozen.
    Rate(usize),
    /// At this axis' attitude sample.
    Attitude(usize),
}

type Ix3 = [usize; 3];

/// The state layout of the linear model: every entry the index of a scalar state.
#[derive(Debug, Clone, PartialEq)]
struct Layout {
    n: usize,
    theta: Ix3,
    omega: Option<Ix3>,
    act: Option<Ix3>,
    /// Held command applied to the plant.
    u_app: Ix3,
    /// Input delay registers, newest first.
    u_delay: Vec<Ix3>,
    /// Attitude-sensor delay registers (plant steps), newest first.
    th_delay: Vec<Ix3>,
    /// Held attitude sample.
    theta_s: Ix3,
    /// Cascade: held rate setpoint.
    rate_sp: Option<Ix3>,
    /// Cascade: rate integrator (axes with `I > 0`).
    integ: [Option<usize>; 3],
    /// Angular-acceleration estimate and the last gyro sample (cascade axes with `D > 0`).
    alpha: [Option<(usize, usize)>; 3],
    /// Torque laws: integral of `eps`.
    i_e: Option<Ix3>,
    /// Which axis each state belongs to.
    axis_of: Vec<usize>,
}

struct Alloc {
    axis_of: Vec<usize>,
}

impl Alloc {
    fn one(&mut self, axis: usize) -> usize {
        self.axis_of.push(axis);
        self.axis_of.len() - 1
    }
    fn three(&mut self) -> Ix3 {
        [self.one(0), self.one(1), self.one(2)]
    }
}

impl Layout {
    /// Every state of the model, allocated in this order: the plant's (`theta`, `omega`,
    /// the actuator's), the applied command and its delay line, the attitude sensor's delay
    /// line (`attitude_delay` steps), the held attitude sample, then the law's own; at most
    /// [`MAX_LOOP_STATES`].
    fn new(cp: &ContinuousPlant, attitude_delay: usize, law: &Law) -> Result<Self, LoopError> {
        let mut al = Alloc {
            axis_of: Vec::new(),
        };
        let theta = al.three();
        let omega = cp.has_omega.then(|| al.three());
        let act = cp.has_act.then(|| al.three());
        let u_app = al.three();
        let u_delay = (0..cp.input_delay).map(|_| al.three()).collect();
        let th_delay = (0..attitude_delay).map(|_| al.three()).collect();
        let theta_s = al.three();
        let (rate_sp, integ, alpha, i_e) = match law {
            Law::Cascade(c) => {
                let rate_sp = Some(al.three());
                let integ = [0, 1, 2].map(|a| (c.i[a] > 0.0).then(|| al.one(a)));
                let alpha = [0, 1, 2].map(|a| (c.d[a] > 0.0).then(|| (al.one(a), al.one(a))));
                (rate_sp, integ, alpha, None)
            }
            Law::AttitudeOnly { .. } => (None, [None; 3], [None; 3], None),
            Law::Torque(t) => (None, [None; 3], [None; 3], t.k_i.map(|_| al.three())),
        };
        if al.axis_of.len() > MAX_LOOP_STATES {
            return Err(LoopError::TooLarge {
                states: al.axis_of.len(),
                max: MAX_LOOP_STATES,
            });
        }
        Ok(Self {
            n: al.axis_of.len(),
            theta,
            omega,
            act,
            u_app,
            u_delay,
            th_delay,
            theta_s,
            rate_sp,
            integ,
            alpha,
            i_e,
            axis_of: al.axis_of,
        })
    }

    /// The plant's states in the order of the plant's matrices: `theta`, `omega`, actuator.
    fn plant_states(&self) -> Vec<usize> {
        let mut plant_ix: Vec<usize> = self.theta.to_vec();
        if let Some(o) = self.omega {
            plant_ix.extend(o);
        }
        if let Some(a) = self.act {
            plant_ix.extend(a);
        }
        plant_ix
    }
}

/// What the controller sees at a rate tick.
struct RateTick {
    /// The rate tick's index.
    n: u64,
    /// The rate-loop period \[s\].
    rdt: f64,
    /// The gyro sample (the injected signal on a broken rate axis).
    gyro: Vector3<f64>,
    /// The held attitude sample.
    theta_s: Vector3<f64>,
    /// The angular-acceleration estimate.
    alpha: Vector3<f64>,
    /// Whether the rate loop is broken (the attitude path frozen).
    rate_break: bool,
}

/// The linearized sampled-data loop of one controller on the scenario's plant.
#[derive(Debug, Clone, PartialEq)]
struct Model {
    layout: Layout,
    law: Law,
    /// Plant states in the order of `ad`/`bd`.
    plant_ix: Vec<usize>,
    /// Exact ZOH discretization over one plant step.
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
    dt: f64,
    rate_div: u64,
    att_div: u64,
    /// `1 - exp(-2 pi f_c T_rate)` of the angular-acceleration filter.
    alpha_gain: f64,
}

/// Continuous linear plant `x_dot = A x + B u` in the state order `[theta, omega?, act?]`
/// (three each), and its input delay in rate-loop samples.
struct ContinuousPlant {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    has_omega: bool,
    has_act: bool,
    input_delay: usize,
}

fn continuous_plant(plant: &Plant) -> ContinuousPlant {
    let rigid = |j_inv_b: Matrix3<f64>, lag: Option<f64>, damping: Vector3<f64>| {
        let n = if lag.is_some() { 9 } else { 6 };
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 3);
        for i in 0..3 {
            a[(i, 3 + i)] = 1.0;
            a[(3 + i, 3 + i)] = -damping[i];
        }
        match lag {
            Some(tau) => {
                for r in 0..3 {
                    for c in 0..3 {
                        a[(3 + r, 6 + c)] = j_inv_b[(r, c)];
                    }
                    a[(6 + r, 6 + r)] = -1.0 / tau;
                    b[(6 + r, r)] = 1.0 / tau;
                }
            }
            None => {
                for r in 0..3 {
                    for c in 0..3 {
                        b[(3 + r, c)] = j_inv_b[(r, c)];
                    }
                }
            }
        }
        ContinuousPlant {
            a,
            b,
            has_omega: true,
            has_act: lag.is_some(),
            input_delay: 0,
        }
    };
    match plant {
        Plant::Kinematic => ContinuousPlant {
            a: DMatrix::zeros(3, 3),
            b: DMatrix::identity(3, 3),
            has_omega: false,
            has_act: false,
            input_delay: 0,
        },
        Plant::RigidBody { inertia } => rigid(*inertia.inverse(), None, Vector3::zeros()),
        Plant::AntxIdentified(axes) => {
            let mut a = DMatrix::zeros(6, 6);
            let mut b = DMatrix::zeros(6, 3);
            for i in 0..3 {
                a[(i, 3 + i)] = 1.0;
                a[(3 + i, 3 + i)] = -axes.damping[i];
                b[(3 + i, i)] = axes.moment_gain[i];
            }
            ContinuousPlant {
                a,
                b,
                has_omega: true,
                has_act: false,
                input_delay: axes.input_delay_samples as usize,
            }
        }
        Plant::AntxPhysical {
            inertia,
            torque_max,
            actuator_time_constant,
        } => rigid(
            inertia.inverse() * Matrix3::from_diagonal(torque_max),
            Some(*actuator_time_constant),
            Vector3::zeros(),
        ),
        Plant::Quadrotor(quad) => rigid(
            quad.params.inertia.inverse() * Matrix3::from_diagonal(&quad.mixer().torque_max()),
            Some(quad.params.motor_time_constant),
            quad.params.angular_damping,
        ),
    }
}

/// Exact zero-order-hold discretization over `dt`: `exp([[A, B], [0, 0]] dt)`.
fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// The linear map the engine applies to a law's output for this plant
/// ([`crate::sim::engine`]'s `adapt`, which is linear), column by column.
fn engine_scale(plant: &Plant) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    for c in 0..3 {
        let mut e = Vector3::zeros();
        e[c] = 1.0;
        let v = adapt(&Command::Torque(e), plant).vector();
        s.set_column(c, &v);
    }
    s
}

impl Model {
    fn new(scenario: &Scenario, index: usize) -> Result<Self, LoopError> {
        let setup = scenario
            .controllers
            .get(index)
            .ok_or(LoopError::NoController(index))?;
        let plant = &scenario.plant;
        let timing = &scenario.timing;
        let law = Law::of(setup, plant)?;
        let mut cp = continuous_plant(&scenario.actual_plant);
        // [disturbances.actuator]: the moment channels' gains on the plant's input, the added
        // delay as more samples of the input delay line (the mismatch is in actual_plant)
        let act = &scenario.disturbances.actuator;
        // the quadrotor's motor constant is a motor efficiency, not in its parameters
        let motors = match scenario.actual_plant {
            Plant::Quadrotor(_) => scenario.disturbances.mismatch.motor_constant,
            _ => 1.0,
        };
        for c in 0..3 {
            let mut col = cp.b.column_mut(c);
            col *= act.moment_gain[c] * motors;
        }
        let divider = timing.rate_divider as usize;
        if !act.delay_steps.is_multiple_of(divider) {
            return Err(LoopError::ActuatorDelay {
                steps: act.delay_steps,
                divider: timing.rate_divider,
            });
        }
        cp.input_delay += act.delay_steps / divider;
        let layout = Layout::new(&cp, scenario.sensors.attitude_delay_steps, &law)?;
        let dt = timing.dt();
        let (ad, bd) = zoh(&cp.a, &cp.b, dt);
        let rate_dt = timing.rate_dt();
        let fc = scenario.sensors.alpha_cutoff_hz;
        let alpha_gain = if fc > 0.0 {
            1.0 - (-2.0 * PI * fc * rate_dt).exp()
        } else {
            1.0
        };
        Ok(Self {
            plant_ix: layout.plant_states(),
            layout,
            law,
            ad,
            bd,
            dt,
            rate_div: u64::from(timing.rate_divider),
            att_div: u64::from(timing.attitude_divider),
            alpha_gain,
        })
    }

    fn rate_dt(&self) -> f64 {
        self.dt * self.rate_div as f64
    }

    /// One plant step `k` of the engine, linear in `(x, w)`: the next state and the output
    /// `y` of the break (0 without one). `w` is injected at the break.
    fn step(&self, x0: &DVector<f64>, k: u64, brk: Break, w: f64) -> (DVector<f64>, f64) {
        let mut x = x0.clone();
        let mut y = 0.0;
        // 1. the attitude sensor's delay line: the truth of `delay` steps ago
        let delayed = self.delayed_attitude(x0);
        // 2. attitude tick: sample and hold
        if k.is_multiple_of(self.att_div)
            && let Some(v) = self.sample_attitude(&mut x, &delayed, brk, w)
        {
            y = v;
        }
        // 3. rate tick: gyro, angular acceleration, controller, held and delayed command
        if k.is_multiple_of(self.rate_div)
            && let Some(v) = self.rate_tick(x0, &mut x, k, brk, w)
        {
            y = v;
        }
        // 4. the plant step with the held command
        self.plant_step(x0, &mut x);
        // 5. the delay line shifts (the truth of this step enters)
        self.shift_attitude_delay(x0, &mut x);
        (x, y)
    }

    /// The attitude the sensor hands over: the truth of `attitude_delay_steps` ago.
    fn delayed_attitude(&self, x0: &DVector<f64>) -> Vector3<f64> {
        let l = &self.layout;
        match l.th_delay.last() {
            Some(r) => Vector3::from_fn(|a, _| x0[r[a]]),
            None => Vector3::from_fn(|a, _| x0[l.theta[a]]),
        }
    }

    /// The held sample takes the delayed attitude (`w` on a broken attitude axis, frozen
    /// when the rate loop is broken); the break's output, if it is an attitude break.
    fn sample_attitude(
        &self,
        x: &mut DVector<f64>,
        delayed: &Vector3<f64>,
        brk: Break,
        w: f64,
    ) -> Option<f64> {
        let l = &self.layout;
        let mut y = None;
        for a in 0..3 {
            match brk {
                Break::Rate(_) => {}
                Break::Attitude(b) if b == a => {
                    y = Some(delayed[a]);
                    x[l.theta_s[a]] = w;
                }
                _ => x[l.theta_s[a]] = delayed[a],
            }
        }
        y
    }

    /// A rate tick: the gyro, the angular-acceleration estimate, the law, the command into
    /// the input delay line; the break's output, if it is a rate break.
    fn rate_tick(
        &self,
        x0: &DVector<f64>,
        x: &mut DVector<f64>,
        k: u64,
        brk: Break,
        w: f64,
    ) -> Option<f64> {
        let l = &self.layout;
        let truth = |a: usize| match l.omega {
            Some(o) => x0[o[a]],
            // kinematic: the body turns at the applied rate command
            None => x0[l.u_app[a]],
        };
        let mut y = None;
        let gyro = Vector3::from_fn(|a, _| match brk {
            Break::Rate(b) if b == a => {
                y = Some(truth(a));
                w
            }
            _ => truth(a),
        });
        let rdt = self.rate_dt();
        let tick = RateTick {
            n: k / self.rate_div,
            rdt,
            gyro,
            theta_s: Vector3::from_fn(|a, _| x[l.theta_s[a]]),
            alpha: self.angular_acceleration(x0, x, &gyro, rdt),
            rate_break: matches!(brk, Break::Rate(_)),
        };
        let command = match &self.law {
            Law::Cascade(c) => Some(c.command(l, x0, x, &tick)),
            Law::AttitudeOnly { kp } => k
                .is_multiple_of(self.att_div)
                .then(|| -kp.component_mul(&tick.theta_s)),
            Law::Torque(t) => Some(t.command(l, x0, x, &tick)),
        };
        if let Some(u) = command {
            self.hold_command(x0, x, &u);
        }
        y
    }

    /// The sensors' angular-acceleration estimate: the filtered difference of gyro samples
    /// (axes with a D gain; 0 on the others).
    fn angular_acceleration(
        &self,
        x0: &DVector<f64>,
        x: &mut DVector<f64>,
        gyro: &Vector3<f64>,
        rdt: f64,
    ) -> Vector3<f64> {
        let mut alpha = Vector3::zeros();
        for a in 0..3 {
            if let Some((ia, il)) = self.layout.alpha[a] {
                let raw = (gyro[a] - x0[il]) / rdt;
                x[ia] = x0[ia] + (raw - x0[ia]) * self.alpha_gain;
                x[il] = gyro[a];
                alpha[a] = x[ia];
            }
        }
        alpha
    }

    /// The command `u` enters the input delay line; the applied command is the oldest one
    /// in it (`u` itself without a delay).
    fn hold_command(&self, x0: &DVector<f64>, x: &mut DVector<f64>, u: &Vector3<f64>) {
        let l = &self.layout;
        let applied = match l.u_delay.last() {
            Some(r) => Vector3::from_fn(|a, _| x0[r[a]]),
            None => *u,
        };
        for j in (1..l.u_delay.len()).rev() {
            for a in 0..3 {
                x[l.u_delay[j][a]] = x0[l.u_delay[j - 1][a]];
            }
        }
        if let Some(r) = l.u_delay.first() {
            for a in 0..3 {
                x[r[a]] = u[a];
            }
        }
        for a in 0..3 {
            x[l.u_app[a]] = applied[a];
        }
    }

    /// The plant advances one step (exact ZOH) with the held command.
    fn plant_step(&self, x0: &DVector<f64>, x: &mut DVector<f64>) {
        let l = &self.layout;
        let u_app = DVector::from_fn(3, |a, _| x[l.u_app[a]]);
        let p = DVector::from_fn(self.plant_ix.len(), |r, _| x0[self.plant_ix[r]]);
        let p_next = &self.ad * p + &self.bd * u_app;
        for (r, &ix) in self.plant_ix.iter().enumerate() {
            x[ix] = p_next[r];
        }
    }

    /// The attitude sensor's delay line shifts; the truth of this step enters it.
    fn shift_attitude_delay(&self, x0: &DVector<f64>, x: &mut DVector<f64>) {
        let l = &self.layout;
        for j in (1..l.th_delay.len()).rev() {
            for a in 0..3 {
                x[l.th_delay[j][a]] = x0[l.th_delay[j - 1][a]];
            }
        }
        if let Some(r) = l.th_delay.first() {
            for a in 0..3 {
                x[r[a]] = x0[l.theta[a]];
            }
        }
    }

    /// The matrices of one step: `x' = A x + B w`, `y = C x + D w`.
    fn step_matrices(&self, k: u64, brk: Break) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let n = self.layout.n;
        let mut a = DMatrix::zeros(n, n);
        let mut c = DVector::zeros(n);
        for j in 0..n {
            let mut e = DVector::zeros(n);
            e[j] = 1.0;
            let (col, y) = self.step(&e, k, brk, 0.0);
            a.set_column(j, &col);
            c[j] = y;
        }
        let (b, _) = self.step(&DVector::zeros(n), k, brk, 1.0);
        (a, b, c)
    }

    /// Lifted over `steps` plant steps from tick 0 (the break acts at tick 0 only):
    /// `x_(j+1) = Phi x_j + Gamma w_j`, `y_j = C x_j`.
    fn lifted(&self, steps: u64, brk: Break) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let (mut phi, mut gamma, c) = self.step_matrices(0, brk);
        for k in 1..steps {
            let (a, _, _) = self.step_matrices(k, Break::None);
            phi = &a * phi;
            gamma = &a * gamma;
        }
        (phi, gamma, c)
    }

    fn initial_state(&self, theta0: &Vector3<f64>) -> DVector<f64> {
        let l = &self.layout;
        let mut x = DVector::zeros(l.n);
        for a in 0..3 {
            x[l.theta[a]] = theta0[a];
            // the engine's delay line starts full of the initial truth
            for r in &l.th_delay {
                x[r[a]] = theta0[a];
            }
        }
        x
    }
}

impl CascadeLaw {
    /// On every `divider`-th rate tick (unless the rate loop is broken) the rate setpoint
    /// `-kp theta_s`, held; the rate PID's command, its integrator stepped.
    fn command(
        &self,
        l: &Layout,
        x0: &DVector<f64>,
        x: &mut DVector<f64>,
        tick: &RateTick,
    ) -> Vector3<f64> {
        let sp_ix = l.rate_sp.unwrap_or(l.u_app);
        if tick.n.is_multiple_of(self.divider) && !tick.rate_break {
            for a in 0..3 {
                x[sp_ix[a]] = -self.kp[a] * tick.theta_s[a];
            }
        }
        let sp = Vector3::from_fn(|a, _| x[sp_ix[a]]);
        let e = sp - tick.gyro;
        let mut u = Vector3::zeros();
        for a in 0..3 {
            let integ = l.integ[a].map_or(0.0, |ii| x0[ii]);
            u[a] = self.p[a] * e[a] + integ - self.d[a] * tick.alpha[a] + self.ff[a] * sp[a];
            if let Some(ii) = l.integ[a] {
                x[ii] = x0[ii] + self.i[a] * e[a] * tick.rdt;
            }
        }
        u
    }
}

impl TorqueLaw {
    /// The torque law's command, mapped to the plant input; the integral of `eps` stepped.
    fn command(
        &self,
        l: &Layout,
        x0: &DVector<f64>,
        x: &mut DVector<f64>,
        tick: &RateTick,
    ) -> Vector3<f64> {
        let eps = tick.theta_s * 0.5;
        let integ = match (l.i_e, self.k_i) {
            (Some(ie), Some(ki)) => {
                let v = Vector3::from_fn(|a, _| x0[ie[a]]);
                for a in 0..3 {
                    x[ie[a]] = v[a] + tick.rdt * eps[a];
                }
                ki * v
            }
            _ => Vector3::zeros(),
        };
        self.scale * (-(self.k_eps * eps + self.k_omega * tick.gyro + integ))
    }
}

// ----------------------------------------------------------------- frequency domain

/// `L(e^{j omega T}) = -C (zI - Phi)^-1 Gamma`.
struct Loop {
    phi: DMatrix<Complex<f64>>,
    gamma: DVector<Complex<f64>>,
    c: DVector<Complex<f64>>,
    period: f64,
}

impl Loop {
    fn new(phi: &DMatrix<f64>, gamma: &DVector<f64>, c: &DVector<f64>, period: f64) -> Self {
        let cx = |v: f64| Complex::new(v, 0.0);
        Self {
            phi: phi.map(cx),
            gamma: gamma.map(cx),
            c: c.map(cx),
            period,
        }
    }

    fn at(&self, omega: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, omega * self.period);
        let n = self.phi.nrows();
        let m = DMatrix::<Complex<f64>>::identity(n, n) * z - &self.phi;
        match m.lu().solve(&self.gamma) {
            Some(v) => -self.c.dot(&v),
            None => Complex::new(f64::INFINITY, 0.0),
        }
    }

    fn nyquist(&self) -> f64 {
        PI / self.period
    }
}

/// Bisection on `f` over `[lo, hi]` where `f(lo)`, `f(hi)` differ in sign (log frequency).
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

/// Lowest frequency of the grids [rad/s].
pub const BODE_MIN_RAD_S: f64 = 0.01;
/// Points of the Bode grids.
pub const BODE_POINTS: usize = 1200;

fn wrap180(deg: f64) -> f64 {
    let mut d = (deg + 180.0).rem_euclid(360.0) - 180.0;
    if d <= -180.0 {
        d += 360.0;
    }
    d
}

fn analyse_loop(lp: &Loop, kind: LoopKind, rate_period: f64, unstable: usize) -> LoopAnalysis {
    let hi = lp.nyquist() * (1.0 - 1e-6);
    let lo = BODE_MIN_RAD_S.min(hi / 10.0);
    let grid: Vec<f64> = (0..BODE_POINTS)
        .map(|i| lo * (hi / lo).powf(i as f64 / (BODE_POINTS - 1) as f64))
        .collect();
    let values: Vec<Complex<f64>> = grid.iter().map(|&w| lp.at(w)).collect();
    let mut phase = Vec::with_capacity(values.len());
    let mut prev: Option<f64> = None;
    for v in &values {
        let mut p = v.arg().to_degrees();
        if let Some(q) = prev {
            p += 360.0 * ((q - p) / 360.0).round();
        }
        phase.push(p);
        prev = Some(p);
    }
    let bode = Bode {
        frequency_rad_s: grid.clone(),
        magnitude_db: values.iter().map(|v| 20.0 * v.norm().log10()).collect(),
        phase_deg: phase,
    };
    // gain crossovers
    let log_mag = |w: f64| lp.at(w).norm().ln();
    let mut crossings = Vec::new();
    for i in 1..grid.len() {
        let (a, b) = (values[i - 1].norm().ln(), values[i].norm().ln());
        if a.is_finite() && b.is_finite() && (a > 0.0) != (b > 0.0) {
            let wc = bisect(log_mag, grid[i - 1], grid[i]);
            let pm = wrap180(lp.at(wc).arg().to_degrees() + 180.0);
            crossings.push((wc, pm));
        }
    }
    let best = crossings.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
    let delay = crossings
        .iter()
        .map(|&(wc, pm)| pm.max(0.0).to_radians() / wc)
        .min_by(f64::total_cmp);
    // phase crossovers (L real and negative), the Nyquist frequency included
    let im = |w: f64| lp.at(w).im;
    let mut gms = Vec::new();
    for i in 1..grid.len() {
        let (a, b) = (values[i - 1].im, values[i].im);
        if (a > 0.0) != (b > 0.0) && a.is_finite() && b.is_finite() {
            let wp = bisect(im, grid[i - 1], grid[i]);
            let v = lp.at(wp);
            if v.re < 0.0 {
                gms.push((wp, -20.0 * v.norm().log10()));
            }
        }
    }
    let at_nyquist = lp.at(lp.nyquist());
    if at_nyquist.re < 0.0 {
        gms.push((lp.nyquist(), -20.0 * at_nyquist.norm().log10()));
    }
    let gm = gms
        .iter()
        .copied()
        .filter(|g| g.1 > 0.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .or_else(|| {
            gms.iter()
                .copied()
                .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        });
    LoopAnalysis {
        kind,
        sample_period_s: lp.period,
        margins: Margins {
            crossover_rad_s: best.map(|b| b.0),
            phase_margin_deg: best.map(|b| b.1),
            gain_margin_db: gm.map(|g| g.1),
            gain_margin_frequency_rad_s: gm.map(|g| g.0),
            delay_margin_s: delay,
            delay_margin_rate_samples: delay.map(|d| d / rate_period),
        },
        open_loop_unstable_poles: unstable,
        bode,
    }
}

/// The eigenvalues of `m` (nalgebra's real Schur form, its iteration bounded).
///
/// nalgebra's unbounded `complex_eigenvalues()` ran for minutes on a lifted matrix of the
/// identified plant (see the module docs); when the bounded iteration does not converge,
/// the same decomposition is run on `P^-1 m P` with a fixed well-conditioned `P` (a
/// similarity: the eigenvalues are the same); if that fails too the eigenvalues are NaN,
/// which [`Pole::is_unstable`] reports as unstable (undecided is not stable).
fn eigenvalues(m: &DMatrix<f64>) -> DVector<Complex<f64>> {
    let n = m.nrows();
    let limit = 1000 * n.max(1);
    if let Some(schur) = Schur::try_new(m.clone(), f64::EPSILON, limit) {
        return schur.complex_eigenvalues();
    }
    // P = I + 0.5 N, N a fixed pseudo-random matrix with entries in [-1/n, 1/n]
    let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let p = DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 0.5 * next() / n as f64);
    let similar = p
        .clone()
        .try_inverse()
        .map(|p_inv| p_inv * m * &p)
        .unwrap_or_else(|| m.clone());
    match Schur::try_new(similar, f64::EPSILON, 100 * limit) {
        Some(schur) => schur.complex_eigenvalues(),
        None => DVector::from_element(n, Complex::new(f64::NAN, f64::NAN)),
    }
}

fn eigen_poles(m: &DMatrix<f64>, period: f64) -> Vec<Pole> {
    let mut poles: Vec<Pole> = eigenvalues(m)
        .iter()
        .filter(|z| z.norm().is_nan() || z.norm() > 1e-9)
        .map(|&z| Pole::new(z, period))
        .collect();
    poles.sort_by(|a, b| {
        a.natural_frequency_rad_s
            .total_cmp(&b.natural_frequency_rad_s)
            .then(a.s.im.total_cmp(&b.s.im))
    });
    poles
}

fn unstable_count(m: &DMatrix<f64>) -> usize {
    eigenvalues(m)
        .iter()
        .filter(|z| z.norm() > 1.0 + 1e-7)
        .count()
}

// ------------------------------------------------------------------------ the API

/// Analyse controller `index` of `scenario` (see the module docs).
pub fn analyze(scenario: &Scenario, index: usize) -> Result<ControllerLoops, LoopError> {
    let model = Model::new(scenario, index)?;
    let setup = &scenario.controllers[index];
    let rate_period = model.rate_dt();
    let att_period = model.dt * model.att_div as f64;
    let (phi_cl, _, _) = model.lifted(model.att_div, Break::None);
    let poles = eigen_poles(&phi_cl, att_period);
    let stable = !poles.iter().any(Pole::is_unstable);
    let axis_of = &model.layout.axis_of;
    let scale = phi_cl.amax().max(1.0);
    let coupled = (0..phi_cl.nrows()).any(|r| {
        (0..phi_cl.ncols())
            .any(|c| axis_of[r] != axis_of[c] && phi_cl[(r, c)].abs() > 1e-12 * scale)
    });
    let has_rate = !matches!(model.law, Law::AttitudeOnly { .. });
    let mut axes = Vec::with_capacity(3);
    for (a, name) in AXES.iter().enumerate() {
        // decoupled axes: the loop of axis `a` is its own block (exact, and n^3 cheaper)
        let restrict = |(phi, gamma, c): (DMatrix<f64>, DVector<f64>, DVector<f64>)| {
            if coupled {
                return (phi, gamma, c);
            }
            let ix: Vec<usize> = (0..axis_of.len()).filter(|&i| axis_of[i] == a).collect();
            (
                DMatrix::from_fn(ix.len(), ix.len(), |r, k| phi[(ix[r], ix[k])]),
                DVector::from_fn(ix.len(), |r, _| gamma[ix[r]]),
                DVector::from_fn(ix.len(), |r, _| c[ix[r]]),
            )
        };
        let rate = has_rate.then(|| {
            let (phi, gamma, c) = restrict(model.lifted(model.rate_div, Break::Rate(a)));
            let lp = Loop::new(&phi, &gamma, &c, rate_period);
            analyse_loop(&lp, LoopKind::Rate, rate_period, unstable_count(&phi))
        });
        let (phi, gamma, c) = restrict(model.lifted(model.att_div, Break::Attitude(a)));
        let lp = Loop::new(&phi, &gamma, &c, att_period);
        let attitude = analyse_loop(&lp, LoopKind::Attitude, rate_period, unstable_count(&phi));
        let axis_poles = if coupled {
            Vec::new()
        } else {
            let ix: Vec<usize> = (0..axis_of.len()).filter(|&i| axis_of[i] == a).collect();
            let sub = DMatrix::from_fn(ix.len(), ix.len(), |r, c| phi_cl[(ix[r], ix[c])]);
            eigen_poles(&sub, att_period)
        };
        axes.push(AxisLoops {
            axis: name,
            rate,
            attitude,
            poles: axis_poles,
        });
    }
    Ok(ControllerLoops {
        label: setup.label.clone(),
        kind: setup.kind,
        axes,
        poles,
        stable,
        coupled,
        rate_period_s: rate_period,
        attitude_period_s: att_period,
        plant_assumption: scenario.plant.assumption(),
    })
}

/// The closed-loop poles of controller `index` (slowest first) and whether all are inside
/// the unit circle: [`analyze`]'s `poles` and `stable` without the loops and their Bode
/// data.
pub fn closed_loop_poles(
    scenario: &Scenario,
    index: usize,
) -> Result<(Vec<Pole>, bool), LoopError> {
    let model = Model::new(scenario, index)?;
    let att_period = model.dt * model.att_div as f64;
    let (phi_cl, _, _) = model.lifted(model.att_div, Break::None);
    let poles = eigen_poles(&phi_cl, att_period);
    let stable = !poles.iter().any(Pole::is_unstable);
    Ok((poles, stable))
}

/// [`analyze`] for the controllers of `indices` (all, in scenario order, when empty).
pub fn analyze_selected(
    scenario: &Scenario,
    indices: &[usize],
) -> Result<Vec<ControllerLoops>, LoopError> {
    if indices.is_empty() {
        (0..scenario.controllers.len())
            .map(|i| analyze(scenario, i))
            .collect()
    } else {
        indices.iter().map(|&i| analyze(scenario, i)).collect()
    }
}

/// The linear closed loop of controller `index` from an initial rotation `theta0` \[rad\]
/// (body from setpoint, rotation vector; everything else at rest), simulated for `steps`
/// plant steps: what [`crate::sim::engine::run`] gives for a small error, noise off.
pub fn step_response(
    scenario: &Scenario,
    index: usize,
    theta0: Vector3<f64>,
    steps: u64,
) -> Result<StepResponse, LoopError> {
    let model = Model::new(scenario, index)?;
    let period = model.att_div;
    let maps: Vec<DMatrix<f64>> = (0..period)
        .map(|k| model.step_matrices(k, Break::None).0)
        .collect();
    let mut x = model.initial_state(&theta0);
    let mut t = Vec::with_capacity(steps as usize);
    let mut theta = Vec::with_capacity(steps as usize);
    for k in 0..steps {
        t.push(k as f64 * model.dt);
        theta.push(Vector3::from_fn(|a, _| x[model.layout.theta[a]]));
        x = &maps[(k % period) as usize] * x;
    }
    Ok(StepResponse { t, theta })
}

/// Overshoot and settling of a response `e(t)` that starts at `e(0) != 0` and should go to 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepFigures {
    /// Largest excursion past zero, as a fraction of `|e(0)|`.
    pub overshoot: f64,
    /// Last time `|e|` was outside 2 % of `|e(0)|` \[s\] (`None` if it never settles).
    pub settling_2pct_s: Option<f64>,
    /// The same for 5 % \[s\].
    pub settling_5pct_s: Option<f64>,
}

/// [`StepFigures`] of samples `(t, e)`; the settling time is the time of the first sample
/// after the last one outside the band (`None` if the last sample is outside).
pub fn step_figures(t: &[f64], e: &[f64]) -> StepFigures {
    let e0 = e.first().copied().unwrap_or(0.0);
    let sign = if e0 < 0.0 { -1.0 } else { 1.0 };
    let scale = e0.abs();
    let overshoot = e.iter().map(|&v| -sign * v / scale).fold(0.0_f64, f64::max);
    let settle = |band: f64| {
        let last_out = e.iter().rposition(|v| v.abs() > band * scale);
        match last_out {
            None => Some(0.0),
            Some(i) if i + 1 < t.len() => Some(t[i + 1]),
            Some(_) => None,
        }
    };
    StepFigures {
        overshoot,
        settling_2pct_s: settle(0.02),
        settling_5pct_s: settle(0.05),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn scenario(text: &str) -> Scenario {
        Scenario::from_toml(text).unwrap()
    }

    const RIGID_P: &str = r#"
name = "t"
duration_s = 1.0
[rates]
plant_hz = 1000
rate_loop_hz = 1000
attitude_loop_hz = 250
[plant]
kind = "rigid_body"
inertia_kg_m2 = [1.0, 1.0, 1.0]
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 0]
[[controllers]]
kind = "mayhew"
c = 1.0
k_omega = [2.0, 2.0, 2.0]
"#;

    #[test]
    fn zoh_of_an_integrator_is_exact() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (ad, bd) = zoh(&a, &b, 0.1);
        assert!((ad[(0, 1)] - 0.1).abs() < 1e-15);
        assert!((bd[(0, 0)] - 0.005).abs() < 1e-15);
        assert!((bd[(1, 0)] - 0.1).abs() < 1e-15);
    }

    #[test]
    fn rate_loop_of_a_rigid_body_with_rate_damping_is_an_integrator_times_k() {
        // Rate loop: L(s) = K_omega / (J s) sampled with ZOH at 1 kHz: |L| = 1 at 2 rad/s;
        // phase -90 deg less the ZOH's half sample, T/2 omega (and the gyro sees omega at
        // the tick, the torque acts from that tick: no extra delay).
        let s = scenario(RIGID_P);
        let r = analyze(&s, 0).unwrap();
        let m = r.axes[0].rate.as_ref().unwrap().margins;
        let wc = m.crossover_rad_s.unwrap();
        assert!((wc - 2.0).abs() < 1e-3, "{wc}");
        let pm = m.phase_margin_deg.unwrap();
        let expected = 90.0 - (wc * 0.001 / 2.0).to_degrees();
        assert!((pm - expected).abs() < 1e-3, "{pm} vs {expected}");
        // exact discrete: L(z) = K T / (J (z - 1)), |L| = 1 where 2 sin(wT/2) = K T / J
        let exact = 2.0 / 0.001 * (2.0 * 0.001 / 2.0_f64).asin();
        assert!((wc - exact).abs() < 1e-9, "{wc} vs {exact}");
    }

    #[test]
    fn closed_loop_poles_of_mayhew_match_the_continuous_ones() {
        // J theta'' = -c theta / 2 - K omega: s^2 + 2 s + 0.5 = 0 -> s = -1 +- sqrt(0.5)
        let s = scenario(RIGID_P);
        let r = analyze(&s, 0).unwrap();
        assert!(r.stable && !r.coupled);
        let p = &r.axes[0].poles;
        let slow: Vec<f64> = p.iter().map(|p| p.s.re).collect();
        let expect = [-1.0 + 0.5f64.sqrt(), -1.0 - 0.5f64.sqrt()];
        for e in expect {
            assert!(
                slow.iter().any(|&x| (x - e).abs() < 5e-3),
                "{slow:?} vs {e}"
            );
        }
    }

    #[test]
    fn a_pure_delay_lowers_the_phase_by_omega_d() {
        // Four plant steps (4 ms) of attitude-sensor delay: the attitude loop's phase at the
        // same frequency drops by omega * 0.004 (the magnitude stays).
        let base = scenario(RIGID_P);
        let delayed = scenario(&format!(
            "{RIGID_P}\n[noise.attitude]\nkind = \"none\"\ndelay_s = 0.004\n"
        ));
        assert_eq!(delayed.sensors.attitude_delay_steps, 4);
        let a = analyze(&base, 0).unwrap();
        let b = analyze(&delayed, 0).unwrap();
        let (ba, bb) = (&a.axes[0].attitude.bode, &b.axes[0].attitude.bode);
        for i in (0..ba.frequency_rad_s.len()).step_by(97) {
            let w = ba.frequency_rad_s[i];
            let dphi = ba.phase_deg[i] - bb.phase_deg[i];
            let expect = (w * 0.004).to_degrees();
            let wrapped = wrap180(dphi - expect);
            assert!(wrapped.abs() < 1e-6, "at {w}: {dphi} vs {expect}");
            assert!((ba.magnitude_db[i] - bb.magnitude_db[i]).abs() < 1e-8);
        }
    }

    #[test]
    fn a_model_past_the_state_budget_is_an_error_not_a_wait() {
        // 1 s of attitude-sensor delay: 3000 delay states; refused before any matrix exists.
        let long = scenario(&format!(
            "{RIGID_P}\n[noise.attitude]\nkind = \"none\"\ndelay_s = 1.0\n"
        ));
        let e = analyze(&long, 0).unwrap_err();
        assert!(
            matches!(
                e,
                LoopError::TooLarge {
                    max: MAX_LOOP_STATES,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("noise.attitude.delay_s"), "{e}");
    }

    #[test]
    fn a_yaw_weight_below_px4s_threshold_is_not_compensated() {
        let mut c = hybrid_core::AttitudeConfig::<f64>::thesis(hybrid_core::SignRule::Px4Canonical);
        c.yaw_weight = 0.4;
        assert_eq!(linear_attitude_gain(&c), c.kp);
        c.yaw_weight = 5e-5;
        let k = linear_attitude_gain(&c);
        assert_eq!((k.x, k.y), (c.kp.x, c.kp.y));
        assert!((k.z - c.kp.z * 5e-5).abs() < 1e-15);
    }

    #[test]
    fn kinematic_cascade_is_a_sampled_integrator_with_gain_k() {
        // theta(k+1) = theta(k) - K T_a theta(k) at the attitude rate: z = 1 - K T_a
        let s = scenario(
            r#"
name = "t"
duration_s = 1.0
[plant]
kind = "kinematic"
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 0]
[[controllers]]
kind = "baseline"
kp = [10, 10, 2.8]
"#,
        );
        let r = analyze(&s, 0).unwrap();
        assert!(r.axes[0].rate.is_none());
        for (a, k) in [(0, 10.0), (2, 2.8)] {
            let p = &r.axes[a].poles;
            assert_eq!(p.len(), 1, "{p:?}"); // theta (the held sample and rate are z = 0)
            let expected = (1.0 - k * 0.004_f64).ln() / 0.004;
            assert!(
                p.iter().any(|p| (p.s.re - expected).abs() < 1e-9),
                "{p:?} vs {expected}"
            );
            // attitude loop: L = K T_a / (z - 1) z^-1 ... crossover near K
            let wc = r.axes[a].attitude.margins.crossover_rad_s.unwrap();
            assert!((wc - k).abs() < 0.05 * k, "{wc} vs {k}");
        }
    }

    #[test]
    fn closing_the_broken_attitude_loop_gives_the_closed_loop_poles() {
        let s = scenario(RIGID_P);
        let model = Model::new(&s, 0).unwrap();
        let (phi, gamma, c) = model.lifted(model.att_div, Break::Attitude(1));
        let closed = &phi + &gamma * c.transpose();
        let (cl, _, _) = model.lifted(model.att_div, Break::None);
        let mut a: Vec<f64> = eigenvalues(&closed).iter().map(|z| z.norm()).collect();
        let mut b: Vec<f64> = eigenvalues(&cl).iter().map(|z| z.norm()).collect();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn step_figures_of_a_known_signal() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let e: Vec<f64> = t.iter().map(|&t| (-t).exp() * (1.0 - 0.0 * t)).collect();
        let f = step_figures(&t, &e);
        assert_eq!(f.overshoot, 0.0);
        let ts2 = f.settling_2pct_s.unwrap();
        assert!((ts2 - 0.02f64.ln().abs()).abs() < 0.011, "{ts2}");
    }
}
