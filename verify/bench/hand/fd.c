/* Kimura (20) solved for q'': the 2x2 solve by its adjugate, one reciprocal. */
#include "params.h"

BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)
{
    (void)p;
    const real s = SIN(x[0]), c = COS(x[0]);
    const real d12 = BETA * c - DELTA;
    const real v = CW * (x[2] - x[3]);
    const real r1 = K2 * s - v - x[4];                 /* -tau_w - p1 */
    const real r2 = x[4] + BETA * s * x[2] * x[2] + v; /* tau_w - p2 */
    const real inv = R(1.0) / (D11D22 - d12 * d12);
    y[0] = (D22 * r1 - d12 * r2) * inv;
    y[1] = (D11 * r2 - d12 * r1) * inv;
}
