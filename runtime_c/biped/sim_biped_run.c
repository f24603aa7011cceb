/*
 * sim_biped_run: the BIPED running loop on the full model (Takenaka Fig. 1 (b), Sec. 4.5, 5).
 *
 *   sim_biped_run --gait GAIT.csv --out RUN.csv [--K_M K] [--samples N] [--lookahead 0|1] [--ff-stab paper|lqr]
 *                 [--fb-K-int K] [--help]
 *
 * --K_M K [1/s]: the FB stage's integral gain of (20), 0 .. 1e9 (the range of control.K_M in params/biped.toml;
 * default: the gait header's K_M); --samples N: the first N samples, 1 .. 100000 (GAIT_MAX_ROWS; all of them
 * when the gait has fewer; default all); --fb-K-int K [1/s], 0 .. 1e9, below.  Exit 0 on success; 1 when
 * the run fails; 2 for a bad gait file ("error: FILE:LINE: what") or a bad command line (one line naming
 * the option, the value and what is allowed, runtime_c/common/cli_parse.h); no output file then.
 *
 * --ff-stab: the FF stage's stabilization moments: "paper" ((43)-(44) and the flywheel PD) or "lqr"
 * (cfg.stab_lqr = 1, the LQR gains of params/biped.toml [lqr]); default "lqr" for --lookahead 1 when
 * lqr.ff_lookahead = 1 (BIPED_LQR_FF_LOOKAHEAD), else "paper".  The FB stage keeps the paper's (43)-(44)
 * and flywheel PD; with --lookahead 1 its pendulum stabilization is a PI on x_pend - x_target, cfg.K_int =
 * --fb-K-int [1/s] (default control.fb_K_int, BIPED_FB_K_INT; 0: the PD alone; written as "# fb_K_int").
 *
 * --lookahead 1 (docs/biped_running.md): the gait's next sample is known, so the FF stage runs one
 * cycle ahead on alpha_0's reaction by central differences and the FB stage uses its internal model
 * (cfg.fb_model = 1, biped_comp_pose_next).  Default 0: the paper's loop below, as before.
 *
 * Reads the gait file derive/biped/gait.py wrote (format: docs/biped_running.md;
 * a malformed or truncated file stops with "error: FILE:LINE: what", exit 2),
 * then per sample, two compensation stages in series as the paper ran them:
 *   FF stage (biped_comp, Sec. 4.1-4.4) on alpha_0, with M_full, F_full of
 *     alpha_0 from the full model (the emitted generated/<p>/biped_full of issue 7:
 *     biped_full_leg_ik, biped_full_ground_reaction_bd, backward differences) -> alpha_1;
 *   FB stage (Sec. 4.5) on alpha_1 with the original target ZMP, its full model
 *     evaluated on its own modified pose (alpha_2) from the last three poses -> alpha_2.
 * The ranges come from the vertical reaction (biped_allowed_ranges, [0, 0] in
 * flight).  Before the run the robot is in the steady gait: the two poses before
 * sample 0 are those two steps later moved back by two step lengths.
 * Output (temporary file, renamed at the end): the gait's header lines, then one
 * row per sample with named columns and units: all four motions' body poses,
 * both feet, target ZMP, F_z, the ranges, the full-model reaction the stages saw,
 * both stages' F_mdfd, M_mdfd, pendulum and flywheel states -- enough for any
 * multibody engine to recompute each motion's ground reaction from the poses.
 * A separate program from sim_biped (the synthetic scenario, also built for the
 * emulated MCU) because it reads files and allocates.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "biped_comp.h"
#include "biped_full_model.h"
#include "cli_parse.h"

/* ---------------------------------------------------------------------------------------------
 * Running mode: the gait file and the two-stage loop on the full model.
 * ------------------------------------------------------------------------------------------- */
#define GAIT_FORMAT "# invpend-codegen biped gait v1"
#define GAIT_MAX_LINE 8192
#define GAIT_MAX_ROWS 100000

static const char *const GAIT_COLUMNS[] = {
    "t[s]", "step[-]", "k[-]", "support[-]", "stance[-]", "x_zmp[m]", "F_z[N]", "ddz_pend[m/s^2]",
    "x_sup_min[m]", "x_sup_max[m]", "x_cog[m]", "z_cog[m]", "x_pend_smpl[m]", "z_pend_smpl[m]",
    "theta_wheel_smpl[rad]", "b0_x_body[m]", "b0_z_body[m]", "b0_theta_body[rad]", "a0_x_body[m]",
    "a0_z_body[m]", "a0_theta_body[rad]", "p0_x_body[m]", "p0_z_body[m]", "p0_theta_body[rad]",
    "foot0_x[m]", "foot0_z[m]", "foot0_theta[rad]", "foot1_x[m]", "foot1_z[m]", "foot1_theta[rad]",
    "newton_iterations[-]", "newton_residual[m]", "am_correction[kg m^2]"};
