/*
 * sim_wip: compiled closed-loop simulation of the WIP stand-up.
 *
 *   sim_wip [--psi0 RAD] [--tf S] [--order 5|6|exact] [--t-end S] [--out FILE.csv]
 *           [--scale NAME=FACTOR]... [--motor-lag S] [--machine 0|1] [--seat S]
 *           [--gyro-bias RAD_S] [--gyro-noise RAD_S] [--seed N] [--push T,DPSI]
 *           [--tvlqr 0|1] [--check-limits 0|1] [--mu MU] [--voltage-limit 0|1] [--help]
 *
 * Options, units and ranges (sim_wip --help prints them from the option table below, with the defaults):
 *   --psi0 RAD         seated angle psi_0 [rad], |psi_0| <= WIP_PSI_DOMAIN
 *   --tf S             stand-up time t_f [s], WIP_PERIOD .. WIP_T_F_MAX
 *   --order            5 (Kimura (22)), 6 ((27)) or exact (the stop family with theta_w'(t_f) = 0 on the
 *                      nonlinear model, wip_stop.h, issue 10)
 *   --t-end S          simulated time [s], 0 .. WIP_STANDUP_T_END_MAX
 *   --out FILE.csv     output (default sim_wip.csv), written as FILE.csv.tmp and renamed at the end
 *   --scale NAME=FACTOR  a parameter of Kimura Table 2 (M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g)
 *                      of the true robot is FACTOR (0.001 .. 1000) times the one the controller was generated
 *                      with (wip_plant_model.h); repeatable (the factors multiply); the robot must stay in
 *                      the ranges wip_model_prepare checks
 *   --motor-lag S      first-order motor torque lag [s]: 0 (none) or WIP_DT_PLANT .. 1
 *   --machine 0|1      1: the state machine (wip_controller.h): SITTING on a seat for --seat seconds, STANDING_UP,
 *                      BALANCING, FAULT; t in the CSV counts from power-on
 *   --seat S           time on the seat [s], WIP_PERIOD .. 10 (default 0.5)
 *   --gyro-bias RAD_S, --gyro-noise RAD_S  gyro bias and white noise [rad/s, rms], within the gyro's full scale
 *                      32767 WIP_GYRO_LSB (noise >= 0); --seed N (1 .. 2^32 - 1) the noise's seed
 *   --push T,DPSI      psi' jumps by DPSI [rad/s] (within the gyro's full scale) at T [s] (0 .. WIP_STANDUP_T_END_MAX)
 *   --tvlqr 0|1        1: theta_w feedback during the stand-up (gain-scheduled LQR, wip_tvlqr.h); needs --order exact
 *   --check-limits 0|1 1: the controller rejects a request beyond the robot's limits (wip_controller_limits;
 *                      exit 1 with the binding limit)
 *   --mu MU            floor friction: the wheel slips beyond |F_t| = MU F_n (column slip), 0 .. 10; 0: no slip model
 *   --voltage-limit 0|1  1: the motors give only the torque +-(V_supply - V_bias) drives at their speed
 * --scale, --motor-lag, --gyro-*, --push, --mu and --voltage-limit (given at all) and --machine 1 run the
 * controller on a plant that is not its model (wip_plant_model.h).
 * Defaults: the paper's simulation case (psi_0 = -0.349 rad, t_f = 0.5 s, order 6, 1.5 s).  Writes one CSV row
 * per control instant, named columns (signs and angles as Kimura's, wip_controller.h), units:
 *   t [s] (from power-on with --machine 1); psi, theta_w [rad], dpsi, dtheta_w [rad/s]: the true plant;
 *   psi_est, theta_w_est [rad], dpsi_est, dtheta_w_est [rad/s]: the controller's estimates (wip_controller_t);
 *   psi_ref [rad], dpsi_ref [rad/s], ddpsi_ref [rad/s^2], theta_w_ref [rad], dtheta_w_ref [rad/s]: the reference;
 *   tau_w, tau_w_unsat [N m]: wheel torque (both wheels) commanded after / before saturation;
 *   v_left_a, v_left_b, v_right_a, v_right_b [V]: motor voltages; energy [J]: T + U of the plant;
 *   status [-]: WIP_OK (0) or the WIP_ERR_* of the step; tau_act [N m]: the torque acting (after the motor lag);
 *   state [-]: WIP_STATE_*; fault [-]: WIP_FAULT_* bits; slip [m]: x - r_w theta_w, how far the wheel slid
 *   (0 on the nominal plant).
 * Exit 0 on success; 1 when the run fails (the status named; no output file); 2 for a bad command line: one
 * line on stderr naming the option, the value and what is allowed (runtime_c/common/cli_parse.h), nothing
 * written.
 */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_parse.h"
