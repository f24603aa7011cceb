/*
 * mc_wip: Monte Carlo study of the WIP stand-up (issue 10 part 4), seeded and
 * reproducible.  Each run draws a robot that is not the model and runs one
 * controller on it:
 *   - each physical parameter of Kimura Table 2 that the robot can get wrong
 *     (M_g, m_w, l_g, I_yy, I_wa, I_ra, c_w) off by a uniform factor in [0.8, 1.2];
 *   - a motor torque lag (electrical time constant) uniform in [0.5, 2] ms;
 *   - a gyro bias uniform in [-0.01, 0.01] rad/s and 0.005 rad/s rms white noise;
 *   - encoder quantization and torque saturation as always (wip_plant.c, controller).
 * Controllers: "paper" = Kimura's (order 6, psi-only feedback, reference held
 * after t_f); "ours" = the state machine (seat 0.5 s, exact stop, LQR +
 * Kalman balancing).  Success, judged 1 s after t_f: |psi| < 2 deg, |theta_w'| <
 * 0.5 rad/s, no fault.  Slip is not modelled: the peak friction ratio
 * |F_x / F_z| the run needs (Newton on the whole robot) is reported instead.
 *
 *   mc_wip --controller paper|ours --first SEED --count N [--psi0 RAD] [--tf S]
 *
 * Prints a CSV (named columns, SI units) on stdout, one row per run.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wip_plant_model.h"
#include "wip_standup.h"

typedef struct {
    const wip_plant_model_t *model;
    ipc_real_t t_f_abs;          /* time of t_f since power-on [s] */
    ipc_real_t theta_tf;         /* true theta_w at t_f */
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

/* Ground reaction of the floor on the robot, Newton on the whole body:
 * F_x = M_g x_g'' + m_w x_c'', F_z = (M_g + m_w) g + M_g z_g''. */
static ipc_real_t friction_ratio(const wip_plant_model_t *plant, const wip_plant_state_t *x, ipc_real_t tau)
{
    const wip_model_params_t *mp = &plant->params;
    ipc_real_t dd[2];
    wip_forward_dynamics_params(&plant->model, x->q, x->dq, tau, dd);
    const ipc_real_t c = IPC_COS(x->q[0]), s = IPC_SIN(x->q[0]), w = x->dq[0];
    const ipc_real_t xc = mp->r_w * dd[1];
    const ipc_real_t xg = xc + mp->l_g * (dd[0] * c - w * w * s);
    const ipc_real_t zg = -mp->l_g * (dd[0] * s + w * w * c);
    const ipc_real_t fx = mp->M_g * xg + mp->m_w * xc;
    const ipc_real_t fz = (mp->M_g + mp->m_w) * mp->g + mp->M_g * zg;
    return IPC_FABS(fx / fz);
}

static void sink(void *user, const wip_standup_sample_t *s)
{
    metrics_t *m = (metrics_t *)user;
    const ipc_real_t t = s->t;
    if (IPC_FABS(s->out.tau_w) > m->peak_tau) {
        m->peak_tau = IPC_FABS(s->out.tau_w);
    }
    const ipc_real_t fr = friction_ratio(m->model, &s->x, s->tau_act);
    if (fr > m->peak_friction) {
        m->peak_friction = fr;
    }
    if (!m->have_tf && t >= m->t_f_abs) {
        m->theta_tf = s->x.q[1];
        m->have_tf = 1;
    }
    if (m->have_tf) {
        m->psi_eval = s->x.q[0];
        m->dth_eval = s->x.dq[1];
        m->drift = (s->x.q[1] - m->theta_tf) * m->model->params.r_w;
    }
    if (s->out.status != WIP_OK) {
        m->fault = 1;
    }
}

int main(int argc, char **argv)
{
    const char *controller = NULL;
    long first = -1, count = -1;
    double psi0 = -0.349, tf = 0.5;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "--controller") == 0) {
            controller = argv[i + 1];
        } else if (strcmp(argv[i], "--first") == 0) {
            first = strtol(argv[i + 1], NULL, 10);
        } else if (strcmp(argv[i], "--count") == 0) {
            count = strtol(argv[i + 1], NULL, 10);
        } else if (strcmp(argv[i], "--psi0") == 0) {
            psi0 = strtod(argv[i + 1], NULL);
        } else if (strcmp(argv[i], "--tf") == 0) {
            tf = strtod(argv[i + 1], NULL);
        }
    }
    if (argc % 2 == 0 || controller == NULL || (strcmp(controller, "paper") != 0 && strcmp(controller, "ours") != 0) ||
        first < 1 || count < 0) {
        fprintf(stderr, "usage: mc_wip --controller paper|ours --first SEED>=1 --count N>=0 [--psi0 RAD] [--tf S]\n");
        return 2;
    }
    const int ours = strcmp(controller, "ours") == 0;
    const double seat = 0.5;
    printf("seed,controller,success,fault,psi_eval_rad,dtheta_w_eval_rad_s,drift_m,peak_tau_Nm,peak_friction_ratio,"
           "scale_M_g,scale_l_g,scale_I_yy,scale_c_w,motor_lag_s,gyro_bias_rad_s\n");
    for (long r = 0; r < count; ++r) {
        const long seed = first + r;
        uint32_t rng = (uint32_t)(seed * 2654435761u) ^ 0x9e3779b9u;
        for (int i = 0; i < 4; ++i) {
            (void)next_u32(&rng);
        }
        wip_model_params_t mp = WIP_MODEL_PARAMS_DEFAULT;
        const double sM = uniform(&rng, 0.8, 1.2), sm = uniform(&rng, 0.8, 1.2), sl = uniform(&rng, 0.8, 1.2);
        const double sI = uniform(&rng, 0.8, 1.2), sIw = uniform(&rng, 0.8, 1.2), sIr = uniform(&rng, 0.8, 1.2);
        const double sc = uniform(&rng, 0.8, 1.2);
        const double lag = uniform(&rng, 0.5e-3, 2e-3), bias = uniform(&rng, -0.01, 0.01);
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
        wip_plant_model_set_gyro(&model, (ipc_real_t)bias, IPC_REAL(0.005), (uint32_t)seed);
        const wip_plant_ops_t ops = wip_plant_model_ops(&model);
        const wip_controller_config_t cfg = { .psi_seat = (ipc_real_t)psi0, .t_f = (ipc_real_t)tf,
                                              .trajectory = ours ? WIP_TRAJECTORY_EXACT : 6,
                                              .machine = ours, .seat_time = (ipc_real_t)seat };
        metrics_t m;
        memset(&m, 0, sizeof m);
        m.model = &model;
        m.t_f_abs = (ipc_real_t)((ours ? seat : 0.0) + tf);
        const ipc_real_t t_end = m.t_f_abs + IPC_REAL(1.0);
        const int st = wip_standup_run_config(&ops, &cfg, t_end, sink, &m);
        m.fault |= st != WIP_OK;
        const int success = !m.fault && IPC_FABS(m.psi_eval) < IPC_REAL(0.034906585) &&
                            IPC_FABS(m.dth_eval) < IPC_REAL(0.5);
        printf("%ld,%s,%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f\n", seed, controller, success,
               m.fault, (double)m.psi_eval, (double)m.dth_eval, (double)m.drift, (double)m.peak_tau,
               (double)m.peak_friction, sM, sl, sI, sc, lag, bias);
    }
    return 0;
}
