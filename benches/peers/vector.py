"""Many vehicles per call, from Python (issue 25): our vectorized environment with a numpy
policy at N = 1, 64, 1024, 8192 vehicles, and RotorPy's single vehicle in the same run.

For each environment and N: the engine alone (`VecEnv.step` with a fixed action array,
`copy=False`), the numpy policy alone on the observation array, and the two together (what
a user's loop costs); vehicle plant-steps per second (N times the plant steps per control
tick over the wall time per tick) and the Python overhead per control tick (together minus
the engine alone). Medians over `--reps` timed blocks of `--ticks` ticks each, after one
untimed block. The policy is the PD law of `examples/python/learn_cem.py` (about ten numpy
operations on (N, 3) arrays) and the hysteresis update.

    bash benches/peers/run.sh --vector          # in the pinned venv, RotorPy included
    python benches/peers/vector.py --no-rotorpy  # any venv with hybrid_attitude installed
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np

from hybrid_attitude import VecEnv

SIZES = (1, 64, 1024, 8192)
ENVS = {
    # name: (scenario, plant steps per control tick)
    "AntxYawFlip (ANT-X attitude plant, moments)": ("yaw180_noise", 1),
    "QuadCircle (full quadrotor + PX4 position loop, moments)": ("antx_circle", 1),
}


def policy(obs, h):
    eta, eps, gyro = obs[:, 0], obs[:, 1:4], obs[:, 4:7]
    h[h * eta < -0.2] *= -1.0
    return np.clip(-0.5 * h[:, None] * eps - 0.05 * gyro, -1.0, 1.0)


def timed(fn, ticks, reps):
    fn(ticks)
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn(ticks)
        walls.append((time.perf_counter() - t0) / ticks)
    return statistics.median(walls)


def measure(scenario, n, ticks, reps):
    env = VecEnv(scenario, n, level="moments", overrides={"duration_s": 3600.0})
    obs = env.reset(0, copy=False)
    h = np.ones(n)
    fixed = np.zeros((n, 3))

    def engine(k):
        for _ in range(k):
            env.step(fixed, copy=False)

    def pol(k):
        for _ in range(k):
            policy(obs, h)

    def both(k):
        o = obs
        for _ in range(k):
            o = env.step(policy(o, h), copy=False)[0]

    return timed(engine, ticks, reps), timed(pol, ticks, reps), timed(both, ticks, reps)


def rotorpy_steps_per_s(reps):
    sys.path.insert(0, os.path.dirname(__file__))
    import compare  # the single-vehicle peer comparison's RotorPy run

    compare.rotorpy_once(1.0)
    walls = [compare.rotorpy_once(2.0)[0] for _ in range(reps)]
    return 2000 / statistics.median(walls)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=200)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--no-rotorpy", action="store_true")
    args = ap.parse_args()
    print(f"{platform.node()}: {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"numpy {np.__version__}")
    for title, (scenario, per_tick) in ENVS.items():
        print(f"\n{title}")
        print(f"{'N':>6} {'engine M/s':>11} {'engine+policy M/s':>18} {'tick [us]':>10} "
              f"{'policy [us]':>12} {'Python overhead [us]':>21}")
        for n in SIZES:
            ticks = max(20, min(args.ticks, 200_000 // n))
            e, p, b = measure(scenario, n, ticks, args.reps)
            rate = lambda t: n * per_tick / t / 1e6  # noqa: E731
            print(f"{n:>6} {rate(e):>11.2f} {rate(b):>18.2f} {b * 1e6:>10.1f} {p * 1e6:>12.1f} "
                  f"{(b - e) * 1e6:>21.1f}")
    if not args.no_rotorpy:
        print(f"\nRotorPy 3.0.0, one vehicle (SE3Control, Crazyflie, 1 kHz): "
              f"{rotorpy_steps_per_s(3):.0f} plant steps/s")


if __name__ == "__main__":
    main()
