//! The scalar type of the core: `f32` on a flight controller, `f64` on a host.

use nalgebra::RealField;

/// A real scalar the controllers are generic over (`f32` or `f64`).
///
/// Blanket-implemented for every `RealField + Copy` type; with `default-features = false`
/// nalgebra needs its `libm` (or `std`) feature for `f32: RealField`.
pub trait Real: RealField + Copy {}

impl<T: RealField + Copy> Real for T {}

/// An `f64` literal as `T` (exact for `f64`, rounded to nearest for `f32`).
#[inline(always)]
pub(crate) fn lit<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// `T` as `f64`, for error messages only.
#[inline]
pub(crate) fn to_f64<T: Real>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}
