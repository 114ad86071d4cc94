//! Synthetic PX4 flight logs with a yaw error near 180 deg, which no real log in the test
//! data has: the baseline's flight of a bundled thesis scenario (3.1.2: the ANT-X attitude
//! plant, `K = (10, 10, 2.8)`, `w = 1`, +-10 rad/s; `yaw180_noise`: a 180 deg yaw setpoint
//! under uniform attitude noise sigma = 0.0349; `adversarial_noise`: 170 deg under the
//! crafted noise that holds the baseline there), written as PX4 v1.15 would log it, every
//! attitude-loop tick (250 Hz):
//!
//! - `vehicle_attitude` at the tick `t`: the *measured* attitude the loop used;
//! - `vehicle_attitude_setpoint` 200 us before it: the setpoint;
//! - `vehicle_rates_setpoint` 300 us after it: the baseline's rate setpoint of that tick;
//! - `vehicle_control_mode` (attitude control on), the scenario's gains as PX4 parameters
//!   (`MC_*RATE_MAX` in deg/s), `ver_sw_release` v1.15.0.
//!
//! Time starts at 1 s of "boot". `crates/hybrid-ulog/tests/data/synthetic_yaw180.ulg` and
//! `synthetic_adversarial.ulg` are these logs (`cargo run -p hybrid-tests --example
//! synthetic_ulog` writes them again; a test checks that the bytes agree).

use hybrid_ulog::writer::{FieldType, UlogWriter, WriterError};

/// Attitude-loop ticks per plant step of the scenario (1 kHz plant, 250 Hz loop).
const PLANT_STEPS_PER_TICK: usize = 4;

/// The committed synthetic logs: file name in hybrid-ulog's test data, bundled scenario.
pub const LOGS: [(&str, &str); 2] = [
    ("synthetic_yaw180.ulg", "yaw180_noise"),
    ("synthetic_adversarial.ulg", "adversarial_noise"),
];

/// The log of the baseline's flight in bundled scenario `name` (one of [`LOGS`]: their
/// gains are the thesis', written as the parameters).
pub fn baseline_flight_log(name: &str) -> Result<Vec<u8>, WriterError> {
    let scenario = crate::scenario(name);
    let runs =
        quad_sim::run_all(&scenario).map_err(|e| WriterError::UnknownTopic(e.to_string()))?;
    let run = crate::by_label(&runs, "baseline");
    let r = &run.record;
    let start_us: u64 = 1_000_000;
    let mut w = UlogWriter::new(start_us);
    w.info_u32("ver_sw_release", 0x010F_00FF)
        .info_str("ver_sw", &format!("synthetic-hybrid-attitude-{name}"))
        .info_str("sys_name", "hybrid-attitude quad-sim");
    for (name, value) in [
        ("MC_ROLL_P", 10.0f32),
        ("MC_PITCH_P", 10.0),
        ("MC_YAW_P", 2.8),
        ("MC_YAW_WEIGHT", 1.0),
        ("MC_ROLLRATE_MAX", 10f32.to_degrees()),
        ("MC_PITCHRATE_MAX", 10f32.to_degrees()),
        ("MC_YAWRATE_MAX", 10f32.to_degrees()),
        ("MC_ROLLRATE_P", 0.08),
        ("MC_PITCHRATE_P", 0.08),
        ("MC_YAWRATE_P", 0.2),
        ("MC_ROLLRATE_I", 0.05),
        ("MC_PITCHRATE_I", 0.05),
        ("MC_YAWRATE_I", 0.1),
        ("MC_ROLLRATE_D", 0.0015),
        ("MC_PITCHRATE_D", 0.0015),
        ("MC_YAWRATE_D", 0.0),
    ] {
        w.parameter_f32(name, value);
    }
    w.parameter_i32("SYS_AUTOSTART", 0);
    use FieldType::{Bool, F32, U8};
    w.format(
        "vehicle_attitude",
        &[
            (F32, "q", 4),
            (F32, "delta_q_reset", 4),
            (U8, "quat_reset_counter", 1),
        ],
    )?;
    w.format(
        "vehicle_attitude_setpoint",
        &[(F32, "q_d", 4), (F32, "yaw_sp_move_rate", 1)],
    )?;
    w.format(
        "vehicle_rates_setpoint",
        &[(F32, "roll", 1), (F32, "pitch", 1), (F32, "yaw", 1)],
    )?;
    w.format(
        "vehicle_control_mode",
        &[
            (Bool, "flag_control_attitude_enabled", 1),
            (Bool, "flag_control_rates_enabled", 1),
        ],
    )?;
    let mode = w.subscribe("vehicle_control_mode", 0)?;
    let attitude = w.subscribe("vehicle_attitude", 0)?;
    let setpoint = w.subscribe("vehicle_attitude_setpoint", 0)?;
    let rates = w.subscribe("vehicle_rates_setpoint", 0)?;
    w.data(mode, start_us, &[1.0, 1.0])?;
    for k in (0..r.t.len()).step_by(PLANT_STEPS_PER_TICK) {
        let t = start_us + (r.t[k] * 1e6).round() as u64;
        let q_d = r.q_d[k];
        w.data(
            setpoint,
            t.saturating_sub(200),
            &[q_d[0], q_d[1], q_d[2], q_d[3], 0.0],
        )?;
        let q = r.q_meas[k];
        w.data(
            attitude,
            t,
            &[q[0], q[1], q[2], q[3], 1.0, 0.0, 0.0, 0.0, 0.0],
        )?;
        let sp = r.rate_sp[k];
        w.data(rates, t + 300, &[sp[0], sp[1], sp[2]])?;
    }
    w.try_finish()
}
