//! The linear closed loop's step response, and the overshoot and settling of a response.

use super::LoopError;
use super::model::{Break, Model};
use crate::scenario::Scenario;
use hybrid_core::nalgebra::{DMatrix, Vector3};

/// A step response of the linear closed loop (plant-step resolution).
#[derive(Debug, Clone, PartialEq)]
pub struct StepResponse {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Rotation vector of the body from the setpoint, per step \[rad\] (roll, pitch, yaw).
    pub theta: Vec<Vector3<f64>>,
}

/// The linear closed loop of controller `index` from an initial rotation `theta0` \[rad\]
/// (body from setpoint, rotation vector; everything else at rest), simulated for `steps`
/// plant steps: what [`crate::sim::engine::run`] gives for a small error, noise off.
pub fn step_response(
    scenario: &Scenario,
    index: usize,
    theta0: Vector3<f64>,
    steps: u64,
) -> Result<StepResponse, LoopError> {
    let model = Model::new(scenario, index)?;
    let period = model.att_div;
    let maps: Vec<DMatrix<f64>> = (0..period)
        .map(|k| model.step_matrices(k, Break::None).0)
        .collect();
    let mut x = model.initial_state(&theta0);
    let mut t = Vec::with_capacity(steps as usize);
    let mut theta = Vec::with_capacity(steps as usize);
    for k in 0..steps {
        t.push(k as f64 * model.dt);
        theta.push(Vector3::from_fn(|a, _| x[model.layout.theta[a]]));
        x = &maps[(k % period) as usize] * x;
    }
    Ok(StepResponse { t, theta })
}

/// Overshoot and settling of a response `e(t)` that starts at `e(0) != 0` and should go to 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepFigures {
    /// Largest excursion past zero, as a fraction of `|e(0)|`.
    pub overshoot: f64,
    /// Last time `|e|` was outside 2 % of `|e(0)|` \[s\] (`None` if it never settles).
    pub settling_2pct_s: Option<f64>,
    /// The same for 5 % \[s\].
    pub settling_5pct_s: Option<f64>,
}

/// [`StepFigures`] of samples `(t, e)`; the settling time is the time of the first sample
/// after the last one outside the band (`None` if the last sample is outside).
pub fn step_figures(t: &[f64], e: &[f64]) -> StepFigures {
    let e0 = e.first().copied().unwrap_or(0.0);
    let sign = if e0 < 0.0 { -1.0 } else { 1.0 };
    let scale = e0.abs();
    let overshoot = e.iter().map(|&v| -sign * v / scale).fold(0.0_f64, f64::max);
    let settle = |band: f64| {
        let last_out = e.iter().rposition(|v| v.abs() > band * scale);
        match last_out {
            None => Some(0.0),
            Some(i) if i + 1 < t.len() => Some(t[i + 1]),
            Some(_) => None,
        }
    };
    StepFigures {
        overshoot,
        settling_2pct_s: settle(0.02),
        settling_5pct_s: settle(0.05),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn step_figures_of_a_known_signal() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let e: Vec<f64> = t.iter().map(|&t| (-t).exp() * (1.0 - 0.0 * t)).collect();
        let f = step_figures(&t, &e);
        assert_eq!(f.overshoot, 0.0);
        let ts2 = f.settling_2pct_s.unwrap();
        assert!((ts2 - 0.02f64.ln().abs()).abs() < 0.011, "{ts2}");
    }
}
