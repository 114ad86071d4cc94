//! PX4's older multicopter attitude law (the rotation-matrix law of `mc_att_control` up to
//! v1.7), for replaying logs of that firmware. Not hybrid-core's baseline: the baseline is
//! the quaternion law of v1.8 on. Cited at PX4 v1.6.2, `src/modules/mc_att_control/
//! mc_att_control_main.cpp`, `control_attitude()` (identical from v1.5.1 to v1.6.5; see
//! `docs/design/px4-attitude-versions.md`).
//!
//! With `R` and `R_sp` the body -> NED matrices of the attitude and its setpoint and `z`,
//! `z_sp` their body z axes in NED:
//! 1. tilt: `e = R^T (z x z_sp)`; for `|e| > 0` the error is the axis times the *angle*
//!    `atan2(|e|, z . z_sp)` (not `2 sin(angle/2)`), and `R_rp` is `R` turned by that tilt;
//! 2. yaw: `e_z = yaw_w atan2((x_rp x x_sp) . z_sp, x_rp . x_sp)` with `yaw_w = R_sp(2,2)^2`,
//!    the squared cosine of the *desired* tilt (x = the body x axis in NED);
//! 3. beyond 90 deg of tilt error (`z . z_sp < 0`) the error blends towards the direct
//!    rotation `2 sgn(w) imag(quat(R^T R_sp))` with weight `(z . z_sp)^2 yaw_w`;
//! 4. `omega_sp = att_p (.) e`, `att_p = (MC_ROLL_P 0.2 / MC_ROLL_TC, MC_PITCH_P 0.2 /
//!    MC_PITCH_TC, MC_YAW_P)`, clamped per axis;
//! 5. *after* the clamp, `omega_z += yaw_sp_move_rate yaw_w MC_YAW_FF`.
//!
//! Unlike PX4, the quaternions are normalized first (logged ones are unit to f32
//! precision). The VTOL-only weather-vane yaw clamp and tailsitter recovery are left out.

use hybrid_core::Real;
use hybrid_core::nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Gains and limits of the legacy law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegacyConfig<T: Real> {
    /// `att_p` per axis [1/s]: roll and pitch already scaled by `0.2 / MC_*_TC`.
    pub att_p: Vector3<T>,
    /// The clamp per axis [rad/s] (`MC_*RATE_MAX`, or the auto limits in velocity or auto
    /// modes without manual control).
    pub rate_limit: Vector3<T>,
    /// `MC_YAW_FF` (dimensionless).
    pub yaw_ff: T,
}

/// What the legacy law computes in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegacyOutput<T: Real> {
    /// Body-rate setpoint [rad/s].
    pub rate_sp_b: Vector3<T>,
    /// The yaw weight `R_sp(2,2)^2` it used.
    pub yaw_weight: T,
}

/// One tick of the legacy law: attitude `q` and setpoint `q_d` (body -> NED, normalized
/// here), the setpoint's `yaw_sp_move_rate` [rad/s]. `None` when an input is not finite or
/// not a rotation.
pub fn legacy_rate_setpoint<T: Real>(
    q: &UnitQuaternion<T>,
    q_d: &UnitQuaternion<T>,
    yaw_sp_move_rate: T,
    config: &LegacyConfig<T>,
) -> Option<LegacyOutput<T>> {
    let q = hybrid_core::quat::renormalize(q)?;
    let q_d = hybrid_core::quat::renormalize(q_d)?;
    let r = q.to_rotation_matrix().into_inner();
    let r_sp = q_d.to_rotation_matrix().into_inner();
    let z = r.column(2).into_owned();
    let z_sp = r_sp.column(2).into_owned();
    let mut e = r.transpose() * z.cross(&z_sp);
    let sin_tilt = e.norm();
    let cos_tilt = z.dot(&z_sp);
    let yaw_w = r_sp[(2, 2)] * r_sp[(2, 2)];
    let r_rp = if sin_tilt > T::zero() {
        let axis = e / sin_tilt;
        e = axis * sin_tilt.atan2(cos_tilt);
        let cp = hybrid_core::quat::skew(&axis);
        r * (Matrix3::identity() + cp * sin_tilt + cp * cp * (T::one() - cos_tilt))
    } else {
        r
    };
    let x_sp = r_sp.column(0).into_owned();
    let x_rp = r_rp.column(0).into_owned();
    e.z = x_rp.cross(&x_sp).dot(&z_sp).atan2(x_rp.dot(&x_sp)) * yaw_w;
    if cos_tilt < T::zero() {
        let direct = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            r.transpose() * r_sp,
        ));
        let two: T = nalgebra_lit(2.0);
        let sign = if direct.w >= T::zero() {
            T::one()
        } else {
            -T::one()
        };
        let e_direct = direct.imag() * (two * sign);
        let direct_w = cos_tilt * cos_tilt * yaw_w;
        e = e * (T::one() - direct_w) + e_direct * direct_w;
    }
    let mut rate = config.att_p.component_mul(&e);
    for i in 0..3 {
        rate[i] = rate[i].clamp(-config.rate_limit[i], config.rate_limit[i]);
    }
    if yaw_sp_move_rate.is_finite() {
        rate.z += yaw_sp_move_rate * yaw_w * config.yaw_ff;
    }
    rate.iter().all(|v| v.is_finite()).then_some(LegacyOutput {
        rate_sp_b: rate,
        yaw_weight: yaw_w,
    })
}

