//! The replay: its options and errors, the loop over the logged rate setpoints, and the
//! [`Replay`] it makes.

use super::hybrid::{HybridDifference, hybrid_difference};
use super::inputs::{Inputs, usable};
use super::laws::{Laws, ReplaySample};
use super::parameters::ParameterTimeline;
use super::semantics::{Detection, Semantics, detect};
use super::stats::{Agreement, agreement, percentile};
use crate::Ulog;

/// How to replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayOptions {
    /// Hysteresis half-width of the hybrid law (dimensionless, `>= 0`).
    pub delta: f64,
    /// The semantics to replay with (`None`: [`detect`]ed).
    pub semantics: Option<Semantics>,
    /// A sample's inputs count as *fresh* when both the attitude and the setpoint are at
    /// most this much older than its rate setpoint \[s\] (default 5 ms, about a tick of a
    /// 200-250 Hz loop): then they are most likely the inputs PX4 used, and the replay
    /// should match (at 250 Hz an unlogged attitude can still come between).
    pub fresh_age_s: f64,
    /// Replay a truncated log (one that ends partway through a record) up to its last
    /// whole record; refused otherwise.
    pub allow_truncated: bool,
}

impl Default for ReplayOptions {
    /// The thesis' `delta = 0.11`, the detected semantics.
    fn default() -> Self {
        Self {
            delta: 0.11,
            semantics: None,
            fresh_age_s: 0.005,
            allow_truncated: false,
        }
    }
}

/// Why a log cannot be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// Topics or fields the replay needs are not in the log.
    #[error("replaying {file}: the log lacks {}", missing.join(", "))]
    Missing {
        /// The file.
        file: String,
        /// `topic` or `topic.field`.
        missing: Vec<String>,
    },
    /// Parameters the law needs are not in the log.
    #[error("replaying {file}: the log lacks the parameters {} ({semantics} semantics)", missing.join(", "))]
    MissingParameters {
        /// The file.
        file: String,
        /// The semantics' name.
        semantics: &'static str,
        /// Their names.
        missing: Vec<String>,
    },
    /// A parameter the law needs is out of its range.
    #[error("replaying {file}: parameter {name} = {value} {problem}")]
    BadParameter {
        /// The file.
        file: String,
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// What is wrong.
        problem: &'static str,
    },
    /// No rate setpoint sample could be replayed.
    #[error("replaying {file}: no sample to replay ({reason})")]
    NoSamples {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// The log's firmware ran a law no semantics reproduces.
    #[error("replaying {file}: {reason}; pass a semantics to replay it anyway")]
    Unsupported {
        /// The file.
        file: String,
        /// What differs.
        reason: String,
    },
    /// The log ends partway through a record.
    #[error(
        "replaying {file}: the log is truncated (it ends partway through a record); allow \
         truncated logs to replay the part before it"
    )]
    Truncated {
        /// The file.
        file: String,
    },
    /// `delta` out of range.
    #[error("delta must be finite and >= 0, not {0}")]
    BadDelta(f64),
    /// The fresh-input age out of range.
    #[error("the fresh-input age must be finite and >= 0 s, not {0}")]
    BadFreshAge(f64),
}

/// A replayed log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Replay {
    /// The file.
    pub file: String,
    /// `ver_sw_release`, when the log has one.
    pub px4_version: Option<String>,
    /// `ver_sw` (the firmware's git hash).
    pub ver_sw: Option<String>,
    /// `SYS_AUTOSTART`.
    pub airframe: Option<f64>,
    /// False when the log was truncated (replayed up to its last whole record).
    pub complete: bool,
    /// The semantics detected.
    pub detected: Detection,
    /// The semantics replayed with (the detected one unless asked otherwise).
    pub semantics: Semantics,
    /// Rate setpoint samples in the log.
    pub rates_samples: usize,
    /// Those left out because the attitude law did not run, or did not alone (rattitude,
    /// the yaw-rate override, fixed-wing flight).
    pub skipped_inactive: usize,
    /// Those left out because no attitude or setpoint came before them.
    pub skipped_no_input: usize,
    /// Those left out because an input or the logged rate was not finite, or a quaternion
    /// had zero norm.
    pub skipped_bad_input: usize,
    /// Parameter changes in flight applied.
    pub parameter_changes: usize,
    /// Median and 95th percentile of the attitude's age \[ms\].
    pub attitude_age_ms: (f64, f64),
    /// Median and 95th percentile of the setpoint's age \[ms\].
    pub setpoint_age_ms: (f64, f64),
    /// The replay of the firmware's law against PX4's log, every sample.
    pub agreement: Agreement,
    /// The fresh-input age used \[s\] ([`ReplayOptions::fresh_age_s`]).
    pub fresh_age_s: f64,
    /// Samples whose inputs are fresh.
    pub fresh_samples: usize,
    /// The agreement on those (`None` when there is none).
    pub fresh_agreement: Option<Agreement>,
    /// The hybrid law against the baseline.
    pub hybrid: HybridDifference,
    /// Every replayed sample, in time order (not in the JSON summary).
    #[serde(skip)]
    pub samples: Vec<ReplaySample>,
}

