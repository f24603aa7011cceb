/* Exact stand-up: Newton on theta_w'(t_f) = 0; see wip_stop.h. */
#include "wip_stop.h"

#include <stddef.h>

int wip_stop_solve(ipc_real_t psi_0, ipc_real_t t_f, ipc_real_t *lambda, ipc_real_t *residual)
{
    if (lambda == NULL || !isfinite(psi_0) || !isfinite(t_f) || !(t_f > IPC_REAL(0.0)) ||
        !(IPC_FABS(psi_0) * IPC_REAL(1.1) <= WIP_PSI_DOMAIN)) {
        return WIP_ERR_ARGUMENT;
    }
    ipc_real_t lam = IPC_REAL(0.0);
    ipc_real_t F[2];
    int st = wip_stop_residual(psi_0, t_f, lam, F);
    for (int i = 0; st == WIP_OK && i < WIP_STOP_MAX_ITER && !(IPC_FABS(F[0]) <= IPC_REAL(1e-6) * WIP_STOP_TOLERANCE); ++i) {
        if (!(F[1] != IPC_REAL(0.0)) || !isfinite(F[0]) || !isfinite(F[1])) {
            return WIP_ERR_NUMERIC;      /* psi_0 = 0 lands above: F = 0 there */
        }
        ipc_real_t step = F[0] / F[1];
        /* Bounded step: lambda stays where the family stays in the domain. */
        step = step > IPC_REAL(0.1) ? IPC_REAL(0.1) : (step < IPC_REAL(-0.1) ? IPC_REAL(-0.1) : step);
        const ipc_real_t next = lam - step;
        if (next == lam) {
            break;                        /* rounding floor reached */
        }
        lam = next;
        st = wip_stop_residual(psi_0, t_f, lam, F);
    }
    if (st != WIP_OK) {
        return st;
    }
    if (!(IPC_FABS(F[0]) <= WIP_STOP_TOLERANCE)) {
        return WIP_ERR_NUMERIC;
    }
    *lambda = lam;
    if (residual != NULL) {
        *residual = F[0];
    }
    return WIP_OK;
}
