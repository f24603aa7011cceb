/*
 * "Board" of the example: wip_hw.h implemented over the plant model
 * (runtime_c/wip/wip_plant.h), i.e. a hardware-in-the-loop simulation that
 * runs on the emulated MCU.  A real board replaces this file with its gyro,
 * encoder and PWM drivers; nothing else changes.
 *
 * The motor voltages are turned back into wheel torque by the motor model
 * of wip_double_motor() (wip_controller.h): per motor
 * tau = k_t (V - k_e omega) / R_a with omega = gamma (theta_w' - psi'), and
 * the wheel torque is gamma times the sum over the four motors (the +-alpha
 * of the motor pairs cancels).
 */
#include "board.h"

#include "wip_hw.h"
#include "wip_plant.h"

static wip_plant_state_t plant;
static wip_sensors_t sensed;
static ipc_real_t volts[4];

void board_init(ipc_real_t psi_0)
{
    plant.q[0] = psi_0;
    plant.q[1] = IPC_REAL(0.0);
    plant.dq[0] = IPC_REAL(0.0);
    plant.dq[1] = IPC_REAL(0.0);
    for (int i = 0; i < 4; ++i) {
        volts[i] = IPC_REAL(0.0);
    }
    wip_plant_sense(&plant, &sensed);
}

int16_t wip_hw_read_gyro(void) { return sensed.gyro; }

int32_t wip_hw_read_encoder(int wheel) { return sensed.encoder[wheel == 0 ? 0 : 1]; }

void wip_hw_set_motor_voltage(int motor, float v)
{
    if (motor >= 0 && motor < 4) {
        volts[motor] = (ipc_real_t)v;
    }
}

void board_wait_for_tick(void)
{
    const ipc_real_t omega = WIP_GAMMA * (plant.dq[1] - plant.dq[0]);
    ipc_real_t tau_w = IPC_REAL(0.0);
    for (int i = 0; i < 4; ++i) {
        tau_w += WIP_GAMMA * WIP_K_T * (volts[i] - WIP_K_E * omega) / WIP_R_A;
    }
    for (int j = 0; j < WIP_PLANT_SUBSTEPS; ++j) {
        wip_plant_rk4(&plant, tau_w, WIP_DT_PLANT);
    }
    wip_plant_sense(&plant, &sensed);
}

ipc_real_t board_body_angle(void) { return plant.q[0]; }
