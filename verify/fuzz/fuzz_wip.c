/*
 * WIP contracts: the generated kernels (wip_dynamics.h, wip_dynamics_params.h,
 * wip_trajectory.h), the controller (wip_controller.h: init, step) and
 * wip_double_motor.  Public API only.
 *
 * The contracts that issue 9 items 3 and 5 fixed (WIP_OK never with a
 * non-finite output, wip_double_motor in range for every input, init
 * rejecting t_f = inf) were expected failures before those fixes landed;
 * they are plain checks now.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "wip_controller.h"
#include "wip_dynamics.h"
#include "wip_dynamics_params.h"
#include "wip_exact.h"
#include "wip_stop.h"
#include "wip_trajectory.h"

/* "Moderate": finite inputs whose products cannot overflow in this precision. */
#if IPC_REAL_IS_FLOAT
#define FZ_MODERATE IPC_REAL(1e6)
#else
#define FZ_MODERATE IPC_REAL(1e12)
#endif

static int moderate(ipc_real_t x)
{
    return isfinite(x) && IPC_FABS(x) <= FZ_MODERATE;
}

static const ipc_real_t psi_edges[] = {WIP_PSI_DOMAIN, -WIP_PSI_DOMAIN, IPC_REAL(0.0), IPC_REAL(1.5707963267948966),
                                       IPC_REAL(-1.5707963267948966), IPC_REAL(3.141592653589793)};

/* A status kernel: WIP_OK with every output finite, or an error with the outputs unwritten. */
static void check_status_output(fz_t *f, int st, int err, const ipc_real_t *canary, const ipc_real_t *outv, int n,
                                const char *contract_untouched)
{
    FZ_CHECK(f, st == WIP_OK || st == err || st == WIP_ERR_NUMERIC,
             "status is WIP_OK, the documented error or WIP_ERR_NUMERIC");
    if (st != WIP_OK) {
        FZ_CHECK(f, memcmp(canary, outv, (size_t)n * sizeof *outv) == 0, contract_untouched);
    } else {
        FZ_CHECK(f, fz_all_finite(outv, n), "WIP_OK only with every output finite");
    }
}

