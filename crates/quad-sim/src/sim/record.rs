//! The recorder: every signal a plot or a metric needs, column by column (one `Vec` per
//! signal, one row per plant step), so handing a column to MCAP or numpy is a slice.
//!
//! Quaternions are stored `[w, x, y, z]`; angles in radians; rates [rad/s]. The command
//! column holds what the plant was driven with ([`CommandKind`] says which).

use crate::model::plant::CommandKind;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// A quaternion as `[w, x, y, z]`.
#[inline]
pub fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The quaternion of a stored `[w, x, y, z]` row (stored rows are unit quaternions).
#[inline]
pub fn from_wxyz(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// The columns of one run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Record {
    /// What the command column holds.
    pub command_kind: Option<CommandKind>,
    /// Time \[s\] (plant tick times step, exact).
    pub t: Vec<f64>,
    /// True attitude, body -> NED, `[w, x, y, z]`.
    pub q: Vec<[f64; 4]>,
    /// Attitude the controller saw (noisy, delayed, held between samples).
    pub q_meas: Vec<[f64; 4]>,
    /// Desired attitude given to the controller (after the reference filter).
    pub q_d: Vec<[f64; 4]>,
    /// True attitude error `q_d^-1 (x) q`.
    pub q_e: Vec<[f64; 4]>,
    /// The controller's (measured) attitude error.
    pub q_e_meas: Vec<[f64; 4]>,
    /// True body rate [rad/s].
    pub omega: Vec<[f64; 3]>,
    /// Measured body rate [rad/s].
    pub omega_meas: Vec<[f64; 3]>,
    /// Desired body rate `omega_d`, desired frame [rad/s].
    pub omega_d: Vec<[f64; 3]>,
    /// Body-rate setpoint of a cascade [rad/s] (zero for torque laws).
    pub rate_sp: Vec<[f64; 3]>,
    /// Command to the plant (normalized moments, torque [N m] or rate [rad/s]).
    pub command: Vec<[f64; 3]>,
    /// Logic variable in force, +1 or -1.
    pub h: Vec<i8>,
    /// True attitude error angle \[rad\], in `[0, pi]`.
    pub att_err: Vec<f64>,
    /// Quadrotor: position, NED \[m\] (empty for attitude plants).
    pub position: Vec<[f64; 3]>,
    /// Quadrotor: position setpoint, NED \[m\].
    pub position_sp: Vec<[f64; 3]>,
    /// Quadrotor: velocity, NED \[m/s\].
    pub velocity: Vec<[f64; 3]>,
    /// Quadrotor: collective thrust setpoint of the position loop (normalized).
    pub thrust_sp: Vec<f64>,
    /// Quadrotor: motor thrust commands after the mixer \[N\], PX4 numbering.
    pub motor_thrust: Vec<[f64; 4]>,
    /// Hybrid time of each jump: `(t \[s\], j)`, `j` the jump count after it.
    pub jumps: Vec<(f64, u32)>,
    /// Ticks at which the controller flagged an input fault.
    pub faults: u32,
}

impl Record {
    /// An empty record with room for `rows` rows in every column.
    pub fn with_capacity(rows: usize) -> Self {
        Self {
            command_kind: None,
            t: Vec::with_capacity(rows),
            q: Vec::with_capacity(rows),
            q_meas: Vec::with_capacity(rows),
            q_d: Vec::with_capacity(rows),
            q_e: Vec::with_capacity(rows),
            q_e_meas: Vec::with_capacity(rows),
            omega: Vec::with_capacity(rows),
            omega_meas: Vec::with_capacity(rows),
            omega_d: Vec::with_capacity(rows),
            rate_sp: Vec::with_capacity(rows),
            command: Vec::with_capacity(rows),
            h: Vec::with_capacity(rows),
            att_err: Vec::with_capacity(rows),
            position: Vec::new(),
            position_sp: Vec::new(),
            velocity: Vec::new(),
            thrust_sp: Vec::new(),
            motor_thrust: Vec::new(),
            jumps: Vec::new(),
            faults: 0,
        }
    }

