//! The position loop of the full-quadrotor scenarios: PX4's multicopter `PositionControl`
//! (module `mc_pos_control`, v1.14/v1.15 semantics), NED inertial frame, SI units.
//!
//! Thrust is **normalized as in PX4**: a thrust of 1 is every motor at full thrust, so the
//! collective `c` maps to a total of `4 c T_max` newtons on a quadrotor and the hover
//! thrust is `m g / (4 T_max)`. The thrust vector lives in NED and points where the
//! propellers push: up is negative z, so hovering is `(0, 0, -hover_thrust)`.
//!
//! One [`PositionController::step`] (fixed period `dt`), in PX4's order:
//!
//! 1. **Position P** [m -> m/s]: `v_sp = K_pos (.) (p_sp - p) + v_ff`. Horizontally the P
//!    part keeps priority over the feed-forward inside the disc `|v_sp_xy| <= vel_max_xy`
//!    ([`constrain_xy`]); vertically `v_sp_z` is clamped to `[-vel_max_up, vel_max_down]`.
//! 2. **Velocity PID** [m/s -> m/s^2]: `e = v_sp - v`,
//!    `a_sp = K_p (.) e + i - K_d (.) a + a_ff`: derivative on the *measured* acceleration
//!    `a` (PX4 `vel_dot`), integrator `i` from before this step.
//! 3. **Acceleration -> thrust**: the body z axis is put along `(-a_x, -a_y, g)` (gravity is
//!    assumed for the direction), tilted at most `tilt_max` away from NED down
//!    ([`limit_tilt`]); the collective `c = (a_z h / g - h) / cos(tilt)` (`h` the hover
//!    thrust; negative = upward along NED z) is kept at or below `-thrust_min`; the thrust
//!    vector is `c z_b`.
//! 4. **Vertical anti-windup** (conditional integration): the z error is not integrated
//!    while the thrust is at its minimum and the error asks for less, or beyond its maximum
//!    and the error asks for more. Checked on the thrust of step 3, before step 5.
//! 5. **Vertical priority**: `|T| <= thrust_max`, the vertical part first but leaving
//!    `min(|T_xy|, thrust_xy_margin)` of room for the horizontal, then the horizontal part
//!    cut to what is left.
//! 6. **Horizontal tracking anti-reset-windup** (Rundqwist 1990): the horizontal acceleration
//!    the limited thrust actually produces is `T_xy g / h`; only when it is smaller than the
//!    demanded `a_sp,xy` (the output is saturated) is the integrated error reduced by
//!    `2 / K_p,x` times the difference.
//! 7. `i += K_i (.) e dt`; `i_z` is limited to `+-g`.
//! 8. **Attitude setpoint** from the thrust direction and the yaw setpoint
//!    ([`thrust_to_attitude`], PX4's `bodyzToAttitude`).
//!
//! ## Decisions where PX4 left a choice
//!
//! - **Version.** PX4 v1.14 and v1.15 run the horizontal anti-windup of step 6 only while
//!   saturated (PX4 pull request 19962, merged August 2022, after the v1.13 branch). The
//!   earlier code ran it always, which winds the integrator the wrong way when the
//!   decoupled vertical thrust makes the produced acceleration larger than the demand. We
//!   follow v1.14/v1.15. The parameter defaults are the same in v1.13 to v1.15.
//! - **`limit_tilt` inside the limit.** PX4 rebuilds the vector from its angle even when the
//!   tilt is within the limit; for tilts below about 0.02 deg its parallel-vector guard then
//!   swaps the tilt direction for +x. Here a vector inside the limit is returned as is (the
//!   same vector up to rounding everywhere else).
//! - **Gravity** is [`GRAVITY`] = 9.81 m/s^2 (ARCHITECTURE.md, *Conventions*), not PX4's 9.80665.
//! - **Quaternion sign.** The attitude is PX4's; of its two quaternions, the controller
//!   outputs the one in the hemisphere of its previous output (identity at start), so a
//!   hybrid attitude loop downstream never sees a double-cover flip that is not a rotation.
//!   PX4's attitude controller is blind to that sign, so the baseline is unaffected.
//!   The free functions [`thrust_to_attitude`] and [`body_z_to_attitude`] return PX4's own
//!   representative (its rotation-matrix-to-quaternion rule).
//! - **NaN setpoints.** PX4 reads a NaN setpoint axis as "not controlled"; here the
//!   setpoint is a complete position, and a NaN position setpoint is a fault (below).
//!
//! ## Bad input
//!
//! `step` never panics and never emits NaN. A non-finite measured position (flag
//! [`InputFault::attitude`], the pose), measured velocity or acceleration
//! ([`InputFault::rates`], its derivatives) or position setpoint ([`InputFault::setpoint`])
//! makes the controller **hold** its previous output with the integrator frozen
//! ([`InputFault::held`]). A non-finite velocity or acceleration feed-forward is ignored
//! (treated as zero) and a non-finite yaw setpoint is replaced by the last valid one (0 at
//! start); both are flagged as `setpoint` without holding. Should the arithmetic overflow
//! anyway, the previous output is held.

