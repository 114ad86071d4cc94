"""The hybrid out-of-tree controller (examples/c/crazyflie/src/controller_hybrid.c) through
the firmware's host bindings, in the style of the firmware's test_python/.

scripts/crazyflie.sh builds cffirmware with the controller and the core's host staticlib
added and runs this file next to the firmware's own tests (PYTHONPATH=build).

Conventions (see src/hybrid_cf_frames.h): the Crazyflie's body is x forward, y left, z up,
its world z up, its quaternion rotates body to world, its legacy Euler angles are degrees
with pitch nose-up positive and yaw counter-clockwise positive; legacy outputs have FRD
signs (roll right side down, pitch nose up, yaw clockwise positive). The expected values
below are computed here, independently, from those conventions and the hybrid law
omega_sp = -2 K h eps_e with q_e = q_d^-1 (x) q in NED/FRD (K = the firmware's attitude
gain PID_*_KP = 6/s).
"""

import math
import random

import cffirmware

DELTA = 0.11
KP_ATTITUDE = 6.0  # PID_ROLL_KP = PID_PITCH_KP = PID_YAW_KP on the cf2 platform
HOVER_THRUST = 36000.0
INT16_MAX = 32767


# --- the test's own quaternion arithmetic, [w, x, y, z] ---------------------------------

def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def conj(q):
    return (q[0], -q[1], -q[2], -q[3])


def axis_angle(axis, deg):
    h = math.radians(deg) / 2.0
    s = math.sin(h)
    return (math.cos(h), axis[0] * s, axis[1] * s, axis[2] * s)


def cf_quat(roll=0.0, pitch=0.0, yaw=0.0):
    """The Crazyflie's quaternion (FLU body -> z-up world) for legacy angles [deg]:
    R = Rz(yaw) Ry(theta) Rx(roll) about the z-up axes, with theta = -pitch (legacy pitch
    is the negated FLU pitch: positive nose up)."""
    return qmul(qmul(axis_angle((0, 0, 1), yaw), axis_angle((0, 1, 0), -pitch)),
                axis_angle((1, 0, 0), roll))


def ned(q_cf):
    """FLU/z-up to FRD/NED: conjugation by the 180 deg rotation about x."""
    f = (0.0, 1.0, 0.0, 0.0)
    return qmul(qmul(f, q_cf), conj(f))


def ned_setpoint(roll=0.0, pitch=0.0, yaw=0.0):
    return ned(cf_quat(roll, pitch, yaw))


def align(q, ref):
    return q if sum(a * b for a, b in zip(q, ref)) >= 0.0 else tuple(-c for c in q)


def hybrid_rate_sp(q_d, q, h):
    """omega_sp = -2 K h eps_e [rad/s, FRD], q_e = q_d^-1 (x) q; and eta_e."""
    q_e = qmul(conj(q_d), q)
    return [-2.0 * KP_ATTITUDE * h * e for e in q_e[1:]], q_e[0]


def sign(v):
    return (v > 0) - (v < 0)


# --- driving the controller -------------------------------------------------------------

def fresh(delta=DELTA, baseline=False):
    """Init (= re-arm), then the sign rule, then re-arm again with it."""
    cffirmware.controllerOutOfTreeInit()
    assert cffirmware.controllerOutOfTreeTest()
    assert cffirmware.controllerOutOfTreeHybridSetDelta(delta)
    assert cffirmware.controllerOutOfTreeHybridSetBaseline(baseline)
    cffirmware.controllerOutOfTreeInit()
    assert cffirmware.controllerOutOfTreeHybridH() == 1
    assert cffirmware.controllerOutOfTreeHybridJumps() == 0


def make_state(roll=0.0, pitch=0.0, yaw=0.0):
    state = cffirmware.state_t()
    q = cf_quat(roll, pitch, yaw)
    state.attitudeQuaternion.w = q[0]
    state.attitudeQuaternion.x = q[1]
    state.attitudeQuaternion.y = q[2]
    state.attitudeQuaternion.z = q[3]
    state.attitude.roll = roll
    state.attitude.pitch = pitch  # legacy: nose up positive
    state.attitude.yaw = yaw
    return state


