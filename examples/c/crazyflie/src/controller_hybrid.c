/* controller_hybrid.c: a Crazyflie out-of-tree controller that flies the hybrid cascade of
 * crates/hybrid-core-c (attitude P law with the hysteresis sign rule (2.13), then PX4's
 * rate PID) in place of the firmware's attitude and rate PIDs.
 *
 * This file is the firmware plumbing: it reads the firmware's types, converts them with
 * hybrid_cf_frames.c (firmware-independent, where every frame and unit conversion and the
 * gain conversion are derived), steps the cascade and writes control_t. It includes the
 * firmware's headers and calls its API; it contains none of its code. The choices, in short
 * (README.md has them in full):
 * - rates: called every stabilizer tick (RATE_MAIN_LOOP, 1 kHz), it steps the cascade every
 *   call, so the rate PID runs at 1 kHz on every gyro sample, and the attitude law every
 *   RATE_MAIN_LOOP / ATTITUDE_RATE = 2nd call, at the firmware's ATTITUDE_RATE (500 Hz);
 * - gains: the firmware's own PID_* parameters of the platform, converted to the core's
 *   units (hybrid_cf_cascade_config);
 * - output: controlModeLegacy, int16 roll/pitch/yaw = 32767 x the normalized FRD moments,
 *   the mixer and the thrust scale the stock PID uses, so its gains carry over through one
 *   scale (the D term differences the gyro at 1 kHz where the stock PID does at 500 Hz, so
 *   gyro noise meets about twice the D gain);
 * - thrust: the setpoint's (manual), or the firmware's PID position controller's when
 *   mode.x/y/z ask for it (at POSITION_RATE, as controllerPid does); thrust 0 outputs zero
 *   and re-arms the cascade (h = +1), as controllerPid resets its PIDs;
 * - yaw: modeAbs takes attitude.yaw; modeVelocity integrates attitudeRate.yaw into the yaw
 *   setpoint and feeds it forward as the core's yaw_rate; mode.quat takes the quaternion's
 *   yaw (as controllerPid); roll/pitch rate modes (modeVelocity) are not supported: their
 *   axes are flown in angle mode on setpoint->attitude (0 in a rate packet).
 */

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "autoconf.h"
#include "controller.h"
#include "log.h"
#include "param.h"
#include "platform_defaults.h"
#include "position_controller.h"
#include "stabilizer_types.h"

#define DEBUG_MODULE "HYBRID"
#include "debug.h"

#include "controller_hybrid.h"
#include "hybrid_cf_frames.h"
#include "hybrid_core.h"

#if (RATE_MAIN_LOOP % ATTITUDE_RATE) != 0
#error "ATTITUDE_RATE must divide RATE_MAIN_LOOP"
#endif

/* Rate-loop ticks per attitude-law tick: 1000 / 500 = 2. */
#define HYBRID_ATTITUDE_DIVIDER (RATE_MAIN_LOOP / ATTITUDE_RATE)
/* Stabilizer period [s]. */
static const float DT = 1.0f / (float)RATE_MAIN_LOOP;

/* The cascade and whether its init succeeded (static storage, 8-aligned by its uint64_t
 * words; normal .bss, not CCM). The config in force is hybrid_cascade_f32_config's. */
static HybridCascadeF32 cascade;
static int initStatus = HYBRID_STATUS_NOT_INITIALIZED;
static bool isInit;

/* Setpoint state, in the firmware's legacy degrees (roll, nose-up pitch, CCW yaw), like
 * controllerPid's attitudeDesired; the thrust in PWM units. */
static attitude_t attitudeDesired;
static float thrustDesired;
/* Re-armed: the next tick takes the measured yaw as the yaw setpoint, starts q_d in the
 * measured attitude's hemisphere and the angular acceleration at zero. */
static bool rearmed = true;
static float qdPrev[4];
static float omegaPrev[3];
static setpoint_mode_t previousMode;

/* Parameters (hybrid.delta, hybrid.baseline) and the values in force. */
static float paramDelta = HYBRID_CF_DEFAULT_DELTA;
static uint8_t paramBaseline = 0;
static float appliedDelta = HYBRID_CF_DEFAULT_DELTA;
static uint8_t appliedBaseline = 0;

/* The last output, and what the log group reads. */
static HybridCascadeOutputF32 last;
/* Consecutive ticks with an input fault (a NaN or zero attitude, non-finite gyro). */
static uint32_t faultTicks;
/* After this many (50 ms) the held moments are dropped: zero moments, thrust kept, until the
 * inputs are good again (the supervisor decides what else to do). */
