/*
 * Seeded contract fuzzer of every public C function (fuzz.h), one precision.
 *
 *   fuzz [--seed N] [--rounds N | --seconds S] [--long-cycles N] [--quiet]
 *
 * A round calls each WIP, BIPED, BIPED full-model and dpcart kernel and the WIP plant and sensor model
 * once with new values; every 16th round also runs a controller (200 steps, twin over garbage and
 * zeros), a BIPED stage (200 cycles, twin) and short stand-ups on the nominal and a hostile plant model.
 * --long-cycles runs the BIPED loop under random feasible gaits and infeasible requests for that
 * many cycles.
 * Exit 0: no contract violated (the sanitizers abort on their own reports).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fuzz.h"

int main(int argc, char **argv)
{
    static fz_t f;   /* large: not on the stack */
    unsigned long long seed = 1, rounds = 20000;
    double seconds = 0.0;
    long long long_cycles = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--seed") == 0 && v) {
            seed = strtoull(v, NULL, 10), ++i;
        } else if (strcmp(a, "--rounds") == 0 && v) {
            rounds = strtoull(v, NULL, 10), ++i;
        } else if (strcmp(a, "--seconds") == 0 && v) {
            seconds = strtod(v, NULL), ++i;
        } else if (strcmp(a, "--long-cycles") == 0 && v) {
            long_cycles = strtoll(v, NULL, 10), ++i;
        } else {
            fprintf(stderr, "usage: %s [--seed N] [--rounds N | --seconds S] [--long-cycles N]\n", argv[0]);
            return 2;
        }
    }
    fz_init_prng(&f, seed);
    {
        const clock_t start = clock();
        unsigned long long r = 0;
        for (;; ++r) {
            if (seconds > 0.0) {
                if ((r & 63u) == 0u && (double)(clock() - start) / CLOCKS_PER_SEC >= seconds) {
                    break;
                }
            } else if (r >= rounds) {
                break;
            }
            fz_wip_kernels(&f);
            fz_wip_double_motor(&f);
            fz_biped_kernels(&f);
            fz_biped_full(&f);
            fz_dpcart(&f);
            fz_wip_sim(&f, (r & 15u) == 0u);
            if ((r & 15u) == 0u) {
                fz_wip_controller(&f, 200);
                fz_biped_loop(&f, 200);
            }
        }
        printf("fuzz %s: seed %llu, %llu rounds\n", IPC_PRECISION_NAME, seed, r);
    }
    if (long_cycles > 0) {
        /* reproducible whatever the number of rounds before (--seconds) */
        f.rng = seed * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull;
        fz_biped_long_run(&f, (long)long_cycles);
    }
    fz_report(&f, IPC_PRECISION_NAME);
    return 0;
}
