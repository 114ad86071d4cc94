/* hybrid_cf_frames.h: the Crazyflie's frames and units <-> the hybrid core's.
 *
 * Pure functions on floats; no firmware header, so they build and are tested anywhere
 * (crates/hybrid-core-c/tests/crazyflie_frames.rs runs tests/c/crazyflie_frames.c on them).
 * src/controller_hybrid.c does the firmware-type plumbing around them.
 *
 * The two conventions
 * -------------------
 * Core (SPEC section 1, crates/hybrid-core-c): world NED, body FRD (x forward, y right,
 * z down), q = [w, x, y, z] rotating body vectors into NED, radians, rad/s; the cascades'
 * output is normalized moments (roll, pitch, yaw) in [-1, 1] about the FRD axes.
 *
 * Crazyflie (crazyflie-firmware, stabilizer_types.h; read at commit 2a18fc29):
 * - body frame x forward, y left, z up (FLU); world frame right-handed with z up (gravity
 *   along -z; x/y those of the positioning system, or the initial heading without one):
 *   "ENU-like", east and north are not guaranteed;
 * - state->attitudeQuaternion rotates FLU body vectors into that world; it is a union whose
 *   memory order is x, y, z, w (q0 aliases x, not w): read the fields by name;
 * - gyro (sensorData_t.gyro) in deg/s about the FLU axes;
 * - Euler angles in degrees, ZYX, "legacy": roll positive right side down, yaw positive
 *   counter-clockwise seen from above, and pitch stored negated (state->attitude.pitch =
 *   -pitch of the FLU quaternion), so that the legacy pitch is positive nose up;
 * - legacy control output (controlModeLegacy): int16 roll, pitch, yaw added to the PWM
 *   thrust by the mixer. From the quadrotor mixer's signs, positive legacy roll rolls right
 *   side down, positive pitch pitches nose up, positive yaw turns clockwise seen from above:
 *   the signs of FRD moments.
 *
 * The one map between them
 * ------------------------
 * F = diag(1, -1, -1), the rotation by 180 deg about x, takes FLU to FRD and the z-up
 * world to the z-down one: x_ned = x_cf, y_ned = -y_cf, z_ned = -z_cf ("north" = the CF
 * world's x, "east" = its -y). Every conversion below follows from it; each function says
 * how. */

#ifndef HYBRID_CF_FRAMES_H
#define HYBRID_CF_FRAMES_H

#include <stdint.h>

#include "hybrid_core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Legacy output units per normalized moment: the full int16 range the firmware's own PID
 * saturates to (+-INT16_MAX, saturateSignedInt16), so that moment +-1 is legacy +-32767. */
#define HYBRID_CF_LEGACY_SCALE 32767.0f

/* The gyro's range on the Crazyflie 2.x (BMI088 configured at +-2000 deg/s) [rad/s]; the
 * body-rate limit of the attitude law, since the firmware's attitude PID has none. */
#define HYBRID_CF_RATE_LIMIT 34.906586f

/* The thesis' hysteresis half-width (2.13), the default of the `hybrid.delta` parameter. */
#define HYBRID_CF_DEFAULT_DELTA 0.11f

/* Attitude quaternion: Crazyflie (w, x, y, z), FLU body -> z-up world, to the core's
 * [w, x, y, z], FRD body -> NED.
 * Derivation: v_ned = F v_cfworld and v_frd = F v_flu, so R_ned = F R_cf F. F is the
 * rotation by 180 deg about x, quaternion f = (0, 1, 0, 0), so q_ned = f (x) q_cf (x) f^-1
 * = (w, R_f (x, y, z)) = (w, x, -y, -z). The sign of q is kept (no canonicalization):
 * a continuous estimator quaternion stays continuous, which the hysteresis relies on. */
void hybrid_cf_quat_to_ned(float w, float x, float y, float z, float q_ned[4]);

/* The same from the firmware's quaternion_t memory order [x, y, z, w]. */
void hybrid_cf_quat_xyzw_to_ned(const float q_xyzw[4], float q_ned[4]);

/* The inverse: core [w, x, y, z] (FRD -> NED) to Crazyflie [w, x, y, z] (FLU -> z-up
 * world). F F = I, so it is the same map: (w, x, -y, -z). */
void hybrid_cf_quat_from_ned(const float q_ned[4], float q_cf_wxyz[4]);

/* Gyro: Crazyflie deg/s about FLU to rad/s about FRD: omega_frd = F omega_flu * pi/180 =
 * (gx, -gy, -gz) * pi/180. (The firmware's PID negates gyro.y alone because its legacy
 * pitch is nose-up positive; FRD flips z too.) */
void hybrid_cf_gyro_to_frd(float gx_deg_s, float gy_deg_s, float gz_deg_s, float omega_frd[3]);

/* A vector in FRD to FLU (and back: F is its own inverse): (x, -y, -z). For example the
 * core's moments to the firmware's force-torque convention (torqueX, torqueY, torqueZ). */
void hybrid_cf_frd_to_flu(const float v_frd[3], float v_flu[3]);

