//! The loop analysis (`quad_sim::experiment::loops`) against the simulator (`quad_sim::sim::engine::run`):
//! a small attitude step, noise off, simulated and predicted by the linear model (overshoot,
//! 2 % and 5 % settling within 10 %), and a sweep of the plant's input delay whose first
//! unstable delay is within 15 % of the predicted delay margin. Also the figures the issue
//! names for the identified ANT-X plant and the physical stand-in.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use quad_sim::Scenario;
use quad_sim::experiment::loops::{
    StepFigures, analyze, closed_loop_poles, step_figures, step_response,
};
use quad_sim::hybrid_core::nalgebra::Vector3;

const BASELINE: &str = r#"
[[controllers]]
kind = "baseline"
kp = [10, 10, 2.8]
rate_limit_rad_s = [10, 10, 10]
rate_p = [0.08, 0.08, 0.2]
rate_i = [0.05, 0.05, 0.1]
rate_d = [0.0015, 0.0015, 0]
"#;

const ANTX_PID: &str = r#"
[[controllers]]
kind = "antx_hybrid_pid"
delta = 0.11
c_i = [18, 18, 0.003]
c_d = [0.1, 0.1, 0.2]
c_p = 0.008
"#;

/// A step of `euler_deg` (roll, pitch, yaw) back to level on the ANT-X plant (`model`),
/// noise off, for `duration_s`.
fn step_scenario(
    model: &str,
    extra_plant: &str,
    euler_deg: [f64; 3],
    duration_s: f64,
    controller: &str,
) -> Scenario {
    Scenario::from_toml(&step_scenario_text(
        model,
        extra_plant,
        euler_deg,
        duration_s,
        controller,
    ))
    .unwrap()
}

fn step_scenario_text(
    model: &str,
    extra_plant: &str,
    euler_deg: [f64; 3],
    duration_s: f64,
    controller: &str,
) -> String {
    format!(
        r#"
name = "loops_step"
duration_s = {duration_s}
[rates]
plant_hz = 1000
rate_loop_hz = 1000
attitude_loop_hz = 250
[plant]
kind = "antx_attitude"
model = "{model}"
{extra_plant}
[initial]
attitude_euler_deg = [{}, {}, {}]
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 0]
{controller}
"#,
        euler_deg[0], euler_deg[1], euler_deg[2]
    )
}

/// The simulated error angle about `axis` [rad] (from the true error quaternion).
fn simulated(scenario: &Scenario, axis: usize) -> (Vec<f64>, Vec<f64>) {
    let run = quad_sim::sim::engine::run(scenario, 0).unwrap();
    let e = run
        .record
        .q_e
        .iter()
        .map(|q| 2.0 * q[1 + axis].atan2(q[0]))
        .collect();
    (run.record.t.clone(), e)
}

fn predicted(scenario: &Scenario, axis: usize, angle: f64) -> (Vec<f64>, Vec<f64>) {
    let mut theta0 = Vector3::zeros();
    theta0[axis] = angle;
    let r = step_response(scenario, 0, theta0, scenario.timing.steps).unwrap();
    (r.t, r.theta.iter().map(|v| v[axis]).collect())
}

fn within(sim: f64, lin: f64, rel: f64, floor: f64) -> bool {
    (sim - lin).abs() <= rel * lin.abs().max(floor)
}

fn compare(what: &str, sim: StepFigures, lin: StepFigures) {
    println!("{what}: simulated {sim:?}\n{what}: linear    {lin:?}");
    // overshoot as a fraction of the step; an overshoot under 1 % of the step is compared
    // on that 1 % (10 % of 0 would ask for bit-identical responses)
    assert!(
        within(sim.overshoot, lin.overshoot, 0.10, 0.01),
        "{what}: overshoot {} vs {}",
        sim.overshoot,
        lin.overshoot
    );
    for (name, s, l) in [
        ("2 %", sim.settling_2pct_s, lin.settling_2pct_s),
        ("5 %", sim.settling_5pct_s, lin.settling_5pct_s),
    ] {
        let (s, l) = (
            s.expect("simulation settles"),
            l.expect("prediction settles"),
        );
        assert!(
            within(s, l, 0.10, 0.0),
            "{what}: settling {name}: {s} vs {l}"
        );
    }
}

fn step_case(what: &str, scenario: &Scenario, axis: usize, angle_deg: f64) {
    let (t, e) = simulated(scenario, axis);
    let (tl, el) = predicted(scenario, axis, angle_deg.to_radians());
    assert_eq!(t.len(), tl.len());
    compare(what, step_figures(&t, &e), step_figures(&tl, &el));
}

