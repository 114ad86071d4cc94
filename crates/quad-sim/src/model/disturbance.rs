//! Disturbances and faults: what acts on the vehicle besides its controller, validated
//! ([`Disturbances`], from a scenario's `[disturbances]`), and their evaluation during one
//! run ([`DisturbanceRun`]: the state that varies, its own seeded random streams).
//!
//! | family | what | enters |
//! |---|---|---|
//! | wind | steady wind + Dryden turbulence ([`crate::model::turbulence`]) + 1-cosine gusts, NED | the quadrotor's drag, on the velocity relative to the air |
//! | force, torque | steps, impulses, sinusoids at given times (force NED, torque body FRD) | the plant's dynamics |
//! | actuator faults | one motor's efficiency from a time (0: stopped), each moment channel's gain, an added actuator delay | the plant's actuators |
//! | sensor faults | a gyro bias step, attitude dropouts (the last sample held), attitude outliers | the sensors |
//! | model mismatch | the plant's mass, inertia and motor constant scaled | the plant only: the controllers keep the nominal values (applied at validation) |
//!
//! Every disturbance is a function of time and of its own random streams (turbulence:
//! ChaCha8 stream [`TURBULENCE_STREAM`] of the run's seed, outliers
//! [`OUTLIER_STREAM`]), never of the state, so every controller of a scenario meets the
//! same wind, the same faults at the same times, and a scenario without disturbances runs
//! as before, bit for bit (the sensor noise keeps stream 0).

use crate::model::plant::Exogenous;
use crate::model::sensors::{SimRng, seeded_stream};
use crate::model::turbulence::{Dryden, DrydenParams};
use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

/// The ChaCha8 stream of a run's seed the turbulence is drawn from.
pub const TURBULENCE_STREAM: u64 = 3;
/// The ChaCha8 stream of a run's seed the attitude outliers are drawn from.
pub const OUTLIER_STREAM: u64 = 4;

/// A vector signal of time: a step, an impulse or a sinusoid (force \[N\] or torque \[N m\]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// `value` from `start` \[s\] until `end` \[s\] (infinite: to the end of the run).
    Step {
        /// Start \[s\].
        start: f64,
        /// End \[s\].
        end: f64,
        /// The value.
        value: Vector3<f64>,
    },
    /// The impulse `impulse` (value x s) delivered within the plant step that contains
    /// `at` \[s\]: `impulse / (t_next - t)` over that one step `[t, t_next)`.
    Impulse {
        /// When \[s\].
        at: f64,
        /// The impulse \[unit x s\].
        impulse: Vector3<f64>,
    },
    /// `amplitude sin(2 pi f (t - start) + phase)` from `start` until `end` \[s\].
    Sine {
        /// Start \[s\].
        start: f64,
        /// End \[s\].
        end: f64,
        /// Amplitude.
        amplitude: Vector3<f64>,
        /// Frequency `f` \[Hz\].
        frequency_hz: f64,
        /// Phase \[rad\].
        phase: f64,
    },
}

impl Profile {
    /// The value held over the plant step `[t, t_next)` (the engine's step times, so that
    /// consecutive steps tile time exactly and an impulse falls in one of them).
    pub fn value(&self, t: f64, t_next: f64) -> Vector3<f64> {
        match *self {
            Self::Step { start, end, value } if t >= start && t < end => value,
            Self::Impulse { at, impulse } if at >= t && at < t_next => impulse / (t_next - t),
            Self::Sine {
                start,
                end,
                amplitude,
                frequency_hz,
                phase,
            } if t >= start && t < end => {
                amplitude * (2.0 * PI * frequency_hz * (t - start) + phase).sin()
            }
            _ => Vector3::zeros(),
        }
    }
}

/// A 1-cosine gust: `v(t) = A (1 - cos(2 pi (t - start) / duration)) / 2` for `t` in
/// `[start, start + duration]` (MIL-F-8785C's discrete gust in time: it rises from 0 to `A`
/// in `duration / 2` and back).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gust {
    /// Start \[s\].
    pub start: f64,
    /// Duration \[s\], > 0.
    pub duration: f64,
    /// Peak velocity `A`, NED \[m/s\].
    pub amplitude_ned: Vector3<f64>,
}