#define HYBRID_CF_FAULT_HOLD_TICKS 50u
static int8_t logH = 1;
static uint32_t logJumps;
static float logEtaE;
static uint8_t logFault;

/* The firmware's stock PID gains of this platform (platform_defaults_*.h). */
static const HybridCfPidGains STOCK_PID = {
    .attitude_kp = {(float)PID_ROLL_KP, (float)PID_PITCH_KP, (float)PID_YAW_KP},
    .rate_kp = {(float)PID_ROLL_RATE_KP, (float)PID_PITCH_RATE_KP, (float)PID_YAW_RATE_KP},
    .rate_ki = {(float)PID_ROLL_RATE_KI, (float)PID_PITCH_RATE_KI, (float)PID_YAW_RATE_KI},
    .rate_kd = {(float)PID_ROLL_RATE_KD, (float)PID_PITCH_RATE_KD, (float)PID_YAW_RATE_KD},
    .rate_kff = {(float)PID_ROLL_RATE_KFF, (float)PID_PITCH_RATE_KFF, (float)PID_YAW_RATE_KFF},
    .rate_integration_limit = {(float)PID_ROLL_RATE_INTEGRATION_LIMIT,
                               (float)PID_PITCH_RATE_INTEGRATION_LIMIT,
                               (float)PID_YAW_RATE_INTEGRATION_LIMIT},
};

static void configFor(float delta, uint8_t baseline, HybridCascadeConfigF32 *out) {
    hybrid_cf_cascade_config(&STOCK_PID, HYBRID_ATTITUDE_DIVIDER, delta, out);
    out->attitude.sign_rule = baseline ? HYBRID_SIGN_PX4_CANONICAL : HYBRID_SIGN_HYSTERESIS;
}

/* The refusal on the console: the status, and for a config the field, axis and problem
 * (HYBRID_PROBLEM_*). Not hybrid_config_error_message: its number formatting would link
 * Rust's core::fmt (some 25 KB of flash) for a message no one reads in flight. */
static void printRefusal(const char *what, int status, const HybridConfigError *error) {
    if (status == HYBRID_STATUS_INVALID_CONFIG) {
        DEBUG_PRINT("%s refused: %s (%s[%d], problem %u)\n", what, hybrid_status_message(status),
                    error->field, (int)error->axis, (unsigned)error->problem);
    } else {
        DEBUG_PRINT("%s refused: %s\n", what, hybrid_status_message(status));
    }
}

/* Retunes the running cascade (keeps h, the jumps and the integrators); on refusal nothing
 * changes and the parameters are set back to the values in force. */
static bool apply(float delta, uint8_t baseline) {
    HybridCascadeConfigF32 next;
    configFor(delta, baseline, &next);
    HybridConfigError error;
    const int status = hybrid_cascade_f32_set_config(&cascade, &next, &error);
    if (status != HYBRID_STATUS_OK) {
        printRefusal("hybrid parameters", status, &error);
        paramDelta = appliedDelta;
        paramBaseline = appliedBaseline;
        return false;
    }
    appliedDelta = paramDelta = delta;
    appliedBaseline = paramBaseline = baseline;
    return true;
}

static void rearm(void) {
    if (isInit) {
        hybrid_cascade_f32_reset(&cascade, 1);
    }
    rearmed = true;
    memset(&last, 0, sizeof last);
    last.h = 1;
    logH = 1;
    logJumps = 0;
}

void controllerOutOfTreeInit(void) {
    positionControllerInit();
    HybridCascadeConfigF32 config;
    HybridConfigError error;
    /* The parameters are only validated while this controller runs: values written while
     * another one flew are checked here, and replaced by the defaults if refused. */
    configFor(paramDelta, paramBaseline, &config);
    initStatus = hybrid_cascade_f32_init(&cascade, &config, (float)RATE_MAIN_LOOP, &error);
    if (initStatus == HYBRID_STATUS_INVALID_CONFIG) {
        printRefusal("hybrid parameters", initStatus, &error);
        paramDelta = HYBRID_CF_DEFAULT_DELTA;
        paramBaseline = 0;
        configFor(paramDelta, paramBaseline, &config);
        initStatus = hybrid_cascade_f32_init(&cascade, &config, (float)RATE_MAIN_LOOP, &error);
    }
    isInit = initStatus == HYBRID_STATUS_OK;
    if (!isInit) {
        printRefusal("hybrid cascade init", initStatus, &error);
    }
    appliedDelta = paramDelta;
    appliedBaseline = paramBaseline;
    memset(&previousMode, 0, sizeof previousMode);
    attitudeDesired = (attitude_t){0};
    thrustDesired = 0.0f;
    rearm();
}

