/* WIP stand-up controller; see wip_controller.h.  Paper: Kimura et al. */
#include "wip_controller.h"

#include <stddef.h>

#include "wip_dynamics.h"
#include "wip_balance.h"
#include "wip_stop.h"
#include "wip_trajectory.h"
#include "wip_tvlqr.h"

#define WIP_TWO_PI IPC_REAL(6.283185307179586)

static ipc_real_t clamp(ipc_real_t x, ipc_real_t limit)
{
    return x > limit ? limit : (x < -limit ? -limit : x);
}

/* Reference psi (22)/(27) and the theta_w'' it forces (19) at time t. */
static int reference(const wip_controller_t *ctl, ipc_real_t t, ipc_real_t psi_ref[3], ipc_real_t *ddtheta)
{
    int st = (ctl->order == 5) ? wip_trajectory_order5(t, ctl->psi_0, ctl->t_f, psi_ref)
           : (ctl->order == 6) ? wip_trajectory_order6(t, ctl->psi_0, ctl->t_f, psi_ref)
                               : wip_trajectory_exact(t, ctl->psi_0, ctl->t_f, ctl->lambda, psi_ref);
    if (st != WIP_OK) {
        return st;
    }
#if WIP_THETA_REFERENCE
    return wip_constraint(psi_ref[0], psi_ref[1], psi_ref[2], ddtheta);
#else
    *ddtheta = IPC_REAL(0.0);
    return WIP_OK;
#endif
}

int wip_controller_init(wip_controller_t *ctl, ipc_real_t psi_seat, ipc_real_t t_f, int order)
{
    if (order != 5 && order != 6) {
        order = -1;             /* the paper's orders only here */
    }
    const wip_controller_config_t cfg = { .psi_seat = psi_seat, .t_f = t_f, .trajectory = order };
    return wip_controller_init_config(ctl, &cfg);
}

int wip_controller_limits(ipc_real_t psi_seat, ipc_real_t t_f, int trajectory, int *binding)
{
    static const ipc_real_t t5[WIP_LIMIT_NODES][2] = WIP_LIMIT_T_ORDER5;
    static const ipc_real_t t6[WIP_LIMIT_NODES][2] = WIP_LIMIT_T_ORDER6;
    static const ipc_real_t tx[WIP_LIMIT_NODES][2] = WIP_LIMIT_T_EXACT;
    static const uint8_t b5[WIP_LIMIT_NODES][2] = WIP_LIMIT_BIND_ORDER5_TABLE;
    static const uint8_t b6[WIP_LIMIT_NODES][2] = WIP_LIMIT_BIND_ORDER6_TABLE;
    static const uint8_t bx[WIP_LIMIT_NODES][2] = WIP_LIMIT_BIND_EXACT_TABLE;
    int bits = 0;
    if (binding != NULL) {
        *binding = 0;
    }
    if ((trajectory != 5 && trajectory != 6 && trajectory != WIP_TRAJECTORY_EXACT) || !isfinite(t_f)) {
        return WIP_ERR_ARGUMENT;
    }
    const ipc_real_t a = IPC_FABS(psi_seat);
    if (!(a <= WIP_LIMIT_PSI_MAX)) {
        bits = WIP_LIMIT_BIND_RANGE;
    } else {
        /* the node at or above |psi_seat| (t_min grows, t_max shrinks with |psi_0|: checked at generation) */
        int k = (int)(a / WIP_LIMIT_PSI_STEP);
        if ((ipc_real_t)k * WIP_LIMIT_PSI_STEP < a) {
            k += 1;
        }
        if (k > WIP_LIMIT_NODES - 1) {
            k = WIP_LIMIT_NODES - 1;
        }
        const ipc_real_t (*t)[2] = trajectory == 5 ? t5 : (trajectory == 6 ? t6 : tx);
        const uint8_t (*b)[2] = trajectory == 5 ? b5 : (trajectory == 6 ? b6 : bx);
        if (t_f < t[k][0]) {
            bits = b[k][0];
        } else if (t_f > t[k][1]) {
            bits = b[k][1];
        }
        if (!(t_f >= t[k][0] && t_f <= t[k][1]) && bits == 0) {
            bits = WIP_LIMIT_BIND_RANGE;
        }
    }
    if (binding != NULL) {
        *binding = bits;
    }
    return bits != 0 ? WIP_ERR_LIMIT : WIP_OK;
}

