/* rate_control.hpp: a drop-in for PX4 v1.15's RateControl (src/lib/rate_control) on
 * hybrid-core's rate PID, through the C ABI (hybrid::RatePid<float> of
 * include/hybrid_core.hpp). Our own code, not PX4's.
 *
 * PX4's API, unchanged: setPidGains, setIntegratorLimit, setFeedForwardGain,
 * setSaturationStatus(Vector3<bool>, Vector3<bool>), setPositiveSaturationFlag,
 * setNegativeSaturationFlag, update(rate, rate_sp, angular_accel, dt, landed),
 * resetIntegral(), resetIntegral(axis) and, when <uORB/topics/rate_ctrl_status.h> is on the
 * include path, getRateControlStatus(rate_ctrl_status_s &). The law is PX4's: torque =
 * P e + i - D angular_accel + FF rate_sp with the integrator from before the call, then
 * (unless landed) the integrator update with the saturation flags, the 400 deg/s fade and
 * the limit. Extensions: getIntegral(), lastOutput() (the terms), lastStatus(), lastError().
 *
 * Decisions (where PX4's class and our core differ):
 *
 * - dt. PX4 passes dt on every call; our core has a fixed period. When dt changes, the
 *   drop-in moves the core to it (hybrid_rate_f32_set_period: gains, integrator and flags
 *   kept), so the integrator steps by exactly dt. A dt that is <= 0 or not finite freezes the
 *   integrator for that call: update runs with landed = true. For dt = 0 or NaN that is
 *   PX4's outcome too (its step multiplies by dt, and a NaN sum is not propagated), except
 *   that PX4 would re-clamp the integrator to a lowered limit; for dt < 0 PX4 would
 *   integrate backwards, which we do not.
 * - Gains and limits. PX4 accepts any value; our core refuses a negative or non-finite gain
 *   or integrator limit. Then the last accepted configuration stays in force and
 *   lastStatus() / lastError() say what was refused. No exceptions, no allocation.
 * - Faulty inputs. A non-finite rate, setpoint or angular acceleration makes the core return
 *   the previous torque with the integrator frozen (PX4 would return NaN).
 * - resetIntegral() and resetIntegral(axis) zero the integrator on all axes or on one, and
 *   keep the other axes and the saturation flags, as PX4 does (hybrid_rate_f32_reset_axes).
 *
 * Types: PX4's matrix library when on the include path (<matrix/math.hpp>), our
 * ../../hybrid_px4_matrix.hpp otherwise. Header-only; link libhybrid_core_c.a. C++14 or later
 * with GCC or Clang. */

#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#if __has_include(<matrix/math.hpp>)
#include <matrix/math.hpp>
#elif __has_include(<matrix/matrix/math.hpp>)
#include <matrix/matrix/math.hpp>
#else
#include "../../hybrid_px4_matrix.hpp"
#endif

#if __has_include(<uORB/topics/rate_ctrl_status.h>)
#include <uORB/topics/rate_ctrl_status.h>
#define HYBRID_PX4_HAVE_RATE_CTRL_STATUS 1
#endif

#if __has_include(<hybrid_core.hpp>)
#include <hybrid_core.hpp>
#else
#include "../../../include/hybrid_core.hpp"
#endif

class RateControl
{
public:
	/// The core's rate until the first usable dt arrives [Hz].
	static constexpr float kInitialRateHz = 1000.f;

	/// All gains, limits and the integrator zero, no saturation (as PX4's).
	RateControl()
	{
		zero(_config.gain_p);
		zero(_config.gain_i);
		zero(_config.gain_d);
		zero(_config.gain_ff);
		zero(_config.integrator_limit);
		_status = _pid.init(_config, _rate_hz, &_error);
	}

	/// P [1/(rad/s)], I [1/rad], D [1/(rad/s^2)] (roll, pitch, yaw).
	void setPidGains(const matrix::Vector3f &P, const matrix::Vector3f &I, const matrix::Vector3f &D)
	{
		HybridRateConfigF32 c = _config;
		copy(c.gain_p, P);
		copy(c.gain_i, I);
		copy(c.gain_d, D);
		apply(c);
	}

	/// Integrator limit (absolute).
	void setIntegratorLimit(const matrix::Vector3f &integrator_limit)
	{
		HybridRateConfigF32 c = _config;
		copy(c.integrator_limit, integrator_limit);
		apply(c);
	}

	/// Feed-forward on the rate setpoint [1/(rad/s)].
	void setFeedForwardGain(const matrix::Vector3f &FF)
	{
		HybridRateConfigF32 c = _config;
		copy(c.gain_ff, FF);
		apply(c);
	}

	/// The allocator's saturation, used by the next integrator update.
	void setSaturationStatus(const matrix::Vector3<bool> &saturation_positive,
				 const matrix::Vector3<bool> &saturation_negative)
	{
		for (size_t i = 0; i < 3; i++) {
			setBit(_saturation_positive, i, saturation_positive(i));
			setBit(_saturation_negative, i, saturation_negative(i));
		}

		pushSaturation();
	}

	/// One flag; an axis >= 3 is ignored.
	void setPositiveSaturationFlag(size_t axis, bool is_saturated)
	{
		if (axis < 3) {
			setBit(_saturation_positive, axis, is_saturated);
			pushSaturation();
		}
	}