use crate::controller::Controller;
use crate::error::{ConfigError, check};
use crate::quat::{antipode, safe_normalize};
use crate::real::{Real, lit, to_f64};
use crate::time::SamplePeriod;
use crate::types::{AttitudeSetpoint, InputFault, all_finite};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector2, Vector3};

/// Gravity [m/s^2], along +z of NED (ARCHITECTURE.md, *Conventions*).
pub const GRAVITY: f64 = 9.81;

/// PX4's floor on the minimum thrust (`setThrustLimits`): always enough thrust-vector length
/// to infer an attitude from.
pub const THRUST_MIN_FLOOR: f64 = 1e-3;

/// The largest accepted `tilt_max` \[rad\]: 89 deg, the top of PX4's `MPC_TILTMAX_AIR` range
/// (the collective divides by the cosine of the tilt).
pub const TILT_MAX_LIMIT: f64 = 89.0 * core::f64::consts::PI / 180.0;

/// PX4's `FLT_EPSILON`, the squared-norm threshold below which a vector has no direction
/// ([`limit_tilt`], [`body_z_to_attitude`]).
pub const DIRECTION_EPSILON: f64 = 1.192_092_9e-7;

/// `|z_b,z|` below which [`body_z_to_attitude`] treats the thrust as horizontal (PX4's value).
pub const HORIZONTAL_THRUST_EPSILON: f64 = 1e-6;

/// Below this magnitude [m/s] [`constrain_xy`] treats a vector as zero, or two vectors as
/// equal (PX4's value).
pub const CONSTRAIN_XY_EPSILON: f64 = 1e-3;

/// Gains and limits of the position loop. Vector gains are per NED axis: x and y are the
/// horizontal gains (PX4 sets both from one parameter; keep them equal), z the vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PositionConfig<T: Real> {
    /// Position P gain [1/s]: (m/s of velocity setpoint) per m of error. PX4 `MPC_XY_P`,
    /// `MPC_Z_P`. Finite, >= 0.
    pub gain_pos_p: Vector3<T>,
    /// Velocity P gain [1/s]: (m/s^2) per (m/s) of error. PX4 `MPC_XY_VEL_P_ACC`,
    /// `MPC_Z_VEL_P_ACC`. Finite, >= 0, and x > 0 (the horizontal anti-windup gain is
    /// `2 / gain_vel_p.x`).
    pub gain_vel_p: Vector3<T>,
    /// Velocity I gain [1/s^2]: (m/s^2) per m of integrated velocity error. PX4
    /// `MPC_XY_VEL_I_ACC`, `MPC_Z_VEL_I_ACC`. Finite, >= 0.
    pub gain_vel_i: Vector3<T>,
    /// Velocity D gain [-]: (m/s^2) per (m/s^2) of measured acceleration. PX4
    /// `MPC_XY_VEL_D_ACC`, `MPC_Z_VEL_D_ACC`. Finite, >= 0.
    pub gain_vel_d: Vector3<T>,
    /// Horizontal speed limit [m/s], PX4 `MPC_XY_VEL_MAX`. Finite, >= 0.
    pub vel_max_xy: T,
    /// Ascent speed limit [m/s] (NED -z), PX4 `MPC_Z_VEL_MAX_UP`. Finite, >= 0.
    pub vel_max_up: T,
    /// Descent speed limit [m/s] (NED +z), PX4 `MPC_Z_VEL_MAX_DN`. Finite, >= 0.
    pub vel_max_down: T,
    /// Largest tilt of the thrust from vertical \[rad\], PX4 `MPC_TILTMAX_AIR` (in degrees
    /// there). In `[0, 89 deg]`.
    pub tilt_max: T,
    /// Normalized collective thrust that hovers, PX4 `MPC_THR_HOVER` (its estimator off). In
    /// `(0, 1]`.
    pub hover_thrust: T,
    /// Minimum normalized collective, PX4 `MPC_THR_MIN`; at least [`THRUST_MIN_FLOOR`] is
    /// used, as PX4 does. In `[0, 1]`.
    pub thrust_min: T,
    /// Maximum normalized collective, PX4 `MPC_THR_MAX`. In `[max(thrust_min, 1e-3), 1]`.
    pub thrust_max: T,
    /// Normalized horizontal thrust kept when the vertical saturates, PX4 `MPC_THR_XY_MARG`.
    /// In `[0, thrust_max]`.
    pub thrust_xy_margin: T,
}