int wip_controller_init_config(wip_controller_t *ctl, const wip_controller_config_t *cfg)
{
    if (ctl == NULL) {
        return WIP_ERR_ARGUMENT;
    }
    ipc_real_t psi_seat = cfg != NULL ? cfg->psi_seat : IPC_REAL(0.0);
    ipc_real_t t_f = cfg != NULL ? cfg->t_f : IPC_REAL(0.0);
    int order = cfg != NULL ? cfg->trajectory : -1;
    /* A stand-up shorter than one period is meaningless (and t_f^2 of the
     * trajectory could underflow to 0 in float). */
    int bad = cfg == NULL || !(t_f >= WIP_PERIOD) || !(t_f <= WIP_T_F_MAX) ||
              (order != 5 && order != 6 && order != WIP_TRAJECTORY_EXACT) ||
              !(IPC_FABS(psi_seat) <= WIP_PSI_DOMAIN);
    ipc_real_t lambda = IPC_REAL(0.0), residual = IPC_REAL(0.0);
    int limit_binding = 0;
    int status_bad = WIP_ERR_ARGUMENT;
    if (!bad && cfg->check_limits && wip_controller_limits(psi_seat, t_f, order, &limit_binding) != WIP_OK) {
        bad = 1;
        status_bad = WIP_ERR_LIMIT;
    }
    /* theta_w feedback tracks the theta_w reference: it must exist and stop (the exact trajectory). */
    if (!bad && cfg->tvlqr && (order != WIP_TRAJECTORY_EXACT || !WIP_THETA_REFERENCE)) {
        bad = 1;
    }
    if (!bad && order == WIP_TRAJECTORY_EXACT) {
        bad = wip_stop_solve(psi_seat, t_f, &lambda, &residual) != WIP_OK;
    }
    if (bad) {                  /* a defined state that steps with the motors off */
        psi_seat = IPC_REAL(0.0);
        t_f = IPC_REAL(1.0);
        order = 6;
        lambda = residual = IPC_REAL(0.0);
    }
    ctl->lambda = lambda;
    ctl->stop_residual = residual;
    ctl->machine = (!bad && cfg->machine) ? 1 : 0;
    {
        const ipc_real_t seat = (!bad && ctl->machine) ? cfg->seat_time : IPC_REAL(0.0);
        if (ctl->machine && !(seat >= WIP_PERIOD && seat <= IPC_REAL(10.0))) {
            bad = 1;
            ctl->machine = 0;
            psi_seat = IPC_REAL(0.0);
            t_f = IPC_REAL(1.0);
            order = 6;
            ctl->lambda = ctl->stop_residual = IPC_REAL(0.0);
        }
        ctl->seat_steps = ctl->machine ? (uint32_t)(seat / WIP_PERIOD + IPC_REAL(0.5)) : 0u;
    }
    ctl->state = bad ? WIP_STATE_FAULT : (ctl->machine ? WIP_STATE_SITTING : WIP_STATE_STANDING_UP);
    ctl->fault = 0;
    ctl->k_state = 0u;
    ctl->gyro_sum = 0;
    ctl->gyro_bias = IPC_REAL(0.0);
    ctl->gyro_prev = 0;
    ctl->have_prev_raw = 0;
    ctl->sat_steps = 0u;
    ctl->disagree_steps = 0u;
    ctl->counts_ref = 0;
    ctl->phi_ref = IPC_REAL(0.0);
    for (int i = 0; i < 5; ++i) {
        ctl->xhat[i] = IPC_REAL(0.0);
    }
    ctl->psi_seat = psi_seat;
    ctl->t_f = t_f;
    ctl->order = order;
    ctl->k = 0u;
    /* k_end h >= t_f (one step of margin for rounding of t_f / h). */
    ctl->k_end = (uint32_t)(t_f / WIP_PERIOD) + 2u;
    ctl->psi = psi_seat;
    ctl->dpsi = IPC_REAL(0.0);
    ctl->theta_w = IPC_REAL(0.0);
    ctl->dtheta_w = IPC_REAL(0.0);
    ctl->encoder_0[0] = 0;
    ctl->encoder_0[1] = 0;
    ctl->encoder_prev[0] = 0;
    ctl->encoder_prev[1] = 0;
    ctl->wheel_counts = 0;
    ctl->psi_0 = psi_seat;
    ctl->theta_w_ref = IPC_REAL(0.0);
    ctl->dtheta_w_ref = IPC_REAL(0.0);
    ctl->ddtheta_w_ref = IPC_REAL(0.0);
    ctl->have_next = 0;
    ctl->limit_binding = limit_binding;
    ctl->tvlqr = (!bad && cfg->tvlqr) ? 1 : 0;
    ctl->status = bad ? status_bad : WIP_OK;
    return ctl->status;
}

