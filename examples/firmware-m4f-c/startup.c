/* Start-up of the C firmware on a Cortex-M4F: the vector table, the reset handler (FPU on,
 * .data copied, .bss zeroed, semihosting opened, main, exit with its status), a stack
 * measurement by painting, and the mark the QEMU instruction-counting plugin watches.
 * Our own minimal code; no vendor HAL. */

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "hooks.h"

extern uint32_t __stack_top, __data_load, __data_start, __data_end, __bss_start__, __bss_end__,
    end;
extern int main(void);
extern void initialise_monitor_handles(void);

void reset_handler(void);
static void fault_handler(void) {
    exit(3);
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&__stack_top), reset_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, 0, 0, 0, 0, fault_handler, fault_handler, 0,
    fault_handler, fault_handler,
};

void reset_handler(void) {
    /* CP10 and CP11 full access (SCB->CPACR): the FPU, before any float instruction. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    memcpy(&__data_start, &__data_load, (size_t)((char *)&__data_end - (char *)&__data_start));
    memset(&__bss_start__, 0, (size_t)((char *)&__bss_end__ - (char *)&__bss_start__));
    initialise_monitor_handles();
    exit(main());
}

__attribute__((noinline)) void insn_mark(void) {
    __asm__ volatile("" ::: "memory");
}

/* Stack of one step: paint a window below the stack pointer, run, find the deepest change. */
enum { WINDOW = 4096, GUARD = 64 };
static const uint32_t PAINT = 0x5aa5c33cu;
static uint32_t *window_low;
static uint32_t deepest_step = 0;

static uint32_t *stack_pointer(void) {
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

__attribute__((noinline)) void firmware_before_step(void) {
    uint32_t *top = stack_pointer() - GUARD / 4;
    window_low = top - WINDOW / 4;
    for (uint32_t *p = window_low; p < top; p++) {
        *p = PAINT;
    }
    insn_mark();
}

__attribute__((noinline)) void firmware_after_step(void) {
    insn_mark();
    uint32_t *top = stack_pointer() - GUARD / 4;
    uint32_t *p = window_low;
    while (p < top && *p == PAINT) {
        p++;
    }
    uint32_t used = (uint32_t)((char *)top - (char *)p);
    if (used > deepest_step) {
        deepest_step = used;
    }
}

uint32_t firmware_step_stack(void) {
    return deepest_step;
}

/* newlib's exit runs __libc_fini_array, which calls _fini (crti.o's, left out by
 * -nostartfiles): nothing to do here. */
void _init(void) {}
void _fini(void) {}
