//! Status codes, configuration errors and their messages.

use core::ffi::c_char;
use hybrid_core::{ConfigError, ConfigProblem};

/// What every call returns.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HybridStatus {
    /// Done.
    Ok = 0,
    /// A required pointer argument was null; nothing was changed.
    NullPointer = 1,
    /// A pointer argument was not aligned for its type (states: to `HYBRID_STATE_ALIGN`);
    /// nothing was changed.
    Misaligned = 2,
    /// The state was not filled by its `*_init` function; nothing was changed.
    NotInitialized = 3,
    /// A configuration value (or the loop rate) is out of range; the `HybridConfigError`
    /// names it. Nothing was changed.
    InvalidConfig = 4,
    /// An input was NaN, infinite or zero (a quaternion): the output was written and holds
    /// the previous command, as the core's `InputFault` documents; its `fault` bits say
    /// which input.
    InputFault = 5,
    /// An argument that is not a configuration is out of range (a logic value other than
    /// +1 or -1, axis bits other than `HYBRID_AXIS_*`). Nothing was changed.
    InvalidArgument = 6,
}

/// `HybridConfigError::problem`: the value is NaN or infinite.
pub const HYBRID_PROBLEM_NOT_FINITE: u32 = 1;
/// `HybridConfigError::problem`: the value must be > 0.
pub const HYBRID_PROBLEM_NOT_POSITIVE: u32 = 2;
/// `HybridConfigError::problem`: the value must be >= 0.
pub const HYBRID_PROBLEM_NEGATIVE: u32 = 3;
/// `HybridConfigError::problem`: the value must be in `[min, max]`.
pub const HYBRID_PROBLEM_OUT_OF_RANGE: u32 = 4;
/// `HybridConfigError::problem`: the matrix must be symmetric positive-definite.
pub const HYBRID_PROBLEM_NOT_SYMMETRIC_POSITIVE_DEFINITE: u32 = 5;
/// `HybridConfigError::problem`: the integer must be at least 1.
pub const HYBRID_PROBLEM_ZERO: u32 = 6;
/// `HybridConfigError::problem`: the enum value is not one of its constants.
pub const HYBRID_PROBLEM_UNKNOWN_VALUE: u32 = 7;

/// Bytes of `HybridConfigError::field`, its NUL included.
pub const HYBRID_FIELD_LEN: usize = 48;

/// Which configuration value was refused, filled by the `*_init` and `*_set_config`
/// functions when they return `HYBRID_STATUS_INVALID_CONFIG`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridConfigError {
    /// Path of the field in the config struct, NUL-terminated, e.g. `attitude.kp`
    /// (`sample_rate_hz` for the loop rate).
    pub field: [c_char; HYBRID_FIELD_LEN],
    /// Component of a vector (0 roll/x, 1 pitch/y, 2 yaw/z) or matrix (row-major), or -1.
    pub axis: i32,
    /// One of the `HYBRID_PROBLEM_*` constants.
    pub problem: u32,
    /// The refused value (NaN when it was not a number).
    pub value: f64,
    /// The allowed range for `HYBRID_PROBLEM_OUT_OF_RANGE`, else 0.
    pub min: f64,
    /// See `min`.
    pub max: f64,
}

impl HybridConfigError {
    /// A zeroed error (no field).
    pub const fn empty() -> Self {
        Self {
            field: [0; HYBRID_FIELD_LEN],
            axis: -1,
            problem: 0,
            value: 0.0,
            min: 0.0,
            max: 0.0,
        }
    }

    /// The C form of a core error.
    pub fn from_core(error: &ConfigError) -> Self {
        let mut out = Self::empty();
        copy_field(&mut out.field, error.field);
        out.axis = error.axis.map_or(-1, i32::from);
        out.value = error.value;
        out.problem = match error.problem {
            ConfigProblem::NotFinite => HYBRID_PROBLEM_NOT_FINITE,
            ConfigProblem::NotPositive => HYBRID_PROBLEM_NOT_POSITIVE,
            ConfigProblem::Negative => HYBRID_PROBLEM_NEGATIVE,
            ConfigProblem::OutOfRange { min, max } => {
                out.min = min;
                out.max = max;
                HYBRID_PROBLEM_OUT_OF_RANGE
            }
            ConfigProblem::NotSymmetricPositiveDefinite => {
                HYBRID_PROBLEM_NOT_SYMMETRIC_POSITIVE_DEFINITE
            }
            ConfigProblem::Zero => HYBRID_PROBLEM_ZERO,
            _ => HYBRID_PROBLEM_OUT_OF_RANGE,
        };
        out
    }

    /// An unknown enum value in `field`.
    pub fn unknown(field: &str, value: u32) -> Self {
        let mut out = Self::empty();
        copy_field(&mut out.field, field);
        out.value = f64::from(value);
        out.problem = HYBRID_PROBLEM_UNKNOWN_VALUE;
        out
    }

    fn field_str(&self) -> &str {
        let len = self
            .field
            .iter()
            .position(|&c| c == 0)
            .unwrap_or(HYBRID_FIELD_LEN);
        // SAFETY: `c_char` and `u8` have the same size and alignment; the slice is in bounds.
        let bytes = unsafe { core::slice::from_raw_parts(self.field.as_ptr().cast::<u8>(), len) };
        core::str::from_utf8(bytes).unwrap_or("?")
    }
}

fn copy_field(dst: &mut [c_char; HYBRID_FIELD_LEN], src: &str) {
    for (d, s) in dst.iter_mut().zip(src.bytes().take(HYBRID_FIELD_LEN - 1)) {
        *d = s as c_char;
    }
}

