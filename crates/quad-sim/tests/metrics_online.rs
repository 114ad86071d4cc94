//! The metrics are computed on line, row by row; a run without recording keeps no trace and
//! gives the same metrics, bit for bit, as the record does.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use quad_sim::experiment::bundled;
use quad_sim::{Metrics, RunOptions, Scenario, run_with};
use std::ops::ControlFlow;

#[test]
fn online_metrics_equal_the_records_and_need_no_record() {
    for (name, text) in bundled::SCENARIOS {
        let full = Scenario::from_toml(text).unwrap();
        // keep the test quick: at most 3 s of each scenario
        let s = if full.file.duration_s > 3.0 {
            Scenario::from_toml(&text.replace(
                &format!("duration_s = {:?}", full.file.duration_s),
                "duration_s = 3.0",
            ))
            .unwrap()
        } else {
            full
        };
        for i in 0..s.controllers.len() {
            let go = &mut |_| ControlFlow::Continue(());
            let rec = run_with(&s, i, RunOptions { record: true }, go).unwrap();
            let bare = run_with(&s, i, RunOptions { record: false }, go).unwrap();
            let again = Metrics::of(&rec.record, s.timing.dt(), s.transient_s);
            assert_eq!(rec.metrics, again, "{name}/{}", rec.label);
            assert_eq!(bare.metrics, rec.metrics, "{name}/{}", rec.label);
            assert!(bare.record.is_empty() && bare.record.jumps.is_empty());
            assert_eq!(bare.metrics.jumps as usize, rec.record.jumps.len());
            assert_eq!(rec.record.len() as u64, s.timing.steps);
        }
    }
}