def make_sensors(gx=0.0, gy=0.0, gz=0.0):
    sensors = cffirmware.sensorData_t()
    sensors.gyro.x = gx
    sensors.gyro.y = gy
    sensors.gyro.z = gz
    return sensors


def make_setpoint(roll=0.0, pitch=0.0, yaw=0.0, thrust=HOVER_THRUST):
    setpoint = cffirmware.setpoint_t()
    setpoint.mode.roll = cffirmware.modeAbs
    setpoint.mode.pitch = cffirmware.modeAbs
    setpoint.mode.yaw = cffirmware.modeAbs
    setpoint.attitude.roll = roll
    setpoint.attitude.pitch = pitch
    setpoint.attitude.yaw = yaw
    setpoint.thrust = thrust
    return setpoint


def hybrid(setpoint, state, sensors, step=2):
    control = cffirmware.control_t()
    cffirmware.controllerOutOfTree(control, setpoint, sensors, state, step)
    return control


def hybrid_ticks(setpoint, state, sensors, ticks=2):
    """A few 1 kHz ticks; the attitude law runs on every second one (the first after a
    re-arm included), so two ticks hold one attitude-law update."""
    for step in range(1, ticks + 1):
        control = hybrid(setpoint, state, sensors, step)
    return control


def logic():
    return cffirmware.controllerOutOfTreeHybridH(), cffirmware.controllerOutOfTreeHybridJumps()


# --- tests ------------------------------------------------------------------------------

def test_controller_hybrid_init_and_settings():
    cffirmware.controllerOutOfTreeInit()
    assert cffirmware.controllerOutOfTreeTest()
    assert cffirmware.controllerOutOfTreeHybridInitStatus() == 0
    assert cffirmware.controllerOutOfTreeHybridSetDelta(0.2)
    assert abs(cffirmware.controllerOutOfTreeHybridDelta() - 0.2) < 1e-7
    # refused values change nothing
    assert not cffirmware.controllerOutOfTreeHybridSetDelta(-1.0)
    assert not cffirmware.controllerOutOfTreeHybridSetDelta(float('nan'))
    assert abs(cffirmware.controllerOutOfTreeHybridDelta() - 0.2) < 1e-7
    assert cffirmware.controllerOutOfTreeHybridSetBaseline(True)
    assert cffirmware.controllerOutOfTreeHybridBaseline()
    fresh()
    assert abs(cffirmware.controllerOutOfTreeHybridDelta() - DELTA) < 1e-7
    assert not cffirmware.controllerOutOfTreeHybridBaseline()


def test_controller_hybrid_hover_gives_zero_torques_and_passes_thrust():
    fresh()
    for step in range(2, 22):
        control = hybrid(make_setpoint(), make_state(), make_sensors(), step)
        assert control.controlMode == cffirmware.controlModeLegacy
        assert control.roll == 0
        assert control.pitch == 0
        assert control.yaw == 0
        assert control.thrust == HOVER_THRUST
    assert logic() == (1, 0)
    assert cffirmware.controllerOutOfTreeHybridFault() == 0


def test_controller_hybrid_zero_thrust_is_motors_off_and_rearms():
    fresh()
    hybrid_ticks(make_setpoint(yaw=180.0), make_state(yaw=1.0), make_sensors())
    hybrid_ticks(make_setpoint(yaw=200.0), make_state(yaw=1.0), make_sensors())
    assert logic() == (-1, 1)
    control = hybrid(make_setpoint(roll=10.0, thrust=0.0), make_state(), make_sensors(gx=50.0))
    assert (control.roll, control.pitch, control.yaw, control.thrust) == (0, 0, 0, 0.0)
    assert logic() == (1, 0)


def test_controller_hybrid_init_rearms():
    fresh()
    hybrid_ticks(make_setpoint(yaw=180.0), make_state(yaw=1.0), make_sensors())
    hybrid_ticks(make_setpoint(yaw=200.0), make_state(yaw=1.0), make_sensors())
    assert logic() == (-1, 1)
    cffirmware.controllerOutOfTreeInit()
    assert logic() == (1, 0)


