/*
 * QEMU TCG plugin (API version 1, QEMU 7.x): exact count of the guest
 * instructions executed between two marker addresses.
 *
 *   qemu-system-arm ... -plugin insn_count.so,begin=0xADDR,end=0xADDR,out=FILE
 *
 * Every translated instruction gets an inline "counter += 1"; the first
 * instruction of the begin marker snapshots the counter, the first
 * instruction of the end marker writes (counter - snapshot) as one line to
 * FILE.  Counts are instructions executed, not cycles.  The total count of
 * the run is the last line ("total N").
 *
 * Debian ships no qemu-plugin.h, so the few API declarations used are
 * repeated here, as in QEMU 7.2's include/qemu/qemu-plugin.h.
 */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- QEMU plugin API, version 1 (subset) ---- */
#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))
#define QEMU_PLUGIN_VERSION 1
typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t; /* only passed through */
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *insn, qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *insn, enum qemu_plugin_op op,
                                                void *ptr, uint64_t imm);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);
/* ---- end of API ---- */

QEMU_PLUGIN_EXPORT int qemu_plugin_version = QEMU_PLUGIN_VERSION;

static uint64_t counter;      /* instructions executed so far (one vCPU) */
static uint64_t snapshot;
static bool open_interval;
static uint64_t begin_addr, end_addr;
static uint64_t intervals, unmatched;
static FILE *out;

static void on_begin(unsigned int vcpu, void *udata)
{
    (void)vcpu;
    (void)udata;
    if (open_interval) {
        unmatched += 1;
    }
    snapshot = counter;
    open_interval = true;
}

static void on_end(unsigned int vcpu, void *udata)
{
    (void)vcpu;
    (void)udata;
    if (!open_interval) {
        unmatched += 1;
        return;
    }
    fprintf(out, "%" PRIu64 "\n", counter - snapshot);
    intervals += 1;
    open_interval = false;
}

static void on_tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    const size_t n = qemu_plugin_tb_n_insns(tb);
    for (size_t i = 0; i < n; ++i) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        const uint64_t pc = qemu_plugin_insn_vaddr(insn);
        /* The callback runs before the instruction; the inline add after
         * it is registered, so a marker's own first instruction is counted
         * after the snapshot: the calibration pairs absorb that. */
        if (pc == begin_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (pc == end_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
        }
        qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &counter, 1);
    }
}

static void on_exit_cb(qemu_plugin_id_t id, void *udata)
{
    (void)id;
    (void)udata;
    if (out != NULL) {
        fprintf(out, "total %" PRIu64 " intervals %" PRIu64 " unmatched %" PRIu64 "\n", counter, intervals, unmatched);
        fclose(out);
        out = NULL;
    }
}

static bool parse_u64(const char *s, uint64_t *v)
{
    char *end = NULL;
    *v = strtoull(s, &end, 0);
    return end != s && *end == '\0';
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv);

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv)
{
    (void)info;
    const char *path = NULL;
    bool have_begin = false, have_end = false;
    for (int i = 0; i < argc; ++i) {
        const char *a = argv[i];
        if (strncmp(a, "begin=", 6) == 0) {
            have_begin = parse_u64(a + 6, &begin_addr);
        } else if (strncmp(a, "end=", 4) == 0) {
            have_end = parse_u64(a + 4, &end_addr);
        } else if (strncmp(a, "out=", 4) == 0) {
            path = a + 4;
        } else {
            qemu_plugin_outs("insn_count: unknown argument (begin=ADDR,end=ADDR,out=FILE)\n");
            return -1;
        }
    }
    if (!have_begin || !have_end || path == NULL || begin_addr == end_addr) {
        qemu_plugin_outs("insn_count: needs begin=ADDR,end=ADDR,out=FILE with distinct addresses\n");
        return -1;
    }
    /* Thumb function symbols carry bit 0; instruction addresses do not. */
    begin_addr &= ~(uint64_t)1;
    end_addr &= ~(uint64_t)1;
    out = fopen(path, "w");
    if (out == NULL) {
        qemu_plugin_outs("insn_count: cannot open the output file\n");
        return -1;
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_tb_trans);
    qemu_plugin_register_atexit_cb(id, on_exit_cb, NULL);
    return 0;
}
