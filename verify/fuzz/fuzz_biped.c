/*
 * BIPED contracts: the generated kernels (biped_kernels.h, the "Domain" and
 * "Outside" notes of each) and the compensation loop (biped_comp.h), plus the
 * long run of the loop under random gaits and inputs.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "biped_comp.h"
#include "biped_scenario.h"
#include "fuzz.h"

#if IPC_REAL_IS_FLOAT
#define FZ_MODERATE IPC_REAL(1e6)
#define FZ_TOL IPC_REAL(2e-5)
#define FZ_MIN_NORMAL IPC_REAL(1.17549435e-38)
#else
#define FZ_MODERATE IPC_REAL(1e12)
#define FZ_TOL IPC_REAL(1e-11)
#define FZ_MIN_NORMAL IPC_REAL(2.2250738585072014e-308)
#endif

static int moderate(ipc_real_t x)
{
    return isfinite(x) && IPC_FABS(x) <= FZ_MODERATE;
}

static int moderate_all(const ipc_real_t *v, int n)
{
    for (int i = 0; i < n; ++i) {
        if (!moderate(v[i])) {
            return 0;
        }
    }
    return 1;
}

/* ---------------------------------------------------------------- kernels */

/* The entries C, S, Bx of a form (biped_zoh_<form>_entries, what biped_zoh assembles) are its A[0] = A[3],
 * A[1] and B[0] / inv_hm, and w2 S, S inv_hm its A[2], B[1], to rounding (products in another order; a
 * subnormal result, e.g. B[0] ~ dt^2 for dt ~ 1e-160, has an absolute ulp of its own). */
static int zoh_entries_match(const ipc_real_t A[4], const ipc_real_t B[2], ipc_real_t w2, ipc_real_t inv_hm,
                             ipc_real_t C, ipc_real_t S, ipc_real_t Bx)
{
    const ipc_real_t got[6] = {C, S, w2 * S, C, Bx * inv_hm, S * inv_hm};
    const ipc_real_t ref[6] = {A[0], A[1], A[2], A[3], B[0], B[1]};
    for (int i = 0; i < 6; ++i) {
        if (!isfinite(got[i]) || IPC_FABS(got[i] - ref[i]) > FZ_TOL * IPC_FABS(ref[i]) + IPC_REAL(4.0) * FZ_MIN_NORMAL * FZ_TOL) {
            return 0;
        }
    }
    return 1;
}

static void fuzz_zoh(fz_t *f)
{
    const ipc_real_t dt_edges[] = {BIPED_DT, IPC_REAL(0.1), IPC_REAL(0.0)};
    const ipc_real_t dt = fz_real(f, IPC_REAL(1e-4), IPC_REAL(0.1), dt_edges, 3);
    /* w2 around the branch switches |w2 dt^2| = BIPED_Z_SERIES and 0, and the loop's |z| <= 100 */
    const ipc_real_t zs = BIPED_Z_SERIES / (dt * dt);
    const ipc_real_t w2_edges[] = {IPC_REAL(0.0), zs, -zs, BIPED_COMP_Z_MAX / (dt * dt), -BIPED_COMP_Z_MAX / (dt * dt),
                                   BIPED_G / BIPED_H};
    const ipc_real_t w2 = fz_real(f, IPC_REAL(-200.0), IPC_REAL(400.0), w2_edges, 6);
    const ipc_real_t inv_hm = fz_real(f, IPC_REAL(1e-3), IPC_REAL(1.0), NULL, 0);
    ipc_real_t A[4], B[2];
    FZ_CALL(f, biped_zoh);
    biped_zoh(w2, dt, inv_hm, A, B);
    if (isfinite(w2) && isfinite(dt) && dt > IPC_REAL(0.0) && dt <= IPC_REAL(0.1) && moderate(inv_hm)
        && inv_hm > IPC_REAL(0.0) && IPC_FABS(w2 * dt * dt) <= BIPED_COMP_Z_MAX) {
        FZ_CHECK(f, fz_all_finite(A, 4) && fz_all_finite(B, 2), "biped_zoh: finite inside its domain");
        if (IPC_FABS(w2 * dt * dt) <= IPC_REAL(1.0)) {
            const ipc_real_t det = A[0] * A[3] - A[1] * A[2];
            FZ_CHECK(f, IPC_FABS(det - IPC_REAL(1.0)) <= IPC_REAL(100.0) * FZ_TOL, "biped_zoh: det A = 1 (24)");
        }
        if (w2 == IPC_REAL(0.0)) {
            FZ_CHECK(f, A[0] == IPC_REAL(1.0) && A[1] == dt && A[2] == IPC_REAL(0.0) && A[3] == IPC_REAL(1.0),
                     "biped_zoh: flight (w2 = 0) gives exactly [[1, dt], [0, 1]]");
        }
    }
    /* the three forms, each in its own domain, and their entries */
    if (isfinite(w2) && isfinite(dt) && dt > IPC_REAL(0.0) && dt <= IPC_REAL(0.1) && moderate(inv_hm)) {
        ipc_real_t C, S, Bx;
        const ipc_real_t z = w2 * dt * dt;
        if (IPC_FABS(z) <= BIPED_Z_SERIES) {
            FZ_CALL(f, biped_zoh_series);
            biped_zoh_series(w2, dt, inv_hm, A, B);
            FZ_CHECK(f, fz_all_finite(A, 4) && fz_all_finite(B, 2), "biped_zoh_series: finite for |z| <= 1");
            FZ_CALL(f, biped_zoh_series_entries);
            biped_zoh_series_entries(w2, dt, &C, &S, &Bx);
            FZ_CHECK(f, zoh_entries_match(A, B, w2, inv_hm, C, S, Bx), "biped_zoh_series_entries: its form's entries");
        } else if (z > IPC_REAL(0.0) && z <= BIPED_COMP_Z_MAX) {
            FZ_CALL(f, biped_zoh_hyperbolic);
            biped_zoh_hyperbolic(w2, dt, inv_hm, A, B);
            FZ_CHECK(f, fz_all_finite(A, 4) && fz_all_finite(B, 2), "biped_zoh_hyperbolic: finite for 0 < z <= 100");
            FZ_CALL(f, biped_zoh_hyperbolic_entries);
            biped_zoh_hyperbolic_entries(w2, dt, &C, &S, &Bx);
            FZ_CHECK(f, zoh_entries_match(A, B, w2, inv_hm, C, S, Bx), "biped_zoh_hyperbolic_entries: its form's entries");
        } else if (z < IPC_REAL(0.0)) {
            FZ_CALL(f, biped_zoh_trigonometric);
            biped_zoh_trigonometric(w2, dt, inv_hm, A, B);
            FZ_CALL(f, biped_zoh_trigonometric_entries);
            biped_zoh_trigonometric_entries(w2, dt, &C, &S, &Bx);
            if (-z <= BIPED_COMP_Z_MAX) {
                FZ_CHECK(f, fz_all_finite(A, 4) && fz_all_finite(B, 2), "biped_zoh_trigonometric: finite for z < 0");
                FZ_CHECK(f, zoh_entries_match(A, B, w2, inv_hm, C, S, Bx),
                         "biped_zoh_trigonometric_entries: its form's entries");
            }
        }
    }
}

