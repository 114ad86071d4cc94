"""The controller classes of ``hybrid_attitude._core`` against hand-computed values and
closed loops integrated here in numpy.

Conventions: quaternions [w, x, y, z] (Hamilton), body (FRD) -> NED, attitude error
q_e = q_d^-1 (x) q, SI units. Equation numbers are the thesis'.
"""

import math

import numpy as np
import pytest

from hybrid_attitude import _core
from hybrid_attitude._core import (
    AntxHybridPid,
    Cascade,
    HybridPidLike,
    HybridTorque,
    ReferenceFilter,
)

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])

# ANT-X attitude plant (SPEC section 4, quad-sim `plant.rs`).
ANTX_J = np.array([0.00307, 0.00307, 0.00239])
ANTX_TORQUE_MAX = np.array([0.166, 0.166, 0.047])
ANTX_ACTUATOR_TAU = 0.02


# ------------------------------------------------------------------ quaternion helpers


def qmul(a, b):
    """Hamilton product a (x) b, [w, x, y, z]."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def qconj(q):
    return np.asarray(q) * np.array([1.0, -1.0, -1.0, -1.0])


def axis_angle(axis, deg):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    half = math.radians(deg) / 2
    return np.array([math.cos(half), *(math.sin(half) * axis)])


def yaw(deg):
    return axis_angle([0, 0, 1], deg)


def rot(q):
    """R(q), body -> NED (1.25)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def exp_step(q, omega, dt):
    """q (x) exp([0, omega dt / 2]): the exact kinematics (1.18) for a constant body rate."""
    half = np.asarray(omega) * dt / 2
    th = np.linalg.norm(half)
    sinc = math.sin(th) / th if th > 1e-12 else 1.0
    q = qmul(q, np.array([math.cos(th), *(half * sinc)]))
    return q / np.linalg.norm(q)


def error_angle_deg(q, q_d):
    """Angle of q_e = q_d^-1 (x) q [deg], sign of q ignored."""
    e = qmul(qconj(q_d), q)
    return math.degrees(2 * math.atan2(np.linalg.norm(e[1:]), abs(e[0])))


def fly_antx(ctrl, q0, q_d, seconds, dt=1e-3):
    """A numpy ANT-X attitude plant (first-order actuators, rigid body with diagonal J)
    closed with a Cascade at 1/dt; returns the final attitude and the moment history."""
    q = np.array(q0, dtype=float)
    omega = np.zeros(3)
    u_act = np.zeros(3)
    moments = []
    eta = []
    for _ in range(int(round(seconds / dt))):
        u = ctrl.step(q, omega, q_d)
        moments.append(u)
        eta.append(ctrl.last["q_e"][0])
        u_act = u_act + (u - u_act) * dt / ANTX_ACTUATOR_TAU
        omega_dot = (ANTX_TORQUE_MAX * u_act - np.cross(omega, ANTX_J * omega)) / ANTX_J
        q = exp_step(q, omega, dt)
        omega = omega + omega_dot * dt
    return q, np.array(moments), np.array(eta)


def rigid_body(law, J, q0, omega0, seconds, dt, step_args=()):
    """A rigid body J omega_dot = -omega x J omega + tau (1.19), torque held over dt (RK4
    on omega, exact exponential map on q with the midpoint rate); returns q, omega and the
    history of (h, jumped, V_d-like energy inputs)."""
    J = np.asarray(J, dtype=float)
    J_inv = np.linalg.inv(J)
    q = np.array(q0, dtype=float)
    omega = np.array(omega0, dtype=float)
    history = []

    def f(w, tau):
        return J_inv @ (tau - np.cross(w, J @ w))

    for _ in range(int(round(seconds / dt))):
        tau = law.step(q, omega, *step_args)
        history.append((q.copy(), omega.copy(), law.h, law.last["jumped"]))
        k1 = f(omega, tau)
        k2 = f(omega + dt / 2 * k1, tau)
        k3 = f(omega + dt / 2 * k2, tau)
        k4 = f(omega + dt * k3, tau)
        omega_next = omega + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q = exp_step(q, (omega + omega_next) / 2, dt)
        omega = omega_next
    return q, omega, history


# ------------------------------------------------------------------ Cascade: one step


def test_cascade_step_returns_float64_array_and_accepts_any_sequence():
    q = yaw(10.0)
    results = []
    for conv in (list, tuple, np.asarray, lambda v: np.asarray(v, dtype=np.float32)):
        c = Cascade(kind="hybrid")
        out = c.step(conv(list(q)), conv([0.0, 0.0, 0.0]), conv([1.0, 0.0, 0.0, 0.0]))
        assert isinstance(out, np.ndarray)
        assert out.dtype == np.float64 and out.shape == (3,)
        results.append(out)
    # float32 rounding of the input is the only difference allowed.
    np.testing.assert_array_equal(results[0], results[1])
    np.testing.assert_array_equal(results[0], results[2])
    np.testing.assert_allclose(results[0], results[3], rtol=1e-6)
    # Integers, numpy scalars and a non-contiguous array view are numbers too.
    c = Cascade()
    out = c.step([1, 0, 0, 0], (np.float64(0), np.int64(0), 0), np.eye(4)[0])
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])
    strided = np.array([1.0, 9.0, 0.0, 9.0, 0.0, 9.0, 0.0, 9.0])[::2]
    np.testing.assert_array_equal(Cascade().step(strided, [0, 0, 0], IDENTITY), [0, 0, 0])


