//! Campaign files: any bytes through the parser and the validation (sweeps, margin
//! families, the named scenario resolved among the bundled ones). Never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = quad_sim::experiment::campaign::Campaign::from_toml_named(text, "<fuzz>", None);
});