def test_controller_hybrid_yaw_180_keeps_its_sign_inside_the_band_and_jumps_once_past_it():
    fresh()
    sensors = make_sensors()

    # At yaw +1 deg, setpoint 180 deg: q_d starts in the hemisphere of q, the error is
    # 179 deg counter-clockwise, eta_e = cos(89.5 deg) > 0, h = +1.
    q_d = align(ned_setpoint(yaw=180.0), ned(cf_quat(yaw=1.0)))
    control = hybrid_ticks(make_setpoint(yaw=180.0), make_state(yaw=1.0), sensors)
    rate, eta = hybrid_rate_sp(q_d, ned(cf_quat(yaw=1.0)), 1)
    assert logic() == (1, 0)
    assert abs(cffirmware.controllerOutOfTreeHybridEtaE() - eta) < 1e-5 and 0 < eta < DELTA
    assert abs(cffirmware.controllerOutOfTreeHybridRateSetpoint(2) - rate[2]) < 1e-3
    # FRD yaw rate < 0: counter-clockwise, toward +180 through +90; legacy yaw < 0 (FRD sign)
    assert rate[2] < 0 and control.yaw == -INT16_MAX
    assert control.roll == 0 and control.pitch == 0

    # At yaw -1 deg the error is 181 deg counter-clockwise (179 clockwise): eta_e < 0 but
    # inside the band, h stays +1, and the hybrid law keeps turning counter-clockwise.
    control = hybrid_ticks(make_setpoint(yaw=180.0), make_state(yaw=-1.0), sensors)
    rate, eta = hybrid_rate_sp(q_d, ned(cf_quat(yaw=-1.0)), 1)
    assert logic() == (1, 0)
    assert -DELTA < eta < 0
    assert abs(cffirmware.controllerOutOfTreeHybridEtaE() - eta) < 1e-5
    assert abs(cffirmware.controllerOutOfTreeHybridRateSetpoint(2) - rate[2]) < 1e-3
    assert rate[2] < 0 and control.yaw == -INT16_MAX

    # Setpoint 180 + 20 deg: the counter-clockwise error is 201 deg, eta_e = cos(100.5 deg)
    # < -delta: h jumps, once, and the vehicle turns clockwise (the 159 deg way).
    q_d = align(ned_setpoint(yaw=200.0), q_d)
    control = hybrid_ticks(make_setpoint(yaw=200.0), make_state(yaw=-1.0), sensors, 10)
    rate, eta = hybrid_rate_sp(q_d, ned(cf_quat(yaw=-1.0)), -1)
    assert eta < -DELTA
    assert logic() == (-1, 1)
    assert abs(cffirmware.controllerOutOfTreeHybridRateSetpoint(2) - rate[2]) < 1e-3
    assert rate[2] > 0 and control.yaw == INT16_MAX


def noisy_run(seed=7, ticks=400):
    """Attitude and gyro noise around a 180 deg yaw error; the yaw commands, h and eta_e."""
    rng = random.Random(seed)
    setpoint = make_setpoint(yaw=180.0)
    yaws, hs, etas, jumps = [], [], [], 0
    for step in range(1, ticks + 1):
        state = make_state(roll=rng.gauss(0, 1.0), pitch=rng.gauss(0, 1.0), yaw=rng.gauss(0, 2.0))
        sensors = make_sensors(rng.gauss(0, 2.0), rng.gauss(0, 2.0), rng.gauss(0, 2.0))
        control = hybrid(setpoint, state, sensors, step)
        yaws.append(sign(control.yaw))
        h, jumps = logic()
        hs.append(h)
        etas.append(cffirmware.controllerOutOfTreeHybridEtaE())
    return yaws, hs, etas, jumps


def flips(signs):
    return sum(1 for a, b in zip(signs, signs[1:]) if a != b)


def test_controller_hybrid_no_chattering_under_noise_at_180():
    fresh()
    yaws, hs, etas, jumps = noisy_run()
    # the noise does straddle eta_e = 0 ...
    assert flips([sign(e) for e in etas]) > 20
    assert max(abs(e) for e in etas) < DELTA
    # ... and the hybrid law holds its sign: h constant, yaw command constant and saturated
    assert set(hs) == {1} and jumps == 0
    assert flips(yaws) == 0 and yaws[0] != 0


def test_controller_hybrid_baseline_sign_chatters_under_the_same_noise():
    # PX4's canonical() sign and the hysteresis with delta = 0: the sign follows eta_e
    for settings in ({'baseline': True}, {'delta': 0.0}):
        fresh(**settings)
        yaws, hs, etas, jumps = noisy_run()
        assert flips([sign(e) for e in etas]) > 20
        assert flips(yaws) > 20, settings
        assert jumps > 20, settings
    fresh()


