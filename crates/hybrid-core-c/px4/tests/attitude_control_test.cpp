/* Our gtest suite for the AttitudeControl drop-in (../AttitudeControl.hpp).
 *
 * 1. PX4 v1.15.2's AttitudeControlTest.cpp, case by case, restated in our own code (its
 *    inputs and expected values are facts; its file is not copied): the all-zero case, the
 *    convergence test over PX4's 8 quaternions (all 64 ordered pairs on one controller, the
 *    measured quaternion's sign flipped every step, stop when the rate norm stops shrinking,
 *    then state == goal within 1e-4 and i > 0) and the yaw-weight scaling case.
 *    (a) delta = 0 (PX4's sign): every case passes.
 *    (b) delta = 0.11 (the hybrid): the same cases; every pair converges (three take a few
 *        more updates: asserted below with the reason), and a setpoint handed over as -q_d
 *        changes nothing.
 * 2. What the hybrid promises instead: noise across eta_e = 0 near a 180 deg error does not
 *    switch h (the baseline's command flips); past -delta h jumps once; delta = 0 gives
 *    hand-computed values; NaN inputs are held.
 * 3. The drop-in's own decisions: refused gains keep the last config, PX4's constrain
 *    semantics for zero or negative rate limits, the yaw weight clamped to [0, 1].
 *
 * Built by tests/px4_dropin.rs with our matrix header (and by scripts/px4-tests.sh against
 * PX4's matrix library), -std=c++17 -Wall -Wextra -Werror. */

#include <gtest/gtest.h>

#include <AttitudeControl.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <utility>

using namespace matrix;

namespace
{

constexpr float kThesisDelta = 0.11f;
constexpr float kPi = 3.14159265358979f;

/// PX4's eight test attitudes (AttitudeControlTest.cpp), in its order.
Quatf px4Quaternion(int index)
{
	switch (index) {
	case 1: return Quatf(0, 1, 0, 0);
	case 2: return Quatf(0, 0, 1, 0);
	case 3: return Quatf(0, 0, 0, 1);
	case 4: return Quatf(0.698f, 0.024f, -0.681f, -0.220f);
	case 5: return Quatf(-0.820f, -0.313f, 0.225f, -0.423f);
	case 6: return Quatf(0.599f, -0.172f, 0.755f, -0.204f);
	case 7: return Quatf(0.216f, -0.662f, 0.290f, -0.656f);
	default: return Quatf();
	}
}

constexpr int kInputs = 8;

Quatf yaw(float angle) { return Quatf(std::cos(angle / 2.f), 0, 0, std::sin(angle / 2.f)); }
Quatf roll(float angle) { return Quatf(std::cos(angle / 2.f), std::sin(angle / 2.f), 0, 0); }

/// PX4's convergence fixture: gains (.5, .6, .3), yaw weight .4, limits 100 rad/s.
void configureLikePx4Fixture(AttitudeControl &control, float delta)
{
	control.setProportionalGain(Vector3f(.5f, .6f, .3f), .4f);
	control.setRateLimit(Vector3f(100.f, 100.f, 100.f));
	control.setHysteresis(delta);
	ASSERT_EQ(control.lastStatus(), hybrid::Status::Ok);
}

struct ConvergenceRun {
	bool at_goal;   ///< canonical(state) == canonical(goal) within 1e-4 (matrix operator==)
	int i;          ///< PX4's countdown when the loop stopped (0: the 100-step timeout)
	int updates;    ///< update() calls
	uint32_t jumps; ///< jumps of h during the run
	int8_t h_in;    ///< h when the run started
	float eta_start; ///< eta_e of the first update
};

/// PX4's checkConvergence(), restated: the rate setpoint is applied as a rotation vector
/// (dt = 1) in the body frame, the measured quaternion's sign is flipped after every step,
/// and the loop stops as soon as the rate norm stops shrinking.
ConvergenceRun runConvergence(AttitudeControl &control, Quatf state, Quatf goal)
{
	state.normalize();
	goal.normalize();
	control.setAttitudeSetpoint(goal, 0.f);
	ConvergenceRun run{};
	run.h_in = control.getLogicVariable();
	const uint32_t jumps_before = control.getJumpCount();
	Vector3f previous(1000.f, 1000.f, 1000.f);
	int i;

	for (i = 100; i > 0; i--) {
		const Vector3f rate_setpoint = control.update(state);

		if (run.updates++ == 0) {
			run.eta_start = control.lastOutput().q_e[0];
		}

		state = state * Quatf(AxisAnglef(rate_setpoint));
		state = -state;

		if (rate_setpoint.norm() >= previous.norm()) {
			break;
		}

		previous = rate_setpoint;
	}

	run.i = i;
	run.at_goal = state.canonical() == goal.canonical();
	run.jumps = control.getJumpCount() - jumps_before;
	return run;
}

std::string pairName(int a, int b) { return "pair (" + std::to_string(a) + ", " + std::to_string(b) + ")"; }

} // namespace