/* Gyro rate integrated to psi (trapezoid) from the seated angle; the
 * encoders measure gamma (theta_w - psi), so theta_w = phi / gamma + psi,
 * counted from the first step, where theta_w = 0.  The wheel rate comes
 * from this step's count differences (small integers, exact) and this
 * step's psi increment, never from differencing a growing float: its
 * resolution is the same after 100 km as at the start. */
static void process_sensors(wip_controller_t *ctl, const wip_sensors_t *in)
{
    const ipc_real_t rate = (ipc_real_t)in->gyro * WIP_GYRO_LSB - ctl->gyro_bias;
    const ipc_real_t counts_to_rad = IPC_REAL(0.5) * WIP_TWO_PI / (ipc_real_t)WIP_ENCODER_COUNTS;
    if (ctl->k == 0u) {
        ctl->encoder_0[0] = in->encoder[0];
        ctl->encoder_0[1] = in->encoder[1];
        ctl->encoder_prev[0] = in->encoder[0];
        ctl->encoder_prev[1] = in->encoder[1];
        ctl->wheel_counts = 0;
        ctl->psi = ctl->psi_seat;
        ctl->dpsi = rate;
        ctl->dtheta_w = IPC_REAL(0.0);
    } else {
        const ipc_real_t dpsi_step = IPC_REAL(0.5) * WIP_PERIOD * (rate + ctl->dpsi);
        ctl->psi += dpsi_step;
        ctl->dpsi = rate;
        /* Differences of free-running 32-bit counters: modulo 2^32, so a wrap
         * of the hardware counter is harmless (unsigned arithmetic, no overflow). */
        const int32_t d0 = (int32_t)((uint32_t)in->encoder[0] - (uint32_t)ctl->encoder_prev[0]);
        const int32_t d1 = (int32_t)((uint32_t)in->encoder[1] - (uint32_t)ctl->encoder_prev[1]);
        ctl->encoder_prev[0] = in->encoder[0];
        ctl->encoder_prev[1] = in->encoder[1];
        ctl->wheel_counts += (int64_t)d0 + (int64_t)d1;
        const ipc_real_t dphi = ((ipc_real_t)d0 + (ipc_real_t)d1) * counts_to_rad;
        ctl->dtheta_w = (dphi / WIP_GAMMA + dpsi_step) / WIP_PERIOD;
    }
    ctl->theta_w = (ipc_real_t)ctl->wheel_counts * counts_to_rad / WIP_GAMMA + (ctl->psi - ctl->psi_seat);
}

void wip_double_motor(ipc_real_t tau_w, ipc_real_t motor_speed, ipc_real_t voltage[4])
{
    const ipc_real_t tau_motor = tau_w / (IPC_REAL(4.0) * WIP_GAMMA);
    const ipc_real_t v = WIP_R_A * tau_motor / WIP_K_T + WIP_K_E * motor_speed;
    /* No defined voltage for an undefined request: motors off (never NaN to
     * the PWM).  A huge finite request that overflows to +-inf is clamped. */
    if (!isfinite(tau_w) || !isfinite(motor_speed) || isnan(v)) {
        voltage[0] = voltage[1] = voltage[2] = voltage[3] = IPC_REAL(0.0);
        return;
    }
    voltage[0] = clamp(v + WIP_V_BIAS, WIP_V_SUPPLY);
    voltage[1] = clamp(v - WIP_V_BIAS, WIP_V_SUPPLY);
    voltage[2] = voltage[0];
    voltage[3] = voltage[1];
}

/* theta_w feedback (issue 10, derive/wip/tvlqr.py): psi''* = psi''_d - K(psi_d) e, with the LQR
 * gains of the computed-torque plant interpolated linearly at the reference psi_d (wip_tvlqr.h)
 * and e the error of (psi, theta_w, psi', theta_w') against the reference (22)-(27), (19). */
