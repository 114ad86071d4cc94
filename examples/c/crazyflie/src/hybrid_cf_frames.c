/* hybrid_cf_frames.c: the Crazyflie's frames and units <-> the hybrid core's. The
 * derivations are in hybrid_cf_frames.h, next to each declaration. Float arithmetic only
 * (the firmware builds with -Wdouble-promotion -Werror). */

#include "hybrid_cf_frames.h"

#include <math.h>

/* pi / 180 and 180 / pi, in float. */
static const float DEG_TO_RAD = 0.017453292f;
static const float RAD_TO_DEG = 57.29578f;

void hybrid_cf_quat_to_ned(float w, float x, float y, float z, float q_ned[4]) {
    q_ned[0] = w;
    q_ned[1] = x;
    q_ned[2] = -y;
    q_ned[3] = -z;
}

void hybrid_cf_quat_xyzw_to_ned(const float q_xyzw[4], float q_ned[4]) {
    hybrid_cf_quat_to_ned(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2], q_ned);
}

void hybrid_cf_quat_from_ned(const float q_ned[4], float q_cf_wxyz[4]) {
    q_cf_wxyz[0] = q_ned[0];
    q_cf_wxyz[1] = q_ned[1];
    q_cf_wxyz[2] = -q_ned[2];
    q_cf_wxyz[3] = -q_ned[3];
}

void hybrid_cf_gyro_to_frd(float gx_deg_s, float gy_deg_s, float gz_deg_s, float omega_frd[3]) {
    omega_frd[0] = gx_deg_s * DEG_TO_RAD;
    omega_frd[1] = -gy_deg_s * DEG_TO_RAD;
    omega_frd[2] = -gz_deg_s * DEG_TO_RAD;
}

void hybrid_cf_frd_to_flu(const float v_frd[3], float v_flu[3]) {
    v_flu[0] = v_frd[0];
    v_flu[1] = -v_frd[1];
    v_flu[2] = -v_frd[2];
}

void hybrid_cf_euler_to_ned(float roll_deg, float pitch_legacy_deg, float yaw_deg, float q_ned[4]) {
    const float half = 0.5f * DEG_TO_RAD;
    const float cr = cosf(roll_deg * half), sr = sinf(roll_deg * half);
    const float cp = cosf(pitch_legacy_deg * half), sp = sinf(pitch_legacy_deg * half);
    /* NED yaw = -(Crazyflie yaw). */
    const float cy = cosf(-yaw_deg * half), sy = sinf(-yaw_deg * half);
    /* qz(yaw) (x) qy(pitch) (x) qx(roll). */
    q_ned[0] = cy * cp * cr + sy * sp * sr;
    q_ned[1] = cy * cp * sr - sy * sp * cr;
    q_ned[2] = cy * sp * cr + sy * cp * sr;
    q_ned[3] = sy * cp * cr - cy * sp * sr;
}

float hybrid_cf_quat_yaw_deg(float w, float x, float y, float z) {
    return atan2f(2.0f * (w * z + x * y), 1.0f - 2.0f * (y * y + z * z)) * RAD_TO_DEG;
}

float hybrid_cf_yaw_rate_to_ned(float yaw_rate_deg_s) {
    return -yaw_rate_deg_s * DEG_TO_RAD;
}

float hybrid_cf_wrap_deg(float angle_deg) {
    if (!isfinite(angle_deg)) {
        return angle_deg;
    }
    float a = fmodf(angle_deg, 360.0f); /* (-360, 360), exact */
    if (a > 180.0f) {
        a -= 360.0f;
    } else if (a < -180.0f) {
        a += 360.0f;
    }
    return a;
}

void hybrid_cf_quat_align(float q[4], const float ref[4]) {
    const float dot = q[0] * ref[0] + q[1] * ref[1] + q[2] * ref[2] + q[3] * ref[3];
    if (dot < 0.0f) {
        for (int i = 0; i < 4; i++) {
            q[i] = -q[i];
        }
    }
}

static int16_t legacy(float m) {
    if (isnan(m)) {
        return 0;
    }
    if (m > 1.0f) {
        m = 1.0f;
    } else if (m < -1.0f) {
        m = -1.0f;
    }
    const float v = m * HYBRID_CF_LEGACY_SCALE; /* [-32767, 32767] */
    return (int16_t)(v >= 0.0f ? v + 0.5f : v - 0.5f);
}

void hybrid_cf_moments_to_legacy(const float moments[3], int16_t *roll, int16_t *pitch, int16_t *yaw) {
    *roll = legacy(moments[0]);
    *pitch = legacy(moments[1]);
    *yaw = legacy(moments[2]);
}

void hybrid_cf_cascade_config(const HybridCfPidGains *pid, uint32_t attitude_divider, float delta,
                              HybridCascadeConfigF32 *out) {
    /* Normalized moment per PWM-per-deg unit: (180 / pi) / 32767. */
    const float per_rad = RAD_TO_DEG / HYBRID_CF_LEGACY_SCALE;
    for (int i = 0; i < 3; i++) {
        out->attitude.kp[i] = pid->attitude_kp[i];
        out->attitude.rate_limit[i] = HYBRID_CF_RATE_LIMIT;
        out->rate.gain_p[i] = pid->rate_kp[i] * per_rad;
        out->rate.gain_i[i] = pid->rate_ki[i] * per_rad;
        out->rate.gain_d[i] = pid->rate_kd[i] * per_rad;
        out->rate.gain_ff[i] = pid->rate_kff[i] * per_rad;
        out->rate.integrator_limit[i] =
            pid->rate_ki[i] * pid->rate_integration_limit[i] / HYBRID_CF_LEGACY_SCALE;
    }
    out->attitude.yaw_weight = 1.0f;
    out->attitude.sign_rule = HYBRID_SIGN_HYSTERESIS;
    out->attitude.delta = delta;
    out->attitude_divider = attitude_divider;
}