// ---- 1. PX4's cases, at delta 0 and at the thesis' delta ----------------------------------

class Px4CaseAtDelta : public ::testing::TestWithParam<float>
{
};

INSTANTIATE_TEST_SUITE_P(BaselineAndHybrid, Px4CaseAtDelta, ::testing::Values(0.f, kThesisDelta));

// PX4 AllZeroCase: default gains and limits (zero), identity setpoint and attitude -> zero.
TEST_P(Px4CaseAtDelta, AllZeroCase)
{
	AttitudeControl control;
	control.setHysteresis(GetParam());
	const Vector3f rate_setpoint = control.update(Quatf());
	EXPECT_EQ(rate_setpoint, Vector3f());
	EXPECT_EQ(control.lastUpdateStatus(), hybrid::Status::Ok);
}

// PX4 YawWeightScaling: a pure 0.1 rad yaw setpoint with yaw gain 2.8 and weight .4 gives
// 2.8 / .4 * 2 sin(.4 * .05) = 0.279981 rad/s, which PX4 accepts as 0.28 within 1e-4; with
// weight 0 (the gain then not divided) there is no actuation at all, and no NaN.
TEST_P(Px4CaseAtDelta, YawWeightScaling)
{
	const float yaw_gain = 2.8f;
	const float yaw_sp = .1f;
	AttitudeControl control;
	control.setHysteresis(GetParam());
	control.setProportionalGain(Vector3f(6.5f, 6.5f, yaw_gain), .4f);
	control.setRateLimit(Vector3f(1000.f, 1000.f, 1000.f));
	control.setAttitudeSetpoint(yaw(yaw_sp), 0.f);

	Vector3f rate_setpoint = control.update(Quatf());
	EXPECT_EQ(Vector2f(rate_setpoint), Vector2f());
	EXPECT_NEAR(rate_setpoint(2), yaw_sp * yaw_gain, 1e-4f);
	EXPECT_NEAR(rate_setpoint(2), 0.2799813f, 1e-6f);

	control.setProportionalGain(Vector3f(6.5f, 6.5f, yaw_gain), 0.f);
	rate_setpoint = control.update(Quatf());
	EXPECT_EQ(rate_setpoint, Vector3f());
	EXPECT_FALSE(std::isnan(rate_setpoint(2)));
}

// (a) PX4 AttitudeControlConvergence at delta 0: all 64 ordered pairs, one controller reused
// across them (as PX4's fixture does), reach the goal before the timeout.
TEST(Px4Convergence, AllPairsConvergeWithPx4Sign)
{
	AttitudeControl control;
	configureLikePx4Fixture(control, 0.f);

	for (int a = 0; a < kInputs; a++) {
		for (int b = 0; b < kInputs; b++) {
			SCOPED_TRACE(pairName(a, b));
			const ConvergenceRun run = runConvergence(control, px4Quaternion(a), px4Quaternion(b));
			EXPECT_TRUE(run.at_goal);
			EXPECT_GT(run.i, 0);
		}
	}
}

