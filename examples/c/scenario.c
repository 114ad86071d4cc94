/* The firmware example's closed loop (examples/firmware-m4f/src/scenario.rs), in C, with the
 * hybrid kinematic cascade called through the C ABI (crates/hybrid-core-c).
 *
 * It prints one line per rate-loop tick in the firmware's format,
 *   step K A|R H JUMPS M_ROLL M_PITCH M_YAW ETA_E FAULT
 * (floats as their IEEE 754 bit patterns), then a summary line. The Rust test
 * crates/hybrid-core-c/tests/c_programs.rs compares every line with the Rust loop: they are
 * equal bit for bit. They can be: the plant, the noise and the thesis cascade (yaw weight 1)
 * use only + - * / and sqrt, which IEEE 754 rounds exactly, and this file performs them in
 * the Rust file's order (nalgebra's quaternion product and norm). Build it without
 * floating-point contraction (-ffp-contract=off, which -std=c11 implies): a fused
 * multiply-add would round differently.
 *
 *   cargo build -p hybrid-core-c --release
 *   cc -std=c11 -Wall -Wextra -Werror -I crates/hybrid-core-c/include examples/c/scenario.c \
 *      -L target/release -l:libhybrid_core_c.a -lm -lpthread -ldl -o scenario && ./scenario
 *
 * Frames and units: q = [w, x, y, z] rotates FRD body vectors into NED; rates rad/s, body
 * frame; moments normalized to [-1, 1]. */

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hybrid_core.h"

/* The C firmware (examples/firmware-m4f-c) marks each step for its instruction counter and
 * measures its stack; on a host these are no-ops. */
#ifdef SCENARIO_FIRMWARE
#define BEFORE_STEP() firmware_before_step()
#define AFTER_STEP() firmware_after_step()
#else
#define BEFORE_STEP() ((void)0)
#define AFTER_STEP() ((void)0)
#endif

enum { RATE_HZ = 1000, STEPS = 3000 };

/* Plant step [s], equal to the rate-loop period. */
static const float DT = 1.0f / (float)RATE_HZ;

/* Angular acceleration per unit of normalized moment [rad/s^2]: the ANT-X quadrotor's
 * tau_max / J (thesis (3.7)). */
static const float ACCEL_PER_MOMENT[3] = {54.07f, 54.07f, 19.67f};

/* Attitude noise on each quaternion component, gyro noise per axis (uniform amplitudes). */
static const float Q_NOISE = 0.02f;
static const float GYRO_NOISE = 0.05f;

/* Yaw 180 deg, then yaw 50 deg roll 20 deg handed over as the negative of its usual
 * quaternion (h jumps to -1 and the vehicle turns the short way), half of the run each. */
static const float SETPOINTS[2][4] = {
    {0.0f, 0.0f, 0.0f, 1.0f},
    {-0.89253894f, -0.1573787f, -0.07338689f, -0.41619774f},
};

/* xorshift32: the same sequence as the Rust file. */
static uint32_t noise_state = 0x2545f491u;

static float noise_next(void) {
    uint32_t x = noise_state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    noise_state = x;
    return (float)(x >> 8) * (2.0f / 16777216.0f) - 1.0f;
}

