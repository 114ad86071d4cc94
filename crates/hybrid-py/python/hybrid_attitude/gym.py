"""Gymnasium environments on the hybrid-attitude engine (needs ``pip install gymnasium``).

Any scenario becomes an environment: the agent drives an external controller entry at a
``level`` (what an action commands), every other part of the loop is the engine's (the
plant, the sensors and their noise, delays, disturbances, the position loop)::

    import gymnasium as gym
    import hybrid_attitude.gym  # registers the ids below

    env = gym.make("hybrid_attitude/AntxYawFlip-v0")
    envs = gym.make_vec("hybrid_attitude/AntxYawFlip-v0", num_envs=1024)  # one Rust engine

Registered ids (kwargs of the classes below can be overridden in ``make``):

=================================== ===================================================
``hybrid_attitude/AntxYawFlip-v0``   thesis 3.1.2: 180 deg yaw under uniform noise,
                                     identified ANT-X attitude plant, moments
``hybrid_attitude/AntxAdversarial-v0`` the adversarial-noise flip (thesis 3.1.2), moments
``hybrid_attitude/QuadHover-v0``     full ANT-X quadrotor hovering in wind, attitude +
                                     thrust (the agent flies position too)
``hybrid_attitude/QuadYawFlip-v0``   full quadrotor, 180 deg yaw flip in wind, PX4's
                                     position loop kept, moments
``hybrid_attitude/QuadCircle-v0``    full quadrotor on the thesis' 1 m circle, PX4's
                                     position loop kept, moments
=================================== ===================================================

**Actions** (float64, clipped to the action space): ``moments`` ``[u_roll, u_pitch,
u_yaw]`` in [-1, 1] (normalized, FRD); ``rates`` ``[p, q, r]`` rad/s in [-100, 100] and
the collective thrust in [0, 1] (our PX4 rate PID inside); ``attitude`` ``[w, x, y, z]``
(body -> NED, normalized here) and the collective (our cascade inside); ``motors`` the
four motor thrusts in N, ``[0, T_max]`` (full quadrotor). On the quadrotor the collective of
``rates`` and ``attitude`` replaces PX4's position loop; with ``moments`` the position
loop stays.

**Observation** (``observation="controller"``, the default): what the controller sees,
not the truth: the measured error quaternion ``q_e = q_d^-1 q_meas`` (4; its sign as
measured, so the double cover is visible), the gyro (3, rad/s) and the setpoint's rate
(3, rad/s); with a position loop also the position and velocity errors of the position
sensor's samples (NED, m and m/s) and the position loop's collective. ``"truth"``: the
same from the true state; ``"full"``: the engine's whole 37-value row (names in
``observation_names``).

**Reward** per step, over its ``action_repeat`` ticks of ``dt``: ``-(w_att theta +
w_rate |omega| + w_effort |a|^2 + w_pos |p - p_sp|) dt``, ``theta`` the true attitude
error angle (rad, [0, pi]), ``omega`` the true rate, ``a`` the action; ``-w_termination``
once when an episode is terminated. Defaults ``attitude=1, rate=0.05, effort=0.1,
position=0.5, termination=10`` (``reward={...}``).

**Episodes** are terminated when the state diverges, the rate exceeds
``max_rate_rad_s`` (tumble) or the position error ``max_position_error_m``; truncated at
the scenario's duration. The vector environment autoresets in Gymnasium's ``NEXT_STEP``
mode: the step after an end resets that vehicle (its action ignored), with reward 0.
``reset(seed=s)`` gives vehicle ``i`` the noise seed ``s + i``, as Gymnasium's own
``SyncVectorEnv`` seeds its sub-environments; its ``e``-th later episode (autoreset or
``reset()`` without a seed) ``s + i + e N``: no seed is used twice.
"""

from __future__ import annotations

import typing as _t

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._core import VecEnv as _Engine

__all__ = ["HybridAttitudeEnv", "HybridAttitudeVecEnv", "IDS", "register_envs"]

