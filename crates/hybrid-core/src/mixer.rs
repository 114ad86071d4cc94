//! The quad X mixer of (1.20)-(1.24), PX4 numbering, with PX4 airmode-off priorities.
//!
//! **Geometry (FRD body).** Motor 1 front-right, 2 rear-left, 3 front-left, 4 rear-right,
//! each at `b` \[m\] from the centre on the diagonals; 1 and 2 spin so that their reaction
//! torque about body z is `+N`. With motor thrusts `T_i = K_T Omega_i^2` \[N\] and
//! `k = K_Q / K_T` \[m\], the map `chi` of (1.23) in thrust terms is
//!
//! ```text
//! T = T1 + T2 + T3 + T4                       [N, along -z_b]
//! L = b/sqrt2 (-T1 + T2 + T3 - T4)            [N m, roll]
//! M = b/sqrt2 ( T1 - T2 + T3 - T4)            [N m, pitch]
//! N = k       ( T1 + T2 - T3 - T4)            [N m, yaw]
//! ```
//!
//! ([`QuadXMixer::wrench`]); (1.24) is its exact inverse
//! ([`QuadXMixer::allocate_unclipped`]).
//!
//! **Normalized interface** (what the cascades and [`crate::position`] produce): collective
//! `t` in `[0, 1]` is the per-motor fraction of `T_max` (total `4 t T_max`); moments `u` in
//! `[-1, 1]^3` with `u = 1` meaning `+-T_max / 2` on each motor, so motor `i` gets
//! `f_i = t + 1/2 (r_i u_L + p_i u_M + y_i u_N)` of `T_max` ([`ROLL_SIGNS`],
//! [`PITCH_SIGNS`], [`YAW_SIGNS`]) and `u = 1` is `tau_max = (sqrt2 b T_max, sqrt2 b T_max,
//! 2 k T_max)` ([`QuadXMixer::torque_max`]; ANT-X: `(0.166, 0.166, 0.047)` N m).
//!
//! **Priorities** ([`QuadXMixer::mix`]), PX4's sequential desaturation with airmode off
//! (`ControlAllocationSequentialDesaturation`), never raising the collective:
//!
//! 1. inputs clamped: `t` to `[0, 1]`, `u` to `[-1, 1]`;
//! 2. roll and pitch: when their spread across the motors exceeds the unit range, both are
//!    scaled down by the same factor (the direction of the tilt moment is kept);
//! 3. the collective is lowered if a motor would exceed `T_max` (never raised);
//! 4. if a motor would still go below 0 (low collective), roll and pitch are scaled down
//!    further until it does not (PX4: zero thrust, zero roll/pitch authority);
//! 5. yaw is added only as far as it fits, with PX4's allowance of
//!    [`YAW_THRUST_HEADROOM`]: yaw may push motors up to 15 % beyond full, the collective is
//!    then lowered by the excess (yaw authority at full thrust, paid for in collective);
//! 6. every motor is clipped to `[0, T_max]` (a guard against rounding; nothing is clipped
//!    otherwise).
//!
//! **Saturation feedback** as PX4's allocator reports it to the rate controller: the
//! unallocated moment `u_demanded - u_achieved` (normalized, demand before clamping); unless
//! its squared norm is below `1e-6` (PX4's "torque setpoint achieved"), an axis is
//! positively saturated where it exceeds `1.19e-7` and negatively where it is below
//! `-1.19e-7`. Feed it to [`Cascade::set_mixer_saturation`](crate::Cascade::set_mixer_saturation).
//!
//! **Decisions.** PX4 desaturates roll then pitch, each along its own column (the
//! direction of the tilt moment can turn); here both are scaled together, one closed-form
//! factor per step, no iteration. Everything else (order, thrust never raised, the yaw
//! headroom, the flags) is PX4's.
//!
//! **Bad input.** A non-finite collective or moment makes [`QuadXMixer::mix`] hold its
//! previous output (all motors off before the first valid call), flagged
//! [`InputFault::setpoint`] and [`InputFault::held`]; it never emits NaN.

use crate::error::{ConfigError, check};
use crate::real::{Real, lit};
use crate::types::{InputFault, Saturation, all_finite};
use nalgebra::Vector3;

