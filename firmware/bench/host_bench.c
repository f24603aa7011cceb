/*
 * Host harness of `make bench` (verify/bench.py runs it under callgrind):
 *
 *   host_bench functions N   each generated function called N times over a
 *                            fixed spread of inputs (psi in [-0.4, 0.4] rad)
 *   host_bench loop          the simulation-case closed loop (as
 *                            wip_standup_run: sense, controller step, plant),
 *                            so callgrind gives wip_controller_step's cost per step
 *   host_bench baseline N    the same input loop as `functions`, calling
 *                            only bench_baseline(): a fixed reference cost
 *                            (a 2x2 solve in ipc_real_t) measured in the same run
 *
 * Results are accumulated into a volatile sink so nothing is optimized away.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wip_controller.h"
#include "wip_dynamics.h"
#include "wip_plant.h"
#include "wip_trajectory.h"

volatile ipc_real_t bench_sink;

/* Reference workload: Cramer's rule on a 2x2 system, 1 division. */
__attribute__((noinline)) void bench_baseline(const ipc_real_t a[4], const ipc_real_t b[2], ipc_real_t x[2]);
void bench_baseline(const ipc_real_t a[4], const ipc_real_t b[2], ipc_real_t x[2])
{
    const ipc_real_t inv = IPC_REAL(1.0) / (a[0] * a[3] - a[1] * a[2]);
    x[0] = (b[0] * a[3] - a[1] * b[1]) * inv;
    x[1] = (a[0] * b[1] - a[2] * b[0]) * inv;
}

static ipc_real_t input(long i, long n, ipc_real_t lo, ipc_real_t hi)
{
    return lo + (hi - lo) * (ipc_real_t)i / (ipc_real_t)(n > 1 ? n - 1 : 1);
}

static void functions(long n, int baseline_only)
{
    for (long i = 0; i < n; ++i) {
        const ipc_real_t psi = input(i, n, IPC_REAL(-0.4), IPC_REAL(0.4));
        const ipc_real_t dpsi = input(n - 1 - i, n, IPC_REAL(-2.0), IPC_REAL(2.0));
        const ipc_real_t q[2] = {psi, IPC_REAL(0.3)};
        const ipc_real_t dq[2] = {dpsi, IPC_REAL(-1.5)};
        ipc_real_t r[4] = {IPC_REAL(0.0), IPC_REAL(0.0), IPC_REAL(0.0), IPC_REAL(0.0)};
        ipc_real_t s = IPC_REAL(0.0);
        if (baseline_only) {
            const ipc_real_t a[4] = {IPC_REAL(2.0), psi, dpsi, IPC_REAL(3.0)};
            bench_baseline(a, dq, r);
            bench_sink = r[0] + r[1];
            continue;
        }
        wip_forward_dynamics(q, dq, IPC_REAL(0.5), r);
        bench_sink = r[0] + r[1];
        (void)wip_inverse_dynamics(psi, dpsi, IPC_REAL(-1.5), IPC_REAL(3.0), &s);
        bench_sink = s;
        (void)wip_constraint(psi, dpsi, IPC_REAL(3.0), &s);
        bench_sink = s;
        wip_total_energy(q, dq, &s);
        bench_sink = s;
        (void)wip_trajectory_order5(input(i, n, IPC_REAL(0.0), IPC_REAL(0.6)), IPC_REAL(-0.349), IPC_REAL(0.5), r);
        bench_sink = r[0];
        (void)wip_trajectory_order6(input(i, n, IPC_REAL(0.0), IPC_REAL(0.6)), IPC_REAL(-0.349), IPC_REAL(0.5), r);
        bench_sink = r[0];
    }
}

static int loop(void)
{
    wip_controller_t ctl;
    wip_plant_state_t x = {{IPC_REAL(-0.349), IPC_REAL(0.0)}, {IPC_REAL(0.0), IPC_REAL(0.0)}};
    if (wip_controller_init(&ctl, x.q[0], IPC_REAL(0.5), 6) != WIP_OK) {
        return 1;
    }
    for (unsigned k = 0; k <= 1500u; ++k) {
        wip_sensors_t in;
        wip_output_t out;
        wip_plant_sense(&x, &in);
        wip_controller_step(&ctl, &in, &out);
        for (int j = 0; j < WIP_PLANT_SUBSTEPS; ++j) {
            wip_plant_rk4(&x, out.tau_w, WIP_DT_PLANT);
        }
    }
    return ctl.status;
}

int main(int argc, char **argv)
{
    if (argc >= 2 && strcmp(argv[1], "loop") == 0) {
        return loop();
    }
    if (argc >= 3 && (strcmp(argv[1], "functions") == 0 || strcmp(argv[1], "baseline") == 0)) {
        const long n = strtol(argv[2], NULL, 10);
        if (n <= 0) {
            return 2;
        }
        functions(n, strcmp(argv[1], "baseline") == 0);
        return 0;
    }
    fprintf(stderr, "usage: host_bench functions N | baseline N | loop\n");
    return 2;
}
