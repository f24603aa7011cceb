/* Exact stand-up: Newton on theta_w'(t_f) = 0; see wip_stop.h. */
#include "wip_stop.h"

#include <stddef.h>

int wip_stop_residual(ipc_real_t psi_0, ipc_real_t t_f, ipc_real_t lam, ipc_real_t F[2])
{
    if (!(t_f > IPC_REAL(0.0)) || !isfinite(t_f) || !isfinite(psi_0) || !isfinite(lam)) {
        return WIP_ERR_ARGUMENT;
    }
    if (!(IPC_FABS(psi_0) * (IPC_REAL(1.0) + WIP_STOP_LAMBDA_GROWTH * IPC_FABS(lam)) <= WIP_STOP_PSI_MAX)) {
        return WIP_ERR_DOMAIN;
    }
    static const ipc_real_t nodes[WIP_STOP_NODES][7] = WIP_STOP_NODE_TABLE;
    ipc_real_t sum = IPC_REAL(0.0), dsum = IPC_REAL(0.0);
    for (int i = 0; i < WIP_STOP_NODES; ++i) {
        ipc_real_t R[2];
        wip_stop_integrand(psi_0, t_f, lam, &nodes[i][1], R);
        sum += nodes[i][0] * R[0];
        dsum += nodes[i][0] * R[1];
    }
    const ipc_real_t F0 = t_f * sum + WIP_STOP_G1 * lam * psi_0 * t_f;
    const ipc_real_t F1 = t_f * dsum + WIP_STOP_G1 * psi_0 * t_f;
    if (!isfinite(F0) || !isfinite(F1)) {
        return WIP_ERR_NUMERIC;
    }
    F[0] = F0;
    F[1] = F1;
    return WIP_OK;
}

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
