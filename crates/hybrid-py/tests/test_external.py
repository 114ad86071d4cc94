"""Python controllers in the engine: one call per tick for every vehicle of a batch, the
same runs as our own laws when they compute the same law, campaigns and margins for them,
and errors that name the controller, the value and the tick.

Run with pytest after `pip install ./crates/hybrid-py -r crates/hybrid-py/tests/requirements.txt`.
"""

import traceback

import numpy as np
import pytest

import hybrid_attitude as ha


class Echo:
    """Level `attitude`: hand our cascade the setpoint it would track itself (the position
    loop's on the quadrotor), so the run is the baseline's, bit for bit."""

    level = "attitude"

    def __init__(self):
        self.calls = 0
        self.shapes = set()

    def reset(self, info):
        self.n = info["n"]

    def step(self, obs):
        self.calls += 1
        self.shapes.add(obs["q"].shape)
        return np.column_stack([obs["q_d"], obs["thrust_sp"]])


class HybridPD:
    """A hybrid PD on the measured error quaternion (the README's 20-line example)."""

    level = "moments"

    def __init__(self, delta=0.2, kp=0.6, kd=0.08):
        self.delta, self.kp, self.kd = delta, kp, kd

    def reset(self, info):
        self.h = np.ones(info["n"])

    def step(self, obs):
        qd, q = obs["q_d"], obs["q"]
        w1, v1, w2, v2 = qd[:, 0], -qd[:, 1:], q[:, 0], q[:, 1:]
        eta = w1 * w2 - np.sum(v1 * v2, axis=1)  # q_e = q_d^-1 q
        eps = w1[:, None] * v2 + w2[:, None] * v1 + np.cross(v1, v2)
        self.h[self.h * eta < -self.delta] *= -1
        u = -self.kp * self.h[:, None] * eps - self.kd * obs["gyro"]
        return np.clip(u, -1.0, 1.0)


def test_an_echo_of_the_setpoint_at_level_attitude_flies_the_baseline_bit_for_bit():
    runs = ha.run("yaw180_noise", external={"echo": Echo()})
    assert runs.labels == ["baseline", "hybrid", "echo"]
    base, echo = runs["baseline"], runs["echo"]
    np.testing.assert_array_equal(echo.q, base.q)
    np.testing.assert_array_equal(echo.command, base.command)
    assert echo.metrics == base.metrics
    assert base.metrics["jumps"] > 0  # the baseline chatters under this noise


def test_a_batch_is_one_call_per_tick_with_every_vehicle():
    echo = Echo()
    seeds = list(range(6))
    b = ha.run_batch("yaw180_noise", seeds=seeds, external=echo)
    assert echo.shapes == {(6, 4)}
    assert echo.calls == 3000  # 3 s of 1 kHz rate-loop ticks, all six vehicles per call
    mine = b["controller"] == "Echo"
    base = b["controller"] == "baseline"
    np.testing.assert_array_equal(b["settle_time_10deg_s"][mine], b["settle_time_10deg_s"][base])
    np.testing.assert_array_equal(b["jumps"][mine], b["jumps"][base])


def test_a_python_law_against_the_hybrid_in_yaw180_noise():
    runs = ha.run("yaw180_noise", external=HybridPD())
    pd_run = runs["HybridPD"]
    assert pd_run.metrics["jumps"] == 0
    # It turns the vehicle through the 180 deg: the final error is small.
    assert pd_run.att_err[-1] < np.radians(5)
    assert runs["baseline"].metrics["jumps"] > 0


