/*
 * BIPED compensation core: the loop around the generated kernels
 * (generated/<precision>/biped/biped_kernels.c).  See biped_comp.h for the API.
 *
 * Order of one cycle k (FF stage, Takenaka Sec. 4.1-4.4):
 *   1. w2 = (g + z_pend'')/h and A(k), B(k) of (24)                 biped_zoh
 *   2. modified pose: x_body + x_pend + C_wheel theta_wheel (9), (7),
 *      theta_body + theta_wheel  (Fig. 7: the pendulum and flywheel motions
 *      are added to the approximate body motion)
 *   3. x_pend^target = LPF(M_full)/(m_pend g) (Fig. 18), the low-pass being
 *      updated with this cycle's M_full first
 *   4. M_pend_stab = -K_x (x_pend - x_target) - K_v x_pend' with K_x, K_v, of
 *      (44) from the plan tables (App. B); M_wheel_stab: PD (Sec. 4.3)
 *   5. limiter-distributor (Fig. 8): F_unltd = M_pend_stab/h + z^-1 F_bias (14)
 *      (cfg.F_bias_current = 1, FF only: this cycle's F_bias instead, exact),
 *      M_unltd = M_pend_stab + M_wheel_stab (19); the 2-D limiter (Sec. 4.4)
 *      returns the limited point and the pendulum/flywheel moment changes;
 *      M_pend_stab_ltd = M_pend_stab + dM_pend (equivalent to (15)),
 *      M_wheel_stab_ltd = M_wheel_stab + dM_wheel; M_mdfd = M_total_ltd,
 *      which equals M_pend_stab_ltd + M_wheel_stab_ltd of (19) up to rounding
 *      and is exactly M_pend_stab (11) when the limiter passes its input
 *   6. M_pend = -M_full + M_pend_stab_ltd (8)/(16), M_wheel = M_wheel_stab_ltd (17)
 *   7. F_pend by (5), F_mdfd = F_full + F_pend (12); F_bias = F_mdfd - M_pend_stab_ltd/h (13)
 *   8. state update x(k+1) = A x(k) + B M_pend (24), flywheel (6) held moment.
 * Sec. 4.1 (no limits) and 4.2 (force limit only) are the special cases of
 * infinite ranges (pass +-INFINITY or +-HUGE_VAL) and an infinite moment range.
 * Model constants and gains come from the stage's configuration (init).
 *
 * FB stage (Sec. 4.5, Fig. 10 missing; what the text says): M_full is the full
 * model of this stage's modified pose (biped_comp_pose), M_err = M_full - M_mdfd
 * (20), the integral I += K_M dt M_err replaces M_full in (8)/(16):
 * M_pend = -I + M_pend_stab_ltd, and the target is LPF(I)/(m_pend g) (App. B),
 * the low-pass taking the integral of the previous cycle.  The full model
 * evaluated with backward differences sees the perturbation one sample late
 * (Sec. 4.5), so F_full already holds F_pend of the previous cycle and
 * F_mdfd = F_full + F_pend - z^-1 F_pend.
 */
#include <math.h>

#include "biped_comp.h"

