/*
 * Contracts of the double pendulum on a cart (session 9; generated/<p>/dpcart/, the generic planar
 * multibody path's second robot, emitted from the same template as biped_full): the kinematic and
 * dynamic kernels give finite results for moderate finite inputs and never trap for any input; the
 * status functions follow their header (forward dynamics / linearization: DPCART_ERR_SINGULAR with
 * all-NaN outputs, DPCART_ERR_NUMERIC with the outputs unwritten, OK only with finite outputs, OK for
 * moderate inputs).  The same checks as fuzz_biped_full.c, sizes of dpcart.h.
 */
#include <math.h>

#include "dpcart.h"
#include "fuzz.h"

#define FZ_UNWRITTEN IPC_REAL(777.0)   /* sentinel: an output left unwritten keeps it */

#if IPC_REAL_IS_FLOAT
#define FZ_DP_TOL IPC_REAL(1e-3)
#else
#define FZ_DP_TOL IPC_REAL(1e-9)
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

void fz_dpcart(fz_t *f)
{
    ipc_real_t q[3], dq[3], ddq[3], u[2];
    ipc_real_t frames[9], coms[6], cog[2], points[4], M[9], h[3], Q[3], TU[2], mom[3], Qa[3];
    ipc_real_t Dq[9], Ddq[9], out_ddq[3], A[36], B[12];
    const int hostile = fz_int(f, 0, 3) == 0;
    int mod, rc;
    vec(f, q, 3, IPC_REAL(3.2), hostile);
    vec(f, dq, 3, IPC_REAL(10.0), hostile);
    vec(f, ddq, 3, IPC_REAL(50.0), hostile);
    vec(f, u, 2, IPC_REAL(200.0), hostile);
    mod = finite_bounded(q, 3, IPC_REAL(10.0)) && finite_bounded(dq, 3, IPC_REAL(1e3))
          && finite_bounded(ddq, 3, IPC_REAL(1e4)) && finite_bounded(u, 2, IPC_REAL(1e4));

    FZ_CALL(f, dpcart_frames);
    dpcart_frames(q, frames);
    FZ_CALL(f, dpcart_coms);
    dpcart_coms(q, coms);
    FZ_CALL(f, dpcart_cog);
    dpcart_cog(q, cog);
    FZ_CALL(f, dpcart_points);
    dpcart_points(q, points);
    FZ_CALL(f, dpcart_mass_matrix);
    dpcart_mass_matrix(q, M);
    FZ_CALL(f, dpcart_bias);
    dpcart_bias(q, dq, h);
    FZ_CALL(f, dpcart_inverse_dynamics);
    dpcart_inverse_dynamics(q, dq, ddq, Q);
    FZ_CALL(f, dpcart_energy);
    dpcart_energy(q, dq, TU);
    FZ_CALL(f, dpcart_momentum);
    dpcart_momentum(q, dq, q[0], IPC_REAL(0.0), mom);
    FZ_CALL(f, dpcart_actuation);
    dpcart_actuation(u, Qa);
    FZ_CALL(f, dpcart_id_jacobians);
    dpcart_id_jacobians(q, dq, ddq, Dq, Ddq);
    if (mod) {
        FZ_CHECK(f, fz_all_finite(frames, 9) && fz_all_finite(coms, 6) && fz_all_finite(cog, 2)
                        && fz_all_finite(points, 4),
                 "biped_full kinematics: finite for moderate finite q");
        FZ_CHECK(f, fz_all_finite(M, 9) && fz_all_finite(h, 3) && fz_all_finite(Q, 3) && fz_all_finite(TU, 2)
                        && fz_all_finite(mom, 3) && fz_all_finite(Qa, 3)
                        && fz_all_finite(Dq, 9) && fz_all_finite(Ddq, 9),
                 "dpcart dynamics: finite for moderate finite inputs");
        for (int i = 0; i < 3; ++i) {
            FZ_CHECK(f, M[i * 3 + i] > IPC_REAL(0.0), "dpcart_mass_matrix: positive diagonal");
            for (int j = 0; j < i; ++j) {
                FZ_CHECK(f, IPC_FABS(M[i * 3 + j] - M[j * 3 + i]) <= FZ_DP_TOL * (IPC_REAL(1.0) + IPC_FABS(M[i * 3 + j])),
                         "dpcart_mass_matrix: symmetric");
            }
        }
        FZ_CHECK(f, TU[0] >= -FZ_DP_TOL * (IPC_REAL(1.0) + IPC_FABS(TU[0])), "dpcart_energy: kinetic energy >= 0");
    }

    FZ_CALL(f, dpcart_forward_dynamics);
    for (int i = 0; i < 3; ++i) {
        out_ddq[i] = FZ_UNWRITTEN;
    }
    rc = dpcart_forward_dynamics(q, dq, u, out_ddq);
    FZ_CHECK(f, rc == DPCART_OK || rc == DPCART_ERR_SINGULAR || rc == DPCART_ERR_NUMERIC,
             "dpcart_forward_dynamics: status");
    if (rc == DPCART_ERR_SINGULAR) {
        int all_nan = 1;
        for (int i = 0; i < 3; ++i) {
            all_nan = all_nan && isnan(out_ddq[i]);
        }
        FZ_CHECK(f, all_nan, "dpcart_forward_dynamics: ddq all NaN on DPCART_ERR_SINGULAR");
    } else if (rc == DPCART_ERR_NUMERIC) {
        int unwritten = 1;
        for (int i = 0; i < 3; ++i) {
            unwritten = unwritten && out_ddq[i] == FZ_UNWRITTEN;
        }
        FZ_CHECK(f, unwritten, "dpcart_forward_dynamics: ddq unwritten on DPCART_ERR_NUMERIC");
    } else {
        FZ_CHECK(f, fz_all_finite(out_ddq, 3), "dpcart_forward_dynamics: OK only with a finite ddq");
    }
    if (mod) {
        FZ_CHECK(f, rc == DPCART_OK, "dpcart_forward_dynamics: M positive definite for moderate q");
    }
    {
        FZ_CALL(f, dpcart_linearize);
        for (int i = 0; i < 36; ++i) {
            A[i] = FZ_UNWRITTEN;
        }
        for (int i = 0; i < 12; ++i) {
            B[i] = FZ_UNWRITTEN;
        }
        rc = dpcart_linearize(q, dq, u, A, B);
        FZ_CHECK(f, rc == DPCART_OK || rc == DPCART_ERR_SINGULAR || rc == DPCART_ERR_NUMERIC,
                 "dpcart_linearize: status");
        if (rc == DPCART_ERR_NUMERIC) {
            int unwritten = 1;
            for (int i = 0; i < 36; ++i) {
                unwritten = unwritten && A[i] == FZ_UNWRITTEN;
            }
            for (int i = 0; i < 12; ++i) {
                unwritten = unwritten && B[i] == FZ_UNWRITTEN;
            }
            FZ_CHECK(f, unwritten, "dpcart_linearize: A, B unwritten on DPCART_ERR_NUMERIC");
        } else if (rc != DPCART_OK) {
            int all_nan = 1;
            for (int i = 0; i < 36; ++i) {
                all_nan = all_nan && isnan(A[i]);
            }
            for (int i = 0; i < 12; ++i) {
                all_nan = all_nan && isnan(B[i]);
            }
            FZ_CHECK(f, all_nan, "dpcart_linearize: A, B all NaN on DPCART_ERR_SINGULAR");
        } else {
            FZ_CHECK(f, fz_all_finite(A, 36) && fz_all_finite(B, 12), "dpcart_linearize: OK only with finite A, B");
        }
        if (mod) {
            FZ_CHECK(f, rc == DPCART_OK, "dpcart_linearize: OK for moderate inputs");
        }
    }

}
