/* The Crazyflie frame and unit conversions (examples/c/crazyflie/src/hybrid_cf_frames.c)
 * against hand-computed values, and the Crazyflie controller's pipeline in closed loop with
 * the C ABI: no firmware needed. Built with -std=c11 -Wall -Wextra -Werror -pedantic (and
 * once with -fsanitize=address,undefined) by tests/crazyflie_frames.rs.
 *
 * Crazyflie conventions (crazyflie-firmware at 2a18fc29, stabilizer_types.h): body x
 * forward, y left, z up; world z up; quaternion (w, x, y, z) body -> world; legacy Euler
 * angles in degrees, pitch nose-up positive, yaw counter-clockwise positive; legacy
 * outputs with FRD signs. The core: NED, FRD, q = [w, x, y, z] body -> NED. */

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hybrid_cf_frames.h"
#include "hybrid_core.h"

static int checks = 0;
static int failures = 0;

#define CHECK(cond)                                                                  \
    do {                                                                             \
        checks++;                                                                    \
        if (!(cond)) {                                                               \
            failures++;                                                              \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                            \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                                \
    do {                                                                                     \
        const double a_ = (a), b_ = (b);                                                     \
        checks++;                                                                            \
        if (!(fabs(a_ - b_) <= (tol))) {                                                     \
            failures++;                                                                      \
            fprintf(stderr, "%s:%d: %s = %.9g, expected %s = %.9g (tol %g)\n", __FILE__,     \
                    __LINE__, #a, a_, #b, b_, (double)(tol));                                \
        }                                                                                    \
    } while (0)

static const double PI = 3.14159265358979323846;

static double rad(double deg) {
    return deg * PI / 180.0;
}

static void check_quat(const float q[4], double w, double x, double y, double z, double tol) {
    CHECK_NEAR(q[0], w, tol);
    CHECK_NEAR(q[1], x, tol);
    CHECK_NEAR(q[2], y, tol);
    CHECK_NEAR(q[3], z, tol);
}

/* v rotated by the unit quaternion q = [w, x, y, z]: R(q) v. */
static void rotate(const float q[4], const double v[3], double out[3]) {
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    out[0] = (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2];
    out[1] = 2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2];
    out[2] = 2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}

/* a (x) b, [w, x, y, z]. */
static void qmul(const double a[4], const double b[4], double out[4]) {
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

/* The Crazyflie's quaternion for legacy angles [deg], built in its own frames:
 * Rz(yaw) Ry(-pitch_legacy) Rx(roll) about the FLU / z-up axes. */
static void cf_quat(double roll, double pitch_legacy, double yaw, float out[4]) {
    const double qz[4] = {cos(rad(yaw) / 2), 0, 0, sin(rad(yaw) / 2)};
    const double qy[4] = {cos(rad(-pitch_legacy) / 2), 0, sin(rad(-pitch_legacy) / 2), 0};
    const double qx[4] = {cos(rad(roll) / 2), sin(rad(roll) / 2), 0, 0};
    double t[4], q[4];
    qmul(qz, qy, t);
    qmul(t, qx, q);
    for (int i = 0; i < 4; i++) {
        out[i] = (float)q[i];
    }
}

static void nose_up_pitch(void) {
    /* Legacy pitch +10 deg = nose up: in FLU a rotation of -10 deg about y (left). */
    float q_cf[4], q_ned[4], q_euler[4];
    cf_quat(0, 10, 0, q_cf);
    check_quat(q_cf, cos(rad(5)), 0, -sin(rad(5)), 0, 1e-7);
    hybrid_cf_quat_to_ned(q_cf[0], q_cf[1], q_cf[2], q_cf[3], q_ned);
    /* In FRD a rotation of +10 deg about y (right): NED pitch +10, nose up. */
    check_quat(q_ned, cos(rad(5)), 0, sin(rad(5)), 0, 1e-7);
    hybrid_cf_euler_to_ned(0.0f, 10.0f, 0.0f, q_euler);
    check_quat(q_euler, cos(rad(5)), 0, sin(rad(5)), 0, 1e-7);
    /* The nose points up in both worlds: +z in the CF's, -z (up) in NED. */
    const double x_axis[3] = {1, 0, 0};
    double nose_cf[3], nose_ned[3];
    rotate(q_cf, x_axis, nose_cf);
    rotate(q_ned, x_axis, nose_ned);
    CHECK_NEAR(nose_cf[2], sin(rad(10)), 1e-6);
    CHECK_NEAR(nose_ned[2], -sin(rad(10)), 1e-6);
}

static void yaw_left(void) {
    /* CF yaw +30 deg: counter-clockwise seen from above (to the left). */
    float q_cf[4], q_ned[4], q_euler[4];
    cf_quat(0, 0, 30, q_cf);
    hybrid_cf_quat_to_ned(q_cf[0], q_cf[1], q_cf[2], q_cf[3], q_ned);
    /* NED yaw -30 deg. */
    check_quat(q_ned, cos(rad(15)), 0, 0, -sin(rad(15)), 1e-7);
    const double ned_yaw =
        atan2(2.0 * (q_ned[0] * q_ned[3] + q_ned[1] * q_ned[2]), 1.0 - 2.0 * (q_ned[2] * q_ned[2] + q_ned[3] * q_ned[3]));
    CHECK_NEAR(ned_yaw, rad(-30), 1e-6);
    hybrid_cf_euler_to_ned(0.0f, 0.0f, 30.0f, q_euler);
    check_quat(q_euler, cos(rad(15)), 0, 0, -sin(rad(15)), 1e-7);
    CHECK_NEAR(hybrid_cf_quat_yaw_deg(q_cf[0], q_cf[1], q_cf[2], q_cf[3]), 30.0, 1e-4);
    /* The nose: toward +y (left) in the CF's world, toward -y (west of north) in NED. */
    const double x_axis[3] = {1, 0, 0};
    double nose_cf[3], nose_ned[3];
    rotate(q_cf, x_axis, nose_cf);
    rotate(q_ned, x_axis, nose_ned);
    CHECK_NEAR(nose_cf[1], sin(rad(30)), 1e-6);
    CHECK_NEAR(nose_ned[1], -sin(rad(30)), 1e-6);
    /* A yaw-rate setpoint of +90 deg/s (CCW) is -pi/2 rad/s about NED down. */
    CHECK_NEAR(hybrid_cf_yaw_rate_to_ned(90.0f), -PI / 2, 1e-6);
}

static void roll_right(void) {
    /* CF roll +20 deg = right side down: about x (forward) in both conventions. */
    float q_cf[4], q_ned[4];
    cf_quat(20, 0, 0, q_cf);
    hybrid_cf_quat_to_ned(q_cf[0], q_cf[1], q_cf[2], q_cf[3], q_ned);
    check_quat(q_ned, cos(rad(10)), sin(rad(10)), 0, 0, 1e-7);
    /* FRD's y (right wing) points down in NED (+z). */
    const double y_axis[3] = {0, 1, 0};
    double right_wing[3];
    rotate(q_ned, y_axis, right_wing);
    CHECK_NEAR(right_wing[2], sin(rad(20)), 1e-6);
}

static void field_order_and_inverse(void) {
    /* quaternion_t's memory order is x, y, z, w. */
    const float xyzw[4] = {0.1f, 0.2f, 0.3f, 0.927362f};
    float q_ned[4], back[4];
    hybrid_cf_quat_xyzw_to_ned(xyzw, q_ned);
    check_quat(q_ned, 0.927362f, 0.1f, -0.2f, -0.3f, 0);
    hybrid_cf_quat_from_ned(q_ned, back);
    check_quat(back, 0.927362f, 0.1f, 0.2f, 0.3f, 0);
}

/* R_ned = F R_cf F for arbitrary attitudes, and the legacy Euler path agrees. */
static void general_attitudes(void) {
    const double angles[][3] = {
        {10, 20, 30}, {-35, 12, 170}, {60, -45, -100}, {-5, 80, 179}, {170, 5, -60},
    };
    for (size_t k = 0; k < sizeof angles / sizeof angles[0]; k++) {
        float q_cf[4], q_ned[4], q_euler[4];
        cf_quat(angles[k][0], angles[k][1], angles[k][2], q_cf);
        hybrid_cf_quat_to_ned(q_cf[0], q_cf[1], q_cf[2], q_cf[3], q_ned);
        for (int j = 0; j < 3; j++) {
            /* column j: R_ned e_j = F R_cf F e_j */
            double e[3] = {0, 0, 0}, fe[3] = {0, 0, 0}, r_ned[3], r_cf[3];
            e[j] = 1;
            fe[j] = j == 0 ? 1 : -1;
            rotate(q_ned, e, r_ned);
            rotate(q_cf, fe, r_cf);
            CHECK_NEAR(r_ned[0], r_cf[0], 1e-6);
            CHECK_NEAR(r_ned[1], -r_cf[1], 1e-6);
            CHECK_NEAR(r_ned[2], -r_cf[2], 1e-6);
        }
        hybrid_cf_euler_to_ned((float)angles[k][0], (float)angles[k][1], (float)angles[k][2], q_euler);
        hybrid_cf_quat_align(q_euler, q_ned);
        check_quat(q_euler, q_ned[0], q_ned[1], q_ned[2], q_ned[3], 2e-6);
        CHECK_NEAR(hybrid_cf_quat_yaw_deg(q_cf[0], q_cf[1], q_cf[2], q_cf[3]), angles[k][2], 1e-3);
    }
}

static void gyro_axes(void) {
    float w[3];
    hybrid_cf_gyro_to_frd(10.0f, 20.0f, 30.0f, w);
    CHECK_NEAR(w[0], rad(10), 1e-7);  /* roll rate, right side going down */
    CHECK_NEAR(w[1], -rad(20), 1e-7); /* +gyro.y (FLU) is nose down: FRD q < 0 */
    CHECK_NEAR(w[2], -rad(30), 1e-7); /* +gyro.z is CCW: FRD r < 0 */
}

/* The firmware's legacy quadrotor mixer (power_distribution_quadrotor.c, its equations as
 * read: m1 = T - r + p + y, m2 = T - r - p - y, m3 = T + r - p + y, m4 = T + r + p - y with
 * r = roll / 2, p = pitch / 2; motors M1 front right, M2 back right, M3 back left, M4 front
 * left, M1 and M3 with clockwise drag torque), then the torques in FLU [N m] for a linear
 * thrust k [N per PWM unit]. */
static const double ARM = 0.707106781 * 0.046;     /* ARM_LENGTH (cf2) */
static const double K_THRUST = 0.12 / 65535.0;     /* THRUST_MAX per motor at full PWM */
static const double THRUST_TO_TORQUE = 0.0069929;  /* THRUST2TORQUE [m] */

static void legacy_mixer_torque(double thrust, int16_t roll, int16_t pitch, int16_t yaw, double tau_flu[3]) {
    const double r = roll / 2.0, p = pitch / 2.0, y = yaw;
    double m[4] = {thrust - r + p + y, thrust - r - p - y, thrust + r - p + y, thrust + r + p - y};
    double f[4];
    for (int i = 0; i < 4; i++) {
        m[i] = m[i] < 0 ? 0 : (m[i] > 65535 ? 65535 : m[i]);
        f[i] = K_THRUST * m[i];
    }
    tau_flu[0] = ARM * (-f[0] - f[1] + f[2] + f[3]);
    tau_flu[1] = -ARM * (f[0] - f[1] - f[2] + f[3]);
    tau_flu[2] = THRUST_TO_TORQUE * (-f[0] + f[1] - f[2] + f[3]);
}

static void torques_back(void) {
    int16_t r, p, y;
    const float m[3] = {0.5f, -0.25f, 1.0f};
    hybrid_cf_moments_to_legacy(m, &r, &p, &y);
    CHECK(r == 16384 && p == -8192 && y == 32767);
    const float big[3] = {2.0f, -1.5f, NAN};
    hybrid_cf_moments_to_legacy(big, &r, &p, &y);
    CHECK(r == 32767 && p == -32767 && y == 0);
    float flu[3];
    hybrid_cf_frd_to_flu(m, flu);
    CHECK(flu[0] == 0.5f && flu[1] == 0.25f && flu[2] == -1.0f);

    /* Each FRD moment, through the legacy output and the mixer, is the same torque in FLU:
     * F (x, y, z) = (x, -y, -z). */
    for (int axis = 0; axis < 3; axis++) {
        float frd[3] = {0, 0, 0}, expected[3];
        frd[axis] = 0.2f;
        hybrid_cf_frd_to_flu(frd, expected);
        hybrid_cf_moments_to_legacy(frd, &r, &p, &y);
        double tau[3];
        legacy_mixer_torque(30000, r, p, y, tau);
        for (int i = 0; i < 3; i++) {
            if (i == axis) {
                CHECK(tau[i] * expected[i] > 0);
            } else {
                CHECK_NEAR(tau[i], 0, 1e-12);
            }
        }
    }
}

static void wrap_and_align(void) {
    CHECK_NEAR(hybrid_cf_wrap_deg(190.0f), -170.0, 1e-4);
    CHECK_NEAR(hybrid_cf_wrap_deg(-190.0f), 170.0, 1e-4);
    CHECK_NEAR(hybrid_cf_wrap_deg(540.0f), 180.0, 1e-4);
    CHECK_NEAR(hybrid_cf_wrap_deg(-180.0f), -180.0, 0);
    CHECK_NEAR(hybrid_cf_wrap_deg(45.0f), 45.0, 0);
    /* Yaw 179.9 and -179.9 deg: the same rotation up to 0.2 deg, opposite quaternions by
     * the Euler formula; aligned with the first, the second is continuous with it. */
    float a[4], b[4];
    hybrid_cf_euler_to_ned(0.0f, 0.0f, 179.9f, a);
    hybrid_cf_euler_to_ned(0.0f, 0.0f, -179.9f, b);
    CHECK(a[0] * b[0] + a[3] * b[3] < -0.99f);
    hybrid_cf_quat_align(b, a);
    CHECK(a[0] * b[0] + a[3] * b[3] > 0.99f);
}

static void gain_conversion(void) {
    /* The cf2 platform's stock PID (platform_defaults_cf2.h at 2a18fc29). */
    const HybridCfPidGains cf2 = {
        .attitude_kp = {6.0f, 6.0f, 6.0f},
        .rate_kp = {250.0f, 250.0f, 120.0f},
        .rate_ki = {500.0f, 500.0f, 16.7f},
        .rate_kd = {2.5f, 2.5f, 0.0f},
        .rate_kff = {0.0f, 0.0f, 0.0f},
        .rate_integration_limit = {33.3f, 33.3f, 166.7f},
    };
    HybridCascadeConfigF32 c;
    memset(&c, 0xff, sizeof c);
    hybrid_cf_cascade_config(&cf2, 2, 0.11f, &c);
    /* P = K (180/pi) / 32767, by hand: 250 * 57.2958 / 32767 = 0.437145. */
    CHECK_NEAR(c.rate.gain_p[0], 0.4371454, 1e-6);
    CHECK_NEAR(c.rate.gain_p[1], 0.4371454, 1e-6);
    CHECK_NEAR(c.rate.gain_p[2], 0.2098298, 1e-6);
    CHECK_NEAR(c.rate.gain_i[0], 0.8742909, 1e-6);
    CHECK_NEAR(c.rate.gain_i[2], 0.0292013, 1e-6);
    CHECK_NEAR(c.rate.gain_d[0], 0.0043715, 1e-6);
    CHECK_NEAR(c.rate.gain_d[2], 0.0, 0);
    CHECK_NEAR(c.rate.gain_ff[1], 0.0, 0);
    /* integrator limit = K_i * limit / 32767: 500 * 33.3 / 32767, 16.7 * 166.7 / 32767. */
    CHECK_NEAR(c.rate.integrator_limit[0], 0.5081332, 1e-6);
    CHECK_NEAR(c.rate.integrator_limit[2], 0.0849602, 1e-6);
    CHECK_NEAR(c.attitude.kp[0], 6.0, 0);
    CHECK_NEAR(c.attitude.kp[2], 6.0, 0);
    CHECK_NEAR(c.attitude.rate_limit[1], rad(2000), 1e-5);
    CHECK_NEAR(c.attitude.yaw_weight, 1.0, 0);
    CHECK(c.attitude.sign_rule == HYBRID_SIGN_HYSTERESIS);
    CHECK_NEAR(c.attitude.delta, 0.11, 1e-7);
    CHECK(c.attitude_divider == 2);
    HybridCascadeF32 cascade;
    CHECK(hybrid_cascade_f32_init(&cascade, &c, 1000.0f, NULL) == HYBRID_STATUS_OK);
}

/* --- closed loop: the controller's pipeline on a rigid-body Crazyflie ------------------ */

/* Inertia [kg m^2] (the firmware's Brescianini controller's cf2 values). */
static const double J[3] = {16.6e-6, 16.6e-6, 29.3e-6};
/* Motor (thrust) time constant [s]: of the order reported for the Crazyflie's motors. It
 * matters: on a lag-free rigid body the firmware's own rate D gain, converted or not, is at
 * the edge of stability per tick (b D = 7.2e-3 rad/s^2 per legacy unit x 143 units per
 * rad/s^2 = 1.03 for roll and pitch), for its PID as for this cascade. */
static const double MOTOR_TAU = 0.02;

typedef struct {
    double q[4];     /* CF quaternion, FLU -> z-up world */
    double omega[3]; /* rad/s, FLU */
    double tau[3];   /* torque [N m], FLU, lagging the command */
} Plant;

static void plant_step(Plant *s, const double tau_cmd[3], double dt) {
    double jw[3], wdot[3];
    const double *tau = s->tau;
    for (int i = 0; i < 3; i++) {
        s->tau[i] += (tau_cmd[i] - s->tau[i]) * dt / MOTOR_TAU;
        jw[i] = J[i] * s->omega[i];
    }
    /* J w' = tau - w x J w */
    wdot[0] = (tau[0] - (s->omega[1] * jw[2] - s->omega[2] * jw[1])) / J[0];
    wdot[1] = (tau[1] - (s->omega[2] * jw[0] - s->omega[0] * jw[2])) / J[1];
    wdot[2] = (tau[2] - (s->omega[0] * jw[1] - s->omega[1] * jw[0])) / J[2];
    for (int i = 0; i < 3; i++) {
        s->omega[i] += wdot[i] * dt;
    }
    /* q <- q (x) exp(omega dt / 2) */
    const double n = sqrt(s->omega[0] * s->omega[0] + s->omega[1] * s->omega[1] + s->omega[2] * s->omega[2]);
    double dq[4] = {1, 0, 0, 0};
    if (n > 0) {
        const double h = n * dt / 2, k = sin(h) / n;
        dq[0] = cos(h);
        dq[1] = s->omega[0] * k;
        dq[2] = s->omega[1] * k;
        dq[3] = s->omega[2] * k;
    }
    double q[4];
    qmul(s->q, dq, q);
    const double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) {
        s->q[i] = q[i] / norm;
    }
}

/* The plant's legacy angles [deg]: roll, nose-up pitch, CCW yaw. */
static void legacy_euler(const Plant *s, double out[3]) {
    const double w = s->q[0], x = s->q[1], y = s->q[2], z = s->q[3];
    out[0] = atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)) * 180 / PI;
    out[1] = -asin(fmax(-1.0, fmin(1.0, 2 * (w * y - x * z)))) * 180 / PI;
    out[2] = atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) * 180 / PI;
}