static void fuzz_small_kernels(fz_t *f)
{
    const ipc_real_t x = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
    const ipc_real_t ddz = fz_real(f, -BIPED_G, IPC_REAL(30.0), NULL, 0);
    const ipc_real_t M = fz_real(f, IPC_REAL(-300.0), IPC_REAL(300.0), NULL, 0);
    const ipc_real_t m = fz_real(f, IPC_REAL(1.0), IPC_REAL(100.0), NULL, 0);
    const ipc_real_t h = fz_real(f, IPC_REAL(0.1), IPC_REAL(2.0), NULL, 0);
    const ipc_real_t g = fz_real(f, IPC_REAL(1.0), IPC_REAL(20.0), NULL, 0);
    const ipc_real_t wheel[2] = {fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0),
                                 fz_real(f, IPC_REAL(-10.0), IPC_REAL(10.0), NULL, 0)};
    const ipc_real_t I = fz_real(f, IPC_REAL(0.1), IPC_REAL(10.0), NULL, 0);
    const ipc_real_t dt = fz_real(f, IPC_REAL(1e-4), IPC_REAL(0.1), NULL, 0);
    const ipc_real_t in6[] = {x, ddz, M, m, h, g};
    ipc_real_t ddx, F, wn[2], Ms, xw;
    const int pos = m > IPC_REAL(0.0) && h > IPC_REAL(0.0) && m >= IPC_REAL(1e-3) && h >= IPC_REAL(1e-3);

    FZ_CALL(f, biped_pend_accel);
    biped_pend_accel(x, ddz, M, m, h, g, &ddx);
    FZ_CALL(f, biped_pend_force);
    biped_pend_force(x, ddz, M, m, h, g, &F);
    if (moderate_all(in6, 6) && pos) {
        FZ_CHECK(f, isfinite(ddx) && isfinite(F), "biped_pend_accel/force: finite inside their domain");
        FZ_CHECK(f, IPC_FABS(F - m * ddx) <= IPC_REAL(10.0) * FZ_TOL * (IPC_REAL(1.0) + IPC_FABS(F)),
                 "biped_pend_force = m_pend x_pend'' (4)");
    }
    FZ_CALL(f, biped_wheel_step);
    biped_wheel_step(wheel, M, I, dt, wn);
    if (moderate_all(wheel, 2) && moderate(M) && I >= IPC_REAL(1e-3) && moderate(I) && dt > IPC_REAL(0.0)
        && dt <= IPC_REAL(0.1)) {
        FZ_CHECK(f, fz_all_finite(wn, 2), "biped_wheel_step: finite inside its domain");
        if (M == IPC_REAL(0.0) && wheel[1] == IPC_REAL(0.0)) {
            FZ_CHECK(f, wn[0] == wheel[0] && wn[1] == IPC_REAL(0.0), "biped_wheel_step: at rest without moment");
        }
    }
    FZ_CALL(f, biped_wheel_stab);
    biped_wheel_stab(wheel, g, h, &Ms);
    if (moderate_all(wheel, 2) && moderate(g) && moderate(h)) {
        FZ_CHECK(f, isfinite(Ms), "biped_wheel_stab: finite for finite inputs");
        FZ_CHECK(f, !(wheel[0] == IPC_REAL(0.0) && wheel[1] == IPC_REAL(0.0)) || Ms == IPC_REAL(0.0),
                 "biped_wheel_stab: 0 at theta = theta' = 0");
    }
    FZ_CALL(f, biped_wheel_shift);
    biped_wheel_shift(wheel[0], x, &xw);
    if (moderate(wheel[0]) && moderate(x)) {
        FZ_CHECK(f, isfinite(xw), "biped_wheel_shift: finite for finite inputs");
    }
    {
        ipc_real_t P[4], Am[4], PA[4], r[2], rn[2], B[2], lam[2], gam[2], disc, a, Kx, Kv, y;
        for (int i = 0; i < 4; ++i) {
            P[i] = fz_real(f, IPC_REAL(-3.0), IPC_REAL(3.0), NULL, 0);
            Am[i] = fz_real(f, IPC_REAL(-3.0), IPC_REAL(3.0), NULL, 0);
        }
        rn[0] = fz_real(f, IPC_REAL(-3.0), IPC_REAL(3.0), NULL, 0);
        rn[1] = fz_real(f, IPC_REAL(-3.0), IPC_REAL(3.0), NULL, 0);
        FZ_CALL(f, biped_matmul2);
        biped_matmul2(P, Am, PA);
        FZ_CALL(f, biped_row_step);
        biped_row_step(rn, Am, r);
        if (moderate_all(P, 4) && moderate_all(Am, 4)) {
            FZ_CHECK(f, fz_all_finite(PA, 4), "biped_matmul2: finite for moderate finite inputs");
        }
        if (moderate_all(rn, 2) && moderate_all(Am, 4)) {
            FZ_CHECK(f, fz_all_finite(r, 2), "biped_row_step: finite for moderate finite inputs");
        }
        FZ_CALL(f, biped_cyc_eigen);
        biped_cyc_eigen(P, lam, gam, &disc);
        if (moderate_all(P, 4)) {
            FZ_CHECK(f, isfinite(disc), "biped_cyc_eigen: disc finite for moderate finite phi");
            if (disc > IPC_REAL(0.0)) {
                FZ_CHECK(f, fz_all_finite(lam, 2) && lam[0] <= lam[1],
                         "biped_cyc_eigen: real ordered eigenvalues when disc > 0");
            }
        }
        B[0] = fz_real(f, IPC_REAL(-1e-3), IPC_REAL(1e-3), NULL, 0);
        B[1] = fz_real(f, IPC_REAL(-0.2), IPC_REAL(0.2), NULL, 0);
        FZ_CALL(f, biped_gains);
        biped_gains(r, rn, B, BIPED_DECAY, &a, &Kx, &Kv);
        if (moderate_all(r, 2) && moderate_all(rn, 2) && moderate_all(B, 2)) {
            const ipc_real_t rb = rn[0] * B[0] + rn[1] * B[1];
            const ipc_real_t r0 = r[0];
            if (IPC_FABS(rb) >= IPC_REAL(1e-6) && IPC_FABS(r0) >= IPC_REAL(1e-6)) {
                FZ_CHECK(f, isfinite(a) && isfinite(Kx) && isfinite(Kv),
                         "biped_gains: finite when r(k+1) B and r(k)(1 0)^T are not 0");
            }
        }
        y = fz_real(f, IPC_REAL(-100.0), IPC_REAL(100.0), NULL, 0);
        a = fz_real(f, IPC_REAL(0.0), IPC_REAL(1.0), NULL, 0);
        FZ_CALL(f, biped_target_lpf);
        biped_target_lpf(y, M, a, &Kx);
        if (moderate(y) && moderate(M) && a >= IPC_REAL(0.0) && a <= IPC_REAL(1.0)) {
            const ipc_real_t lo = y < M ? y : M, hi = y < M ? M : y;
            const ipc_real_t tol = FZ_TOL * (IPC_REAL(1.0) + hi - lo);
            FZ_CHECK(f, Kx >= lo - tol && Kx <= hi + tol, "biped_target_lpf: between y and u for a in [0, 1]");
        }
    }
}

static int range_valid(ipc_real_t lo, ipc_real_t hi)
{
    return lo <= hi && lo < (ipc_real_t)HUGE_VAL && hi > -(ipc_real_t)HUGE_VAL;
}

