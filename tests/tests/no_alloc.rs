//! No allocation inside a step (issue 7): a counting global allocator proves it.
//!
//! - Every controller of hybrid-core, in f64 and f32, over 10,000 steps with inputs that
//!   sweep the attitude error through 180 deg (so the hybrid logic jumps), saturate the
//!   outputs, and every so often carry a NaN (the fault paths): zero allocations. The same for
//!   the engine's `SimController` wrapper of every controller of every bundled scenario, and
//!   of every law of the registry (`ControllerKind::ALL`) at its defaults.
//! - Every plant step (kinematic, rigid body, ANT-X attitude, full quadrotor), 10,000 each:
//!   zero.
//! - The sensors (`quad_sim::Sensors`: delay line, every attitude noise, gyro noise and bias
//!   walk, mocap position) and the references and trajectories of every bundled scenario,
//!   10,000 samples each: zero.
//! - Whole runs: allocations are amortized. A run's allocation count does not grow with its
//!   duration: yaw180_noise at 3 s and 30 s, antx_circle at 2 s and 20 s, recording on and
//!   off, differ by at most a small constant (measured: equal, 3 to 28 allocations a run;
//!   printed with `--nocapture`).
//!
//! The counter is **per thread** (a `thread_local` `Cell`, const-initialized so reading it
//! never allocates): each test counts only what its own thread allocates, so the tests may
//! run in parallel threads, as the harness does by default, without seeing each other's
//! allocations or the harness's.
//!
//! `cargo test -p hybrid-tests --test no_alloc -- --nocapture`

// The workspace denies `unsafe_code`; a `GlobalAlloc` impl is `unsafe` by definition. This
// test-only wrapper forwards every call unchanged to `std::alloc::System` (so it inherits
// System's guarantees) and only bumps a thread-local counter first; it is the standard way to
// count allocations and is compiled into this test binary only.
#![allow(unsafe_code)]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: failing is failing

use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use hybrid_core::{
    AntxHybridPid, AntxHybridPidConfig, AttitudeConfig, AttitudeLaw, AttitudeSetpoint, Cascade,
    CascadeConfig, Controller, FilterDiscretization, HybridPidLikeConfig, HybridPidLikeLaw,
    MayhewConfig, MayhewLaw, Measurement, PositionConfig, PositionController, PositionMeasurement,
    PositionSetpoint, QuadXMixer, QuadXMixerConfig, Real, ReferenceFilter, ReferenceFilterConfig,
    ReferenceSample, SamplePeriod, SignRule, quat,
};
use quad_sim::control::controllers::SimController;
use quad_sim::control::registry::{ControllerKind, ControllerSpec};
use quad_sim::model::sensors::{
    AttitudeNoise, GyroNoise, SensorConfig, Sensors, Truth, seeded_rng,
};
use quad_sim::scenario::SetpointSource;
use quad_sim::{Command, Plant, PlantState, RunOptions, Scenario};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;
use std::ops::ControlFlow;

// ------------------------------------------------------------------ the counting allocator

/// `System`, counting allocations (alloc, alloc_zeroed, realloc) of the calling thread.
struct Counting;

thread_local! {
    /// Allocation calls made by this thread so far.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note_allocation() {
    // `try_with`: a thread being torn down has no counter any more; its allocations are no
    // test's.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: every method forwards its arguments unchanged to `System`, whose contract is the
// one `GlobalAlloc` requires; counting touches a `Cell<u64>` in const-initialized thread-local
// storage, which neither allocates (no recursion) nor unwinds.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract, which is System's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: `ptr` came from this allocator, i.e. from System, with `layout`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, i.e. from System, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations this thread has made so far.
fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// `f()` and the number of allocations this thread made while running it.
fn counting<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = allocations();
    let r = f();
    let after = allocations();
    (r, after - before)
}

/// Panics, naming `what`, unless `f` allocates nothing.
fn assert_no_alloc<R>(what: &str, f: impl FnOnce() -> R) -> R {
    let (r, n) = counting(f);
    assert_eq!(n, 0, "{what}: {n} allocations");
    r
}