bool controllerOutOfTreeTest(void) {
    return isInit;
}

static void zeroOutput(control_t *control) {
    control->controlMode = controlModeLegacy;
    control->roll = 0;
    control->pitch = 0;
    control->yaw = 0;
    control->thrust = 0.0f;
}

/* controllerPid's reinitialization of the position controller (and of the roll/pitch
 * setpoints it writes). */
static void resetPositionController(const state_t *state) {
    positionControllerResetAllPID(state->position.x, state->position.y, state->position.z);
    positionControllerResetAllfilters();
    attitudeDesired.roll = state->attitude.roll;
    attitudeDesired.pitch = state->attitude.pitch;
}

void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep) {
    if (!isInit) {
        zeroOutput(control);
        return;
    }
    /* Parameters written by the param task since the last tick (polled here, so that the
     * cascade is only touched from this task). NaN compares unequal and is refused. */
    if (paramDelta != appliedDelta || paramBaseline != appliedBaseline) {
        apply(paramDelta, paramBaseline);
    }
    if (memcmp(&setpoint->mode, &previousMode, sizeof previousMode) != 0) {
        resetPositionController(state);
        previousMode = setpoint->mode;
    }
    if (rearmed) {
        attitudeDesired.yaw = state->attitude.yaw;
    }

    /* Yaw setpoint [deg, CCW] and feed-forward [rad/s about NED down]. */
    float yawRate = 0.0f;
    if (setpoint->mode.yaw == modeVelocity) {
        attitudeDesired.yaw = hybrid_cf_wrap_deg(attitudeDesired.yaw + setpoint->attitudeRate.yaw * DT);
        yawRate = hybrid_cf_yaw_rate_to_ned(setpoint->attitudeRate.yaw);
    } else if (setpoint->mode.yaw == modeAbs) {
        attitudeDesired.yaw = setpoint->attitude.yaw;
    } else if (setpoint->mode.quat == modeAbs) {
        attitudeDesired.yaw =
            hybrid_cf_quat_yaw_deg(setpoint->attitudeQuaternion.w, setpoint->attitudeQuaternion.x,
                                   setpoint->attitudeQuaternion.y, setpoint->attitudeQuaternion.z);
    }

    /* Position modes: the firmware's own position controller writes the thrust and the
     * roll/pitch setpoints, at POSITION_RATE, as in controllerPid. */
    const bool positionMode = setpoint->mode.x != modeDisable || setpoint->mode.y != modeDisable ||
                              setpoint->mode.z != modeDisable;
    if (positionMode && RATE_DO_EXECUTE(POSITION_RATE, stabilizerStep)) {
        positionController(&thrustDesired, &attitudeDesired, setpoint, state);
    }
    if (setpoint->mode.z == modeDisable) {
        thrustDesired = setpoint->thrust;
    }
    if (setpoint->mode.x == modeDisable || setpoint->mode.y == modeDisable) {
        attitudeDesired.roll = setpoint->attitude.roll;
        attitudeDesired.pitch = setpoint->attitude.pitch;
    }

    if (thrustDesired == 0.0f) {
        /* Motors off (and the supervisor's zeroed setpoint while disarmed): zero output,
         * re-arm the cascade and the position controller, like controllerPid. */
        zeroOutput(control);
        resetPositionController(state);
        rearm();
        return;
    }

    HybridMeasurementF32 m;
    hybrid_cf_quat_to_ned(state->attitudeQuaternion.w, state->attitudeQuaternion.x,
                          state->attitudeQuaternion.y, state->attitudeQuaternion.z, m.q);
    hybrid_cf_gyro_to_frd(sensors->gyro.x, sensors->gyro.y, sensors->gyro.z, m.omega);
    for (int i = 0; i < 3; i++) {
        /* The rate PID's D term is on the measured angular acceleration: the difference of
         * consecutive gyro samples, as the firmware's rate PID differentiates its input. */
        m.alpha[i] = rearmed ? 0.0f : (m.omega[i] - omegaPrev[i]) / DT;
        omegaPrev[i] = m.omega[i];
    }

    HybridAttitudeSetpointF32 sp;
    hybrid_cf_euler_to_ned(attitudeDesired.roll, attitudeDesired.pitch, attitudeDesired.yaw, sp.q_d);
    /* Keep q_d continuous in time (the first one in the measured attitude's hemisphere). */
    hybrid_cf_quat_align(sp.q_d, rearmed ? m.q : qdPrev);
    memcpy(qdPrev, sp.q_d, sizeof qdPrev);
    sp.yaw_rate = yawRate;
    rearmed = false;

    const int status = hybrid_cascade_f32_step(&cascade, &m, &sp, &last);
    control->controlMode = controlModeLegacy;
    faultTicks = status == HYBRID_STATUS_INPUT_FAULT ? faultTicks + 1 : 0;
    if (status == HYBRID_STATUS_OK ||
        (status == HYBRID_STATUS_INPUT_FAULT && faultTicks <= HYBRID_CF_FAULT_HOLD_TICKS)) {
        /* On a short input fault the output holds the previous moments (never NaN). */
        hybrid_cf_moments_to_legacy(last.moments, &control->roll, &control->pitch, &control->yaw);
    } else {
        control->roll = 0;
        control->pitch = 0;
        control->yaw = 0;
    }
    control->thrust = thrustDesired;

    logH = last.h;
    logJumps = last.jumps;
    logEtaE = last.q_e[0];
    logFault = last.fault;
}

