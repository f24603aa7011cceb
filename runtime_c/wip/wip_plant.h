/*
 * WIP plant model for simulation: the forward dynamics (generated from
 * Kimura (13)-(14)) integrated by RK4, and the sensor model of the robot.
 * Used by the host simulation (sim_wip) and the emulated-MCU run alike.
 */
#ifndef WIP_PLANT_H
#define WIP_PLANT_H

#include "ipc_real.h"
#include "wip_controller.h"

typedef struct {
    ipc_real_t q[2];   /**< psi, theta_w [rad] */
    ipc_real_t dq[2];  /**< psi', theta_w' [rad/s] */
} wip_plant_state_t;

/** One classical RK4 step of length dt [s] with the wheel torque tau_w [N m] held.  x non-NULL.  Finite for a
 *  finite state with |psi'|, |theta_w'| <= 1e3 rad/s, |tau_w| <= 1e3 N m and 0 < dt <= WIP_DT_PLANT; any input:
 *  no trap, no undefined behaviour (a non-finite input gives a non-finite state). */
void wip_plant_rk4(wip_plant_state_t *x, ipc_real_t tau_w, ipc_real_t dt);

/** Sensor readings of state x: gyro = round(psi' / LSB) (saturated to int16; a NaN rate reads 0),
 *  encoders = floor(gamma (theta_w - psi) COUNTS / 2 pi), the same on both wheels, wrapped modulo 2^32 into
 *  int32 like the hardware's free-running counter (wip_hw.h); a non-finite angle reads 0.  Any state: no
 *  undefined behaviour; x and out non-NULL. */
void wip_plant_sense(const wip_plant_state_t *x, wip_sensors_t *out);

#endif /* WIP_PLANT_H */
