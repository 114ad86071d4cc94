//! The metrics, each defined once, here, with its unit in its name.
//!
//! All attitude errors are the *true* error angle `2 atan2(|eps_e|, |eta_e|)` between the
//! attitude and the setpoint the controller was given (after the reference filter), in
//! degrees. Sums over time treat each recorded row as held for one plant step `dt`.

use crate::sim::record::{Record, from_wxyz};
use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use hybrid_core::quat::rotation_angle;
use serde::{Deserialize, Serialize};

/// Metrics of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Largest attitude error minus the initial one \[deg\]: how far the body turned away
    /// from the setpoint before converging. About `180 - initial error` when it went the
    /// long way round (unwinding), about 0 when it took the short way; unlike
    /// `unwinding_deg` it does not grow with the small motions noise causes near the
    /// setpoint.
    pub error_rise_deg: f64,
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

/// The rotation angle `2 atan2(|eps|, |eta|)` of the small rotation between consecutive rows:
/// the series of `atan` below `|eps| / |eta| = 0.01` (truncation below 1e-19 relative),
/// `atan2` above. The path length sums one per plant step, so this is its hot spot.
fn step_angle(dq: &UnitQuaternion<f64>) -> f64 {
    let v = dq.imag().norm();
    let w = dq.w.abs();
    if v < 0.01 * w {
        let x = v / w;
        let x2 = x * x;
        2.0 * x * (1.0 - x2 * (1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 / 7.0)))
    } else {
        rotation_angle(dq)
    }
}

/// One recorded row, as the metrics see it (true values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time \[s\].
    pub t: f64,
    /// True attitude.
    pub q: UnitQuaternion<f64>,
    /// True attitude error `q_d^-1 (x) q`.
    pub q_e: UnitQuaternion<f64>,
    /// Its angle \[rad\].
    pub att_err: f64,
    /// True body rate \[rad/s\].
    pub omega: Vector3<f64>,
    /// Desired rate, desired frame \[rad/s\].
    pub omega_d: Vector3<f64>,
    /// Command to the plant.
    pub command: Vector3<f64>,
    /// Logic variable in force.
    pub h: i8,
    /// Quadrotor: position and its setpoint, NED \[m\].
    pub position: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// `t` of the first row of the within-`band` streak that lasts to the end (so far).
#[derive(Debug, Clone, Copy, Default)]
struct Settle {
    since: Option<f64>,
    first: Option<f64>,
}

impl Settle {
    fn push(&mut self, t: f64, err_deg: f64, band: f64) {
        if err_deg > band {
            self.since = None;
        } else {
            self.since.get_or_insert(t);
            self.first.get_or_insert(t);
        }
    }
}

/// The metrics computed on line, one row at a time, with no trace kept: what a run with
/// recording off uses, and what [`Metrics::of`] feeds a whole record to (one definition).
#[derive(Debug, Clone)]
pub struct MetricsBuilder {
    dt: f64,
    transient: f64,
    n: usize,
    settle_10: Settle,
    settle_5: Settle,
    err_sq: f64,
    err_max: f64,
    err_first: Option<f64>,
    err_last: f64,
    rate_sq: f64,
    rate_last: f64,
    effort: f64,
    last_sign: [i8; 3],
    sign_changes: [u32; 3],
    variation: [f64; 3],
    last_command: Option<Vector3<f64>>,
    path: f64,
    first_q: Option<UnitQuaternion<f64>>,
    last_q: Option<UnitQuaternion<f64>>,
    min_h_eta: f64,
    jump_times: Vec<f64>,
    faults: u32,
    pos_any: bool,
    pos_n: usize,
    pos_sq: f64,
    pos_max: f64,
    pos_last: Option<f64>,
}

impl MetricsBuilder {
    /// For rows `dt` \[s\] apart; position errors count from `transient` \[s\] on.
    pub fn new(dt: f64, transient: f64) -> Self {
        Self {
            dt,
            transient,
            n: 0,
            settle_10: Settle::default(),
            settle_5: Settle::default(),
            err_sq: 0.0,
            err_max: 0.0,
            err_first: None,
            err_last: 0.0,
            rate_sq: 0.0,
            rate_last: 0.0,
            effort: 0.0,
            last_sign: [0; 3],
            sign_changes: [0; 3],
            variation: [0.0; 3],
            last_command: None,
            path: 0.0,
            first_q: None,
            last_q: None,
            min_h_eta: f64::INFINITY,
            jump_times: Vec::new(),
            faults: 0,
            pos_any: false,
            pos_n: 0,
            pos_sq: 0.0,
            pos_max: 0.0,
            pos_last: None,
        }
    }

