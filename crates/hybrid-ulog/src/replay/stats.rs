//! The statistics: percentiles, and the per-axis agreement of one rate setpoint with another.

use super::AGREEMENT_TOLERANCE_RAD_S;
use super::laws::ReplaySample;

/// Error statistics of one axis against a reference \[rad/s\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AxisStats {
    /// Median of the absolute error.
    pub median: f64,
    /// 95th percentile (linear interpolation, as numpy's default).
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Share of samples within [`AGREEMENT_TOLERANCE_RAD_S`] (0-1).
    pub within_tolerance: f64,
}

/// Per-axis statistics (roll, pitch, yaw).
pub type Agreement = [AxisStats; 3];

/// The `p` quantile (0-1) of `values` by linear interpolation between order statistics
/// (numpy's default); NaN for none. NaNs sort last.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let x = p.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

fn axis_stats(errors: &[f64]) -> AxisStats {
    let within = errors
        .iter()
        .filter(|e| **e <= AGREEMENT_TOLERANCE_RAD_S)
        .count();
    AxisStats {
        median: percentile(errors, 0.5),
        p95: percentile(errors, 0.95),
        max: errors.iter().copied().fold(0.0, f64::max),
        within_tolerance: within as f64 / errors.len().max(1) as f64,
    }
}

/// Per-axis statistics of `|a - b|` over `samples`, with `(a, b) = pick(sample)`; a
/// non-finite difference counts as an infinite error.
pub(super) fn agreement(
    samples: &[ReplaySample],
    pick: impl Fn(&ReplaySample) -> ([f64; 3], [f64; 3]),
) -> Agreement {
    std::array::from_fn(|axis| {
        let errors: Vec<f64> = samples
            .iter()
            .map(|s| {
                let (a, b) = pick(s);
                let e = (a[axis] - b[axis]).abs();
                if e.is_nan() { f64::INFINITY } else { e }
            })
            .collect();
        axis_stats(&errors)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_like_numpy() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(percentile(&v, 0.5), 2.5);
        assert!((percentile(&v, 0.95) - 3.85).abs() < 1e-12);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 1.0), 4.0);
        assert!(percentile(&[], 0.5).is_nan());
    }
}
