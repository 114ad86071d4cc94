//! Rigid-body attitude dynamics (1.18)-(1.19) and the one RK4 integrator every attitude plant
//! uses (the full quadrotor included).

use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::safe_normalize;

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

/// Classical RK4 over `dt` \[s\] of `(q, omega, x)`: `q_dot = 1/2 q (x) [0, omega]` and
/// `(omega_dot, x_dot) = f(q, omega, x)`, `x` any extra 3-vector state (actuators). `f`
/// sees each stage's quaternion normalized; the result's `q` is renormalized (kept on the
/// unit sphere), or the start `q` if the step produced a NaN.
#[inline]
pub fn rk4_attitude(
    q: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    x: &Vector3<f64>,
    dt: f64,
    f: impl Fn(&UnitQuaternion<f64>, &Vector3<f64>, &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>),
) -> (UnitQuaternion<f64>, Vector3<f64>, Vector3<f64>) {
    let stage = |q: &Quaternion<f64>, w: &Vector3<f64>, x: &Vector3<f64>| {
        let qu = safe_normalize(q).unwrap_or(UnitQuaternion::identity());
        let (dw, dx) = f(&qu, w, x);
        (quaternion_rate(q, w), dw, dx)
    };
    let h = dt / 2.0;
    let q0 = *q.quaternion();
    let (k1q, k1w, k1x) = stage(&q0, omega, x);
    let (k2q, k2w, k2x) = stage(&(q0 + k1q * h), &(omega + k1w * h), &(x + k1x * h));
    let (k3q, k3w, k3x) = stage(&(q0 + k2q * h), &(omega + k2w * h), &(x + k2x * h));
    let (k4q, k4w, k4x) = stage(&(q0 + k3q * dt), &(omega + k3w * dt), &(x + k3x * dt));
    let s = dt / 6.0;
    let q1 = q0 + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * s;
    let w1 = omega + (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * s;
    let x1 = x + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * s;
    (safe_normalize(&q1).unwrap_or(*q), w1, x1)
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
    let (q, w, _) = rk4_attitude(q, omega_b, &Vector3::zeros(), dt, |q, w, _| {
        (
            angular_acceleration(j, j_inv, w, &torque(q, w)),
            Vector3::zeros(),
        )
    });
    (q, w)
}
