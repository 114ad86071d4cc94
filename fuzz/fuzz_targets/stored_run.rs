//! The stored-run reader (`hybrid run LOG.mcap`, Python `Scenario.load` of a log): any bytes
//! as an MCAP file. Never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = hybrid_mcap::read_stored_run(data);
});
