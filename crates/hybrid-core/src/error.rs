//! The one error type of the core: a configuration that cannot be used.

use core::fmt;

/// What is wrong with a configuration value.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ConfigProblem {
    /// NaN or infinite.
    NotFinite,
    /// Must be > 0.
    NotPositive,
    /// Must be >= 0.
    Negative,
    /// Outside `[min, max]`.
    OutOfRange {
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A matrix that must be symmetric positive-definite is not.
    NotSymmetricPositiveDefinite,
    /// An integer that must be at least 1 is 0.
    Zero,
}

/// A configuration field that failed validation, with the value found.
///
/// `field` is the path of the field in the config struct (for example `rate.gain_i`), `axis` the
/// component index for vector fields (0 = roll/x, 1 = pitch/y, 2 = yaw/z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfigError {
    /// Path of the field, e.g. `attitude.kp`.
    pub field: &'static str,
    /// Component of a vector or matrix field (row-major for matrices), if any.
    pub axis: Option<u8>,
    /// The offending value (NaN when not a number).
    pub value: f64,
    /// Why it is rejected.
    pub problem: ConfigProblem,
}

impl fmt::Display for ConfigProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotFinite => f.write_str("must be finite"),
            Self::NotPositive => f.write_str("must be > 0"),
            Self::Negative => f.write_str("must be >= 0"),
            Self::OutOfRange { min, max } => write!(f, "must be in [{min}, {max}]"),
            Self::NotSymmetricPositiveDefinite => {
                f.write_str("must be symmetric positive-definite")
            }
            Self::Zero => f.write_str("must be at least 1"),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.field)?;
        if let Some(axis) = self.axis {
            write!(f, "[{axis}]")?;
        }
        write!(f, ": {} (got {})", self.problem, self.value)
    }
}

impl core::error::Error for ConfigError {}

pub(crate) mod check {
    //! Validation helpers shared by the configs.

    use super::{ConfigError, ConfigProblem};
    use crate::real::{Real, to_f64};
    use nalgebra::Vector3;

    fn err<T: Real>(
        field: &'static str,
        axis: Option<u8>,
        value: T,
        problem: ConfigProblem,
    ) -> ConfigError {
        ConfigError {
            field,
            axis,
            value: to_f64(value),
            problem,
        }
    }

    /// Finite and >= 0.
    pub fn non_negative<T: Real>(
        field: &'static str,
        axis: Option<u8>,
        x: T,
    ) -> Result<(), ConfigError> {
        if !x.is_finite() {
            Err(err(field, axis, x, ConfigProblem::NotFinite))
        } else if x < T::zero() {
            Err(err(field, axis, x, ConfigProblem::Negative))
        } else {
            Ok(())
        }
    }

    /// Finite and > 0.
    pub fn positive<T: Real>(
        field: &'static str,
        axis: Option<u8>,
        x: T,
    ) -> Result<(), ConfigError> {
        if !x.is_finite() {
            Err(err(field, axis, x, ConfigProblem::NotFinite))
        } else if x <= T::zero() {
            Err(err(field, axis, x, ConfigProblem::NotPositive))
        } else {
            Ok(())
        }
    }

    /// Finite and in `[min, max]`.
    pub fn in_range<T: Real>(
        field: &'static str,
        x: T,
        min: f64,
        max: f64,
    ) -> Result<(), ConfigError> {
        if !x.is_finite() {
            Err(err(field, None, x, ConfigProblem::NotFinite))
        } else if x < crate::real::lit(min) || x > crate::real::lit(max) {
            Err(err(field, None, x, ConfigProblem::OutOfRange { min, max }))
        } else {
            Ok(())
        }
    }

    /// Each component finite and >= 0.
    pub fn non_negative3<T: Real>(field: &'static str, v: &Vector3<T>) -> Result<(), ConfigError> {
        for (i, x) in v.iter().enumerate() {
            non_negative(field, Some(i as u8), *x)?;
        }
        Ok(())
    }

    /// Each component finite and > 0.
    pub fn positive3<T: Real>(field: &'static str, v: &Vector3<T>) -> Result<(), ConfigError> {
        for (i, x) in v.iter().enumerate() {
            positive(field, Some(i as u8), *x)?;
        }
        Ok(())
    }
}
