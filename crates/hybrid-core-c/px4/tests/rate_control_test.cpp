/* Our gtest suite for the RateControl drop-in (../lib/rate_control/rate_control.hpp).
 *
 * PX4 v1.15.2's rate_control_test.cpp has one case, the all-zero case, restated first. Then
 * the law against hand-computed values: the P, I, D and FF terms, the integrator's
 * anti-windup on the allocator's saturation flags, its fade with the rate error and its
 * limit, a changing dt, dt = 0 and other unusable dt, resetIntegral (all axes and one),
 * refused gains and held NaN inputs.
 *
 * Hand-computed values (float64, compared within 1e-7 unless said): gains P (.15, .15, .2),
 * I (.2, .2, .1), D (.003, .003, 0), FF (.1, .1, .1), limit .3; rate (.1, -.2, .3), setpoint
 * (.5, .5, -.5), angular acceleration (10, -20, 5), dt .004:
 *   e = (.4, .7, -.8); P e = (.06, .105, -.16); -D a = (-.03, .06, 0); FF sp = (.05, .05, -.05);
 *   torque = (.08, .215, -.21);
 *   fade f = 1 - (e / 400 deg/s)^2 = (.9967172, .9899464, .9868688);
 *   integrator step f I e dt = (3.1894950e-4, 5.5436999e-4, -3.1579801e-4). */

#include <gtest/gtest.h>

#include <lib/rate_control/rate_control.hpp>

#include <cmath>

using namespace matrix;

namespace
{

const Vector3f kRate(.1f, -.2f, .3f);
const Vector3f kSetpoint(.5f, .5f, -.5f);
const Vector3f kAccel(10.f, -20.f, 5.f);
const Vector3f kStep(3.1894950e-4f, 5.5436999e-4f, -3.1579801e-4f); // f I e dt at dt = .004

RateControl handComputedPid()
{
	RateControl pid;
	pid.setPidGains(Vector3f(.15f, .15f, .2f), Vector3f(.2f, .2f, .1f), Vector3f(.003f, .003f, 0.f));
	pid.setFeedForwardGain(Vector3f(.1f, .1f, .1f));
	pid.setIntegratorLimit(Vector3f(.3f, .3f, .3f));
	EXPECT_EQ(pid.lastStatus(), hybrid::Status::Ok);
	return pid;
}

/// Only an integrator: P, D, FF zero, I = 1, limit 10.
RateControl integratorOnly()
{
	RateControl pid;
	pid.setPidGains(Vector3f(), Vector3f(1.f, 1.f, 1.f), Vector3f());
	pid.setIntegratorLimit(Vector3f(10.f, 10.f, 10.f));
	return pid;
}

void expectNear(const Vector3f &a, const Vector3f &b, float tolerance)
{
	for (int i = 0; i < 3; i++) {
		EXPECT_NEAR(a(i), b(i), tolerance) << "axis " << i;
	}
}

} // namespace

// PX4 AllZeroCase: everything zero (dt 0 too) gives zero torque.
TEST(RateControlPx4Case, AllZeroCase)
{
	RateControl rate_control;
	const Vector3f torque = rate_control.update(Vector3f(), Vector3f(), Vector3f(), 0.f, false);
	EXPECT_EQ(torque, Vector3f());
}

// torque = P e + i - D a + FF sp, with the integrator from before the call.
TEST(RateControlLaw, TermsMatchHandComputedValues)
{
	RateControl pid = handComputedPid();
	const Vector3f first = pid.update(kRate, kSetpoint, kAccel, .004f, false);
	expectNear(first, Vector3f(.08f, .215f, -.21f), 1e-7f);

	const HybridRateOutputF32 &out = pid.lastOutput();
	expectNear(Vector3f(out.p[0], out.p[1], out.p[2]), Vector3f(.06f, .105f, -.16f), 1e-7f);
	expectNear(Vector3f(out.i[0], out.i[1], out.i[2]), Vector3f(), 0.f);
	expectNear(Vector3f(out.d[0], out.d[1], out.d[2]), Vector3f(-.03f, .06f, 0.f), 1e-7f);
	expectNear(Vector3f(out.ff[0], out.ff[1], out.ff[2]), Vector3f(.05f, .05f, -.05f), 1e-7f);

	expectNear(pid.getIntegral(), kStep, 1e-9f);

	const Vector3f second = pid.update(kRate, kSetpoint, kAccel, .004f, false);
	expectNear(second, first + kStep, 1e-7f);
	expectNear(pid.getIntegral(), kStep * 2.f, 1e-9f);
}

// landed freezes the integrator (not reset); the torque still uses it.
TEST(RateControlLaw, LandedFreezesTheIntegrator)
{
	RateControl pid = handComputedPid();
	pid.update(kRate, kSetpoint, kAccel, .004f, false);
	const Vector3f torque = pid.update(kRate, kSetpoint, kAccel, .004f, true);
	expectNear(torque, Vector3f(.08f, .215f, -.21f) + kStep, 1e-7f);
	expectNear(pid.getIntegral(), kStep, 1e-9f);
}