#include "wip_plant_model.h"
#include "wip_standup.h"

/* The CSV header; units and meaning of every column: docs/csv.md (a reader convention: do not rename). */
static const char *const COLUMNS =
    "t,psi,dpsi,theta_w,dtheta_w,psi_est,dpsi_est,theta_w_est,dtheta_w_est,"
    "psi_ref,dpsi_ref,ddpsi_ref,theta_w_ref,dtheta_w_ref,tau_w,tau_w_unsat,"
    "v_left_a,v_left_b,v_right_a,v_right_b,energy,status,tau_act,state,fault,slip";

typedef struct {
    FILE *f;
    const wip_plant_model_t *model;    /* NULL: the nominal plant (no slip) */
} sink_t;

static void write_row(void *user, const wip_standup_sample_t *s)
{
    const sink_t *sk = (const sink_t *)user;
    FILE *f = sk->f;
    const double v[] = {
        (double)s->t, (double)s->x.q[0], (double)s->x.dq[0], (double)s->x.q[1], (double)s->x.dq[1],
        (double)s->ctl.psi, (double)s->ctl.dpsi, (double)s->ctl.theta_w, (double)s->ctl.dtheta_w,
        (double)s->out.psi_ref[0], (double)s->out.psi_ref[1], (double)s->out.psi_ref[2],
        (double)s->out.theta_w_ref[0], (double)s->out.theta_w_ref[1],
        (double)s->out.tau_w, (double)s->out.tau_w_unsat,
        (double)s->out.voltage[0], (double)s->out.voltage[1], (double)s->out.voltage[2], (double)s->out.voltage[3],
        (double)s->energy,
    };
    for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
        fprintf(f, "%.17g,", v[i]);
    }
    fprintf(f, "%d,%.17g,%d,%d,%.17g\n", s->out.status, (double)s->tau_act, s->ctl.state, s->ctl.fault,
            sk->model != NULL ? (double)sk->model->slip : 0.0);
}

#define GYRO_FULL_SCALE (32767.0 * (double)WIP_GYRO_LSB)   /* rad/s, the largest rate the int16 gyro reads */
#define MOTOR_LAG_MAX 1.0                                     /* s: a motor's L/R is milliseconds */
#define SCALE_MIN 1e-3
#define SCALE_MAX 1e3

static const char *const SCALE_ALLOWED =
    "--scale NAME=FACTOR, NAME one of M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g (Kimura Table 2), FACTOR a number "
    "in [0.001, 1000], the robot within the ranges of derive/wip/params.py PLANT (wip_model_prepare)";

