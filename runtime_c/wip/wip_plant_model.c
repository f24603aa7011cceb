/* Plant with run-time parameters, motor lag, voltage limit and wheel slip; see wip_plant_model.h. */
#include "wip_plant_model.h"

/* Rolling: the floor's force on the robot (Newton for the whole robot, CoG of Kimura (2)):
 * F_t = (M_g + m_w) r_w theta_w'' + M_g l_g (cos psi psi'' - sin psi psi'^2),
 * F_n = (M_g + m_w) g - M_g l_g (sin psi psi'' + cos psi psi'^2). */
static void contact(const wip_model_params_t *p, const ipc_real_t y[4], const ipc_real_t dd[2],
                    ipc_real_t *F_t, ipc_real_t *F_n)
{
    const ipc_real_t c = IPC_COS(y[0]), s = IPC_SIN(y[0]), w2 = y[2] * y[2], ml = p->M_g * p->l_g;
    *F_t = (p->M_g + p->m_w) * p->r_w * dd[1] + ml * (c * dd[0] - s * w2);
    *F_n = (p->M_g + p->m_w) * p->g - ml * (s * dd[0] + c * w2);
}

/* Sliding: (psi'', theta_w'', x'') of the three-coordinate model with the friction F = dir mu F_n,
 * F_n itself linear in psi''.  Rows: Kimura (13); the wheel, (14) without the rolling constraint
 * (generalized force tau_w - r_w F); the axle's horizontal motion (force F).  Cramer's rule. */
static void sliding(const wip_model_params_t *p, const ipc_real_t y[4], ipc_real_t tau, ipc_real_t mu_dir,
                    ipc_real_t dd[3])
{
    const ipc_real_t c = IPC_COS(y[0]), s = IPC_SIN(y[0]), w = y[2], ml = p->M_g * p->l_g;
    const ipc_real_t delta = p->I_ra * p->gamma * p->gamma, mass = p->M_g + p->m_w;
    const ipc_real_t visc = p->c_w * (y[2] - y[3]);
    const ipc_real_t N0 = mass * p->g - ml * c * w * w;            /* F_n = N0 - ml s psi'' */
    const ipc_real_t a[3][3] = {
        { ml * p->l_g + p->I_yy + delta, -delta, ml * c },
        { -delta - p->r_w * mu_dir * ml * s, p->I_wa + delta, IPC_REAL(0.0) },
        { ml * c + mu_dir * ml * s, IPC_REAL(0.0), mass },
    };
    const ipc_real_t b[3] = { -tau - visc + ml * p->g * s, tau + visc - p->r_w * mu_dir * N0,
                              mu_dir * N0 + ml * s * w * w };
    const ipc_real_t det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    for (int k = 0; k < 3; ++k) {
        ipc_real_t m[3][3];
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                m[i][j] = (j == k) ? b[i] : a[i][j];
            }
        }
        dd[k] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                 m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) / det;
    }
}

/* y = (psi, theta_w, psi', theta_w', tau_act, slip, slip'): RK4 state. */
static void derivative(const wip_plant_model_t *m, const ipc_real_t y[7], ipc_real_t tau_target, ipc_real_t dy[7])
{
    const ipc_real_t tau = (m->motor_lag > IPC_REAL(0.0)) ? y[4] : tau_target;
    dy[0] = y[2];
    dy[1] = y[3];
    if (m->slipping) {
        ipc_real_t dd[3];
        sliding(&m->params, y, tau, m->friction_dir * m->mu, dd);
        dy[2] = dd[0];
        dy[3] = dd[1];
        dy[6] = dd[2] - m->params.r_w * dd[1];
    } else {
        wip_forward_dynamics_params(&m->model, &y[0], &y[2], tau, &dy[2]);
        dy[6] = IPC_REAL(0.0);
    }
    dy[4] = (m->motor_lag > IPC_REAL(0.0)) ? (tau_target - y[4]) / m->motor_lag : IPC_REAL(0.0);
    dy[5] = y[6];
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
    m->slipping = 0;
    m->slip = m->dslip = m->peak_slip = IPC_REAL(0.0);
    m->friction_dir = IPC_REAL(1.0);
    m->friction_ratio = m->peak_friction = IPC_REAL(0.0);
}

/* The torque the motors can give: the double-motor voltage (Kimura Fig. 8) of the command,
 * clamped to +-(V_supply - V_bias) at the present motor speed (back-EMF), back to torque. */
static ipc_real_t voltage_limited(const wip_plant_model_t *m, ipc_real_t tau_cmd)
{
    if (!m->voltage_limit) {
        return tau_cmd;
    }
    const ipc_real_t k = IPC_REAL(4.0) * m->params.gamma * WIP_K_T / WIP_R_A;    /* N m per V, both wheels */
    const ipc_real_t emf = WIP_K_E * m->params.gamma * (m->x.dq[1] - m->x.dq[0]);
    const ipc_real_t vmax = WIP_V_SUPPLY - WIP_V_BIAS;
    ipc_real_t v = tau_cmd / k + emf;
    v = v > vmax ? vmax : (v < -vmax ? -vmax : v);
    return k * (v - emf);
}

