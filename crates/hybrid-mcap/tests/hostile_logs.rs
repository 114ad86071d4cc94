//! The stored-run reader on inputs the fuzzer found (`fuzz/fuzz_targets/stored_run.rs`):
//! each gives an error naming the problem, never a panic.

#![allow(clippy::unwrap_used)]

use std::path::Path;

fn data(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(name),
    )
    .unwrap()
}

/// Found 2026-12-17 after 240,000 runs: a metadata index whose length wraps `offset +
/// length` past `u64::MAX` made the mcap crate (0.26) slice backwards and panic. The
/// fuzzer's own input was lost uncommitted (`*.mcap` was ignored by git); this file is the
/// same defect rebuilt: `mayhew_stabilization` flown 0.05 s, its `run` metadata index's
/// length set to 2^64 - 16 and the summary CRC recomputed (without the check it panics
/// at mcap's `read.rs:954`).
#[test]
fn a_metadata_index_that_wraps_is_an_error_not_a_panic() {
    let bytes = data("fuzz-stored-run-metadata-index-wraps.mcap");
    let e = hybrid_mcap::read_stored_run(&bytes).unwrap_err();
    assert_eq!(e.to_string(), "a metadata index points outside the file");
}

/// A log written before issue 27 (every topic at every plant step; `yaw180_noise` flown
/// 0.05 s by the previous layout's writer): its stored scenario and controllers still read,
/// so `hybrid run OLD.mcap` reruns it in the current layout.
#[test]
fn a_log_of_the_layout_before_issue_27_still_gives_its_stored_run() {
    let bytes = data("yaw180_noise-before-issue-27.mcap");
    let stored = hybrid_mcap::read_stored_run(&bytes).unwrap();
    assert_eq!(stored.controllers, ["baseline", "hybrid"]);
    let scenario = quad_sim::Scenario::from_toml(&stored.scenario_toml).unwrap();
    assert_eq!(scenario.file.name, "yaw180_noise");
    // and its topics are the old ones, so this is the old layout
    let topics: std::collections::BTreeSet<String> = mcap::Summary::read(&bytes)
        .unwrap()
        .unwrap()
        .channels
        .values()
        .map(|c| c.topic.clone())
        .collect();
    assert!(topics.contains("/baseline/attitude") && !topics.contains("/baseline/truth"));
}