bool controllerOutOfTreeHybridSetDelta(float delta) {
    if (!isInit) {
        return false;
    }
    return apply(delta, 0);
}

bool controllerOutOfTreeHybridSetBaseline(bool baseline) {
    if (!isInit) {
        return false;
    }
    return apply(appliedDelta, baseline ? 1 : 0);
}

float controllerOutOfTreeHybridDelta(void) {
    return appliedDelta;
}

bool controllerOutOfTreeHybridBaseline(void) {
    return appliedBaseline != 0;
}

int8_t controllerOutOfTreeHybridH(void) {
    int8_t h = 1;
    uint32_t jumps = 0;
    if (isInit && hybrid_cascade_f32_logic(&cascade, &h, &jumps) == HYBRID_STATUS_OK) {
        return h;
    }
    return 1;
}

uint32_t controllerOutOfTreeHybridJumps(void) {
    int8_t h = 1;
    uint32_t jumps = 0;
    if (isInit && hybrid_cascade_f32_logic(&cascade, &h, &jumps) == HYBRID_STATUS_OK) {
        return jumps;
    }
    return 0;
}

float controllerOutOfTreeHybridEtaE(void) {
    return last.q_e[0];
}

float controllerOutOfTreeHybridMoment(int axis) {
    return (axis >= 0 && axis < 3) ? last.moments[axis] : 0.0f;
}

float controllerOutOfTreeHybridRateSetpoint(int axis) {
    return (axis >= 0 && axis < 3) ? last.rate_sp[axis] : 0.0f;
}

uint8_t controllerOutOfTreeHybridFault(void) {
    return last.fault;
}

int controllerOutOfTreeHybridInitStatus(void) {
    return initStatus;
}

/**
 * The hybrid attitude controller (out-of-tree controller, stabilizer.controller = 6).
 */
PARAM_GROUP_START(hybrid)
/**
 * @brief Hysteresis half-width delta of the sign rule, >= 0 (default 0.11; 0: discontinuous
 * sign, >= 1: never jumps). Refused values are set back.
 */
PARAM_ADD(PARAM_FLOAT, delta, &paramDelta)
/**
 * @brief 1: PX4's baseline sign rule (no hysteresis) instead of the hybrid one (default 0).
 */
PARAM_ADD(PARAM_UINT8, baseline, &paramBaseline)
PARAM_GROUP_STOP(hybrid)

/**
 * The hybrid attitude controller's logic and output.
 */
LOG_GROUP_START(hybrid)
/**
 * @brief The logic variable h, +1 or -1
 */
LOG_ADD(LOG_INT8, h, &logH)
/**
 * @brief Jumps of h since the last re-arm
 */
LOG_ADD(LOG_UINT32, jumps, &logJumps)
/**
 * @brief eta_e, the scalar part of the attitude error quaternion
 */
LOG_ADD(LOG_FLOAT, etaE, &logEtaE)
/**
 * @brief Normalized roll moment [-1, 1]
 */
LOG_ADD(LOG_FLOAT, mRoll, &last.moments[0])
/**
 * @brief Normalized pitch moment [-1, 1] (nose up positive)
 */
LOG_ADD(LOG_FLOAT, mPitch, &last.moments[1])
/**
 * @brief Normalized yaw moment [-1, 1] (clockwise seen from above positive)
 */
LOG_ADD(LOG_FLOAT, mYaw, &last.moments[2])
/**
 * @brief HYBRID_FAULT_* bits of the last tick
 */
LOG_ADD(LOG_UINT8, fault, &logFault)
LOG_GROUP_STOP(hybrid)
