//! Margins by search (`Campaign::run_margins`, `hybrid margins`): the delay margin found by
//! bisection against the loop analysis' linear delay margins, the bisection's bracket
//! checked by running both sides, the thesis' claim as a margin (a hybrid law with `delta`
//! is not held by adversarial noise of a band below it; the discontinuous baseline is), and
//! the bundled campaign's table (paired seeds, the same whatever the thread count).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use quad_sim::experiment::campaign::Bracket;
use quad_sim::experiment::loops::{analyze, closed_loop_poles};
use quad_sim::{Campaign, Scenario};
use std::ops::ControlFlow;

const STEP: &str = r#"
name = "roll_step"
duration_s = 8.0
[plant]
kind = "antx_attitude"
[initial]
attitude_euler_deg = [2, 0, 0]
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 0]
[[controllers]]
kind = "baseline"
kp = [10, 10, 2.8]
rate_limit_rad_s = [10, 10, 10]
rate_p = [0.08, 0.08, 0.2]
rate_i = [0.05, 0.05, 0.1]
rate_d = [0.0015, 0.0015, 0]
"#;

fn campaign(text: &str) -> Campaign {
    Campaign::from_toml_named(text, "<test>", None).unwrap()
}

fn all_margins(c: &Campaign, threads: usize) -> quad_sim::experiment::campaign::MarginResult {
    c.run_margins(threads, &|_| ControlFlow::Continue(()))
        .unwrap()
}

#[test]
fn the_searched_delay_margin_agrees_with_the_linear_delay_margin() {
    // a 2 deg roll step; success: within 5 deg from 6 s to the end of 8 s (an unstable
    // loop grows out of it, a stable one decays); the actuator delay searched in 1 ms steps
    let mut model: toml::Table = toml::from_str(
        r#"
name = "delay_margin"
seeds = 1
[success]
within_deg = 5
by_s = 6
[[margins]]
name = "delay"
parameter = "disturbances.actuator.delay_s"
from = 0.0
to = 0.1
resolution = 0.001
"#,
    )
    .unwrap();
    // the scenario inline
    model.insert(
        "scenario".into(),
        toml::Value::Table(toml::from_str(STEP).unwrap()),
    );
    let c = campaign(&toml::to_string(&model).unwrap());
    let found = all_margins(&c, 2).seeds[0].margin;

    // the linear model of the same loop with the same added delay (the loop model holds it
    // as more samples of the plant's input delay line): the smallest whose linear closed
    // loop is unstable; and the rate loop's margin, the outer loop open
    let base = Scenario::from_toml(STEP).unwrap();
    let with_added_delay = |ms: u32| {
        Scenario::from_toml(&format!(
            "{STEP}\n[disturbances.actuator]\ndelay_s = {}\n",
            f64::from(ms) * 0.001
        ))
        .unwrap()
    };
    let first_unstable = (0..100)
        .find(|&ms| !closed_loop_poles(&with_added_delay(ms), 0).unwrap().1)
        .unwrap();
    let linear = f64::from(first_unstable - 1) * 0.001;
    let rate_loop = analyze(&base, 0).unwrap().axes[0]
        .rate
        .as_ref()
        .unwrap()
        .margins
        .delay_margin_s
        .unwrap();
    println!(
        "delay margin: searched {found} s; linear closed loop {linear} s (first unstable added \
         delay {} ms); rate loop (outer open) PM / w_c {rate_loop:.4} s",
        first_unstable
    );
    assert!(
        (found - linear).abs() <= 0.15 * linear,
        "searched {found} s vs linear {linear} s"
    );
    // the rate loop's margin, the outer loop open, is the conservative one
    assert!(rate_loop <= found && (found - rate_loop) <= 0.2 * found);
}

#[test]
fn each_margin_is_a_survived_level_next_to_a_failed_one() {
    let c = Campaign::resolve("robustness_margins")
        .unwrap()
        .0
        .with_seeds(2)
        .unwrap();
    let result = all_margins(&c, 2);
    for m in result.seeds.iter().filter(|m| m.bracket == Bracket::Within) {
        let fam = &c.margins[m.family];
        let k = m.seed - c.file.first_seed;
        let survives = |level: f64| {
            let s = c.margin_scenario(m.family, m.group, k, level).unwrap();
            let r = quad_sim::sim::engine::run_with(
                &s,
                0,
                quad_sim::RunOptions { record: false },
                &mut |_| ControlFlow::Continue(()),
            )
            .unwrap();
            c.success
                .holds(r.status == quad_sim::ExitStatus::Completed, &r.metrics)
        };
        let step = if fam.to > fam.from {
            fam.resolution
        } else {
            -fam.resolution
        };
        let next = m.margin + step;
        assert!(
            survives(m.margin),
            "{} {}: {} survives",
            fam.name,
            m.controller,
            m.margin
        );
        assert!(
            !survives(next),
            "{} {}: {next} fails",
            fam.name,
            m.controller
        );
    }
}

