//! The integer schedule of a run.

/// Integer schedule of a run: every loop is a whole divider of the plant rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timing {
    /// Plant steps per second.
    pub plant_hz: u32,
    /// Plant steps per rate-loop tick.
    pub rate_divider: u32,
    /// Plant steps per attitude-loop tick.
    pub attitude_divider: u32,
    /// Plant steps per position-loop tick (quadrotor).
    pub position_divider: u32,
    /// Plant steps in the run.
    pub steps: u64,
}

impl Timing {
    /// Plant step \[s\].
    pub fn dt(&self) -> f64 {
        1.0 / f64::from(self.plant_hz)
    }

    /// Rate-loop period \[s\].
    pub fn rate_dt(&self) -> f64 {
        f64::from(self.rate_divider) / f64::from(self.plant_hz)
    }

    /// Position-loop period \[s\].
    pub fn position_dt(&self) -> f64 {
        f64::from(self.position_divider) / f64::from(self.plant_hz)
    }

    /// Time of plant step `k` \[s\] (exact: an integer tick times the step).
    pub fn time(&self, k: u64) -> f64 {
        k as f64 / f64::from(self.plant_hz)
    }
}
