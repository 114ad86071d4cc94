"""Learn an attitude law with the cross-entropy method (numpy only), then meet the baseline
and the hybrid in a bundled campaign and a margin search with adversarial noise.

The policy is a PD law on the measured error quaternion with a hysteretic sign (the shape of
the thesis' hybrid laws), five numbers: roll/pitch and yaw attitude gains, roll/pitch and
yaw damping, and the hysteresis half-width delta. CEM searches them on two vectorized
environments at once, the thesis' yaw flip under uniform noise (yaw180_noise) and the
adversarial-noise flip (adversarial_noise), all candidates and seeds as lanes of one
engine per environment: one numpy call per tick for every vehicle.

    python examples/python/learn_cem.py [--generations 30] [--population 48] [--seeds 8]
"""

import argparse
import time

import numpy as np

import hybrid_attitude as ha
from hybrid_attitude._core import VecEnv


def error_quaternion(q_d, q):
    """q_e = q_d^-1 q for (N, 4) arrays [w, x, y, z]."""
    w1, v1, w2, v2 = q_d[:, 0], -q_d[:, 1:], q[:, 0], q[:, 1:]
    eta = w1 * w2 - np.sum(v1 * v2, axis=1)
    eps = w1[:, None] * v2 + w2[:, None] * v1 + np.cross(v1, v2)
    return eta, eps


def moments(params, eta, eps, gyro, h):
    """The policy: u = -h Kp eps - Kd omega, h flipped when h eta < -delta; params (N, 5)."""
    kp = np.exp(params[:, [0, 0, 1]])
    kd = np.exp(params[:, [2, 2, 3]])
    delta = np.clip(params[:, 4], 0.0, 0.9)
    h[h * eta < -delta] *= -1.0
    return np.clip(-kp * h[:, None] * eps - kd * gyro, -1.0, 1.0)


class Learned:
    """The learned law as an external controller (level moments) for campaigns."""

    level = "moments"
    label = "learned"

    def __init__(self, params):
        self.params = np.asarray(params, dtype=np.float64)

    def reset(self, info):
        self.h = np.ones(info["n"])
        self.p = np.tile(self.params, (info["n"], 1))

    def step(self, obs):
        eta, eps = error_quaternion(obs["q_d"], obs["q"])
        return moments(self.p, eta, eps, obs["gyro"], self.h)


def episode_returns(env, params, seed):
    """One episode of every lane with its row of params; the returns."""
    obs = env.reset(seed, copy=False)
    n = env.num_envs
    h = np.ones(n)
    total = np.zeros(n)
    done = np.zeros(n, dtype=bool)
    while not done.all():
        eta, eps = obs[:, 0], obs[:, 1:4]  # the controller observation: q_e, gyro, omega_d
        u = moments(params, eta, eps, obs[:, 4:7], h)
        obs, r, te, tr = env.step(u, copy=False)
        total += np.where(done, 0.0, r)
        done |= te | tr
    return total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=30)
    ap.add_argument("--population", type=int, default=48)
    ap.add_argument("--seeds", type=int, default=8, help="episodes per candidate and scenario")
    ap.add_argument("--campaign-seeds", type=int, default=100)
    ap.add_argument("--margin-seeds", type=int, default=8)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    pop, seeds = args.population, args.seeds
    n = pop * seeds
    envs = [VecEnv(name, n, level="moments", max_rate_rad_s=30.0) for name in ("yaw180_noise", "adversarial_noise")]
    # log kp_rp, log kp_y, log kd_rp, log kd_y, delta: a deliberately poor start
    mean = np.array([np.log(0.2), np.log(0.2), np.log(0.02), np.log(0.02), 0.0])
    std = np.array([1.0, 1.0, 1.0, 1.0, 0.3])
    elite = max(2, pop // 5)
    t0 = time.perf_counter()
    steps = 0
    for g in range(args.generations):
        cand = mean + std * rng.standard_normal((pop, 5))
        lanes = np.repeat(cand, seeds, axis=0)
        score = np.zeros(pop)
        for k, env in enumerate(envs):
            ret = episode_returns(env, lanes, seed=1000 * g + 100 * k)
            score += ret.reshape(pop, seeds).mean(axis=1)
            steps += n * int(round(env.duration_s / env.dt))
        best = np.argsort(score)[-elite:]
        mean = cand[best].mean(axis=0)
        std = cand[best].std(axis=0) + 0.02
        print(
            f"generation {g + 1:2d}: best return {score[best[-1]]:8.3f}, mean of elite "
            f"{score[best].mean():8.3f}, delta {mean[4]:.3f}"
        )
    train_s = time.perf_counter() - t0
    kp = np.exp(mean[:2])
    kd = np.exp(mean[2:4])
    print(
        f"\ntrained in {train_s:.1f} s ({steps / train_s / 1e6:.2f} M vehicle plant-steps/s): "
        f"kp = ({kp[0]:.3f}, {kp[1]:.3f}), kd = ({kd[0]:.4f}, {kd[1]:.4f}), "
        f"delta = {np.clip(mean[4], 0, 0.9):.3f}"
    )
    learned = Learned(mean)

    result = ha.run_campaign("yaw180_seeds", seeds=args.campaign_seeds, external=learned)
    s = result.summary_dict()
    print(f"\nyaw180_seeds, {args.campaign_seeds} seeds per controller:")
    print(f"{'controller':<10} {'success':>8} {'settle median [s]':>18} {'jumps mean':>11}")
    for i, c in enumerate(s["controller"]):
        print(f"{c:<10} {s['success_rate'][i]:8.2f} {s['settle_median_s'][i]:18.3f} {s['jumps_mean'][i]:11.2f}")

    margins = {
        "name": "cem_margins",
        "description": "noise and adversarial-noise margins on the ANT-X yaw flip",
        "scenario": "yaw180_noise",
        "seeds": args.margin_seeds,
        "success": {"within_deg": 10, "by_s": 2.5},
        "margins": [
            {"name": "noise", "parameter": "noise.attitude.sigma", "from": 0.0, "to": 0.4,
             "resolution": 0.005, "unit": "-"},
            {"name": "adversarial", "parameter": "noise.attitude.alpha", "from": 0.0, "to": 0.5,
             "resolution": 0.005, "unit": "-",
             "overrides": {"noise.attitude": {"kind": "adversarial", "lambda_s": 0.1}}},
        ],
    }
    m = ha.margins(margins, external=learned)
    print(f"\nmargins, {args.margin_seeds} seeds: median [p10, p90]")
    print(m.table)


if __name__ == "__main__":
    main()