static ipc_real_t tvlqr_command(const wip_controller_t *ctl, const ipc_real_t psi_ref[3])
{
    static const ipc_real_t gains[WIP_TVLQR_NODES][5] = WIP_TVLQR_GAINS;   /* psi_s, then K */
    ipc_real_t u = (psi_ref[0] + WIP_TVLQR_PSI_MAX) / WIP_TVLQR_STEP;
    u = u < IPC_REAL(0.0) ? IPC_REAL(0.0) : (u > (ipc_real_t)(WIP_TVLQR_NODES - 1) ? (ipc_real_t)(WIP_TVLQR_NODES - 1) : u);
    int i = (int)u;
    if (i > WIP_TVLQR_NODES - 2) {
        i = WIP_TVLQR_NODES - 2;
    }
    const ipc_real_t w = u - (ipc_real_t)i;
    const ipc_real_t e[4] = { ctl->psi - psi_ref[0], ctl->theta_w - ctl->theta_w_ref, ctl->dpsi - psi_ref[1],
                              ctl->dtheta_w - ctl->dtheta_w_ref };
    ipc_real_t v = psi_ref[2];
    for (int j = 0; j < 4; ++j) {
        v -= ((IPC_REAL(1.0) - w) * gains[i][j + 1] + w * gains[i + 1][j + 1]) * e[j];
    }
    return v;
}

/* The paper's controller, one step: the stand-up of Kimura (17)-(18), (21),
 * also the STANDING_UP state of the state machine (with tvlqr: psi''* from tvlqr_command). */
static int computed_torque_step(wip_controller_t *ctl, const wip_sensors_t *in, wip_output_t *out)
{
    const ipc_real_t h = WIP_PERIOD;
    /* Reference time index: stops at k_end (reference constant beyond t_f). */
    const uint32_t k_ref = ctl->k < ctl->k_end ? ctl->k : ctl->k_end;
    const ipc_real_t t = (ipc_real_t)k_ref * h;
    process_sensors(ctl, in);
    if (ctl->k == 0u) {
        ctl->psi_0 = ctl->psi;
    }

    /* Reference at t: psi from (22)/(27), theta_w'' from (19); the previous
     * step already evaluated it at this very t (k h), so reuse that. */
    ipc_real_t psi_ref[3];
    ipc_real_t a0 = IPC_REAL(0.0);
    int st = WIP_OK;
    if (ctl->have_next) {
        psi_ref[0] = ctl->psi_ref_next[0];
        psi_ref[1] = ctl->psi_ref_next[1];
        psi_ref[2] = ctl->psi_ref_next[2];
        a0 = ctl->ddtheta_w_ref_next;
    } else {
        st = reference(ctl, t, psi_ref, &a0);
    }

    /* Computed torque (17)-(18): psi''* = psi''_d - K_v e' - K_p e, into (21). */
    ipc_real_t tau = IPC_REAL(0.0);
    if (st == WIP_OK) {
        const ipc_real_t ddpsi_star = ctl->tvlqr ? tvlqr_command(ctl, psi_ref)
            : psi_ref[2] - WIP_K_V * (ctl->dpsi - psi_ref[1]) - WIP_K_P * (ctl->psi - psi_ref[0]);
        st = wip_inverse_dynamics(ctl->psi, ctl->dpsi, ctl->dtheta_w, ddpsi_star, &tau);
        if (st == WIP_OK && !isfinite(tau)) {
            st = WIP_ERR_NUMERIC;
        }
    }
    if (st != WIP_OK && ctl->status == WIP_OK) {
        ctl->status = st;
    }
    if (ctl->status != WIP_OK) {
        tau = IPC_REAL(0.0);   /* latched fault: motors off */
    }
    out->tau_w_unsat = tau;
    out->tau_w = clamp(tau, WIP_TAU_MAX);
    if (ctl->status == WIP_OK) {
        wip_double_motor(out->tau_w, WIP_GAMMA * (ctl->dtheta_w - ctl->dpsi), out->voltage);
    } else {
        out->voltage[0] = out->voltage[1] = out->voltage[2] = out->voltage[3] = IPC_REAL(0.0);
    }
    out->psi_ref[0] = psi_ref[0];
    out->psi_ref[1] = psi_ref[1];
    out->psi_ref[2] = psi_ref[2];
    out->theta_w_ref[0] = ctl->theta_w_ref;
    out->theta_w_ref[1] = ctl->dtheta_w_ref;
    out->status = ctl->status;
    ctl->ddtheta_w_ref = a0;

    /* Advance the theta_w reference to t + h by Simpson's rule on (19):
     * exact for theta_w'' quadratic over the step.  The end point is the
     * next step's time (k + 1) h exactly, so its values are kept for it. */
    ctl->have_next = 0;
    if (WIP_THETA_REFERENCE && st == WIP_OK) {
        ipc_real_t ref_mid[3], am = IPC_REAL(0.0), a1 = IPC_REAL(0.0);
        const ipc_real_t t_next = (ipc_real_t)(k_ref < ctl->k_end ? k_ref + 1u : k_ref) * h;
        if (reference(ctl, t + IPC_REAL(0.5) * h, ref_mid, &am) == WIP_OK &&
            reference(ctl, t_next, ctl->psi_ref_next, &a1) == WIP_OK) {
            ctl->theta_w_ref += h * ctl->dtheta_w_ref + h * h * (a0 / IPC_REAL(6.0) + am / IPC_REAL(3.0));
            ctl->dtheta_w_ref += h / IPC_REAL(6.0) * (a0 + IPC_REAL(4.0) * am + a1);
            ctl->ddtheta_w_ref_next = a1;
            ctl->have_next = 1;
        }
    }
    if (ctl->k < UINT32_MAX) {
        ctl->k += 1u;
    }
    return out->status;
}