def test_cascade_first_step_by_hand():
    """Yaw 10 deg from q_d = 1: q_e = [cos 5, 0, 0, sin 5] deg, the law (2.33) with yaw weight
    1 gives omega_sp = -2 K h eps_e, then the rate PID of Table 3.2: P e - D alpha."""
    c = Cascade(kind="hybrid")
    out = c.step(yaw(10.0), [0.1, 0.0, 0.0], IDENTITY, alpha_b=[2.0, 0.0, 0.0])
    s5 = math.sin(math.radians(5.0))
    rate_sp_z = -2 * 2.8 * s5
    last = c.last
    np.testing.assert_allclose(last["q_e"], [math.cos(math.radians(5.0)), 0, 0, s5], atol=1e-15)
    np.testing.assert_allclose(last["rate_sp_b"], [0.0, 0.0, rate_sp_z], atol=1e-15)
    # roll: P (0 - 0.1) - D alpha = 0.08 * -0.1 - 0.0015 * 2; yaw: P_z rate_sp_z.
    expected = [0.08 * -0.1 - 0.0015 * 2.0, 0.0, 0.2 * rate_sp_z]
    np.testing.assert_allclose(out, expected, atol=1e-15)
    np.testing.assert_allclose(last["moments"], expected, atol=1e-15)
    np.testing.assert_allclose(last["rate_pid"]["p"], [0.08 * -0.1, 0.0, 0.2 * rate_sp_z])
    np.testing.assert_allclose(last["rate_pid"]["d"], [-0.0015 * 2.0, 0.0, 0.0])
    np.testing.assert_array_equal(last["rate_pid"]["i"], [0.0, 0.0, 0.0])
    assert last["h"] == 1 and last["jumped"] is False and last["jumps"] == 0
    assert last["attitude_tick"] is True
    assert last["fault"] is False
    assert last["fault_flags"] == {"attitude": False, "setpoint": False, "rates": False, "held": False}
    assert last["saturation"] == {"positive": [False] * 3, "negative": [False] * 3}
    # The next step uses the integrator updated by I e dt (Table 3.2: I = 0.05 roll).
    c.step(yaw(10.0), [0.1, 0.0, 0.0], IDENTITY)
    np.testing.assert_allclose(c.last["rate_pid"]["i"][0], 0.05 * -0.1 * 1e-3 * (1 - (0.1 / math.radians(400)) ** 2))


def test_cascade_yaw_rate_feed_forward():
    """PX4's yawspeed feed-forward adds R(q)^T e_z yaw_rate; for a pure yaw that is e_z."""
    a, b = Cascade(), Cascade()
    a.step(yaw(10.0), [0, 0, 0], IDENTITY)
    b.step(yaw(10.0), [0, 0, 0], IDENTITY, yaw_rate=0.3)
    np.testing.assert_allclose(b.last["rate_sp_b"] - a.last["rate_sp_b"], [0, 0, 0.3], atol=1e-15)


def test_cascade_rate_limit_and_clamp_saturate():
    c = Cascade(kind="hybrid", rate_limit_rad_s=[1.0, 1.0, 0.5], rate_p=[0.08, 0.08, 5.0])
    out = c.step(yaw(90.0), [0, 0, 0], IDENTITY)
    assert c.last["rate_sp_b"][2] == -0.5  # -2 * 2.8 * sin 45 deg clamped to -0.5 rad/s
    assert out[2] == -1.0  # 5 * -0.5 = -2.5 clamped to -1
    np.testing.assert_allclose(c.last["rate_pid"]["torque"][2], -2.5)
    assert c.last["saturation"]["negative"] == [False, False, True]


def test_attitude_law_runs_every_attitude_divider_steps():
    c = Cascade(attitude_divider=4)
    assert c.attitude_divider == 4
    ticks, rate_sp = [], []
    for k in range(9):
        # A different attitude on every step: only the attitude ticks see it.
        c.step(yaw(5.0 * (k + 1)), [0, 0, 0], IDENTITY)
        ticks.append(c.last["attitude_tick"])
        rate_sp.append(c.last["rate_sp_b"][2])
    assert ticks == [True, False, False, False, True, False, False, False, True]
    assert rate_sp[0] == rate_sp[1] == rate_sp[2] == rate_sp[3]
    np.testing.assert_allclose(rate_sp[4], -2 * 2.8 * math.sin(math.radians(25.0 / 2)))
    c1 = Cascade(attitude_divider=1)
    for _ in range(3):
        c1.step(IDENTITY, [0, 0, 0], IDENTITY)
        assert c1.last["attitude_tick"] is True


# ------------------------------------------------------------------ Cascade: closed loops


@pytest.mark.parametrize("kind", ["hybrid", "baseline", "continuous"])
def test_cascade_closed_loop_90_deg_yaw_step_converges(kind):
    c = Cascade(kind=kind)
    q_d = yaw(90.0)
    q, moments, _ = fly_antx(c, IDENTITY, q_d, seconds=3.5)
    assert error_angle_deg(q, q_d) < 1.0
    assert np.all(np.abs(moments) <= 1.0)
    assert np.all(np.isfinite(moments))
    assert c.jumps == 0 and c.h == 1


def test_baseline_and_hybrid_identical_while_eta_positive():
    """With eta_e > 0 all along (a 90 deg step), sgn(eta_e) (baseline) and h = +1 (hybrid)
    pick the same representative: the moments are equal, bit for bit."""
    base, hyb = Cascade(kind="baseline"), Cascade(kind="hybrid")
    q_d = axis_angle([1.0, -2.0, 3.0], 90.0)
    q0 = axis_angle([0.3, 1.0, 0.0], 20.0)
    qb, mb, eta_b = fly_antx(base, q0, q_d, seconds=1.5)
    qh, mh, eta_h = fly_antx(hyb, q0, q_d, seconds=1.5)
    assert eta_h.min() > 0.0
    np.testing.assert_array_equal(mb, mh)
    np.testing.assert_array_equal(qb, qh)
    assert base.jumps == hyb.jumps == 0


def test_hybrid_with_h0_minus_one_at_zero_error_jumps_once():
    """h = -1 at q_e = 1: h eta_e = -1 < -delta, the jump set of (2.13): one jump on the first
    step, then h = +1 for good."""
    c = Cascade(kind="hybrid", h0=-1)
    assert c.h == -1 and c.jumps == 0
    out = c.step(IDENTITY, [0, 0, 0], IDENTITY)
    assert c.h == 1 and c.jumps == 1
    assert c.last["jumped"] is True and c.last["h"] == 1
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])
    for _ in range(20):
        c.step(IDENTITY, [0, 0, 0], IDENTITY)
        assert c.last["jumped"] is False
    assert c.h == 1 and c.jumps == 1


