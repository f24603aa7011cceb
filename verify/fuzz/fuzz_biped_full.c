/*
 * Contracts of the seven-link full model (issue 7, generated/<p>/biped_full/):
 * the kinematic and dynamic kernels give finite results for moderate finite
 * inputs and never trap for any input; the status functions follow their
 * headers (forward dynamics / linearization: BIPED_FULL_ERR_SINGULAR with
 * all-NaN outputs, BIPED_FULL_ERR_NUMERIC with the outputs unwritten, OK only
 * with finite outputs, OK for moderate inputs; leg IK: outputs always written
 * and finite, BIPED_FULL_IK_ERR_ARGUMENT with zeros exactly outside its
 * domain |entry| <= BIPED_FULL_IK_POSE_MAX, see fuzz_biped_full_model.c).
 */
#include <math.h>

#include "biped_full.h"
#include "fuzz.h"

#define FZ_UNWRITTEN IPC_REAL(777.0)   /* sentinel: an output left unwritten keeps it */

#if IPC_REAL_IS_FLOAT
#define FZ_FULL_TOL IPC_REAL(1e-3)
#else
#define FZ_FULL_TOL IPC_REAL(1e-9)
#endif

static void vec(fz_t *f, ipc_real_t *v, int n, ipc_real_t scale, int hostile)
{
    for (int i = 0; i < n; ++i) {
        v[i] = hostile ? fz_real(f, -scale, scale, NULL, 0)
                       : (ipc_real_t)((double)scale * (2.0 * fz_unit(f) - 1.0));
    }
}

static int finite_bounded(const ipc_real_t *v, int n, ipc_real_t bound)
{
    for (int i = 0; i < n; ++i) {
        if (!isfinite(v[i]) || IPC_FABS(v[i]) > bound) {
            return 0;
        }
    }
    return 1;
}

