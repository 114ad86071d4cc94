//! The vectorized environment: seeds reproduce, a tumble terminates, the step after an
//! episode's end resets that lane (Gymnasium's NEXT_STEP autoreset), a full-duration
//! episode truncates, and the reward is the documented integral.
#![allow(clippy::unwrap_used, clippy::panic)] // tests: a failed unwrap is a failed test

use quad_sim::Scenario;
use quad_sim::experiment::bundled;
use quad_sim::sim::env::{EnvConfig, ObservationMode, StepOut, VecEnv};

fn yaw_flip(duration_s: f64) -> Scenario {
    let text = bundled::SCENARIOS
        .iter()
        .find(|(n, _)| *n == "yaw180_noise")
        .unwrap()
        .1;
    let text = text.replace("duration_s = 3.0", &format!("duration_s = {duration_s}"));
    Scenario::from_toml(&format!(
        "{text}\n[[controllers]]\nkind = \"external\"\nlabel = \"agent\"\nlevel = \"moments\"\n"
    ))
    .unwrap()
}

struct Out {
    obs: Vec<f64>,
    reward: Vec<f64>,
    term: Vec<bool>,
    trunc: Vec<bool>,
}

impl Out {
    fn new(env: &VecEnv) -> Self {
        let n = env.len();
        Self {
            obs: vec![0.0; n * env.observation_width()],
            reward: vec![0.0; n],
            term: vec![false; n],
            trunc: vec![false; n],
        }
    }

    fn step(&mut self, env: &mut VecEnv, actions: &[f64]) {
        env.step(
            actions,
            StepOut {
                observations: &mut self.obs,
                rewards: &mut self.reward,
                terminated: &mut self.term,
                truncated: &mut self.trunc,
            },
        )
        .unwrap();
    }
}

#[test]
fn seeds_reproduce_and_lanes_differ_by_their_noise() {
    let mut env = VecEnv::new(yaw_flip(0.05), 3, EnvConfig::new("agent"), 2).unwrap();
    assert_eq!(env.observation_width(), 10);
    let mut a = Out::new(&env);
    env.reset(7, &mut a.obs).unwrap();
    let first = a.obs.clone();
    for _ in 0..10 {
        a.step(&mut env, &[0.1; 9]);
    }
    let after = a.obs.clone();
    env.reset(7, &mut a.obs).unwrap();
    assert_eq!(a.obs, first);
    for _ in 0..10 {
        a.step(&mut env, &[0.1; 9]);
    }
    assert_eq!(a.obs, after);
    // Different seeds, different noise: the measured error quaternions differ.
    assert_ne!(a.obs[..4], a.obs[10..14]);
    // At the start the measured error is about 180 deg of yaw: |q_e.z| near 1.
    assert!(first[3].abs() > 0.99, "{first:?}");
}

#[test]
fn full_moments_tumble_and_terminate_then_the_next_step_resets() {
    let mut config = EnvConfig::new("agent");
    config.action_repeat = 10;
    let mut env = VecEnv::new(yaw_flip(3.0), 1, config, 1).unwrap();
    let mut out = Out::new(&env);
    env.reset(0, &mut out.obs).unwrap();
    let mut steps = 0;
    while !out.term[0] {
        out.step(&mut env, &[1.0, 1.0, 1.0]);
        steps += 1;
        assert!(!out.trunc[0] && steps < 300, "no tumble in {steps} steps");
    }
    // 450 rad/s^2 of roll authority reaches 50 rad/s in about 0.11 s: a dozen steps of 10 ms.
    assert!((5..=30).contains(&steps), "{steps}");
    assert!(
        out.reward[0] < -10.0,
        "the termination is paid: {}",
        out.reward[0]
    );
    // NEXT_STEP autoreset: the action is ignored, the first observation comes back.
    out.step(&mut env, &[f64::MAX, 0.0, 0.0]);
    assert_eq!(
        (out.reward[0], out.term[0], out.trunc[0]),
        (0.0, false, false)
    );
    assert!(
        out.obs[3].abs() > 0.99,
        "back at the yaw flip: {:?}",
        &out.obs[..4]
    );
    assert!(out.obs[4..7].iter().all(|w| w.abs() < 0.1), "at rest again");
}