def test_hybrid_hysteresis_by_hand():
    """A 170 deg yaw error has eta_e = cos 85 deg = 0.087: inside the flow set for both h
    (|eta_e| < delta = 0.11), so h0 decides the direction; at 200 deg (eta_e = -0.17) h = +1
    jumps."""
    s85 = math.sin(math.radians(85.0))
    plus, minus = Cascade(h0=1), Cascade(h0=-1)
    plus.step(yaw(170.0), [0, 0, 0], IDENTITY)
    minus.step(yaw(170.0), [0, 0, 0], IDENTITY)
    assert plus.jumps == minus.jumps == 0
    np.testing.assert_allclose(plus.last["rate_sp_b"], [0, 0, -2 * 2.8 * s85], atol=1e-12)
    np.testing.assert_allclose(minus.last["rate_sp_b"], [0, 0, 2 * 2.8 * s85], atol=1e-12)
    c = Cascade(h0=1)
    c.step(yaw(200.0), [0, 0, 0], IDENTITY)
    assert c.jumps == 1 and c.h == -1
    # After the jump the law takes the short way: eps_e of yaw 200 is +sin 100 deg, h = -1.
    np.testing.assert_allclose(c.last["rate_sp_b"][2], 2 * 2.8 * math.sin(math.radians(100.0)))
    # The baseline has no memory: at 170 deg it follows sgn(eta_e) = +1 whatever h0.
    b = Cascade(kind="baseline", h0=-1)
    b.step(yaw(170.0), [0, 0, 0], IDENTITY)
    assert b.h == 1 and b.jumps == 1
    np.testing.assert_allclose(b.last["rate_sp_b"], plus.last["rate_sp_b"], atol=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [dict(kind="continuous"), dict(kind="hybrid", delta=1.0), dict(kind="hybrid", delta=5.0)],
)
def test_delta_at_least_one_never_jumps(kwargs):
    """delta >= 1 (the continuous law, 1.4.2): h eta_e >= -1 >= -delta always."""
    c = Cascade(h0=-1, attitude_divider=1, **kwargs)
    rng = np.random.default_rng(7)
    attitudes = [IDENTITY, -IDENTITY, yaw(179.9), yaw(-179.9)]
    attitudes += [q / np.linalg.norm(q) for q in rng.normal(size=(300, 4))]
    for q in attitudes:
        c.step(q, rng.normal(size=3), IDENTITY)
        assert c.last["jumped"] is False
    assert c.jumps == 0 and c.h == -1


def test_continuous_with_h0_minus_one_unwinds():
    """Fixed at h = -1, the continuous law drives q_e to -1: from a 10 deg error it turns the
    long way (positive yaw rate where the hybrid turns back), and takes about 350 deg."""
    c = Cascade(kind="continuous", h0=-1)
    c.step(yaw(10.0), [0, 0, 0], IDENTITY)
    assert c.last["rate_sp_b"][2] == pytest.approx(2 * 2.8 * math.sin(math.radians(5.0)))
    q, _, eta = fly_antx(Cascade(kind="continuous", h0=-1), yaw(10.0), IDENTITY, seconds=6.0)
    assert eta.min() < -0.9  # went round to q_e = -1
    assert error_angle_deg(q, IDENTITY) < 2.0


# ------------------------------------------------------------------ Cascade: bad input


def test_nan_inputs_hold_and_flag_never_raise():
    c = Cascade(attitude_divider=1)
    first = c.step(yaw(10.0), [0.1, 0, 0], IDENTITY)
    rate_sp = c.last["rate_sp_b"].copy()
    nan = float("nan")

    # NaN attitude: the attitude law holds its rate setpoint and skips the logic.
    out = c.step([nan, 0, 0, 0], [0.1, 0, 0], IDENTITY)
    assert np.all(np.isfinite(out))
    last = c.last
    assert last["fault"] is True
    assert last["fault_flags"]["attitude"] and last["fault_flags"]["held"]
    np.testing.assert_array_equal(last["rate_sp_b"], rate_sp)
    assert last["jumps"] == 0

    # NaN rate: the rate loop holds the previous moments (integrator frozen).
    before = c.step(yaw(10.0), [0.1, 0, 0], IDENTITY)
    integral = c.integral.copy()
    out = c.step(yaw(10.0), [nan, 0, 0], IDENTITY)
    np.testing.assert_array_equal(out, before)
    assert c.last["fault_flags"]["rates"] and c.last["fault_flags"]["held"]
    out = c.step(yaw(10.0), [0, math.inf, 0], IDENTITY, alpha_b=[0, 0, 0])
    np.testing.assert_array_equal(out, before)
    np.testing.assert_array_equal(c.integral, integral)
    c.step(yaw(10.0), [0, 0, 0], IDENTITY, alpha_b=[nan, 0, 0])
    assert c.last["fault_flags"]["rates"]

    # NaN or zero setpoint, zero attitude: flagged, finite.
    for q_wb, q_d, flag in [
        (yaw(10.0), [nan] * 4, "setpoint"),
        (yaw(10.0), [0, 0, 0, 0], "setpoint"),
        ([0, 0, 0, 0], IDENTITY, "attitude"),
        ([math.inf, 0, 0, 0], IDENTITY, "attitude"),
    ]:
        out = c.step(q_wb, [0, 0, 0], q_d)
        assert np.all(np.isfinite(out))
        assert c.last["fault_flags"][flag] and c.last["fault"]

    # A NaN yaw-rate feed-forward is ignored and flagged.
    ref = Cascade(attitude_divider=1)
    ref.step(yaw(10.0), [0, 0, 0], IDENTITY)
    c2 = Cascade(attitude_divider=1)
    c2.step(yaw(10.0), [0, 0, 0], IDENTITY, yaw_rate=nan)
    np.testing.assert_array_equal(c2.last["rate_sp_b"], ref.last["rate_sp_b"])
    assert c2.last["fault_flags"]["setpoint"]
    assert np.all(np.isfinite(first))


def test_nan_at_the_first_step_gives_zero_moments():
    c = Cascade()
    out = c.step([float("nan")] * 4, [float("nan")] * 3, IDENTITY)
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])
    assert c.last["fault"] is True


def test_nan_attitude_between_attitude_ticks_is_not_read():
    """With attitude_divider = 4 the attitude is read on attitude ticks only (as PX4 runs the
    attitude controller on attitude updates): a NaN in between is neither used nor flagged."""
    c = Cascade(attitude_divider=4)
    c.step(yaw(10.0), [0, 0, 0], IDENTITY)
    c.step([float("nan")] * 4, [0, 0, 0], IDENTITY)
    assert c.last["attitude_tick"] is False and c.last["fault"] is False


