//! The reference filter on `S^3` (2.35)-(2.38): the second-order response of `w_n = 20`,
//! `xi = 1`, `omega_d_dot` consistent with `omega_d`, `e_m` skew, the two discretizations
//! against each other and against the continuous filter, bad config and bad setpoints.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use approx::assert_relative_eq;
use hybrid_core::nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use hybrid_core::quat::{
    antipode, error_quaternion, from_euler_zyx, rotation_angle, safe_normalize,
};
use hybrid_core::reference::{error_matrix, error_vector, filter_acceleration};
use hybrid_core::{
    ConfigProblem, FilterDiscretization, ReferenceFilter, ReferenceFilterConfig,
    ReferenceFilterState, ReferenceSample, SamplePeriod,
};
use proptest::prelude::*;

const DT: f64 = 0.001;

fn filter(discretization: FilterDiscretization) -> ReferenceFilter<f64> {
    let config = ReferenceFilterConfig {
        discretization,
        ..ReferenceFilterConfig::thesis()
    };
    ReferenceFilter::new(config, SamplePeriod::new(DT).unwrap()).unwrap()
}

const BOTH: [FilterDiscretization; 2] = [
    FilterDiscretization::ForwardEuler,
    FilterDiscretization::ExponentialMap,
];

fn yaw(deg: f64) -> UnitQuaternion<f64> {
    from_euler_zyx(0.0, 0.0, deg.to_radians())
}

/// The angle between two attitudes [rad] (sign of the quaternions ignored).
fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    rotation_angle(&error_quaternion(a, b))
}

/// `step (1 - (1 + w t) e^{-w t})`: the critically damped step response.
fn critically_damped(step: f64, w: f64, t: f64) -> f64 {
    step * (1.0 - (1.0 + w * t) * (-w * t).exp())
}

/// Max deviation [deg] of the filter's angle from the critically damped curve over 1 s, for a
/// yaw step of `step_deg` from identity.
fn max_deviation_from_linear(d: FilterDiscretization, step_deg: f64) -> f64 {
    let mut f = filter(d);
    let sp = yaw(step_deg);
    let mut worst: f64 = 0.0;
    for k in 0..1000 {
        let out = f.step(&sp);
        let t = f64::from(k) * DT;
        let angle = rotation_angle(&out.q_d).to_degrees();
        worst = worst.max((angle - critically_damped(step_deg, 20.0, t)).abs());
    }
    worst
}

#[test]
fn yaw_step_follows_the_critically_damped_response() {
    // Measured (1 kHz): 30 deg step, max |angle - 30 (1 - (1 + 20 t) e^{-20 t})| = 0.36 deg
    // (Euler) / 0.42 deg (exponential map): the sin(angle) of e_v against the linear model;
    // 2 deg step: 0.0061 deg / 0.00012 deg (Euler's O(w_n dt) error dominates).
    for d in BOTH {
        let dev30 = max_deviation_from_linear(d, 30.0);
        let dev2 = max_deviation_from_linear(d, 2.0);
        assert!(dev30 < 0.5, "{d:?}: 30 deg step deviates {dev30} deg");
        assert!(dev2 < 0.01, "{d:?}: 2 deg step deviates {dev2} deg");
        // and it settles: within 0.01 deg of the setpoint after 1 s (w_n t = 20)
        let mut f = filter(d);
        let mut last = ReferenceSample::hold(UnitQuaternion::identity());
        for _ in 0..1000 {
            last = f.step(&yaw(30.0));
        }
        assert!(angle_between(&last.q_d, &yaw(30.0)).to_degrees() < 0.01);
        assert!(last.omega_d.norm() < 1e-3);
    }
    // the exponential map follows the small-step linear curve far closer than Euler
    assert!(
        max_deviation_from_linear(FilterDiscretization::ExponentialMap, 2.0)
            < 0.05 * max_deviation_from_linear(FilterDiscretization::ForwardEuler, 2.0)
    );
}