impl<T: Real> PositionConfig<T> {
    /// PX4's defaults (identical in v1.13, v1.14 and v1.15):
    ///
    /// | field | value | PX4 parameter |
    /// |---|---|---|
    /// | `gain_pos_p` | (0.95, 0.95, 1.0) 1/s | `MPC_XY_P`, `MPC_Z_P` |
    /// | `gain_vel_p` | (1.8, 1.8, 4.0) 1/s | `MPC_XY_VEL_P_ACC`, `MPC_Z_VEL_P_ACC` |
    /// | `gain_vel_i` | (0.4, 0.4, 2.0) 1/s^2 | `MPC_XY_VEL_I_ACC`, `MPC_Z_VEL_I_ACC` |
    /// | `gain_vel_d` | (0.2, 0.2, 0.0) | `MPC_XY_VEL_D_ACC`, `MPC_Z_VEL_D_ACC` |
    /// | `vel_max_xy` | 12 m/s | `MPC_XY_VEL_MAX` |
    /// | `vel_max_up` | 3 m/s | `MPC_Z_VEL_MAX_UP` |
    /// | `vel_max_down` | 1.5 m/s | `MPC_Z_VEL_MAX_DN` |
    /// | `tilt_max` | 45 deg | `MPC_TILTMAX_AIR` |
    /// | `hover_thrust` | 0.5 | `MPC_THR_HOVER` |
    /// | `thrust_min` | 0.12 | `MPC_THR_MIN` |
    /// | `thrust_max` | 1.0 | `MPC_THR_MAX` |
    /// | `thrust_xy_margin` | 0.3 | `MPC_THR_XY_MARG` |
    pub fn px4_default() -> Self {
        Self {
            gain_pos_p: Vector3::new(lit(0.95), lit(0.95), lit(1.0)),
            gain_vel_p: Vector3::new(lit(1.8), lit(1.8), lit(4.0)),
            gain_vel_i: Vector3::new(lit(0.4), lit(0.4), lit(2.0)),
            gain_vel_d: Vector3::new(lit(0.2), lit(0.2), T::zero()),
            vel_max_xy: lit(12.0),
            vel_max_up: lit(3.0),
            vel_max_down: lit(1.5),
            tilt_max: lit(45f64.to_radians()),
            hover_thrust: lit(0.5),
            thrust_min: lit(0.12),
            thrust_max: T::one(),
            thrust_xy_margin: lit(0.3),
        }
    }

    /// PX4's defaults with the ANT-X hover thrust `m g / (4 T_max)` = 0.24 kg * 9.81 m/s^2 /
    /// (4 * 1.47 N) = 0.4004.
    pub fn antx() -> Self {
        Self {
            hover_thrust: lit(0.24 * GRAVITY / (4.0 * 1.47)),
            ..Self::px4_default()
        }
    }

    /// An error naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::non_negative3("position.gain_pos_p", &self.gain_pos_p)?;
        check::non_negative3("position.gain_vel_p", &self.gain_vel_p)?;
        check::positive("position.gain_vel_p", Some(0), self.gain_vel_p.x)?;
        check::non_negative3("position.gain_vel_i", &self.gain_vel_i)?;
        check::non_negative3("position.gain_vel_d", &self.gain_vel_d)?;
        check::non_negative("position.vel_max_xy", None, self.vel_max_xy)?;
        check::non_negative("position.vel_max_up", None, self.vel_max_up)?;
        check::non_negative("position.vel_max_down", None, self.vel_max_down)?;
        check::in_range("position.tilt_max", self.tilt_max, 0.0, TILT_MAX_LIMIT)?;
        check::positive("position.hover_thrust", None, self.hover_thrust)?;
        check::in_range("position.hover_thrust", self.hover_thrust, 0.0, 1.0)?;
        check::in_range("position.thrust_min", self.thrust_min, 0.0, 1.0)?;
        let thrust_min = to_f64(self.effective_thrust_min());
        check::in_range("position.thrust_max", self.thrust_max, thrust_min, 1.0)?;
        let thrust_max = to_f64(self.thrust_max);
        check::in_range(
            "position.thrust_xy_margin",
            self.thrust_xy_margin,
            0.0,
            thrust_max,
        )
    }

    /// The minimum thrust in force: `max(thrust_min, 1e-3)` (PX4 `setThrustLimits`).
    pub fn effective_thrust_min(&self) -> T {
        self.thrust_min.max(lit(THRUST_MIN_FLOOR))
    }
}