// (b) The same 64 pairs at the thesis' delta = 0.11: all converge.
//
// PX4's test negates the measured quaternion after every step and so assumes a law that is
// invariant under q -> -q. The hybrid law is not, by design: u(-q, h) = -u(q, h). Outside its
// band (|eta_e| > delta) the flip puts (eta_e, h) in the jump set, h jumps, and
// u(-q, -h) = u(q, h): the run is the baseline's (or its mirror image). Inside the band h
// keeps its value (the memory that stops chattering near 180 deg) and the flipped
// measurement reverses the command for one step.
//
// Every pair still converges because every run leaves the band in its first step (the first
// command is 0.88 to 1.06 rad) and because the drop-in takes each new setpoint in the
// hemisphere of the one it used last (PX4 hands over q_d with an arbitrary sign). Without
// that alignment pair (4, 6) failed: it started at eta_e = -0.055 with h = +1, turned the
// long way, and the flip reversed the command before it left the band. Three pairs that
// start inside the band may turn the long way first and take a few more updates than the
// baseline: (6, 4) always; (7, 4) and (4, 7), which start near the band's edge, depending on
// float rounding (the matrix library, the math library behind the core).
TEST(Px4Convergence, HybridConvergesOnEveryPair)
{
	AttitudeControl baseline;
	AttitudeControl hybrid;
	configureLikePx4Fixture(baseline, 0.f);
	configureLikePx4Fixture(hybrid, kThesisDelta);
	std::set<std::pair<int, int>> failing;
	std::set<std::pair<int, int>> longer;
	int most_updates = 0;

	for (int a = 0; a < kInputs; a++) {
		for (int b = 0; b < kInputs; b++) {
			SCOPED_TRACE(pairName(a, b));
			const ConvergenceRun base = runConvergence(baseline, px4Quaternion(a), px4Quaternion(b));
			const ConvergenceRun run = runConvergence(hybrid, px4Quaternion(a), px4Quaternion(b));
			EXPECT_GT(run.i, 0);

			if (!run.at_goal) {
				failing.insert(std::make_pair(a, b));
				std::printf("delta 0.11 fails %s: h_in %+d, eta_e %.4f, %d update(s)\n", pairName(a, b).c_str(),
					    run.h_in, run.eta_start, run.updates);

			} else if (std::fabs(run.eta_start) < kThesisDelta) {
				// Started inside the band: may go the long way first. Which of these do is
				// decided near the band's edge by float rounding (PX4's matrix library or
				// ours, libm or the platform's sinf behind the core).
				EXPECT_LE(run.updates, base.updates + 8);

				if (run.updates != base.updates) {
					longer.insert(std::make_pair(a, b));
				}

			} else {
				// Outside the band: the baseline's run, a jump on every step after the first.
				EXPECT_EQ(run.updates, base.updates);
				EXPECT_GE(run.jumps + 1, static_cast<uint32_t>(run.updates));
			}

			most_updates = std::max(most_updates, base.updates);
		}
	}

	EXPECT_TRUE(failing.empty());
	// (6, 4) starts mid-band (eta_e = -0.055) and always goes the long way first.
	EXPECT_EQ(longer.count(std::make_pair(6, 4)), 1u);
	EXPECT_LE(longer.size(), 3u);
	EXPECT_EQ(most_updates, 67); // the baseline's longest run, as PX4's class
}

// The setpoint's sign: the same attitude handed over as -q_d (as PX4's Euler and matrix
// conversions may) gives the same command and no jump, inside the band too.
TEST(Px4Convergence, SetpointSignFlipChangesNothing)
{
	AttitudeControl hybrid;
	configureLikePx4Fixture(hybrid, kThesisDelta);
	Quatf goal = px4Quaternion(6);
	goal.normalize();
	hybrid.setAttitudeSetpoint(goal, 0.f);
	Quatf start = px4Quaternion(4);
	start.normalize();
	const Vector3f first = hybrid.update(start);
	const float eta = hybrid.lastOutput().q_e[0];
	EXPECT_LT(std::fabs(eta), kThesisDelta); // inside the band

	Quatf minus_goal = goal;
	minus_goal = -minus_goal;
	hybrid.setAttitudeSetpoint(minus_goal, 0.f);
	const Vector3f again = hybrid.update(start);
	EXPECT_EQ(again, first);
	EXPECT_EQ(hybrid.lastOutput().q_e[0], eta);
	EXPECT_EQ(hybrid.getJumpCount(), 0u);
}