/* Legacy Euler angles [deg] (state->attitude, setpoint->attitude: roll, legacy pitch
 * nose-up positive, yaw counter-clockwise positive) to the core's q_d [w, x, y, z] (FRD ->
 * NED).
 * Derivation: with R_cf = Rz(psi) Ry(theta) Rx(phi) (ZYX, FLU, z-up), F Rz(psi) F =
 * Rz(-psi), F Ry(theta) F = Ry(-theta), F Rx(phi) F = Rx(phi), so R_ned = Rz(-psi)
 * Ry(-theta) Rx(phi): NED roll = phi, NED pitch = -theta = the legacy pitch, NED yaw = -psi.
 * Then the ZYX quaternion q = qz(yaw) (x) qy(pitch) (x) qx(roll), each q_axis(a) =
 * (cos a/2, sin a/2 along the axis). Its sign is the formula's; see hybrid_cf_quat_align. */
void hybrid_cf_euler_to_ned(float roll_deg, float pitch_legacy_deg, float yaw_deg, float q_ned[4]);

/* The Crazyflie's yaw [deg, counter-clockwise positive] of a Crazyflie quaternion (w, x, y,
 * z): atan2(2 (w z + x y), 1 - 2 (y^2 + z^2)), the ZYX yaw (the firmware's quat2rpy z). */
float hybrid_cf_quat_yaw_deg(float w, float x, float y, float z);

/* A yaw-rate setpoint (setpoint->attitudeRate.yaw, deg/s counter-clockwise positive, the
 * setpoint_t convention) to the core's yaw-rate feed-forward [rad/s] about the NED down
 * axis: the NED yaw is -psi (above), so its rate is -psi_dot * pi/180. */
float hybrid_cf_yaw_rate_to_ned(float yaw_rate_deg_s);

/* An angle [deg] wrapped into [-180, 180] (the firmware PID's capAngle, for the integrated
 * yaw setpoint). A non-finite angle is returned as is. */
float hybrid_cf_wrap_deg(float angle_deg);

/* q (4 values) negated in place when it points into the other hemisphere than ref
 * (dot(q, ref) < 0): the same rotation, the representative continuous with ref. The
 * controller keeps its q_d continuous in time this way, so that a yaw setpoint crossing
 * +-180 deg (q_d's Euler formula flips its sign there) is not a jump of the setpoint for the
 * hysteresis; a real 180 + x deg step still is. */
void hybrid_cf_quat_align(float q[4], const float ref[4]);

/* The core's normalized moments (roll, pitch, yaw about FRD) to the legacy int16 output:
 * the legacy signs are the FRD ones (see the top), so out = round(HYBRID_CF_LEGACY_SCALE *
 * clamp(m, -1, 1)), NaN as 0. */
void hybrid_cf_moments_to_legacy(const float moments[3], int16_t *roll, int16_t *pitch, int16_t *yaw);

/* The Crazyflie PID controller's attitude and rate gains, in the firmware's units (its
 * PID_* parameters, platform_defaults_<platform>.h; pid_attitude.* and pid_rate.* at run
 * time). */
typedef struct HybridCfPidGains {
    /* Attitude P [deg/s per deg = 1/s]: PID_ROLL_KP, PID_PITCH_KP, PID_YAW_KP. */
    float attitude_kp[3];
    /* Rate P [PWM per deg/s]: PID_*_RATE_KP. */
    float rate_kp[3];
    /* Rate I [PWM per deg]: PID_*_RATE_KI. */
    float rate_ki[3];
    /* Rate D [PWM per deg/s^2] (on the measurement): PID_*_RATE_KD. */
    float rate_kd[3];
    /* Rate feed-forward [PWM per deg/s]: PID_*_RATE_KFF. */
    float rate_kff[3];
    /* Limit of the integral of the rate error [deg]: PID_*_RATE_INTEGRATION_LIMIT. */
    float rate_integration_limit[3];
} HybridCfPidGains;

/* The cascade config that flies the Crazyflie like its own PID, in the core's units:
 * - attitude P: 1/s in both (deg/s per deg = rad/s per rad), and for small errors the
 *   core's -2 K h eps_e is K times the rotation-vector error, the PID's K times the Euler
 *   error: kp = attitude_kp;
 * - rate P/I/D/FF: the firmware's out_pwm = K_cf * e[deg/s] and the core's out = P e[rad/s]
 *   with out_pwm = HYBRID_CF_LEGACY_SCALE * out give P = K_cf * (180/pi) / 32767, the same
 *   for I [1/rad], D [1/(rad/s^2)] and FF;
 * - integrator limit: the firmware limits the integral of the error (deg), then multiplies
 *   by K_i; the core limits the integrator in output units: limit = K_i * limit_cf / 32767;
 * - yaw weight 1 (the Euler PID weighs yaw like roll and pitch), body-rate limits
 *   HYBRID_CF_RATE_LIMIT on every axis (the PID has none; the gyro's range is the honest
 *   stand-in, and with kp = 6/s it never binds: |2 K eps| <= 12 rad/s);
 * - the hysteresis sign rule with `delta`, the attitude law every `attitude_divider` ticks.
 * What does not carry over: the attitude PID's I and D terms (the core's attitude law is P
 * only; the rate integrator removes steady offsets), the firmware's optional D filters (off
 * by default), and the core's PX4 anti-windup refinements (the integrator is slowed for
 * errors near 400 deg/s and frozen in the direction of a saturated moment). */
void hybrid_cf_cascade_config(const HybridCfPidGains *pid, uint32_t attitude_divider, float delta,
                              HybridCascadeConfigF32 *out);

#ifdef __cplusplus
}
#endif

#endif /* HYBRID_CF_FRAMES_H */
