/* AttitudeControl.hpp: a drop-in for PX4 v1.15's AttitudeControl
 * (src/modules/mc_att_control/AttitudeControl) on hybrid-core's attitude law, through the C
 * ABI (hybrid::AttitudeLaw<float> of include/hybrid_core.hpp). Our own code, not PX4's.
 *
 * PX4's API, unchanged:
 *
 *   AttitudeControl attitude_control;                     // gains and limits zero, as PX4's
 *   attitude_control.setProportionalGain(gain, yaw_weight);
 *   attitude_control.setRateLimit(rate_limit);            // [rad/s]
 *   attitude_control.setAttitudeSetpoint(qd, yawspeed_setpoint);
 *   attitude_control.adaptAttitudeSetpoint(q_delta);
 *   matrix::Vector3f rates_sp = attitude_control.update(q);   // [rad/s], body frame
 *
 * plus the hybrid's own knob and telemetry:
 *
 *   attitude_control.setHysteresis(0.11f);   // MC_HYB_DELTA; 0 is stock PX4
 *   attitude_control.getLogicVariable();     // h, +1 or -1
 *   attitude_control.getJumpCount();         // jumps of h since construction
 *   attitude_control.lastStatus();           // hybrid::Status of the last configuration call
 *
 * Decisions (where PX4's class and our core differ):
 *
 * - The sign rule. `delta = 0` (the default) selects HYBRID_SIGN_PX4_CANONICAL: PX4's law,
 *   `canonical()` of the error included, so the drop-in with MC_HYB_DELTA = 0 is stock PX4
 *   (PX4's own unit tests pass against it; scripts/px4-tests.sh runs them). `delta > 0`
 *   selects HYBRID_SIGN_HYSTERESIS: the hybrid law with logic variable `h`, which jumps when
 *   `h eta_e < -delta` (`eta_e` the scalar part of the full, unweighted attitude error);
 *   0.11 is the thesis' value. The hybrid is deliberately NOT invariant under q -> -q inside
 *   its band `|eta_e| <= delta`: that memory is what removes the chattering of the
 *   discontinuous law near a 180 deg error. For h with delta = 0 see getLogicVariable().
 * - The default delta is HYBRID_PX4_DEFAULT_DELTA (0 unless the build defines it, e.g.
 *   `-DHYBRID_PX4_DEFAULT_DELTA=0.11`, any numeric literal). scripts/px4-tests.sh uses it to
 *   run PX4's unchanged test file against the hybrid, which never calls setHysteresis.
 * - `update` is NOT const, unlike PX4's: the hybrid's `h` and the jump counter are state that
 *   update changes (for delta = 0 too: the counter counts sign switches). Source-compatible
 *   with PX4's callers, which call it on a non-const member (mc_att_control's
 *   `_attitude_control`) or on a local object, as PX4's tests do.
 * - Rate limits. PX4 zero-initializes them and accepts any value, clamping with
 *   `math::constrain(v, -lim, lim)` (a zero limit gives 0, a NaN limit does not clamp). Our
 *   core refuses a limit that is not finite and > 0, so such an axis gets a placeholder
 *   limit (FLT_MAX) in the core, and update() clamps every axis itself with PX4's constrain
 *   semantics and the limit as given (a no-op on axes the core already clamped).
 * - Gains. PX4 constrains the yaw weight to [0, 1]; so do we before handing it over (the
 *   core's yaw compensation, K_z / w for w > 1e-4, is PX4's). PX4 accepts any gain; our
 *   core refuses a negative or non-finite gain (or a NaN yaw weight, or a negative delta):
 *   then the last accepted configuration stays in force, and lastStatus() /
 *   lastError() say what was refused. No exceptions are thrown, nothing is allocated.
 * - Setpoint sign. PX4 builds q_d from a wrapped yaw angle (stabilized modes) or from a
 *   rotation matrix (position modes), so its sign can jump between two calls; PX4's law does
 *   not care, the hybrid reads it (eta_e = q_d . q). update() therefore uses the
 *   representative of q_d in the hemisphere of the one it used last (of the measured q on
 *   the first update), and adaptAttitudeSetpoint() rotates that reference with the
 *   estimator's reset. With delta = 0 this changes nothing (PX4's law is invariant under
 *   q_d -> -q_d). The measured q must be sign-continuous itself (EKF2's is).
 * - Yaw-speed feed-forward. PX4 skips a non-finite yawspeed_setpoint; our core would treat
 *   it as a faulty setpoint, so the drop-in hands over 0 instead (the same rate setpoint).
 * - Faulty inputs. A NaN, infinite or zero measured quaternion (or setpoint) makes the core
 *   hold the previous rate setpoint (zero before any good tick) and leave h alone;
 *   lastUpdateStatus() is then hybrid::Status::InputFault. PX4's class would return NaN.
 * - Rate. The core's `*_init` takes the law's loop rate [Hz]; the P law does not use it (no
 *   integrator, no filter), so a fixed kLawRateHz is passed.
 *
 * Types: PX4's matrix::Quatf / matrix::Vector3f when PX4's matrix library is on the include
 * path (<matrix/math.hpp>), our hybrid_px4_matrix.hpp otherwise. Header-only; link the
 * staticlib (libhybrid_core_c.a, plus -lpthread -ldl -lm on Linux hosts). C++14 or later with
 * GCC or Clang (__has_include before C++17 is their extension). */