/// Where the vehicle is asked to be. All NED, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PositionSetpoint<T: Real> {
    /// Position setpoint \[m\], NED (z negative above the origin).
    pub position_ned: Vector3<T>,
    /// Velocity feed-forward [m/s], NED, added to the position P output; zero = off.
    pub velocity_ff_ned: Vector3<T>,
    /// Acceleration feed-forward [m/s^2], NED, added to the velocity PID output; zero = off.
    pub acceleration_ff_ned: Vector3<T>,
    /// Yaw setpoint \[rad\] (ZYX heading, from north towards east).
    pub yaw: T,
}

impl<T: Real> PositionSetpoint<T> {
    /// Hold `position_ned` \[m\] with heading `yaw` \[rad\], no feed-forward.
    pub fn hold(position_ned: Vector3<T>, yaw: T) -> Self {
        Self {
            position_ned,
            velocity_ff_ned: Vector3::zeros(),
            acceleration_ff_ned: Vector3::zeros(),
            yaw,
        }
    }
}

/// What the estimator gives the position loop. All NED, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PositionMeasurement<T: Real> {
    /// Position \[m\], NED.
    pub position_ned: Vector3<T>,
    /// Velocity [m/s], NED.
    pub velocity_ned: Vector3<T>,
    /// Kinematic acceleration [m/s^2], NED, the derivative of the measured velocity (PX4
    /// `vel_dot`, gravity not included), for the D term; zero when unavailable.
    pub acceleration_ned: Vector3<T>,
}

impl<T: Real> PositionMeasurement<T> {
    /// Position and velocity, no acceleration estimate (the D term sees zero).
    pub fn new(position_ned: Vector3<T>, velocity_ned: Vector3<T>) -> Self {
        Self {
            position_ned,
            velocity_ned,
            acceleration_ned: Vector3::zeros(),
        }
    }
}

/// What one tick of the position loop gives: the attitude and thrust command and what a log
/// needs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PositionOutput<T: Real> {
    /// Attitude setpoint, body (FRD) -> NED: body z along `-thrust_ned`, heading `yaw_sp`.
    pub q_d: UnitQuaternion<T>,
    /// Normalized collective thrust `|thrust_ned|` (>= 0; 1 = every motor at full thrust).
    pub collective_thrust: T,
    /// Normalized thrust vector, NED (hover: `(0, 0, -hover_thrust)`), PX4 `thrust`.
    pub thrust_ned: Vector3<T>,
    /// Velocity setpoint after the limits [m/s], NED.
    pub velocity_sp: Vector3<T>,
    /// Acceleration setpoint before the thrust limits [m/s^2], NED (PID + feed-forward).
    pub acceleration_sp: Vector3<T>,
    /// Yaw setpoint in force \[rad\].
    pub yaw_sp: T,
    /// Velocity integrator after this step [m/s^2], NED.
    pub integral: Vector3<T>,
    /// Input problems of this tick.
    pub fault: InputFault,
}

impl<T: Real> PositionOutput<T> {
    /// The attitude setpoint for a cascade: `q_d`, no yaw-rate feed-forward.
    pub fn attitude_setpoint(&self) -> AttitudeSetpoint<T> {
        AttitudeSetpoint::hold(self.q_d)
    }
}

/// Complete internal state of the position loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PositionState<T: Real> {
    /// Velocity integrator [m/s^2], NED (PX4 `_vel_int`).
    pub integral: Vector3<T>,
    /// The last attitude setpoint (held on a faulty tick; its hemisphere picks the sign of
    /// the next one).
    pub q_d: UnitQuaternion<T>,
    /// The last thrust vector (normalized, NED).
    pub thrust_ned: Vector3<T>,
    /// The last velocity setpoint [m/s].
    pub velocity_sp: Vector3<T>,
    /// The last acceleration setpoint [m/s^2].
    pub acceleration_sp: Vector3<T>,
    /// The last valid yaw setpoint \[rad\].
    pub yaw_sp: T,
}

