/* PX4's AttitudeControl and our drop-in side by side at delta = 0, on random inputs: the
 * claim "delta 0 is PX4's law" beyond PX4's three fixed cases. Built by scripts/px4-tests.sh
 * against a PX4 checkout: PX4's class is compiled here under another name (its header and
 * .cpp from the checkout, never copied into this repository).
 *
 * Each case: gains in [0, 10) x [0, 10) x [0, 5), a yaw weight of 1, 0 or uniform in [0, 1),
 * rate limits in [0, 10), a random setpoint and attitude (every 7th case within 0.6 deg of
 * the antipode of the setpoint, the hybrid's hard case), a yaw-speed feed-forward on every
 * 3rd case. Reports the largest difference. Fails on a component of opposite sign, or one
 * over PX4's test tolerance (1e-4 rad/s) where the yaw weight is above 0.05 and the error is
 * more than about 1 deg from 180 deg (|eta_e| >= 0.01). The two exceptions are where both
 * computations are ill-conditioned and float rounding decides: below w = 0.05 PX4 divides the
 * yaw gain by the weight, and near 180 deg the reduced attitude's shortest arc and the yaw
 * weighting's acos/asin amplify it. They are counted and printed. */

#define AttitudeControl Px4AttitudeControl
#include <AttitudeControl.cpp> // PX4's class, from -I <PX4>/src/modules/mc_att_control/AttitudeControl
#undef AttitudeControl
#include "../AttitudeControl.hpp"

#include <cmath>
#include <cstdio>
#include <random>

using namespace matrix;

int main()
{
	const long cases = 200000;
	const float tolerance = 1e-4f; // PX4's own test tolerance
	std::mt19937 rng(1);
	std::normal_distribution<float> normal(0.f, 1.f);
	std::uniform_real_distribution<float> uniform(0.f, 1.f);
	double worst = 0.0;
	double worst_weighted = 0.0;
	long over = 0;      // over the tolerance, yaw weight > 0.05
	long over_far = 0;  // of those, with |eta_e| >= 0.01
	long opposite = 0;

	for (long k = 0; k < cases; k++) {
		Px4AttitudeControl px4;
		::AttitudeControl ours;
		const Vector3f gain(uniform(rng) * 10.f, uniform(rng) * 10.f, uniform(rng) * 5.f);
		const float weight = (k % 4 == 0) ? 1.f : ((k % 4 == 1) ? 0.f : uniform(rng));
		const Vector3f limit(uniform(rng) * 10.f, uniform(rng) * 10.f, uniform(rng) * 10.f);
		px4.setProportionalGain(gain, weight);
		ours.setProportionalGain(gain, weight);
		px4.setRateLimit(limit);
		ours.setRateLimit(limit);
		Quatf qd(normal(rng), normal(rng), normal(rng), normal(rng));
		Quatf q(normal(rng), normal(rng), normal(rng), normal(rng));
		q.normalize();

		if (k % 7 == 0) {
			q = qd;
			q.normalize();
			q = -q;
			q = q * Quatf(AxisAnglef(Vector3f(normal(rng), normal(rng), normal(rng)) * 0.01f));
		}

		const float yawspeed = (k % 3 == 0) ? normal(rng) : 0.f;
		px4.setAttitudeSetpoint(qd, yawspeed);
		ours.setAttitudeSetpoint(qd, yawspeed);
		const Vector3f a = px4.update(q);
		const Vector3f b = ours.update(q);

		for (size_t i = 0; i < 3; i++) {
			const double d = std::fabs(static_cast<double>(a(i)) - static_cast<double>(b(i)));
			worst = std::fmax(worst, d);

			if (weight > 0.05f) {
				worst_weighted = std::fmax(worst_weighted, d);
				if (d > tolerance) {
					over++;
					over_far += std::fabs(ours.lastOutput().q_e[0]) >= 0.01f;
				}
				opposite += (a(i) > tolerance && b(i) < -tolerance) || (a(i) < -tolerance && b(i) > tolerance);
			}
		}
	}

	std::printf("compare_with_px4: %ld random cases, delta 0: largest |px4 - ours| %.3g rad/s "
		    "(%.3g with yaw weight > 0.05); %ld of %ld components over %.0e, all within 1 deg "
		    "of 180 deg but %ld; %ld of opposite sign\n",
		    cases, worst, worst_weighted, over, 3 * cases, static_cast<double>(tolerance), over_far,
		    opposite);
	return (over_far == 0 && opposite == 0) ? 0 : 1;
}
