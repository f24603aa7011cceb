/* Ground reaction of the seven-link biped (params/biped_full.toml), by hand: Newton-Euler on the
 * whole body, F = sum m (c'' + g e_z), M_P = sum m (r - P) x (c'' + g e_z) + I theta''
 * (pitch-forward positive: a force at (x, z) gives (z - z_P) F_x - (x - x_P) F_z).
 * x[] = q[9], q'[9], q''[9], x_P, z_P; y = (F_x, F_z, M_P).  Constants G_* from the bench
 * (tools.hand_constants_biped_full): masses, inertias, CoM offsets, segment lengths, gravity.
 * What a careful hand does for this robot: positions relative to P from the start (M_P needs no
 * final shift), the hip accelerating upward at g (every c'' already holds + g e_z), frame vectors
 * on the link axis (thigh and shank: x = 0, checked by the bench) with one product per component,
 * and the two legs' equal links summed before their common mass and inertia multiply. */
#include <math.h>
void bench_prepare(const real *P, real *c);
void bench_prepare(const real *P, real *c)
{
    (void)P;
    c[0] = R(0.0);
}

/* Position (qx, qz) and acceleration (bx, bz) of the point at the world vector (rx, rz) from a link
 * origin at (px, pz) with acceleration (ax, az); the link turns at rate^2 w2 and acceleration al. */
#define POINT(rx, rz, w2, al, px, pz, ax, az, qx, qz, bx, bz)                                   \
    do {                                                                                      \
        qx = (px) + (rx);                                                                     \
        qz = (pz) + (rz);                                                                     \
        bx = (ax) + (al) * (rz) - (w2) * (rx);                                                \
        bz = (az) - (al) * (rx) - (w2) * (rz);                                                \
    } while (0)

/* One leg: (x, z) and (x'' , z'' + g) of the thigh, shank and foot CoMs, pitch accelerations.
 * sc = (sin, cos) of the thigh, shank and foot pitch, computed before any of this: every value
 * live across a libm call is a spill (x86-64 and AAPCS keep no float register across a call). */
struct leg_state { real qx[3], qz[3], bx[3], bz[3], al[3]; };

static inline void leg(const real *x, int i, const real *sc, real px, real pz, real ax, real az,
                       real w, real al, struct leg_state *L)
{
    const int h = 3 + 3 * i;
    real kx, kz, kax, kaz;
    /* thigh: CoM and knee on its axis */
    real wt = w + x[9 + h], at = al + x[18 + h];
    real s = sc[0], c = sc[1], w2 = wt * wt;
    POINT(s * G_THIGH_CZ, c * G_THIGH_CZ, w2, at, px, pz, ax, az, L->qx[0], L->qz[0], L->bx[0], L->bz[0]);
    POINT(-s * G_THIGH_L, -c * G_THIGH_L, w2, at, px, pz, ax, az, kx, kz, kax, kaz);
    L->al[0] = at;
    /* shank: CoM and ankle on its axis */
    wt += x[9 + h + 1]; at += x[18 + h + 1];
    s = sc[2]; c = sc[3]; w2 = wt * wt;
    POINT(s * G_SHANK_CZ, c * G_SHANK_CZ, w2, at, kx, kz, kax, kaz, L->qx[1], L->qz[1], L->bx[1], L->bz[1]);
    POINT(-s * G_SHANK_L, -c * G_SHANK_L, w2, at, kx, kz, kax, kaz, px, pz, ax, az);
    L->al[1] = at;
    /* foot */
    wt += x[9 + h + 2]; at += x[18 + h + 2];
    s = sc[4]; c = sc[5]; w2 = wt * wt;
    POINT(c * G_FOOT_CX + s * G_FOOT_CZ, c * G_FOOT_CZ - s * G_FOOT_CX, w2, at, px, pz, ax, az,
          L->qx[2], L->qz[2], L->bx[2], L->bz[2]);
    L->al[2] = at;
}

#define CROSS(L, k) ((L).qz[k] * (L).bx[k] - (L).qx[k] * (L).bz[k])

void bench_kernel(const real *p, const real *x, real *y);
BENCH_NOINLINE void bench_kernel(const real *p, const real *x, real *y)
{
    (void)p;
    const real px = x[0] - x[27], pz = x[1] - x[28];
    const real ax = x[18], az = x[19] + G_GRAVITY;    /* c'' + g e_z of the hip axis */
    const real th = x[2], w = x[11], al = x[20];
    real sc[2][6];                                    /* (sin, cos) of thigh, shank, foot per leg */
    for (int i = 0; i < 2; i++) {
        real t = th;
        for (int k = 0; k < 3; k++) {
            t += x[3 + 3 * i + k];
            sc[i][2 * k] = SIN(t);
            sc[i][2 * k + 1] = COS(t);
        }
    }
    const real s = SIN(th), c = COS(th);
    real qx, qz, bx, bz;
    POINT(c * G_TORSO_CX + s * G_TORSO_CZ, c * G_TORSO_CZ - s * G_TORSO_CX, w * w, al, px, pz, ax, az,
          qx, qz, bx, bz);
    struct leg_state L0, L1;
    leg(x, 0, sc[0], px, pz, ax, az, w, al, &L0);
    leg(x, 1, sc[1], px, pz, ax, az, w, al, &L1);
    y[0] = G_TORSO_M * bx + G_THIGH_M * (L0.bx[0] + L1.bx[0]) + G_SHANK_M * (L0.bx[1] + L1.bx[1])
         + G_FOOT_M * (L0.bx[2] + L1.bx[2]);
    y[1] = G_TORSO_M * bz + G_THIGH_M * (L0.bz[0] + L1.bz[0]) + G_SHANK_M * (L0.bz[1] + L1.bz[1])
         + G_FOOT_M * (L0.bz[2] + L1.bz[2]);
    y[2] = G_TORSO_M * (qz * bx - qx * bz) + G_TORSO_I * al
         + G_THIGH_M * (CROSS(L0, 0) + CROSS(L1, 0)) + G_THIGH_I * (L0.al[0] + L1.al[0])
         + G_SHANK_M * (CROSS(L0, 1) + CROSS(L1, 1)) + G_SHANK_I * (L0.al[1] + L1.al[1])
         + G_FOOT_M * (CROSS(L0, 2) + CROSS(L1, 2)) + G_FOOT_I * (L0.al[2] + L1.al[2]);
}