static int finite_all(const ipc_real_t *v, int32_t n)
{
    for (int32_t i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

void biped_comp_default_config(biped_comp_config_t *cfg)
{
    cfg->m_pend = BIPED_M_PEND;
    cfg->h = BIPED_H;
    cfg->g = BIPED_G;
    cfg->I_wheel = BIPED_I_WHEEL;
    cfg->C_wheel = BIPED_C_WHEEL;
    cfg->dt = BIPED_DT;
    cfg->T_conv = BIPED_T_CONV;
    cfg->T_target = BIPED_T_TARGET;
    cfg->kp_wheel = BIPED_KP_WHEEL;
    cfg->kd_wheel = BIPED_KD_WHEEL;
    cfg->K_M = BIPED_K_M;
    cfg->F_bias_current = 0;
}

int biped_comp_init(biped_comp_t *st, int32_t mode, const biped_comp_config_t *cfg)
{
    if (st == NULL || cfg == NULL || (mode != BIPED_MODE_FF && mode != BIPED_MODE_FB)) {
        return BIPED_ERR_ARGUMENT;
    }
    {
        const ipc_real_t pos[] = {cfg->m_pend, cfg->h, cfg->g, cfg->I_wheel, cfg->dt, cfg->T_conv, cfg->T_target};
        const ipc_real_t nonneg[] = {cfg->kp_wheel, cfg->kd_wheel, cfg->K_M};
        if (!finite_all(pos, 7) || !finite_all(nonneg, 3) || !isfinite(cfg->C_wheel)
            || (cfg->F_bias_current != 0 && cfg->F_bias_current != 1)) {
            return BIPED_ERR_ARGUMENT;
        }
        for (int i = 0; i < 7; ++i) {
            if (!(pos[i] > IPC_REAL(0.0))) {
                return BIPED_ERR_ARGUMENT;
            }
        }
        for (int i = 0; i < 3; ++i) {
            if (!(nonneg[i] >= IPC_REAL(0.0))) {
                return BIPED_ERR_ARGUMENT;
            }
        }
    }
    st->cfg = *cfg;
    st->inv_hm = IPC_REAL(1.0) / (cfg->h * cfg->m_pend);
    st->decay = IPC_EXP(-cfg->dt / cfg->T_conv);
    st->lpf_a = IPC_EXP(-cfg->dt / cfg->T_target);
    st->mode = mode;
    st->planned = 0;
    st->k = 0;
    st->active = 0;
    st->curr.n = 0;
    st->cyc.n = 0;
    st->lambda_p = IPC_REAL(0.0);
    st->lambda_q = IPC_REAL(0.0);
    st->gamma_p = IPC_REAL(0.0);
    st->gamma_q = IPC_REAL(0.0);
    st->x_pend = IPC_REAL(0.0);
    st->v_pend = IPC_REAL(0.0);
    st->theta_wheel = IPC_REAL(0.0);
    st->omega_wheel = IPC_REAL(0.0);
    st->lpf = IPC_REAL(0.0);
    st->integral = IPC_REAL(0.0);
    st->F_bias_prev = IPC_REAL(0.0);
    st->F_pend_prev = IPC_REAL(0.0);
    st->steps = 0u;
    return BIPED_OK;
}

/* Backward recursion over one gait: r(n) = r_end, r(j) = r(j+1) A(j)
 * (Takenaka (35)/(37)), gains of (41), (43)-(44) per sample. */
static int plan_table(const biped_comp_t *st, biped_gait_plan_t *p, const ipc_real_t *ddz, int32_t n,
                      const ipc_real_t r_end[2])
{
    const biped_comp_config_t *c = &st->cfg;
    ipc_real_t A[4], B[2];
    p->n = n;
    p->r[n][0] = r_end[0];
    p->r[n][1] = r_end[1];
    for (int32_t j = n - 1; j >= 0; --j) {
        p->ddz[j] = ddz[j];
        biped_zoh((c->g + ddz[j]) / c->h, c->dt, st->inv_hm, A, B);
        biped_row_step(p->r[j + 1], A, p->r[j]);
        biped_gains(p->r[j], p->r[j + 1], B, st->decay, &p->alpha_still[j], &p->K_x[j], &p->K_v[j]);
        if (!isfinite(p->alpha_still[j]) || !isfinite(p->K_x[j]) || !isfinite(p->K_v[j])) {
            return BIPED_ERR_PLAN;
        }
    }
    return BIPED_OK;
}

int biped_comp_plan(biped_comp_t *st, const ipc_real_t *ddz_curr, int32_t n_curr,
                    const ipc_real_t *ddz_cyc, int32_t n_cyc)
{
    ipc_real_t phi[4] = {IPC_REAL(1.0), IPC_REAL(0.0), IPC_REAL(0.0), IPC_REAL(1.0)};
    ipc_real_t A[4], B[2], next[4], lam[2], gam[2], disc;
    if (st == NULL || ddz_curr == NULL || ddz_cyc == NULL || n_curr < 1 || n_curr > BIPED_MAX_STEPS
        || n_cyc < 1 || n_cyc > BIPED_MAX_STEPS || !finite_all(ddz_curr, n_curr) || !finite_all(ddz_cyc, n_cyc)) {
        return BIPED_ERR_ARGUMENT;
    }
    st->planned = 0;
    /* phi_cyc(k_E, 0) = A(k_E - 1) ... A(0), Takenaka (27)-(28) */
    for (int32_t j = 0; j < n_cyc; ++j) {
        biped_zoh((st->cfg.g + ddz_cyc[j]) / st->cfg.h, st->cfg.dt, st->inv_hm, A, B);
        biped_matmul2(A, phi, next);
        for (int i = 0; i < 4; ++i) {
            phi[i] = next[i];
        }
    }
    biped_cyc_eigen(phi, lam, gam, &disc);   /* Takenaka (29)-(34) */
    if (!(disc > IPC_REAL(0.0)) || !(lam[0] < IPC_REAL(1.0)) || !(lam[1] > IPC_REAL(1.0))
        || !isfinite(gam[1])) {
        return BIPED_ERR_PLAN;
    }
    st->lambda_p = lam[0];
    st->lambda_q = lam[1];
    st->gamma_p = gam[0];
    st->gamma_q = gam[1];
    {
        const ipc_real_t r_end[2] = {IPC_REAL(1.0), gam[1]};   /* (0 1) Gamma_cyc^-1, (30) */
        int rc = plan_table(st, &st->cyc, ddz_cyc, n_cyc, r_end);
        if (rc == BIPED_OK) {
            rc = plan_table(st, &st->curr, ddz_curr, n_curr, r_end);
        }
        if (rc != BIPED_OK) {
            return rc;
        }
    }
    st->k = 0;
    st->active = 0;
    st->planned = 1;
    return BIPED_OK;
}

void biped_comp_pose(const biped_comp_t *st, ipc_real_t x_body, ipc_real_t theta_body,
                     ipc_real_t *x_body_mdfd, ipc_real_t *theta_body_mdfd)
{
    ipc_real_t x_wheel;
    biped_wheel_shift(st->theta_wheel, st->cfg.C_wheel, &x_wheel);   /* (7) */
    *x_body_mdfd = x_body + st->x_pend + x_wheel;             /* (9) with (7) */
    *theta_body_mdfd = theta_body + st->theta_wheel;
}

int biped_comp_step(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out)
{
    const biped_comp_output_t zero = {0};
    const biped_comp_config_t *c;
    const biped_gait_plan_t *plan;
    ipc_real_t A[4], B[2], range[4], lim[4], wheel[2], wheel_next[2];
    ipc_real_t M_pend_stab, M_wheel_stab, M_pend_stab_ltd, M_wheel_stab_ltd, M_pend, F_pend, x_next, v_next;
    int32_t k;
    if (out == NULL) {
        return BIPED_ERR_ARGUMENT;
    }
    *out = zero;
    out->status = BIPED_ERR_ARGUMENT;
    if (st == NULL || in == NULL || !st->planned) {
        return out->status;
    }
    {
        const ipc_real_t v[] = {in->x_zmp, in->F_z, in->ddz_pend, in->x_body, in->theta_body, in->M_full, in->F_full};
        if (!finite_all(v, (int32_t)(sizeof v / sizeof v[0])) || !(in->F_min <= in->F_max)
            || !(in->M_min <= in->M_max)) {
            return out->status;
        }
    }
    c = &st->cfg;
    plan = st->active ? &st->cyc : &st->curr;
    k = st->k;

    /* 1. discretization (24) */
    biped_zoh((c->g + in->ddz_pend) / c->h, c->dt, st->inv_hm, A, B);

    /* 2. modified pose, (9) and (7) */
    biped_comp_pose(st, in->x_body, in->theta_body, &out->x_body_mdfd, &out->theta_body_mdfd);
    out->x_zmp = in->x_zmp;

    /* 3. target position, Fig. 18 */
    biped_target_lpf(st->lpf, st->mode == BIPED_MODE_FF ? in->M_full : st->integral, st->lpf_a, &st->lpf);
    out->x_target = st->lpf / (c->m_pend * c->g);

    /* 4. stabilization moments, App. B (43)-(44) and Sec. 4.3 */
    out->K_x = plan->K_x[k];
    out->K_v = plan->K_v[k];
    out->alpha_still = plan->alpha_still[k];
    M_pend_stab = -out->K_x * (st->x_pend - out->x_target) - out->K_v * st->v_pend;
    wheel[0] = st->theta_wheel;
    wheel[1] = st->omega_wheel;
    biped_wheel_stab(wheel, c->kp_wheel, c->kd_wheel, &M_wheel_stab);

    /* 5. limiter-distributor, Fig. 8, (14), (19), Sec. 4.4 */
    if (in->F_z > IPC_REAL(0.0)) {
        range[0] = in->F_min;
        range[1] = in->F_max;
        range[2] = in->M_min;
        range[3] = in->M_max;
    } else {
        range[0] = range[1] = range[2] = range[3] = IPC_REAL(0.0);
    }
    if (c->F_bias_current && st->mode == BIPED_MODE_FF) {
        /* this cycle's non-feedthrough part of (12): F_full + F_pend with M_pend = -M_full */
        biped_pend_force(st->x_pend, in->ddz_pend, -in->M_full, c->m_pend, c->h, c->g, &F_pend);
        out->F_bias_pred = in->F_full + F_pend;
    } else {
        out->F_bias_pred = st->F_bias_prev;   /* z^-1 F_bias, (14) */
    }
    out->F_total_unltd = M_pend_stab / c->h + out->F_bias_pred;
    out->M_total_unltd = M_pend_stab + M_wheel_stab;
    biped_limiter_2d(out->F_total_unltd, out->M_total_unltd, range, c->h, lim);
    out->F_total_ltd = lim[0];
    out->M_total_ltd = lim[1];
    out->limited = (lim[2] != IPC_REAL(0.0) || lim[3] != IPC_REAL(0.0)) ? 1 : 0;
    M_pend_stab_ltd = M_pend_stab + lim[2];
    M_wheel_stab_ltd = M_wheel_stab + lim[3];
    out->M_mdfd = lim[1];

    /* 6. moments on the models, (8)/(16) and (17); FB: (20) */
    if (st->mode == BIPED_MODE_FF) {
        M_pend = -in->M_full + M_pend_stab_ltd;
        out->M_err = IPC_REAL(0.0);
    } else {
        out->M_err = in->M_full - out->M_mdfd;
        st->integral += c->K_M * c->dt * out->M_err;
        M_pend = -st->integral + M_pend_stab_ltd;
    }

    /* 7. forces, (5), (12)-(13) */
    biped_pend_force(st->x_pend, in->ddz_pend, M_pend, c->m_pend, c->h, c->g, &F_pend);
    out->F_mdfd = in->F_full + F_pend;
    if (st->mode == BIPED_MODE_FB) {
        out->F_mdfd -= st->F_pend_prev;
    }
    st->F_bias_prev = out->F_mdfd - M_pend_stab_ltd / c->h;
    st->F_pend_prev = F_pend;

    out->M_pend = M_pend;
    out->M_wheel = M_wheel_stab_ltd;
    out->F_pend = F_pend;
    out->M_pend_stab = M_pend_stab;
    out->M_wheel_stab = M_wheel_stab;
    out->M_pend_stab_ltd = M_pend_stab_ltd;
    out->M_wheel_stab_ltd = M_wheel_stab_ltd;
    out->x_pend = st->x_pend;
    out->v_pend = st->v_pend;
    out->theta_wheel = st->theta_wheel;
    out->omega_wheel = st->omega_wheel;
    out->q_E = plan->r[k][0] * st->x_pend + plan->r[k][1] * st->v_pend;   /* (37) */

    /* 8. state update, (24) and (6) */
    x_next = A[0] * st->x_pend + A[1] * st->v_pend + B[0] * M_pend;
    v_next = A[2] * st->x_pend + A[3] * st->v_pend + B[1] * M_pend;
    st->x_pend = x_next;
    st->v_pend = v_next;
    biped_wheel_step(wheel, M_wheel_stab_ltd, c->I_wheel, c->dt, wheel_next);
    st->theta_wheel = wheel_next[0];
    st->omega_wheel = wheel_next[1];
    out->q_E_next = plan->r[k + 1][0] * x_next + plan->r[k + 1][1] * v_next;   /* (38) */

    st->k = k + 1;
    if (st->k >= plan->n) {
        st->k = 0;
        st->active = 1;
    }
    st->steps += 1u;
    out->status = BIPED_OK;
    return out->status;
}

void biped_comp_sizes(size_t sizes[4])
{
    sizes[3] = sizeof(biped_comp_config_t);
    sizes[0] = sizeof(biped_comp_t);
    sizes[1] = sizeof(biped_comp_input_t);
    sizes[2] = sizeof(biped_comp_output_t);
}
