//! Attitude references: what the controllers of an attitude plant are asked to follow, a pure
//! function of time.

use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use hybrid_core::quat::exp_map_step;
use hybrid_core::reference::ReferenceSample;

/// A desired attitude motion `(q_d(t), omega_d(t), omega_d_dot(t))`, `omega_d` in the desired
/// frame [rad/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AttitudeReference {
    /// A constant attitude, with an optional yaw-rate feed-forward for the cascades
    /// [rad/s] (PX4 `yawspeed`, about NED down; it does not move `q_d`).
    Hold {
        /// The attitude to hold.
        q_d: UnitQuaternion<f64>,
    },
    /// `omega_d(t) = a sin(f t)` with a constant direction, starting from `q_d(0)`; the
    /// attitude is the exact integral `q_d(0) (x) exp(a_hat theta(t) / 2)`,
    /// `theta(t) = |a| (1 - cos(f t)) / f` (thesis 3.2.1, 3.2.2).
    SinusoidalRate {
        /// `q_d(0)`.
        q0: UnitQuaternion<f64>,
        /// Amplitude vector `a` [rad/s], desired frame.
        amplitude: Vector3<f64>,
        /// Angular frequency `f` [rad/s], > 0.
        frequency: f64,
    },
}

impl AttitudeReference {
    /// The reference at time `t` \[s\].
    pub fn sample(&self, t: f64) -> ReferenceSample<f64> {
        match self {
            Self::Hold { q_d } => ReferenceSample {
                q_d: *q_d,
                omega_d: Vector3::zeros(),
                omega_d_dot: Vector3::zeros(),
            },
            Self::SinusoidalRate {
                q0,
                amplitude,
                frequency,
            } => {
                let (s, c) = (frequency * t).sin_cos();
                // exp_map_step with rate a and "time" (1 - cos f t) / f is the exact rotation
                // by theta about a_hat.
                let q_d = exp_map_step(q0, amplitude, (1.0 - c) / frequency);
                ReferenceSample {
                    q_d,
                    omega_d: amplitude * s,
                    omega_d_dot: amplitude * (frequency * c),
                }
            }
        }
    }
}