@pytest.mark.parametrize(
    "args, exc, words",
    [
        (([1, 0, 0], [0, 0, 0], IDENTITY), ValueError, ["q_wb", "expected 4 numbers [w, x, y, z], got 3"]),
        ((np.zeros(5), [0, 0, 0], IDENTITY), ValueError, ["q_wb", "got 5"]),
        ((IDENTITY, [0, 0], IDENTITY), ValueError, ["omega_b", "expected 3 numbers", "got 2"]),
        ((IDENTITY, [0, 0, 0], [1, 0]), ValueError, ["q_d", "got 2"]),
        ((IDENTITY, [0, 0, 0], [[1, 0, 0, 0]]), ValueError, ["q_d", "got 1"]),
        ((IDENTITY, "abc", IDENTITY), TypeError, ["omega_b", "str"]),
        ((IDENTITY, 1.0, IDENTITY), TypeError, ["omega_b", "sequence", "float"]),
        ((IDENTITY, None, IDENTITY), TypeError, ["omega_b"]),
        (([1, "x", 0, 0], [0, 0, 0], IDENTITY), TypeError, ["q_wb[1]", "expected a number"]),
        ((np.zeros((4, 1)), [0, 0, 0], IDENTITY), TypeError, ["q_wb[0]", "expected a number"]),
        (((x for x in range(9)), [0, 0, 0], IDENTITY), ValueError, ["q_wb", "more than 4"]),
    ],
)
def test_bad_step_arguments_name_the_argument(args, exc, words):
    c = Cascade()
    with pytest.raises(exc) as info:
        c.step(*args)
    for w in words:
        assert w in str(info.value)
    # A failed call leaves the controller untouched.
    assert c.last is None


def test_bad_step_keyword_arguments():
    c = Cascade()
    with pytest.raises(ValueError, match="alpha_b"):
        c.step(IDENTITY, [0, 0, 0], IDENTITY, alpha_b=[1, 2])
    with pytest.raises(TypeError, match="yaw_rate"):
        c.step(IDENTITY, [0, 0, 0], IDENTITY, yaw_rate="fast")


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(kind="pid"), ["kind", "'pid'"]),
        (dict(kp=[-1.0, 10.0, 2.8]), ["kp[0]", "must be >= 0", "-1", "attitude.kp"]),
        (dict(kp=[10.0, float("nan"), 2.8]), ["kp[1]", "must be finite"]),
        (dict(kp=[1.0, 2.0]), ["kp", "expected 3 numbers", "got 2"]),
        (dict(yaw_weight=2.0), ["yaw_weight", "[0, 1]", "2"]),
        (dict(rate_limit_rad_s=[10, 0, 10]), ["rate_limit_rad_s[1]", "must be > 0"]),
        (dict(rate_i=[0, 0, -0.1]), ["rate_i[2]", "must be >= 0", "rate.gain_i"]),
        (dict(rate_integrator_limit=[0, -1, 0]), ["rate_integrator_limit[1]"]),
        (dict(delta=-0.1), ["delta", "must be >= 0"]),
        (dict(kind="baseline", delta=0.2), ["delta", "baseline", "no hysteresis"]),
        (dict(kind="continuous", delta=0.2), ["delta", "continuous"]),
        (dict(h0=0), ["h0", "1 or -1", "0"]),
        (dict(rate_hz=0.0), ["rate_hz", "must be > 0"]),
        (dict(rate_hz=float("inf")), ["rate_hz", "must be finite"]),
        (dict(attitude_divider=0), ["attitude_divider", "at least 1"]),
        (dict(attitude_divider=-3), ["attitude_divider", "-3"]),
    ],
)
def test_bad_cascade_config_raises_value_error_naming_the_argument(kwargs, words):
    with pytest.raises(ValueError) as info:
        Cascade(**kwargs)
    for w in words:
        assert w in str(info.value)


def test_constructor_arguments_are_keyword_only():
    with pytest.raises(TypeError):
        Cascade("hybrid")
    with pytest.raises(TypeError):
        HybridTorque(1.0)
    with pytest.raises(TypeError, match="kp"):
        Cascade(kp="fast")


def test_cascade_config_repr_reset():
    c = Cascade(kind="hybrid", kp=(6.5, 6.5, 2.8), delta=0.2, h0=-1, rate_hz=500.0, attitude_divider=2)
    cfg = c.config
    assert cfg["kind"] == "hybrid" and cfg["kp"] == [6.5, 6.5, 2.8] and cfg["delta"] == 0.2
    assert cfg["h0"] == -1 and cfg["rate_hz"] == 500.0 and cfg["attitude_divider"] == 2
    assert Cascade(**cfg).config == cfg
    # The thesis' defaults (3.1.2, Table 3.2).
    d = Cascade().config
    assert d["kp"] == [10.0, 10.0, 2.8] and d["yaw_weight"] == 1.0
    assert d["rate_limit_rad_s"] == [10.0] * 3
    assert d["rate_p"] == [0.08, 0.08, 0.2] and d["rate_i"] == [0.05, 0.05, 0.1]
    assert d["rate_d"] == [0.0015, 0.0015, 0.0] and d["rate_ff"] == [0.0] * 3
    assert d["rate_integrator_limit"] == [0.3] * 3 and d["delta"] == 0.11
    assert d["rate_hz"] == 1000.0 and d["attitude_divider"] == 4 and d["h0"] == 1
    assert "delta" not in Cascade(kind="baseline").config
    assert Cascade(**Cascade(kind="baseline").config).kind == "baseline"

    assert repr(c) == "Cascade(kind='hybrid', h=-1, jumps=0)"
    assert c.last is None
    c.step(IDENTITY, [0, 0, 0], IDENTITY)
    assert repr(c) == "Cascade(kind='hybrid', h=+1, jumps=1)"
    c.reset()
    assert (c.h, c.jumps, c.last) == (-1, 0, None)
    np.testing.assert_array_equal(c.integral, [0, 0, 0])
    c.reset(h0=1)
    assert c.h == 1
    with pytest.raises(ValueError, match="h0"):
        c.reset(h0=2)
    # reset restarts the attitude divider: the next step is an attitude tick.
    c.step(IDENTITY, [0, 0, 0], IDENTITY)
    c.reset()
    c.step(IDENTITY, [0, 0, 0], IDENTITY)
    assert c.last["attitude_tick"] is True


# ------------------------------------------------------------------ HybridTorque (2.23)


def test_hybrid_torque_by_hand():
    """tau = -c h eps_e - K_omega omega (2.23): 60 deg about x, eps_e = (1/2, 0, 0)."""
    law = HybridTorque(c=1.5, k_omega=[2.0, 3.0, 4.0], delta=0.11)
    omega = [0.1, -0.2, 0.3]
    tau = law.step(axis_angle([1, 0, 0], 60.0), omega)
    np.testing.assert_allclose(tau, [-1.5 * 0.5 - 0.2, 0.6, -1.2], atol=1e-15)
    last = law.last
    np.testing.assert_allclose(last["proportional"], [-0.75, 0, 0], atol=1e-15)
    np.testing.assert_allclose(last["damping"], [-0.2, 0.6, -1.2], atol=1e-15)
    assert last["h"] == 1 and last["jumps"] == 0 and last["fault"] is False
    # A full K_omega and a q_d: q_e = q_d^-1 (x) q.
    K = [[2.0, 0.5, 0.0], [0.5, 3.0, 0.1], [0.0, 0.1, 4.0]]
    q_d = axis_angle([0, 1, 0], 30.0)
    q = qmul(q_d, axis_angle([0, 0, 1], 40.0))
    law = HybridTorque(c=2.0, k_omega=K)
    tau = law.step(q, omega, q_d)
    eps = np.array([0, 0, math.sin(math.radians(20.0))])
    np.testing.assert_allclose(tau, -2.0 * eps - np.array(K) @ omega, atol=1e-12)
    np.testing.assert_allclose(law.last["q_e"], [math.cos(math.radians(20.0)), *eps], atol=1e-12)


