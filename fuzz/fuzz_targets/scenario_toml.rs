//! Scenario files: any bytes through the parser and the validation; a scenario that
//! validates is also run for at most 20 ms of simulated time (the engine meets whatever
//! the file configured). Never a panic, never an abort.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(scenario) = quad_sim::Scenario::from_toml(text) else {
        return;
    };
    let short = [("duration_s", toml::Value::Float(0.02))];
    if let Ok(short) = scenario.with_overrides(short, "<fuzz>") {
        let _ = quad_sim::run_all(&short);
    }
});