static void fuzz_dynamics(fz_t *f)
{
    const ipc_real_t q[2] = {fz_real(f, IPC_REAL(-3.2), IPC_REAL(3.2), psi_edges, 6),
                             fz_real(f, IPC_REAL(-1e4), IPC_REAL(1e4), NULL, 0)};
    const ipc_real_t dq[2] = {fz_real(f, IPC_REAL(-50.0), IPC_REAL(50.0), NULL, 0),
                              fz_real(f, IPC_REAL(-500.0), IPC_REAL(500.0), NULL, 0)};
    const ipc_real_t tau = fz_real(f, -WIP_TAU_MAX, WIP_TAU_MAX, NULL, 0);
    const ipc_real_t ddq_in[2] = {fz_real(f, IPC_REAL(-500.0), IPC_REAL(500.0), NULL, 0),
                                  fz_real(f, IPC_REAL(-5000.0), IPC_REAL(5000.0), NULL, 0)};
    const int mod = moderate(q[0]) && moderate(q[1]) && moderate(dq[0]) && moderate(dq[1]) && moderate(tau)
                    && moderate(ddq_in[0]) && moderate(ddq_in[1]);
    ipc_real_t ddq[2], Q[2], M[4], E;

    FZ_CALL(f, wip_forward_dynamics);
    wip_forward_dynamics(q, dq, tau, ddq);
    FZ_CALL(f, wip_generalized_forces);
    wip_generalized_forces(q, dq, ddq_in, Q);
    FZ_CALL(f, wip_mass_matrix);
    wip_mass_matrix(q, M);
    FZ_CALL(f, wip_total_energy);
    wip_total_energy(q, dq, &E);
    {
        ipc_real_t A[16], Bl[4];
        FZ_CALL(f, wip_linearization);
        wip_linearization(q, dq, tau, A, Bl);
        if (mod) {
            FZ_CHECK(f, fz_all_finite(A, 16) && fz_all_finite(Bl, 4), "wip_linearization: finite for finite inputs");
        }
    }
    if (mod) {
        FZ_CHECK(f, fz_all_finite(ddq, 2), "wip_forward_dynamics: finite for finite inputs (no domain limit)");
        FZ_CHECK(f, fz_all_finite(Q, 2), "wip_generalized_forces: finite for finite inputs");
        FZ_CHECK(f, fz_all_finite(M, 4), "wip_mass_matrix: finite for finite psi");
        FZ_CHECK(f, isfinite(E), "wip_total_energy: finite for finite inputs");
        FZ_CHECK(f, M[1] == M[2] && M[0] > IPC_REAL(0.0) && M[3] > IPC_REAL(0.0),
                 "wip_mass_matrix: symmetric with a positive diagonal (positive definite)");
    }
    if (isfinite(q[0])) {
        FZ_CHECK(f, fz_all_finite(M, 4) && M[0] * M[3] - M[1] * M[2] > IPC_REAL(0.0),
                 "wip_mass_matrix: positive definite for every finite psi");
    }

    /* (21) and (19): domain |psi| <= WIP_PSI_DOMAIN, else WIP_ERR_DOMAIN and *out unwritten */
    {
        const ipc_real_t psi = q[0];
        const ipc_real_t ddpsi = ddq_in[0];
        const int in_domain = IPC_FABS(psi) <= WIP_PSI_DOMAIN;
        ipc_real_t canary = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0), tau_w = canary;
        int st;
        FZ_CALL(f, wip_inverse_dynamics);
        st = wip_inverse_dynamics(psi, dq[0], dq[1], ddpsi, &tau_w);
        FZ_CHECK(f, (st == WIP_ERR_DOMAIN) == !in_domain,
                 "wip_inverse_dynamics: WIP_ERR_DOMAIN exactly outside |psi| <= WIP_PSI_DOMAIN");
        FZ_CHECK(f, !(mod && in_domain) || st == WIP_OK, "wip_inverse_dynamics: WIP_OK for moderate inputs in the domain");
        check_status_output(f, st, WIP_ERR_DOMAIN, &canary, &tau_w, 1,
                            "wip_inverse_dynamics: output unwritten on error");
        if (in_domain) {
            /* the unchecked core, on a state validated here: the checked function's arithmetic, bit for bit */
            ipc_real_t tau_core = canary;
            FZ_CALL(f, wip_inverse_dynamics_unchecked);
            wip_inverse_dynamics_unchecked(psi, dq[0], dq[1], ddpsi, &tau_core);
            FZ_CHECK(f, st != WIP_OK || tau_core == tau_w,
                     "wip_inverse_dynamics_unchecked: the value wip_inverse_dynamics returns with WIP_OK");
        }
        canary = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
        tau_w = canary;
        FZ_CALL(f, wip_constraint);
        st = wip_constraint(psi, dq[0], ddpsi, &tau_w);
        FZ_CHECK(f, (st == WIP_ERR_DOMAIN) == !in_domain,
                 "wip_constraint: WIP_ERR_DOMAIN exactly outside |psi| <= WIP_PSI_DOMAIN");
        FZ_CHECK(f, !(mod && in_domain) || st == WIP_OK, "wip_constraint: WIP_OK for moderate inputs in the domain");
        check_status_output(f, st, WIP_ERR_DOMAIN, &canary, &tau_w, 1,
                            "wip_constraint: output unwritten on error");
    }
}