/* --scale NAME=FACTOR: multiply one true parameter of the plant (repeated: the factors multiply). */
static int parse_scale(const cli_t *cli, const char *opt, const char *spec, void *ctx)
{
    wip_model_params_t *mp = (wip_model_params_t *)ctx;
    struct { const char *name; ipc_real_t *field; } fields[] = {
        { "M_g", &mp->M_g }, { "m_w", &mp->m_w }, { "l_g", &mp->l_g }, { "r_w", &mp->r_w },
        { "I_yy", &mp->I_yy }, { "I_wa", &mp->I_wa }, { "I_ra", &mp->I_ra }, { "gamma", &mp->gamma },
        { "c_w", &mp->c_w }, { "g", &mp->g },
    };
    const char *eq = strchr(spec, '=');
    char *end = NULL;
    double factor;
    size_t k;
    if (eq == NULL) {
        return cli_bad_value(cli, opt, spec, "no '=' in it", SCALE_ALLOWED);
    }
    for (k = 0; k < sizeof fields / sizeof fields[0]; ++k) {
        if (strlen(fields[k].name) == (size_t)(eq - spec) && strncmp(fields[k].name, spec, (size_t)(eq - spec)) == 0) {
            break;
        }
    }
    if (k == sizeof fields / sizeof fields[0]) {
        return cli_bad_value(cli, opt, spec, "unknown NAME", SCALE_ALLOWED);
    }
    errno = 0;
    factor = eq[1] != '\0' && !isspace((unsigned char)eq[1]) ? strtod(eq + 1, &end) : 0.0;
    if (end == NULL || end == eq + 1 || *end != '\0' || errno == ERANGE || !(factor >= SCALE_MIN && factor <= SCALE_MAX)) {
        return cli_bad_value(cli, opt, spec, "FACTOR is not a number in [0.001, 1000]", SCALE_ALLOWED);
    }
    *fields[k].field *= (ipc_real_t)factor;
    {
        wip_model_t checked;
        if (wip_model_prepare(mp, &checked) != WIP_OK) {   /* the plant model prepares it once, too */
            return cli_bad_value(cli, opt, spec, "the robot leaves the ranges of Kimura Table 2", SCALE_ALLOWED);
        }
    }
    return 1;
}

typedef struct {
    double t, dpsi;
} push_t;

/* The command line's settings (defaults: the paper's simulation case). */
typedef struct {
    double psi0, tf, t_end, motor_lag, seat_time, gyro_bias, gyro_noise, mu;
    const char *out;
    wip_model_params_t truth;     /* the true robot (--scale) */
    push_t push;                  /* t < 0: none */
    long long seed;
    int order_i;                  /* index in ORDERS */
    int machine, tvlqr, check_limits, voltage_limit;
    int mismatch;                 /* a robot that is not the model: --scale, --motor-lag, --gyro-*, --push, --mu,
                                     --voltage-limit given */
    char motor_lag_allowed[128], push_allowed[200];
} args_t;

/* --motor-lag S: 0 (none) or at least one plant step (a shorter lag is none in the plant model: refused). */
static int parse_motor_lag(const cli_t *cli, const char *opt, const char *text, void *ctx)
{
    args_t *a = (args_t *)ctx;
    double v;
    if (!cli_real(cli, opt, text, 0.0, MOTOR_LAG_MAX, "s", &v)) {
        return 0;
    }
    if (v > 0.0 && v < (double)WIP_DT_PLANT) {
        return cli_bad_value(cli, opt, text, "shorter than the plant step WIP_DT_PLANT", a->motor_lag_allowed);
    }
    a->motor_lag = v;
    return 1;
}

/* --push T,DPSI */
static int parse_push(const cli_t *cli, const char *opt, const char *text, void *ctx)
{
    args_t *a = (args_t *)ctx;
    char buf[128];
    const char *comma = strchr(text, ',');
    size_t n = comma != NULL ? (size_t)(comma - text) : 0u;
    if (comma == NULL || n >= sizeof buf) {
        return cli_bad_value(cli, opt, text, "not T,DPSI", a->push_allowed);
    }
    memcpy(buf, text, n);
    buf[n] = '\0';
    return cli_real(cli, "--push T", buf, 0.0, (double)WIP_STANDUP_T_END_MAX, "s", &a->push.t)
           && cli_real(cli, "--push DPSI", comma + 1, -GYRO_FULL_SCALE, GYRO_FULL_SCALE, "rad/s", &a->push.dpsi);
}

static const char *const ORDERS[] = { "5", "6", "exact", NULL };
static const char *const BOOL01[] = { "0", "1", NULL };

