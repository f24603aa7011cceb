/* Ground reaction of the seven-link biped (params/biped_full.toml), by hand: Newton-Euler on the
 * whole body, F = sum m (c'' + g e_z), M_P = sum m (r - P) x (c'' + g e_z) + I theta''
 * (pitch-forward positive: a force at (x, z) gives (z - z_P) F_x - (x - x_P) F_z).
 * x[] = q[9], q'[9], q''[9], x_P, z_P; y = (F_x, F_z, M_P).  Constants G_* from the bench
 * (tools.hand_constants_biped_full): masses, inertias, CoM offsets, segment lengths, gravity.
 * Positions are taken relative to P from the start, so M_P needs no final shift. */
#include <math.h>
void bench_prepare(const real *P, real *c);
void bench_prepare(const real *P, real *c)
{
    (void)P;
    c[0] = R(0.0);
}

/* A point at a frame vector (ox, oz) of a link with pitch (s, c), rate w, acceleration al,
 * seen from the link origin at position (px, pz) and acceleration (ax, az). */
#define POINT(ox, oz, s, c, w2, al, px, pz, ax, az, qx, qz, bx, bz)                                 \
    do {                                                                                      \
        const real rx_ = (c) * (ox) + (s) * (oz), rz_ = (c) * (oz) - (s) * (ox);              \
        qx = (px) + rx_;                                                                      \
        qz = (pz) + rz_;                                                                      \
        bx = (ax) + (al) * rz_ - (w2) * rx_;                                                  \
        bz = (az) - (al) * rx_ - (w2) * rz_;                                                  \
    } while (0)

/* Adds one link's m c'' to (fx, fz) and its m (r - P) x c'' + I theta'' to mm. */
#define ACCUMULATE(m, I, qx, qz, bx, bz, al)                                                   \
    do {                                                                                      \
        fx += (m) * (bx);                                                                     \
        fz += (m) * (bz);                                                                     \
        mm += (m) * ((qz) * (bx) - (qx) * (bz)) + (I) * (al);                                 \
    } while (0)

static inline void leg(const real *x, int i, real px, real pz, real ax, real az, real th, real w, real al,
                       real *f_x, real *f_z, real *m_m)
{
    real fx = R(0.0), fz = R(0.0), mm = R(0.0);
    const int h = 3 + 3 * i;
    /* thigh */
    real t = th + x[h], wt = w + x[9 + h], at = al + x[18 + h];
    real s = SIN(t), c = COS(t), w2 = wt * wt;
    real qx, qz, bx, bz, kx, kz, kax, kaz;
    POINT(R(0.0), G_THIGH_CZ, s, c, w2, at, px, pz, ax, az, qx, qz, bx, bz);
    ACCUMULATE(G_THIGH_M, G_THIGH_I, qx, qz, bx, bz, at);
    POINT(R(0.0), -G_THIGH_L, s, c, w2, at, px, pz, ax, az, kx, kz, kax, kaz);
    /* shank */
    t += x[h + 1]; wt += x[9 + h + 1]; at += x[18 + h + 1];
    s = SIN(t); c = COS(t); w2 = wt * wt;
    POINT(R(0.0), G_SHANK_CZ, s, c, w2, at, kx, kz, kax, kaz, qx, qz, bx, bz);
    ACCUMULATE(G_SHANK_M, G_SHANK_I, qx, qz, bx, bz, at);
    POINT(R(0.0), -G_SHANK_L, s, c, w2, at, kx, kz, kax, kaz, px, pz, ax, az);
    /* foot */
    t += x[h + 2]; wt += x[9 + h + 2]; at += x[18 + h + 2];
    s = SIN(t); c = COS(t); w2 = wt * wt;
    POINT(G_FOOT_CX, G_FOOT_CZ, s, c, w2, at, px, pz, ax, az, qx, qz, bx, bz);
    ACCUMULATE(G_FOOT_M, G_FOOT_I, qx, qz, bx, bz, at);
    *f_x += fx;
    *f_z += fz;
    *m_m += mm;
}

void bench_kernel(const real *p, const real *x, real *y);
BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)
{
    (void)p;
    const real px = x[0] - x[27], pz = x[1] - x[28];
    const real ax = x[18], az = x[19] + G_GRAVITY;    /* c'' + g e_z of the hip axis */
    const real th = x[2], w = x[11], al = x[20];
    const real s = SIN(th), c = COS(th);
    real fx = R(0.0), fz = R(0.0), mm = R(0.0);
    real qx, qz, bx, bz;
    POINT(G_TORSO_CX, G_TORSO_CZ, s, c, w * w, al, px, pz, ax, az, qx, qz, bx, bz);
    ACCUMULATE(G_TORSO_M, G_TORSO_I, qx, qz, bx, bz, al);
    leg(x, 0, px, pz, ax, az, th, w, al, &fx, &fz, &mm);
    leg(x, 1, px, pz, ax, az, th, w, al, &fx, &fz, &mm);
    y[0] = fx;
    y[1] = fz;
    y[2] = mm;
}