def test_hybrid_torque_hysteresis_by_hand():
    # eta_e = cos 85 deg = 0.087 > delta: h0 = -1 is kept, tau = +c eps_e - K omega.
    law = HybridTorque(h0=-1)
    tau = law.step(yaw(170.0), [0, 0, 0])
    np.testing.assert_allclose(tau, [0, 0, math.sin(math.radians(85.0))], atol=1e-15)
    assert law.h == -1 and law.jumps == 0
    # At 60 deg h0 = -1 is in the jump set: one jump, then the short way.
    law = HybridTorque(h0=-1)
    tau = law.step(axis_angle([1, 0, 0], 60.0), [0, 0, 0])
    assert law.h == 1 and law.jumps == 1 and law.last["jumped"] is True
    np.testing.assert_allclose(tau, [-0.5, 0, 0], atol=1e-15)
    assert repr(law) == "HybridTorque(kind='mayhew', h=+1, jumps=1)"


def test_hybrid_torque_stabilizes_a_spinning_rigid_body():
    """mayhew_stabilization (thesis 3.1.1): J = diag(4.35, 4.33, 3.664), omega(0) =
    (0.85, -1.13, 1.41) rad/s, c = 1, K_omega = 2 I. Along flows V_d = 2 c (1 - h eta_e) +
    1/2 omega^T J omega does not increase (2.24); a jump lowers it (2.25)."""
    J = np.diag([4.35, 4.33, 3.664])
    omega0 = [0.848528137423857, -1.131370849898476, 1.414213562373095]
    for h0 in (1, -1):
        law = HybridTorque(h0=h0, rate_hz=200.0)
        q, omega, hist = rigid_body(law, J, IDENTITY, omega0, seconds=30.0, dt=0.005)
        # Converged to q_e = h 1 (either point of the double cover), at rest.
        assert error_angle_deg(q, IDENTITY) < 0.5
        assert np.linalg.norm(omega) < 1e-2
        assert law.last["q_e"][0] * law.h > 0.99
        # V_d with the post-step h, and with the pre-step h (differs only at a jump).
        v_post = [2 * (1 - h * qq[0]) + 0.5 * w @ J @ w for qq, w, h, _ in hist]
        v_pre = [2 * (1 + h * qq[0]) + 0.5 * w @ J @ w if j else v for (qq, w, h, j), v in zip(hist, v_post)]
        jumped = [j for *_, j in hist]
        assert sum(jumped) == law.jumps
        if h0 == -1:
            assert jumped[0]  # q_e = 1 with h = -1 is in the jump set
        for k in range(len(hist)):
            if jumped[k]:
                assert v_pre[k] - v_post[k] > 4 * 0.11  # (2.25): a jump drops V_d by > 4 c delta
            if k > 0:
                assert v_pre[k] <= v_post[k - 1] + 1e-6  # (2.24): flows do not increase V_d


def test_hybrid_torque_bad_input():
    law = HybridTorque()
    first = law.step(axis_angle([1, 0, 0], 60.0), [0.1, 0, 0])
    out = law.step([float("nan")] * 4, [0, 0, 0])
    np.testing.assert_array_equal(out, first)
    assert law.last["fault_flags"]["attitude"] and law.last["fault_flags"]["held"]
    out = law.step(IDENTITY, [0, float("nan"), 0])
    np.testing.assert_array_equal(out, first)
    assert law.last["fault_flags"]["rates"]
    out = law.step(IDENTITY, [0, 0, 0], [0, 0, 0, 0])
    np.testing.assert_array_equal(out, first)
    assert law.last["fault_flags"]["setpoint"]
    with pytest.raises(ValueError, match=r"q_d: expected 4 numbers"):
        law.step(IDENTITY, [0, 0, 0], [1, 0, 0])
    for kwargs, words in [
        (dict(c=0.0), ["c:", "must be > 0"]),
        (dict(k_omega=[1.0, -1.0, 1.0]), ["k_omega", "symmetric positive-definite"]),
        (dict(k_omega=[[1, 2, 0], [0, 1, 0], [0, 0, 1]]), ["k_omega", "symmetric positive-definite"]),
        (dict(k_omega=[[1, 0, 0], [0, float("nan"), 0], [0, 0, 1]]), ["k_omega[1][1]", "finite"]),
        (dict(k_omega=[1.0, 2.0]), ["k_omega", "got 2 items"]),
        (dict(k_omega="big"), ["k_omega"]),
        (dict(delta=float("nan")), ["delta", "finite"]),
        (dict(h0=3), ["h0"]),
    ]:
        with pytest.raises((ValueError, TypeError)) as info:
            HybridTorque(**kwargs)
        for w in words:
            assert w in str(info.value)


def test_hybrid_torque_matrix_forms_and_config():
    a = HybridTorque(k_omega=3.0)
    b = HybridTorque(k_omega=[3.0, 3.0, 3.0])
    c = HybridTorque(k_omega=np.eye(3) * 3.0)
    assert a.config["k_omega"] == b.config["k_omega"] == c.config["k_omega"]
    assert a.config["k_omega"] == [[3.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 3.0]]
    d = HybridTorque().config
    assert d == {
        "c": 1.0,
        "k_omega": [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]],
        "delta": 0.11,
        "h0": 1,
        "rate_hz": 1000.0,
    }
    assert HybridTorque(**d).config == d
    law = HybridTorque(h0=-1)
    law.step(IDENTITY, [0, 0, 0])
    assert law.jumps == 1
    law.reset()
    assert (law.h, law.jumps, law.last) == (-1, 0, None)


# ------------------------------------------------------------------ HybridPidLike (2.30)

SU_J = np.array([[30.0, 10.0, 5.0], [10.0, 20.0, 3.0], [5.0, 3.0, 15.0]])