static void fuzz_dynamics_params(fz_t *f)
{
    const wip_model_params_t def = WIP_MODEL_PARAMS_DEFAULT;
    wip_model_params_t mp = def;
    const int garbage = fz_int(f, 0, 3) == 0;
    if (garbage) {
        /* each field: its default, 0, an edge value, or a random value; l_g of either sign */
        ipc_real_t *p = &mp.M_g;
        for (int i = 0; i < 10; ++i) {
            const int64_t c = fz_int(f, 0, 3);
            ipc_real_t d = (&def.M_g)[i];
            const ipc_real_t edges[] = {IPC_REAL(0.0), -d, d};
            p[i] = c == 0 ? d : fz_real(f, IPC_REAL(-2.0) * d, IPC_REAL(2.0) * d, edges, 3);
        }
    }
    wip_model_t model;
    {
        /* the documented ranges: every field finite, > 0 except I_ra, c_w >= 0 */
        const ipc_real_t *p = &mp.M_g;
        int fields_ok = 1, rc;
        wip_model_t before;
        for (int i = 0; i < 10; ++i) {
            const int may_be_zero = i == 6 || i == 8;   /* I_ra, c_w */
            fields_ok = fields_ok && isfinite(p[i]) && (may_be_zero ? p[i] >= IPC_REAL(0.0) : p[i] > IPC_REAL(0.0));
        }
        fz_garbage(f, &model, sizeof model);
        before = model;
        FZ_CALL(f, wip_model_prepare);
        rc = wip_model_prepare(&mp, &model);
        FZ_CHECK(f, rc == WIP_OK || rc == WIP_ERR_ARGUMENT, "wip_model_prepare: WIP_OK or WIP_ERR_ARGUMENT");
        FZ_CHECK(f, rc != WIP_OK || fields_ok, "wip_model_prepare: WIP_OK only with every field in its range");
        FZ_CHECK(f, garbage || rc == WIP_OK, "wip_model_prepare: the defaults pass");
        if (rc == WIP_OK) {
            FZ_CHECK(f, fz_all_finite(&model.c0, (int)(sizeof model / sizeof model.c0)),
                     "wip_model_prepare: WIP_OK only with finite constants");
        } else {
            /* the header says both "every field of *model is NaN" and "outputs unwritten": accept either */
            int all_nan = 1;
            for (int i = 0; i < (int)(sizeof model / sizeof model.c0); ++i) {
                all_nan = all_nan && isnan((&model.c0)[i]);
            }
            FZ_CHECK(f, all_nan || memcmp(&before, &model, sizeof model) == 0,
                     "wip_model_prepare: on error *model all NaN (or unwritten)");
        }
    }
    {
        const ipc_real_t q[2] = {fz_real(f, IPC_REAL(-3.2), IPC_REAL(3.2), psi_edges, 6),
                                 fz_real(f, IPC_REAL(-1e4), IPC_REAL(1e4), NULL, 0)};
        const ipc_real_t dq[2] = {fz_real(f, IPC_REAL(-50.0), IPC_REAL(50.0), NULL, 0),
                                  fz_real(f, IPC_REAL(-500.0), IPC_REAL(500.0), NULL, 0)};
        const ipc_real_t tau = fz_real(f, -WIP_TAU_MAX, WIP_TAU_MAX, NULL, 0);
        const int mod = !garbage && moderate(q[0]) && moderate(q[1]) && moderate(dq[0]) && moderate(dq[1])
                        && moderate(tau);
        ipc_real_t ddq[2], Q[2], M[4], E, out, canary, A[16], Bl[4];
        int st;
        FZ_CALL(f, wip_forward_dynamics_params);
        wip_forward_dynamics_params(&model, q, dq, tau, ddq);
        FZ_CALL(f, wip_generalized_forces_params);
        wip_generalized_forces_params(&model, q, dq, dq, Q);
        FZ_CALL(f, wip_mass_matrix_params);
        wip_mass_matrix_params(&model, q, M);
        FZ_CALL(f, wip_total_energy_params);
        wip_total_energy_params(&model, q, dq, &E);
        FZ_CALL(f, wip_linearization_params);
        wip_linearization_params(&model, q, dq, tau, A, Bl);
        if (mod) {
            FZ_CHECK(f, fz_all_finite(ddq, 2) && fz_all_finite(Q, 2) && fz_all_finite(M, 4) && isfinite(E)
                            && fz_all_finite(A, 16) && fz_all_finite(Bl, 4),
                     "_params kernels: finite for finite inputs with the default parameters");
        }
        canary = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
        out = canary;
        FZ_CALL(f, wip_inverse_dynamics_params);
        st = wip_inverse_dynamics_params(&model, q[0], dq[0], dq[1], tau, &out);
        check_status_output(f, st, WIP_ERR_DOMAIN, &canary, &out, 1,
                            "wip_inverse_dynamics_params: output unwritten on error");
        FZ_CHECK(f, !(mod && IPC_FABS(q[0]) <= WIP_PSI_DOMAIN) || st == WIP_OK,
                 "wip_inverse_dynamics_params: WIP_OK for the default parameters and moderate inputs in the domain");
        canary = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
        out = canary;
        FZ_CALL(f, wip_constraint_params);
        st = wip_constraint_params(&model, q[0], dq[0], tau, &out);
        check_status_output(f, st, WIP_ERR_DOMAIN, &canary, &out, 1,
                            "wip_constraint_params: output unwritten on error");
        FZ_CHECK(f, !(mod && IPC_FABS(q[0]) <= WIP_PSI_DOMAIN) || st == WIP_OK,
                 "wip_constraint_params: WIP_OK for the default parameters and moderate inputs in the domain");
    }
}