enum { C_T, C_STEP, C_K, C_SUPPORT, C_STANCE, C_XZMP, C_FZ, C_DDZ, C_SMIN, C_SMAX, C_XCOG, C_ZCOG, C_XPS, C_ZPS,
       C_THS, C_B0X, C_B0Z, C_B0T, C_A0X, C_A0Z, C_A0T, C_P0X, C_P0Z, C_P0T, C_F0X, C_F0Z, C_F0T, C_F1X, C_F1Z,
       C_F1T, C_NEWTON_IT, C_NEWTON_RES, C_AM_CORR, GAIT_NCOL };
/* the column names and the enum agree (compile-time check) */
typedef char gait_columns_match[(sizeof GAIT_COLUMNS / sizeof GAIT_COLUMNS[0]) == GAIT_NCOL ? 1 : -1];

static const char *const GAIT_KEYS[] = {
    "dt", "g", "speed", "T_step", "T_flight", "n_step", "steps", "m_total", "m_pend", "h", "I_wheel", "C_wheel",
    "T_conv", "T_target", "wheel_omega", "wheel_zeta", "K_M", "w_mu", "zmp_margin", "F_bias_current",
    "robot.m_body", "robot.I_body", "robot.cx_body", "robot.c_body", "robot.m_thigh", "robot.I_thigh", "robot.l_thigh",
    "robot.c_thigh", "robot.m_shank", "robot.I_shank", "robot.l_shank", "robot.c_shank", "robot.m_foot",
    "robot.I_foot", "robot.cx_foot", "robot.cz_foot", "robot.sole", "robot.heel", "robot.toe", "robot.z_stand"};
#define GAIT_NKEY ((int)(sizeof GAIT_KEYS / sizeof GAIT_KEYS[0]))
enum { K_DT, K_G, K_SPEED, K_TSTEP, K_TFLIGHT, K_NSTEP, K_STEPS, K_MTOTAL, K_MPEND, K_H, K_IWHEEL, K_CWHEEL,
       K_TCONV, K_TTARGET, K_WOMEGA, K_WZETA, K_KM, K_WMU, K_MARGIN, K_FBIAS, K_ROBOT };

typedef struct {
    double key[GAIT_NKEY];
    int have[GAIT_NKEY];
    char header[64][256];     /* the '# ...' lines, copied to the output */
    int n_header;
    int n_step, steps, n;     /* samples per step, steps, rows */
    double *v;                /* n x GAIT_NCOL */
} gait_t;

static int gait_fail(const char *path, long line, const char *what)
{
    fprintf(stderr, "error: %s:%ld: %s\n", path, line, what);
    return 2;
}

