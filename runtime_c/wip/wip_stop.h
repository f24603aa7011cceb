/*
 * Exact stand-up (issue 10 part 1): the lambda of the stop family
 * psi_0 (p6(s) + lambda 140 s^3 (1 - s)^3) (generated wip_exact.h) for which
 * theta_w'(t_f) = 0 on the nonlinear model, i.e. the integral of Kimura (19)
 * along the trajectory vanishes.
 *
 * Why Newton on the target, not an emitted fit lambda(psi_0, t_f): psi_0 is
 * only known when the robot starts, F(lambda) is smooth and almost linear
 * (Newton converges in 2-3 steps from lambda = 0), and a step costs one
 * wip_stop_residual (20 nodes of a rational function, no libm call): a few
 * thousand instructions once per stand-up on an M4F, some 10^5 on an M0+
 * (soft float; counts in make firmware-run), against a fit that would need a
 * 2-D table and its own error proof.  The residual is then exact up to the
 * quadrature (< 1e-11 rad/s) and rounding (float: ~1e-7 rad/s, because the
 * linear part of (19), which cancels, is integrated in closed form).
 */
#ifndef WIP_STOP_H
#define WIP_STOP_H

#include "wip_exact.h"

/** Newton steps allowed (3 suffice over psi_0 in [-0.40, -0.15], t_f in [0.4, 2.0]). */
#define WIP_STOP_MAX_ITER 8
/** |theta_w'(t_f)| accepted [rad/s]: the 1e-6; double reaches ~1e-15. */
#define WIP_STOP_TOLERANCE IPC_REAL(1e-6)

/**
 * theta_w'(t_f) of the stop family from rest and its derivative in lambda:
 * WIP_STOP_G1 lambda psi_0 t_f (the linear part of (19), integrated exactly)
 * plus t_f times the Gauss-Legendre sum of wip_stop_integrand over the
 * WIP_STOP_NODES nodes.  Kimura (19) integrated over [0, t_f].
 * @param F out: (theta_w'(t_f), d theta_w'(t_f) / d lambda) [rad/s]; untouched on error
 * @return WIP_OK; WIP_ERR_ARGUMENT (non-finite input, t_f <= 0); WIP_ERR_DOMAIN
 *         (|psi_0| (1 + WIP_STOP_LAMBDA_GROWTH |lambda|) > WIP_STOP_PSI_MAX)
 */
int wip_stop_residual(ipc_real_t psi_0, ipc_real_t t_f, ipc_real_t lam, ipc_real_t F[2]);

/**
 * Solve theta_w'(t_f) = 0 for lambda.
 * @param psi_0    seated angle [rad], finite, |psi_0| <= WIP_PSI_DOMAIN / 1.1 and the
 *                 trajectory within 1 rad (wip_stop_residual's domain)
 * @param t_f      stand-up time [s], finite, > 0
 * @param lambda   out: lambda (written only on WIP_OK)
 * @param residual out (may be NULL): theta_w'(t_f) left [rad/s] by the quadrature
 * @return WIP_OK; WIP_ERR_ARGUMENT (non-finite or out-of-range input);
 *         WIP_ERR_DOMAIN (the trajectory would leave |psi| <= WIP_PSI_DOMAIN);
 *         WIP_ERR_NUMERIC (no convergence to WIP_STOP_TOLERANCE in WIP_STOP_MAX_ITER steps)
 */
int wip_stop_solve(ipc_real_t psi_0, ipc_real_t t_f, ipc_real_t *lambda, ipc_real_t *residual);

#endif /* WIP_STOP_H */