/// The continuous filter by RK4 at 1 us, sampled at 1 ms, for a setpoint held constant.
fn continuous_filter(sp: &UnitQuaternion<f64>, n: usize) -> Vec<ReferenceSample<f64>> {
    let config = ReferenceFilterConfig::thesis();
    let f = |q: &Quaternion<f64>, w: &Vector3<f64>| {
        let qn = safe_normalize(q).unwrap();
        let qd = q * Quaternion::from_imag(*w) * 0.5;
        (qd, filter_acceleration(&config, sp, &qn, w))
    };
    let h = 1e-6;
    let mut q = *UnitQuaternion::<f64>::identity().quaternion();
    let mut w = Vector3::zeros();
    let mut out = Vec::new();
    for _ in 0..n {
        let qn = safe_normalize(&q).unwrap();
        out.push(ReferenceSample::new(
            qn,
            w,
            filter_acceleration(&config, sp, &qn, &w),
        ));
        for _ in 0..1000 {
            let (k1q, k1w) = f(&q, &w);
            let (k2q, k2w) = f(&(q + k1q * (h / 2.0)), &(w + k1w * (h / 2.0)));
            let (k3q, k3w) = f(&(q + k2q * (h / 2.0)), &(w + k2w * (h / 2.0)));
            let (k4q, k4w) = f(&(q + k3q * h), &(w + k3w * h));
            q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
            w += (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * (h / 6.0);
        }
    }
    out
}

#[test]
fn discretizations_agree_with_each_other_and_the_continuous_filter() {
    // A 3-axis step (roll 20, pitch -10, yaw 40 deg), 300 ms at 1 kHz. Measured: the two
    // discretizations differ by at most 0.14 deg and 0.068 rad/s (peak rate ~5 rad/s);
    // against the continuous (nonlinear) filter Euler is off by 0.13 deg / 0.065 rad/s, the
    // exponential map by 0.016 deg / 0.0044 rad/s.
    let sp = from_euler_zyx(20f64.to_radians(), -10f64.to_radians(), 40f64.to_radians());
    let n = 300;
    let truth = continuous_filter(&sp, n);
    let mut euler = filter(FilterDiscretization::ForwardEuler);
    let mut exact = filter(FilterDiscretization::ExponentialMap);
    let (mut d_q, mut d_w) = (0.0f64, 0.0f64);
    let (mut e_q, mut e_w) = (0.0f64, 0.0f64);
    let (mut x_q, mut x_w) = (0.0f64, 0.0f64);
    for c in &truth {
        let a = euler.step(&sp);
        let b = exact.step(&sp);
        d_q = d_q.max(angle_between(&a.q_d, &b.q_d).to_degrees());
        d_w = d_w.max((a.omega_d - b.omega_d).norm());
        e_q = e_q.max(angle_between(&a.q_d, &c.q_d).to_degrees());
        e_w = e_w.max((a.omega_d - c.omega_d).norm());
        x_q = x_q.max(angle_between(&b.q_d, &c.q_d).to_degrees());
        x_w = x_w.max((b.omega_d - c.omega_d).norm());
    }
    assert!(d_q < 0.2 && d_w < 0.1, "between: {d_q} deg, {d_w} rad/s");
    assert!(e_q < 0.2 && e_w < 0.1, "euler: {e_q} deg, {e_w} rad/s");
    assert!(x_q < 0.03 && x_w < 0.01, "exact: {x_q} deg, {x_w} rad/s");
}

#[test]
fn omega_d_dot_is_the_finite_difference_of_omega_d() {
    let sp = from_euler_zyx(0.4, -0.3, 1.0);
    // Euler: omega_d(k+1) - omega_d(k) = dt omega_d_dot(k), to rounding.
    let mut f = filter(FilterDiscretization::ForwardEuler);
    let mut prev = f.step(&sp);
    for _ in 0..500 {
        let next = f.step(&sp);
        assert_relative_eq!(
            (next.omega_d - prev.omega_d) / DT,
            prev.omega_d_dot,
            epsilon = 1e-9
        );
        prev = next;
    }
    // Exponential map: the difference quotient is the step's mean acceleration, close to
    // the mean of the two ends. Measured: at most 0.65 rad/s^2 off, against a peak of 367
    // rad/s^2 (this 1.1 rad step is outside the linear model's range: the error rate is about
    // cos(angle) omega there, not omega).
    let mut f = filter(FilterDiscretization::ExponentialMap);
    let mut prev = f.step(&sp);
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        let next = f.step(&sp);
        let mean = (prev.omega_d_dot + next.omega_d_dot) / 2.0;
        worst = worst.max(((next.omega_d - prev.omega_d) / DT - mean).norm());
        peak = peak.max(prev.omega_d_dot.norm());
        prev = next;
    }
    assert!(worst < 3e-3 * peak, "{worst} vs peak {peak}");
}

