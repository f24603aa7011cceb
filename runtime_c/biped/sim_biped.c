/*
 * sim_biped: the synthetic running scenario through the compiled compensation
 * loop, two stages in series (FF then FB, as the paper ran it, Sec. 4.5).
 *
 *   sim_biped [--out FILE.csv] [--lookahead [--fb-K-int K]] [--help]
 *
 * --out FILE.csv: the output (default biped_run.csv), written as FILE.csv.tmp and renamed at the end.
 * --lookahead: the compensation loop of the look-ahead loop, configured as sim_biped_run --lookahead 1
 * configures it (docs/biped_running.md), for the instruction counts on the emulated MCU: FF stage with
 * this cycle's force bias (cfg.F_bias_current = 1) and the LQR stabilizer (cfg.stab_lqr =
 * BIPED_LQR_FF_LOOKAHEAD), FB stage with the internal model (cfg.fb_model = 1, biped_comp_pose_next
 * each cycle) and the PI on its pendulum's offset, cfg.K_int = --fb-K-int [1/s] (default
 * control.fb_K_int, BIPED_FB_K_INT; 0: the PD alone; 0 .. 1e9, the range of control.fb_K_int in params/biped.toml;
 * only with --lookahead, as in sim_biped_run: ignored without it);
 * its synthetic full model is then the central-difference one of the look-ahead loop:
 * the error M_full, the FF stage's held moments of this cycle, the FB stage's own perturbation
 * models on its poses k-1, k and k+1 (5 % off) and the nonlinear term.
 *
 * The scenario (generated biped_scenario.h, from params/biped.toml [scenario])
 * is the one of verify/reference/biped.py run_two_stage(): running steps of
 * stance (z_pend'' a half sine, F_z > 0, ZMP moving heel to toe) and flight
 * (z_pend'' = -g, F_z = 0); the approximate gait's dynamics error M_full has
 * a periodic part, a bias, a step and a pulse; the FB stage sees a synthetic
 * full model of the final gait (one-sample delay plus a nonlinear term).
 * One CSV row per cycle with named columns, written through a temporary file
 * renamed at the end.  Units (signs as biped_comp.h; forces forward / up +, moments about the target ZMP):
 *   t [s], step, i [-] (cycle in the step), stance [-] (1 stance, 0 flight), ddz [m/s^2] (z_pend''), F_z [N],
 *   x_zmp [m], x_body [m], theta_body [rad] (the approximate gait), M_full [N m], F_full [N] (its dynamics error
 *   the FF stage sees), F_min, F_max [N], M_min, M_max [N m] (biped_allowed_ranges), M_full_fb [N m],
 *   F_full_fb [N] (what the FB stage sees); per stage (ff_, fb_): x_pend [m], v_pend [m/s], theta_wheel [rad],
 *   x_target [m], M_pend, M_wheel [N m] and (ff_) M_pend_stab, M_wheel_stab [N m], F_mdfd [N], M_mdfd [N m],
 *   (ff_) F_total_ltd [N], limited [-] (1: the limiter acted), (ff_) q_E [m] (the divergent-component prediction (37), biped_comp.h),
 *   (fb_) M_err [N m] ((20)), x_body_mdfd [m], theta_body_mdfd [rad] (the modified gait).  Exit 0 on success; 1 when the run fails (no output file); 2 for a bad command line:
 * one line on stderr naming the option, the value and what is allowed (runtime_c/common/cli_parse.h).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "biped_comp.h"
#include "biped_scenario.h"
#include "cli_parse.h"

#define N_STANCE ((int)((double)BIPED_SCN_T_STANCE / (double)BIPED_DT + 0.5))
#define N_STEP ((int)((double)(BIPED_SCN_T_STANCE + BIPED_SCN_T_FLIGHT) / (double)BIPED_DT + 0.5))
#define PI_R IPC_REAL(3.14159265358979323846)

/* The CSV header; units and meaning of every column: docs/csv.md (a reader convention: do not rename). */
static const char *const COLUMNS =
    "t,step,i,stance,ddz,F_z,x_zmp,x_body,theta_body,M_full,F_full,F_min,F_max,M_min,M_max,M_full_fb,F_full_fb,"
    "ff_x_pend,ff_v_pend,ff_theta_wheel,ff_x_target,ff_M_pend_stab,ff_M_wheel_stab,ff_M_pend,ff_M_wheel,"
    "ff_F_mdfd,ff_M_mdfd,ff_F_total_ltd,ff_limited,ff_q_E,ff_x_body_mdfd,ff_theta_body_mdfd,"
    "fb_x_pend,fb_v_pend,fb_theta_wheel,fb_x_target,fb_M_pend,fb_M_wheel,fb_F_mdfd,fb_M_mdfd,fb_M_err,"
    "fb_limited,fb_x_body_mdfd,fb_theta_body_mdfd";