    /// Rows recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// True ZYX Euler angles (roll, pitch, yaw) \[rad\] of row `k`, derived from `q`
    /// (Euler angles are an edge format: computed when shown, not stored).
    pub fn euler_at(&self, k: usize) -> [f64; 3] {
        euler(&self.q[k])
    }

    /// Desired ZYX Euler angles \[rad\] of row `k`, derived from `q_d`.
    pub fn euler_d_at(&self, k: usize) -> [f64; 3] {
        euler(&self.q_d[k])
    }

    /// True ZYX Euler angles of every row \[rad\].
    pub fn euler(&self) -> Vec<[f64; 3]> {
        self.q.iter().map(euler).collect()
    }

    /// Desired ZYX Euler angles of every row \[rad\].
    pub fn euler_d(&self) -> Vec<[f64; 3]> {
        self.q_d.iter().map(euler).collect()
    }
}

fn euler(q: &[f64; 4]) -> [f64; 3] {
    hybrid_core::quat::euler_zyx(&from_wxyz(q)).into()
}

/// One row, as the engine produces it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Time \[s\].
    pub t: f64,
    /// True attitude.
    pub q: UnitQuaternion<f64>,
    /// Measured attitude.
    pub q_meas: UnitQuaternion<f64>,
    /// Desired attitude.
    pub q_d: UnitQuaternion<f64>,
    /// True attitude error `q_d^-1 (x) q`.
    pub q_e: UnitQuaternion<f64>,
    /// Its angle \[rad\].
    pub att_err: f64,
    /// Controller's error quaternion.
    pub q_e_meas: UnitQuaternion<f64>,
    /// True rate.
    pub omega: Vector3<f64>,
    /// Measured rate.
    pub omega_meas: Vector3<f64>,
    /// Desired rate.
    pub omega_d: Vector3<f64>,
    /// Rate setpoint.
    pub rate_sp: Vector3<f64>,
    /// Command.
    pub command: Vector3<f64>,
    /// Logic variable.
    pub h: i8,
    /// Quadrotor signals.
    pub vehicle: Option<VehicleRow>,
}

/// The quadrotor's part of a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleRow {
    /// Position, NED \[m\].
    pub position: Vector3<f64>,
    /// Position setpoint, NED \[m\].
    pub position_sp: Vector3<f64>,
    /// Velocity, NED \[m/s\].
    pub velocity: Vector3<f64>,
    /// Collective thrust setpoint (normalized).
    pub thrust_sp: f64,
    /// Motor thrust commands \[N\].
    pub motor_thrust: [f64; 4],
}

impl Row {
    /// The row before the first step: at `q` and `omega`, everything else zero or identity.
    pub fn at_rest(q: UnitQuaternion<f64>, omega: Vector3<f64>) -> Self {
        Self {
            t: 0.0,
            q,
            q_meas: q,
            q_d: q,
            q_e: UnitQuaternion::identity(),
            att_err: 0.0,
            q_e_meas: UnitQuaternion::identity(),
            omega,
            omega_meas: omega,
            omega_d: Vector3::zeros(),
            rate_sp: Vector3::zeros(),
            command: Vector3::zeros(),
            h: 1,
            vehicle: None,
        }
    }
}

impl Record {
    /// Empty the columns and the jumps, keeping their memory (a one-row scratch record).
    pub fn clear_rows(&mut self) {
        macro_rules! clear { ($($c:ident),*) => { $(self.$c.clear();)* } }
        clear!(
            t,
            q,
            q_meas,
            q_d,
            q_e,
            q_e_meas,
            omega,
            omega_meas,
            omega_d,
            rate_sp,
            command,
            h,
            att_err,
            position,
            position_sp,
            velocity,
            thrust_sp,
            motor_thrust,
            jumps
        );
    }