impl<T: Real> PositionState<T> {
    /// Integrator zero, level, hovering at `hover_thrust`, yaw 0.
    pub fn hover(hover_thrust: T) -> Self {
        Self {
            integral: Vector3::zeros(),
            q_d: UnitQuaternion::identity(),
            thrust_ned: Vector3::new(T::zero(), T::zero(), -hover_thrust),
            velocity_sp: Vector3::zeros(),
            acceleration_sp: Vector3::zeros(),
            yaw_sp: T::zero(),
        }
    }
}

/// PX4's position controller; see the module docs.
#[derive(Debug, Clone)]
pub struct PositionController<T: Real> {
    config: PositionConfig<T>,
    period: SamplePeriod<T>,
    state: PositionState<T>,
}

/// The result of the arithmetic of one step, before it is committed.
struct StepResult<T: Real> {
    velocity_sp: Vector3<T>,
    acceleration_sp: Vector3<T>,
    thrust_ned: Vector3<T>,
    integral: Vector3<T>,
}

impl<T: Real> PositionController<T> {
    /// Build from a validated config, stepped every `period`; starts hovering level with the
    /// integrator at zero.
    pub fn new(config: PositionConfig<T>, period: SamplePeriod<T>) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            period,
            state: PositionState::hover(config.hover_thrust),
        })
    }

    /// The config.
    pub fn config(&self) -> &PositionConfig<T> {
        &self.config
    }

    /// The sample period.
    pub fn period(&self) -> SamplePeriod<T> {
        self.period
    }

    /// Retune in flight: validate and keep the state. A new hover thrust moves the vertical
    /// integrator so that the last acceleration setpoint still gives the same thrust (PX4
    /// `updateHoverThrust`): `i_z += (a_z - g) h_old / h_new + g - a_z`.
    pub fn set_config(&mut self, config: PositionConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        let (h_old, h_new) = (self.config.hover_thrust, config.hover_thrust);
        if h_new != h_old {
            let g: T = lit(GRAVITY);
            let a_z = self.state.acceleration_sp.z;
            let i_z = self.state.integral.z + (a_z - g) * h_old / h_new + g - a_z;
            if i_z.is_finite() {
                self.state.integral.z = i_z;
            }
        }
        self.config = config;
        Ok(())
    }

    fn output(&self, fault: InputFault) -> PositionOutput<T> {
        let s = &self.state;
        PositionOutput {
            q_d: s.q_d,
            collective_thrust: s.thrust_ned.norm(),
            thrust_ned: s.thrust_ned,
            velocity_sp: s.velocity_sp,
            acceleration_sp: s.acceleration_sp,
            yaw_sp: s.yaw_sp,
            integral: s.integral,
            fault,
        }
    }

    fn hold(&self, fault: InputFault) -> PositionOutput<T> {
        self.output(InputFault {
            held: true,
            ..fault
        })
    }

    /// Steps 1 to 7 of the module docs.
    fn compute(
        &self,
        meas: &PositionMeasurement<T>,
        position_sp: &Vector3<T>,
        velocity_ff: &Vector3<T>,
        acceleration_ff: &Vector3<T>,
    ) -> StepResult<T> {
        let c = &self.config;
        let zero = T::zero();
        let g: T = lit(GRAVITY);
        let hover = c.hover_thrust;
        let thrust_min = c.effective_thrust_min();
        let thrust_max = c.thrust_max;

        // 1. Position P, P part first within the horizontal limit.
        let vel_p = (position_sp - meas.position_ned).component_mul(&c.gain_pos_p);
        let vel_xy = constrain_xy(&vel_p.xy(), &velocity_ff.xy(), c.vel_max_xy);
        let vel_z = (vel_p.z + velocity_ff.z).clamp(-c.vel_max_up, c.vel_max_down);
        let velocity_sp = Vector3::new(vel_xy.x, vel_xy.y, vel_z);

        // 2. Velocity PID, derivative on the measured acceleration.
        let mut vel_err = velocity_sp - meas.velocity_ned;
        let acceleration_sp = vel_err.component_mul(&c.gain_vel_p) + self.state.integral
            - meas.acceleration_ned.component_mul(&c.gain_vel_d)
            + acceleration_ff;

        // 3. Acceleration -> thrust.
        let mut thrust = acceleration_to_thrust(&acceleration_sp, hover, c.tilt_max, thrust_min);

        // 4. Vertical anti-windup on the unsaturated thrust.
        if (thrust.z >= -thrust_min && vel_err.z >= zero)
            || (thrust.z <= -thrust_max && vel_err.z <= zero)
        {
            vel_err.z = zero;
        }

        // 5. Vertical priority with a horizontal margin.
        let xy_norm = thrust.xy().norm();
        let max2 = thrust_max * thrust_max;
        let kept_xy = xy_norm.min(c.thrust_xy_margin);
        let z_max = (max2 - kept_xy * kept_xy).max(zero).sqrt();
        thrust.z = thrust.z.max(-z_max);
        let xy_max = (max2 - thrust.z * thrust.z).max(zero).sqrt();
        if xy_norm > xy_max {
            // xy_norm > xy_max >= 0, so the division is safe.
            let scale = xy_max / xy_norm;
            thrust.x *= scale;
            thrust.y *= scale;
        }

        // 6. Horizontal tracking anti-reset-windup, only while saturated.
        let produced_xy = thrust.xy() * (g / hover);
        let demanded_xy = acceleration_sp.xy();
        if demanded_xy.norm_squared() > produced_xy.norm_squared() {
            let arw_gain = lit::<T>(2.0) / c.gain_vel_p.x;
            let correction = (demanded_xy - produced_xy) * arw_gain;
            vel_err.x -= correction.x;
            vel_err.y -= correction.y;
        }

        // 7. Integrate; the vertical integrator is limited to +-g.
        let mut integral =
            self.state.integral + vel_err.component_mul(&c.gain_vel_i) * self.period.dt();
        integral.z = integral.z.clamp(-g, g);

        StepResult {
            velocity_sp,
            acceleration_sp,
            thrust_ned: thrust,
            integral,
        }
    }
}