/* Parse the command line into *a: CLI_OK, CLI_HELP or CLI_ERROR (cli_parse.h). */
static int parse_args(const cli_t *cli, int argc, char **argv, args_t *a)
{
    const cli_option_t opts[] = {
        { .name = "--psi0", .metavar = "RAD", .help = "seated angle psi_0 (|psi_0| <= WIP_PSI_DOMAIN)", .unit = "rad",
          .lo = -(double)WIP_PSI_DOMAIN, .hi = (double)WIP_PSI_DOMAIN, .real = &a->psi0 },
        { .name = "--tf", .metavar = "S", .help = "stand-up time t_f (WIP_PERIOD .. WIP_T_F_MAX)", .unit = "s",
          .lo = (double)WIP_PERIOD, .hi = (double)WIP_T_F_MAX, .real = &a->tf },
        { .name = "--order", .metavar = "5|6|exact", .help = "trajectory: Kimura (22), (27), or the stop family with "
          "theta_w'(t_f) = 0 (wip_stop.h)", .choices = ORDERS, .index = &a->order_i },
        { .name = "--t-end", .metavar = "S", .help = "simulated time (from power-on with --machine 1)", .unit = "s",
          .lo = 0.0, .hi = (double)WIP_STANDUP_T_END_MAX, .real = &a->t_end },
        { .name = "--out", .metavar = "FILE.csv", .help = "the CSV (written as FILE.csv.tmp, renamed at the end)",
          .string = &a->out },
        { .name = "--scale", .metavar = "NAME=FACTOR", .help = "the true robot's NAME is FACTOR times the model's "
          "(repeatable)", .custom = parse_scale, .ctx = &a->truth, .given = &a->mismatch, .allowed = SCALE_ALLOWED },
        { .name = "--motor-lag", .metavar = "S", .help = "first-order motor torque lag of the true robot (default 0)",
          .custom = parse_motor_lag, .ctx = a, .given = &a->mismatch, .allowed = a->motor_lag_allowed },
        { .name = "--machine", .metavar = "0|1", .help = "1: the state machine (SITTING on a seat, STANDING_UP, "
          "BALANCING, FAULT)", .choices = BOOL01, .index = &a->machine },
        { .name = "--seat", .metavar = "S", .help = "time on the seat with --machine 1", .unit = "s",
          .lo = (double)WIP_PERIOD, .hi = 10.0, .real = &a->seat_time },
        { .name = "--gyro-bias", .metavar = "RAD_S", .help = "gyro bias (within the gyro's full scale)", .unit = "rad/s",
          .lo = -GYRO_FULL_SCALE, .hi = GYRO_FULL_SCALE, .real = &a->gyro_bias, .given = &a->mismatch },
        { .name = "--gyro-noise", .metavar = "RAD_S", .help = "gyro white noise, rms per reading", .unit = "rad/s",
          .lo = 0.0, .hi = GYRO_FULL_SCALE, .real = &a->gyro_noise, .given = &a->mismatch },
        { .name = "--seed", .metavar = "N", .help = "seed of the gyro noise (uint32, not 0)", .unit = "-",
          .lo = 1.0, .hi = 4294967295.0, .integer = &a->seed },
        { .name = "--push", .metavar = "T,DPSI", .help = "psi' jumps by DPSI [rad/s] at T [s] (default none)",
          .custom = parse_push, .ctx = a, .given = &a->mismatch, .allowed = a->push_allowed },
        { .name = "--tvlqr", .metavar = "0|1", .help = "1: theta_w feedback during the stand-up (wip_tvlqr.h; "
          "needs --order exact)", .choices = BOOL01, .index = &a->tvlqr },
        { .name = "--check-limits", .metavar = "0|1", .help = "1: refuse a request beyond the robot's limits "
          "(exit 1, the binding limit named)", .choices = BOOL01, .index = &a->check_limits },
        { .name = "--mu", .metavar = "MU", .help = "floor friction coefficient: the wheel slips beyond |F_t| = MU F_n "
          "(0: no slip model)", .unit = "-", .lo = 0.0, .hi = 10.0, .real = &a->mu, .given = &a->mismatch },
        { .name = "--voltage-limit", .metavar = "0|1", .help = "1: the motors give only the torque "
          "+-(V_supply - V_bias) drives at their speed", .choices = BOOL01, .index = &a->voltage_limit, .given = &a->mismatch },
    };
    snprintf(a->motor_lag_allowed, sizeof a->motor_lag_allowed, "0 (none) or a number in [%.10g, %.10g] s",
             (double)WIP_DT_PLANT, MOTOR_LAG_MAX);
    snprintf(a->push_allowed, sizeof a->push_allowed,
             "T,DPSI with T a number in [0, %.10g] s and DPSI in [%.10g, %.10g] rad/s", (double)WIP_STANDUP_T_END_MAX,
             -GYRO_FULL_SCALE, GYRO_FULL_SCALE);
    return cli_parse(cli, "[options]   (the paper's simulation case by default)", opts, (int)(sizeof opts / sizeof opts[0]),
                     argc, argv);
}

