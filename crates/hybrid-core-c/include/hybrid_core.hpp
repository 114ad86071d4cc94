/* hybrid_core.hpp: C++ classes over the C ABI of hybrid-core (hybrid_core.h).
 *
 * Each class owns its controller's storage (a member, no allocation) and frees nothing: the
 * state is plain data, so copying an object copies the controller (a snapshot) and the
 * destructor is trivial. No exceptions: `init` returns a Status; every other call returns
 * one too (Status::NotInitialized before a successful `init`). C++11 or later.
 *
 *   hybrid::Cascade<float> cascade;
 *   hybrid::Cascade<float>::Config config = hybrid::Cascade<float>::thesis();
 *   config.attitude.delta = 0.11f;
 *   HybridConfigError error;
 *   if (cascade.init(config, 1000.0f, &error) != hybrid::Status::Ok) {
 *       char text[128];
 *       hybrid::message(error, text, sizeof text);  // "attitude.kp[2]: must be >= 0 (got -1)"
 *   }
 *   hybrid::Cascade<float>::Output out;
 *   cascade.step(measurement, setpoint, out);      // out.moments, out.h, out.jumps
 *
 * Frames and units as in hybrid_core.h: NED world, FRD body, q = [w, x, y, z] body -> NED,
 * rad, rad/s; cascade moments normalized to [-1, 1], Mayhew's torque in N m. */

#ifndef HYBRID_CORE_HPP
#define HYBRID_CORE_HPP

#include <stddef.h>
#include <stdint.h>

#include "hybrid_core.h"