def test_hybrid_pid_like_by_hand():
    """Regulation at rest (omega = omega_d = omega_d_dot = 0, Xi = 0), 60 deg about x:
    tau = -h (J C_i + c_p I) eps_e on the first step, then -C_d C_i I_e with
    I_e = dt h eps_e joins in (Table 3.3: C_i = 0.1 I, C_d = 15 I, c_p = 25)."""
    law = HybridPidLike()
    q = axis_angle([1, 0, 0], 60.0)
    eps = np.array([0.5, 0.0, 0.0])
    tau = law.step(q, [0, 0, 0])
    prop = -(0.1 * SU_J @ eps + 25.0 * eps)
    np.testing.assert_allclose(tau, prop, atol=1e-12)
    np.testing.assert_allclose(tau, [-14.0, -0.5, -0.25], atol=1e-12)
    np.testing.assert_array_equal(law.last["i_e"], [0, 0, 0])
    np.testing.assert_allclose(law.integral, 1e-3 * eps)
    tau2 = law.step(q, [0, 0, 0])
    np.testing.assert_allclose(law.last["integral"], -15.0 * 0.1 * 1e-3 * eps, atol=1e-15)
    np.testing.assert_allclose(tau2, prop - 15.0 * 0.1 * 1e-3 * eps, atol=1e-12)
    assert law.h == 1 and law.jumps == 0


def test_hybrid_pid_like_feed_forward_by_hand():
    """Xi of (2.29) with q_e = 1 (R = I): omega_e = omega - omega_d and
    Xi = -omega x J omega + J (omega_e x omega_d - omega_d_dot)."""
    law = HybridPidLike()
    omega = np.array([0.3, -0.2, 0.5])
    omega_d = np.array([0.1, 0.2, 0.3])
    omega_d_dot = np.array([0.05, 0.0, -0.1])
    tau = law.step(IDENTITY, omega, IDENTITY, omega_d, omega_d_dot)
    omega_e = omega - omega_d
    xi = -np.cross(omega, SU_J @ omega) + SU_J @ (np.cross(omega_e, omega_d) - omega_d_dot)
    last = law.last
    np.testing.assert_allclose(last["omega_e"], omega_e, atol=1e-15)
    np.testing.assert_allclose(last["feedforward"], -xi, atol=1e-12)
    np.testing.assert_allclose(last["damping"], -15.0 * omega_e, atol=1e-12)
    np.testing.assert_allclose(tau, -xi - 15.0 * omega_e, atol=1e-12)
    # Keyword use, as with a ReferenceFilter sample.
    law2 = HybridPidLike()
    tau_kw = law2.step(IDENTITY, omega, q_d=IDENTITY, omega_d=omega_d, omega_d_dot=omega_d_dot)
    np.testing.assert_array_equal(tau, tau_kw)


def test_hybrid_pid_like_regulates_a_rigid_body():
    """The law with the true J brings the thesis' rigid body from a 120 deg error to rest
    (slowly: C_i = 0.1 1/s makes the integral's mode a matter of tens of seconds, as in the
    60 s su_tracking scenario)."""
    law = HybridPidLike(rate_hz=100.0)
    q0 = axis_angle([1.0, 1.0, 0.0], 120.0)
    q, omega, _ = rigid_body(law, SU_J, q0, [0.2, 0.0, -0.1], seconds=60.0, dt=0.01)
    assert error_angle_deg(q, IDENTITY) < 0.5
    assert np.linalg.norm(omega) < 1e-3
    assert law.jumps == 0


def test_hybrid_pid_like_bad_input_and_config():
    law = HybridPidLike(h0=-1)
    first = law.step(axis_angle([1, 0, 0], 60.0), [0, 0, 0])
    assert law.jumps == 1 and law.h == 1
    i_e = law.integral.copy()
    out = law.step(IDENTITY, [0, 0, 0], IDENTITY, [float("nan"), 0, 0])
    np.testing.assert_array_equal(out, first)
    np.testing.assert_array_equal(law.integral, i_e)
    assert law.last["fault"] and law.last["fault_flags"]["held"]
    out = law.step(IDENTITY, [0, 0, 0], IDENTITY, None, [0, 0, math.inf])
    np.testing.assert_array_equal(out, first)
    with pytest.raises(ValueError, match="omega_d_dot"):
        law.step(IDENTITY, [0, 0, 0], IDENTITY, None, [0, 0])
    cfg = HybridPidLike().config
    assert cfg["inertia_kg_m2"] == SU_J.tolist()
    assert cfg["c_i"] == (0.1 * np.eye(3)).tolist() and cfg["c_d"] == (15.0 * np.eye(3)).tolist()
    assert cfg["c_p"] == 25.0 and cfg["delta"] == 0.11
    assert HybridPidLike(**cfg).config == cfg
    for kwargs, words in [
        (dict(inertia_kg_m2=[1.0, 0.0, 1.0]), ["inertia_kg_m2", "symmetric positive-definite"]),
        (dict(c_i=-0.1), ["c_i", "symmetric positive-definite"]),
        (dict(c_d=[[1, 0, 0], [0, 1, 0]]), ["c_d", "got 2 items"]),
        (dict(c_p=-1.0), ["c_p", "must be > 0"]),
    ]:
        with pytest.raises(ValueError) as info:
            HybridPidLike(**kwargs)
        for w in words:
            assert w in str(info.value)
    assert repr(HybridPidLike()) == "HybridPidLike(kind='hybrid_pid_like', h=+1, jumps=0)"


# ------------------------------------------------------------------ AntxHybridPid (2.34)


def test_antx_hybrid_pid_by_hand():
    """u = -(C_d omega_e + (J C_i + c_p I) h eps_e + C_i C_d I_e), the thesis' gains."""
    law = AntxHybridPid()
    q = axis_angle([1, 0, 0], 10.0)
    omega = np.array([0.0, 0.2, -0.1])
    u = law.step(q, omega)
    s5 = math.sin(math.radians(5.0))
    gain_p = ANTX_J * np.array([18.0, 18.0, 0.003]) + 0.008
    expected = -(np.array([0.1, 0.1, 0.2]) * omega + gain_p * np.array([s5, 0, 0]))
    np.testing.assert_allclose(u, expected, atol=1e-15)
    np.testing.assert_allclose(law.last["raw"], expected, atol=1e-15)
    assert law.last["saturation"] == {"positive": [False] * 3, "negative": [False] * 3}
    u2 = law.step(q, omega)
    np.testing.assert_allclose(
        law.last["integral"], -np.array([18.0, 18.0, 0.003]) * np.array([0.1, 0.1, 0.2]) * 1e-3 * np.array([s5, 0, 0]), atol=1e-15
    )
    np.testing.assert_allclose(u2 - u, law.last["integral"], atol=1e-15)