/* ---- The state machine (issue 10 part 3) ------------------------------------ */

static void motors_off(wip_output_t *out)
{
    out->tau_w = out->tau_w_unsat = IPC_REAL(0.0);
    out->voltage[0] = out->voltage[1] = out->voltage[2] = out->voltage[3] = IPC_REAL(0.0);
}

static void enter(wip_controller_t *ctl, int state)
{
    ctl->state = state;
    ctl->k_state = 0u;
}

static void latch_fault(wip_controller_t *ctl, int reason, wip_output_t *out)
{
    ctl->fault |= reason;
    enter(ctl, WIP_STATE_FAULT);
    if (ctl->status == WIP_OK) {
        ctl->status = WIP_ERR_FAULT;
    }
    motors_off(out);
    out->status = ctl->status;
}

/* Raw-sensor plausibility: a body rate cannot change by more than
 * WIP_GYRO_JUMP_MAX in one step, a wheel cannot turn more than
 * WIP_ENCODER_JUMP_MAX counts in one step (both far beyond what tau_max can do). */
static int sensor_jump(const wip_controller_t *ctl, const wip_sensors_t *in)
{
    if (!ctl->have_prev_raw) {
        return 0;
    }
    int reason = 0;
    const int32_t dg = (int32_t)in->gyro - (int32_t)ctl->gyro_prev;
    if ((ipc_real_t)(dg < 0 ? -dg : dg) * WIP_GYRO_LSB > WIP_GYRO_JUMP_MAX) {
        reason |= WIP_FAULT_GYRO;
    }
    for (int i = 0; i < 2; ++i) {
        const int32_t de = (int32_t)((uint32_t)in->encoder[i] - (uint32_t)ctl->encoder_prev[i]);
        if (de > WIP_ENCODER_JUMP_MAX || de < -WIP_ENCODER_JUMP_MAX) {
            reason |= WIP_FAULT_ENCODER;
        }
    }
    return reason;
}

/* Steady-state Kalman filter of the upright model with the gyro bias
 * (generated wip_balance.h): update with y = (theta_w - psi, gyro). */
static void balance_update(wip_controller_t *ctl, const wip_sensors_t *in, ipc_real_t innovation[2])
{
    const ipc_real_t counts_to_rad = IPC_REAL(0.5) * WIP_TWO_PI / (ipc_real_t)WIP_ENCODER_COUNTS;
    /* Relative angle since the start of balancing: an exact integer difference. */
    const ipc_real_t y0 = (ipc_real_t)(ctl->wheel_counts - ctl->counts_ref) * counts_to_rad / WIP_GAMMA + ctl->phi_ref;
    const ipc_real_t y1 = (ipc_real_t)in->gyro * WIP_GYRO_LSB;
    ipc_real_t *x = ctl->xhat;
    innovation[0] = y0 - (x[1] - x[0]);
    innovation[1] = y1 - (x[2] + x[4]);
    static const ipc_real_t L[5][2] = {
        { WIP_BAL_L00, WIP_BAL_L01 }, { WIP_BAL_L10, WIP_BAL_L11 }, { WIP_BAL_L20, WIP_BAL_L21 },
        { WIP_BAL_L30, WIP_BAL_L31 }, { WIP_BAL_L40, WIP_BAL_L41 },
    };
    for (int i = 0; i < 5; ++i) {
        x[i] += L[i][0] * innovation[0] + L[i][1] * innovation[1];
    }
}

