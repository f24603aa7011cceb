/*
 * Contracts of the seven-link full model's BIPED-loop functions
 * (biped_full_model.h, issue 7): the extra contracts of biped_full's row in fuzz_planar.c.  A translation unit of
 * its own, one header family per file.
 */
#include <math.h>

#include "biped_full_model.h"
#include "fuzz.h"

void fz_biped_full_model(fz_t *f, const ipc_real_t q[9], const ipc_real_t dq[9], int mod)
{
    ipc_real_t q1[9], q2[9], feet[6], gr[3], joints[3], cos_knee, L;
    int rc;
    for (int i = 0; i < 9; ++i) {
        q1[i] = q[i] - IPC_REAL(0.005) * dq[i];
        q2[i] = q1[i] - IPC_REAL(0.005) * dq[i];
    }
    FZ_CALL(f, biped_full_feet);
    biped_full_feet(q, feet);
    FZ_CALL(f, biped_full_pseudo_angular_momentum);
    biped_full_pseudo_angular_momentum(q, &L);
    FZ_CALL(f, biped_full_ground_reaction_bd);
    biped_full_ground_reaction_bd(q2, q1, q, IPC_REAL(0.005), q[0], IPC_REAL(0.0), gr);
    if (mod) {
        FZ_CHECK(f, fz_all_finite(feet, 6) && isfinite(L) && fz_all_finite(gr, 3),
                 "biped_full_feet / pseudo_angular_momentum / ground_reaction_bd: finite for moderate finite poses");
    }
    {
        ipc_real_t body[3], foot[3];
        const ipc_real_t edges[] = {IPC_REAL(0.0), IPC_REAL(0.6), IPC_REAL(-0.6)};
        body[0] = fz_real(f, IPC_REAL(-0.3), IPC_REAL(0.3), edges, 1);
        body[1] = fz_real(f, IPC_REAL(0.3), IPC_REAL(0.8), NULL, 0);
        body[2] = fz_real(f, IPC_REAL(-0.5), IPC_REAL(0.5), NULL, 0);
        foot[0] = fz_real(f, IPC_REAL(-0.5), IPC_REAL(0.5), edges, 3);
        foot[1] = fz_real(f, IPC_REAL(-0.1), IPC_REAL(0.3), edges, 3);
        foot[2] = fz_real(f, IPC_REAL(-0.5), IPC_REAL(0.5), NULL, 0);
        for (int i = 0; i < 3; ++i) {
            joints[i] = IPC_REAL(123.0);
        }
        FZ_CALL(f, biped_full_leg_ik);
        rc = biped_full_leg_ik(body, foot, joints);
        FZ_CHECK(f, rc == BIPED_FULL_IK_OK || rc == BIPED_FULL_IK_STRETCHED || rc == BIPED_FULL_IK_OUT_OF_REACH
                        || rc == BIPED_FULL_IK_ERR_ARGUMENT, "biped_full_leg_ik: status");
        FZ_CHECK(f, fz_all_finite(joints, 3), "biped_full_leg_ik: outputs always written and finite");
        {
            int in_domain = 1;
            for (int i = 0; i < 3; ++i) {
                in_domain = in_domain && IPC_FABS(body[i]) <= BIPED_FULL_IK_POSE_MAX
                            && IPC_FABS(foot[i]) <= BIPED_FULL_IK_POSE_MAX;   /* false for NaN */
            }
            if (!in_domain) {
                FZ_CHECK(f, rc == BIPED_FULL_IK_ERR_ARGUMENT && joints[0] == IPC_REAL(0.0) && joints[1] == IPC_REAL(0.0)
                                && joints[2] == IPC_REAL(0.0),
                         "biped_full_leg_ik: outside the domain (non-finite or > BIPED_FULL_IK_POSE_MAX) ERR_ARGUMENT, joints 0");
            } else {
                FZ_CHECK(f, rc != BIPED_FULL_IK_ERR_ARGUMENT, "biped_full_leg_ik: solved inside the domain");
                FZ_CHECK(f, rc == BIPED_FULL_IK_OUT_OF_REACH || joints[1] >= IPC_REAL(0.0), "biped_full_leg_ik: knee >= 0");
            }
        }
        FZ_CALL(f, biped_full_leg_ik_raw);
        biped_full_leg_ik_raw(body, foot, joints, &cos_knee);
    }
}
