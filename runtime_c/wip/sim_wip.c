/*
 * sim_wip: compiled closed-loop simulation of the WIP stand-up.
 *
 *   sim_wip [--psi0 RAD] [--tf S] [--order 5|6|exact] [--t-end S] [--out FILE.csv]
 *           [--scale NAME=FACTOR]... [--motor-lag S] [--machine 0|1] [--seat S]
 *           [--gyro-bias RAD_S] [--gyro-noise RAD_S] [--seed N] [--push T,DPSI]
 *           [--tvlqr 0|1] [--check-limits 0|1] [--mu MU] [--voltage-limit 0|1]
 *
 * --machine 1: the state machine (wip_controller.h): SITTING on a seat for
 * --seat seconds (default 0.5), STANDING_UP, BALANCING, FAULT; t in the CSV
 * counts from power-on.  --gyro-bias/--gyro-noise: gyro errors [rad/s, rms],
 * --seed the noise's seed; --push T,DPSI: psi' jumps by DPSI rad/s at T s.
 * --scale and --motor-lag run the controller on a robot that is not its
 * model (wip_plant_model.h): NAME is a parameter of Kimura Table 2 (M_g,
 * m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g) whose true value is
 * FACTOR times the one the controller was generated with; --motor-lag is a
 * first-order torque lag in seconds.  --order exact: the stop family with
 * theta_w'(t_f) = 0 on the nonlinear model (wip_stop.h, issue 10).
 * --tvlqr 1: theta_w feedback during the stand-up (gain-scheduled LQR,
 * wip_tvlqr.h; needs --order exact).  --check-limits 1: the controller
 * rejects a request beyond the robot's limits (wip_controller_limits; exit 1
 * with the binding limit).  --mu MU: the wheel slips on the floor beyond
 * |F_t| = MU F_n (column slip); --voltage-limit 1: the motors give only the
 * torque +-(V_supply - V_bias) drives at their speed.
 * Defaults: the paper's simulation case (psi_0 = -0.349 rad, t_f = 0.5 s,
 * order 6, 1.5 s).  Writes one CSV row per control instant (named columns),
 * through a temporary file renamed at the end.  Exit 0 on success.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wip_plant_model.h"
#include "wip_standup.h"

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

static int parse_double(const char *text, double *value)
{
    char *end = NULL;
    *value = strtod(text, &end);
    return end != text && *end == '\0';
}

static int usage(const char *why)
{
    fprintf(stderr, "sim_wip: %s\nusage: sim_wip [--psi0 RAD] [--tf S] [--order 5|6|exact] [--t-end S] [--out FILE.csv]"
                    " [--scale NAME=FACTOR]... [--motor-lag S]\n", why);
    return 2;
}

/* --scale NAME=FACTOR: multiply one true parameter of the plant. */
static int apply_scale(wip_model_params_t *mp, const char *spec)
{
    struct { const char *name; ipc_real_t *field; } fields[] = {
        { "M_g", &mp->M_g }, { "m_w", &mp->m_w }, { "l_g", &mp->l_g }, { "r_w", &mp->r_w },
        { "I_yy", &mp->I_yy }, { "I_wa", &mp->I_wa }, { "I_ra", &mp->I_ra }, { "gamma", &mp->gamma },
        { "c_w", &mp->c_w }, { "g", &mp->g },
    };
    const char *eq = strchr(spec, '=');
    double factor;
    if (eq == NULL || !parse_double(eq + 1, &factor) || !(factor > 0.0)) {
        return 0;
    }
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; ++i) {
        if (strlen(fields[i].name) == (size_t)(eq - spec) && strncmp(fields[i].name, spec, (size_t)(eq - spec)) == 0) {
            *fields[i].field *= (ipc_real_t)factor;
            return 1;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    double psi0 = -0.349, tf = 0.5, t_end = 1.5;
    int order = 6;
    const char *out = "sim_wip.csv";
    wip_model_params_t truth = WIP_MODEL_PARAMS_DEFAULT;
    double motor_lag = 0.0, seat_time = 0.5, gyro_bias = 0.0, gyro_noise = 0.0, push_t = -1.0, push_dpsi = 0.0;
    int mismatch = 0, machine = 0, tvlqr = 0, check_limits = 0, voltage_limit = 0;
    double mu = 0.0;
    long seed = 1;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (i + 1 >= argc) {
            return usage("missing value after an option");
        }
        const char *v = argv[++i];
        double d;
        if (strcmp(a, "--psi0") == 0 && parse_double(v, &d)) {
            psi0 = d;
        } else if (strcmp(a, "--tf") == 0 && parse_double(v, &d) && d > 0.0) {
            tf = d;
        } else if (strcmp(a, "--t-end") == 0 && parse_double(v, &d) && d >= 0.0) {
            t_end = d;
        } else if (strcmp(a, "--order") == 0 && (strcmp(v, "5") == 0 || strcmp(v, "6") == 0)) {
            order = atoi(v);
        } else if (strcmp(a, "--order") == 0 && strcmp(v, "exact") == 0) {
            order = WIP_TRAJECTORY_EXACT;
        } else if (strcmp(a, "--out") == 0) {
            out = v;
        } else if (strcmp(a, "--scale") == 0 && apply_scale(&truth, v)) {
            mismatch = 1;
        } else if (strcmp(a, "--motor-lag") == 0 && parse_double(v, &d) && d >= 0.0) {
            motor_lag = d;
            mismatch = 1;
        } else if (strcmp(a, "--machine") == 0 && (strcmp(v, "0") == 0 || strcmp(v, "1") == 0)) {
            machine = atoi(v);
            mismatch = mismatch || machine;     /* the seat lives in the plant model */
        } else if (strcmp(a, "--seat") == 0 && parse_double(v, &d) && d > 0.0) {
            seat_time = d;
        } else if (strcmp(a, "--gyro-bias") == 0 && parse_double(v, &d)) {
            gyro_bias = d;
            mismatch = 1;
        } else if (strcmp(a, "--gyro-noise") == 0 && parse_double(v, &d) && d >= 0.0) {
            gyro_noise = d;
            mismatch = 1;
        } else if (strcmp(a, "--seed") == 0 && parse_double(v, &d) && d >= 1.0 && d < 4294967296.0) {
            seed = (long)d;
        } else if (strcmp(a, "--push") == 0 && sscanf(v, "%lf,%lf", &push_t, &push_dpsi) == 2 && push_t >= 0.0) {
            mismatch = 1;
        } else if (strcmp(a, "--tvlqr") == 0 && (strcmp(v, "0") == 0 || strcmp(v, "1") == 0)) {
            tvlqr = atoi(v);
        } else if (strcmp(a, "--check-limits") == 0 && (strcmp(v, "0") == 0 || strcmp(v, "1") == 0)) {
            check_limits = atoi(v);
        } else if (strcmp(a, "--voltage-limit") == 0 && (strcmp(v, "0") == 0 || strcmp(v, "1") == 0)) {
            voltage_limit = atoi(v);
            mismatch = 1;
        } else if (strcmp(a, "--mu") == 0 && parse_double(v, &d) && d >= 0.0) {
            mu = d;
            mismatch = 1;
        } else {
            fprintf(stderr, "sim_wip: bad option or value: %s %s\n", a, v);
            return usage("allowed: --psi0 number, --tf number > 0, --order 5, 6 or exact, --t-end number >= 0, --out path, "
                         "--scale NAME=FACTOR (NAME of Kimura Table 2, FACTOR > 0), --motor-lag number >= 0, --machine 0 or 1, "
                         "--seat number > 0, --gyro-bias number, --gyro-noise number >= 0, --seed integer >= 1, "
                         "--push T,DPSI (T >= 0), --tvlqr 0 or 1, --check-limits 0 or 1, --mu number >= 0, "
                         "--voltage-limit 0 or 1");
        }
    }
    wip_model_t checked;
    if (wip_model_prepare(&truth, &checked) != WIP_OK) {   /* the plant model prepares it once, too */
        return usage("--scale gives a robot outside the ranges of Kimura Table 2 (derive/wip/params.py PLANT)");
    }
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", out) >= (int)sizeof tmp) {
        return usage("output path too long");
    }
    FILE *f = fopen(tmp, "w");
    if (f == NULL) {
        perror(tmp);
        return 1;
    }
    fprintf(f, "%s\n", COLUMNS);
    const wip_controller_config_t cfg = { .psi_seat = (ipc_real_t)psi0, .t_f = (ipc_real_t)tf, .trajectory = order,
                                          .machine = machine, .seat_time = (ipc_real_t)seat_time,
                                          .check_limits = check_limits, .tvlqr = tvlqr };
    wip_plant_model_t model;
    wip_nominal_plant_t nominal = { { { 0 }, { 0 } }, 0 };
    wip_plant_model_init(&model, &truth, (ipc_real_t)motor_lag);
    wip_plant_model_set_seat(&model, machine);
    wip_plant_model_set_gyro(&model, (ipc_real_t)gyro_bias, (ipc_real_t)gyro_noise, (uint32_t)seed);
    wip_plant_model_set_push(&model, (ipc_real_t)push_t, (ipc_real_t)push_dpsi);
    wip_plant_model_set_floor(&model, (ipc_real_t)mu, voltage_limit);
    const wip_plant_ops_t ops = mismatch ? wip_plant_model_ops(&model) : wip_nominal_plant_ops(&nominal);
    sink_t sk = { f, mismatch ? &model : NULL };
    const int st = wip_standup_run_config(&ops, &cfg, (ipc_real_t)t_end, write_row, &sk);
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
    if (rename(tmp, out) != 0) {
        perror(out);
        return 1;
    }
    return 0;
}