#: The registered ids and their kwargs.
IDS: _t.Dict[str, _t.Dict[str, _t.Any]] = {
    "hybrid_attitude/AntxYawFlip-v0": {"scenario": "yaw180_noise", "level": "moments"},
    "hybrid_attitude/AntxAdversarial-v0": {"scenario": "adversarial_noise", "level": "moments"},
    "hybrid_attitude/QuadHover-v0": {
        "scenario": "antx_hover_disturbed",
        "level": "attitude",
        "overrides": {
            "trajectory": {"kind": "hold", "position_ned_m": [0, 0, -1.5], "yaw_deg": 0},
        },
        "action_repeat": 4,
    },
    "hybrid_attitude/QuadYawFlip-v0": {"scenario": "antx_hover_disturbed", "level": "moments"},
    "hybrid_attitude/QuadCircle-v0": {"scenario": "antx_circle", "level": "moments"},
}


def _spaces(engine: _Engine) -> _t.Tuple[spaces.Box, spaces.Box]:
    low, high = engine.observation_bounds
    observation = spaces.Box(low, high, dtype=np.float64)
    lo, hi = engine.action_bounds
    action = spaces.Box(lo, hi, dtype=np.float64)
    return observation, action


def _engine(num_envs: int, kwargs: _t.Dict[str, _t.Any]) -> _Engine:
    scenario = kwargs.pop("scenario")
    return _Engine(scenario, num_envs, **kwargs)


class HybridAttitudeEnv(gymnasium.Env):
    """One vehicle (a ``gymnasium.Env``). ``scenario``: any scenario (bundled name, path,
    TOML, dict, ``Scenario``); the other keyword arguments are ``VecEnv``'s (``level``,
    ``overrides``, ``action_repeat``, ``observation``, ``reward``, ``max_rate_rad_s``,
    ``max_position_error_m``, ``initial_attitude_deg``). See the module docs."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: _t.Any = "yaw180_noise", render_mode: _t.Optional[str] = None, **kwargs: _t.Any):
        if render_mode is not None:
            raise ValueError(f"render_mode: {render_mode!r} is not supported (none is)")
        kwargs.setdefault("threads", 1)
        self.engine = _engine(1, {"scenario": scenario, **kwargs})
        self.observation_space, self.action_space = _spaces(self.engine)

    def reset(self, *, seed: _t.Optional[int] = None, options: _t.Optional[dict] = None):
        super().reset(seed=seed)
        # without a seed: the next episode's seed (seed + e), never one used before
        obs = self.engine.reset(None if seed is None else int(seed))
        return obs[0], {}

    def step(self, action):
        a = np.ascontiguousarray(action, dtype=np.float64).reshape(1, -1)
        obs, reward, terminated, truncated = self.engine.step(a)
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), {}


class HybridAttitudeVecEnv(VectorEnv):
    """``num_envs`` vehicles stepped by one Rust engine on every core (a
    ``gymnasium.vector.VectorEnv``, autoreset ``NEXT_STEP``). Arguments as
    ``HybridAttitudeEnv``'s, plus ``threads`` (default: every core) and ``copy`` (return
    copies of the observation arrays, default True, as Gymnasium's vector environments
    do; ``False`` returns the engine's own arrays, overwritten by the next step)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: _t.Any = "yaw180_noise",
        render_mode: _t.Optional[str] = None,
        copy: bool = True,
        **kwargs: _t.Any,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode: {render_mode!r} is not supported (none is)")
        self.engine = _engine(num_envs, {"scenario": scenario, **kwargs})
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces(self.engine)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._copy = copy

    def reset(self, *, seed: _t.Union[int, _t.Sequence[int], None] = None, options: _t.Optional[dict] = None):
        if seed is not None and not isinstance(seed, (int, np.integer)):
            seeds = list(seed)
            if seeds != list(range(seeds[0], seeds[0] + len(seeds))) or len(seeds) != self.num_envs:
                raise ValueError("seed: give one int (vehicle i gets seed + i) or num_envs consecutive ints")
            seed = seeds[0]
        super().reset(seed=None if seed is None else int(seed))
        # without a seed: every vehicle's next episode (seed + i + e N), never a seed used before
        obs = self.engine.reset(None if seed is None else int(seed), copy=self._copy)
        return obs, {}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        obs, rewards, terminated, truncated = self.engine.step(a, copy=self._copy)
        return obs, rewards, terminated, truncated, {}


def register_envs() -> None:
    """Register the ids of ``IDS`` with Gymnasium (done on import; idempotent)."""
    for env_id, kwargs in IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="hybrid_attitude.gym:HybridAttitudeEnv",
            vector_entry_point="hybrid_attitude.gym:HybridAttitudeVecEnv",
            kwargs=dict(kwargs),
        )


register_envs()