	/// One flag; an axis >= 3 is ignored.
	void setNegativeSaturationFlag(size_t axis, bool is_saturated)
	{
		if (axis < 3) {
			setBit(_saturation_negative, axis, is_saturated);
			pushSaturation();
		}
	}

	/**
	 * One step: measured rate and setpoint [rad/s], angular acceleration [rad/s^2], the time
	 * since the last call dt [s]; landed freezes the integrator. Returns the torque (not
	 * clamped).
	 */
	matrix::Vector3f update(const matrix::Vector3f &rate, const matrix::Vector3f &rate_sp,
				const matrix::Vector3f &angular_accel, const float dt, const bool landed)
	{
		const bool usable_dt = std::isfinite(dt) && dt > 0.f && useDt(dt);
		const float w[3] = {rate(0), rate(1), rate(2)};
		const float sp[3] = {rate_sp(0), rate_sp(1), rate_sp(2)};
		const float a[3] = {angular_accel(0), angular_accel(1), angular_accel(2)};
		_update_status = _pid.update(w, sp, a, landed || !usable_dt, _out);

		if (!hybrid::wrote_output(_update_status)) {
			return matrix::Vector3f(); // only if the construction failed (see lastStatus())
		}

		return matrix::Vector3f(_out.torque[0], _out.torque[1], _out.torque[2]);
	}

	/// Integrator zero on every axis; the saturation flags are kept.
	void resetIntegral() { _pid.reset_axes(HYBRID_AXIS_ROLL | HYBRID_AXIS_PITCH | HYBRID_AXIS_YAW); }

	/// Integrator zero on `axis` (< 3, else ignored); the other axes and the flags are kept.
	void resetIntegral(size_t axis)
	{
		if (axis < 3) {
			_pid.reset_axes(static_cast<uint8_t>(1u << axis)); // HYBRID_AXIS_ROLL, _PITCH, _YAW
		}
	}

#ifdef HYBRID_PX4_HAVE_RATE_CTRL_STATUS
	/// The integrator into PX4's status message (rollspeed/pitchspeed/yawspeed_integ).
	void getRateControlStatus(rate_ctrl_status_s &rate_ctrl_status)
	{
		const matrix::Vector3f i = getIntegral();
		rate_ctrl_status.rollspeed_integ = i(0);
		rate_ctrl_status.pitchspeed_integ = i(1);
		rate_ctrl_status.yawspeed_integ = i(2);
	}
#endif

	/// The integrator (not in PX4 v1.15's API).
	matrix::Vector3f getIntegral() const
	{
		float i[3] = {0.f, 0.f, 0.f};
		_pid.integral(i);
		return matrix::Vector3f(i[0], i[1], i[2]);
	}

	/// The last configuration call (setPidGains, setIntegratorLimit, setFeedForwardGain, or
	/// the set_period of a changed dt): Ok, or InvalidConfig with the previous config kept.
	hybrid::Status lastStatus() const { return _status; }

	/// The refused field, axis and value after an InvalidConfig.
	const HybridConfigError &lastError() const { return _error; }

	/// What the last update() returned: Ok, or InputFault (the previous torque held).
	hybrid::Status lastUpdateStatus() const { return _update_status; }

	/// The terms of the last update(): torque, p, i (the integrator it used), d, ff, fault.
	const HybridRateOutputF32 &lastOutput() const { return _out; }

	/// The rate the core integrates at [Hz] (1 / the last usable dt).
	float rateHz() const { return _rate_hz; }

private:
	static void zero(float (&dst)[3]) { dst[0] = dst[1] = dst[2] = 0.f; }

	static void copy(float (&dst)[3], const matrix::Vector3f &v)
	{
		for (size_t i = 0; i < 3; i++) {
			dst[i] = v(i);
		}
	}

	static void setBit(uint8_t &mask, size_t axis, bool on)
	{
		const uint8_t bit = static_cast<uint8_t>(1u << axis); // HYBRID_AXIS_ROLL, _PITCH, _YAW
		mask = on ? static_cast<uint8_t>(mask | bit) : static_cast<uint8_t>(mask & ~bit);
	}

	void pushSaturation() { _pid.set_saturation(_saturation_positive, _saturation_negative); }

	/// Moves the core to the period dt when dt changed; false if the core refused it.
	bool useDt(float dt)
	{
		if (!(dt < _dt) && !(dt > _dt)) { // dt == _dt (both finite); PX4 builds with -Wfloat-equal
			return true;
		}

		_status = _pid.set_period(dt, &_error);

		if (_status != hybrid::Status::Ok) {
			return false;
		}

		_dt = dt;
		_rate_hz = 1.f / dt;
		return true;
	}

	bool apply(const HybridRateConfigF32 &c)
	{
		_status = _pid.ready() ? _pid.set_config(c, &_error) : _pid.init(c, _rate_hz, &_error);

		if (_status == hybrid::Status::Ok) {
			_config = c;
			return true;
		}

		return false;
	}

	hybrid::RatePid<float> _pid;
	HybridRateConfigF32 _config{}; ///< the config in force in the core
	float _dt{0.f};                ///< the dt the core's rate came from (0: none yet)
	float _rate_hz{kInitialRateHz};
	uint8_t _saturation_positive{0}; ///< HYBRID_AXIS_* bits
	uint8_t _saturation_negative{0};
	hybrid::Status _status{hybrid::Status::NotInitialized};
	hybrid::Status _update_status{hybrid::Status::Ok};
	HybridConfigError _error{};
	HybridRateOutputF32 _out{};
};