const STEPS: usize = 10_000;

#[test]
fn the_counter_counts() {
    let (v, n) = counting(|| black_box(vec![1u8; 64]));
    assert!(n >= 1, "a Vec allocation went uncounted");
    let (_, n) = counting(|| {
        let mut v = v;
        v.extend_from_slice(&[0u8; 4096]);
        black_box(v)
    });
    assert!(n >= 1, "a realloc went uncounted");
    assert_eq!(counting(|| black_box(1 + 1)).1, 0);
}

// -------------------------------------------------------------------------- controllers

fn lit<T: Real>(x: f64) -> T {
    hybrid_core::nalgebra::convert(x)
}

/// The inputs of tick `k`: the measured attitude turns about yaw by 2 deg per tick (the error
/// goes through 180 deg every 90 ticks, so `h` jumps), with roll and pitch wobbling and large
/// rates (the outputs saturate); every 1000th tick the attitude is NaN, every 1000th + 500
/// the rates are (the fault paths).
fn inputs<T: Real>(k: usize) -> Measurement<T> {
    let a = k as f64 * 2f64.to_radians();
    let mut q = quat::from_euler_zyx(lit(0.4 * a.sin()), lit(-0.3 * a.cos()), lit(a));
    let mut omega = Vector3::new(lit(3.0 * a.cos()), lit(-2.0 * a.sin()), lit(5.0 * a.sin()));
    if k % 1000 == 999 {
        q = UnitQuaternion::new_unchecked(q.into_inner() * lit::<T>(f64::NAN));
    }
    if k % 1000 == 499 {
        omega.x = lit(f64::NAN);
    }
    let mut meas = Measurement::new(q, omega);
    meas.alpha_b = Vector3::new(lit(10.0 * a.sin()), lit(0.0), lit(-4.0 * a.cos()));
    meas
}

fn desired<T: Real>() -> UnitQuaternion<T> {
    quat::from_euler_zyx(lit(0.0), lit(0.0), lit(0.5))
}

fn reference<T: Real>(k: usize) -> ReferenceSample<T> {
    let s = (k as f64 * 0.01).sin();
    ReferenceSample::new(
        desired(),
        Vector3::new(lit(0.2 * s), lit(-0.1), lit(0.4 * s)),
        Vector3::new(lit(-0.3), lit(0.1 * s), lit(0.2)),
    )
}

/// `STEPS` steps of `ctrl`, setpoint of tick `k` from `sp`; no allocation. Returns the
/// controller for checks on its state.
fn steps<T: Real, C: Controller<T, Measurement = Measurement<T>>>(
    what: &str,
    mut ctrl: C,
    sp: impl Fn(usize) -> C::Setpoint,
) -> C {
    assert_no_alloc(what, || {
        for k in 0..STEPS {
            black_box(ctrl.step(&inputs(k), &sp(k)));
        }
    });
    ctrl
}

