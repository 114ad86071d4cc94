//! The linearized sampled-data loop: one engine step of the model (in the engine's order),
//! its matrices, and their lifting over a period.

use super::LoopError;
use super::law::{Law, RateTick};
use super::layout::Layout;
use super::plant::{continuous_plant, zoh};
use crate::model::plant::Plant;
use crate::scenario::Scenario;
use hybrid_core::nalgebra::{DMatrix, DVector, Vector3};
use std::f64::consts::PI;

/// Where the loop is broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Break {
    /// Nothing: the closed loop.
    None,
    /// At this axis' gyro sample, every attitude sample frozen.
    Rate(usize),
    /// At this axis' attitude sample.
    Attitude(usize),
}

/// The linearized sampled-data loop of one controller on the scenario's plant.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Model {
    pub(super) layout: Layout,
    pub(super) law: Law,
    /// Plant states in the order of `ad`/`bd`.
    plant_ix: Vec<usize>,
    /// Exact ZOH discretization over one plant step.
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
    pub(super) dt: f64,
    pub(super) rate_div: u64,
    pub(super) att_div: u64,
    /// `1 - exp(-2 pi f_c T_rate)` of the angular-acceleration filter.
    alpha_gain: f64,
}

impl Model {
    pub(super) fn new(scenario: &Scenario, index: usize) -> Result<Self, LoopError> {
        let setup = scenario
            .controllers
            .get(index)
            .ok_or(LoopError::NoController(index))?;
        let plant = &scenario.plant;
        let timing = &scenario.timing;
        let law = Law::of(setup, plant)?;
        let mut cp = continuous_plant(&scenario.actual_plant);
        // [disturbances.actuator]: the moment channels' gains on the plant's input, the added
        // delay as more samples of the input delay line (the mismatch is in actual_plant)
        let act = &scenario.disturbances.actuator;
        // the quadrotor's motor constant is a motor efficiency, not in its parameters
        let motors = match scenario.actual_plant {
            Plant::Quadrotor(_) => scenario.disturbances.mismatch.motor_constant,
            _ => 1.0,
        };
        for c in 0..3 {
            let mut col = cp.b.column_mut(c);
            col *= act.moment_gain[c] * motors;
        }
        let divider = timing.rate_divider as usize;
        if !act.delay_steps.is_multiple_of(divider) {
            return Err(LoopError::ActuatorDelay {
                steps: act.delay_steps,
                divider: timing.rate_divider,
            });
        }
        cp.input_delay += act.delay_steps / divider;
        let layout = Layout::new(&cp, scenario.sensors.attitude_delay_steps, &law)?;
        let dt = timing.dt();
        let (ad, bd) = zoh(&cp.a, &cp.b, dt);
        let rate_dt = timing.rate_dt();
        let fc = scenario.sensors.alpha_cutoff_hz;
        let alpha_gain = if fc > 0.0 {
            1.0 - (-2.0 * PI * fc * rate_dt).exp()
        } else {
            1.0
        };
        Ok(Self {
            plant_ix: layout.plant_states(),
            layout,
            law,
            ad,
            bd,
            dt,
            rate_div: u64::from(timing.rate_divider),
            att_div: u64::from(timing.attitude_divider),
            alpha_gain,
        })
    }

    pub(super) fn rate_dt(&self) -> f64 {
        self.dt * self.rate_div as f64
    }

    /// One plant step `k` of the engine, linear in `(x, w)`: the next state and the output
    /// `y` of the break (0 without one). `w` is injected at the break.
    fn step(&self, x0: &DVector<f64>, k: u64, brk: Break, w: f64) -> (DVector<f64>, f64) {
        let mut x = x0.clone();
        let mut y = 0.0;
        // 1. the attitude sensor's delay line: the truth of `delay` steps ago
        let delayed = self.delayed_attitude(x0);
        // 2. attitude tick: sample and hold
        if k.is_multiple_of(self.att_div)
            && let Some(v) = self.sample_attitude(&mut x, &delayed, brk, w)
        {
            y = v;
        }
        // 3. rate tick: gyro, angular acceleration, controller, held and delayed command
        if k.is_multiple_of(self.rate_div)
            && let Some(v) = self.rate_tick(x0, &mut x, k, brk, w)
        {
            y = v;
        }
        // 4. the plant step with the held command
        self.plant_step(x0, &mut x);
        // 5. the delay line shifts (the truth of this step enters)
        self.shift_attitude_delay(x0, &mut x);
        (x, y)
    }

