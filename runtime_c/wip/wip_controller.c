/* WIP stand-up controller; see wip_controller.h.  Paper: Kimura et al. */
#include "wip_controller.h"

#include <stddef.h>

#include "wip_dynamics.h"
#include "wip_trajectory.h"

#define WIP_TWO_PI IPC_REAL(6.283185307179586)

static ipc_real_t clamp(ipc_real_t x, ipc_real_t limit)
{
    return x > limit ? limit : (x < -limit ? -limit : x);
}

/* Reference psi (22)/(27) and the theta_w'' it forces (19) at time t. */
static int reference(const wip_controller_t *ctl, ipc_real_t t, ipc_real_t psi_ref[3], ipc_real_t *ddtheta)
{
    int st = (ctl->order == 5) ? wip_trajectory_order5(t, ctl->psi_0, ctl->t_f, psi_ref)
                               : wip_trajectory_order6(t, ctl->psi_0, ctl->t_f, psi_ref);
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
    if (ctl == NULL) {
        return WIP_ERR_ARGUMENT;
    }
    /* A stand-up shorter than one period is meaningless (and t_f^2 of the
     * trajectory could underflow to 0 in float). */
    const int bad = !(t_f >= WIP_PERIOD) || !(t_f <= WIP_T_F_MAX) || (order != 5 && order != 6) ||
                    !(IPC_FABS(psi_seat) <= WIP_PSI_DOMAIN);
    if (bad) {                  /* a defined state that steps with the motors off */
        psi_seat = IPC_REAL(0.0);
        t_f = IPC_REAL(1.0);
        order = 6;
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
    ctl->status = bad ? WIP_ERR_ARGUMENT : WIP_OK;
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
    const ipc_real_t rate = (ipc_real_t)in->gyro * WIP_GYRO_LSB;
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

int wip_controller_step(wip_controller_t *ctl, const wip_sensors_t *in, wip_output_t *out)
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
        const ipc_real_t ddpsi_star = psi_ref[2] - WIP_K_V * (ctl->dpsi - psi_ref[1]) - WIP_K_P * (ctl->psi - psi_ref[0]);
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