def test_antx_hybrid_pid_saturation_and_anti_windup():
    q = axis_angle([1, 0, 0], 60.0)
    law = AntxHybridPid(c_p=10.0)  # raw roll moment -(0.055 + 10) * 0.5 < -1
    u = law.step(q, [0, 0, 0])
    assert u[0] == -1.0
    assert law.last["saturation"]["negative"] == [True, False, False]
    # Saturated negative, integrand h eps_e dt > 0 would push further: not integrated.
    np.testing.assert_array_equal(law.integral, [0, 0, 0])
    plain = AntxHybridPid(c_p=10.0, anti_windup=False)
    plain.step(q, [0, 0, 0])
    np.testing.assert_allclose(plain.integral, [0.5e-3, 0, 0])


def test_antx_hybrid_pid_follows_a_filtered_reference():
    """ReferenceFilter -> AntxHybridPid, the ANT-X tracking chain (thesis 3.2.2); gains that
    the core's docs measure as well damped on the ANT-X plant (C_i = 18, C_d = 0.5,
    c_p = 4.2 on all axes), normalized-moment inertia J / tau_max."""
    filt = ReferenceFilter()
    law = AntxHybridPid(inertia_kg_m2=list(ANTX_J / ANTX_TORQUE_MAX), c_i=18.0, c_d=0.5, c_p=4.2)
    q_sp = axis_angle([1.0, 1.0, 0.0], 30.0)
    q, omega, u_act = IDENTITY.copy(), np.zeros(3), np.zeros(3)
    dt = 1e-3
    for _ in range(3000):
        ref = filt.step(q_sp)
        u = law.step(q, omega, **ref)
        u_act = u_act + (u - u_act) * dt / ANTX_ACTUATOR_TAU
        omega_dot = (ANTX_TORQUE_MAX * u_act - np.cross(omega, ANTX_J * omega)) / ANTX_J
        q = exp_step(q, omega, dt)
        omega = omega + omega_dot * dt
    assert error_angle_deg(filt.state["q_f"], q_sp) < 0.01
    assert error_angle_deg(q, q_sp) < 1.0
    assert law.jumps == 0


def test_antx_hybrid_pid_bad_input_and_config():
    law = AntxHybridPid()
    first = law.step(axis_angle([1, 0, 0], 10.0), [0, 0, 0])
    out = law.step([0, 0, 0, 0], [0, 0, 0])
    np.testing.assert_array_equal(out, first)
    assert law.last["fault_flags"]["attitude"] and law.last["fault_flags"]["held"]
    cfg = law.config
    assert cfg == {
        "inertia_kg_m2": [0.00307, 0.00307, 0.00239],
        "c_i": [18.0, 18.0, 0.003],
        "c_d": [0.1, 0.1, 0.2],
        "c_p": 0.008,
        "delta": 0.11,
        "anti_windup": True,
        "h0": 1,
        "rate_hz": 1000.0,
    }
    assert AntxHybridPid(**cfg).config == cfg
    assert AntxHybridPid(c_i=np.diag([1.0, 2.0, 3.0])).config["c_i"] == [1.0, 2.0, 3.0]
    for kwargs, words in [
        (dict(c_i=[[1, 1, 0], [1, 1, 0], [0, 0, 1]]), ["c_i", "must be diagonal"]),
        (dict(c_d=[0.1, 0.0, 0.2]), ["c_d[1]", "must be > 0", "antx.c_d"]),
        (dict(inertia_kg_m2=-1.0), ["inertia_kg_m2[0]", "must be > 0"]),
        (dict(c_p=0.0), ["c_p", "must be > 0"]),
        (dict(delta=-1.0), ["delta", "must be >= 0"]),
        (dict(rate_hz=-5.0), ["rate_hz", "must be > 0"]),
    ]:
        with pytest.raises(ValueError) as info:
            AntxHybridPid(**kwargs)
        for w in words:
            assert w in str(info.value)
    law = AntxHybridPid(h0=-1)
    assert repr(law) == "AntxHybridPid(kind='antx_hybrid_pid', h=-1, jumps=0)"
    law.step(IDENTITY, [0, 0, 0])
    assert (law.h, law.jumps) == (1, 1)
    law.reset()
    assert (law.h, law.jumps, law.last) == (-1, 0, None)


# ------------------------------------------------------------------ ReferenceFilter (2.35)-(2.38)


def test_reference_filter_first_steps_by_hand():
    """From rest at 1 towards a 90 deg yaw: e_v = sin(-90 deg) e_z, so omega_d_dot =
    -w_n^2 e_v = (0, 0, 400) at once; forward Euler gives omega_d = dt * 400 one step later
    and moves q_d on the step after."""
    f = ReferenceFilter()
    s0 = f.step(yaw(90.0))
    np.testing.assert_array_equal(s0["q_d"], IDENTITY)
    np.testing.assert_array_equal(s0["omega_d"], [0, 0, 0])
    np.testing.assert_allclose(s0["omega_d_dot"], [0, 0, 400.0], atol=1e-12)
    s1 = f.step(yaw(90.0))
    np.testing.assert_array_equal(s1["q_d"], IDENTITY)
    np.testing.assert_allclose(s1["omega_d"], [0, 0, 0.4], atol=1e-12)
    s2 = f.step(yaw(90.0))
    assert s2["q_d"][3] > 0
    np.testing.assert_allclose(s2["omega_d"] - s1["omega_d"], 1e-3 * s1["omega_d_dot"], atol=1e-15)
    assert f.last["fault"] is False


@pytest.mark.parametrize("discretization", ["forward_euler", "euler", "exponential_map", "exponential"])
def test_reference_filter_converges(discretization):
    f = ReferenceFilter(discretization=discretization)
    q_sp = axis_angle([1.0, -1.0, 2.0], 120.0)
    for _ in range(1000):
        sample = f.step(q_sp)
    assert error_angle_deg(sample["q_d"], q_sp) < 0.01
    assert np.linalg.norm(sample["omega_d"]) < 1e-3
    assert f.config["discretization"] in ("forward_euler", "exponential_map")


