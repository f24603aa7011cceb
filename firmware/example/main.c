/*
 * Minimal firmware using invpend: the stand-up controller at 1 ms through
 * the hardware interface wip_hw.h.  Build: `make` here (firmware/invpend.mk)
 * or CMake (firmware/invpend.cmake); see firmware/README.md.  With
 * board_hil.c it runs on QEMU mps2-an386 and exits 0 if the robot stood up.
 */
#include "board.h"
#include "wip_controller.h"
#include "wip_hw.h"

#define PSI_SEAT IPC_REAL(-0.349)   /* rad, seated angle */
#define T_F IPC_REAL(0.5)           /* s, stand-up time */

static wip_controller_t ctl;

/* The body of the 1 ms timer interrupt. */
static void control_tick(void)
{
    const wip_sensors_t in = {wip_hw_read_gyro(), {wip_hw_read_encoder(0), wip_hw_read_encoder(1)}};
    wip_output_t out;
    wip_controller_step(&ctl, &in, &out);
    for (int i = 0; i < 4; ++i) {
        wip_hw_set_motor_voltage(i, (float)out.voltage[i]);
    }
}

int main(void)
{
    board_init(PSI_SEAT);
    if (wip_controller_init(&ctl, PSI_SEAT, T_F, 6) != WIP_OK) {
        return 2;
    }
    for (int k = 0; k < 1500; ++k) {   /* 1.5 s */
        control_tick();
        board_wait_for_tick();
    }
    const ipc_real_t psi = board_body_angle();
    return (ctl.status == WIP_OK && psi < IPC_REAL(0.01) && psi > IPC_REAL(-0.01)) ? 0 : 1;
}