static void fuzz_trajectory(fz_t *f)
{
    const ipc_real_t tf_edges[] = {IPC_REAL(0.0), WIP_PERIOD, IPC_REAL(1e-3), IPC_REAL(1.0)};
    const ipc_real_t t_f = fz_real(f, IPC_REAL(0.05), IPC_REAL(5.0), tf_edges, 4);
    const ipc_real_t t_edges[] = {IPC_REAL(0.0), t_f, IPC_REAL(0.5) * t_f};
    const ipc_real_t t = fz_real(f, IPC_REAL(-1.0), IPC_REAL(6.0), t_edges, 3);
    const ipc_real_t psi_0 = fz_real(f, -WIP_PSI_DOMAIN, WIP_PSI_DOMAIN, psi_edges, 6);
    const int valid = t_f > IPC_REAL(0.0) && !isnan(t);
    /* the documented domain where finite results are promised today: t_f >= 1 ms, psi_0 finite */
    const int mod = valid && isfinite(t_f) && t_f >= IPC_REAL(1e-3) && moderate(psi_0);
    for (int order = 5; order <= 6; ++order) {
        ipc_real_t canary[3], psi[3];
        int st;
        for (int i = 0; i < 3; ++i) {
            canary[i] = psi[i] = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
        }
        if (order == 5) {
            FZ_CALL(f, wip_trajectory_order5);
            st = wip_trajectory_order5(t, psi_0, t_f, psi);
        } else {
            FZ_CALL(f, wip_trajectory_order6);
            st = wip_trajectory_order6(t, psi_0, t_f, psi);
        }
        FZ_CHECK(f, (st == WIP_ERR_ARGUMENT) == !valid, "wip_trajectory: WIP_ERR_ARGUMENT exactly for !(t_f > 0) || isnan(t)");
        FZ_CHECK(f, !mod || st == WIP_OK, "wip_trajectory: WIP_OK for t_f >= 1 ms and a finite psi_0");
        check_status_output(f, st, WIP_ERR_ARGUMENT, canary, psi, 3, "wip_trajectory: outputs unwritten on error");
        if (st == WIP_OK && mod && t >= t_f) {
            FZ_CHECK(f, psi[0] == IPC_REAL(0.0) && psi[1] == IPC_REAL(0.0) && psi[2] == IPC_REAL(0.0),
                     "wip_trajectory: upright and at rest after t_f");
        }
        if (st == WIP_OK && mod && t <= IPC_REAL(0.0)) {
            FZ_CHECK(f, IPC_FABS(psi[0] - psi_0) <= IPC_REAL(1e-6) * (IPC_REAL(1.0) + IPC_FABS(psi_0))
                            && IPC_FABS(psi[1]) <= IPC_REAL(1e-6) && IPC_FABS(psi[2]) <= IPC_REAL(1e-6),
                     "wip_trajectory: psi_0 at rest before the start");
        }
    }
}

