/*
 * wip_longrun: the controller stepped N times (default 1e8, 27.8 h at 1 ms)
 * on the sensors of an upright robot driving at 20 rad/s (1 m/s): 100 km of
 * wheel travel, the int32 encoder counters wrapping about four times.
 * Checks at every step: status OK, torque and voltages finite and in range,
 * wheel-rate error within one encoder count per step.  Issue 9 items 1-2;
 * run by `make bench` (mk/wip_longrun.mk), not by the tests.
 *
 *   wip_longrun [STEPS]       prints one line: steps, travel, max rate error
 * STEPS: controller steps, an integer in [1, 10^15 - 1] (default 10^8).
 * Exit 0 when every check held, 1 otherwise; 2 for a bad STEPS (one line naming the value and what is
 * allowed, runtime_c/common/cli_parse.h).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_parse.h"
#include "wip_controller.h"

#define STEPS_MAX 999999999999999LL   /* < 1e15: k * WIP_PERIOD stays exact in double */

int main(int argc, char **argv)
{
    const cli_t cli = { "wip_longrun", NULL, NULL };
    long long n = 100000000LL;
    const double rate = 20.0;                     /* wheel rate [rad/s] */
    const double counts_per_rad = (double)WIP_GAMMA * (double)WIP_ENCODER_COUNTS / 6.283185307179586;
    const double lsb_rate = 1.0 / (counts_per_rad * (double)WIP_PERIOD);
    wip_controller_t ctl;
    if (argc > 1 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        printf("usage: wip_longrun [STEPS]\n  STEPS  controller steps of WIP_PERIOD; an integer in [1, %lld] "
               "(default 100000000)\n", STEPS_MAX);
        return 0;
    }
    if (argc > 2) {
        cli_bad_value(&cli, "STEPS", argv[2], "one argument at most", "wip_longrun [STEPS]");
        return CLI_EXIT_USAGE;
    }
    if (argc == 2 && !cli_integer(&cli, "STEPS", argv[1], 1, STEPS_MAX, "steps", &n)) {
        return CLI_EXIT_USAGE;
    }
    if (wip_controller_init(&ctl, IPC_REAL(0.0), IPC_REAL(0.5), 6) != WIP_OK) {
        fprintf(stderr, "wip_longrun: wip_controller_init failed\n");
        return 1;
    }
    double max_err = 0.0, max_v = 0.0;
    long long bad = 0;
    for (long long k = 0; k < n; ++k) {
        const long long counts = (long long)floor(rate * (double)k * (double)WIP_PERIOD * counts_per_rad);
        const int32_t c = (int32_t)(uint32_t)(unsigned long long)counts;   /* the counter wraps */
        const wip_sensors_t in = { 0, { c, c } };
        wip_output_t out;
        const int st = wip_controller_step(&ctl, &in, &out);
        const double err = k > 0 ? fabs((double)ctl.dtheta_w - rate) : 0.0;
        max_err = err > max_err ? err : max_err;
        for (int i = 0; i < 4; ++i) {
            const double v = fabs((double)out.voltage[i]);
            max_v = v > max_v ? v : max_v;
            bad += !(v <= (double)WIP_V_SUPPLY);
        }
        bad += st != WIP_OK || !(fabs((double)out.tau_w) <= (double)WIP_TAU_MAX) || !(err <= lsb_rate * 1.001);
    }
    printf("wip_longrun (%s): %lld steps (%.1f h), %.1f km of wheel travel, wheel_counts %lld, "
           "max |wheel-rate error| %.4g rad/s (one count per step: %.4g), max |V| %.3g V, k = %lu, %lld failed checks\n",
           IPC_PRECISION_NAME, n, (double)n * (double)WIP_PERIOD / 3600.0,
           rate * (double)n * (double)WIP_PERIOD * (double)WIP_R_W / 1e3, (long long)ctl.wheel_counts,
           max_err, lsb_rate, max_v, (unsigned long)ctl.k, bad);
    return bad == 0 ? 0 : 1;
}
