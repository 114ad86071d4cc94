//! Rigid-body attitude dynamics (1.18)-(1.19) and the one RK4 integrator every attitude plant
//! uses (the full quadrotor included).

use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::safe_normalize;
use std::ops::{Add, Mul};

/// `omega_dot = J^-1 ((J omega) x omega + tau)` (1.19) [rad/s^2], body frame; `j_inv` is
/// `J^-1`.
#[inline]
pub fn angular_acceleration(
    j: &Matrix3<f64>,
    j_inv: &Matrix3<f64>,
    omega_b: &Vector3<f64>,
    torque_b: &Vector3<f64>,
) -> Vector3<f64> {
    j_inv * ((j * omega_b).cross(omega_b) + torque_b)
}

/// `q_dot = 1/2 q (x) [0, omega]` (1.18).
#[inline]
pub fn quaternion_rate(q: &Quaternion<f64>, omega_b: &Vector3<f64>) -> Quaternion<f64> {
    q * Quaternion::from_parts(0.0, *omega_b) * 0.5
}

/// Classical RK4 over `dt` \[s\] of `x_dot = f(x)` for any state with `+` and `* f64` (a
/// struct of quaternion and vectors): the one integrator of every plant.
#[inline]
pub fn rk4<S>(x: &S, dt: f64, f: impl Fn(&S) -> S) -> S
where
    S: Copy + Add<Output = S> + Mul<f64, Output = S>,
{
    let h = dt / 2.0;
    let k1 = f(x);
    let k2 = f(&(*x + k1 * h));
    let k3 = f(&(*x + k2 * h));
    let k4 = f(&(*x + k3 * dt));
    *x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
}

/// The state of an attitude plant: quaternion (as integrated, not yet normalized), body
/// rate, and one more 3-vector (actuator states).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeState {
    /// `q = [w, x, y, z]`.
    pub q: Quaternion<f64>,
    /// Body rate \[rad/s\].
    pub omega: Vector3<f64>,
    /// Extra state.
    pub x: Vector3<f64>,
}

impl Add for AttitudeState {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            q: self.q + o.q,
            omega: self.omega + o.omega,
            x: self.x + o.x,
        }
    }
}

impl Mul<f64> for AttitudeState {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        Self {
            q: self.q * k,
            omega: self.omega * k,
            x: self.x * k,
        }
    }
}

/// RK4 over `dt` \[s\] of `(q, omega, x)`: `q_dot = 1/2 q (x) [0, omega]` and
/// `(omega_dot, x_dot) = f(q, omega, x)`, `x` any extra 3-vector state (actuators), via
/// [`rk4`]. `f` sees each stage's quaternion as the stage computed it (not normalized: a law
/// that needs a rotation normalizes it, the others pay nothing); the result's `q` is
/// renormalized (kept on the unit sphere), or the start `q` if the step produced a NaN.
#[inline]
pub fn rk4_attitude(
    q: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    x: &Vector3<f64>,
    dt: f64,
    f: impl Fn(&Quaternion<f64>, &Vector3<f64>, &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>),
) -> (UnitQuaternion<f64>, Vector3<f64>, Vector3<f64>) {
    let start = AttitudeState {
        q: *q.quaternion(),
        omega: *omega,
        x: *x,
    };
    let next = rk4(&start, dt, |s| {
        let (dw, dx) = f(&s.q, &s.omega, &s.x);
        AttitudeState {
            q: quaternion_rate(&s.q, &s.omega),
            omega: dw,
            x: dx,
        }
    });
    (safe_normalize(&next.q).unwrap_or(*q), next.omega, next.x)
}

/// One RK4 step of a rigid body with the torque a function of the state, evaluated at every
/// stage (a continuous-time law, as in the Lyapunov tests).
pub fn rk4_step(
    j: &Matrix3<f64>,
    j_inv: &Matrix3<f64>,
    q: &UnitQuaternion<f64>,
    omega_b: &Vector3<f64>,
    dt: f64,
    torque: impl Fn(&UnitQuaternion<f64>, &Vector3<f64>) -> Vector3<f64>,
) -> (UnitQuaternion<f64>, Vector3<f64>) {
    let (q, w, _) = rk4_attitude(q, omega_b, &Vector3::zeros(), dt, |qs, w, _| {
        let q = safe_normalize(qs).unwrap_or(UnitQuaternion::identity());
        (
            angular_acceleration(j, j_inv, w, &torque(&q, w)),
            Vector3::zeros(),
        )
    });
    (q, w)
}
