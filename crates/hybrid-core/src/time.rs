//! The only time type of the core: a validated, fixed sample period.

use crate::error::{ConfigError, check};
use crate::real::Real;

/// A fixed sample period `dt` \[s\]: finite and > 0, checked once at construction.
///
/// The core has no clock. A controller is built with the period it will be stepped at, and
/// turns its continuous-time gains into per-step quantities once, here and not in `step`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SamplePeriod<T> {
    dt: T,
}

impl<T: Real> SamplePeriod<T> {
    /// A period of `dt` seconds; an error unless finite and > 0.
    pub fn new(dt: T) -> Result<Self, ConfigError> {
        check::positive("sample_period", None, dt)?;
        Ok(Self { dt })
    }

    /// The period of a `rate_hz` \[Hz\] loop; an error unless finite and > 0.
    pub fn from_hz(rate_hz: T) -> Result<Self, ConfigError> {
        check::positive("sample_rate_hz", None, rate_hz)?;
        Self::new(T::one() / rate_hz)
    }

    /// The period \[s\].
    #[inline]
    pub fn dt(&self) -> T {
        self.dt
    }

    /// The rate \[Hz\].
    #[inline]
    pub fn rate_hz(&self) -> T {
        T::one() / self.dt
    }

    /// This period times an integer divider (a loop running every `n` ticks of this one).
    pub fn times(&self, n: u32) -> Result<Self, ConfigError> {
        if n == 0 {
            return Err(ConfigError {
                field: "divider",
                axis: None,
                value: 0.0,
                problem: crate::error::ConfigProblem::Zero,
            });
        }
        Self::new(self.dt * nalgebra::convert::<f64, T>(f64::from(n)))
    }
}
