/*
 * Kimura (21), unchecked: the floor for ours-unchecked (no domain test, no
 * finite check; the peers check nothing either).
 *
 * The fraction of (21) is homogeneous of degree 2 in beta: with
 * d12 = beta c - delta = beta e and alpha + beta c = beta^2 g, over beta^2
 *   tau_w = ((e^2 - d11 d22 / beta^2) psi'' + (k_2 d22 / beta^2 - psi'^2 e) sin psi) / g
 *           - c_w (psi' - theta_w'),
 *   e = cos psi - delta / beta,  g = cos psi / beta + alpha / beta^2:
 * e is cos psi plus a constant (no product), the beta of beta sin psi psi'^2 d12 cancels, g costs
 * the product beta c cost before: 15 operations after sin/cos (the direct form: 16).  The
 * constants below are compile-time (folded mode only).  The inputs are read from x[] after
 * the sin/cos call.
 */
#include "params.h"

#define E0 (DELTA / BETA)
#define G1 (R(1.0) / BETA)
#define G0 (ALPHA / (BETA * BETA))
#define DD (D11D22 / (BETA * BETA))
#define KS (K2 * D22 / (BETA * BETA))

BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)
{
    (void)p;
    const real s = SIN(x[0]), c = COS(x[0]);
    const real e = c - E0;
    y[0] = ((e * e - DD) * x[3] - (x[1] * x[1] * e - KS) * s) / (c * G1 + G0) - CW * (x[1] - x[2]);
}