    /// Take one row.
    pub fn push(&mut self, s: &Sample) {
        self.n += 1;
        let err = s.att_err.to_degrees();
        self.settle_10.push(s.t, err, 10.0);
        self.settle_5.push(s.t, err, 5.0);
        self.err_sq += err * err;
        self.err_max = self.err_max.max(err);
        self.err_first.get_or_insert(err);
        self.err_last = err;
        let rate_err = (s.omega - s.q_e.inverse_transform_vector(&s.omega_d)).norm();
        self.rate_sq += rate_err * rate_err;
        self.rate_last = rate_err;
        let u = s.command;
        self.effort += u.norm_squared() * self.dt;
        for a in 0..3 {
            let sign = if u[a] > 0.0 {
                1
            } else if u[a] < 0.0 {
                -1
            } else {
                0
            };
            if sign != 0 {
                if self.last_sign[a] != 0 && sign != self.last_sign[a] {
                    self.sign_changes[a] += 1;
                }
                self.last_sign[a] = sign;
            }
            if let Some(prev) = self.last_command {
                self.variation[a] += (u[a] - prev[a]).abs();
            }
        }
        self.last_command = Some(u);
        if let Some(prev) = self.last_q {
            self.path += step_angle(&(prev.inverse() * s.q));
        }
        self.first_q.get_or_insert(s.q);
        self.last_q = Some(s.q);
        self.min_h_eta = self.min_h_eta.min(f64::from(s.h) * s.q_e.w);
        if let Some((p, sp)) = s.position {
            self.pos_any = true;
            if s.t >= self.transient {
                let e = (p - sp).norm();
                self.pos_n += 1;
                self.pos_sq += e * e;
                self.pos_max = self.pos_max.max(e);
                self.pos_last = Some(e);
            }
        }
    }

    /// A jump of `h` at `t` \[s\].
    pub fn jump(&mut self, t: f64) {
        self.jump_times.push(t);
    }

    /// An input fault flagged by the controller.
    pub fn fault(&mut self) {
        self.faults += 1;
    }

    /// The metrics of the rows so far.
    pub fn finish(self) -> Metrics {
        let rms = |sq: f64, n: usize| if n == 0 { 0.0 } else { (sq / n as f64).sqrt() };
        let geodesic = match (self.first_q, self.last_q) {
            (Some(a), Some(b)) => rotation_angle(&(a.inverse() * b)),
            _ => 0.0,
        };
        let deg = f64::to_degrees;
        let quad = self.pos_any;
        Metrics {
            settle_time_10deg_s: self.settle_10.since,
            settle_time_5deg_s: self.settle_5.since,
            first_within_10deg_s: self.settle_10.first,
            first_within_5deg_s: self.settle_5.first,
            att_err_rms_deg: rms(self.err_sq, self.n),
            att_err_max_deg: self.err_max,
            final_att_err_deg: self.err_last,
            rate_err_rms_rad_s: rms(self.rate_sq, self.n),
            final_rate_err_rad_s: self.rate_last,
            effort: self.effort,
            moment_sign_changes: self.sign_changes,
            moment_total_variation: self.variation,
            jumps: self.jump_times.len() as u32,
            jump_times_s: self.jump_times,
            path_length_deg: deg(self.path),
            unwinding_deg: deg(self.path - geodesic),
            error_rise_deg: self.err_first.map_or(0.0, |e0| self.err_max - e0),
            min_h_eta: self.min_h_eta,
            input_faults: self.faults,
            pos_err_rms_m: quad.then(|| rms(self.pos_sq, self.pos_n)),
            pos_err_max_m: quad.then_some(self.pos_max),
            final_pos_err_m: if quad { self.pos_last } else { None },
        }
    }
}

/// A scalar metric: a count or a float (NaN where undefined).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetricValue {
    /// A count.
    Int(u64),
    /// A value (NaN: undefined, e.g. a settling time of a run that never settles).
    Float(f64),
}