/* The exact stand-up (issue 10): wip_trajectory_exact, wip_stop_residual, wip_stop_solve. */
static void fuzz_exact(fz_t *f)
{
    const ipc_real_t tf_edges[] = {IPC_REAL(0.0), IPC_REAL(0.4), IPC_REAL(2.0)};
    const ipc_real_t t_f = fz_real(f, IPC_REAL(0.4), IPC_REAL(2.0), tf_edges, 3);
    const ipc_real_t t = fz_real(f, IPC_REAL(-0.5), IPC_REAL(2.5), NULL, 0);
    const ipc_real_t psi_0 = fz_real(f, IPC_REAL(-0.4), IPC_REAL(-0.15), psi_edges, 6);
    const ipc_real_t lam = fz_real(f, IPC_REAL(-0.2), IPC_REAL(0.2), NULL, 0);
    ipc_real_t canary[3], out[3], lambda, residual;
    int st;
    for (int i = 0; i < 3; ++i) {
        canary[i] = out[i] = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
    }
    FZ_CALL(f, wip_trajectory_exact);
    st = wip_trajectory_exact(t, psi_0, t_f, lam, out);
    FZ_CHECK(f, (st == WIP_ERR_ARGUMENT) == (!(t_f > IPC_REAL(0.0)) || isnan(t) || !isfinite(lam)),
             "wip_trajectory_exact: WIP_ERR_ARGUMENT exactly as documented");
    FZ_CHECK(f, st == WIP_OK || st == WIP_ERR_ARGUMENT || st == WIP_ERR_NUMERIC, "wip_trajectory_exact: documented status");
    if (st != WIP_OK) {
        FZ_CHECK(f, memcmp(canary, out, 3 * sizeof *out) == 0, "wip_trajectory_exact: outputs unwritten on error");
    } else {   /* issue 9 item 5's rule for every status function; the issue 10 kernel predates it */
        FZ_CHECK(f, fz_all_finite(out, 3), "wip_trajectory_exact: WIP_OK only with finite outputs");
    }
    for (int i = 0; i < 2; ++i) {
        canary[i] = out[i];
    }
    {
        /* wip_stop_integrand (void): finite wherever |psi| <= WIP_STOP_PSI_MAX at the nodes, which
         * t_f in [0.4, 2] s, psi_0 in [-0.40, -0.15] rad and |lambda| <= 0.2 guarantee
         * (|psi| <= |psi_0| (1 + WIP_STOP_LAMBDA_GROWTH |lambda|) = 0.575 rad). */
        static const ipc_real_t nodes[WIP_STOP_NODES][7] = WIP_STOP_NODE_TABLE;
        const int n = (int)fz_int(f, 0, WIP_STOP_NODES - 1);
        ipc_real_t R[2];
        FZ_CALL(f, wip_stop_integrand);
        wip_stop_integrand(psi_0, t_f, lam, &nodes[n][1], R);
        if (t_f >= IPC_REAL(0.4) && t_f <= IPC_REAL(2.0) && psi_0 >= IPC_REAL(-0.4) && psi_0 <= IPC_REAL(-0.15)
            && IPC_FABS(lam) <= IPC_REAL(0.2)) {
            FZ_CHECK(f, fz_all_finite(R, 2), "wip_stop_integrand: finite inside its documented domain");
        }
    }
    FZ_CALL(f, wip_stop_residual);
    st = wip_stop_residual(psi_0, t_f, lam, out);
    FZ_CHECK(f, st == WIP_OK || st == WIP_ERR_ARGUMENT || st == WIP_ERR_DOMAIN || st == WIP_ERR_NUMERIC,
             "wip_stop_residual: documented status");
    if (st != WIP_OK) {
        FZ_CHECK(f, memcmp(canary, out, 2 * sizeof *out) == 0, "wip_stop_residual: outputs unwritten on error");
    } else {
        FZ_CHECK(f, fz_all_finite(out, 2), "wip_stop_residual: WIP_OK only with finite outputs");
    }
    if (fz_int(f, 0, 15) == 0) {   /* up to WIP_STOP_MAX_ITER residuals of 3144 ops */
        lambda = residual = IPC_REAL(7.0);
        FZ_CALL(f, wip_stop_solve);
        st = wip_stop_solve(psi_0, t_f, &lambda, fz_int(f, 0, 1) ? &residual : NULL);
        FZ_CHECK(f, st == WIP_OK || st == WIP_ERR_ARGUMENT || st == WIP_ERR_DOMAIN || st == WIP_ERR_NUMERIC,
                 "wip_stop_solve: documented status");
        if (st != WIP_OK) {
            FZ_CHECK(f, lambda == IPC_REAL(7.0), "wip_stop_solve: lambda written only on WIP_OK");
        } else {
            FZ_CHECK(f, isfinite(lambda), "wip_stop_solve: a finite lambda on WIP_OK");
        }
    }
}

