/* Seven-link full model: see biped_full.h. */
#include <math.h>

#include "biped_full.h"

/* Planar two-link leg: thigh and shank pitches for a hip at (xh, zh) and an ankle at
 * (xa, za), knee bent forward (Takenaka Sec. 2.1: no redundant leg freedom). */
static int leg(const biped_full_robot_t *rb, ipc_real_t xh, ipc_real_t zh, ipc_real_t xa, ipc_real_t za,
               ipc_real_t *th_thigh, ipc_real_t *th_shank, ipc_real_t *knee)
{
    const ipc_real_t l1 = rb->l_thigh, l2 = rb->l_shank;
    const ipc_real_t dx = xa - xh, dz = za - zh;
    const ipc_real_t D2 = dx * dx + dz * dz;
    const ipc_real_t ck = (D2 - l1 * l1 - l2 * l2) / (IPC_REAL(2.0) * l1 * l2);
    ipc_real_t cb, D;
    if (!(ck <= IPC_REAL(1.0)) || !(ck >= IPC_REAL(-1.0))) {
        return BIPED_FULL_ERR_REACH;
    }
    D = IPC_SQRT(D2);
    *knee = IPC_ATAN2(IPC_SQRT(IPC_REAL(1.0) - ck * ck), ck);
    cb = (l1 * l1 + D2 - l2 * l2) / (IPC_REAL(2.0) * l1 * D);
    cb = cb > IPC_REAL(1.0) ? IPC_REAL(1.0) : (cb < IPC_REAL(-1.0) ? IPC_REAL(-1.0) : cb);
    /* pitch of the hip->ankle line, minus the hip angle of the triangle: knee forward */
    *th_thigh = IPC_ATAN2(-dx, -dz) - IPC_ATAN2(IPC_SQRT(IPC_REAL(1.0) - cb * cb), cb);
    *th_shank = *th_thigh + *knee;
    return BIPED_FULL_OK;
}

int biped_full_pose(const biped_full_robot_t *rb, const ipc_real_t body[3], const ipc_real_t foot0[3],
                    const ipc_real_t foot1[3], biped_full_pose_t *out)
{
    const ipc_real_t *feet[2];
    biped_full_pose_t p;
    feet[0] = foot0;
    feet[1] = foot1;
    for (int i = 0; i < 3; ++i) {
        if (!isfinite(body[i]) || !isfinite(foot0[i]) || !isfinite(foot1[i])) {
            return BIPED_FULL_ERR_REACH;
        }
    }
    /* torso: CoM at (0, c_body) in its frame */
    p.x[0] = body[0] + IPC_SIN(body[2]) * rb->c_body;
    p.z[0] = body[1] + IPC_COS(body[2]) * rb->c_body;
    p.th[0] = body[2];
    for (int l = 0; l < 2; ++l) {
        const ipc_real_t *f = feet[l];
        ipc_real_t tt, ts, kn, c, s;
        const int j = 1 + 3 * l;
        if (leg(rb, body[0], body[1], f[0], f[1], &tt, &ts, &kn) != BIPED_FULL_OK) {
            return BIPED_FULL_ERR_REACH;
        }
        /* thigh CoM: (0, -c_thigh) in the thigh frame; knee: (0, -l_thigh) */
        p.x[j] = body[0] - IPC_SIN(tt) * rb->c_thigh;
        p.z[j] = body[1] - IPC_COS(tt) * rb->c_thigh;
        p.th[j] = tt;
        p.x[j + 1] = body[0] - IPC_SIN(tt) * rb->l_thigh - IPC_SIN(ts) * rb->c_shank;
        p.z[j + 1] = body[1] - IPC_COS(tt) * rb->l_thigh - IPC_COS(ts) * rb->c_shank;
        p.th[j + 1] = ts;
        c = IPC_COS(f[2]);
        s = IPC_SIN(f[2]);
        p.x[j + 2] = f[0] + c * rb->cx_foot + s * rb->cz_foot;
        p.z[j + 2] = f[1] - s * rb->cx_foot + c * rb->cz_foot;
        p.th[j + 2] = f[2];
        p.knee[l] = kn;
    }
    *out = p;
    return BIPED_FULL_OK;
}

void biped_full_reaction(const biped_full_robot_t *rb, const biped_full_pose_t *p0, const biped_full_pose_t *p1,
                         const biped_full_pose_t *p2, ipc_real_t dt, ipc_real_t g, ipc_real_t x_P,
                         ipc_real_t out[3])
{
    const ipc_real_t inv = IPC_REAL(1.0) / (dt * dt);
    ipc_real_t F_x = IPC_REAL(0.0), F_z = IPC_REAL(0.0), M = IPC_REAL(0.0);
    for (int j = 0; j < BIPED_FULL_LINKS; ++j) {
        /* backward differences, Takenaka Sec. 4.5 */
        const ipc_real_t ax = (p0->x[j] - IPC_REAL(2.0) * p1->x[j] + p2->x[j]) * inv;
        const ipc_real_t az = (p0->z[j] - IPC_REAL(2.0) * p1->z[j] + p2->z[j]) * inv;
        const ipc_real_t at = (p0->th[j] - IPC_REAL(2.0) * p1->th[j] + p2->th[j]) * inv;
        F_x += rb->m[j] * ax;
        F_z += rb->m[j] * (az + g);
        M += rb->m[j] * (p0->z[j] * ax - (p0->x[j] - x_P) * (az + g)) + rb->I[j] * at;
    }
    out[0] = F_x;
    out[1] = F_z;
    out[2] = M;
}
