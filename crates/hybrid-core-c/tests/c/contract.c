/* The C ABI's contract, from C: status codes for null, misaligned and uninitialized states,
 * refused configs named in words, NaN inputs held, the hybrid sign's hysteresis, the rate
 * PID's terms against hand-computed values, states as plain data. Built with -Wall -Wextra
 * -Werror (and once with -fsanitize=address,undefined) by tests/c_programs.rs. */

#include <math.h>
#include <stdalign.h>
#include <stdio.h>
#include <string.h>

#include "hybrid_core.h"

static int checks = 0;
static int failures = 0;

#define CHECK(cond)                                                        \
    do {                                                                   \
        checks++;                                                          \
        if (!(cond)) {                                                     \
            failures++;                                                    \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                  \
    } while (0)

static const float LEVEL[4] = {1.0f, 0.0f, 0.0f, 0.0f};

static HybridMeasurementF32 measurement(const float q[4], float p, float qr, float r) {
    HybridMeasurementF32 m;
    memcpy(m.q, q, sizeof m.q);
    m.omega[0] = p;
    m.omega[1] = qr;
    m.omega[2] = r;
    m.alpha[0] = m.alpha[1] = m.alpha[2] = 0.0f;
    return m;
}

static HybridAttitudeSetpointF32 hold(const float q[4]) {
    HybridAttitudeSetpointF32 sp;
    memcpy(sp.q_d, q, sizeof sp.q_d);
    sp.yaw_rate = 0.0f;
    return sp;
}

static void messages(void) {
    for (int s = 0; s <= 6; s++) {
        CHECK(strlen(hybrid_status_message(s)) > 0);
    }
    CHECK(strcmp(hybrid_status_message(HYBRID_STATUS_OK), "ok") == 0);
    CHECK(strcmp(hybrid_status_message(99), "unknown status code") == 0);
    CHECK(strlen(hybrid_version()) > 0);
}

static void null_and_uninitialized(void) {
    HybridCascadeConfigF32 config;
    CHECK(hybrid_cascade_f32_config_thesis(NULL) == HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_cascade_f32_config_thesis(&config) == HYBRID_STATUS_OK);
    CHECK(hybrid_cascade_f32_init(NULL, &config, 1000.0f, NULL) == HYBRID_STATUS_NULL_POINTER);
    HybridCascadeF32 ctrl;
    memset(&ctrl, 0, sizeof ctrl);
    CHECK(hybrid_cascade_f32_init(&ctrl, NULL, 1000.0f, NULL) == HYBRID_STATUS_NULL_POINTER);

    /* Zeroed storage is not a controller. */
    HybridMeasurementF32 m = measurement(LEVEL, 0, 0, 0);
    HybridAttitudeSetpointF32 sp = hold(LEVEL);
    HybridCascadeOutputF32 out;
    CHECK(hybrid_cascade_f32_step(&ctrl, &m, &sp, &out) == HYBRID_STATUS_NOT_INITIALIZED);
    int8_t h = 0;
    uint32_t jumps = 7;
    CHECK(hybrid_cascade_f32_logic(&ctrl, &h, &jumps) == HYBRID_STATUS_NOT_INITIALIZED);
    CHECK(h == 0 && jumps == 7);

    CHECK(hybrid_cascade_f32_init(&ctrl, &config, 1000.0f, NULL) == HYBRID_STATUS_OK);
    CHECK(hybrid_cascade_f32_step(&ctrl, NULL, &sp, &out) == HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_cascade_f32_step(&ctrl, &m, NULL, &out) == HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_cascade_f32_step(&ctrl, &m, &sp, NULL) == HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_cascade_f32_logic(&ctrl, NULL, &jumps) == HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_cascade_f32_step(&ctrl, &m, &sp, &out) == HYBRID_STATUS_OK);
    CHECK(out.attitude_tick && out.h == 1 && out.jumps == 0 && out.fault == 0);
    CHECK(out.moments[0] == 0.0f && out.moments[1] == 0.0f && out.moments[2] == 0.0f);
    CHECK(hybrid_cascade_f32_reset(&ctrl, 0) == HYBRID_STATUS_INVALID_ARGUMENT);
    CHECK(hybrid_cascade_f32_reset(&ctrl, -1) == HYBRID_STATUS_OK);
    CHECK(hybrid_cascade_f32_logic(&ctrl, &h, &jumps) == HYBRID_STATUS_OK && h == -1);

    /* The tag is per type (and per build): an attitude law's storage is no Mayhew law. */
    HybridAttitudeConfigF32 ac;
    HybridAttitudeF32 law;
    hybrid_attitude_f32_config_thesis(&ac);
    CHECK(hybrid_attitude_f32_init(&law, &ac, 250.0f, NULL) == HYBRID_STATUS_OK);
    HybridMayhewF32 *not_mayhew = (HybridMayhewF32 *)(void *)&law;
    CHECK(hybrid_mayhew_f32_logic(not_mayhew, &h, &jumps) == HYBRID_STATUS_NOT_INITIALIZED);
    CHECK(hybrid_attitude_f32_logic(&law, &h, &jumps) == HYBRID_STATUS_OK);

    /* Every other law refuses a null state too. */
    CHECK(hybrid_attitude_f32_step(NULL, LEVEL, NULL, NULL) == HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_rate_f32_update(NULL, NULL, NULL, NULL, false, NULL) ==
          HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_mayhew_f64_step(NULL, NULL, NULL, NULL) == HYBRID_STATUS_NULL_POINTER);
    CHECK(hybrid_reference_f64_step(NULL, NULL, NULL) == HYBRID_STATUS_NULL_POINTER);
}

static void misaligned(void) {
    static alignas(8) unsigned char buffer[sizeof(HybridCascadeF32) + 8];
    HybridCascadeConfigF32 config;
    hybrid_cascade_f32_config_thesis(&config);
    /* Cast through void: this is exactly the mistake the check is for. */
    HybridCascadeF32 *odd = (HybridCascadeF32 *)(void *)(buffer + 4);
    CHECK(hybrid_cascade_f32_init(odd, &config, 1000.0f, NULL) == HYBRID_STATUS_MISALIGNED);
    HybridCascadeF32 *even = (HybridCascadeF32 *)(void *)(buffer + 8);
    CHECK(hybrid_cascade_f32_init(even, &config, 1000.0f, NULL) == HYBRID_STATUS_OK);
}

static void refused_configs(void) {
    HybridCascadeConfigF32 good, bad;
    hybrid_cascade_f32_config_thesis(&good);
    HybridCascadeF32 ctrl;
    HybridConfigError error;
    char text[128];
    CHECK(hybrid_cascade_f32_init(&ctrl, &good, 1000.0f, &error) == HYBRID_STATUS_OK);
    CHECK(hybrid_cascade_f32_reset(&ctrl, -1) == HYBRID_STATUS_OK);

    bad = good;
    bad.attitude.kp[2] = -1.0f;
    CHECK(hybrid_cascade_f32_set_config(&ctrl, &bad, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "attitude.kp") == 0 && error.axis == 2);
    CHECK(error.problem == HYBRID_PROBLEM_NEGATIVE && error.value == -1.0);
    CHECK(hybrid_config_error_message(&error, text, sizeof text) > 0);
    CHECK(strcmp(text, "attitude.kp[2]: must be >= 0 (got -1)") == 0);
    /* Refused: the state is untouched (h still -1, the old gains in force). */
    int8_t h;
    uint32_t jumps;
    hybrid_cascade_f32_logic(&ctrl, &h, &jumps);
    CHECK(h == -1);
    HybridCascadeConfigF32 in_force;
    CHECK(hybrid_cascade_f32_config(&ctrl, &in_force) == HYBRID_STATUS_OK);
    CHECK(in_force.attitude.kp[2] == good.attitude.kp[2]);

    bad = good;
    bad.attitude.yaw_weight = 1.5f;
    CHECK(hybrid_cascade_f32_init(&ctrl, &bad, 1000.0f, &error) == HYBRID_STATUS_INVALID_CONFIG);
    hybrid_config_error_message(&error, text, sizeof text);
    CHECK(strcmp(text, "attitude.yaw_weight: must be in [0, 1] (got 1.5)") == 0);
    CHECK(error.problem == HYBRID_PROBLEM_OUT_OF_RANGE && error.min == 0.0 && error.max == 1.0);

    bad = good;
    bad.rate.gain_i[0] = NAN;
    CHECK(hybrid_cascade_f32_init(&ctrl, &bad, 1000.0f, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "rate.gain_i") == 0 && error.problem == HYBRID_PROBLEM_NOT_FINITE);
    CHECK(isnan(error.value));

    bad = good;
    bad.attitude_divider = 0;
    CHECK(hybrid_cascade_f32_init(&ctrl, &bad, 1000.0f, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "attitude_divider") == 0 && error.problem == HYBRID_PROBLEM_ZERO);

    bad = good;
    bad.attitude.sign_rule = 7;
    CHECK(hybrid_cascade_f32_init(&ctrl, &bad, 1000.0f, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "attitude.sign_rule") == 0);
    CHECK(error.problem == HYBRID_PROBLEM_UNKNOWN_VALUE);

    bad = good;
    bad.attitude.delta = -0.1f;
    CHECK(hybrid_cascade_f32_init(&ctrl, &bad, 1000.0f, NULL) == HYBRID_STATUS_INVALID_CONFIG);

    CHECK(hybrid_cascade_f32_init(&ctrl, &good, 0.0f, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "sample_rate_hz") == 0);
    CHECK(hybrid_cascade_f32_init(&ctrl, &good, NAN, &error) == HYBRID_STATUS_INVALID_CONFIG);

    /* A short buffer: truncated, NUL-terminated, the full length returned. */
    bad = good;
    bad.attitude.kp[2] = -1.0f;
    hybrid_cascade_f32_init(&ctrl, &bad, 1000.0f, &error);
    char small[8];
    size_t need = hybrid_config_error_message(&error, small, sizeof small);
    CHECK(need == strlen("attitude.kp[2]: must be >= 0 (got -1)"));
    CHECK(strcmp(small, "attitud") == 0);
    CHECK(hybrid_config_error_message(&error, NULL, 0) == need);
    CHECK(hybrid_config_error_message(NULL, small, sizeof small) == 0);

    HybridMayhewConfigF64 mayhew;
    HybridMayhewF64 law;
    hybrid_mayhew_f64_config_thesis(&mayhew);
    mayhew.k_omega[1] = 5.0; /* no longer symmetric */
    CHECK(hybrid_mayhew_f64_init(&law, &mayhew, 500.0, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "torque.k_omega") == 0);
    hybrid_mayhew_f64_config_thesis(&mayhew);
    mayhew.sign_rule = HYBRID_SIGN_PX4_CANONICAL;
    CHECK(hybrid_mayhew_f64_init(&law, &mayhew, 500.0, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(error.problem == HYBRID_PROBLEM_UNKNOWN_VALUE);

    HybridReferenceConfigF32 filter;
    HybridReferenceF32 ref;
    hybrid_reference_f32_config_thesis(&filter);
    filter.natural_frequency = 0.0f;
    CHECK(hybrid_reference_f32_init(&ref, &filter, 1000.0f, NULL, &error) ==
          HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "reference.natural_frequency") == 0);
}

static void nan_inputs_are_held(void) {
    HybridCascadeConfigF32 config;
    hybrid_cascade_f32_config_thesis(&config);
    HybridCascadeF32 ctrl;
    hybrid_cascade_f32_init(&ctrl, &config, 1000.0f, NULL);
    const float yawed[4] = {0.9238795f, 0.0f, 0.0f, 0.38268343f}; /* yaw 45 deg */
    HybridMeasurementF32 m = measurement(LEVEL, 0, 0, 0);
    HybridAttitudeSetpointF32 sp = hold(yawed);
    HybridCascadeOutputF32 first, out;
    CHECK(hybrid_cascade_f32_step(&ctrl, &m, &sp, &first) == HYBRID_STATUS_OK);
    CHECK(first.moments[2] > 0.0f); /* turns towards +yaw */

    m.q[0] = NAN;
    /* Four ticks: the attitude law's next tick sees the NaN. */
    for (int i = 0; i < 4; i++) {
        HybridStatus s = hybrid_cascade_f32_step(&ctrl, &m, &sp, &out);
        CHECK(s == (i == 3 ? HYBRID_STATUS_INPUT_FAULT : HYBRID_STATUS_OK));
    }
    CHECK(out.fault == (HYBRID_FAULT_ATTITUDE | HYBRID_FAULT_HELD));
    CHECK(out.rate_sp[2] == first.rate_sp[2]); /* held rate setpoint */
    CHECK(isfinite(out.moments[0]) && isfinite(out.moments[1]) && isfinite(out.moments[2]));

    HybridMeasurementF32 bad_gyro = measurement(LEVEL, 0, INFINITY, 0);
    CHECK(hybrid_cascade_f32_step(&ctrl, &bad_gyro, &sp, &out) == HYBRID_STATUS_INPUT_FAULT);
    CHECK((out.fault & HYBRID_FAULT_RATES) != 0);
    CHECK(isfinite(out.moments[0]) && isfinite(out.moments[1]) && isfinite(out.moments[2]));

    HybridReferenceConfigF64 fc;
    HybridReferenceF64 filter;
    hybrid_reference_f64_config_thesis(&fc);
    const double level[4] = {1, 0, 0, 0}, nan_q[4] = {NAN, 0, 0, 0};
    CHECK(hybrid_reference_f64_init(&filter, &fc, 1000.0, level, NULL) == HYBRID_STATUS_OK);
    HybridReferenceSampleF64 sample;
    CHECK(hybrid_reference_f64_step(&filter, nan_q, &sample) == HYBRID_STATUS_INPUT_FAULT);
    CHECK(sample.fault == HYBRID_FAULT_SETPOINT && sample.q_d[0] == 1.0);
}

static void hysteresis(void) {
    /* The attitude law alone, thesis gains, delta = 0.11, level setpoint. The vehicle at yaw
     * 190 deg (q = [-sin 5, 0, 0, cos 5], eta_e = -0.087, inside the band) keeps h = +1 and
     * turns the long way (yaw rate < 0, back through 180 to 0); at yaw 200 deg (eta_e =
     * -0.174, past -delta) h jumps to -1 and it turns the short way (yaw rate > 0). */
    HybridAttitudeConfigF32 config;
    hybrid_attitude_f32_config_thesis(&config);
    HybridAttitudeF32 law;
    CHECK(hybrid_attitude_f32_init(&law, &config, 250.0f, NULL) == HYBRID_STATUS_OK);
    const float yaw190[4] = {-0.08715574f, 0.0f, 0.0f, 0.9961947f};
    const float yaw200[4] = {-0.17364818f, 0.0f, 0.0f, 0.98480775f};
    HybridAttitudeSetpointF32 sp = hold(LEVEL);
    HybridAttitudeOutputF32 out;
    CHECK(hybrid_attitude_f32_step(&law, yaw190, &sp, &out) == HYBRID_STATUS_OK);
    CHECK(out.h == 1 && !out.jumped && out.jumps == 0);
    CHECK(out.q_e[0] < 0.0f && out.q_e[0] > -0.11f);
    CHECK(out.rate_sp[2] < 0.0f);
    CHECK(hybrid_attitude_f32_step(&law, yaw200, &sp, &out) == HYBRID_STATUS_OK);
    CHECK(out.h == -1 && out.jumped && out.jumps == 1);
    CHECK(out.rate_sp[2] > 0.0f);
    /* Back inside the band: h stays -1 (hysteresis: no chattering). */
    CHECK(hybrid_attitude_f32_step(&law, yaw190, &sp, &out) == HYBRID_STATUS_OK);
    CHECK(out.h == -1 && out.jumps == 1 && out.rate_sp[2] > 0.0f);

    /* The baseline switches at eta_e = 0, with no memory: short way at once. */
    HybridAttitudeF32 baseline;
    config.sign_rule = HYBRID_SIGN_PX4_CANONICAL;
    CHECK(hybrid_attitude_f32_init(&baseline, &config, 250.0f, NULL) == HYBRID_STATUS_OK);
    CHECK(hybrid_attitude_f32_step(&baseline, yaw190, &sp, &out) == HYBRID_STATUS_OK);
    CHECK(out.h == -1 && out.rate_sp[2] > 0.0f);
}

static void rate_terms(void) {
    /* PX4 defaults at 1 kHz: error 1 rad/s on roll gives P = 0.15, i (before) 0, i after one
     * step 0.2 * 1 * 0.001 * (1 - (1 / 6.98)^2) (PX4's fade above 400 deg/s). */
    HybridRateConfigF64 config;
    hybrid_rate_f64_config_px4_default(&config);
    HybridRateF64 pid;
    CHECK(hybrid_rate_f64_init(&pid, &config, 1000.0, NULL) == HYBRID_STATUS_OK);
    const double omega[3] = {0, 0, 0}, sp[3] = {1, 0, 0}, alpha[3] = {2, 0, 0};
    HybridRateOutputF64 out;
    CHECK(hybrid_rate_f64_update(&pid, omega, sp, alpha, false, &out) == HYBRID_STATUS_OK);
    CHECK(fabs(out.p[0] - 0.15) < 1e-15 && out.i[0] == 0.0);
    CHECK(fabs(out.d[0] - (-0.006)) < 1e-15);
    CHECK(fabs(out.torque[0] - 0.144) < 1e-15);
    double integral[3];
    CHECK(hybrid_rate_f64_integral(&pid, integral) == HYBRID_STATUS_OK);
    double fade = 1.0 / (400.0 * 3.14159265358979323846 / 180.0);
    CHECK(fabs(integral[0] - 0.2 * 1e-3 * (1.0 - fade * fade)) < 1e-15);
    /* Saturated positive on roll: a positive error no longer integrates. */
    CHECK(hybrid_rate_f64_set_saturation(&pid, HYBRID_AXIS_ROLL, 0) == HYBRID_STATUS_OK);
    hybrid_rate_f64_update(&pid, omega, sp, NULL, false, &out);
    double after[3];
    hybrid_rate_f64_integral(&pid, after);
    CHECK(after[0] == integral[0]);
    CHECK(hybrid_rate_f64_reset(&pid) == HYBRID_STATUS_OK);
    hybrid_rate_f64_integral(&pid, after);
    CHECK(after[0] == 0.0);

    /* A new period (PX4's dt): the next step integrates by exactly that dt. */
    CHECK(hybrid_rate_f64_set_period(&pid, 0.004, NULL) == HYBRID_STATUS_OK);
    const double both[3] = {1, 0, 1};
    hybrid_rate_f64_update(&pid, omega, both, NULL, false, &out);
    hybrid_rate_f64_integral(&pid, after);
    CHECK(fabs(after[0] - 0.2 * 0.004 * (1.0 - fade * fade)) < 1e-15);
    CHECK(fabs(after[2] - 0.1 * 0.004 * (1.0 - fade * fade)) < 1e-15);
    HybridConfigError error;
    CHECK(hybrid_rate_f64_set_period(&pid, 0.0, &error) == HYBRID_STATUS_INVALID_CONFIG);
    CHECK(strcmp(error.field, "sample_period") == 0);
    /* One axis reset: roll zero, yaw kept. */
    CHECK(hybrid_rate_f64_reset_axes(&pid, HYBRID_AXIS_ROLL) == HYBRID_STATUS_OK);
    double kept[3];
    hybrid_rate_f64_integral(&pid, kept);
    CHECK(kept[0] == 0.0 && kept[2] == after[2]);
    CHECK(hybrid_rate_f64_reset_axes(&pid, 8) == HYBRID_STATUS_INVALID_ARGUMENT);
}

static void plain_data(void) {
    /* A memcpy of a state is a snapshot: both copies step identically afterwards. */
    HybridCascadeConfigF64 config;
    hybrid_cascade_f64_config_px4_default(&config);
    HybridCascadeF64 a, b;
    CHECK(hybrid_cascade_f64_init(&a, &config, 1000.0, NULL) == HYBRID_STATUS_OK);
    HybridMeasurementF64 m = {{0.7071067811865476, 0.7071067811865476, 0, 0}, {0.1, 0, 0}, {0, 0, 0}};
    HybridAttitudeSetpointF64 sp = {{1, 0, 0, 0}, 0.3};
    HybridCascadeOutputF64 oa, ob;
    for (int i = 0; i < 10; i++) {
        hybrid_cascade_f64_step(&a, &m, &sp, &oa);
    }
    memcpy(&b, &a, sizeof a);
    for (int i = 0; i < 10; i++) {
        hybrid_cascade_f64_step(&a, &m, &sp, &oa);
        hybrid_cascade_f64_step(&b, &m, &sp, &ob);
        CHECK(memcmp(&oa.moments, &ob.moments, sizeof oa.moments) == 0);
    }
    CHECK(oa.moments[0] < 0.0); /* rolled +90 deg: roll back */
}

int main(void) {
    messages();
    null_and_uninitialized();
    misaligned();
    refused_configs();
    nan_inputs_are_held();
    hysteresis();
    rate_terms();
    plain_data();
    printf("contract: %d checks, %d failed\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