fn every_controller<T: Real>() {
    let label = std::any::type_name::<T>();
    let period = SamplePeriod::new(lit::<T>(0.001)).unwrap();
    let hold = |_: usize| AttitudeSetpoint::hold(desired::<T>());

    let rules = [
        ("baseline", SignRule::Px4Canonical),
        ("hybrid", SignRule::thesis_hybrid()),
        ("continuous", SignRule::continuous()),
    ];
    for (name, rule) in rules {
        // attitude_divider 4 (thesis): attitude ticks and rate-only ticks both.
        let c = Cascade::new(CascadeConfig::thesis(rule), period).unwrap();
        let c = steps(&format!("cascade {name} {label}"), c, hold);
        if name != "continuous" {
            assert!(
                c.state().attitude.logic.jumps > 0,
                "{name}: the sweep never jumped"
            );
        }
        let c = Cascade::new(CascadeConfig::px4_default(rule), period).unwrap();
        steps(&format!("cascade {name} PX4 gains {label}"), c, hold);
        let law = AttitudeLaw::new(AttitudeConfig::thesis(rule), period).unwrap();
        assert_no_alloc(&format!("attitude law {name} {label}"), || {
            let mut law = law;
            for k in 0..STEPS {
                black_box(law.step(&inputs::<T>(k).q_wb, &hold(k)));
            }
        });
    }

    let law = MayhewLaw::new(MayhewConfig::thesis(), period).unwrap();
    let law = steps(&format!("mayhew {label}"), law, |_| desired::<T>());
    assert!(
        law.state().logic.jumps > 0,
        "mayhew: the sweep never jumped"
    );

    let law = HybridPidLikeLaw::new(HybridPidLikeConfig::thesis(), period).unwrap();
    steps(&format!("su {label}"), law, reference::<T>);

    for anti_windup in [true, false] {
        let config = AntxHybridPidConfig {
            anti_windup,
            ..AntxHybridPidConfig::antx()
        };
        let law = AntxHybridPid::new(config, period).unwrap();
        steps(&format!("antx hybrid pid {label}"), law, reference::<T>);
    }

    for discretization in [
        FilterDiscretization::ForwardEuler,
        FilterDiscretization::ExponentialMap,
    ] {
        let config = ReferenceFilterConfig {
            discretization,
            ..ReferenceFilterConfig::thesis()
        };
        let mut filter = ReferenceFilter::new(config, period).unwrap();
        assert_no_alloc(
            &format!("reference filter {discretization:?} {label}"),
            || {
                for k in 0..STEPS {
                    black_box(filter.step(&inputs::<T>(k).q_wb));
                }
            },
        );
    }

    let position_period = SamplePeriod::new(lit::<T>(0.01)).unwrap();
    let mut pos = PositionController::new(PositionConfig::antx(), position_period).unwrap();
    assert_no_alloc(&format!("position loop {label}"), || {
        for k in 0..STEPS {
            let a = k as f64 * 0.01;
            let mut meas = PositionMeasurement::new(
                Vector3::new(lit(3.0 * a.cos()), lit(2.0 * a.sin()), lit(-1.5)),
                Vector3::new(lit(-4.0 * a.sin()), lit(5.0 * a.cos()), lit(0.5 * a.sin())),
            );
            meas.acceleration_ned = Vector3::new(lit(a.cos()), lit(0.0), lit(-a.sin()));
            if k % 1000 == 999 {
                meas.position_ned.x = lit(f64::NAN);
            }
            let mut sp =
                PositionSetpoint::hold(Vector3::new(lit(0.0), lit(0.0), lit(-1.5)), lit(a));
            sp.velocity_ff_ned = Vector3::new(lit(a.sin()), lit(0.0), lit(0.0));
            black_box(pos.step(&meas, &sp));
        }
    });

    let mut mixer = QuadXMixer::new(QuadXMixerConfig::<T>::antx()).unwrap();
    assert_no_alloc(&format!("mixer {label}"), || {
        for k in 0..STEPS {
            let a = k as f64 * 0.01;
            // Collective over [-0.2, 1.2] and moments over [-1.5, 1.5]: every priority branch.
            let collective = lit::<T>(0.5 + 0.7 * a.sin());
            let moments = Vector3::new(lit(1.5 * a.cos()), lit(-1.5 * a.sin()), lit(a.cos()));
            let collective = if k % 1000 == 999 {
                lit(f64::NAN)
            } else {
                collective
            };
            black_box(mixer.mix(collective, &moments));
        }
    });
}

#[test]
fn controller_steps_do_not_allocate_f64() {
    every_controller::<f64>();
}

#[test]
fn controller_steps_do_not_allocate_f32() {
    every_controller::<f32>();
}

fn bundled(name: &str) -> Scenario {
    Scenario::from_toml(quad_sim::experiment::bundled::find(name).unwrap()).unwrap()
}