// ---- 2. What the hybrid promises instead --------------------------------------------------

namespace
{

/// Yaw error pi + noise[k] about the identity setpoint, PX4's fixture gains.
struct NearFlipRun {
	int command_sign_changes;
	uint32_t jumps;
	int8_t h_last;
	float min_abs_yaw_rate;
};

NearFlipRun ditherAround180(float delta)
{
	AttitudeControl control;
	configureLikePx4Fixture(control, delta);
	control.setAttitudeSetpoint(Quatf(), 0.f);
	// eta_e = cos((pi + n) / 2) = -sin(n / 2): +-0.025 for n = -+0.05 rad, inside the band.
	const float noise[] = {0.05f, -0.05f, 0.03f, -0.04f, 0.05f, -0.02f, 0.01f, -0.05f, 0.04f, -0.03f};
	NearFlipRun out{0, 0, 0, 1e9f};
	float previous = 0.f;

	for (float n : noise) {
		const Vector3f r = control.update(yaw(kPi + n));
		EXPECT_LE(std::fabs(control.lastOutput().q_e[0]), 0.03f);

		if (previous != 0.f && (r(2) > 0.f) != (previous > 0.f)) {
			out.command_sign_changes++;
		}

		previous = r(2);
		out.min_abs_yaw_rate = std::fmin(out.min_abs_yaw_rate, std::fabs(r(2)));
	}

	out.jumps = control.getJumpCount();
	out.h_last = control.getLogicVariable();
	return out;
}

} // namespace

// (1) Near a 180 deg error, measurement noise that moves eta_e back and forth across 0
// inside the band does not switch h, and the yaw-rate command keeps one sign (about
// -0.88 rad/s: 2 * .75 * sin(.4 * pi / 2)); PX4's sign flips the command with every crossing.
TEST(HybridPromise, NoiseAcrossZeroInsideTheBandKeepsH)
{
	const NearFlipRun hybrid = ditherAround180(kThesisDelta);
	EXPECT_EQ(hybrid.jumps, 0u);
	EXPECT_EQ(hybrid.h_last, 1);
	EXPECT_EQ(hybrid.command_sign_changes, 0);
	EXPECT_GT(hybrid.min_abs_yaw_rate, 0.8f);

	const NearFlipRun baseline = ditherAround180(0.f);
	EXPECT_EQ(baseline.command_sign_changes, 9); // every one of the 9 crossings
	// The sign canonical() picks switches at each crossing (the first sample starts at
	// eta_e = +0.025: the setpoint is taken in the measured attitude's hemisphere).
	EXPECT_EQ(baseline.jumps, 9u);
	EXPECT_GT(baseline.min_abs_yaw_rate, 0.8f);
}

