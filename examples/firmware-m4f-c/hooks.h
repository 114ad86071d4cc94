/* What the C firmware adds around each controller step of examples/c/scenario.c (included
 * with -include hooks.h and -DSCENARIO_FIRMWARE): marks for the QEMU instruction counter and
 * a stack measurement. */
#ifndef FIRMWARE_HOOKS_H
#define FIRMWARE_HOOKS_H
#include <stdint.h>
void insn_mark(void);
void firmware_before_step(void);
void firmware_after_step(void);
uint32_t firmware_step_stack(void);
#endif