/// Replay `log` (read with at least [`REPLAY_TOPICS`](super::REPLAY_TOPICS)).
pub fn replay(log: &Ulog, options: &ReplayOptions) -> Result<Replay, ReplayError> {
    if !(options.delta.is_finite() && options.delta >= 0.0) {
        return Err(ReplayError::BadDelta(options.delta));
    }
    if !(options.fresh_age_s.is_finite() && options.fresh_age_s >= 0.0) {
        return Err(ReplayError::BadFreshAge(options.fresh_age_s));
    }
    if !log.complete && !options.allow_truncated {
        return Err(ReplayError::Truncated {
            file: log.file.clone(),
        });
    }
    let detected = detect(log);
    if let (None, Some(reason)) = (options.semantics, &detected.unsupported) {
        return Err(ReplayError::Unsupported {
            file: log.file.clone(),
            reason: reason.clone(),
        });
    }
    let semantics = options.semantics.unwrap_or(detected.semantics);
    let inputs = Inputs::from_log(log, semantics)?;
    let mut params = ParameterTimeline::new(log, semantics)?;
    params.advance(0);
    let mut laws = Laws::new(&params.current, semantics, options.delta as f32, log)?;

    let rates = &inputs.rates;
    let (mut skipped_inactive, mut skipped_no_input, mut skipped_bad_input) = (0, 0, 0);
    let mut samples = Vec::with_capacity(rates.timestamp_us.len());
    let mut first = true;
    for (k, &t) in rates.timestamp_us.iter().enumerate() {
        let mode = inputs.mode_at(t, semantics);
        let Some(pair) = inputs.pair(t, semantics, &mode) else {
            skipped_no_input += 1;
            continue;
        };
        if !mode.attitude_law_runs {
            skipped_inactive += 1;
            continue;
        }
        let logged = [rates.roll[k], rates.pitch[k], rates.yaw[k]];
        // A NaN yaw rate is PX4's "none" (the feed-forward is dropped); anything else that
        // is not finite is a damaged sample.
        if !(usable(&pair.q) && usable(&pair.q_d))
            || pair.yaw_rate.is_infinite()
            || logged.iter().any(|v| !v.is_finite())
        {
            skipped_bad_input += 1;
            continue;
        }
        if params.advance(t) {
            laws.retune(&params.current, log)?;
        }
        if first {
            laws.start(&pair);
            first = false;
        }
        samples.push(laws.step(t, &pair, &mode, logged));
    }
    if samples.is_empty() {
        return Err(ReplayError::NoSamples {
            file: log.file.clone(),
            reason: format!(
                "{} rate setpoints: {skipped_inactive} while the attitude law was off, \
                 {skipped_no_input} before the first attitude and setpoint, \
                 {skipped_bad_input} with inputs that are not finite",
                rates.timestamp_us.len()
            ),
        });
    }
    let agreement = agreement(&samples, |s| (s.replayed, s.logged));
    let fresh_us = (options.fresh_age_s * 1e6).min(u64::MAX as f64) as u64;
    let fresh: Vec<ReplaySample> = samples
        .iter()
        .filter(|s| s.attitude_age_us <= fresh_us && s.setpoint_age_us <= fresh_us)
        .copied()
        .collect();
    let fresh_agreement =
        (!fresh.is_empty()).then(|| super::stats::agreement(&fresh, |s| (s.replayed, s.logged)));
    let hybrid = hybrid_difference(&samples, options.delta);
    let ms = |f: fn(&ReplaySample) -> u64| {
        let v: Vec<f64> = samples.iter().map(|s| f(s) as f64 * 1e-3).collect();
        (percentile(&v, 0.5), percentile(&v, 0.95))
    };
    Ok(Replay {
        file: log.file.clone(),
        px4_version: log.px4_version().map(|v| v.to_string()),
        ver_sw: log.info.get("ver_sw").cloned(),
        airframe: log.parameter("SYS_AUTOSTART"),
        complete: log.complete,
        detected,
        semantics,
        rates_samples: rates.timestamp_us.len(),
        skipped_inactive,
        skipped_no_input,
        skipped_bad_input,
        parameter_changes: params.applied,
        attitude_age_ms: ms(|s| s.attitude_age_us),
        setpoint_age_ms: ms(|s| s.setpoint_age_us),
        agreement,
        fresh_age_s: options.fresh_age_s,
        fresh_samples: fresh.len(),
        fresh_agreement,
        hybrid,
        samples,
    })
}