static void fuzz_limiter(fz_t *f)
{
    const ipc_real_t inf = (ipc_real_t)HUGE_VAL;
    const ipc_real_t edges[] = {IPC_REAL(0.0), inf, -inf, IPC_REAL(50.0), IPC_REAL(60.0), IPC_REAL(-150.0),
                                IPC_REAL(150.0)};
    ipc_real_t range[4], out[4];
    const ipc_real_t Fu = fz_real(f, IPC_REAL(-300.0), IPC_REAL(300.0), edges, 7);
    const ipc_real_t Mu = fz_real(f, IPC_REAL(-200.0), IPC_REAL(200.0), edges, 7);
    const ipc_real_t h = fz_real(f, IPC_REAL(0.3), IPC_REAL(1.5), NULL, 0);
    for (int i = 0; i < 2; ++i) {
        const ipc_real_t lo = fz_real(f, IPC_REAL(-200.0), IPC_REAL(100.0), edges, 7);
        const ipc_real_t w = fz_real(f, IPC_REAL(0.0), IPC_REAL(300.0), edges, 7);
        range[2 * i] = lo;
        range[2 * i + 1] = fz_int(f, 0, 5) == 0 ? fz_real(f, IPC_REAL(-200.0), IPC_REAL(200.0), edges, 7) : lo + w;
    }
    FZ_CALL(f, biped_limiter_2d);
    biped_limiter_2d(Fu, Mu, range, h, out);
    if (moderate(Fu) && moderate(Mu) && moderate(h) && h >= IPC_REAL(1e-3) && range_valid(range[0], range[1])
        && range_valid(range[2], range[3]) && (isinf(range[0]) || moderate(range[0]))
        && (isinf(range[1]) || moderate(range[1])) && (isinf(range[2]) || moderate(range[2]))
        && (isinf(range[3]) || moderate(range[3]))) {
        FZ_CHECK(f, fz_all_finite(out, 4), "biped_limiter_2d: finite inside its domain");
        FZ_CHECK(f, out[0] >= range[0] && out[0] <= range[1] && out[1] >= range[2] && out[1] <= range[3],
                 "biped_limiter_2d: output inside the rectangle");
        if (Fu >= range[0] && Fu <= range[1] && Mu >= range[2] && Mu <= range[3]) {
            FZ_CHECK(f, out[0] == Fu && out[1] == Mu && out[2] == IPC_REAL(0.0) && out[3] == IPC_REAL(0.0),
                     "biped_limiter_2d: an inside point passes unchanged");
        }
        if (range[0] == IPC_REAL(0.0) && range[1] == IPC_REAL(0.0) && range[2] == IPC_REAL(0.0)
            && range[3] == IPC_REAL(0.0)) {
            FZ_CHECK(f, out[0] == IPC_REAL(0.0) && out[1] == IPC_REAL(0.0), "biped_limiter_2d: flight gives (0, 0)");
        }
    }
}

static void fuzz_ranges(fz_t *f)
{
    const ipc_real_t edges[] = {IPC_REAL(0.0), BIPED_SCN_SUP_MIN, BIPED_SCN_SUP_MAX};
    const ipc_real_t Fz = fz_real(f, IPC_REAL(-100.0), IPC_REAL(1500.0), edges, 1);
    const ipc_real_t xz = fz_real(f, IPC_REAL(-0.1), IPC_REAL(0.2), edges, 3);
    const ipc_real_t smin = fz_real(f, IPC_REAL(-0.1), IPC_REAL(0.0), edges, 3);
    const ipc_real_t smax = fz_real(f, IPC_REAL(0.0), IPC_REAL(0.2), edges, 3);
    const ipc_real_t wmu = fz_real(f, IPC_REAL(0.0), IPC_REAL(1.0), NULL, 0);
    const ipc_real_t marg = fz_real(f, IPC_REAL(0.0), IPC_REAL(0.05), NULL, 0);
    ipc_real_t r[4];
    FZ_CALL(f, biped_allowed_ranges);
    biped_allowed_ranges(Fz, xz, smin, smax, wmu, marg, r);
    if (moderate(Fz) && moderate(xz) && moderate(smin) && moderate(smax) && moderate(wmu) && moderate(marg)
        && smin <= smax && wmu >= IPC_REAL(0.0) && marg >= IPC_REAL(0.0)) {
        FZ_CHECK(f, fz_all_finite(r, 4), "biped_allowed_ranges: finite inside its domain");
        if (Fz <= IPC_REAL(0.0)) {
            FZ_CHECK(f, r[0] == IPC_REAL(0.0) && r[1] == IPC_REAL(0.0) && r[2] == IPC_REAL(0.0) && r[3] == IPC_REAL(0.0),
                     "biped_allowed_ranges: F_z <= 0 gives exactly [0, 0] x [0, 0]");
        } else {
            FZ_CHECK(f, r[0] <= IPC_REAL(0.0) && IPC_REAL(0.0) <= r[1] && r[2] <= r[3],
                     "biped_allowed_ranges: min <= max, force range contains 0");
        }
    }
}

void fz_biped_kernels(fz_t *f)
{
    fuzz_zoh(f);
    fuzz_small_kernels(f);
    fuzz_limiter(f);
    fuzz_ranges(f);
}

/* ---------------------------------------------------------------- the loop */

/* The scenario's running step (params/biped.toml [scenario]): stance half sine, flight -g. */
static int32_t scenario_gait(ipc_real_t *ddz)
{
    const int32_t n_st = (int32_t)(BIPED_SCN_T_STANCE / BIPED_DT + IPC_REAL(0.5));
    const int32_t n = n_st + (int32_t)(BIPED_SCN_T_FLIGHT / BIPED_DT + IPC_REAL(0.5));
    const double T = (double)n * (double)BIPED_DT;
    for (int32_t i = 0; i < n; ++i) {
        const double t = ((double)i + 0.5) * (double)BIPED_DT;
        ddz[i] = i < n_st ? (ipc_real_t)((double)BIPED_G * (T / (double)BIPED_SCN_T_STANCE) * 1.5707963267948966
                                         * sin(3.141592653589793 * t / (double)BIPED_SCN_T_STANCE) - (double)BIPED_G)
                          : -BIPED_G;
    }
    return n;
}

/* A random running gait like verify/tests/test_biped_loop.py random_run:
 * stance n_st in [30, 69], flight n_fl in [0, fl_max] samples. */
static int32_t random_gait_fl(fz_t *f, ipc_real_t *ddz, int32_t fl_max)
{
    const int32_t n_st = (int32_t)fz_int(f, 30, 69), n_fl = (int32_t)fz_int(f, 0, fl_max);
    const double T = (double)(n_st + n_fl) * (double)BIPED_DT;
    const double amp = 0.7 + 0.6 * fz_unit(f);
    for (int32_t i = 0; i < n_st + n_fl; ++i) {
        ddz[i] = i < n_st ? (ipc_real_t)((double)BIPED_G * amp * (T / ((double)n_st * (double)BIPED_DT)) * 1.5707963267948966
                                         * sin(3.141592653589793 * ((double)i + 0.5) / (double)n_st) - (double)BIPED_G)
                          : -BIPED_G;
    }
    return n_st + n_fl;
}

static int32_t random_gait(fz_t *f, ipc_real_t *ddz)
{
    return random_gait_fl(f, ddz, 29);
}