#[test]
fn the_engines_controller_wrapper_does_not_allocate() {
    for (name, text) in quad_sim::experiment::bundled::SCENARIOS {
        let scenario = Scenario::from_toml(text).unwrap();
        for setup in &scenario.controllers {
            let mut ctrl = SimController::build(setup, &scenario.plant, &scenario.timing).unwrap();
            assert_no_alloc(&format!("{name}/{} SimController", setup.label), || {
                for k in 0..STEPS {
                    black_box(ctrl.step(&inputs(k), &reference(k), k % 4 == 0));
                    ctrl.report_mixer_saturation(Default::default());
                }
            });
        }
    }
}

/// Every law of the registry, built the way the engine builds it (file keys at their
/// defaults, validated, on the first plant it can drive): a new law is covered by adding it.
#[test]
fn every_law_of_the_registry_steps_without_allocating() {
    let plants = [
        bundled("yaw180_noise"),         // the identified ANT-X plant (moments)
        bundled("mayhew_stabilization"), // a rigid body (torques)
    ];
    let timing = plants[0].timing;
    for kind in ControllerKind::ALL {
        let (plant, setup) = plants
            .iter()
            .map(|s| &s.plant)
            .find_map(|plant| {
                Some((
                    plant,
                    ControllerSpec::of_kind(kind).setup(plant, &timing).ok()?,
                ))
            })
            .unwrap_or_else(|| panic!("{kind}: no bundled plant takes its command"));
        let mut ctrl = SimController::build(&setup, plant, &timing).unwrap();
        assert_no_alloc(&format!("registry {kind}"), || {
            for k in 0..STEPS {
                black_box(ctrl.step(&inputs(k), &reference(k), k % 4 == 0));
            }
        });
    }
}

// ------------------------------------------------------------------------------- plants

/// A plant, its initial state, and its command as a function of a phase in `[-1, 1]`.
type PlantCase<'a> = (&'a str, &'a Plant, PlantState, fn(f64) -> Command);

#[test]
fn plant_steps_do_not_allocate() {
    let rigid = bundled("mayhew_stabilization");
    let antx = bundled("yaw180_noise");
    let quad = bundled("antx_circle");
    assert!(matches!(rigid.plant, Plant::RigidBody { .. }));
    assert!(matches!(antx.plant, Plant::AntxIdentified(_)));
    let antx_physical = Plant::antx_physical();
    let Plant::Quadrotor(quadrotor) = &quad.plant else {
        panic!("antx_circle flies the full quadrotor")
    };
    let hover = quadrotor.params.hover_thrust() * quadrotor.params.mixer.thrust_max_n;
    let mut quad_initial = quad.initial;
    quad_initial.rotor_speed = [quadrotor.params.rotor_speed_for(hover); 4];

    let cases: [PlantCase<'_>; 5] = [
        ("kinematic", &Plant::Kinematic, antx.initial, |s| {
            Command::Rate(Vector3::new(s, -0.5 * s, 2.0))
        }),
        ("rigid body", &rigid.plant, rigid.initial, |s| {
            Command::Torque(Vector3::new(0.01 * s, -0.02, 0.01))
        }),
        ("ANT-X identified", &antx.plant, antx.initial, |s| {
            Command::Moments(Vector3::new(s, -0.3, 1.5 * s))
        }),
        ("ANT-X physical", &antx_physical, antx.initial, |s| {
            Command::Moments(Vector3::new(s, -0.3, 1.5 * s))
        }),
        ("quadrotor", &quad.plant, quad_initial, |s| {
            let t = 0.59;
            Command::MotorThrusts([t * (1.0 + 0.1 * s), t, t * (1.0 - 0.1 * s), t])
        }),
    ];
    for (name, plant, initial, command) in cases {
        let state = assert_no_alloc(name, || {
            let mut state = initial;
            for k in 0..STEPS {
                let s = (k as f64 * 0.01).sin();
                state = plant.step(&state, &command(s), 0.001);
            }
            state
        });
        assert!(state.is_finite(), "{name}: {state:?}");
    }
}

