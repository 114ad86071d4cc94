//! One controller step, for each controller, in f32 and f64.
//!
//! `cargo bench -p hybrid-benches --bench controllers`

#![allow(clippy::expect_used)] // a benchmark with a bad config should stop loudly

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_core::nalgebra::{Matrix3, Vector3};
use hybrid_core::{
    AttitudeSetpoint, Cascade, CascadeConfig, Controller, HybridTorqueConfig, HybridTorqueLaw,
    Measurement, Real, SamplePeriod, SignRule, quat,
};
use std::hint::black_box;

fn lit<T: Real>(x: f64) -> T {
    hybrid_core::nalgebra::convert(x)
}

fn inputs<T: Real>() -> (Measurement<T>, AttitudeSetpoint<T>) {
    let q = quat::from_euler_zyx(lit(0.1), lit(-0.2), lit(0.3));
    let mut meas = Measurement::new(q, Vector3::new(lit(0.5), lit(-0.4), lit(0.3)));
    meas.alpha_b = Vector3::new(lit(1.0), lit(2.0), lit(-1.0));
    let sp = AttitudeSetpoint::hold(quat::from_euler_zyx(lit(0.0), lit(0.0), lit(2.5)));
    (meas, sp)
}

fn bench_cascade<T: Real>(c: &mut Criterion, label: &str, name: &str, rule: SignRule<T>) {
    let period = SamplePeriod::new(lit::<T>(0.001)).expect("period");
    let mut config = CascadeConfig::thesis(rule);
    // Every call runs the attitude law: the cost of a full attitude + rate tick.
    config.attitude_divider = 1;
    let mut ctrl = Cascade::new(config, period).expect("config");
    let (meas, sp) = inputs::<T>();
    c.bench_function(&format!("cascade/{name}/{label}"), |b| {
        b.iter(|| ctrl.step(black_box(&meas), black_box(&sp)))
    });
}

fn bench_mayhew<T: Real>(c: &mut Criterion, label: &str) {
    let period = SamplePeriod::new(lit::<T>(0.001)).expect("period");
    let mut config = HybridTorqueConfig::thesis();
    config.k_omega = Matrix3::identity() * lit::<T>(2.0);
    let mut ctrl = HybridTorqueLaw::new(config, period).expect("config");
    let (meas, sp) = inputs::<T>();
    c.bench_function(&format!("mayhew/{label}"), |b| {
        b.iter(|| ctrl.step(black_box(&meas), black_box(&sp.q_wb)))
    });
}

fn controllers(c: &mut Criterion) {
    bench_cascade::<f64>(c, "f64", "baseline", SignRule::Px4Canonical);
    bench_cascade::<f32>(c, "f32", "baseline", SignRule::Px4Canonical);
    bench_cascade::<f64>(c, "f64", "hybrid", SignRule::thesis_hybrid());
    bench_cascade::<f32>(c, "f32", "hybrid", SignRule::thesis_hybrid());
    bench_cascade::<f64>(c, "f64", "continuous", SignRule::continuous());
    bench_cascade::<f32>(c, "f32", "continuous", SignRule::continuous());
    let mut px4 = CascadeConfig::<f64>::px4_default(SignRule::thesis_hybrid());
    px4.attitude_divider = 1;
    let mut ctrl = Cascade::new(px4, SamplePeriod::new(0.001).expect("period")).expect("config");
    let (meas, sp) = inputs::<f64>();
    c.bench_function("cascade/hybrid_yaw_weight_0.4/f64", |b| {
        b.iter(|| ctrl.step(black_box(&meas), black_box(&sp)))
    });
    bench_mayhew::<f64>(c, "f64");
    bench_mayhew::<f32>(c, "f32");
}

criterion_group!(benches, controllers);
criterion_main!(benches);