static int config_valid(int32_t mode, const biped_comp_config_t *c)
{
    const ipc_real_t pos[] = {c->m_pend, c->h, c->g, c->I_wheel, c->dt, c->T_conv, c->T_target, c->x_pend_max,
                              c->theta_wheel_max};
    const ipc_real_t nonneg[] = {c->kp_wheel, c->kd_wheel, c->K_M};
    if (mode != BIPED_MODE_FF && mode != BIPED_MODE_FB) {
        return 0;
    }
    for (int i = 0; i < 9; ++i) {
        if (!isfinite(pos[i]) || !(pos[i] > IPC_REAL(0.0))) {
            return 0;
        }
    }
    for (int i = 0; i < 3; ++i) {
        if (!isfinite(nonneg[i]) || !(nonneg[i] >= IPC_REAL(0.0))) {
            return 0;
        }
    }
    if (!isfinite(c->C_wheel) || (c->F_bias_current != 0 && c->F_bias_current != 1)
        || (c->fb_model != 0 && c->fb_model != 1) || (c->stab_lqr != 0 && c->stab_lqr != 1)) {
        return 0;
    }
    for (int i = 0; i < 8; ++i) {
        if (!isfinite(c->K_lqr[i])) {
            return 0;
        }
    }
    if (!isfinite(c->K_int) || !(c->K_int >= IPC_REAL(0.0))) {
        return 0;
    }
    {
        const ipc_real_t inv_hm = IPC_REAL(1.0) / (c->h * c->m_pend);
        return isfinite(inv_hm) && inv_hm > IPC_REAL(0.0) && inv_hm <= BIPED_COMP_INV_HM_MAX
               && isfinite(c->x_pend_max / c->dt)
               && isfinite(c->theta_wheel_max / c->dt) && isfinite(c->g / c->h);
    }
}

static int ddz_valid(const biped_comp_config_t *c, ipc_real_t ddz)
{
    return isfinite(ddz) && IPC_FABS((c->g + ddz) / c->h * c->dt * c->dt) <= BIPED_COMP_Z_MAX;
}

static int input_valid(const biped_comp_config_t *c, const biped_comp_input_t *in)
{
    const ipc_real_t v[] = {in->x_zmp, in->F_z, in->ddz_pend, in->x_body, in->theta_body, in->M_full, in->F_full};
    return fz_all_finite(v, 7) && ddz_valid(c, in->ddz_pend) && range_valid(in->F_min, in->F_max)
           && range_valid(in->M_min, in->M_max);
}

static const ipc_real_t *out_reals(const biped_comp_output_t *o, int *n)
{
    *n = (int)((offsetof(biped_comp_output_t, F_pert) - offsetof(biped_comp_output_t, x_body_mdfd)) / sizeof(ipc_real_t)) + 1;
    return &o->x_body_mdfd;
}

static void check_step_output(fz_t *f, const biped_comp_t *st, const biped_comp_output_t *o, int rc)
{
    int n;
    const ipc_real_t *v = out_reals(o, &n);
    FZ_CHECK(f, o->status == rc, "biped_comp_step: returns out->status");
    if (rc == BIPED_OK) {
        FZ_CHECK(f, fz_all_finite(v, n), "biped_comp_step: BIPED_OK has every output finite");
        FZ_CHECK(f, IPC_FABS(st->x_pend) <= st->cfg.x_pend_max && IPC_FABS(st->v_pend) <= st->cfg.x_pend_max / st->cfg.dt
                        && IPC_FABS(st->theta_wheel) <= st->cfg.theta_wheel_max
                        && IPC_FABS(st->omega_wheel) <= st->cfg.theta_wheel_max / st->cfg.dt,
                 "biped_comp_step: BIPED_OK leaves the state inside its bounds");
    } else {
        int zero = o->limited == 0;
        for (int i = 0; i < n; ++i) {
            zero = zero && v[i] == IPC_REAL(0.0);
        }
        FZ_CHECK(f, zero, "biped_comp_step: on error every output is 0");
    }
}

static void random_config(fz_t *f, biped_comp_config_t *c, int32_t *mode)
{
    biped_comp_default_config(c);
    *mode = fz_int(f, 0, 15) == 0 ? (int32_t)fz_int(f, -3, 5) : (int32_t)fz_int(f, 0, 1);
    if (fz_int(f, 0, 3) == 0) {
        ipc_real_t *p = &c->m_pend;
        const int n = (int)((offsetof(biped_comp_config_t, theta_wheel_max) - offsetof(biped_comp_config_t, m_pend))
                            / sizeof(ipc_real_t)) + 1;
        const int i = (int)fz_int(f, 0, n - 1);
        const ipc_real_t d = p[i];
        const ipc_real_t edges[] = {IPC_REAL(0.0), -d, d};
        p[i] = fz_real(f, IPC_REAL(0.5) * d, IPC_REAL(2.0) * d, edges, 3);
    }
    if (fz_int(f, 0, 7) == 0) {
        c->F_bias_current = (int32_t)fz_int(f, -1, 2);
    }
    c->fb_model = fz_int(f, 0, 15) == 0 ? (int32_t)fz_int(f, -1, 2) : (int32_t)fz_int(f, 0, 1);
    c->stab_lqr = fz_int(f, 0, 15) == 0 ? (int32_t)fz_int(f, -1, 2) : (int32_t)fz_int(f, 0, 1);
    if (fz_int(f, 0, 31) == 0) {
        const ipc_real_t edges[] = {IPC_REAL(0.0), (ipc_real_t)HUGE_VAL, (ipc_real_t)NAN};
        c->K_lqr[fz_int(f, 0, 7)] = fz_real(f, IPC_REAL(-1e4), IPC_REAL(1e4), edges, 3);
    }
    if (fz_int(f, 0, 3) == 0) {   /* the FB stage's PI (cfg.K_int): 0 .. 3 1/s, sometimes hostile */
        const ipc_real_t edges[] = {IPC_REAL(0.0), IPC_REAL(-1.0), (ipc_real_t)HUGE_VAL, (ipc_real_t)NAN};
        c->K_int = fz_real(f, IPC_REAL(0.0), IPC_REAL(3.0), edges, 4);
    }
}

static void random_input(fz_t *f, biped_comp_input_t *in, ipc_real_t ddz, int hostile)
{
    const ipc_real_t inf = (ipc_real_t)HUGE_VAL;
    const ipc_real_t edges[] = {IPC_REAL(0.0), inf, -inf};
    if (!hostile) {
        const ipc_real_t F_z = (ipc_real_t)(54.0 * ((double)BIPED_G + (double)ddz));
        ipc_real_t r[4];
        in->x_zmp = (ipc_real_t)(-0.05 + 0.15 * fz_unit(f));
        biped_allowed_ranges(F_z, in->x_zmp, BIPED_SCN_SUP_MIN, BIPED_SCN_SUP_MAX, BIPED_W_MU, BIPED_ZMP_MARGIN, r);
        in->F_z = F_z;
        in->ddz_pend = ddz;
        in->x_body = (ipc_real_t)(0.1 * fz_normal(f));
        in->theta_body = (ipc_real_t)(0.05 * fz_normal(f));
        in->M_full = (ipc_real_t)(5.0 * fz_normal(f));
        in->F_full = (ipc_real_t)(5.0 * fz_normal(f));
        in->F_min = r[0];
        in->F_max = r[1];
        in->M_min = r[2];
        in->M_max = r[3];
        return;
    }
    in->x_zmp = fz_real(f, IPC_REAL(-0.1), IPC_REAL(0.2), NULL, 0);
    in->F_z = fz_real(f, IPC_REAL(-100.0), IPC_REAL(1000.0), edges, 1);
    in->ddz_pend = fz_int(f, 0, 3) == 0 ? fz_real(f, -BIPED_G, IPC_REAL(30.0), NULL, 0) : ddz;
    in->x_body = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
    in->theta_body = fz_real(f, IPC_REAL(-0.3), IPC_REAL(0.3), NULL, 0);
    in->M_full = fz_real(f, IPC_REAL(-50.0), IPC_REAL(50.0), NULL, 0);
    in->F_full = fz_real(f, IPC_REAL(-50.0), IPC_REAL(50.0), NULL, 0);
    in->F_min = fz_real(f, IPC_REAL(-200.0), IPC_REAL(0.0), edges, 3);
    in->F_max = fz_int(f, 0, 7) == 0 ? fz_real(f, IPC_REAL(-200.0), IPC_REAL(200.0), edges, 3)
                                     : in->F_min + fz_real(f, IPC_REAL(0.0), IPC_REAL(300.0), edges, 3);
    in->M_min = fz_real(f, IPC_REAL(-100.0), IPC_REAL(0.0), edges, 3);
    in->M_max = fz_int(f, 0, 7) == 0 ? fz_real(f, IPC_REAL(-100.0), IPC_REAL(100.0), edges, 3)
                                     : in->M_min + fz_real(f, IPC_REAL(0.0), IPC_REAL(150.0), edges, 3);
}

