/* A = df/dx, B = df/dtau_w of x' = (q', M^-1 (Q - P)), differentiated by hand. */
#include "params.h"

BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)
{
    (void)p;
    const real s = SIN(x[0]), c = COS(x[0]);
    const real dp = x[2];
    const real bs = BETA * s, bc = BETA * c;
    const real d12 = bc - DELTA;
    const real v = CW * (dp - x[3]);
    const real r1 = K2 * s - v - x[4];
    const real r2 = x[4] + bs * dp * dp + v;
    const real inv = R(1.0) / (D11D22 - d12 * d12);
    const real f1 = (D22 * r1 - d12 * r2) * inv;
    const real f2 = (D11 * r2 - d12 * r1) * inv;
    const real r1p = K2 * c, r2p = bc * dp * dp;
    const real detp = R(2.0) * bs * d12;
    const real n1p = D22 * r1p + bs * r2 - d12 * r2p;
    const real n2p = D11 * r2p + bs * r1 - d12 * r1p;
    const real r2d = R(2.0) * bs * dp + CW;
    const real b1 = -(D22 + d12) * inv, b2 = (D11 + d12) * inv;
    y[0] = R(0.0); y[1] = R(0.0); y[2] = R(1.0); y[3] = R(0.0);
    y[4] = R(0.0); y[5] = R(0.0); y[6] = R(0.0); y[7] = R(1.0);
    y[8] = (n1p - f1 * detp) * inv;
    y[9] = R(0.0);
    y[10] = -(D22 * CW + d12 * r2d) * inv;
    y[11] = -CW * b1;
    y[12] = (n2p - f2 * detp) * inv;
    y[13] = R(0.0);
    y[14] = (D11 * r2d + d12 * CW) * inv;
    y[15] = -CW * b2;
    y[16] = R(0.0); y[17] = R(0.0); y[18] = b1; y[19] = b2;
}
