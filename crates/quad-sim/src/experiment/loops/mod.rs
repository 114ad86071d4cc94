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
//!   ([`Schur::try_new`](hybrid_core::nalgebra::Schur::try_new)): with the matrix method
//!   `complex_eigenvalues()` (no bound) an analysis of the identified plant ran for minutes
//!   without returning; the bounded decomposition converges on the same matrices (and falls
//!   back to a fixed similarity transform if it ever does not).
//! - The CLI's JSON and Python's dicts carry the same numbers; the Bode arrays only in
//!   Python and in the plots.
//!
//! # Code
//!
//! In the model's order: the linearized laws (`law`: `Law::of`, and the engine's map of a
//! torque law's output to the plant input), the continuous plants and their exact
//! zero-order-hold discretization (`plant`: `continuous_plant`, `zoh`), the state layout with
//! its hold and delay registers (`layout`), one engine step and its lifting over a period
//! (`model`), the frequency response and the margins (`frequency`), the eigenvalues and the
//! closed-loop poles (`poles`), and the linear step response and its figures (`step`). The
//! report types, the errors and [`analyze`] are here; everything public is re-exported here.

mod frequency;
mod law;
mod layout;
mod model;
mod plant;
mod poles;
mod step;

pub use frequency::{BODE_MIN_RAD_S, BODE_POINTS};
pub use step::{StepFigures, StepResponse, step_figures, step_response};

use crate::control::registry::ControllerKind;
use crate::scenario::Scenario;
use frequency::{Loop, analyse_loop};
use hybrid_core::nalgebra::{Complex, DMatrix, DVector};
use law::Law;
use model::{Break, Model};
use poles::{eigen_poles, unstable_count};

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
         and an external controller's law is outside the engine (search its margins instead: \
         Python `margins(..., external=...)`)"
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
    /// ([`Plant::assumption`](crate::model::plant::Plant::assumption)), to show beside the
    /// figures.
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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::frequency::wrap180;
    use super::*;

    pub(super) fn scenario(text: &str) -> Scenario {
        Scenario::from_toml(text).unwrap()
    }

    pub(super) const RIGID_P: &str = r#"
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
}
