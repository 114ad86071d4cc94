//! One controller step, for each controller, in f32 and f64: criterion group `step`, ids
//! `step/<controller>/<f64|f32>`.
//!
//! | id | one iteration |
//! |---|---|
//! | `baseline`, `hybrid`, `continuous` | a cascade tick that runs the attitude law and the rate PID (`attitude_divider = 1`), thesis gains |
//! | `hybrid_yaw_weight_0.4` | the same with PX4's default gains (yaw weight 0.4: PX4's reduced-attitude path) |
//! | `cascade_rate_only` | a cascade tick between attitude ticks: the rate PID and the clamp only |
//! | `mayhew` | Mayhew's hybrid torque law (2.23) |
//! | `su` | Su's hybrid PID-like law (2.30) |
//! | `antx_hybrid_pid` | the ANT-X hybrid PID (2.34) |
//! | `reference_filter`, `reference_filter_exp_map` | the S^3 reference filter, forward Euler and exponential map |
//! | `position` | PX4's position loop (100 Hz) |
//! | `mixer` | the quad X mixer |
//!
//! Group `sim_step`, ids `sim_step/<kind>`: every law of the simulator's registry
//! (`ControllerKind::ALL`, file keys at their defaults) as the engine steps it
//! (`SimController`, f64), on the first bundled plant it can drive: a new law is benchmarked
//! by adding it to the registry.
//!
//! `cargo bench -p hybrid-benches --bench controllers`

#![allow(clippy::expect_used)] // a benchmark with a bad config should stop loudly

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion, criterion_group, criterion_main};
use hybrid_benches::{attitude_inputs, bundled, desired, lit, reference_sample};
use hybrid_core::nalgebra::Vector3;
use hybrid_core::{
    AntxHybridPid, AntxHybridPidConfig, Cascade, CascadeConfig, Controller, FilterDiscretization,
    HybridPidLikeConfig, HybridPidLikeLaw, MayhewConfig, MayhewLaw, PositionConfig,
    PositionController, PositionMeasurement, PositionSetpoint, QuadXMixer, QuadXMixerConfig, Real,
    ReferenceFilter, ReferenceFilterConfig, SamplePeriod, SignRule,
};
use quad_sim::control::controllers::SimController;
use quad_sim::control::registry::{ControllerKind, ControllerSpec};
use std::hint::black_box;
use std::time::Duration;

/// `f64` or `f32`, the last part of every id.
fn precision<T>() -> &'static str {
    std::any::type_name::<T>()
}

/// The 1 kHz period of the rate loop (and of every attitude law here).
fn period<T: Real>() -> SamplePeriod<T> {
    SamplePeriod::new(lit::<T>(0.001)).expect("period")
}

/// `step/<name>/<T>`: `step` stepped with the same inputs every iteration.
fn bench_controller<T: Real, C: Controller<T>>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    mut ctrl: C,
    meas: &C::Measurement,
    sp: &C::Setpoint,
) {
    g.bench_function(BenchmarkId::new(name, precision::<T>()), |b| {
        b.iter(|| ctrl.step(black_box(meas), black_box(sp)))
    });
}

/// A cascade with the thesis gains whose every tick runs the attitude law.
fn attitude_tick_cascade<T: Real>(rule: SignRule<T>) -> Cascade<T> {
    let mut config = CascadeConfig::thesis(rule);
    config.attitude_divider = 1;
    Cascade::new(config, period()).expect("config")
}