#[test]
fn an_episode_of_zero_moments_truncates_at_the_duration_and_pays_the_error_integral() {
    let mut env = VecEnv::new(yaw_flip(0.1), 1, EnvConfig::new("agent"), 1).unwrap();
    let mut out = Out::new(&env);
    env.reset(0, &mut out.obs).unwrap();
    let mut total = 0.0;
    let mut steps = 0;
    loop {
        out.step(&mut env, &[0.0; 3]);
        total += out.reward[0];
        steps += 1;
        if out.trunc[0] {
            break;
        }
        assert!(!out.term[0]);
    }
    // 100 ticks of 1 ms at 180 deg, no rate, no effort: -pi * 0.1 s.
    assert_eq!(steps, 100);
    assert!((total + std::f64::consts::PI * 0.1).abs() < 1e-9, "{total}");
    assert!((env.episode_returns()[0] - total).abs() < 1e-12);
}

#[test]
fn the_full_observation_is_the_engines_row_and_bad_settings_are_named() {
    let mut config = EnvConfig::new("agent");
    config.observation = ObservationMode::Full;
    let env = VecEnv::new(yaw_flip(0.05), 2, config, 1).unwrap();
    assert_eq!(env.observation_width(), 37);
    assert_eq!(env.observation_names().len(), 37);
    let e = VecEnv::new(yaw_flip(0.05), 2, EnvConfig::new("baseline"), 1)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("built-in law"), "{e}");
    let mut config = EnvConfig::new("agent");
    config.action_repeat = 0;
    let e = VecEnv::new(yaw_flip(0.05), 2, config, 1)
        .err()
        .unwrap()
        .to_string();
    assert_eq!(e, "action_repeat: must be at least 1");
}

#[test]
fn a_nan_action_steps_no_lane_and_huge_actions_pay_the_clipped_effort() {
    use quad_sim::sim::engine::TruthState;
    let mut env = VecEnv::new(yaw_flip(1.0), 4, EnvConfig::new("agent"), 1).unwrap();
    let mut out = Out::new(&env);
    env.reset(0, &mut out.obs).unwrap();
    let mut actions = vec![0.0; 12];
    actions[7] = f64::NAN; // lane 2, u_pitch
    let e = env
        .step(
            &actions,
            StepOut {
                observations: &mut out.obs,
                rewards: &mut out.reward,
                terminated: &mut out.term,
                truncated: &mut out.trunc,
            },
        )
        .unwrap_err()
        .to_string();
    assert_eq!(e, "action of vehicle 2: u_pitch is NaN");
    let mut truth = vec![0.0; 4 * TruthState::WIDTH];
    env.truth(&mut truth);
    assert!(
        truth.chunks(TruthState::WIDTH).all(|row| row[0] == 0.0),
        "no lane stepped"
    );
    // An action beyond the space pays the effort of the clipped action, not nothing.
    let mut a = Out::new(&env);
    env.reset(0, &mut a.obs).unwrap();
    a.step(&mut env, &[1e200; 12]);
    let huge = a.reward.clone();
    env.reset(0, &mut a.obs).unwrap();
    a.step(&mut env, &[1.0; 12]);
    assert_eq!(huge, a.reward);
    assert!(huge.iter().all(|r| *r < -0.0003), "{huge:?}");
}

#[test]
fn a_reset_without_a_seed_never_replays_a_seed() {
    let mut env = VecEnv::new(yaw_flip(0.002), 3, EnvConfig::new("agent"), 1).unwrap();
    let mut out = Out::new(&env);
    env.reset(10, &mut out.obs).unwrap();
    let mut seen = vec![out.obs.clone()];
    // one episode ends (2 ticks), the autoreset step starts episode 1 of every lane
    for _ in 0..3 {
        out.step(&mut env, &[0.0; 9]);
    }
    seen.push(out.obs.clone());
    env.reset_next(&mut out.obs).unwrap(); // episode 2
    seen.push(out.obs.clone());
    for i in 0..seen.len() {
        for j in 0..i {
            assert_ne!(seen[i], seen[j], "episodes {j} and {i} start alike");
        }
    }
}
