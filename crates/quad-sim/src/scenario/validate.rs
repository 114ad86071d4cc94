//! Validation of a [`ScenarioFile`] into a [`Scenario`]: every value checked, defaults filled
//! in, the error naming its key.

use super::file::*;
use crate::control::timing::Timing;
use crate::fields::{Problem, finite, from_config, non_negative, positive, problem, vector3};
use crate::model::quadrotor::Quadrotor;
use crate::model::sensors::{GyroNoise, SensorConfig};
use crate::setpoint::reference::AttitudeReference;
use crate::setpoint::trajectory::Trajectory;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::position::PositionConfig;
use hybrid_core::quat::{from_euler_zyx, safe_normalize};
use hybrid_core::reference::ReferenceFilterConfig;

pub(super) fn attitude(
    prefix: &str,
    euler_deg: Option<[f64; 3]>,
    quat: Option<[f64; 4]>,
    optional: bool,
) -> Result<UnitQuaternion<f64>, Problem> {
    match (euler_deg, quat) {
        (Some(_), Some(_)) => Err(problem(
            format!("{prefix}.attitude_euler_deg"),
            "give either attitude_euler_deg or attitude_quat_wxyz, not both",
        )),
        (Some(e), None) => {
            let e = vector3(&format!("{prefix}.attitude_euler_deg"), e)?;
            if e.y.abs() > 90.0 {
                return Err(problem(
                    format!("{prefix}.attitude_euler_deg[1]"),
                    format!("pitch must be in [-90, 90] deg (got {})", e.y),
                ));
            }
            Ok(from_euler_zyx(
                e.x.to_radians(),
                e.y.to_radians(),
                e.z.to_radians(),
            ))
        }
        (None, Some(q)) => {
            let field = format!("{prefix}.attitude_quat_wxyz");
            for (i, x) in q.iter().enumerate() {
                finite(&format!("{field}[{i}]"), *x)?;
            }
            safe_normalize(&Quaternion::new(q[0], q[1], q[2], q[3]))
                .ok_or_else(|| problem(field, "must not be zero"))
        }
        (None, None) if optional => Ok(UnitQuaternion::identity()),
        (None, None) => Err(problem(
            format!("{prefix}.attitude_euler_deg"),
            "missing: give attitude_euler_deg or attitude_quat_wxyz",
        )),
    }
}

pub(super) fn divider(field: &str, plant_hz: f64, loop_hz: f64) -> Result<u32, Problem> {
    positive(field, loop_hz)?;
    let ratio = plant_hz / loop_hz;
    let n = ratio.round();
    if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
        return Err(problem(
            field,
            format!(
                "must divide rates.plant_hz = {plant_hz} into a whole number of steps (got {loop_hz})"
            ),
        ));
    }
    Ok(n as u32)
}

pub(super) fn timing(file: &ScenarioFile) -> Result<Timing, Problem> {
    let r = &file.rates;
    positive("rates.plant_hz", r.plant_hz)?;
    if r.plant_hz.fract() != 0.0 || r.plant_hz > 1e6 {
        return Err(problem(
            "rates.plant_hz",
            format!(
                "must be a whole number of Hz up to 1e6 (got {})",
                r.plant_hz
            ),
        ));
    }
    let rate_divider = divider("rates.rate_loop_hz", r.plant_hz, r.rate_loop_hz)?;
    let attitude_divider = divider("rates.attitude_loop_hz", r.plant_hz, r.attitude_loop_hz)?;
    if attitude_divider % rate_divider != 0 {
        return Err(problem(
            "rates.attitude_loop_hz",
            format!(
                "must divide rates.rate_loop_hz = {} evenly (got {})",
                r.rate_loop_hz, r.attitude_loop_hz
            ),
        ));
    }
    let position_divider = divider("rates.position_loop_hz", r.plant_hz, r.position_loop_hz)?;
    let duration = positive("duration_s", file.duration_s)?;
    let steps = (duration * r.plant_hz).round();
    if steps > 1e10 {
        return Err(problem(
            "duration_s",
            format!("too long: {steps} plant steps"),
        ));
    }
    Ok(Timing {
        plant_hz: r.plant_hz as u32,
        rate_divider,
        attitude_divider,
        position_divider,
        steps: steps as u64,
    })
}

