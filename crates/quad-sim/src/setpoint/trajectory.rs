//! Trajectories for the full quadrotor (thesis 3.3, 4.2): position and yaw setpoints as a pure
//! function of time, with optional velocity and acceleration feed-forward (off by default, as
//! on ANT-X).

use hybrid_core::nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Where [`Trajectory::Circle`] starts (scenario key `trajectory.entry`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CircleEntry {
    /// The thesis' (4.2, flight tests): start on the circle at `centre + (R, 0, 0)` (the
    /// vehicle's initial position too), hover there for `hold` s, fly the turns, then fly to
    /// the centre.
    #[default]
    OnCircle,
    /// Hover at the centre for `hold` s, fly out along +N to `centre + (R, 0, 0)` at the
    /// circle's speed `R w` (taking `1 / w` s), then the turns and the way back as above.
    FromCentre,
}

/// A position-loop setpoint at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Position, NED \[m\].
    pub position: Vector3<f64>,
    /// Velocity feed-forward, NED \[m/s\] (zero unless enabled).
    pub velocity: Vector3<f64>,
    /// Acceleration feed-forward, NED \[m/s^2\] (zero unless enabled).
    pub acceleration: Vector3<f64>,
    /// Yaw \[rad\].
    pub yaw: f64,
}

/// A trajectory; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trajectory {
    /// Hover at a point.
    Hold {
        /// Position, NED \[m\].
        position: Vector3<f64>,
        /// Yaw \[rad\].
        yaw: f64,
    },
    /// Hover, then at `at` jump the position setpoint to `to`.
    PositionStep {
        /// Start, NED \[m\].
        from: Vector3<f64>,
        /// Target, NED \[m\].
        to: Vector3<f64>,
        /// Yaw \[rad\].
        yaw: f64,
        /// Time of the step \[s\].
        at: f64,
    },
    /// Hover, then at `at` jump the yaw setpoint.
    YawStep {
        /// Position, NED \[m\].
        position: Vector3<f64>,
        /// Yaw before \[rad\].
        from: f64,
        /// Yaw after \[rad\].
        to: f64,
        /// Time of the step \[s\].
        at: f64,
    },
    /// The thesis' circle `N = c_N + R cos(w t')`, `E = c_E + R sin(w t')`, `D = c_D`, `t'`
    /// the time on the circle: the start hover of `hold` s ([`CircleEntry`]: on the circle at
    /// `(c_N + R, c_E)`, or at the centre followed by the flight out at the circle's speed
    /// `R w`), `turns` turns, a straight flight to the centre at `R w` (taking `1 / w` s),
    /// hover there.
    Circle {
        /// Centre, NED \[m\] (its D is the altitude).
        centre: Vector3<f64>,
        /// Radius `R` \[m\], > 0.
        radius: f64,
        /// Angular rate `w` \[rad/s\] (positive: clockwise seen from above, N towards E).
        rate: f64,
        /// Number of turns, > 0.
        turns: f64,
        /// Hover at the start before anything moves \[s\].
        hold: f64,
        /// Where it starts.
        entry: CircleEntry,
        /// Yaw \[rad\] (held).
        yaw: f64,
        /// Velocity and acceleration feed-forward on.
        feed_forward: bool,
    },
}

impl Trajectory {
    /// The setpoint at time `t` \[s\].
    pub fn sample(&self, t: f64) -> TrajectorySample {
        let at_rest = |position: Vector3<f64>, yaw: f64| TrajectorySample {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            yaw,
        };
        match *self {
            Self::Hold { position, yaw } => at_rest(position, yaw),
            Self::PositionStep { from, to, yaw, at } => {
                at_rest(if t < at { from } else { to }, yaw)
            }
            Self::YawStep {
                position,
                from,
                to,
                at,
            } => at_rest(position, if t < at { from } else { to }),
            Self::Circle {
                centre,
                radius,
                rate,
                turns,
                hold,
                entry,
                yaw,
                feed_forward,
            } => {
                let speed = radius * rate.abs();
                let leg = 1.0 / rate.abs(); // time to fly R at R w
                let circle = turns * TAU / rate.abs();
                // the flight out from the centre, or none (hovering on the circle instead)
                let (start, out) = match entry {
                    CircleEntry::OnCircle => (centre + Vector3::new(radius, 0.0, 0.0), 0.0),
                    CircleEntry::FromCentre => (centre, leg),
                };
                let ff = |v: Vector3<f64>, a: Vector3<f64>| {
                    if feed_forward {
                        (v, a)
                    } else {
                        (Vector3::zeros(), Vector3::zeros())
                    }
                };
                let (position, (velocity, acceleration)) = if t < hold {
                    (start, ff(Vector3::zeros(), Vector3::zeros()))
                } else if t < hold + out {
                    let s = (t - hold) * speed;
                    (
                        centre + Vector3::new(s, 0.0, 0.0),
                        ff(Vector3::new(speed, 0.0, 0.0), Vector3::zeros()),
                    )
                } else if t < hold + out + circle {
                    let th = rate * (t - hold - out);
                    let (sn, cs) = th.sin_cos();
                    (
                        centre + Vector3::new(radius * cs, radius * sn, 0.0),
                        ff(
                            Vector3::new(-radius * rate * sn, radius * rate * cs, 0.0),
                            Vector3::new(
                                -radius * rate * rate * cs,
                                -radius * rate * rate * sn,
                                0.0,
                            ),
                        ),
                    )
                } else {
                    let th = rate * circle;
                    let end = Vector3::new(radius * th.cos(), radius * th.sin(), 0.0);
                    let back = t - hold - out - circle;
                    if back < leg {
                        let dir = -end / radius;
                        (
                            centre + end + dir * (back * speed),
                            ff(dir * speed, Vector3::zeros()),
                        )
                    } else {
                        (centre, ff(Vector3::zeros(), Vector3::zeros()))
                    }
                };
                TrajectorySample {
                    position,
                    velocity,
                    acceleration,
                    yaw,
                }
            }
        }
    }

    /// Where the trajectory starts.
    pub fn start(&self) -> TrajectorySample {
        self.sample(0.0)
    }
}
