//! The reference filter on `S^3` of the ANT-X tracking controller (thesis 2.4.2,
//! (2.35)-(2.38), after Invernizzi's filter on `SO(3)`): it turns a raw attitude setpoint
//! `q_sp` (from a pilot or the position loop) into a smooth reference `(q_d, omega_d,
//! omega_d_dot)` for the tracking laws of [`tracking`](crate::tracking).
//!
//! In our convention, with the filter state `(q_f, omega_f)`:
//!
//! ```text
//! q_e         = q_sp^-1 (x) q_f                                   (2.35)
//! e_m         = 1/2 (K_R R(q_e) - R(q_e)^T K_R)                   (2.36)
//! e_v         = vee(e_m) = [e_m(3,2), e_m(1,3), e_m(2,1)]         (2.37)
//! omega_f_dot = -w_n^2 e_v - 2 xi w_n omega_f                     (2.38)
//! q_f_dot     = 1/2 q_f (x) [0, omega_f]                          (2.38)
//! ```
//!
//! Outputs `q_d = q_f`, `omega_d = omega_f` and `omega_d_dot = omega_f_dot`. `omega_f` is
//! the body rate of the filtered frame, expressed in that frame (the *desired* frame of
//! (2.27)-(2.28)) [rad/s]; `omega_d_dot` is its derivative in the same axes [rad/s^2].
//! Defaults (thesis, after Invernizzi, ref. \[30\]): `w_n = 20 rad/s`, `xi = 1`, `K_R = I`.
//!
//! **`e_m` is skew, not symmetric.** The thesis calls it symmetric (text after (2.36)); for
//! a symmetric `K_R`, `e_m^T = 1/2 (R^T K_R - K_R R) = -e_m`, which is why `vee` loses
//! nothing. For `K_R = I`, `e_v = sin(angle) axis = 2 eta_e eps_e` of `q_e`.
//!
//! **A filter on `SO(3)`.** `R(q_e)` does not see the sign of `q_e`, so neither does the
//! filter: it takes the shorter rotation to the setpoint, whatever representative `q_sp` is
//! given in. Like every continuous error function on `SO(3)`, `e_v` also vanishes at the
//! 180 deg errors (the other critical points of `tr(K_R (I - R(q_e)))`): a filter at rest
//! exactly 180 deg from its setpoint stays there (an unstable equilibrium; any perturbation
//! leaves it). (The hybrid logic of the tracking laws acts on the vehicle's error to `q_d`,
//! not on this filter.)
//!
//! **Linearization** at `q_e = 1`: with `q_e = exp(theta / 2)`, `e_v = G theta + O(theta^3)`,
//! `G = 1/2 (tr(K_R) I - K_R)` (`G = I` for `K_R = I`), so each eigen-axis of `G` is a
//! second-order system of natural frequency `w_n sqrt(g_i)` and damping `xi / sqrt(g_i)`.
//!
//! ## Discretization
//!
//! [`ReferenceFilter::step`] is called every `period` with the setpoint of that tick, held
//! over the step. It returns the sample at the **start** of the step, time `t_k`: `q_d` and
//! `omega_d` are the state before the update, and `omega_d_dot` is (2.38) evaluated at that
//! state with this call's `q_sp`; then the state advances to `t_{k+1}`. This is the output
//! of the thesis' two `T_s / (z - 1)` integrators: a setpoint change reaches `omega_d_dot`
//! at once, `omega_d` one call later and `q_d` two calls later.
//!
//! - [`FilterDiscretization::ForwardEuler`] (the thesis' Simulink integrators): both states
//!   advance from their values at the start of the step, `omega_f += dt omega_f_dot`,
//!   `q_f += dt 1/2 q_f (x) [0, omega_f]`, then `q_f` is renormalized. Then
//!   `omega_d(k+1) - omega_d(k) = dt omega_d_dot(k)` exactly.
//! - [`FilterDiscretization::ExponentialMap`]: the exact solution over the step of the
//!   filter linearized at the setpoint, started from this step's `e_v` and `omega_f`.
//!   Along each eigen-axis of `G`, `theta'' + 2 xi w_n theta' + w_n^2 g_i theta = 0` is solved
//!   with its 2x2 transition matrix (under-, critically and over-damped cases, computed once
//!   at construction), from `theta(0) = G^-1 e_v`, `theta'(0) = omega_f`. That gives
//!   `omega_f(t_{k+1})` and the rotation increment `Delta theta = integral of omega_f dt`;
//!   the attitude advances by [`quat::exp_map_step`](crate::quat::exp_map_step) with the
//!   step's mean rate `Delta theta / dt`. Exact for the linear filter (small errors) and
//!   stable at any `w_n dt` (forward Euler needs `w_n dt < 2` at `xi = 1`); `e_v` is
//!   re-evaluated on the nonlinear error at every step, so large errors are first-order
//!   accurate, like forward Euler. Here `(omega_d(k+1) - omega_d(k)) / dt` is the step's mean
//!   acceleration of the linearized filter, close to but not equal to `omega_d_dot(k)`.
//!
//! ## Bad input
//!
//! A NaN, infinite or zero `q_sp` is replaced by the last usable one (the filter keeps
//! flowing towards it, as a zero-order hold upstream would) and flagged in
//! [`ReferenceFilter::fault`] (`setpoint`); slightly non-unit setpoints are renormalized. The
//! output is never NaN: a step whose arithmetic is not finite leaves the state unchanged.

