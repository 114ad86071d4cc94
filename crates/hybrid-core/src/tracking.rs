//! Hybrid attitude *tracking*: a reference `(q_d, omega_d, omega_d_dot)` (2.27), not a fixed
//! attitude. Two laws, both with the hysteretic `h` of [`logic`](crate::logic):
//!
//! - [`HybridPidLikeLaw`]: Su's PID-like law (thesis 2.3, (2.30)-(2.32)), torque [N m];
//! - [`AntxHybridPid`]: the ANT-X simplification (thesis 2.4.2, (2.34)), normalized moments.
//!
//! Errors (1.28), (2.28), in our convention (ARCHITECTURE.md, *Conventions*):
//! `q_e = q_d^-1 (x) q = [eta_e, eps_e]`, `omega_e = omega - R(q_e)^T omega_d` [rad/s], body
//! frame; `omega_d` and `omega_d_dot` are expressed in the desired frame.
//!
//! ## Su's law (2.30)
//!
//! ```text
//! tau   = -Xi - h (J C_i + c_p I) eps_e - C_d omega_e - C_d C_i I_e,    I_e_dot = h eps_e
//! Xi    = -S(w) J w + J (S(omega_e) R(q_e)^T omega_d - R(q_e)^T omega_d_dot)
//! w     = omega_e + R(q_e)^T omega_d   (= omega, the body rate)
//! ```
//!
//! `Xi` is the feed-forward of the error dynamics `J omega_e_dot = Xi + tau` (2.29) of the
//! rigid body `J omega_dot = S(J omega) omega + tau` (1.19); the thesis prints `R` where our
//! convention needs `R^T`. With it the closed loop is
//! `J omega_e_dot = -h (J C_i + c_p I) eps_e - C_d omega_e - C_d C_i I_e` (2.31), and with
//! `s = omega_e + C_i I_e`,
//! `V = 2 c_p (1 - h eta_e) + 1/2 s^T J s + 1/2 c_p I_e^T C_i I_e` has
//! `V_dot = -s^T C_d s <= 0` along flows and drops by more than `4 c_p delta` at a jump
//! (`I_e`, `q_e`, `omega_e` unchanged): robust global asymptotic tracking, also of a constant
//! disturbance torque (absorbed by the integral). This needs `J`, `C_i` symmetric
//! positive-definite and `C_d` positive-definite; all three are checked SPD.
//!
//! ## The ANT-X law (2.34)
//!
//! ```text
//! u = -(C_d omega_e + (J C_i + c_p I) h eps_e + C_i C_d I_e),   I_e_dot = h eps_e
//! ```
//!
//! No `Xi` and no `omega_d_dot` term (thesis, text after (2.34): it needs fourth-order smooth
//! trajectories and a good `J`); `omega_d` still enters `omega_e`. The thesis lists the three
//! terms without signs; they enter with a minus, as in (2.30). `J`, `C_i`,
//! `C_d` are diagonal (the thesis: "diagonal inertia matrix", `C_i, C_d in R^3`), stored as
//! vectors, so every product is per axis. The sum is the **normalized** moment command,
//! saturated to `[-1, 1]` per axis; the gains carry the scaling (the thesis tuned them on an
//! identified model from normalized moments).
//!
//! **Gains and units (measured, see `tests/tracking.rs`).** (2.34) is Su's closed loop
//! without `Xi` only when `J` is the inertia in the command's units: for a plant
//! `J_phys omega_dot = diag(tau_max) u`, that is `J_phys / tau_max`. Linearized per axis
//! with the physical `J` in the law and `k = tau_max`, the loop is stable iff
//! `k (C_i + c_p / J) > C_i`; and even with matched units the slow pole pair is about
//! `s^2 + c_p / (2 C_d) s + C_i / 2`. The thesis' values ([`AntxHybridPidConfig::antx`]) on
//! our earlier physical ANT-X stand-in (`tau_max = (0.166, 0.166, 0.047) N m` on `J` of
//! (3.7)) fail the first test on roll and pitch (`0.166 (18 + 2.6) < 18`: poles
//! `0.47 +- 2.73j`). On the lab's identified axis model `omega_dot = M omega + B u` (the
//! default ANT-X plant, `B = 450.71`, `M = -2.6478`) the loop is `s^3 + (B C_d - M) s^2 +
//! B (J C_i + c_p)/2 s + B C_i C_d / 2`: stable with the thesis' gains, roll and pitch poles
//! `-47.6` and `-0.060 +- 2.92j` rad/s (damping 0.02). The constructor keeps the thesis'
//! numbers.
//!
//! ## Discrete time, common to both
//!
//! Per tick: the hybrid logic on the measured `eta_e` (at most one jump, before the flow law,
//! [`LogicState::update`]), then the law with the post-jump `h`. The integral is a forward
//! Euler integrator at the law's period: the command of tick `k` uses `I_e(k) = sum_{j<k} dt
//! h_j eps_e(j)` (like the thesis' `T_s / (z - 1)` integrators and PX4's integrators), then
//! `I_e(k+1) = I_e(k) + dt h_k eps_e(k)` with the post-jump `h_k`. **At a jump `I_e` is
//! kept** (`I_e^+ = I_e` in the jump map (2.31), Su's formulation): only `h` flips, and from
//! the jump on the integrand `h eps_e` works towards the new pole. The same holds for the
//! ANT-X law, which the thesis describes as the same design (2.4.2).
//!
//! **Double cover.** `q -> -q` with `h -> -h` gives the same command and the same integral
//! (`R(q_e)`, `omega_e`, `Xi` and `h eps_e` are all unchanged).
//!
//! ## Bad input
//!
//! A NaN, infinite or zero measured or desired quaternion, a non-finite body rate or a
//! non-finite `omega_d`/`omega_d_dot` makes the law hold its previous command, freeze the
//! integral and skip the logic update, flagged in the output's [`InputFault`]. Slightly
//! non-unit quaternions are renormalized. A command that is not finite (overflow) is not
//! emitted: the previous one is held.