void fz_wip_kernels(fz_t *f)
{
    fuzz_exact(f);
    fuzz_dynamics(f);
    fuzz_dynamics_params(f);
    fuzz_trajectory(f);
}

void fz_wip_double_motor(fz_t *f)
{
    const ipc_real_t tau = fz_real(f, IPC_REAL(-2.0) * WIP_TAU_MAX, IPC_REAL(2.0) * WIP_TAU_MAX, NULL, 0);
    const ipc_real_t speed = fz_real(f, IPC_REAL(-2000.0), IPC_REAL(2000.0), NULL, 0);
    ipc_real_t v[4];
    int in_range = 1;
    FZ_CALL(f, wip_double_motor);
    wip_double_motor(tau, speed, v);
    for (int i = 0; i < 4; ++i) {
        in_range = in_range && isfinite(v[i]) && IPC_FABS(v[i]) <= WIP_V_SUPPLY;
    }
    FZ_CHECK(f, in_range, "wip_double_motor: voltages finite within +-WIP_V_SUPPLY for every input");
    FZ_CHECK(f, v[0] == v[2] && v[1] == v[3], "wip_double_motor: both wheels get the same voltages");
    if (!isfinite(tau) || !isfinite(speed)) {
        FZ_CHECK(f, v[0] == IPC_REAL(0.0) && v[1] == IPC_REAL(0.0), "wip_double_motor: non-finite input gives 0 V");
    }
}

static void random_sensors(fz_t *f, wip_sensors_t *in, int32_t enc_base[2])
{
    const int64_t kind = fz_int(f, 0, 9);
    if (kind == 0) {   /* edges */
        static const int16_t g[] = {INT16_MIN, INT16_MAX, 0, -1, 1};
        static const int32_t e[] = {INT32_MIN, INT32_MAX, 0, -1, 1};
        in->gyro = g[fz_int(f, 0, 4)];
        in->encoder[0] = e[fz_int(f, 0, 4)];
        in->encoder[1] = e[fz_int(f, 0, 4)];
    } else if (kind == 1) {   /* anything */
        in->gyro = (int16_t)fz_u64(f);
        in->encoder[0] = (int32_t)(uint32_t)fz_u64(f);
        in->encoder[1] = (int32_t)(uint32_t)fz_u64(f);
    } else {   /* plausible: small gyro rates, encoders moving a few counts, across the wrap */
        in->gyro = (int16_t)fz_int(f, -3000, 3000);
        enc_base[0] = (int32_t)((uint32_t)enc_base[0] + (uint32_t)fz_int(f, -40, 40));
        enc_base[1] = (int32_t)((uint32_t)enc_base[1] + (uint32_t)fz_int(f, -40, 40));
        in->encoder[0] = enc_base[0];
        in->encoder[1] = enc_base[1];
    }
}

