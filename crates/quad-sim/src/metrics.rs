//! The metrics of SPEC section 6, each defined once, here, with its unit in its name.
//!
//! All attitude errors are the *true* error angle `2 atan2(|eps_e|, |eta_e|)` between the
//! attitude and the setpoint the controller was given (after the reference filter), in
//! degrees. Sums over time treat each recorded row as held for one plant step `dt`.

use crate::record::Record;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::rotation_angle;
use serde::Serialize;

/// Metrics of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Time of the last entry into the 10 deg band, staying within it to the end \[s\];
    /// `None` if the run ends outside it.
    pub settle_time_10deg_s: Option<f64>,
    /// The same for 5 deg \[s\].
    pub settle_time_5deg_s: Option<f64>,
    /// First time within 10 deg \[s\]; `None` if never.
    pub first_within_10deg_s: Option<f64>,
    /// First time within 5 deg \[s\]; `None` if never.
    pub first_within_5deg_s: Option<f64>,
    /// RMS of the attitude error over the run \[deg\].
    pub att_err_rms_deg: f64,
    /// Largest attitude error \[deg\].
    pub att_err_max_deg: f64,
    /// Attitude error at the end \[deg\].
    pub final_att_err_deg: f64,
    /// RMS of the rate error `|omega - R(q_e)^T omega_d|` [rad/s].
    pub rate_err_rms_rad_s: f64,
    /// Rate error at the end [rad/s].
    pub final_rate_err_rad_s: f64,
    /// Control effort `integral |u|^2 dt` [(command unit)^2 s].
    pub effort: f64,
    /// Sign changes of each command axis (roll, pitch, yaw); zeros are skipped.
    pub moment_sign_changes: [u32; 3],
    /// Total variation `sum |u_k - u_(k-1)|` of each command axis [command unit].
    pub moment_total_variation: [f64; 3],
    /// Jumps of `h` (for the baseline: sign switches of `canonical()`).
    pub jumps: u32,
    /// Times of the jumps \[s\].
    pub jump_times_s: Vec<f64>,
    /// Angle travelled by the body: the sum of the rotation angles between consecutive rows
    /// \[deg\].
    pub path_length_deg: f64,
    /// `path_length_deg` minus the geodesic distance between the first and last attitude
    /// \[deg\]: rotation beyond the shortest way.
    pub unwinding_deg: f64,
    /// Smallest `h eta_e` of the true error over the run (dimensionless): below `-delta`
    /// means the state entered the jump set.
    pub min_h_eta: f64,
    /// Ticks at which the controller flagged an input fault.
    pub input_faults: u32,
    /// Quadrotor: RMS of the position error after the transient \[m\].
    pub pos_err_rms_m: Option<f64>,
    /// Quadrotor: largest position error after the transient \[m\].
    pub pos_err_max_m: Option<f64>,
    /// Quadrotor: position error at the end \[m\].
    pub final_pos_err_m: Option<f64>,
}

fn settle_time(t: &[f64], err: &[f64], band: f64) -> Option<f64> {
    match err.iter().rposition(|e| *e > band) {
        None => t.first().copied(),
        Some(last) if last + 1 < t.len() => Some(t[last + 1]),
        Some(_) => None,
    }
}

fn first_within(t: &[f64], err: &[f64], band: f64) -> Option<f64> {
    err.iter().position(|e| *e <= band).map(|i| t[i])
}

fn quat(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn rms(xs: impl Iterator<Item = f64>, n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    (xs.map(|x| x * x).sum::<f64>() / n as f64).sqrt()
}

impl Metrics {
    /// The metrics of `record`, whose rows are `dt` \[s\] apart; position errors count
    /// from `transient` \[s\] on.
    pub fn of(record: &Record, dt: f64, transient: f64) -> Self {
        let n = record.len();
        let deg = f64::to_degrees;
        let err_deg: Vec<f64> = record.att_err.iter().map(|e| deg(*e)).collect();
        let rate_err = |k: usize| {
            let q_e = quat(&record.q_e[k]);
            (Vector3::from(record.omega[k])
                - q_e.inverse_transform_vector(&Vector3::from(record.omega_d[k])))
            .norm()
        };
        let mut sign_changes = [0u32; 3];
        let mut variation = [0f64; 3];
        let mut last_sign = [0i8; 3];
        let mut effort = 0.0;
        for (k, u) in record.command.iter().enumerate() {
            effort += Vector3::from(*u).norm_squared() * dt;
            for a in 0..3 {
                let s = if u[a] > 0.0 {
                    1
                } else if u[a] < 0.0 {
                    -1
                } else {
                    0
                };
                if s != 0 {
                    if last_sign[a] != 0 && s != last_sign[a] {
                        sign_changes[a] += 1;
                    }
                    last_sign[a] = s;
                }
                if k > 0 {
                    variation[a] += (u[a] - record.command[k - 1][a]).abs();
                }
            }
        }
        let path: f64 = record
            .q
            .windows(2)
            .map(|w| rotation_angle(&(quat(&w[0]).inverse() * quat(&w[1]))))
            .sum();
        let geodesic = match (record.q.first(), record.q.last()) {
            (Some(a), Some(b)) => rotation_angle(&(quat(a).inverse() * quat(b))),
            _ => 0.0,
        };
        let min_h_eta = record
            .q_e
            .iter()
            .zip(&record.h)
            .map(|(q, h)| f64::from(*h) * q[0])
            .fold(f64::INFINITY, f64::min);
        Self {
            settle_time_10deg_s: settle_time(&record.t, &err_deg, 10.0),
            settle_time_5deg_s: settle_time(&record.t, &err_deg, 5.0),
            first_within_10deg_s: first_within(&record.t, &err_deg, 10.0),
            first_within_5deg_s: first_within(&record.t, &err_deg, 5.0),
            att_err_rms_deg: rms(err_deg.iter().copied(), n),
            att_err_max_deg: err_deg.iter().copied().fold(0.0, f64::max),
            final_att_err_deg: err_deg.last().copied().unwrap_or(0.0),
            rate_err_rms_rad_s: rms((0..n).map(rate_err), n),
            final_rate_err_rad_s: if n > 0 { rate_err(n - 1) } else { 0.0 },
            effort,
            moment_sign_changes: sign_changes,
            moment_total_variation: variation,
            jumps: record.jumps.len() as u32,
            jump_times_s: record.jumps.iter().map(|(t, _)| *t).collect(),
            path_length_deg: deg(path),
            unwinding_deg: deg(path - geodesic),
            min_h_eta,
            input_faults: record.faults,
            pos_err_rms_m: None,
            pos_err_max_m: None,
            final_pos_err_m: None,
        }
        .with_position(record, transient)
    }

    fn with_position(mut self, record: &Record, transient: f64) -> Self {
        if record.position.is_empty() {
            return self;
        }
        let err: Vec<f64> = record
            .position
            .iter()
            .zip(&record.position_sp)
            .zip(&record.t)
            .filter(|(_, t)| **t >= transient)
            .map(|((p, s), _)| (Vector3::from(*p) - Vector3::from(*s)).norm())
            .collect();
        self.pos_err_rms_m = Some(rms(err.iter().copied(), err.len()));
        self.pos_err_max_m = Some(err.iter().copied().fold(0.0, f64::max));
        self.final_pos_err_m = err.last().copied();
        self
    }
}
