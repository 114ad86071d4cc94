//! Bad scenario files get a clear error naming the file, the field and the problem; every
//! bundled scenario loads.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use quad_sim::{Scenario, ScenarioError};

const GOOD: &str = r#"
name = "ok"
duration_s = 1.0
[plant]
kind = "antx_attitude"
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 90]
[[controllers]]
kind = "hybrid"
delta = 0.11
"#;

fn err(text: &str) -> String {
    Scenario::from_toml(text).unwrap_err().to_string()
}

#[test]
fn the_good_one_loads_with_spec_defaults() {
    let s = Scenario::from_toml(GOOD).unwrap();
    assert_eq!(s.timing.plant_hz, 1000);
    assert_eq!((s.timing.rate_divider, s.timing.attitude_divider), (1, 4));
    assert_eq!(s.timing.steps, 1000);
    assert_eq!(s.controllers[0].label, "hybrid");
    // and it round-trips through TOML
    let again = Scenario::from_toml(&s.to_toml()).unwrap();
    assert_eq!(again, s);
}

#[test]
fn unknown_keys_are_rejected_with_their_path() {
    let e = err(&GOOD.replace("delta = 0.11", "delta = 0.11\ndeltaa = 3"));
    assert!(
        e.starts_with("<string>: controllers[0].deltaa: unknown field `deltaa`"),
        "{e}"
    );
    assert!(e.ends_with("(line 12, column 1)"), "{e}");
    let e = err(&GOOD.replace("[plant]", "[plant]\ninertia = 3"));
    assert!(
        e.contains(
            "plant.inertia: unknown field `inertia`, expected one of `kind`, `model`, `rate_damping_1_s`"
        ),
        "{e}"
    );
    let e = err(&GOOD.replace("duration_s = 1.0", "duration_s = 1.0\nduraton = 2"));
    assert!(e.contains("unknown field `duraton`"), "{e}");
}

#[test]
fn wrong_types_and_missing_keys_name_the_field() {
    let e = err(&GOOD.replace("duration_s = 1.0", "duration_s = \"long\""));
    assert!(e.contains("duration_s") && e.contains("line 3"), "{e}");
    let e = err(&GOOD.replace("kind = \"hybrid\"", "kind = \"hybird\""));
    assert!(
        e.contains("controllers[0].kind") && e.contains("hybird"),
        "{e}"
    );
    let e = err(&GOOD.replace("duration_s = 1.0\n", ""));
    assert!(e.contains("missing field `duration_s`"), "{e}");
}

#[test]
fn nan_negative_and_out_of_range_values_are_rejected() {
    let cases = [
        (
            "duration_s = 1.0",
            "duration_s = nan",
            "duration_s: must be finite (got NaN)",
        ),
        (
            "duration_s = 1.0",
            "duration_s = -1.0",
            "duration_s: must be > 0 (got -1)",
        ),
        (
            "delta = 0.11",
            "delta = -0.2",
            "controllers[0].delta: must be >= 0 (got -0.2)",
        ),
        (
            "delta = 0.11",
            "delta = 0.11\nkp = [10, -1, 2]",
            "controllers[0].kp[1]: must be >= 0",
        ),
        (
            "delta = 0.11",
            "delta = 0.11\nyaw_weight = 1.5",
            "controllers[0].yaw_weight: must be in [0, 1]",
        ),
        (
            "delta = 0.11",
            "delta = 0.11\nh0 = 2",
            "controllers[0].h0: must be 1 or -1 (got 2)",
        ),
        (
            "delta = 0.11",
            "delta = 0.11\nrate_i = [0.1, inf, 0.1]",
            "controllers[0].rate_i[1]: must be finite",
        ),
        (
            "attitude_euler_deg = [0, 0, 90]",
            "attitude_euler_deg = [0, 95, 90]",
            "reference.attitude_euler_deg[1]: pitch must be in [-90, 90] deg",
        ),
        (
            "attitude_euler_deg = [0, 0, 90]",
            "attitude_quat_wxyz = [0, 0, 0, 0]",
            "reference.attitude_quat_wxyz: must not be zero",
        ),
    ];
    for (from, to, expected) in cases {
        let e = err(&GOOD.replace(from, to));
        assert!(e.contains(expected), "{to}: {e}");
    }
}

