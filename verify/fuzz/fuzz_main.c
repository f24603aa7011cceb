/*
 * Seeded contract fuzzer of every public C function (fuzz.h), one precision.
 *
 *   fuzz [--seed N] [--rounds N | --seconds S] [--long-cycles N] [--help]
 * (ranges: fuzz --help; a bad value is one line and exit 2, runtime_c/common/cli_parse.h)
 *
 * A round calls each WIP and BIPED kernel, each kernel of every robot of the generic planar path
 * (fuzz_planar.c: biped_full, dpcart), the WIP plant and sensor model and the programs' command-line
 * parsing (fuzz_cli.c) once with new values; every 16th round also runs a controller (200 steps, twin over garbage and
 * zeros), a BIPED stage (200 cycles, twin) and short stand-ups on the nominal and a hostile plant model.
 * --long-cycles runs the BIPED loop under random feasible gaits and infeasible requests for that
 * many cycles.
 * Exit 0: no contract violated (the sanitizers abort on their own reports).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli_parse.h"
#include "fuzz.h"

int main(int argc, char **argv)
{
    static fz_t f;   /* large: not on the stack */
    long long seed = 1, rounds = 20000, long_cycles = 0;
    double seconds = 0.0;
    {
        const cli_t cli = { "fuzz", NULL, NULL };
        const cli_option_t opts[] = {
            { .name = "--seed", .metavar = "N", .help = "seed of the value source (splitmix64)", .unit = "-",
              .lo = 0.0, .hi = 9.2e18, .integer = &seed },
            { .name = "--rounds", .metavar = "N", .help = "rounds (without --seconds)", .unit = "-", .lo = 0.0,
              .hi = 1e15, .integer = &rounds },
            { .name = "--seconds", .metavar = "S", .help = "run for this much CPU time instead (0: --rounds)", .unit = "s",
              .lo = 0.0, .hi = 1e6, .real = &seconds },
            { .name = "--long-cycles", .metavar = "N", .help = "cycles of the BIPED loop's long run after the rounds",
              .unit = "-", .lo = 0.0, .hi = 1e12, .integer = &long_cycles },
        };
        const int rc = cli_parse(&cli, "[--seed N] [--rounds N | --seconds S] [--long-cycles N]", opts,
                                 (int)(sizeof opts / sizeof opts[0]), argc, argv);
        if (rc != CLI_OK) {
            return rc == CLI_HELP ? 0 : CLI_EXIT_USAGE;
        }
    }
    fz_init_prng(&f, (uint64_t)seed);
    {
        const clock_t start = clock();
        long long r = 0;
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
            for (int k = 0; k < fz_planar_count(); ++k) {
                fz_planar(&f, k);
            }
            fz_wip_sim(&f, (r & 15u) == 0u);
            fz_cli(&f);
            if ((r & 15u) == 0u) {
                fz_wip_controller(&f, 200);
                fz_biped_loop(&f, 200);
            }
        }
        printf("fuzz %s: seed %lld, %lld rounds\n", IPC_PRECISION_NAME, seed, r);
    }
    if (long_cycles > 0) {
        /* reproducible whatever the number of rounds before (--seconds) */
        f.rng = (uint64_t)seed * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull;
        fz_biped_long_run(&f, (long)long_cycles);
    }
    fz_report(&f, IPC_PRECISION_NAME);
    return 0;
}
