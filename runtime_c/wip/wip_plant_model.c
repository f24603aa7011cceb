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
    m->psi_seat = psi_0;
    m->seated = m->seat;
    m->t = IPC_REAL(0.0);
    m->pushed = 0;
}

static void advance(void *plant, ipc_real_t tau_cmd, ipc_real_t dt)
{
    wip_plant_model_t *m = (wip_plant_model_t *)plant;
    m->t += dt;
    if (!m->pushed && m->push_time >= IPC_REAL(0.0) && m->t >= m->push_time) {
        m->x.dq[0] += m->push_dpsi;
        m->pushed = 1;
    }
    if (m->seated) {
        /* On the seat: at rest until the torque accelerates the body off it (towards upright). */
        ipc_real_t dd[2];
        const ipc_real_t tau = (m->motor_lag > IPC_REAL(0.0)) ? m->tau_act : tau_cmd;
        wip_forward_dynamics_params(&m->model, m->x.q, m->x.dq, tau, dd);
        const int lifts = (m->psi_seat < IPC_REAL(0.0)) ? (dd[0] > IPC_REAL(0.0)) : (dd[0] < IPC_REAL(0.0));
        if (!lifts) {
            if (m->motor_lag > IPC_REAL(0.0)) {
                m->tau_act += dt * (tau_cmd - m->tau_act) / m->motor_lag;
            } else {
                m->tau_act = tau_cmd;
            }
            return;
        }
        m->seated = 0;
    }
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

/* Gaussian by the sum of 12 uniforms (Irwin-Hall), xorshift32: reproducible, no libm. */
static ipc_real_t gauss(uint32_t *state)
{
    ipc_real_t acc = IPC_REAL(0.0);
    for (int i = 0; i < 12; ++i) {
        uint32_t x = *state;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        *state = x;
        acc += (ipc_real_t)(x >> 8) * (IPC_REAL(1.0) / IPC_REAL(16777216.0));
    }
    return acc - IPC_REAL(6.0);
}

static void sense(void *plant, wip_sensors_t *out)
{
    wip_plant_model_t *m = (wip_plant_model_t *)plant;
    wip_plant_state_t x = m->x;
    x.dq[0] += m->gyro_bias + (m->gyro_noise > IPC_REAL(0.0) ? m->gyro_noise * gauss(&m->rng) : IPC_REAL(0.0));
    wip_plant_sense(&x, out);
    /* the encoders see the true relative angle (wip_plant_sense uses q only) */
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
    m->seat = 0;
    m->gyro_bias = IPC_REAL(0.0);
    m->gyro_noise = IPC_REAL(0.0);
    m->rng = 1u;
    m->push_time = IPC_REAL(-1.0);
    m->push_dpsi = IPC_REAL(0.0);
    reset(m, IPC_REAL(0.0));
}

void wip_plant_model_set_seat(wip_plant_model_t *m, int seat)
{
    m->seat = seat != 0;
    m->seated = m->seat;
}

void wip_plant_model_set_gyro(wip_plant_model_t *m, ipc_real_t bias, ipc_real_t noise, uint32_t seed)
{
    m->gyro_bias = bias;
    m->gyro_noise = noise > IPC_REAL(0.0) ? noise : IPC_REAL(0.0);
    m->rng = seed != 0u ? seed : 1u;
}

void wip_plant_model_set_push(wip_plant_model_t *m, ipc_real_t t, ipc_real_t dpsi)
{
    m->push_time = t;
    m->push_dpsi = dpsi;
}

wip_plant_ops_t wip_plant_model_ops(wip_plant_model_t *m)
{
    const wip_plant_ops_t ops = { m, reset, advance, observe, sense };
    return ops;
}