/* Field by field, bit for bit (padding bytes are not part of the state). */
#define FZ_SAME(x, y) (memcmp(&(x), &(y), sizeof(x)) == 0)
static int plan_equal(const biped_gait_plan_t *p, const biped_gait_plan_t *q)
{
    return p->n == q->n && FZ_SAME(p->ddz, q->ddz) && FZ_SAME(p->r, q->r) && FZ_SAME(p->alpha_still, q->alpha_still)
           && FZ_SAME(p->K_x, q->K_x) && FZ_SAME(p->K_v, q->K_v);
}

static int state_equal(const biped_comp_t *s, const biped_comp_t *t)
{
    const biped_comp_config_t *c = &s->cfg, *d = &t->cfg;
    return FZ_SAME(c->m_pend, d->m_pend) && FZ_SAME(c->h, d->h) && FZ_SAME(c->g, d->g) && FZ_SAME(c->I_wheel, d->I_wheel)
           && FZ_SAME(c->C_wheel, d->C_wheel) && FZ_SAME(c->dt, d->dt) && FZ_SAME(c->T_conv, d->T_conv)
           && FZ_SAME(c->T_target, d->T_target) && FZ_SAME(c->kp_wheel, d->kp_wheel) && FZ_SAME(c->kd_wheel, d->kd_wheel)
           && FZ_SAME(c->K_M, d->K_M) && FZ_SAME(c->x_pend_max, d->x_pend_max)
           && FZ_SAME(c->theta_wheel_max, d->theta_wheel_max) && c->F_bias_current == d->F_bias_current
           && c->fb_model == d->fb_model && c->stab_lqr == d->stab_lqr && FZ_SAME(c->K_int, d->K_int)
           && FZ_SAME(s->inv_hm, t->inv_hm) && FZ_SAME(s->decay, t->decay) && FZ_SAME(s->lpf_a, t->lpf_a)
           && s->mode == t->mode && s->planned == t->planned && s->k == t->k && s->active == t->active
           && s->fault == t->fault && plan_equal(&s->curr, &t->curr) && plan_equal(&s->cyc, &t->cyc)
           && FZ_SAME(s->lambda_p, t->lambda_p) && FZ_SAME(s->lambda_q, t->lambda_q) && FZ_SAME(s->gamma_p, t->gamma_p)
           && FZ_SAME(s->gamma_q, t->gamma_q) && FZ_SAME(s->x_pend, t->x_pend) && FZ_SAME(s->v_pend, t->v_pend)
           && FZ_SAME(s->theta_wheel, t->theta_wheel) && FZ_SAME(s->omega_wheel, t->omega_wheel)
           && FZ_SAME(s->lpf, t->lpf) && FZ_SAME(s->integral, t->integral) && FZ_SAME(s->F_bias_prev, t->F_bias_prev)
           && FZ_SAME(s->F_pend_prev, t->F_pend_prev) && FZ_SAME(s->x_pend_prev, t->x_pend_prev)
           && FZ_SAME(s->theta_wheel_prev, t->theta_wheel_prev) && FZ_SAME(s->M_pend_prev, t->M_pend_prev)
           && FZ_SAME(s->M_wheel_prev, t->M_wheel_prev) && FZ_SAME(s->x_err_int, t->x_err_int)
           && FZ_SAME(s->x_pend_max, t->x_pend_max)
           && FZ_SAME(s->v_pend_max, t->v_pend_max) && FZ_SAME(s->theta_wheel_max, t->theta_wheel_max)
           && FZ_SAME(s->omega_wheel_max, t->omega_wheel_max) && s->steps == t->steps;
}

/* Three stages: `a` initialized over garbage, `b` over zeros, `c` over memory
 * never written (malloc: valgrind memcheck sees any read of it before init);
 * every call on all, results compared bit for bit. */