pub(super) fn reference(spec: &ReferenceSpec) -> Result<AttitudeReference, Problem> {
    let q = attitude(
        "reference",
        spec.attitude_euler_deg,
        spec.attitude_quat_wxyz,
        false,
    )?;
    match spec.kind {
        ReferenceKind::Hold => {
            if spec.rate_amplitude_rad_s.is_some() || spec.rate_frequency_rad_s.is_some() {
                return Err(problem(
                    "reference.rate_amplitude_rad_s",
                    "only for kind = \"sinusoidal_rate\"",
                ));
            }
            Ok(AttitudeReference::Hold { q_d: q })
        }
        ReferenceKind::SinusoidalRate => {
            let a = spec
                .rate_amplitude_rad_s
                .ok_or_else(|| problem("reference.rate_amplitude_rad_s", "missing"))?;
            let f = spec
                .rate_frequency_rad_s
                .ok_or_else(|| problem("reference.rate_frequency_rad_s", "missing"))?;
            Ok(AttitudeReference::SinusoidalRate {
                q0: q,
                amplitude: vector3("reference.rate_amplitude_rad_s", a)?,
                frequency: positive("reference.rate_frequency_rad_s", f)?,
            })
        }
    }
}

pub(super) fn trajectory(t: &TrajectorySpec) -> Result<Trajectory, Problem> {
    let position = vector3("trajectory.position_ned_m", t.position_ned_m)?;
    let yaw = finite("trajectory.yaw_deg", t.yaw_deg.unwrap_or(0.0))?.to_radians();
    let at = non_negative("trajectory.step_time_s", t.step_time_s.unwrap_or(1.0))?;
    let only = |present: bool, key: &str, kinds: &[TrajectoryKind]| {
        if present && !kinds.contains(&t.kind) {
            Err(problem(
                format!("trajectory.{key}"),
                "not a parameter of this trajectory kind",
            ))
        } else {
            Ok(())
        }
    };
    use TrajectoryKind as K;
    only(t.target_ned_m.is_some(), "target_ned_m", &[K::PositionStep])?;
    only(t.target_yaw_deg.is_some(), "target_yaw_deg", &[K::YawStep])?;
    only(
        t.step_time_s.is_some(),
        "step_time_s",
        &[K::PositionStep, K::YawStep],
    )?;
    for (key, present) in [
        ("radius_m", t.radius_m.is_some()),
        ("angular_rate_rad_s", t.angular_rate_rad_s.is_some()),
        ("turns", t.turns.is_some()),
        ("hold_s", t.hold_s.is_some()),
        ("entry", t.entry.is_some()),
        ("feed_forward", t.feed_forward.is_some()),
    ] {
        only(present, key, &[K::Circle])?;
    }
    Ok(match t.kind {
        K::Hold => Trajectory::Hold { position, yaw },
        K::PositionStep => Trajectory::PositionStep {
            from: position,
            to: vector3(
                "trajectory.target_ned_m",
                t.target_ned_m
                    .ok_or_else(|| problem("trajectory.target_ned_m", "missing"))?,
            )?,
            yaw,
            at,
        },
        K::YawStep => Trajectory::YawStep {
            position,
            from: yaw,
            to: finite(
                "trajectory.target_yaw_deg",
                t.target_yaw_deg
                    .ok_or_else(|| problem("trajectory.target_yaw_deg", "missing"))?,
            )?
            .to_radians(),
            at,
        },
        K::Circle => Trajectory::Circle {
            centre: position,
            radius: positive(
                "trajectory.radius_m",
                t.radius_m
                    .ok_or_else(|| problem("trajectory.radius_m", "missing"))?,
            )?,
            rate: positive(
                "trajectory.angular_rate_rad_s",
                t.angular_rate_rad_s
                    .ok_or_else(|| problem("trajectory.angular_rate_rad_s", "missing"))?,
            )?,
            turns: positive("trajectory.turns", t.turns.unwrap_or(1.0))?,
            hold: non_negative("trajectory.hold_s", t.hold_s.unwrap_or(1.0))?,
            entry: t.entry.unwrap_or_default(),
            yaw,
            feed_forward: t.feed_forward.unwrap_or(false),
        },
    })
}

