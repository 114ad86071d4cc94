//! The controllers linearized about the setpoint (the table of the module docs): a
//! controller's law on the plant, and its command at a rate tick.

use super::LoopError;
use super::layout::Layout;
use crate::control::registry::{ControllerConfig, ControllerSetup};
use crate::model::plant::{Command, Plant};
use crate::sim::engine::adapt;
use hybrid_core::nalgebra::{DVector, Matrix3, Vector3};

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

/// Linear controller of the model (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Law {
    /// Attitude P -> rate PID.
    Cascade(CascadeLaw),
    /// The attitude law alone, a rate command on attitude ticks (kinematic plant).
    AttitudeOnly { kp: Vector3<f64> },
    /// `u = S (-(K_eps eps + K_omega omega + K_i I_e))`, `I_e <- I_e + T eps`.
    Torque(TorqueLaw),
}

/// Attitude P -> rate PID, per axis.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct CascadeLaw {
    kp: Vector3<f64>,
    p: Vector3<f64>,
    pub(super) i: Vector3<f64>,
    pub(super) d: Vector3<f64>,
    ff: Vector3<f64>,
    /// Attitude law every this many rate ticks.
    divider: u64,
}

/// `u = S (-(K_eps eps + K_omega omega + K_i I_e))`, `I_e <- I_e + T eps`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TorqueLaw {
    k_eps: Matrix3<f64>,
    k_omega: Matrix3<f64>,
    pub(super) k_i: Option<Matrix3<f64>>,
    /// The engine's map from the law's output to the plant input.
    scale: Matrix3<f64>,
}

impl Law {
    /// The linearized law of `setup` on `plant` (on the kinematic plant, cascades only).
    pub(super) fn of(setup: &ControllerSetup, plant: &Plant) -> Result<Self, LoopError> {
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

/// What the controller sees at a rate tick.
pub(super) struct RateTick {
    /// The rate tick's index.
    pub(super) n: u64,
    /// The rate-loop period \[s\].
    pub(super) rdt: f64,
    /// The gyro sample (the injected signal on a broken rate axis).
    pub(super) gyro: Vector3<f64>,
    /// The held attitude sample.
    pub(super) theta_s: Vector3<f64>,
    /// The angular-acceleration estimate.
    pub(super) alpha: Vector3<f64>,
    /// Whether the rate loop is broken (the attitude path frozen).
    pub(super) rate_break: bool,
}

impl CascadeLaw {
    /// On every `divider`-th rate tick (unless the rate loop is broken) the rate setpoint
    /// `-kp theta_s`, held; the rate PID's command, its integrator stepped.
    pub(super) fn command(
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
    pub(super) fn command(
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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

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
}
