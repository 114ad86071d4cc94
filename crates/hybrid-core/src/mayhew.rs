//! Mayhew's hybrid torque law (thesis 2.2, (2.20)-(2.26)):
//! `tau = -c h eps_e - K_omega omega` (2.23) [N m], body frame.
//!
//! With `V_d = c V + 1/2 omega^T J omega`, `V = 2 (1 - h eta_e)` (2.22), the flow gives
//! `V_d_dot = -omega^T K_omega omega <= 0` (2.24) and a jump changes `V_d` by
//! `4 c h eta_e < -4 c delta` (2.25): the set `{q_e = h 1, omega = 0}` is globally
//! asymptotically stable, robustly to measurement noise smaller than `delta`.
//!
//! The law stabilizes a constant attitude `q_d`; the body rate is damped to zero.

use crate::controller::Controller;
use crate::error::{ConfigError, ConfigProblem, check};
use crate::logic::{LogicState, LogicVar, SignRule};
use crate::quat::{error_quaternion, renormalize};
use crate::real::{Real, lit, to_f64};
use crate::time::SamplePeriod;
use crate::types::{InputFault, Measurement, all_finite};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Gains of the hybrid torque law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MayhewConfig<T: Real> {
    /// Attitude gain `c > 0` [N m].
    pub c: T,
    /// Rate damping `K_omega`, symmetric positive-definite [N m s/rad].
    pub k_omega: Matrix3<T>,
    /// Where the sign comes from (`delta = 0.11` in the thesis; `delta >= 1` continuous).
    pub sign_rule: SignRule<T>,
}

impl<T: Real> MayhewConfig<T> {
    /// `mayhew_stabilization`: `c = 1`, `K_omega = 2 I`, `delta = 0.11`.
    pub fn thesis() -> Self {
        Self {
            c: T::one(),
            k_omega: Matrix3::identity() * lit::<T>(2.0),
            sign_rule: SignRule::thesis_hybrid(),
        }
    }

    /// An error naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::positive("torque.c", None, self.c)?;
        for (idx, x) in self.k_omega.transpose().iter().enumerate() {
            if !x.is_finite() {
                return Err(ConfigError {
                    field: "torque.k_omega",
                    axis: Some(idx as u8),
                    value: to_f64(*x),
                    problem: ConfigProblem::NotFinite,
                });
            }
        }
        if !is_symmetric_positive_definite(&self.k_omega) {
            return Err(ConfigError {
                field: "torque.k_omega",
                axis: None,
                value: to_f64(self.k_omega.symmetric_eigenvalues().min()),
                problem: ConfigProblem::NotSymmetricPositiveDefinite,
            });
        }
        self.sign_rule.validate("torque.sign_rule.delta")
    }
}

/// True for a finite symmetric (to 1e-9 relative) matrix with a Cholesky factor.
pub fn is_symmetric_positive_definite<T: Real>(m: &Matrix3<T>) -> bool {
    let scale = m.amax();
    if !scale.is_finite() || scale <= T::zero() {
        return false;
    }
    let asym = (m - m.transpose()).amax();
    asym <= scale * lit(1e-9) && m.cholesky().is_some()
}

/// The flow map of (2.23): `(-c h eps_e, -K_omega omega)`, the proportional and damping
/// torques [N m]. Pure, so a test can evaluate it inside an integrator's stages.
#[inline]
pub fn hybrid_torque<T: Real>(
    c: T,
    k_omega: &Matrix3<T>,
    h: LogicVar,
    q_e: &UnitQuaternion<T>,
    omega_b: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>) {
    (q_e.imag() * (-c * h.sign::<T>()), -(k_omega * omega_b))
}

/// Internal state of the hybrid torque law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MayhewState<T: Real> {
    /// `h` and the jump counter.
    pub logic: LogicState,
    /// The last torque [N m], held on a faulty tick.
    pub torque_b: Vector3<T>,
    /// The last error quaternion.
    pub q_e: UnitQuaternion<T>,
}

