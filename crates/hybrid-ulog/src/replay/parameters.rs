//! The parameters over time: the law's gains from the log's parameters, with the changes in
//! flight applied as the replay reaches them.

use super::run::ReplayError;
use super::semantics::Semantics;
use crate::Ulog;
use std::collections::BTreeMap;

/// The law's parameters, in SI units.
#[derive(Debug, Clone, Copy)]
pub(super) struct Gains {
    pub(super) kp: [f64; 3],
    pub(super) yaw_weight: f64,
    pub(super) rate_limit: [f64; 3],
    /// Legacy only: `MC_YAWRAUTO_MAX` \[rad/s\] and `MC_YAW_FF`.
    pub(super) yaw_auto_limit: f64,
    pub(super) yaw_ff: f64,
}

/// The parameters at the current tick: the log's start values with the changes before it
/// applied, one pass over the changes for the whole replay.
pub(super) struct ParameterTimeline<'a> {
    /// The values now.
    pub(super) current: BTreeMap<&'a str, f64>,
    /// Changes of the parameters the law reads, in log order (`after_us` nondecreasing).
    changes: Vec<(u64, &'a str, f64)>,
    /// Changes applied so far.
    pub(super) applied: usize,
}

const AXES: [&str; 3] = ["ROLL", "PITCH", "YAW"];

impl<'a> ParameterTimeline<'a> {
    fn names(semantics: Semantics) -> Vec<String> {
        let mut names: Vec<String> = AXES.iter().map(|a| format!("MC_{a}_P")).collect();
        names.extend(AXES.iter().map(|a| format!("MC_{a}RATE_MAX")));
        match semantics {
            Semantics::LegacyDcm => {
                names.extend(["MC_ROLL_TC", "MC_PITCH_TC", "MC_YAW_FF"].map(String::from));
            }
            _ => names.push("MC_YAW_WEIGHT".into()),
        }
        names
    }

    pub(super) fn new(log: &'a Ulog, semantics: Semantics) -> Result<Self, ReplayError> {
        let names = Self::names(semantics);
        let missing: Vec<String> = names
            .iter()
            .filter(|n| log.parameter(n).is_none())
            .cloned()
            .collect();
        if !missing.is_empty() {
            return Err(ReplayError::MissingParameters {
                file: log.file.clone(),
                semantics: semantics.name(),
                missing,
            });
        }
        let read = |n: &str| {
            names.iter().any(|m| m == n) || (semantics.is_legacy() && n == "MC_YAWRAUTO_MAX")
        };
        let current = log
            .parameters
            .iter()
            .filter(|(k, _)| read(k))
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let changes = log
            .parameter_changes
            .iter()
            .filter(|c| read(&c.name))
            .map(|c| (c.after_us, c.name.as_str(), c.value))
            .collect();
        Ok(Self {
            current,
            changes,
            applied: 0,
        })
    }

    /// Apply the changes that precede a tick at `t` (a change logged after the sample at
    /// `after_us` applies to later ticks); whether any was.
    pub(super) fn advance(&mut self, t: u64) -> bool {
        let before = self.applied;
        while let Some(&(after, name, value)) = self.changes.get(self.applied) {
            if after >= t {
                break;
            }
            self.current.insert(name, value);
            self.applied += 1;
        }
        self.applied != before
    }
}

pub(super) fn gains(
    p: &BTreeMap<&str, f64>,
    semantics: Semantics,
    file: &str,
) -> Result<Gains, ReplayError> {
    let get = |n: &str| p.get(n).copied().unwrap_or(f64::NAN);
    let bad = |name: &str, value: f64, problem| ReplayError::BadParameter {
        file: file.into(),
        name: name.into(),
        value,
        problem,
    };
    let mut kp = AXES.map(|a| get(&format!("MC_{a}_P")));
    for (a, k) in AXES.iter().zip(&kp) {
        if !(k.is_finite() && *k >= 0.0) {
            return Err(bad(&format!("MC_{a}_P"), *k, "is not a finite gain >= 0"));
        }
    }
    let mut rate_limit = [0.0; 3];
    for (i, a) in AXES.iter().enumerate() {
        let name = format!("MC_{a}RATE_MAX");
        let v = get(&name);
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(&name, v, "is not a rate limit > 0 [deg/s]"));
        }
        rate_limit[i] = (v as f32).to_radians() as f64;
    }
    let mut g = Gains {
        kp,
        yaw_weight: 1.0,
        rate_limit,
        yaw_auto_limit: rate_limit[2],
        yaw_ff: 0.0,
    };
    match semantics {
        Semantics::LegacyDcm => {
            for (i, a) in ["ROLL", "PITCH"].iter().enumerate() {
                let name = format!("MC_{a}_TC");
                let tc = get(&name);
                if !(tc.is_finite() && tc > 0.0) {
                    return Err(bad(&name, tc, "is not a time constant > 0 [s]"));
                }
                kp[i] = (kp[i] as f32 * (0.2f32 / tc as f32)) as f64;
            }
            g.kp = kp;
            g.yaw_ff = get("MC_YAW_FF");
            if !g.yaw_ff.is_finite() {
                return Err(bad("MC_YAW_FF", g.yaw_ff, "is not finite"));
            }
            let auto = get("MC_YAWRAUTO_MAX");
            if auto.is_finite() && auto > 0.0 {
                g.yaw_auto_limit = (auto as f32).to_radians() as f64;
            }
        }
        _ => {
            let w = get("MC_YAW_WEIGHT");
            if !w.is_finite() {
                return Err(bad("MC_YAW_WEIGHT", w, "is not finite"));
            }
            // PX4 clamps it to [0, 1].
            g.yaw_weight = w.clamp(0.0, 1.0);
        }
    }
    Ok(g)
}