impl Metrics {
    /// Every scalar metric under its serde (`--json`) name, in declaration order; per-axis
    /// metrics as `NAME_roll`, `NAME_pitch`, `NAME_yaw`; `jump_times_s` (a list) left out.
    /// The columns of batch and campaign tables.
    pub fn scalars(&self) -> Vec<(String, MetricValue)> {
        use MetricValue::{Float, Int};
        let opt = |v: Option<f64>| Float(v.unwrap_or(f64::NAN));
        let mut out: Vec<(String, MetricValue)> = vec![
            ("settle_time_10deg_s".into(), opt(self.settle_time_10deg_s)),
            ("settle_time_5deg_s".into(), opt(self.settle_time_5deg_s)),
            (
                "first_within_10deg_s".into(),
                opt(self.first_within_10deg_s),
            ),
            ("first_within_5deg_s".into(), opt(self.first_within_5deg_s)),
            ("att_err_rms_deg".into(), Float(self.att_err_rms_deg)),
            ("att_err_max_deg".into(), Float(self.att_err_max_deg)),
            ("final_att_err_deg".into(), Float(self.final_att_err_deg)),
            ("rate_err_rms_rad_s".into(), Float(self.rate_err_rms_rad_s)),
            (
                "final_rate_err_rad_s".into(),
                Float(self.final_rate_err_rad_s),
            ),
            ("effort".into(), Float(self.effort)),
        ];
        for (a, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
            out.push((
                format!("moment_sign_changes_{axis}"),
                Int(u64::from(self.moment_sign_changes[a])),
            ));
        }
        for (a, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
            out.push((
                format!("moment_total_variation_{axis}"),
                Float(self.moment_total_variation[a]),
            ));
        }
        out.extend([
            ("jumps".into(), Int(u64::from(self.jumps))),
            ("path_length_deg".into(), Float(self.path_length_deg)),
            ("unwinding_deg".into(), Float(self.unwinding_deg)),
            ("error_rise_deg".into(), Float(self.error_rise_deg)),
            ("min_h_eta".into(), Float(self.min_h_eta)),
            ("input_faults".into(), Int(u64::from(self.input_faults))),
            ("pos_err_rms_m".into(), opt(self.pos_err_rms_m)),
            ("pos_err_max_m".into(), opt(self.pos_err_max_m)),
            ("final_pos_err_m".into(), opt(self.final_pos_err_m)),
        ]);
        out
    }

    /// [`Metrics::scalars`] of a run with no rows (the column names and types).
    pub fn default_scalars() -> Vec<(String, MetricValue)> {
        MetricsBuilder::new(1.0, 0.0).finish().scalars()
    }

    /// The metrics of `record`, whose rows are `dt` \[s\] apart; position errors count
    /// from `transient` \[s\] on. Equal to what the engine computes on line.
    pub fn of(record: &Record, dt: f64, transient: f64) -> Self {
        let mut b = MetricsBuilder::new(dt, transient);
        for k in 0..record.len() {
            b.push(&Sample {
                t: record.t[k],
                q: from_wxyz(&record.q[k]),
                q_e: from_wxyz(&record.q_e[k]),
                att_err: record.att_err[k],
                omega: Vector3::from(record.omega[k]),
                omega_d: Vector3::from(record.omega_d[k]),
                command: Vector3::from(record.command[k]),
                h: record.h[k],
                position: record
                    .position
                    .get(k)
                    .zip(record.position_sp.get(k))
                    .map(|(p, sp)| (Vector3::from(*p), Vector3::from(*sp))),
            });
        }
        for (t, _) in &record.jumps {
            b.jump(*t);
        }
        b.faults = record.faults;
        b.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_small_angle_series_matches_atan2() {
        for k in 0..2000 {
            let angle = 1e-9 * 1.02_f64.powi(k); // 1e-9 rad .. beyond 0.02 rad
            if angle > 0.1 {
                break;
            }
            let axis = Vector3::new(0.6, 0.0, -0.8); // unit
            let dq = UnitQuaternion::from_scaled_axis(axis * angle);
            let exact = rotation_angle(&dq);
            assert!(
                (step_angle(&dq) - exact).abs() <= 4.0 * f64::EPSILON * exact,
                "{angle}: {} vs {exact}",
                step_angle(&dq)
            );
        }
    }
}
