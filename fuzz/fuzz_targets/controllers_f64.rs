//! Every controller step in `f64` fed arbitrary inputs (see `controllers.rs`).
#![no_main]

#[path = "controllers.rs"]
mod controllers;

libfuzzer_sys::fuzz_target!(|data: &[u8]| controllers::run::<f64>(data));