impl<T: Real> Controller<T> for PositionController<T> {
    type Measurement = PositionMeasurement<T>;
    type Setpoint = PositionSetpoint<T>;
    type Output = PositionOutput<T>;
    type State = PositionState<T>;

    fn step(
        &mut self,
        meas: &PositionMeasurement<T>,
        sp: &PositionSetpoint<T>,
    ) -> PositionOutput<T> {
        let mut fault = InputFault {
            attitude: !all_finite(&meas.position_ned),
            rates: !(all_finite(&meas.velocity_ned) && all_finite(&meas.acceleration_ned)),
            setpoint: !all_finite(&sp.position_ned),
            held: false,
        };
        if fault.any() {
            return self.hold(fault);
        }
        let velocity_ff = if all_finite(&sp.velocity_ff_ned) {
            sp.velocity_ff_ned
        } else {
            fault.setpoint = true;
            Vector3::zeros()
        };
        let acceleration_ff = if all_finite(&sp.acceleration_ff_ned) {
            sp.acceleration_ff_ned
        } else {
            fault.setpoint = true;
            Vector3::zeros()
        };
        let yaw_sp = if sp.yaw.is_finite() {
            sp.yaw
        } else {
            fault.setpoint = true;
            self.state.yaw_sp
        };

        let r = self.compute(meas, &sp.position_ned, &velocity_ff, &acceleration_ff);
        let finite = all_finite(&r.velocity_sp)
            && all_finite(&r.acceleration_sp)
            && all_finite(&r.thrust_ned)
            && all_finite(&r.integral);
        if !finite {
            return self.hold(fault);
        }

        // 8. Attitude from the thrust direction and yaw, in the hemisphere of the last one.
        let (mut q_d, _) = thrust_to_attitude(&r.thrust_ned, yaw_sp);
        if q_d.quaternion().dot(self.state.q_d.quaternion()) < T::zero() {
            q_d = antipode(&q_d);
        }

        self.state = PositionState {
            integral: r.integral,
            q_d,
            thrust_ned: r.thrust_ned,
            velocity_sp: r.velocity_sp,
            acceleration_sp: r.acceleration_sp,
            yaw_sp,
        };
        self.output(fault)
    }

    fn state(&self) -> PositionState<T> {
        self.state
    }

    fn reset(&mut self, state: PositionState<T>) {
        self.state = state;
    }
}