    /// The attitude the sensor hands over: the truth of `attitude_delay_steps` ago.
    fn delayed_attitude(&self, x0: &DVector<f64>) -> Vector3<f64> {
        let l = &self.layout;
        match l.th_delay.last() {
            Some(r) => Vector3::from_fn(|a, _| x0[r[a]]),
            None => Vector3::from_fn(|a, _| x0[l.theta[a]]),
        }
    }

    /// The held sample takes the delayed attitude (`w` on a broken attitude axis, frozen
    /// when the rate loop is broken); the break's output, if it is an attitude break.
    fn sample_attitude(
        &self,
        x: &mut DVector<f64>,
        delayed: &Vector3<f64>,
        brk: Break,
        w: f64,
    ) -> Option<f64> {
        let l = &self.layout;
        let mut y = None;
        for a in 0..3 {
            match brk {
                Break::Rate(_) => {}
                Break::Attitude(b) if b == a => {
                    y = Some(delayed[a]);
                    x[l.theta_s[a]] = w;
                }
                _ => x[l.theta_s[a]] = delayed[a],
            }
        }
        y
    }

    /// A rate tick: the gyro, the angular-acceleration estimate, the law, the command into
    /// the input delay line; the break's output, if it is a rate break.
    fn rate_tick(
        &self,
        x0: &DVector<f64>,
        x: &mut DVector<f64>,
        k: u64,
        brk: Break,
        w: f64,
    ) -> Option<f64> {
        let l = &self.layout;
        let truth = |a: usize| match l.omega {
            Some(o) => x0[o[a]],
            // kinematic: the body turns at the applied rate command
            None => x0[l.u_app[a]],
        };
        let mut y = None;
        let gyro = Vector3::from_fn(|a, _| match brk {
            Break::Rate(b) if b == a => {
                y = Some(truth(a));
                w
            }
            _ => truth(a),
        });
        let rdt = self.rate_dt();
        let tick = RateTick {
            n: k / self.rate_div,
            rdt,
            gyro,
            theta_s: Vector3::from_fn(|a, _| x[l.theta_s[a]]),
            alpha: self.angular_acceleration(x0, x, &gyro, rdt),
            rate_break: matches!(brk, Break::Rate(_)),
        };
        let command = match &self.law {
            Law::Cascade(c) => Some(c.command(l, x0, x, &tick)),
            Law::AttitudeOnly { kp } => k
                .is_multiple_of(self.att_div)
                .then(|| -kp.component_mul(&tick.theta_s)),
            Law::Torque(t) => Some(t.command(l, x0, x, &tick)),
        };
        if let Some(u) = command {
            self.hold_command(x0, x, &u);
        }
        y
    }

    /// The sensors' angular-acceleration estimate: the filtered difference of gyro samples
    /// (axes with a D gain; 0 on the others).
    fn angular_acceleration(
        &self,
        x0: &DVector<f64>,
        x: &mut DVector<f64>,
        gyro: &Vector3<f64>,
        rdt: f64,
    ) -> Vector3<f64> {
        let mut alpha = Vector3::zeros();
        for a in 0..3 {
            if let Some((ia, il)) = self.layout.alpha[a] {
                let raw = (gyro[a] - x0[il]) / rdt;
                x[ia] = x0[ia] + (raw - x0[ia]) * self.alpha_gain;
                x[il] = gyro[a];
                alpha[a] = x[ia];
            }
        }
        alpha
    }

