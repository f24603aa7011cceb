/*
 * Hand-minimized C of `make bench`: the floor the emitter is measured
 * against.  Included by a unit that defines real, R(), SIN..., the folded
 * constants H_* of params/wip.toml, and BENCH_FOLDED or BENCH_RUNTIME.
 *
 * Run-time mode: bench_prepare computes the derived constants of Kimura
 * (19)-(20) once per parameter set (p[] = M_g m_w l_g r_w I_yy I_wa I_ra
 * gamma c_w g); the kernel reads them from ctx.
 */
#ifdef BENCH_RUNTIME
void bench_prepare(const real *P, real *c);
void bench_prepare(const real *P, real *c)
{
    const real alpha = (P[0] + P[1]) * P[3] * P[3] + P[5];
    const real beta = P[0] * P[3] * P[2];
    const real delta = P[6] * P[7] * P[7];
    const real epsilon = P[0] * P[2] * P[2] + P[4];
    c[0] = beta;
    c[1] = delta;
    c[2] = epsilon + delta;                        /* d11 */
    c[3] = alpha + delta;                          /* d22 */
    c[4] = P[0] * P[9] * P[2];                     /* k_2 */
    c[5] = P[8];                                   /* c_w */
    c[6] = alpha;
    c[7] = (epsilon + delta) * (alpha + delta);    /* d11 d22 */
    c[8] = R(0.05) * (alpha + FABS(beta));         /* run-time domain floor of (21) */
}
#define BETA p[0]
#define DELTA p[1]
#define D11 p[2]
#define D22 p[3]
#define K2 p[4]
#define CW p[5]
#define ALPHA p[6]
#define D11D22 p[7]
#define FLOOR p[8]
#else
void bench_prepare(const real *P, real *c);
void bench_prepare(const real *P, real *c)
{
    (void)P;
    c[0] = R(0.0);
}
#define BETA H_BETA
#define DELTA H_DELTA
#define D11 H_D11
#define D22 H_D22
#define K2 H_K2
#define CW H_CW
#define ALPHA H_ALPHA
#define D11D22 (H_D11 * H_D22)
#endif
void bench_kernel(const real *p, const real *x, real *y);