static void balance_predict(wip_controller_t *ctl, ipc_real_t tau)
{
    static const ipc_real_t A[5][5] = {
        { WIP_BAL_A00, WIP_BAL_A01, WIP_BAL_A02, WIP_BAL_A03, WIP_BAL_A04 },
        { WIP_BAL_A10, WIP_BAL_A11, WIP_BAL_A12, WIP_BAL_A13, WIP_BAL_A14 },
        { WIP_BAL_A20, WIP_BAL_A21, WIP_BAL_A22, WIP_BAL_A23, WIP_BAL_A24 },
        { WIP_BAL_A30, WIP_BAL_A31, WIP_BAL_A32, WIP_BAL_A33, WIP_BAL_A34 },
        { WIP_BAL_A40, WIP_BAL_A41, WIP_BAL_A42, WIP_BAL_A43, WIP_BAL_A44 },
    };
    static const ipc_real_t B[5] = { WIP_BAL_B0, WIP_BAL_B1, WIP_BAL_B2, WIP_BAL_B3, WIP_BAL_B4 };
    ipc_real_t next[5];
    for (int i = 0; i < 5; ++i) {
        ipc_real_t acc = B[i] * tau;
        for (int j = 0; j < 5; ++j) {
            acc += A[i][j] * ctl->xhat[j];
        }
        next[i] = acc;
    }
    for (int i = 0; i < 5; ++i) {
        ctl->xhat[i] = next[i];
    }
}

static int balance_step(wip_controller_t *ctl, const wip_sensors_t *in, wip_output_t *out)
{
    process_sensors(ctl, in);          /* wheel_counts, and the gyro integral for the log */
    ipc_real_t innovation[2];
    balance_update(ctl, in, innovation);
    const ipc_real_t *x = ctl->xhat;
    /* LQR on the upright model: tau = -K x, theta_w measured from where the stand-up ended. */
    const ipc_real_t tau = -(WIP_BAL_K_PSI * x[0] + WIP_BAL_K_THETA_W * x[1] + WIP_BAL_K_DPSI * x[2] +
                             WIP_BAL_K_DTHETA_W * x[3]);
    int reason = 0;
    for (int i = 0; i < 5; ++i) {
        reason |= isfinite(x[i]) ? 0 : WIP_FAULT_NONFINITE;
    }
    reason |= isfinite(tau) ? 0 : WIP_FAULT_NONFINITE;
    if (!(IPC_FABS(x[0]) <= WIP_BAL_PSI_FAULT)) {
        reason |= WIP_FAULT_PSI;
    }
    /* A stuck or lying sensor disagrees with the model for long. */
    const int disagree = !(IPC_FABS(innovation[1]) <= WIP_BAL_GYRO_INNOVATION_MAX) ||
                         !(IPC_FABS(innovation[0]) <= WIP_BAL_ENCODER_INNOVATION_MAX);
    ctl->disagree_steps = disagree ? ctl->disagree_steps + 1u : 0u;
    if (ctl->disagree_steps > WIP_BAL_DISAGREE_STEPS) {
        reason |= WIP_FAULT_STUCK;
    }
    if (reason != 0) {
        latch_fault(ctl, reason, out);
        return out->status;
    }
    out->tau_w_unsat = tau;
    out->tau_w = clamp(tau, WIP_TAU_MAX);
    wip_double_motor(out->tau_w, WIP_GAMMA * (x[3] - x[2]), out->voltage);
    out->psi_ref[0] = out->psi_ref[1] = out->psi_ref[2] = IPC_REAL(0.0);
    out->theta_w_ref[0] = ctl->theta_w_ref;
    out->theta_w_ref[1] = IPC_REAL(0.0);
    out->status = ctl->status;
    balance_predict(ctl, out->tau_w);
    return out->status;
}

