/*
 * mc_wip: Monte Carlo study of the WIP stand-up (issue 10 part 4), seeded and
 * reproducible.  Each run draws a robot that is not the model and runs one
 * controller on it; the spreads are params/wip.toml [realism] (generated
 * wip_limits.h, WIP_REALISM_*):
 *   - each physical parameter of Kimura Table 2 that the robot can get wrong
 *     (M_g, m_w, l_g, I_yy, I_wa, I_ra, c_w) off by a uniform factor in
 *     [1 - param_spread, 1 + param_spread];
 *   - a motor torque lag (electrical time constant) uniform in
 *     motor_lag [1 - motor_lag_spread, 1 + motor_lag_spread];
 *   - a gyro bias uniform in [-gyro_bias, gyro_bias] and gyro_noise rms white noise;
 *   - the floor: the wheel slips beyond |F_t| = mu F_n (mu = limits.mu, WIP_LIMIT_MU);
 *     the motors' voltage limit (back-EMF at their speed);
 *   - encoder quantization and torque saturation as always (wip_plant.c, controller).
 * Controllers: "paper" = Kimura's (order 6, psi-only feedback, reference held
 * after t_f); "ours" = the state machine (seat 0.5 s, exact stop, theta_w
 * feedback during the stand-up (wip_tvlqr.h), LQR + Kalman balancing, limits
 * checked at init).  Success, judged 1 s after t_f: |psi| < 2 deg, |theta_w'| <
 * 0.5 rad/s, no fault, the wheel slid at most slip_max (5 mm).  The peak
 * friction ratio |F_t| / F_n (at most mu: beyond, the wheel slides) and the
 * peak slip are reported.
 *
 *   mc_wip --controller paper|ours --first SEED --count N [--psi0 RAD] [--tf S] [--mu MU] [--help]
 *
 *   --controller      paper or ours (above)
 *   --first SEED      seed of the first run, 1 .. 2^32 - 1; run r has seed SEED + r
 *   --count N         number of runs, 0 .. 2^32 - SEED (the last seed is at most 2^32 - 1)
 *   --psi0 RAD        seated angle psi_0 [rad], |psi_0| <= WIP_PSI_DOMAIN (default -0.349)
 *   --tf S            stand-up time t_f [s], WIP_PERIOD .. WIP_T_F_MAX (default 0.5)
 *   --mu MU           floor friction coefficient [-], 0 .. 10 (default limits.mu, WIP_LIMIT_MU; 0: no slip model)
 * (mc_wip --help prints them from the option table, runtime_c/common/cli_parse.h.)
 * Prints a CSV (named columns, SI units) on stdout, one row per run.  Exit 0; 2 for a bad command line (one
 * line on stderr naming the option, the value and what is allowed; nothing on stdout).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_parse.h"
#include "wip_limits.h"
#include "wip_plant_model.h"
#include "wip_standup.h"

typedef struct {
    const wip_plant_model_t *model;
    ipc_real_t t_f_abs;          /* time of t_f since power-on [s] */
    ipc_real_t theta_tf;         /* true theta_w at t_f */
    ipc_real_t slip_tf;          /* slip at t_f [m] (the floor position is r_w theta_w + slip) */
    int have_tf;
    ipc_real_t psi_eval, dth_eval, drift;
    int fault;
    ipc_real_t peak_tau, peak_friction;
} metrics_t;

