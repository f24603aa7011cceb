/* Plant with run-time parameters and motor lag; see wip_plant_model.h. */
#include "wip_plant_model.h"

/* y = (psi, theta_w, psi', theta_w', tau_act): RK4 state. */
static void derivative(const wip_plant_model_t *m, const ipc_real_t y[5], ipc_real_t tau_cmd, ipc_real_t dy[5])
{
    const ipc_real_t tau = (m->motor_lag > IPC_REAL(0.0)) ? y[4] : tau_cmd;
    dy[0] = y[2];
    dy[1] = y[3];
    wip_forward_dynamics_params(&m->model, &y[0], &y[2], tau, &dy[2]);
    dy[4] = (m->motor_lag > IPC_REAL(0.0)) ? (tau_cmd - y[4]) / m->motor_lag : IPC_REAL(0.0);
}

static void reset(void *plant, ipc_real_t psi_0)
{
    wip_plant_model_t *m = (wip_plant_model_t *)plant;
    m->x.q[0] = psi_0;
    m->x.q[1] = IPC_REAL(0.0);
    m->x.dq[0] = IPC_REAL(0.0);
    m->x.dq[1] = IPC_REAL(0.0);
    m->tau_act = IPC_REAL(0.0);
}

static void advance(void *plant, ipc_real_t tau_cmd, ipc_real_t dt)
{
    wip_plant_model_t *m = (wip_plant_model_t *)plant;
    const ipc_real_t y0[5] = { m->x.q[0], m->x.q[1], m->x.dq[0], m->x.dq[1], m->tau_act };
    ipc_real_t k1[5], k2[5], k3[5], k4[5], y[5];
    int i;
    derivative(m, y0, tau_cmd, k1);
    for (i = 0; i < 5; ++i) { y[i] = y0[i] + IPC_REAL(0.5) * dt * k1[i]; }
    derivative(m, y, tau_cmd, k2);
    for (i = 0; i < 5; ++i) { y[i] = y0[i] + IPC_REAL(0.5) * dt * k2[i]; }
    derivative(m, y, tau_cmd, k3);
    for (i = 0; i < 5; ++i) { y[i] = y0[i] + dt * k3[i]; }
    derivative(m, y, tau_cmd, k4);
    for (i = 0; i < 5; ++i) {
        y[i] = y0[i] + dt / IPC_REAL(6.0) * (k1[i] + IPC_REAL(2.0) * k2[i] + IPC_REAL(2.0) * k3[i] + k4[i]);
    }
    m->x.q[0] = y[0];
    m->x.q[1] = y[1];
    m->x.dq[0] = y[2];
    m->x.dq[1] = y[3];
    m->tau_act = (m->motor_lag > IPC_REAL(0.0)) ? y[4] : tau_cmd;
}

static void observe(const void *plant, wip_plant_state_t *x, ipc_real_t *tau_act, ipc_real_t *energy)
{
    const wip_plant_model_t *m = (const wip_plant_model_t *)plant;
    *x = m->x;
    *tau_act = m->tau_act;
    wip_total_energy_params(&m->model, m->x.q, m->x.dq, energy);
}

void wip_plant_model_init(wip_plant_model_t *m, const wip_model_params_t *params, ipc_real_t motor_lag)
{
    m->params = *params;
    (void)wip_model_prepare(params, &m->model);   /* once per parameter set; NaN model if invalid */
    m->motor_lag = motor_lag > IPC_REAL(0.0) ? motor_lag : IPC_REAL(0.0);
    reset(m, IPC_REAL(0.0));
}

wip_plant_ops_t wip_plant_model_ops(wip_plant_model_t *m)
{
    const wip_plant_ops_t ops = { m, reset, advance, observe };
    return ops;
}