typedef struct {
    int stance;
    ipc_real_t ddz, F_z, x_zmp, phase;
} sample_t;

static void step_profile(sample_t prof[N_STEP])
{
    const ipc_real_t T = (ipc_real_t)N_STEP * BIPED_DT;
    for (int i = 0; i < N_STEP; ++i) {
        const ipc_real_t t = ((ipc_real_t)i + IPC_REAL(0.5)) * BIPED_DT;
        prof[i].phase = (ipc_real_t)i / (ipc_real_t)N_STEP;
        if (i < N_STANCE) {
            const ipc_real_t gz = BIPED_G * (T / BIPED_SCN_T_STANCE) * (PI_R / IPC_REAL(2.0))
                                  * IPC_SIN(PI_R * t / BIPED_SCN_T_STANCE);
            prof[i].stance = 1;
            prof[i].ddz = gz - BIPED_G;
            prof[i].F_z = BIPED_SCN_M_TOTAL * gz;
            prof[i].x_zmp = BIPED_SCN_SUP_MIN + (BIPED_SCN_SUP_MAX - BIPED_SCN_SUP_MIN)
                            * (IPC_REAL(0.3) + IPC_REAL(0.4) * (ipc_real_t)i / (ipc_real_t)N_STANCE);
        } else {
            prof[i].stance = 0;
            prof[i].ddz = -BIPED_G;
            prof[i].F_z = IPC_REAL(0.0);
            prof[i].x_zmp = BIPED_SCN_SUP_MIN + IPC_REAL(0.7) * (BIPED_SCN_SUP_MAX - BIPED_SCN_SUP_MIN);
        }
    }
}

