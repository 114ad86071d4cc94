"""Peer comparison (issue 7, item 4): RotorPy vs hybrid-attitude on the same circle.

Run it through benches/peers/run.sh, which makes the pinned environment. Both simulators fly
a circle of radius 1 m at 1 rad/s for 10 s with the plant stepped at 1 kHz (10,000 steps
each), with velocity and acceleration feed-forward, and record every step:

- RotorPy 3.0.0: `SE3Control` (Lee's geometric controller, motor speeds at 1 kHz) on its
  Crazyflie (`crazyflie_params.quad_params`, `Multirotor` with its defaults: rotor dynamics
  `tau_m` = 72 ms, rotor drag and induced inflow on (`aero=True`), no parasitic drag since
  c_D = 0, `scipy.integrate.solve_ivp` RK45 over each 1 ms step), its `ThreeDCircularTraj`
  (frequency in Hz: 1/(2 pi) Hz is 1 rad/s; z radius 0 for a flat circle), started at rest on
  the circle's first point; the loop is `rotorpy.simulate.simulate` with the default sensors
  `Environment` makes (IMU, mocap, null estimator, no wind), as `Environment.run` calls it,
  without the plotting and animation that `run` adds.
- Ours: the full quadrotor (ANT-X quadrotor preset, 0.24 kg, motor lag 30 ms, no drag, fixed-step
  RK4 at 1 kHz) under PX4's position loop (100 Hz) and the hybrid kinematic cascade (attitude
  250 Hz, rate 1 kHz), via `hybrid_attitude.run(toml)`; the timed call parses the scenario,
  simulates, records every signal and returns the numpy arrays. Our circle starts with its
  1 s entry leg from the centre (`hold_s = 0`), then 9 s on the circle (`turns = 1.5` would
  end at 10.42 s, after the run).

Wall time is `time.perf_counter` around the simulation call only (objects built and imports
done before). Each simulator is run once untimed (warm-up), then `--reps-*` times, our runs
interleaved between RotorPy's so both see the same machine load; the headline is the median,
the best is printed too. Sanity: the RMS and largest distance to the
ideal circle (evaluated analytically, in each simulator's frame and phase) over t >= 1 s, the
mean radius, and the run's exit status; the script exits 1 if a run did not complete or strayed (RMS > 0.5 m).
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata as md
import os
import platform
import statistics
import sys
import time

import numpy as np

RADIUS_M = 1.0
RATE_RAD_S = 1.0
DURATION_S = 10.0
T_STEP_S = 0.001
SANITY_FROM_S = 1.0
SANITY_MAX_RMS_M = 0.5

# Our scenario: scenarios/antx_circle.toml's hybrid controller (PX4 default gains) on a
# 10 s run of the same circle, with feed-forward, at the same loop rates.
OURS_TOML = f"""
name = "peer_circle"
description = "Peer comparison: full quadrotor, hybrid kinematic cascade, 1 m circle at 1 rad/s, 10 s"
duration_s = {DURATION_S}
seed = 1
transient_s = {SANITY_FROM_S}

[rates]
plant_hz = {round(1 / T_STEP_S)}
rate_loop_hz = 1000
attitude_loop_hz = 250
position_loop_hz = 100

[plant]
kind = "quadrotor"

# 1 s entry leg from the centre at R w = 1 m/s, then the circle until the end of the run.
[trajectory]
kind = "circle"
position_ned_m = [0, 0, -1.5]
radius_m = {RADIUS_M}
angular_rate_rad_s = {RATE_RAD_S}
turns = 1.5
hold_s = 0.0
entry = "from_centre"
yaw_deg = 0
feed_forward = true