/* Read and check the gait file; on any problem print "path:line: what" and return 2. */
static int gait_read(const char *path, gait_t *g)
{
    char line[GAIT_MAX_LINE], msg[GAIT_MAX_LINE + 256];
    FILE *f = fopen(path, "r");
    long ln = 0;
    int have_columns = 0, cap = 0;
    memset(g, 0, sizeof *g);
    if (f == NULL) {
        fprintf(stderr, "error: %s: cannot open the gait file\n", path);
        return 2;
    }
    while (fgets(line, sizeof line, f) != NULL) {
        size_t len = strlen(line);
        ++ln;
        if (len + 1 == sizeof line && line[len - 1] != '\n') {
            fclose(f);
            return gait_fail(path, ln, "line too long");
        }
        while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r')) {
            line[--len] = '\0';
        }
        if (ln == 1 && strcmp(line, GAIT_FORMAT) != 0) {
            snprintf(msg, sizeof msg, "not a gait file: the first line must be '%s'", GAIT_FORMAT);
            fclose(f);
            return gait_fail(path, ln, msg);
        }
        if (line[0] == '#') {
            char *eq = strchr(line, '=');
            if (have_columns) {
                fclose(f);
                return gait_fail(path, ln, "header line after the column line");
            }
            if (g->n_header < 64 && len < 256) {
                memcpy(g->header[g->n_header++], line, len + 1);
            }
            if (eq != NULL) {
                char name[128];
                const char *b = line + 1;
                size_t nl;
                while (*b == ' ') {
                    ++b;
                }
                nl = (size_t)(eq - b);
                while (nl > 0 && b[nl - 1] == ' ') {
                    --nl;
                }
                if (nl >= sizeof name) {
                    fclose(f);
                    return gait_fail(path, ln, "header key too long");
                }
                memcpy(name, b, nl);
                name[nl] = '\0';
                for (int i = 0; i < GAIT_NKEY; ++i) {
                    if (strcmp(name, GAIT_KEYS[i]) == 0) {
                        char *end;
                        errno = 0;
                        g->key[i] = strtod(eq + 1, &end);
                        while (*end == ' ') {
                            ++end;
                        }
                        if (errno != 0 || end == eq + 1 || *end != '\0' || !isfinite(g->key[i])) {
                            snprintf(msg, sizeof msg, "header key '%s': value '%s' is not a finite number", name,
                                     eq + 1);
                            fclose(f);
                            return gait_fail(path, ln, msg);
                        }
                        g->have[i] = 1;
                    }
                }
            }
            continue;
        }
        if (!have_columns) {
            char *tok = line;
            int c = 0;
            for (;;) {
                char *comma = strchr(tok, ',');
                if (comma != NULL) {
                    *comma = '\0';
                }
                if (c >= GAIT_NCOL) {
                    snprintf(msg, sizeof msg, "more than the %d expected columns", GAIT_NCOL);
                    fclose(f);
                    return gait_fail(path, ln, msg);
                }
                if (strcmp(tok, GAIT_COLUMNS[c]) != 0) {
                    snprintf(msg, sizeof msg, "column %d is '%s', expected '%s'", c + 1, tok, GAIT_COLUMNS[c]);
                    fclose(f);
                    return gait_fail(path, ln, msg);
                }
                ++c;
                if (comma == NULL) {
                    break;
                }
                tok = comma + 1;
            }
            if (c < GAIT_NCOL) {
                snprintf(msg, sizeof msg, "%d columns, expected %d", c, GAIT_NCOL);
                fclose(f);
                return gait_fail(path, ln, msg);
            }
            for (int i = 0; i < GAIT_NKEY; ++i) {
                if (!g->have[i]) {
                    snprintf(msg, sizeof msg, "header key '%s' is missing", GAIT_KEYS[i]);
                    fclose(f);
                    return gait_fail(path, ln, msg);
                }
            }
            g->n_step = (int)g->key[K_NSTEP];
            g->steps = (int)g->key[K_STEPS];
            if ((double)g->n_step != g->key[K_NSTEP] || g->n_step < 2 || g->n_step > BIPED_MAX_STEPS
                || (double)g->steps != g->key[K_STEPS] || g->steps < 2 || (long)g->n_step * g->steps > GAIT_MAX_ROWS
                || !(g->key[K_DT] > 0.0) || !(g->key[K_MPEND] > 0.0) || !(g->key[K_H] > 0.0)
                || !(g->key[K_IWHEEL] > 0.0)) {
                snprintf(msg, sizeof msg, "header: n_step must be an integer in 2..%d, steps >= 2 with at most %d "
                         "samples, dt, m_pend, h, I_wheel > 0", BIPED_MAX_STEPS, GAIT_MAX_ROWS);
                fclose(f);
                return gait_fail(path, ln, msg);
            }
            cap = g->n_step * g->steps;
            {
                const size_t count = (size_t)cap * (size_t)GAIT_NCOL;
                g->v = (double *)calloc(count, sizeof(double));
            }
            if (g->v == NULL) {
                fclose(f);
                return gait_fail(path, ln, "out of memory");
            }
            have_columns = 1;
            continue;
        }
        {
            char *p = line;
            double *row;
            if (g->n >= cap) {
                snprintf(msg, sizeof msg, "more rows than n_step x steps = %d", cap);
                fclose(f);
                return gait_fail(path, ln, msg);
            }
            row = g->v + (size_t)g->n * GAIT_NCOL;
            for (int c = 0; c < GAIT_NCOL; ++c) {
                char *end;
                errno = 0;
                row[c] = strtod(p, &end);
                if (end == p || errno != 0 || !isfinite(row[c]) || (c + 1 < GAIT_NCOL ? *end != ',' : *end != '\0')) {
                    snprintf(msg, sizeof msg, "field %d (%s) is not a finite number or the row has %s than %d fields",
                             c + 1, GAIT_COLUMNS[c], *end == '\0' && c + 1 < GAIT_NCOL ? "fewer" : "other",
                             GAIT_NCOL);
                    fclose(f);
                    return gait_fail(path, ln, msg);
                }
                p = end + 1;
            }
            if ((int)row[C_K] != g->n % g->n_step || (double)(int)row[C_K] != row[C_K]
                || (int)row[C_STEP] != g->n / g->n_step) {
                snprintf(msg, sizeof msg, "step/k = %g/%g, expected %d/%d (rows in order, n_step = %d)", row[C_STEP],
                         row[C_K], g->n / g->n_step, g->n % g->n_step, g->n_step);
                fclose(f);
                return gait_fail(path, ln, msg);
            }
            g->n += 1;
        }
    }
    fclose(f);
    if (!have_columns) {
        return gait_fail(path, ln, "truncated: no column line");
    }
    if (g->n != cap) {
        snprintf(msg, sizeof msg, "truncated: %d data rows, expected n_step x steps = %d", g->n, cap);
        return gait_fail(path, ln + 1, msg);
    }
    return 0;
}

static const double *gait_row(const gait_t *g, int k)
{
    return g->v + (size_t)k * GAIT_NCOL;
}

/* Sample k of the gait as a row; outside 0..n-1 the steady gait continued: the row two steps
 * later (k < 0) or earlier (k >= n), its horizontal positions moved by two step lengths (the
 * run starts and ends in the steady gait).  *back: what was subtracted from the x columns. */