#[test]
fn inertia_must_be_spd() {
    let text = GOOD
        .replace(
            "kind = \"antx_attitude\"",
            "kind = \"rigid_body\"\ninertia_kg_m2 = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]",
        )
        .replace("kind = \"hybrid\"\ndelta = 0.11", "kind = \"mayhew\"");
    let e = err(&text);
    assert!(
        e.contains("plant.inertia_kg_m2: must be symmetric positive-definite"),
        "{e}"
    );
    let e = err(&text.replace(
        "[[1, 2, 0], [2, 1, 0], [0, 0, 1]]",
        "[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]",
    ));
    assert!(e.contains("symmetric positive-definite"), "asymmetric: {e}");
    let e = err(&text.replace("inertia_kg_m2 = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]\n", ""));
    assert!(e.contains("plant.inertia_kg_m2: missing"), "{e}");
    let ok = text.replace("[[1, 2, 0], [2, 1, 0], [0, 0, 1]]", "[4.35, 4.33, 3.664]");
    Scenario::from_toml(&ok).unwrap();
}

#[test]
fn controllers_must_fit_the_plant_and_take_their_own_parameters() {
    let e = err(&GOOD.replace(
        "kind = \"antx_attitude\"",
        "kind = \"rigid_body\"\ninertia_kg_m2 = 1.0",
    ));
    assert!(
        e.contains(
            "controllers[0].kind: `hybrid` gives normalized moments, but the plant takes torques"
        ),
        "{e}"
    );
    let e = err(&GOOD.replace("delta = 0.11", "delta = 0.11\nc_p = 3.0"));
    assert!(
        e.contains("controllers[0].c_p: not a parameter of `hybrid`"),
        "{e}"
    );
    let e = err(&GOOD.replace(
        "kind = \"hybrid\"\ndelta = 0.11",
        "kind = \"baseline\"\ndelta = 0.11",
    ));
    assert!(
        e.contains("controllers[0].delta: `baseline` has no hysteresis"),
        "{e}"
    );
    let none = format!(
        "controllers = []\n{}",
        GOOD.replace("[[controllers]]\nkind = \"hybrid\"\ndelta = 0.11\n", "")
    );
    let e = err(&none);
    assert!(
        e.contains("controllers: at least one controller is needed"),
        "{e}"
    );
}

#[test]
fn rates_must_divide_the_plant_rate() {
    let e = err(&GOOD.replace("[plant]", "[rates]\nattitude_loop_hz = 300\n[plant]"));
    assert!(
        e.contains("rates.attitude_loop_hz: must divide rates.plant_hz = 1000"),
        "{e}"
    );
    let e = err(&GOOD.replace(
        "[plant]",
        "[rates]\nrate_loop_hz = 200\nattitude_loop_hz = 250\n[plant]",
    ));
    assert!(
        e.contains("rates.attitude_loop_hz: must divide rates.rate_loop_hz"),
        "{e}"
    );
}

#[test]
fn a_missing_file_names_the_file() {
    let e = Scenario::load("no/such/scenario.toml").unwrap_err();
    assert!(matches!(e, ScenarioError::Io { .. }));
    assert!(
        e.to_string()
            .starts_with("no/such/scenario.toml: cannot read"),
        "{e}"
    );
}

#[test]
fn every_bundled_scenario_loads() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(
                s.file.name,
                path.file_stem().unwrap().to_str().unwrap(),
                "name matches file"
            );
            n += 1;
        }
    }
    assert!(n >= 6, "{n} scenarios");
}

