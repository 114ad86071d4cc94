//! Attitude tools on nalgebra's quaternion types.
//!
//! **Convention (stated once here, and in ARCHITECTURE.md).** `q = [eta, eps] = [w, x, y, z]`, Hamilton
//! product (1.15), unit norm, rotating body (FRD) vectors into the inertial NED frame:
//! `v_ned = R(q) v_body`. nalgebra *constructs* quaternions as `Quaternion::new(w, x, y, z)`
//! but *stores* them as `[x, y, z, w]` in `coords`; every function here works with the named
//! fields `w, i, j, k` and never with the storage order.
//!
//! Attitude error `q_e = q_d^-1 (x) q` (1.28). PX4 writes `q^-1 (x) q_d`: same `eta`, opposite
//! `eps`.

use crate::real::{Real, lit};
use nalgebra::{Matrix3, Quaternion, Unit, UnitQuaternion, Vector3};

/// PX4's `FLT_EPSILON` threshold of `canonical()` (used for `f32` and `f64` alike).
pub const CANONICAL_EPSILON: f64 = 1.192_092_9e-7;

/// Squared norm below which a quaternion is treated as zero by [`safe_normalize`].
pub const MIN_NORM_SQUARED: f64 = 1e-12;

/// Attitude error `q_e = q_d^-1 (x) q` (1.28): the rotation from the desired to the body frame.
#[inline]
pub fn error_quaternion<T: Real>(
    q_d: &UnitQuaternion<T>,
    q: &UnitQuaternion<T>,
) -> UnitQuaternion<T> {
    q_d.inverse() * q
}

/// Rate error `omega_e = omega - R(q_e)^T omega_d` (2.28) [rad/s], body frame; `omega_d` is
/// expressed in the desired frame.
#[inline]
pub fn rate_error<T: Real>(
    q_e: &UnitQuaternion<T>,
    omega_b: &Vector3<T>,
    omega_d: &Vector3<T>,
) -> Vector3<T> {
    omega_b - q_e.inverse_transform_vector(omega_d)
}

/// The skew-symmetric matrix `S(v)` of (1.17): `S(a) b = a x b`.
#[inline]
pub fn skew<T: Real>(v: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -v.z, v.y, v.z, z, -v.x, -v.y, v.x, z)
}

/// The inverse of [`skew`] on the skew part of `m`: `[m(3,2), m(1,3), m(2,1)]` (2.37).
///
/// For a matrix that is not exactly skew this reads the three lower/upper entries named in
/// (2.37), as the thesis does; it does not average with the transposed entries.
#[inline]
pub fn vee<T: Real>(m: &Matrix3<T>) -> Vector3<T> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

/// `R(q) = I + 2 eta S(eps) + 2 S(eps)^2` (1.25): body -> NED. Not normalized: pass a unit
/// quaternion to get a rotation.
pub fn rotation_matrix<T: Real>(q: &Quaternion<T>) -> Matrix3<T> {
    let s = skew(&q.imag());
    let two: T = lit(2.0);
    Matrix3::identity() + s * (two * q.w) + s * s * two
}

/// `A(q)` of (1.11), the NED -> body attitude matrix, written out component by component.
/// `A(q) = R(q)^T` for unit `q`.
pub fn attitude_matrix<T: Real>(q: &Quaternion<T>) -> Matrix3<T> {
    let (q0, q1, q2, q3) = (q.w, q.i, q.j, q.k);
    let two: T = lit(2.0);
    Matrix3::new(
        q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3,
        two * (q1 * q2 + q0 * q3),
        two * (q1 * q3 - q0 * q2),
        two * (q1 * q2 - q0 * q3),
        q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
        two * (q2 * q3 + q0 * q1),
        two * (q1 * q3 + q0 * q2),
        two * (q2 * q3 - q0 * q1),
        q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    )
}

/// The body z axis (FRD down) expressed in NED: the third column of `R(q)` (PX4 `dcm_z()`).
#[inline]
pub fn body_z_in_ned<T: Real>(q: &UnitQuaternion<T>) -> Vector3<T> {
    q.transform_vector(&Vector3::z())
}

/// Normalize `q`, or `None` when it has a NaN/infinite component or (near) zero norm.
///
/// This is the only normalization the core uses: it never produces NaN.
#[inline]
pub fn safe_normalize<T: Real>(q: &Quaternion<T>) -> Option<UnitQuaternion<T>> {
    let n2 = q.norm_squared();
    if !n2.is_finite() || n2 < lit(MIN_NORM_SQUARED) {
        return None;
    }
    Some(UnitQuaternion::new_unchecked(q / n2.sqrt()))
}

/// Re-check a quaternion that claims to be unit (it may come from a sensor, a file or
/// `new_unchecked`): renormalized, or `None` when it cannot be.
#[inline]
pub fn renormalize<T: Real>(q: &UnitQuaternion<T>) -> Option<UnitQuaternion<T>> {
    safe_normalize(q.quaternion())
}

/// Exact exponential-map step of `q_dot = 1/2 q (x) [0, omega]` (1.18) for a body rate
/// `omega_b` [rad/s] held constant over `dt` \[s\]: `q (x) exp([0, omega dt / 2])`, renormalized.
///
/// A non-finite result (NaN rate) returns `q` unchanged.
pub fn exp_map_step<T: Real>(
    q: &UnitQuaternion<T>,
    omega_b: &Vector3<T>,
    dt: T,
) -> UnitQuaternion<T> {
    let half = omega_b * (dt * lit(0.5));
    let theta2 = half.norm_squared();
    let theta = theta2.sqrt();
    // sin(theta)/theta, with its series below 1e-4 rad where the quotient loses digits.
    let sinc = if theta < lit(1e-4) {
        T::one() - theta2 / lit(6.0)
    } else {
        theta.sin() / theta
    };
    let dq = Quaternion::from_parts(theta.cos(), half * sinc);
    safe_normalize(&(q.quaternion() * dq)).unwrap_or(*q)
}