static const double *gait_sample(const gait_t *g, int k, double *back)
{
    const int N2 = 2 * g->n_step;
    const double L2 = 2.0 * g->key[K_SPEED] * g->key[K_TSTEP];
    int kk = k;
    *back = 0.0;
    while (kk < 0) {
        kk += N2;
        *back += L2;
    }
    while (kk >= g->n) {
        kk -= N2;
        *back -= L2;
    }
    return gait_row(g, kk);
}

/* Generalized coordinates q (issue 7's order: x_b, z_b, theta_b, hip_0, knee_0, ankle_0, hip_1,
 * knee_1, ankle_1) of sample k with the given body pose (NULL: alpha_0's) by the emitted leg IK.
 * k outside 0..n-1: the steady gait continued (gait_sample).  Returns 0, or the IK status (the knee
 * stretched or out of reach). */
static int gait_pose(const gait_t *g, int k, const ipc_real_t body_in[3], ipc_real_t q[9])
{
    double back_d;
    const double *r = gait_sample(g, k, &back_d);
    const ipc_real_t back = (ipc_real_t)back_d;
    const ipc_real_t f0[3] = {(ipc_real_t)r[C_F0X] - back, (ipc_real_t)r[C_F0Z], (ipc_real_t)r[C_F0T]};
    const ipc_real_t f1[3] = {(ipc_real_t)r[C_F1X] - back, (ipc_real_t)r[C_F1Z], (ipc_real_t)r[C_F1T]};
    int32_t s0, s1;
    if (body_in == NULL) {     /* alpha_0 */
        q[0] = (ipc_real_t)r[C_A0X] - back;
        q[1] = (ipc_real_t)r[C_A0Z];
        q[2] = (ipc_real_t)r[C_A0T];
    } else {
        q[0] = body_in[0];
        q[1] = body_in[1];
        q[2] = body_in[2];
    }
    s0 = biped_full_leg_ik(q, f0, q + 3);
    s1 = biped_full_leg_ik(q, f1, q + 6);
    return s0 != BIPED_FULL_IK_OK ? (int)s0 : (int)s1;
}

/* The gait's robot must be the one the full model was emitted for (biped_full_constants.h). */
static int gait_robot_matches(const gait_t *g)
{
    const double m = g->key[K_ROBOT + 0] + 2.0 * (g->key[K_ROBOT + 4] + g->key[K_ROBOT + 8] + g->key[K_ROBOT + 12]);
    return fabs(m - (double)BIPED_FULL_M_TOTAL) < 1e-9 * m && fabs(g->key[K_MTOTAL] - m) < 1e-9 * m;
}

static const char *const RUN_COLUMNS =
    "t[s],step[-],k[-],stance[-],x_zmp[m],F_z[N],ddz_pend[m/s^2],F_min[N],F_max[N],M_min[N m],M_max[N m],"
    "foot0_x[m],foot0_z[m],foot0_theta[rad],foot1_x[m],foot1_z[m],foot1_theta[rad],"
    "b0_x_body[m],b0_z_body[m],b0_theta_body[rad],a0_x_body[m],a0_z_body[m],a0_theta_body[rad],"
    "a1_x_body[m],a1_z_body[m],a1_theta_body[rad],a2_x_body[m],a2_z_body[m],a2_theta_body[rad],"
    "a0_F_full[N],a0_M_full[N m],a2_F_full[N],a2_M_full[N m],"
    "ff_x_pend[m],ff_v_pend[m/s],ff_theta_wheel[rad],ff_omega_wheel[rad/s],ff_x_target[m],ff_F_mdfd[N],"
    "ff_M_mdfd[N m],ff_limited[-],"
    "fb_x_pend[m],fb_v_pend[m/s],fb_theta_wheel[rad],fb_omega_wheel[rad/s],fb_x_target[m],fb_F_mdfd[N],"
    "fb_M_mdfd[N m],fb_M_err[N m],fb_limited[-]";

/* The full model's reaction at the middle one of three poses with central differences, about
 * (x_P, 0): the emitted backward-difference function takes the moment arms at its last pose, so
 * once forward and once backward gives the arms at k+1 and k-1, whose mean is the arm at k plus
 * dt^2/2 times the acceleration; that shifts the moment by -dt^2/2 g F_x, added back here. */
static void reaction_central(const ipc_real_t q_km1[9], const ipc_real_t q_k[9], const ipc_real_t q_kp1[9],
                             ipc_real_t dt, ipc_real_t g, ipc_real_t x_P, ipc_real_t R[3])
{
    ipc_real_t R1[3], R2[3];
    biped_full_ground_reaction_bd(q_km1, q_k, q_kp1, dt, x_P, IPC_REAL(0.0), R1);
    biped_full_ground_reaction_bd(q_kp1, q_k, q_km1, dt, x_P, IPC_REAL(0.0), R2);
    R[0] = R1[0];
    R[1] = R1[1];
    R[2] = IPC_REAL(0.5) * (R1[2] + R2[2]) + IPC_REAL(0.5) * dt * dt * g * R1[0];
}