def test_reference_filter_bad_input_config_reset():
    f = ReferenceFilter(q0=yaw(30.0))
    np.testing.assert_allclose(f.state["q_f"], yaw(30.0))
    f.step(yaw(60.0))
    s = f.step([float("nan")] * 4)  # keeps flowing towards the last usable setpoint
    assert f.last["fault"] is True and f.last["fault_flags"]["setpoint"] is True
    assert np.all(np.isfinite(s["omega_d_dot"]))
    np.testing.assert_allclose(f.state["q_sp"], yaw(60.0))
    f.reset()
    assert f.last is None
    np.testing.assert_allclose(f.state["q_f"], yaw(30.0))
    np.testing.assert_array_equal(f.state["omega_f"], [0, 0, 0])
    f.reset(q0=[2.0, 0, 0, 0])  # normalized
    np.testing.assert_allclose(f.state["q_f"], IDENTITY)
    cfg = ReferenceFilter().config
    assert cfg["natural_frequency_rad_s"] == 20.0 and cfg["damping"] == 1.0
    assert cfg["discretization"] == "forward_euler" and cfg["k_r"] == np.eye(3).tolist()
    assert ReferenceFilter(**cfg).config == cfg
    assert repr(ReferenceFilter()) == (
        "ReferenceFilter(natural_frequency_rad_s=20.0, damping=1.0, discretization='forward_euler')"
    )
    for kwargs, words in [
        (dict(discretization="rk4"), ["discretization", "'rk4'"]),
        (dict(natural_frequency_rad_s=0.0), ["natural_frequency_rad_s", "must be > 0"]),
        (dict(damping=-1.0), ["damping", "must be >= 0"]),
        (dict(k_r=[1.0, 1.0, -1.0]), ["k_r", "symmetric positive-definite"]),
        (dict(q0=[0, 0, 0, 0]), ["q0", "must not be zero"]),
        (dict(q0=[float("nan"), 0, 0, 0]), ["q0[0]", "must be finite"]),
        (dict(q0=[1, 0, 0]), ["q0", "expected 4 numbers"]),
    ]:
        with pytest.raises(ValueError) as info:
            ReferenceFilter(**kwargs)
        for w in words:
            assert w in str(info.value)
    with pytest.raises(ValueError, match="q_sp"):
        ReferenceFilter().step([1, 0])


# ------------------------------------------------------------------ equivalence with the engine


def _replay(run, ctrl, tracking=False):
    """Feed the engine's recorded measurements (q_meas, omega_meas) and setpoints (q_d,
    omega_d) of every plant step to a fresh Python controller; return its commands and h."""
    commands, hs = [], []
    for k in range(len(run.t)):
        if tracking:
            commands.append(ctrl.step(run.q_meas[k], run.omega_meas[k], run.q_d[k], run.omega_d[k]))
        else:
            commands.append(ctrl.step(run.q_meas[k], run.omega_meas[k], run.q_d[k]))
        hs.append(ctrl.h)
    return np.array(commands), np.array(hs)


@pytest.mark.skipif(not hasattr(_core, "run"), reason="hybrid_attitude._core.run not built")
def test_cascades_equal_the_engine_bit_for_bit():
    """The engine (quad-sim) runs the same core controllers: replaying its recorded noisy
    measurements through the Python classes gives its moment commands exactly, sample for
    sample, h and the jumps included (yaw 180 deg under uniform attitude and gyro noise, the
    thesis' 3.1.2 setting; rate D = 0 because the engine's filtered angular acceleration is
    not recorded)."""
    no_d = dict(rate_d=[0.0, 0.0, 0.0])
    scenario = {
        "name": "replay_cascades",
        "duration_s": 2.0,
        "seed": 3,
        "plant": {"kind": "antx_attitude"},
        "reference": {"kind": "hold", "attitude_euler_deg": [0, 0, -180]},
        "noise": {"attitude": {"kind": "uniform", "sigma": 0.0349}, "gyro": {"sigma_rad_s": 0.01}},
        "controllers": [
            {"kind": "baseline", **no_d},
            {"kind": "hybrid", "delta": 0.11, **no_d},
            {"kind": "continuous", "h0": -1, **no_d},
            {"kind": "antx_hybrid_pid", "c_i": 18.0, "c_d": 0.5, "c_p": 4.2},
        ],
    }
    runs = _core.run(scenario)
    for label, ctrl, tracking in [
        ("baseline", Cascade(kind="baseline", **no_d), False),
        ("hybrid", Cascade(kind="hybrid", delta=0.11, **no_d), False),
        ("continuous", Cascade(kind="continuous", h0=-1, **no_d), False),
        ("antx_hybrid_pid", AntxHybridPid(c_i=18.0, c_d=0.5, c_p=4.2), True),
    ]:
        run = runs[label]
        commands, hs = _replay(run, ctrl, tracking)
        np.testing.assert_array_equal(commands, run.command, err_msg=label)
        np.testing.assert_array_equal(hs, run.h, err_msg=label)
        assert ctrl.jumps == run.metrics["jumps"], label
    assert runs["baseline"].metrics["jumps"] > 0  # the baseline chatters under this noise


@pytest.mark.skipif(not hasattr(_core, "run"), reason="hybrid_attitude._core.run not built")
def test_torque_laws_equal_the_engine_bit_for_bit():
    J = [4.35, 4.33, 3.664]
    scenario = {
        "name": "replay_torque",
        "duration_s": 3.0,
        "seed": 5,
        "plant": {"kind": "rigid_body", "inertia_kg_m2": J},
        "initial": {"rate_rad_s": [0.85, -1.13, 1.41]},
        "reference": {"kind": "hold", "attitude_euler_deg": [0, 0, 90]},
        "noise": {"attitude": {"kind": "gaussian", "sigma": 0.02}, "gyro": {"sigma_rad_s": 0.01}},
        "controllers": [
            {"kind": "mayhew", "h0": -1, "c": 1.0, "k_omega": [2, 2, 3]},
            {"kind": "hybrid_pid_like", "c_i": 0.1, "c_d": 15.0, "c_p": 25.0},
        ],
    }
    runs = _core.run(scenario)
    for label, ctrl in [
        ("mayhew", HybridTorque(h0=-1, k_omega=[2, 2, 3])),
        ("hybrid_pid_like", HybridPidLike(inertia_kg_m2=J)),
    ]:
        run = runs[label]
        commands, hs = _replay(run, ctrl, tracking=label == "hybrid_pid_like")
        np.testing.assert_array_equal(commands, run.command, err_msg=label)
        np.testing.assert_array_equal(hs, run.h, err_msg=label)
        assert ctrl.jumps == run.metrics["jumps"], label
    assert runs["mayhew"].metrics["jumps"] == 1
