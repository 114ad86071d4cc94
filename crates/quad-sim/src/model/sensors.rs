//! Sensors and noise (thesis 3.1.2). One seeded RNG per run is passed in
//! explicitly; nothing here owns randomness or time.
//!
//! - **Attitude noise**: `q_meas = (q + e) / |q + e|`, the four components of `e` independent,
//!   uniform with mean 0 and variance `sigma^2` (`U(-sqrt(3) sigma, sqrt(3) sigma)`, the
//!   thesis' model) or Gaussian `N(0, sigma^2)`.
//! - **Adversarial noise** (the thesis' "particular kind of noise", after Mayhew): with true
//!   error `q_e = [eta_e, eps_e]` and rate `omega`, `s = eta_e + lambda eta_e_dot`,
//!   `eta_e_dot = -1/2 eps_e . omega`; when `|eta_e| <= alpha` and `sgn(eta_e) != -sgn(s)`,
//!   the measurement reported is the one whose error is `[-eta_e, eps_e]` (an error of at
//!   most `2 alpha`). `sgn(0) = +1`.
//! - **Gyro**: white Gaussian noise `sigma` [rad/s] per sample, a constant bias [rad/s] and a
//!   bias random walk [rad/s/sqrt(s)].
//! - **Delay**: the attitude measurement sees the truth of `delay` plant steps ago.
//! - **Angular acceleration** for the rate PID's D term: the difference of consecutive gyro
//!   samples through a first-order low-pass (PX4 `IMU_DGYRO_CUTOFF`, default 30 Hz).

use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::{error_quaternion, safe_normalize};
use rand::Rng;
use rand_distr::StandardNormal;
use std::collections::VecDeque;

/// The RNG of a run: ChaCha8, seeded from the scenario's seed (same seed, same numbers, on
/// every platform).
pub type SimRng = rand_chacha::ChaCha8Rng;

/// The RNG of a run with this seed.
pub fn seeded_rng(seed: u64) -> SimRng {
    rand::SeedableRng::seed_from_u64(seed)
}

/// ChaCha8 stream `stream` of `seed` (stream 0 is [`seeded_rng`]'s): independent draws for
/// one purpose, the same whatever else draws.
pub fn seeded_stream(seed: u64, stream: u64) -> SimRng {
    let mut rng = seeded_rng(seed);
    rng.set_stream(stream);
    rng
}

/// Attitude measurement noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AttitudeNoise {
    /// Perfect attitude.
    None,
    /// Additive on the quaternion, uniform, standard deviation `sigma` per component.
    Uniform {
        /// Standard deviation (dimensionless, on quaternion components).
        sigma: f64,
    },
    /// Additive on the quaternion, Gaussian, standard deviation `sigma` per component.
    Gaussian {
        /// Standard deviation.
        sigma: f64,
    },
    /// The adversarial flip of the module docs.
    Adversarial {
        /// Band `|eta_e| <= alpha` where the flip acts.
        alpha: f64,
        /// Look-ahead `lambda` \[s\].
        lambda: f64,
    },
}

/// Gyro imperfections.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GyroNoise {
    /// White-noise standard deviation per sample [rad/s].
    pub sigma: f64,
    /// Constant bias [rad/s].
    pub bias: Vector3<f64>,
    /// Bias random-walk intensity [rad/s/sqrt(s)].
    pub bias_walk: f64,
}

/// Everything the sensors need, fixed for a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorConfig {
    /// Attitude noise.
    pub attitude: AttitudeNoise,
    /// Gyro noise and bias.
    pub gyro: GyroNoise,
    /// Attitude measurement delay [plant steps].
    pub attitude_delay_steps: usize,
    /// Cut-off of the angular-acceleration low-pass \[Hz\]; 0 disables the filter.
    pub alpha_cutoff_hz: f64,
    /// Position measurement noise (quadrotor): position \[m\] and velocity \[m/s\]
    /// standard deviations per axis, Gaussian.
    pub position_sigma: (f64, f64),
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            attitude: AttitudeNoise::None,
            gyro: GyroNoise::default(),
            attitude_delay_steps: 0,
            alpha_cutoff_hz: 30.0,
            position_sigma: (0.0, 0.0),
        }
    }
}

/// A measured attitude with the quantity the noise acted on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSample {
    /// Measured attitude.
    pub q: UnitQuaternion<f64>,
    /// Whether the adversarial flip acted on this sample.
    pub flipped: bool,
}

/// What the sensors read of the plant at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Attitude.
    pub q: UnitQuaternion<f64>,
    /// Body rate \[rad/s\].
    pub omega: Vector3<f64>,
    /// Position, NED \[m\].
    pub position: Vector3<f64>,
    /// Velocity, NED \[m/s\].
    pub velocity: Vector3<f64>,
}

impl Truth {
    fn rest() -> Self {
        Self {
            q: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
        }
    }
}

/// Sensor state of one run: delay line, gyro bias, angular-acceleration filter.
#[derive(Debug, Clone)]
pub struct Sensors {
    config: SensorConfig,
    history: VecDeque<Truth>,
    bias: Vector3<f64>,
    last_gyro: Option<Vector3<f64>>,
    alpha: Vector3<f64>,
}

