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
 *      (44) from the plan tables (App. B); M_wheel_stab: PD (Sec. 4.3).
 *      cfg.stab_lqr = 1 (not in the paper): both from -K_lqr (x_pend - x_target,
 *      x_pend', theta_wheel, theta_wheel'), the LQR of derive/biped/takenaka.py
 *      cfg.K_int > 0 (not in the paper): x_pend - x_target + K_int sum dt (x_pend - x_target)
 *      in place of x_pend - x_target (a PI on the pendulum's offset; the sum runs over the
 *      cycles whose limiter passed its input: conditional integration against windup)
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
 *
 * FB stage with cfg.fb_model = 1 (internal model; not in the paper, docs/biped_running.md): with a
 * one-sample look-ahead of the gait the caller evaluates the full model at this cycle with central
 * differences on the modified poses of cycles k-1, k and k+1, the last one predicted by
 * biped_comp_pose_next with the previous cycle's moments held.  The stage's own perturbation models
 * give their share of that reaction exactly (linear; M_pert, F_pert: the pendulum's m_pend h x'' -
 * m_pend (g + z'') x and the flywheel's I_wheel theta'' on the same three samples), so M_full - M_pert
 * is the reaction of the input gait plus the models' error, measured without the one-sample delay
 * and without the bias of backward differences (which take the moment arms at k and the
 * accelerations at k-1: about m g v dt at running speed v).  The integral becomes a first-order
 * estimate of it, I += K_M dt (M_full - M_pert - I), M_pend = -I + M_pend_stab_ltd as in (16), the
 * target low-pass takes this cycle's I, F_mdfd = F_full - F_pert + F_pend, and the limiter uses this
 * cycle's non-feedthrough part F_full - F_pert + m_pend w2 x_pend - I/h (as F_bias_current = 1).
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

/* An allowed range [lo, hi]: no NaN, lo <= hi, and not empty at infinity
 * (lo < +inf, hi > -inf); lo = -inf or hi = +inf is "no limit" (Sec. 4.1, 4.2). */
static int range_ok(ipc_real_t lo, ipc_real_t hi)
{
    return lo <= hi && lo < (ipc_real_t)HUGE_VAL && hi > -(ipc_real_t)HUGE_VAL;
}

/* z = w2 dt^2 of (24) inside the loop's domain (see BIPED_COMP_Z_MAX). */
static int ddz_ok(const biped_comp_config_t *c, ipc_real_t ddz)
{
    const ipc_real_t z = (c->g + ddz) / c->h * c->dt * c->dt;
    return isfinite(ddz) && IPC_FABS(z) <= BIPED_COMP_Z_MAX;
}

static void zero_plan(biped_gait_plan_t *p)
{
    p->n = 0;
    for (int32_t j = 0; j < BIPED_MAX_STEPS; ++j) {
        p->ddz[j] = IPC_REAL(0.0);
        p->r[j][0] = IPC_REAL(0.0);
        p->r[j][1] = IPC_REAL(0.0);
        p->alpha_still[j] = IPC_REAL(0.0);
        p->K_x[j] = IPC_REAL(0.0);
        p->K_v[j] = IPC_REAL(0.0);
    }
    p->r[BIPED_MAX_STEPS][0] = IPC_REAL(0.0);
    p->r[BIPED_MAX_STEPS][1] = IPC_REAL(0.0);
}

/* Every field to a defined value (configuration all 0, no plan, states 0), so
 * that nothing a later call reads depends on what the memory held before. */
static void reset_state(biped_comp_t *st)
{
    const biped_comp_config_t zero_cfg = {0};
    st->cfg = zero_cfg;
    st->inv_hm = IPC_REAL(0.0);
    st->decay = IPC_REAL(0.0);
    st->lpf_a = IPC_REAL(0.0);
    st->mode = BIPED_MODE_FF;
    st->planned = 0;
    st->k = 0;
    st->active = 0;
    st->fault = BIPED_OK;
    zero_plan(&st->curr);
    zero_plan(&st->cyc);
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
    st->x_pend_prev = IPC_REAL(0.0);
    st->theta_wheel_prev = IPC_REAL(0.0);
    st->M_pend_prev = IPC_REAL(0.0);
    st->M_wheel_prev = IPC_REAL(0.0);
    st->x_err_int = IPC_REAL(0.0);
    st->x_pend_max = IPC_REAL(0.0);
    st->v_pend_max = IPC_REAL(0.0);
    st->theta_wheel_max = IPC_REAL(0.0);
    st->omega_wheel_max = IPC_REAL(0.0);
    st->steps = 0u;
}

void biped_comp_default_config(biped_comp_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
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
    cfg->x_pend_max = BIPED_X_PEND_MAX;
    cfg->theta_wheel_max = BIPED_THETA_WHEEL_MAX;
    cfg->F_bias_current = 0;
    cfg->fb_model = 0;
    cfg->stab_lqr = 0;
    cfg->K_lqr[0] = BIPED_LQR_K00;
    cfg->K_lqr[1] = BIPED_LQR_K01;
    cfg->K_lqr[2] = BIPED_LQR_K02;
    cfg->K_lqr[3] = BIPED_LQR_K03;
    cfg->K_lqr[4] = BIPED_LQR_K10;
    cfg->K_lqr[5] = BIPED_LQR_K11;
    cfg->K_lqr[6] = BIPED_LQR_K12;
    cfg->K_lqr[7] = BIPED_LQR_K13;
    cfg->K_int = IPC_REAL(0.0);
}

static int config_ok(int32_t mode, const biped_comp_config_t *cfg)
{
    const ipc_real_t pos[] = {cfg->m_pend, cfg->h, cfg->g, cfg->I_wheel, cfg->dt, cfg->T_conv, cfg->T_target,
                              cfg->x_pend_max, cfg->theta_wheel_max};
    const ipc_real_t nonneg[] = {cfg->kp_wheel, cfg->kd_wheel, cfg->K_M, cfg->K_int};
    const int32_t n_pos = (int32_t)(sizeof pos / sizeof pos[0]);
    const int32_t n_nonneg = (int32_t)(sizeof nonneg / sizeof nonneg[0]);
    if ((mode != BIPED_MODE_FF && mode != BIPED_MODE_FB) || !finite_all(pos, n_pos)
        || !finite_all(nonneg, n_nonneg) || !isfinite(cfg->C_wheel)
        || (cfg->F_bias_current != 0 && cfg->F_bias_current != 1) || (cfg->fb_model != 0 && cfg->fb_model != 1)
        || (cfg->stab_lqr != 0 && cfg->stab_lqr != 1) || !finite_all(cfg->K_lqr, 8)) {
        return 0;
    }
    for (int32_t i = 0; i < n_pos; ++i) {
        if (!(pos[i] > IPC_REAL(0.0))) {
            return 0;
        }
    }
    for (int32_t i = 0; i < n_nonneg; ++i) {
        if (!(nonneg[i] >= IPC_REAL(0.0))) {
            return 0;
        }
    }
    /* derived constants must be usable: 1/(h m_pend) in (0, BIPED_COMP_INV_HM_MAX], the rate bounds finite */
    {
        const ipc_real_t inv_hm = IPC_REAL(1.0) / (cfg->h * cfg->m_pend);
        if (!(inv_hm > IPC_REAL(0.0) && inv_hm <= BIPED_COMP_INV_HM_MAX) || !isfinite(cfg->x_pend_max / cfg->dt)
            || !isfinite(cfg->theta_wheel_max / cfg->dt) || !isfinite(cfg->g / cfg->h)) {
            return 0;
        }
    }
    return 1;
}

int biped_comp_init(biped_comp_t *st, int32_t mode, const biped_comp_config_t *cfg)
{
    if (st == NULL) {
        return BIPED_ERR_ARGUMENT;
    }
    reset_state(st);
    if (cfg == NULL || !config_ok(mode, cfg)) {
        st->fault = BIPED_ERR_ARGUMENT;   /* latched until a successful init */
        return BIPED_ERR_ARGUMENT;
    }
    st->cfg = *cfg;
    st->inv_hm = IPC_REAL(1.0) / (cfg->h * cfg->m_pend);
    st->decay = IPC_EXP(-cfg->dt / cfg->T_conv);
    st->lpf_a = IPC_EXP(-cfg->dt / cfg->T_target);
    st->mode = mode;
    st->x_pend_max = cfg->x_pend_max;
    st->v_pend_max = cfg->x_pend_max / cfg->dt;
    st->theta_wheel_max = cfg->theta_wheel_max;
    st->omega_wheel_max = cfg->theta_wheel_max / cfg->dt;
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
        if (!isfinite(p->alpha_still[j]) || !isfinite(p->K_x[j]) || !isfinite(p->K_v[j])
            || !finite_all(p->r[j], 2)) {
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
    if (st == NULL) {
        return BIPED_ERR_ARGUMENT;
    }
    if (st->fault != BIPED_OK) {
        return st->fault;   /* latched (bad init or divergence): only biped_comp_init clears it */
    }
    if (ddz_curr == NULL || ddz_cyc == NULL || n_curr < 1 || n_curr > BIPED_MAX_STEPS
        || n_cyc < 1 || n_cyc > BIPED_MAX_STEPS) {
        return BIPED_ERR_ARGUMENT;
    }
    for (int32_t j = 0; j < n_curr; ++j) {
        if (!ddz_ok(&st->cfg, ddz_curr[j])) {
            return BIPED_ERR_ARGUMENT;
        }
    }
    for (int32_t j = 0; j < n_cyc; ++j) {
        if (!ddz_ok(&st->cfg, ddz_cyc[j])) {
            return BIPED_ERR_ARGUMENT;
        }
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
        || !finite_all(lam, 2) || !finite_all(gam, 2) || !isfinite(disc)) {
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
    if (st == NULL || x_body_mdfd == NULL || theta_body_mdfd == NULL) {
        return;
    }
    biped_wheel_shift(st->theta_wheel, st->cfg.C_wheel, &x_wheel);   /* (7) */
    *x_body_mdfd = x_body + st->x_pend + x_wheel;             /* (9) with (7) */
    *theta_body_mdfd = theta_body + st->theta_wheel;
}

/* The pendulum position and flywheel angle at the next cycle if this cycle held the previous
 * cycle's moments: (24) with A(k), B(k) of z_pend'' and (6). */
static void held_next(const biped_comp_t *st, ipc_real_t ddz_pend, ipc_real_t *x_next, ipc_real_t *theta_next)
{
    ipc_real_t A[4], B[2], wheel[2], wheel_next[2];
    biped_zoh((st->cfg.g + ddz_pend) / st->cfg.h, st->cfg.dt, st->inv_hm, A, B);
    *x_next = A[0] * st->x_pend + A[1] * st->v_pend + B[0] * st->M_pend_prev;
    wheel[0] = st->theta_wheel;
    wheel[1] = st->omega_wheel;
    biped_wheel_step(wheel, st->M_wheel_prev, st->cfg.I_wheel, st->cfg.dt, wheel_next);
    *theta_next = wheel_next[0];
}

void biped_comp_pose_next(const biped_comp_t *st, ipc_real_t ddz_pend, ipc_real_t x_body_next,
                          ipc_real_t theta_body_next, ipc_real_t *x_body_mdfd_next,
                          ipc_real_t *theta_body_mdfd_next)
{
    ipc_real_t x_next, theta_next, x_wheel;
    if (st == NULL || x_body_mdfd_next == NULL || theta_body_mdfd_next == NULL || !ddz_ok(&st->cfg, ddz_pend)) {
        return;   /* also after a failed init: its zero configuration fails ddz_ok */
    }
    held_next(st, ddz_pend, &x_next, &theta_next);
    biped_wheel_shift(theta_next, st->cfg.C_wheel, &x_wheel);   /* (7) */
    *x_body_mdfd_next = x_body_next + x_next + x_wheel;          /* (9) with (7) */
    *theta_body_mdfd_next = theta_body_next + theta_next;
}

/* x * 0: 0 (or -0) for a finite x, NaN for inf or NaN; a sum of these is 0
 * exactly when every term is finite.  Cheaper than isfinite() per value on a
 * small FPU (one multiply-add each); exact without -ffast-math, which this
 * code must not be built with anyway. */
#define BIPED_NONFINITE(x) ((x) * IPC_REAL(0.0))

/* The inputs of one cycle inside the documented domain (biped_comp.h). */
static int input_ok(const biped_comp_t *st, const biped_comp_input_t *in)
{
    const ipc_real_t nf = BIPED_NONFINITE(in->x_zmp) + BIPED_NONFINITE(in->F_z) + BIPED_NONFINITE(in->x_body)
                          + BIPED_NONFINITE(in->theta_body) + BIPED_NONFINITE(in->M_full) + BIPED_NONFINITE(in->F_full);
    return nf == IPC_REAL(0.0) && ddz_ok(&st->cfg, in->ddz_pend) && range_ok(in->F_min, in->F_max)
           && range_ok(in->M_min, in->M_max);
}

static int32_t cycle(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out);

int biped_comp_step(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out)
{
    static const biped_comp_output_t zero = {0};
    int32_t rc;
    if (out == NULL) {
        return BIPED_ERR_ARGUMENT;
    }
    if (st == NULL) {
        rc = BIPED_ERR_ARGUMENT;
    } else if (st->fault != BIPED_OK) {
        rc = st->fault;              /* latched: state frozen */
    } else if (in == NULL || !st->planned || !input_ok(st, in)) {
        rc = BIPED_ERR_ARGUMENT;     /* not latched, state unchanged */
    } else {
        rc = cycle(st, in, out);     /* BIPED_OK, or BIPED_ERR_DIVERGED (latched, not committed) */
    }
    if (rc != BIPED_OK) {
        *out = zero;                 /* every output 0 on error */
        out->status = rc;
    }
    return rc;
}

/* One cycle (see the order at the top of this file); writes *out, commits the
 * new state only if it is inside its bounds and every result is finite. */
static int32_t cycle(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out)
{
    const biped_comp_config_t *c;
    const biped_gait_plan_t *plan;
    biped_comp_output_t *const o = out;
    ipc_real_t A[4], B[2], range[4], lim[4], wheel[2], wheel_next[2];
    ipc_real_t M_pend_stab, M_wheel_stab, M_pend_stab_ltd, M_wheel_stab_ltd, M_pend, F_pend, x_next, v_next;
    ipc_real_t lpf_next, integral_next, F_bias_next, F_dist = IPC_REAL(0.0);
    ipc_real_t e_pend, x_err_int_next;
    int32_t k;
    const int32_t internal = st->mode == BIPED_MODE_FB && st->cfg.fb_model == 1;
    c = &st->cfg;
    plan = st->active ? &st->cyc : &st->curr;
    k = st->k;

    /* 1. discretization (24) */
    biped_zoh((c->g + in->ddz_pend) / c->h, c->dt, st->inv_hm, A, B);

    /* 2. modified pose, (9) and (7) */
    biped_comp_pose(st, in->x_body, in->theta_body, &o->x_body_mdfd, &o->theta_body_mdfd);
    o->x_zmp = in->x_zmp;

    /* 2b. FB with the internal model (cfg.fb_model = 1): the perturbation models' own reaction on the
     * poses k-1, k, k+1 (held moments, biped_comp_pose_next), central differences, subtracted from the
     * full model's; the integral follows what is left (the error of the input gait and of the models) */
    integral_next = st->integral;
    o->M_pert = IPC_REAL(0.0);
    o->F_pert = IPC_REAL(0.0);
    if (internal) {
        ipc_real_t x_held, theta_held, ddx, ddth;
        const ipc_real_t inv_dt2 = IPC_REAL(1.0) / (c->dt * c->dt);
        held_next(st, in->ddz_pend, &x_held, &theta_held);
        ddx = (x_held - IPC_REAL(2.0) * st->x_pend + st->x_pend_prev) * inv_dt2;
        ddth = (theta_held - IPC_REAL(2.0) * st->theta_wheel + st->theta_wheel_prev) * inv_dt2;
        o->F_pert = c->m_pend * ddx;
        o->M_pert = c->m_pend * c->h * ddx - c->m_pend * (c->g + in->ddz_pend) * st->x_pend + c->I_wheel * ddth;
        F_dist = in->F_full - o->F_pert;
        integral_next = st->integral + c->K_M * c->dt * ((in->M_full - o->M_pert) - st->integral);
    }

    /* 3. target position, Fig. 18 */
    biped_target_lpf(st->lpf, st->mode == BIPED_MODE_FF ? in->M_full : (internal ? integral_next : st->integral),
                     st->lpf_a, &lpf_next);
    o->x_target = lpf_next / (c->m_pend * c->g);

    /* 4. stabilization moments, App. B (43)-(44) and Sec. 4.3 */
    o->K_x = plan->K_x[k];
    o->K_v = plan->K_v[k];
    o->alpha_still = plan->alpha_still[k];
    wheel[0] = st->theta_wheel;
    wheel[1] = st->omega_wheel;
    e_pend = st->x_pend - o->x_target;
    if (c->K_int > IPC_REAL(0.0)) {
        /* cfg.K_int > 0: PI on the pendulum's offset from its target (docs/biped_running.md) */
        e_pend += c->K_int * st->x_err_int;
    }
    if (c->stab_lqr) {
        /* cfg.stab_lqr = 1: one LQR state feedback for both (docs/biped_running.md) */
        const ipc_real_t *K = c->K_lqr;
        M_pend_stab = -(K[0] * e_pend + K[1] * st->v_pend + K[2] * st->theta_wheel + K[3] * st->omega_wheel);
        M_wheel_stab = -(K[4] * e_pend + K[5] * st->v_pend + K[6] * st->theta_wheel + K[7] * st->omega_wheel);
    } else {
        M_pend_stab = -o->K_x * e_pend - o->K_v * st->v_pend;
        biped_wheel_stab(wheel, c->kp_wheel, c->kd_wheel, &M_wheel_stab);
    }

    /* 5. limiter-distributor, Fig. 8, (14), (19), Sec. 4.4.  input_ok() has
     * checked the ranges: biped_limiter_2d cannot (it takes NaN for "none"). */
    if (in->F_z > IPC_REAL(0.0)) {
        range[0] = in->F_min;
        range[1] = in->F_max;
        range[2] = in->M_min;
        range[3] = in->M_max;
    } else {
        range[0] = range[1] = range[2] = range[3] = IPC_REAL(0.0);
    }
    if (internal) {
        /* this cycle's non-feedthrough part: F_dist + F_pend with M_pend = -I */
        biped_pend_force(st->x_pend, in->ddz_pend, -integral_next, c->m_pend, c->h, c->g, &F_pend);
        o->F_bias_pred = F_dist + F_pend;
    } else if (c->F_bias_current && st->mode == BIPED_MODE_FF) {
        /* this cycle's non-feedthrough part of (12): F_full + F_pend with M_pend = -M_full */
        biped_pend_force(st->x_pend, in->ddz_pend, -in->M_full, c->m_pend, c->h, c->g, &F_pend);
        o->F_bias_pred = in->F_full + F_pend;
    } else {
        o->F_bias_pred = st->F_bias_prev;   /* z^-1 F_bias, (14) */
    }
    o->F_total_unltd = M_pend_stab / c->h + o->F_bias_pred;
    o->M_total_unltd = M_pend_stab + M_wheel_stab;
    biped_limiter_2d(o->F_total_unltd, o->M_total_unltd, range, c->h, lim);
    o->F_total_ltd = lim[0];
    o->M_total_ltd = lim[1];
    o->limited = (lim[2] != IPC_REAL(0.0) || lim[3] != IPC_REAL(0.0)) ? 1 : 0;
    x_err_int_next = st->x_err_int;
    if (c->K_int > IPC_REAL(0.0) && !o->limited) {
        /* conditional integration (anti-windup): only while the limiter passes the stabilization moments */
        x_err_int_next += c->dt * (st->x_pend - o->x_target);
    }
    M_pend_stab_ltd = M_pend_stab + lim[2];
    M_wheel_stab_ltd = M_wheel_stab + lim[3];
    o->M_mdfd = lim[1];

    /* 6. moments on the models, (8)/(16) and (17); FB: (20) */
    if (st->mode == BIPED_MODE_FF) {
        M_pend = -in->M_full + M_pend_stab_ltd;
        o->M_err = IPC_REAL(0.0);
    } else {
        o->M_err = in->M_full - o->M_mdfd;
        if (!internal) {
            integral_next += c->K_M * c->dt * o->M_err;
        }
        M_pend = -integral_next + M_pend_stab_ltd;
    }

    /* 7. forces, (5), (12)-(13) */
    biped_pend_force(st->x_pend, in->ddz_pend, M_pend, c->m_pend, c->h, c->g, &F_pend);
    if (internal) {
        o->F_mdfd = F_dist + F_pend;
    } else {
        o->F_mdfd = in->F_full + F_pend;
        if (st->mode == BIPED_MODE_FB) {
            o->F_mdfd -= st->F_pend_prev;
        }
    }
    F_bias_next = o->F_mdfd - M_pend_stab_ltd / c->h;

    o->M_pend = M_pend;
    o->M_wheel = M_wheel_stab_ltd;
    o->F_pend = F_pend;
    o->M_pend_stab = M_pend_stab;
    o->M_wheel_stab = M_wheel_stab;
    o->M_pend_stab_ltd = M_pend_stab_ltd;
    o->M_wheel_stab_ltd = M_wheel_stab_ltd;
    o->x_pend = st->x_pend;
    o->v_pend = st->v_pend;
    o->theta_wheel = st->theta_wheel;
    o->omega_wheel = st->omega_wheel;
    o->q_E = plan->r[k][0] * st->x_pend + plan->r[k][1] * st->v_pend;   /* (37) */

    /* 8. state update, (24) and (6) */
    x_next = A[0] * st->x_pend + A[1] * st->v_pend + B[0] * M_pend;
    v_next = A[2] * st->x_pend + A[3] * st->v_pend + B[1] * M_pend;
    biped_wheel_step(wheel, M_wheel_stab_ltd, c->I_wheel, c->dt, wheel_next);
    o->q_E_next = plan->r[k + 1][0] * x_next + plan->r[k + 1][1] * v_next;   /* (38) */

    /* 9. the request could not be met (BIPED_ERR_DIVERGED, see biped_comp.h):
     * the next state would leave its bounds, or a result is not finite.
     * Nothing is committed; the fault stays latched until biped_comp_init. */
    {
        /* the bound tests also fail for NaN and inf; every other result of the cycle */
        const ipc_real_t nf = BIPED_NONFINITE(lpf_next) + BIPED_NONFINITE(integral_next)
            + BIPED_NONFINITE(F_bias_next) + BIPED_NONFINITE(F_pend) + BIPED_NONFINITE(o->x_body_mdfd)
            + BIPED_NONFINITE(o->theta_body_mdfd) + BIPED_NONFINITE(o->F_mdfd) + BIPED_NONFINITE(o->M_mdfd)
            + BIPED_NONFINITE(o->M_pend_stab) + BIPED_NONFINITE(o->M_wheel_stab) + BIPED_NONFINITE(o->F_total_unltd)
            + BIPED_NONFINITE(o->M_total_unltd) + BIPED_NONFINITE(o->F_total_ltd) + BIPED_NONFINITE(o->M_total_ltd)
            + BIPED_NONFINITE(o->F_bias_pred) + BIPED_NONFINITE(o->x_target) + BIPED_NONFINITE(o->q_E)
            + BIPED_NONFINITE(o->q_E_next) + BIPED_NONFINITE(o->M_err) + BIPED_NONFINITE(o->M_pend)
            + BIPED_NONFINITE(o->M_wheel) + BIPED_NONFINITE(o->M_pend_stab_ltd) + BIPED_NONFINITE(o->M_wheel_stab_ltd)
            + BIPED_NONFINITE(o->M_pert) + BIPED_NONFINITE(o->F_pert) + BIPED_NONFINITE(x_err_int_next);
        if (!(nf == IPC_REAL(0.0)) || !(IPC_FABS(x_next) <= st->x_pend_max) || !(IPC_FABS(v_next) <= st->v_pend_max)
            || !(IPC_FABS(wheel_next[0]) <= st->theta_wheel_max) || !(IPC_FABS(wheel_next[1]) <= st->omega_wheel_max)) {
            st->fault = BIPED_ERR_DIVERGED;
            return BIPED_ERR_DIVERGED;
        }
    }

    /* commit */
    st->x_pend_prev = st->x_pend;
    st->theta_wheel_prev = st->theta_wheel;
    st->M_pend_prev = M_pend;
    st->M_wheel_prev = M_wheel_stab_ltd;
    st->x_pend = x_next;
    st->v_pend = v_next;
    st->theta_wheel = wheel_next[0];
    st->omega_wheel = wheel_next[1];
    st->lpf = lpf_next;
    st->integral = integral_next;
    st->x_err_int = x_err_int_next;
    st->F_bias_prev = F_bias_next;
    st->F_pend_prev = F_pend;
    st->k = k + 1;
    if (st->k >= plan->n) {
        st->k = 0;
        st->active = 1;
    }
    st->steps += 1u;   /* wraps after 2^32 cycles; nothing depends on it */
    o->status = BIPED_OK;
    return BIPED_OK;
}

void biped_comp_sizes(size_t sizes[4])
{
    if (sizes == NULL) {
        return;
    }
    sizes[3] = sizeof(biped_comp_config_t);
    sizes[0] = sizeof(biped_comp_t);
    sizes[1] = sizeof(biped_comp_input_t);
    sizes[2] = sizeof(biped_comp_output_t);
}
