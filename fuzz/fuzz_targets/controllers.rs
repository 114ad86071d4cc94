//! The controller steps, generic over the scalar: a choice of controller, then up to 64
//! ticks of measurements and setpoints made of arbitrary bit patterns (NaN, infinities,
//! subnormals, 1e300, zero quaternions). Every output must be finite, the saturated ones
//! within their limits: the core never panics and never emits a NaN or infinite command.

use arbitrary::Unstructured;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{
    AntxHybridPid, AntxHybridPidConfig, AttitudeConfig, AttitudeLaw, AttitudeSetpoint, Cascade,
    CascadeConfig, Controller, HybridPidLikeConfig, HybridPidLikeLaw, MayhewConfig, MayhewLaw,
    Measurement, PositionConfig, PositionController, PositionMeasurement, PositionSetpoint,
    QuadXMixer, QuadXMixerConfig, RatePid, RatePidConfig, Real, ReferenceFilter,
    ReferenceFilterConfig, ReferenceSample, SamplePeriod, SignRule,
};

/// A scalar made from raw bits.
pub trait Raw: Real {
    fn raw(u: &mut Unstructured<'_>) -> Self;
    fn to_f64(self) -> f64;
}

impl Raw for f64 {
    fn raw(u: &mut Unstructured<'_>) -> Self {
        f64::from_bits(u.arbitrary().unwrap_or(0))
    }
    fn to_f64(self) -> f64 {
        self
    }
}

impl Raw for f32 {
    fn raw(u: &mut Unstructured<'_>) -> Self {
        f32::from_bits(u.arbitrary().unwrap_or(0))
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

fn v3<T: Raw>(u: &mut Unstructured<'_>) -> Vector3<T> {
    Vector3::new(T::raw(u), T::raw(u), T::raw(u))
}

fn q<T: Raw>(u: &mut Unstructured<'_>) -> UnitQuaternion<T> {
    UnitQuaternion::new_unchecked(Quaternion::new(T::raw(u), T::raw(u), T::raw(u), T::raw(u)))
}

fn measurement<T: Raw>(u: &mut Unstructured<'_>) -> Measurement<T> {
    Measurement {
        q_wb: q(u),
        omega_b: v3(u),
        alpha_b: v3(u),
    }
}

fn reference<T: Raw>(u: &mut Unstructured<'_>) -> ReferenceSample<T> {
    ReferenceSample {
        q_d: q(u),
        omega_d: v3(u),
        omega_d_dot: v3(u),
    }
}

#[track_caller]
fn finite<T: Raw>(what: &str, values: &[T]) {
    for v in values {
        assert!(v.to_f64().is_finite(), "{what}: {}", v.to_f64());
    }
}

#[track_caller]
fn within<T: Raw>(what: &str, values: &[T], limit: f64) {
    finite(what, values);
    for v in values {
        assert!(
            v.to_f64().abs() <= limit * (1.0 + 1e-6),
            "{what}: {} > {limit}",
            v.to_f64()
        );
    }
}

fn rule<T: Raw>(u: &mut Unstructured<'_>) -> SignRule<T> {
    match u.arbitrary::<u8>().unwrap_or(0) % 3 {
        0 => SignRule::Px4Canonical,
        1 => SignRule::thesis_hybrid(),
        _ => SignRule::continuous(),
    }
}

/// Run one input.
pub fn run<T: Raw>(data: &[u8]) {
    let mut u = Unstructured::new(data);
    let which = u.arbitrary::<u8>().unwrap_or(0) % 10;
    let ticks = 1 + usize::from(u.arbitrary::<u8>().unwrap_or(0) % 64);
    let period = SamplePeriod::new(hybrid_core::nalgebra::convert::<f64, T>(0.001)).unwrap();
    let sign = rule::<T>(&mut u);
    match which {
        0 => {
            let config = CascadeConfig::<T>::thesis(sign);
            let limit = config
                .attitude
                .rate_limit
                .x
                .to_f64()
                .max(config.attitude.rate_limit.z.to_f64());
            let mut c = Cascade::new(config, period).unwrap();
            for _ in 0..ticks {
                let m = measurement(&mut u);
                let sp = AttitudeSetpoint {
                    q_wb: q(&mut u),
                    yaw_rate: T::raw(&mut u),
                };
                let out = c.step(&m, &sp);
                within("cascade moments", out.moments.as_slice(), 1.0);
                within("cascade rate_sp", out.rate_sp_b.as_slice(), limit);
            }
        }
        1 => {
            let config = AttitudeConfig::<T>::px4_default(sign);
            let limit = config
                .rate_limit
                .x
                .to_f64()
                .max(config.rate_limit.z.to_f64());
            let mut c = AttitudeLaw::new(config, period).unwrap();
            for _ in 0..ticks {
                let sp = AttitudeSetpoint {
                    q_wb: q(&mut u),
                    yaw_rate: T::raw(&mut u),
                };
                let out = c.step(&q(&mut u), &sp);
                within("attitude rate_sp", out.rate_sp_b.as_slice(), limit);
            }
        }
        2 => {
            let config = MayhewConfig::<T> {
                sign_rule: sign,
                ..MayhewConfig::thesis()
            };
            let mut c = MayhewLaw::new(config, period).unwrap();
            for _ in 0..ticks {
                let m = measurement(&mut u);
                let out = c.step(&m, &q(&mut u));
                finite("mayhew torque", out.torque_b.as_slice());
            }
        }
        3 => {
            let config = HybridPidLikeConfig::<T> {
                sign_rule: sign,
                ..HybridPidLikeConfig::thesis()
            };
            let mut c = HybridPidLikeLaw::new(config, period).unwrap();
            for _ in 0..ticks {
                let m = measurement(&mut u);
                let out = c.step(&m, &reference(&mut u));
                finite("hybrid pid-like torque", out.torque_b.as_slice());
            }
        }
        4 => {
            let config = AntxHybridPidConfig::<T> {
                sign_rule: sign,
                ..AntxHybridPidConfig::antx()
            };
            let mut c = AntxHybridPid::new(config, period).unwrap();
            for _ in 0..ticks {
                let m = measurement(&mut u);
                let out = c.step(&m, &reference(&mut u));
                within("antx moments", out.moments.as_slice(), 1.0);
            }
        }
        5 => {
            let config = PositionConfig::<T>::antx();
            let mut c = PositionController::new(config, period).unwrap();
            for _ in 0..ticks {
                let m = PositionMeasurement {
                    position_ned: v3(&mut u),
                    velocity_ned: v3(&mut u),
                    acceleration_ned: v3(&mut u),
                };
                let sp = PositionSetpoint {
                    position_ned: v3(&mut u),
                    velocity_ff_ned: v3(&mut u),
                    acceleration_ff_ned: v3(&mut u),
                    yaw: T::raw(&mut u),
                };
                let out = c.step(&m, &sp);
                finite("position q_d", out.q_d.coords.as_slice());
                finite("position thrust", &[out.collective_thrust]);
                finite("position thrust_ned", out.thrust_ned.as_slice());
            }
        }
        6 => {
            let config = QuadXMixerConfig::<T>::antx();
            let max = config.thrust_max_n.to_f64();
            let mut c = QuadXMixer::new(config).unwrap();
            for _ in 0..ticks {
                let out = c.mix(T::raw(&mut u), &v3(&mut u));
                within("mixer thrust", &out.motor_thrust_n, max);
                finite("mixer moments", out.achieved_moments.as_slice());
            }
        }
        7 => {
            let mut c = ReferenceFilter::new(ReferenceFilterConfig::<T>::thesis(), period).unwrap();
            for _ in 0..ticks {
                let out = c.step(&q(&mut u));
                finite("reference q_d", out.q_d.coords.as_slice());
                finite("reference omega_d", out.omega_d.as_slice());
                finite("reference omega_d_dot", out.omega_d_dot.as_slice());
            }
        }
        _ => {
            let mut c = RatePid::new(RatePidConfig::<T>::thesis_table_3_2(), period).unwrap();
            for _ in 0..ticks {
                let landed = u.arbitrary::<bool>().unwrap_or(false);
                let out = c.update(&v3(&mut u), &v3(&mut u), &v3(&mut u), landed);
                finite("rate pid torque", out.torque.as_slice());
            }
        }
    }
}
