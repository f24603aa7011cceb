/* Value source, statistics and failure reports of the contract fuzzer (fuzz.h). */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"

#if IPC_REAL_IS_FLOAT
#define FZ_NEXTAFTER nextafterf
#define FZ_REAL_MAX FLT_MAX
#define FZ_REAL_MIN FLT_MIN
#define FZ_REAL_TRUE_MIN 1.40129846e-45f
#define FZ_REAL_EPS FLT_EPSILON
#define FZ_LOG10_MAX 38.0
#else
#define FZ_NEXTAFTER nextafter
#define FZ_REAL_MAX DBL_MAX
#define FZ_REAL_MIN DBL_MIN
#define FZ_REAL_TRUE_MIN 4.9406564584124654e-324
#define FZ_REAL_EPS DBL_EPSILON
#define FZ_LOG10_MAX 308.0
#endif

void fz_init_prng(fz_t *f, uint64_t seed)
{
    memset(f, 0, sizeof *f);
    f->rng = seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
    f->loop_latch_cycles_min = UINT64_MAX;
}

void fz_init_bytes(fz_t *f, const uint8_t *data, size_t size)
{
    fz_init_prng(f, 1u);
    f->data = data;
    f->size = size;
}

uint64_t fz_u64(fz_t *f)
{
    if (f->data != NULL) {
        /* byte mode: 8 bytes per value; past the end the value is 0 (the most common choice) */
        uint64_t v = 0;
        for (int i = 0; i < 8; ++i) {
            v = (v << 8) | (f->pos < f->size ? f->data[f->pos] : 0u);
            f->pos++;
        }
        return v;
    }
    {
        /* splitmix64 */
        uint64_t z = (f->rng += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
}

double fz_unit(fz_t *f)
{
    return (double)(fz_u64(f) >> 11) * (1.0 / 9007199254740992.0);
}

int64_t fz_int(fz_t *f, int64_t lo, int64_t hi)
{
    const uint64_t span = (uint64_t)(hi - lo) + 1u;
    return span == 0u ? (int64_t)fz_u64(f) : lo + (int64_t)(fz_u64(f) % span);
}

double fz_normal(fz_t *f)
{
    const double u = 1.0 - fz_unit(f);
    const double v = fz_unit(f);
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

static ipc_real_t special(fz_t *f)
{
    static const double table[] = {0.0, -0.0, 1.0, -1.0};
    switch (fz_int(f, 0, 13)) {
    case 0: return (ipc_real_t)NAN;
    case 1: return (ipc_real_t)HUGE_VAL;
    case 2: return -(ipc_real_t)HUGE_VAL;
    case 3: return FZ_REAL_MAX;
    case 4: return -FZ_REAL_MAX;
    case 5: return FZ_REAL_TRUE_MIN;
    case 6: return -FZ_REAL_TRUE_MIN;
    case 7: return FZ_REAL_MIN;
    case 8: return -FZ_REAL_MIN;
    case 9: return FZ_REAL_MIN / IPC_REAL(4.0);   /* a denormal */
    case 10: return FZ_REAL_EPS;
    default: return (ipc_real_t)table[fz_int(f, 0, 3)];
    }
}

ipc_real_t fz_real(fz_t *f, ipc_real_t lo, ipc_real_t hi, const ipc_real_t *edges, int n_edges)
{
    const int64_t kind = fz_int(f, 0, 15);
    if (kind == 0) {
        return special(f);
    }
    if (kind <= 3 && n_edges > 0) {
        const ipc_real_t e = edges[fz_int(f, 0, n_edges - 1)];
        if (kind == 1) {
            return e;
        }
        return FZ_NEXTAFTER(e, kind == 2 ? (ipc_real_t)HUGE_VAL : -(ipc_real_t)HUGE_VAL);
    }
    if (kind == 4) {
        const double mag = pow(10.0, (2.0 * fz_unit(f) - 1.0) * FZ_LOG10_MAX);
        return (ipc_real_t)((fz_u64(f) & 1u) ? mag : -mag);
    }
    return (ipc_real_t)((double)lo + ((double)hi - (double)lo) * fz_unit(f));
}

ipc_real_t fz_finite(fz_t *f, ipc_real_t lo, ipc_real_t hi, ipc_real_t bound)
{
    const ipc_real_t x = fz_real(f, lo, hi, NULL, 0);
    if (isfinite(x) && IPC_FABS(x) <= bound) {
        return x;
    }
    return (ipc_real_t)((double)lo + ((double)hi - (double)lo) * fz_unit(f));
}

void fz_garbage(fz_t *f, void *p, size_t n)
{
    uint8_t *b = (uint8_t *)p;
    const int64_t pattern = fz_int(f, 0, 3);
    for (size_t i = 0; i < n; ++i) {
        b[i] = pattern == 0 ? 0xFFu : pattern == 1 ? 0x7Fu : (uint8_t)fz_u64(f);
    }
}

static fz_counter_t *slot(fz_counter_t *table, const char *name)
{
    for (int i = 0; i < FZ_MAX_NAMES; ++i) {
        if (table[i].name == NULL) {
            table[i].name = name;
            return &table[i];
        }
        if (table[i].name == name || strcmp(table[i].name, name) == 0) {
            return &table[i];
        }
    }
    fprintf(stderr, "fuzz: more than %d names\n", FZ_MAX_NAMES);
    abort();
}

void fz_count_call(fz_t *f, const char *name)
{
    slot(f->calls, name)->count++;
}

void fz_fail(fz_t *f, const char *file, int line, const char *contract, const char *detail)
{
    (void)f;
    fprintf(stderr, "FUZZ CONTRACT VIOLATED at %s:%d: %s\n  failed: %s\n", file, line, contract, detail);
    abort();
}

void fz_xcount(fz_t *f, const char *name, int ok)
{
    slot(f->xseen, name)->count++;
    if (!ok) {
        slot(f->xfail, name)->count++;
    } else {
        (void)slot(f->xfail, name);   /* listed even when it never fails (XPASS) */
    }
}

void fz_report(const fz_t *f, const char *precision)
{
    uint64_t total = 0;
    for (int i = 0; i < FZ_MAX_NAMES && f->calls[i].name != NULL; ++i) {
        total += f->calls[i].count;
    }
    printf("fuzz %s: %llu calls, %llu contract checks\n", precision, (unsigned long long)total,
           (unsigned long long)f->checks);
    for (int i = 0; i < FZ_MAX_NAMES && f->calls[i].name != NULL; ++i) {
        printf("  calls %-34s %llu\n", f->calls[i].name, (unsigned long long)f->calls[i].count);
    }
    for (int i = 0; i < FZ_MAX_NAMES && f->xfail[i].name != NULL; ++i) {
        const fz_counter_t *seen = NULL;
        for (int j = 0; j < FZ_MAX_NAMES && f->xseen[j].name != NULL; ++j) {
            if (strcmp(f->xseen[j].name, f->xfail[i].name) == 0) {
                seen = &f->xseen[j];
            }
        }
        printf("  %s %s: %llu violations in %llu checks\n", f->xfail[i].count ? "XFAIL" : "XPASS",
               f->xfail[i].name, (unsigned long long)f->xfail[i].count,
               (unsigned long long)(seen ? seen->count : 0u));
    }
    if (f->loop_feasible_cycles > 0u || f->loop_infeasible_runs > 0u) {
        printf("  biped long run: %llu feasible cycles, max |x_pend| %.4g m, max |theta_wheel| %.4g rad, "
               "%llu diverged; %llu infeasible requests, %llu latched BIPED_ERR_DIVERGED after %llu..%llu "
               "cycles (mean %.1f)\n",
               (unsigned long long)f->loop_feasible_cycles, f->loop_max_x_pend, f->loop_max_theta_wheel,
               (unsigned long long)f->loop_diverged_feasible, (unsigned long long)f->loop_infeasible_runs,
               (unsigned long long)f->loop_infeasible_latched,
               (unsigned long long)(f->loop_infeasible_latched ? f->loop_latch_cycles_min : 0u),
               (unsigned long long)f->loop_latch_cycles_max,
               f->loop_infeasible_latched ? (double)f->loop_latch_cycles_sum / (double)f->loop_infeasible_latched : 0.0);
    }
}

int fz_all_finite(const ipc_real_t *v, int n)
{
    for (int i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}