/// Roll moment sign of each motor (1..4): `L ~ -T1 + T2 + T3 - T4`.
pub const ROLL_SIGNS: [f64; 4] = [-1.0, 1.0, 1.0, -1.0];
/// Pitch moment sign of each motor (1..4): `M ~ T1 - T2 + T3 - T4`.
pub const PITCH_SIGNS: [f64; 4] = [1.0, -1.0, 1.0, -1.0];
/// Yaw moment sign of each motor (1..4): `N ~ T1 + T2 - T3 - T4`.
pub const YAW_SIGNS: [f64; 4] = [1.0, 1.0, -1.0, -1.0];

/// How far beyond full thrust yaw may push a motor before the collective is lowered to make
/// room (PX4's 15 % of the actuator range).
pub const YAW_THRUST_HEADROOM: f64 = 0.15;

/// Squared norm of the unallocated moment below which no axis is flagged (PX4's
/// `torque_setpoint_achieved`).
pub const ACHIEVED_NORM_SQUARED: f64 = 1e-6;

/// Per-axis unallocated moment beyond which an axis is flagged (PX4's `FLT_EPSILON`).
pub const SATURATION_EPSILON: f64 = 1.192_092_9e-7;

/// Geometry and actuator limits of a quad X.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QuadXMixerConfig<T: Real> {
    /// Arm length `b` \[m\], centre to rotor. Finite, > 0.
    pub arm_length_m: T,
    /// Largest thrust of one motor `T_max` \[N\]. Finite, > 0.
    pub thrust_max_n: T,
    /// Yaw moment per unit thrust `k = K_Q / K_T` \[m\]. Finite, > 0.
    pub yaw_moment_ratio_m: T,
}

impl<T: Real> QuadXMixerConfig<T> {
    /// ANT-X: `b = 0.08` m, `T_max = 1.47` N, `k = 0.016` m.
    pub fn antx() -> Self {
        Self {
            arm_length_m: lit(0.08),
            thrust_max_n: lit(1.47),
            yaw_moment_ratio_m: lit(0.016),
        }
    }

    /// An error naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::positive("mixer.arm_length_m", None, self.arm_length_m)?;
        check::positive("mixer.thrust_max_n", None, self.thrust_max_n)?;
        check::positive("mixer.yaw_moment_ratio_m", None, self.yaw_moment_ratio_m)
    }
}

/// What one call of [`QuadXMixer::mix`] gives: the motor commands and what a log needs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MixerOutput<T: Real> {
    /// Thrust of motors 1..4 \[N\], each in `[0, T_max]`.
    pub motor_thrust_n: [T; 4],
    /// The same as fractions of `T_max`, each in `[0, 1]`.
    pub motor_normalized: [T; 4],
    /// Collective the motors give (mean of `motor_normalized`).
    pub achieved_collective: T,
    /// Moments the motors give, normalized like the demand (`u = 1` is `tau_max`).
    pub achieved_moments: Vector3<T>,
    /// Per-axis saturation from the unallocated moment (module docs), for the rate PID.
    pub saturation: Saturation,
    /// Roll and pitch were scaled down (spread too large, or collective too low).
    pub roll_pitch_reduced: bool,
    /// Yaw was cut to fit.
    pub yaw_reduced: bool,
    /// The collective is below the demand (lowered to fit a motor under `T_max`, or a demand
    /// above 1).
    pub thrust_reduced: bool,
    /// Input problems of this call.
    pub fault: InputFault,
}

impl<T: Real> MixerOutput<T> {
    /// All motors off, nothing achieved, no flags.
    pub fn off() -> Self {
        Self {
            motor_thrust_n: [T::zero(); 4],
            motor_normalized: [T::zero(); 4],
            achieved_collective: T::zero(),
            achieved_moments: Vector3::zeros(),
            saturation: Saturation::default(),
            roll_pitch_reduced: false,
            yaw_reduced: false,
            thrust_reduced: false,
            fault: InputFault::default(),
        }
    }
}

/// The quad X mixer; see the module docs.
#[derive(Debug, Clone)]
pub struct QuadXMixer<T: Real> {
    config: QuadXMixerConfig<T>,
    last: MixerOutput<T>,
}