use crate::error::{ConfigError, ConfigProblem, check};
use crate::quat::{
    error_quaternion, exp_map_step, renormalize, rotation_matrix, safe_normalize, vee,
};
use crate::real::{Real, lit, to_f64};
use crate::time::SamplePeriod;
use crate::tracking::validate_spd;
use crate::types::{InputFault, all_finite};
use nalgebra::{Matrix3, Quaternion, SymmetricEigen, UnitQuaternion, Vector3};

/// A reference for the tracking laws: desired attitude, rate and angular acceleration at one
/// instant. The output of [`ReferenceFilter::step`] and the `Setpoint` of
/// [`HybridPidLikeLaw`](crate::HybridPidLikeLaw) and [`AntxHybridPid`](crate::AntxHybridPid).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReferenceSample<T: Real> {
    /// Desired attitude `q_d`, desired frame -> NED.
    pub q_d: UnitQuaternion<T>,
    /// Desired angular velocity `omega_d` [rad/s], in the desired frame ((2.27): `q_d_dot =
    /// 1/2 q_d (x) [0, omega_d]`).
    pub omega_d: Vector3<T>,
    /// Its time derivative `omega_d_dot` [rad/s^2], in the desired frame.
    pub omega_d_dot: Vector3<T>,
}

impl<T: Real> ReferenceSample<T> {
    /// Attitude, rate and acceleration.
    pub fn new(q_d: UnitQuaternion<T>, omega_d: Vector3<T>, omega_d_dot: Vector3<T>) -> Self {
        Self {
            q_d,
            omega_d,
            omega_d_dot,
        }
    }

    /// Hold `q_d` at rest: `omega_d = omega_d_dot = 0` (the regulation case).
    pub fn hold(q_d: UnitQuaternion<T>) -> Self {
        Self::new(q_d, Vector3::zeros(), Vector3::zeros())
    }
}

/// How [`ReferenceFilter::step`] integrates (2.38) over one period; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FilterDiscretization {
    /// The thesis' two `T_s / (z - 1)` integrators: forward Euler on both states.
    #[default]
    ForwardEuler,
    /// Exact solution of the linearized filter over the step; attitude by the exponential
    /// map with the step's mean rate.
    ExponentialMap,
}

/// Parameters of the reference filter.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReferenceFilterConfig<T: Real> {
    /// Natural frequency `w_n` [rad/s], finite and > 0.
    pub natural_frequency: T,
    /// Damping ratio `xi` (dimensionless), finite and >= 0 (`0` never settles).
    pub damping: T,
    /// Attitude-error weight `K_R` of (2.36) (dimensionless), symmetric positive-definite:
    /// symmetric so that `e_m` is skew, positive-definite so that `G` of the linearization
    /// is (the setpoint is then locally exponentially stable and attracts almost every
    /// initial condition).
    pub k_r: Matrix3<T>,
    /// The integration scheme.
    pub discretization: FilterDiscretization,
}