int main(int argc, char **argv)
{
    const char *path = "biped_run.csv";
    char tmp[4096];
    sample_t prof[N_STEP];
    ipc_real_t ddz[N_STEP];
    biped_comp_t ff, fb;
    ipc_real_t prev_M = IPC_REAL(0.0), prev_F = IPC_REAL(0.0);
    ipc_real_t x_fb_prev = IPC_REAL(0.0), th_fb_prev = IPC_REAL(0.0);
    int lookahead = 0;
    double fb_K_int = (double)BIPED_FB_K_INT;
    const int n_pulse = (int)(0.03 / (double)BIPED_DT + 0.5);
    FILE *f;
    {
        const cli_t cli = { "sim_biped", NULL, NULL };
        const cli_option_t opts[] = {
            { .name = "--out", .metavar = "FILE.csv", .help = "the CSV (written as FILE.csv.tmp, renamed at the end)",
              .string = &path },
            { .name = "--lookahead", .help = "the look-ahead loop's configuration (FF LQR, FB internal model and PI)",
              .flag = &lookahead },
            { .name = "--fb-K-int", .metavar = "K", .help = "with --lookahead: the FB stage's PI gain cfg.K_int "
              "(0: the PD alone; the range of control.fb_K_int in params/biped.toml)", .unit = "1/s",
              .lo = 0.0, .hi = 1e9, .real = &fb_K_int },
        };
        const int rc = cli_parse(&cli, "[--out FILE.csv] [--lookahead [--fb-K-int K]]", opts,
                                 (int)(sizeof opts / sizeof opts[0]), argc, argv);
        if (rc != CLI_OK) {
            return rc == CLI_HELP ? 0 : CLI_EXIT_USAGE;
        }
    }
    if (N_STEP > BIPED_MAX_STEPS) {
        fprintf(stderr, "sim_biped: a step has %d samples, more than BIPED_MAX_STEPS\n", N_STEP);
        return 1;
    }
    if ((size_t)snprintf(tmp, sizeof tmp, "%s.tmp", path) >= sizeof tmp || (f = fopen(tmp, "w")) == NULL) {
        fprintf(stderr, "sim_biped: cannot write %s\n", path);
        return 1;
    }
    step_profile(prof);
    for (int i = 0; i < N_STEP; ++i) {
        ddz[i] = prof[i].ddz;
    }
    {
        biped_comp_config_t cfg, cfg_ff;
        biped_comp_default_config(&cfg);
        cfg_ff = cfg;
        if (lookahead) {
            cfg_ff.F_bias_current = 1;
            cfg_ff.stab_lqr = BIPED_LQR_FF_LOOKAHEAD;
            cfg.fb_model = 1;
            cfg.K_int = (ipc_real_t)fb_K_int;   /* the FB stage's PI on x_pend - x_target */
        }
        if (biped_comp_init(&ff, BIPED_MODE_FF, &cfg_ff) != BIPED_OK || biped_comp_init(&fb, BIPED_MODE_FB, &cfg) != BIPED_OK) {
            fprintf(stderr, "sim_biped: bad configuration\n");
            fclose(f);
            remove(tmp);
            return 1;
        }
    }
    fprintf(f, "%s\n", COLUMNS);
    for (int st = 0; st < BIPED_SCN_STEPS; ++st) {
        if (biped_comp_plan(&ff, ddz, N_STEP, ddz, N_STEP) != BIPED_OK
            || biped_comp_plan(&fb, ddz, N_STEP, ddz, N_STEP) != BIPED_OK) {
            fprintf(stderr, "sim_biped: gait plan failed\n");
            fclose(f);
            remove(tmp);
            return 1;
        }
        for (int i = 0; i < N_STEP; ++i) {
            const sample_t *s = &prof[i];
            biped_comp_input_t in;
            biped_comp_output_t o1, o2;
            ipc_real_t rg[4], x_fin, th_fin, dx;
            ipc_real_t M = BIPED_SCN_M_PERIODIC * IPC_SIN(IPC_REAL(2.0) * PI_R * s->phase);
            const ipc_real_t F = BIPED_SCN_F_PERIODIC * IPC_SIN(IPC_REAL(2.0) * PI_R * s->phase + IPC_REAL(0.5));
            if (s->stance) {
                M += BIPED_SCN_M_BIAS + (st >= BIPED_SCN_STEP_AT ? BIPED_SCN_M_STEP : IPC_REAL(0.0));
                if (st == BIPED_SCN_PULSE_AT && i < n_pulse) {
                    M += BIPED_SCN_M_PULSE;
                }
            }
            biped_allowed_ranges(s->F_z, s->x_zmp, BIPED_SCN_SUP_MIN, BIPED_SCN_SUP_MAX, BIPED_W_MU, BIPED_ZMP_MARGIN, rg);
            in.x_zmp = s->x_zmp;
            in.F_z = s->F_z;
            in.ddz_pend = s->ddz;
            in.x_body = IPC_REAL(1.667) * ((ipc_real_t)i * BIPED_DT) - IPC_REAL(0.25);
            in.theta_body = IPC_REAL(0.02) * IPC_SIN(IPC_REAL(2.0) * PI_R * s->phase);
            in.M_full = M;
            in.F_full = F;
            in.F_min = rg[0];
            in.F_max = rg[1];
            in.M_min = rg[2];
            in.M_max = rg[3];
            if (biped_comp_step(&ff, &in, &o1) != BIPED_OK) {
                fprintf(stderr, "sim_biped: FF step failed\n");
                fclose(f);
                remove(tmp);
                return 1;
            }
            /* synthetic full model of the final gait (one-sample delay + nonlinear term) */
            biped_comp_pose(&fb, o1.x_body_mdfd, o1.theta_body_mdfd, &x_fin, &th_fin);
            dx = x_fin - in.x_body;
            {
                const ipc_real_t x_body = in.x_body, theta_body = in.theta_body;
                in.x_body = o1.x_body_mdfd;
                in.theta_body = o1.theta_body_mdfd;
                in.M_full = M + prev_M + BIPED_SCN_NONLINEAR * BIPED_M_PEND * BIPED_G * dx * dx;
                in.F_full = F + prev_F;
                if (lookahead) {
                    /* the look-ahead loop's full model: central differences on the FB stage's poses k-1, k
                     * and the predicted k+1 (its own models 5 % off), the FF stage's moments of this cycle */
                    ipc_real_t xn, thn, ddx, ddth;
                    const ipc_real_t x_c = fb.x_pend, th_c = fb.theta_wheel;
                    const ipc_real_t inv_dt2 = IPC_REAL(1.0) / (BIPED_DT * BIPED_DT);
                    biped_comp_pose_next(&fb, s->ddz, in.x_body, in.theta_body, &xn, &thn);
                    thn -= in.theta_body;
                    xn -= in.x_body + BIPED_C_WHEEL * thn;
                    ddx = (xn - IPC_REAL(2.0) * x_c + x_fb_prev) * inv_dt2;
                    ddth = (thn - IPC_REAL(2.0) * th_c + th_fb_prev) * inv_dt2;
                    x_fb_prev = x_c;
                    th_fb_prev = th_c;
                    in.M_full = M + o1.M_pend + o1.M_wheel + BIPED_SCN_NONLINEAR * BIPED_M_PEND * BIPED_G * dx * dx
                                + IPC_REAL(1.05) * (BIPED_M_PEND * BIPED_H * ddx - BIPED_M_PEND * (BIPED_G + s->ddz) * x_c
                                                    + BIPED_I_WHEEL * ddth);
                    in.F_full = F + o1.F_pend + IPC_REAL(1.05) * BIPED_M_PEND * ddx;
                }
                if (biped_comp_step(&fb, &in, &o2) != BIPED_OK) {
                    fprintf(stderr, "sim_biped: FB step failed\n");
                    fclose(f);
                    remove(tmp);
                    return 1;
                }
                prev_M = o1.M_pend + o1.M_wheel + o2.M_pend + o2.M_wheel;
                prev_F = o1.F_pend + o2.F_pend;
                {
                    const double v[] = {
                        (double)((ipc_real_t)(st * N_STEP + i) * BIPED_DT), (double)st, (double)i, (double)s->stance,
                        (double)s->ddz, (double)s->F_z, (double)s->x_zmp, (double)x_body, (double)theta_body,
                        (double)M, (double)F, (double)rg[0], (double)rg[1], (double)rg[2], (double)rg[3],
                        (double)in.M_full, (double)in.F_full,
                        (double)o1.x_pend, (double)o1.v_pend, (double)o1.theta_wheel, (double)o1.x_target,
                        (double)o1.M_pend_stab, (double)o1.M_wheel_stab, (double)o1.M_pend, (double)o1.M_wheel,
                        (double)o1.F_mdfd, (double)o1.M_mdfd, (double)o1.F_total_ltd, (double)o1.limited,
                        (double)o1.q_E, (double)o1.x_body_mdfd, (double)o1.theta_body_mdfd,
                        (double)o2.x_pend, (double)o2.v_pend, (double)o2.theta_wheel, (double)o2.x_target,
                        (double)o2.M_pend, (double)o2.M_wheel, (double)o2.F_mdfd, (double)o2.M_mdfd,
                        (double)o2.M_err, (double)o2.limited, (double)o2.x_body_mdfd, (double)o2.theta_body_mdfd,
                    };
                    const size_t nv = sizeof v / sizeof v[0];
                    for (size_t c = 0; c < nv; ++c) {
                        fprintf(f, c + 1 < nv ? "%.17g," : "%.17g\n", v[c]);
                    }
                }
            }
        }
    }
    if (fclose(f) != 0 || rename(tmp, path) != 0) {
        fprintf(stderr, "sim_biped: cannot write %s\n", path);
        return 1;
    }
    return 0;
}