// (2) Sweeping the yaw error from pi - 0.3 to pi + 0.6 rad (eta_e from +0.149 to -0.296)
// with +-0.01 rad noise: h jumps exactly once, on the first sample with eta_e < -delta, the
// yaw command changes sign there (from going back through 180 deg to going on, now the short
// way), and dithering around the jump point does not jump back.
TEST(HybridPromise, PastMinusDeltaHJumpsOnce)
{
	AttitudeControl control;
	configureLikePx4Fixture(control, kThesisDelta);
	control.setAttitudeSetpoint(Quatf(), 0.f);
	int first_below = -1;
	int jump_sample = -1;
	int sign_changes = 0;
	float previous = 0.f;
	const int samples = 91;

	for (int k = 0; k < samples; k++) {
		const float noise = (k % 2 == 0) ? 0.01f : -0.01f;
		const Vector3f r = control.update(yaw(kPi - 0.3f + 0.01f * static_cast<float>(k) + noise));
		const float eta = control.lastOutput().q_e[0];

		if (first_below < 0 && eta < -kThesisDelta) {
			first_below = k;
		}

		if (control.lastOutput().jumped) {
			jump_sample = k;
		}

		if (previous != 0.f && (r(2) > 0.f) != (previous > 0.f)) {
			sign_changes++;
		}

		previous = r(2);
	}

	EXPECT_EQ(control.getJumpCount(), 1u);
	EXPECT_EQ(control.getLogicVariable(), -1);
	EXPECT_GE(first_below, 0);
	EXPECT_EQ(jump_sample, first_below);
	EXPECT_EQ(sign_changes, 1);
	EXPECT_GT(previous, 0.f);

	// Around the jump point (eta_e = -0.11 +- 0.01) h stays -1.
	const float at_jump = 2.f * std::acos(-kThesisDelta);

	for (int k = 0; k < 20; k++) {
		control.update(yaw(at_jump + ((k % 2 == 0) ? 0.02f : -0.02f)));
	}

	EXPECT_EQ(control.getJumpCount(), 1u);
	EXPECT_EQ(control.getLogicVariable(), -1);
}

// (3) delta = 0 is PX4's class: hand-computed first outputs on the convergence inputs
// (gains (.5, .6, .3), weight .4 so K_z = .75) and a few other cases. The 180 deg flips give
// 2 K sin(90 deg) on their axis, the yaw flip's angle scaled by the weight first:
// .75 * 2 sin(.4 * 90 deg) = 0.88168. A fresh hybrid (h = +1, eta_e = 0) gives the same.
TEST(HybridPromise, DeltaZeroGivesPx4sHandComputedValues)
{
	const float deltas[] = {0.f, kThesisDelta};

	for (float delta : deltas) {
		SCOPED_TRACE(delta);
		struct Case {
			int goal;
			Vector3f expected;
		};
		const Case cases[] = {{1, Vector3f(1.f, 0.f, 0.f)}, {2, Vector3f(0.f, 1.2f, 0.f)},
			{3, Vector3f(0.f, 0.f, 0.8816779f)}};

		for (const Case &c : cases) {
			AttitudeControl control;
			configureLikePx4Fixture(control, delta);
			control.setAttitudeSetpoint(px4Quaternion(c.goal), 0.f);
			const Vector3f r = control.update(Quatf());
			EXPECT_NEAR(r(0), c.expected(0), 1e-6f);
			EXPECT_NEAR(r(1), c.expected(1), 1e-6f);
			EXPECT_NEAR(r(2), c.expected(2), 1e-6f);
		}
	}

	AttitudeControl control;
	configureLikePx4Fixture(control, 0.f);

	// A 90 deg roll: tilt only, so the weight does not enter: .5 * 2 sin(45 deg) = 0.70711.
	control.setAttitudeSetpoint(roll(kPi / 2.f), 0.f);
	Vector3f r = control.update(Quatf());
	EXPECT_NEAR(r(0), 0.7071068f, 1e-6f);
	EXPECT_NEAR(r(1), 0.f, 1e-6f);
	EXPECT_NEAR(r(2), 0.f, 1e-6f);

	// Yaw-rate feed-forward about world down, in body axes: rolled 90 deg, world down is
	// body +y, so 1 rad/s of yaw speed is (0, 1, 0) with no attitude error.
	control.setAttitudeSetpoint(roll(kPi / 2.f), 1.f);
	r = control.update(roll(kPi / 2.f));
	EXPECT_NEAR(r(0), 0.f, 1e-6f);
	EXPECT_NEAR(r(1), 1.f, 1e-6f);
	EXPECT_NEAR(r(2), 0.f, 1e-6f);

	// A NaN yaw speed is skipped, as PX4 does (not a faulty setpoint).
	control.setAttitudeSetpoint(Quatf(), NAN);
	r = control.update(Quatf());
	EXPECT_EQ(r, Vector3f());
	EXPECT_EQ(control.lastUpdateStatus(), hybrid::Status::Ok);

	// adaptAttitudeSetpoint left-multiplies the stored setpoint: identity then a 90 deg roll.
	control.adaptAttitudeSetpoint(roll(kPi / 2.f));
	r = control.update(Quatf());
	EXPECT_NEAR(r(0), 0.7071068f, 1e-6f);
}