/* One output row. */
static void write_row(FILE *f, const double *r, const ipc_real_t rg[4], const biped_comp_output_t *o1,
                      const biped_comp_output_t *o2, const ipc_real_t R0[3], const ipc_real_t R2[3])
{
    const double v[] = {
        r[C_T], r[C_STEP], r[C_K], r[C_STANCE], r[C_XZMP], r[C_FZ], r[C_DDZ],
        (double)rg[0], (double)rg[1], (double)rg[2], (double)rg[3],
        r[C_F0X], r[C_F0Z], r[C_F0T], r[C_F1X], r[C_F1Z], r[C_F1T],
        r[C_B0X], r[C_B0Z], r[C_B0T], r[C_A0X], r[C_A0Z], r[C_A0T],
        (double)o1->x_body_mdfd, r[C_A0Z], (double)o1->theta_body_mdfd,
        (double)o2->x_body_mdfd, r[C_A0Z], (double)o2->theta_body_mdfd,
        (double)R0[0], (double)R0[2], (double)R2[0], (double)R2[2],
        (double)o1->x_pend, (double)o1->v_pend, (double)o1->theta_wheel, (double)o1->omega_wheel,
        (double)o1->x_target, (double)o1->F_mdfd, (double)o1->M_mdfd, (double)o1->limited,
        (double)o2->x_pend, (double)o2->v_pend, (double)o2->theta_wheel, (double)o2->omega_wheel,
        (double)o2->x_target, (double)o2->F_mdfd, (double)o2->M_mdfd, (double)o2->M_err, (double)o2->limited,
    };
    const size_t nv = sizeof v / sizeof v[0];
    for (size_t c = 0; c < nv; ++c) {
        fprintf(f, c + 1 < nv ? "%.17g," : "%.17g\n", v[c]);
    }
}

/* The FF stage's input of one gait row: alpha_0's body, the target ZMP, F_z, z_pend'', the ranges
 * (biped_allowed_ranges: proportional to F_z, [0, 0] in flight) into rg, and the full model's reaction R0 = (F_x, F_z, M);
 * back [m] is subtracted from the row's x columns (gait_sample). */
static void ff_input(const gait_t *g, const double *r, double back, const ipc_real_t R0[3], ipc_real_t rg[4],
                     biped_comp_input_t *in)
{
    biped_allowed_ranges((ipc_real_t)r[C_FZ], (ipc_real_t)(r[C_XZMP] - back), (ipc_real_t)(r[C_SMIN] - back),
                         (ipc_real_t)(r[C_SMAX] - back), (ipc_real_t)g->key[K_WMU], (ipc_real_t)g->key[K_MARGIN], rg);
    in->x_zmp = (ipc_real_t)(r[C_XZMP] - back);
    in->F_z = (ipc_real_t)r[C_FZ];
    in->ddz_pend = (ipc_real_t)r[C_DDZ];
    in->x_body = (ipc_real_t)(r[C_A0X] - back);
    in->theta_body = (ipc_real_t)r[C_A0T];
    in->M_full = R0[2];
    in->F_full = R0[0];
    in->F_min = rg[0];
    in->F_max = rg[1];
    in->M_min = rg[2];
    in->M_max = rg[3];
}

/* The FF stage's cycle of sample j with the look-ahead (the gait's pose j+1 is known): alpha_0's
 * reaction at j by central differences (poses j-1, j, j+1 in a0[0..2]), this cycle's non-feedthrough
 * force (cfg.F_bias_current = 1).  Returns 0 or 1 (message printed). */
static int ff_cycle_lookahead(const gait_t *g, const char *gait_path, biped_comp_t *ff, const ipc_real_t *ddz,
                              ipc_real_t a0[3][9], int j, biped_comp_output_t *o1, ipc_real_t rg[4], ipc_real_t R0[3])
{
    double back;
    const double *r = gait_sample(g, j, &back);
    biped_comp_input_t in;
    if ((int)r[C_K] == 0 && biped_comp_plan(ff, ddz, g->n_step, ddz, g->n_step) != BIPED_OK) {
        fprintf(stderr, "sim_biped_run: %s: gait plan failed at sample %d\n", gait_path, j);
        return 1;
    }
    memmove(a0[0], a0[1], 2 * sizeof a0[0]);
    if (gait_pose(g, j + 1, NULL, a0[2]) != 0) {
        fprintf(stderr, "sim_biped_run: %s: alpha_0 out of the legs' reach at sample %d\n", gait_path, j + 1);
        return 1;
    }
    reaction_central(a0[0], a0[1], a0[2], ff->cfg.dt, (ipc_real_t)g->key[K_G], (ipc_real_t)(r[C_XZMP] - back), R0);
    ff_input(g, r, back, R0, rg, &in);
    if (biped_comp_step(ff, &in, o1) != BIPED_OK) {
        fprintf(stderr, "sim_biped_run: %s: FF step failed at sample %d\n", gait_path, j);
        return 1;
    }
    return 0;
}