impl<T: Real> ReferenceFilterConfig<T> {
    /// The thesis' filter (2.38) and Simulink integrators: `w_n = 20 rad/s`, `xi = 1`,
    /// `K_R = I`, [`FilterDiscretization::ForwardEuler`].
    pub fn thesis() -> Self {
        Self {
            natural_frequency: lit(20.0),
            damping: T::one(),
            k_r: Matrix3::identity(),
            discretization: FilterDiscretization::ForwardEuler,
        }
    }

    /// An error naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::positive("reference.natural_frequency", None, self.natural_frequency)?;
        check::non_negative("reference.damping", None, self.damping)?;
        validate_spd("reference.k_r", &self.k_r)
    }
}

/// The complete state of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReferenceFilterState<T: Real> {
    /// Filtered attitude `q_f` (the output `q_d`).
    pub q_f: UnitQuaternion<T>,
    /// Filtered rate `omega_f` [rad/s], in the filtered frame (the output `omega_d`).
    pub omega_f: Vector3<T>,
    /// The last usable setpoint, used in place of a bad one.
    pub q_sp: UnitQuaternion<T>,
}

impl<T: Real> ReferenceFilterState<T> {
    /// At rest at `q`, with `q` as the setpoint.
    pub fn at_rest(q: UnitQuaternion<T>) -> Self {
        Self {
            q_f: q,
            omega_f: Vector3::zeros(),
            q_sp: q,
        }
    }

    /// The same state with NaN or zero quaternions replaced (`q_f` by the identity, `q_sp` by
    /// `q_f`) and a non-finite rate by zero; unit quaternions renormalized.
    #[must_use]
    pub fn sanitized(self) -> Self {
        let q_f = renormalize(&self.q_f).unwrap_or_else(UnitQuaternion::identity);
        Self {
            q_f,
            omega_f: if all_finite(&self.omega_f) {
                self.omega_f
            } else {
                Vector3::zeros()
            },
            q_sp: renormalize(&self.q_sp).unwrap_or(q_f),
        }
    }
}

impl<T: Real> Default for ReferenceFilterState<T> {
    /// At rest at the identity.
    fn default() -> Self {
        Self::at_rest(UnitQuaternion::identity())
    }
}

/// `e_m = 1/2 (K_R R(q_e) - R(q_e)^T K_R)` (2.36): skew for a symmetric `K_R`.
#[inline]
pub fn error_matrix<T: Real>(k_r: &Matrix3<T>, q_e: &UnitQuaternion<T>) -> Matrix3<T> {
    let r = rotation_matrix(q_e.quaternion());
    (k_r * r - r.transpose() * k_r) * lit::<T>(0.5)
}

/// `e_v = vee(e_m)` (2.37), dimensionless; `sin(angle) axis` of `q_e` for `K_R = I`.
#[inline]
pub fn error_vector<T: Real>(k_r: &Matrix3<T>, q_e: &UnitQuaternion<T>) -> Vector3<T> {
    vee(&error_matrix(k_r, q_e))
}

/// The filter's flow (2.38): `omega_f_dot = -w_n^2 e_v - 2 xi w_n omega_f` [rad/s^2] for the
/// state `(q_f, omega_f)` and the setpoint `q_sp`.
pub fn filter_acceleration<T: Real>(
    config: &ReferenceFilterConfig<T>,
    q_sp: &UnitQuaternion<T>,
    q_f: &UnitQuaternion<T>,
    omega_f: &Vector3<T>,
) -> Vector3<T> {
    let w = config.natural_frequency;
    let e_v = error_vector(&config.k_r, &error_quaternion(q_sp, q_f));
    -(e_v * (w * w)) - omega_f * (lit::<T>(2.0) * config.damping * w)
}

