//! The continuous linear plants (see the module docs) and their exact zero-order-hold
//! discretization over one plant step.

use crate::model::plant::Plant;
use hybrid_core::nalgebra::{DMatrix, Matrix3, Vector3};

/// Continuous linear plant `x_dot = A x + B u` in the state order `[theta, omega?, act?]`
/// (three each), and its input delay in rate-loop samples.
pub(super) struct ContinuousPlant {
    pub(super) a: DMatrix<f64>,
    pub(super) b: DMatrix<f64>,
    pub(super) has_omega: bool,
    pub(super) has_act: bool,
    pub(super) input_delay: usize,
}

pub(super) fn continuous_plant(plant: &Plant) -> ContinuousPlant {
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
pub(super) fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn zoh_of_an_integrator_is_exact() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (ad, bd) = zoh(&a, &b, 0.1);
        assert!((ad[(0, 1)] - 0.1).abs() < 1e-15);
        assert!((bd[(0, 0)] - 0.005).abs() < 1e-15);
        assert!((bd[(1, 0)] - 0.1).abs() < 1e-15);
    }
}