/* The two stages with the one-sample look-ahead (docs/biped_running.md): the FF stage runs one
 * cycle ahead of the FB stage (central differences on alpha_0, F_bias_current = 1), the FB stage's
 * full model is evaluated with central differences on alpha_2's poses k-1, k and the predicted k+1
 * (biped_comp_pose_next on the FF stage's next output), cfg.fb_model = 1. */
static int run_lookahead(const gait_t *g, const char *gait_path, FILE *f, biped_comp_t *ff, biped_comp_t *fb,
                         int n_samples)
{
    ipc_real_t a0[3][9], a2_prev[9], ddz[BIPED_MAX_STEPS];
    biped_comp_output_t o1[2];
    ipc_real_t rg[2][4], R0[2][3];
    for (int i = 0; i < g->n_step; ++i) {
        ddz[i] = (ipc_real_t)gait_row(g, i)[C_DDZ];
    }
    if (gait_pose(g, -1, NULL, a0[1]) != 0 || gait_pose(g, 0, NULL, a0[2]) != 0) {
        fprintf(stderr, "sim_biped_run: %s: alpha_0 out of the legs' reach before the run\n", gait_path);
        return 1;
    }
    memcpy(a2_prev, a0[1], sizeof a2_prev);   /* the steady gait before the run: no perturbation yet */
    if (ff_cycle_lookahead(g, gait_path, ff, ddz, a0, 0, &o1[0], rg[0], R0[0]) != 0) {
        return 1;
    }
    for (int k = 0; k < n_samples; ++k) {
        const double *r = gait_row(g, k);
        const int c = k % 2, nx = (k + 1) % 2;
        biped_comp_input_t in;
        biped_comp_output_t o2;
        ipc_real_t body2[3], body2n[3], q2[9], q2n[9], R2[3];
        double back;
        const double *rn = gait_sample(g, k + 1, &back);
        if (ff_cycle_lookahead(g, gait_path, ff, ddz, a0, k + 1, &o1[nx], rg[nx], R0[nx]) != 0) {
            return 1;
        }
        if ((int)r[C_K] == 0 && biped_comp_plan(fb, ddz, g->n_step, ddz, g->n_step) != BIPED_OK) {
            fprintf(stderr, "sim_biped_run: %s: gait plan failed at sample %d\n", gait_path, k);
            return 1;
        }
        biped_comp_pose(fb, o1[c].x_body_mdfd, o1[c].theta_body_mdfd, &body2[0], &body2[2]);
        body2[1] = (ipc_real_t)r[C_A0Z];
        biped_comp_pose_next(fb, (ipc_real_t)r[C_DDZ], o1[nx].x_body_mdfd, o1[nx].theta_body_mdfd, &body2n[0],
                             &body2n[2]);
        body2n[1] = (ipc_real_t)rn[C_A0Z];
        if (gait_pose(g, k, body2, q2) != 0 || gait_pose(g, k + 1, body2n, q2n) != 0) {
            fprintf(stderr, "sim_biped_run: %s: alpha_2 out of the legs' reach at sample %d\n", gait_path, k);
            return 1;
        }
        reaction_central(a2_prev, q2, q2n, fb->cfg.dt, (ipc_real_t)g->key[K_G], (ipc_real_t)r[C_XZMP], R2);
        in.x_zmp = (ipc_real_t)r[C_XZMP];
        in.F_z = (ipc_real_t)r[C_FZ];
        in.ddz_pend = (ipc_real_t)r[C_DDZ];
        in.x_body = o1[c].x_body_mdfd;
        in.theta_body = o1[c].theta_body_mdfd;
        in.M_full = R2[2];
        in.F_full = R2[0];
        in.F_min = rg[c][0];
        in.F_max = rg[c][1];
        in.M_min = rg[c][2];
        in.M_max = rg[c][3];
        if (biped_comp_step(fb, &in, &o2) != BIPED_OK) {
            fprintf(stderr, "sim_biped_run: %s: FB step failed at sample %d\n", gait_path, k);
            return 1;
        }
        memcpy(a2_prev, q2, sizeof a2_prev);
        write_row(f, r, rg[c], &o1[c], &o2, R0[c], R2);
    }
    return 0;
}