use crate::controller::Controller;
use crate::error::{ConfigError, ConfigProblem, check};
use crate::logic::{LogicState, LogicVar, SignRule};
use crate::mayhew::is_symmetric_positive_definite;
use crate::quat::{error_quaternion, rate_error, renormalize};
use crate::real::{Real, lit, to_f64};
use crate::reference::ReferenceSample;
use crate::time::SamplePeriod;
use crate::types::{InputFault, Measurement, Saturation, all_finite};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// An error unless `m` is finite (first bad entry named, row-major index) and symmetric
/// positive-definite.
pub(crate) fn validate_spd<T: Real>(
    field: &'static str,
    m: &Matrix3<T>,
) -> Result<(), ConfigError> {
    for (idx, x) in m.transpose().iter().enumerate() {
        if !x.is_finite() {
            return Err(ConfigError {
                field,
                axis: Some(idx as u8),
                value: to_f64(*x),
                problem: ConfigProblem::NotFinite,
            });
        }
    }
    if !is_symmetric_positive_definite(m) {
        return Err(ConfigError {
            field,
            axis: None,
            value: to_f64(m.symmetric_eigenvalues().min()),
            problem: ConfigProblem::NotSymmetricPositiveDefinite,
        });
    }
    Ok(())
}

/// `Xi` of (2.29) in our convention [N m]:
/// `-S(w) J w + J (S(omega_e) R(q_e)^T omega_d - R(q_e)^T omega_d_dot)`,
/// `w = omega_e + R(q_e)^T omega_d`. `omega_e` is in the body frame, `omega_d` [rad/s] and
/// `omega_d_dot` [rad/s^2] in the desired frame.
pub fn xi<T: Real>(
    inertia: &Matrix3<T>,
    q_e: &UnitQuaternion<T>,
    omega_e: &Vector3<T>,
    omega_d: &Vector3<T>,
    omega_d_dot: &Vector3<T>,
) -> Vector3<T> {
    let v = q_e.inverse_transform_vector(omega_d);
    let a = q_e.inverse_transform_vector(omega_d_dot);
    let w = omega_e + v;
    -w.cross(&(inertia * w)) + inertia * (omega_e.cross(&v) - a)
}

/// Checked inputs of one tick, or the fault that makes the law hold.
struct Errors<T: Real> {
    q_e: UnitQuaternion<T>,
    omega_e: Vector3<T>,
}