/// Why a call that validates a config failed: a status, or the config error to write out.
pub(crate) mod refusal {
    use super::{HybridConfigError, HybridStatus};
    use hybrid_core::ConfigError;

    pub(crate) enum Refusal {
        Status(HybridStatus),
        Config(HybridConfigError),
    }

    impl From<HybridStatus> for Refusal {
        fn from(s: HybridStatus) -> Self {
            Self::Status(s)
        }
    }

    impl From<HybridConfigError> for Refusal {
        fn from(e: HybridConfigError) -> Self {
            Self::Config(e)
        }
    }

    impl From<ConfigError> for Refusal {
        fn from(e: ConfigError) -> Self {
            Self::Config(HybridConfigError::from_core(&e))
        }
    }

    /// Runs `f`; a config error is written to `error` (when not null) and becomes
    /// `HYBRID_STATUS_INVALID_CONFIG`.
    pub(crate) fn outcome(
        error: *mut HybridConfigError,
        f: impl FnOnce() -> Result<HybridStatus, Refusal>,
    ) -> HybridStatus {
        match f() {
            Ok(s) | Err(Refusal::Status(s)) => s,
            Err(Refusal::Config(e)) => {
                crate::storage::write(error, e);
                HybridStatus::InvalidConfig
            }
        }
    }
}

/// A static, NUL-terminated sentence for a status code (an unknown code has one too).
#[unsafe(no_mangle)]
pub extern "C" fn hybrid_status_message(status: i32) -> *const c_char {
    let text: &'static core::ffi::CStr = match status {
        0 => c"ok",
        1 => c"a required pointer argument is null",
        2 => c"a pointer argument is not aligned for its type",
        3 => c"the state was not initialized by its init function",
        4 => c"a configuration value is out of range (see the HybridConfigError)",
        5 => c"an input was NaN, infinite or zero; the previous command is held",
        6 => c"an argument is out of range",
        _ => c"unknown status code",
    };
    text.as_ptr()
}

/// A `snprintf`-style buffer writer: counts what does not fit.
struct Buffer<'a> {
    out: &'a mut [u8],
    len: usize,
}

impl core::fmt::Write for Buffer<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for &b in s.as_bytes() {
            // The last byte is kept for the NUL.
            if self.len + 1 < self.out.len()
                && let Some(slot) = self.out.get_mut(self.len)
            {
                *slot = b;
            }
            self.len += 1;
        }
        Ok(())
    }
}

/// Writes `error` in words into `buffer` (`capacity` bytes, NUL-terminated, truncated when
/// too small), like `attitude.kp[2]: must be >= 0 (got -1)`; returns the length of the
/// whole message without its NUL, as `snprintf` does. `buffer` may be null when `capacity`
/// is 0 (to ask for the length); a null `error` gives 0 and an empty string. Firmware may
/// prefer to print `error->field` alone: this function links core's float formatting
/// (about 14 to 25 KiB of flash).
///
/// # Safety
///
/// `error` is null or points to a `HybridConfigError`; `buffer` is null or points to
/// `capacity` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_config_error_message(
    error: *const HybridConfigError,
    buffer: *mut c_char,
    capacity: usize,
) -> usize {
    use core::fmt::Write as _;
    if error.is_null() || !error.is_aligned() {
        if !buffer.is_null() && capacity > 0 {
            // SAFETY: `buffer` points to at least one writable byte per the contract.
            unsafe { buffer.write(0) };
        }
        return 0;
    }
    // SAFETY: non-null and aligned, a `HybridConfigError` per the contract (plain data).
    let error = unsafe { &*error };
    let mut scratch = [0u8; 0];
    let out: &mut [u8] = if buffer.is_null() || capacity == 0 {
        &mut scratch
    } else {
        // SAFETY: `buffer` points to `capacity` writable bytes per the contract.
        unsafe { core::slice::from_raw_parts_mut(buffer.cast::<u8>(), capacity) }
    };
    let mut w = Buffer { out, len: 0 };
    let _ = w.write_str(error.field_str());
    if error.axis >= 0 {
        let _ = write!(w, "[{}]", error.axis);
    }
    let _ = match error.problem {
        HYBRID_PROBLEM_NOT_FINITE => w.write_str(": must be finite"),
        HYBRID_PROBLEM_NOT_POSITIVE => w.write_str(": must be > 0"),
        HYBRID_PROBLEM_NEGATIVE => w.write_str(": must be >= 0"),
        HYBRID_PROBLEM_OUT_OF_RANGE => write!(w, ": must be in [{}, {}]", error.min, error.max),
        HYBRID_PROBLEM_NOT_SYMMETRIC_POSITIVE_DEFINITE => {
            w.write_str(": must be symmetric positive-definite")
        }
        HYBRID_PROBLEM_ZERO => w.write_str(": must be at least 1"),
        HYBRID_PROBLEM_UNKNOWN_VALUE => w.write_str(": is not one of its constants"),
        _ => w.write_str(": is refused"),
    };
    let _ = write!(w, " (got {})", error.value);
    let len = w.len;
    let end = len.min(w.out.len().saturating_sub(1));
    if let Some(nul) = w.out.get_mut(end) {
        *nul = 0;
    }
    len
}

/// The crate's version, a static NUL-terminated string such as `0.1.0`.
#[unsafe(no_mangle)]
pub extern "C" fn hybrid_version() -> *const c_char {
    const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
    VERSION.as_ptr().cast()
}
