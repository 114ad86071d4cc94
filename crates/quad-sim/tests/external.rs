//! External controllers through the step API and the lanes: an external controller that
//! runs our own law on what it observes reproduces the built-in run bit for bit (so the
//! observation is what the built-in law sees, and the lanes are the engine's loop); bad
//! commands are one error naming the controller, the field and the tick.
#![allow(clippy::unwrap_used, clippy::panic)] // tests: a failed unwrap is a failed test

use quad_sim::control::registry::ControllerConfig;
use quad_sim::experiment::bundled;
use quad_sim::hybrid_core::nalgebra::Vector3;
use quad_sim::hybrid_core::{AttitudeSetpoint, Cascade, Controller, Measurement, SamplePeriod};
use quad_sim::sim::batch::BatchJob;
use quad_sim::sim::engine::{Engine, Observation, RunOptions, SimError};
use quad_sim::sim::external::{ExternalError, PerVehicle};
use quad_sim::sim::lanes::run_external;
use quad_sim::{ExitStatus, Scenario, run};
use std::sync::atomic::AtomicBool;

/// A bundled scenario's text with one more controller entry.
fn with_entry(name: &str, entry: &str) -> Scenario {
    let text = bundled::SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .unwrap()
        .1;
    Scenario::from_toml(&format!("{text}\n[[controllers]]\n{entry}\n")).unwrap()
}

fn last(s: &Scenario) -> usize {
    s.controllers.len() - 1
}

fn cascade_of(s: &Scenario, index: usize) -> Cascade<f64> {
    let ControllerConfig::Cascade(c) = s.controllers[index].config else {
        panic!("a cascade")
    };
    Cascade::new(c, SamplePeriod::new(s.timing.rate_dt()).unwrap()).unwrap()
}

fn measurement(o: &Observation) -> Measurement<f64> {
    Measurement {
        q_wb: o.q,
        omega_b: o.gyro,
        alpha_b: o.alpha,
    }
}

#[test]
fn an_external_moments_law_running_the_baseline_cascade_flies_the_built_in_baseline() {
    let s = with_entry(
        "yaw180_noise",
        "kind = \"external\"\nlabel = \"mine\"\nlevel = \"moments\"",
    );
    let own = run(&s, 0).unwrap();
    let mut laws: Vec<Cascade<f64>> = Vec::new();
    let mut ctrl = PerVehicle::new(|lane, o: &Observation, cmd: &mut [f64]| {
        while laws.len() <= lane {
            laws.push(cascade_of(&s, 0));
        }
        let u = laws[lane]
            .step(&measurement(o), &AttitudeSetpoint::hold(o.q_d))
            .moments;
        cmd.copy_from_slice(u.as_slice());
    });
    let job = BatchJob {
        scenario: &s,
        seed: s.seed(),
        controller: last(&s),
    };
    let stop = AtomicBool::new(false);
    let ext = run_external(&[job], &mut ctrl, RunOptions::default(), 1, &stop).unwrap();
    let ext = &ext[0];
    assert_eq!(ext.status, ExitStatus::Completed);
    assert_eq!(ext.label, "mine");
    // Same truth and same commands, every plant step.
    assert_eq!(ext.record.q, own.record.q);
    assert_eq!(ext.record.omega, own.record.omega);
    assert_eq!(ext.record.command, own.record.command);
    assert_eq!(ext.record.q_meas, own.record.q_meas);
    // The baseline does leave 180 deg: the run is not trivially at rest.
    assert!(own.record.att_err[own.record.att_err.len() - 1] < 0.1);
}