fn errors<T: Real>(
    meas: &Measurement<T>,
    sp: &ReferenceSample<T>,
) -> (Option<Errors<T>>, InputFault) {
    let q = renormalize(&meas.q_wb);
    let q_d = renormalize(&sp.q_d);
    let fault = InputFault {
        attitude: q.is_none(),
        setpoint: q_d.is_none() || !all_finite(&sp.omega_d) || !all_finite(&sp.omega_d_dot),
        rates: !all_finite(&meas.omega_b),
        held: false,
    };
    match (q, q_d) {
        (Some(q), Some(q_d)) if !fault.any() => {
            let q_e = error_quaternion(&q_d, &q);
            let omega_e = rate_error(&q_e, &meas.omega_b, &sp.omega_d);
            (Some(Errors { q_e, omega_e }), fault)
        }
        _ => (None, fault),
    }
}

fn held(fault: InputFault) -> InputFault {
    InputFault {
        held: true,
        ..fault
    }
}

// ------------------------------------------------------------------------------ Su (2.30)

/// Gains of Su's hybrid PID-like tracking law (2.30).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HybridPidLikeConfig<T: Real> {
    /// Inertia `J` [kg m^2], body frame, symmetric positive-definite (the model's; used in
    /// `Xi` and in `J C_i`).
    pub inertia: Matrix3<T>,
    /// Integral gain `C_i` [1/s], symmetric positive-definite.
    pub c_i: Matrix3<T>,
    /// Damping `C_d` [N m s/rad], symmetric positive-definite.
    pub c_d: Matrix3<T>,
    /// Attitude gain `c_p > 0` [N m].
    pub c_p: T,
    /// Where the sign comes from (`delta = 0.11` in the thesis).
    pub sign_rule: SignRule<T>,
}

impl<T: Real> HybridPidLikeConfig<T> {
    /// `su_tracking` (thesis 3.2.1, Table 3.3, (3.2)):
    /// `J = [[30, 10, 5], [10, 20, 3], [5, 3, 15]]`, `C_i = 0.1 I`, `C_d = 15 I`, `c_p = 25`,
    /// `delta = 0.11`.
    pub fn thesis() -> Self {
        Self {
            inertia: Matrix3::new(
                lit(30.0),
                lit(10.0),
                lit(5.0),
                lit(10.0),
                lit(20.0),
                lit(3.0),
                lit(5.0),
                lit(3.0),
                lit(15.0),
            ),
            c_i: Matrix3::identity() * lit::<T>(0.1),
            c_d: Matrix3::identity() * lit::<T>(15.0),
            c_p: lit(25.0),
            sign_rule: SignRule::thesis_hybrid(),
        }
    }

    /// An error naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        validate_spd("su.inertia", &self.inertia)?;
        validate_spd("su.c_i", &self.c_i)?;
        validate_spd("su.c_d", &self.c_d)?;
        check::positive("su.c_p", None, self.c_p)?;
        self.sign_rule.validate("su.sign_rule.delta")
    }
}

/// Internal state of [`HybridPidLikeLaw`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HybridPidLikeState<T: Real> {
    /// `h` and the jump counter.
    pub logic: LogicState,
    /// The integral `I_e = integral of h eps_e dt` \[s\] the next tick will use.
    pub integral: Vector3<T>,
    /// The last torque [N m], held on a faulty tick.
    pub torque_b: Vector3<T>,
    /// The last error quaternion.
    pub q_e: UnitQuaternion<T>,
    /// The last rate error [rad/s].
    pub omega_e: Vector3<T>,
}

impl<T: Real> HybridPidLikeState<T> {
    /// Zero integral and torque, identity error, the given `h`, no jumps.
    pub fn new(h: LogicVar) -> Self {
        Self {
            logic: LogicState::new(h),
            integral: Vector3::zeros(),
            torque_b: Vector3::zeros(),
            q_e: UnitQuaternion::identity(),
            omega_e: Vector3::zeros(),
        }
    }
}

impl<T: Real> Default for HybridPidLikeState<T> {
    fn default() -> Self {
        Self::new(LogicVar::Pos)
    }
}

/// What one tick of [`HybridPidLikeLaw`] gives; the four terms sum to `torque_b` (all zero
/// on a held tick).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HybridPidLikeOutput<T: Real> {
    /// The torque `tau` [N m], body frame.
    pub torque_b: Vector3<T>,
    /// `-Xi` [N m].
    pub feedforward: Vector3<T>,
    /// `-h (J C_i + c_p I) eps_e` [N m].
    pub proportional: Vector3<T>,
    /// `-C_d omega_e` [N m].
    pub damping: Vector3<T>,
    /// `-C_d C_i I_e` [N m].
    pub integral: Vector3<T>,
    /// The integral `I_e` \[s\] this torque used (before this tick's update).
    pub i_e: Vector3<T>,
    /// Error quaternion `q_e = q_d^-1 (x) q`.
    pub q_e: UnitQuaternion<T>,
    /// Rate error `omega_e = omega - R(q_e)^T omega_d` [rad/s], body frame.
    pub omega_e: Vector3<T>,
    /// The sign in force (after any jump).
    pub h: LogicVar,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// Jumps since reset.
    pub jumps: u32,
    /// Input problems of this tick.
    pub fault: InputFault,
}