// ------------------------------------------------------------- sensors and references

#[test]
fn sensor_sampling_does_not_allocate() {
    let noises = [
        AttitudeNoise::None,
        AttitudeNoise::Uniform { sigma: 0.0349 },
        AttitudeNoise::Gaussian { sigma: 0.02 },
        AttitudeNoise::Adversarial {
            alpha: 0.2,
            lambda: 0.05,
        },
    ];
    for attitude in noises {
        for delay in [0, 7] {
            let config = SensorConfig {
                attitude,
                gyro: GyroNoise {
                    sigma: 0.01,
                    bias: Vector3::new(0.01, -0.02, 0.005),
                    bias_walk: 0.001,
                },
                attitude_delay_steps: delay,
                alpha_cutoff_hz: 30.0,
                position_sigma: (0.01, 0.02),
            };
            // Construction sizes the delay line once; sampling must not touch the heap.
            let mut sensors = Sensors::new(config);
            let mut rng = seeded_rng(7);
            let q_d = desired::<f64>();
            assert_no_alloc(&format!("sensors {attitude:?}, delay {delay}"), || {
                for k in 0..STEPS {
                    let m = inputs::<f64>(k);
                    sensors.push_truth(Truth {
                        q: quat::from_euler_zyx(0.1, 0.2, k as f64 * 0.01),
                        omega: m.omega_b.map(|x| if x.is_finite() { x } else { 0.0 }),
                        position: Vector3::new(1.0, 2.0, -1.5),
                        velocity: Vector3::new(0.1, 0.0, 0.0),
                    });
                    if k % 10 == 0 {
                        black_box(sensors.position(&mut rng));
                    }
                    if k % 4 == 0 {
                        black_box(sensors.attitude(&q_d, &mut rng));
                    }
                    black_box(sensors.gyro(0.001, &mut rng));
                    black_box(sensors.angular_acceleration());
                }
            });
        }
    }
}

#[test]
fn references_and_trajectories_do_not_allocate() {
    for (name, text) in quad_sim::experiment::bundled::SCENARIOS {
        let scenario = Scenario::from_toml(text).unwrap();
        assert_no_alloc(&format!("{name} setpoint source"), || {
            for k in 0..STEPS {
                let t = k as f64 * 0.001;
                match &scenario.source {
                    SetpointSource::Attitude(r) => {
                        black_box(r.sample(t));
                    }
                    SetpointSource::Position { trajectory, .. } => {
                        black_box(trajectory.sample(t));
                    }
                }
            }
        });
    }
}

// --------------------------------------------------------------------------- whole runs

/// Allocations of one run of controller `index` of `scenario`.
fn run_allocations(scenario: &Scenario, index: usize, record: bool) -> u64 {
    let (result, n) = counting(|| {
        quad_sim::run_with(scenario, index, RunOptions { record }, &mut |_| {
            ControlFlow::Continue(())
        })
    });
    let result = result.unwrap();
    assert_eq!(result.status, quad_sim::ExitStatus::Completed);
    n
}

/// `name` with its `duration_s = {from}` line set to `to`.
fn with_duration(name: &str, from: &str, to: &str) -> Scenario {
    let text = quad_sim::experiment::bundled::find(name).unwrap();
    let line = format!("duration_s = {from}");
    assert!(text.contains(&line), "{name} has no {line:?}");
    Scenario::from_toml(&text.replace(&line, &format!("duration_s = {to}"))).unwrap()
}

/// How many more allocations a run 10 times longer may make. Measured: none (every count
/// equal); the slack allows for lists that legitimately grow with what happens rather than
/// with time, amortized by doubling (the jump list gains one reallocation per doubling of
/// the jump count: the baseline's 71 jumps in yaw180_noise cost 12 of its 28 allocations).
const RUN_SLACK: u64 = 8;