void fz_biped_loop(fz_t *f, int steps)
{
    static biped_comp_t a, b;   /* 25-50 KB each: not on the stack (test code, one thread) */
    biped_comp_t *c = malloc(sizeof *c);
    biped_comp_t before;
    biped_comp_config_t cfg;
    int32_t mode;
    ipc_real_t gait_curr[BIPED_MAX_STEPS + 8] = {0}, gait_cyc[BIPED_MAX_STEPS + 8] = {0};
    int32_t n_curr = 1, n_cyc = 1, rc_a, rc_b;
    int latched_div = 0, init_ok, planned = 0;

    /* NULL arguments: documented as BIPED_ERR_ARGUMENT or "nothing" */
    FZ_CALL(f, biped_comp_init);
    FZ_CHECK(f, biped_comp_init(NULL, 0, &cfg) == BIPED_ERR_ARGUMENT, "biped_comp_init(NULL): BIPED_ERR_ARGUMENT");
    FZ_CALL(f, biped_comp_default_config);
    biped_comp_default_config(NULL);
    FZ_CALL(f, biped_comp_plan);
    FZ_CHECK(f, biped_comp_plan(NULL, gait_curr, 1, gait_cyc, 1) == BIPED_ERR_ARGUMENT,
             "biped_comp_plan(NULL): BIPED_ERR_ARGUMENT");
    FZ_CALL(f, biped_comp_step);
    FZ_CHECK(f, biped_comp_step(NULL, NULL, NULL) == BIPED_ERR_ARGUMENT, "biped_comp_step(NULL): BIPED_ERR_ARGUMENT");
    FZ_CALL(f, biped_comp_sizes);
    {
        size_t sizes[4];
        biped_comp_sizes(sizes);
        biped_comp_sizes(NULL);
        FZ_CHECK(f, sizes[0] == sizeof(biped_comp_t) && sizes[1] == sizeof(biped_comp_input_t)
                        && sizes[2] == sizeof(biped_comp_output_t) && sizes[3] == sizeof(biped_comp_config_t),
                 "biped_comp_sizes: the struct sizes");
    }

    random_config(f, &cfg, &mode);
    fz_garbage(f, &a, sizeof a);
    memset(&b, 0, sizeof b);
    FZ_CALL(f, biped_comp_default_config);
    FZ_CALL(f, biped_comp_init);
    rc_a = biped_comp_init(&a, mode, &cfg);
    FZ_CALL(f, biped_comp_init);
    rc_b = biped_comp_init(&b, mode, &cfg);
    if (c == NULL) {
        fz_fail(f, __FILE__, __LINE__, "malloc", "out of memory");
        return;
    }
    FZ_CALL(f, biped_comp_init);
    FZ_CHECK(f, biped_comp_init(c, mode, &cfg) == rc_b, "biped_comp_init: over unwritten memory the same");
    init_ok = config_valid(mode, &cfg);
    FZ_CHECK(f, rc_a == rc_b, "biped_comp_init: result independent of the memory before");
    FZ_CHECK(f, rc_a == (init_ok ? BIPED_OK : BIPED_ERR_ARGUMENT), "biped_comp_init: BIPED_OK exactly for a valid configuration");
    FZ_CHECK(f, a.fault == (init_ok ? BIPED_OK : BIPED_ERR_ARGUMENT), "biped_comp_init: a bad configuration is latched");

    for (int k = 0; k < steps; ++k) {
        const int64_t what = fz_int(f, 0, 63);
        if (what == 0 || !planned) {
            /* (re)plan: mostly a valid gait, sometimes a hostile one */
            const int hostile = fz_int(f, 0, 3) == 0;
            n_curr = random_gait(f, gait_curr);
            n_cyc = fz_int(f, 0, 1) ? scenario_gait(gait_cyc) : random_gait(f, gait_cyc);
            if (hostile) {
                const ipc_real_t edges[] = {-BIPED_G, IPC_REAL(0.0)};
                gait_curr[fz_int(f, 0, n_curr - 1)] = fz_real(f, IPC_REAL(-20.0), IPC_REAL(40.0), edges, 2);
                gait_cyc[fz_int(f, 0, n_cyc - 1)] = fz_real(f, IPC_REAL(-20.0), IPC_REAL(40.0), edges, 2);
                if (fz_int(f, 0, 3) == 0) {
                    n_curr = (int32_t)fz_int(f, -2, BIPED_MAX_STEPS + 2);
                    if (n_curr > 0) {
                        for (int32_t j = 0; j < n_curr && j < BIPED_MAX_STEPS + 2; ++j) {
                            gait_curr[j] = gait_cyc[j % n_cyc];
                        }
                    }
                }
            }
            before = a;
            FZ_CALL(f, biped_comp_plan);
            rc_a = biped_comp_plan(&a, gait_curr, n_curr, gait_cyc, n_cyc);
            FZ_CALL(f, biped_comp_plan);
            rc_b = biped_comp_plan(&b, gait_curr, n_curr, gait_cyc, n_cyc);
            FZ_CHECK(f, rc_a == rc_b, "biped_comp_plan: the same whatever the memory before init");
            FZ_CALL(f, biped_comp_plan);
            FZ_CHECK(f, biped_comp_plan(c, gait_curr, n_curr, gait_cyc, n_cyc) == rc_b,
                     "biped_comp_plan: the same over unwritten memory");
            if (!init_ok) {
                FZ_CHECK(f, rc_a == BIPED_ERR_ARGUMENT, "biped_comp_plan after a bad init: BIPED_ERR_ARGUMENT");
            } else if (latched_div) {
                FZ_CHECK(f, rc_a == BIPED_ERR_DIVERGED, "biped_comp_plan after a divergence: BIPED_ERR_DIVERGED");
            } else {
                int valid = n_curr >= 1 && n_curr <= BIPED_MAX_STEPS && n_cyc >= 1 && n_cyc <= BIPED_MAX_STEPS;
                for (int32_t j = 0; valid && j < n_curr; ++j) {
                    valid = ddz_valid(&cfg, gait_curr[j]);
                }
                for (int32_t j = 0; valid && j < n_cyc; ++j) {
                    valid = ddz_valid(&cfg, gait_cyc[j]);
                }
                FZ_CHECK(f, valid ? (rc_a == BIPED_OK || rc_a == BIPED_ERR_PLAN) : rc_a == BIPED_ERR_ARGUMENT,
                         "biped_comp_plan: BIPED_ERR_ARGUMENT exactly outside its domain");
                if (rc_a == BIPED_ERR_ARGUMENT || rc_a == BIPED_ERR_DIVERGED) {
                    FZ_CHECK(f, state_equal(&before, &a), "biped_comp_plan: an argument error changes nothing");
                }
                if (rc_a == BIPED_OK) {
                    planned = 1;
                } else if (rc_a == BIPED_ERR_PLAN) {
                    planned = 0;
                }
            }
            if (!planned && (rc_a != BIPED_OK)) {
                /* keep stepping an unplanned stage now and then: BIPED_ERR_ARGUMENT */
                if (fz_int(f, 0, 1)) {
                    continue;
                }
            }
        }
        if (what == 1) {
            /* the cycle counter wraps: nothing depends on it (only on a, so a and b still agree) */
            a.steps = UINT32_MAX - (uint32_t)fz_int(f, 0, 3);
        }
        {
            biped_comp_input_t in;
            biped_comp_output_t oa, ob;
            const ipc_real_t ddz = planned ? gait_curr[k % (n_curr > 0 ? n_curr : 1)] : IPC_REAL(0.0);
            const int hostile = fz_int(f, 0, 3) == 0;
            int valid;
            random_input(f, &in, ddz, hostile);
            valid = input_valid(&cfg, &in);
            before = a;
            memset(&oa, 0x5A, sizeof oa);
            memset(&ob, 0x5A, sizeof ob);
            if (what == 2) {
                ipc_real_t xm, tm;
                const ipc_real_t xb = fz_real(f, IPC_REAL(-1.0), IPC_REAL(1.0), NULL, 0);
                const ipc_real_t tb = fz_real(f, IPC_REAL(-0.3), IPC_REAL(0.3), NULL, 0);
                FZ_CALL(f, biped_comp_pose);
                biped_comp_pose(&a, xb, tb, &xm, &tm);
                biped_comp_pose(&a, xb, tb, NULL, NULL);
                if (isfinite(xb) && isfinite(tb) && IPC_FABS(xb) < IPC_REAL(1e30) && IPC_FABS(tb) < IPC_REAL(1e30)) {
                    FZ_CHECK(f, isfinite(xm) && isfinite(tm), "biped_comp_pose: finite for finite inputs");
                }
                {
                    /* the next pose with held moments: finite for finite inputs in the domain, nothing
                     * written outside it (bad z_pend'', a failed init) */
                    const ipc_real_t sentinel = IPC_REAL(-12345.0);
                    const ipc_real_t dz = fz_int(f, 0, 3) == 0 ? fz_real(f, IPC_REAL(-1e6), IPC_REAL(1e6), NULL, 0) : ddz;
                    ipc_real_t xn = sentinel, tn = sentinel;
                    FZ_CALL(f, biped_comp_pose_next);
                    biped_comp_pose_next(&a, dz, xb, tb, &xn, &tn);
                    biped_comp_pose_next(&a, dz, xb, tb, NULL, NULL);
                    biped_comp_pose_next(NULL, dz, xb, tb, &xn, &xn);
                    if (!init_ok || !ddz_valid(&cfg, dz)) {
                        FZ_CHECK(f, xn == sentinel && tn == sentinel,
                                 "biped_comp_pose_next: nothing written outside its domain or after a bad init");
                    } else if (isfinite(xb) && isfinite(tb) && IPC_FABS(xb) < IPC_REAL(1e30)
                               && IPC_FABS(tb) < IPC_REAL(1e30)) {
                        FZ_CHECK(f, isfinite(xn) && isfinite(tn), "biped_comp_pose_next: finite for finite inputs");
                    }
                }
            }
            if (what == 3) {
                /* NULL arguments on a live stage (session 9): documented errors, nothing changes */
                biped_comp_output_t on;
                FZ_CALL(f, biped_comp_plan);
                FZ_CHECK(f, biped_comp_plan(&a, NULL, 1, gait_cyc, 1) != BIPED_OK
                                && biped_comp_plan(&a, gait_curr, 1, NULL, 1) != BIPED_OK && state_equal(&before, &a),
                         "biped_comp_plan: a NULL gait is an error and changes nothing");
                FZ_CHECK(f, !init_ok || latched_div
                                || (biped_comp_plan(&a, NULL, 1, gait_cyc, 1) == BIPED_ERR_ARGUMENT
                                    && biped_comp_plan(&a, gait_curr, 0, gait_cyc, 1) == BIPED_ERR_ARGUMENT
                                    && biped_comp_plan(&a, gait_curr, 1, gait_cyc, 0) == BIPED_ERR_ARGUMENT),
                         "biped_comp_plan: a NULL gait or n = 0 is BIPED_ERR_ARGUMENT");
                memset(&on, 0x5A, sizeof on);
                FZ_CALL(f, biped_comp_step);
                rc_a = biped_comp_step(&a, NULL, &on);
                FZ_CHECK(f, rc_a != BIPED_OK && state_equal(&before, &a), "biped_comp_step: in NULL is an error, state unchanged");
                check_step_output(f, &a, &on, rc_a);
                FZ_CALL(f, biped_comp_step);
                FZ_CHECK(f, biped_comp_step(&a, &in, NULL) == BIPED_ERR_ARGUMENT && state_equal(&before, &a),
                         "biped_comp_step: out NULL is BIPED_ERR_ARGUMENT, nothing written");
                {
                    static biped_comp_t d;
                    fz_garbage(f, &d, sizeof d);
                    FZ_CALL(f, biped_comp_init);
                    FZ_CHECK(f, biped_comp_init(&d, mode, NULL) == BIPED_ERR_ARGUMENT && d.fault == BIPED_ERR_ARGUMENT,
                             "biped_comp_init: cfg NULL is BIPED_ERR_ARGUMENT, latched");
                    FZ_CALL(f, biped_comp_step);
                    memset(&on, 0x5A, sizeof on);
                    FZ_CHECK(f, biped_comp_step(&d, &in, &on) == BIPED_ERR_ARGUMENT, "biped_comp_step after init(cfg NULL)");
                }
            }
            FZ_CALL(f, biped_comp_step);
            rc_a = biped_comp_step(&a, &in, &oa);
            FZ_CALL(f, biped_comp_step);
            rc_b = biped_comp_step(&b, &in, &ob);
            FZ_CHECK(f, rc_a == rc_b && memcmp(&oa, &ob, sizeof oa) == 0,
                     "biped_comp_step: bit-identical whatever the memory before init (and the cycle counter)");
            {
                biped_comp_output_t oc;
                memset(&oc, 0x5A, sizeof oc);
                FZ_CALL(f, biped_comp_step);
                FZ_CHECK(f, biped_comp_step(c, &in, &oc) == rc_b && memcmp(&oc, &ob, sizeof oc) == 0,
                         "biped_comp_step: bit-identical over unwritten memory before init");
            }
            check_step_output(f, &a, &oa, rc_a);
            if (!init_ok) {
                FZ_CHECK(f, rc_a == BIPED_ERR_ARGUMENT, "biped_comp_step after a bad init: BIPED_ERR_ARGUMENT");
            } else if (latched_div) {
                FZ_CHECK(f, rc_a == BIPED_ERR_DIVERGED, "biped_comp_step: BIPED_ERR_DIVERGED stays latched");
            } else if (!planned || !valid) {
                FZ_CHECK(f, rc_a == BIPED_ERR_ARGUMENT, "biped_comp_step: BIPED_ERR_ARGUMENT outside its domain");
            } else {
                FZ_CHECK(f, rc_a == BIPED_OK || rc_a == BIPED_ERR_DIVERGED,
                         "biped_comp_step: inside its domain BIPED_OK or BIPED_ERR_DIVERGED");
            }
            if (rc_a != BIPED_OK) {
                FZ_CHECK(f, state_equal(&before, &a) || (rc_a == BIPED_ERR_DIVERGED && !latched_div),
                         "biped_comp_step: an error changes nothing in the state");
            }
            if (rc_a == BIPED_ERR_DIVERGED) {
                before.fault = BIPED_ERR_DIVERGED;
                FZ_CHECK(f, state_equal(&before, &a) && a.fault == BIPED_ERR_DIVERGED,
                         "biped_comp_step: a divergence latches the fault and commits nothing");
                latched_div = 1;
            }
        }
        if (latched_div && fz_int(f, 0, 199) == 0) {
            /* recover by init, on both */
            FZ_CALL(f, biped_comp_init);
            rc_a = biped_comp_init(&a, mode, &cfg);
            FZ_CALL(f, biped_comp_init);
            rc_b = biped_comp_init(&b, mode, &cfg);
            FZ_CHECK(f, rc_a == BIPED_OK && rc_b == BIPED_OK && a.fault == BIPED_OK, "biped_comp_init clears a latched fault");
            FZ_CHECK(f, biped_comp_init(c, mode, &cfg) == BIPED_OK, "biped_comp_init clears a latched fault");
            latched_div = 0;
            planned = 0;
        }
    }
    free(c);
}

