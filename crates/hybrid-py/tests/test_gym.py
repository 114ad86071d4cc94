"""Gymnasium environments: every registered id passes Gymnasium's environment checker,
`make_vec` gives our vector environment, which steps exactly as Gymnasium's own
`SyncVectorEnv` over the single environment (seeds, NEXT_STEP autoreset), and the
documented observation, reward and episode ends.

Run with pytest after `pip install ./crates/hybrid-py -r crates/hybrid-py/tests/requirements.txt`.
"""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import hybrid_attitude.gym as hg  # noqa: E402  (registers the ids)
from gymnasium.utils.env_checker import check_env  # noqa: E402


@pytest.mark.parametrize("env_id", list(hg.IDS))
def test_every_registered_environment_passes_gymnasiums_checker(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    assert env.observation_space.contains(env.reset(seed=3)[0])


def test_make_vec_is_our_vector_env_with_next_step_autoreset():
    envs = gym.make_vec("hybrid_attitude/AntxYawFlip-v0", num_envs=8)
    assert isinstance(envs, hg.HybridAttitudeVecEnv)
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert envs.single_observation_space.shape == (10,)
    assert envs.single_action_space.shape == (3,)
    assert envs.observation_space.shape == (8, 10)
    obs, info = envs.reset(seed=5)
    assert envs.observation_space.contains(obs)
    obs2, r, te, tr, info = envs.step(envs.action_space.sample())
    assert obs2.shape == (8, 10) and r.shape == (8,) and te.dtype == bool and tr.dtype == bool
    # copies: the arrays handed out are not overwritten by the next step
    keep = obs2.copy()
    envs.step(np.zeros((8, 3)))
    np.testing.assert_array_equal(obs2, keep)
    envs.close()


def _roll(envs, actions):
    out = [envs.reset(seed=11)[0]]
    for a in actions:
        o, r, te, tr, _ = envs.step(a)
        out.append((o, r, te, tr))
    return out


def test_the_vector_env_steps_as_gymnasiums_sync_vector_env_over_the_single_env():
    # A short scenario so that episodes end and autoreset within the roll-out.
    kwargs = {"overrides": {"duration_s": 0.02}}
    ours = gym.make_vec("hybrid_attitude/AntxYawFlip-v0", num_envs=1, **kwargs)
    theirs = gym.make_vec(
        "hybrid_attitude/AntxYawFlip-v0", num_envs=1, vectorization_mode="sync", **kwargs
    )
    assert isinstance(theirs, gym.vector.SyncVectorEnv)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, size=(1, 3)) for _ in range(50)]
    a, b = _roll(ours, actions), _roll(theirs, actions)
    np.testing.assert_array_equal(a[0], b[0])
    ends = 0
    for (o1, r1, te1, tr1), (o2, r2, te2, tr2) in zip(a[1:], b[1:]):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(te1, te2)
        np.testing.assert_array_equal(tr1, tr2)
        ends += int(tr1[0])
    assert ends == 2  # 20 ticks per episode, one step of reset between: two endings in 50
    # Several vehicles: vehicle i is seeded seed + i, as SyncVectorEnv seeds its envs.
    ours = gym.make_vec("hybrid_attitude/AntxYawFlip-v0", num_envs=3)
    theirs = gym.make_vec("hybrid_attitude/AntxYawFlip-v0", num_envs=3, vectorization_mode="sync")
    actions = [rng.uniform(-1, 1, size=(3, 3)) for _ in range(20)]
    for x, y in zip(_roll(ours, actions)[1:], _roll(theirs, actions)[1:]):
        np.testing.assert_array_equal(x[0], y[0])
        np.testing.assert_array_equal(x[1], y[1])


def test_the_observation_is_what_the_controller_sees_and_the_reward_the_documented_integral():
    env = hg.HybridAttitudeEnv("yaw180_noise", overrides={"duration_s": 0.1})
    obs, _ = env.reset(seed=0)
    # The measured error quaternion at a 180 deg yaw error under noise: |q_e.z| near 1,
    # not exactly 1 (the sensor is noisy), the rates at rest.
    assert 0.99 < abs(obs[3]) < 1.0
    np.testing.assert_array_equal(obs[4:10], np.zeros(6))
    total, done = 0.0, False
    while not done:
        obs, r, terminated, truncated, _ = env.step(np.zeros(3))
        total += r
        done = terminated or truncated
    assert truncated and not terminated
    assert total == pytest.approx(-np.pi * 0.1, abs=1e-9)


def test_a_tumble_terminates_and_bad_actions_are_named():
    env = hg.HybridAttitudeEnv("yaw180_noise", action_repeat=10)
    env.reset(seed=0)
    for _ in range(100):
        _, r, terminated, truncated, _ = env.step(np.ones(3))
        if terminated:
            break
    assert terminated and r < -10
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action of vehicle 0: u_pitch is NaN"):
        env.step(np.array([0.0, np.nan, 0.0]))
    envs = hg.HybridAttitudeVecEnv(4, "yaw180_noise")
    with pytest.raises(ValueError, match=r"expected shape \(4, 3\)"):
        envs.engine.step(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="level: `torque` is not a level"):
        hg.HybridAttitudeEnv("yaw180_noise", level="torque")


def test_a_reset_without_a_seed_starts_new_episodes_and_fortran_actions_are_read_by_row():
    envs = hg.HybridAttitudeVecEnv(3, "yaw180_noise", overrides={"duration_s": 0.002})
    first, _ = envs.reset(seed=10)
    envs.step(np.zeros((3, 3)))
    envs.step(np.zeros((3, 3)))  # the episodes end
    auto = envs.step(np.zeros((3, 3)))[0]  # NEXT_STEP: episode 1 of every vehicle
    fresh, _ = envs.reset()  # episode 2: not a replay of episode 1
    assert not np.array_equal(auto, fresh) and not np.array_equal(first, fresh)
    engine = hg.HybridAttitudeVecEnv(4, "yaw180_noise").engine
    a = np.array([[0.1, 0.2, 0.3, 0.4], [0.0, -0.5, 0.5, 1.0], [0.9, 0.0, -0.9, 0.2]]).T
    assert not a.flags["C_CONTIGUOUS"]
    engine.reset(0)
    r_f = engine.step(a)[1]
    engine.reset(0)
    r_c = engine.step(np.ascontiguousarray(a))[1]
    np.testing.assert_array_equal(r_f, r_c)
