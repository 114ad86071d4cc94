//! The synthetic PX4 logs in hybrid-ulog's test data are what
//! `hybrid_tests::synthetic_ulog` writes: the baseline's simulated flights, byte for byte
//! (regenerate with `cargo run -p hybrid-tests --example synthetic_ulog` after a change that
//! moves the simulation, and say why in the commit).

#![allow(clippy::unwrap_used, clippy::panic)]

use hybrid_tests::synthetic_ulog::{LOGS, baseline_flight_log};
use std::path::Path;

#[test]
fn the_committed_synthetic_logs_are_the_simulated_flights() {
    for (file, scenario) in LOGS {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../crates/hybrid-ulog/tests/data")
            .join(file);
        let committed = std::fs::read(&path).unwrap();
        let generated = baseline_flight_log(scenario).unwrap();
        assert!(
            committed == generated,
            "{file} is not the flight of {scenario} any more ({} vs {} bytes): regenerate it \
             with `cargo run -p hybrid-tests --example synthetic_ulog`",
            committed.len(),
            generated.len()
        );
    }
}
