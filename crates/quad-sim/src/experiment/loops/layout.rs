//! The state layout of the linear model: the plant's states, the held command and its input
//! delay line, the attitude sensor's delay line, the held attitude sample and the law's own.

use super::law::Law;
use super::plant::ContinuousPlant;
use super::{LoopError, MAX_LOOP_STATES};

pub(super) type Ix3 = [usize; 3];

/// The state layout of the linear model: every entry the index of a scalar state.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Layout {
    pub(super) n: usize,
    pub(super) theta: Ix3,
    pub(super) omega: Option<Ix3>,
    pub(super) act: Option<Ix3>,
    /// Held command applied to the plant.
    pub(super) u_app: Ix3,
    /// Input delay registers, newest first.
    pub(super) u_delay: Vec<Ix3>,
    /// Attitude-sensor delay registers (plant steps), newest first.
    pub(super) th_delay: Vec<Ix3>,
    /// Held attitude sample.
    pub(super) theta_s: Ix3,
    /// Cascade: held rate setpoint.
    pub(super) rate_sp: Option<Ix3>,
    /// Cascade: rate integrator (axes with `I > 0`).
    pub(super) integ: [Option<usize>; 3],
    /// Angular-acceleration estimate and the last gyro sample (cascade axes with `D > 0`).
    pub(super) alpha: [Option<(usize, usize)>; 3],
    /// Torque laws: integral of `eps`.
    pub(super) i_e: Option<Ix3>,
    /// Which axis each state belongs to.
    pub(super) axis_of: Vec<usize>,
}

struct Alloc {
    axis_of: Vec<usize>,
}

impl Alloc {
    fn one(&mut self, axis: usize) -> usize {
        self.axis_of.push(axis);
        self.axis_of.len() - 1
    }
    fn three(&mut self) -> Ix3 {
        [self.one(0), self.one(1), self.one(2)]
    }
}

impl Layout {
    /// Every state of the model, allocated in this order: the plant's (`theta`, `omega`,
    /// the actuator's), the applied command and its delay line, the attitude sensor's delay
    /// line (`attitude_delay` steps), the held attitude sample, then the law's own; at most
    /// [`MAX_LOOP_STATES`].
    pub(super) fn new(
        cp: &ContinuousPlant,
        attitude_delay: usize,
        law: &Law,
    ) -> Result<Self, LoopError> {
        let mut al = Alloc {
            axis_of: Vec::new(),
        };
        let theta = al.three();
        let omega = cp.has_omega.then(|| al.three());
        let act = cp.has_act.then(|| al.three());
        let u_app = al.three();
        let u_delay = (0..cp.input_delay).map(|_| al.three()).collect();
        let th_delay = (0..attitude_delay).map(|_| al.three()).collect();
        let theta_s = al.three();
        let (rate_sp, integ, alpha, i_e) = match law {
            Law::Cascade(c) => {
                let rate_sp = Some(al.three());
                let integ = [0, 1, 2].map(|a| (c.i[a] > 0.0).then(|| al.one(a)));
                let alpha = [0, 1, 2].map(|a| (c.d[a] > 0.0).then(|| (al.one(a), al.one(a))));
                (rate_sp, integ, alpha, None)
            }
            Law::AttitudeOnly { .. } => (None, [None; 3], [None; 3], None),
            Law::Torque(t) => (None, [None; 3], [None; 3], t.k_i.map(|_| al.three())),
        };
        if al.axis_of.len() > MAX_LOOP_STATES {
            return Err(LoopError::TooLarge {
                states: al.axis_of.len(),
                max: MAX_LOOP_STATES,
            });
        }
        Ok(Self {
            n: al.axis_of.len(),
            theta,
            omega,
            act,
            u_app,
            u_delay,
            th_delay,
            theta_s,
            rate_sp,
            integ,
            alpha,
            i_e,
            axis_of: al.axis_of,
        })
    }

    /// The plant's states in the order of the plant's matrices: `theta`, `omega`, actuator.
    pub(super) fn plant_states(&self) -> Vec<usize> {
        let mut plant_ix: Vec<usize> = self.theta.to_vec();
        if let Some(o) = self.omega {
            plant_ix.extend(o);
        }
        if let Some(a) = self.act {
            plant_ix.extend(a);
        }
        plant_ix
    }
}