/// Su's hybrid PID-like tracking law (2.30); see the module docs.
#[derive(Debug, Clone)]
pub struct HybridPidLikeLaw<T: Real> {
    config: HybridPidLikeConfig<T>,
    period: SamplePeriod<T>,
    state: HybridPidLikeState<T>,
}

impl<T: Real> HybridPidLikeLaw<T> {
    /// Build from a validated config, stepped every `period`; starts with `h = +1`,
    /// `I_e = 0`.
    pub fn new(
        config: HybridPidLikeConfig<T>,
        period: SamplePeriod<T>,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            period,
            state: HybridPidLikeState::default(),
        })
    }

    /// The config.
    pub fn config(&self) -> &HybridPidLikeConfig<T> {
        &self.config
    }

    /// The sample period.
    pub fn period(&self) -> SamplePeriod<T> {
        self.period
    }

    /// Retune in flight: validate and keep the state (the integral included).
    pub fn set_config(&mut self, config: HybridPidLikeConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    fn hold(&self, fault: InputFault) -> HybridPidLikeOutput<T> {
        let s = &self.state;
        HybridPidLikeOutput {
            torque_b: s.torque_b,
            feedforward: Vector3::zeros(),
            proportional: Vector3::zeros(),
            damping: Vector3::zeros(),
            integral: Vector3::zeros(),
            i_e: s.integral,
            q_e: s.q_e,
            omega_e: s.omega_e,
            h: s.logic.h,
            jumped: false,
            jumps: s.logic.jumps,
            fault: held(fault),
        }
    }
}

impl<T: Real> Controller<T> for HybridPidLikeLaw<T> {
    type Measurement = Measurement<T>;
    /// The reference `(q_d, omega_d, omega_d_dot)`.
    type Setpoint = ReferenceSample<T>;
    type Output = HybridPidLikeOutput<T>;
    type State = HybridPidLikeState<T>;

    fn step(&mut self, meas: &Measurement<T>, sp: &ReferenceSample<T>) -> HybridPidLikeOutput<T> {
        let (checked, fault) = errors(meas, sp);
        let Some(Errors { q_e, omega_e }) = checked else {
            return self.hold(fault);
        };
        let c = &self.config;
        // A copy: the logic is committed only with a finite torque.
        let mut logic = self.state.logic;
        let jumped = logic.update(&c.sign_rule, q_e.w, q_e.quaternion());
        let h: T = logic.h.sign();
        let eps = q_e.imag();
        let i_e = self.state.integral;
        let feedforward = -xi(&c.inertia, &q_e, &omega_e, &sp.omega_d, &sp.omega_d_dot);
        let proportional = -((c.inertia * c.c_i * eps) + eps * c.c_p) * h;
        let damping = -(c.c_d * omega_e);
        let integral = -(c.c_d * (c.c_i * i_e));
        let torque_b = feedforward + proportional + damping + integral;
        let next_integral = i_e + eps * (h * self.period.dt());
        if !all_finite(&torque_b) || !all_finite(&next_integral) {
            return self.hold(fault);
        }
        self.state = HybridPidLikeState {
            logic,
            integral: next_integral,
            torque_b,
            q_e,
            omega_e,
        };
        HybridPidLikeOutput {
            torque_b,
            feedforward,
            proportional,
            damping,
            integral,
            i_e,
            q_e,
            omega_e,
            h: logic.h,
            jumped,
            jumps: logic.jumps,
            fault,
        }
    }

    fn state(&self) -> HybridPidLikeState<T> {
        self.state
    }

    fn reset(&mut self, state: HybridPidLikeState<T>) {
        self.state = state;
    }
}

// ---------------------------------------------------------------------------- ANT-X (2.34)