/// Step 3 of the module docs: the thrust vector (normalized, NED) for the acceleration
/// setpoint `acc` [m/s^2], hover thrust `hover`, tilt limit `tilt_max` \[rad\] and minimum
/// thrust `thrust_min` (PX4 `_accelerationControl`).
fn acceleration_to_thrust<T: Real>(
    acc: &Vector3<T>,
    hover: T,
    tilt_max: T,
    thrust_min: T,
) -> Vector3<T> {
    let g: T = lit(GRAVITY);
    let body_z = unit_or(&Vector3::new(-acc.x, -acc.y, g), Vector3::z());
    let body_z = limit_tilt(&body_z, &Vector3::z(), tilt_max);
    // Collective that gives a_z along NED z, hover thrust for zero, then projected on the
    // (limited) body z axis. body_z.z >= cos(89 deg) > 0.
    let collective = ((acc.z * (hover / g) - hover) / body_z.z).min(-thrust_min);
    body_z * collective
}

/// PX4's `limitTilt`: `body_unit` rotated towards `world_unit`, in the plane of the two,
/// until the angle between them is at most `max_angle` \[rad\]. Both are unit vectors in the
/// same frame. A vector already within the limit is returned unchanged (see the module
/// docs); a vector (anti)parallel to `world_unit` is tilted towards +x, PX4's guard.
pub fn limit_tilt<T: Real>(
    body_unit: &Vector3<T>,
    world_unit: &Vector3<T>,
    max_angle: T,
) -> Vector3<T> {
    let dot = body_unit.dot(world_unit).clamp(-T::one(), T::one());
    let angle = dot.acos();
    if angle <= max_angle || !angle.is_finite() {
        return *body_unit;
    }
    let mut rejection = body_unit - world_unit * dot;
    if rejection.norm_squared() < lit(DIRECTION_EPSILON) {
        rejection.x = T::one();
    }
    let (sin, cos) = max_angle.sin_cos();
    world_unit * cos + unit_or(&rejection, Vector3::x()) * sin
}

/// PX4's `constrainXY`: `v0 + v1` limited to length `max` [same units], keeping `v0` (the
/// priority part) whole when it fits:
///
/// - `|v0 + v1| <= max`: `v0 + v1`;
/// - `|v0| >= max`: `v0` scaled to `max`;
/// - `v1 ~ v0` (within 1e-3): `v0` scaled to `max`;
/// - `v0 ~ 0` (below 1e-3): `v1` scaled to `max`;
/// - otherwise `v0 + s v1/|v1|` with `s > 0` such that the length is exactly `max`.
///
/// A zero vector "scaled to `max`" is zero (PX4 would divide by zero).
pub fn constrain_xy<T: Real>(v0: &Vector2<T>, v1: &Vector2<T>, max: T) -> Vector2<T> {
    let small: T = lit(CONSTRAIN_XY_EPSILON);
    let sum = v0 + v1;
    let n0 = v0.norm();
    if sum.norm() <= max {
        sum
    } else if n0 >= max || (v1 - v0).norm() < small {
        scaled2(v0, max)
    } else if n0 < small {
        scaled2(v1, max)
    } else {
        let n1 = v1.norm();
        if n1 <= T::zero() || !n1.is_finite() {
            return scaled2(&sum, max);
        }
        let u1 = v1 / n1;
        let m = u1.dot(v0);
        let c = v0.norm_squared() - max * max;
        let s = -m + (m * m - c).max(T::zero()).sqrt();
        v0 + u1 * s
    }
}

/// `v` with length `len`, or zero when `v` has no direction.
fn scaled2<T: Real>(v: &Vector2<T>, len: T) -> Vector2<T> {
    let n = v.norm();
    if n > T::zero() && n.is_finite() {
        v * (len / n)
    } else {
        Vector2::zeros()
    }
}

/// `v / |v|`, computed without overflow, or `fallback` when `v` is zero or not finite.
fn unit_or<T: Real>(v: &Vector3<T>, fallback: Vector3<T>) -> Vector3<T> {
    let m = v.amax();
    if m <= T::zero() || !m.is_finite() {
        return fallback;
    }
    let w = v / m;
    w / w.norm()
}

/// PX4's `thrustToAttitude`: the attitude whose body z axis points against the thrust
/// vector `thrust_ned` (normalized or N, NED) with heading `yaw` \[rad\]
/// ([`body_z_to_attitude`] of `-thrust_ned`), and the collective `|thrust_ned|` (0 when not
/// finite).
pub fn thrust_to_attitude<T: Real>(thrust_ned: &Vector3<T>, yaw: T) -> (UnitQuaternion<T>, T) {
    let q = body_z_to_attitude(&-thrust_ned, yaw);
    let collective = if all_finite(thrust_ned) {
        thrust_ned.norm()
    } else {
        T::zero()
    };
    (q, collective)
}

