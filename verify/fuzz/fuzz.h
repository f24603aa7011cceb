/*
 * Contract fuzzing of every public C function (issue 9), one precision per
 * build (ipc_real_t of generated/<precision>/ipc_real.h).
 *
 * A value source gives the inputs: either a seeded PRNG (splitmix64; the
 * driver fuzz_main.c) or the bytes of a libFuzzer input (fuzz_libfuzzer.c).
 * Both pick, per argument, among the edge values (NaN, +-inf, +-0,
 * denormals, +-max, +-min normal, +-1), the function's own domain edges
 * exactly and one ulp either side, log-uniform magnitudes over the whole
 * exponent range, and uniform values of the argument's usual range.
 *
 * A check is a documented contract: when it fails the driver prints the
 * function, the contract and the values, and aborts (the sanitizers'
 * -fno-sanitize-recover=all aborts the same way on their own reports).
 * A contract that the current code is known to violate, and that another
 * issue item is fixing, is an "expected failure" (FZ_XCHECK): its
 * violations are counted and reported as XFAIL <name>, and a name that
 * never fails is reported as XPASS so its marker can be removed; it never
 * weakens the contract itself.
 */
#ifndef FUZZ_H
#define FUZZ_H

#include <stddef.h>
#include <stdint.h>

#include "ipc_real.h"

#define FZ_MAX_NAMES 128

typedef struct {
    const char *name;
    uint64_t count;
} fz_counter_t;

typedef struct {
    /* value source */
    uint64_t rng;              /* splitmix64 state (PRNG mode) */
    const uint8_t *data;       /* libFuzzer bytes (byte mode), NULL in PRNG mode */
    size_t size, pos;
    /* statistics */
    fz_counter_t calls[FZ_MAX_NAMES];      /* calls per public function */
    fz_counter_t xfail[FZ_MAX_NAMES];      /* violations of expected-to-fail contracts */
    fz_counter_t xseen[FZ_MAX_NAMES];      /* times each expected-to-fail contract was evaluated */
    uint64_t checks;           /* contract evaluations (all) */
    int verbose;
    /* long-run figures of the BIPED loop */
    double loop_max_x_pend, loop_max_theta_wheel;
    uint64_t loop_feasible_cycles, loop_infeasible_runs, loop_infeasible_latched;
    uint64_t loop_latch_cycles_min, loop_latch_cycles_max, loop_latch_cycles_sum;
    uint64_t loop_diverged_feasible;
} fz_t;

void fz_init_prng(fz_t *f, uint64_t seed);
void fz_init_bytes(fz_t *f, const uint8_t *data, size_t size);
uint64_t fz_u64(fz_t *f);
/** Uniform in [0, 1). */
double fz_unit(fz_t *f);
/** Integer in [lo, hi]. */
int64_t fz_int(fz_t *f, int64_t lo, int64_t hi);
/** Standard normal (Box-Muller). */
double fz_normal(fz_t *f);
/**
 * One argument: an edge value, a domain edge (exact or one ulp either side),
 * a log-uniform magnitude, or (most often) uniform in [lo, hi].
 */
ipc_real_t fz_real(fz_t *f, ipc_real_t lo, ipc_real_t hi, const ipc_real_t *edges, int n_edges);
/** The same, but finite and with |x| <= bound (for "finite inputs" contracts). */
ipc_real_t fz_finite(fz_t *f, ipc_real_t lo, ipc_real_t hi, ipc_real_t bound);
/** Fill n bytes with source bytes (garbage state before init). */
void fz_garbage(fz_t *f, void *p, size_t n);

void fz_count_call(fz_t *f, const char *name);
void fz_fail(fz_t *f, const char *file, int line, const char *contract, const char *detail);
void fz_xcount(fz_t *f, const char *name, int ok);
void fz_report(const fz_t *f, const char *precision);

int fz_all_finite(const ipc_real_t *v, int n);

#define FZ_CALL(f, fn) fz_count_call((f), #fn)
/** A documented contract; a violation aborts. detail: printf-style buffer prepared by the caller or NULL. */
#define FZ_CHECK(f, cond, contract)                                                                   \
    do {                                                                                              \
        (f)->checks++;                                                                                \
        if (!(cond)) {                                                                                \
            fz_fail((f), __FILE__, __LINE__, (contract), #cond);                                      \
        }                                                                                             \
    } while (0)
/** A documented contract the current code violates and another issue item fixes (see fuzz.h). */
#define FZ_XCHECK(f, cond, name)                                                                      \
    do {                                                                                              \
        (f)->checks++;                                                                                \
        fz_xcount((f), (name), (cond) ? 1 : 0);                                                       \
    } while (0)

/* targets */
void fz_wip_kernels(fz_t *f);
void fz_wip_controller(fz_t *f, int steps);
void fz_wip_double_motor(fz_t *f);
void fz_biped_kernels(fz_t *f);
void fz_biped_loop(fz_t *f, int steps);
/** The robots of the generic planar multibody path (fuzz_planar.c, one table row each): how many, and one
 *  round of robot 0 <= robot < fz_planar_count(). */
int fz_planar_count(void);
void fz_planar(fz_t *f, int robot);
/** biped_full's row's own contracts (its BIPED-loop functions, biped_full_model.h) on the row's q, dq. */
void fz_biped_full_model(fz_t *f, const ipc_real_t q[9], const ipc_real_t dq[9], int mod);
/** The plant and sensor model; with runs != 0 also the plant model and short stand-up runs. */
void fz_wip_sim(fz_t *f, int runs);
/** The programs' command-line parsing (runtime_c/common/cli_parse.h) on hostile words. */
void fz_cli(fz_t *f);
/** Random feasible and infeasible gaits for about `cycles` cycles (the long run). */
void fz_biped_long_run(fz_t *f, long cycles);

#endif /* FUZZ_H */
