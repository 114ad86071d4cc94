//! External controllers' commands and the environment's actions from arbitrary bytes: the
//! engine at every level (ANT-X attitude plant and the full quadrotor) and `VecEnv::step`
//! either take a command or refuse it with an error; nothing panics, a refused command
//! steps nothing, and an accepted one never makes the plant state non-finite by itself
//! (a run may still end `NonFinite` only through the plant, which these short runs do not
//! reach).
#![no_main]

use quad_sim::Scenario;
use quad_sim::control::registry::ExternalLevel;
use quad_sim::sim::engine::{Engine, RunOptions};
use quad_sim::sim::env::{EnvConfig, StepOut, VecEnv};
use std::sync::OnceLock;

const ATTITUDE: &str = r#"
name = "fuzz_external"
duration_s = 0.05
[plant]
kind = "antx_attitude"
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 170]
[noise.attitude]
kind = "uniform"
sigma = 0.03
[[controllers]]
kind = "hybrid"
"#;

fn scenarios() -> &'static [(Scenario, ExternalLevel)] {
    static S: OnceLock<Vec<(Scenario, ExternalLevel)>> = OnceLock::new();
    S.get_or_init(|| {
        let attitude = Scenario::from_toml(ATTITUDE).expect("the fuzz scenario");
        let quad = Scenario::from_toml(
            quad_sim::experiment::bundled::find("antx_circle").expect("bundled"),
        )
        .expect("antx_circle")
        .with_overrides([("duration_s", toml::Value::Float(0.05))], "fuzz")
        .expect("short");
        let mut out = Vec::new();
        for level in [
            ExternalLevel::Moments,
            ExternalLevel::Rates,
            ExternalLevel::Attitude,
        ] {
            out.push((
                attitude.with_external("ext", level).expect("external"),
                level,
            ));
        }
        for level in ExternalLevel::ALL {
            out.push((quad.with_external("ext", level).expect("external"), level));
        }
        out
    })
}

fn values(data: &[u8]) -> impl Iterator<Item = f64> + '_ {
    data.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let all = scenarios();
    let (scenario, level) = &all[usize::from(pick) % all.len()];
    let width = level.width();
    let mut xs = values(rest);
    if pick & 0x80 == 0 {
        let index = scenario.controllers.len() - 1;
        let Ok(mut engine) = Engine::new(scenario, index, RunOptions { record: false }) else {
            return;
        };
        let mut command = vec![0.0; width];
        while engine.advance_to_control() {
            for c in command.iter_mut() {
                *c = xs.next().unwrap_or(0.0);
            }
            let before = engine.steps_done();
            match engine.apply(&command) {
                Ok(()) => assert!(engine.steps_done() == before + 1),
                Err(_) => {
                    assert_eq!(engine.steps_done(), before, "a refused command stepped");
                    break;
                }
            }
        }
    } else {
        let n = 2;
        let Ok(mut env) = VecEnv::new(scenario.clone(), n, EnvConfig::new("ext"), 1) else {
            return;
        };
        let mut obs = vec![0.0; n * env.observation_width()];
        let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let mut actions = vec![0.0; n * env.action_width()];
        for _ in 0..40 {
            for a in actions.iter_mut() {
                *a = xs.next().unwrap_or(0.0);
            }
            let stepped = env.step(
                &actions,
                StepOut {
                    observations: &mut obs,
                    rewards: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            );
            if stepped.is_err() {
                assert!(
                    actions.iter().any(|a| a.is_nan()),
                    "only NaN actions are refused"
                );
                break;
            }
            assert!(r.iter().all(|x| x.is_finite()), "rewards are finite: {r:?}");
        }
    }
});