// (4) update never returns NaN: a NaN (or zero) measured quaternion or setpoint holds the
// previous rate setpoint, flags InputFault and leaves h and the jumps alone.
TEST(HybridPromise, NanInputsAreHeld)
{
	const float deltas[] = {0.f, kThesisDelta};

	for (float delta : deltas) {
		SCOPED_TRACE(delta);
		AttitudeControl control;
		configureLikePx4Fixture(control, delta);

		// Before any good tick, the held setpoint is zero.
		Vector3f r = control.update(Quatf(NAN, NAN, NAN, NAN));
		EXPECT_EQ(r, Vector3f());
		EXPECT_EQ(control.lastUpdateStatus(), hybrid::Status::InputFault);

		control.setAttitudeSetpoint(px4Quaternion(1), 0.f);
		const Vector3f good = control.update(roll(0.5f));
		EXPECT_EQ(control.lastUpdateStatus(), hybrid::Status::Ok);
		const int8_t h = control.getLogicVariable();
		const uint32_t jumps = control.getJumpCount();

		const Quatf bad[] = {Quatf(NAN, 0, 0, 0), Quatf(0, 0, 0, 0), Quatf(1, INFINITY, 0, 0)};

		for (const Quatf &q : bad) {
			r = control.update(q);
			EXPECT_EQ(control.lastUpdateStatus(), hybrid::Status::InputFault);

			for (int i = 0; i < 3; i++) {
				EXPECT_FALSE(std::isnan(r(i)));
				EXPECT_EQ(r(i), good(i));
			}
		}

		control.setAttitudeSetpoint(Quatf(NAN, 1, 0, 0), 0.f);
		r = control.update(roll(0.5f));
		EXPECT_EQ(control.lastUpdateStatus(), hybrid::Status::InputFault);
		EXPECT_EQ(r, good);
		EXPECT_EQ(control.getLogicVariable(), h);
		EXPECT_EQ(control.getJumpCount(), jumps);
	}
}

// ---- 3. The drop-in's own decisions -------------------------------------------------------

// A gain the core refuses (negative, NaN) keeps the last accepted gains, and says why.
TEST(DropIn, RefusedGainsKeepTheLastConfig)
{
	AttitudeControl control;
	configureLikePx4Fixture(control, 0.f);
	control.setAttitudeSetpoint(px4Quaternion(1), 0.f);

	control.setProportionalGain(Vector3f(.5f, -1.f, .3f), .4f);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::InvalidConfig);
	EXPECT_STREQ(control.lastError().field, "attitude.kp");
	EXPECT_EQ(control.lastError().axis, 1);
	char words[128];
	hybrid::message(control.lastError(), words, sizeof words);
	EXPECT_NE(std::string(words).find("attitude.kp[1]"), std::string::npos) << words;
	EXPECT_EQ(control.update(Quatf()), Vector3f(1.f, 0.f, 0.f)); // still K_x = .5

	control.setProportionalGain(Vector3f(NAN, .6f, .3f), .4f);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::InvalidConfig);
	control.setProportionalGain(Vector3f(.5f, .6f, .3f), NAN); // constrain keeps the NaN
	EXPECT_EQ(control.lastStatus(), hybrid::Status::InvalidConfig);
	EXPECT_EQ(control.update(Quatf()), Vector3f(1.f, 0.f, 0.f));

	control.setProportionalGain(Vector3f(.25f, .6f, .3f), .4f);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::Ok);
	EXPECT_EQ(control.update(Quatf()), Vector3f(.5f, 0.f, 0.f));
}