fn steps<T: Real>(g: &mut BenchmarkGroup<'_, WallTime>) {
    let (meas, sp) = attitude_inputs::<T>();
    let cascades = [
        ("baseline", SignRule::Px4Canonical),
        ("hybrid", SignRule::thesis_hybrid()),
        ("continuous", SignRule::continuous()),
    ];
    for (name, rule) in cascades {
        bench_controller(g, name, attitude_tick_cascade::<T>(rule), &meas, &sp);
    }

    let mut px4 = CascadeConfig::<T>::px4_default(SignRule::thesis_hybrid());
    px4.attitude_divider = 1;
    let ctrl = Cascade::new(px4, period()).expect("config");
    bench_controller(g, "hybrid_yaw_weight_0.4", ctrl, &meas, &sp);

    // The attitude law runs on the first tick only: every measured tick is a rate-only one.
    let mut rate_only = CascadeConfig::<T>::thesis(SignRule::thesis_hybrid());
    rate_only.attitude_divider = u32::MAX;
    let ctrl = Cascade::new(rate_only, period()).expect("config");
    bench_controller(g, "cascade_rate_only", ctrl, &meas, &sp);

    let ctrl = MayhewLaw::new(MayhewConfig::thesis(), period()).expect("config");
    bench_controller(g, "mayhew", ctrl, &meas, &sp.q_wb);

    let reference = reference_sample::<T>();
    let ctrl = HybridPidLikeLaw::new(HybridPidLikeConfig::thesis(), period()).expect("config");
    bench_controller(g, "su", ctrl, &meas, &reference);

    let ctrl = AntxHybridPid::new(AntxHybridPidConfig::antx(), period()).expect("config");
    bench_controller(g, "antx_hybrid_pid", ctrl, &meas, &reference);

    for (name, discretization) in [
        ("reference_filter", FilterDiscretization::ForwardEuler),
        (
            "reference_filter_exp_map",
            FilterDiscretization::ExponentialMap,
        ),
    ] {
        let config = ReferenceFilterConfig {
            discretization,
            ..ReferenceFilterConfig::thesis()
        };
        let mut filter = ReferenceFilter::new(config, period()).expect("config");
        let q_sp = desired::<T>();
        g.bench_function(BenchmarkId::new(name, precision::<T>()), |b| {
            b.iter(|| filter.step(black_box(&q_sp)))
        });
    }

    let position_period = SamplePeriod::new(lit::<T>(0.01)).expect("period");
    let ctrl = PositionController::new(PositionConfig::antx(), position_period).expect("config");
    let position_meas = PositionMeasurement {
        position_ned: Vector3::new(lit(0.1), lit(-0.2), lit(-1.4)),
        velocity_ned: Vector3::new(lit(0.3), lit(0.1), lit(-0.05)),
        acceleration_ned: Vector3::new(lit(0.2), lit(-0.1), lit(0.05)),
    };
    let position_sp = PositionSetpoint {
        position_ned: Vector3::new(lit(1.0), lit(0.0), lit(-1.5)),
        velocity_ff_ned: Vector3::new(lit(0.0), lit(1.0), lit(0.0)),
        acceleration_ff_ned: Vector3::new(lit(-1.0), lit(0.0), lit(0.0)),
        yaw: lit(0.3),
    };
    bench_controller(g, "position", ctrl, &position_meas, &position_sp);

    let mut mixer = QuadXMixer::new(QuadXMixerConfig::<T>::antx()).expect("config");
    let collective = lit::<T>(0.4);
    let moments = Vector3::new(lit::<T>(0.1), lit(-0.2), lit(0.05));
    g.bench_function(BenchmarkId::new("mixer", precision::<T>()), |b| {
        b.iter(|| mixer.mix(black_box(collective), black_box(&moments)))
    });
}

/// `sim_step/<kind>`: every law of the registry through the engine's adapter.
fn registry_steps(g: &mut BenchmarkGroup<'_, WallTime>) {
    let scenario = |name: &str| bundled(name).expect("bundled scenario");
    let scenarios = [scenario("yaw180_noise"), scenario("mayhew_stabilization")];
    let timing = scenarios[0].timing;
    let (meas, _) = attitude_inputs::<f64>();
    let sample = reference_sample::<f64>();
    for kind in ControllerKind::ALL {
        let (plant, setup) = scenarios
            .iter()
            .map(|s| &s.plant)
            .find_map(|plant| {
                Some((
                    plant,
                    ControllerSpec::of_kind(kind).setup(plant, &timing).ok()?,
                ))
            })
            .expect("a bundled plant takes the law's command");
        let mut ctrl = SimController::build(&setup, plant, &timing).expect("builds");
        g.bench_function(kind.name(), |b| {
            b.iter(|| ctrl.step(black_box(&meas), black_box(&sample), true))
        });
    }
}

fn controllers(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    steps::<f64>(&mut g);
    steps::<f32>(&mut g);
    g.finish();
    let mut g = c.benchmark_group("sim_step");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    registry_steps(&mut g);
    g.finish();
}

criterion_group!(benches, controllers);
criterion_main!(benches);
