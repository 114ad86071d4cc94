/* hybrid_px4_matrix.hpp: the few matrix types the PX4 drop-ins and their tests use, for
 * builds without PX4's matrix library (our own code, not PX4's).
 *
 * AttitudeControl.hpp and lib/rate_control/rate_control.hpp include PX4's <matrix/math.hpp>
 * when a PX4 checkout is on the include path and this header otherwise. It defines, in
 * `namespace matrix`, only what the drop-ins and the tests need, with the semantics PX4's
 * matrix library documents:
 *
 * - `operator==` is approximate, as PX4's `isEqual`: per component `|a - b| <= 1e-4`, or both
 *   NaN, or both infinite with the same sign. gtest's EXPECT_EQ on these types is therefore
 *   a tolerance check, exactly as in PX4's own tests.
 * - `Quatf` is `[w, x, y, z]`, Hamilton product, default identity; `canonical()` makes the
 *   first component with `|.| > FLT_EPSILON` positive; `normalize()` divides by the norm
 *   (no zero check, like PX4's); `inversed()` divides the conjugate by the squared norm.
 * - `AxisAnglef(v)` is the rotation vector `v` (angle `|v|` [rad] about `v / |v|`), and
 *   `Quatf(AxisAnglef)` is `(cos(a/2), sin(a/2) axis)`, the identity below `a < 1e-10`.
 * - `Vector3<T>` is a template so that `Vector3<bool>` (RateControl::setSaturationStatus)
 *   exists; `Vector3f` is `Vector3<float>`. `Vector2f(const Vector3f &)` is explicit and keeps
 *   elements 0 and 1.
 * - `operator<<` prints every type, so gtest shows values on a failure.
 *
 * C++11 or later; header-only. */

#ifndef HYBRID_PX4_MATRIX_HPP
#define HYBRID_PX4_MATRIX_HPP

#include <cfloat>
#include <cmath>
#include <cstddef>
#include <ostream>

namespace matrix {

namespace detail {
/// PX4's per-component equality: within `eps`, both NaN, or equal infinities.
inline bool nearly_equal(float a, float b, float eps = 1e-4f) {
    if (std::isnan(a) || std::isnan(b)) {
        return std::isnan(a) && std::isnan(b);
    }
    if (std::isinf(a) || std::isinf(b)) {
        return std::isinf(a) && std::isinf(b) && std::signbit(a) == std::signbit(b);
    }
    return std::fabs(a - b) <= eps;
}
} // namespace detail

/// Three components (x, y, z); zero (or false) by default.
template <typename Type> class Vector3 {
public:
    Vector3() : _v{Type(), Type(), Type()} {}
    Vector3(Type x, Type y, Type z) : _v{x, y, z} {}

    Type operator()(size_t i) const { return _v[i]; }
    Type &operator()(size_t i) { return _v[i]; }

    Type norm() const { return std::sqrt(_v[0] * _v[0] + _v[1] * _v[1] + _v[2] * _v[2]); }
    Type dot(const Vector3 &o) const { return _v[0] * o._v[0] + _v[1] * o._v[1] + _v[2] * o._v[2]; }
    Vector3 cross(const Vector3 &o) const {
        return Vector3(_v[1] * o._v[2] - _v[2] * o._v[1], _v[2] * o._v[0] - _v[0] * o._v[2],
                       _v[0] * o._v[1] - _v[1] * o._v[0]);
    }
    /// Element-wise product.
    Vector3 emult(const Vector3 &o) const { return Vector3(_v[0] * o._v[0], _v[1] * o._v[1], _v[2] * o._v[2]); }
    Vector3 operator+(const Vector3 &o) const { return Vector3(_v[0] + o._v[0], _v[1] + o._v[1], _v[2] + o._v[2]); }
    Vector3 operator-(const Vector3 &o) const { return Vector3(_v[0] - o._v[0], _v[1] - o._v[1], _v[2] - o._v[2]); }
    Vector3 operator-() const { return Vector3(-_v[0], -_v[1], -_v[2]); }
    Vector3 operator*(Type s) const { return Vector3(_v[0] * s, _v[1] * s, _v[2] * s); }
    Vector3 &operator+=(const Vector3 &o) { return *this = *this + o; }
    void zero() { *this = Vector3(); }

    bool operator==(const Vector3 &o) const {
        return detail::nearly_equal(_v[0], o._v[0]) && detail::nearly_equal(_v[1], o._v[1]) &&
               detail::nearly_equal(_v[2], o._v[2]);
    }
    bool operator!=(const Vector3 &o) const { return !(*this == o); }

private:
    Type _v[3];
};

typedef Vector3<float> Vector3f;

template <typename Type> Vector3<Type> operator*(Type s, const Vector3<Type> &v) { return v * s; }

template <typename Type> std::ostream &operator<<(std::ostream &os, const Vector3<Type> &v) {
    return os << "(" << v(0) << ", " << v(1) << ", " << v(2) << ")";
}

/// Two components; zero by default.
class Vector2f {
public:
    Vector2f() : _v{0.f, 0.f} {}
    Vector2f(float x, float y) : _v{x, y} {}
    /// Elements 0 and 1 of `v`.
    explicit Vector2f(const Vector3f &v) : _v{v(0), v(1)} {}

