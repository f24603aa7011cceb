/*
 * The plant of a host stand-up run replayed from its recorded torque commands, for the
 * rounding envelope of the double emulated-MCU comparison (verify/firmware/ulp_envelope.py).
 *
 *   ulp_replay PSI_0 MODE < torques
 *
 * torques: the run's tau_w column [N m], one per control instant (as sim_wip writes it, %.17g:
 * exact).  The plant starts at rest at psi = PSI_0 [rad], theta_w = 0, and holds each torque for
 * one control period (WIP_PLANT_SUBSTEPS RK4 steps, as wip_standup_run does).  MODE 0: the
 * torques as given (reproduces the run's psi bit for bit); MODE 1: every torque one ulp higher
 * (nextafter towards +inf).  Prints psi [rad] at each control instant, %.17g, one per line.
 * Exit 2 on bad arguments or input.  Double only.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "wip_plant.h"

int main(int argc, char **argv)
{
    char *end = NULL;
    if (argc != 3) {
        fprintf(stderr, "usage: ulp_replay PSI_0 MODE < torques\n");
        return 2;
    }
    const double psi_0 = strtod(argv[1], &end);
    if (*end != '\0' || !isfinite(psi_0) || (argv[2][0] != '0' && argv[2][0] != '1') || argv[2][1] != '\0') {
        fprintf(stderr, "ulp_replay: PSI_0 = '%s' must be a finite number, MODE = '%s' 0 or 1\n", argv[1], argv[2]);
        return 2;
    }
    const int up = argv[2][0] == '1';
    wip_plant_state_t x = { { psi_0, 0.0 }, { 0.0, 0.0 } };
    double tau;
    int n;
    while ((n = scanf("%lf", &tau)) == 1) {
        printf("%.17g\n", x.q[0]);
        const double applied = up ? nextafter(tau, INFINITY) : tau;
        for (int j = 0; j < WIP_PLANT_SUBSTEPS; ++j) {
            wip_plant_rk4(&x, applied, WIP_DT_PLANT);
        }
    }
    if (n != EOF) {
        fprintf(stderr, "ulp_replay: a torque on stdin is not a number\n");
        return 2;
    }
    return 0;
}