#pragma once

#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>

#if __has_include(<matrix/math.hpp>)
#include <matrix/math.hpp>
#elif __has_include(<matrix/matrix/math.hpp>)
#include <matrix/matrix/math.hpp>
#else
#include "hybrid_px4_matrix.hpp"
#endif

#if __has_include(<hybrid_core.hpp>)
#include <hybrid_core.hpp>
#else
#include "../include/hybrid_core.hpp"
#endif

#ifndef HYBRID_PX4_DEFAULT_DELTA
#define HYBRID_PX4_DEFAULT_DELTA 0
#endif

static_assert(HYBRID_PX4_DEFAULT_DELTA >= 0, "HYBRID_PX4_DEFAULT_DELTA must be >= 0");

class AttitudeControl
{
public:
	/// The rate handed to the core's init [Hz]; the P law does not depend on it.
	static constexpr float kLawRateHz = 250.f;
	/// The core's limit on an axis whose PX4 limit is not finite and > 0 [rad/s].
	static constexpr float kPlaceholderRateLimit = FLT_MAX;

	/// Gains, yaw weight and rate limits zero (as PX4's), delta HYBRID_PX4_DEFAULT_DELTA.
	AttitudeControl()
	{
		_config.kp[0] = _config.kp[1] = _config.kp[2] = 0.f;
		_config.yaw_weight = 0.f;
		_config.rate_limit[0] = _config.rate_limit[1] = _config.rate_limit[2] = kPlaceholderRateLimit;
		signRule(_config, static_cast<float>(HYBRID_PX4_DEFAULT_DELTA));
		_status = _law.init(_config, kLawRateHz, &_error);
	}

	/**
	 * Proportional gains (roll, pitch, yaw) [1/s] and the yaw weight, constrained to [0, 1].
	 * A gain the core refuses (negative, NaN) keeps the previous gains; see lastStatus().
	 */
	void setProportionalGain(const matrix::Vector3f &proportional_gain, const float yaw_weight)
	{
		HybridAttitudeConfigF32 c = _config;

		for (size_t i = 0; i < 3; i++) {
			c.kp[i] = proportional_gain(i);
		}

		c.yaw_weight = constrain(yaw_weight, 0.f, 1.f);
		apply(c);
	}

	/// Output limits (roll, pitch, yaw) [rad/s], any value (PX4's constrain semantics).
	void setRateLimit(const matrix::Vector3f &rate_limit)
	{
		HybridAttitudeConfigF32 c = _config;

		for (size_t i = 0; i < 3; i++) {
			const float lim = rate_limit(i);
			c.rate_limit[i] = (std::isfinite(lim) && lim > 0.f) ? lim : kPlaceholderRateLimit;
		}

		if (apply(c)) {
			_rate_limit = rate_limit;
		}
	}

	/// The attitude to hold (normalized here, as PX4 does) and the yaw-rate feed-forward
	/// about the world down axis [rad/s] (non-finite: none).
	void setAttitudeSetpoint(const matrix::Quatf &qd, const float yawspeed_setpoint)
	{
		_attitude_setpoint_q = qd;
		_attitude_setpoint_q.normalize();
		_yawspeed_setpoint = yawspeed_setpoint;
	}

	/// Rotates the stored setpoint by `q_delta` (left-multiplied, e.g. an estimator's heading
	/// reset), as PX4 does.
	void adaptAttitudeSetpoint(const matrix::Quatf &q_delta)
	{
		_attitude_setpoint_q = q_delta * _attitude_setpoint_q;
		_attitude_setpoint_q.normalize();
		// The estimator rotated q by the same q_delta: rotate the reference of the sign too,
		// so eta_e = q_d . q is unchanged by the reset.
		_last_setpoint_q = q_delta * _last_setpoint_q;
	}

	/**
	 * One attitude tick: the estimated attitude `q` (body -> world) in, the body-rate
	 * setpoint [rad/s] out. Not const: it advances h and the jump counter.
	 */
	matrix::Vector3f update(const matrix::Quatf &q)
	{
		const float qv[4] = {q(0), q(1), q(2), q(3)};
		alignSetpoint(q);
		HybridAttitudeSetpointF32 sp;

		for (size_t i = 0; i < 4; i++) {
			sp.q_d[i] = _attitude_setpoint_q(i);
		}

		sp.yaw_rate = std::isfinite(_yawspeed_setpoint) ? _yawspeed_setpoint : 0.f;
		_update_status = _law.step(qv, sp, _out);

		if (!hybrid::wrote_output(_update_status)) {
			return matrix::Vector3f(); // only if the construction failed (see lastStatus())
		}

		matrix::Vector3f rate_setpoint(_out.rate_sp[0], _out.rate_sp[1], _out.rate_sp[2]);

		for (size_t i = 0; i < 3; i++) {
			rate_setpoint(i) = constrain(rate_setpoint(i), -_rate_limit(i), _rate_limit(i));
		}

		return rate_setpoint;
	}