pub(super) fn position_control(
    spec: PositionControlSpec,
    quad: &Quadrotor,
) -> Result<PositionConfig<f64>, Problem> {
    let mut c = PositionConfig::px4_default();
    c.hover_thrust = quad.params.hover_thrust();
    let set = |field: &mut Vector3<f64>, key: &str, v: Option<[f64; 3]>| -> Result<(), Problem> {
        if let Some(v) = v {
            *field = vector3(&format!("position_control.{key}"), v)?;
        }
        Ok(())
    };
    set(&mut c.gain_pos_p, "pos_p", spec.pos_p)?;
    set(&mut c.gain_vel_p, "vel_p", spec.vel_p)?;
    set(&mut c.gain_vel_i, "vel_i", spec.vel_i)?;
    set(&mut c.gain_vel_d, "vel_d", spec.vel_d)?;
    if let Some(t) = spec.tilt_max_deg {
        c.tilt_max = finite("position_control.tilt_max_deg", t)?.to_radians();
    }
    if let Some(h) = spec.hover_thrust {
        c.hover_thrust = h;
    }
    c.validate()
        .map_err(|e| from_config("position_control", e))?;
    Ok(c)
}

pub(super) fn filter_config(f: &FilterSpec) -> Result<ReferenceFilterConfig<f64>, Problem> {
    let mut c = ReferenceFilterConfig::thesis();
    c.natural_frequency = positive(
        "attitude_filter.natural_frequency_rad_s",
        f.natural_frequency_rad_s,
    )?;
    c.damping = non_negative("attitude_filter.damping", f.damping)?;
    c.discretization = f.discretization;
    Ok(c)
}

pub(super) fn sensors(spec: &NoiseSpec, timing: &Timing) -> Result<SensorConfig, Problem> {
    let mut cfg = SensorConfig::default();
    if let Some(a) = spec.attitude {
        cfg.attitude = a.noise()?;
        let delay = non_negative("noise.attitude.delay_s", a.delay_s().unwrap_or(0.0))?;
        let steps = delay * f64::from(timing.plant_hz);
        if steps > 1e6 {
            return Err(problem(
                "noise.attitude.delay_s",
                format!(
                    "must be at most 1000000 plant steps ({} s at {} Hz; got {delay})",
                    1e6 * timing.dt(),
                    timing.plant_hz
                ),
            ));
        }
        if (steps - steps.round()).abs() > 1e-6 {
            return Err(problem(
                "noise.attitude.delay_s",
                format!(
                    "must be a whole number of plant steps of {} s (got {delay})",
                    timing.dt()
                ),
            ));
        }
        cfg.attitude_delay_steps = steps.round() as usize;
    }
    if let Some(g) = spec.gyro {
        cfg.gyro = GyroNoise {
            sigma: non_negative("noise.gyro.sigma_rad_s", g.sigma_rad_s)?,
            bias: vector3("noise.gyro.bias_rad_s", g.bias_rad_s)?,
            bias_walk: non_negative(
                "noise.gyro.bias_walk_rad_s_sqrt_s",
                g.bias_walk_rad_s_sqrt_s,
            )?,
        };
    }
    if let Some(p) = spec.position {
        cfg.position_sigma = (
            non_negative("noise.position.sigma_m", p.sigma_m)?,
            non_negative("noise.position.velocity_sigma_m_s", p.velocity_sigma_m_s)?,
        );
    }
    if let Some(fc) = spec.angular_accel_cutoff_hz {
        cfg.alpha_cutoff_hz = non_negative("noise.angular_accel_cutoff_hz", fc)?;
    }
    Ok(cfg)
}