/// The sign PX4's `canonical()` multiplies by: that of the first of `w, x, y, z` with magnitude
/// above [`CANONICAL_EPSILON`]; `+1` when none is (PX4 then returns the quaternion unchanged).
#[inline]
pub fn canonical_sign<T: Real>(q: &Quaternion<T>) -> T {
    let eps: T = lit(CANONICAL_EPSILON);
    for c in [q.w, q.i, q.j, q.k] {
        if c.abs() > eps {
            return if c > T::zero() { T::one() } else { -T::one() };
        }
    }
    T::one()
}

/// PX4's `Quaternion::canonical()`: `q` times [`canonical_sign`]; equals `sgn(eta) q` except
/// when `|eta| <= 1.19e-7`.
#[inline]
pub fn canonical<T: Real>(q: &Quaternion<T>) -> Quaternion<T> {
    q * canonical_sign(q)
}

/// PX4's shortest-arc quaternion taking vector `src` to `dst` (both in the same frame), with
/// PX4's 180 deg corner case: when `|src x dst| < 1e-5` and they point apart, the rotation is
/// 180 deg about `src x e`, `e` the basis axis of the smallest `|src|` component.
/// Zero vectors give the identity.
pub fn shortest_arc<T: Real>(src: &Vector3<T>, dst: &Vector3<T>) -> UnitQuaternion<T> {
    let mut cr = src.cross(dst);
    let dot = src.dot(dst);
    let w = if cr.norm() < lit(1e-5) && dot < T::zero() {
        let a = src.abs();
        let axis = if a.x < a.y {
            if a.x < a.z {
                Vector3::x()
            } else {
                Vector3::z()
            }
        } else if a.y < a.z {
            Vector3::y()
        } else {
            Vector3::z()
        };
        cr = src.cross(&axis);
        T::zero()
    } else {
        dot + (src.norm_squared() * dst.norm_squared()).sqrt()
    };
    safe_normalize(&Quaternion::from_parts(w, cr)).unwrap_or_else(UnitQuaternion::identity)
}

/// Pitch within this distance of +-90 deg \[rad\] is treated as gimbal lock by [`euler_zyx`].
pub const GIMBAL_LOCK_MARGIN: f64 = 1e-3;

/// ZYX Euler angles `(roll phi, pitch theta, yaw psi)` \[rad\] of `q`, with
/// `R = Rz(psi) Ry(theta) Rx(phi)` (body -> NED). Roll and yaw in `(-pi, pi]`, pitch in
/// `[-pi/2, pi/2]`.
///
/// At gimbal lock (`|theta -+ pi/2| < 1e-3`) roll is set to 0 and yaw carries the combined
/// angle (PX4's `Eulerf(Dcmf)` rule). [`from_euler_zyx`] of the result is the same rotation at
/// exactly +-90 deg; inside the margin its matrix entries differ by at most twice the distance
/// to the lock (the angles cannot describe every rotation once roll is forced to 0).
pub fn euler_zyx<T: Real>(q: &UnitQuaternion<T>) -> Vector3<T> {
    let r = rotation_matrix(q.quaternion());
    let half_pi = T::frac_pi_2();
    let theta = (-r[(2, 0)]).clamp(-T::one(), T::one()).asin();
    let margin: T = lit(GIMBAL_LOCK_MARGIN);
    if (theta - half_pi).abs() < margin {
        Vector3::new(T::zero(), theta, r[(1, 2)].atan2(r[(0, 2)]))
    } else if (theta + half_pi).abs() < margin {
        Vector3::new(T::zero(), theta, (-r[(1, 2)]).atan2(-r[(0, 2)]))
    } else {
        Vector3::new(
            r[(2, 1)].atan2(r[(2, 2)]),
            theta,
            r[(1, 0)].atan2(r[(0, 0)]),
        )
    }
}

/// The quaternion of ZYX Euler angles \[rad\]: `qz(yaw) (x) qy(pitch) (x) qx(roll)`.
pub fn from_euler_zyx<T: Real>(roll: T, pitch: T, yaw: T) -> UnitQuaternion<T> {
    let half: T = lit(0.5);
    let (sr, cr) = (roll * half).sin_cos();
    let (sp, cp) = (pitch * half).sin_cos();
    let (sy, cy) = (yaw * half).sin_cos();
    let q = Quaternion::new(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    );
    safe_normalize(&q).unwrap_or_else(UnitQuaternion::identity)
}

/// The angle of the rotation `q` \[rad\], in `[0, pi]` (sign of `q` ignored).
#[inline]
pub fn rotation_angle<T: Real>(q: &UnitQuaternion<T>) -> T {
    let two: T = lit(2.0);
    two * q.imag().norm().atan2(q.w.abs())
}

/// `Unit<Quaternion>` scaled by -1: the same attitude, the other point of the double cover.
#[inline]
pub fn antipode<T: Real>(q: &UnitQuaternion<T>) -> UnitQuaternion<T> {
    Unit::new_unchecked(-q.into_inner())
}