impl Sensors {
    /// Fresh sensors (no history, bias at its configured constant).
    pub fn new(config: SensorConfig) -> Self {
        Self {
            config,
            history: VecDeque::with_capacity(config.attitude_delay_steps + 1),
            bias: config.gyro.bias,
            last_gyro: None,
            alpha: Vector3::zeros(),
        }
    }

    /// Feed the truth of this plant step into the delay line (call once per plant step,
    /// before sampling).
    pub fn push_truth(&mut self, truth: Truth) {
        if self.history.len() > self.config.attitude_delay_steps {
            self.history.pop_front();
        }
        self.history.push_back(truth);
    }

    /// The (possibly delayed) truth the attitude and position sensors see.
    fn delayed(&self) -> Truth {
        self.history.front().copied().unwrap_or_else(Truth::rest)
    }

    /// One position sample (mocap-like, delayed like the attitude): position and the
    /// velocity an estimator would give, each with its Gaussian noise.
    pub fn position(&mut self, rng: &mut SimRng) -> (Vector3<f64>, Vector3<f64>) {
        let truth = self.delayed();
        let (sp, sv) = self.config.position_sigma;
        let mut noise = |s: f64| {
            if s > 0.0 {
                Vector3::from_fn(|_, _| s * rng.sample::<f64, _>(StandardNormal))
            } else {
                Vector3::zeros()
            }
        };
        let p = truth.position + noise(sp);
        let v = truth.velocity + noise(sv);
        (p, v)
    }

    /// One attitude sample; `q_d` is the current setpoint (used by the adversarial noise).
    pub fn attitude(&mut self, q_d: &UnitQuaternion<f64>, rng: &mut SimRng) -> AttitudeSample {
        let Truth { q, omega, .. } = self.delayed();
        let additive = |e: Quaternion<f64>| AttitudeSample {
            q: safe_normalize(&(q.quaternion() + e)).unwrap_or(q),
            flipped: false,
        };
        match self.config.attitude {
            AttitudeNoise::None => AttitudeSample { q, flipped: false },
            AttitudeNoise::Uniform { sigma } => {
                let a = 3f64.sqrt() * sigma;
                let mut u = || {
                    if a > 0.0 {
                        rng.random_range(-a..a)
                    } else {
                        0.0
                    }
                };
                additive(Quaternion::new(u(), u(), u(), u()))
            }
            AttitudeNoise::Gaussian { sigma } => {
                let mut g = || sigma * rng.sample::<f64, _>(StandardNormal);
                additive(Quaternion::new(g(), g(), g(), g()))
            }
            AttitudeNoise::Adversarial { alpha, lambda } => {
                adversarial(&q, &omega, q_d, alpha, lambda)
            }
        }
    }

    /// One gyro sample at a rate-loop tick of period `dt` \[s\]; also updates the
    /// angular-acceleration estimate returned by [`Self::angular_acceleration`].
    pub fn gyro(&mut self, dt: f64, rng: &mut SimRng) -> Vector3<f64> {
        let omega = self.history.back().map_or_else(Vector3::zeros, |t| t.omega);
        let g = self.config.gyro;
        if g.bias_walk > 0.0 {
            let s = g.bias_walk * dt.sqrt();
            self.bias += Vector3::from_fn(|_, _| s * rng.sample::<f64, _>(StandardNormal));
        }
        let white = if g.sigma > 0.0 {
            Vector3::from_fn(|_, _| g.sigma * rng.sample::<f64, _>(StandardNormal))
        } else {
            Vector3::zeros()
        };
        let meas = omega + self.bias + white;
        if let Some(last) = self.last_gyro {
            let raw = (meas - last) / dt;
            let fc = self.config.alpha_cutoff_hz;
            let k = if fc > 0.0 {
                1.0 - (-2.0 * std::f64::consts::PI * fc * dt).exp()
            } else {
                1.0
            };
            self.alpha += (raw - self.alpha) * k;
        }
        self.last_gyro = Some(meas);
        meas
    }

    /// Add `by` [rad/s] to the gyro's bias from the next sample on (a bias step).
    pub fn shift_bias(&mut self, by: Vector3<f64>) {
        self.bias += by;
    }

    /// The latest angular-acceleration estimate [rad/s^2].
    pub fn angular_acceleration(&self) -> Vector3<f64> {
        self.alpha
    }
}

/// The adversarial measurement of the module docs for truth `(q, omega)` and setpoint `q_d`.
pub fn adversarial(
    q: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    q_d: &UnitQuaternion<f64>,
    alpha: f64,
    lambda: f64,
) -> AttitudeSample {
    let q_e = error_quaternion(q_d, q);
    let eta = q_e.w;
    let eta_dot = -0.5 * q_e.imag().dot(omega);
    let s = eta + lambda * eta_dot;
    let sgn = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
    if eta.abs() <= alpha && sgn(eta) != -sgn(s) {
        let flipped_error = Quaternion::from_parts(-eta, q_e.imag());
        let q_meas = q_d.quaternion() * flipped_error;
        AttitudeSample {
            q: safe_normalize(&q_meas).unwrap_or(*q),
            flipped: true,
        }
    } else {
        AttitudeSample {
            q: *q,
            flipped: false,
        }
    }
}