/// Gains of the ANT-X hybrid PID (2.34). All diagonal, stored per axis (roll, pitch, yaw).
/// The units are those of a normalized moment (`1` = full actuator authority on that axis).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AntxHybridPidConfig<T: Real> {
    /// Diagonal of the inertia `J` of the `J C_i` term, each > 0: the thesis' physical
    /// estimate (3.7) [kg m^2] by default; `J / tau_max` makes (2.34) Su's structure in
    /// normalized units (see the module docs on units).
    pub inertia: Vector3<T>,
    /// Diagonal of the integral gain `C_i` [1/s], each > 0.
    pub c_i: Vector3<T>,
    /// Diagonal of the rate gain `C_d` [1/(rad/s)], each > 0.
    pub c_d: Vector3<T>,
    /// Attitude gain `c_p > 0`.
    pub c_p: T,
    /// Where the sign comes from (`delta = 0.11` in the thesis).
    pub sign_rule: SignRule<T>,
    /// Conditional integration: an axis whose moment saturated this tick does not integrate
    /// in the direction that would push it further into saturation. `false` is (2.34)
    /// literally (the thesis is silent on windup).
    pub anti_windup: bool,
}

impl<T: Real> AntxHybridPidConfig<T> {
    /// `antx_tracking` (thesis 3.2.2, (3.5)-(3.7)):
    /// `J = diag(0.00307, 0.00307, 0.00239)`, `C_i = diag(18, 18, 0.003)`,
    /// `C_d = diag(0.1, 0.1, 0.2)`, `c_p = 0.008`, `delta = 0.11`; anti-windup on.
    pub fn antx() -> Self {
        Self {
            inertia: Vector3::new(lit(0.00307), lit(0.00307), lit(0.00239)),
            c_i: Vector3::new(lit(18.0), lit(18.0), lit(0.003)),
            c_d: Vector3::new(lit(0.1), lit(0.1), lit(0.2)),
            c_p: lit(0.008),
            sign_rule: SignRule::thesis_hybrid(),
            anti_windup: true,
        }
    }

    /// An error naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::positive3("antx.inertia", &self.inertia)?;
        check::positive3("antx.c_i", &self.c_i)?;
        check::positive3("antx.c_d", &self.c_d)?;
        check::positive("antx.c_p", None, self.c_p)?;
        self.sign_rule.validate("antx.sign_rule.delta")
    }
}

/// Internal state of [`AntxHybridPid`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AntxHybridPidState<T: Real> {
    /// `h` and the jump counter.
    pub logic: LogicState,
    /// The integral `I_e = integral of h eps_e dt` \[s\] the next tick will use.
    pub integral: Vector3<T>,
    /// The last saturated moments, held on a faulty tick.
    pub moments: Vector3<T>,
    /// The saturation of the last moments.
    pub saturation: Saturation,
    /// The last error quaternion.
    pub q_e: UnitQuaternion<T>,
    /// The last rate error [rad/s].
    pub omega_e: Vector3<T>,
}

impl<T: Real> AntxHybridPidState<T> {
    /// Zero integral and moments, identity error, the given `h`, no jumps.
    pub fn new(h: LogicVar) -> Self {
        Self {
            logic: LogicState::new(h),
            integral: Vector3::zeros(),
            moments: Vector3::zeros(),
            saturation: Saturation::default(),
            q_e: UnitQuaternion::identity(),
            omega_e: Vector3::zeros(),
        }
    }
}

impl<T: Real> Default for AntxHybridPidState<T> {
    fn default() -> Self {
        Self::new(LogicVar::Pos)
    }
}

/// What one tick of [`AntxHybridPid`] gives; the three terms sum to `raw` (all zero on a
/// held tick).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AntxHybridPidOutput<T: Real> {
    /// Normalized moments (roll, pitch, yaw) in `[-1, 1]`.
    pub moments: Vector3<T>,
    /// The moments before the `+-1` clamp.
    pub raw: Vector3<T>,
    /// `-(J C_i + c_p I) h eps_e`.
    pub proportional: Vector3<T>,
    /// `-C_d omega_e`.
    pub damping: Vector3<T>,
    /// `-C_i C_d I_e`.
    pub integral: Vector3<T>,
    /// The integral `I_e` \[s\] these moments used (before this tick's update).
    pub i_e: Vector3<T>,
    /// Where the clamp saturated: positive where `raw > 1`, negative where `raw < -1`.
    pub saturation: Saturation,
    /// Error quaternion `q_e = q_d^-1 (x) q`.
    pub q_e: UnitQuaternion<T>,
    /// Rate error `omega_e = omega - R(q_e)^T omega_d` [rad/s], body frame.
    pub omega_e: Vector3<T>,
    /// The sign in force (after any jump).
    pub h: LogicVar,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// Jumps since reset.
    pub jumps: u32,
    /// Input problems of this tick.
    pub fault: InputFault,
}

