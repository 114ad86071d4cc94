//! # quad-sim
//!
//! The simulator of hybrid-attitude. Today it holds only the continuous-time pieces the
//! controller tests need; the plants, sensors and noise, the sampled-data engine, the
//! recorder, the metrics and the scenario model arrive with the simulator issue.
//!
//! Conventions are those of [`hybrid_core`]: NED/FRD, `q = [w, x, y, z]` body -> NED, SI.

pub use hybrid_core;

pub mod rigid_body {
    //! Rigid-body attitude dynamics (1.18)-(1.19).

    use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
    use hybrid_core::quat::safe_normalize;

    /// `omega_dot = J^-1 ((J omega) x omega + tau)` (1.19) [rad/s^2], body frame; `j_inv` is
    /// `J^-1`.
    pub fn angular_acceleration(
        j: &Matrix3<f64>,
        j_inv: &Matrix3<f64>,
        omega_b: &Vector3<f64>,
        torque_b: &Vector3<f64>,
    ) -> Vector3<f64> {
        j_inv * ((j * omega_b).cross(omega_b) + torque_b)
    }

    /// `q_dot = 1/2 q (x) [0, omega]` (1.18).
    pub fn quaternion_rate(q: &Quaternion<f64>, omega_b: &Vector3<f64>) -> Quaternion<f64> {
        q * Quaternion::from_parts(0.0, *omega_b) * 0.5
    }

    /// One classical RK4 step of `(q, omega)` over `dt` \[s\] with the torque given as a
    /// function of the state (evaluated at every stage), then `q` renormalized.
    pub fn rk4_step(
        j: &Matrix3<f64>,
        j_inv: &Matrix3<f64>,
        q: &UnitQuaternion<f64>,
        omega_b: &Vector3<f64>,
        dt: f64,
        torque: impl Fn(&UnitQuaternion<f64>, &Vector3<f64>) -> Vector3<f64>,
    ) -> (UnitQuaternion<f64>, Vector3<f64>) {
        let f = |q: &Quaternion<f64>, w: &Vector3<f64>| {
            let qu = safe_normalize(q).unwrap_or_else(UnitQuaternion::identity);
            (
                quaternion_rate(q, w),
                angular_acceleration(j, j_inv, w, &torque(&qu, w)),
            )
        };
        let q0 = *q.quaternion();
        let (k1q, k1w) = f(&q0, omega_b);
        let (k2q, k2w) = f(&(q0 + k1q * (dt / 2.0)), &(omega_b + k1w * (dt / 2.0)));
        let (k3q, k3w) = f(&(q0 + k2q * (dt / 2.0)), &(omega_b + k2w * (dt / 2.0)));
        let (k4q, k4w) = f(&(q0 + k3q * dt), &(omega_b + k3w * dt));
        let q1 = q0 + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
        let w1 = omega_b + (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * (dt / 6.0);
        (safe_normalize(&q1).unwrap_or(*q), w1)
    }
}