int main(int argc, char **argv)
{
    const cli_t cli = { "sim_wip", NULL, NULL };
    args_t a = { .psi0 = -0.349, .tf = 0.5, .t_end = 1.5, .motor_lag = 0.0, .seat_time = 0.5, .out = "sim_wip.csv",
                 .truth = WIP_MODEL_PARAMS_DEFAULT, .push = { -1.0, 0.0 }, .seed = 1, .order_i = 1 };
    const int rc = parse_args(&cli, argc, argv, &a);
    if (rc != CLI_OK) {
        return rc == CLI_HELP ? 0 : CLI_EXIT_USAGE;
    }
    if (a.tvlqr && a.order_i != 2) {
        cli_bad_value(&cli, "--tvlqr", "1", "theta_w feedback tracks the stop family's theta_w reference",
                      "--tvlqr 1 only with --order exact");
        return CLI_EXIT_USAGE;
    }
    const int order = a.order_i == 2 ? WIP_TRAJECTORY_EXACT : (a.order_i == 0 ? 5 : 6);
    a.mismatch = a.mismatch || a.machine;     /* the seat lives in the plant model */
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", a.out) >= (int)sizeof tmp) {
        cli_bad_value(&cli, "--out", a.out, "too long", "a file path of at most 4091 bytes");
        return CLI_EXIT_USAGE;
    }
    FILE *f = fopen(tmp, "w");
    if (f == NULL) {
        fprintf(stderr, "sim_wip: cannot write %s: %s\n", tmp, strerror(errno));
        return 1;
    }
    fprintf(f, "%s\n", COLUMNS);
    const wip_controller_config_t cfg = { .psi_seat = (ipc_real_t)a.psi0, .t_f = (ipc_real_t)a.tf, .trajectory = order,
                                          .machine = a.machine, .seat_time = (ipc_real_t)a.seat_time,
                                          .check_limits = a.check_limits, .tvlqr = a.tvlqr };
    wip_plant_model_t model;
    wip_nominal_plant_t nominal = { { { 0 }, { 0 } }, 0 };
    wip_plant_model_init(&model, &a.truth, (ipc_real_t)a.motor_lag);
    wip_plant_model_set_seat(&model, a.machine);
    wip_plant_model_set_gyro(&model, (ipc_real_t)a.gyro_bias, (ipc_real_t)a.gyro_noise, (uint32_t)a.seed);
    wip_plant_model_set_push(&model, (ipc_real_t)a.push.t, (ipc_real_t)a.push.dpsi);
    wip_plant_model_set_floor(&model, (ipc_real_t)a.mu, a.voltage_limit);
    const wip_plant_ops_t ops = a.mismatch ? wip_plant_model_ops(&model) : wip_nominal_plant_ops(&nominal);
    sink_t sk = { f, a.mismatch ? &model : NULL };
    const int st = wip_standup_run_config(&ops, &cfg, (ipc_real_t)a.t_end, write_row, &sk);
    if (fclose(f) != 0 || st != WIP_OK) {
        remove(tmp);
        fprintf(stderr, "sim_wip: run failed with status %d (%s)\n", st,
                st == WIP_ERR_DOMAIN ? "|psi| left the inverse-dynamics domain"
                : st == WIP_ERR_NUMERIC ? "non-finite torque"
                : st == WIP_ERR_ARGUMENT ? "bad arguments: need |--psi0| <= WIP_PSI_DOMAIN and WIP_PERIOD <= --tf <= WIP_T_F_MAX"
                                           " (exact: a stop trajectory must exist; --tvlqr 1: --order exact)"
                : st == WIP_ERR_LIMIT ? "the request exceeds the robot's limits (params/wip.toml [limits]; "
                                        "wip_controller_limits names the binding one)"
                : "I/O error");
        return 1;
    }
    if (rename(tmp, a.out) != 0) {
        fprintf(stderr, "sim_wip: cannot rename %s to %s: %s\n", tmp, a.out, strerror(errno));
        remove(tmp);
        return 1;
    }
    return 0;
}
