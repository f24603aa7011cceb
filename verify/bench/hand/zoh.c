/* Takenaka (24): exact ZOH of x'' = w2 x + M/(h m): a short series near w2 dt^2 = 0,
 * half-angle closed forms elsewhere (one sinh or one sin/cos pair). */
#include <math.h>
void bench_prepare(const real *P, real *c);
void bench_prepare(const real *P, real *c)
{
    (void)P;
    c[0] = R(0.0);
}
void bench_kernel(const real *p, const real *x, real *y);
BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)
{
    (void)p;
    const real w2 = x[0], dt = x[1], g = x[2];
    const real z = w2 * dt * dt;
    real C, S, Bx;
    if (FABS(z) <= R(1e-3)) {   /* truncation z^4/8! < 2.5e-17 */
        C = R(1.0) + z * (R(0.5) + z * (R(1.0) / R(24.0) + z * (R(1.0) / R(720.0))));
        S = dt * (R(1.0) + z * (R(1.0) / R(6.0) + z * (R(1.0) / R(120.0) + z * (R(1.0) / R(5040.0)))));
        Bx = dt * dt * (R(0.5) + z * (R(1.0) / R(24.0) + z * (R(1.0) / R(720.0) + z * (R(1.0) / R(40320.0)))));
    } else if (z > R(0.0)) {
        const real w = SQRT(w2);
        const real h = SINH(R(0.5) * w * dt);
        const real hh = R(2.0) * h * h;
        C = R(1.0) + hh;
        S = R(2.0) * h * SQRT(R(1.0) + h * h) / w;
        Bx = hh / w2;
    } else {
        const real w = SQRT(-w2);
        const real h = SIN(R(0.5) * w * dt), ch = COS(R(0.5) * w * dt);
        const real hh = R(2.0) * h * h;
        C = R(1.0) - hh;
        S = R(2.0) * h * ch / w;
        Bx = -hh / w2;
    }
    y[0] = C;
    y[1] = S;
    y[2] = w2 * S;
    y[3] = C;
    y[4] = Bx * g;
    y[5] = S * g;
}