#[test]
fn baseline_roll_step_on_the_identified_plant_matches_the_linear_model() {
    let s = step_scenario("identified", "", [8.0, 0.0, 0.0], 4.0, BASELINE);
    step_case("baseline roll, identified", &s, 0, 8.0);
}

#[test]
fn baseline_yaw_step_on_the_identified_plant_matches_the_linear_model() {
    let s = step_scenario("identified", "", [0.0, 0.0, 8.0], 6.0, BASELINE);
    step_case("baseline yaw, identified", &s, 2, 8.0);
}

#[test]
fn baseline_pitch_step_on_the_physical_plant_matches_the_linear_model() {
    let s = step_scenario("physical", "", [0.0, 8.0, 0.0], 10.0, BASELINE);
    step_case("baseline pitch, physical", &s, 1, 8.0);
}

#[test]
fn antx_pid_roll_step_on_the_identified_plant_matches_the_linear_model() {
    // the lightly damped pair near -0.05 +- 2.9j rad/s: 2 % settling takes about 80 s
    let s = step_scenario("identified", "", [5.0, 0.0, 0.0], 120.0, ANTX_PID);
    step_case("ANT-X PID roll, identified", &s, 0, 5.0);
}

/// Whether the simulated roll of `scenario` ends up at least as large as `bound` [rad]
/// (error angle) or, with `rate`, its roll rate above `bound` [rad/s], in the last quarter
/// of the run (the moment clamp turns a linear instability into a limit cycle).
fn unstable_in_simulation(scenario: &Scenario, bound: f64, rate: bool) -> bool {
    let run = quad_sim::sim::engine::run(scenario, 0).unwrap();
    if run.status != quad_sim::ExitStatus::Completed {
        return true;
    }
    let n = run.record.t.len();
    if rate {
        run.record.omega[3 * n / 4..]
            .iter()
            .any(|w| w[0].abs() > bound)
    } else {
        run.record.q_e[3 * n / 4..]
            .iter()
            .any(|q| (2.0 * q[1].atan2(q[0])).abs() > bound)
    }
}

/// The first value of `delays` whose scenario is unstable in simulation, and the linear
/// model's verdict there and one step before.
fn first_unstable(
    delays: impl Iterator<Item = f64>,
    scenario: impl Fn(f64) -> Scenario,
    bound: f64,
    rate: bool,
) -> f64 {
    let mut previous = None;
    for d in delays {
        let s = scenario(d);
        if unstable_in_simulation(&s, bound, rate) {
            // the linear model of the same variant agrees: unstable there ...
            assert!(
                !analyze(&s, 0).unwrap().stable,
                "{d}: the linear model is stable"
            );
            // (and what it says one step before, for the record)
            if let Some(p) = previous {
                let before: &Scenario = &scenario(p);
                println!(
                    "{p}: linear stable {}",
                    closed_loop_poles(before, 0).unwrap().1
                );
            }
            return d;
        }
        previous = Some(d);
    }
    panic!("no delay of the sweep destabilizes the loop");
}

#[test]
fn rate_loop_input_delay_sweep_goes_unstable_at_the_predicted_delay_margin() {
    // The rate loop alone: attitude gains 0 (the outer loop open, as the rate-loop margins
    // are defined), a roll rate of 0.5 rad/s to regulate, the input delay swept.
    let open = BASELINE.replace("kp = [10, 10, 2.8]", "kp = [0, 0, 0]");
    let variant = |d: f64| {
        let text = step_scenario_text(
            "identified",
            &format!("input_delay_samples = {d}"),
            [0.0; 3],
            4.0,
            &open,
        )
        .replace("[initial]", "[initial]\nrate_rad_s = [0.5, 0, 0]");
        Scenario::from_toml(&text).unwrap()
    };
    let loops = analyze(&variant(1.0), 0).unwrap();
    let margin = loops.axes[0]
        .rate
        .as_ref()
        .unwrap()
        .margins
        .delay_margin_rate_samples
        .unwrap();
    let predicted = 1.0 + margin;
    let first = first_unstable((2..=80).map(f64::from), variant, 0.5, true);
    println!(
        "rate loop: first unstable input delay {first} samples, predicted 1 + {margin:.2} = {predicted:.2}"
    );
    assert!(
        (first - predicted).abs() <= 0.15 * predicted,
        "first unstable delay {first} vs predicted {predicted}"
    );
}