static int run_gait(const char *gait_path, const char *path, double K_M, int n_samples, int lookahead, int ff_lqr,
                    double fb_K_int)
{
    gait_t g;
    biped_comp_config_t cfg, cfg_ff;
    biped_comp_t ff, fb;
    ipc_real_t a0[3][9], a2[3][9];       /* q of [0] now, [1] one sample earlier, [2] two earlier */
    ipc_real_t ddz[BIPED_MAX_STEPS];
    char tmp[4096];
    FILE *f;
    int rc = gait_read(gait_path, &g);
    if (rc != 0) {
        free(g.v);
        return rc;
    }
    if (!gait_robot_matches(&g)) {
        fprintf(stderr, "error: %s: the gait's robot (m_total %g kg) is not the emitted full model's (%g kg); "
                        "regenerate the gait\n", gait_path, g.key[K_MTOTAL], (double)BIPED_FULL_M_TOTAL);
        free(g.v);
        return 2;
    }
    biped_comp_default_config(&cfg);
    /* the gait carries the full model's constants and the gains it was made for */
    cfg.m_pend = (ipc_real_t)g.key[K_MPEND];
    cfg.h = (ipc_real_t)g.key[K_H];
    cfg.g = (ipc_real_t)g.key[K_G];
    cfg.I_wheel = (ipc_real_t)g.key[K_IWHEEL];
    cfg.C_wheel = (ipc_real_t)g.key[K_CWHEEL];
    cfg.dt = (ipc_real_t)g.key[K_DT];
    cfg.T_conv = (ipc_real_t)g.key[K_TCONV];
    cfg.T_target = (ipc_real_t)g.key[K_TTARGET];
    cfg.kp_wheel = (ipc_real_t)(g.key[K_IWHEEL] * g.key[K_WOMEGA] * g.key[K_WOMEGA]);
    cfg.kd_wheel = (ipc_real_t)(2.0 * g.key[K_WZETA] * g.key[K_IWHEEL] * g.key[K_WOMEGA]);
    cfg.K_M = (ipc_real_t)(K_M >= 0.0 ? K_M : g.key[K_KM]);
    cfg.F_bias_current = lookahead ? 1 : (int32_t)g.key[K_FBIAS];
    cfg.fb_model = lookahead ? 1 : 0;
    cfg_ff = cfg;
    cfg_ff.stab_lqr = ff_lqr;
    cfg.K_int = (ipc_real_t)(lookahead ? fb_K_int : 0.0);   /* the FB stage's PI on x_pend - x_target */
    if (biped_comp_init(&ff, BIPED_MODE_FF, &cfg_ff) != BIPED_OK || biped_comp_init(&fb, BIPED_MODE_FB, &cfg) != BIPED_OK) {
        fprintf(stderr, "error: %s: the header's constants and gains are not a valid configuration\n", gait_path);
        free(g.v);
        return 2;
    }
    for (int i = 0; i < g.n_step; ++i) {
        ddz[i] = (ipc_real_t)gait_row(&g, i)[C_DDZ];
    }
    if (n_samples <= 0 || n_samples > g.n) {
        n_samples = g.n;
    }
    if ((size_t)snprintf(tmp, sizeof tmp, "%s.tmp", path) >= sizeof tmp || (f = fopen(tmp, "w")) == NULL) {
        fprintf(stderr, "sim_biped_run: cannot write %s\n", path);
        free(g.v);
        return 1;
    }
    for (int i = 0; i < g.n_header; ++i) {
        fprintf(f, "%s\n", g.header[i]);
    }
    fprintf(f, "# K_M_used = %.17g\n# lookahead = %d\n# ff_stab = %s\n", (double)cfg.K_M, lookahead, ff_lqr ? "lqr" : "paper");
    if (lookahead) {
        fprintf(f, "# fb_K_int = %.17g\n", (double)cfg.K_int);
    }
    fprintf(f, "# samples = %d\n%s\n", n_samples, RUN_COLUMNS);
    rc = 0;
    if (lookahead) {
        rc = run_lookahead(&g, gait_path, f, &ff, &fb, n_samples);
        n_samples = 0;   /* done */
    } else if (gait_pose(&g, -2, NULL, a0[1]) != 0 || gait_pose(&g, -1, NULL, a0[0]) != 0) {
        fprintf(stderr, "sim_biped_run: %s: alpha_0 out of the legs' reach before the run\n", gait_path);
        rc = 1;
    }
    memcpy(a2, a0, sizeof a2);
    for (int k = 0; k < n_samples && rc == 0; ++k) {
        const double *r = gait_row(&g, k);
        biped_comp_input_t in;
        biped_comp_output_t o1, o2;
        ipc_real_t rg[4], R0[3], R2[3], body2[3];
        if ((int)r[C_K] == 0
            && (biped_comp_plan(&ff, ddz, g.n_step, ddz, g.n_step) != BIPED_OK
                || biped_comp_plan(&fb, ddz, g.n_step, ddz, g.n_step) != BIPED_OK)) {
            fprintf(stderr, "sim_biped_run: %s: gait plan failed at sample %d\n", gait_path, k);
            rc = 1;
            break;
        }
        memmove(a0[1], a0[0], 2 * sizeof a0[0]);
        if (gait_pose(&g, k, NULL, a0[0]) != 0) {
            fprintf(stderr, "sim_biped_run: %s: alpha_0 out of the legs' reach at sample %d\n", gait_path, k);
            rc = 1;
            break;
        }
        biped_full_ground_reaction_bd(a0[2], a0[1], a0[0], cfg.dt, (ipc_real_t)r[C_XZMP], IPC_REAL(0.0), R0);
        ff_input(&g, r, 0.0, R0, rg, &in);
        if (biped_comp_step(&ff, &in, &o1) != BIPED_OK) {
            fprintf(stderr, "sim_biped_run: %s: FF step failed at sample %d\n", gait_path, k);
            rc = 1;
            break;
        }
        /* FB stage: the full model of its own modified pose (alpha_2), Sec. 4.5 */
        biped_comp_pose(&fb, o1.x_body_mdfd, o1.theta_body_mdfd, &body2[0], &body2[2]);
        body2[1] = (ipc_real_t)r[C_A0Z];
        memmove(a2[1], a2[0], 2 * sizeof a2[0]);
        if (gait_pose(&g, k, body2, a2[0]) != 0) {
            fprintf(stderr, "sim_biped_run: %s: alpha_2 out of the legs' reach at sample %d\n", gait_path, k);
            rc = 1;
            break;
        }
        biped_full_ground_reaction_bd(a2[2], a2[1], a2[0], cfg.dt, (ipc_real_t)r[C_XZMP], IPC_REAL(0.0), R2);
        in.x_body = o1.x_body_mdfd;
        in.theta_body = o1.theta_body_mdfd;
        in.M_full = R2[2];
        in.F_full = R2[0];
        if (biped_comp_step(&fb, &in, &o2) != BIPED_OK) {
            fprintf(stderr, "sim_biped_run: %s: FB step failed at sample %d\n", gait_path, k);
            rc = 1;
            break;
        }
        write_row(f, r, rg, &o1, &o2, R0, R2);
    }
    free(g.v);
    if (fclose(f) != 0 || (rc == 0 && rename(tmp, path) != 0)) {
        fprintf(stderr, "sim_biped_run: cannot write %s\n", path);
        rc = 1;
    }
    if (rc != 0) {
        remove(tmp);
    }
    return rc;
}