#[test]
fn runs_allocate_the_same_whatever_their_length() {
    let cases = [
        ("yaw180_noise", "3.0", "30.0"),
        ("antx_circle", "20.0", "2.0"),
    ];
    for (name, bundled_duration, other) in cases {
        let a = with_duration(name, bundled_duration, bundled_duration);
        let b = with_duration(name, bundled_duration, other);
        let (short, long) = if a.timing.steps < b.timing.steps {
            (a, b)
        } else {
            (b, a)
        };
        for index in 0..short.controllers.len() {
            let label = &short.controllers[index].label;
            for record in [true, false] {
                let n_short = run_allocations(&short, index, record);
                let n_long = run_allocations(&long, index, record);
                println!(
                    "{name}/{label} record={record}: {n_short} allocations in {} steps, \
                     {n_long} in {} steps",
                    short.timing.steps, long.timing.steps
                );
                assert!(
                    n_long <= n_short + RUN_SLACK,
                    "{name}/{label} record={record}: {n_short} allocations in {} steps but \
                     {n_long} in {}: allocation inside the loop",
                    short.timing.steps,
                    long.timing.steps
                );
            }
        }
    }
}

/// The step API and the lanes allocate nothing per tick: an external controller's engine
/// stepped through `advance_to_control` / `apply` (every level, on the ANT-X plant and the
/// full quadrotor), and the vectorized environment's `step` across episode ends (one
/// thread; resets rebuild a lane's engine, which allocates, so only the steps within
/// episodes are counted).
#[test]
fn the_step_api_and_the_environment_do_not_allocate_per_tick() {
    use quad_sim::control::registry::ExternalLevel;
    use quad_sim::sim::engine::Engine;
    use quad_sim::sim::env::{EnvConfig, StepOut, VecEnv};
    for (name, level, command) in [
        ("yaw180_noise", ExternalLevel::Moments, vec![0.1, -0.1, 0.2]),
        (
            "yaw180_noise",
            ExternalLevel::Rates,
            vec![0.1, -0.1, 0.2, 0.5],
        ),
        (
            "yaw180_noise",
            ExternalLevel::Attitude,
            vec![1.0, 0.0, 0.0, 0.0, 0.5],
        ),
        ("antx_circle", ExternalLevel::Moments, vec![0.0, 0.0, 0.0]),
        (
            "antx_circle",
            ExternalLevel::Attitude,
            vec![1.0, 0.0, 0.0, 0.0, 0.55],
        ),
        ("antx_circle", ExternalLevel::Motors, vec![0.6; 4]),
    ] {
        let s = bundled(name).with_external("ext", level).unwrap();
        let index = s.controllers.len() - 1;
        let mut engine = Engine::new(&s, index, RunOptions { record: false }).unwrap();
        assert!(engine.advance_to_control());
        engine.apply(&command).unwrap();
        assert_no_alloc(&format!("{name} external {level}"), || {
            for _ in 0..STEPS / 10 {
                if engine.advance_to_control() {
                    let o = engine.observation();
                    black_box(o);
                    engine.apply(&command).unwrap();
                }
            }
        });
    }
    let s = bundled("yaw180_noise")
        .with_overrides([("duration_s", toml::Value::Float(0.05))], "test")
        .unwrap()
        .with_external("agent", ExternalLevel::Moments)
        .unwrap();
    let n = 4;
    let mut env = VecEnv::new(s, n, EnvConfig::new("agent"), 1).unwrap();
    let mut obs = vec![0.0; n * env.observation_width()];
    let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let actions = vec![0.0; n * env.action_width()];
    env.reset(0, &mut obs).unwrap();
    let mut stepped = 0;
    for _ in 0..200 {
        let ends = tr.iter().any(|t| *t);
        let (_, count) = counting(|| {
            env.step(
                &actions,
                StepOut {
                    observations: &mut obs,
                    rewards: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            )
            .unwrap()
        });
        if !ends {
            assert_eq!(count, 0, "a step within episodes allocated {count} times");
            stepped += 1;
        }
    }
    assert!(stepped > 150, "{stepped} steps counted");
}