namespace hybrid {

/// What every call returns (the C enum's values).
enum class Status : int {
    Ok = HYBRID_STATUS_OK,
    NullPointer = HYBRID_STATUS_NULL_POINTER,
    Misaligned = HYBRID_STATUS_MISALIGNED,
    NotInitialized = HYBRID_STATUS_NOT_INITIALIZED,
    InvalidConfig = HYBRID_STATUS_INVALID_CONFIG,
    InputFault = HYBRID_STATUS_INPUT_FAULT,
    InvalidArgument = HYBRID_STATUS_INVALID_ARGUMENT,
};

/// A static sentence for a status.
inline const char *message(Status status) { return hybrid_status_message(static_cast<int>(status)); }

/// A config error in words, snprintf-style (returns the full length).
inline size_t message(const HybridConfigError &error, char *buffer, size_t capacity) {
    return hybrid_config_error_message(&error, buffer, capacity);
}

/// True for Ok and InputFault (the output was written).
inline bool wrote_output(Status status) { return status == Status::Ok || status == Status::InputFault; }

namespace detail {
inline Status wrap(HybridStatus s) { return static_cast<Status>(s); }
template <typename T> struct Abi;

#define HYBRID_CORE_ABI(T, S)                                                                      \
    template <> struct Abi<T> {                                                                    \
        typedef HybridCascade##S CascadeState;                                                     \
        typedef HybridCascadeConfig##S CascadeConfig;                                              \
        typedef HybridCascadeOutput##S CascadeOutput;                                              \
        typedef HybridAttitude##S AttitudeState;                                                   \
        typedef HybridAttitudeConfig##S AttitudeConfig;                                            \
        typedef HybridAttitudeOutput##S AttitudeOutput;                                            \
        typedef HybridRate##S RateState;                                                           \
        typedef HybridRateConfig##S RateConfig;                                                    \
        typedef HybridRateOutput##S RateOutput;                                                    \
        typedef HybridMayhew##S MayhewState;                                                       \
        typedef HybridMayhewConfig##S MayhewConfig;                                                \
        typedef HybridMayhewOutput##S MayhewOutput;                                                \
        typedef HybridReference##S ReferenceState;                                                 \
        typedef HybridReferenceConfig##S ReferenceConfig;                                          \
        typedef HybridReferenceSample##S ReferenceSample;                                          \
        typedef HybridMeasurement##S Measurement;                                                  \
        typedef HybridAttitudeSetpoint##S Setpoint;                                                \
    };
HYBRID_CORE_ABI(float, F32)
HYBRID_CORE_ABI(double, F64)
#undef HYBRID_CORE_ABI

/* The C functions by precision, overloaded on the state type. */
#define HYBRID_CORE_OVERLOADS(S, s)                                                                \
    inline HybridStatus cascade_thesis(HybridCascadeConfig##S *c) { return hybrid_cascade_##s##_config_thesis(c); } \
    inline HybridStatus cascade_px4(HybridCascadeConfig##S *c) { return hybrid_cascade_##s##_config_px4_default(c); } \
    inline HybridStatus init(HybridCascade##S *st, const HybridCascadeConfig##S *c, float_##s hz, HybridConfigError *e) { return hybrid_cascade_##s##_init(st, c, hz, e); } \
    inline HybridStatus set_config(HybridCascade##S *st, const HybridCascadeConfig##S *c, HybridConfigError *e) { return hybrid_cascade_##s##_set_config(st, c, e); } \
    inline HybridStatus config(const HybridCascade##S *st, HybridCascadeConfig##S *c) { return hybrid_cascade_##s##_config(st, c); } \
    inline HybridStatus step(HybridCascade##S *st, const HybridMeasurement##S *m, const HybridAttitudeSetpoint##S *sp, HybridCascadeOutput##S *o) { return hybrid_cascade_##s##_step(st, m, sp, o); } \
    inline HybridStatus set_landed(HybridCascade##S *st, bool l) { return hybrid_cascade_##s##_set_landed(st, l); } \
    inline HybridStatus set_mixer_saturation(HybridCascade##S *st, uint8_t p, uint8_t n) { return hybrid_cascade_##s##_set_mixer_saturation(st, p, n); } \
    inline HybridStatus logic(const HybridCascade##S *st, int8_t *h, uint32_t *j) { return hybrid_cascade_##s##_logic(st, h, j); } \
    inline HybridStatus reset(HybridCascade##S *st, int8_t h) { return hybrid_cascade_##s##_reset(st, h); } \
    inline HybridStatus attitude_thesis(HybridAttitudeConfig##S *c) { return hybrid_attitude_##s##_config_thesis(c); } \
    inline HybridStatus attitude_px4(HybridAttitudeConfig##S *c) { return hybrid_attitude_##s##_config_px4_default(c); } \
    inline HybridStatus init(HybridAttitude##S *st, const HybridAttitudeConfig##S *c, float_##s hz, HybridConfigError *e) { return hybrid_attitude_##s##_init(st, c, hz, e); } \
    inline HybridStatus set_config(HybridAttitude##S *st, const HybridAttitudeConfig##S *c, HybridConfigError *e) { return hybrid_attitude_##s##_set_config(st, c, e); } \
    inline HybridStatus config(const HybridAttitude##S *st, HybridAttitudeConfig##S *c) { return hybrid_attitude_##s##_config(st, c); } \
    inline HybridStatus step(HybridAttitude##S *st, const float_##s *q, const HybridAttitudeSetpoint##S *sp, HybridAttitudeOutput##S *o) { return hybrid_attitude_##s##_step(st, q, sp, o); } \
    inline HybridStatus logic(const HybridAttitude##S *st, int8_t *h, uint32_t *j) { return hybrid_attitude_##s##_logic(st, h, j); } \
    inline HybridStatus reset(HybridAttitude##S *st, int8_t h) { return hybrid_attitude_##s##_reset(st, h); } \
    inline HybridStatus rate_px4(HybridRateConfig##S *c) { return hybrid_rate_##s##_config_px4_default(c); } \
    inline HybridStatus rate_thesis(HybridRateConfig##S *c) { return hybrid_rate_##s##_config_thesis(c); } \
    inline HybridStatus init(HybridRate##S *st, const HybridRateConfig##S *c, float_##s hz, HybridConfigError *e) { return hybrid_rate_##s##_init(st, c, hz, e); } \
    inline HybridStatus set_config(HybridRate##S *st, const HybridRateConfig##S *c, HybridConfigError *e) { return hybrid_rate_##s##_set_config(st, c, e); } \
    inline HybridStatus set_rate(HybridRate##S *st, float_##s hz, HybridConfigError *e) { return hybrid_rate_##s##_set_rate(st, hz, e); } \
    inline HybridStatus set_period(HybridRate##S *st, float_##s dt, HybridConfigError *e) { return hybrid_rate_##s##_set_period(st, dt, e); } \
    inline HybridStatus reset_axes(HybridRate##S *st, uint8_t axes) { return hybrid_rate_##s##_reset_axes(st, axes); } \
    inline HybridStatus config(const HybridRate##S *st, HybridRateConfig##S *c) { return hybrid_rate_##s##_config(st, c); } \
    inline HybridStatus update(HybridRate##S *st, const float_##s *w, const float_##s *sp, const float_##s *a, bool l, HybridRateOutput##S *o) { return hybrid_rate_##s##_update(st, w, sp, a, l, o); } \
    inline HybridStatus set_saturation(HybridRate##S *st, uint8_t p, uint8_t n) { return hybrid_rate_##s##_set_saturation(st, p, n); } \
    inline HybridStatus reset(HybridRate##S *st) { return hybrid_rate_##s##_reset(st); } \
    inline HybridStatus integral(const HybridRate##S *st, float_##s *i) { return hybrid_rate_##s##_integral(st, i); } \
    inline HybridStatus mayhew_thesis(HybridMayhewConfig##S *c) { return hybrid_mayhew_##s##_config_thesis(c); } \
    inline HybridStatus init(HybridMayhew##S *st, const HybridMayhewConfig##S *c, float_##s hz, HybridConfigError *e) { return hybrid_mayhew_##s##_init(st, c, hz, e); } \
    inline HybridStatus set_config(HybridMayhew##S *st, const HybridMayhewConfig##S *c, HybridConfigError *e) { return hybrid_mayhew_##s##_set_config(st, c, e); } \
    inline HybridStatus config(const HybridMayhew##S *st, HybridMayhewConfig##S *c) { return hybrid_mayhew_##s##_config(st, c); } \
    inline HybridStatus step(HybridMayhew##S *st, const HybridMeasurement##S *m, const float_##s *qd, HybridMayhewOutput##S *o) { return hybrid_mayhew_##s##_step(st, m, qd, o); } \
    inline HybridStatus logic(const HybridMayhew##S *st, int8_t *h, uint32_t *j) { return hybrid_mayhew_##s##_logic(st, h, j); } \
    inline HybridStatus reset(HybridMayhew##S *st, int8_t h) { return hybrid_mayhew_##s##_reset(st, h); } \
    inline HybridStatus reference_thesis(HybridReferenceConfig##S *c) { return hybrid_reference_##s##_config_thesis(c); } \
    inline HybridStatus init(HybridReference##S *st, const HybridReferenceConfig##S *c, float_##s hz, const float_##s *q0, HybridConfigError *e) { return hybrid_reference_##s##_init(st, c, hz, q0, e); } \
    inline HybridStatus set_config(HybridReference##S *st, const HybridReferenceConfig##S *c, HybridConfigError *e) { return hybrid_reference_##s##_set_config(st, c, e); } \
    inline HybridStatus config(const HybridReference##S *st, HybridReferenceConfig##S *c) { return hybrid_reference_##s##_config(st, c); } \
    inline HybridStatus step(HybridReference##S *st, const float_##s *q, HybridReferenceSample##S *o) { return hybrid_reference_##s##_step(st, q, o); } \
    inline HybridStatus reset_to(HybridReference##S *st, const float_##s *q) { return hybrid_reference_##s##_reset_to(st, q); }
typedef float float_f32;
typedef double float_f64;
HYBRID_CORE_OVERLOADS(F32, f32)
HYBRID_CORE_OVERLOADS(F64, f64)
#undef HYBRID_CORE_OVERLOADS
} // namespace detail

/// The logic variable and the jump counter of a hybrid law.
struct Logic {
    int8_t h;       ///< +1 or -1
    uint32_t jumps; ///< jumps since init or reset (sign changes for the baseline)
};

/// Shared by every class: the storage, whether init succeeded.
template <typename State> class Holder {
public:
    /// True after a successful init.
    bool ready() const { return ready_; }

protected:
    Holder() : state_(), ready_(false) {}
    State state_;
    bool ready_;
};

/// Attitude P law -> PX4 rate PID -> +-1 (baseline, hybrid or continuous by the sign rule).
template <typename T> class Cascade : public Holder<typename detail::Abi<T>::CascadeState> {
public:
    typedef typename detail::Abi<T>::CascadeConfig Config;
    typedef typename detail::Abi<T>::CascadeOutput Output;
    typedef typename detail::Abi<T>::Measurement Measurement;
    typedef typename detail::Abi<T>::Setpoint Setpoint;

    /// The thesis' hybrid cascade (delta 0.11); set attitude.sign_rule for the baseline.
    static Config thesis() { Config c; detail::cascade_thesis(&c); return c; }
    /// PX4's default gains with PX4's baseline sign.
    static Config px4_default() { Config c; detail::cascade_px4(&c); return c; }

    /// Validates and builds at the rate-loop rate [Hz]; on refusal the object keeps its state.
    Status init(const Config &config, T rate_hz, HybridConfigError *error = nullptr) {
        Status s = detail::wrap(detail::init(&this->state_, &config, rate_hz, error));
        this->ready_ = this->ready_ || s == Status::Ok;
        return s;
    }
    Status set_config(const Config &config, HybridConfigError *error = nullptr) {
        return detail::wrap(detail::set_config(&this->state_, &config, error));
    }
    Status config(Config &out) const { return detail::wrap(detail::config(&this->state_, &out)); }
    /// One rate-loop tick (Ok, or InputFault with the held command written).
    Status step(const Measurement &m, const Setpoint &sp, Output &out) {
        return detail::wrap(detail::step(&this->state_, &m, &sp, &out));
    }
    Status set_landed(bool landed) { return detail::wrap(detail::set_landed(&this->state_, landed)); }
    /// HYBRID_AXIS_* masks from the mixer.
    Status set_mixer_saturation(uint8_t positive, uint8_t negative) {
        return detail::wrap(detail::set_mixer_saturation(&this->state_, positive, negative));
    }
    Status logic(Logic &out) const { return detail::wrap(detail::logic(&this->state_, &out.h, &out.jumps)); }
    Status reset(int8_t h = 1) { return detail::wrap(detail::reset(&this->state_, h)); }
};

/// The attitude P law alone (PX4's AttitudeControl role).
template <typename T> class AttitudeLaw : public Holder<typename detail::Abi<T>::AttitudeState> {
public:
    typedef typename detail::Abi<T>::AttitudeConfig Config;
    typedef typename detail::Abi<T>::AttitudeOutput Output;
    typedef typename detail::Abi<T>::Setpoint Setpoint;

    static Config thesis() { Config c; detail::attitude_thesis(&c); return c; }
    static Config px4_default() { Config c; detail::attitude_px4(&c); return c; }

    Status init(const Config &config, T rate_hz, HybridConfigError *error = nullptr) {
        Status s = detail::wrap(detail::init(&this->state_, &config, rate_hz, error));
        this->ready_ = this->ready_ || s == Status::Ok;
        return s;
    }
    Status set_config(const Config &config, HybridConfigError *error = nullptr) {
        return detail::wrap(detail::set_config(&this->state_, &config, error));
    }
    Status config(Config &out) const { return detail::wrap(detail::config(&this->state_, &out)); }
    /// `q` is the measured [w, x, y, z], body -> NED.
    Status step(const T q[4], const Setpoint &sp, Output &out) {
        return detail::wrap(detail::step(&this->state_, q, &sp, &out));
    }
    Status logic(Logic &out) const { return detail::wrap(detail::logic(&this->state_, &out.h, &out.jumps)); }
    Status reset(int8_t h = 1) { return detail::wrap(detail::reset(&this->state_, h)); }
};

/// PX4's rate PID alone (RateControl).
template <typename T> class RatePid : public Holder<typename detail::Abi<T>::RateState> {
public:
    typedef typename detail::Abi<T>::RateConfig Config;
    typedef typename detail::Abi<T>::RateOutput Output;

    static Config px4_default() { Config c; detail::rate_px4(&c); return c; }
    static Config thesis() { Config c; detail::rate_thesis(&c); return c; }

    Status init(const Config &config, T rate_hz, HybridConfigError *error = nullptr) {
        Status s = detail::wrap(detail::init(&this->state_, &config, rate_hz, error));
        this->ready_ = this->ready_ || s == Status::Ok;
        return s;
    }
    Status set_config(const Config &config, HybridConfigError *error = nullptr) {
        return detail::wrap(detail::set_config(&this->state_, &config, error));
    }
    /// A new loop rate [Hz], the integrator kept.
    Status set_rate(T rate_hz, HybridConfigError *error = nullptr) {
        return detail::wrap(detail::set_rate(&this->state_, rate_hz, error));
    }
    /// A new loop period dt [s], the integrator kept.
    Status set_period(T dt, HybridConfigError *error = nullptr) {
        return detail::wrap(detail::set_period(&this->state_, dt, error));
    }
    /// Integrator zero on the HYBRID_AXIS_* bits of `axes`; the rest (flags included) kept.
    Status reset_axes(uint8_t axes) { return detail::wrap(detail::reset_axes(&this->state_, axes)); }
    Status config(Config &out) const { return detail::wrap(detail::config(&this->state_, &out)); }
    /// Rates [rad/s], angular acceleration [rad/s^2] (nullptr for zero), 3 values each.
    Status update(const T omega[3], const T rate_sp[3], const T *alpha, bool landed, Output &out) {
        return detail::wrap(detail::update(&this->state_, omega, rate_sp, alpha, landed, &out));
    }
    Status set_saturation(uint8_t positive, uint8_t negative) {
        return detail::wrap(detail::set_saturation(&this->state_, positive, negative));
    }
    Status reset() { return detail::wrap(detail::reset(&this->state_)); }
    Status integral(T out[3]) const { return detail::wrap(detail::integral(&this->state_, out)); }
};

/// Mayhew's hybrid torque law (2.23), torque in N m.
template <typename T> class MayhewLaw : public Holder<typename detail::Abi<T>::MayhewState> {
public:
    typedef typename detail::Abi<T>::MayhewConfig Config;
    typedef typename detail::Abi<T>::MayhewOutput Output;
    typedef typename detail::Abi<T>::Measurement Measurement;

    static Config thesis() { Config c; detail::mayhew_thesis(&c); return c; }

    Status init(const Config &config, T rate_hz, HybridConfigError *error = nullptr) {
        Status s = detail::wrap(detail::init(&this->state_, &config, rate_hz, error));
        this->ready_ = this->ready_ || s == Status::Ok;
        return s;
    }
    Status set_config(const Config &config, HybridConfigError *error = nullptr) {
        return detail::wrap(detail::set_config(&this->state_, &config, error));
    }
    Status config(Config &out) const { return detail::wrap(detail::config(&this->state_, &out)); }
    Status step(const Measurement &m, const T q_d[4], Output &out) {
        return detail::wrap(detail::step(&this->state_, &m, q_d, &out));
    }
    Status logic(Logic &out) const { return detail::wrap(detail::logic(&this->state_, &out.h, &out.jumps)); }
    Status reset(int8_t h = 1) { return detail::wrap(detail::reset(&this->state_, h)); }
};

/// The S^3 reference filter (2.38).
template <typename T> class ReferenceFilter : public Holder<typename detail::Abi<T>::ReferenceState> {
public:
    typedef typename detail::Abi<T>::ReferenceConfig Config;
    typedef typename detail::Abi<T>::ReferenceSample Sample;

    static Config thesis() { Config c; detail::reference_thesis(&c); return c; }

    /// Starts at rest at `q0` ([w, x, y, z]; nullptr for the identity).
    Status init(const Config &config, T rate_hz, const T *q0 = nullptr, HybridConfigError *error = nullptr) {
        Status s = detail::wrap(detail::init(&this->state_, &config, rate_hz, q0, error));
        this->ready_ = this->ready_ || s == Status::Ok;
        return s;
    }
    Status set_config(const Config &config, HybridConfigError *error = nullptr) {
        return detail::wrap(detail::set_config(&this->state_, &config, error));
    }
    Status config(Config &out) const { return detail::wrap(detail::config(&this->state_, &out)); }
    Status step(const T q_sp[4], Sample &out) { return detail::wrap(detail::step(&this->state_, q_sp, &out)); }
    Status reset_to(const T *q) { return detail::wrap(detail::reset_to(&this->state_, q)); }
};

} // namespace hybrid

#endif /* HYBRID_CORE_HPP */