// PX4 constrains the yaw weight to [0, 1]: 2 acts as 1 (the plain law, 2.8 * 2 sin(.05) =
// 0.27988), -1 as 0 (no yaw actuation).
TEST(DropIn, YawWeightIsConstrained)
{
	AttitudeControl control;
	control.setRateLimit(Vector3f(1000.f, 1000.f, 1000.f));
	control.setAttitudeSetpoint(yaw(.1f), 0.f);
	control.setProportionalGain(Vector3f(6.5f, 6.5f, 2.8f), 2.f);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::Ok);
	EXPECT_NEAR(control.update(Quatf())(2), 0.2798833f, 1e-6f);
	control.setProportionalGain(Vector3f(6.5f, 6.5f, 2.8f), -1.f);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::Ok);
	EXPECT_EQ(control.update(Quatf()), Vector3f());
}

// Rate limits with PX4's constrain semantics: a zero limit (PX4's default) outputs 0, a
// positive one clamps, a NaN or infinite one does not clamp, and a negative one gives what
// PX4's constrain(v, -lim, lim) gives: for v = 1 and lim = -1, 1 < 1 fails and 1 > -1
// holds, so -1.
TEST(DropIn, RateLimitsFollowPx4Constrain)
{
	AttitudeControl control;
	control.setProportionalGain(Vector3f(.5f, .6f, .3f), .4f);
	control.setAttitudeSetpoint(px4Quaternion(1), 0.f); // roll flip: unclamped (1, 0, 0)
	EXPECT_EQ(control.update(Quatf()), Vector3f());     // limits zero by default
	EXPECT_EQ(control.lastStatus(), hybrid::Status::Ok);

	control.setRateLimit(Vector3f(.25f, 0.f, 0.f));
	EXPECT_EQ(control.update(Quatf()), Vector3f(.25f, 0.f, 0.f));
	control.setRateLimit(Vector3f(NAN, 0.f, 0.f));
	EXPECT_EQ(control.update(Quatf()), Vector3f(1.f, 0.f, 0.f));
	control.setRateLimit(Vector3f(INFINITY, 0.f, 0.f));
	EXPECT_EQ(control.update(Quatf()), Vector3f(1.f, 0.f, 0.f));
	control.setRateLimit(Vector3f(-1.f, 0.f, 0.f));
	EXPECT_EQ(control.update(Quatf()), Vector3f(-1.f, 0.f, 0.f));
}

// setHysteresis: 0 is PX4's sign, > 0 the hybrid; a negative or NaN delta is refused; h and
// the jump counter survive a change.
TEST(DropIn, SetHysteresis)
{
	AttitudeControl control;
	EXPECT_EQ(control.getHysteresis(), static_cast<float>(HYBRID_PX4_DEFAULT_DELTA));
	EXPECT_EQ(control.lastStatus(), hybrid::Status::Ok);

	configureLikePx4Fixture(control, kThesisDelta);
	EXPECT_EQ(control.getHysteresis(), kThesisDelta);
	control.setAttitudeSetpoint(Quatf(), 0.f);
	control.update(Quatf());         // level: the setpoint's hemisphere is set, eta_e = 1
	control.update(yaw(kPi + 0.5f)); // eta_e = -0.247 < -delta: one jump
	EXPECT_EQ(control.getLogicVariable(), -1);
	EXPECT_EQ(control.getJumpCount(), 1u);

	control.setHysteresis(-0.1f);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::InvalidConfig);
	control.setHysteresis(NAN);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::InvalidConfig);
	EXPECT_EQ(control.getHysteresis(), kThesisDelta);

	control.setHysteresis(0.f);
	EXPECT_EQ(control.lastStatus(), hybrid::Status::Ok);
	EXPECT_EQ(control.getHysteresis(), 0.f);
	EXPECT_EQ(control.getLogicVariable(), -1);
	EXPECT_EQ(control.getJumpCount(), 1u);
}