// Anti-windup: a positively saturated axis does not integrate a positive error (a negative
// one still unwinds it), a negatively saturated one the reverse; the flags act on the
// integrator only, not on the torque; setSaturationStatus replaces all flags; axis >= 3 is
// ignored.
TEST(RateControlLaw, SaturationFlagsStopWindup)
{
	RateControl pid = integratorOnly();
	pid.setPositiveSaturationFlag(0, true);
	pid.setNegativeSaturationFlag(1, true);
	pid.setPositiveSaturationFlag(3, true); // ignored
	pid.setNegativeSaturationFlag(7, true); // ignored
	// errors (+.1, -.1, +.1) at dt 1: f = 1 - (.1 / 6.98)^2 = .99979
	const float f = 1.f - std::pow(.1f / (400.f * 3.14159265f / 180.f), 2.f);
	pid.update(Vector3f(), Vector3f(.1f, -.1f, .1f), Vector3f(), 1.f, false);
	expectNear(pid.getIntegral(), Vector3f(0.f, 0.f, .1f * f), 1e-7f);

	// The other direction still integrates on the saturated axes.
	pid.update(Vector3f(), Vector3f(-.1f, .1f, 0.f), Vector3f(), 1.f, false);
	expectNear(pid.getIntegral(), Vector3f(-.1f * f, .1f * f, .1f * f), 1e-7f);

	// Replace all flags: only yaw positive now.
	pid.setSaturationStatus(Vector3<bool>(false, false, true), Vector3<bool>(false, false, false));
	pid.update(Vector3f(), Vector3f(.1f, -.1f, .1f), Vector3f(), 1.f, false);
	expectNear(pid.getIntegral(), Vector3f(0.f, 0.f, .1f * f), 1e-7f);
}

// The integrator is clamped to its limit; its gain fades with the rate error, to 0 at
// 400 deg/s (and .75 at 200 deg/s).
TEST(RateControlLaw, IntegratorLimitAndFade)
{
	RateControl pid = integratorOnly();
	pid.setIntegratorLimit(Vector3f(.3f, 10.f, 10.f));
	const float r200 = 200.f * 3.14159265f / 180.f;
	const float r400 = 400.f * 3.14159265f / 180.f;
	pid.update(Vector3f(), Vector3f(1.f, r200, r400), Vector3f(), 1.f, false);
	const Vector3f i = pid.getIntegral();
	EXPECT_FLOAT_EQ(i(0), .3f);
	EXPECT_NEAR(i(1), .75f * r200, 1e-5f);
	EXPECT_NEAR(i(2), 0.f, 1e-5f);
}

// A changed dt moves the core to that period: the integrator step scales with it.
TEST(RateControlLaw, DtChangesScaleTheIntegratorStep)
{
	RateControl pid = handComputedPid();
	pid.update(kRate, kSetpoint, kAccel, .004f, false);
	EXPECT_FLOAT_EQ(pid.rateHz(), 250.f);
	pid.update(kRate, kSetpoint, kAccel, .002f, false);
	EXPECT_FLOAT_EQ(pid.rateHz(), 500.f);
	expectNear(pid.getIntegral(), kStep * 1.5f, 1e-9f);
	pid.update(kRate, kSetpoint, kAccel, .004f, false);
	expectNear(pid.getIntegral(), kStep * 2.5f, 1e-9f);
	EXPECT_EQ(pid.lastStatus(), hybrid::Status::Ok);
}

// dt = 0 (PX4: the step is multiplied by 0), dt < 0, NaN or infinite: the integrator is
// frozen for that call; the torque is still P e + i - D a + FF.
TEST(RateControlLaw, UnusableDtFreezesTheIntegrator)
{
	RateControl pid = handComputedPid();
	pid.update(kRate, kSetpoint, kAccel, .004f, false);
	const float bad_dt[] = {0.f, -.004f, NAN, INFINITY};

	for (float dt : bad_dt) {
		SCOPED_TRACE(dt);
		const Vector3f torque = pid.update(kRate, kSetpoint, kAccel, dt, false);
		expectNear(torque, Vector3f(.08f, .215f, -.21f) + kStep, 1e-7f);
		expectNear(pid.getIntegral(), kStep, 1e-9f);
		EXPECT_EQ(pid.lastUpdateStatus(), hybrid::Status::Ok);
	}

	EXPECT_FLOAT_EQ(pid.rateHz(), 250.f); // the last usable dt's rate is still in force
	pid.update(kRate, kSetpoint, kAccel, .004f, false);
	expectNear(pid.getIntegral(), kStep * 2.f, 1e-9f);
}

// resetIntegral() zeroes every axis and keeps the saturation flags (as PX4's does).
TEST(RateControlLaw, ResetIntegralKeepsTheFlags)
{
	RateControl pid = integratorOnly();
	pid.update(Vector3f(), Vector3f(.1f, .2f, .3f), Vector3f(), 1.f, false);
	pid.setPositiveSaturationFlag(0, true);
	pid.resetIntegral();
	EXPECT_EQ(pid.getIntegral(), Vector3f());
	pid.update(Vector3f(), Vector3f(.1f, 0.f, 0.f), Vector3f(), 1.f, false);
	EXPECT_EQ(pid.getIntegral()(0), 0.f); // still saturated positive
}