/// Per-step constants of [`FilterDiscretization::ExponentialMap`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct ExactStep<T: Real> {
    /// Eigenvectors of `G` (columns).
    basis: Matrix3<T>,
    /// `Lambda^-1 V^T`: maps `e_v` to the eigen-coordinates of `theta = G^-1 e_v`.
    to_theta: Matrix3<T>,
    /// Per eigen-axis 2x2 transition matrix `[[p11, p12], [p21, p22]]` of
    /// `(theta, theta_dot)` over one period.
    phi: [[T; 4]; 3],
}

impl<T: Real> ExactStep<T> {
    fn new(config: &ReferenceFilterConfig<T>, dt: T) -> Result<Self, ConfigError> {
        let k = &config.k_r;
        let g = (Matrix3::identity() * k.trace() - k) * lit::<T>(0.5);
        let bad = |value: T| ConfigError {
            field: "reference.k_r",
            axis: None,
            value: to_f64(value),
            problem: ConfigProblem::NotSymmetricPositiveDefinite,
        };
        let eig =
            SymmetricEigen::try_new(g, T::default_epsilon(), 1000).ok_or_else(|| bad(k.trace()))?;
        let mut to_theta = eig.eigenvectors.transpose();
        let w = config.natural_frequency;
        let a = config.damping * w;
        let mut phi = [[T::zero(); 4]; 3];
        for (i, phi_i) in phi.iter_mut().enumerate() {
            let g_i = eig.eigenvalues[i];
            if g_i <= T::zero() || !g_i.is_finite() {
                return Err(bad(g_i));
            }
            let mut row = to_theta.row_mut(i);
            row /= g_i;
            *phi_i = transition(a, w * w * g_i, dt);
        }
        Ok(Self {
            basis: eig.eigenvectors,
            to_theta,
            phi,
        })
    }
}

/// The transition matrix over `dt` of `x'' + 2 a x' + k x = 0` acting on `(x, x')`, row-major
/// `[p11, p12, p21, p22]`, for `a >= 0`, `k > 0`, in all three damping cases.
///
/// With `d = a^2 - k`, `c = e^{-a dt} C`, `s = e^{-a dt} S`, where `(C, S) = (cos(b dt),
/// sin(b dt)/b)` for `d = -b^2 < 0`, `(1, dt)` for `d = 0` and `(cosh(b dt), sinh(b dt)/b)`
/// for `d = b^2 > 0`: `[[c + a s, s], [-k s, c - a s]]`. Near `d dt^2 = 0` the series of `C`
/// and `S / dt` in `z = d dt^2` is used, so the three cases join continuously.
fn transition<T: Real>(a: T, k: T, dt: T) -> [T; 4] {
    let d = a * a - k;
    let z = d * dt * dt;
    let decay = (-a * dt).exp();
    let (c, s) = if z.abs() < lit(1e-4) {
        let c = T::one() + z / lit(2.0) + z * z / lit(24.0) + z * z * z / lit(720.0);
        let s = T::one() + z / lit(6.0) + z * z / lit(120.0) + z * z * z / lit(5040.0);
        (decay * c, decay * s * dt)
    } else if z < T::zero() {
        let b = (-d).sqrt();
        let (sin, cos) = (b * dt).sin_cos();
        (decay * cos, decay * sin / b)
    } else {
        // Over-damped: e^{-a dt} cosh and sinh written without overflow.
        let b = d.sqrt();
        let slow = ((b - a) * dt).exp();
        let fast = (-(b + a) * dt).exp();
        let half: T = lit(0.5);
        ((slow + fast) * half, (slow - fast) * half / b)
    };
    [c + a * s, s, -k * s, c - a * s]
}

/// The reference filter (2.35)-(2.38); see the module docs.
#[derive(Debug, Clone)]
pub struct ReferenceFilter<T: Real> {
    config: ReferenceFilterConfig<T>,
    period: SamplePeriod<T>,
    exact: ExactStep<T>,
    state: ReferenceFilterState<T>,
    fault: InputFault,
}

