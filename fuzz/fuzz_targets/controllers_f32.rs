//! Every controller step in `f32` (the firmware's scalar) fed arbitrary inputs (see
//! `controllers.rs`).
#![no_main]

#[path = "controllers.rs"]
mod controllers;

libfuzzer_sys::fuzz_target!(|data: &[u8]| controllers::run::<f32>(data));