/// The ANT-X hybrid PID (2.34); see the module docs.
#[derive(Debug, Clone)]
pub struct AntxHybridPid<T: Real> {
    config: AntxHybridPidConfig<T>,
    period: SamplePeriod<T>,
    state: AntxHybridPidState<T>,
}

impl<T: Real> AntxHybridPid<T> {
    /// Build from a validated config, stepped every `period`; starts with `h = +1`,
    /// `I_e = 0`.
    pub fn new(
        config: AntxHybridPidConfig<T>,
        period: SamplePeriod<T>,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            period,
            state: AntxHybridPidState::default(),
        })
    }

    /// The config.
    pub fn config(&self) -> &AntxHybridPidConfig<T> {
        &self.config
    }

    /// The sample period.
    pub fn period(&self) -> SamplePeriod<T> {
        self.period
    }

    /// Retune in flight: validate and keep the state (the integral included).
    pub fn set_config(&mut self, config: AntxHybridPidConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    fn hold(&self, fault: InputFault) -> AntxHybridPidOutput<T> {
        let s = &self.state;
        AntxHybridPidOutput {
            moments: s.moments,
            raw: s.moments,
            proportional: Vector3::zeros(),
            damping: Vector3::zeros(),
            integral: Vector3::zeros(),
            i_e: s.integral,
            saturation: s.saturation,
            q_e: s.q_e,
            omega_e: s.omega_e,
            h: s.logic.h,
            jumped: false,
            jumps: s.logic.jumps,
            fault: held(fault),
        }
    }
}

impl<T: Real> Controller<T> for AntxHybridPid<T> {
    type Measurement = Measurement<T>;
    /// The reference; its `omega_d_dot` is not used by (2.34).
    type Setpoint = ReferenceSample<T>;
    type Output = AntxHybridPidOutput<T>;
    type State = AntxHybridPidState<T>;

    fn step(&mut self, meas: &Measurement<T>, sp: &ReferenceSample<T>) -> AntxHybridPidOutput<T> {
        let (checked, fault) = errors(meas, sp);
        let Some(Errors { q_e, omega_e }) = checked else {
            return self.hold(fault);
        };
        let c = &self.config;
        let mut logic = self.state.logic;
        let jumped = logic.update(&c.sign_rule, q_e.w, q_e.quaternion());
        let h: T = logic.h.sign();
        let h_eps = q_e.imag() * h;
        let i_e = self.state.integral;
        let gain_p = c.inertia.component_mul(&c.c_i).add_scalar(c.c_p);
        let gain_i = c.c_i.component_mul(&c.c_d);
        let proportional = -gain_p.component_mul(&h_eps);
        let damping = -c.c_d.component_mul(&omega_e);
        let integral = -gain_i.component_mul(&i_e);
        let raw = proportional + damping + integral;
        if !all_finite(&raw) {
            return self.hold(fault);
        }
        let one = T::one();
        let moments = raw.map(|u| u.clamp(-one, one));
        let saturation = Saturation::of_clamp(&raw, one);
        let dt = self.period.dt();
        let mut next_integral = i_e;
        for k in 0..3 {
            let step = h_eps[k] * dt;
            // The integral term moves by -c_i c_d step: up when step < 0.
            let deeper = (saturation.positive[k] && step < T::zero())
                || (saturation.negative[k] && step > T::zero());
            if !(c.anti_windup && deeper) {
                next_integral[k] += step;
            }
        }
        if !all_finite(&next_integral) {
            return self.hold(fault);
        }
        self.state = AntxHybridPidState {
            logic,
            integral: next_integral,
            moments,
            saturation,
            q_e,
            omega_e,
        };
        AntxHybridPidOutput {
            moments,
            raw,
            proportional,
            damping,
            integral,
            i_e,
            saturation,
            q_e,
            omega_e,
            h: logic.h,
            jumped,
            jumps: logic.jumps,
            fault,
        }
    }

    fn state(&self) -> AntxHybridPidState<T> {
        self.state
    }

    fn reset(&mut self, state: AntxHybridPidState<T>) {
        self.state = state;
    }
}