def test_campaigns_and_margins_take_python_controllers():
    c = ha.run_campaign("yaw180_seeds", seeds=4, external={"pd": HybridPD()})
    s = c.summary_dict()
    assert list(s["controller"]) == ["baseline", "hybrid", "pd"]
    assert s["success_rate"][2] == 1.0
    camp = {
        "name": "small_margins",
        "scenario": "antx_hover_disturbed",
        "seeds": 1,
        "controllers": ["baseline"],
        "success": {"within_deg": 10, "by_s": 4.5, "position_within_m": 1.5},
        "overrides": {
            "disturbances.wind.mean_ned_m_s": [0, 0, 0],
            "disturbances.wind.turbulence": "none",
            "disturbances.wind.gusts": [],
        },
        "margins": [
            {"name": "noise", "parameter": "noise.attitude.sigma", "from": 0.0, "to": 0.4,
             "resolution": 0.02, "unit": "-"},
        ],
    }
    m = ha.margins(camp, external={"echo": Echo()})
    assert list(m.margins("noise", "echo")) == list(m.margins("noise", "baseline"))
    assert "echo" in m.table


def test_an_exception_in_step_is_re_raised_with_its_traceback_and_nothing_returned():
    class Broken:
        level = "moments"

        def step(self, obs):
            if obs["t"][0] >= 0.005:
                raise ZeroDivisionError("the user's bug")
            return np.zeros((len(obs["t"]), 3))

    with pytest.raises(ZeroDivisionError, match="the user's bug") as info:
        ha.run("yaw180_noise", external=Broken())
    frames = [f.name for f in traceback.extract_tb(info.value.__traceback__)]
    assert "step" in frames


@pytest.mark.parametrize(
    "result, message",
    [
        (lambda n: np.full((n, 3), np.nan), "controller `bad`, vehicle 0, tick 0 (t = 0 s): u_roll is NaN (must be finite)"),
        (lambda n: np.full((n, 3), 2.0), "u_roll is 2, outside [-1, 1]"),
        (lambda n: np.zeros((n, 2)), "step(obs) returned an array of shape [1, 2]; expected a float64 array of shape (1, 3)"),
        (lambda n: np.zeros((n, 3), dtype=np.float32), "dtype float32"),
        (lambda n: [0.0, 0.0, 0.0], "returned a list"),
    ],
)
def test_a_bad_command_is_one_error_naming_the_controller_the_value_and_the_tick(result, message):
    class Bad:
        level = "moments"
        label = "bad"

        def step(self, obs):
            return result(len(obs["t"]))

    with pytest.raises(ha.ScenarioError) as info:
        ha.run("yaw180_noise", external=Bad())
    assert message in str(info.value)
    assert "bad" in str(info.value)


def test_controllers_without_a_level_or_a_step_are_refused_by_name():
    class NoLevel:
        def step(self, obs):
            return None

    with pytest.raises(ValueError, match="`NoLevel` has no `level` attribute"):
        ha.run("yaw180_noise", external=NoLevel())

    class Wrong:
        level = "torques"

        def step(self, obs):
            return None

    with pytest.raises(ValueError, match="`torques` is not a level"):
        ha.run("yaw180_noise", external=Wrong())
    with pytest.raises(ha.ScenarioError, match="built-in controller"):
        ha.run("yaw180_noise", external={"baseline": HybridPD()})
    # Level `motors` needs the full quadrotor.
    motors = HybridPD()
    motors.level = "motors"
    with pytest.raises(ha.ScenarioError, match="needs the full quadrotor"):
        ha.run("yaw180_noise", external=motors)


def test_commands_in_any_memory_order_mean_the_same_and_obs_is_fresh_each_tick():
    class Transposed(HybridPD):
        label = "transposed"

        def step(self, obs):
            u = super().step(obs)
            obs["q"] = None  # rebinding a key must not reach the next tick
            return np.asfortranarray(u)  # (N, 3) in column-major memory

    b = ha.run_batch("yaw180_noise", seeds=range(4), external=[HybridPD(), Transposed()])
    c = b["controller"] == "HybridPD"
    f = b["controller"] == "transposed"
    np.testing.assert_array_equal(b["effort"][c], b["effort"][f])
    np.testing.assert_array_equal(b["settle_time_10deg_s"][c], b["settle_time_10deg_s"][f])
