/*
 * insn_marks: a QEMU TCG plugin that counts the guest instructions executed between the
 * two calls of each pair of calls to one "mark" address, and writes one count per pair.
 *
 *   gcc -shared -fPIC -O2 -Wall -Wextra -Werror -o insn_marks.so insn_marks.c
 *   qemu-system-arm ... -plugin ./insn_marks.so,mark=0x08000d58,out=counts.txt -kernel FW
 *
 * `mark` is the address of the firmware's `insn_mark` function (from `nm`; the Thumb bit
 * may be set, it is cleared here). The firmware calls it right before and right after each
 * controller step, and twice in a row once first, for calibration: the first line of `out`
 * is what a pair of marks costs by itself.
 *
 * QEMU counts instructions, not cycles: TCG models neither the pipeline nor flash wait
 * states, nor the cycles of multi-cycle instructions (VDIV.F32 and VSQRT.F32 take 14 on a
 * Cortex-M4F, loads 2).
 *
 * Debian's qemu-system-arm (7.2) has plugin support but ships neither QEMU's plugins nor
 * qemu-plugin.h, so the few functions of the plugin API (version 1, as in QEMU 7.2's
 * include/qemu/qemu-plugin.h) used here are declared by hand. One vCPU (a Cortex-M4).
 */
#include <inttypes.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t; /* only passed through */
struct qemu_plugin_tb;
struct qemu_plugin_insn;

enum qemu_plugin_cb_flags {
    QEMU_PLUGIN_CB_NO_REGS,
    QEMU_PLUGIN_CB_R_REGS,
    QEMU_PLUGIN_CB_RW_REGS,
};

enum qemu_plugin_op {
    QEMU_PLUGIN_INLINE_ADD_U64,
};

typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id,
                                               struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id,
                                           qemu_plugin_vcpu_tb_trans_cb_t cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb,
                                                 size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *insn,
                                                enum qemu_plugin_op op, void *ptr,
                                                uint64_t imm);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *insn,
                                            qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags,
                                            void *userdata);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb,
                                    void *userdata);
void qemu_plugin_outs(const char *string);

#define EXPORT __attribute__((visibility("default")))

EXPORT int qemu_plugin_version = 1;

static uint64_t executed;  /* guest instructions executed so far */
static uint64_t mark_addr; /* the mark's address, Thumb bit cleared */
static uint64_t opened_at; /* `executed` at the first mark of the open pair */
static int pair_open;
static FILE *out;

static void on_mark(unsigned int vcpu_index, void *userdata)
{
    (void)vcpu_index;
    (void)userdata;
    if (!pair_open) {
        opened_at = executed;
        pair_open = 1;
    } else {
        fprintf(out, "%" PRIu64 "\n", executed - opened_at);
        fflush(out);
        pair_open = 0;
    }
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64,
                                                   &executed, 1);
        if (qemu_plugin_insn_vaddr(insn) == mark_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS,
                                                   NULL);
        }
    }
}

static void at_exit(qemu_plugin_id_t id, void *userdata)
{
    (void)id;
    (void)userdata;
    if (out) {
        fclose(out);
        out = NULL;
    }
}

EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc,
                               char **argv)
{
    (void)info;
    const char *path = NULL;
    for (int i = 0; i < argc; i++) {
        if (strncmp(argv[i], "mark=", 5) == 0) {
            mark_addr = strtoull(argv[i] + 5, NULL, 0) & ~(uint64_t)1;
        } else if (strncmp(argv[i], "out=", 4) == 0) {
            path = argv[i] + 4;
        } else {
            qemu_plugin_outs("insn_marks: unknown argument (want mark=ADDR,out=FILE)\n");
            return 1;
        }
    }
    if (mark_addr == 0 || path == NULL) {
        qemu_plugin_outs("insn_marks: needs mark=ADDR and out=FILE\n");
        return 1;
    }
    out = fopen(path, "w");
    if (!out) {
        qemu_plugin_outs("insn_marks: cannot open the out file\n");
        return 1;
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