fn nalgebra_lit<T: Real>(x: f64) -> T {
    hybrid_core::nalgebra::convert(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybrid_core::quat::from_euler_zyx;

    fn config() -> LegacyConfig<f64> {
        LegacyConfig {
            att_p: Vector3::new(6.5, 6.0, 4.0),
            rate_limit: Vector3::repeat(10.0),
            yaw_ff: 0.5,
        }
    }

    #[test]
    fn a_pure_roll_error_gives_the_angle_times_the_gain() {
        // Level setpoint, body rolled by 0.3 rad: the tilt error is -0.3 rad about body x
        // (the angle itself, not 2 sin(0.15) = 0.2989), no yaw.
        let q = from_euler_zyx(0.3, 0.0, 0.0);
        let q_d = UnitQuaternion::identity();
        let out = legacy_rate_setpoint(&q, &q_d, 0.0, &config()).expect("finite");
        assert!(
            (out.rate_sp_b.x + 6.5 * 0.3).abs() < 1e-12,
            "{:?}",
            out.rate_sp_b
        );
        assert!(out.rate_sp_b.y.abs() < 1e-12 && out.rate_sp_b.z.abs() < 1e-12);
        assert_eq!(out.yaw_weight, 1.0);
    }

    #[test]
    fn the_yaw_error_is_weighted_by_the_desired_tilt() {
        // Setpoint pitched 20 deg; the body is the setpoint turned by -0.2 rad about its own
        // z axis (same thrust axis, no tilt error): e_z = 0.2 cos^2(20 deg).
        let pitch = 20f64.to_radians();
        let q_d = from_euler_zyx(0.0, pitch, 0.3);
        let q = q_d * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.2);
        let out = legacy_rate_setpoint(&q, &q_d, 0.0, &config()).expect("finite");
        let w = pitch.cos().powi(2);
        assert!((out.yaw_weight - w).abs() < 1e-12);
        assert!(
            (out.rate_sp_b.z - 4.0 * 0.2 * w).abs() < 1e-9,
            "{:?}",
            out.rate_sp_b
        );
        assert!(out.rate_sp_b.x.abs() < 1e-9 && out.rate_sp_b.y.abs() < 1e-9);
    }

    #[test]
    fn the_feed_forward_comes_after_the_clamp() {
        let q = from_euler_zyx(0.0, 0.0, 0.0);
        let q_d = from_euler_zyx(0.0, 0.0, 1.5);
        let mut c = config();
        c.rate_limit = Vector3::repeat(1.0);
        let out = legacy_rate_setpoint(&q, &q_d, 2.0, &c).expect("finite");
        // 4 x 1.5 = 6 clamped to 1, then + 2 x 1 x 0.5.
        assert!((out.rate_sp_b.z - 2.0).abs() < 1e-12, "{:?}", out.rate_sp_b);
    }

    #[test]
    fn a_tilt_error_beyond_90_deg_blends_towards_the_direct_rotation() {
        // Upside down about x (150 deg roll): cos = cos 150 deg < 0; yaw_w = 1 (level
        // setpoint); the direct error is 2 sin(75 deg) about x; the tilt error is 150 deg.
        let a = 150f64.to_radians();
        let q = from_euler_zyx(a, 0.0, 0.0);
        let q_d = UnitQuaternion::identity();
        let out = legacy_rate_setpoint(&q, &q_d, 0.0, &config()).expect("finite");
        let w = a.cos().powi(2);
        let expected = -(a * (1.0 - w) + 2.0 * (a / 2.0).sin() * w) * 6.5;
        let clamped = expected.clamp(-10.0, 10.0);
        assert!(
            (out.rate_sp_b.x - clamped).abs() < 1e-9,
            "{:?} vs {clamped}",
            out.rate_sp_b
        );
    }

    #[test]
    fn non_finite_inputs_give_none() {
        let bad = UnitQuaternion::new_unchecked(hybrid_core::nalgebra::Quaternion::new(
            f64::NAN,
            0.0,
            0.0,
            0.0,
        ));
        let id = UnitQuaternion::identity();
        assert!(legacy_rate_setpoint(&bad, &id, 0.0, &config()).is_none());
        assert!(legacy_rate_setpoint(&id, &bad, 0.0, &config()).is_none());
    }
}