impl<T: Real> ReferenceFilter<T> {
    /// Build from a validated config, stepped every `period`; starts at rest at the identity.
    pub fn new(
        config: ReferenceFilterConfig<T>,
        period: SamplePeriod<T>,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            exact: ExactStep::new(&config, period.dt())?,
            config,
            period,
            state: ReferenceFilterState::default(),
            fault: InputFault::default(),
        })
    }

    /// The config.
    pub fn config(&self) -> &ReferenceFilterConfig<T> {
        &self.config
    }

    /// The sample period.
    pub fn period(&self) -> SamplePeriod<T> {
        self.period
    }

    /// Retune in flight: validate `config` and keep the state.
    pub fn set_config(&mut self, config: ReferenceFilterConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        self.exact = ExactStep::new(&config, self.period.dt())?;
        self.config = config;
        Ok(())
    }

    /// The internal state.
    pub fn state(&self) -> ReferenceFilterState<T> {
        self.state
    }

    /// Replace the internal state, [sanitized](ReferenceFilterState::sanitized) so the filter
    /// cannot be made to emit NaN.
    pub fn reset(&mut self, state: ReferenceFilterState<T>) {
        self.state = state.sanitized();
        self.fault = InputFault::default();
    }

    /// Restart at rest at `q` (also taken as the setpoint until the next call); a NaN or zero
    /// `q` restarts at the identity.
    pub fn reset_to(&mut self, q: UnitQuaternion<T>) {
        self.reset(ReferenceFilterState::at_rest(q));
    }

    /// Input problems of the last [`step`](Self::step): `setpoint` when its `q_sp` was
    /// unusable and the previous one was used.
    pub fn fault(&self) -> InputFault {
        self.fault
    }

    /// The sample the filter would output now for the setpoint `q_sp`, without advancing.
    fn sample(&self) -> ReferenceSample<T> {
        let s = &self.state;
        let omega_dot = filter_acceleration(&self.config, &s.q_sp, &s.q_f, &s.omega_f);
        if all_finite(&omega_dot) {
            ReferenceSample::new(s.q_f, s.omega_f, omega_dot)
        } else {
            ReferenceSample::new(s.q_f, s.omega_f, Vector3::zeros())
        }
    }

    /// Advance one period with `q_sp` held over it, and return the sample at the **start**
    /// of the period (see the module docs): `q_d`, `omega_d` before the update, `omega_d_dot`
    /// from (2.38) at that state with this `q_sp`.
    pub fn step(&mut self, q_sp: &UnitQuaternion<T>) -> ReferenceSample<T> {
        self.fault = match renormalize(q_sp) {
            Some(q) => {
                self.state.q_sp = q;
                InputFault::default()
            }
            None => InputFault {
                setpoint: true,
                ..InputFault::default()
            },
        };
        let out = self.sample();
        let dt = self.period.dt();
        let q_f = self.state.q_f;
        let next = match self.config.discretization {
            FilterDiscretization::ForwardEuler => {
                let dq = q_f.quaternion() * Quaternion::from_imag(out.omega_d) * (dt * lit(0.5));
                safe_normalize(&(q_f.quaternion() + dq))
                    .map(|q| (q, out.omega_d + out.omega_d_dot * dt))
            }
            FilterDiscretization::ExponentialMap => {
                let ex = &self.exact;
                let e_v = error_vector(&self.config.k_r, &error_quaternion(&self.state.q_sp, &q_f));
                let theta0 = ex.to_theta * e_v;
                let rate0 = ex.basis.transpose() * out.omega_d;
                let mut d_theta = Vector3::zeros();
                let mut rate1 = Vector3::zeros();
                for i in 0..3 {
                    let [p11, p12, p21, p22] = ex.phi[i];
                    d_theta[i] = p11 * theta0[i] + p12 * rate0[i] - theta0[i];
                    rate1[i] = p21 * theta0[i] + p22 * rate0[i];
                }
                let mean_rate = ex.basis * d_theta / dt;
                Some((exp_map_step(&q_f, &mean_rate, dt), ex.basis * rate1))
            }
        };
        if let Some((q, omega)) = next
            && all_finite(&omega)
            && q.coords.iter().all(|c| c.is_finite())
        {
            self.state.q_f = q;
            self.state.omega_f = omega;
        }
        out
    }
}
