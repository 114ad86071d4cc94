//! Tests of `hybrid_core::quat` against hand-computed and analytic values.
//!
//! Convention under test (ARCHITECTURE.md, *Conventions*): `q = [w, x, y, z]`, Hamilton product (1.15), unit
//! norm, `v_ned = R(q) v_body` with `R(q) = I + 2 eta S(eps) + 2 S(eps)^2` (1.25),
//! `A(q) = R(q)^T` (1.11), ZYX Euler angles with `R = Rz(yaw) Ry(pitch) Rx(roll)`.

#![allow(clippy::disallowed_methods)] // tests: normalize non-zero constants
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{assert_abs_diff_eq, assert_relative_eq};
use hybrid_core::Real;
use hybrid_core::nalgebra::{Matrix3, Quaternion, Unit, UnitQuaternion, Vector3};
use hybrid_core::quat::*;
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// Elementary rotation about x (body -> NED sense, active rotation of vectors).
fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Elementary rotation about y.
fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Elementary rotation about z.
fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `a - b` wrapped into `(-pi, pi]`.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = a - b;
    d.sin().atan2(d.cos())
}

/// The unit quaternion of a rotation by `angle` about the unit `axis`, built by hand.
fn axis_angle(axis: &Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (angle / 2.0).sin_cos();
    Unit::new_unchecked(Quaternion::new(c, axis.x * s, axis.y * s, axis.z * s))
}

/// Components `[w, x, y, z]` of a quaternion (named fields, not nalgebra's storage order).
fn wxyz<T: Real>(q: &Quaternion<T>) -> [T; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Asserts `got` equals `expected` component by component (w, x, y, z) within `eps`.
///
/// Sign-sensitive on purpose: nalgebra's `approx` impls for `Quaternion` and its `==` for
/// `UnitQuaternion` accept `-expected` too (double cover), which would hide sign errors.
#[track_caller]
fn assert_quat_near(got: Quaternion<f64>, expected: Quaternion<f64>, eps: f64) {
    let (g, e) = (wxyz(&got), wxyz(&expected));
    for c in 0..4 {
        assert!(
            (g[c] - e[c]).abs() <= eps,
            "component {c}: got {g:?}, expected {e:?} (eps {eps})"
        );
    }
}

/// SplitMix64: a tiny deterministic generator for long random walks.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

// ---------------------------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------------------------

prop_compose! {
    /// Any quaternion with components in [-10, 10].
    fn any_quat()(w in -10.0f64..10.0, x in -10.0f64..10.0, y in -10.0f64..10.0,
                  z in -10.0f64..10.0) -> Quaternion<f64> {
        Quaternion::new(w, x, y, z)
    }
}

prop_compose! {
    /// A unit quaternion, normalized from a 4-vector of norm at least 0.1.
    fn unit_quat()(q in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
                     .prop_map(|(w, x, y, z)| Quaternion::new(w, x, y, z))
                     .prop_filter("norm too small", |q| q.norm() > 0.1))
                   -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(q)
    }
}

prop_compose! {
    /// A vector with components in [-10, 10].
    fn vec3()(x in -10.0f64..10.0, y in -10.0f64..10.0, z in -10.0f64..10.0) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }
}

prop_compose! {
    /// A unit vector, normalized from a 3-vector of norm at least 0.1.
    fn unit_vec()(v in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
                    .prop_map(|(x, y, z)| Vector3::new(x, y, z))
                    .prop_filter("norm too small", |v| v.norm() > 0.1)) -> Vector3<f64> {
        v.normalize()
    }
}

// ---------------------------------------------------------------------------------------------
// 1. Hamilton product (1.15)
// ---------------------------------------------------------------------------------------------

#[test]
fn constructor_order_is_w_x_y_z() {
    // GIVEN nalgebra's constructor Quaternion::new(w, x, y, z)
    let q = Quaternion::new(1.0, 2.0, 3.0, 4.0);
    // THEN the named fields are w = 1 (scalar), i, j, k = 2, 3, 4 (vector part)
    assert_eq!(wxyz(&q), [1.0, 2.0, 3.0, 4.0]);
    assert_eq!(q.scalar(), 1.0);
    assert_eq!(q.imag(), Vector3::new(2.0, 3.0, 4.0));
}

#[test]
fn hamilton_product_basis_units() {
    // GIVEN the basis units i, j, k
    let i = Quaternion::new(0.0, 1.0, 0.0, 0.0);
    let j = Quaternion::new(0.0, 0.0, 1.0, 0.0);
    let k = Quaternion::new(0.0, 0.0, 0.0, 1.0);
    let minus_one = Quaternion::new(-1.0, 0.0, 0.0, 0.0);
    // THEN Hamilton's rules hold: ij = k, jk = i, ki = j, ji = -k, i^2 = j^2 = k^2 = ijk = -1
    assert_eq!(i * j, k);
    assert_eq!(j * k, i);
    assert_eq!(k * i, j);
    assert_eq!(j * i, -k);
    assert_eq!(i * i, minus_one);
    assert_eq!(j * j, minus_one);
    assert_eq!(k * k, minus_one);
    assert_eq!(i * j * k, minus_one);
}

