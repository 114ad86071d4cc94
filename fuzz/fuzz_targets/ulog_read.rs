//! PX4 ULog logs (`hybrid params`, `hybrid replay`, Python `ulog_params`, `replay`): any
//! bytes as a file, read, then the gains and the replay when it reads. Never a panic that
//! escapes the reader (its own are caught and kept quiet), never an abort.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::io::Write;

fuzz_target!(|data: &[u8]| {
    hybrid_ulog::quiet_parser_panics();
    let path = std::env::temp_dir().join(format!("hybrid-fuzz-{}.ulg", std::process::id()));
    let Ok(mut file) = std::fs::File::create(&path) else {
        return;
    };
    if file.write_all(data).is_err() {
        return;
    }
    drop(file);
    if let Ok(log) = hybrid_ulog::read(&path, hybrid_ulog::replay::REPLAY_TOPICS) {
        let _ = log.controller_toml();
        let options = hybrid_ulog::replay::ReplayOptions {
            allow_truncated: true,
            ..Default::default()
        };
        if let Ok(r) = hybrid_ulog::replay::replay(&log, &options) {
            let _ = hybrid_ulog::replay::table(&r);
        }
    }
});