// resetIntegral(axis) zeroes that axis only: the others come back bit for bit, and the
// gains, the rate and the flags are those of before (the next step is the usual one).
TEST(RateControlLaw, ResetOneAxisKeepsTheOthersExactly)
{
	for (size_t axis = 0; axis < 3; axis++) {
		SCOPED_TRACE(axis);
		RateControl pid = handComputedPid();
		pid.update(kRate, kSetpoint, kAccel, .004f, false);
		pid.update(kRate, kSetpoint, kAccel, .004f, false);
		pid.setNegativeSaturationFlag(2, true);
		const Vector3f before = pid.getIntegral();

		pid.resetIntegral(axis);
		const Vector3f after = pid.getIntegral();

		for (size_t k = 0; k < 3; k++) {
			if (k == axis) {
				EXPECT_EQ(after(k), 0.f);
				EXPECT_FALSE(std::signbit(after(k)));

			} else {
				EXPECT_EQ(after(k), before(k)); // exact
			}
		}

		EXPECT_FLOAT_EQ(pid.rateHz(), 250.f);
		const Vector3f torque = pid.update(kRate, kSetpoint, kAccel, .004f, false);
		expectNear(torque, Vector3f(.08f, .215f, -.21f) + after, 1e-7f);
		// Roll and pitch step as usual; yaw's negative error is blocked by its negative flag.
		const Vector3f expected = after + Vector3f(kStep(0), kStep(1), 0.f);
		expectNear(pid.getIntegral(), expected, 1e-9f);
	}

	RateControl pid = handComputedPid();
	pid.update(kRate, kSetpoint, kAccel, .004f, false);
	const Vector3f before = pid.getIntegral();
	pid.resetIntegral(3); // ignored
	EXPECT_EQ(pid.getIntegral()(0), before(0));
	EXPECT_EQ(pid.getIntegral()(2), before(2));
}

// A gain or limit our core refuses (negative, NaN) keeps the last accepted ones, and says so.
TEST(RateControlLaw, RefusedGainsKeepTheLastConfig)
{
	RateControl pid = handComputedPid();
	pid.setPidGains(Vector3f(-.15f, .15f, .2f), Vector3f(.2f, .2f, .1f), Vector3f(.003f, .003f, 0.f));
	EXPECT_EQ(pid.lastStatus(), hybrid::Status::InvalidConfig);
	EXPECT_STREQ(pid.lastError().field, "rate.gain_p");
	EXPECT_EQ(pid.lastError().axis, 0);
	pid.setIntegratorLimit(Vector3f(.3f, NAN, .3f));
	EXPECT_EQ(pid.lastStatus(), hybrid::Status::InvalidConfig);
	pid.setFeedForwardGain(Vector3f(-1.f, 0.f, 0.f));
	EXPECT_EQ(pid.lastStatus(), hybrid::Status::InvalidConfig);

	const Vector3f torque = pid.update(kRate, kSetpoint, kAccel, .004f, false);
	expectNear(torque, Vector3f(.08f, .215f, -.21f), 1e-7f);
	expectNear(pid.getIntegral(), kStep, 1e-9f);
}

// A NaN rate, setpoint or acceleration holds the previous torque (never NaN) and freezes
// the integrator.
TEST(RateControlLaw, NanInputsAreHeld)
{
	RateControl pid = handComputedPid();
	const Vector3f good = pid.update(kRate, kSetpoint, kAccel, .004f, false);
	const Vector3f bad[] = {Vector3f(NAN, 0.f, 0.f), Vector3f(0.f, INFINITY, 0.f)};

	for (const Vector3f &v : bad) {
		const Vector3f torques[] = {pid.update(v, kSetpoint, kAccel, .004f, false),
					    pid.update(kRate, v, kAccel, .004f, false),
					    pid.update(kRate, kSetpoint, v, .004f, false)};

		for (const Vector3f &t : torques) {
			for (int i = 0; i < 3; i++) {
				EXPECT_FALSE(std::isnan(t(i)));
				EXPECT_EQ(t(i), good(i));
			}
		}

		EXPECT_EQ(pid.lastUpdateStatus(), hybrid::Status::InputFault);
		expectNear(pid.getIntegral(), kStep, 1e-9f);
	}
}

#ifdef HYBRID_PX4_HAVE_RATE_CTRL_STATUS
// With PX4's uORB header on the include path: the integrator goes into the status message.
TEST(RateControlLaw, RateControlStatusCarriesTheIntegrator)
{
	RateControl pid = handComputedPid();
	pid.update(kRate, kSetpoint, kAccel, .004f, false);
	rate_ctrl_status_s status{};
	pid.getRateControlStatus(status);
	EXPECT_NEAR(status.rollspeed_integ, kStep(0), 1e-9f);
	EXPECT_NEAR(status.pitchspeed_integ, kStep(1), 1e-9f);
	EXPECT_NEAR(status.yawspeed_integ, kStep(2), 1e-9f);
}
#endif