	/**
	 * The hysteresis half-width: 0 is PX4's baseline sign (stock PX4), > 0 the hybrid law
	 * (0.11 in the thesis), >= 1 never jumps (the continuous, unwinding law). Negative or NaN
	 * is refused (see lastStatus()). h and the jump counter are kept.
	 */
	void setHysteresis(const float delta)
	{
		HybridAttitudeConfigF32 c = _config;
		signRule(c, delta);
		apply(c);
	}

	/// The half-width in force (0: PX4's baseline sign).
	float getHysteresis() const { return _config.sign_rule == HYBRID_SIGN_PX4_CANONICAL ? 0.f : _config.delta; }

	/// h, +1 or -1. With delta = 0 it is the sign PX4's canonical() picked on the last tick.
	int8_t getLogicVariable() const
	{
		hybrid::Logic l{1, 0};
		_law.logic(l);
		return l.h;
	}

	/// Jumps of h since construction (with delta = 0: sign switches of canonical()).
	uint32_t getJumpCount() const
	{
		hybrid::Logic l{1, 0};
		_law.logic(l);
		return l.jumps;
	}

	/// What the last configuration call (construction, setProportionalGain, setRateLimit,
	/// setHysteresis) returned: Ok, or InvalidConfig with the previous config kept.
	hybrid::Status lastStatus() const { return _status; }

	/// The refused field, axis and value after an InvalidConfig (hybrid::message() words it).
	const HybridConfigError &lastError() const { return _error; }

	/// What the last update() returned: Ok, or InputFault (the previous setpoint held).
	hybrid::Status lastUpdateStatus() const { return _update_status; }

	/// The core's output of the last update(): error quaternion q_e (q_e[0] = eta_e), h,
	/// jumped, fault bits, and the rate setpoint before the drop-in's own clamp.
	const HybridAttitudeOutputF32 &lastOutput() const { return _out; }

private:
	/// PX4's math::constrain semantics: a NaN value or limit passes through.
	static float constrain(float v, float lo, float hi) { return (v < lo) ? lo : ((v > hi) ? hi : v); }

	static void signRule(HybridAttitudeConfigF32 &c, float delta)
	{
		// fpclassify, not ==: PX4 builds with -Wfloat-equal; a NaN goes on to be refused.
		c.sign_rule = (std::fpclassify(delta) == FP_ZERO) ? HYBRID_SIGN_PX4_CANONICAL : HYBRID_SIGN_HYSTERESIS;
		c.delta = delta;
	}

	/// Hands `c` to the core; keeps it on success. Returns whether it was accepted.
	bool apply(const HybridAttitudeConfigF32 &c)
	{
		_status = _law.ready() ? _law.set_config(c, &_error) : _law.init(c, kLawRateHz, &_error);

		if (_status == hybrid::Status::Ok) {
			_config = c;
			return true;
		}

		return false;
	}

	hybrid::AttitudeLaw<float> _law;
	HybridAttitudeConfigF32 _config{};   ///< the config in force in the core
	matrix::Vector3f _rate_limit;        ///< PX4's limits as given (zero by default)
	/// The setpoint's representative in the hemisphere of the one used last (of the measured
	/// attitude on the first update): PX4 builds setpoints from wrapped yaw angles and from
	/// rotation matrices, whose quaternion sign jumps; the hybrid reads that sign.
	void alignSetpoint(const matrix::Quatf &q)
	{
		const matrix::Quatf &reference = _have_last_setpoint ? _last_setpoint_q : q;
		float dot = 0.f;

		for (size_t i = 0; i < 4; i++) {
			dot += _attitude_setpoint_q(i) * reference(i);
		}

		if (dot < 0.f) {
			for (size_t i = 0; i < 4; i++) {
				_attitude_setpoint_q(i) = -_attitude_setpoint_q(i);
			}
		}

		if (std::isfinite(dot)) {
			_last_setpoint_q = _attitude_setpoint_q;
			_have_last_setpoint = true;
		}
	}

	matrix::Quatf _attitude_setpoint_q;  ///< identity by default
	matrix::Quatf _last_setpoint_q;      ///< the representative used by the last update
	bool _have_last_setpoint{false};
	float _yawspeed_setpoint{0.f};
	hybrid::Status _status{hybrid::Status::NotInitialized};
	hybrid::Status _update_status{hybrid::Status::Ok};
	HybridConfigError _error{};
	HybridAttitudeOutputF32 _out{};
};