    /// The command `u` enters the input delay line; the applied command is the oldest one
    /// in it (`u` itself without a delay).
    fn hold_command(&self, x0: &DVector<f64>, x: &mut DVector<f64>, u: &Vector3<f64>) {
        let l = &self.layout;
        let applied = match l.u_delay.last() {
            Some(r) => Vector3::from_fn(|a, _| x0[r[a]]),
            None => *u,
        };
        for j in (1..l.u_delay.len()).rev() {
            for a in 0..3 {
                x[l.u_delay[j][a]] = x0[l.u_delay[j - 1][a]];
            }
        }
        if let Some(r) = l.u_delay.first() {
            for a in 0..3 {
                x[r[a]] = u[a];
            }
        }
        for a in 0..3 {
            x[l.u_app[a]] = applied[a];
        }
    }

    /// The plant advances one step (exact ZOH) with the held command.
    fn plant_step(&self, x0: &DVector<f64>, x: &mut DVector<f64>) {
        let l = &self.layout;
        let u_app = DVector::from_fn(3, |a, _| x[l.u_app[a]]);
        let p = DVector::from_fn(self.plant_ix.len(), |r, _| x0[self.plant_ix[r]]);
        let p_next = &self.ad * p + &self.bd * u_app;
        for (r, &ix) in self.plant_ix.iter().enumerate() {
            x[ix] = p_next[r];
        }
    }

    /// The attitude sensor's delay line shifts; the truth of this step enters it.
    fn shift_attitude_delay(&self, x0: &DVector<f64>, x: &mut DVector<f64>) {
        let l = &self.layout;
        for j in (1..l.th_delay.len()).rev() {
            for a in 0..3 {
                x[l.th_delay[j][a]] = x0[l.th_delay[j - 1][a]];
            }
        }
        if let Some(r) = l.th_delay.first() {
            for a in 0..3 {
                x[r[a]] = x0[l.theta[a]];
            }
        }
    }

    /// The matrices of one step: `x' = A x + B w`, `y = C x + D w`.
    pub(super) fn step_matrices(
        &self,
        k: u64,
        brk: Break,
    ) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let n = self.layout.n;
        let mut a = DMatrix::zeros(n, n);
        let mut c = DVector::zeros(n);
        for j in 0..n {
            let mut e = DVector::zeros(n);
            e[j] = 1.0;
            let (col, y) = self.step(&e, k, brk, 0.0);
            a.set_column(j, &col);
            c[j] = y;
        }
        let (b, _) = self.step(&DVector::zeros(n), k, brk, 1.0);
        (a, b, c)
    }

    /// Lifted over `steps` plant steps from tick 0 (the break acts at tick 0 only):
    /// `x_(j+1) = Phi x_j + Gamma w_j`, `y_j = C x_j`.
    pub(super) fn lifted(
        &self,
        steps: u64,
        brk: Break,
    ) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let (mut phi, mut gamma, c) = self.step_matrices(0, brk);
        for k in 1..steps {
            let (a, _, _) = self.step_matrices(k, Break::None);
            phi = &a * phi;
            gamma = &a * gamma;
        }
        (phi, gamma, c)
    }

    pub(super) fn initial_state(&self, theta0: &Vector3<f64>) -> DVector<f64> {
        let l = &self.layout;
        let mut x = DVector::zeros(l.n);
        for a in 0..3 {
            x[l.theta[a]] = theta0[a];
            // the engine's delay line starts full of the initial truth
            for r in &l.th_delay {
                x[r[a]] = theta0[a];
            }
        }
        x
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::super::poles::eigenvalues;
    use super::super::tests::{RIGID_P, scenario};
    use super::*;

    #[test]
    fn closing_the_broken_attitude_loop_gives_the_closed_loop_poles() {
        let s = scenario(RIGID_P);
        let model = Model::new(&s, 0).unwrap();
        let (phi, gamma, c) = model.lifted(model.att_div, Break::Attitude(1));
        let closed = &phi + &gamma * c.transpose();
        let (cl, _, _) = model.lifted(model.att_div, Break::None);
        let mut a: Vec<f64> = eigenvalues(&closed).iter().map(|z| z.norm()).collect();
        let mut b: Vec<f64> = eigenvalues(&cl).iter().map(|z| z.norm()).collect();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9, "{a:?} vs {b:?}");
        }
    }
}