static uint32_t next_u32(uint32_t *s)
{
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

static double uniform(uint32_t *s, double lo, double hi)
{
    return lo + (hi - lo) * (double)(next_u32(s) >> 8) / 16777216.0;
}

static void sink(void *user, const wip_standup_sample_t *s)
{
    metrics_t *m = (metrics_t *)user;
    const ipc_real_t t = s->t;
    if (IPC_FABS(s->out.tau_w) > m->peak_tau) {
        m->peak_tau = IPC_FABS(s->out.tau_w);
    }
    if (!m->have_tf && t >= m->t_f_abs) {
        m->theta_tf = s->x.q[1];
        m->slip_tf = m->model->slip;
        m->have_tf = 1;
    }
    if (m->have_tf) {
        m->psi_eval = s->x.q[0];
        m->dth_eval = s->x.dq[1];
        m->drift = (s->x.q[1] - m->theta_tf) * m->model->params.r_w + m->model->slip - m->slip_tf;
    }
    if (s->out.status != WIP_OK) {
        m->fault = 1;
    }
}

typedef struct {
    int controller_i;             /* 0: paper, 1: ours */
    long long first, count;
    double psi0, tf, mu;
} args_t;

/* Parse the command line into *a: CLI_OK, CLI_HELP or CLI_ERROR (cli_parse.h). */
static int parse_args(const cli_t *cli, int argc, char **argv, args_t *a)
{
    const char *const controllers[] = { "paper", "ours", NULL };   /* automatic: no writable data (relocations) */
    const cli_option_t opts[] = {
        { .name = "--controller", .metavar = "paper|ours", .help = "Kimura's controller or the state machine",
          .choices = controllers, .index = &a->controller_i, .required = 1 },
        { .name = "--first", .metavar = "SEED", .help = "seed of the first run (run r: SEED + r)", .unit = "-",
          .lo = 1.0, .hi = 4294967295.0, .integer = &a->first, .required = 1 },
        { .name = "--count", .metavar = "N", .help = "number of runs (SEED + N - 1 <= 4294967295)", .unit = "-",
          .lo = 0.0, .hi = 4294967295.0, .integer = &a->count, .required = 1 },
        { .name = "--psi0", .metavar = "RAD", .help = "seated angle psi_0 (|psi_0| <= WIP_PSI_DOMAIN)", .unit = "rad",
          .lo = -(double)WIP_PSI_DOMAIN, .hi = (double)WIP_PSI_DOMAIN, .real = &a->psi0 },
        { .name = "--tf", .metavar = "S", .help = "stand-up time t_f (WIP_PERIOD .. WIP_T_F_MAX)", .unit = "s",
          .lo = (double)WIP_PERIOD, .hi = (double)WIP_T_F_MAX, .real = &a->tf },
        { .name = "--mu", .metavar = "MU", .help = "floor friction coefficient (default limits.mu, WIP_LIMIT_MU; "
          "0: no slip model)", .unit = "-", .lo = 0.0, .hi = 10.0, .real = &a->mu },
    };
    return cli_parse(cli, "--controller paper|ours --first SEED --count N [--psi0 RAD] [--tf S] [--mu MU]", opts,
                     (int)(sizeof opts / sizeof opts[0]), argc, argv);
}

int main(int argc, char **argv)
{
    const cli_t cli = { "mc_wip", NULL, NULL };
    args_t a = { 0, 1, 0, -0.349, 0.5, (double)WIP_LIMIT_MU };
    const int rc = parse_args(&cli, argc, argv, &a);
    if (rc != CLI_OK) {
        return rc == CLI_HELP ? 0 : CLI_EXIT_USAGE;
    }
    if (a.count > 0 && a.first - 1 + a.count > 4294967295LL) {   /* the seeds are uint32 */
        char v[32];
        snprintf(v, sizeof v, "%lld", a.count);
        cli_bad_value(&cli, "--count", v, "the last seed --first + N - 1 exceeds 4294967295",
                      "N <= 4294967296 - --first");
        return CLI_EXIT_USAGE;
    }
    const long long first = a.first, count = a.count;
    const double psi0 = a.psi0, tf = a.tf, mu = a.mu;
    const char *controller = a.controller_i == 1 ? "ours" : "paper";
    const int ours = strcmp(controller, "ours") == 0;
    const double seat = 0.5;
    printf("seed,controller,success,fault,psi_eval_rad,dtheta_w_eval_rad_s,drift_m,peak_tau_Nm,peak_friction_ratio,"
           "peak_slip_m,scale_M_g,scale_l_g,scale_I_yy,scale_c_w,motor_lag_s,gyro_bias_rad_s\n");
    const double spread = (double)WIP_REALISM_PARAM_SPREAD, lag0 = (double)WIP_REALISM_MOTOR_LAG;
    const double lag_spread = (double)WIP_REALISM_MOTOR_LAG_SPREAD, bias_max = (double)WIP_REALISM_GYRO_BIAS;
    for (long long r = 0; r < count; ++r) {
        const long long seed = first + r;                  /* in [1, 2^32 - 1] (checked above) */
        uint32_t rng = ((uint32_t)seed * 2654435761u) ^ 0x9e3779b9u;
        for (int i = 0; i < 4; ++i) {
            (void)next_u32(&rng);
        }
        wip_model_params_t mp = WIP_MODEL_PARAMS_DEFAULT;
        const double lo = 1.0 - spread, hi = 1.0 + spread;
        const double sM = uniform(&rng, lo, hi), sm = uniform(&rng, lo, hi), sl = uniform(&rng, lo, hi);
        const double sI = uniform(&rng, lo, hi), sIw = uniform(&rng, lo, hi), sIr = uniform(&rng, lo, hi);
        const double sc = uniform(&rng, lo, hi);
        const double lag = lag0 * uniform(&rng, 1.0 - lag_spread, 1.0 + lag_spread);
        const double bias = uniform(&rng, -bias_max, bias_max);
        mp.M_g *= (ipc_real_t)sM;
        mp.m_w *= (ipc_real_t)sm;
        mp.l_g *= (ipc_real_t)sl;
        mp.I_yy *= (ipc_real_t)sI;
        mp.I_wa *= (ipc_real_t)sIw;
        mp.I_ra *= (ipc_real_t)sIr;
        mp.c_w *= (ipc_real_t)sc;
        wip_plant_model_t model;
        wip_plant_model_init(&model, &mp, (ipc_real_t)lag);
        wip_plant_model_set_seat(&model, ours);
        wip_plant_model_set_gyro(&model, (ipc_real_t)bias, WIP_REALISM_GYRO_NOISE, (uint32_t)seed);
        wip_plant_model_set_floor(&model, (ipc_real_t)mu, 1);
        const wip_plant_ops_t ops = wip_plant_model_ops(&model);
        const wip_controller_config_t cfg = { .psi_seat = (ipc_real_t)psi0, .t_f = (ipc_real_t)tf,
                                              .trajectory = ours ? WIP_TRAJECTORY_EXACT : 6,
                                              .machine = ours, .seat_time = (ipc_real_t)seat,
                                              .check_limits = ours, .tvlqr = ours };
        metrics_t m;
        memset(&m, 0, sizeof m);
        m.model = &model;
        m.t_f_abs = (ipc_real_t)((ours ? seat : 0.0) + tf);
        const ipc_real_t t_end = m.t_f_abs + IPC_REAL(1.0);
        const int st = wip_standup_run_config(&ops, &cfg, t_end, sink, &m);
        m.fault |= st != WIP_OK;
        const int success = !m.fault && IPC_FABS(m.psi_eval) < IPC_REAL(0.034906585) &&
                            IPC_FABS(m.dth_eval) < IPC_REAL(0.5) && model.peak_slip <= WIP_REALISM_SLIP_MAX;
        printf("%lld,%s,%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f\n", seed, controller, success,
               m.fault, (double)m.psi_eval, (double)m.dth_eval, (double)m.drift, (double)m.peak_tau,
               (double)model.peak_friction, (double)model.peak_slip, sM, sl, sI, sc, lag, bias);
    }
    return 0;
}
