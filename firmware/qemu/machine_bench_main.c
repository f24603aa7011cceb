/*
 * The whole state machine on the emulated MCU (issue 10): SITTING 0.5 s on
 * the seat, the exact stand-up (t_f = 0.5 s; limits checked at init, theta_w
 * feedback during the stand-up: our controller complete), BALANCING 5 s, on the nominal
 * plant (held still while the robot sits).  Marker pairs (the counting
 * plugin, firmware/plugin/insn_count.c) bracket: FW_CAL_PAIRS empty pairs,
 * then wip_controller_init_config (the Newton solve of the exact stop), then
 * every wip_controller_step.  Printed: the state changes, so that the
 * analysis (verify/firmware/machine_steps.py) assigns each step's count to
 * its state.
 *
 *   MACHINE <precision> cal=<pairs>
 *   STATE <state> <first step>          (each change)
 *   END <steps> <final state> <status> <psi x 1e6> <theta_w drift x 1e6>
 * Exit 0 iff the robot balanced (status OK, BALANCING at the end, |psi| < 0.01 rad).
 */
#include <stdint.h>

#include "fw_markers.h"
#include "fw_out.h"
#include "wip_controller.h"
#include "wip_dynamics.h"
#include "wip_plant.h"

#define SEAT_TIME IPC_REAL(0.5)
#define T_F IPC_REAL(0.5)
#define PSI_SEAT IPC_REAL(-0.349)
#define STEPS 6000u

int main(void)
{
    fw_line_t l;
    l.len = 0;
    fw_marker_calibrate();
    fw_line_str(&l, "MACHINE " IPC_PRECISION_NAME " cal=");
    fw_line_u32(&l, FW_CAL_PAIRS);
    fw_line_str(&l, "\n");
    fw_line_flush(&l);
    static wip_controller_t ctl;
    const wip_controller_config_t cfg = { .psi_seat = PSI_SEAT, .t_f = T_F, .trajectory = WIP_TRAJECTORY_EXACT,
                                          .machine = 1, .seat_time = SEAT_TIME, .check_limits = 1, .tvlqr = 1 };
    fw_marker_begin();
    const int init = wip_controller_init_config(&ctl, &cfg);
    fw_marker_end();
    if (init != WIP_OK) {
        return 2;
    }
    wip_plant_state_t x = { { PSI_SEAT, IPC_REAL(0.0) }, { IPC_REAL(0.0), IPC_REAL(0.0) } };
    int state = -1;
    ipc_real_t theta_balance = IPC_REAL(0.0);
    for (uint32_t k = 0u; k < STEPS; ++k) {
        wip_sensors_t in;
        wip_output_t out;
        wip_plant_sense(&x, &in);
        fw_marker_begin();
        wip_controller_step(&ctl, &in, &out);
        fw_marker_end();
        if (ctl.state != state) {
            state = ctl.state;
            if (state == WIP_STATE_BALANCING) {
                theta_balance = x.q[1];
            }
            fw_line_str(&l, "STATE ");
            fw_line_u32(&l, (uint32_t)state);
            fw_line_str(&l, " ");
            fw_line_u32(&l, k);
            fw_line_str(&l, "\n");
            fw_line_flush(&l);
        }
        if (ctl.state != WIP_STATE_SITTING) {      /* on the seat the plant rests */
            for (int j = 0; j < WIP_PLANT_SUBSTEPS; ++j) {
                wip_plant_rk4(&x, out.tau_w, WIP_DT_PLANT);
            }
        }
    }
    const ipc_real_t psi = x.q[0];
    const ipc_real_t drift = x.q[1] - theta_balance;
    const int ok = ctl.status == WIP_OK && ctl.state == WIP_STATE_BALANCING && psi < IPC_REAL(0.01) && psi > IPC_REAL(-0.01);
    fw_line_str(&l, "END ");
    fw_line_u32(&l, STEPS);
    fw_line_str(&l, " ");
    fw_line_u32(&l, (uint32_t)ctl.state);
    fw_line_str(&l, " ");
    fw_line_u32(&l, (uint32_t)ctl.status);
    fw_line_str(&l, " ");
    fw_line_u32(&l, (uint32_t)(int32_t)(psi * IPC_REAL(1e6)));
    fw_line_str(&l, " ");
    fw_line_u32(&l, (uint32_t)(int32_t)(drift * IPC_REAL(1e6)));
    fw_line_str(&l, "\n");
    fw_line_flush(&l);
    return ok ? 0 : 1;
}
