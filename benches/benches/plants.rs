//! One plant step at 1 kHz, for each plant: criterion group `plant`, ids
//! `plant/<kinematic|rigid_body|antx_attitude|quadrotor>`.
//!
//! The kinematic plant is integrated exactly (exponential map); the others by RK4 (four
//! derivative evaluations and a renormalization). The plants are the bundled scenarios'
//! (`mayhew_stabilization`, `yaw180_noise`, `antx_circle`), stepped from a turning state.
//!
//! `cargo bench -p hybrid-benches --bench plants`

#![allow(clippy::expect_used)] // a benchmark with a bad scenario should stop loudly

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_benches::bundled;
use hybrid_core::nalgebra::Vector3;
use hybrid_core::quat;
use quad_sim::{Command, Plant, PlantState};
use std::hint::black_box;
use std::time::Duration;

const DT: f64 = 0.001;

/// `scenario`'s plant and initial state, turning at a moderate rate.
fn plant_of(scenario: &str) -> (Plant, PlantState) {
    let s = bundled(scenario).expect("bundled scenario");
    let mut state = s.initial;
    state.q = quat::from_euler_zyx(0.1, -0.2, 0.3);
    state.omega = Vector3::new(0.5, -0.4, 0.3);
    (s.plant, state)
}

fn plants(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));

    let kinematic = Plant::Kinematic;
    let state = PlantState::new(quat::from_euler_zyx(0.1, -0.2, 0.3), Vector3::zeros());
    let rate = Command::Rate(Vector3::new(0.5, -0.4, 0.3));
    let torque = Command::Torque(Vector3::new(0.5, -0.4, 0.3));
    let moments = Command::Moments(Vector3::new(0.2, -0.3, 0.1));
    let (rigid, rigid_state) = plant_of("mayhew_stabilization");
    let (antx, antx_state) = plant_of("yaw180_noise");
    let (quad, mut quad_state) = plant_of("antx_circle");
    assert!(matches!(rigid, Plant::RigidBody { .. }), "rigid body plant");
    assert!(
        matches!(antx, Plant::AntxIdentified(_)),
        "ANT-X identified attitude plant"
    );
    let antx_physical = Plant::antx_physical();
    let Plant::Quadrotor(quadrotor) = &quad else {
        unreachable!("antx_circle flies the full quadrotor")
    };
    // Rotors at hover, commands a little off it: motor lag, thrust and moments all act.
    let hover = quadrotor.params.hover_thrust() * quadrotor.params.mixer.thrust_max_n;
    quad_state.rotor_speed = [quadrotor.params.rotor_speed_for(hover); 4];
    quad_state.position = Vector3::new(0.0, 0.0, -1.5);
    let thrusts = Command::MotorThrusts([hover * 1.05, hover * 0.95, hover, hover * 1.02]);

    let cases = [
        ("kinematic", &kinematic, state, rate),
        ("rigid_body", &rigid, rigid_state, torque),
        ("antx_attitude", &antx, antx_state, moments),
        ("antx_physical", &antx_physical, antx_state, moments),
        ("quadrotor", &quad, quad_state, thrusts),
    ];
    for (name, plant, state, command) in cases {
        g.bench_function(name, |b| {
            b.iter(|| plant.step(black_box(&state), black_box(&command), black_box(DT)))
        });
    }
    g.finish();
}

criterion_group!(benches, plants);
criterion_main!(benches);