[[controllers]]
kind = "hybrid"
delta = 0.11
kp = [6.5, 6.5, 2.8]
yaw_weight = 0.4
rate_limit_rad_s = [3.8397, 3.8397, 3.4907]
rate_p = [0.15, 0.15, 0.2]
rate_i = [0.2, 0.2, 0.1]
rate_d = [0.003, 0.003, 0.0]
"""


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def loadavg() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "?"


def circle_error(t, xy, on_circle_xy, from_s):
    """RMS and max distance of `xy` (N, 2) to the ideal points `on_circle_xy`, mean radius."""
    m = t >= from_s - 1e-9
    e = np.linalg.norm(xy[m] - on_circle_xy[m], axis=1)
    return float(np.sqrt(np.mean(e**2))), float(e.max()), float(np.hypot(*xy[m].T).mean())


# ------------------------------------------------------------------------------ RotorPy


def rotorpy_setup():
    """Fresh RotorPy objects for one run (the controller and vehicle keep no state across
    runs, but the IMU and mocap draw from numpy's global RNG, seeded here)."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    np.random.seed(1)
    freq_hz = RATE_RAD_S / (2 * np.pi)  # ThreeDCircularTraj: omega = 2 pi freq
    traj = ThreeDCircularTraj(
        center=np.zeros(3),
        radius=np.array([RADIUS_M, RADIUS_M, 0.0]),
        freq=np.full(3, freq_hz),
    )
    hover = np.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"]))
    x0 = {
        "x": traj.update(0.0)["x"],  # (R, 0, 0), at rest, level, rotors at hover speed
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, hover),
    }
    vehicle = Multirotor(quad_params, initial_state=x0)  # aero=True, RK45 (its defaults)
    env = Environment(
        vehicle=vehicle,
        controller=SE3Control(quad_params),
        trajectory=traj,
        sim_rate=round(1 / T_STEP_S),
    )
    return env


def rotorpy_once(duration_s=DURATION_S):
    from rotorpy.simulate import simulate

    env = rotorpy_setup()
    # simulate() steps while t < t_final, accumulating t += t_step: half a step less than the
    # duration gives exactly duration / t_step steps (10.0 itself gives 10,001).
    t_final = duration_s - T_STEP_S / 2
    t0 = time.perf_counter()
    out = simulate(
        env.world,
        env.vehicle.initial_state,
        env.vehicle,
        env.controller,
        env.trajectory,
        env.wind_profile,
        env.imu,
        env.mocap,
        env.estimator,
        t_final,
        T_STEP_S,
        env.safety_margin,
        False,  # use_mocap: control on the true state, like ours
        terminate=False,  # run to the end
    )
    wall = time.perf_counter() - t0
    t, state = out[0], out[1]
    exit_status = out[8]
    return wall, t, state["x"], exit_status


def rotorpy_sanity(t, x, exit_status):
    ideal = RADIUS_M * np.stack([np.cos(RATE_RAD_S * t), np.sin(RATE_RAD_S * t)], axis=1)
    rms, emax, rad = circle_error(t, x[:, :2], ideal, SANITY_FROM_S)
    ok = exit_status.name == "TIMEOUT" and np.all(np.isfinite(x)) and rms <= SANITY_MAX_RMS_M
    return dict(steps=len(t) - 1, end_s=float(t[-1]),
                status=exit_status.name + (" (end)" if exit_status.name == "TIMEOUT" else ""), rms=rms,
                max=emax, radius=rad, z_dev=float(np.abs(x[:, 2]).max()), ok=bool(ok))


# ------------------------------------------------------------------------------ ours


def ours_once():
    import hybrid_attitude as ha

    t0 = time.perf_counter()
    runs = ha.run(OURS_TOML, controllers=["hybrid"])
    wall = time.perf_counter() - t0
    return wall, runs["hybrid"]


def ours_sanity(r):
    t, p = r.t, r.position
    # The circle starts after the 1 s entry leg: N = R cos(w (t - 1)), E = R sin(w (t - 1)).
    leg_s = 1.0 / RATE_RAD_S  # the entry leg: R at the circle's speed R w
    th = RATE_RAD_S * (t - leg_s)
    ideal = RADIUS_M * np.stack([np.cos(th), np.sin(th)], axis=1)
    rms, emax, rad = circle_error(t, p[:, :2], ideal, SANITY_FROM_S)
    ok = r.status == "completed" and np.all(np.isfinite(p)) and rms <= SANITY_MAX_RMS_M
    return dict(steps=len(t), end_s=float(r.end_s), status=r.status, rms=rms, max=emax,
                radius=rad, z_dev=float(np.abs(p[:, 2] + 1.5).max()),
                engine_rms=r.metrics.get("pos_err_rms_m"), ok=bool(ok))


# ------------------------------------------------------------------------------ main


def stats(walls):
    return statistics.median(walls), min(walls)


