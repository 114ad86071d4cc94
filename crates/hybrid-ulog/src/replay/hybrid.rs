//! The hybrid beside the baseline: what the hybrid law did differently on the same inputs.

use super::AGREEMENT_TOLERANCE_RAD_S;
use super::laws::ReplaySample;
use super::stats::{Agreement, agreement};

/// What the hybrid law did differently from the baseline on the same inputs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HybridDifference {
    /// Its `delta`.
    pub delta: f64,
    /// Samples where `h` differs from the baseline's sign.
    pub samples_sign_differs: usize,
    /// Log times of the first and last of them \[s\].
    pub sign_differs_span_s: Option<(f64, f64)>,
    /// Jumps of `h`.
    pub hybrid_jumps: u32,
    /// Sign changes of the baseline.
    pub baseline_sign_changes: u32,
    /// Samples where some axis differs by more than [`AGREEMENT_TOLERANCE_RAD_S`].
    pub samples_rate_differs: usize,
    /// `|hybrid - baseline|` per axis.
    pub rate_difference: Agreement,
    /// The hybrid against PX4's log.
    pub against_log: Agreement,
    /// Largest attitude error in the replay, `2 acos|eta_e|` \[deg\].
    pub max_error_deg: f64,
}

pub(super) fn hybrid_difference(samples: &[ReplaySample], delta: f64) -> HybridDifference {
    let differs: Vec<&ReplaySample> = samples
        .iter()
        .filter(|s| s.hybrid_h != s.baseline_sign)
        .collect();
    let secs = |s: &ReplaySample| s.t_us as f64 * 1e-6;
    let baseline_sign_changes = samples
        .windows(2)
        .filter(|w| w[0].baseline_sign != w[1].baseline_sign)
        .count();
    let max_error_deg = samples
        .iter()
        .map(|s| (2.0 * s.eta_e.abs().min(1.0).acos()).to_degrees())
        .fold(0.0, f64::max);
    HybridDifference {
        delta,
        samples_sign_differs: differs.len(),
        sign_differs_span_s: differs
            .first()
            .zip(differs.last())
            .map(|(a, b)| (secs(a), secs(b))),
        hybrid_jumps: samples.iter().filter(|s| s.hybrid_jumped).count() as u32,
        baseline_sign_changes: baseline_sign_changes as u32,
        samples_rate_differs: samples
            .iter()
            .filter(|s| {
                (0..3).any(|i| (s.hybrid[i] - s.baseline[i]).abs() > AGREEMENT_TOLERANCE_RAD_S)
            })
            .count(),
        rate_difference: agreement(samples, |s| (s.hybrid, s.baseline)),
        against_log: agreement(samples, |s| (s.hybrid, s.logged)),
        max_error_deg,
    }
}
