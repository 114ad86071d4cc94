"""Robust hybrid attitude control for multirotors: the hybrid-attitude engine from Python.

The same Rust engine as the ``hybrid`` command, not a re-implementation:

>>> import hybrid_attitude as ha
>>> runs = ha.run("yaw180_noise")            # a bundled name, a path, TOML text or a dict
>>> runs["hybrid"].metrics["jumps"]
0
>>> runs["baseline"].q.shape                 # (N, 4), [w, x, y, z], body -> NED
(3000, 4)

Conventions: NED inertial frame, FRD body frame, quaternions ``[w, x, y, z]`` (Hamilton)
rotating body vectors into NED, attitude error ``q_e = q_d^-1 q``; SI units (rad, rad/s,
m, s); arrays are float64.
"""

from ._core import (
    SIGNALS,
    AntxHybridPid,
    Cascade,
    HybridPidLike,
    HybridTorque,
    ReferenceFilter,
    RunResult,
    Runs,
    Scenario,
    ScenarioError,
    __version__,
    bundled_scenarios,
    run,
    run_batch,
)

__all__ = [
    "SIGNALS",
    "AntxHybridPid",
    "Cascade",
    "HybridPidLike",
    "HybridTorque",
    "ReferenceFilter",
    "RunResult",
    "Runs",
    "Scenario",
    "ScenarioError",
    "__version__",
    "bundled_scenarios",
    "run",
    "run_batch",
]