#[test]
fn level_attitude_echoing_the_setpoint_is_the_baseline_and_lanes_are_independent_runs() {
    let s = with_entry(
        "yaw180_noise",
        "kind = \"external\"\nlabel = \"echo\"\nlevel = \"attitude\"",
    );
    let mut ctrl = PerVehicle::new(|_, o: &Observation, cmd: &mut [f64]| {
        cmd[..4].copy_from_slice(&[o.q_d.w, o.q_d.i, o.q_d.j, o.q_d.k]);
        cmd[4] = 0.0;
    });
    let seeds = [3u64, 4, 5, 6, 7, 8, 9];
    let jobs: Vec<BatchJob<'_>> = seeds
        .iter()
        .map(|&seed| BatchJob {
            scenario: &s,
            seed,
            controller: last(&s),
        })
        .collect();
    let stop = AtomicBool::new(false);
    let options = RunOptions { record: false };
    let one = run_external(&jobs, &mut ctrl, options, 1, &stop).unwrap();
    let two = run_external(&jobs, &mut ctrl, options, 2, &stop).unwrap();
    assert_eq!(one, two, "the thread count changes nothing");
    for (seed, ext) in seeds.iter().zip(&one) {
        let own = quad_sim::sim::engine::run_with(&s.with_seed(*seed), 0, options, &mut |_| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        // The inner cascade is the baseline: metrics (jumps included) are the baseline's.
        assert_eq!(ext.metrics, own.metrics, "seed {seed}");
        assert_eq!(ext.seed, *seed);
    }
    assert!(
        one[0].metrics.jumps > 0,
        "the baseline chatters under this noise"
    );
}

#[test]
fn on_the_quadrotor_level_attitude_with_the_position_loops_outputs_is_the_baseline() {
    let s = with_entry(
        "antx_hover_disturbed",
        "kind = \"external\"\nlevel = \"attitude\"",
    );
    let own = run(&s, 0).unwrap();
    let mut ctrl = PerVehicle::new(|_, o: &Observation, cmd: &mut [f64]| {
        let q = o.q_d_raw;
        cmd.copy_from_slice(&[q.w, q.i, q.j, q.k, o.thrust_sp]);
    });
    let job = BatchJob {
        scenario: &s,
        seed: s.seed(),
        controller: last(&s),
    };
    let ext = run_external(
        &[job],
        &mut ctrl,
        RunOptions::default(),
        1,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(ext[0].record.position, own.record.position);
    assert_eq!(ext[0].record.motor_thrust, own.record.motor_thrust);
    assert_eq!(ext[0].metrics, own.metrics);
}

#[test]
fn motors_at_hover_thrust_hold_a_level_quadrotor_still() {
    let s = with_entry(
        "antx_hover_disturbed",
        "kind = \"external\"\nlevel = \"motors\"",
    );
    // No wind, no noise: the plant alone.
    let s = s
        .with_overrides(
            [
                ("disturbances", toml::Value::Table(toml::Table::new())),
                (
                    "initial.attitude_euler_deg",
                    toml::Value::try_from([0.0, 0.0, 0.0]).unwrap(),
                ),
            ],
            "test",
        )
        .unwrap();
    let quad_sim::Plant::Quadrotor(q) = &s.plant else {
        panic!("quadrotor")
    };
    let hover = q.params.hover_thrust() * q.mixer().config().thrust_max_n; // m g / 4 [N]
    let mut engine = Engine::new(&s, last(&s), RunOptions::default()).unwrap();
    let mut ticks = 0;
    while engine.advance_to_control() {
        engine.apply(&[hover; 4]).unwrap();
        ticks += 1;
    }
    assert_eq!(engine.status(), Some(ExitStatus::Completed));
    assert_eq!(
        u64::from(ticks as u32),
        s.timing.steps / u64::from(s.timing.rate_divider)
    );
    let truth = engine.truth();
    // Hover thrust on a level vehicle at rest: it neither climbs, sinks nor turns.
    let p0 = s.initial.position;
    assert!(
        (truth.state.position - p0).norm() < 1e-6,
        "{}",
        truth.state.position
    );
    assert!(truth.state.omega.norm() < 1e-9);
}

#[test]
fn a_bad_command_is_one_error_naming_the_controller_the_field_and_the_tick() {
    let s = with_entry(
        "yaw180_noise",
        "kind = \"external\"\nlabel = \"mine\"\nlevel = \"moments\"",
    );
    let run_with = |bad: f64| {
        let mut ctrl = PerVehicle::new(move |lane, o: &Observation, cmd: &mut [f64]| {
            cmd.copy_from_slice(&[0.0, 0.0, 0.0]);
            if lane == 1 && o.t >= 0.01 {
                cmd[2] = bad;
            }
        });
        let jobs: Vec<BatchJob<'_>> = (0..3)
            .map(|seed| BatchJob {
                scenario: &s,
                seed,
                controller: last(&s),
            })
            .collect();
        run_external(
            &jobs,
            &mut ctrl,
            RunOptions::default(),
            1,
            &AtomicBool::new(false),
        )
        .unwrap_err()
    };
    let SimError::External(ExternalError::Command {
        label,
        lane,
        tick,
        field,
        ..
    }) = run_with(f64::NAN)
    else {
        panic!("a command error")
    };
    assert_eq!(
        (label.as_str(), lane, tick, field.as_str()),
        ("mine", 1, 10, "u_yaw")
    );
    let e = run_with(1.5).to_string();
    assert_eq!(
        e,
        "controller `mine`, vehicle 1, tick 10 (t = 0.01 s): u_yaw is 1.5, outside [-1, 1]"
    );
    // An unbound external controller is refused by the plain runs, with the way out.
    let e = run(&s, last(&s)).unwrap_err().to_string();
    assert!(e.contains("`mine` is external"), "{e}");
}

#[test]
fn the_step_api_stops_at_every_rate_tick_and_the_built_in_law_can_take_it() {
    let s = with_entry("yaw180_noise", "kind = \"external\"\nlevel = \"moments\"");
    let own = run(&s, 1).unwrap();
    let mut engine = Engine::new(&s, 1, RunOptions::default()).unwrap();
    let mut n = 0u64;
    while engine.advance_to_control() {
        let o = engine.observation();
        assert!((o.t - n as f64 * s.timing.rate_dt()).abs() < 1e-12);
        assert_eq!(
            o.attitude_sample,
            n.is_multiple_of(4),
            "attitude at 250 Hz, rate loop 1 kHz"
        );
        let truth = engine.truth();
        assert_eq!(truth.t, o.t);
        engine.apply_own();
        n += 1;
    }
    let stepped = engine.finish(ExitStatus::Completed);
    assert_eq!(stepped, own);
    // A command to a built-in law is refused.
    let mut engine = Engine::new(&s, 1, RunOptions::default()).unwrap();
    assert!(engine.advance_to_control());
    let e = engine.apply(&[0.0; 3]).unwrap_err();
    assert!(e.reason.contains("built-in"), "{}", e.reason);
    let _ = Vector3::<f64>::zeros();
}

/// Level `attitude` echoing the setpoint the built-in cascade would track (the position
/// loop's on the quadrotor): the inner cascade is then the baseline, run for run.
fn echo() -> PerVehicle<impl FnMut(usize, &Observation, &mut [f64]) + Send> {
    PerVehicle::new(|_, o: &Observation, cmd: &mut [f64]| {
        let q = o.q_d;
        cmd.copy_from_slice(&[q.w, q.i, q.j, q.k, o.thrust_sp]);
    })
}

struct Echo;

impl quad_sim::sim::external::Binder for Echo {
    fn bind(
        &self,
        label: &str,
    ) -> Option<Box<dyn quad_sim::sim::external::ExternalController + '_>> {
        (label == "echo").then(|| Box::new(echo()) as _)
    }
}

#[test]
fn a_campaign_runs_an_external_group_as_lanes_paired_with_the_built_in_groups() {
    use quad_sim::control::registry::ExternalLevel;
    use quad_sim::experiment::campaign::Campaign;
    let (c, _) = Campaign::resolve("yaw180_seeds").unwrap();
    let c = c
        .with_seeds(6)
        .unwrap()
        .with_external("echo", ExternalLevel::Attitude)
        .unwrap();
    let labels: Vec<&str> = c.groups.iter().map(|g| g.controller.as_str()).collect();
    assert_eq!(labels, ["baseline", "hybrid", "echo"]);
    let go = |_: &quad_sim::experiment::campaign::RunRow| std::ops::ControlFlow::Continue(());
    let rows = c.run_bound(0..c.len(), 2, &go, &Echo).unwrap();
    assert_eq!(rows.len(), 18);
    assert!(rows.windows(2).all(|w| w[0].run < w[1].run));
    for k in 0..6 {
        let (baseline, ext) = (&rows[k], &rows[12 + k]);
        assert_eq!(ext.controller, "echo");
        assert_eq!(ext.seed, baseline.seed);
        assert_eq!(ext.metrics, baseline.metrics, "seed {}", ext.seed);
        assert_eq!(ext.success, baseline.success);
    }
    // Without a binding the campaign says which controller is unbound.
    let e = c.run(0..c.len(), 1, &go).unwrap_err().to_string();
    assert!(e.contains("`echo` is external"), "{e}");
}

#[test]
fn margins_of_an_external_group_are_searched_in_lanes_and_equal_the_same_law_built_in() {
    use quad_sim::control::registry::ExternalLevel;
    use quad_sim::experiment::campaign::Campaign;
    let (c, _) = Campaign::resolve("robustness_margins").unwrap();
    let mut model = c.file.clone();
    model.seeds = 2;
    model.margins.truncate(2); // noise and adversarial noise
    model.controllers = Some(vec!["baseline".into()]);
    let c = Campaign::from_model(model, "small", None)
        .unwrap()
        .with_external("echo", ExternalLevel::Attitude)
        .unwrap();
    let m = c
        .run_margins_bound(2, &|_| std::ops::ControlFlow::Continue(()), &Echo)
        .unwrap();
    assert_eq!(m.seeds.len(), 2 * 2 * 2);
    for f in 0..2 {
        let own = m.margins_of(f, 0);
        let ext = m.margins_of(f, 1);
        assert_eq!(own, ext, "family {f}");
    }
    // The searches did search: the baseline survives some measurement noise.
    assert!(m.margins_of(0, 0).iter().all(|x| *x > 0.0));
    let runs = |g: usize| {
        m.seeds
            .iter()
            .filter(|s| s.group == g)
            .map(|s| s.runs)
            .sum::<u32>()
    };
    assert_eq!(runs(0), runs(1), "the same searches, level for level");
}