static void advance(void *plant, ipc_real_t tau_cmd, ipc_real_t dt)
{
    wip_plant_model_t *m = (wip_plant_model_t *)plant;
    m->t += dt;
    if (!m->pushed && m->push_time >= IPC_REAL(0.0) && m->t >= m->push_time) {
        m->x.dq[0] += m->push_dpsi;
        m->pushed = 1;
    }
    const ipc_real_t tau_target = voltage_limited(m, tau_cmd);
    if (m->seated) {
        /* On the seat: at rest until the torque accelerates the body off it (towards upright). */
        ipc_real_t dd[2];
        const ipc_real_t tau = (m->motor_lag > IPC_REAL(0.0)) ? m->tau_act : tau_target;
        wip_forward_dynamics_params(&m->model, m->x.q, m->x.dq, tau, dd);
        const int lifts = (m->psi_seat < IPC_REAL(0.0)) ? (dd[0] > IPC_REAL(0.0)) : (dd[0] < IPC_REAL(0.0));
        if (!lifts) {
            if (m->motor_lag > IPC_REAL(0.0)) {
                m->tau_act += dt * (tau_target - m->tau_act) / m->motor_lag;
            } else {
                m->tau_act = tau_target;
            }
            return;
        }
        m->seated = 0;
    }
    const ipc_real_t y0[7] = { m->x.q[0], m->x.q[1], m->x.dq[0], m->x.dq[1], m->tau_act, m->slip, m->dslip };
    if (m->mu > IPC_REAL(0.0)) {
        /* Rolling or sliding for this step: rolling needs |F_t| <= mu F_n. */
        if (!m->slipping) {
            ipc_real_t dd[2], F_t, F_n;
            const ipc_real_t tau = (m->motor_lag > IPC_REAL(0.0)) ? y0[4] : tau_target;
            wip_forward_dynamics_params(&m->model, &y0[0], &y0[2], tau, dd);
            contact(&m->params, y0, dd, &F_t, &F_n);
            m->friction_ratio = F_n > IPC_REAL(0.0) ? IPC_FABS(F_t) / F_n : IPC_REAL(1e30);
            if (!(IPC_FABS(F_t) <= m->mu * F_n)) {
                m->slipping = 1;
                m->friction_dir = F_t >= IPC_REAL(0.0) ? IPC_REAL(1.0) : IPC_REAL(-1.0);   /* as far as it can */
            }
        } else {
            m->friction_ratio = m->mu;
            if (m->dslip != IPC_REAL(0.0)) {
                m->friction_dir = m->dslip > IPC_REAL(0.0) ? IPC_REAL(-1.0) : IPC_REAL(1.0);   /* against the sliding */
            }
        }
        if (m->friction_ratio > m->peak_friction) {
            m->peak_friction = m->friction_ratio;
        }
    }
    ipc_real_t k1[7], k2[7], k3[7], k4[7], y[7];
    int i;
    derivative(m, y0, tau_target, k1);
    for (i = 0; i < 7; ++i) { y[i] = y0[i] + IPC_REAL(0.5) * dt * k1[i]; }
    derivative(m, y, tau_target, k2);
    for (i = 0; i < 7; ++i) { y[i] = y0[i] + IPC_REAL(0.5) * dt * k2[i]; }
    derivative(m, y, tau_target, k3);
    for (i = 0; i < 7; ++i) { y[i] = y0[i] + dt * k3[i]; }
    derivative(m, y, tau_target, k4);
    for (i = 0; i < 7; ++i) {
        y[i] = y0[i] + dt / IPC_REAL(6.0) * (k1[i] + IPC_REAL(2.0) * k2[i] + IPC_REAL(2.0) * k3[i] + k4[i]);
    }
    m->x.q[0] = y[0];
    m->x.q[1] = y[1];
    m->x.dq[0] = y[2];
    m->x.dq[1] = y[3];
    m->tau_act = (m->motor_lag > IPC_REAL(0.0)) ? y[4] : tau_target;
    m->slip = y[5];
    m->dslip = y[6];
    /* Sliding stops when the slip rate would reverse (friction cannot push it back): roll again. */
    if (m->slipping && m->friction_dir * m->dslip > IPC_REAL(0.0)) {
        m->slipping = 0;
        m->dslip = IPC_REAL(0.0);
    }
    if (IPC_FABS(m->slip) > m->peak_slip) {
        m->peak_slip = IPC_FABS(m->slip);
    }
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
    /* the encoders see the true relative angle (wip_plant_sense uses q only), not the slip */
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
    /* a lag shorter than the plant's step is not resolved by it, and its explicit (RK4, Euler on the seat) step
     * diverges below dt / 2: such a lag (and a negative or NaN one) is none (found by the fuzzer: NaN states
     * from motor_lag = a denormal) */
    m->motor_lag = motor_lag >= WIP_DT_PLANT ? motor_lag : IPC_REAL(0.0);
    m->seat = 0;
    m->gyro_bias = IPC_REAL(0.0);
    m->gyro_noise = IPC_REAL(0.0);
    m->rng = 1u;
    m->push_time = IPC_REAL(-1.0);
    m->push_dpsi = IPC_REAL(0.0);
    m->voltage_limit = 0;
    m->mu = IPC_REAL(0.0);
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

void wip_plant_model_set_floor(wip_plant_model_t *m, ipc_real_t mu, int voltage_limit)
{
    m->mu = mu > IPC_REAL(0.0) ? mu : IPC_REAL(0.0);
    m->voltage_limit = voltage_limit != 0;
}

wip_plant_ops_t wip_plant_model_ops(wip_plant_model_t *m)
{
    const wip_plant_ops_t ops = { m, reset, advance, observe, sense };
    return ops;
}