/* ---------------------------------------------------------------- long run */

/* The feasible class of the long run: running gaits with stance 30-69 and flight
 * 0-FZ_FLIGHT_MAX samples, ZMP inside the support polygon (ranges of
 * biped_allowed_ranges), and a dynamics error M_full whose random walk (with
 * 10 N m kicks) stays within +-FZ_M_WALK_MAX N m.  Measured: 30 seeds x 10^6
 * cycles, no divergence; without the +-15 N m bound a walk occasionally pushes
 * beyond what the ranges of a short stance can absorb, and the loop latches
 * BIPED_ERR_DIVERGED (the request could not be met). */
#define FZ_FLIGHT_MAX 29
#define FZ_M_WALK_MAX 15.0
static void long_episode(fz_t *f, biped_comp_t *st, long cycles, int infeasible)
{
    biped_comp_config_t cfg;
    const int32_t mode = (int32_t)fz_int(f, 0, 1);
    ipc_real_t cyc[BIPED_MAX_STEPS], curr[BIPED_MAX_STEPS];
    const int32_t n_cyc = scenario_gait(cyc);
    double M_walk = 0.0, F_walk = 0.0, prev_M = 0.0, prev_F = 0.0, prev_x = 0.0, prev_th = 0.0;
    long k = 0;
    int latched = 0;
    double last_qE = 0.0;
    const ipc_real_t M_lo = (ipc_real_t)(20.0 + 60.0 * fz_unit(f));   /* infeasible: the range excludes 0 */
    biped_comp_default_config(&cfg);
    cfg.fb_model = (int32_t)fz_int(f, 0, 1);   /* FB: the paper's integral or the internal model */
    FZ_CALL(f, biped_comp_init);
    FZ_CHECK(f, biped_comp_init(st, mode, &cfg) == BIPED_OK, "biped_comp_init: the default configuration");
    if (infeasible) {
        f->loop_infeasible_runs++;
    }
    while (k < cycles) {
        const int32_t n = random_gait_fl(f, curr, FZ_FLIGHT_MAX);
        FZ_CALL(f, biped_comp_plan);
        {
            const int rc = biped_comp_plan(st, curr, n, cyc, n_cyc);
            if (latched) {
                FZ_CHECK(f, rc == BIPED_ERR_DIVERGED, "long run: plan after the latch: BIPED_ERR_DIVERGED");
            } else {
                FZ_CHECK(f, rc == BIPED_OK, "long run: a random running gait can be planned");
            }
        }
        for (int32_t i = 0; i < n && k < cycles; ++i, ++k) {
            biped_comp_input_t in;
            biped_comp_output_t o;
            ipc_real_t r[4];
            int rc;
            /* within what the ranges can absorb (test_biped_loop.py drive) */
            M_walk = 0.98 * M_walk + fz_normal(f) + (fz_unit(f) < 0.01 ? 10.0 : 0.0);
            M_walk = M_walk > FZ_M_WALK_MAX ? FZ_M_WALK_MAX : (M_walk < -FZ_M_WALK_MAX ? -FZ_M_WALK_MAX : M_walk);
            F_walk = 0.95 * F_walk + 2.0 * fz_normal(f);
            in.ddz_pend = curr[i];
            in.F_z = (ipc_real_t)(54.0 * ((double)BIPED_G + (double)curr[i]));
            in.x_zmp = (ipc_real_t)(-0.05 + 0.15 * fz_unit(f));
            biped_allowed_ranges(in.F_z, in.x_zmp, BIPED_SCN_SUP_MIN, BIPED_SCN_SUP_MAX, BIPED_W_MU, BIPED_ZMP_MARGIN, r);
            if (fz_unit(f) < 0.05) {
                r[0] = r[2] = -(ipc_real_t)HUGE_VAL;
                r[1] = r[3] = (ipc_real_t)HUGE_VAL;
            }
            if (infeasible) {   /* the request: target ZMP outside the allowed band */
                in.F_z = IPC_REAL(500.0);
                r[0] = IPC_REAL(-150.0);
                r[1] = IPC_REAL(150.0);
                r[2] = M_lo;
                r[3] = M_lo + IPC_REAL(10.0);
            }
            in.F_min = r[0];
            in.F_max = r[1];
            in.M_min = r[2];
            in.M_max = r[3];
            in.x_body = (ipc_real_t)(0.1 * fz_normal(f));
            in.theta_body = (ipc_real_t)(0.05 * fz_normal(f));
            in.M_full = (ipc_real_t)M_walk;
            in.F_full = (ipc_real_t)F_walk;
            if (mode == BIPED_MODE_FB && cfg.fb_model == 1) {
                /* synthetic full model of the look-ahead: central differences on the perturbation of the
                 * poses k-1, k and the held k+1 (5 % off the stage's own models) + a nonlinear term */
                ipc_real_t x_fin, th_fin, x_nx, th_nx;
                const double dt2 = (double)BIPED_DT * (double)BIPED_DT;
                double th, x, thn, xn;
                biped_comp_pose(st, in.x_body, in.theta_body, &x_fin, &th_fin);
                biped_comp_pose_next(st, in.ddz_pend, in.x_body, in.theta_body, &x_nx, &th_nx);
                th = (double)th_fin - (double)in.theta_body;
                x = (double)x_fin - (double)in.x_body - (double)BIPED_C_WHEEL * th;
                thn = (double)th_nx - (double)in.theta_body;
                xn = (double)x_nx - (double)in.x_body - (double)BIPED_C_WHEEL * thn;
                in.M_full = (ipc_real_t)(M_walk + 1.05 * ((double)BIPED_M_PEND * (double)BIPED_H * (xn - 2.0 * x + prev_x) / dt2
                                                          - (double)BIPED_M_PEND * ((double)BIPED_G + (double)in.ddz_pend) * x
                                                          + (double)BIPED_I_WHEEL * (thn - 2.0 * th + prev_th) / dt2)
                                         + 0.5 * (double)BIPED_M_PEND * (double)BIPED_G * x * x);
                in.F_full = (ipc_real_t)(F_walk + 1.05 * (double)BIPED_M_PEND * (xn - 2.0 * x + prev_x) / dt2);
                prev_x = x;
                prev_th = th;
            } else if (mode == BIPED_MODE_FB) {   /* synthetic full model closed around the stage */
                ipc_real_t x_fin, th_fin;
                biped_comp_pose(st, in.x_body, in.theta_body, &x_fin, &th_fin);
                in.M_full = (ipc_real_t)(M_walk + prev_M + 0.5 * (double)BIPED_M_PEND * (double)BIPED_G
                                         * ((double)x_fin - (double)in.x_body) * ((double)x_fin - (double)in.x_body));
                in.F_full = (ipc_real_t)(F_walk + prev_F);
            }
            FZ_CALL(f, biped_comp_step);
            rc = biped_comp_step(st, &in, &o);
            check_step_output(f, st, &o, rc);
            if (latched) {
                FZ_CHECK(f, rc == BIPED_ERR_DIVERGED, "long run: BIPED_ERR_DIVERGED stays latched");
                continue;
            }
            if (rc == BIPED_OK) {
                last_qE = (double)o.q_E;
                prev_M = (double)o.M_pend + (double)o.M_wheel;
                prev_F = (double)o.F_pend;
                if (!infeasible) {
                    f->loop_feasible_cycles++;
                    if (fabs((double)o.x_pend) > f->loop_max_x_pend) {
                        f->loop_max_x_pend = fabs((double)o.x_pend);
                    }
                    if (fabs((double)o.theta_wheel) > f->loop_max_theta_wheel) {
                        f->loop_max_theta_wheel = fabs((double)o.theta_wheel);
                    }
                }
            } else {
                FZ_CHECK(f, rc == BIPED_ERR_DIVERGED, "long run: inside the domain only BIPED_ERR_DIVERGED");
                latched = 1;
                if (infeasible) {
                    const uint64_t c = (uint64_t)k;
                    f->loop_infeasible_latched++;
                    f->loop_latch_cycles_sum += c;
                    if (c < f->loop_latch_cycles_min) {
                        f->loop_latch_cycles_min = c;
                    }
                    if (c > f->loop_latch_cycles_max) {
                        f->loop_latch_cycles_max = c;
                    }
                } else {
                    f->loop_diverged_feasible++;
                    fprintf(stderr, "long run: feasible episode diverged: mode %d, cycle %ld, gait n %d (stance+flight), "
                            "M_walk %.3g N m, F_z %.4g N, ranges [%.4g, %.4g] x [%.4g, %.4g], last |x_pend| %.4g, "
                            "|theta_wheel| %.4g, q_E %.4g\n", (int)mode, k, (int)n, M_walk, (double)in.F_z,
                            (double)in.F_min, (double)in.F_max, (double)in.M_min, (double)in.M_max,
                            fabs((double)st->x_pend), fabs((double)st->theta_wheel), last_qE);
                }
            }
        }
    }
    if (infeasible) {
        FZ_CHECK(f, latched, "long run: an infeasible request (moment range excluding 0) latches BIPED_ERR_DIVERGED");
    } else {
        FZ_CHECK(f, !latched, "long run: a feasible request never diverges");
    }
}

void fz_biped_long_run(fz_t *f, long cycles)
{
    /* episodes of 20000 feasible cycles, each followed by an infeasible request of
     * up to 2000 cycles (FF or FB at random, a fresh init each) */
    static biped_comp_t st;
    long done = 0;
    for (int e = 0; done < cycles; ++e) {
        const int infeasible = (e & 1) != 0;
        const long want = infeasible ? 2000 : 20000;
        const long n = want < cycles - done ? want : cycles - done;
        long_episode(f, &st, n, infeasible && n == want);
        done += n;
    }
}
