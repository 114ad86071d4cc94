/* controller_hybrid.h: the Crazyflie out-of-tree controller over the hybrid cascade.
 *
 * The three entry points are the firmware's (controller.h, CONFIG_CONTROLLER_OOT); they are
 * declared again here, identically, so that the host bindings (bindings/controller_hybrid.i)
 * can wrap them without the rest of controller.h. The controllerOutOfTreeHybrid* functions
 * are for tests and tools: the same settings as the `hybrid` parameter group, and what the
 * `hybrid` log group reads. All of them run in the stabilizer task's context (or a test's). */

#ifndef CONTROLLER_HYBRID_H
#define CONTROLLER_HYBRID_H

#include <stdbool.h>
#include <stdint.h>

#include "stabilizer_types.h"

/* Initializes (and re-arms: h = +1, no jumps, integrators zero) the cascade with the
 * current `hybrid` parameters. Called at boot and on every switch to this controller. */
void controllerOutOfTreeInit(void);

/* Whether the cascade was initialized: false makes the firmware's self test fail, so the
 * Crazyflie refuses to arm. */
bool controllerOutOfTreeTest(void);

/* One stabilizer tick (1 kHz): legacy roll/pitch/yaw from the cascade, thrust from the
 * setpoint or the firmware's position controller. */
void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep);

/* For tests and the host bindings only: these apply at once from the caller's task, so on the
 * firmware set the parameters instead (the stabilizer task applies them itself).
 *
 * The hysteresis sign rule with half-width `delta` (parameter hybrid.delta; 0.11 by default,
 * 0 is the discontinuous sign, >= 1 never jumps). Applied at once, keeping h and the jumps;
 * returns false and changes nothing when the core refuses the value (NaN, negative). */
bool controllerOutOfTreeHybridSetDelta(float delta);

/* true: PX4's baseline sign rule (canonical(), no memory; parameter hybrid.baseline = 1)
 * instead of the hysteresis. Applied at once; returns whether the core accepted it. */
bool controllerOutOfTreeHybridSetBaseline(bool baseline);

/* The settings in force. */
float controllerOutOfTreeHybridDelta(void);
bool controllerOutOfTreeHybridBaseline(void);

/* The logic variable h (+1 or -1) and the jumps since the last re-arm. */
int8_t controllerOutOfTreeHybridH(void);
uint32_t controllerOutOfTreeHybridJumps(void);

/* Of the last tick: eta_e (the scalar part of q_e = q_d^-1 (x) q, what the hysteresis
 * compares with -delta), the normalized moment and the body-rate setpoint [rad/s] of FRD
 * axis 0, 1 or 2 (roll, pitch, yaw; 0 for another axis), and the HYBRID_FAULT_* bits. */
float controllerOutOfTreeHybridEtaE(void);
float controllerOutOfTreeHybridMoment(int axis);
float controllerOutOfTreeHybridRateSetpoint(int axis);
uint8_t controllerOutOfTreeHybridFault(void);

/* The HybridStatus of the last controllerOutOfTreeInit (0 = HYBRID_STATUS_OK). */
int controllerOutOfTreeHybridInitStatus(void);

#endif /* CONTROLLER_HYBRID_H */