impl Gust {
    /// The gust velocity at `t` \[s\], NED \[m/s\].
    pub fn velocity(&self, t: f64) -> Vector3<f64> {
        let s = (t - self.start) / self.duration;
        if (0.0..=1.0).contains(&s) {
            self.amplitude_ned * (0.5 * (1.0 - (2.0 * PI * s).cos()))
        } else {
            Vector3::zeros()
        }
    }
}

/// The wind: steady, turbulent, gusts, summed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Wind {
    /// Steady wind, NED \[m/s\] (the velocity of the air: `[3, 0, 0]` blows towards north).
    pub mean_ned: Vector3<f64>,
    /// Dryden turbulence, if any.
    pub turbulence: Option<DrydenParams>,
    /// Gusts.
    pub gusts: Vec<Gust>,
}

/// One motor's fault: its efficiency from a time on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorFault {
    /// The motor, 0-based in PX4's numbering (files say 1 to 4).
    pub motor: usize,
    /// Its thrust as a fraction of nominal, in `[0, 1]` (0: stopped).
    pub efficiency: f64,
    /// From \[s\].
    pub start: f64,
}

/// Actuator faults.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorFaults {
    /// Motor faults (quadrotor).
    pub motors: Vec<MotorFault>,
    /// What each moment channel delivers as a fraction of its command (1: nominal).
    pub moment_gain: Vector3<f64>,
    /// Added delay between the command and the actuators \[plant steps\].
    pub delay_steps: usize,
}

impl Default for ActuatorFaults {
    fn default() -> Self {
        Self {
            motors: Vec::new(),
            moment_gain: Vector3::repeat(1.0),
            delay_steps: 0,
        }
    }
}

/// Attitude outliers: with `probability` per attitude sample, the sample is rotated by
/// `size` about an axis drawn uniformly on the sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outliers {
    /// Probability per attitude sample, in `[0, 1]`.
    pub probability: f64,
    /// Rotation \[rad\].
    pub size: f64,
}

/// A gyro bias step: `bias` [rad/s] added to the gyro's bias from `start` \[s\] on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiasStep {
    /// From \[s\].
    pub start: f64,
    /// Added bias, body [rad/s].
    pub bias: Vector3<f64>,
}

/// Sensor faults.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorFaults {
    /// Gyro bias steps.
    pub gyro_bias_steps: Vec<BiasStep>,
    /// Attitude dropouts `[start, end)` \[s\]: the attitude sample is not updated (the
    /// controller keeps the last one).
    pub dropouts: Vec<(f64, f64)>,
    /// Attitude outliers.
    pub outliers: Option<Outliers>,
}

/// The plant's parameters scaled against what the controllers assume (1: no mismatch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mismatch {
    /// Mass scale (quadrotor).
    pub mass: f64,
    /// Inertia scale per body axis (`J_true = diag(s) J`, a diagonal `J`).
    pub inertia: Vector3<f64>,
    /// Motor constant scale: `K_T` and `K_Q` together (quadrotor: thrust per rotor speed
    /// squared; moment plants: the moment effectiveness).
    pub motor_constant: f64,
}

impl Default for Mismatch {
    fn default() -> Self {
        Self {
            mass: 1.0,
            inertia: Vector3::repeat(1.0),
            motor_constant: 1.0,
        }
    }
}

/// Every disturbance of a scenario (the [`Default`]: none).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Disturbances {
    /// Wind (quadrotor).
    pub wind: Option<Wind>,
    /// External forces, NED \[N\] (quadrotor).
    pub force_ned: Vec<Profile>,
    /// External torques, body \[N m\].
    pub torque_body: Vec<Profile>,
    /// Actuator faults.
    pub actuator: ActuatorFaults,
    /// Sensor faults.
    pub sensor: SensorFaults,
    /// Model mismatch (already applied to the scenario's simulated plant).
    pub mismatch: Mismatch,
}

impl Disturbances {
    /// Whether nothing acts on the plant's dynamics (the exogenous input stays zero).
    pub fn is_quiet(&self) -> bool {
        self.wind.is_none()
            && self.force_ned.is_empty()
            && self.torque_body.is_empty()
            && self.actuator.motors.is_empty()
            && self.actuator.moment_gain == Vector3::repeat(1.0)
            && self.mismatch.motor_constant == 1.0
    }
}