#[test]
fn quadrotor_needs_a_trajectory_and_attitude_plants_a_reference() {
    let quad = GOOD.replace("kind = \"antx_attitude\"", "kind = \"quadrotor\"");
    let e = err(&quad);
    assert!(
        e.contains("trajectory: missing: a quadrotor follows a [trajectory]"),
        "{e}"
    );
    let e = err(&GOOD.replace(
        "[reference]",
        "[trajectory]\nkind = \"hold\"\nposition_ned_m = [0, 0, -1]\n[reference]",
    ));
    assert!(
        e.contains("trajectory: only for plant kind = \"quadrotor\""),
        "{e}"
    );
    let ok = quad.replace("[reference]\nkind = \"hold\"\nattitude_euler_deg = [0, 0, 90]", "[trajectory]\nkind = \"circle\"\nposition_ned_m = [0, 0, -1.5]\nradius_m = 1.0\nangular_rate_rad_s = 1.0");
    let s = Scenario::from_toml(&ok).unwrap();
    assert_eq!(s.timing.position_divider, 10);
    let e = err(&ok.replace("radius_m = 1.0", "radius_m = -1.0"));
    assert!(
        e.contains("trajectory.radius_m: must be > 0 (got -1)"),
        "{e}"
    );
    let e = err(&ok.replace(
        "[plant]\nkind = \"quadrotor\"",
        "[plant]\nkind = \"quadrotor\"\nmass_kg = 1.0",
    ));
    assert!(
        e.contains("plant.thrust_max_n: 4 motors of 1.47 N cannot lift 1 kg"),
        "{e}"
    );
    let e = err(&GOOD.replace(
        "[plant]\nkind = \"antx_attitude\"",
        "[plant]\nkind = \"antx_attitude\"\nmass_kg = 1.0",
    ));
    assert!(
        e.contains("plant.mass_kg: only for kind = \"quadrotor\""),
        "{e}"
    );
}