#[test]
fn attitude_sensor_delay_sweep_goes_unstable_at_the_predicted_delay_margin() {
    // The whole cascade: the attitude sample delayed (noise.attitude.delay_s), swept in
    // attitude periods (4 ms); the attitude loop's delay margin predicts where it breaks.
    let angle = 2.0_f64;
    let variant = |delay: f64| {
        let text = format!(
            "{}\n[noise.attitude]\nkind = \"none\"\ndelay_s = {delay}\n",
            step_scenario_text("identified", "", [angle, 0.0, 0.0], 8.0, BASELINE)
        );
        Scenario::from_toml(&text).unwrap()
    };
    let loops = analyze(&variant(0.0), 0).unwrap();
    let margins: Vec<f64> = loops
        .axes
        .iter()
        .map(|a| a.attitude.margins.delay_margin_s.unwrap())
        .collect();
    let predicted = margins.iter().copied().fold(f64::INFINITY, f64::min);
    let first = first_unstable(
        (1..=150).map(|k| 0.004 * f64::from(k)),
        variant,
        angle.to_radians(),
        false,
    );
    println!(
        "attitude loop: first unstable sensor delay {first} s, predicted {predicted:.4} s (per axis {margins:?})"
    );
    assert!(
        (first - predicted).abs() <= 0.15 * predicted,
        "first unstable delay {first} vs predicted {predicted}"
    );
}

#[test]
fn full_loop_input_delay_sweep_agrees_with_the_linear_closed_loop() {
    // The plant input delay sits in both loops. The linear closed loop and the simulator go
    // unstable at the same delay; the rate loop's margin (outer loop open) is a close but
    // conservative predictor of it (the closed attitude loop moves the crossover).
    let angle = 2.0_f64;
    let variant = |d: f64| {
        step_scenario(
            "identified",
            &format!("input_delay_samples = {d}"),
            [angle, 0.0, 0.0],
            8.0,
            BASELINE,
        )
    };
    let first = first_unstable((30..=80).map(f64::from), variant, angle.to_radians(), false);
    let linear_first = (30..=80)
        .map(f64::from)
        .find(|&d| !closed_loop_poles(&variant(d), 0).unwrap().1)
        .unwrap();
    let margin = analyze(&variant(1.0), 0).unwrap().axes[0]
        .rate
        .as_ref()
        .unwrap()
        .margins
        .delay_margin_rate_samples
        .unwrap();
    println!(
        "full loop: first unstable input delay {first} (simulated), {linear_first} (linear); rate-loop prediction 1 + {margin:.2}"
    );
    assert!(
        (first - linear_first).abs() <= 1.0,
        "{first} vs {linear_first}"
    );
    assert!(1.0 + margin <= linear_first);
}

#[test]
fn the_figures_of_the_issue() {
    // identified plant, baseline: rate loop P = 0.08 alone crosses over near B P = 36 rad/s
    let no_d = BASELINE.replace("rate_d = [0.0015, 0.0015, 0]", "rate_d = [0, 0, 0]");
    let s = step_scenario("identified", "", [0.0; 3], 1.0, &no_d);
    let r = analyze(&s, 0).unwrap();
    let wc = r.axes[0]
        .rate
        .as_ref()
        .unwrap()
        .margins
        .crossover_rad_s
        .unwrap();
    let expected = (36.0568_f64.powi(2) - 2.6478_f64.powi(2)).sqrt(); // |B P / (j w - M)| = 1
    assert!(
        (wc - expected).abs() < 0.03 * expected,
        "{wc} vs {expected}"
    );
    // physical stand-in: near 4.3 rad/s
    let s = step_scenario("physical", "", [0.0; 3], 1.0, BASELINE);
    let r = analyze(&s, 0).unwrap();
    let wc = r.axes[0]
        .rate
        .as_ref()
        .unwrap()
        .margins
        .crossover_rad_s
        .unwrap();
    assert!((wc - 4.3).abs() < 0.2, "{wc}");
    // the thesis' ANT-X hybrid PID: the lightly damped pair of
    // s^3 + (B c_d - M) s^2 + B (J c_i + c_p) / 2 s + B c_i c_d / 2 near -0.05 +- 2.92j
    let s = step_scenario("identified", "", [0.0; 3], 1.0, ANTX_PID);
    let r = analyze(&s, 0).unwrap();
    assert!(r.stable);
    let pair = r.axes[0].dominant_poles(1)[0];
    assert!(
        (pair.s.re + 0.055).abs() < 0.02 && (pair.s.im - 2.92).abs() < 0.1,
        "{pair:?}"
    );
    // ... and unstable on the physical stand-in
    let s = step_scenario("physical", "", [0.0; 3], 1.0, ANTX_PID);
    let r = analyze(&s, 0).unwrap();
    assert!(!r.stable);
    assert!(r.axes[0].poles.iter().any(|p| p.is_unstable()));
}