#[test]
fn adversarial_noise_holds_the_baseline_but_not_a_hybrid_law_whose_delta_exceeds_its_band() {
    // thesis 3.1.2: a hybrid law with delta > alpha cannot be held near eta = 0; the
    // baseline can. The margin: the largest alpha each survives (within 10 deg by the end).
    let text = r#"
name = "adversarial_margin"
scenario = "adversarial_noise"
seeds = 1
[success]
within_deg = 10
[[margins]]
name = "adversarial"
parameter = "noise.attitude.alpha"
from = 0.0
to = 0.5
resolution = 0.005
"#;
    let c = campaign(text);
    let r = all_margins(&c, 2);
    let margin = |label: &str| {
        r.seeds
            .iter()
            .find(|m| m.controller == label)
            .unwrap()
            .margin
    };
    let (baseline, hybrid) = (margin("baseline"), margin("hybrid"));
    println!("adversarial alpha margin: baseline {baseline}, hybrid {hybrid} (delta 0.11)");
    // the scenario starts 170 deg away, eta_e(0) = cos(85 deg) = 0.087: any band that
    // covers it holds the baseline from the start
    assert!(baseline < 0.087 + 0.005, "baseline {baseline}");
    assert!(hybrid >= 0.11, "hybrid {hybrid} >= delta");
}

#[test]
fn the_bundled_margin_campaign_is_the_same_whatever_the_thread_count() {
    let c = Campaign::resolve("robustness_margins")
        .unwrap()
        .0
        .with_seeds(2)
        .unwrap();
    assert_eq!(c.margins.len(), 6);
    let one = all_margins(&c, 1);
    let two = all_margins(&c, 2);
    assert_eq!(one, two);
    // the thesis' claim where it shows: adversarial noise; the continuous law ignores the
    // sign (it cannot be fooled, it unwinds instead)
    let median = |family: &str, controller: &str| {
        one.summaries
            .iter()
            .find(|s| s.family == family && s.controller == controller)
            .unwrap()
            .median
    };
    assert!(median("adversarial", "hybrid") > median("adversarial", "baseline") + 0.1);
    assert!(median("adversarial", "continuous") >= median("adversarial", "hybrid"));
    // and where it does not: the delay margin is the rate loop's, the same law for all three
    let delay: Vec<f64> = ["baseline", "hybrid", "continuous"]
        .iter()
        .map(|c| median("delay", c))
        .collect();
    assert!(
        delay.iter().all(|d| (d - delay[0]).abs() <= 0.002),
        "{delay:?}"
    );
}

#[test]
fn the_loop_model_takes_the_added_actuator_delay_and_moment_gains() {
    // an added actuator delay of 5 ms at a 1 kHz rate loop is 5 more samples of the input
    // delay line; a moment gain scales the plant's input: the same margins as the plant
    // with those built in
    let with = |disturbances: &str, plant: &str| {
        Scenario::from_toml(&format!(
            "{}\n{disturbances}\n",
            STEP.replace(
                "kind = \"antx_attitude\"",
                &format!("kind = \"antx_attitude\"\n{plant}")
            )
        ))
        .unwrap()
    };
    let rate_margins = |s: &Scenario| {
        analyze(s, 0).unwrap().axes[0]
            .rate
            .as_ref()
            .unwrap()
            .margins
    };
    let added = with("[disturbances.actuator]\ndelay_s = 0.005", "");
    let built_in = with("", "input_delay_samples = 6");
    assert_eq!(rate_margins(&added), rate_margins(&built_in));
    let weak = with("[disturbances.actuator]\nmoment_gain = [0.5, 1, 1]", "");
    let weak_plant = with("", "moment_gain_rad_s2 = [225.355, 450.71, 163.9]");
    let (a, b) = (rate_margins(&weak), rate_margins(&weak_plant));
    assert!((a.crossover_rad_s.unwrap() - b.crossover_rad_s.unwrap()).abs() < 1e-9);
    // a delay of a fraction of a rate period cannot be held by the model: said so
    let fine = Scenario::from_toml(&format!(
        "{}\n[disturbances.actuator]\ndelay_s = 0.0005\n",
        STEP.replace("[plant]", "[rates]\nplant_hz = 2000\n[plant]")
    ))
    .unwrap();
    let e = analyze(&fine, 0).unwrap_err().to_string();
    assert!(e.contains("disturbances.actuator.delay_s"), "{e}");
}
