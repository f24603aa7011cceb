/*
 * Hardware interface of the WIP controller: what firmware implements.
 *
 * The controller (wip_controller.h) never touches hardware; the firmware's
 * 1 ms timer interrupt reads the sensors through these functions, calls
 * wip_controller_step() and writes the four motor voltages out.  A host
 * build (sim_wip) does not use this header: the plant model stands in.
 *
 * Sensors of the robot (Kimura Sec. 5, Table 3): one gyro on the body
 * (pitch rate), two encoders on the motor shafts (angle relative to the
 * body, one per wheel); four motors, two per wheel (Fig. 8).
 */
#ifndef WIP_HW_H
#define WIP_HW_H

#include <stdint.h>

/** Raw gyro reading, signed LSB; rate = raw * WIP_GYRO_LSB rad/s, positive leaning forward. */
int16_t wip_hw_read_gyro(void);

/** Encoder count of wheel `wheel` (0 left, 1 right): WIP_ENCODER_COUNTS per motor
 *  revolution, counting up when the wheel turns forward relative to the body.
 *  A free-running 32-bit count that may wrap (the controller differences it
 *  modulo 2^32); extend a 16-bit hardware counter to 32 bits in the driver. */
int32_t wip_hw_read_encoder(int wheel);

/** Drive motor `motor` (0 left A, 1 left B, 2 right A, 3 right B) with a
 *  voltage in [-WIP_V_SUPPLY, WIP_V_SUPPLY] (PWM duty = volts / WIP_V_SUPPLY). */
void wip_hw_set_motor_voltage(int motor, float volts);

#endif /* WIP_HW_H */