#[test]
fn at_rest_at_the_setpoint_it_stays_there() {
    let q = from_euler_zyx(0.3, -0.2, 2.5);
    for d in BOTH {
        let mut f = filter(d);
        f.reset_to(q);
        // either representative of the setpoint: the filter lives on SO(3)
        for sp in [q, antipode(&q)] {
            for _ in 0..1000 {
                let out = f.step(&sp);
                assert!(angle_between(&out.q_d, &q) < 1e-12);
                assert!(out.omega_d.norm() < 1e-12 && out.omega_d_dot.norm() < 1e-9);
            }
        }
    }
}

#[test]
fn a_setpoint_exactly_180_deg_away_is_an_equilibrium() {
    // Documented limitation of any continuous filter on SO(3): e_v = 0 at 180 deg.
    let mut f = filter(FilterDiscretization::ForwardEuler);
    let out = (0..100).map(|_| f.step(&yaw(180.0))).last().unwrap();
    assert!(rotation_angle(&out.q_d) < 1e-12 && out.omega_d.norm() < 1e-12);
    // any perturbation leaves it (measured: 0.27 deg from a 179 deg setpoint after 1 s)
    let out = (0..1000).map(|_| f.step(&yaw(179.0))).last().unwrap();
    assert!(angle_between(&out.q_d, &yaw(179.0)).to_degrees() < 1.0);
}

#[test]
fn step_returns_the_sample_at_the_start_of_the_period() {
    // From rest at the identity: the first call returns the identity at rest with the
    // acceleration the new setpoint commands; omega_d moves on the second call, q_d on the
    // third (the thesis' two T_s / (z - 1) integrators).
    let sp = yaw(30.0);
    let mut f = filter(FilterDiscretization::ForwardEuler);
    let s0 = f.step(&sp);
    assert_eq!(s0.q_d, UnitQuaternion::identity());
    assert_eq!(s0.omega_d, Vector3::zeros());
    // e_v = sin(30 deg) z of q_e = q_sp^-1: the filter accelerates towards +yaw
    assert_relative_eq!(
        s0.omega_d_dot,
        Vector3::new(0.0, 0.0, 400.0 * 0.5),
        epsilon = 1e-9
    );
    let s1 = f.step(&sp);
    assert_eq!(s1.q_d, UnitQuaternion::identity());
    assert_relative_eq!(s1.omega_d, s0.omega_d_dot * DT, epsilon = 1e-12);
    let s2 = f.step(&sp);
    assert!(rotation_angle(&s2.q_d) > 0.0);
    assert_eq!(f.state().q_sp, sp);
}

#[test]
fn exponential_map_is_exact_in_all_damping_cases_and_stable_at_any_rate() {
    // Small step, so the filter is linear: against x(t) of x'' + 2 xi w x' + w^2 x = 0 from
    // x(0) = -step (the error), x'(0) = 0, for xi < 1, = 1, > 1 and at 1 +- 1e-9.
    let step = 0.1f64.to_radians();
    let w = 20.0;
    for xi in [0.0, 0.3, 1.0 - 1e-9, 1.0, 1.0 + 1e-9, 2.5] {
        let config = ReferenceFilterConfig {
            damping: xi,
            discretization: FilterDiscretization::ExponentialMap,
            ..ReferenceFilterConfig::thesis()
        };
        let mut f = ReferenceFilter::new(config, SamplePeriod::new(DT).unwrap()).unwrap();
        let analytic = |t: f64| -> f64 {
            let a = xi * w;
            let d = a * a - w * w;
            let (c, s) = if d.abs() < 1e-12 {
                (1.0, t)
            } else if d < 0.0 {
                let b = (-d).sqrt();
                ((b * t).cos(), (b * t).sin() / b)
            } else {
                let b = d.sqrt();
                ((b * t).cosh(), (b * t).sinh() / b)
            };
            // error x(t) = e^{-a t} (c + a s) x0; the angle travelled is step + x
            step + (-a * t).exp() * (c + a * s) * -step
        };
        let mut worst = 0.0f64;
        for k in 0..500 {
            let out = f.step(&yaw(step.to_degrees()));
            worst = worst.max((rotation_angle(&out.q_d) - analytic(f64::from(k) * DT)).abs());
        }
        // relative to the step: the cubic term of sin() and rounding only (measured: at
        // most 1.5e-6, for xi = 0; 1.5e-7 at and around xi = 1)
        assert!(worst < 1e-5 * step, "xi {xi}: {worst}");
    }
    // w_n dt = 3: forward Euler's double pole 1 - w_n dt = -2 is outside the unit circle
    // (measured: 93 deg off after 0.2 s), the exact step settles
    let stiff = |d| ReferenceFilterConfig {
        natural_frequency: 3000.0,
        discretization: d,
        ..ReferenceFilterConfig::thesis()
    };
    let mut exact = ReferenceFilter::new(
        stiff(FilterDiscretization::ExponentialMap),
        SamplePeriod::new(DT).unwrap(),
    )
    .unwrap();
    let mut euler = ReferenceFilter::new(
        stiff(FilterDiscretization::ForwardEuler),
        SamplePeriod::new(DT).unwrap(),
    )
    .unwrap();
    let (mut a, mut b) = (exact.step(&yaw(10.0)), euler.step(&yaw(10.0)));
    for _ in 0..200 {
        a = exact.step(&yaw(10.0));
        b = euler.step(&yaw(10.0));
        assert!(
            a.omega_d
                .iter()
                .chain(b.omega_d.iter())
                .all(|x| x.is_finite())
        );
    }
    assert!(angle_between(&a.q_d, &yaw(10.0)) < 1e-9);
    assert!(angle_between(&b.q_d, &yaw(10.0)).to_degrees() > 1.0);
}