static void check_output(fz_t *f, const wip_output_t *out, int status)
{
    FZ_CHECK(f, out->status == status, "wip_controller_step: returns out->status");
    for (int i = 0; i < 4; ++i) {
        FZ_CHECK(f, isfinite(out->voltage[i]) && IPC_FABS(out->voltage[i]) <= WIP_V_SUPPLY,
                 "wip_controller_step: voltages finite within +-WIP_V_SUPPLY");
    }
    FZ_CHECK(f, isfinite(out->tau_w) && IPC_FABS(out->tau_w) <= WIP_TAU_MAX,
             "wip_controller_step: torque finite within +-WIP_TAU_MAX");
    if (out->status != WIP_OK) {
        FZ_CHECK(f, out->tau_w == IPC_REAL(0.0) && out->voltage[0] == IPC_REAL(0.0) && out->voltage[1] == IPC_REAL(0.0)
                        && out->voltage[2] == IPC_REAL(0.0) && out->voltage[3] == IPC_REAL(0.0),
                 "wip_controller_step: on error torque and voltages are 0 (motors off)");
    }
}

void fz_wip_controller(fz_t *f, int steps)
{
    const ipc_real_t seat_edges[] = {-WIP_PSI_DOMAIN, WIP_PSI_DOMAIN, IPC_REAL(-0.253), IPC_REAL(0.0)};
    const ipc_real_t tf_edges[] = {WIP_PERIOD, IPC_REAL(0.0), IPC_REAL(1.5), WIP_T_F_MAX};
    const ipc_real_t psi_seat = fz_real(f, IPC_REAL(-0.4), IPC_REAL(0.0), seat_edges, 4);
    const ipc_real_t t_f = fz_real(f, IPC_REAL(0.3), IPC_REAL(2.0), tf_edges, 4);
    const int order = fz_int(f, 0, 7) == 0 ? (int)fz_int(f, -2, 9) : (int)fz_int(f, 5, 6);
    const int valid = isfinite(psi_seat) && IPC_FABS(psi_seat) <= WIP_PSI_DOMAIN && isfinite(t_f)
                      && t_f >= WIP_PERIOD && t_f <= WIP_T_F_MAX && (order == 5 || order == 6);
    wip_controller_t a, b;
    wip_controller_t *c = malloc(sizeof *c);   /* never written before init: valgrind sees any read */
    int32_t enc[2] = {(int32_t)(uint32_t)fz_u64(f), (int32_t)(uint32_t)fz_u64(f)};
    int st_a, st_b, latched = 0;

    /* the same init over garbage and over zeros: bit for bit the same from then on */
    fz_garbage(f, &a, sizeof a);
    memset(&b, 0, sizeof b);
    const int use_config = fz_int(f, 0, 1) == 0;
    wip_controller_config_t cfg;
    cfg.psi_seat = psi_seat;
    cfg.t_f = t_f;
    cfg.trajectory = fz_int(f, 0, 3) == 0 ? WIP_TRAJECTORY_EXACT : order;
    cfg.machine = (int)fz_int(f, 0, 1);
    cfg.seat_time = fz_real(f, WIP_PERIOD, IPC_REAL(0.05), NULL, 0);
    cfg.check_limits = (int)fz_int(f, 0, 1);
    cfg.tvlqr = (int)fz_int(f, 0, 1);
    {   /* the limits check (issue 10): a status of its documented three, bits only on WIP_ERR_LIMIT */
        int bits = -1;
        FZ_CALL(f, wip_controller_limits);
        const int sl = wip_controller_limits(psi_seat, t_f, cfg.trajectory, &bits);
        FZ_CHECK(f, sl == WIP_OK || sl == WIP_ERR_LIMIT || sl == WIP_ERR_ARGUMENT, "wip_controller_limits: documented status");
        FZ_CHECK(f, (sl == WIP_ERR_LIMIT) == (bits != 0) && bits >= 0 && bits <= 63, "wip_controller_limits: bits iff WIP_ERR_LIMIT");
        const int known = cfg.trajectory == 5 || cfg.trajectory == 6 || cfg.trajectory == WIP_TRAJECTORY_EXACT;
        FZ_CHECK(f, (sl == WIP_ERR_ARGUMENT) == (!known || !isfinite(t_f)),
                 "wip_controller_limits: WIP_ERR_ARGUMENT exactly for an unknown trajectory or a non-finite t_f");
        FZ_CALL(f, wip_controller_limits);
        FZ_CHECK(f, wip_controller_limits(psi_seat, t_f, cfg.trajectory, NULL) == sl,
                 "wip_controller_limits: binding may be NULL, the same status");
    }
    {
        wip_controller_t d;
        fz_garbage(f, &d, sizeof d);
        FZ_CALL(f, wip_controller_init_config);
        FZ_CHECK(f, wip_controller_init_config(&d, NULL) == WIP_ERR_ARGUMENT && wip_controller_init_config(NULL, &cfg)
                                                                                    == WIP_ERR_ARGUMENT,
                 "wip_controller_init_config: cfg or ctl NULL is WIP_ERR_ARGUMENT");
    }
    if (use_config) {
        FZ_CALL(f, wip_controller_init_config);
        st_a = wip_controller_init_config(&a, &cfg);
        FZ_CALL(f, wip_controller_init_config);
        st_b = wip_controller_init_config(&b, &cfg);
    } else {
        FZ_CALL(f, wip_controller_init);
        st_a = wip_controller_init(&a, psi_seat, t_f, order);
        FZ_CALL(f, wip_controller_init);
        st_b = wip_controller_init(&b, psi_seat, t_f, order);
    }
    FZ_CHECK(f, st_a == st_b, "wip_controller_init: result independent of the memory before");
    if (c == NULL) {
        fz_fail(f, __FILE__, __LINE__, "malloc", "out of memory");
        return;
    }
    FZ_CHECK(f, (use_config ? wip_controller_init_config(c, &cfg) : wip_controller_init(c, psi_seat, t_f, order)) == st_b,
             "wip_controller_init: over unwritten memory the same");
    FZ_CHECK(f, st_a == WIP_OK || st_a == WIP_ERR_ARGUMENT || (use_config && cfg.check_limits && st_a == WIP_ERR_LIMIT),
             "wip_controller_init: WIP_OK or WIP_ERR_ARGUMENT (or WIP_ERR_LIMIT when checking limits)");
    if (!use_config) {
        FZ_CHECK(f, (st_a == WIP_OK) == valid, "wip_controller_init: WIP_OK exactly for a valid seat, t_f, order");
    } else if (!isfinite(t_f) || !(t_f >= WIP_PERIOD) || !(t_f <= WIP_T_F_MAX) || !isfinite(psi_seat)) {
        FZ_CHECK(f, st_a == WIP_ERR_ARGUMENT, "wip_controller_init_config: rejects a seat or t_f out of range");
    }
    FZ_CALL(f, wip_controller_init);
    FZ_CHECK(f, wip_controller_init(NULL, psi_seat, t_f, order) == WIP_ERR_ARGUMENT,
             "wip_controller_init(NULL): WIP_ERR_ARGUMENT");
    for (int k = 0; k < steps; ++k) {
        wip_sensors_t in;
        wip_output_t oa, ob;
        random_sensors(f, &in, enc);
        memset(&oa, 0xA5, sizeof oa);
        memset(&ob, 0xA5, sizeof ob);
        FZ_CALL(f, wip_controller_step);
        st_a = wip_controller_step(&a, &in, &oa);
        FZ_CALL(f, wip_controller_step);
        st_b = wip_controller_step(&b, &in, &ob);
        check_output(f, &oa, st_a);
        FZ_CHECK(f, memcmp(&oa, &ob, sizeof oa) == 0,
                 "wip_controller_step: bit-identical whatever the state held before init");
        {
            wip_output_t oc;
            memset(&oc, 0xA5, sizeof oc);
            FZ_CALL(f, wip_controller_step);
            FZ_CHECK(f, wip_controller_step(c, &in, &oc) == st_b && memcmp(&oc, &ob, sizeof oc) == 0,
                     "wip_controller_step: bit-identical over unwritten memory before init");
        }
        if (latched) {
            FZ_CHECK(f, st_a != WIP_OK, "wip_controller_step: an error stays latched until init");
        }
        latched = latched || st_a != WIP_OK;
    }
    free(c);
}