proptest! {
    #[test]
    fn hamilton_product_matches_component_formula(a in any_quat(), b in any_quat()) {
        // GIVEN a = (a0, a1, a2, a3), b = (b0, b1, b2, b3)
        let [a0, a1, a2, a3] = wxyz(&a);
        let [b0, b1, b2, b3] = wxyz(&b);
        // WHEN multiplied by nalgebra
        let p = a * b;
        // THEN the product equals the formula (1.15) written out by hand
        let expected = [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 + a2 * b0 + a3 * b1 - a1 * b3,
            a0 * b3 + a3 * b0 + a1 * b2 - a2 * b1,
        ];
        let got = wxyz(&p);
        for c in 0..4 {
            prop_assert!(
                (got[c] - expected[c]).abs() <= 1e-12 * (1.0 + a.norm() * b.norm()),
                "component {c}: nalgebra {} vs formula {}", got[c], expected[c]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. R(q) (1.25) and A(q) (1.11)
// ---------------------------------------------------------------------------------------------

#[test]
fn rotation_matrix_yaw_90_maps_body_x_to_east() {
    // GIVEN a yaw of +90 deg: q = (cos 45, 0, 0, sin 45)
    let h = (PI / 4.0).sin();
    let q = Quaternion::new(h, 0.0, 0.0, h);
    // WHEN body x (forward) is mapped to NED
    let v = rotation_matrix(&q) * Vector3::x();
    // THEN it points east (NED y)
    assert_abs_diff_eq!(v, Vector3::new(0.0, 1.0, 0.0), epsilon = 1e-15);
    // AND the full matrix is Rz(90 deg)
    let expected = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    assert_abs_diff_eq!(rotation_matrix(&q), expected, epsilon = 1e-15);
    // AND body z (down) stays down
    assert_abs_diff_eq!(
        body_z_in_ned(&Unit::new_unchecked(q)),
        Vector3::z(),
        epsilon = 1e-15
    );
}

#[test]
fn rotation_matrix_roll_90_maps_body_y_to_down() {
    // GIVEN a roll of +90 deg (right wing down): q = (cos 45, sin 45, 0, 0)
    let h = (PI / 4.0).sin();
    let q = Quaternion::new(h, h, 0.0, 0.0);
    // THEN body y (right) maps to NED z (down), body z (down) maps to NED -y (west)
    let r = rotation_matrix(&q);
    assert_abs_diff_eq!(r * Vector3::y(), Vector3::z(), epsilon = 1e-15);
    assert_abs_diff_eq!(r * Vector3::z(), -Vector3::y(), epsilon = 1e-15);
}

#[test]
fn rotation_matrix_of_identity_is_identity() {
    assert_eq!(
        rotation_matrix(&Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        Matrix3::identity()
    );
    assert_eq!(
        attitude_matrix(&Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        Matrix3::identity()
    );
}

proptest! {
    #[test]
    fn rotation_matrix_is_even_in_q(q in unit_quat()) {
        // GIVEN q and -q (the two points of the double cover)
        let q = q.into_inner();
        // THEN R(q) = R(-q) (exactly: only signs change in the formula)
        prop_assert_eq!(rotation_matrix(&q), rotation_matrix(&-q));
        prop_assert_eq!(attitude_matrix(&q), attitude_matrix(&-q));
    }

    #[test]
    fn rotation_matrix_matches_nalgebra(q in unit_quat(), v in vec3()) {
        // GIVEN a unit quaternion
        let r = rotation_matrix(q.quaternion());
        // THEN R(q) equals nalgebra's rotation matrix and its q v q* action
        let nal = q.to_rotation_matrix().into_inner();
        prop_assert!((r - nal).abs().max() < 1e-14, "R = {r}, nalgebra = {nal}");
        prop_assert!((r * v - q.transform_vector(&v)).norm() < 1e-13);
        // AND body_z_in_ned is R's third column
        prop_assert!((body_z_in_ned(&q) - r.column(2)).norm() < 1e-15);
    }

    #[test]
    fn rotation_matrix_is_orthonormal_with_det_one(q in unit_quat()) {
        let r = rotation_matrix(q.quaternion());
        prop_assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-14);
        prop_assert!((r * r.transpose() - Matrix3::identity()).abs().max() < 1e-14);
        prop_assert!((r.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn attitude_matrix_is_transpose_of_rotation_matrix(q in unit_quat(), v in vec3()) {
        // GIVEN a unit quaternion
        let q = q.into_inner();
        // THEN A(q) (1.11, written component-wise) = R(q)^T (1.25)
        let a = attitude_matrix(&q);
        let r = rotation_matrix(&q);
        prop_assert!((a - r.transpose()).abs().max() < 1e-14, "A = {a}, R^T = {}", r.transpose());
        // AND A maps NED back to body: A R v = v
        prop_assert!((a * (r * v) - v).norm() < 1e-13);
    }
}

// ---------------------------------------------------------------------------------------------
// 3. skew / vee (1.17), (2.37)
// ---------------------------------------------------------------------------------------------

#[test]
fn skew_hand_case() {
    // GIVEN a = (1, 2, 3)
    let s = skew(&Vector3::new(1.0, 2.0, 3.0));
    // THEN S(a) = [[0, -3, 2], [3, 0, -1], [-2, 1, 0]]
    let expected = Matrix3::new(0.0, -3.0, 2.0, 3.0, 0.0, -1.0, -2.0, 1.0, 0.0);
    assert_eq!(s, expected);
    assert_eq!(s.transpose(), -s);
}

#[test]
fn vee_reads_documented_entries_of_non_skew_matrix() {
    // GIVEN a matrix that is not skew, entries m(r,c) = 10 r + c (1-based)
    let m = Matrix3::new(11.0, 12.0, 13.0, 21.0, 22.0, 23.0, 31.0, 32.0, 33.0);
    // THEN vee reads [m(3,2), m(1,3), m(2,1)] (2.37), without averaging
    assert_eq!(vee(&m), Vector3::new(32.0, 13.0, 21.0));
}

proptest! {
    #[test]
    fn skew_is_cross_product(a in vec3(), b in vec3()) {
        let lhs = skew(&a) * b;
        let rhs = a.cross(&b);
        prop_assert!((lhs - rhs).norm() <= 1e-13 * (1.0 + a.norm() * b.norm()));
    }

    #[test]
    fn vee_inverts_skew(a in vec3()) {
        prop_assert_eq!(vee(&skew(&a)), a);
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Euler ZYX
// ---------------------------------------------------------------------------------------------

#[test]
fn roll_30_deg_alone_hand_case() {
    // GIVEN roll 30 deg, pitch 0, yaw 0
    let q = from_euler_zyx(30f64.to_radians(), 0.0, 0.0);
    // THEN q = (cos 15 deg, sin 15 deg, 0, 0)
    let h = 15f64.to_radians();
    let expected = [h.cos(), h.sin(), 0.0, 0.0];
    let got = wxyz(q.quaternion());
    for c in 0..4 {
        assert_abs_diff_eq!(got[c], expected[c], epsilon = 1e-15);
    }
}

#[test]
fn pitch_and_yaw_alone_hand_cases() {
    // GIVEN pitch 20 deg alone THEN q = (cos 10, 0, sin 10, 0)
    let q = from_euler_zyx(0.0, 20f64.to_radians(), 0.0);
    let h = 10f64.to_radians();
    let got = wxyz(q.quaternion());
    let expected = [h.cos(), 0.0, h.sin(), 0.0];
    for c in 0..4 {
        assert_abs_diff_eq!(got[c], expected[c], epsilon = 1e-15);
    }
    // GIVEN yaw -50 deg alone THEN q = (cos 25, 0, 0, -sin 25)
    let q = from_euler_zyx(0.0, 0.0, -50f64.to_radians());
    let h = 25f64.to_radians();
    let got = wxyz(q.quaternion());
    let expected = [h.cos(), 0.0, 0.0, -h.sin()];
    for c in 0..4 {
        assert_abs_diff_eq!(got[c], expected[c], epsilon = 1e-15);
    }
}

#[test]
fn euler_zyx_hand_case() {
    // GIVEN roll 10, pitch -20, yaw 150 deg
    let (r, p, y) = (
        10f64.to_radians(),
        (-20f64).to_radians(),
        150f64.to_radians(),
    );
    // WHEN converted to a quaternion and back
    let e = euler_zyx(&from_euler_zyx(r, p, y));
    // THEN the angles come back
    assert_abs_diff_eq!(e, Vector3::new(r, p, y), epsilon = 1e-14);
}

proptest! {
    #[test]
    fn from_euler_zyx_is_rz_ry_rx(roll in -PI..PI, pitch in -PI..PI, yaw in -PI..PI) {
        // GIVEN any three angles
        let q = from_euler_zyx(roll, pitch, yaw);
        // THEN R(q) = Rz(yaw) Ry(pitch) Rx(roll), built by hand
        let expected = rz(yaw) * ry(pitch) * rx(roll);
        let r = rotation_matrix(q.quaternion());
        prop_assert!((r - expected).abs().max() < 1e-14, "R = {r}, expected {expected}");
        // AND q is unit
        prop_assert!((q.norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn euler_zyx_round_trips_away_from_gimbal_lock(
        roll in -PI..PI,
        pitch in -89f64.to_radians()..89f64.to_radians(),
        yaw in -PI..PI,
    ) {
        // GIVEN |pitch| < 89 deg, roll and yaw in (-pi, pi)
        // WHEN converted to a quaternion and back
        let e = euler_zyx(&from_euler_zyx(roll, pitch, yaw));
        // THEN the angles come back (roll and yaw compared modulo 2 pi at the +-pi seam)
        prop_assert!(angle_diff(e.x, roll).abs() < 1e-10, "roll {} vs {roll}", e.x);
        prop_assert!((e.y - pitch).abs() < 1e-10, "pitch {} vs {pitch}", e.y);
        prop_assert!(angle_diff(e.z, yaw).abs() < 1e-10, "yaw {} vs {yaw}", e.z);
        // AND the documented ranges hold
        prop_assert!(e.x > -PI && e.x <= PI);
        prop_assert!(e.z > -PI && e.z <= PI);
        prop_assert!(e.y.abs() <= FRAC_PI_2);
    }

    #[test]
    fn euler_zyx_at_exact_gimbal_lock(
        roll in -PI..PI,
        yaw in -PI..PI,
        up in proptest::bool::ANY,
    ) {
        // GIVEN pitch exactly +-90 deg and any roll and yaw
        let pitch = if up { FRAC_PI_2 } else { -FRAC_PI_2 };
        let q = from_euler_zyx(roll, pitch, yaw);
        // WHEN converted to Euler angles
        let e = euler_zyx(&q);
        // THEN roll is exactly 0 and pitch is +-90 deg. (asin near +-1 turns the 1e-16
        // rounding of R(3,1) into ~sqrt(2e-16) = 1.5e-8 rad of pitch, hence 1e-7.)
        prop_assert_eq!(e.x, 0.0);
        prop_assert!((e.y - pitch).abs() < 1e-7, "pitch {} vs {pitch}", e.y);
        // AND yaw carries the combined angle: yaw - roll at +90, yaw + roll at -90
        let combined = if up { yaw - roll } else { yaw + roll };
        prop_assert!(angle_diff(e.z, combined).abs() < 1e-7, "yaw {} vs {combined}", e.z);
        // AND from_euler_zyx of the result is the same rotation (to the same 1e-7)
        let back = rotation_matrix(from_euler_zyx(e.x, e.y, e.z).quaternion());
        let input = rotation_matrix(q.quaternion());
        prop_assert!((back - input).abs().max() < 1e-7, "back {back}, input {input}");
    }

    #[test]
    fn euler_zyx_near_gimbal_lock(
        roll in -PI..PI,
        yaw in -PI..PI,
        offset in 0.0f64..1e-4,
        up in proptest::bool::ANY,
    ) {
        // GIVEN pitch within 1e-4 rad of +-90 deg (inside the 1e-3 lock margin)
        let pitch = if up { FRAC_PI_2 - offset } else { -FRAC_PI_2 + offset };
        let q = from_euler_zyx(roll, pitch, yaw);
        // WHEN converted to Euler angles
        let e = euler_zyx(&q);
        // THEN roll is exactly 0 and pitch is recovered
        prop_assert_eq!(e.x, 0.0);
        prop_assert!((e.y - pitch).abs() < 1e-7, "pitch {} vs {pitch}", e.y);
        // AND from_euler_zyx of the result gives the input rotation matrix, up to the
        // unavoidable O(offset) residual: a (roll 0) ZYX triple only spans a 2-parameter
        // family, so the input's roll can be absorbed into yaw only at pitch = +-90 exactly.
        // The residual is at most 2 offset per entry (the third row differs by
        // cos(pitch) (sin roll, cos roll - 1)), plus the 1e-7 of the exact case.
        let back = rotation_matrix(from_euler_zyx(e.x, e.y, e.z).quaternion());
        let input = rotation_matrix(q.quaternion());
        let bound = 2.0 * offset + 1e-7;
        prop_assert!((back - input).abs().max() <= bound, "back {back}, input {input}");
    }
}

#[test]
fn euler_zyx_just_outside_lock_margin_keeps_roll() {
    // GIVEN pitch 2e-3 rad short of +90 deg (outside the 1e-3 margin) and roll 0.3 rad
    let (roll, pitch, yaw) = (0.3, FRAC_PI_2 - 2e-3, -0.7);
    // WHEN converted to a quaternion and back
    let e = euler_zyx(&from_euler_zyx(roll, pitch, yaw));
    // THEN roll is not zeroed: all three angles come back (to ~1e-16/cos(pitch))
    assert_abs_diff_eq!(e, Vector3::new(roll, pitch, yaw), epsilon = 1e-10);
}

// ---------------------------------------------------------------------------------------------
// 5. Exponential map
// ---------------------------------------------------------------------------------------------

/// Integrates a constant body rate `w n` for `steps` steps of `dt` from `q0` and compares with
/// the closed form `q0 (x) (cos(w t / 2), n sin(w t / 2))`, `t = steps dt`.
fn exp_map_constant_rate_error(
    q0: &UnitQuaternion<f64>,
    n: &Vector3<f64>,
    w: f64,
    dt: f64,
    steps: usize,
) -> f64 {
    let omega = n * w;
    let mut q = *q0;
    for _ in 0..steps {
        q = exp_map_step(&q, &omega, dt);
    }
    let t = steps as f64 * dt;
    let expected = q0.quaternion() * axis_angle(n, w * t).into_inner();
    (q.into_inner() - expected).norm()
}

#[test]
fn exp_map_constant_rate_matches_closed_form() {
    // GIVEN a tilted start and a constant rate of 2.5 rad/s about n = (1, 2, -2)/3
    let q0 = from_euler_zyx(0.4, -0.2, 1.1);
    let n = Vector3::new(1.0, 2.0, -2.0) / 3.0;
    // WHEN integrated for 1 s in 1000 steps of 1 ms
    let err = exp_map_constant_rate_error(&q0, &n, 2.5, 1e-3, 1000);
    // THEN the result is q0 (x) (cos(w t / 2), n sin(w t / 2)) to 1e-12
    assert!(err < 1e-12, "error {err}");
}

#[test]
fn exp_map_single_step_hand_case() {
    // GIVEN identity and omega = pi rad/s about body z for 0.5 s
    let q = exp_map_step(
        &UnitQuaternion::identity(),
        &Vector3::new(0.0, 0.0, PI),
        0.5,
    );
    // THEN q = (cos 45 deg, 0, 0, sin 45 deg): a 90 deg yaw, right-handed about z
    let h = (PI / 4.0).sin();
    let got = wxyz(q.quaternion());
    let expected = [h, 0.0, 0.0, h];
    for c in 0..4 {
        assert_abs_diff_eq!(got[c], expected[c], epsilon = 1e-15);
    }
}

#[test]
fn exp_map_rate_is_in_body_frame() {
    // GIVEN a yaw of 90 deg and a body rate about body x (forward, now pointing east)
    let q0 = from_euler_zyx(0.0, 0.0, FRAC_PI_2);
    let q = exp_map_step(&q0, &Vector3::new(1.0, 0.0, 0.0), 0.3);
    // THEN the result is q0 (x) qx(0.3) (right multiplication), i.e. a roll about body x
    let expected = q0 * axis_angle(&Vector3::x(), 0.3);
    assert_quat_near(q.into_inner(), expected.into_inner(), 1e-15);
    // AND not qx(0.3) (x) q0, which would be a rotation about NED north
    let wrong = axis_angle(&Vector3::x(), 0.3) * q0;
    assert!((q.into_inner() - wrong.into_inner()).norm() > 0.1);
}

#[test]
fn exp_map_small_angle_series_branch_is_continuous() {
    // GIVEN half-angles just below and just above the 1e-4 rad series switch
    let q0 = from_euler_zyx(-0.3, 0.2, 0.1);
    let n = Vector3::new(0.0, 0.6, 0.8);
    for half_angle in [0.999_999e-4, 1e-4, 1.000_001e-4, 3e-5, 1e-6] {
        let dt = 0.01;
        let w = 2.0 * half_angle / dt;
        // WHEN one step is taken
        let q = exp_map_step(&q0, &(n * w), dt);
        // THEN it equals the closed form (sin(x)/x series error x^4/120 ~ 1e-18)
        let expected = q0 * axis_angle(&n, w * dt);
        assert_quat_near(q.into_inner(), expected.into_inner(), 1e-15);
    }
}

proptest! {
    #[test]
    fn exp_map_constant_rate_matches_closed_form_random(
        q0 in unit_quat(),
        n in unit_vec(),
        w in -20.0f64..20.0,
        dt in 1e-5f64..1e-2,
        steps in 1usize..200,
    ) {
        // GIVEN a random start, axis, rate, step and step count
        let err = exp_map_constant_rate_error(&q0, &n, w, dt, steps);
        // THEN the product of steps is the closed form to 1e-12
        prop_assert!(err < 1e-12, "error {err}");
    }
}

#[test]
fn exp_map_norm_stays_one_over_many_random_steps() {
    // GIVEN 10^5 steps with random rates up to 50 rad/s per axis and dt up to 10 ms
    let mut rng = SplitMix64(0x5EED_0001);
    let mut q = from_euler_zyx(0.1, 0.2, 0.3);
    for step in 0..100_000 {
        let omega = Vector3::new(
            rng.uniform(-50.0, 50.0),
            rng.uniform(-50.0, 50.0),
            rng.uniform(-50.0, 50.0),
        );
        let dt = rng.uniform(0.0, 0.01);
        q = exp_map_step(&q, &omega, dt);
        // THEN the norm stays 1 within 1e-12 after every step
        assert!(
            (q.norm() - 1.0).abs() < 1e-12,
            "step {step}: norm {}",
            q.norm()
        );
    }
}

#[test]
fn exp_map_tiny_and_zero_rates() {
    let q0 = from_euler_zyx(0.5f64, -0.4, 2.0);
    let n = Vector3::new(2.0, -1.0, 2.0) / 3.0;
    // GIVEN a tiny rate of 1e-9 rad/s
    let q = exp_map_step(&q0, &(n * 1e-9), 1e-3);
    // THEN the result is finite, unit and the closed form
    assert!(q.coords.iter().all(|c| c.is_finite()));
    assert!((q.norm() - 1.0).abs() < 1e-15);
    let expected = q0 * axis_angle(&n, 1e-12);
    assert_quat_near(q.into_inner(), expected.into_inner(), 1e-15);
    // GIVEN a zero rate (and a zero step)
    for (omega, dt) in [(Vector3::zeros(), 1e-3), (n, 0.0), (Vector3::zeros(), 0.0)] {
        let q = exp_map_step(&q0, &omega, dt);
        // THEN q is unchanged (to the rounding of the renormalization)
        assert!(q.coords.iter().all(|c| c.is_finite()));
        assert_quat_near(q.into_inner(), q0.into_inner(), 1e-15);
    }
}

#[test]
fn exp_map_non_finite_rate_returns_q_unchanged() {
    let q0 = from_euler_zyx(0.5f64, -0.4, 2.0);
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    // GIVEN a NaN or infinite rate component, or a NaN step
    let cases = [
        (Vector3::new(nan, 0.0, 0.0), 1e-3),
        (Vector3::new(0.1, nan, 0.2), 1e-3),
        (Vector3::new(nan, nan, nan), 1e-3),
        (Vector3::new(0.0, 0.0, inf), 1e-3),
        (Vector3::new(-inf, 1.0, 0.0), 1e-3),
        (Vector3::new(1.0, 2.0, 3.0), nan),
    ];
    for (omega, dt) in cases {
        // WHEN a step is taken
        let q = exp_map_step(&q0, &omega, dt);
        // THEN q comes back bit-for-bit
        assert_eq!(q.into_inner(), q0.into_inner(), "omega {omega:?}, dt {dt}");
    }
}

#[test]
fn exp_map_f32_constant_rate() {
    // GIVEN f32, a constant rate of 1.5 rad/s about n = (0, 0.6, 0.8) from a tilted start,
    // integrated for 1 s in 1000 steps of 1 ms
    let q0 = from_euler_zyx(0.4f32, -0.2, 1.1);
    let n = Vector3::new(0.0f32, 0.6, 0.8);
    let w = 1.5f32;
    let mut q = q0;
    for _ in 0..1000 {
        q = exp_map_step(&q, &(n * w), 1e-3);
    }
    // THEN it matches the f64 closed form to 2e-5 (tolerance: f32 rounding of about
    // 1.2e-7 per component per step, accumulated as a random walk over 1000 steps gives a
    // few 1e-6; 2e-5 leaves margin while a wrong axis or angle would be off by > 1e-3)
    let q0_64: UnitQuaternion<f64> = q0.cast();
    let n_64: Vector3<f64> = n.cast();
    let expected = q0_64.quaternion() * axis_angle(&n_64.normalize(), 1.5).into_inner();
    let got: Quaternion<f64> = q.into_inner().cast();
    let err = (got - expected).norm();
    assert!(err < 2e-5, "f32 error {err}");
    // AND the norm is 1 to f32 precision
    assert!((q.norm() - 1.0).abs() < 1e-6);
}

// ---------------------------------------------------------------------------------------------
// 6. canonical / canonical_sign (PX4 `canonical()`)
// ---------------------------------------------------------------------------------------------

#[test]
fn canonical_negative_w_flips() {
    // GIVEN w = -0.5
    let q = Quaternion::new(-0.5, 0.5, -0.5, 0.5);
    // THEN the sign is -1 and canonical flips all components
    assert_eq!(canonical_sign(&q), -1.0);
    assert_eq!(wxyz(&canonical(&q)), [0.5, -0.5, 0.5, -0.5]);
}

#[test]
fn canonical_positive_w_keeps() {
    let q = Quaternion::new(0.5, -0.5, -0.5, -0.5);
    assert_eq!(canonical_sign(&q), 1.0);
    assert_eq!(canonical(&q), q);
}

#[test]
fn canonical_tiny_w_uses_x() {
    // GIVEN |w| = 1e-8 below the threshold and x = -0.6
    let q = Quaternion::new(1e-8, -0.6, 0.8, 0.0);
    // THEN the sign comes from x: -1, although w > 0
    assert_eq!(canonical_sign(&q), -1.0);
    assert_eq!(wxyz(&canonical(&q)), [-1e-8, 0.6, -0.8, -0.0]);
}

#[test]
fn canonical_falls_through_to_y_and_z() {
    // GIVEN w, x tiny, y = -1 THEN sign -1
    assert_eq!(canonical_sign(&Quaternion::new(0.0, 1e-9, -1.0, 0.0)), -1.0);
    // GIVEN w, x, y tiny or zero, z = -1 THEN sign -1
    assert_eq!(canonical_sign(&Quaternion::new(0.0, 0.0, -0.0, -1.0)), -1.0);
    // GIVEN w = 0, x positive, later components negative THEN sign +1 (first one decides)
    assert_eq!(canonical_sign(&Quaternion::new(0.0, 0.1, -0.9, -0.4)), 1.0);
}

#[test]
fn canonical_all_tiny_returns_plus_one_and_q_unchanged() {
    // GIVEN every component at or below the threshold
    let q = Quaternion::new(-1e-8, -1e-7, -CANONICAL_EPSILON, -0.0);
    // THEN the sign is +1 and q is returned unchanged (as PX4 does)
    assert_eq!(canonical_sign(&q), 1.0);
    assert_eq!(canonical(&q), q);
    assert_eq!(canonical_sign(&Quaternion::new(0.0, 0.0, 0.0, 0.0)), 1.0);
}

#[test]
fn canonical_threshold_is_strict() {
    assert_eq!(CANONICAL_EPSILON, 1.1920929e-7);
    // GIVEN |w| exactly at the threshold THEN w is skipped (strict >) and x decides
    let q = Quaternion::new(-CANONICAL_EPSILON, 0.5, 0.0, 0.0);
    assert_eq!(canonical_sign(&q), 1.0);
    // GIVEN |w| just above the threshold THEN w decides
    let q = Quaternion::new(-1.2e-7, 0.5, 0.0, 0.0);
    assert_eq!(canonical_sign(&q), -1.0);
}

#[test]
fn canonical_threshold_f32_is_flt_epsilon() {
    // GIVEN f32: the threshold is FLT_EPSILON
    let at = Quaternion::new(-f32::EPSILON, 0.5, 0.0, 0.0);
    assert_eq!(canonical_sign(&at), 1.0);
    let above = Quaternion::new(-2.0 * f32::EPSILON, 0.5, 0.0, 0.0);
    assert_eq!(canonical_sign(&above), -1.0);
    let tiny = Quaternion::new(1e-8f32, -0.6, 0.8, 0.0);
    assert_eq!(canonical_sign(&tiny), -1.0);
}

proptest! {
    #[test]
    fn canonical_keeps_the_rotation(q in unit_quat()) {
        // GIVEN any unit q THEN canonical(q) = +-q, same R, and w >= 0 when |w| is large enough
        let q = q.into_inner();
        let c = canonical(&q);
        let s = canonical_sign(&q);
        prop_assert!(s == 1.0 || s == -1.0);
        prop_assert_eq!(c, q * s);
        prop_assert!((rotation_matrix(&c) - rotation_matrix(&q)).abs().max() < 1e-15);
        if q.w.abs() > CANONICAL_EPSILON {
            prop_assert!(c.w > 0.0);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 7. shortest_arc (PX4 `Quaternion(src, dst)`)
// ---------------------------------------------------------------------------------------------

proptest! {
    #[test]
    fn shortest_arc_rotates_src_onto_dst(src in unit_vec(), dst in unit_vec()) {
        // GIVEN two unit vectors that are not nearly opposite
        prop_assume!(src.dot(&dst) > -0.999);
        // WHEN the shortest arc is computed
        let q = shortest_arc(&src, &dst);
        // THEN it is unit and maps src onto dst
        prop_assert!((q.norm() - 1.0).abs() < 1e-14);
        prop_assert!((q.transform_vector(&src) - dst).norm() < 1e-9,
            "q src = {}, dst = {dst}", q.transform_vector(&src));
        // AND its angle is the angle between them (the shortest arc)
        let angle = src.dot(&dst).clamp(-1.0, 1.0).acos();
        prop_assert!((rotation_angle(&q) - angle).abs() < 1e-6);
        // AND its axis is normal to both
        prop_assert!(q.imag().dot(&src).abs() < 1e-12);
        prop_assert!(q.imag().dot(&dst).abs() < 1e-12);
    }

    #[test]
    fn shortest_arc_ignores_vector_lengths(
        src in unit_vec(), dst in unit_vec(), a in 0.1f64..10.0, b in 0.1f64..10.0,
    ) {
        prop_assume!(src.dot(&dst) > -0.999);
        // GIVEN scaled vectors THEN the same rotation as for the unit ones
        let q = shortest_arc(&(src * a), &(dst * b));
        let u = shortest_arc(&src, &dst);
        prop_assert!((q.into_inner() - u.into_inner()).norm() < 1e-9);
    }
}

#[test]
fn shortest_arc_identical_vectors_give_identity() {
    for v in [
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(1.0, -2.0, 3.0),
        Vector3::new(-0.3, 0.0, 0.0),
    ] {
        let q = shortest_arc(&v, &v);
        assert_eq!(wxyz(q.quaternion()), [1.0, 0.0, 0.0, 0.0], "v = {v}");
        // Parallel, different lengths
        let q = shortest_arc(&v, &(v * 2.5));
        assert_quat_near(q.into_inner(), Quaternion::identity(), 1e-15);
    }
}

#[test]
fn shortest_arc_hand_case_90_deg() {
    // GIVEN body x onto body y THEN a +90 deg yaw (cos 45, 0, 0, sin 45)
    let q = shortest_arc(&Vector3::x(), &Vector3::y());
    let h = (PI / 4.0).sin();
    assert_quat_near(q.into_inner(), Quaternion::new(h, 0.0, 0.0, h), 1e-15);
}

/// Asserts `shortest_arc(src, dst)` takes the 180 deg branch with the expected quaternion
/// (given unnormalized) and maps `src` onto `dst`.
fn check_opposite(src: Vector3<f64>, dst: Vector3<f64>, expected: Quaternion<f64>) {
    let q = shortest_arc(&src, &dst);
    let expected = expected.normalize();
    assert_quat_near(q.into_inner(), expected, 1e-15);
    assert_eq!(q.w, 0.0, "a 180 deg rotation has w = 0");
    assert_abs_diff_eq!(
        q.transform_vector(&src.normalize()),
        dst.normalize(),
        epsilon = 1e-15
    );
}

#[test]
fn shortest_arc_exactly_opposite_px4_axis_rule() {
    // The rule (PX4 Quaternion(src, dst)): axis = src x e, e the basis axis of the smallest
    // |src| component, chosen by PX4's comparison tree: `if |x| < |y| { if |x| < |z| { e_x }
    // else { e_z } } else if |y| < |z| { e_y } else { e_z }`. Ties therefore go to the later
    // axis: x/y -> y, x/z -> z, y/z -> z.

    // GIVEN src = z, dst = -z: |x| = |y| = 0 tie -> e_y; axis = z x y = (-1, 0, 0).
    // (Not e_x: z x e_x = (0, 1, 0) would be the choice if the x/y tie went to x.)
    // THEN q = (0, -1, 0, 0): 180 deg about -x
    check_opposite(
        Vector3::z(),
        -Vector3::z(),
        Quaternion::new(0.0, -1.0, 0.0, 0.0),
    );

    // GIVEN src = x, dst = -x: |y| = |z| = 0 tie -> e_z; axis = x x z = (0, -1, 0)
    check_opposite(
        Vector3::x(),
        -Vector3::x(),
        Quaternion::new(0.0, 0.0, -1.0, 0.0),
    );

    // GIVEN src = y, dst = -y: |x| = |z| = 0 tie -> e_z; axis = y x z = (1, 0, 0)
    check_opposite(
        Vector3::y(),
        -Vector3::y(),
        Quaternion::new(0.0, 1.0, 0.0, 0.0),
    );

    // GIVEN src = -z, dst = z: e_y; axis = (-z) x y = (1, 0, 0)
    check_opposite(
        -Vector3::z(),
        Vector3::z(),
        Quaternion::new(0.0, 1.0, 0.0, 0.0),
    );

    // GIVEN src = (3, -1, 2), dst = -src: smallest |component| is y -> e_y;
    // axis = src x e_y = (-sz, 0, sx) = (-2, 0, 3)
    let src = Vector3::new(3.0, -1.0, 2.0);
    check_opposite(src, -src, Quaternion::new(0.0, -2.0, 0.0, 3.0));

    // GIVEN src = (0.5, 2, -4), dst = -2 src (lengths differ): smallest is x -> e_x;
    // axis = src x e_x = (0, sz, -sy) = (0, -4, -2)
    let src = Vector3::new(0.5, 2.0, -4.0);
    check_opposite(src, src * -2.0, Quaternion::new(0.0, 0.0, -4.0, -2.0));

    // GIVEN src = (2, 3, -1), dst = -src: smallest is z -> e_z;
    // axis = src x e_z = (sy, -sx, 0) = (3, -2, 0)
    let src = Vector3::new(2.0, 3.0, -1.0);
    check_opposite(src, -src, Quaternion::new(0.0, 3.0, -2.0, 0.0));
}

#[test]
fn shortest_arc_nearly_opposite_uses_180_branch() {
    // GIVEN dst within |src x dst| < 1e-5 of -src
    let src = Vector3::z();
    let dst = Vector3::new(1e-7, 0.0, -1.0).normalize();
    let q = shortest_arc(&src, &dst);
    // THEN the 180 deg branch is taken (same result as exactly opposite)
    assert_eq!(wxyz(q.quaternion()), [0.0, -1.0, 0.0, 0.0]);
    // AND src lands within 1e-5 of dst
    assert!((q.transform_vector(&src) - dst).norm() < 1e-5);
}

#[test]
fn shortest_arc_zero_vectors_give_identity() {
    let v = Vector3::new(1.0, 2.0, 3.0);
    for (a, b) in [
        (Vector3::zeros(), v),
        (v, Vector3::zeros()),
        (Vector3::zeros(), Vector3::zeros()),
    ] {
        let q = shortest_arc(&a, &b);
        assert_eq!(q.into_inner(), Quaternion::identity());
    }
}

// ---------------------------------------------------------------------------------------------
// 8. safe_normalize, error quaternion, rate error, rotation angle
// ---------------------------------------------------------------------------------------------

#[test]
fn safe_normalize_rejects_degenerate_quaternions() {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    // GIVEN zero, NaN, infinite or (near-)zero quaternions THEN None
    for q in [
        Quaternion::new(0.0, 0.0, 0.0, 0.0),
        Quaternion::new(nan, 0.0, 0.0, 0.0),
        Quaternion::new(1.0, 0.0, nan, 0.0),
        Quaternion::new(inf, 0.0, 0.0, 0.0),
        Quaternion::new(1.0, 0.0, 0.0, -inf),
        Quaternion::new(inf, inf, inf, inf),
        Quaternion::new(1e200, 1e200, 0.0, 0.0), // norm^2 overflows to inf
        Quaternion::new(1e-7, 0.0, 0.0, 0.0),    // norm^2 = 1e-14 < 1e-12
    ] {
        assert!(safe_normalize(&q).is_none(), "{q:?} should be rejected");
    }
    assert!(safe_normalize(&Quaternion::new(0.0f32, 0.0, 0.0, 0.0)).is_none());
    assert!(safe_normalize(&Quaternion::new(f32::NAN, 1.0, 0.0, 0.0)).is_none());
}

#[test]
fn safe_normalize_hand_cases() {
    // GIVEN (2, 0, 0, 0) THEN the identity
    let q = safe_normalize(&Quaternion::new(2.0, 0.0, 0.0, 0.0)).unwrap();
    assert_eq!(q.into_inner(), Quaternion::identity());
    // GIVEN (1, 1, 1, 1) THEN (0.5, 0.5, 0.5, 0.5)
    let q = safe_normalize(&Quaternion::new(1.0, 1.0, 1.0, 1.0)).unwrap();
    assert_eq!(wxyz(q.quaternion()), [0.5, 0.5, 0.5, 0.5]);
    // GIVEN (0, -3, 0, 4) THEN (0, -0.6, 0, 0.8)
    let q = safe_normalize(&Quaternion::new(0.0, -3.0, 0.0, 4.0)).unwrap();
    assert_quat_near(q.into_inner(), Quaternion::new(0.0, -0.6, 0.0, 0.8), 1e-16);
    // GIVEN a small but accepted norm (norm^2 = 1e-10) THEN normalized, sign kept
    let q = safe_normalize(&Quaternion::new(0.0, 0.0, -1e-5, 0.0)).unwrap();
    assert_quat_near(q.into_inner(), Quaternion::new(0.0, 0.0, -1.0, 0.0), 1e-15);
}

#[test]
fn renormalize_fixes_drifted_unit_quaternion() {
    // GIVEN a "unit" quaternion that drifted to norm 1.01
    let drifted = Unit::new_unchecked(Quaternion::new(0.0, 0.0, 1.01, 0.0));
    // THEN renormalize returns the unit one
    let q = renormalize(&drifted).unwrap();
    assert_quat_near(q.into_inner(), Quaternion::new(0.0, 0.0, 1.0, 0.0), 1e-15);
    // AND a NaN one is rejected
    let bad = Unit::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    assert!(renormalize(&bad).is_none());
}

#[test]
fn error_quaternion_hand_case() {
    // GIVEN q_d = yaw 30 deg and q = yaw 100 deg
    let q_d = from_euler_zyx(0.0, 0.0, 30f64.to_radians());
    let q = from_euler_zyx(0.0, 0.0, 100f64.to_radians());
    // THEN q_e = q_d^-1 q = yaw +70 deg (body is 70 deg right of the setpoint):
    // (cos 35, 0, 0, +sin 35), not PX4's q^-1 q_d which has eps negated
    let q_e = error_quaternion(&q_d, &q);
    let h = 35f64.to_radians();
    assert_quat_near(
        q_e.into_inner(),
        Quaternion::new(h.cos(), 0.0, 0.0, h.sin()),
        1e-15,
    );
}

proptest! {
    #[test]
    fn error_quaternion_is_qd_inverse_times_q(q_d in unit_quat(), q in unit_quat()) {
        let q_e = error_quaternion(&q_d, &q);
        // THEN q_e = conj(q_d) (x) q (hand: the inverse of a unit quaternion is its conjugate)
        let [d0, d1, d2, d3] = wxyz(q_d.quaternion());
        let expected = Quaternion::new(d0, -d1, -d2, -d3) * q.into_inner();
        prop_assert!((q_e.into_inner() - expected).norm() < 1e-14);
        // AND q_d (x) q_e = q
        prop_assert!(((q_d * q_e).into_inner() - q.into_inner()).norm() < 1e-14);
        // AND R(q_e) = R(q_d)^T R(q)
        let r = rotation_matrix(q_d.quaternion()).transpose() * rotation_matrix(q.quaternion());
        prop_assert!((rotation_matrix(q_e.quaternion()) - r).abs().max() < 1e-14);
    }

    #[test]
    fn error_quaternion_of_equal_attitudes_is_identity(q in unit_quat()) {
        let q_e = error_quaternion(&q, &q);
        prop_assert!((q_e.w - 1.0).abs() < 1e-15, "w = {}", q_e.w);
        prop_assert!(q_e.imag().norm() < 1e-15, "eps = {}", q_e.imag());
    }

    #[test]
    fn rate_error_matches_rotation_matrix(q_e in unit_quat(), omega in vec3(), omega_d in vec3()) {
        // THEN omega_e = omega - R(q_e)^T omega_d (2.28)
        let expected = omega - rotation_matrix(q_e.quaternion()).transpose() * omega_d;
        let got = rate_error(&q_e, &omega, &omega_d);
        prop_assert!((got - expected).norm() < 1e-13, "got {got}, expected {expected}");
    }
}

#[test]
fn rate_error_hand_case() {
    // GIVEN q_e = yaw +90 deg and a desired rate of 1 rad/s about the desired frame's x
    let q_e = from_euler_zyx(0.0, 0.0, FRAC_PI_2);
    let omega_d = Vector3::new(1.0, 0.0, 0.0);
    // WHEN the body is not rotating
    let e = rate_error(&q_e, &Vector3::zeros(), &omega_d);
    // THEN R(q_e)^T x = (0, -1, 0): desired x is the body's -y, so omega_e = (0, 1, 0)
    assert_abs_diff_eq!(e, Vector3::new(0.0, 1.0, 0.0), epsilon = 1e-15);
    // AND with q_e = identity the error is the plain difference
    let e = rate_error(
        &UnitQuaternion::identity(),
        &Vector3::new(1.0, 2.0, 3.0),
        &Vector3::new(0.5, -1.0, 1.0),
    );
    assert_eq!(e, Vector3::new(0.5, 3.0, 2.0));
}

#[test]
fn rotation_angle_170_deg_for_q_and_minus_q() {
    // GIVEN a 170 deg rotation about n = (2, -1, 2)/3, and its antipode
    let n = Vector3::new(2.0, -1.0, 2.0) / 3.0;
    let q = axis_angle(&n, 170f64.to_radians());
    let minus_q = antipode(&q);
    assert_eq!(minus_q.into_inner(), -q.into_inner());
    // THEN both report 170 deg (not 190 deg or -170 deg)
    assert_relative_eq!(rotation_angle(&q), 170f64.to_radians(), epsilon = 1e-14);
    assert_relative_eq!(
        rotation_angle(&minus_q),
        170f64.to_radians(),
        epsilon = 1e-14
    );
    // AND the same rotation matrix
    assert_eq!(
        rotation_matrix(q.quaternion()),
        rotation_matrix(minus_q.quaternion())
    );
}

#[test]
fn rotation_angle_edge_cases() {
    // identity -> 0, 180 deg -> pi, 90 deg -> pi/2, for both signs
    assert_eq!(rotation_angle(&UnitQuaternion::<f64>::identity()), 0.0);
    assert_eq!(
        rotation_angle(&antipode(&UnitQuaternion::<f64>::identity())),
        0.0
    );
    let half_turn = Unit::new_unchecked(Quaternion::new(0.0, 0.0, 1.0, 0.0));
    assert_relative_eq!(rotation_angle(&half_turn), PI, epsilon = 1e-15);
    assert_relative_eq!(rotation_angle(&antipode(&half_turn)), PI, epsilon = 1e-15);
    let quarter = axis_angle(&Vector3::x(), FRAC_PI_2);
    assert_relative_eq!(rotation_angle(&quarter), FRAC_PI_2, epsilon = 1e-15);
    assert_relative_eq!(
        rotation_angle(&antipode(&quarter)),
        FRAC_PI_2,
        epsilon = 1e-15
    );
}

proptest! {
    #[test]
    fn rotation_angle_matches_axis_angle(n in unit_vec(), angle in 0.0f64..PI, flip in proptest::bool::ANY) {
        // GIVEN a rotation by `angle` in [0, pi) about n, either sign of q
        let q = axis_angle(&n, angle);
        let q = if flip { antipode(&q) } else { q };
        // THEN rotation_angle recovers it
        prop_assert!((rotation_angle(&q) - angle).abs() < 1e-13);
    }
}
