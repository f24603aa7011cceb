/* Kimura (21), with the domain test and the finite check of the generated one. */
#include "params.h"

BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)
{
    (void)p;
#ifndef BENCH_RUNTIME
    if (!(FABS(x[0]) <= H_PSI_DOMAIN)) {
        return;
    }
#endif
    const real s = SIN(x[0]), c = COS(x[0]);
    const real bc = BETA * c;
    const real den = ALPHA + bc;
#ifdef BENCH_RUNTIME
    if (!(den >= FLOOR)) {
        return;
    }
#endif
    const real d12 = bc - DELTA;
    const real v = CW * (x[1] - x[2]);
    const real p1 = v - K2 * s;
    const real p2 = -(BETA * s * x[1] * x[1] + v);
    const real tau = ((d12 * d12 - D11D22) * x[3] + p2 * d12 - p1 * D22) / den;
    if (!(tau - tau == R(0.0))) {
        return;
    }
    y[0] = tau;
}
