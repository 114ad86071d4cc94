//! The inputs: the topics as sorted columns, and the pairing.

use super::run::ReplayError;
use super::semantics::Semantics;
use crate::{Topic, Ulog};
use hybrid_core::nalgebra::Quaternion;
use std::collections::BTreeMap;

/// A topic's columns in time order.
struct Columns {
    timestamp_us: Vec<u64>,
    values: BTreeMap<&'static str, Vec<f64>>,
}

impl Columns {
    /// The fields `required` (all or an error listing those missing, as `topic.field`) and
    /// `optional` of `topic`, sorted by time (appended sections may be out of order).
    fn take(
        topic: &Topic,
        required: &[&'static str],
        optional: &[&'static str],
        missing: &mut Vec<String>,
    ) -> Option<Self> {
        let absent: Vec<String> = required
            .iter()
            .filter(|f| topic.field(f).is_none())
            .map(|f| format!("{}.{f}", topic.name))
            .collect();
        if !absent.is_empty() {
            missing.extend(absent);
            return None;
        }
        let mut order: Vec<usize> = (0..topic.len()).collect();
        order.sort_by_key(|&i| topic.timestamp_us[i]);
        let mut values = BTreeMap::new();
        for &f in required.iter().chain(optional) {
            if let Some(col) = topic.field(f) {
                values.insert(f, order.iter().map(|&i| col[i]).collect());
            }
        }
        Some(Self {
            timestamp_us: order.iter().map(|&i| topic.timestamp_us[i]).collect(),
            values,
        })
    }

    fn get(&self, field: &str, i: usize) -> Option<f64> {
        self.values.get(field).map(|c| c[i])
    }

    /// The last sample at or before `t` (`strict`: before).
    fn last_before(&self, t: u64, strict: bool) -> Option<usize> {
        let n = self
            .timestamp_us
            .partition_point(|&s| if strict { s < t } else { s <= t });
        n.checked_sub(1)
    }

    fn quaternion(&self, prefix: &str, i: usize) -> Option<[f64; 4]> {
        let mut q = [0.0; 4];
        for (j, v) in q.iter_mut().enumerate() {
            *v = self.get(&format!("{prefix}[{j}]"), i)?;
        }
        Some(q)
    }
}

pub(super) struct Rates {
    pub(super) timestamp_us: Vec<u64>,
    pub(super) roll: Vec<f64>,
    pub(super) pitch: Vec<f64>,
    pub(super) yaw: Vec<f64>,
}

pub(super) struct Inputs {
    attitude: Columns,
    setpoint: Columns,
    pub(super) rates: Rates,
    control_mode: Option<Columns>,
    status: Option<Columns>,
}

/// The inputs of one tick.
pub(super) struct Pair {
    pub(super) t_attitude: u64,
    pub(super) t_setpoint: u64,
    pub(super) q: [f64; 4],
    pub(super) q_d: [f64; 4],
    pub(super) yaw_rate: f64,
}

/// The mode flags that matter at one tick.
pub(super) struct Mode {
    pub(super) attitude_law_runs: bool,
    /// Quaternion law: the controller makes its own setpoint (Stabilized: manual attitude
    /// control without altitude, velocity or position control).
    generates_setpoint: bool,
    /// Legacy law: the auto limits apply (velocity or auto control without manual).
    pub(super) auto_limits: bool,
}

impl Inputs {
    pub(super) fn from_log(log: &Ulog, semantics: Semantics) -> Result<Self, ReplayError> {
        let mut missing = Vec::new();
        let mut topic = |name: &str| {
            let t = log.topic(name, 0);
            if t.is_none() {
                missing.push(name.to_string());
            }
            t
        };
        let (att, sp, rates) = (
            topic("vehicle_attitude"),
            topic("vehicle_attitude_setpoint"),
            topic("vehicle_rates_setpoint"),
        );
        let q = &["q[0]", "q[1]", "q[2]", "q[3]"];
        let reset = &[
            "quat_reset_counter",
            "delta_q_reset[0]",
            "delta_q_reset[1]",
            "delta_q_reset[2]",
            "delta_q_reset[3]",
        ];
        let attitude = att.and_then(|t| Columns::take(t, q, reset, &mut missing));
        let setpoint = sp.and_then(|t| {
            Columns::take(
                t,
                &["q_d[0]", "q_d[1]", "q_d[2]", "q_d[3]"],
                &["yaw_sp_move_rate"],
                &mut missing,
            )
        });
        let rates =
            rates.and_then(|t| Columns::take(t, &["roll", "pitch", "yaw"], &[], &mut missing));
        let control_mode = match semantics {
            Semantics::LegacyDcm => None,
            _ => log.topic("vehicle_control_mode", 0).and_then(|t| {
                Columns::take(
                    t,
                    &["flag_control_attitude_enabled"],
                    &[
                        "flag_control_yawrate_override_enabled",
                        "flag_control_rattitude_enabled",
                        "flag_control_manual_enabled",
                        "flag_control_altitude_enabled",
                        "flag_control_velocity_enabled",
                        "flag_control_position_enabled",
                    ],
                    &mut missing,
                )
            }),
        };
        let status = log.topic("vehicle_status", 0).and_then(|t| {
            Columns::take(
                t,
                &[],
                &[
                    "nav_state",
                    "vehicle_type",
                    "is_rotary_wing",
                    "in_transition_mode",
                ],
                &mut Vec::new(),
            )
        });
        match (attitude, setpoint, rates) {
            (Some(attitude), Some(setpoint), Some(rates)) if missing.is_empty() => {
                let col = |f: &str| rates.values.get(f).cloned().unwrap_or_default();
                Ok(Self {
                    rates: Rates {
                        roll: col("roll"),
                        pitch: col("pitch"),
                        yaw: col("yaw"),
                        timestamp_us: rates.timestamp_us,
                    },
                    attitude,
                    setpoint,
                    control_mode,
                    status,
                })
            }
            _ => Err(ReplayError::Missing {
                file: log.file.clone(),
                missing,
            }),
        }
    }

    /// The attitude and setpoint the law used for the rate setpoint published at `t`.
    pub(super) fn pair(&self, t: u64, semantics: Semantics, mode: &Mode) -> Option<Pair> {
        let a = self.attitude.last_before(t, false)?;
        let t_attitude = self.attitude.timestamp_us[a];
        let s = match semantics {
            Semantics::QuaternionV1_11 if mode.generates_setpoint => {
                self.setpoint.last_before(t_attitude, true)?
            }
            _ => self.setpoint.last_before(t, false)?,
        };
        let t_setpoint = self.setpoint.timestamp_us[s];
        let q = self.attitude.quaternion("q", a)?;
        let mut q_d = self.setpoint.quaternion("q_d", s)?;
        if !semantics.is_legacy() {
            // An estimator reset after the setpoint: PX4 turns the held setpoint with it.
            let counter = |i: usize| self.attitude.get("quat_reset_counter", i);
            // The attitude the setpoint met first (the first one when it came before any).
            let before = self.attitude.last_before(t_setpoint, false).or(Some(0));
            if let (Some(now), Some(then)) = (counter(a), before.and_then(counter))
                && now != then
                && let Some(dq) = self.attitude.quaternion("delta_q_reset", a)
            {
                q_d = quat_mul(dq, q_d);
            }
        }
        let yaw_rate = self.setpoint.get("yaw_sp_move_rate", s).unwrap_or(0.0);
        Some(Pair {
            t_attitude,
            t_setpoint,
            q,
            q_d,
            yaw_rate,
        })
    }

    pub(super) fn mode_at(&self, t: u64, semantics: Semantics) -> Mode {
        let status = |field: &str| {
            self.status
                .as_ref()
                .and_then(|s| s.last_before(t, false).and_then(|i| s.get(field, i)))
        };
        if semantics.is_legacy() {
            // PX4 v1.6's commander: the attitude law is off in ACRO (10) and TERMINATION
            // (13); OFFBOARD (14) may be rates only and RATTITUDE (16) skips it above its
            // threshold. The auto rate limits apply with auto control and no manual one.
            let nav = status("nav_state");
            let runs = !matches!(nav, Some(n) if [10.0, 13.0, 14.0, 16.0].contains(&n));
            let auto = matches!(nav, Some(n)
                if [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 12.0, 17.0, 18.0, 19.0, 20.0].contains(&n));
            return Mode {
                attitude_law_runs: runs,
                generates_setpoint: false,
                auto_limits: auto,
            };
        }
        let flag = |field: &str| {
            self.control_mode
                .as_ref()
                .and_then(|m| m.last_before(t, false).and_then(|i| m.get(field, i)))
                .map(|v| v != 0.0)
        };
        // Only a hovering rotary wing runs the multicopter law (v1.11.2 `:297-303`).
        let rotary = match (status("vehicle_type"), status("is_rotary_wing")) {
            (Some(kind), _) => kind == 1.0,
            (None, Some(r)) => r != 0.0,
            (None, None) => true,
        };
        let hovering = rotary && status("in_transition_mode").is_none_or(|v| v == 0.0);
        let runs = flag("flag_control_attitude_enabled") != Some(false)
            && flag("flag_control_rattitude_enabled") != Some(true)
            && flag("flag_control_yawrate_override_enabled") != Some(true)
            && hovering;
        let generates_setpoint = flag("flag_control_manual_enabled").unwrap_or(true)
            && !flag("flag_control_altitude_enabled").unwrap_or(false)
            && !flag("flag_control_velocity_enabled").unwrap_or(false)
            && !flag("flag_control_position_enabled").unwrap_or(false);
        Mode {
            attitude_law_runs: runs,
            generates_setpoint,
            auto_limits: false,
        }
    }
}

/// A quaternion the laws can take: finite, of norm well above zero.
pub(super) fn usable(q: &[f64; 4]) -> bool {
    q.iter().all(|v| v.is_finite()) && q.iter().map(|v| v * v).sum::<f64>() > 1e-12
}

/// `a (x) b` for `w, x, y, z` arrays.
fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let p = Quaternion::new(a[0], a[1], a[2], a[3]) * Quaternion::new(b[0], b[1], b[2], b[3]);
    [p.w, p.i, p.j, p.k]
}