    /// Row `k` as the engine made it (the inverse of [`Record::push`]: the same values,
    /// bit for bit), or `None` past the end.
    pub fn row(&self, k: usize) -> Option<Row> {
        let vehicle = (k < self.position.len()).then(|| VehicleRow {
            position: self.position[k].into(),
            position_sp: self.position_sp[k].into(),
            velocity: self.velocity[k].into(),
            thrust_sp: self.thrust_sp[k],
            motor_thrust: self.motor_thrust[k],
        });
        (k < self.len()).then(|| Row {
            t: self.t[k],
            q: from_wxyz(&self.q[k]),
            q_meas: from_wxyz(&self.q_meas[k]),
            q_d: from_wxyz(&self.q_d[k]),
            q_e: from_wxyz(&self.q_e[k]),
            att_err: self.att_err[k],
            q_e_meas: from_wxyz(&self.q_e_meas[k]),
            omega: self.omega[k].into(),
            omega_meas: self.omega_meas[k].into(),
            omega_d: self.omega_d[k].into(),
            rate_sp: self.rate_sp[k].into(),
            command: self.command[k].into(),
            h: self.h[k],
            vehicle,
        })
    }

    /// Append a row.
    pub fn push(&mut self, row: &Row) {
        self.t.push(row.t);
        self.q.push(wxyz(&row.q));
        self.q_meas.push(wxyz(&row.q_meas));
        self.q_d.push(wxyz(&row.q_d));
        self.q_e.push(wxyz(&row.q_e));
        self.q_e_meas.push(wxyz(&row.q_e_meas));
        self.omega.push(row.omega.into());
        self.omega_meas.push(row.omega_meas.into());
        self.omega_d.push(row.omega_d.into());
        self.rate_sp.push(row.rate_sp.into());
        self.command.push(row.command.into());
        self.h.push(row.h);
        self.att_err.push(row.att_err);
        if let Some(v) = &row.vehicle {
            if self.position.capacity() == 0 {
                let rows = self.t.capacity();
                self.position.reserve(rows);
                self.position_sp.reserve(rows);
                self.velocity.reserve(rows);
                self.thrust_sp.reserve(rows);
                self.motor_thrust.reserve(rows);
            }
            self.position.push(v.position.into());
            self.position_sp.push(v.position_sp.into());
            self.velocity.push(v.velocity.into());
            self.thrust_sp.push(v.thrust_sp);
            self.motor_thrust.push(v.motor_thrust);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `row(k)` gives back, bit for bit, the row `push` stored: every field distinct, so a
    /// swapped column fails; the quadrotor's part only where it was pushed.
    #[test]
    fn a_stored_row_reads_back_as_it_was_pushed() {
        let unit = |a: f64| UnitQuaternion::from_euler_angles(a, -0.5 * a, 0.3 * a);
        let v = |a: f64| Vector3::new(a, 2.0 * a, -3.0 * a);
        let row = |a: f64, vehicle| Row {
            t: a,
            q: unit(0.1 + a),
            q_meas: unit(0.2 + a),
            q_d: unit(0.3 + a),
            q_e: unit(0.4 + a),
            att_err: 0.5 + a,
            q_e_meas: unit(0.6 + a),
            omega: v(0.7 + a),
            omega_meas: v(0.8 + a),
            omega_d: v(0.9 + a),
            rate_sp: v(1.1 + a),
            command: v(1.2 + a),
            h: -1,
            vehicle,
        };
        let vehicle = VehicleRow {
            position: v(1.3),
            position_sp: v(1.4),
            velocity: v(1.5),
            thrust_sp: 0.43,
            motor_thrust: [1.6, 1.7, 1.8, 1.9],
        };
        for rows in [
            [row(0.0, None), row(1e-3, None)],
            [row(0.0, Some(vehicle)), row(1e-3, Some(vehicle))],
        ] {
            let mut record = Record::with_capacity(2);
            rows.iter().for_each(|r| record.push(r));
            for (k, r) in rows.iter().enumerate() {
                assert_eq!(record.row(k).as_ref(), Some(r), "row {k}");
            }
            assert_eq!(record.row(2), None);
        }
    }
}