    float operator()(size_t i) const { return _v[i]; }
    float &operator()(size_t i) { return _v[i]; }
    float norm() const { return std::sqrt(_v[0] * _v[0] + _v[1] * _v[1]); }

    bool operator==(const Vector2f &o) const {
        return detail::nearly_equal(_v[0], o._v[0]) && detail::nearly_equal(_v[1], o._v[1]);
    }
    bool operator!=(const Vector2f &o) const { return !(*this == o); }

private:
    float _v[2];
};

inline std::ostream &operator<<(std::ostream &os, const Vector2f &v) {
    return os << "(" << v(0) << ", " << v(1) << ")";
}

/// A rotation vector: angle `norm()` [rad] about the unit axis `axis()`.
class AxisAnglef {
public:
    AxisAnglef() : _v() {}
    /// From the rotation vector `v`.
    explicit AxisAnglef(const Vector3f &v) : _v(v) {}

    float angle() const { return _v.norm(); }
    /// The unit axis; the zero vector for a zero rotation.
    Vector3f axis() const {
        const float a = angle();
        return a > 0.f ? _v * (1.f / a) : Vector3f();
    }
    const Vector3f &vector() const { return _v; }

private:
    Vector3f _v;
};

/// Unit quaternion `[w, x, y, z]` (Hamilton); the identity by default.
class Quatf {
public:
    Quatf() : _q{1.f, 0.f, 0.f, 0.f} {}
    /// From four scalars, `Quatf(0, 1, 0, 0)` or `Quatf(.7f, ...)`.
    Quatf(float w, float x, float y, float z) : _q{w, x, y, z} {}
    /// The rotation of `aa`; the identity below 1e-10 rad.
    explicit Quatf(const AxisAnglef &aa) : Quatf() {
        const float angle = aa.angle();
        if (!(angle < 1e-10f)) { // a NaN rotation gives NaN, as in PX4
            const Vector3f axis = aa.axis();
            const float s = std::sin(angle / 2.f);
            *this = Quatf(std::cos(angle / 2.f), axis(0) * s, axis(1) * s, axis(2) * s);
        }
    }

    float operator()(size_t i) const { return _q[i]; }
    float &operator()(size_t i) { return _q[i]; }

    float norm() const { return std::sqrt(_q[0] * _q[0] + _q[1] * _q[1] + _q[2] * _q[2] + _q[3] * _q[3]); }
    /// Divides by the norm in place (no zero check).
    void normalize() {
        const float n = norm();
        for (float &c : _q) {
            c /= n;
        }
    }
    Quatf normalized() const {
        Quatf q = *this;
        q.normalize();
        return q;
    }
    /// The first component with `|.| > FLT_EPSILON` made positive.
    Quatf canonical() const {
        for (float c : _q) {
            if (std::fabs(c) > FLT_EPSILON) {
                return c < 0.f ? -*this : *this;
            }
        }
        return *this;
    }
    void canonicalize() { *this = canonical(); }
    /// The inverse (the conjugate over the squared norm).
    Quatf inversed() const {
        const float n2 = _q[0] * _q[0] + _q[1] * _q[1] + _q[2] * _q[2] + _q[3] * _q[3];
        return Quatf(_q[0] / n2, -_q[1] / n2, -_q[2] / n2, -_q[3] / n2);
    }
    /// The vector part (x, y, z).
    Vector3f imag() const { return Vector3f(_q[1], _q[2], _q[3]); }

    /// Hamilton product.
    Quatf operator*(const Quatf &p) const {
        const float *a = _q;
        const float *b = p._q;
        return Quatf(a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                     a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                     a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                     a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]);
    }
    Quatf &operator*=(const Quatf &p) { return *this = *this * p; }
    Quatf operator*(float s) const { return Quatf(_q[0] * s, _q[1] * s, _q[2] * s, _q[3] * s); }
    Quatf operator-() const { return Quatf(-_q[0], -_q[1], -_q[2], -_q[3]); }

    bool operator==(const Quatf &o) const {
        for (size_t i = 0; i < 4; i++) {
            if (!detail::nearly_equal(_q[i], o._q[i])) {
                return false;
            }
        }
        return true;
    }
    bool operator!=(const Quatf &o) const { return !(*this == o); }

private:
    float _q[4];
};

inline std::ostream &operator<<(std::ostream &os, const Quatf &q) {
    return os << "(" << q(0) << ", " << q(1) << ", " << q(2) << ", " << q(3) << ")";
}

} // namespace matrix

#endif /* HYBRID_PX4_MATRIX_HPP */