static uint32_t bits(float f) {
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* a (x) b for [w, x, y, z], in nalgebra's order of operations. */
static void quat_mul(const float a[4], const float b[4], float out[4]) {
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

int main(void) {
    HybridCascadeConfigF32 config;
    static HybridCascadeF32 ctrl; /* static storage, as firmware would have it */
    HybridConfigError error;
    memset(&error, 0, sizeof error);
    if (hybrid_cascade_f32_config_thesis(&config) != HYBRID_STATUS_OK ||
        hybrid_cascade_f32_init(&ctrl, &config, (float)RATE_HZ, &error) != HYBRID_STATUS_OK) {
        char text[128];
        hybrid_config_error_message(&error, text, sizeof text);
        fprintf(stderr, "scenario: the cascade was refused: %s\n", text);
        return 1;
    }
    /* An empty pair of marks first: the instruction counter's calibration. */
    BEFORE_STEP();
    AFTER_STEP();
    printf("c-scenario: hybrid kinematic cascade (f32) through the C ABI %s, rate loop %d Hz, "
           "attitude law every %" PRIu32 " ticks, %d ticks\n",
           hybrid_version(), RATE_HZ, config.attitude_divider, STEPS);

    float q[4] = {1.0f, 0.0f, 0.0f, 0.0f}; /* true attitude, body -> NED */
    float omega[3] = {0.0f, 0.0f, 0.0f};   /* true body rate [rad/s] */
    uint32_t jumps = 0, faults = 0;
    for (uint32_t k = 0; k < STEPS; k++) {
        uint32_t index = k * 2 / STEPS < 1 ? k * 2 / STEPS : 1;
        HybridAttitudeSetpointF32 setpoint;
        memcpy(setpoint.q_d, SETPOINTS[index], sizeof setpoint.q_d);
        setpoint.yaw_rate = 0.0f;

        float dq[3];
        for (int i = 0; i < 3; i++) {
            dq[i] = noise_next();
        }
        for (int i = 0; i < 3; i++) {
            dq[i] = dq[i] * Q_NOISE;
        }
        float dw = noise_next() * Q_NOISE;
        HybridMeasurementF32 meas;
        meas.q[0] = q[0] + dw;
        meas.q[1] = q[1] + dq[0];
        meas.q[2] = q[2] + dq[1];
        meas.q[3] = q[3] + dq[2];
        float dg[3];
        for (int i = 0; i < 3; i++) {
            dg[i] = noise_next();
        }
        for (int i = 0; i < 3; i++) {
            meas.omega[i] = omega[i] + dg[i] * GYRO_NOISE;
            meas.alpha[i] = 0.0f;
        }

        HybridCascadeOutputF32 out;
        BEFORE_STEP();
        HybridStatus status = hybrid_cascade_f32_step(&ctrl, &meas, &setpoint, &out);
        AFTER_STEP();
        if (status != HYBRID_STATUS_OK && status != HYBRID_STATUS_INPUT_FAULT) {
            fprintf(stderr, "scenario: step %" PRIu32 ": %s\n", k, hybrid_status_message(status));
            return 1;
        }

        /* Semi-implicit Euler: rate first, then q <- normalize(q + dt/2 q (x) [0, omega]). */
        for (int i = 0; i < 3; i++) {
            omega[i] = omega[i] + (ACCEL_PER_MOMENT[i] * out.moments[i]) * DT;
        }
        const float w[4] = {0.0f, omega[0], omega[1], omega[2]};
        float q_dot[4];
        quat_mul(q, w, q_dot);
        float next[4];
        for (int i = 0; i < 4; i++) {
            next[i] = q[i] + (q_dot[i] * 0.5f) * DT;
        }
        /* nalgebra's norm of (x, y, z, w): (x^2 + z^2) + (y^2 + w^2). */
        float n2 = (next[1] * next[1] + next[3] * next[3]) + (next[2] * next[2] + next[0] * next[0]);
        if (isfinite(n2) && !(n2 < 1e-12f)) {
            float n = sqrtf(n2);
            for (int i = 0; i < 4; i++) {
                q[i] = next[i] / n;
            }
        }

        jumps = out.jumps;
        faults += out.fault != 0;
        printf("step %" PRIu32 " %c %+d %" PRIu32 " %08" PRIx32 " %08" PRIx32 " %08" PRIx32
               " %08" PRIx32 " %d\n",
               k, out.attitude_tick ? 'A' : 'R', (int)out.h, out.jumps, bits(out.moments[0]),
               bits(out.moments[1]), bits(out.moments[2]), bits(out.q_e[0]), out.fault != 0);
    }
#ifdef SCENARIO_FIRMWARE
    printf("memory state=%u stack_step=%" PRIu32 "\n", (unsigned)sizeof ctrl, firmware_step_stack());
#endif
    printf("done ticks=%d jumps=%" PRIu32 " faults=%" PRIu32 "\n", STEPS, jumps, faults);
    return faults == 0 ? 0 : 1;
}