/// The disturbances of one run as it goes: the turbulence filters, the random streams, the
/// bias steps already applied.
#[derive(Debug, Clone)]
pub struct DisturbanceRun {
    spec: Disturbances,
    turbulence: Option<Dryden>,
    turbulence_rng: SimRng,
    outlier_rng: SimRng,
    quiet: bool,
    bias_applied: usize,
}

impl DisturbanceRun {
    /// The run of `spec` with plant step `dt` \[s\] and the run's `seed`.
    pub fn new(spec: &Disturbances, dt: f64, seed: u64) -> Self {
        let mut turbulence_rng = seeded_stream(seed, TURBULENCE_STREAM);
        let turbulence = spec
            .wind
            .as_ref()
            .and_then(|w| w.turbulence)
            .map(|p| Dryden::new(p, dt, &mut turbulence_rng));
        Self {
            quiet: spec.is_quiet(),
            spec: spec.clone(),
            turbulence,
            turbulence_rng,
            outlier_rng: seeded_stream(seed, OUTLIER_STREAM),
            bias_applied: 0,
        }
    }

    /// Whether nothing acts on the plant's dynamics ([`Disturbances::is_quiet`]): the
    /// engine then steps the plant without the exogenous input.
    pub fn is_quiet(&self) -> bool {
        self.quiet
    }

    /// The added actuator delay \[plant steps\].
    pub fn actuator_delay_steps(&self) -> usize {
        self.spec.actuator.delay_steps
    }

    /// The wind at `t` \[s\] (after [`Self::exogenous`] of that step), NED \[m/s\].
    fn wind(&mut self, t: f64) -> Vector3<f64> {
        let Some(wind) = &self.spec.wind else {
            return Vector3::zeros();
        };
        let mut v = wind.mean_ned;
        if let Some(d) = self.turbulence.as_ref() {
            v += d.velocity_ned();
        }
        for g in &wind.gusts {
            v += g.velocity(t);
        }
        v
    }

    /// What acts on the plant over the step `[t, t_next)` (the engine's times of steps `k`
    /// and `k + 1`); advances the turbulence one step (call once per plant step, in order).
    pub fn exogenous(&mut self, t: f64, t_next: f64) -> Exogenous {
        if self.quiet {
            return Exogenous::default();
        }
        let wind_ned = self.wind(t);
        if let Some(d) = self.turbulence.as_mut() {
            d.step(&mut self.turbulence_rng);
        }
        let sum = |profiles: &[Profile]| {
            profiles
                .iter()
                .fold(Vector3::zeros(), |acc, p| acc + p.value(t, t_next))
        };
        let mut motor_efficiency = [self.spec.mismatch.motor_constant; 4];
        for f in &self.spec.actuator.motors {
            if t >= f.start {
                motor_efficiency[f.motor] *= f.efficiency;
            }
        }
        Exogenous {
            force_ned: sum(&self.spec.force_ned),
            torque_body: sum(&self.spec.torque_body),
            wind_ned,
            motor_efficiency,
            moment_gain: self.spec.actuator.moment_gain,
        }
    }

    /// The gyro bias to add at `t` \[s\] (each step once, when its time has come).
    pub fn bias_step(&mut self, t: f64) -> Option<Vector3<f64>> {
        let steps = &self.spec.sensor.gyro_bias_steps;
        let mut added = None;
        while let Some(s) = steps.get(self.bias_applied) {
            if t < s.start {
                break;
            }
            *added.get_or_insert_with(Vector3::zeros) += s.bias;
            self.bias_applied += 1;
        }
        added
    }

    /// Whether the attitude sample at `t` \[s\] is lost (the last one is held).
    pub fn dropout(&self, t: f64) -> bool {
        self.spec
            .sensor
            .dropouts
            .iter()
            .any(|&(a, b)| t >= a && t < b)
    }

