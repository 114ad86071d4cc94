//! The hybrid logic: the logic variable `h`, its hysteresis, and the one "sign rule" every
//! controller takes its sign from (thesis (2.13)-(2.19)).
//!
//! Vocabulary from hybrid systems (HyEQ): with `h in {-1, +1}` and half-width `delta`,
//! the **flow set** is `h eta_e >= -delta` (keep `h`) and the **jump set** is
//! `h eta_e < -delta` (`h <- -h`, jump counter `j <- j + 1`) (2.13), (2.15).
//!
//! **One mechanism.** [`SignRule::Hysteresis`] covers the three laws of the thesis:
//! - `delta = 0` is the discontinuous `sgn(eta_e)` law, up to the measure-zero set
//!   `eta_e = 0` where `h` keeps its value instead of taking `sgn(0) = +1` (1.33);
//! - `0 < delta < 1` is the hysteretic hybrid law;
//! - `delta >= 1` never jumps (`eta_e` is clamped to `[-1, 1]` before the test, so rounding
//!   cannot make it jump): the continuous law, which unwinds.
//!
//! [`SignRule::Px4Canonical`] is PX4's baseline: memoryless, the sign of `canonical()`. It is
//! carried in the same state so the baseline reports its sign switches as "jumps", the
//! chattering count.
//!
//! **Order within a tick** (HyEQ's jump priority): test the jump set on the new measurement,
//! jump at most once, then apply the flow law with the post-jump `h`. A jump leaves the jump
//! set: after it, `h eta_e > delta >= -delta`.

use crate::error::{ConfigError, check};
use crate::quat::canonical_sign;
use crate::real::Real;
use nalgebra::Quaternion;

/// The logic variable `h in {-1, +1}`: which pole of `S^3`, `+1` or `-1`, the law regulates
/// the error quaternion to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum LogicVar {
    /// `h = +1`.
    #[default]
    Pos,
    /// `h = -1`.
    Neg,
}

impl LogicVar {
    /// `+1` or `-1` as `T`.
    #[inline]
    pub fn sign<T: Real>(self) -> T {
        match self {
            Self::Pos => T::one(),
            Self::Neg => -T::one(),
        }
    }

    /// `-h`.
    #[inline]
    #[must_use]
    pub fn flipped(self) -> Self {
        match self {
            Self::Pos => Self::Neg,
            Self::Neg => Self::Pos,
        }
    }

    /// `+1` for `x >= 0` (and for NaN), `-1` otherwise: `sgn` of (1.33).
    #[inline]
    pub fn sgn<T: Real>(x: T) -> Self {
        if x < T::zero() { Self::Neg } else { Self::Pos }
    }

    /// `h` as an integer, `+1` or `-1` (for logs).
    #[inline]
    pub fn as_i8(self) -> i8 {
        match self {
            Self::Pos => 1,
            Self::Neg => -1,
        }
    }
}

/// Where a controller's sign comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SignRule<T> {
    /// Hysteresis of half-width `delta >= 0` on the measured `eta_e` (2.13):
    /// `0` discontinuous, `(0, 1)` hybrid, `>= 1` continuous.
    Hysteresis {
        /// Half-width `delta` (dimensionless, compared with `eta_e`).
        delta: T,
    },
    /// PX4's baseline: the sign `canonical()` picks, no memory (thesis 1.4.3, (1.34)).
    Px4Canonical,
}

impl<T: Real> SignRule<T> {
    /// The thesis' hysteresis half-width, `delta = 0.11` (3.1.2).
    pub fn thesis_hybrid() -> Self {
        Self::Hysteresis {
            delta: crate::real::lit(0.11),
        }
    }

    /// `delta = 0`: the discontinuous `sgn(eta_e)` law as a hysteresis of zero width.
    pub fn discontinuous() -> Self {
        Self::Hysteresis { delta: T::zero() }
    }

    /// `delta = 1`: never jumps; the continuous (unwinding) law.
    pub fn continuous() -> Self {
        Self::Hysteresis { delta: T::one() }
    }

    /// An error unless `delta` is finite and `>= 0`.
    pub fn validate(&self, field: &'static str) -> Result<(), ConfigError> {
        match self {
            Self::Hysteresis { delta } => check::non_negative(field, None, *delta),
            Self::Px4Canonical => Ok(()),
        }
    }
}

/// The hybrid state every sign-using controller carries: `h` and the jump counter `j`, the
/// discrete part of hybrid time `(t, j)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LogicState {
    /// The logic variable.
    pub h: LogicVar,
    /// Number of jumps (sign switches for [`SignRule::Px4Canonical`]) since the last reset;
    /// saturates at `u32::MAX`.
    pub jumps: u32,
}

impl LogicState {
    /// A state with `h` and no jumps.
    pub fn new(h: LogicVar) -> Self {
        Self { h, jumps: 0 }
    }

    /// True when `(eta_e, h)` is in the jump set `h eta_e < -delta` (2.15); always false for
    /// [`SignRule::Px4Canonical`], which has no jump set. `eta_e` is clamped to `[-1, 1]`.
    #[inline]
    pub fn in_jump_set<T: Real>(&self, rule: &SignRule<T>, eta_e: T) -> bool {
        match rule {
            SignRule::Hysteresis { delta } => {
                let eta = eta_e.clamp(-T::one(), T::one());
                self.h.sign::<T>() * eta < -*delta
            }
            SignRule::Px4Canonical => false,
        }
    }

    /// One sample of the logic, at a controller tick: jump at most once, and report whether
    /// `h` changed.
    ///
    /// `eta_e` is the measured scalar part of the attitude error. `canonical_of` is the
    /// quaternion whose `canonical()` sign PX4 would take; only [`SignRule::Px4Canonical`]
    /// reads it. A NaN `eta_e` never jumps.
    #[inline]
    pub fn update<T: Real>(
        &mut self,
        rule: &SignRule<T>,
        eta_e: T,
        canonical_of: &Quaternion<T>,
    ) -> bool {
        let next = match rule {
            SignRule::Hysteresis { .. } => {
                if self.in_jump_set(rule, eta_e) {
                    self.h.flipped()
                } else {
                    self.h
                }
            }
            SignRule::Px4Canonical => LogicVar::sgn(canonical_sign(canonical_of)),
        };
        let jumped = next != self.h;
        if jumped {
            self.h = next;
            self.jumps = self.jumps.saturating_add(1);
        }
        jumped
    }
}