/// The three sign rows as `T`.
fn signs<T: Real>() -> [[T; 4]; 3] {
    let row = |s: [f64; 4]| [lit(s[0]), lit(s[1]), lit(s[2]), lit(s[3])];
    [row(ROLL_SIGNS), row(PITCH_SIGNS), row(YAW_SIGNS)]
}

impl<T: Real> QuadXMixer<T> {
    /// Build from a validated config; the held output starts with all motors off.
    pub fn new(config: QuadXMixerConfig<T>) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            last: MixerOutput::off(),
        })
    }

    /// The config.
    pub fn config(&self) -> &QuadXMixerConfig<T> {
        &self.config
    }

    /// Change the geometry or limits: validate, keep the held output.
    pub fn set_config(&mut self, config: QuadXMixerConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    /// The last output (held on a faulty call).
    pub fn last_output(&self) -> MixerOutput<T> {
        self.last
    }

    /// The physical moments of normalized moment 1 on each axis [N m]:
    /// `(2 b/sqrt2 T_max, 2 b/sqrt2 T_max, 2 k T_max)`.
    pub fn torque_max(&self) -> Vector3<T> {
        let c = &self.config;
        let arm = c.arm_length_m * lit::<T>(core::f64::consts::SQRT_2);
        Vector3::new(
            arm * c.thrust_max_n,
            arm * c.thrust_max_n,
            lit::<T>(2.0) * c.yaw_moment_ratio_m * c.thrust_max_n,
        )
    }

    /// The wrench `chi` of (1.23) in thrust terms: total thrust \[N\] (along `-z_b`) and body
    /// moments (L, M, N) [N m] of motor thrusts `motor_thrust_n` \[N\].
    pub fn wrench(&self, motor_thrust_n: &[T; 4]) -> (T, Vector3<T>) {
        let c = &self.config;
        let s = signs::<T>();
        let arm = c.arm_length_m / lit::<T>(core::f64::consts::SQRT_2);
        let mut total = T::zero();
        let mut sums = Vector3::<T>::zeros();
        for (i, t) in motor_thrust_n.iter().enumerate() {
            total += *t;
            for axis in 0..3 {
                sums[axis] += s[axis][i] * *t;
            }
        }
        let moments = Vector3::new(sums.x * arm, sums.y * arm, sums.z * c.yaw_moment_ratio_m);
        (total, moments)
    }

    /// The exact inverse of [`wrench`](Self::wrench), (1.24): the motor thrusts \[N\] that give
    /// `total_thrust_n` \[N\] and `moments_nm` (L, M, N) [N m], with no limits applied (they
    /// may be negative or above `T_max`).
    pub fn allocate_unclipped(&self, total_thrust_n: T, moments_nm: &Vector3<T>) -> [T; 4] {
        let c = &self.config;
        let s = signs::<T>();
        let four: T = lit(4.0);
        let arm = c.arm_length_m / lit::<T>(core::f64::consts::SQRT_2);
        let per_axis = Vector3::new(
            moments_nm.x / (four * arm),
            moments_nm.y / (four * arm),
            moments_nm.z / (four * c.yaw_moment_ratio_m),
        );
        let mut out = [total_thrust_n / four; 4];
        for (i, t) in out.iter_mut().enumerate() {
            for axis in 0..3 {
                *t += s[axis][i] * per_axis[axis];
            }
        }
        out
    }

    /// Mix a normalized collective `collective` (per-motor fraction of `T_max`, `[0, 1]`)
    /// and normalized moments `moments` (`[-1, 1]^3`, roll, pitch, yaw) into motor thrusts,
    /// with the priorities of the module docs.
    pub fn mix(&mut self, collective: T, moments: &Vector3<T>) -> MixerOutput<T> {
        if !collective.is_finite() || !all_finite(moments) {
            let mut out = self.last;
            out.fault = InputFault {
                setpoint: true,
                held: true,
                ..InputFault::default()
            };
            return out;
        }
        let zero = T::zero();
        let one = T::one();
        let half: T = lit(0.5);
        let s = signs::<T>();

        // 1. Clamp the demand.
        let t_demand = collective.clamp(zero, one);
        let u = moments.map(|x| x.clamp(-one, one));

        // 2. Roll and pitch, scaled together if their spread exceeds the unit range.
        let mut rp = [zero; 4];
        for (i, v) in rp.iter_mut().enumerate() {
            *v = half * (s[0][i] * u.x + s[1][i] * u.y);
        }
        let (lo, hi) = min_max(&rp);
        let spread = hi - lo;
        let mut rp_scale = if spread > one { one / spread } else { one };

        // 3. Lower the collective so no motor exceeds full thrust (never raise it).
        let mut t = t_demand;
        if t + hi * rp_scale > one {
            t = one - hi * rp_scale;
        }

        // 4. At low collective, scale roll and pitch further so no motor goes below 0.
        // (lo < 0 whenever this triggers, as t >= 0.)
        if t + lo * rp_scale < zero {
            rp_scale = rp_scale.min(t / -lo);
        }
        let mut base = [zero; 4];
        for (b, r) in base.iter_mut().zip(rp.iter()) {
            *b = (t + *r * rp_scale).clamp(zero, one);
        }

        // 5. Yaw, as far as it fits with the headroom, then lower the collective by the excess.
        let mut y = [zero; 4];
        for (i, v) in y.iter_mut().enumerate() {
            *v = half * s[2][i] * u.z;
        }
        let yaw_scale = yaw_fit(&base, &y);
        let mut f = [zero; 4];
        for i in 0..4 {
            f[i] = base[i] + y[i] * yaw_scale;
        }
        let (_, f_hi) = min_max(&f);
        let excess = (f_hi - one).max(zero);
        t -= excess;

        // 6. Clip (a guard against rounding) and report.
        let tmax = self.config.thrust_max_n;
        let mut motor_normalized = [zero; 4];
        let mut motor_thrust_n = [zero; 4];
        for i in 0..4 {
            motor_normalized[i] = (f[i] - excess).clamp(zero, one);
            motor_thrust_n[i] = motor_normalized[i] * tmax;
        }
        let mut achieved_moments = Vector3::<T>::zeros();
        let mut sum = zero;
        for (i, m) in motor_normalized.iter().enumerate() {
            sum += *m;
            for axis in 0..3 {
                achieved_moments[axis] += half * s[axis][i] * *m;
            }
        }
        let achieved_collective = sum * lit(0.25);
        let unallocated = moments - achieved_moments;
        let mut saturation = Saturation::default();
        if unallocated.norm_squared() >= lit(ACHIEVED_NORM_SQUARED) {
            let eps: T = lit(SATURATION_EPSILON);
            for axis in 0..3 {
                saturation.positive[axis] = unallocated[axis] > eps;
                saturation.negative[axis] = unallocated[axis] < -eps;
            }
        }
        let out = MixerOutput {
            motor_thrust_n,
            motor_normalized,
            achieved_collective,
            achieved_moments,
            saturation,
            roll_pitch_reduced: rp_scale < one,
            yaw_reduced: yaw_scale < one,
            thrust_reduced: t < collective,
            fault: InputFault::default(),
        };
        self.last = out;
        out
    }
}

/// Smallest and largest of four.
fn min_max<T: Real>(v: &[T; 4]) -> (T, T) {
    let mut lo = v[0];
    let mut hi = v[0];
    for x in &v[1..] {
        lo = lo.min(*x);
        hi = hi.max(*x);
    }
    (lo, hi)
}

/// The largest `g` in `[0, 1]` such that `base + g y` lies in `[0, 1 + headroom]` and its
/// spread is at most 1, i.e. a downward shift of at most the headroom brings every motor into
/// `[0, 1]`. `base` must lie in `[0, 1]` (then `g = 0` is feasible).
fn yaw_fit<T: Real>(base: &[T; 4], y: &[T; 4]) -> T {
    let zero = T::zero();
    let one = T::one();
    let top = one + lit(YAW_THRUST_HEADROOM);
    let mut g = one;
    for i in 0..4 {
        if y[i] > zero {
            g = g.min((top - base[i]) / y[i]);
        } else if y[i] < zero {
            g = g.min(base[i] / -y[i]);
        }
        for j in 0..4 {
            let dy = y[i] - y[j];
            if dy > zero {
                g = g.min((one - (base[i] - base[j])) / dy);
            }
        }
    }
    g.max(zero)
}