int wip_controller_step(wip_controller_t *ctl, const wip_sensors_t *in, wip_output_t *out)
{
    if (!ctl->machine) {
        return computed_torque_step(ctl, in, out);   /* the paper's controller */
    }
    if (ctl->state == WIP_STATE_FAULT || ctl->status != WIP_OK) {
        if (ctl->state != WIP_STATE_FAULT) {
            enter(ctl, WIP_STATE_FAULT);
        }
        motors_off(out);
        out->status = ctl->status;
        return out->status;
    }
    const int jump = sensor_jump(ctl, in);
    ctl->gyro_prev = in->gyro;
    ctl->have_prev_raw = 1;
    if (jump != 0) {
        latch_fault(ctl, jump, out);
        return out->status;
    }
    if (ctl->k_state < UINT32_MAX) {
        ctl->k_state += 1u;
    }
    switch (ctl->state) {
    case WIP_STATE_SITTING:
        /* On the seat, at rest: the mean gyro reading is its bias.  Motors off. */
        motors_off(out);
        ctl->encoder_prev[0] = in->encoder[0];
        ctl->encoder_prev[1] = in->encoder[1];
        ctl->gyro_sum += in->gyro;
        out->psi_ref[0] = ctl->psi_seat;
        out->psi_ref[1] = out->psi_ref[2] = IPC_REAL(0.0);
        out->theta_w_ref[0] = out->theta_w_ref[1] = IPC_REAL(0.0);
        out->status = ctl->status;
        if (ctl->k_state >= ctl->seat_steps) {
            const ipc_real_t bias = (ipc_real_t)ctl->gyro_sum / (ipc_real_t)ctl->seat_steps * WIP_GYRO_LSB;
            if (!(IPC_FABS(bias) <= WIP_GYRO_BIAS_MAX)) {
                latch_fault(ctl, WIP_FAULT_GYRO, out);   /* not at rest, or a broken gyro */
                return out->status;
            }
            ctl->gyro_bias = bias;
            ctl->k = 0u;                                  /* the stand-up starts at the next step */
            ctl->have_next = 0;
            enter(ctl, WIP_STATE_STANDING_UP);
        }
        return out->status;
    case WIP_STATE_STANDING_UP: {
        const int st = computed_torque_step(ctl, in, out);
        if (st != WIP_OK) {
            latch_fault(ctl, st == WIP_ERR_DOMAIN ? WIP_FAULT_PSI : WIP_FAULT_NONFINITE, out);
            return out->status;
        }
        ctl->sat_steps = IPC_FABS(out->tau_w_unsat) > WIP_TAU_MAX ? ctl->sat_steps + 1u : 0u;
        if (ctl->sat_steps > WIP_SATURATION_STEPS) {
            latch_fault(ctl, WIP_FAULT_SATURATION, out);
            return out->status;
        }
        if ((ipc_real_t)ctl->k * WIP_PERIOD > ctl->t_f) {
            /* Hand over: the filter starts from the stand-up's estimate; theta_w's target is here. */
            ctl->counts_ref = ctl->wheel_counts;
            ctl->phi_ref = IPC_REAL(0.0);
            ctl->xhat[0] = ctl->psi;
            ctl->xhat[1] = ctl->psi;       /* theta_w - psi = 0 at the target, so theta_w = psi */
            ctl->xhat[2] = ctl->dpsi;
            ctl->xhat[3] = ctl->dtheta_w;
            ctl->xhat[4] = ctl->gyro_bias;
            balance_predict(ctl, out->tau_w);
            ctl->disagree_steps = 0u;
            enter(ctl, WIP_STATE_BALANCING);
        }
        return out->status;
    }
    case WIP_STATE_BALANCING: {
        const int st = balance_step(ctl, in, out);
        if (st == WIP_OK) {
            ctl->sat_steps = IPC_FABS(out->tau_w_unsat) > WIP_TAU_MAX ? ctl->sat_steps + 1u : 0u;
            if (ctl->sat_steps > WIP_SATURATION_STEPS) {
                latch_fault(ctl, WIP_FAULT_SATURATION, out);
            }
        }
        return out->status;
    }
    default:
        latch_fault(ctl, WIP_FAULT_NONFINITE, out);   /* a corrupted state word */
        return out->status;
    }
}