static double angle_diff(double a, double b) {
    double d = fmod(a - b, 360.0);
    if (d > 180) {
        d -= 360;
    } else if (d < -180) {
        d += 360;
    }
    return d;
}

typedef struct {
    HybridCascadeF32 cascade;
    float q_d_prev[4];
    float omega_prev[3];
    int ticks;
} Controller;

/* What controller_hybrid.c does per tick, without the firmware types. */
static void controller_tick(Controller *c, const Plant *s, const float sp_deg[3], int16_t out[3], HybridCascadeOutputF32 *o) {
    const float dt = 0.001f;
    HybridMeasurementF32 m;
    hybrid_cf_quat_to_ned((float)s->q[0], (float)s->q[1], (float)s->q[2], (float)s->q[3], m.q);
    hybrid_cf_gyro_to_frd((float)(s->omega[0] * 180 / PI), (float)(s->omega[1] * 180 / PI),
                          (float)(s->omega[2] * 180 / PI), m.omega);
    for (int i = 0; i < 3; i++) {
        m.alpha[i] = c->ticks == 0 ? 0.0f : (m.omega[i] - c->omega_prev[i]) / dt;
        c->omega_prev[i] = m.omega[i];
    }
    HybridAttitudeSetpointF32 sp;
    hybrid_cf_euler_to_ned(sp_deg[0], sp_deg[1], sp_deg[2], sp.q_d);
    hybrid_cf_quat_align(sp.q_d, c->ticks == 0 ? m.q : c->q_d_prev);
    memcpy(c->q_d_prev, sp.q_d, sizeof c->q_d_prev);
    sp.yaw_rate = 0.0f;
    const HybridStatus st = hybrid_cascade_f32_step(&c->cascade, &m, &sp, o);
    CHECK(st == HYBRID_STATUS_OK);
    hybrid_cf_moments_to_legacy(o->moments, &out[0], &out[1], &out[2]);
    c->ticks++;
}

