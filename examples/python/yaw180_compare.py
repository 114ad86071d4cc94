"""The thesis' 180 deg yaw manoeuvre under quaternion noise (3.1.2, Figs 3.4-3.8): PX4's
baseline against the hybrid controller, one run plotted, then 200 seeds summarized.

    pip install ./crates/hybrid-py matplotlib
    python examples/python/yaw180_compare.py [out.png]
"""

import sys

import matplotlib

matplotlib.use("Agg")  # files, no window: works on a headless machine too
import matplotlib.pyplot as plt
import numpy as np

import hybrid_attitude as ha

out = sys.argv[1] if len(sys.argv) > 1 else "yaw180_compare.png"

runs = ha.run("yaw180_noise")  # the bundled scenario; a path, TOML text or dict work too
fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
for r in runs:
    (line,) = axes[0].plot(r.t, r.q_e[:, 0], label=f"{r.label} (true)")
    axes[0].plot(r.t, r.q_e_meas[:, 0], lw=0.5, alpha=0.5, color=line.get_color(),
                 label=f"{r.label} (measured)")
    yaw = np.degrees(np.unwrap(r.euler[:, 2]))
    axes[1].plot(r.t, yaw, label=r.label)
    axes[2].plot(r.t, r.command[:, 2], lw=0.7, label=r.label)
    axes[3].step(r.t, r.h, where="post", label=f"{r.label}: {r.metrics['jumps']} jumps")
axes[1].plot(runs[0].t, np.degrees(runs[0].euler_d[:, 2]), "k--", lw=1,
             label="setpoint (+-180 deg: the same attitude)")
axes[0].set_ylabel("eta_e")
axes[1].set_ylabel("yaw [deg] (unwrapped)")
axes[2].set_ylabel("yaw moment (normalized)")
axes[3].set_ylabel("h")
axes[3].set_xlabel("t [s]")
for ax in axes:
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
fig.suptitle("yaw180_noise, seed 1: baseline (PX4) vs hybrid (delta = 0.11)")
fig.tight_layout()
fig.savefig(out, dpi=120)
print(f"figure: {out}")

# The same comparison over 200 noise realizations, run in parallel inside Rust.
tab = ha.run_batch("yaw180_noise", seeds=range(200))
print(f"{'controller':<10} {'first within 10 deg [s]':>24} {'yaw total variation':>20} {'jumps':>8}")
for label in runs.labels:
    rows = tab["controller"] == label
    first = tab["first_within_10deg_s"][rows]
    print(
        f"{label:<10} {np.nanmedian(first):>15.3f} (median) "
        f"{np.median(tab['moment_total_variation_yaw'][rows]):>12.1f} (median) "
        f"{np.median(tab['jumps'][rows]):>8.0f}"
    )