impl<T: Real> MayhewState<T> {
    /// Zero torque, identity error, the given `h`.
    pub fn new(h: LogicVar) -> Self {
        Self {
            logic: LogicState::new(h),
            torque_b: Vector3::zeros(),
            q_e: UnitQuaternion::identity(),
        }
    }
}

impl<T: Real> Default for MayhewState<T> {
    fn default() -> Self {
        Self::new(LogicVar::Pos)
    }
}

/// What one tick of the torque law gives.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MayhewOutput<T: Real> {
    /// The torque `tau` [N m], body frame.
    pub torque_b: Vector3<T>,
    /// Its attitude part `-c h eps_e` [N m].
    pub proportional: Vector3<T>,
    /// Its damping part `-K_omega omega` [N m].
    pub damping: Vector3<T>,
    /// Error quaternion `q_e = q_d^-1 (x) q`.
    pub q_e: UnitQuaternion<T>,
    /// The sign in force (after any jump).
    pub h: LogicVar,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// Jumps since reset.
    pub jumps: u32,
    /// Input problems of this tick.
    pub fault: InputFault,
}

/// Mayhew's hybrid torque law; see the module docs.
#[derive(Debug, Clone)]
pub struct MayhewLaw<T: Real> {
    config: MayhewConfig<T>,
    period: SamplePeriod<T>,
    state: MayhewState<T>,
}

impl<T: Real> MayhewLaw<T> {
    /// Build from a validated config, stepped every `period`; starts with `h = +1`.
    pub fn new(config: MayhewConfig<T>, period: SamplePeriod<T>) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            period,
            state: MayhewState::default(),
        })
    }

    /// The config.
    pub fn config(&self) -> &MayhewConfig<T> {
        &self.config
    }

    /// The sample period.
    pub fn period(&self) -> SamplePeriod<T> {
        self.period
    }

    /// Retune in flight: validate and keep the state.
    pub fn set_config(&mut self, config: MayhewConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    fn hold(&self, fault: InputFault) -> MayhewOutput<T> {
        MayhewOutput {
            torque_b: self.state.torque_b,
            proportional: Vector3::zeros(),
            damping: Vector3::zeros(),
            q_e: self.state.q_e,
            h: self.state.logic.h,
            jumped: false,
            jumps: self.state.logic.jumps,
            fault: InputFault {
                held: true,
                ..fault
            },
        }
    }
}

impl<T: Real> Controller<T> for MayhewLaw<T> {
    type Measurement = Measurement<T>;
    /// The attitude to stabilize, `q_d`.
    type Setpoint = UnitQuaternion<T>;
    type Output = MayhewOutput<T>;
    type State = MayhewState<T>;

    fn step(&mut self, meas: &Measurement<T>, q_d: &UnitQuaternion<T>) -> MayhewOutput<T> {
        let q = renormalize(&meas.q_wb);
        let q_d = renormalize(q_d);
        let fault = InputFault {
            attitude: q.is_none(),
            setpoint: q_d.is_none(),
            rates: !all_finite(&meas.omega_b),
            held: false,
        };
        let (Some(q), Some(q_d)) = (q, q_d) else {
            return self.hold(fault);
        };
        if fault.rates {
            return self.hold(fault);
        }
        let q_e = error_quaternion(&q_d, &q);
        let jumped = self
            .state
            .logic
            .update(&self.config.sign_rule, q_e.w, q_e.quaternion());
        let (proportional, damping) = hybrid_torque(
            self.config.c,
            &self.config.k_omega,
            self.state.logic.h,
            &q_e,
            &meas.omega_b,
        );
        let torque_b = proportional + damping;
        if !all_finite(&torque_b) {
            return self.hold(fault);
        }
        self.state.torque_b = torque_b;
        self.state.q_e = q_e;
        MayhewOutput {
            torque_b,
            proportional,
            damping,
            q_e,
            h: self.state.logic.h,
            jumped,
            jumps: self.state.logic.jumps,
            fault,
        }
    }

    fn state(&self) -> MayhewState<T> {
        self.state
    }

    fn reset(&mut self, state: MayhewState<T>) {
        self.state = state;
    }
}