#[test]
fn non_diagonal_k_r_converges_in_both_discretizations() {
    let r = Rotation3::from_euler_angles(0.3, -0.5, 1.1).into_inner();
    let k_r = r * Matrix3::from_diagonal(&Vector3::new(0.5, 1.0, 3.0)) * r.transpose();
    let sp = from_euler_zyx(0.5, 0.2, -0.7);
    for d in BOTH {
        let config = ReferenceFilterConfig {
            k_r,
            discretization: d,
            ..ReferenceFilterConfig::thesis()
        };
        let mut f = ReferenceFilter::new(config, SamplePeriod::new(DT).unwrap()).unwrap();
        let out = (0..3000).map(|_| f.step(&sp)).last().unwrap();
        assert!(angle_between(&out.q_d, &sp) < 1e-6, "{d:?}");
    }
}

#[test]
fn bad_setpoints_are_replaced_by_the_last_usable_one() {
    let nan = UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    let zero = UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 0.0, 0.0));
    let inf = UnitQuaternion::new_unchecked(Quaternion::new(1.0, f64::INFINITY, 0.0, 0.0));
    let sp = yaw(45.0);
    for d in BOTH {
        let mut a = filter(d);
        let mut b = filter(d);
        // before any usable setpoint: at rest where it was reset
        let out = a.step(&nan);
        assert!(a.fault().setpoint);
        assert_eq!(out, b.step(&UnitQuaternion::identity()));
        for k in 0..400 {
            let bad = [nan, zero, inf][k % 3];
            let given = if k > 10 && k % 7 < 3 { bad } else { sp };
            let oa = a.step(&given);
            let ob = b.step(&sp);
            assert_eq!(a.fault().setpoint, given != sp);
            assert!(!a.fault().held);
            assert_eq!(oa, ob);
            assert!(
                oa.omega_d
                    .iter()
                    .chain(oa.omega_d_dot.iter())
                    .all(|x| x.is_finite())
            );
        }
        // a scaled setpoint is renormalized, not a fault
        let scaled = UnitQuaternion::new_unchecked(sp.into_inner() * 2.5);
        a.step(&scaled);
        assert!(!a.fault().any());
    }
}

#[test]
fn reset_sanitizes_and_state_round_trips() {
    let mut f = filter(FilterDiscretization::ExponentialMap);
    for _ in 0..50 {
        f.step(&yaw(60.0));
    }
    let snapshot = f.state();
    let next = f.step(&yaw(60.0));
    f.reset(snapshot);
    assert_eq!(f.step(&yaw(60.0)), next);
    // a NaN state cannot make the filter emit NaN
    f.reset(ReferenceFilterState {
        q_f: UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
        omega_f: Vector3::new(0.0, f64::NAN, 0.0),
        q_sp: UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 0.0, 0.0)),
    });
    assert_eq!(f.state(), ReferenceFilterState::default());
    // set_config keeps the state, retunes the step
    let before = f.state();
    let mut config = *f.config();
    config.natural_frequency = 5.0;
    f.set_config(config).unwrap();
    assert_eq!(f.state(), before);
    config.damping = -1.0;
    assert!(f.set_config(config).is_err());
    assert_eq!(f.config().damping, 1.0);
}