void fz_biped_full(fz_t *f)
{
    ipc_real_t q[9], dq[9], ddq[9], u[6];
    ipc_real_t frames[21], coms[14], cog[2], points[20], M[81], h[9], Q[9], TU[2], mom[3], gr[3], Qa[9];
    ipc_real_t Dq[81], Ddq[81], out_ddq[9], A[324], B[108];
    const int hostile = fz_int(f, 0, 3) == 0;
    int mod, rc;
    vec(f, q, 9, IPC_REAL(1.5), hostile);
    vec(f, dq, 9, IPC_REAL(10.0), hostile);
    vec(f, ddq, 9, IPC_REAL(50.0), hostile);
    vec(f, u, 6, IPC_REAL(200.0), hostile);
    mod = finite_bounded(q, 9, IPC_REAL(10.0)) && finite_bounded(dq, 9, IPC_REAL(1e3))
          && finite_bounded(ddq, 9, IPC_REAL(1e4)) && finite_bounded(u, 6, IPC_REAL(1e4));

    FZ_CALL(f, biped_full_frames);
    biped_full_frames(q, frames);
    FZ_CALL(f, biped_full_coms);
    biped_full_coms(q, coms);
    FZ_CALL(f, biped_full_cog);
    biped_full_cog(q, cog);
    FZ_CALL(f, biped_full_points);
    biped_full_points(q, points);
    FZ_CALL(f, biped_full_mass_matrix);
    biped_full_mass_matrix(q, M);
    FZ_CALL(f, biped_full_bias);
    biped_full_bias(q, dq, h);
    FZ_CALL(f, biped_full_inverse_dynamics);
    biped_full_inverse_dynamics(q, dq, ddq, Q);
    FZ_CALL(f, biped_full_energy);
    biped_full_energy(q, dq, TU);
    FZ_CALL(f, biped_full_momentum);
    biped_full_momentum(q, dq, q[0], IPC_REAL(0.0), mom);
    FZ_CALL(f, biped_full_ground_reaction);
    biped_full_ground_reaction(q, dq, ddq, q[0], IPC_REAL(0.0), gr);
    FZ_CALL(f, biped_full_actuation);
    biped_full_actuation(u, Qa);
    FZ_CALL(f, biped_full_id_jacobians);
    biped_full_id_jacobians(q, dq, ddq, Dq, Ddq);
    if (mod) {
        FZ_CHECK(f, fz_all_finite(frames, 21) && fz_all_finite(coms, 14) && fz_all_finite(cog, 2)
                        && fz_all_finite(points, 20),
                 "biped_full kinematics: finite for moderate finite q");
        FZ_CHECK(f, fz_all_finite(M, 81) && fz_all_finite(h, 9) && fz_all_finite(Q, 9) && fz_all_finite(TU, 2)
                        && fz_all_finite(mom, 3) && fz_all_finite(gr, 3) && fz_all_finite(Qa, 9)
                        && fz_all_finite(Dq, 81) && fz_all_finite(Ddq, 81),
                 "biped_full dynamics: finite for moderate finite inputs");
        for (int i = 0; i < 9; ++i) {
            FZ_CHECK(f, M[i * 9 + i] > IPC_REAL(0.0), "biped_full_mass_matrix: positive diagonal");
            for (int j = 0; j < i; ++j) {
                FZ_CHECK(f, IPC_FABS(M[i * 9 + j] - M[j * 9 + i]) <= FZ_FULL_TOL * (IPC_REAL(1.0) + IPC_FABS(M[i * 9 + j])),
                         "biped_full_mass_matrix: symmetric");
            }
        }
        FZ_CHECK(f, TU[0] >= -FZ_FULL_TOL * (IPC_REAL(1.0) + IPC_FABS(TU[0])), "biped_full_energy: kinetic energy >= 0");
    }

    FZ_CALL(f, biped_full_forward_dynamics);
    for (int i = 0; i < 9; ++i) {
        out_ddq[i] = FZ_UNWRITTEN;
    }
    rc = biped_full_forward_dynamics(q, dq, u, out_ddq);
    FZ_CHECK(f, rc == BIPED_FULL_OK || rc == BIPED_FULL_ERR_SINGULAR || rc == BIPED_FULL_ERR_NUMERIC,
             "biped_full_forward_dynamics: status");
    if (rc == BIPED_FULL_ERR_SINGULAR) {
        int all_nan = 1;
        for (int i = 0; i < 9; ++i) {
            all_nan = all_nan && isnan(out_ddq[i]);
        }
        FZ_CHECK(f, all_nan, "biped_full_forward_dynamics: ddq all NaN on BIPED_FULL_ERR_SINGULAR");
    } else if (rc == BIPED_FULL_ERR_NUMERIC) {
        int unwritten = 1;
        for (int i = 0; i < 9; ++i) {
            unwritten = unwritten && out_ddq[i] == FZ_UNWRITTEN;
        }
        FZ_CHECK(f, unwritten, "biped_full_forward_dynamics: ddq unwritten on BIPED_FULL_ERR_NUMERIC");
    } else {
        FZ_CHECK(f, fz_all_finite(out_ddq, 9), "biped_full_forward_dynamics: OK only with a finite ddq");
    }
    if (mod) {
        FZ_CHECK(f, rc == BIPED_FULL_OK, "biped_full_forward_dynamics: M positive definite for moderate q");
    }
    if (fz_int(f, 0, 7) == 0) {   /* the linearization costs ~20 forward dynamics */
        FZ_CALL(f, biped_full_linearize);
        for (int i = 0; i < 324; ++i) {
            A[i] = FZ_UNWRITTEN;
        }
        for (int i = 0; i < 108; ++i) {
            B[i] = FZ_UNWRITTEN;
        }
        rc = biped_full_linearize(q, dq, u, A, B);
        FZ_CHECK(f, rc == BIPED_FULL_OK || rc == BIPED_FULL_ERR_SINGULAR || rc == BIPED_FULL_ERR_NUMERIC,
                 "biped_full_linearize: status");
        if (rc == BIPED_FULL_ERR_NUMERIC) {
            int unwritten = 1;
            for (int i = 0; i < 324; ++i) {
                unwritten = unwritten && A[i] == FZ_UNWRITTEN;
            }
            for (int i = 0; i < 108; ++i) {
                unwritten = unwritten && B[i] == FZ_UNWRITTEN;
            }
            FZ_CHECK(f, unwritten, "biped_full_linearize: A, B unwritten on BIPED_FULL_ERR_NUMERIC");
        } else if (rc != BIPED_FULL_OK) {
            int all_nan = 1;
            for (int i = 0; i < 324; ++i) {
                all_nan = all_nan && isnan(A[i]);
            }
            for (int i = 0; i < 108; ++i) {
                all_nan = all_nan && isnan(B[i]);
            }
            FZ_CHECK(f, all_nan, "biped_full_linearize: A, B all NaN on BIPED_FULL_ERR_SINGULAR");
        } else {
            FZ_CHECK(f, fz_all_finite(A, 324) && fz_all_finite(B, 108), "biped_full_linearize: OK only with finite A, B");
        }
        if (mod) {
            FZ_CHECK(f, rc == BIPED_FULL_OK, "biped_full_linearize: OK for moderate inputs");
        }
    }

    fz_biped_full_model(f, q, dq, mod);
}