/// PX4's `bodyzToAttitude`: the attitude (body FRD -> NED) whose body z axis is along
/// `body_z_ned` and whose body x axis is the heading `yaw` \[rad\] projected orthogonally to
/// it: `x_b = y_c x z_b / |.|`, `y_c = (-sin yaw, cos yaw, 0)`, `y_b = z_b x x_b`. Corner cases,
/// as PX4:
///
/// - `|body_z_ned|^2 < 1.19e-7` (no direction): its z is set to 1 (level);
/// - body z pointing up (inverted, `z_b,z < 0`): `x_b` is negated, so the nose stays on the
///   heading while upside down;
/// - thrust horizontal (`|z_b,z| < 1e-6`): `x_b` is NED down and the yaw is not used.
///
/// A non-finite `body_z_ned` is treated as zero (level) and a non-finite `yaw` as 0. The
/// quaternion is PX4's representative of the rotation: `w > 0` when the trace of the matrix
/// is positive, else the component of the largest diagonal element positive.
pub fn body_z_to_attitude<T: Real>(body_z_ned: &Vector3<T>, yaw: T) -> UnitQuaternion<T> {
    let mut z = if all_finite(body_z_ned) {
        *body_z_ned
    } else {
        Vector3::zeros()
    };
    let yaw = if yaw.is_finite() { yaw } else { T::zero() };
    if z.norm_squared() < lit(DIRECTION_EPSILON) {
        z.z = T::one();
    }
    let z = unit_or(&z, Vector3::z());
    let (sin_yaw, cos_yaw) = yaw.sin_cos();
    let y_c = Vector3::new(-sin_yaw, cos_yaw, T::zero());
    let mut x = y_c.cross(&z);
    if z.z < T::zero() {
        x = -x;
    }
    if z.z.abs() < lit(HORIZONTAL_THRUST_EPSILON) {
        x = Vector3::z();
    }
    // |y_c x z| >= |z_z| >= 1e-6 here, or x is NED down.
    let x = unit_or(&x, Vector3::z());
    let y = z.cross(&x);
    quaternion_from_dcm(&Matrix3::from_columns(&[x, y, z]))
}

/// The quaternion of a rotation matrix (columns: body axes in NED), by PX4's rule: from the
/// trace when it is positive (`w > 0`), else from the largest diagonal element (that
/// component positive). Renormalized; identity if the matrix is degenerate.
fn quaternion_from_dcm<T: Real>(r: &Matrix3<T>) -> UnitQuaternion<T> {
    let half: T = lit(0.5);
    let one = T::one();
    let trace = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    let q = if trace > T::zero() {
        let s = (trace + one).sqrt();
        let f = half / s;
        Quaternion::new(
            s * half,
            (r[(2, 1)] - r[(1, 2)]) * f,
            (r[(0, 2)] - r[(2, 0)]) * f,
            (r[(1, 0)] - r[(0, 1)]) * f,
        )
    } else {
        let mut i = 0;
        for k in 1..3 {
            if r[(k, k)] > r[(i, i)] {
                i = k;
            }
        }
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        let s = (r[(i, i)] - r[(j, j)] - r[(k, k)] + one)
            .max(T::zero())
            .sqrt();
        if s <= T::zero() || !s.is_finite() {
            return UnitQuaternion::identity();
        }
        let f = half / s;
        let mut v = [T::zero(); 3];
        v[i] = s * half;
        v[j] = (r[(i, j)] + r[(j, i)]) * f;
        v[k] = (r[(k, i)] + r[(i, k)]) * f;
        Quaternion::new((r[(k, j)] - r[(j, k)]) * f, v[0], v[1], v[2])
    };
    safe_normalize(&q).unwrap_or_else(UnitQuaternion::identity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dcm_conversion_round_trips_in_every_branch() {
        // Rotations by 0.3, 2.5 (trace < 0) and pi about each axis and a mixed axis.
        let axes = [
            Vector3::x_axis(),
            Vector3::y_axis(),
            Vector3::z_axis(),
            nalgebra::Unit::try_new(Vector3::new(1.0, -2.0, 0.5), 1e-12).unwrap(),
        ];
        for axis in axes {
            for angle in [0.3, 2.5, core::f64::consts::PI] {
                let q = UnitQuaternion::from_axis_angle(&axis, angle);
                let r = quaternion_from_dcm(&q.to_rotation_matrix().into_inner());
                assert!(r.angle_to(&q) < 1e-12, "{axis:?} {angle}");
            }
        }
    }
}