def fmt_s(x):
    return f"{x * 1e3:.2f} ms" if x < 1 else f"{x:.3f} s"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps-rotorpy", type=int, default=5, help="timed RotorPy runs (default 5)")
    ap.add_argument("--reps-ours", type=int, default=30, help="timed runs of ours (default 30)")
    ap.add_argument("--built-from", default="?", help="where our package was built from (run.sh)")
    args = ap.parse_args()
    if args.reps_rotorpy < 1 or args.reps_ours < 1:
        ap.error("repetitions must be at least 1")

    import hybrid_attitude

    print("peer comparison: 1 m circle at 1 rad/s, 10 s, plant at 1 kHz (10,000 steps)")
    print(f"date      {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}")
    print(f"machine   {cpu_model()}, {os.cpu_count()} cores, {platform.system()} "
          f"{platform.release()}")
    print(f"python    {platform.python_implementation()} {platform.python_version()}; "
          f"numpy {np.__version__}, scipy {md.version('scipy')}")
    print(f"packages  rotorpy {md.version('rotorpy')}, hybrid_attitude "
          f"{hybrid_attitude.__version__} (built from {args.built_from})")
    print(f"load avg  {loadavg()} (1/5/15 min) at start: other work on the machine skews "
          f"the figures")
    sys.stdout.flush()

    # Warm-ups (untimed): RotorPy's first call pays lazy imports and scipy set-up; ours the
    # first allocation of the recorder.
    rotorpy_once(duration_s=0.1)
    ours_once()

    # Interleaved, so that both see the same load if other work comes and goes: after each
    # RotorPy run, its share of our runs.
    rp_walls, rp_last, our_walls, our_last = [], None, [], None
    for i in range(args.reps_rotorpy):
        wall, t, x, st = rotorpy_once()
        rp_walls.append(wall)
        rp_last = (t, x, st)
        share = args.reps_ours * (i + 1) // args.reps_rotorpy - len(our_walls)
        for _ in range(share):
            w, r = ours_once()
            our_walls.append(w)
            our_last = r
        print(f"  rotorpy run {i + 1}/{args.reps_rotorpy}: {fmt_s(wall)}; ours so far: "
              f"{len(our_walls)} runs, median {fmt_s(statistics.median(our_walls))}"
              if our_walls else f"  rotorpy run {i + 1}/{args.reps_rotorpy}: {fmt_s(wall)}",
              file=sys.stderr)

    rp = rotorpy_sanity(*rp_last)
    us = ours_sanity(our_last)
    rp_med, rp_min = stats(rp_walls)
    us_med, us_min = stats(our_walls)

    print()
    print(f"{'':34} {'RotorPy SE3Control':>22} {'hybrid-attitude':>22}")
    rows = [
        ("vehicle", "Crazyflie 30 g", "ANT-X preset 240 g"),
        ("controller", "SE3 (Lee) @1 kHz", "PX4 pos + hybrid casc."),
        ("integrator", "solve_ivp RK45/step", "RK4, fixed 1 ms"),
        ("timed runs", str(len(rp_walls)), str(len(our_walls))),
        ("wall time, median", fmt_s(rp_med), fmt_s(us_med)),
        ("wall time, best", fmt_s(rp_min), fmt_s(us_min)),
        ("simulated s per wall s (median)", f"{DURATION_S / rp_med:.2f}", f"{DURATION_S / us_med:.0f}"),
        ("plant steps", str(rp["steps"]), str(us["steps"])),
        ("exit status", rp["status"], us["status"]),
        ("pos. error RMS, t >= 1 s [m]", f"{rp['rms']:.4f}", f"{us['rms']:.4f}"),
        ("pos. error max, t >= 1 s [m]", f"{rp['max']:.4f}", f"{us['max']:.4f}"),
        ("mean radius, t >= 1 s [m]", f"{rp['radius']:.4f}", f"{us['radius']:.4f}"),
        ("altitude deviation max [m]", f"{rp['z_dev']:.4f}", f"{us['z_dev']:.4f}"),
    ]
    for name, a, b in rows:
        print(f"{name:34} {a:>22} {b:>22}")
    if us.get("engine_rms") is not None:
        print(f"(our engine's own pos_err_rms_m, against its recorded setpoint: "
              f"{us['engine_rms']:.4f} m)")
    print()
    print(f"ratio RotorPy / ours: {rp_med / us_med:.0f}x (medians), "
          f"{rp_min / us_min:.0f}x (best of each)")
    print(f"load avg  {loadavg()} at end")

    if not (rp["ok"] and us["ok"]):
        print("SANITY CHECK FAILED: a run did not complete or did not track the circle; do "
              "not quote these figures", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