static const char *const BOOL01[] = { "0", "1", NULL };
static const char *const FF_STABS[] = { "paper", "lqr", NULL };

typedef struct {
    const char *path, *gait;
    double K_M, fb_K_int;
    long long n_samples;          /* 0: all */
    int lookahead, ff_stab;       /* ff_stab -1: by --lookahead (main) */
} args_t;

/* Parse the command line into *a: CLI_OK, CLI_HELP or CLI_ERROR (cli_parse.h). */
static int parse_args(const cli_t *cli, int argc, char **argv, args_t *a)
{
    const cli_option_t opts[] = {
        { .name = "--gait", .metavar = "GAIT.csv", .help = "the gait file of derive/biped/gait.py (docs/biped_running.md)",
          .string = &a->gait, .required = 1 },
        { .name = "--out", .metavar = "RUN.csv", .help = "the output (written as RUN.csv.tmp, renamed at the end)",
          .string = &a->path, .required = 1 },
        { .name = "--K_M", .metavar = "K", .help = "FB integral gain of Takenaka (20) (default: the gait's K_M; the range of "
          "control.K_M in params/biped.toml)", .unit = "1/s", .lo = 0.0, .hi = 1e9, .real = &a->K_M },
        { .name = "--samples", .metavar = "N", .help = "run the first N samples (all when the gait has fewer; default all)",
          .unit = "-", .lo = 1.0, .hi = (double)GAIT_MAX_ROWS, .integer = &a->n_samples },
        { .name = "--lookahead", .metavar = "0|1", .help = "1: the look-ahead loop (docs/biped_running.md); 0: the paper's",
          .choices = BOOL01, .index = &a->lookahead },
        { .name = "--ff-stab", .metavar = "paper|lqr", .help = "the FF stage's stabilization: (43)-(44) and the flywheel "
          "PD, or the LQR of params/biped.toml [lqr] (default: lqr for --lookahead 1 when lqr.ff_lookahead = 1, else "
          "paper)", .choices = FF_STABS, .index = &a->ff_stab },
        { .name = "--fb-K-int", .metavar = "K", .help = "with --lookahead 1: the FB stage's PI gain cfg.K_int (0: the PD "
          "alone; the range of control.fb_K_int)", .unit = "1/s", .lo = 0.0, .hi = 1e9, .real = &a->fb_K_int },
    };
    return cli_parse(cli, "--gait GAIT.csv --out RUN.csv [--K_M K] [--samples N] [--lookahead 0|1] "
                     "[--ff-stab paper|lqr] [--fb-K-int K]", opts, (int)(sizeof opts / sizeof opts[0]), argc, argv);
}

int main(int argc, char **argv)
{
    const cli_t cli = { "sim_biped_run", NULL, NULL };
    args_t a = { NULL, NULL, -1.0, (double)BIPED_FB_K_INT, 0, 0, -1 };   /* K_M -1: the gait's */
    const int rc = parse_args(&cli, argc, argv, &a);
    if (rc != CLI_OK || a.gait == NULL || a.path == NULL) {   /* both required: set on CLI_OK */
        return rc == CLI_HELP ? 0 : CLI_EXIT_USAGE;
    }
    if (a.ff_stab < 0) {
        a.ff_stab = a.lookahead && BIPED_LQR_FF_LOOKAHEAD;
    }
    return run_gait(a.gait, a.path, a.K_M, (int)a.n_samples, a.lookahead, a.ff_stab, a.fb_K_int);
}