#[test]
fn invalid_configs_are_errors_naming_the_field() {
    let p = SamplePeriod::new(DT).unwrap();
    let base = ReferenceFilterConfig::<f64>::thesis();
    let cases: [(ReferenceFilterConfig<f64>, &str, ConfigProblem); 8] = [
        (
            ReferenceFilterConfig {
                natural_frequency: 0.0,
                ..base
            },
            "reference.natural_frequency",
            ConfigProblem::NotPositive,
        ),
        (
            ReferenceFilterConfig {
                natural_frequency: -20.0,
                ..base
            },
            "reference.natural_frequency",
            ConfigProblem::NotPositive,
        ),
        (
            ReferenceFilterConfig {
                natural_frequency: f64::NAN,
                ..base
            },
            "reference.natural_frequency",
            ConfigProblem::NotFinite,
        ),
        (
            ReferenceFilterConfig {
                damping: -0.1,
                ..base
            },
            "reference.damping",
            ConfigProblem::Negative,
        ),
        (
            ReferenceFilterConfig {
                damping: f64::INFINITY,
                ..base
            },
            "reference.damping",
            ConfigProblem::NotFinite,
        ),
        (
            ReferenceFilterConfig {
                k_r: Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)),
                ..base
            },
            "reference.k_r",
            ConfigProblem::NotSymmetricPositiveDefinite,
        ),
        (
            ReferenceFilterConfig {
                k_r: Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
                ..base
            },
            "reference.k_r",
            ConfigProblem::NotSymmetricPositiveDefinite,
        ),
        (
            ReferenceFilterConfig {
                k_r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, f64::NAN, 0.0, 0.0, 1.0),
                ..base
            },
            "reference.k_r",
            ConfigProblem::NotFinite,
        ),
    ];
    for (config, field, problem) in cases {
        let e = ReferenceFilter::new(config, p).unwrap_err();
        assert_eq!((e.field, e.problem), (field, problem), "{config:?}");
    }
    // the NaN entry is named: row 1, column 2 = index 5, row-major
    let e = ReferenceFilter::new(cases[7].0, p).unwrap_err();
    assert_eq!(e.axis, Some(5));
    // undamped is allowed (it never settles, but is a valid filter)
    assert!(
        ReferenceFilter::new(
            ReferenceFilterConfig {
                damping: 0.0,
                ..base
            },
            p
        )
        .is_ok()
    );
}

#[test]
fn f32_filter_settles_too() {
    let config = ReferenceFilterConfig::<f32> {
        discretization: FilterDiscretization::ExponentialMap,
        ..ReferenceFilterConfig::thesis()
    };
    let mut f = ReferenceFilter::new(config, SamplePeriod::new(1e-3f32).unwrap()).unwrap();
    let sp = from_euler_zyx(0.2f32, 0.1, 1.0);
    let out = (0..1000).map(|_| f.step(&sp)).last().unwrap();
    assert!(rotation_angle(&error_quaternion(&out.q_d, &sp)) < 1e-3);
}

fn arb_quat() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-degenerate", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 1e-3
        })
        .prop_map(|(w, x, y, z)| safe_normalize(&Quaternion::new(w, x, y, z)).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn error_matrix_is_skew_and_sign_blind(
        q_e in arb_quat(), frame in arb_quat(),
        k1 in 0.1f64..5.0, k2 in 0.1f64..5.0, k3 in 0.1f64..5.0,
    ) {
        let r = frame.to_rotation_matrix().into_inner();
        let k_r = r * Matrix3::from_diagonal(&Vector3::new(k1, k2, k3)) * r.transpose();
        let k_r = (k_r + k_r.transpose()) / 2.0;
        let e_m = error_matrix(&k_r, &q_e);
        prop_assert!((e_m + e_m.transpose()).amax() < 1e-12);
        prop_assert!((e_m - error_matrix(&k_r, &antipode(&q_e))).amax() < 1e-12);
        // K_R = I: e_v = sin(angle) axis = 2 eta eps
        let e_v = error_vector(&Matrix3::identity(), &q_e);
        prop_assert!((e_v - q_e.imag() * (2.0 * q_e.w)).amax() < 1e-12);
    }
}