    /// The attitude sample `q` as the sensor reports it: an outlier with the configured
    /// probability (one uniform draw per sample, and three Gaussians for the axis when it
    /// is one).
    pub fn outlier(&mut self, q: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        let Some(o) = self.spec.sensor.outliers else {
            return q;
        };
        let rng = &mut self.outlier_rng;
        if rng.random::<f64>() >= o.probability {
            return q;
        }
        let axis = loop {
            let v: Vector3<f64> = Vector3::from_fn(|_, _| rng.sample(StandardNormal));
            if let Some(unit) = v.try_normalize(1e-9) {
                break unit;
            }
        };
        q * UnitQuaternion::from_scaled_axis(axis * o.size)
    }

    /// The turbulence generator, if the wind has one.
    pub fn turbulence(&self) -> Option<&Dryden> {
        self.turbulence.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_take_their_values_in_their_windows() {
        let v = Vector3::new(1.0, -2.0, 0.5);
        let step = Profile::Step {
            start: 1.0,
            end: 2.0,
            value: v,
        };
        assert_eq!(step.value(0.999, 1.0), Vector3::zeros());
        assert_eq!(step.value(1.0, 1.001), v);
        assert_eq!(step.value(2.0, 2.001), Vector3::zeros());
        // the impulse, summed over the engine's steps (t = k / hz), is `impulse` once, also
        // at times where k / hz + 1 / hz rounds past (k + 1) / hz
        let time = |k: u64| k as f64 / 1000.0;
        for at in [1.0, 4.01, 4.02, 0.009, 2.5005] {
            let imp = Profile::Impulse { at, impulse: v };
            let total: Vector3<f64> = (0..6000)
                .map(|k| imp.value(time(k), time(k + 1)) * (time(k + 1) - time(k)))
                .fold(Vector3::zeros(), |a, b| a + b);
            assert!((total - v).norm() < 1e-12, "at {at}: {total}");
        }
        let dt = 0.001;
        let sine = Profile::Sine {
            start: 1.0,
            end: f64::INFINITY,
            amplitude: v,
            frequency_hz: 2.0,
            phase: 0.0,
        };
        assert!((sine.value(1.125, 1.125 + dt) - v).norm() < 1e-12);
    }

    #[test]
    fn a_gust_rises_to_its_amplitude_at_half_its_duration_and_back() {
        let g = Gust {
            start: 2.0,
            duration: 1.0,
            amplitude_ned: Vector3::new(0.0, 4.0, 0.0),
        };
        assert_eq!(g.velocity(1.9), Vector3::zeros());
        assert!((g.velocity(2.5).y - 4.0).abs() < 1e-12);
        assert!((g.velocity(2.25).y - 2.0).abs() < 1e-12);
        assert!(g.velocity(3.0).y.abs() < 1e-12);
        assert_eq!(g.velocity(3.1), Vector3::zeros());
    }

    #[test]
    fn a_quiet_run_gives_the_nominal_exogenous_input() {
        let mut run = DisturbanceRun::new(&Disturbances::default(), 0.001, 7);
        assert_eq!(run.exogenous(0.5, 0.501), Exogenous::default());
        assert_eq!(run.bias_step(10.0), None);
        assert!(!run.dropout(1.0));
    }

    #[test]
    fn motor_faults_act_from_their_time_and_bias_steps_once() {
        let spec = Disturbances {
            actuator: ActuatorFaults {
                motors: vec![MotorFault {
                    motor: 2,
                    efficiency: 0.6,
                    start: 1.0,
                }],
                ..Default::default()
            },
            sensor: SensorFaults {
                gyro_bias_steps: vec![BiasStep {
                    start: 0.5,
                    bias: Vector3::x(),
                }],
                ..Default::default()
            },
            ..Default::default()
        };
        let mut run = DisturbanceRun::new(&spec, 0.001, 1);
        assert_eq!(run.exogenous(0.9, 0.901).motor_efficiency, [1.0; 4]);
        assert_eq!(
            run.exogenous(1.0, 1.001).motor_efficiency,
            [1.0, 1.0, 0.6, 1.0]
        );
        assert_eq!(run.bias_step(0.4), None);
        assert_eq!(run.bias_step(0.5), Some(Vector3::x()));
        assert_eq!(run.bias_step(0.6), None);
    }
}