/* Flies `seconds` toward sp_deg; returns the final legacy angles' largest error [deg] (and
 * checks that the vehicle has come to rest). */
static double fly(Controller *c, Plant *s, const float sp_deg[3], double seconds, HybridCascadeOutputF32 *o) {
    const int steps = (int)(seconds * 1000);
    for (int k = 0; k < steps; k++) {
        int16_t u[3];
        double tau[3];
        controller_tick(c, s, sp_deg, u, o);
        legacy_mixer_torque(36000, u[0], u[1], u[2], tau);
        plant_step(s, tau, 0.001);
    }
    double e[3];
    legacy_euler(s, e);
    double worst = 0;
    for (int i = 0; i < 3; i++) {
        const double d = fabs(angle_diff(e[i], sp_deg[i]));
        worst = d > worst ? d : worst;
    }
    for (int i = 0; i < 3; i++) {
        CHECK(fabs(s->omega[i]) < rad(1.0));
    }
    printf("flew to (%g, %g, %g) deg: at (%.3f, %.3f, %.3f), h %d, jumps %u\n", sp_deg[0], sp_deg[1],
           sp_deg[2], e[0], e[1], e[2], o->h, (unsigned)o->jumps);
    return worst;
}

static void closed_loop(void) {
    const HybridCfPidGains cf2 = {
        .attitude_kp = {6.0f, 6.0f, 6.0f},
        .rate_kp = {250.0f, 250.0f, 120.0f},
        .rate_ki = {500.0f, 500.0f, 16.7f},
        .rate_kd = {2.5f, 2.5f, 0.0f},
        .rate_kff = {0.0f, 0.0f, 0.0f},
        .rate_integration_limit = {33.3f, 33.3f, 166.7f},
    };
    HybridCascadeConfigF32 config;
    hybrid_cf_cascade_config(&cf2, 2, 0.11f, &config);
    Controller c;
    memset(&c, 0, sizeof c);
    CHECK(hybrid_cascade_f32_init(&c.cascade, &config, 1000.0f, NULL) == HYBRID_STATUS_OK);
    Plant s = {{1, 0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    HybridCascadeOutputF32 o;

    /* Within 1 deg: after a large turn the yaw rate integrator (the stock I gain, 16.7 PWM
     * per deg) unwinds over seconds, leaving a few tenths of a degree, as it would for the
     * firmware's PID. A wrong sign anywhere in the conversions would diverge instead. */
    const double tolerance = 1.0;

    /* A tilt (right side down, nose down) and a yaw to the left: every axis's sign. */
    const float step1[3] = {10.0f, -5.0f, 60.0f};
    CHECK(fly(&c, &s, step1, 2.0, &o) < tolerance);
    CHECK(o.h == 1 && o.jumps == 0);

    /* A 170 deg yaw to the right, then 180 deg: large errors, inside the hysteresis band at
     * the start; the hybrid law turns without a jump and settles. */
    const float step2[3] = {0.0f, 0.0f, -110.0f};
    CHECK(fly(&c, &s, step2, 3.0, &o) < tolerance);
    const float step3[3] = {0.0f, 0.0f, 70.0f};
    CHECK(fly(&c, &s, step3, 3.0, &o) < tolerance);
    CHECK(o.h == 1 && o.jumps == 0);
}

int main(void) {
    nose_up_pitch();
    yaw_left();
    roll_right();
    field_order_and_inverse();
    general_attitudes();
    gyro_axes();
    torques_back();
    wrap_and_align();
    gain_conversion();
    closed_loop();
    printf("%d checks, %d failed\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