def pid(setpoint, state, sensors, step):
    control = cffirmware.control_t()
    cffirmware.controllerPid(control, setpoint, sensors, state, step)
    return control


def test_controller_hybrid_small_errors_have_the_crazyflie_signs_and_the_pid_magnitudes():
    # (setpoint, state, gyro, axis that must answer, its legacy sign)
    cases = [
        (dict(roll=5.0), dict(), (0, 0, 0), 'roll', +1),    # roll right side down
        (dict(), dict(roll=5.0), (0, 0, 0), 'roll', -1),    # rolled right: roll back left
        (dict(pitch=5.0), dict(), (0, 0, 0), 'pitch', +1),  # legacy pitch: nose up
        (dict(), dict(pitch=5.0), (0, 0, 0), 'pitch', -1),
        (dict(yaw=5.0), dict(), (0, 0, 0), 'yaw', -1),      # yaw left (CCW): legacy yaw < 0
        (dict(), dict(yaw=5.0), (0, 0, 0), 'yaw', +1),
        (dict(), dict(), (10.0, 0, 0), 'roll', -1),         # damping of a roll rate
        (dict(), dict(), (0, 10.0, 0), 'pitch', +1),        # +gyro.y (FLU) is nose down
        (dict(), dict(), (0, 0, 10.0), 'yaw', +1),          # +gyro.z is CCW: damp with CW
    ]
    for sp, st, gyro, axis, expected in cases:
        fresh()
        cffirmware.controllerPidInit()
        # thrust 0 makes the PID reset its integrators and derivative memories to this state
        pid(make_setpoint(thrust=0.0), make_state(**st), make_sensors(*gyro), 2)
        for step in (4, 6):  # two ticks: the PID's derivative kick of its first call is gone
            ours = hybrid(make_setpoint(**sp), make_state(**st), make_sensors(*gyro), step)
            theirs = pid(make_setpoint(**sp), make_state(**st), make_sensors(*gyro), step)
        assert sign(getattr(ours, axis)) == expected, (sp, st, gyro, axis)
        assert sign(getattr(theirs, axis)) == expected, (sp, st, gyro, axis)
        # the converted gains: within 3 % of the firmware's own PID
        assert abs(getattr(ours, axis) - getattr(theirs, axis)) <= 0.03 * abs(getattr(theirs, axis)), \
            (sp, st, gyro, axis, getattr(ours, axis), getattr(theirs, axis))
        for other in {'roll', 'pitch', 'yaw'} - {axis}:
            assert abs(getattr(ours, other)) <= 2, (sp, st, gyro, other)
        assert ours.thrust == HOVER_THRUST


def test_controller_hybrid_yaw_rate_setpoint_is_fed_forward():
    fresh()
    setpoint = make_setpoint()
    setpoint.mode.yaw = cffirmware.modeVelocity
    setpoint.attitudeRate.yaw = 90.0  # deg/s, counter-clockwise
    control = hybrid(setpoint, make_state(), make_sensors())
    # -pi/2 rad/s about FRD z (counter-clockwise), plus 2 K x the 0.09 deg integrated error
    expected = -math.radians(90.0) - 2 * KP_ATTITUDE * math.sin(math.radians(0.09) / 2)
    assert abs(cffirmware.controllerOutOfTreeHybridRateSetpoint(2) - expected) < 1e-4
    assert control.yaw < 0


def test_controller_hybrid_position_mode_uses_the_firmware_position_controller():
    fresh()
    setpoint = make_setpoint()
    setpoint.mode.x = cffirmware.modeVelocity
    setpoint.mode.y = cffirmware.modeVelocity
    setpoint.mode.z = cffirmware.modeAbs
    setpoint.position.z = 0.5
    setpoint.thrust = 0.0  # ignored: the position controller sets the thrust
    state = make_state()
    state.position.z = 0.0
    control = hybrid(setpoint, state, make_sensors(), 10)  # a POSITION_RATE tick
    assert control.thrust > HOVER_THRUST  # below the target: climb
    assert control.roll == 0 and control.pitch == 0 and control.yaw == 0