#[test]
fn toml_syntax_errors_give_line_and_column_on_one_line() {
    let e = err(&GOOD.replace("delta = 0.11", "delta = = 0.11"));
    assert!(
        e.starts_with("<string>: TOML syntax error at line 11, column 9: "),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
}

#[test]
fn antx_models_take_only_their_own_keys() {
    let antx = |extra: &str| {
        GOOD.replace(
            "[plant]\nkind = \"antx_attitude\"",
            &format!("[plant]\nkind = \"antx_attitude\"\n{extra}"),
        )
    };
    // The default model is the identified one, with the identified parameters.
    let s = Scenario::from_toml(GOOD).unwrap();
    assert_eq!(s.plant, quad_sim::Plant::antx());
    let s = Scenario::from_toml(&antx(
        "rate_damping_1_s = [1, 2, 3]\nmoment_gain_rad_s2 = [400, 410, 150]\ninput_delay_samples = 2",
    ))
    .unwrap();
    let quad_sim::Plant::AntxIdentified(axes) = s.plant else {
        panic!("identified")
    };
    assert_eq!(axes.damping.z, 3.0);
    assert_eq!(axes.moment_gain.y, 410.0);
    assert_eq!(axes.input_delay_samples, 2);
    // ... and it round-trips through TOML.
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    let physical = Scenario::from_toml(&antx("model = \"physical\"")).unwrap();
    assert_eq!(physical.plant, quad_sim::Plant::antx_physical());

    for (extra, expected) in [
        (
            "torque_max_n_m = [1, 1, 1]",
            "plant.torque_max_n_m: only for model = \"physical\" (this plant's model is \"identified\")",
        ),
        (
            "actuator_time_constant_s = 0.01",
            "plant.actuator_time_constant_s: only for model = \"physical\"",
        ),
        (
            "inertia_kg_m2 = 0.01",
            "plant.inertia_kg_m2: the identified ANT-X model has no inertia",
        ),
        (
            "model = \"physical\"\ninput_delay_samples = 1",
            "plant.input_delay_samples: only for model = \"identified\" (this plant's model is \"physical\")",
        ),
        (
            "moment_gain_rad_s2 = [450, 0, 160]",
            "plant.moment_gain_rad_s2[1]: must be > 0 (got 0)",
        ),
        (
            "input_delay_samples = 100000",
            "plant.input_delay_samples: at most 1000 rate-loop samples (got 100000)",
        ),
        ("model = \"fancy\"", "unknown variant `fancy`"),
        (
            "rate_damping_1_s = [2.6, -1, 2.6]",
            "plant.rate_damping_1_s[1]: must be >= 0 (got -1)",
        ),
        (
            "model = \"physical\"\nrate_damping_1_s = [1, 1, 1]",
            "plant.rate_damping_1_s: only for model = \"identified\"",
        ),
    ] {
        let e = err(&antx(extra));
        assert!(e.contains(expected), "{extra}: {e}");
    }
    let e = err(&GOOD.replace(
        "[plant]\nkind = \"antx_attitude\"",
        "[plant]\nkind = \"kinematic\"\nmodel = \"identified\"",
    ));
    assert!(
        e.contains("plant.model: only for kind = \"antx_attitude\""),
        "{e}"
    );
    let e = err(&GOOD.replace(
        "[plant]\nkind = \"antx_attitude\"",
        "[plant]\nkind = \"kinematic\"\nrate_damping_1_s = [1, 1, 1]",
    ));
    assert!(
        e.contains("plant.rate_damping_1_s: only for kind = \"antx_attitude\" (model = \"identified\") or \"quadrotor\""),
        "{e}"
    );
    // A torque law cannot drive the identified model (it has no torque scale).
    let e = err(&GOOD.replace(
        "kind = \"hybrid\"\ndelta = 0.11",
        "kind = \"mayhew\"\ndelta = 0.11",
    ));
    assert!(
        e.contains("controllers[0].kind: `mayhew` gives torques, but the plant takes normalized moments (the identified ANT-X model has no torque scale"),
        "{e}"
    );
}

#[test]
fn attitude_noise_keys_of_another_kind_name_the_kinds_that_take_them() {
    let noisy = |keys: &str| {
        GOOD.replace(
            "[[controllers]]",
            &format!("[noise.attitude]\n{keys}\n[[controllers]]"),
        )
    };
    let e = err(&noisy("kind = \"none\"\nsigma = 0.1"));
    assert!(
        e.contains(
            "noise.attitude.sigma: not a parameter of kind = \"none\" (only \"uniform\" or \"gaussian\" take it)"
        ),
        "{e}"
    );
    assert!(e.ends_with("(line 11, column 1)"), "{e}");
    let e = err(&noisy("kind = \"gaussian\"\nsigma = 0.1\nalpha = 0.2"));
    assert!(
        e.contains("noise.attitude.alpha: not a parameter of kind = \"gaussian\" (only \"adversarial\" takes it)"),
        "{e}"
    );
    let e = err(&noisy("kind = \"uniform\"\nsigmaa = 0.1"));
    assert!(
        e.contains("noise.attitude.sigmaa: unknown field `sigmaa`, expected one of `kind`, `sigma`, `delay_s`"),
        "{e}"
    );
    let e = err(&noisy("kind = \"uniform\""));
    assert!(e.contains("noise.attitude.sigma: missing"), "{e}");
    let e = err(&noisy("kind = \"adversarial\"\nalpha = 1.5"));
    assert!(
        e.contains("noise.attitude.alpha: must be <= 1 (got 1.5)"),
        "{e}"
    );
    let e = err(&noisy("kind = \"none\"\ndelay_s = 0.0005"));
    assert!(
        e.contains("noise.attitude.delay_s: must be a whole number of plant steps"),
        "{e}"
    );
}
